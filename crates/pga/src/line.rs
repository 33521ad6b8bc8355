//! Lines: the bivectors (grade-2 elements) of R(3,0,1), in Plücker coordinates.
//!
//! A line through a point `p` with direction `d` has Euclidean part `d` (on `e23, e31, e12`)
//! and ideal part, the moment, `m = p × d` (on `e01, e02, e03`). Every such pair satisfies the
//! Plücker condition `d · m = 0`. The thesis's cutting edges (§2.5) are lines of this type,
//! always built from the two vertices of the original triangle edge in a canonical order so
//! that neighbouring triangles produce the bit-identical line (docs/design.md, "Watertightness").

use glam::DVec3;

use crate::Point;

/// The line `e23 dx + e31 dy + e12 dz + e01 mx + e02 my + e03 mz` (direction `d`, moment `m`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Line {
    /// Coefficient of `e01`: x component of the moment `p × d`.
    pub e01: f64,
    /// Coefficient of `e02`: y component of the moment.
    pub e02: f64,
    /// Coefficient of `e03`: z component of the moment.
    pub e03: f64,
    /// Coefficient of `e23`: x component of the direction.
    pub e23: f64,
    /// Coefficient of `e31`: y component of the direction.
    pub e31: f64,
    /// Coefficient of `e12`: z component of the direction.
    pub e12: f64,
}

impl Line {
    /// The line with direction `d` and moment `m` (Plücker coordinates, `m = p × d`).
    #[inline]
    #[must_use]
    pub const fn from_plucker(d: DVec3, m: DVec3) -> Self {
        Self {
            e01: m.x,
            e02: m.y,
            e03: m.z,
            e23: d.x,
            e31: d.y,
            e12: d.z,
        }
    }

    /// The line through `a` and `b`, directed from `a` to `b`: `a ∨ b`.
    #[inline]
    #[must_use]
    pub fn through(a: DVec3, b: DVec3) -> Self {
        Self::from_plucker(b - a, a.cross(b))
    }

    /// The line through point `p` in direction `d`.
    #[inline]
    #[must_use]
    pub fn from_point_direction(p: DVec3, d: DVec3) -> Self {
        Self::from_plucker(d, p.cross(d))
    }

    /// The direction `(e23, e31, e12)` of the line (not normalised).
    #[inline]
    #[must_use]
    pub const fn direction(self) -> DVec3 {
        DVec3::new(self.e23, self.e31, self.e12)
    }

    /// The moment `(e01, e02, e03)` of the line about the origin: `p × d` for any point `p` on it.
    #[inline]
    #[must_use]
    pub const fn moment(self) -> DVec3 {
        DVec3::new(self.e01, self.e02, self.e03)
    }

    /// The point of the line closest to the origin; `None` for a line at infinity (`d = 0`).
    #[inline]
    #[must_use]
    pub fn closest_to_origin(self) -> Option<DVec3> {
        let d = self.direction();
        let dd = d.length_squared();
        (dd > 0.0).then(|| d.cross(self.moment()) / dd)
    }

    /// The Euclidean distance from point `p` to the line: `|m − p × d| / |d|`.
    #[inline]
    #[must_use]
    pub fn distance_to(self, p: DVec3) -> f64 {
        let d = self.direction();
        (self.moment() - p.cross(d)).length() / d.length()
    }

    /// The Plücker inner product `d₁ · m₂ + d₂ · m₁` of two lines, the relative moment: zero
    /// when they meet (or are parallel), its sign tells on which side one passes the other.
    #[inline]
    #[must_use]
    pub fn relative_moment(self, other: Line) -> f64 {
        self.direction().dot(other.moment()) + other.direction().dot(self.moment())
    }

    /// The same line with the opposite direction.
    #[inline]
    #[must_use]
    pub fn reversed(self) -> Self {
        Self::from_plucker(-self.direction(), -self.moment())
    }

    /// Whether a homogeneous point lies on the line, to a relative tolerance `eps`.
    #[must_use]
    pub fn contains(self, p: Point, eps: f64) -> bool {
        // p × d = w m for a point on the line.
        let lhs = p.weighted().cross(self.direction());
        let rhs = self.moment() * p.e123;
        let scale = p.weighted().length() * self.direction().length()
            + self.moment().length() * p.e123.abs()
            + f64::MIN_POSITIVE;
        (lhs - rhs).length() <= eps * scale
    }
}

impl std::ops::Neg for Line {
    type Output = Line;
    fn neg(self) -> Line {
        self.reversed()
    }
}
