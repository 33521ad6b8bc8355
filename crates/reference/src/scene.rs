//! The oracle's render-time scene: flattened triangles with their normals and materials, in a
//! BVH; built from a validated [`SceneDesc`] and never changed.

use glam::DVec3;
use scene::{Material, SceneDesc, SphereLight};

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
    /// A length on the scene's scale (bounding-box diagonal), for ray offsets.
    pub scale: f64,
}

impl TracerScene {
    /// Flattens and indexes a validated scene.
    #[must_use]
    pub fn new(desc: &SceneDesc) -> Self {
        let tris = scene::flat::triangles(desc);
        let verts: Vec<[DVec3; 3]> = tris.iter().map(|t| t.v).collect();
        let scale = desc
            .bounds()
            .map_or(1.0, |(lo, hi)| (hi - lo).length().max(1e-300));
        Self {
            bvh: Bvh::build(&verts),
            tris,
            materials: desc.materials.clone(),
            lights: desc.lights.clone(),
            scale,
        }
    }
}
