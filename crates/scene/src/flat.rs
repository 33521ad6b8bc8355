//! The scene's triangles as one flat list, with what every renderer needs per triangle: its
//! corners, its unit geometric normal (the front, counter-clockwise), optional vertex normals
//! and its material. Both integrators build their render-time scenes from this list.

use glam::{DVec2, DVec3};

use crate::SceneDesc;

/// A triangle's texture coordinates as an affine function of position on its plane:
/// `uv(x) = (u · x + u0, v · x + v0)`, with `u` and `v` in the plane. Two coplanar triangles
/// with equal maps are textured as one surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvMap {
    /// Gradient of `u` (in the triangle's plane).
    pub u: DVec3,
    /// Offset of `u`.
    pub u0: f64,
    /// Gradient of `v`.
    pub v: DVec3,
    /// Offset of `v`.
    pub v0: f64,
}

impl UvMap {
    /// The map taking corners `p` to texture coordinates `t`; `None` for a degenerate
    /// triangle or non-finite coordinates.
    #[must_use]
    pub fn new(p: [DVec3; 3], t: [DVec2; 3]) -> Option<UvMap> {
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let n = e1.cross(e2);
        let (d1, d2) = (e2.cross(n), n.cross(e1));
        let (g1, g2) = (d1 / e1.dot(d1), d2 / e2.dot(d2));
        let (du1, du2) = (t[1] - t[0], t[2] - t[0]);
        let u = g1 * du1.x + g2 * du2.x;
        let v = g1 * du1.y + g2 * du2.y;
        let m = UvMap {
            u,
            u0: t[0].x - u.dot(p[0]),
            v,
            v0: t[0].y - v.dot(p[0]),
        };
        (u.is_finite() && v.is_finite() && m.u0.is_finite() && m.v0.is_finite()).then_some(m)
    }

    /// The texture coordinates of point `x` (on the plane).
    #[must_use]
    pub fn at(&self, x: DVec3) -> DVec2 {
        DVec2::new(self.u.dot(x) + self.u0, self.v.dot(x) + self.v0)
    }

    /// Whether `o` is the same map up to `tol` in texture coordinates over points within
    /// `scale` of the origin.
    #[must_use]
    pub fn same(&self, o: &UvMap, scale: f64, tol: f64) -> bool {
        let d = (self.u - o.u).length() * scale + (self.u0 - o.u0).abs();
        let e = (self.v - o.v).length() * scale + (self.v0 - o.v0).abs();
        d <= tol && e <= tol
    }
}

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
    /// Texture coordinates, for a textured material on a mesh that has them.
    pub uv: Option<UvMap>,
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
            // A textured mesh without texture coordinates reads the triangle's barycentric
            // coordinates `(b₁, b₂)`, as Mitsuba does.
            let uv = if desc.materials[m.material].textures.any() {
                let t = match &m.uvs {
                    Some(t) => idx.map(|i| t[i as usize]),
                    None => [DVec2::ZERO, DVec2::X, DVec2::Y],
                };
                UvMap::new(v, t)
            } else {
                None
            };
            out.push(Triangle {
                v,
                n,
                ng,
                material: m.material,
                uv,
            });
        }
    }
    out
}
