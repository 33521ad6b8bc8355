//! The scene's triangles as one flat list, with what every renderer needs per triangle: its
//! corners, its unit geometric normal (the front, counter-clockwise), optional vertex normals
//! and its material. Both integrators build their render-time scenes from this list.

use glam::DVec3;

use crate::SceneDesc;

/// One scene triangle.
#[derive(Clone, Debug, PartialEq)]
pub struct Triangle {
    /// Corners; counter-clockwise is the front.
    pub v: [DVec3; 3],
    /// Per-vertex shading normals, if the mesh has them.
    pub n: Option<[DVec3; 3]>,
    /// Unit geometric normal of the front, `(v₁ − v₀) × (v₂ − v₀)` normalised.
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

    /// The shading normal at barycentric weights `w` (interpolated vertex normals, or the
    /// geometric normal), turned to the front side.
    #[must_use]
    pub fn shading_normal(&self, w: [f64; 3]) -> DVec3 {
        match self.n {
            Some([na, nb, nc]) => {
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

/// Every triangle of a validated scene, in mesh order.
#[must_use]
pub fn triangles(desc: &SceneDesc) -> Vec<Triangle> {
    let mut out = Vec::with_capacity(desc.triangle_count());
    for m in &desc.meshes {
        for (t, idx) in m.triangles.iter().enumerate() {
            let v = m.corners(t);
            let ng = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
            let n = m.normals.as_ref().map(|ns| idx.map(|i| ns[i as usize]));
            out.push(Triangle {
                v,
                n,
                ng,
                material: m.material,
            });
        }
    }
    out
}
