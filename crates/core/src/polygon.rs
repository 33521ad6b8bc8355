//! Convex polygons in 3D and their exact split by a plane (Sutherland–Hodgman; the crossing
//! points are the meets `(v_i ∨ v_{i+1}) ∧ π`, `DESIGN.md`, "The core primitive").

use glam::DVec3;
use pga::meet::segment_plane_crossing;
use pga::Sign;

/// The parts of a convex polygon on each side of a plane.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Split {
    /// The part on the positive side (empty if none).
    pub front: Vec<DVec3>,
    /// The part on the negative side (empty if none).
    pub back: Vec<DVec3>,
}

/// Splits convex polygon `poly` given each vertex's exact side `signs[i]` and the plane's
/// floating-point values `values[i]` (used only to place crossing points). Vertices exactly
/// on the plane go to both parts; a part with fewer than three vertices is empty.
#[must_use]
pub fn split(poly: &[DVec3], signs: &[Sign], values: &[f64]) -> Split {
    let mut out = Split::default();
    let n = poly.len();
    for i in 0..n {
        let j = (i + 1) % n;
        let (a, sa, fa) = (poly[i], signs[i], values[i]);
        let (b, sb) = (poly[j], signs[j]);
        match sa {
            Sign::Positive => out.front.push(a),
            Sign::Negative => out.back.push(a),
            Sign::Zero => {
                out.front.push(a);
                out.back.push(a);
            }
        }
        if (sa == Sign::Positive && sb == Sign::Negative)
            || (sa == Sign::Negative && sb == Sign::Positive)
        {
            let x = segment_plane_crossing(a, b, fa, values[j]);
            out.front.push(x);
            out.back.push(x);
        }
    }
    if out.front.len() < 3 {
        out.front.clear();
    }
    if out.back.len() < 3 {
        out.back.clear();
    }
    out
}

/// The area of a planar convex polygon.
#[must_use]
pub fn area(poly: &[DVec3]) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    let mut n = DVec3::ZERO;
    for i in 1..poly.len() - 1 {
        n += (poly[i] - poly[0]).cross(poly[i + 1] - poly[0]);
    }
    0.5 * n.length()
}
