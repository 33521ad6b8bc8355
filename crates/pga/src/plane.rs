//! Planes: the vectors (grade-1 elements) of R(3,0,1).
//!
//! In plane-based geometric algebra the plane is the basic element: `a e1 + b e2 + c e3 + d e0`
//! is the set `ax + by + cz + d = 0`, with normal `(a, b, c)` pointing to its *positive* side.
//! The thesis's source and target planes (§2.2) and the planes `a ∨ Λ` through an apex and a
//! cutting edge (§2.5) are all of this type.

use glam::DVec3;

use crate::Point;

/// The oriented plane `e1 a + e2 b + e3 c + e0 d`, i.e. `ax + by + cz + d = 0`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Plane {
    /// Coefficient of `e0`: the (weighted) signed offset `d`.
    pub e0: f64,
    /// Coefficient of `e1`: the x component of the normal.
    pub e1: f64,
    /// Coefficient of `e2`: the y component of the normal.
    pub e2: f64,
    /// Coefficient of `e3`: the z component of the normal.
    pub e3: f64,
}

impl Plane {
    /// The plane `ax + by + cz + d = 0`.
    #[inline]
    #[must_use]
    pub const fn new(a: f64, b: f64, c: f64, d: f64) -> Self {
        Self {
            e0: d,
            e1: a,
            e2: b,
            e3: c,
        }
    }

    /// The plane through point `p` with normal `n` (the positive side is where `n` points).
    #[inline]
    #[must_use]
    pub fn from_point_normal(p: DVec3, n: DVec3) -> Self {
        Self::new(n.x, n.y, n.z, -n.dot(p))
    }

    /// The plane through three points, oriented so that `a, b, c` run counter-clockwise seen
    /// from its positive side: its normal is `(b − a) × (c − a)`.
    #[inline]
    #[must_use]
    pub fn from_points(a: DVec3, b: DVec3, c: DVec3) -> Self {
        Self::from_point_normal(a, (b - a).cross(c - a))
    }

    /// The (unnormalised) normal `(e1, e2, e3)`, pointing to the positive side.
    #[inline]
    #[must_use]
    pub const fn normal(self) -> DVec3 {
        DVec3::new(self.e1, self.e2, self.e3)
    }

    /// The offset `d` of `ax + by + cz + d = 0`.
    #[inline]
    #[must_use]
    pub const fn offset(self) -> f64 {
        self.e0
    }

    /// The signed value `a x + b y + c z + d w` at a homogeneous point: positive on the side
    /// the normal points to. Equal to the join `self ∨ p` (a pseudoscalar).
    #[inline]
    #[must_use]
    pub fn eval(self, p: Point) -> f64 {
        self.normal().dot(p.weighted()) + self.e0 * p.e123
    }

    /// The signed value at a Euclidean position.
    #[inline]
    #[must_use]
    pub fn eval_vec(self, p: DVec3) -> f64 {
        self.normal().dot(p) + self.e0
    }

    /// The signed Euclidean distance of `p` from the plane (positive on the normal's side).
    #[inline]
    #[must_use]
    pub fn signed_distance(self, p: DVec3) -> f64 {
        self.eval_vec(p) / self.normal().length()
    }

    /// The same plane with a unit normal; `None` when the normal is zero (no plane at all,
    /// or the ideal plane `e0`).
    #[inline]
    #[must_use]
    pub fn try_normalize(self) -> Option<Self> {
        let len = self.normal().length();
        if len > 0.0 && len.is_finite() {
            Some(Self::new(
                self.e1 / len,
                self.e2 / len,
                self.e3 / len,
                self.e0 / len,
            ))
        } else {
            None
        }
    }

    /// The same set of points with the opposite orientation (`-n`).
    #[inline]
    #[must_use]
    pub fn flipped(self) -> Self {
        Self::new(-self.e1, -self.e2, -self.e3, -self.e0)
    }
}

impl std::ops::Neg for Plane {
    type Output = Plane;
    fn neg(self) -> Plane {
        self.flipped()
    }
}
