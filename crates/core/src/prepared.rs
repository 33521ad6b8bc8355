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
    /// Per triangle: whether its mesh is closed and consistently oriented (every edge, by its
    /// corners' coordinates, is shared with exactly one other triangle that runs it the other
    /// way). Such a mesh hides from an outside point exactly what its faces turned towards
    /// that point hide, so light bundles may skip the faces turned away.
    pub closed: Vec<bool>,
}

impl PreparedScene {
    /// Flattens a validated scene and builds its BSP tree.
    #[must_use]
    pub fn new(desc: &SceneDesc) -> Self {
        let triangles = scene::flat::triangles(desc);
        let verts: Vec<[DVec3; 3]> = triangles.iter().map(|t| t.v).collect();
        let spheres: Vec<(DVec3, f64)> = desc.lights.iter().map(|l| (l.center, l.radius)).collect();
        let bsp = Bsp::build(&verts, &spheres);
        let closed = desc
            .meshes
            .iter()
            .flat_map(|m| std::iter::repeat_n(is_closed(m), m.triangles.len()))
            .collect();
        Self {
            triangles,
            materials: desc.materials.clone(),
            lights: desc.lights.clone(),
            bsp,
            closed,
        }
    }
}

/// Whether every edge of `mesh` (by its corners' coordinates) is run once in each direction.
fn is_closed(mesh: &scene::Mesh) -> bool {
    use std::collections::HashMap;
    let key = |p: DVec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    // For each undirected edge: how often it is run from its smaller corner, and back.
    let mut runs: HashMap<([u64; 3], [u64; 3]), (u32, u32)> = HashMap::new();
    for t in 0..mesh.triangles.len() {
        let v = mesh.corners(t);
        for i in 0..3 {
            let (a, b) = (key(v[i]), key(v[(i + 1) % 3]));
            if a == b {
                return false;
            }
            let e = runs
                .entry(if a < b { (a, b) } else { (b, a) })
                .or_insert((0, 0));
            if a < b {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
    }
    !runs.is_empty() && runs.values().all(|&(f, r)| f == 1 && r == 1)
}
