//! The render-time scene: the validated `SceneDesc` flattened into triangles, flat regions
//! merged into polygons ([`crate::remesh`]), and the BSP tree over them (thesis §4: "for a
//! static scene, the BSP tree needs to be created only once"). Built once, read by every tile,
//! never changed.

use glam::DVec3;
use scene::{Material, SceneDesc};

use crate::bsp::Bsp;
use crate::connectivity::Connectivity;
use crate::light::{polygon_lights, Light, Shape};
use crate::remesh::{merge_flat, RemeshStats};

pub use scene::flat::Triangle;

/// Triangles, materials, lights and the BSP tree.
#[derive(Clone, Debug)]
pub struct PreparedScene {
    /// Triangles in mesh order (after merging flat regions).
    pub triangles: Vec<Triangle>,
    /// Materials by index.
    pub materials: Vec<Material>,
    /// The lights: the scene's spheres first (in its order: the BSP tree's leaves name them
    /// by these indices), then the polygons of its emitting meshes ([`polygon_lights`]), then
    /// its point, spot and directional lights.
    pub lights: Vec<Light>,
    /// Per triangle: the polygon light it is part of, or `u32::MAX`.
    pub emitter: Vec<u32>,
    /// The BSP tree over the triangles (sphere lights at its leaves).
    pub bsp: Bsp,
    /// Per triangle: whether its mesh is closed and consistently oriented (every edge, by its
    /// welded corners, is shared with exactly one other triangle of the mesh that runs it the
    /// other way). Such a mesh hides from an outside point exactly what its faces turned towards
    /// that point hide, so light bundles may skip the faces turned away.
    pub closed: Vec<bool>,
    /// The triangles' welded connectivity: shared edges and smooth-or-flat surfaces.
    pub connectivity: Connectivity,
    /// What merging the flat regions did.
    pub remesh: RemeshStats,
}

impl PreparedScene {
    /// Flattens a validated scene, merges its flat regions and builds its BSP tree.
    #[must_use]
    pub fn new(desc: &SceneDesc) -> Self {
        Self::with_merging(desc, true)
    }

    /// [`PreparedScene::new`], merging flat regions or not (`false`: the triangles as the
    /// scene gives them, for comparisons).
    #[must_use]
    pub fn with_merging(desc: &SceneDesc, merge: bool) -> Self {
        let given = scene::flat::triangles(desc);
        let sizes: Vec<usize> = desc.meshes.iter().map(|m| m.triangles.len()).collect();
        let (triangles, sizes, remesh) = if merge {
            let r = merge_flat(&given, &sizes);
            (r.triangles, r.mesh_sizes, r.stats)
        } else {
            let n = given.len();
            let stats = RemeshStats {
                input: n,
                output: n,
                ..RemeshStats::default()
            };
            (given, sizes, stats)
        };
        let verts: Vec<[DVec3; 3]> = triangles.iter().map(|t| t.v).collect();
        let spheres: Vec<(DVec3, f64)> = desc.lights.iter().map(|l| (l.center, l.radius)).collect();
        let bsp = Bsp::build(&verts, &spheres);
        let connectivity = Connectivity::new(&triangles, &sizes);
        let mesh: Vec<u32> = sizes
            .iter()
            .enumerate()
            .flat_map(|(m, &n)| std::iter::repeat_n(m as u32, n))
            .collect();
        let emission: Vec<Option<scene::Rgb>> = mesh
            .iter()
            .map(|&m| desc.meshes[m as usize].emission)
            .collect();
        let mut lights: Vec<Light> = desc
            .lights
            .iter()
            .map(|l| Light::sphere(l.center, l.radius, l.radiance))
            .collect();
        lights.extend(polygon_lights(&triangles, &emission, &mesh));
        let (lo, hi) = desc.bounds().unwrap_or((DVec3::ZERO, DVec3::ONE));
        lights.extend(desc.punctual.iter().map(|l| match *l {
            scene::PunctualLight::Point {
                position,
                intensity,
            } => Light::point(position, intensity, None),
            scene::PunctualLight::Spot {
                position,
                intensity,
                ..
            } => Light::point(position, intensity, Some(l.clone())),
            scene::PunctualLight::Directional {
                direction,
                irradiance,
            } => Light::directional(direction, irradiance, lo, hi),
        }));
        let mut emitter = vec![u32::MAX; triangles.len()];
        for (i, l) in lights.iter().enumerate() {
            for &t in l.triangles() {
                emitter[t as usize] = i as u32;
            }
        }
        debug_assert!(lights
            .iter()
            .take(desc.lights.len())
            .all(|l| matches!(l.shape, Shape::Sphere { .. })));
        Self {
            closed: connectivity.closed.clone(),
            triangles,
            materials: desc.materials.clone(),
            lights,
            emitter,
            bsp,
            connectivity,
            remesh,
        }
    }
}

impl PreparedScene {
    /// The radiance triangle `t` emits towards `apex` (an eye, or an eye mirrored): its
    /// polygon light's, seen from the front; zero for a triangle that does not emit or is seen
    /// from behind (emission is one-sided, as Mitsuba's `area` emitter).
    #[must_use]
    pub fn emission_towards(&self, t: u32, apex: DVec3) -> scene::Rgb {
        let l = self.emitter[t as usize];
        if l == u32::MAX {
            return scene::Rgb::ZERO;
        }
        let [a, b, c] = self.triangles[t as usize].v;
        if pga::predicates::orient3d(a, b, c, apex) == pga::Sign::Positive {
            self.lights[l as usize].radiance
        } else {
            scene::Rgb::ZERO
        }
    }
}
