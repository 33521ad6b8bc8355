//! Windows: convex polygons on the image plane, and their exact split by a line.
//!
//! For a pinhole camera (thesis §2.3, the lens bundle with a single source point) every plane
//! through the eye meets the image plane in a line, and a ray through the image point `(u, v)`
//! passes on the positive side of a cutting edge Λ — `(Λ ∨ eye) ∨ p > 0`, thesis §2.2 — exactly
//! when `a u + b v + c > 0` for that line. So a point bundle from the eye is its window: a
//! convex polygon in film coordinates, cut by lines. Which side a vertex lies on is decided
//! by the exact sign of `a u + b v + c` for the stored doubles; a side with no vertex strictly
//! inside is empty, exactly (docs/design.md: "pieces of zero area are empty and dropped").

use glam::DVec2;
use pga::predicates::line_side;
use pga::Sign;

/// The line `a u + b v + c = 0` in film coordinates; positive side `a u + b v + c > 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Line2 {
    /// Coefficient of `u`.
    pub a: f64,
    /// Coefficient of `v`.
    pub b: f64,
    /// Constant.
    pub c: f64,
}

impl Line2 {
    /// The value at `p` (floating point; for placing crossings only).
    #[inline]
    #[must_use]
    pub fn eval(&self, p: DVec2) -> f64 {
        self.a * p.x + self.b * p.y + self.c
    }

    /// The exact side of `p`.
    #[inline]
    #[must_use]
    pub fn side(&self, p: DVec2) -> Sign {
        line_side(self.a, self.b, self.c, p.x, p.y)
    }

    /// The same line with the other side positive (exact: negation does not round).
    #[inline]
    #[must_use]
    pub fn flipped(self) -> Self {
        Self {
            a: -self.a,
            b: -self.b,
            c: -self.c,
        }
    }
}

/// A convex window with, for each edge, the id of the cut that made it (`edges[i]` runs from
/// `verts[i]` to `verts[i + 1]`); [`BORDER`] for the tile's own border.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Window {
    /// Vertices, counter-clockwise in film coordinates.
    pub verts: Vec<DVec2>,
    /// The cut each edge lies on.
    pub edges: Vec<u32>,
}

/// The id of a window edge that lies on the tile's border rather than a cutting edge.
pub const BORDER: u32 = u32::MAX;

impl Window {
    /// An axis-aligned rectangle, all edges on the border.
    #[must_use]
    pub fn rect(u0: f64, v0: f64, u1: f64, v1: f64) -> Self {
        Self {
            verts: rect(u0, v0, u1, v1),
            edges: vec![BORDER; 4],
        }
    }

    /// Whether the window holds no ray.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.verts.is_empty()
    }
}

/// Splits convex window `w` by `line` (whose cut id is `id`) into the part on the positive
/// side and the part on the negative side; a part is empty (no vertices) when no vertex lies
/// strictly on its side. Crossing points are placed from the lexicographically smaller end of
/// the edge, so the same segment cut by the same line, or by its flipped twin, always gives
/// the same point and neighbouring pieces share their vertices.
///
/// A window whose vertices came from earlier splits is convex only up to their rounding:
/// where many cut lines meet (the apex of a fan of needles), its vertices form a cluster a
/// few ulps wide, and a line through the cluster can give a sign pattern that no convex
/// polygon has (`+ − + −` around it). Such a window is clipped the same way, edge by edge
/// (Sutherland–Hodgman), so each part is exactly the window's part on its side, with at most
/// a zero-area spur along the line. (Giving the whole window to one side instead lost the
/// part on the other — the dark wedge of `sliver_pyramid`, docs/reliability.md.)
#[must_use]
pub fn split(w: &Window, line: &Line2, id: u32) -> (Window, Window) {
    let signs: Vec<Sign> = w.verts.iter().map(|&p| line.side(p)).collect();
    let has_pos = signs.contains(&Sign::Positive);
    let has_neg = signs.contains(&Sign::Negative);
    if !has_neg {
        // Every vertex on the line: a window of no area (empty), unless the line itself is
        // degenerate (`a = b = 0`, a plane through the eye with no direction), which splits
        // nothing: the window stays whole, on the positive side (found by fuzzing).
        let keep = has_pos || (line.a == 0.0 && line.b == 0.0 && !w.verts.is_empty());
        return (
            if keep { w.clone() } else { Window::default() },
            Window::default(),
        );
    }
    if !has_pos {
        return (Window::default(), w.clone());
    }
    (
        side(w, &signs, line, id, Sign::Positive),
        side(w, &signs, line, id, Sign::Negative),
    )
}

fn side(w: &Window, signs: &[Sign], line: &Line2, id: u32, keep: Sign) -> Window {
    let other = keep.flip();
    let n = w.verts.len();
    let mut out = Window {
        verts: Vec::with_capacity(n + 1),
        edges: Vec::with_capacity(n + 1),
    };
    for i in 0..n {
        let j = (i + 1) % n;
        let (a, b, sa, sb) = (w.verts[i], w.verts[j], signs[i], signs[j]);
        if sa == keep {
            out.verts.push(a);
            out.edges.push(w.edges[i]);
        } else if sa == Sign::Zero {
            out.verts.push(a);
            out.edges.push(if sb == other { id } else { w.edges[i] });
        }
        if (sa == keep && sb == other) || (sa == other && sb == keep) {
            let (fa, fb) = (line.eval(a), line.eval(b));
            let x = if (a.x, a.y) < (b.x, b.y) {
                lerp(a, b, fa, fb)
            } else {
                lerp(b, a, fb, fa)
            };
            out.verts.push(x);
            out.edges.push(if sa == other { w.edges[i] } else { id });
        }
    }
    let (verts, edges) = crate::polygon::dedup_ring(out.verts, out.edges);
    if verts.len() < 3 {
        return Window::default();
    }
    Window { verts, edges }
}

#[inline]
fn lerp(p: DVec2, q: DVec2, fp: f64, fq: f64) -> DVec2 {
    // The exact signs differ, but the rounded values may not; keep the point on the segment.
    let t = fp / (fp - fq);
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.5
    };
    p + (q - p) * t
}

/// The signed area of a polygon (positive counter-clockwise in `(u, v)`).
#[must_use]
pub fn signed_area(poly: &[DVec2]) -> f64 {
    let n = poly.len();
    let mut s = 0.0;
    for i in 0..n {
        let (p, q) = (poly[i], poly[(i + 1) % n]);
        s += p.x * q.y - q.x * p.y;
    }
    0.5 * s
}

/// The centroid of a polygon of non-zero area.
#[must_use]
pub fn centroid(poly: &[DVec2]) -> DVec2 {
    let n = poly.len();
    let o = poly[0];
    let (mut c, mut a2) = (DVec2::ZERO, 0.0);
    for i in 1..n.saturating_sub(1) {
        let (p, q) = (poly[i] - o, poly[i + 1] - o);
        let cross = p.x * q.y - q.x * p.y;
        c += (p + q) * cross;
        a2 += cross;
    }
    if a2 == 0.0 {
        return poly.iter().copied().sum::<DVec2>() / n as f64;
    }
    o + c / (3.0 * a2)
}

/// The convex hull of `points`, counter-clockwise (Andrew's monotone chain); collinear points
/// are left out.
#[must_use]
pub fn convex_hull(points: &[DVec2]) -> Vec<DVec2> {
    let mut p: Vec<DVec2> = points.to_vec();
    p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(p.len() + 1);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    hull
}

/// An axis-aligned rectangle as a counter-clockwise polygon in `(u, v)`.
#[must_use]
pub fn rect(u0: f64, v0: f64, u1: f64, v1: f64) -> Vec<DVec2> {
    vec![
        DVec2::new(u0, v0),
        DVec2::new(u1, v0),
        DVec2::new(u1, v1),
        DVec2::new(u0, v1),
    ]
}
