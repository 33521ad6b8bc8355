//! Convex polygons in 3D and their exact split by a plane (Sutherland–Hodgman; the crossing
//! points are the meets `(v_i ∨ v_{i+1}) ∧ π`, `docs/design.md`, "The core primitive").
//!
//! Every edge of a polygon carries the line it lies on, as two points in canonical order
//! ([`EdgeLine`]). An edge of the original triangle keeps the triangle's two original
//! vertices, however often it is cut, so that two triangles sharing an edge — and every
//! fragment of them — build the bit-identical cutting edge (`docs/design.md`, "Watertightness").
//! An edge made by a split carries its two crossing points, which the fragments on both sides
//! of the split share.

use glam::DVec3;
use pga::meet::segment_plane_crossing;
use pga::{Line, Plane, Sign};

/// The line an edge lies on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EdgeLine {
    /// Through two distinct points, kept in canonical (lexicographic) order: an original
    /// triangle edge, the same bits for both triangles that share it.
    Segment([DVec3; 2]),
    /// Where a BSP splitting plane meets the triangle's plane, kept as the two planes: the
    /// same bits for the fragments on both sides of the split, and well defined even when
    /// the planes are nearly parallel (their meet's direction is then mostly rounding).
    Meet {
        /// The plane of the original triangle.
        triangle: Plane,
        /// The splitting plane.
        split: Plane,
    },
}

impl EdgeLine {
    /// The line through `a` and `b`, whatever their order.
    #[must_use]
    pub fn new(a: DVec3, b: DVec3) -> Self {
        let key = |p: DVec3| (p.x, p.y, p.z);
        let (ka, kb) = (key(a), key(b));
        let less =
            ka.0.total_cmp(&kb.0)
                .then(ka.1.total_cmp(&kb.1))
                .then(ka.2.total_cmp(&kb.2))
                .is_lt();
        if less {
            Self::Segment([a, b])
        } else {
            Self::Segment([b, a])
        }
    }

    /// The line as a PGA bivector (directed from the first point to the second).
    #[must_use]
    pub fn line(&self) -> Line {
        match *self {
            EdgeLine::Segment([a, b]) => Line::through(a, b),
            // Oriented so that `(Λ ∨ eye)` has the normal `plane_normal_through(eye)`.
            EdgeLine::Meet { triangle, split } => pga::meet::meet_planes(split, triangle),
        }
    }

    /// The line's direction.
    #[must_use]
    pub fn direction(&self) -> DVec3 {
        match *self {
            EdgeLine::Segment([a, b]) => b - a,
            EdgeLine::Meet { .. } => self.line().direction(),
        }
    }

    /// The normal of the plane `Λ ∨ eye` through the line and the point `eye`: positive on
    /// the side a ray from `eye` passes when `(Λ ∨ eye) ∨ p > 0`. For a segment `[lo, hi]`
    /// it is `(lo − eye) × (hi − eye)`, computed relative to the eye for accuracy. For the
    /// meet of planes `T` and `S` it is the member of their pencil through the eye,
    /// `S(eye) T − T(eye) S`, whose sign on the triangle's plane is that of `S`: the same
    /// side test the BSP split made, with no cross product of nearly parallel normals.
    #[must_use]
    pub fn plane_normal_through(&self, eye: DVec3) -> DVec3 {
        match *self {
            EdgeLine::Segment([lo, hi]) => (lo - eye).cross(hi - eye),
            EdgeLine::Meet { triangle, split } => {
                triangle.normal() * split.eval_vec(eye) - split.normal() * triangle.eval_vec(eye)
            }
        }
    }
}

/// A convex polygon with the line of each edge: `edges[i]` runs from `verts[i]` to
/// `verts[i + 1]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Polygon {
    /// Vertices, in order.
    pub verts: Vec<DVec3>,
    /// The line of each edge.
    pub edges: Vec<EdgeLine>,
}

impl Polygon {
    /// A triangle whose edges lie on its own (original) lines.
    #[must_use]
    pub fn triangle(t: [DVec3; 3]) -> Self {
        Self {
            verts: t.to_vec(),
            edges: vec![
                EdgeLine::new(t[0], t[1]),
                EdgeLine::new(t[1], t[2]),
                EdgeLine::new(t[2], t[0]),
            ],
        }
    }

    /// Whether the polygon has no vertices (an empty part of a split).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.verts.is_empty()
    }
}

/// The parts of a convex polygon on each side of a plane.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Split {
    /// The part on the positive side (empty if none).
    pub front: Polygon,
    /// The part on the negative side (empty if none).
    pub back: Polygon,
}

/// Splits convex polygon `poly` given each vertex's exact side `signs[i]` and the plane's
/// floating-point values `values[i]` (used only to place crossing points). Vertices exactly
/// on the plane go to both parts; a part with fewer than three vertices is empty. The new
/// edge along the plane gets line `on_plane` (the meet of the polygon's plane and the
/// splitting plane), or, when that is `None`, the line through its two ends. A polygon
/// convex only up to rounding, whose signs no convex polygon could have, is clipped the same
/// way, edge by edge (see [`crate::window::split`]).
#[must_use]
pub fn split(poly: &Polygon, signs: &[Sign], values: &[f64], on_plane: Option<EdgeLine>) -> Split {
    Split {
        front: side(poly, signs, values, Sign::Positive, on_plane),
        back: side(poly, signs, values, Sign::Negative, on_plane),
    }
}

/// The part of `poly` on side `keep` (with the vertices on the plane), with edge lines:
/// pieces of input edges keep their line; the new edge along the plane gets the line through
/// its two ends.
fn side(
    poly: &Polygon,
    signs: &[Sign],
    values: &[f64],
    keep: Sign,
    on_plane: Option<EdgeLine>,
) -> Polygon {
    let other = keep.flip();
    let n = poly.verts.len();
    // Emitted vertices, and for each whether its outgoing edge is an input edge's piece.
    let mut verts = Vec::with_capacity(n + 1);
    let mut out_label: Vec<Option<EdgeLine>> = Vec::with_capacity(n + 1);
    for i in 0..n {
        let j = (i + 1) % n;
        let (sa, sb) = (signs[i], signs[j]);
        let label = poly.edges[i];
        if sa == keep {
            verts.push(poly.verts[i]);
            out_label.push(Some(label));
        } else if sa == Sign::Zero {
            verts.push(poly.verts[i]);
            out_label.push(if sb == other { None } else { Some(label) });
        }
        if (sa == keep && sb == other) || (sa == other && sb == keep) {
            verts.push(segment_plane_crossing(
                poly.verts[i],
                poly.verts[j],
                values[i],
                values[j],
            ));
            out_label.push(if sa == other { Some(label) } else { None });
        }
    }
    // Crossings that rounded onto a vertex repeat it: drop the zero-length edges.
    let (verts, out_label) = dedup_ring(verts, out_label);
    if verts.len() < 3 {
        return Polygon::default();
    }
    let m = verts.len();
    let edges = (0..m)
        .map(|k| {
            out_label[k]
                .or(on_plane)
                .unwrap_or_else(|| EdgeLine::new(verts[k], verts[(k + 1) % m]))
        })
        .collect();
    Polygon { verts, edges }
}

/// Removes repeated consecutive vertices of a closed ring (and a last vertex equal to the
/// first); the label of a removed zero-length edge's successor is kept.
pub fn dedup_ring<P: PartialEq + Copy, L: Copy>(verts: Vec<P>, labels: Vec<L>) -> (Vec<P>, Vec<L>) {
    let mut v: Vec<P> = Vec::with_capacity(verts.len());
    let mut l: Vec<L> = Vec::with_capacity(labels.len());
    for (p, lab) in verts.into_iter().zip(labels) {
        if v.last() == Some(&p) {
            *l.last_mut().expect("labels follow vertices") = lab;
        } else {
            v.push(p);
            l.push(lab);
        }
    }
    while v.len() > 1 && v.first() == v.last() {
        v.pop();
        l.pop();
    }
    (v, l)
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
