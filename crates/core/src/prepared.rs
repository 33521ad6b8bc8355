//! The render-time scene: the validated `SceneDesc` flattened into triangles, and the BSP
//! tree over them (thesis §4: "for a static scene, the BSP tree needs to be created only
//! once"). Built once, read by every tile, never changed.

use glam::DVec3;
use scene::{Material, SceneDesc, SphereLight};

use crate::bsp::Bsp;

/// One scene triangle with what shading needs.
#[derive(Clone, Debug, PartialEq)]
pub struct Triangle {
    /// Original corners (counter-clockwise is the front).
    pub v: [DVec3; 3],
    /// Per-vertex shading normals, if the mesh has them.
    pub n: Option<[DVec3; 3]>,
    /// Unit geometric normal of the front.
    pub ng: DVec3,
    /// Material index.
    pub material: usize,
}

impl Triangle {
    /// Barycentric weights of a point `p` in the triangle's plane.
    #[must_use]
    pub fn barycentric(&self, p: DVec3) -> [f64; 3] {
        let [a, b, c] = self.v;
        let n = (b - a).cross(c - a);
        let nn = n.length_squared();
        let wa = (c - b).cross(p - b).dot(n) / nn;
        let wb = (a - c).cross(p - c).dot(n) / nn;
        [wa, wb, 1.0 - wa - wb]
    }

    /// The shading normal at `p` (interpolated vertex normals, or the geometric normal), on
    /// the front side.
    #[must_use]
    pub fn shading_normal(&self, p: DVec3) -> DVec3 {
        match self.n {
            Some([na, nb, nc]) => {
                let w = self.barycentric(p);
                let n = (na * w[0] + nb * w[1] + nc * w[2]).normalize_or_zero();
                if n == DVec3::ZERO {
                    self.ng
                } else if n.dot(self.ng) < 0.0 {
                    -n
                } else {
                    n
                }
            }
            None => self.ng,
        }
    }
}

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
        let mut triangles = Vec::with_capacity(desc.triangle_count());
        for m in &desc.meshes {
            for (t, idx) in m.triangles.iter().enumerate() {
                let v = m.corners(t);
                let ng = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
                let n = m.normals.as_ref().map(|ns| idx.map(|i| ns[i as usize]));
                triangles.push(Triangle {
                    v,
                    n,
                    ng,
                    material: m.material,
                });
            }
        }
        let verts: Vec<[DVec3; 3]> = triangles.iter().map(|t| t.v).collect();
        let centres: Vec<DVec3> = desc.lights.iter().map(|l| l.center).collect();
        let bsp = Bsp::build(&verts, &centres);
        Self {
            triangles,
            materials: desc.materials.clone(),
            lights: desc.lights.clone(),
            bsp,
        }
    }
}
