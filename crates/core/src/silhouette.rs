//! What a set of occluders leaves of a light's window, from the edges that shape it (thesis
//! §2.5, cutting edges; docs/design.md, "Cost follows silhouettes, not triangles").
//!
//! Seen from a shading point, every occluder triangle projects to a triangle on the light
//! bundle's gnomonic plane. A point `p` of the window is hidden when some projection covers
//! it: its **depth** `D(p)` — how many occluders cover it — is not zero. Written over the
//! triangles' edges, `D(p) = Σ_e c_e · w_e(p)`, where an edge's coefficient `c_e` sums, over
//! the occluders that have it, `±1` for the side of the edge the occluder lies on (which way
//! it runs the edge, times which way the occluder faces the point). Between two occluders
//! facing the same way an edge cancels (`c_e = 0`): what is left are the **silhouette
//! edges** (a face turned towards the point meets one turned away), open boundary edges,
//! and the edges of the set's own border. Crossing an edge changes `D` by its coefficient,
//! so `D` is constant between the edges that did not cancel, and their number — about the
//! outline's, not the triangles' — is what the subtraction costs.
//!
//! The window is cut into vertical slabs at every x where the picture changes (the window's
//! corners, the edges' ends inside it, their crossings with each other and with the
//! window's border). Inside a slab no two edges cross, so the edges crossing it are ordered
//! bottom to top, and the slab falls into trapezoids between consecutive ones. `D` just
//! above the window's bottom is the signed count of the edges below it (a vertical
//! ray-crossing count: far below every occluder `D = 0`), and it changes by `c_e` across
//! each edge going up. The trapezoids where `D = 0` are the visible part, exactly (in
//! floating point: crossings and ends are rounded, and trapezoids narrower than the sliver
//! area are dropped). Nothing here depends on the mesh being closed or manifold: an edge
//! that does not cancel is kept, so T-junctions and cracks cost edges, never light.

use glam::DVec2;

/// An occluder's edge on the gnomonic plane, from `p` to `q`, with its coefficient: crossing
/// it from its right to its left (seen along `p → q`) adds `c` to the depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Edge {
    /// First end.
    pub p: DVec2,
    /// Second end.
    pub q: DVec2,
    /// The depth's change across it, right to left.
    pub c: i32,
}

/// An occluder projected on the gnomonic plane: its corners and their vertex ids (equal ids:
/// the same welded vertex; an edge between two ids is shared with every occluder that has
/// both).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// Projected corners.
    pub p: [DVec2; 3],
    /// Vertex ids of the corners.
    pub ids: [u64; 3],
    /// Its orientation on the plane, by exact predicate where it was projected: `1` when the
    /// projected corners run counter-clockwise, `-1` clockwise, `0` edge-on (it hides
    /// nothing).
    pub o: i32,
}

/// The edges of `faces` that do not cancel, each once, in a fixed order (by vertex ids).
#[must_use]
pub fn uncancelled(faces: &[Face]) -> Vec<Edge> {
    uncancelled_with(faces, Vec::new())
}

/// An edge already summed over some occluders: lower vertex id, higher vertex id, its
/// coefficient along lower → higher, and the two ends' projections.
pub type Run = (u64, u64, i32, DVec2, DVec2);

/// [`uncancelled`] over `faces` and the edges `runs` summed before (over occluders whose
/// edges are known for a whole area bundle, [`crate::light_bundle::SharedEdges`]).
#[must_use]
pub fn uncancelled_with(faces: &[Face], mut runs: Vec<Run>) -> Vec<Edge> {
    runs.reserve(faces.len() * 3);
    for f in faces {
        // A projected triangle counter-clockwise covers with winding +1 inside.
        push_runs(f.ids, f.p, f.o.signum(), &mut runs);
    }
    sum_runs(runs)
        .into_iter()
        .filter(|r| r.3 != r.4)
        .map(|(_, _, c, p, q)| Edge { p, q, c })
        .collect()
}

/// Adds the three edges of a face with corner ids `ids` and points `p`, oriented `o` (±1;
/// 0 adds nothing), to `runs` as (lower id, higher id, coefficient along lower → higher,
/// lower's point, higher's point).
pub fn push_runs<P: Copy>(ids: [u64; 3], p: [P; 3], o: i32, runs: &mut Vec<(u64, u64, i32, P, P)>) {
    if o == 0 {
        return;
    }
    for i in 0..3 {
        let j = (i + 1) % 3;
        if ids[i] < ids[j] {
            runs.push((ids[i], ids[j], o, p[i], p[j]));
        } else {
            runs.push((ids[j], ids[i], -o, p[j], p[i]));
        }
    }
}

/// The edges of `runs` summed by their ids, those whose coefficients do not cancel, in order
/// of their ids.
#[must_use]
pub fn sum_runs<P: Copy>(mut runs: Vec<(u64, u64, i32, P, P)>) -> Vec<(u64, u64, i32, P, P)> {
    runs.sort_unstable_by_key(|r| (r.0, r.1));
    let mut out = Vec::new();
    let mut k = 0;
    while k < runs.len() {
        let (lo, hi, _, p, q) = runs[k];
        let mut c = 0;
        while k < runs.len() && runs[k].0 == lo && runs[k].1 == hi {
            c += runs[k].2;
            k += 1;
        }
        if c != 0 {
            out.push((lo, hi, c, p, q));
        }
    }
    out
}

/// The parts of the convex counter-clockwise polygon `window` where the depth of `edges` is
/// zero, as convex polygons (trapezoids) of at least `sliver` area.
#[must_use]
pub fn uncovered(window: &[DVec2], edges: &[Edge], sliver: f64) -> Vec<Vec<DVec2>> {
    if window.len() < 3 {
        return Vec::new();
    }
    if edges.is_empty() {
        return vec![window.to_vec()];
    }
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for &p in window {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let (xlo, xhi) = (lo.x, hi.x);
    // Only edges over the window's x-range and not wholly above it can cross it or lie below
    // a point of it (the depth is counted along vertical rays down).
    let edges: Vec<Edge> = edges
        .iter()
        .filter(|e| e.p.x.max(e.q.x) >= xlo && e.p.x.min(e.q.x) <= xhi && e.p.y.min(e.q.y) <= hi.y)
        .copied()
        .collect();
    let edges = &edges[..];
    // Slab boundaries: the window's corners, and the edges' ends, crossings with the
    // border and with each other, inside the window.
    let mut xs: Vec<f64> = window.iter().map(|p| p.x).collect();
    let mut inside: Vec<(DVec2, DVec2)> = Vec::new();
    for e in edges {
        if e.p.y.max(e.q.y) < lo.y {
            continue;
        }
        if let Some((a, b)) = clip(window, e.p, e.q) {
            xs.push(a.x);
            xs.push(b.x);
            inside.push((a, b));
        }
    }
    if inside.is_empty() {
        // No edge inside: the window is wholly hidden or wholly visible; the depth at its
        // centre says which.
        let c = window.iter().copied().sum::<DVec2>() / window.len() as f64;
        let (lo, _) = span(window, c.x);
        let d = depth_below(edges, c.x, lo);
        return if d == 0 {
            vec![window.to_vec()]
        } else {
            Vec::new()
        };
    }
    inside.sort_by(|a, b| a.0.x.min(a.1.x).total_cmp(&b.0.x.min(b.1.x)));
    for i in 0..inside.len() {
        let (a, b) = inside[i];
        let hi_i = a.x.max(b.x);
        for &(c, d) in &inside[i + 1..] {
            if c.x.min(d.x) > hi_i {
                break;
            }
            if let Some(x) = crossing(a, b, c, d) {
                xs.push(x);
            }
        }
    }
    xs.retain(|&x| x >= xlo && x <= xhi);
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let chains = Chains::new(window);
    let mut out = Vec::new();
    let mut active: Vec<(f64, usize)> = Vec::new();
    // The edges by their left end; those spanning the current slab's middle, as it moves
    // right.
    let mut order: Vec<usize> = (0..edges.len()).collect();
    let left = |e: &Edge| e.p.x.min(e.q.x);
    let right = |e: &Edge| e.p.x.max(e.q.x);
    order.sort_by(|&a, &b| left(&edges[a]).total_cmp(&left(&edges[b])));
    let mut next = 0;
    let mut spanning: Vec<usize> = Vec::new();
    for s in xs.windows(2) {
        let (x0, x1) = (s[0], s[1]);
        if x1 <= x0 {
            continue;
        }
        let xm = 0.5 * (x0 + x1);
        while next < order.len() && left(&edges[order[next]]) <= xm {
            spanning.push(order[next]);
            next += 1;
        }
        spanning.retain(|&k| right(&edges[k]) > xm);
        let (lo, hi) = chains.span(xm);
        if hi <= lo {
            continue;
        }
        let mut d = 0;
        active.clear();
        for &k in &spanning {
            let e = &edges[k];
            let Some(y) = at(e, xm) else { continue };
            if y < lo {
                d += e.c * dir(e);
            } else if y <= hi {
                active.push((y, k));
            }
        }
        active.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (b0, t0) = chains.span(x0);
        let (b1, t1) = chains.span(x1);
        // The curves bounding the trapezoids, at both ends of the slab, clamped into the
        // window and kept in order.
        let mut prev = (b0, b1);
        let emit = |lower: (f64, f64), upper: (f64, f64), out: &mut Vec<Vec<DVec2>>| {
            let poly = dedup(vec![
                DVec2::new(x0, lower.0),
                DVec2::new(x1, lower.1),
                DVec2::new(x1, upper.1),
                DVec2::new(x0, upper.0),
            ]);
            if poly.len() >= 3 && crate::window::signed_area(&poly).abs() >= sliver {
                out.push(poly);
            }
        };
        for &(_, k) in &active {
            let e = &edges[k];
            let y0 = line_at(e, x0).min(t0).max(b0).max(prev.0);
            let y1 = line_at(e, x1).min(t1).max(b1).max(prev.1);
            if d == 0 {
                emit(prev, (y0, y1), &mut out);
            }
            d += e.c * dir(e);
            prev = (y0, y1);
        }
        if d == 0 {
            emit(prev, (t0.max(prev.0), t1.max(prev.1)), &mut out);
        }
    }
    out
}

/// +1 where an edge runs left to right (its left side is up), −1 right to left.
fn dir(e: &Edge) -> i32 {
    if e.q.x > e.p.x {
        1
    } else {
        -1
    }
}

/// The edge's height at `x`, where it spans `x` (half-open in x, so that a chain of edges
/// through one x counts once).
fn at(e: &Edge, x: f64) -> Option<f64> {
    let (l, r) = if e.p.x < e.q.x {
        (e.p, e.q)
    } else {
        (e.q, e.p)
    };
    if !(l.x <= x && x < r.x) {
        return None;
    }
    Some(line_at(e, x))
}

/// The height of the edge's line at `x`, interpolated from its nearer end.
fn line_at(e: &Edge, x: f64) -> f64 {
    let (l, r) = if e.p.x < e.q.x {
        (e.p, e.q)
    } else {
        (e.q, e.p)
    };
    let dx = r.x - l.x;
    if dx <= 0.0 {
        return l.y.min(r.y);
    }
    if x - l.x <= r.x - x {
        l.y + (r.y - l.y) * ((x - l.x) / dx)
    } else {
        r.y - (r.y - l.y) * ((r.x - x) / dx)
    }
}

/// The signed count of `edges` crossing the vertical ray down from `(x, y)`.
fn depth_below(edges: &[Edge], x: f64, y: f64) -> i32 {
    edges
        .iter()
        .filter_map(|e| at(e, x).filter(|&h| h < y).map(|_| e.c * dir(e)))
        .sum()
}

/// A convex window as its lower and upper chains, each by increasing x, for [`span`]'s
/// extent in O(log n).
struct Chains {
    lower: Vec<DVec2>,
    upper: Vec<DVec2>,
}

impl Chains {
    /// The chains of the convex counter-clockwise polygon `window` (at least 3 corners).
    fn new(window: &[DVec2]) -> Self {
        let n = window.len();
        let key = |i: usize, hi: bool| {
            let p = window[i];
            (p.x, if hi { p.y } else { -p.y })
        };
        // The lowest of the leftmost corners and the highest of the rightmost: the lower
        // chain runs between them counter-clockwise, the upper one back.
        let left = (0..n)
            .min_by(|&a, &b| {
                key(a, false)
                    .partial_cmp(&key(b, false))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .unwrap_or(0);
        let right = (0..n)
            .max_by(|&a, &b| {
                key(a, true)
                    .partial_cmp(&key(b, true))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .unwrap_or(0);
        let mut lower = vec![window[left]];
        let mut i = left;
        while i != right {
            i = (i + 1) % n;
            lower.push(window[i]);
        }
        let mut upper = vec![window[right]];
        while i != left {
            i = (i + 1) % n;
            upper.push(window[i]);
        }
        upper.reverse();
        Self { lower, upper }
    }

    /// The window's extent in y along the vertical line at `x`: what [`span`] gives, from the
    /// chains' edges that hold `x` only.
    fn span(&self, x: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for chain in [&self.lower, &self.upper] {
            let mut k = chain.partition_point(|v| v.x < x).saturating_sub(1);
            while k + 1 < chain.len() && chain[k].x <= x {
                let (l, r) = (chain[k], chain[k + 1]);
                if x <= r.x {
                    if r.x > l.x {
                        let y = l.y + (r.y - l.y) * ((x - l.x) / (r.x - l.x));
                        lo = lo.min(y);
                        hi = hi.max(y);
                    } else {
                        lo = lo.min(l.y.min(r.y));
                        hi = hi.max(l.y.max(r.y));
                    }
                }
                k += 1;
            }
        }
        (lo, hi)
    }
}

/// The window's extent in y along the vertical line at `x`.
fn span(window: &[DVec2], x: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..window.len() {
        let (a, b) = (window[i], window[(i + 1) % window.len()]);
        let (l, r) = if a.x <= b.x { (a, b) } else { (b, a) };
        if x < l.x || x > r.x {
            continue;
        }
        let y = if r.x > l.x {
            l.y + (r.y - l.y) * ((x - l.x) / (r.x - l.x))
        } else {
            lo = lo.min(l.y.min(r.y));
            hi = hi.max(l.y.max(r.y));
            continue;
        };
        lo = lo.min(y);
        hi = hi.max(y);
    }
    (lo, hi)
}

/// The part of segment `p → q` inside the convex counter-clockwise polygon `window`.
fn clip(window: &[DVec2], p: DVec2, q: DVec2) -> Option<(DVec2, DVec2)> {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    let d = q - p;
    for i in 0..window.len() {
        let (a, b) = (window[i], window[(i + 1) % window.len()]);
        // Inside: to the left of a → b.
        let n = DVec2::new(a.y - b.y, b.x - a.x);
        let num = n.dot(p - a);
        let den = n.dot(d);
        if den == 0.0 {
            if num < 0.0 {
                return None;
            }
            continue;
        }
        let t = -num / den;
        if den > 0.0 {
            t0 = t0.max(t);
        } else {
            t1 = t1.min(t);
        }
        if t0 >= t1 {
            return None;
        }
    }
    Some((p + d * t0, p + d * t1))
}

/// The x where segments `a → b` and `c → d` cross, if they do (not at a shared end).
fn crossing(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> Option<f64> {
    let r = b - a;
    let s = d - c;
    let den = r.perp_dot(s);
    if den == 0.0 {
        return None;
    }
    let t = (c - a).perp_dot(s) / den;
    let u = (c - a).perp_dot(r) / den;
    if t > 0.0 && t < 1.0 && u > 0.0 && u < 1.0 {
        Some(a.x + r.x * t)
    } else {
        None
    }
}

fn dedup(mut poly: Vec<DVec2>) -> Vec<DVec2> {
    poly.dedup();
    while poly.len() > 1 && poly.first() == poly.last() {
        poly.pop();
    }
    poly
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::window::{rect, signed_area};

    fn area(parts: &[Vec<DVec2>]) -> f64 {
        parts.iter().map(|p| signed_area(p).abs()).sum()
    }

    fn face(p: [DVec2; 3], ids: [u64; 3]) -> Face {
        let o = (p[1] - p[0]).perp_dot(p[2] - p[0]);
        Face {
            p,
            ids,
            o: if o > 0.0 { 1 } else { -1 },
        }
    }

    /// A square cut into two triangles hides exactly the square: the diagonal cancels, and
    /// what is left of a larger window is its area minus the square's.
    #[test]
    fn a_shared_edge_cancels() {
        let (a, b, c, d) = (
            DVec2::new(-0.5, -0.5),
            DVec2::new(0.5, -0.5),
            DVec2::new(0.5, 0.5),
            DVec2::new(-0.5, 0.5),
        );
        let faces = [face([a, b, c], [0, 1, 2]), face([a, c, d], [0, 2, 3])];
        let edges = uncancelled(&faces);
        assert_eq!(edges.len(), 4);
        let left = uncovered(&rect(-1.0, -1.0, 1.0, 1.0), &edges, 0.0);
        assert!((area(&left) - 3.0).abs() < 1e-12, "{}", area(&left));
        // The same square as a soup (no shared ids): the diagonal stays, the result too.
        let soup = [face([a, b, c], [0, 1, 2]), face([a, c, d], [3, 4, 5])];
        let left = uncovered(&rect(-1.0, -1.0, 1.0, 1.0), &uncancelled(&soup), 0.0);
        assert!((area(&left) - 3.0).abs() < 1e-12);
        // Clockwise (the other side of the faces) hides the same.
        let back = [face([a, c, b], [0, 2, 1]), face([a, d, c], [0, 3, 2])];
        let left = uncovered(&rect(-1.0, -1.0, 1.0, 1.0), &uncancelled(&back), 0.0);
        assert!((area(&left) - 3.0).abs() < 1e-12);
    }

    /// Overlapping occluders hide their union; one covering the window hides it all; one
    /// outside hides nothing.
    #[test]
    fn overlaps_hide_their_union() {
        let w = rect(0.0, 0.0, 4.0, 4.0);
        let t1 = face(
            [
                DVec2::new(1.0, 1.0),
                DVec2::new(3.0, 1.0),
                DVec2::new(1.0, 3.0),
            ],
            [0, 1, 2],
        );
        let t2 = face(
            [
                DVec2::new(2.0, 0.5),
                DVec2::new(2.0, 3.5),
                DVec2::new(0.5, 2.0),
            ],
            [3, 4, 5],
        );
        let left = uncovered(&w, &uncancelled(&[t1, t2]), 0.0);
        // Union by inclusion–exclusion, from a fine sampling of the window.
        let n = 800;
        let mut hidden = 0;
        let inside = |f: &Face, p: DVec2| {
            let s: Vec<f64> = (0..3)
                .map(|k| (f.p[(k + 1) % 3] - f.p[k]).perp_dot(p - f.p[k]))
                .collect();
            s.iter().all(|&v| v > 0.0) || s.iter().all(|&v| v < 0.0)
        };
        for i in 0..n {
            for j in 0..n {
                let p = DVec2::new(
                    (i as f64 + 0.5) * 4.0 / n as f64,
                    (j as f64 + 0.5) * 4.0 / n as f64,
                );
                if inside(&t1, p) || inside(&t2, p) {
                    hidden += 1;
                }
            }
        }
        let union = 16.0 * hidden as f64 / (n * n) as f64;
        assert!(
            (16.0 - area(&left) - union).abs() < 2e-2,
            "{} vs {union}",
            16.0 - area(&left)
        );
        let big = face(
            [
                DVec2::new(-10.0, -10.0),
                DVec2::new(30.0, -10.0),
                DVec2::new(-10.0, 30.0),
            ],
            [6, 7, 8],
        );
        assert!(uncovered(&w, &uncancelled(&[big]), 0.0).is_empty());
        let away = face(
            [
                DVec2::new(10.0, 10.0),
                DVec2::new(11.0, 10.0),
                DVec2::new(10.0, 11.0),
            ],
            [9, 10, 11],
        );
        assert!((area(&uncovered(&w, &uncancelled(&[away]), 0.0)) - 16.0).abs() < 1e-12);
    }

    /// The chains give the window's extent exactly as the edge-by-edge scan does, at corners,
    /// on vertical sides and between.
    #[test]
    fn chains_span_as_the_window_does() {
        let mut windows = vec![rect(-1.0, -0.5, 2.0, 1.5)];
        for n in [3usize, 5, 17, 32] {
            let w: Vec<DVec2> = (0..n)
                .map(|k| {
                    let t = 0.3 + std::f64::consts::TAU * k as f64 / n as f64;
                    DVec2::new(0.7 * t.cos() + 0.1, 0.4 * t.sin() - 0.2)
                })
                .collect();
            windows.push(w);
        }
        for w in &windows {
            let c = Chains::new(w);
            let xs: Vec<f64> = w
                .iter()
                .map(|p| p.x)
                .chain((0..=50).map(|k| -1.2 + 3.4 * f64::from(k) / 50.0))
                .collect();
            for x in xs {
                let (a, b) = (c.span(x), span(w, x));
                assert!(a == b || (a.0 > a.1 && b.0 > b.1), "at {x}: {a:?} vs {b:?}");
            }
        }
    }

    /// A fan of 200 thin triangles around a point, sharing its spokes, hides its outline: the
    /// spokes cancel and only the rim is left.
    #[test]
    fn a_fan_costs_its_rim() {
        let n = 200;
        let c = DVec2::new(0.1, -0.05);
        let rim = |k: usize| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            c + DVec2::new(t.cos(), t.sin()) * 0.6
        };
        let faces: Vec<Face> = (0..n)
            .map(|k| {
                face(
                    [c, rim(k), rim((k + 1) % n)],
                    [0, 1 + k as u64, 1 + ((k + 1) % n) as u64],
                )
            })
            .collect();
        let edges = uncancelled(&faces);
        assert_eq!(edges.len(), n);
        let w = rect(-1.0, -1.0, 1.0, 1.0);
        let left = area(&uncovered(&w, &edges, 0.0));
        let polygon = 0.5 * n as f64 * 0.36 * (std::f64::consts::TAU / n as f64).sin();
        assert!(
            (4.0 - left - polygon).abs() < 1e-9,
            "{} vs {polygon}",
            4.0 - left
        );
    }
}
