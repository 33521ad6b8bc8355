//! Orthogonal projection onto a plane.
//!
//! `(x · n) n⁻¹`-style projections of PGA, given by their geometric result: the foot of the
//! perpendicular from a point to a plane. Used to drop shading points onto their triangle and
//! to find where a window lies on its window plane (docs/design.md, "The core primitive").

use glam::DVec3;

use crate::{Plane, Point};

/// The foot of the perpendicular from `x` to plane `p`: `x − (n·x + d)/(n·n) n`.
#[inline]
#[must_use]
pub fn project_point(x: DVec3, p: Plane) -> DVec3 {
    let n = p.normal();
    x - n * (p.eval_vec(x) / n.length_squared())
}

/// The central projection of `x` from apex `a` onto plane `p`: the point where the line
/// `a ∨ x` meets `p`. `None` when that line is parallel to the plane.
#[inline]
#[must_use]
pub fn project_from_apex(a: DVec3, x: DVec3, p: Plane) -> Option<DVec3> {
    let q = (Point::from_vec(a) | Point::from_vec(x)) ^ p;
    q.try_to_vec()
}
