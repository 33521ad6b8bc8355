//! The oracle's render-time scene: flattened triangles with their normals and materials, in a
//! BVH; built from a validated [`SceneDesc`] and never changed.

use glam::DVec3;
use scene::{Material, PunctualLight, Rgb, SceneDesc, SphereLight};

use crate::bvh::Bvh;

pub use scene::flat::Triangle;

/// Triangles, BVH, materials and lights.
#[derive(Clone, Debug)]
pub struct TracerScene {
    /// All triangles in mesh order.
    pub tris: Vec<Triangle>,
    /// The hierarchy over them.
    pub bvh: Bvh,
    /// Materials by index.
    pub materials: Vec<Material>,
    /// Sphere lights.
    pub lights: Vec<SphereLight>,
    /// Point, spot and directional lights.
    pub punctual: Vec<PunctualLight>,
    /// Per triangle: the radiance its front emits (zero for most).
    pub emission: Vec<Rgb>,
    /// The emitting triangles, and the running sum of their areas (for picking one by area).
    pub emitters: Vec<(u32, f64)>,
    /// The total area of the emitting triangles.
    pub emitting_area: f64,
    /// A length on the scene's scale (bounding-box diagonal), for ray offsets.
    pub scale: f64,
}

impl TracerScene {
    /// Flattens and indexes a validated scene.
    #[must_use]
    pub fn new(desc: &SceneDesc) -> Self {
        let tris = scene::flat::triangles(desc);
        let emission: Vec<Rgb> = desc
            .meshes
            .iter()
            .flat_map(|m| std::iter::repeat_n(m.emission.unwrap_or(Rgb::ZERO), m.triangles.len()))
            .collect();
        let mut emitters = Vec::new();
        let mut emitting_area = 0.0;
        for (i, t) in tris.iter().enumerate() {
            if emission[i] != Rgb::ZERO {
                emitting_area += 0.5 * (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]).length();
                emitters.push((i as u32, emitting_area));
            }
        }
        let verts: Vec<[DVec3; 3]> = tris.iter().map(|t| t.v).collect();
        let scale = desc
            .bounds()
            .map_or(1.0, |(lo, hi)| (hi - lo).length().max(1e-300));
        Self {
            bvh: Bvh::build(&verts),
            tris,
            materials: desc.materials.clone(),
            lights: desc.lights.clone(),
            punctual: desc.punctual.clone(),
            emission,
            emitters,
            emitting_area,
            scale,
        }
    }
}
