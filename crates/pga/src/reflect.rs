//! Reflection in a plane: the sandwich product `X' = n X n⁻¹`.
//!
//! The thesis (§3) writes perfect reflection as `r = n l n⁻¹`; §2.6 reflects a bundle in its
//! target plane to make the child bundle. In PGA the same sandwich reflects every element —
//! points, directions, lines and planes — in the plane `n`. This module gives its geometric
//! result for each type; the algebraic sign of the sandwich (which flips the orientation of
//! odd elements) is not kept, since a mirrored scene keeps the orientation its geometry has.

use glam::DVec3;

use crate::{Line, Plane, Point};

/// Elements that can be reflected in a plane.
pub trait Reflect: Sized {
    /// The mirror image of `self` in plane `n`: `n X n⁻¹`.
    #[must_use]
    fn reflected_in(self, n: Plane) -> Self;
}

/// Reflects vector `v` in the plane through the origin with normal `n`: `v − 2 (n·v)/(n·n) n`.
#[inline]
#[must_use]
pub fn reflect_vector(v: DVec3, n: DVec3) -> DVec3 {
    v - n * (2.0 * n.dot(v) / n.length_squared())
}

impl Reflect for Point {
    /// `x' = x − 2 (n·x + d w)/(n·n) n`; an ideal point (direction) reflects as a vector.
    fn reflected_in(self, p: Plane) -> Point {
        let n = p.normal();
        let x = self.weighted() - n * (2.0 * p.eval(self) / n.length_squared());
        Point {
            e032: x.x,
            e013: x.y,
            e021: x.z,
            e123: self.e123,
        }
    }
}

impl Reflect for Plane {
    /// The mirror image of a plane: normal and offset reflected so that `q'(x') = q(x)`.
    fn reflected_in(self, p: Plane) -> Plane {
        let (np, nq) = (p.normal(), self.normal());
        let k = 2.0 * np.dot(nq) / np.length_squared();
        let n = nq - np * k;
        Plane::new(n.x, n.y, n.z, self.e0 - p.e0 * k)
    }
}

impl Reflect for Line {
    /// With the reflection `x ↦ H x + t` (`H = I − 2nnᵀ/n·n`, `t = −2d n/n·n`), a line's
    /// direction becomes `H d` and its moment `−H m + t × H d` (since `det H = −1`).
    fn reflected_in(self, p: Plane) -> Line {
        let n = p.normal();
        let nn = n.length_squared();
        let hd = reflect_vector(self.direction(), n);
        let hm = reflect_vector(self.moment(), n);
        let t = n * (-2.0 * p.e0 / nn);
        Line::from_plucker(hd, t.cross(hd) - hm)
    }
}
