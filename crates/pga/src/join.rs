//! The join `∨` (regressive product): the smallest flat containing both arguments.
//!
//! * point ∨ point = the line through both (directed from the first to the second);
//! * line ∨ point = the plane through the line and the point;
//! * plane ∨ point = the plane's signed value at the point (a pseudoscalar).
//!
//! The thesis's side test for a cutting edge Λ seen from a ray's start `p1` (§2.2,
//! `(Λ ∧ p1)* · p2 > 0` in the conformal model) is `(Λ ∨ p1) ∨ p2` here: the plane through
//! the edge and the start, evaluated at a second point `p2` of the ray.
//! [`cutting_edge_side`] computes it in floating point; [`crate::predicates::cutting_edge_side`]
//! gives its exact sign from the edge's two vertices.

use std::ops::BitOr;

use crate::{Line, Plane, Point};

/// `p ∨ q`: the line through two homogeneous points, directed from `p` to `q`.
///
/// Direction `w_p q − w_q p`, moment `p × q` (weighted coordinates), so that for two
/// Euclidean points the direction is `q − p` and the moment is `p × (q − p)`.
#[inline]
#[must_use]
pub fn join_points(p: Point, q: Point) -> Line {
    let (pv, qv) = (p.weighted(), q.weighted());
    Line::from_plucker(qv * p.e123 - pv * q.e123, pv.cross(qv))
}

/// `Λ ∨ x`: the plane containing line `Λ` and point `x`.
///
/// Normal `d × x + w m`, offset `−m · x` (weighted coordinates of `x`); it is zero when `x`
/// lies on the line. Seen from the positive side, the line's direction turns counter-clockwise
/// about `x`.
#[inline]
#[must_use]
pub fn join_line_point(l: Line, x: Point) -> Plane {
    let (d, m, xv) = (l.direction(), l.moment(), x.weighted());
    let n = d.cross(xv) + m * x.e123;
    Plane::new(n.x, n.y, n.z, -m.dot(xv))
}

/// `(Λ ∨ p1) ∨ p2`: positive when the ray from `p1` through `p2` passes cutting edge `Λ` on
/// its positive side (thesis §2.2, third restriction of Definition 2.1). Floating point.
#[inline]
#[must_use]
pub fn cutting_edge_side(l: Line, p1: Point, p2: Point) -> f64 {
    join_line_point(l, p1).eval(p2)
}

impl BitOr for Point {
    type Output = Line;
    /// `p | q` is the join `p ∨ q`: the line from `p` to `q`.
    fn bitor(self, q: Point) -> Line {
        join_points(self, q)
    }
}

impl BitOr<Point> for Line {
    type Output = Plane;
    /// `l | x` is the join `Λ ∨ x`: the plane through the line and the point.
    fn bitor(self, x: Point) -> Plane {
        join_line_point(self, x)
    }
}

impl BitOr<Point> for Plane {
    type Output = f64;
    /// `π | x` is the join `π ∨ x`: the plane's signed value at the point.
    fn bitor(self, x: Point) -> f64 {
        self.eval(x)
    }
}
