//! The BSP tree that orders the scene front to back (thesis §4: "these trees divide the
//! entire space into convex subspaces along the triangular faces ... This allows the
//! triangles to be sorted front to back from any point of view. A small addition to a normal
//! BSP tree is the ability to add light sources at the leaves of the tree.").
//!
//! * Splitting planes are the planes of the scene's triangles, chosen as the best of a few
//!   candidates by splits and balance. Where no triangle plane balances a large node (a
//!   convex room, a tessellated sphere: every triangle lies in front of every other), an
//!   axis-aligned plane through the median centroid splits it instead, which keeps the
//!   depth logarithmic; such a plane holds no triangles.
//! * Which side a vertex is on is decided exactly ([`pga::predicates`]): a triangle plane
//!   by `orient3d` of the triangle's own original vertices, an axis plane by an exact
//!   comparison.
//! * Fragments keep the index of their original triangle, so the bundle tracer can use the
//!   original triangle's edge lines (`docs/design.md`, "Watertightness").
//! * Sphere lights sit in the leaves: they order among the triangles but split nothing.
//! * Every node has the bounding box of its subtree, so a traversal can skip subtrees.

use std::time::Instant;

use glam::DVec3;
use pga::predicates::orient3d;
use pga::{Plane, Sign};

use crate::polygon::{split, EdgeLine, Polygon};

/// An axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub lo: DVec3,
    /// Maximum corner.
    pub hi: DVec3,
}

impl Aabb {
    /// The empty box (grows from nothing).
    pub const EMPTY: Aabb = Aabb {
        lo: DVec3::splat(f64::INFINITY),
        hi: DVec3::splat(f64::NEG_INFINITY),
    };

    /// Grows the box to hold `p`.
    pub fn grow(&mut self, p: DVec3) {
        self.lo = self.lo.min(p);
        self.hi = self.hi.max(p);
    }

    /// Grows the box to hold `o`.
    pub fn merge(&mut self, o: &Aabb) {
        self.lo = self.lo.min(o.lo);
        self.hi = self.hi.max(o.hi);
    }
}

/// A convex piece of one scene triangle, lying in a single BSP node.
#[derive(Clone, Debug, PartialEq)]
pub struct Fragment {
    /// Index of the original triangle (in the order the tree was built from).
    pub triangle: u32,
    /// The piece's vertices, in the original triangle's winding.
    pub polygon: Vec<DVec3>,
    /// The line of each edge (`edges[i]` from `polygon[i]` to `polygon[i + 1]`): the original
    /// triangle's edge lines where the piece's edge lies on one, split lines elsewhere.
    pub edges: Vec<EdgeLine>,
}

/// A plane that splits a node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SplitPlane {
    /// The plane of a scene triangle, by its three original vertices (counter-clockwise seen
    /// from the positive side).
    Triangle {
        /// The triangle's index.
        triangle: u32,
        /// Its original vertices.
        verts: [DVec3; 3],
    },
    /// The plane `p[axis] = value`, positive above.
    Axis {
        /// 0, 1 or 2 for x, y, z.
        axis: usize,
        /// The coordinate.
        value: f64,
    },
}

impl SplitPlane {
    /// The exact side of `p`.
    #[must_use]
    pub fn side(&self, p: DVec3) -> Sign {
        match *self {
            // A corner of the plane's own triangle lies on it: on a mesh, every fragment of
            // a neighbour has one or two, and `orient3d` proves a zero only by its slowest,
            // exact path.
            SplitPlane::Triangle {
                verts: [a, b, c], ..
            } if p == a || p == b || p == c => Sign::Zero,
            SplitPlane::Triangle {
                verts: [a, b, c], ..
            } => orient3d(a, b, c, p),
            // Comparing two doubles is exact.
            SplitPlane::Axis { axis, value } => match p[axis].partial_cmp(&value) {
                Some(std::cmp::Ordering::Greater) => Sign::Positive,
                Some(std::cmp::Ordering::Less) => Sign::Negative,
                _ => Sign::Zero,
            },
        }
    }

    /// Which side fragment `f` of `triangles[f.triangle]` is on: `(any vertex in front, any
    /// behind)`. A fragment whose original triangle lies in the plane is on it, `(false,
    /// false)`, even though the vertices that splitting computed are not exactly coplanar; so
    /// is one that lies in it but for rounding.
    #[must_use]
    pub fn classify(&self, f: &Fragment, triangles: &[[DVec3; 3]]) -> (bool, bool) {
        self.classify_by(f, triangles, |p| self.side(p))
    }

    /// [`SplitPlane::classify`] with the sides of the fragment's vertices given by `side`
    /// (the same as [`SplitPlane::side`]'s, found otherwise).
    fn classify_by(
        &self,
        f: &Fragment,
        triangles: &[[DVec3; 3]],
        side: impl Fn(DVec3) -> Sign,
    ) -> (bool, bool) {
        // A fragment of the plane's own triangle is on it. A fragment of another triangle in
        // the same plane has vertices on it or, where splitting rounded them, on both sides
        // of it by a hair, which `nearly_contains` catches.
        if let SplitPlane::Triangle { triangle, .. } = *self {
            if triangle == f.triangle {
                return (false, false);
            }
        }
        let (mut pos, mut neg) = (false, false);
        for &p in &f.polygon {
            match side(p) {
                Sign::Positive => pos = true,
                Sign::Negative => neg = true,
                Sign::Zero => {}
            }
        }
        if pos && neg && self.nearly_contains(f, triangles) {
            return (false, false);
        }
        (pos, neg)
    }

    /// Whether a fragment that straddles the plane lies in it but for rounding: its triangle's
    /// plane is within `NEAR_PARALLEL` of parallel to this one, or every vertex is within
    /// `NEAR_PLANE` of its size from it. Splitting by such a plane is ill-conditioned — where
    /// the two planes meet is mostly rounding — so the fragment is kept whole, on the plane.
    fn nearly_contains(&self, f: &Fragment, triangles: &[[DVec3; 3]]) -> bool {
        let pl = self.plane();
        let n = pl.normal();
        let [a, b, c] = triangles[f.triangle as usize];
        let nt = (b - a).cross(c - a);
        if nt.cross(n).length() <= NEAR_PARALLEL * nt.length() * n.length() {
            return true;
        }
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut far = 0.0f64;
        for &p in &f.polygon {
            lo = lo.min(p);
            hi = hi.max(p);
            far = far.max(pl.eval_vec(p).abs());
        }
        far <= NEAR_PLANE * (hi - lo).length() * n.length()
    }

    /// The plane as coefficients (for distances; not for decisions).
    #[must_use]
    pub fn plane(&self) -> Plane {
        match *self {
            SplitPlane::Triangle {
                verts: [a, b, c], ..
            } => Plane::from_points(a, b, c),
            SplitPlane::Axis { axis, value } => {
                let mut n = DVec3::ZERO;
                n[axis] = 1.0;
                Plane::from_point_normal(n * value, n)
            }
        }
    }
}

/// A candidate plane as [`Bsp::choose_plane`] scores it: the sign of its floating-point
/// equation where that is clear of a bound on its rounding, the exact predicate only within
/// it — the same signs as [`SplitPlane::side`], so the same scores and the same tree. The
/// exact predicate for every vertex had been most of the build's time on nefertiti's scan,
/// nearly all of it in scoring.
struct RoughPlane {
    corners: [DVec3; 3],
    normal: DVec3,
    offset: f64,
    /// A bound on the rounding of the normal, per unit of distance (`|b − a| |c − a|` times a
    /// margin of some 450 ulps).
    tilt: f64,
}

impl RoughPlane {
    fn new([a, b, c]: [DVec3; 3]) -> Self {
        let normal = (b - a).cross(c - a);
        Self {
            corners: [a, b, c],
            normal,
            offset: normal.dot(a),
            tilt: 1e-13 * (b - a).length() * (c - a).length(),
        }
    }

    /// [`SplitPlane::side`] of `p`.
    fn side(&self, p: DVec3) -> Sign {
        let [a, b, c] = self.corners;
        if p == a || p == b || p == c {
            return Sign::Zero;
        }
        let v = self.normal.dot(p) - self.offset;
        // The normal's rounding over the distance from a, and the products' own rounding.
        let far = (p - a).abs().element_sum();
        let tol = self.tilt * far
            + 1e-13
                * self.normal.abs().element_sum()
                * (p.abs().element_sum() + a.abs().element_sum());
        if v > tol {
            Sign::Positive
        } else if v < -tol {
            Sign::Negative
        } else {
            orient3d(a, b, c, p)
        }
    }
}

/// A node of the tree.
#[derive(Clone, Debug)]
pub enum Node {
    /// A split: fragments on its plane, and children on each side.
    Split {
        /// The splitting plane.
        plane: SplitPlane,
        /// Fragments lying in the plane (indices into [`Bsp::fragments`]).
        on: Vec<u32>,
        /// The subtree on the positive side.
        front: Option<u32>,
        /// The subtree on the negative side.
        back: Option<u32>,
        /// Bounds of everything below.
        bounds: Aabb,
    },
    /// A leaf: the lights of a region that holds no triangles.
    Leaf {
        /// Light indices.
        lights: Vec<u32>,
        /// Bounds of the lights.
        bounds: Aabb,
    },
}

impl Node {
    /// The node with its children's indices moved on by `nodes` and its fragments' by
    /// `frags` (a subtree placed after others).
    fn shifted(mut self, nodes: u32, frags: u32) -> Node {
        if let Node::Split {
            on, front, back, ..
        } = &mut self
        {
            for f in on.iter_mut() {
                *f += frags;
            }
            for c in [front, back].into_iter().flatten() {
                *c += nodes;
            }
        }
        self
    }

    /// The bounds of the subtree.
    #[must_use]
    pub fn bounds(&self) -> &Aabb {
        match self {
            Node::Split { bounds, .. } | Node::Leaf { bounds, .. } => bounds,
        }
    }
}

/// Build statistics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BspStats {
    /// Nodes in the tree.
    pub nodes: usize,
    /// Input triangles.
    pub triangles: usize,
    /// Fragments after splitting.
    pub fragments: usize,
    /// Depth of the deepest node (the root is 1).
    pub depth: usize,
    /// Nodes split by an axis plane rather than a triangle's.
    pub axis_splits: usize,
    /// Seconds spent building.
    pub build_seconds: f64,
}

/// The side of every split node's plane a point of view lies on (see [`Bsp::view`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct View {
    /// Per node: the point lies strictly behind the node's plane.
    behind: Vec<bool>,
}

/// What a front-to-back traversal meets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Item {
    /// A fragment, by index into [`Bsp::fragments`].
    Fragment(u32),
    /// A light, by index.
    Light(u32),
}

/// The tree.
#[derive(Clone, Debug)]
pub struct Bsp {
    /// All nodes; the root is `root`.
    pub nodes: Vec<Node>,
    /// The root node, `None` for an empty scene.
    pub root: Option<u32>,
    /// All fragments.
    pub fragments: Vec<Fragment>,
    /// Build statistics.
    pub stats: BspStats,
}

/// Planes closer than this to parallel (the sine of their angle) do not split each other's
/// triangles (see [`SplitPlane::classify`]).
const NEAR_PARALLEL: f64 = 1e-6;
/// A fragment within this fraction of its size from a plane lies in it.
const NEAR_PLANE: f64 = 1e-9;

/// Candidate triangle planes scored per node.
const CANDIDATES: usize = 8;
/// Fragments sampled to score a candidate.
const SCORE_SAMPLE: usize = 64;
/// Nodes at least this large fall back to an axis split when no triangle plane balances.
const AXIS_SPLIT_MIN: usize = 32;

/// Fragments below which a subtree is built on one thread.
const PARALLEL_MIN: usize = 4096;
/// Depth below which subtrees are built on one thread whatever their size (the parallel
/// build recurses; the serial one does not, so an unbalanced tree cannot overflow a stack).
const PARALLEL_DEPTH: usize = 24;

/// A subtree built apart ([`Bsp::subtree`]): its nodes, its root first, and its fragments,
/// indexed from 0.
struct Subtree {
    /// Its nodes, numbered from 0 (its root); for a subtree split in parallel, its root only,
    /// whose children are `sides`.
    nodes: Vec<Node>,
    fragments: Vec<Fragment>,
    /// The front and back sides of a subtree split in parallel, numbered after the root (the
    /// front's first) when the tree is laid out once at the end ([`Subtree::place`]): merged
    /// at every level instead, the nodes were copied once per level, 90 ms at the root alone
    /// on one thread for nefertiti's 288k nodes.
    sides: [Option<Box<Subtree>>; 2],
    depth: usize,
    axis_splits: usize,
}

impl Subtree {
    /// Appends the subtree to `nodes` and `fragments` (its root first, then its front side's
    /// nodes, then its back side's), and returns its root's index.
    fn place(self, nodes: &mut Vec<Node>, fragments: &mut Vec<Fragment>) -> u32 {
        let (n0, f0) = (nodes.len() as u32, fragments.len() as u32);
        nodes.extend(self.nodes.into_iter().map(|n| n.shifted(n0, f0)));
        fragments.extend(self.fragments);
        let ids = self.sides.map(|s| s.map(|s| s.place(nodes, fragments)));
        if let Node::Split { front, back, .. } = &mut nodes[n0 as usize] {
            if ids[0].is_some() || ids[1].is_some() {
                (*front, *back) = (ids[0], ids[1]);
            }
        }
        n0
    }
}

struct Work {
    node: u32,
    frags: Vec<Fragment>,
    lights: Vec<u32>,
    depth: usize,
}

impl Bsp {
    /// Builds the tree over `triangles` (their original vertices) and sphere lights
    /// `lights` (centre, radius): a light is ordered by its centre, and the bounds hold the
    /// whole sphere.
    #[must_use]
    pub fn build(triangles: &[[DVec3; 3]], lights: &[(DVec3, f64)]) -> Self {
        let start = Instant::now();
        let mut bsp = Bsp {
            nodes: Vec::new(),
            root: None,
            fragments: Vec::new(),
            stats: BspStats::default(),
        };
        let frags: Vec<Fragment> = triangles
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let p = Polygon::triangle(*t);
                Fragment {
                    triangle: i as u32,
                    polygon: p.verts,
                    edges: p.edges,
                }
            })
            .collect();
        let light_ids: Vec<u32> = (0..lights.len() as u32).collect();
        if !(frags.is_empty() && light_ids.is_empty()) {
            let t = Self::subtree(frags, light_ids, 1, triangles, lights);
            bsp.stats.depth = t.depth;
            bsp.stats.axis_splits = t.axis_splits;
            bsp.root = Some(t.place(&mut bsp.nodes, &mut bsp.fragments));
        }
        // Bounds bottom-up: children always have larger indices than their parents.
        for i in (0..bsp.nodes.len()).rev() {
            let mut b = Aabb::EMPTY;
            match &bsp.nodes[i] {
                Node::Split {
                    on, front, back, ..
                } => {
                    for &f in on {
                        for &p in &bsp.fragments[f as usize].polygon {
                            b.grow(p);
                        }
                    }
                    for c in [front, back].into_iter().flatten() {
                        b.merge(bsp.nodes[*c as usize].bounds());
                    }
                }
                Node::Leaf { lights: ls, .. } => {
                    for &l in ls {
                        // The whole sphere: it is seen wherever its silhouette is.
                        let (c, r) = lights[l as usize];
                        b.grow(c - DVec3::splat(r));
                        b.grow(c + DVec3::splat(r));
                    }
                }
            }
            match &mut bsp.nodes[i] {
                Node::Split { bounds, .. } | Node::Leaf { bounds, .. } => *bounds = b,
            }
        }
        bsp.stats.nodes = bsp.nodes.len();
        bsp.stats.triangles = triangles.len();
        bsp.stats.fragments = bsp.fragments.len();
        bsp.stats.build_seconds = start.elapsed().as_secs_f64();
        bsp
    }

    /// The subtree over `frags` and `lights` (not both empty) at `depth`, its root first:
    /// large ones near the root split here and build their two sides in parallel, the others
    /// one node after another ([`Bsp::make_node`]). Each side's nodes follow the root, the front's first, so the
    /// tree and its numbering are the same on any number of threads.
    fn subtree(
        frags: Vec<Fragment>,
        lights: Vec<u32>,
        depth: usize,
        triangles: &[[DVec3; 3]],
        spheres: &[(DVec3, f64)],
    ) -> Subtree {
        if frags.len() < PARALLEL_MIN || depth > PARALLEL_DEPTH {
            let mut b = Bsp {
                nodes: Vec::new(),
                root: None,
                fragments: Vec::new(),
                stats: BspStats::default(),
            };
            b.make_node(frags, lights, depth, triangles, spheres, &mut Vec::new());
            return Subtree {
                nodes: b.nodes,
                fragments: b.fragments,
                sides: [None, None],
                depth: b.stats.depth,
                axis_splits: b.stats.axis_splits,
            };
        }
        let plane = Self::choose_plane(&frags, triangles);
        let axis = usize::from(matches!(plane, SplitPlane::Axis { .. }));
        let parts = split_node(&plane, frags, lights, triangles, spheres);
        let side = |f: Vec<Fragment>, l: Vec<u32>| {
            (!(f.is_empty() && l.is_empty()))
                .then(|| Self::subtree(f, l, depth + 1, triangles, spheres))
        };
        let (front, back) = rayon::join(
            || side(parts.front, parts.lights_front),
            || side(parts.back, parts.lights_back),
        );
        let (mut depth_max, mut axis_splits) = (depth, axis);
        for s in [&front, &back].into_iter().flatten() {
            depth_max = depth_max.max(s.depth);
            axis_splits += s.axis_splits;
        }
        Subtree {
            nodes: vec![Node::Split {
                plane,
                on: (0..parts.on.len() as u32).collect(),
                // Set where the sides are placed.
                front: None,
                back: None,
                bounds: Aabb::EMPTY,
            }],
            fragments: parts.on,
            sides: [front.map(Box::new), back.map(Box::new)],
            depth: depth_max,
            axis_splits,
        }
    }

    /// Allocates a node for `frags` and `lights` and builds its subtree (iteratively, so a
    /// deep tree cannot overflow the stack).
    fn make_node(
        &mut self,
        frags: Vec<Fragment>,
        lights: Vec<u32>,
        depth: usize,
        triangles: &[[DVec3; 3]],
        spheres: &[(DVec3, f64)],
        stack: &mut Vec<Work>,
    ) -> Option<u32> {
        let root = self.alloc(frags, lights, depth, stack)?;
        while let Some(w) = stack.pop() {
            self.stats.depth = self.stats.depth.max(w.depth);
            let plane = Self::choose_plane(&w.frags, triangles);
            let Parts {
                on,
                front,
                back,
                lights_front: lf,
                lights_back: lb,
            } = split_node(&plane, w.frags, w.lights, triangles, spheres);
            let on_ids: Vec<u32> = on
                .into_iter()
                .map(|f| {
                    self.fragments.push(f);
                    self.fragments.len() as u32 - 1
                })
                .collect();
            let front_id = self.alloc(front, lf, w.depth + 1, stack);
            let back_id = self.alloc(back, lb, w.depth + 1, stack);
            if matches!(plane, SplitPlane::Axis { .. }) {
                self.stats.axis_splits += 1;
            }
            self.nodes[w.node as usize] = Node::Split {
                plane,
                on: on_ids,
                front: front_id,
                back: back_id,
                bounds: Aabb::EMPTY,
            };
        }
        Some(root)
    }

    /// A node for a region: a leaf if it holds only lights, a pending split if it holds
    /// fragments, nothing if it is empty.
    fn alloc(
        &mut self,
        frags: Vec<Fragment>,
        lights: Vec<u32>,
        depth: usize,
        stack: &mut Vec<Work>,
    ) -> Option<u32> {
        if frags.is_empty() && lights.is_empty() {
            return None;
        }
        let id = self.nodes.len() as u32;
        if frags.is_empty() {
            self.stats.depth = self.stats.depth.max(depth);
            self.nodes.push(Node::Leaf {
                lights,
                bounds: Aabb::EMPTY,
            });
        } else {
            self.nodes.push(Node::Leaf {
                lights: Vec::new(),
                bounds: Aabb::EMPTY,
            });
            stack.push(Work {
                node: id,
                frags,
                lights,
                depth,
            });
        }
        Some(id)
    }

    /// The best of a few triangle planes by `8 · splits + |front − back|` on a sample of the
    /// fragments, or an axis plane at the median centroid when none balances a large node.
    fn choose_plane(frags: &[Fragment], triangles: &[[DVec3; 3]]) -> SplitPlane {
        let n = frags.len();
        let step = n.div_ceil(SCORE_SAMPLE).max(1);
        let mut best: Option<(i64, SplitPlane, usize)> = None;
        for c in 0..CANDIDATES.min(n) {
            let f = &frags[c * n / CANDIDATES.min(n)];
            let plane = SplitPlane::Triangle {
                triangle: f.triangle,
                verts: triangles[f.triangle as usize],
            };
            let rough = RoughPlane::new(triangles[f.triangle as usize]);
            let (mut fr, mut bk, mut sp) = (0i64, 0i64, 0i64);
            for g in frags.iter().step_by(step) {
                match plane.classify_by(g, triangles, |p| rough.side(p)) {
                    (true, true) => sp += 1,
                    (true, false) => fr += 1,
                    (false, true) => bk += 1,
                    _ => {}
                }
            }
            let score = 8 * sp + (fr - bk).abs();
            let smaller = fr.min(bk) as usize * step;
            if best.as_ref().is_none_or(|b| score < b.0) {
                best = Some((score, plane, smaller));
            }
        }
        let (_, plane, smaller) = best.expect("a node has at least one fragment");
        if n >= AXIS_SPLIT_MIN && smaller < n / 8 {
            if let Some(axis_plane) = median_axis_plane(frags) {
                // Only if both sides shrink well, counting the fragments it cuts on both:
                // otherwise repeated cuts could multiply fragments without end.
                let (fr, bk) = frags.iter().fold((0usize, 0usize), |(fr, bk), g| {
                    let (pos, neg) = axis_plane.classify(g, triangles);
                    (fr + usize::from(pos), bk + usize::from(neg))
                });
                if fr.max(bk) * 4 <= n * 3 {
                    return axis_plane;
                }
            }
        }
        plane
    }

    /// Which way each split node faces a fixed point: computed once per view (it does not
    /// change from tile to tile), then read by [`Bsp::front_to_back_in`].
    #[must_use]
    pub fn view(&self, eye: DVec3) -> View {
        let behind = self
            .nodes
            .iter()
            .map(|n| matches!(n, Node::Split { plane, .. } if plane.side(eye) == Sign::Negative))
            .collect();
        View { behind }
    }

    /// Visits the tree's fragments and lights in front-to-back order seen from `eye`,
    /// skipping subtrees whose bounds `keep` rejects. `visit` returns `false` to stop.
    pub fn front_to_back(
        &self,
        eye: DVec3,
        mut keep: impl FnMut(&Aabb) -> bool,
        visit: impl FnMut(Item) -> bool,
    ) {
        self.traverse(
            |plane: &SplitPlane, _| plane.side(eye) == Sign::Negative,
            |_, b| keep(b),
            visit,
        );
    }

    /// [`Bsp::front_to_back`] for a precomputed [`View`]; `keep` gets the node's index too, so
    /// that callers can look up what they precomputed per node.
    pub fn front_to_back_in(
        &self,
        view: &View,
        keep: impl FnMut(u32, &Aabb) -> bool,
        visit: impl FnMut(Item) -> bool,
    ) {
        self.traverse(|_, n| view.behind[n as usize], keep, visit);
    }

    /// Visits the fragments and lights of every subtree whose bounds `keep` accepts, in a
    /// fixed order that depends on no viewpoint (for queries such as an area bundle's
    /// candidates). `visit` returns `false` to stop.
    pub fn query(&self, mut keep: impl FnMut(&Aabb) -> bool, visit: impl FnMut(Item) -> bool) {
        self.traverse(|_, _| false, |_, b| keep(b), visit);
    }

    /// The traversal: near side first where `behind(plane, node)` says which side is near.
    fn traverse(
        &self,
        behind: impl Fn(&SplitPlane, u32) -> bool,
        mut keep: impl FnMut(u32, &Aabb) -> bool,
        mut visit: impl FnMut(Item) -> bool,
    ) {
        enum Step {
            Node(u32),
            On(u32),
        }
        let Some(root) = self.root else { return };
        let mut stack = vec![Step::Node(root)];
        while let Some(step) = stack.pop() {
            match step {
                Step::On(n) => {
                    if let Node::Split { on, .. } = &self.nodes[n as usize] {
                        for &f in on {
                            if !visit(Item::Fragment(f)) {
                                return;
                            }
                        }
                    }
                }
                Step::Node(n) => {
                    let node = &self.nodes[n as usize];
                    if !keep(n, node.bounds()) {
                        continue;
                    }
                    match node {
                        Node::Leaf { lights, .. } => {
                            for &l in lights {
                                if !visit(Item::Light(l)) {
                                    return;
                                }
                            }
                        }
                        Node::Split {
                            plane, front, back, ..
                        } => {
                            let (near, far) = if behind(plane, n) {
                                (back, front)
                            } else {
                                (front, back)
                            };
                            // Pushed in reverse: near subtree, then the plane's fragments, then far.
                            if let Some(f) = far {
                                stack.push(Step::Node(*f));
                            }
                            stack.push(Step::On(n));
                            if let Some(c) = near {
                                stack.push(Step::Node(*c));
                            }
                        }
                    }
                }
            }
        }
    }
}

/// A node's fragments and lights sorted by its plane.
struct Parts {
    on: Vec<Fragment>,
    front: Vec<Fragment>,
    back: Vec<Fragment>,
    lights_front: Vec<u32>,
    lights_back: Vec<u32>,
}

/// Sorts `frags` and `lights` by `plane`: fragments in it, in front, behind (those it crosses
/// are cut in two); lights by their centres.
fn split_node(
    plane: &SplitPlane,
    frags: Vec<Fragment>,
    lights: Vec<u32>,
    triangles: &[[DVec3; 3]],
    spheres: &[(DVec3, f64)],
) -> Parts {
    let (mut on, mut front, mut back) = (Vec::new(), Vec::new(), Vec::new());
    for f in frags {
        match plane.classify(&f, triangles) {
            (false, false) => on.push(f),
            (true, false) => front.push(f),
            (false, true) => back.push(f),
            (true, true) => {
                let signs: Vec<Sign> = f.polygon.iter().map(|&p| plane.side(p)).collect();
                let pl = plane.plane();
                let values: Vec<f64> = f.polygon.iter().map(|&p| pl.eval_vec(p)).collect();
                let poly = Polygon {
                    verts: f.polygon,
                    edges: f.edges,
                };
                // The new edge lies where the splitting plane meets the triangle's.
                let [a, b, c] = triangles[f.triangle as usize];
                let on_plane = Some(EdgeLine::Meet {
                    triangle: Plane::from_points(a, b, c),
                    split: pl,
                });
                let parts = split(&poly, &signs, &values, on_plane);
                for (part, list) in [(parts.front, &mut front), (parts.back, &mut back)] {
                    if !part.is_empty() {
                        list.push(Fragment {
                            triangle: f.triangle,
                            polygon: part.verts,
                            edges: part.edges,
                        });
                    }
                }
            }
        }
    }
    let (mut lf, mut lb) = (Vec::new(), Vec::new());
    for l in lights {
        if plane.side(spheres[l as usize].0) == Sign::Negative {
            lb.push(l);
        } else {
            lf.push(l);
        }
    }
    Parts {
        on,
        front,
        back,
        lights_front: lf,
        lights_back: lb,
    }
}

/// An axis plane through the median fragment centroid along the longest extent of the
/// centroids, or `None` when all centroids coincide along every axis.
fn median_axis_plane(frags: &[Fragment]) -> Option<SplitPlane> {
    let centroids: Vec<DVec3> = frags
        .iter()
        .map(|f| f.polygon.iter().copied().sum::<DVec3>() / f.polygon.len() as f64)
        .collect();
    let mut b = Aabb::EMPTY;
    for &c in &centroids {
        b.grow(c);
    }
    let ext = b.hi - b.lo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    if ext[axis] <= 0.0 {
        return None;
    }
    let mut v: Vec<f64> = centroids.iter().map(|c| c[axis]).collect();
    let mid = v.len() / 2;
    v.select_nth_unstable_by(mid, f64::total_cmp);
    let mut value = v[mid];
    if value <= b.lo[axis] {
        // Everything would fall on one side: move the plane to the middle of the extent.
        value = 0.5 * (b.lo[axis] + b.hi[axis]);
    }
    Some(SplitPlane::Axis { axis, value })
}
