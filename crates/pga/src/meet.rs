//! The meet `∧` (outer product): the intersection of flats.
//!
//! * plane ∧ plane = their common line (direction `n₁ × n₂`);
//! * line ∧ plane = the point where the line pierces the plane (ideal when parallel);
//! * three planes meet in a point.
//!
//! Sutherland–Hodgman clipping of a bundle's window (docs/design.md, "The core primitive") is
//! `(v_i ∨ v_{i+1}) ∧ π`: the meet of an edge's line with a clipping plane.

use std::ops::BitXor;

use glam::DVec3;

use crate::{Line, Plane, Point};

/// `π₁ ∧ π₂`: the line common to two planes, with direction `n₁ × n₂` and moment
/// `d₁ n₂ − d₂ n₁`. The zero line when the planes are parallel.
#[inline]
#[must_use]
pub fn meet_planes(a: Plane, b: Plane) -> Line {
    let (na, nb) = (a.normal(), b.normal());
    Line::from_plucker(na.cross(nb), nb * a.e0 - na * b.e0)
}

/// `Λ ∧ π`: the point where line `Λ` meets plane `π`, as a homogeneous point
/// `(n × m − d_π d, n · d)`. Its weight is zero (an ideal point, the line's direction) when the
/// line is parallel to the plane.
#[inline]
#[must_use]
pub fn meet_line_plane(l: Line, p: Plane) -> Point {
    let (d, m, n) = (l.direction(), l.moment(), p.normal());
    let x = n.cross(m) - d * p.e0;
    Point {
        e032: x.x,
        e013: x.y,
        e021: x.z,
        e123: n.dot(d),
    }
}

/// `π₁ ∧ π₂ ∧ π₃`: the common point of three planes (ideal when they share a direction).
#[inline]
#[must_use]
pub fn meet_three_planes(a: Plane, b: Plane, c: Plane) -> Point {
    meet_line_plane(meet_planes(a, b), c)
}

/// The point where the segment from `a` to `b` crosses plane `p`, given the plane's values
/// `fa` and `fb` at the ends (of opposite exact sign). Interpolating the values is the meet
/// `(a ∨ b) ∧ π` with the weight divided out, and it is exactly `a` or `b` at the ends; the
/// result always lies on the segment, even when rounding made the values agree in sign.
#[inline]
#[must_use]
pub fn segment_plane_crossing(a: DVec3, b: DVec3, fa: f64, fb: f64) -> DVec3 {
    // The caller knows the exact signs differ; the rounded values may not (both zero, or of
    // the same sign), so keep the point on the segment whatever they are.
    let (ma, mb) = (fa.abs(), fb.abs());
    let t = if ma + mb > 0.0 { ma / (ma + mb) } else { 0.5 };
    a + (b - a) * t
}

impl BitXor for Plane {
    type Output = Line;
    /// `a ^ b` is the meet `π₁ ∧ π₂`.
    fn bitxor(self, b: Plane) -> Line {
        meet_planes(self, b)
    }
}

impl BitXor<Plane> for Line {
    type Output = Point;
    /// `l ^ p` is the meet `Λ ∧ π`.
    fn bitxor(self, p: Plane) -> Point {
        meet_line_plane(self, p)
    }
}

impl BitXor<Line> for Plane {
    type Output = Point;
    /// `p ^ l` is the meet `π ∧ Λ` (the same point as `l ^ p`).
    fn bitxor(self, l: Line) -> Point {
        meet_line_plane(l, self)
    }
}
