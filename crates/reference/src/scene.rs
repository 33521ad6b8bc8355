//! The oracle's render-time scene: flattened triangles with their normals and materials, in a
//! BVH; built from a validated [`SceneDesc`] and never changed.

use glam::DVec3;
use scene::{Material, SceneDesc, SphereLight};

use crate::bvh::Bvh;

/// One triangle with what shading needs.
#[derive(Clone, Debug)]
pub struct Triangle {
    /// Corners.
    pub v: [DVec3; 3],
    /// Per-vertex shading normals, if the mesh has them.
    pub n: Option<[DVec3; 3]>,
    /// Unit geometric normal (front side, counter-clockwise).
    pub ng: DVec3,
    /// Material index.
    pub material: usize,
}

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
        let mut tris = Vec::with_capacity(desc.triangle_count());
        for m in &desc.meshes {
            for (t, idx) in m.triangles.iter().enumerate() {
                let v = m.corners(t);
                let ng = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
                let n = m.normals.as_ref().map(|ns| idx.map(|i| ns[i as usize]));
                tris.push(Triangle {
                    v,
                    n,
                    ng,
                    material: m.material,
                });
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
            scale,
        }
    }

    /// The shading normal at barycentric `bary` of triangle `t`, on the geometric normal's side.
    #[must_use]
    pub fn shading_normal(&self, t: usize, bary: [f64; 3]) -> DVec3 {
        let tri = &self.tris[t];
        match tri.n {
            Some([a, b, c]) => {
                let n = (a * bary[0] + b * bary[1] + c * bary[2]).normalize_or_zero();
                if n == DVec3::ZERO {
                    tri.ng
                } else if n.dot(tri.ng) < 0.0 {
                    -n
                } else {
                    n
                }
            }
            None => tri.ng,
        }
    }
}
