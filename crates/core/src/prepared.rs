//! The render-time scene: the validated `SceneDesc` flattened into triangles, and the BSP
//! tree over them (thesis §4: "for a static scene, the BSP tree needs to be created only
//! once"). Built once, read by every tile, never changed.

use glam::DVec3;
use scene::{Material, SceneDesc, SphereLight};

use crate::bsp::Bsp;
use crate::connectivity::Connectivity;

pub use scene::flat::Triangle;

/// Triangles, materials, lights and the BSP tree.
#[derive(Clone, Debug)]
pub struct PreparedScene {
    /// Triangles in mesh order.
    pub triangles: Vec<Triangle>,
    /// Materials by index.
    pub materials: Vec<Material>,
    /// Sphere lights.
    pub lights: Vec<SphereLight>,
    /// The BSP tree over the triangles (lights at its leaves).
    pub bsp: Bsp,
    /// Per triangle: whether its mesh is closed and consistently oriented (every edge, by its
    /// welded corners, is shared with exactly one other triangle of the mesh that runs it the
    /// other way). Such a mesh hides from an outside point exactly what its faces turned towards
    /// that point hide, so light bundles may skip the faces turned away.
    pub closed: Vec<bool>,
    /// The triangles' welded connectivity: shared edges and smooth-or-flat surfaces.
    pub connectivity: Connectivity,
}

impl PreparedScene {
    /// Flattens a validated scene and builds its BSP tree.
    #[must_use]
    pub fn new(desc: &SceneDesc) -> Self {
        let triangles = scene::flat::triangles(desc);
        let verts: Vec<[DVec3; 3]> = triangles.iter().map(|t| t.v).collect();
        let spheres: Vec<(DVec3, f64)> = desc.lights.iter().map(|l| (l.center, l.radius)).collect();
        let bsp = Bsp::build(&verts, &spheres);
        let sizes: Vec<usize> = desc.meshes.iter().map(|m| m.triangles.len()).collect();
        let connectivity = Connectivity::new(&triangles, &sizes);
        Self {
            closed: connectivity.closed.clone(),
            triangles,
            materials: desc.materials.clone(),
            lights: desc.lights.clone(),
            bsp,
            connectivity,
        }
    }
}
