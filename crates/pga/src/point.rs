//! Points of projective space: the trivectors of R(3,0,1).
//!
//! A Euclidean point `(x, y, z)` is `x e032 + y e013 + z e021 + e123`; scaling by any non-zero
//! weight gives the same point. A point of weight zero is *ideal*: the point at infinity in a
//! direction, which is how the thesis's ray directions (§2.2, `n · d > 0`) enter the algebra.

use glam::DVec3;

/// A homogeneous point `e032 x + e013 y + e021 z + e123 w`; `w = 0` is a direction.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Point {
    /// Coefficient of `e032`: the weighted x coordinate.
    pub e032: f64,
    /// Coefficient of `e013`: the weighted y coordinate.
    pub e013: f64,
    /// Coefficient of `e021`: the weighted z coordinate.
    pub e021: f64,
    /// Coefficient of `e123`: the weight; zero for an ideal point.
    pub e123: f64,
}

impl Point {
    /// The Euclidean point at `(x, y, z)`, of weight one.
    #[inline]
    #[must_use]
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Self {
            e032: x,
            e013: y,
            e021: z,
            e123: 1.0,
        }
    }

    /// The Euclidean point at position `p`.
    #[inline]
    #[must_use]
    pub const fn from_vec(p: DVec3) -> Self {
        Self::new(p.x, p.y, p.z)
    }

    /// The ideal point (point at infinity) in direction `d`.
    #[inline]
    #[must_use]
    pub const fn direction(d: DVec3) -> Self {
        Self {
            e032: d.x,
            e013: d.y,
            e021: d.z,
            e123: 0.0,
        }
    }

    /// The weighted coordinates `(e032, e013, e021)`: the position times the weight.
    #[inline]
    #[must_use]
    pub const fn weighted(self) -> DVec3 {
        DVec3::new(self.e032, self.e013, self.e021)
    }

    /// The weight `e123`; zero means the point lies at infinity.
    #[inline]
    #[must_use]
    pub const fn weight(self) -> f64 {
        self.e123
    }

    /// Whether the point is ideal (a direction): its weight is exactly zero.
    #[inline]
    #[must_use]
    pub fn is_ideal(self) -> bool {
        self.e123 == 0.0
    }

    /// The Euclidean position, dividing by the weight; `None` for an ideal point.
    #[inline]
    #[must_use]
    pub fn try_to_vec(self) -> Option<DVec3> {
        if self.e123 == 0.0 {
            None
        } else {
            Some(self.weighted() / self.e123)
        }
    }

    /// The Euclidean position of a finite point; the direction itself for an ideal point.
    #[inline]
    #[must_use]
    pub fn to_vec(self) -> DVec3 {
        self.try_to_vec().unwrap_or(self.weighted())
    }

    /// The same point with weight one (a finite point) or unit direction (an ideal point).
    #[inline]
    #[must_use]
    pub fn normalized(self) -> Self {
        match self.try_to_vec() {
            Some(p) => Self::from_vec(p),
            None => Self::direction(self.weighted().normalize_or_zero()),
        }
    }
}

impl From<DVec3> for Point {
    fn from(p: DVec3) -> Self {
        Self::from_vec(p)
    }
}
