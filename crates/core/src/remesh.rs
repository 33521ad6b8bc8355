//! Flat is flat: adjacent coplanar triangles of one mesh become one polygon, triangulated
//! with as few triangles as its corners allow, once at load (docs/design.md, "Cost follows
//! silhouettes, not triangles"; thesis §1.2, the scene as triangles that share corners).
//!
//! A flat face cut into many triangles (a subdivided box, a CAD export, a tessellated floor)
//! is the same surface as the face itself: every bundle — camera, light, mirror, gather —
//! sees the same polygon, so it should cost the same. This pass makes it so before the BSP is
//! built:
//!
//! 1. **Regions**: triangles of one mesh, one material and one orientation joined across
//!    their shared edges (welded as [`crate::connectivity`] welds: equal coordinates) where
//!    the edge is manifold (exactly two triangles, running it opposite ways) and the two are
//!    coplanar (their six corners within [`TOLERANCE`] of the plane fitted to both, relative
//!    to the coordinates, and [`SCENE_TOLERANCE`] of the scene's) with the same texture coordinates map, if textured, and the same
//!    constant shading normal (no vertex normals, or one vector at every corner, to
//!    [`NORMAL_TOLERANCE`], which the merged triangles then carry: the shading is unchanged).
//!    A region is kept only if all its corners lie on the plane fitted to all of it (the same
//!    tolerance: a slowly curving surface does not chain into a "flat" one) and all its
//!    normals are one, its boundary is simple loops — one outer, any number of holes — with
//!    no pinched corner, and each of its edges inside is run by its two triangles and by no
//!    other triangle of their mesh (one of another mesh may run it: a floor's edge where a
//!    wall passes through the floor lies on the wall, as a box's edge lies on the floor it
//!    stands on; a third triangle of the same mesh, a fin, keeps the region as triangles).
//!    Otherwise its triangles stay as they are. An interior vertex another mesh touches (a
//!    box standing on a floor) is simply no longer a vertex of the floor: no edge is shared
//!    there, so no crack can open.
//! 2. **Corners**: a boundary vertex is dropped when it is a straight-through point of the
//!    outline — its two neighbours on the loop are collinear with it — and nothing else needs
//!    it: no triangle outside the merged regions uses it, and every region whose outline
//!    passes it has the same two neighbours there (a crease between two merged faces drops
//!    the same points on both sides, so no T-junction appears). Each run of dropped points is
//!    checked against its chord once, so tolerance cannot accumulate along a gentle curve.
//! 3. **Triangles**: each hole's loop of kept corners is joined to the outer one by a bridge
//!    (the shortest segment from the hole's rightmost corner to a corner it sees, exactly
//!    tested against every edge), and the one loop is cut into `n + 2h − 2` triangles (`n`
//!    corners, `h` holes) by ear clipping with exact orientation tests (an ear holds no other
//!    corner, not even on its border, and none within the tolerance of its cut: corners in a
//!    row to rounding — a straight run's kept corner, the corners of holes in a row on a
//!    turned plate — would otherwise end as a sliver whose normal is rounding). A region that
//!    cannot be cut stays unmerged, and the corners are decided again.
//!
//! The surface is unchanged (the same points, to the tolerance), so the image is unchanged up
//! to where shading points fall; a closed mesh stays closed. The reference tracer does not use
//! this pass: it sees the triangles as given, which is what makes it a check of this one.

use rustc_hash::{FxHashMap as HashMap, FxHashSet};

use glam::{DVec2, DVec3};
use pga::predicates::orient2d;
use pga::Sign;
use rayon::prelude::*;

use crate::connectivity::key;
use crate::prepared::Triangle;

/// How far off its plane (or off the line of its neighbours) a point may lie and still count as
/// on it, relative to the largest coordinate involved (and [`SCENE_TOLERANCE`] more). It is
/// the precision files are written with, not that of arithmetic: 32-bit floats (binary PLY,
/// glTF, Mitsuba's serialized meshes) are within 6e-8 of it, and a turned unit box's faces
/// subdivided 4^5 times and printed with six decimals (Blender's OBJ export) lie up to 7.8e-7
/// off their planes, 2e-6 of coordinates that are 0.4 there. With 1e-9 (the precision of
/// arithmetic alone) 10,170 of that box's 12,288 triangles stayed, and the box rendered 14
/// times slower than its 12 triangles. A point moved by this much moves by a
/// thousandth of a pixel or less in any view of the scene. Coordinates printed with four
/// decimals leave their flat faces as triangles.
pub const TOLERANCE: f64 = 1e-5;

/// What a point may lie off a plane or a line besides [`TOLERANCE`], relative to the largest
/// coordinate of the scene (of all meshes given): the pillars' scene printed with six decimals
/// rounds a pillar near the origin, whose own coordinates are below 0.1, by as much as
/// one at the floor's far corner, 5.4 away.
pub const SCENE_TOLERANCE: f64 = 1e-6;

/// How far apart (1 − cosine) two vertex normals may be and still count as one: 1.4e-4 rad.
/// Normals computed from a flat face's rounded corners (Mitsuba's smooth normals, where a file
/// has none) scatter by the rounding over the triangles' size — 3e-5 rad on the box above.
pub const NORMAL_TOLERANCE: f64 = 1e-8;

/// Loops with more kept corners than this are left as triangles (ear clipping is quadratic).
pub const MAX_LOOP: usize = 20_000;

/// What [`merge_flat`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RemeshStats {
    /// Triangles given.
    pub input: usize,
    /// Triangles after merging.
    pub output: usize,
    /// Flat regions of two or more triangles that were merged.
    pub regions: usize,
    /// Flat regions left as triangles (pinched or non-planar outlines, loops that could
    /// not be cut).
    pub rejected: usize,
    /// Time taken, in seconds.
    pub seconds: f64,
}

/// The merged triangles, with the meshes' new sizes (each mesh's triangles stay together, in
/// the order of the meshes).
#[derive(Clone, Debug, Default)]
pub struct Remeshed {
    /// The triangles after merging.
    pub triangles: Vec<Triangle>,
    /// Triangles per mesh after merging.
    pub mesh_sizes: Vec<usize>,
    /// What was merged.
    pub stats: RemeshStats,
}

/// Points ordered by their coordinates (x, then y, then z): an order of the geometry alone.
fn by_coordinates(p: DVec3, q: DVec3) -> std::cmp::Ordering {
    p.x.total_cmp(&q.x)
        .then(p.y.total_cmp(&q.y))
        .then(p.z.total_cmp(&q.z))
}

/// Whether `a` and `b` are one direction, to [`NORMAL_TOLERANCE`].
fn same_normal(a: DVec3, b: DVec3) -> bool {
    a.dot(b) >= (1.0 - NORMAL_TOLERANCE) * a.length() * b.length() && a.length() > 0.0
}

/// Whether every corner of `tris` lies within `tol` of their plane: the plane through their
/// area-weighted centroid normal to the sum of their area vectors (Newell's). Fitted to all
/// of them, not taken from one: a small triangle's own plane, its corners rounded as a file
/// printed them, tilts by the rounding over its size, and extrapolated across a large face
/// that tilt would exceed the rounding itself many times.
fn within_plane(tris: &[&Triangle], tol: f64) -> bool {
    let (mut normal, mut moment, mut area) = (DVec3::ZERO, DVec3::ZERO, 0.0);
    for t in tris {
        let n = (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]);
        let a = n.length();
        // Each oriented as the triangles' own normals (they agree in sign: see `joins`).
        normal += if n.dot(t.ng) >= 0.0 { n } else { -n };
        moment += (t.v[0] + t.v[1] + t.v[2]) * (a / 3.0);
        area += a;
    }
    // A finite, non-zero sum: some triangle has area, so `area` is positive.
    let Some(normal) = normal.try_normalize() else {
        return false;
    };
    let origin = moment / area;
    tris.iter()
        .flat_map(|t| t.v)
        .all(|p| normal.dot(p - origin).abs() <= tol)
}

/// How far off a plane or a line the points `ps` may lie and still count as on it, in a scene
/// whose largest coordinate is `scene`: [`TOLERANCE`] of their own largest coordinate (a
/// 32-bit float's rounding grows with the coordinate) plus [`SCENE_TOLERANCE`] of the scene's
/// (a file printed with fixed decimals rounds every coordinate alike, near the origin too).
fn tolerance(ps: impl IntoIterator<Item = DVec3>, scene: f64) -> f64 {
    TOLERANCE * scale_of(ps) + SCENE_TOLERANCE * scene
}

fn scale_of(ps: impl IntoIterator<Item = DVec3>) -> f64 {
    ps.into_iter()
        .map(|p| p.abs().max_element())
        .fold(0.0, f64::max)
}

/// Merges the flat regions of `triangles` (meshes of `mesh_sizes` triangles each, in order).
#[must_use]
pub fn merge_flat(triangles: &[Triangle], mesh_sizes: &[usize]) -> Remeshed {
    let t0 = std::time::Instant::now();
    let n = triangles.len();
    let mut ids: HashMap<[u64; 3], u32> = HashMap::with_capacity_and_hasher(n, Default::default());
    let mut points: Vec<DVec3> = Vec::with_capacity(n);
    let corners: Vec<[u32; 3]> = triangles
        .iter()
        .map(|t| {
            t.v.map(|p| {
                *ids.entry(key(p)).or_insert_with(|| {
                    points.push(p);
                    points.len() as u32 - 1
                })
            })
        })
        .collect();
    let scene = scale_of(points.iter().copied());
    let mut mesh_of = Vec::with_capacity(n);
    for (m, &k) in mesh_sizes.iter().enumerate() {
        mesh_of.extend(std::iter::repeat_n(m as u32, k));
    }
    let runs = EdgeRuns::new(&corners);
    // Shading is unchanged by merging where every vertex normal of the region is the same
    // vector (or there are none): the merged triangles carry it.
    let constant = |t: &Triangle| {
        t.ng.is_finite()
            && t.n
                .is_none_or(|ns| ns.iter().all(|&m| same_normal(m, ns[0])))
    };
    let joins = |s: usize, t: usize| {
        let (a, b) = (&triangles[s], &triangles[t]);
        if mesh_of[s] != mesh_of[t]
            || a.material != b.material
            || !constant(a)
            || !constant(b)
            || a.ng.dot(b.ng) <= 0.0
        {
            return false;
        }
        match (a.n, b.n) {
            (None, None) => {}
            (Some(na), Some(nb)) if same_normal(na[0], nb[0]) => {}
            _ => return false,
        }
        let tol = tolerance(a.v.into_iter().chain(b.v), scene);
        // A texture continues across the edge only where both texture coordinates do.
        match (a.uv, b.uv) {
            (None, None) => {}
            (Some(ua), Some(ub))
                if ua.same(&ub, scale_of(a.v.into_iter().chain(b.v)), TOLERANCE) => {}
            _ => return false,
        }
        within_plane(&[a, b], tol)
    };
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    // The edges one mesh runs once each way (other meshes may run them too: a floor's edge
    // where a wall passes through it), tested in parallel; joined in the order of the edges,
    // so that the regions do not depend on hashing or threads.
    let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(n * 3 / 2);
    for e in runs.edges() {
        match *e {
            [s, t] if s.forward != t.forward => pairs.push((s.triangle(), t.triangle())),
            [_, _] => {}
            _ => pairs.extend(manifold_pairs(e, &mesh_of)),
        }
    }
    let join: Vec<bool> = pairs
        .par_iter()
        .map(|&(s, t)| joins(s as usize, t as usize))
        .collect();
    for (&(s, t), _) in pairs.iter().zip(&join).filter(|(_, &j)| j) {
        let (a, b) = (find(&mut parent, s), find(&mut parent, t));
        if a != b {
            parent[a.max(b) as usize] = a.min(b);
        }
    }
    let root: Vec<u32> = (0..n as u32).map(|t| find(&mut parent, t)).collect();
    let mut members: HashMap<u32, Vec<u32>> = HashMap::default();
    for (t, &r) in root.iter().enumerate() {
        members.entry(r).or_default().push(t as u32);
    }
    let mut regions: Vec<Vec<u32>> = members.into_values().filter(|m| m.len() >= 2).collect();
    regions.sort_unstable_by_key(|m| m[0]);
    // Step 1: regions and their loops.
    let mut loops: Vec<Option<Vec<Vec<u32>>>> = regions
        .par_iter()
        .map(|m| {
            region_loop(
                m, &corners, &runs, &root, &mesh_of, triangles, &points, scene,
            )
        })
        .collect();
    let mut stats = RemeshStats {
        input: n,
        ..RemeshStats::default()
    };
    // Steps 2 and 3, until every accepted loop can be cut.
    let cut: Vec<Option<Vec<[u32; 3]>>> = loop {
        let merged: Vec<bool> = {
            let mut m = vec![false; n];
            for (r, l) in regions.iter().zip(&loops) {
                if l.is_some() {
                    for &t in r {
                        m[t as usize] = true;
                    }
                }
            }
            m
        };
        let kept = kept_corners(&loops, &corners, &merged, &points, scene);
        let cuts: Vec<Option<Vec<[u32; 3]>>> = regions
            .iter()
            .zip(&loops)
            .map(|(r, l)| {
                let outlines: Vec<Vec<u32>> = l
                    .as_ref()?
                    .iter()
                    .map(|l| l.iter().copied().filter(|&v| kept[v as usize]).collect())
                    .collect();
                ear_clip(&outlines, &points, triangles[r[0] as usize].ng, scene)
            })
            .collect();
        let mut failed = false;
        for (l, c) in loops.iter_mut().zip(&cuts) {
            if l.is_some() && c.is_none() {
                *l = None;
                failed = true;
            }
        }
        if !failed {
            break cuts;
        }
    };
    // The output: each mesh's unmerged triangles in order, each region's new triangles where
    // its first triangle was.
    let mut first_of: HashMap<u32, usize> = HashMap::default();
    let mut merged = vec![false; n];
    for (k, (r, c)) in regions.iter().zip(&cut).enumerate() {
        if c.is_some() {
            stats.regions += 1;
            first_of.insert(r[0], k);
            for &t in r {
                merged[t as usize] = true;
            }
        } else {
            stats.rejected += 1;
        }
    }
    let mut out = Vec::with_capacity(n);
    let mut sizes = vec![0usize; mesh_sizes.len()];
    for t in 0..n {
        let src = &triangles[t];
        if !merged[t] {
            out.push(canonical(src.clone()));
            sizes[mesh_of[t] as usize] += 1;
            continue;
        }
        let Some(&k) = first_of.get(&(t as u32)) else {
            continue;
        };
        for tri in cut[k].as_ref().expect("a merged region is cut") {
            let v = tri.map(|i| points[i as usize]);
            let ng = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
            out.push(canonical(Triangle {
                v,
                n: src.n.map(|ns| [ns[0]; 3]),
                ng,
                material: src.material,
                uv: src.uv,
            }));
            sizes[mesh_of[t] as usize] += 1;
        }
    }
    stats.output = out.len();
    stats.seconds = t0.elapsed().as_secs_f64();
    Remeshed {
        triangles: out,
        mesh_sizes: sizes,
        stats,
    }
}

/// Per mesh, the two triangles that run edge `e` (its runs) once each way, where no other
/// triangle of that mesh runs it.
fn manifold_pairs(e: &[Run], mesh_of: &[u32]) -> Vec<(u32, u32)> {
    let mesh = |r: &Run| mesh_of[r.triangle() as usize];
    let mut out = Vec::new();
    for (i, s) in e.iter().enumerate() {
        if e[..i].iter().any(|r| mesh(r) == mesh(s)) {
            continue; // its mesh is done
        }
        let same: Vec<&Run> = e.iter().filter(|r| mesh(r) == mesh(s)).collect();
        if let [a, b] = same[..] {
            if a.forward != b.forward {
                out.push((a.triangle(), b.triangle()));
            }
        }
    }
    out
}

/// Each undirected edge of the welded triangles, (lower id, higher id), with the triangles that
/// run it: one entry per run, sorted by edge and then by corner, and per corner (`3t + k`, the
/// edge from corner `k` of triangle `t`) where its edge's runs begin. A sort, not a map of
/// lists, and no search afterwards (on 309k triangles the whole merge went from 0.75–1.18 s
/// to 0.14–0.2 s with this, FxHash and its joins and loops in parallel, session 28).
struct EdgeRuns {
    runs: Vec<Run>,
    start: Vec<u32>,
}

/// One run of an edge: the edge (lower id, higher id), the corner `3t + k` whose edge it is,
/// and whether it runs forward (from the lower id).
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct Run {
    edge: (u32, u32),
    corner: u32,
    forward: bool,
}

impl Run {
    fn triangle(&self) -> u32 {
        self.corner / 3
    }
}

impl EdgeRuns {
    fn new(corners: &[[u32; 3]]) -> Self {
        let mut runs = Vec::with_capacity(corners.len() * 3);
        for (t, c) in corners.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (c[k], c[(k + 1) % 3]);
                if a != b {
                    runs.push(Run {
                        edge: (a.min(b), a.max(b)),
                        corner: (3 * t + k) as u32,
                        forward: a < b,
                    });
                }
            }
        }
        runs.par_sort_unstable();
        let mut start = vec![u32::MAX; corners.len() * 3];
        let mut i = 0;
        for group in runs.chunk_by(|x, y| x.edge == y.edge) {
            for r in group {
                start[r.corner as usize] = i as u32;
            }
            i += group.len();
        }
        Self { runs, start }
    }

    /// The runs of each edge, in order of the edges.
    fn edges(&self) -> impl Iterator<Item = &[Run]> {
        self.runs.chunk_by(|x, y| x.edge == y.edge)
    }

    /// The runs of the edge from corner `k` of triangle `t` (none if it has one vertex).
    fn of(&self, t: u32, k: usize) -> &[Run] {
        let Some(&i) = self
            .start
            .get(3 * t as usize + k)
            .filter(|&&i| i != u32::MAX)
        else {
            return &[];
        };
        let rest = &self.runs[i as usize..];
        let e = rest[0].edge;
        &rest[..rest.iter().take_while(|r| r.edge == e).count()]
    }
}

/// `t` with its corners turned (not reordered) so that the least by coordinates comes first,
/// and its normal computed from them: the same triangle, whichever corner it was given from.
fn canonical(mut t: Triangle) -> Triangle {
    let k = (0..3).fold(0, |k, i| {
        if by_coordinates(t.v[i], t.v[k]).is_lt() {
            i
        } else {
            k
        }
    });
    t.v.rotate_left(k);
    if let Some(n) = &mut t.n {
        n.rotate_left(k);
    }
    let ng = (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]).normalize();
    if ng.is_finite() {
        t.ng = ng;
    }
    t
}

/// The boundary loops of the region `members` (vertex ids in the order the triangles run
/// them): the outer one first, then its holes'; `None` when the region is not one flat
/// polygon (perhaps with holes).
#[allow(clippy::too_many_arguments)]
fn region_loop(
    members: &[u32],
    corners: &[[u32; 3]],
    runs: &EdgeRuns,
    root: &[u32],
    mesh_of: &[u32],
    triangles: &[Triangle],
    points: &[DVec3],
    scene: f64,
) -> Option<Vec<Vec<u32>>> {
    let r = root[members[0] as usize];
    // All corners on the region's plane, and one shading normal (each join compared two
    // neighbours only: neither may drift along a chain).
    let tris: Vec<&Triangle> = members.iter().map(|&t| &triangles[t as usize]).collect();
    let tol = tolerance(tris.iter().flat_map(|t| t.v), scene);
    if !within_plane(&tris, tol) {
        return None;
    }
    if let Some(n0) = tris[0].n {
        if !tris.iter().all(|t| {
            t.n.is_some_and(|n| n.iter().all(|&m| same_normal(m, n0[0])))
        }) {
            return None;
        }
    }
    // Directed boundary edges, one leaving each boundary vertex.
    let mut next: HashMap<u32, u32> = HashMap::default();
    for &t in members {
        let c = corners[t as usize];
        for k in 0..3 {
            let (a, b) = (c[k], c[(k + 1) % 3]);
            let faces = runs.of(t, k);
            let in_region = |f: &&Run| root[f.triangle() as usize] == r;
            let mut own = faces.iter().filter(in_region);
            match (own.next(), own.next(), own.next()) {
                // A boundary edge.
                (Some(_), None, _) => {
                    if next.insert(a, b).is_some() {
                        return None; // pinched: two boundary edges leave one corner
                    }
                }
                // An edge inside: run once each way by the region's triangles, and by no other
                // triangle of their mesh (another mesh's edge may lie on it: no T-junction can
                // open there, as none does where a box stands on a floor).
                (Some(x), Some(y), None)
                    if x.forward != y.forward
                        && faces.iter().all(|f| {
                            in_region(&f) || mesh_of[f.triangle() as usize] != mesh_of[t as usize]
                        }) => {}
                _ => return None,
            }
        }
    }
    // The loops, each from its least point (by coordinates, not ids), so that the cut depends
    // on the polygon alone, not on the order its triangles came in; in order of those points.
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable_by(|a, b| by_coordinates(points[*a as usize], points[*b as usize]));
    let mut on_loop: FxHashSet<u32> = FxHashSet::default();
    let mut loops: Vec<Vec<u32>> = Vec::new();
    for start in starts {
        if !on_loop.insert(start) {
            continue;
        }
        let mut outline = vec![start];
        let mut v = next[&start];
        while v != start {
            if !on_loop.insert(v) {
                return None; // a path that does not close (cannot happen: one edge out, one in)
            }
            outline.push(v);
            v = *next.get(&v)?;
        }
        loops.push(outline);
    }
    // The outer loop runs counter-clockwise seen from the normal (as the triangles do), the
    // holes' loops clockwise: exactly one turns positively.
    let normal = tris[0].ng;
    let turn = |l: &[u32]| {
        let (m, o) = (l.len(), points[l[0] as usize]);
        let at = |i: usize| points[l[i % m] as usize] - o;
        (1..m)
            .map(|i| at(i).cross(at(i + 1)))
            .sum::<DVec3>()
            .dot(normal)
    };
    let outer: Vec<usize> = (0..loops.len())
        .filter(|&k| turn(&loops[k]) > 0.0)
        .collect();
    let [outer] = outer[..] else {
        return None;
    };
    loops.swap(0, outer);
    loops[1..]
        .sort_unstable_by(|a, b| by_coordinates(points[a[0] as usize], points[b[0] as usize]));
    Some(loops)
}

/// Whether `x` lies on the line through `p` and `q`, to the tolerance of a scene whose largest
/// coordinate is `scene` (any `x`, when `p` and `q` are one point).
fn on_line(p: DVec3, q: DVec3, x: DVec3, scene: f64) -> bool {
    let d = q - p;
    d.cross(x - p).length() <= tolerance([p, q, x], scene) * d.length()
}

/// Whether `x` lies within the tolerance of the segment from `p` to `q`.
fn near_segment(p: DVec3, q: DVec3, x: DVec3, scene: f64) -> bool {
    let d = q - p;
    let t = ((x - p).dot(d) / d.length_squared()).clamp(0.0, 1.0);
    t.is_finite() && (x - (p + d * t)).length() <= tolerance([p, q, x], scene)
}

/// Whether `v` lies between `p` and `q` on the line through them, to the tolerance: a
/// straight-through point of an outline.
fn straight(p: DVec3, v: DVec3, q: DVec3, scene: f64) -> bool {
    p != q && on_line(p, q, v, scene) && (v - p).dot(q - v) > 0.0
}

/// Which vertices stay corners of the merged outlines (see the module doc, step 2).
fn kept_corners(
    loops: &[Option<Vec<Vec<u32>>>],
    corners: &[[u32; 3]],
    merged: &[bool],
    points: &[DVec3],
    scene: f64,
) -> Vec<bool> {
    let mut pinned = vec![false; points.len()];
    for (t, c) in corners.iter().enumerate() {
        if !merged[t] {
            for &v in c {
                pinned[v as usize] = true;
            }
        }
    }
    // Per vertex, its neighbours on each accepted loop through it.
    let mut seen: Vec<Vec<(u32, u32)>> = vec![Vec::new(); points.len()];
    for l in loops.iter().flatten().flatten() {
        let m = l.len();
        for i in 0..m {
            seen[l[i] as usize].push((l[(i + m - 1) % m], l[(i + 1) % m]));
        }
    }
    let straight = |p: DVec3, v: DVec3, q: DVec3| straight(p, v, q, scene);
    let mut keep: Vec<bool> = (0..points.len())
        .map(|v| {
            let s = &seen[v];
            if pinned[v] || s.is_empty() || s.len() > 2 {
                return true;
            }
            let (p, q) = s[0];
            if s.len() == 2 && !(s[1] == (q, p) || s[1] == (p, q)) {
                return true;
            }
            !straight(points[p as usize], points[v], points[q as usize])
        })
        .collect();
    // Each run of dropped points against its chord.
    for l in loops.iter().flatten().flatten() {
        let m = l.len();
        let Some(first) = (0..m).find(|&i| keep[l[i] as usize]) else {
            // No corner at all: not a polygon; keep everything.
            for &v in l {
                keep[v as usize] = true;
            }
            continue;
        };
        let mut i = first;
        loop {
            let mut j = (i + 1) % m;
            while !keep[l[j] as usize] {
                j = (j + 1) % m;
            }
            let (a, b) = (points[l[i] as usize], points[l[j] as usize]);
            let mut k = (i + 1) % m;
            let mut ok = true;
            while k != j {
                ok &= straight(a, points[l[k] as usize], b);
                k = (k + 1) % m;
            }
            if !ok {
                let mut k = (i + 1) % m;
                while k != j {
                    keep[l[k] as usize] = true;
                    k = (k + 1) % m;
                }
            }
            i = j;
            if i == first {
                break;
            }
        }
    }
    keep
}

/// Cuts the polygon `outlines` — its outer loop (vertex ids, running counter-clockwise seen
/// from the side `normal` points to), then its holes' (clockwise) — into triangles of the same
/// orientation: each hole is first joined to the outer loop by a bridge (the shortest segment
/// from its rightmost corner to a corner it sees, crossing and touching no edge), and the one
/// loop then cut by ear clipping with exact orientation tests. `None` when it cannot (a
/// polygon that is not simple, no bridge found, too large).
fn ear_clip(
    outlines: &[Vec<u32>],
    points: &[DVec3],
    normal: DVec3,
    scene: f64,
) -> Option<Vec<[u32; 3]>> {
    let total: usize = outlines.iter().map(Vec::len).sum();
    if outlines.iter().any(|l| l.len() < 3) || total > MAX_LOOP {
        return None;
    }
    // Project along the normal's largest axis, keeping the orientation.
    let axis = normal.abs().max_position();
    let flip = normal[axis] < 0.0;
    let project = |v: u32| {
        let p = points[v as usize];
        let (x, y) = match axis {
            0 => (p.y, p.z),
            1 => (p.z, p.x),
            _ => (p.x, p.y),
        };
        DVec2::new(x, if flip { -y } else { y })
    };
    let at = |v: u32| points[v as usize];
    let in_line = |p: u32, q: u32, x: u32| on_line(at(p), at(q), at(x), scene);
    let outline = bridged(outlines, &project, &in_line)?;
    let m = outline.len();
    let p2: Vec<DVec2> = outline.iter().map(|&v| project(v)).collect();
    let o = |a: usize, b: usize, c: usize| {
        orient2d(p2[a].to_array(), p2[b].to_array(), p2[c].to_array())
    };
    let mut prev: Vec<usize> = (0..m).map(|i| (i + m - 1) % m).collect();
    let mut next: Vec<usize> = (0..m).map(|i| (i + 1) % m).collect();
    let mut left = m;
    let mut out: Vec<[usize; 3]> = Vec::with_capacity(m - 2);
    let convex =
        |prev: &[usize], next: &[usize], i: usize| o(prev[i], i, next[i]) == Sign::Positive;
    let mut i = 0;
    let mut since = 0;
    while left > 3 {
        if since > left {
            return None; // no ear found in a full turn
        }
        let (a, c) = (prev[i], next[i]);
        // No ear of three corners in a row (to the tolerance: a corner kept on a straight run,
        // the corners of holes in a row): it would be a sliver whose normal is rounding.
        let ear = convex(&prev, &next, i) && !in_line(outline[a], outline[c], outline[i]) && {
            // No other remaining corner that is not strictly convex inside or on the ear, and
            // none within the tolerance of its cut a–c (it would be left in a row with a and
            // c, a sliver to come); a bridge's ends appear twice: their second copies are the
            // ear's own corners.
            let mut k = next[c];
            let mut clear = true;
            while k != a {
                let own = [outline[a], outline[i], outline[c]].contains(&outline[k]);
                let inside = !convex(&prev, &next, k)
                    && o(a, i, k) != Sign::Negative
                    && o(i, c, k) != Sign::Negative
                    && o(c, a, k) != Sign::Negative;
                if !own
                    && (inside
                        || near_segment(at(outline[a]), at(outline[c]), at(outline[k]), scene))
                {
                    clear = false;
                    break;
                }
                k = next[k];
            }
            clear
        };
        if ear {
            out.push([a, i, c]);
            next[a] = c;
            prev[c] = a;
            left -= 1;
            since = 0;
            i = a;
        } else {
            i = c;
            since += 1;
        }
    }
    let (a, c) = (prev[i], next[i]);
    if o(a, i, c) != Sign::Positive {
        return None;
    }
    out.push([a, i, c]);
    // Every triangle turned as the polygon: not a sliver of points in a row.
    let turned = |t: &[usize; 3]| {
        let [a, b, c] = t.map(|k| at(outline[k]));
        (b - a).cross(c - a).normalize_or_zero().dot(normal) > 0.999
    };
    if !out.iter().all(turned) {
        return None;
    }
    // The polygon's area is the triangles' (a self-overlapping outline would not add up); the
    // bridges, run once each way, add nothing to it.
    let area = |t: &[usize; 3]| (p2[t[1]] - p2[t[0]]).perp_dot(p2[t[2]] - p2[t[0]]);
    let sum: f64 = out.iter().map(area).sum();
    let poly: f64 = (0..m).map(|i| p2[i].perp_dot(p2[(i + 1) % m])).sum();
    if (sum - poly).abs() > 1e-9 * poly.abs() || poly <= 0.0 {
        return None;
    }
    Some(out.iter().map(|t| t.map(|k| outline[k])).collect())
}

/// The outer loop `outlines[0]` with each hole `outlines[1..]` spliced in by a bridge: a loop
/// that runs the outer boundary, along a bridge, once round the hole and back along the bridge.
/// Holes are taken rightmost first (by their rightmost corner in the projection `project`);
/// each bridge is the shortest from that corner to a corner of the loop so far that leaves
/// both ends into the polygon, not along an edge there (`in_line(p, q, x)`: `x` on the line
/// through `p` and `q`), and crosses or touches no edge of the loop or of a hole.
fn bridged(
    outlines: &[Vec<u32>],
    project: &dyn Fn(u32) -> DVec2,
    in_line: &dyn Fn(u32, u32, u32) -> bool,
) -> Option<Vec<u32>> {
    let mut outline = outlines[0].clone();
    if outlines.len() == 1 {
        return Some(outline);
    }
    let right = |l: &[u32]| {
        (0..l.len())
            .max_by(|&a, &b| {
                let (p, q) = (project(l[a]), project(l[b]));
                p.x.total_cmp(&q.x).then(p.y.total_cmp(&q.y))
            })
            .expect("a loop has corners")
    };
    let mut holes: Vec<(usize, &Vec<u32>)> = outlines[1..].iter().map(|h| (right(h), h)).collect();
    holes.sort_by(|(a, h), (b, g)| {
        let (p, q) = (project(h[*a]), project(g[*b]));
        q.x.total_cmp(&p.x).then(q.y.total_cmp(&p.y))
    });
    // Work grows as holes × corners × edges: a budget, past which the region stays.
    let mut budget: u64 = 50_000_000;
    let sign = |a: DVec2, b: DVec2, c: DVec2| orient2d(a.to_array(), b.to_array(), c.to_array());
    // Whether `t` lies strictly inside the polygon's angle at `x` (between the edges from
    // `p` and to `n`, the polygon on their left).
    let in_cone = |p: DVec2, x: DVec2, n: DVec2, t: DVec2| {
        let (l1, l2) = (
            sign(p, x, t) == Sign::Positive,
            sign(x, n, t) == Sign::Positive,
        );
        if sign(p, x, n) == Sign::Positive {
            l1 && l2
        } else {
            l1 || l2
        }
    };
    // Whether segments a–b and c–d meet (touching counts).
    let meet = |a: DVec2, b: DVec2, c: DVec2, d: DVec2| {
        let (s1, s2) = (sign(a, b, c), sign(a, b, d));
        let (s3, s4) = (sign(c, d, a), sign(c, d, b));
        !((s1 == s2 && s1 != Sign::Zero) || (s3 == s4 && s3 != Sign::Zero))
    };
    for (k, (hi, hole)) in holes.iter().enumerate() {
        let m = hole.len();
        let h = hole[*hi];
        let hp = project(h);
        let (h_prev, h_next) = (project(hole[(hi + m - 1) % m]), project(hole[(hi + 1) % m]));
        let n = outline.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| {
            let (p, q) = (project(outline[a]), project(outline[b]));
            (p - hp)
                .length_squared()
                .total_cmp(&(q - hp).length_squared())
                .then(p.x.total_cmp(&q.x))
                .then(p.y.total_cmp(&q.y))
        });
        let edges_of = |l: &[u32]| {
            let m = l.len();
            (0..m)
                .map(move |i| (l[i], l[(i + 1) % m]))
                .collect::<Vec<_>>()
        };
        let mut edges = edges_of(&outline);
        for (_, g) in &holes[k..] {
            edges.extend(edges_of(g));
        }
        let found = order.into_iter().find(|&vi| {
            let v = outline[vi];
            let vp = project(v);
            if vp == hp {
                return false;
            }
            let (vp_id, vn_id) = (outline[(vi + n - 1) % n], outline[(vi + 1) % n]);
            let (v_prev, v_next) = (project(vp_id), project(vn_id));
            if !in_cone(v_prev, vp, v_next, hp) || !in_cone(h_prev, hp, h_next, vp) {
                return false;
            }
            // Not along an edge at either end (holes in a row would make the bridge run on
            // their sides, and the ears there slivers of points in a row).
            let (hp_id, hn_id) = (hole[(hi + m - 1) % m], hole[(hi + 1) % m]);
            if in_line(hp_id, h, v)
                || in_line(h, hn_id, v)
                || in_line(vp_id, v, h)
                || in_line(v, vn_id, h)
            {
                return false;
            }
            budget = budget.saturating_sub(edges.len() as u64);
            edges.iter().all(|&(a, b)| {
                a == v || a == h || b == v || b == h || !meet(vp, hp, project(a), project(b))
            })
        });
        if budget == 0 {
            return None;
        }
        let vi = found?;
        // ..., v, h, (round the hole), h, v, ...
        let mut joined = Vec::with_capacity(n + m + 2);
        joined.extend_from_slice(&outline[..=vi]);
        joined.extend((0..=m).map(|j| hole[(hi + j) % m]));
        joined.extend_from_slice(&outline[vi..]);
        outline = joined;
    }
    Some(outline)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri(v: [DVec3; 3], material: usize) -> Triangle {
        let ng = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        Triangle {
            v,
            n: None,
            ng,
            material,
            uv: None,
        }
    }

    /// Every triangle split into four at its edges' midpoints, `k` times.
    fn subdivide(tris: &[Triangle], k: u32) -> Vec<Triangle> {
        let mut out = tris.to_vec();
        for _ in 0..k {
            out = out
                .iter()
                .flat_map(|t| {
                    let [a, b, c] = t.v;
                    let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
                    [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
                        .map(|v| tri(v, t.material))
                })
                .collect();
        }
        out
    }

    fn unit_cube() -> Vec<Triangle> {
        let p = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
        let quads = [
            [p(0., 0., 0.), p(0., 1., 0.), p(1., 1., 0.), p(1., 0., 0.)],
            [p(0., 0., 1.), p(1., 0., 1.), p(1., 1., 1.), p(0., 1., 1.)],
            [p(0., 0., 0.), p(1., 0., 0.), p(1., 0., 1.), p(0., 0., 1.)],
            [p(0., 1., 0.), p(0., 1., 1.), p(1., 1., 1.), p(1., 1., 0.)],
            [p(0., 0., 0.), p(0., 0., 1.), p(0., 1., 1.), p(0., 1., 0.)],
            [p(1., 0., 0.), p(1., 1., 0.), p(1., 1., 1.), p(1., 0., 1.)],
        ];
        quads
            .iter()
            .flat_map(|q| [tri([q[0], q[1], q[2]], 0), tri([q[0], q[2], q[3]], 0)])
            .collect()
    }

    fn area(tris: &[Triangle]) -> f64 {
        tris.iter()
            .map(|t| 0.5 * (t.v[1] - t.v[0]).cross(t.v[2] - t.v[0]).length())
            .sum()
    }

    /// A cube subdivided 4^k times merges back to two triangles a face, closed, with its area
    /// and its faces' orientations.
    #[test]
    fn a_subdivided_cube_merges_back_to_its_faces() {
        let cube = unit_cube();
        for k in 0..5 {
            let fine = subdivide(&cube, k);
            let r = merge_flat(&fine, &[fine.len()]);
            assert_eq!(r.triangles.len(), 12, "k = {k}");
            assert_eq!(r.mesh_sizes, vec![12]);
            assert!((area(&r.triangles) - 6.0).abs() < 1e-12);
            let c = crate::connectivity::Connectivity::new(&r.triangles, &r.mesh_sizes);
            assert!(c.closed.iter().all(|&b| b), "k = {k}: not closed");
            assert_eq!(c.open_edges, 0);
            for t in &r.triangles {
                // Outward: the normal points away from the cube's centre.
                let centre = (t.v[0] + t.v[1] + t.v[2]) / 3.0;
                assert!(t.ng.dot(centre - DVec3::splat(0.5)) > 0.0);
            }
        }
    }

    /// What is not one flat polygon stays: another material, a bend, a vertex another mesh
    /// uses (kept as a corner, so no T-junction appears).
    #[test]
    fn what_is_not_flat_or_not_simple_stays() {
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let quad = |x0: f64, y0: f64, x1: f64, y1: f64, m: usize| {
            vec![
                tri([p(x0, y0), p(x1, y0), p(x1, y1)], m),
                tri([p(x0, y0), p(x1, y1), p(x0, y1)], m),
            ]
        };
        // Two materials: nothing merges across, each quad is already minimal.
        let mut two = quad(0., 0., 1., 1., 0);
        two.extend(quad(1., 0., 2., 1., 1));
        let r = merge_flat(&two, &[4]);
        assert_eq!(r.triangles.len(), 4);
        // Bent by 1e-4 along x = 0.5 (ten times the tolerance at the far edge): two regions,
        // two triangles each, sharing the crease (one edge: no T-junction).
        let mut bent = subdivide(&quad(0., 0., 1., 1., 0), 2);
        let lift =
            |v: DVec3| DVec3::new(v.x, v.y, if v.x > 0.5 { 2e-4 * (v.x - 0.5) } else { 0.0 });
        for t in &mut bent {
            *t = tri(t.v.map(lift), 0);
        }
        let r = merge_flat(&bent, &[bent.len()]);
        assert_eq!((r.triangles.len(), r.stats.regions), (4, 2));
        let c = crate::connectivity::Connectivity::new(&r.triangles, &r.mesh_sizes);
        assert_eq!(c.open_edges, 6);
        assert!((area(&r.triangles) - area(&bent)).abs() < 1e-12);
        // One corner lifted by 1e-4 (ten times the tolerance): its two triangles stay as they
        // are, and the flat rest merges around them.
        let mut corner = subdivide(&quad(0., 0., 1., 1., 0), 2);
        let top = DVec3::new(1.0, 1.0, 1e-4);
        for t in &mut corner {
            *t = tri(t.v.map(|v| if v == p(1., 1.) { top } else { v }), 0);
        }
        let r = merge_flat(&corner, &[corner.len()]);
        let lifted: Vec<_> = r.triangles.iter().filter(|t| t.v.contains(&top)).collect();
        assert_eq!(lifted.len(), 2);
        assert!(lifted.iter().all(|t| area(&[(*t).clone()]) < 0.04));
        assert_eq!(r.stats.regions, 1);
        assert!(r.triangles.len() < 10, "{:?}", r.stats);
        assert!((area(&r.triangles) - area(&corner)).abs() < 1e-12);
        // A second mesh touching the subdivided quad's edge midpoint (a triangle standing on
        // it): the midpoint stays a corner of the merged quad.
        let fine = subdivide(&quad(0., 0., 1., 1., 0), 1);
        let mut both = fine.clone();
        both.push(tri(
            [p(0.5, 0.0), DVec3::new(0.5, 0.0, 1.0), p(0.4, -0.5)],
            0,
        ));
        let r = merge_flat(&both, &[fine.len(), 1]);
        assert_eq!(r.mesh_sizes[1], 1);
        let merged = &r.triangles[..r.mesh_sizes[0]];
        assert!(merged.iter().any(|t| t.v.contains(&p(0.5, 0.0))));
        assert!((area(merged) - 1.0).abs() < 1e-12);
    }

    /// How many of `tris` (in the plane z = 0) hold the point (x, y) strictly inside.
    fn cover(tris: &[Triangle], x: f64, y: f64) -> usize {
        let q = DVec2::new(x, y);
        tris.iter()
            .filter(|t| {
                let v = t.v.map(|p| DVec2::new(p.x, p.y));
                let s = (v[1] - v[0]).perp_dot(v[2] - v[0]).signum();
                (0..3).all(|k| s * (v[(k + 1) % 3] - v[k]).perp_dot(q - v[k]) > 0.0)
            })
            .count()
    }

    /// Regions with holes are bridged: a ring of eight quads becomes eight triangles (eight
    /// corners, one hole), a plate with three square holes, cut 4² times, twenty; every point
    /// of the plate is covered once, none in a hole. Holes that touch at a corner (a pinched
    /// outline) stay as triangles.
    #[test]
    fn regions_with_holes_are_bridged() {
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let quads = |cells: &[(i32, i32)]| {
            let mut out = Vec::new();
            for &(i, j) in cells {
                let (x0, y0, x1, y1) = (
                    f64::from(i),
                    f64::from(j),
                    f64::from(i + 1),
                    f64::from(j + 1),
                );
                out.push(tri([p(x0, y0), p(x1, y0), p(x1, y1)], 0));
                out.push(tri([p(x0, y0), p(x1, y1), p(x0, y1)], 0));
            }
            out
        };
        let grid = |n: i32, holes: &[(i32, i32)]| {
            let cells: Vec<(i32, i32)> = (0..n)
                .flat_map(|j| (0..n).map(move |i| (i, j)))
                .filter(|c| !holes.contains(c))
                .collect();
            quads(&cells)
        };
        let check = |tris: &[Triangle], n: i32, holes: &[(i32, i32)], expect: usize| {
            let r = merge_flat(tris, &[tris.len()]);
            assert_eq!(
                (r.triangles.len(), r.stats.regions),
                (expect, 1),
                "{:?}",
                r.stats
            );
            assert!((area(&r.triangles) - area(tris)).abs() < 1e-9);
            assert!(r.triangles.iter().all(|t| t.ng.z > 0.0));
            for j in 0..4 * n {
                for i in 0..4 * n {
                    let (x, y) = ((f64::from(i) + 0.37) / 4.0, (f64::from(j) + 0.61) / 4.0);
                    let hole = holes.contains(&(x.floor() as i32, y.floor() as i32));
                    assert_eq!(cover(&r.triangles, x, y), usize::from(!hole), "({x}, {y})");
                }
            }
        };
        check(&grid(3, &[(1, 1)]), 3, &[(1, 1)], 8);
        let holes = [(1, 1), (4, 1), (2, 4)];
        check(&subdivide(&grid(6, &holes), 2), 6, &holes, 20);
        // An L-shaped hole and a hole in a notch of the outline.
        let holes = [(1, 1), (2, 1), (1, 2), (4, 3)];
        let mut plate = grid(6, &holes);
        plate.retain(|t| !(t.v.iter().all(|v| v.x >= 5.0 && v.y >= 2.0 && v.y <= 4.0)));
        let r = merge_flat(&plate, &[plate.len()]);
        assert_eq!(r.stats.regions, 1, "{:?}", r.stats);
        assert!((area(&r.triangles) - area(&plate)).abs() < 1e-9);
        for j in 0..24 {
            for i in 0..24 {
                let (x, y) = ((f64::from(i) + 0.37) / 4.0, (f64::from(j) + 0.61) / 4.0);
                assert_eq!(cover(&r.triangles, x, y), cover(&plate, x, y), "({x}, {y})");
            }
        }
        // Holes in rows on a turned plate, its corners rounded to nine digits: corners of
        // neighbouring holes lie in a row to rounding, and no triangle may be a sliver of
        // them (its normal would be rounding). 11 × 11 cells, 5 × 5 holes: 4 + 100 corners.
        let turn = glam::DQuat::from_euler(glam::EulerRot::YXZ, 0.52, 0.35, 0.1);
        let nine = |x: f64| format!("{x:.8e}").parse::<f64>().unwrap();
        let holes: Vec<(i32, i32)> = (0..5)
            .flat_map(|j| (0..5).map(move |i| (2 * i + 1, 2 * j + 1)))
            .collect();
        let plate: Vec<Triangle> = subdivide(&grid(11, &holes), 1)
            .iter()
            .map(|t| tri(t.v.map(|v| (turn * v).to_array().map(nine).into()), 0))
            .collect();
        let r = merge_flat(&plate, &[plate.len()]);
        assert_eq!((r.triangles.len(), r.stats.regions), (104 + 50 - 2, 1));
        let n = turn * DVec3::Z;
        assert!(r.triangles.iter().all(|t| t.ng.dot(n) > 1.0 - 1e-9));
        assert!((area(&r.triangles) - area(&plate)).abs() < 1e-6);
        // Two holes meeting at a corner: the region's outline is pinched there.
        let pinched = grid(4, &[(1, 1), (2, 2)]);
        let r = merge_flat(&pinched, &[pinched.len()]);
        assert_eq!((r.triangles.len(), r.stats.rejected), (pinched.len(), 1));
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
        /// Any plate of unit cells, some cells missing (holes, notches, pinches), turned and
        /// rounded to nine digits, cut twice: the merged triangles cover exactly what the
        /// given ones cover, each point once, all turned as the plate.
        #[test]
        fn merged_plates_cover_what_was_given(
            n in 2i32..8,
            missing in proptest::collection::vec(proptest::bool::weighted(0.3), 64),
            angles in (0.0f64..3.0, 0.0f64..3.0, 0.0f64..3.0),
        ) {
            let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
            let mut plate = Vec::new();
            for j in 0..n {
                for i in 0..n {
                    if missing[(j * 8 + i) as usize] {
                        continue;
                    }
                    let (x0, y0) = (f64::from(i), f64::from(j));
                    plate.push(tri([p(x0, y0), p(x0 + 1., y0), p(x0 + 1., y0 + 1.)], 0));
                    plate.push(tri([p(x0, y0), p(x0 + 1., y0 + 1.), p(x0, y0 + 1.)], 0));
                }
            }
            proptest::prop_assume!(!plate.is_empty());
            let turn = glam::DQuat::from_euler(glam::EulerRot::YXZ, angles.0, angles.1, angles.2);
            let nine = |x: f64| format!("{x:.8e}").parse::<f64>().unwrap();
            let given: Vec<Triangle> = subdivide(&plate, 2)
                .iter()
                .map(|t| tri(t.v.map(|v| (turn * v).to_array().map(nine).into()), 0))
                .collect();
            let r = merge_flat(&given, &[given.len()]);
            let back = |ts: &[Triangle]| -> Vec<Triangle> {
                ts.iter().map(|t| tri(t.v.map(|v| turn.inverse() * v), 0)).collect()
            };
            let (before, after) = (back(&given), back(&r.triangles));
            let normal = turn * DVec3::Z;
            proptest::prop_assert!(r.triangles.iter().all(|t| t.ng.dot(normal) > 0.999));
            for j in 0..4 * n {
                for i in 0..4 * n {
                    let (x, y) = ((f64::from(i) + 0.37) / 4.0, (f64::from(j) + 0.61) / 4.0);
                    proptest::prop_assert_eq!(cover(&after, x, y), cover(&before, x, y), "({}, {})", x, y);
                }
            }
        }
    }

    /// Vertex normals: one vector at every corner (here tilted off the face, as a file with
    /// rounded normals has them) merges and is carried; a corner with another normal keeps
    /// its triangles.
    #[test]
    fn constant_vertex_normals_are_carried() {
        let p = |x: f64, y: f64| DVec3::new(x, y, 0.0);
        let quad = vec![
            tri([p(0., 0.), p(1., 0.), p(1., 1.)], 0),
            tri([p(0., 0.), p(1., 1.), p(0., 1.)], 0),
        ];
        let tilt = DVec3::new(1e-4, 0.0, 1.0).normalize();
        let mut fine = subdivide(&quad, 2);
        for t in &mut fine {
            t.n = Some([tilt; 3]);
        }
        let r = merge_flat(&fine, &[fine.len()]);
        assert_eq!(r.triangles.len(), 2);
        assert!(r.triangles.iter().all(|t| t.n == Some([tilt; 3])));
        // A normal 2e-4 rad off the others at one corner (1 - cos = 2e-8) is another normal.
        let centre = p(0.5, 0.5);
        let other = DVec3::new(3e-4, 0.0, 1.0).normalize();
        for t in &mut fine {
            for (k, v) in t.v.iter().enumerate() {
                if *v == centre {
                    t.n.as_mut().unwrap()[k] = other;
                }
            }
        }
        let r = merge_flat(&fine, &[fine.len()]);
        assert!(r.triangles.len() > 2);
        assert!((area(&r.triangles) - 1.0).abs() < 1e-12);
    }

    /// A turned cube, subdivided 4^5 times and its corners rounded as files store them — to
    /// 32-bit floats, to six decimals — merges back to two triangles a face, closed, and so
    /// does a small one at the origin; a face bulged by 1e-3 of its size at its centre stays
    /// as triangles.
    #[test]
    fn rounded_corners_merge_and_a_bulge_stays() {
        let turn = glam::DQuat::from_euler(glam::EulerRot::YXZ, 0.52, 0.35, 0.1);
        let turned: Vec<Triangle> = unit_cube()
            .iter()
            .map(|t| tri(t.v.map(|v| turn * (v - DVec3::splat(0.5)) + DVec3::Y), 0))
            .collect();
        // And a cube a tenth its size at the origin, where six decimals are a coarser
        // rounding for its own coordinates than for the big one's.
        let small: Vec<Triangle> = unit_cube()
            .iter()
            .map(|t| tri(t.v.map(|v| turn * (v - DVec3::splat(0.5)) * 0.1), 0))
            .collect();
        let fine: Vec<Triangle> = subdivide(&turned, 5)
            .into_iter()
            .chain(subdivide(&small, 4))
            .collect();
        let f32s = |x: f64| f64::from(x as f32);
        let six = |x: f64| (x * 1e6).round() / 1e6;
        for (name, round) in [
            ("f32", &f32s as &dyn Fn(f64) -> f64),
            ("six decimals", &six),
        ] {
            let rounded: Vec<Triangle> = fine
                .iter()
                .map(|t| {
                    tri(
                        t.v.map(|v| DVec3::new(round(v.x), round(v.y), round(v.z))),
                        0,
                    )
                })
                .collect();
            let sizes = [12 * 1024, 12 * 256];
            let r = merge_flat(&rounded, &sizes);
            assert_eq!(r.mesh_sizes, vec![12, 12], "{name}: {:?}", r.stats);
            let c = crate::connectivity::Connectivity::new(&r.triangles, &r.mesh_sizes);
            assert!(c.closed.iter().all(|&b| b), "{name}: not closed");
            assert!((area(&r.triangles) - 6.06).abs() < 1e-4, "{name}");
        }
        // One face's centre lifted along its normal by 1e-3, the rest of it following as a
        // pyramid: its 2,048 triangles stay (the other five faces merge).
        let face = &turned[0];
        let (n, centre) = (face.ng, (turned[0].v[0] + turned[0].v[2]) * 0.5);
        let mut bulged = subdivide(&turned, 5);
        for t in bulged.iter_mut().take(2 * 1024) {
            *t = tri(
                t.v.map(|v| {
                    let d = (v - centre).length() / (0.5 * 2f64.sqrt());
                    v + n * (1e-3 * (1.0 - d).max(0.0))
                }),
                0,
            );
        }
        let r = merge_flat(&bulged, &[bulged.len()]);
        assert_eq!(r.triangles.len(), 10 + 2048, "{:?}", r.stats);
    }

    /// An L-shaped face (non-convex) cut into many triangles becomes four (six corners), with
    /// its area.
    #[test]
    fn a_non_convex_face_is_cut_into_n_minus_two() {
        let p = |x: f64, y: f64| DVec3::new(x, 0.0, y);
        let mut l = Vec::new();
        for (x, y) in [(0., 0.), (1., 0.), (0., 1.)] {
            l.push(tri([p(x, y), p(x, y + 1.), p(x + 1., y + 1.)], 0));
            l.push(tri([p(x, y), p(x + 1., y + 1.), p(x + 1., y)], 0));
        }
        let fine = subdivide(&l, 3);
        let r = merge_flat(&fine, &[fine.len()]);
        assert_eq!(r.triangles.len(), 4);
        assert!((area(&r.triangles) - 3.0).abs() < 1e-12);
        assert!(r.triangles.iter().all(|t| t.ng.dot(l[0].ng) > 0.999));
    }
}
