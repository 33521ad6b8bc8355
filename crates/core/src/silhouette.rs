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
//! floating point: crossings and ends are rounded, and parts smaller than the sliver area are
//! dropped). Trapezoids of consecutive slabs between the same two curves (an edge, or the
//! window's border) are joined into one convex window, so that the visible part is a few
//! windows, not one per slab. Nothing here depends on the mesh being closed or manifold: an edge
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
/// edges are known for a whole area bundle, [`crate::light_bundle::SharedEdges`]), each id
/// pair once and in order of their ids, as [`sum_runs`] leaves them: only the faces' edges
/// are sorted, and the two ordered lists are merged.
#[must_use]
pub fn uncancelled_with(faces: &[Face], runs: Vec<Run>) -> Vec<Edge> {
    let mut own = Vec::with_capacity(faces.len() * 3);
    for f in faces {
        // A projected triangle counter-clockwise covers with winding +1 inside.
        push_runs(f.ids, f.p, f.o.signum(), &mut own);
    }
    let own = sum_runs(own);
    debug_assert!(runs.windows(2).all(|w| (w[0].0, w[0].1) < (w[1].0, w[1].1)));
    let mut out = Vec::with_capacity(runs.len() + own.len());
    let mut push = |(_, _, c, p, q): Run| {
        if c != 0 && p != q {
            out.push(Edge { p, q, c });
        }
    };
    let (mut a, mut b) = (runs.into_iter().peekable(), own.into_iter().peekable());
    loop {
        match (a.peek(), b.peek()) {
            (Some(x), Some(y)) => match (x.0, x.1).cmp(&(y.0, y.1)) {
                std::cmp::Ordering::Less => push(a.next().expect("peeked")),
                std::cmp::Ordering::Greater => push(b.next().expect("peeked")),
                std::cmp::Ordering::Equal => {
                    let (x, y) = (a.next().expect("peeked"), b.next().expect("peeked"));
                    push((x.0, x.1, x.2 + y.2, x.3, x.4));
                }
            },
            (Some(_), None) => push(a.next().expect("peeked")),
            (None, Some(_)) => push(b.next().expect("peeked")),
            (None, None) => break,
        }
    }
    out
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
    let disks = Disks::new(window);
    for e in edges {
        if e.p.y.max(e.q.y) < lo.y {
            continue;
        }
        if let Some((a, b)) = disks.clip(e.p, e.q) {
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
    // (Unstable sorts here and below: the order of ties changes nothing.)
    inside.sort_unstable_by(|a, b| a.0.x.min(a.1.x).total_cmp(&b.0.x.min(b.1.x)));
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
    xs.sort_unstable_by(f64::total_cmp);
    xs.dedup();
    let chains = Chains::new(window);
    let size = (hi - lo).length();
    let mut out = Vec::new();
    // An edge wholly below the window's lowest corner only adds its weight to the depth of
    // the slabs it spans: its two ends become steps of a running sum, not an edge read in
    // every slab (on a scan's shadow, most of the outline seen around the light).
    let mut steps: Vec<(f64, i32)> = Vec::new();
    let mut segs: Vec<Seg> = Vec::with_capacity(edges.len());
    for e in edges {
        let s = Seg::of(e);
        if e.p.y.max(e.q.y) < lo.y {
            if s.r.x > s.l.x {
                steps.push((s.l.x, s.w));
                steps.push((s.r.x, -s.w));
            }
        } else {
            segs.push(s);
        }
    }
    steps.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let (mut step, mut below) = (0, 0);
    // The other edges by their left end; those spanning the current slab's middle, as it
    // moves right.
    segs.sort_by(|a, b| a.l.x.total_cmp(&b.l.x));
    let mut next = 0;
    // With their heights at the middle of the last slab they were read in, in order of
    // those heights: from one slab to the next the order changes only where an edge begins,
    // ends or crosses another, so an insertion sort restores it in about one pass.
    let mut spanning: Vec<Spanning> = Vec::new();
    // The visible parts of the slabs so far that may grow into the next slab ([`Open`]),
    // bottom to top, and those of the current slab.
    let mut open: Vec<Open> = Vec::new();
    let mut grown: Vec<Open> = Vec::new();
    let (mut last_x, mut last_span) = (f64::NAN, (0.0, 0.0));
    let mut cursor = [0, 0];
    for s in xs.windows(2) {
        let (x0, x1) = (s[0], s[1]);
        if x1 <= x0 {
            continue;
        }
        let xm = 0.5 * (x0 + x1);
        while next < segs.len() && segs[next].l.x <= xm {
            spanning.push(Spanning {
                y: f64::NEG_INFINITY,
                seg: segs[next],
                id: next,
                right: (f64::NAN, 0.0),
            });
            next += 1;
        }
        spanning.retain(|e| e.seg.r.x > xm);
        chains.advance(&mut cursor, x0);
        let (lo, hi) = chains.span_from(cursor, xm);
        if hi <= lo {
            continue;
        }
        for e in &mut spanning {
            e.y = e.seg.line_at(xm);
        }
        insertion_sort(&mut spanning);
        // The window's extent at the slab's left side: its right side's in the slab before.
        let (b0, t0) = if x0 == last_x {
            last_span
        } else {
            close_all(&mut open, sliver, &mut out);
            chains.span_from(cursor, x0)
        };
        let (b1, t1) = chains.span_from(cursor, x1);
        (last_x, last_span) = (x1, (b1, t1));
        // Half-open as [`at`]: an edge below counts where its left end ≤ x < its right.
        while step < steps.len() && steps[step].0 <= xm {
            below += steps[step].1;
            step += 1;
        }
        let mut d = below;
        // The edges below the window's extent add their weights; those within it bound the
        // trapezoids, in order; those above it change nothing.
        let first = spanning.partition_point(|e| e.y < lo);
        for e in &spanning[..first] {
            d += e.seg.w;
        }
        let end = first + spanning[first..].partition_point(|e| e.y <= hi);
        // The curves bounding the trapezoids, at both ends of the slab, clamped into the
        // window and kept in order, with what they are (an edge, or the window's border).
        let mut prev = (b0, b1, BOTTOM);
        let mut emit = |lower: (f64, f64, usize), upper: (f64, f64, usize)| {
            grow(
                &mut open,
                &mut grown,
                x0,
                x1,
                lower,
                upper,
                (size, sliver),
                &mut out,
            );
        };
        for e in &mut spanning[first..end] {
            // Its height at the slab's left side is the one it had at the right side of the
            // last slab it bounded, where that was the slab before.
            let at0 = match e.right {
                (x, y) if x == x0 => y,
                _ => e.seg.line_at(x0),
            };
            let at1 = e.seg.line_at(x1);
            e.right = (x1, at1);
            let y0 = at0.min(t0).max(b0).max(prev.0);
            let y1 = at1.min(t1).max(b1).max(prev.1);
            if d == 0 {
                emit(prev, (y0, y1, e.id));
            }
            d += e.seg.w;
            prev = (y0, y1, e.id);
        }
        if d == 0 {
            emit(prev, (t0.max(prev.0), t1.max(prev.1), TOP));
        }
        close_all(&mut open, sliver, &mut out);
        std::mem::swap(&mut open, &mut grown);
    }
    close_all(&mut open, sliver, &mut out);
    out
}

/// An edge spanning the sweep's current slab: its height at the slab's middle, the edge, its
/// index (which curve it is, for [`grow`]), and its height at the right side of the last slab
/// it bounded (x, y), which is the left side of the next one.
#[derive(Clone, Copy)]
struct Spanning {
    y: f64,
    seg: Seg,
    id: usize,
    right: (f64, f64),
}

/// Sorts `v` by height (stable): an insertion sort, linear on a nearly sorted list.
fn insertion_sort(v: &mut [Spanning]) {
    for i in 1..v.len() {
        if v[i - 1].y.total_cmp(&v[i].y).is_le() {
            continue;
        }
        let x = v[i];
        let mut j = i;
        while j > 0 && v[j - 1].y.total_cmp(&x.y).is_gt() {
            v[j] = v[j - 1];
            j -= 1;
        }
        v[j] = x;
    }
}

/// An edge as the sweep reads it: its left and right ends, its slope, and the depth's
/// change going up across it (`c` times [`dir`]).
#[derive(Clone, Copy)]
struct Seg {
    l: DVec2,
    r: DVec2,
    slope: f64,
    w: i32,
}

impl Seg {
    fn of(e: &Edge) -> Self {
        let (l, r) = if e.p.x < e.q.x {
            (e.p, e.q)
        } else {
            (e.q, e.p)
        };
        let dx = r.x - l.x;
        Self {
            l,
            r,
            slope: if dx > 0.0 { (r.y - l.y) / dx } else { 0.0 },
            w: e.c * dir(e),
        }
    }

    /// The height of its line at `x`, from its nearer end (as [`line_at`]).
    fn line_at(&self, x: f64) -> f64 {
        if self.r.x <= self.l.x {
            return self.l.y.min(self.r.y);
        }
        // Both, then one chosen: which end is nearer is a coin toss the branch predictor
        // loses about half the time.
        let (dl, dr) = (x - self.l.x, self.r.x - x);
        let from_left = self.l.y + self.slope * dl;
        let from_right = self.r.y - self.slope * dr;
        select(dl <= dr, from_left, from_right)
    }
}

/// `a` if `c`, else `b`, without a branch.
#[inline(always)]
fn select(c: bool, a: f64, b: f64) -> f64 {
    let mask = u64::from(c).wrapping_neg();
    f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
}

/// What bounds a visible part from below or above where no edge does: the window's lower or
/// upper chain.
const BOTTOM: usize = usize::MAX - 1;
const TOP: usize = usize::MAX;

/// A visible part of the window growing slab by slab: the union of trapezoids of
/// consecutive slabs between the same two curves (edges, or the window's chains), which is
/// convex where it is kept so (each new corner is checked); its lower corners left to right
/// and its upper ones left to right. Merging them keeps the windows few: a slab boundary
/// falls at every edge end and crossing in the window, and a visible part spans many.
struct Open {
    below: usize,
    above: usize,
    lower: Vec<DVec2>,
    upper: Vec<DVec2>,
}

impl Open {
    /// The part as a counter-clockwise polygon.
    fn polygon(mut self) -> Vec<DVec2> {
        self.upper.reverse();
        self.lower.extend(self.upper);
        dedup(self.lower)
    }
}

/// Adds the trapezoid over `[x0, x1]` between `lower` and `upper` (heights at both ends,
/// and the curve) to the part of the previous slab it continues (in `open`: the same two
/// curves, meeting its right side exactly, and staying convex to within 1e-12 of the
/// window's `size`), moved to `grown`; otherwise it starts a part of its own there.
#[allow(clippy::too_many_arguments)]
fn grow(
    open: &mut Vec<Open>,
    grown: &mut Vec<Open>,
    x0: f64,
    x1: f64,
    lower: (f64, f64, usize),
    upper: (f64, f64, usize),
    (size, sliver): (f64, f64),
    out: &mut Vec<Vec<DVec2>>,
) {
    let (l, u) = (DVec2::new(x1, lower.1), DVec2::new(x1, upper.1));
    let found = open.iter().position(|o| {
        o.below == lower.2
            && o.above == upper.2
            && o.lower.last() == Some(&DVec2::new(x0, lower.0))
            && o.upper.last() == Some(&DVec2::new(x0, upper.0))
    });
    if let Some(i) = found {
        let mut o = open.remove(i);
        let tol = 1e-12 * size;
        if let (Some(a), Some(b)) = (
            continues(&o.lower, l, 1.0, tol),
            continues(&o.upper, u, -1.0, tol),
        ) {
            extend(&mut o.lower, l, a);
            extend(&mut o.upper, u, b);
            grown.push(o);
            return;
        }
        // Not convex (rounding where an edge meets the border): the part ends here.
        out_polygon(o, sliver, out);
    }
    grown.push(Open {
        below: lower.2,
        above: upper.2,
        lower: vec![DVec2::new(x0, lower.0), l],
        upper: vec![DVec2::new(x0, upper.0), u],
    });
}

/// How `r` continues a chain of corners that must turn to the left (`turn` 1: a lower
/// chain) or to the right (−1: an upper one): `Some(true)` where the chain runs straight
/// through its last corner, within `tol` (which `r` then replaces: slabs one rounding step
/// wide turn any way), `Some(false)` where it turns the right way (`r` is added), `None`
/// where it would turn the wrong way.
fn continues(chain: &[DVec2], r: DVec2, turn: f64, tol: f64) -> Option<bool> {
    let n = chain.len();
    let (p, q) = (chain[n - 2], chain[n - 1]);
    let len = (q - p).length();
    // How far r lies from the line p → q, on the side the chain turns to.
    let off = if len > 0.0 {
        (q - p).perp_dot(r - q) * turn / len
    } else {
        0.0
    };
    if off < -tol {
        None
    } else {
        Some(off <= tol)
    }
}

/// Adds `r` to `chain` as [`continues`] found.
fn extend(chain: &mut Vec<DVec2>, r: DVec2, straight: bool) {
    if straight {
        *chain.last_mut().expect("a chain has two corners") = r;
    } else {
        chain.push(r);
    }
}

/// Ends every part in `open`.
fn close_all(open: &mut Vec<Open>, sliver: f64, out: &mut Vec<Vec<DVec2>>) {
    for o in open.drain(..) {
        out_polygon(o, sliver, out);
    }
}

/// Adds a finished part to `out` unless it is a sliver.
fn out_polygon(o: Open, sliver: f64, out: &mut Vec<Vec<DVec2>>) {
    let poly = o.polygon();
    if poly.len() >= 3 && crate::window::signed_area(&poly).abs() >= sliver {
        out.push(poly);
    }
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
    #[cfg(test)]
    fn span(&self, x: f64) -> (f64, f64) {
        let mut cursor = [0, 0];
        self.advance(&mut cursor, x);
        self.span_from(cursor, x)
    }

    /// Moves `cursor` (for each chain, a count of its corners left of some x at most `x`) on
    /// to the count of those left of `x`: a sweep's queries move right, so the chains are
    /// walked once in all.
    fn advance(&self, cursor: &mut [usize; 2], x: f64) {
        for (k, chain) in cursor.iter_mut().zip([&self.lower, &self.upper]) {
            while *k < chain.len() && chain[*k].x < x {
                *k += 1;
            }
        }
    }

    /// [`Chains::span`] at `x`, from a `cursor` ([`Chains::advance`]) for some x at most `x`.
    fn span_from(&self, cursor: [usize; 2], x: f64) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (chain, from) in [&self.lower, &self.upper].into_iter().zip(cursor) {
            let mut from = from;
            while from < chain.len() && chain[from].x < x {
                from += 1;
            }
            let mut k = from.saturating_sub(1);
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

/// A convex window's inscribed and circumscribed disks about its corners' mean, which decide
/// most segments without clipping them against every side.
struct Disks<'w> {
    window: &'w [DVec2],
    centre: DVec2,
    inner: f64,
    outer: f64,
}

impl<'w> Disks<'w> {
    fn new(window: &'w [DVec2]) -> Self {
        let centre = window.iter().copied().sum::<DVec2>() / window.len() as f64;
        let (mut inner, mut outer) = (f64::INFINITY, 0.0f64);
        for i in 0..window.len() {
            let (a, b) = (window[i], window[(i + 1) % window.len()]);
            let len = (b - a).length();
            if len > 0.0 {
                inner = inner.min((b - a).perp_dot(centre - a) / len);
            }
            outer = outer.max((a - centre).length());
        }
        // Margins for rounding: the disks decide only what lies clearly inside or outside.
        let margin = 1e-9 * outer;
        Self {
            window,
            centre,
            inner: inner - margin,
            outer: outer + margin,
        }
    }

    /// [`clip`], the same result: a segment whose ends lie in the inscribed disk is wholly
    /// inside (`clip` keeps it from 0 to 1), one that misses the circumscribed disk is
    /// outside.
    fn clip(&self, p: DVec2, q: DVec2) -> Option<(DVec2, DVec2)> {
        let (a, b) = (p - self.centre, q - self.centre);
        let r2 = self.inner * self.inner;
        if self.inner > 0.0 && a.length_squared() < r2 && b.length_squared() < r2 {
            let d = q - p;
            return Some((p + d * 0.0, p + d * 1.0));
        }
        if distance_from_origin(a, b) > self.outer {
            return None;
        }
        clip(self.window, p, q)
    }
}

/// The distance of the segment `a → b` from the origin.
#[must_use]
pub fn distance_from_origin(a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        (-a.dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t).length()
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
    // t = tn / den and u = un / den in (0, 1), tested before dividing.
    let (tn, un) = ((c - a).perp_dot(s), (c - a).perp_dot(r));
    let inside = |n: f64| {
        if den > 0.0 {
            n > 0.0 && n < den
        } else {
            n < 0.0 && n > den
        }
    };
    if inside(tn) && inside(un) {
        Some(a.x + r.x * (tn / den))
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

    /// A round window (a 32-gon: a slab boundary at every corner) half hidden by a straight
    /// edge and holed by a small square leaves a few convex windows, not one per slab, whose
    /// area is the window's less the hidden parts.
    #[test]
    fn visible_parts_are_merged_across_slabs() {
        let w: Vec<DVec2> = (0..32)
            .map(|k| {
                let t = std::f64::consts::TAU * f64::from(k) / 32.0;
                DVec2::new(t.cos(), t.sin())
            })
            .collect();
        // Hidden: below y = −0.25 (a rectangle in two triangles), and a small square.
        let (p, q, r, s2) = (
            DVec2::new(-3.0, -3.0),
            DVec2::new(3.0, -3.0),
            DVec2::new(3.0, -0.25),
            DVec2::new(-3.0, -0.25),
        );
        let (h0, h1, h2, h3) = (
            DVec2::new(0.1, 0.2),
            DVec2::new(0.3, 0.2),
            DVec2::new(0.3, 0.4),
            DVec2::new(0.1, 0.4),
        );
        let faces = [
            face([p, q, r], [0, 1, 2]),
            face([p, r, s2], [0, 2, 3]),
            face([h0, h1, h2], [4, 5, 6]),
            face([h0, h2, h3], [4, 6, 7]),
        ];
        let left = uncovered(&w, &uncancelled(&faces), 0.0);
        // The 32-gon's area less the segment below y = −0.25 (by the polygon cut exactly)
        // and the hole's 0.04.
        let (above, _) = crate::window::split(
            &crate::window::Window {
                edges: vec![crate::window::BORDER; w.len()],
                verts: w.clone(),
            },
            &crate::window::Line2 {
                a: 0.0,
                b: 1.0,
                c: 0.25,
            },
            0,
        );
        let expected = signed_area(&above.verts).abs() - 0.04;
        assert!(
            (area(&left) - expected).abs() < 1e-12,
            "{} {}",
            area(&left),
            expected
        );
        for part in &left {
            let n = part.len();
            for k in 0..n {
                let (u, v, x) = (part[k], part[(k + 1) % n], part[(k + 2) % n]);
                assert!((v - u).perp_dot(x - v) >= -1e-12, "not convex: {part:?}");
            }
        }
        // A slab boundary at each of the 32 corners and the hole's sides: one trapezoid per
        // slab and gap made 35; merged, the parts left of, right of, below and above the hole.
        assert!(left.len() <= 6, "{} parts", left.len());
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
