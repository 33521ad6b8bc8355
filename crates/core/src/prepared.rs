//! The render-time scene: the validated `SceneDesc` flattened into triangles, and the BSP
//! tree over them (thesis §4: "for a static scene, the BSP tree needs to be created only
//! once"). Built once, read by every tile, never changed.

use glam::DVec3;
use scene::{Material, SceneDesc, SphereLight};

use crate::bsp::Bsp;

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
}

impl PreparedScene {
    /// Flattens a validated scene and builds its BSP tree.
    #[must_use]
    pub fn new(desc: &SceneDesc) -> Self {
        let triangles = scene::flat::triangles(desc);
        let verts: Vec<[DVec3; 3]> = triangles.iter().map(|t| t.v).collect();
        let spheres: Vec<(DVec3, f64)> = desc.lights.iter().map(|l| (l.center, l.radius)).collect();
        let bsp = Bsp::build(&verts, &spheres);
        Self {
            triangles,
            materials: desc.materials.clone(),
            lights: desc.lights.clone(),
            bsp,
        }
    }
}
