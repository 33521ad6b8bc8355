//! Exact signs for decisions of topology.
//!
//! Which side of a cutting edge a ray passes (thesis §2.2, §2.5), which side of a splitting
//! plane a triangle lies on (§4, the BSP tree), whether a piece of a bundle is empty: these are
//! signs, and a wrong sign breaks watertightness. They are computed exactly here.
//!
//! * [`orient3d`] and [`orient2d`]: Shewchuk's adaptive predicates (the `robust` crate).
//! * [`cutting_edge_side`]: the sign of `(Λ ∨ p1) ∨ p2` for the edge `Λ = a ∨ b`, which is the
//!   orientation of the four points `a, b, p1, p2`.
//! * [`plane_side`]: the exact sign of `a x + b y + c z + d` for a plane given by its
//!   coefficients, by error-free transformations (products split with a fused multiply-add,
//!   summed as a non-overlapping expansion).

use glam::DVec3;

use crate::Plane;

/// The sign of an exactly evaluated expression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Sign {
    /// Strictly below zero.
    Negative,
    /// Exactly zero: a degenerate configuration.
    Zero,
    /// Strictly above zero.
    Positive,
}

impl Sign {
    /// The sign of `v`, with `NaN` taken as zero.
    #[inline]
    #[must_use]
    pub fn of(v: f64) -> Sign {
        if v > 0.0 {
            Sign::Positive
        } else if v < 0.0 {
            Sign::Negative
        } else {
            Sign::Zero
        }
    }

    /// The opposite sign.
    #[inline]
    #[must_use]
    pub fn flip(self) -> Sign {
        match self {
            Sign::Negative => Sign::Positive,
            Sign::Zero => Sign::Zero,
            Sign::Positive => Sign::Negative,
        }
    }

    /// `+1`, `0` or `-1`.
    #[inline]
    #[must_use]
    pub fn as_i32(self) -> i32 {
        match self {
            Sign::Negative => -1,
            Sign::Zero => 0,
            Sign::Positive => 1,
        }
    }
}

#[inline]
fn coord3(p: DVec3) -> robust::Coord3D<f64> {
    robust::Coord3D {
        x: p.x,
        y: p.y,
        z: p.z,
    }
}

/// The exact sign of `det[b − a, c − a, d − a] = ((b − a) × (c − a)) · (d − a)`: positive when
/// `d` lies on the positive side of the plane through `a, b, c` (see [`Plane::from_points`]).
#[inline]
#[must_use]
pub fn orient3d(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> Sign {
    // robust's orient3d is positive when d lies below the plane in which a, b, c appear
    // counter-clockwise seen from above, the opposite of our convention.
    Sign::of(robust::orient3d(coord3(a), coord3(b), coord3(c), coord3(d))).flip()
}

/// The exact sign of `(b − a) × (c − a)` in the plane: positive when `a, b, c` turn
/// counter-clockwise.
#[inline]
#[must_use]
pub fn orient2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> Sign {
    let p = |v: [f64; 2]| robust::Coord { x: v[0], y: v[1] };
    Sign::of(robust::orient2d(p(a), p(b), p(c)))
}

/// The exact sign of the thesis's cutting-edge test `(Λ ∨ p1) ∨ p2` for the edge
/// `Λ = a ∨ b`: positive when the ray from `p1` through `p2` passes on the positive side of Λ.
/// It equals `orient3d(a, b, p1, p2)`.
#[inline]
#[must_use]
pub fn cutting_edge_side(a: DVec3, b: DVec3, p1: DVec3, p2: DVec3) -> Sign {
    orient3d(a, b, p1, p2)
}

/// `a * b` as an exact unevaluated sum `hi + lo` (needs a fused multiply-add).
#[inline]
fn two_product(a: f64, b: f64) -> (f64, f64) {
    let hi = a * b;
    (hi, a.mul_add(b, -hi))
}

/// `a + b` as an exact unevaluated sum `hi + lo` (Knuth's branch-free two-sum).
#[inline]
fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    let err = (a - (s - bb)) + (b - bb);
    (s, err)
}

/// The exact sign of a sum of floating-point terms, each term an exact product split in two.
/// Shewchuk's `grow_expansion` keeps the running sum as a non-overlapping expansion whose
/// most significant non-zero component carries the sign.
fn exact_sum_sign(terms: &[f64]) -> Sign {
    let mut expansion = [0.0f64; 16];
    let mut len = 0usize;
    for &t in terms {
        let mut q = t;
        for e in expansion.iter_mut().take(len) {
            let (s, h) = two_sum(q, *e);
            *e = h;
            q = s;
        }
        expansion[len] = q;
        len += 1;
    }
    expansion[..len]
        .iter()
        .rev()
        .find(|&&c| c != 0.0)
        .map_or(Sign::Zero, |&c| Sign::of(c))
}

/// The exact sign of `a x + b y + c z + d` at point `p` for the plane's stored coefficients:
/// on which side of `plane` the point lies.
#[must_use]
pub fn plane_side(plane: Plane, p: DVec3) -> Sign {
    let n = plane.normal();
    let v = plane.eval_vec(p);
    let magnitude = (n.x * p.x).abs() + (n.y * p.y).abs() + (n.z * p.z).abs() + plane.e0.abs();
    // Four products summed in order: error below 4 ulps of the magnitude (Higham, γ₄).
    if v.abs() > magnitude * (8.0 * f64::EPSILON) || !v.is_finite() {
        return Sign::of(v);
    }
    let (x0, x1) = two_product(n.x, p.x);
    let (y0, y1) = two_product(n.y, p.y);
    let (z0, z1) = two_product(n.z, p.z);
    exact_sum_sign(&[x1, y1, z1, x0, y0, z0, plane.e0])
}

/// The exact sign of `a x + b y + c` for the stored coefficients: on which side of the line
/// `(a, b, c)` of the plane the point `(x, y)` lies.
#[inline]
#[must_use]
pub fn line_side(a: f64, b: f64, c: f64, x: f64, y: f64) -> Sign {
    let v = a * x + b * y + c;
    let magnitude = (a * x).abs() + (b * y).abs() + c.abs();
    // Three terms summed in order: error below 3 ulps of the magnitude (Higham, γ₃).
    if v.abs() > magnitude * (8.0 * f64::EPSILON) || !v.is_finite() {
        return Sign::of(v);
    }
    let (x0, x1) = two_product(a, x);
    let (y0, y1) = two_product(b, y);
    exact_sum_sign(&[x1, y1, x0, y0, c])
}

/// The exact sign of the dot product `u · v` of two vectors.
#[must_use]
pub fn dot_sign(u: DVec3, v: DVec3) -> Sign {
    let d = u.dot(v);
    let magnitude = (u.x * v.x).abs() + (u.y * v.y).abs() + (u.z * v.z).abs();
    if d.abs() > magnitude * (8.0 * f64::EPSILON) || !d.is_finite() {
        return Sign::of(d);
    }
    let (x0, x1) = two_product(u.x, v.x);
    let (y0, y1) = two_product(u.y, v.y);
    let (z0, z1) = two_product(u.z, v.z);
    exact_sum_sign(&[x1, y1, z1, x0, y0, z0])
}
