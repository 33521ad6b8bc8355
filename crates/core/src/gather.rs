//! Gather bundles: light reflected more than once, by finite sums (thesis §3.2 and §4.2;
//! Algorithm 1's second loop, §4.1).
//!
//! The thesis reflects each confined bundle into a child bundle and subdivides it again;
//! for a mirror that child is one point bundle ([`crate::integrator`], §2.6). For a glossy or
//! diffuse surface the reflected light spreads over a lobe, and the thesis's answer (§4.2:
//! "divide the source region into a grid") is a finite sum: the source region is divided
//! into cells and from each cell's point a *gather bundle* is subdivided front to back, like
//! the camera's, into confined bundles on the triangles it sees. Those are shaded with their
//! own light bundles (and, bounces allowing, their own gathers) and summed with the BRDF:
//!
//! `L(x, ωo) = Σ_parts f(ω_c, ωo) · L(y_c → x) · ∫_part cos θ dω`
//!
//! with `ω_c` through the part's centroid, `y_c` the point it sees, and the cosine integral
//! exact for the part (Lambert's closed form, [`crate::light_bundle::cosine_integral_of`]).
//! The parts are the gather's confined bundles cut along its window's `g × g` cells
//! ([`crate::shading::Quality::gather_grid`]).
//!
//! * The window: for `diffuse` (and glossy lobes wider than 60°) the five faces of the
//!   hemicube over the surface; for narrower `beckmann`/`facet` lobes one face around the
//!   mirror direction, wide enough for the lobe (`tan θh ≤ 3α`, where Beckmann's density is
//!   `e⁻⁹` of its peak), cut by the horizon, with `2g × 2g` cells.
//! * The grid: on a triangle longer than the spacing `diagonal / gather_nodes` (glossy:
//!   times twice the roughness, at least an eighth), the points are the nodes of a lattice on
//!   the triangle, `n` steps per edge (`Gather::read_lattice`); smaller triangles (dense
//!   meshes) share records placed in world space instead ([`crate::records`],
//!   `Gather::read_records`), refined where their weights are too few, for what the camera
//!   sees of diffuse surfaces no finer than [`RECORD_FOOTPRINT`] of its pixels
//!   ([`Gather::seen_through`]: their cost follows the image). On a lattice, a shading point
//!   reads its value by linear interpolation over the lattice triangle holding it. A node inside another object (more
//!   than [`INSIDE_FRACTION`] of its cosine-weighted view on back faces of one-sided
//!   surfaces) is not interpolated from: a point whose lattice triangle holds such a node
//!   (next to where an object stands on the surface) reads a lattice four times finer
//!   there, twice (at later levels once, [`LATER_LATTICES`]); on the finest it interpolates
//!   from the usable nodes alone, and with none it gathers for itself (at later levels: all
//!   nodes). Where the light curves faster than
//!   the first lattice is spaced (the second differences of the nodes across the lattice
//!   triangle's edges; [`crate::shading::Quality::gather_curvature`]), a point at level 0
//!   reads the second. Both are decided per lattice triangle, and at level 0 (where the
//!   curvature refinement is on) a lattice triangle that is not refined beside one that is
//!   (across a lattice edge, or across the edge to the next triangle of its surface) blends
//!   in what the refined one reads along their shared edge (`Gather::read_from`): the
//!   light read is continuous where the lattices switch.
//!   With `gather_nodes` 0 there is no lattice: every shading point gathers for itself (a
//!   reference for the lattice's error; slow).
//! * Coarsening (§4.2, "the accuracy should decrease as the bundle is the result of
//!   multiple bounces"): each gather bundle above a point (its level; mirrors on the way do
//!   not count) halves the grid of the gathers it reads (down to 2) and doubles the node
//!   spacing.
//! * Caching: a diffuse node's value does not depend on the viewer, so each node is gathered
//!   once per render and bounce level, whichever tile asks first (two threads asking at the
//!   same moment may both compute it, with the same result). It keeps the irradiance for its
//!   own shading normal `n` and the vector irradiance `M = ∫ L ω dω` (per channel; each
//!   part's `∫ ω dω` in closed form), and a point with shading normal `n'` reads
//!   `e + M · (n' − n)`: the rotational gradient of Ward & Heckbert 1992, from the gathered
//!   light itself. On a curved model the records' normals differ from the point's by up to
//!   30°, and reading their irradiance unrotated gave the model of the smooth room
//!   (`bench/make_smooth_room.py`, 256², two bounces) 3.9× the squared error against
//!   Mitsuba (the image's RMSE 2.33e-3 against 1.86e-3). A glossy node's value does
//!   depend on the viewer: for the camera's eye its lattice holds the radiance towards the
//!   eye, gathered through the lobe; for glossy surfaces seen by gathers or in mirrors it holds the
//!   incident light of a hemicube gather, one term per cell (its cosine-weighted mean
//!   direction and light), and the BRDF, its lobe spread over the cells' size, is summed over
//!   it for each viewer — the coarser finite sum of a later bounce.
//! * Lights seen by a gather add nothing (the light bundles count them as direct light),
//!   except through a mirror, which reflects them as a child bundle does for the camera.
//!
//! * Dense views: a face whose walk of the BSP tree meets more fragments than it has
//!   sub-cells ([`SUBCELLS`] per cell side) and more than [`DENSE_FRAGMENTS`] sees a dense
//!   mesh; it is sampled through its sub-cells instead of subdivided
//!   ([`crate::camera_bundles::sample_window`]), and the diffuse surfaces it sees read their
//!   direct light from lattices ([`crate::direct_cache`]) instead of light bundles of their own.
//! * The kernel: a gather face's confined bundles are shaded by the camera's kernel
//!   ([`crate::integrator`]'s `Shader`) with this module's sink (`GatherSink`): the same
//!   pieces, groups (at most [`crate::integrator::GATHER_POINTS`] per cell and surface), area
//!   bundles and mirrors as the camera's.
//!
//! Every node and record is computed from the scene alone, so the image is the same on any
//! number of threads.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock, RwLock};

use glam::DVec3;
use pga::predicates::orient3d;
use pga::Sign;
use scene::{Bsdf, Rgb};

use crate::bundle_graph::{BundleGraph, NodeKind};
use crate::camera_bundles::{
    sample_window, subdivide_window_within, CameraView, Frame, MirrorClip,
};
use crate::direct_cache::{DirectCache, DIRECT_NODES_PER_GATHER_NODE};
use crate::integrator::{LightStats, MirrorViews, Seen, Shader, Sink, SinkPiece};
use crate::light_bundle::cosine_integral_and_vector;
use crate::prepared::PreparedScene;
use crate::records::{Site, Sites, LOOKUP};
#[cfg(doc)]
use crate::shading::Quality;
use crate::shading::Shading;
use crate::window::{centroid, split, Line2, Window, BORDER};

/// A lattice node whose cosine-weighted view is more than this fraction back faces of
/// one-sided surfaces lies inside an object, and is not interpolated from.
pub const INSIDE_FRACTION: f64 = 0.1;

/// How far lattice nodes move towards the triangle's centroid, as a fraction of their
/// distance to it.
pub const NODE_INSET: f64 = 1e-6;

/// Lattices per triangle: where a lattice triangle holds a node inside an object, the point
/// reads the next lattice, with four times as many steps per edge; after the last, it gathers
/// for itself. Where the first lattice is too coarse for how the light curves, the point
/// reads the second: where linear interpolation's estimated error over its lattice triangle
/// of the first (from the second differences of its nodes) exceeds
/// [`Quality::gather_curvature`] percent of the light at that triangle's centroid (as for the
/// light a wall gathers from a floor lit by a light close to it, near corners, where objects
/// stand). The estimate is a quadratic's; the light rises faster than that above a corner, so
/// the tolerance sits below the errors it is to catch.
pub const LATTICE_REFINEMENTS: usize = 3;

/// Lattices read at later levels (gathers above the point): where a lattice triangle of the
/// first holds a node inside an object, the next, once. (Reading all of the first's nodes
/// there left the glossy floor by the mirror's wall 5% dark at three bounces; a second
/// refinement, as at level 0, made 3.7× the later gathers for the same image.)
pub const LATER_LATTICES: usize = 2;

/// Sub-cells per side of a gather cell where a face's view is dense: a face whose walk of
/// the BSP tree meets more fragments than it has sub-cells (and more than
/// [`DENSE_FRAGMENTS`]) sees a dense mesh, and is sampled through its sub-cells
/// ([`crate::camera_bundles::sample_window`]) instead of subdivided exactly, its diffuse
/// surfaces reading the cached direct light ([`crate::direct_cache`]). At 2, a smooth
/// 5,120-triangle model in a room at two bounces (128², default) renders in 5–6 s against 67 s
/// exact, RMSE against Mitsuba 2.6e-3 against 3.4e-3 (before lights took their own area of
/// the sub-cells: 3.6e-3 at 2, 3.2e-3 at 3 for 1.3× the time, 2.6e-3 at 4 for 2.5×).
pub const SUBCELLS: u32 = 2;

/// Fragments a gather face's walk may always meet and stay exact: scenes of a few dozen
/// triangles after flat regions merge (the Cornell box, the glossy scene) are subdivided
/// exactly everywhere.
pub const DENSE_FRAGMENTS: u64 = 256;

/// How far into a refined neighbour a transition reads the finer lattices, as a fraction of
/// the way to the neighbour's far corner ([`Gather::transition`]).
const INTO: f64 = 1e-6;

/// The most lattice steps along a triangle's edge (of the first lattice).
pub const MAX_LATTICE: u32 = 64;

/// Level 0's diffuse records are refined down to spacings of this many of the camera's
/// pixels, no finer ([`Gather::seen_through`]). A record's radius is at least
/// [`MIN_RADIUS`] of [`LOOKUP`] spacings, so the finest records read still overlap. (On the
/// smooth 5,120-triangle room at 128², two bounces: 11,475 gather faces without the cap, 8,355
/// with it, RMSE against Mitsuba 1.738e-3 → 1.747e-3; its finest records, an eighth of the
/// spacing, are about a pixel apart there. Reading one refinement fewer everywhere instead
/// took nefertiti's two-bounce RMSE at 256² from 2.67e-3 to 3.44e-3.)
pub const RECORD_FOOTPRINT: f64 = 4.0;

/// Refinements of the record sites: each halves the spacing of the one before.
pub const SITE_REFINEMENTS: usize = 4;

/// Records a point that no record weighs reads instead (`Gather::nearest_records`).
pub const NEAREST_RECORDS: usize = 3;

/// A point reads the records of a refinement whose usable weights sum to at least this.
pub const MIN_WEIGHT: f64 = 0.5;

/// A record's radius per harmonic mean distance of what its gather sees (Ward's `a`, as a
/// radius): records near other geometry, where light changes fast, stand for less.
pub const RADIUS_PER_HARMONIC: f64 = 0.5;

/// A record's radius is at least this fraction of the largest ([`LOOKUP`] spacings): on a
/// rough scan, bumps close by make every gather's harmonic mean distance small, and records
/// of a radius below their spacing would leave points between them with none.
pub const MIN_RADIUS: f64 = 0.5;

/// Records whose shading normal differs from the point's by this angle or more weigh
/// nothing (the cosine).
const COS_NORMALS: f64 = 0.866_025_403_784_438_6;

/// Parts smaller than this (in the gather window's cells squared) are not shaded.
const SLIVER_CELLS: f64 = 1e-12;

/// Counts of one render's gather bundles, per bounce level (level 0 gathers for what the
/// camera, or a mirror, sees). A node two threads computed at once counts twice, so the
/// counts (not the image) may differ slightly between runs on several threads.
#[derive(Debug, Default)]
pub struct GatherCounters {
    /// Gather bundles (one per gather point and window face), per level.
    pub gathers: [AtomicU64; 8],
    /// Confined bundles of gather bundles, per level.
    pub confined: [AtomicU64; 8],
    /// Shading points of gather bundles, per level.
    pub shading_points: [AtomicU64; 8],
    /// Points that found no usable lattice node and gathered for themselves, per level.
    pub own_gathers: [AtomicU64; 8],
    /// Gather faces that saw a dense view, sampled through sub-cells, per level.
    pub sampled: [AtomicU64; 8],
}

/// The figures of [`GatherCounters`] as plain numbers.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GatherStats {
    /// Gather bundles per level (trailing zero levels removed).
    pub gathers: Vec<u64>,
    /// Their confined bundles per level.
    pub confined: Vec<u64>,
    /// Their shading points per level.
    pub shading_points: Vec<u64>,
    /// Points that gathered for themselves, per level.
    pub own_gathers: Vec<u64>,
    /// Gather faces sampled through sub-cells (dense views), per level.
    pub sampled: Vec<u64>,
    /// Nodes of the direct-light cache those faces read.
    pub direct_nodes: u64,
}

impl GatherCounters {
    /// The counts so far.
    #[must_use]
    pub fn snapshot(&self) -> GatherStats {
        let get = |a: &[AtomicU64; 8]| {
            let mut v: Vec<u64> = a.iter().map(|x| x.load(Ordering::Relaxed)).collect();
            while v.last() == Some(&0) {
                v.pop();
            }
            v
        };
        GatherStats {
            gathers: get(&self.gathers),
            confined: get(&self.confined),
            shading_points: get(&self.shading_points),
            own_gathers: get(&self.own_gathers),
            sampled: get(&self.sampled),
            direct_nodes: 0,
        }
    }
}

fn bump(a: &[AtomicU64; 8], level: u32, by: u64) {
    a[(level as usize).min(7)].fetch_add(by, Ordering::Relaxed);
}

/// What a record holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Kind {
    /// Diffuse: the irradiance, the same for every viewer and every diffuse albedo.
    Diffuse,
    /// Glossy, seen by the camera: reflected radiance towards the eye.
    CameraGlossy,
    /// Glossy, seen by gathers or in mirrors: the incident field, reflected per viewer.
    Field,
}

#[derive(Clone, Debug)]
enum Value {
    /// The irradiance `e` for the shading normal `n` of the point gathered, and the vector
    /// irradiance per channel `m` (`∫ L ω dω` over the hemicube, one column per axis): for
    /// another normal `n'` the irradiance is about `e + m · (n' − n)`.
    Irradiance {
        e: Rgb,
        m: glam::DMat3,
        n: DVec3,
    },
    Radiance(Rgb),
    Field(Arc<Field>),
}

/// An incident field: its terms, each a direction `ω_c` and the light `L · ∫cos dω` arriving
/// from it, and the side in radians over which [`reflect`] spreads the BRDF — the largest of
/// the field's window cells (one lobe for the whole sum: spread by each cell's own size, the
/// lobe would differ from cell to cell, and the sum lose 4% of it), 0 for the pieces of a
/// lobe's window, which is smaller than the lobe.
#[derive(Clone, Debug)]
struct Field {
    terms: Vec<(DVec3, Rgb)>,
    spread: f64,
    /// The vector irradiance `∫ L ω dω` per channel (columns: the axes), from each part's
    /// exact `∫ ω dω` ([`cosine_integral_and_vector`]).
    vector: glam::DMat3,
    /// The irradiance for the gathering point's shading normal: each part's `∫ cos dω` for
    /// it, clamped at zero (parts below its horizon add nothing).
    shaded: Rgb,
}

impl Default for Field {
    fn default() -> Self {
        Self {
            terms: Vec::new(),
            spread: 0.0,
            vector: glam::DMat3::ZERO,
            shaded: Rgb::ZERO,
        }
    }
}

/// A gather made at a site: its value, whether it may be interpolated from (it does not lie
/// inside an object), and the radius over which it stands for its neighbourhood.
#[derive(Clone, Debug)]
struct Record {
    value: Value,
    usable: bool,
    radius: f64,
}

/// The sites of one kind of record at one bounce level: one set per refinement.
type Refinements = [OnceLock<Sites<Record>>; SITE_REFINEMENTS];

/// The glossy records of one bounce level, per (material, kind).
type GlossyRecords = HashMap<(usize, Kind), Refinements>;

/// A gathered value at a lattice node, and whether it may be interpolated from.
#[derive(Clone, Debug)]
struct Node {
    value: Value,
    usable: bool,
}

/// One triangle's lattice for one side and bounce level: nodes `(i, j)` with `i + j ≤ n`,
/// each gathered on first use. A node's value depends on the scene alone; two threads that
/// both compute it store the same value.
struct Lattice {
    n: u32,
    /// Its nodes, each made once by the first thread to ask (the others wait for it), so
    /// that no gather is made twice and the counts do not depend on the threads.
    nodes: RwLock<KeyMap<(u32, u32), NodeCell>>,
}

/// One point's read of its triangle's lattices (`Gather::read_lattice`).
struct LatticeRead<'r, 's> {
    /// The triangle's lattices for the point's side and kind, one per refinement.
    slots: &'r [OnceLock<Lattice>; LATTICE_REFINEMENTS],
    p: &'r SurfacePoint<'s>,
    tri: &'r scene::flat::Triangle,
    side: usize,
    at: &'r Lookup,
    /// Steps per edge of the first lattice.
    n0: u32,
    parent: Option<&'r str>,
    /// Lattices read: refinements past the first where nodes lie inside objects.
    lattices: usize,
    /// The curvature tolerance, a fraction of the light.
    curvature: f64,
}

/// The nodes of one lattice that one read has asked for, each looked up once and its value
/// for the read's point computed once (a glossy field's is a sum over its cells): the first
/// [`SEEN`] of them, kept on the stack (a read asks for about a dozen; past that, each is
/// looked up again).
struct Nodes<'g, 'r, 's> {
    gather: &'g Gather<'g>,
    read: &'r LatticeRead<'r, 's>,
    /// The refinement: lattice `r` of the read's triangle.
    r: usize,
    seen: [Option<SeenNode>; SEEN],
    len: usize,
}

/// Nodes a lattice read keeps ([`Nodes`]).
const SEEN: usize = 24;

/// A node a read has asked for: its key, its cell, and its value for the read's point once
/// computed.
type SeenNode = ((u32, u32), NodeCell, Option<Rgb>);

impl<'g, 'r, 's> Nodes<'g, 'r, 's> {
    fn new(gather: &'g Gather<'g>, read: &'r LatticeRead<'r, 's>, r: usize) -> Self {
        Self {
            gather,
            read,
            r,
            seen: [const { None }; SEEN],
            len: 0,
        }
    }

    /// Node `key`'s entry, made on first use; past [`SEEN`] nodes, its cell alone.
    fn find(&mut self, key: (u32, u32)) -> Result<usize, NodeCell> {
        if let Some(k) = self.seen[..self.len]
            .iter()
            .position(|s| s.as_ref().is_some_and(|s| s.0 == key))
        {
            return Ok(k);
        }
        let cell = self.gather.lattice_node(self.read, self.r, key);
        if self.len == SEEN {
            return Err(cell);
        }
        self.seen[self.len] = Some((key, cell, None));
        self.len += 1;
        Ok(self.len - 1)
    }

    /// Whether node `key` is usable (not inside an object).
    fn usable(&mut self, key: (u32, u32)) -> bool {
        const MADE: &str = "made by lattice_node";
        match self.find(key) {
            Ok(k) => {
                self.seen[k]
                    .as_ref()
                    .expect("kept")
                    .1
                    .get()
                    .expect(MADE)
                    .usable
            }
            Err(cell) => cell.get().expect(MADE).usable,
        }
    }

    /// Node `key`'s value for the read's point, and whether it is usable.
    fn value(&mut self, key: (u32, u32)) -> (Rgb, bool) {
        let p = self.read.p;
        match self.find(key) {
            Ok(k) => {
                let (_, cell, value) = self.seen[k].as_mut().expect("kept");
                let node = cell.get().expect("made by lattice_node");
                (
                    *value.get_or_insert_with(|| value_at(&node.value, p)),
                    node.usable,
                )
            }
            Err(cell) => {
                let node = cell.get().expect("made by lattice_node");
                (value_at(&node.value, p), node.usable)
            }
        }
    }
}

/// A lattice node, made on first use.
type NodeCell = Arc<OnceLock<Node>>;

/// One triangle's lattices: per side (+ 2 for incident fields) and refinement.
type TriangleLattices = [[OnceLock<Lattice>; LATTICE_REFINEMENTS]; 4];

/// What a lookup of indirect light is for: reflections left before the point's own, the
/// gather level, the kind of value, and the first lattice's (or the sites') spacing.
#[derive(Clone, Copy, Debug)]
struct Lookup {
    bounces: u32,
    level: u32,
    kind: Kind,
    step: f64,
}

/// The steps per edge of a triangle's first lattice at spacing `step`: 1 for a triangle no
/// longer than the step (it reads the shared records instead).
fn lattice_steps(tri: &scene::flat::Triangle, step: f64) -> u32 {
    edge_steps(tri, step, MAX_LATTICE)
}

/// A hasher for small integer keys (lattice nodes): Fx's multiply-rotate over each integer
/// written. The keys come from the scene alone, so nothing needs the standard hasher's
/// defence against chosen keys, and a lattice read asks for a dozen nodes.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct KeyHasher(u64);

impl std::hash::Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(u64::from(b));
        }
    }

    fn write_u8(&mut self, x: u8) {
        self.write_u64(u64::from(x));
    }

    fn write_u32(&mut self, x: u32) {
        self.write_u64(u64::from(x));
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
}

/// A map keyed by small integers, hashed by [`KeyHasher`].
pub(crate) type KeyMap<K, V> = HashMap<K, V, std::hash::BuildHasherDefault<KeyHasher>>;

/// The cell of `key` in `map`, made (empty) if it is not there yet: every thread asking for
/// one key gets the same cell, and fills it once ([`OnceLock`]).
pub(crate) fn shared_cell<K: std::hash::Hash + Eq + Copy, V>(
    map: &RwLock<KeyMap<K, Arc<OnceLock<V>>>>,
    key: K,
) -> Arc<OnceLock<V>> {
    map.read()
        .ok()
        .and_then(|m| m.get(&key).cloned())
        .or_else(|| {
            map.write()
                .ok()
                .map(|mut m| m.entry(key).or_default().clone())
        })
        .unwrap_or_default()
}

/// The coordinates `(u, v)` of node `(i, j)` of a lattice of `n` steps on a triangle, moved
/// [`NODE_INSET`] of the way to its centroid.
pub(crate) fn inset_node(n: u32, i: u32, j: u32) -> (f64, f64) {
    let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
    (
        u + (1.0 / 3.0 - u) * NODE_INSET,
        v + (1.0 / 3.0 - v) * NODE_INSET,
    )
}

/// Steps along the longest edge of `tri` for a spacing of `step`, from 1 to `max`.
pub(crate) fn edge_steps(tri: &scene::flat::Triangle, step: f64, max: u32) -> u32 {
    let longest = (0..3)
        .map(|k| (tri.v[(k + 1) % 3] - tri.v[k]).length())
        .fold(0.0, f64::max);
    ((longest / step).ceil() as u32).clamp(1, max)
}

/// A node's or record's value for the point `p`.
fn value_at(v: &Value, p: &SurfacePoint) -> Rgb {
    match v {
        Value::Irradiance { e, m, n } => match *p.bsdf {
            Bsdf::Diffuse { reflectance } => {
                reflectance * (*e + *m * (p.ns - *n)).max(Rgb::ZERO) / std::f64::consts::PI
            }
            _ => Rgb::ZERO,
        },
        Value::Radiance(l) => *l * specular_factor(p.bsdf),
        Value::Field(f) => reflect(f, p),
    }
}

/// What a lattice node or a record made at `q` keeps of the incident field `field` gathered
/// there: the irradiance (diffuse), the radiance towards the eye for a specular factor of one
/// (glossy, for the camera: [`specular_factor`]), or the field itself.
fn stored(kind: Kind, field: &Field, q: &SurfacePoint) -> Value {
    match kind {
        Kind::Diffuse => Value::Irradiance {
            e: field.shaded,
            m: field.vector,
            n: q.ns,
        },
        Kind::CameraGlossy => Value::Radiance(reflect(
            field,
            &SurfacePoint {
                bsdf: &unit_specular(q.bsdf),
                ..*q
            },
        )),
        Kind::Field => Value::Field(Arc::new(field.clone())),
    }
}

/// The factor a microfacet conductor's reflected radiance is linear in (its specular
/// reflectance, which textures may vary faster than records are spaced): glossy records hold
/// radiance for a factor of one, and a point multiplies by its own. One for other models.
fn specular_factor(b: &Bsdf) -> Rgb {
    match *b {
        Bsdf::Beckmann { specular, .. } | Bsdf::RoughConductor { specular, .. } => specular,
        _ => Rgb::ONE,
    }
}

/// `b` with a specular factor of one where [`specular_factor`] is not.
fn unit_specular(b: &Bsdf) -> std::borrow::Cow<'_, Bsdf> {
    match b {
        Bsdf::Beckmann { .. } | Bsdf::RoughConductor { .. } => {
            let mut u = b.clone();
            if let Bsdf::Beckmann { specular, .. } | Bsdf::RoughConductor { specular, .. } = &mut u
            {
                *specular = Rgb::ONE;
            }
            std::borrow::Cow::Owned(u)
        }
        _ => std::borrow::Cow::Borrowed(b),
    }
}

/// The gather bundles of one render: settings, the records, the counts.
pub struct Gather<'a> {
    scene: &'a PreparedScene,
    shading: &'a Shading<'a>,
    /// The camera's eye: the viewer of the glossy records.
    eye: DVec3,
    max_bounces: u32,
    /// Site spacing at level 0 (diffuse).
    spacing: f64,
    /// The corner of the scene's bounding box: the origin of the voxel grids.
    origin: DVec3,
    /// Lattices per (level and bounces left: [`Gather::slot`], triangle, side + 2 for
    /// incident fields, refinement); a slot's and a triangle's are allocated when first read.
    lattices: Vec<OnceLock<Vec<OnceLock<Box<TriangleLattices>>>>>,
    /// Per level and bounces left ([`Gather::slot`]): the diffuse records, and the glossy
    /// ones per (material, kind).
    records: Vec<(Refinements, GlossyRecords)>,
    /// The counts.
    pub counters: GatherCounters,
    /// The shading of what gathers see: one shading cell per window cell, no refinement.
    own_shading: Shading<'a>,
    /// Gathers build every mirrored frame when they need it.
    mirror_views: MirrorViews,
    /// The direct light that sampled gather faces read ([`crate::direct_cache`]).
    direct: DirectCache<'a>,
    /// The bundle graph, when one is recorded.
    graph: Option<&'a BundleGraph>,
    /// Neighbours across triangles' edges ([`Gather::across`]), built when first read.
    across: OnceLock<Vec<[u32; 3]>>,
    /// Polled before each gather face: once it returns `true` (a time limit), gathers return
    /// at once with what they have (the render discards every tile still running).
    stop: &'a (dyn Fn() -> bool + Sync),
    /// The camera's pixel footprint, when known ([`Gather::seen_through`]).
    footprint: Option<Footprint>,
}

/// How large the camera's pixels are in the scene: at depth `z` along `forward` from the
/// eye, a pixel spans `z · pitch` ([`scene::Camera::pixel_pitch`]).
#[derive(Clone, Copy, Debug)]
struct Footprint {
    forward: DVec3,
    pitch: f64,
}

/// The surface at a point: what a gather needs to know.
#[derive(Clone, Copy, Debug)]
pub struct SurfacePoint<'b> {
    /// The triangle's index.
    pub triangle: u32,
    /// The point.
    pub x: DVec3,
    /// The geometric normal on the viewer's side.
    pub ng: DVec3,
    /// The shading normal on the viewer's side.
    pub ns: DVec3,
    /// The unit direction to the viewer.
    pub wo: DVec3,
    /// The material's model.
    pub bsdf: &'b Bsdf,
}

/// What a gather bundle saw: the light arriving per part (or cell) as `(ω_c, L · ∫cos dω)`,
/// the fraction of the cosine-weighted view that is back faces of one-sided surfaces, and the
/// harmonic mean distance of what it sees (Ward's `R`).
struct Incident {
    field: Field,
    inside: f64,
    harmonic: f64,
}

impl<'a> Gather<'a> {
    /// The gathers of a render of `scene` seen from `eye` with paths of up to `max_bounces`
    /// reflections.
    #[must_use]
    pub fn new(
        scene: &'a PreparedScene,
        shading: &'a Shading<'a>,
        eye: DVec3,
        max_bounces: u32,
    ) -> Self {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for t in &scene.triangles {
            for v in t.v {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        let (diagonal, origin) = if scene.triangles.is_empty() {
            (1.0, DVec3::ZERO)
        } else {
            ((hi - lo).length(), lo)
        };
        let glossy: Vec<usize> = (0..scene.materials.len())
            .filter(|&m| {
                let b = &scene.materials[m].bsdf;
                !b.is_dirac() && !matches!(b, Bsdf::Diffuse { .. })
            })
            .collect();
        let levels = max_bounces.saturating_sub(1) as usize;
        let records = (0..levels * levels)
            .map(|_| {
                let per_material = glossy
                    .iter()
                    .flat_map(|&m| [(m, Kind::CameraGlossy), (m, Kind::Field)])
                    .map(|key| (key, Refinements::default()))
                    .collect();
                (Refinements::default(), per_material)
            })
            .collect();
        let lattices = (0..levels * levels).map(|_| OnceLock::new()).collect();
        let own = Shading::new(
            scene,
            crate::shading::Quality {
                shading_grid: 1,
                max_refine: 0,
                ..shading.quality
            },
        );
        Self {
            scene,
            shading,
            eye,
            max_bounces,
            spacing: diagonal / f64::from(shading.quality.gather_nodes.max(1)),
            origin,
            lattices,
            records,
            counters: GatherCounters::default(),
            own_shading: own.clone(),
            direct: DirectCache::new(
                scene,
                own,
                diagonal
                    / f64::from(
                        (shading.quality.gather_nodes * DIRECT_NODES_PER_GATHER_NODE).max(1),
                    ),
            ),
            mirror_views: MirrorViews::none(),
            graph: None,
            across: OnceLock::new(),
            stop: &|| false,
            footprint: None,
        }
    }

    /// Lets the refinements of level 0's diffuse records follow the image: a finer set of
    /// records ([`SITE_REFINEMENTS`]) is read only where its spacing is at least
    /// [`RECORD_FOOTPRINT`] of the camera's pixels there (`pitch`:
    /// [`scene::Camera::pixel_pitch`], a pixel's width at unit distance along unit `forward`
    /// from the eye). Finer records resolve
    /// light the image barely shows, and cost as much as those it does: the smooth room's
    /// model (`bench/make_smooth_room.py`) read records at an eighth of the spacing, about
    /// a pixel apart at 128². Glossy records (the radiance towards the eye varies as fast as
    /// what the lobe reflects), later levels and lattices are refined as before. (Lattices
    /// capped alike, at 2 px, saved a fifth of the room's remaining gathers, but their
    /// reading stepped by up to 4.9% at mesh edges on the corner scene where the cap
    /// switched: `docs/interreflection.md`, "Session 24".) A point seen in a mirror is
    /// farther along its path than from the eye, so its footprint is taken smaller than it
    /// is, and it is refined as finely or more.
    #[must_use]
    pub fn seen_through(mut self, forward: DVec3, pitch: f64) -> Self {
        self.footprint = Some(Footprint { forward, pitch });
        self
    }

    /// Whether records `spacing` apart around `x` are at least [`RECORD_FOOTPRINT`] of the
    /// camera's pixels apart (always, without a footprint, and at or behind the eye's plane).
    fn visible_spacing(&self, x: DVec3, spacing: f64) -> bool {
        self.footprint.is_none_or(|f| {
            let z = (x - self.eye).dot(f.forward);
            z.is_nan() || z <= 0.0 || spacing >= RECORD_FOOTPRINT * f.pitch * z
        })
    }

    /// The counts so far, with the direct-light cache's nodes.
    #[must_use]
    pub fn stats(&self) -> GatherStats {
        GatherStats {
            direct_nodes: self.direct.nodes.load(Ordering::Relaxed),
            ..self.counters.snapshot()
        }
    }

    /// Stops gathering once `stop` returns `true` (see [`Gather`]'s `stop`): the values
    /// then returned are incomplete, and the tiles that read them are discarded.
    #[must_use]
    pub fn stopping(mut self, stop: &'a (dyn Fn() -> bool + Sync)) -> Self {
        self.stop = stop;
        self
    }

    /// Records the gather bundles in `graph`.
    #[must_use]
    pub fn recording(mut self, graph: Option<&'a BundleGraph>) -> Self {
        self.graph = graph;
        self
    }

    /// The slot of the lattices and records for points with `bounces` (≥ 1) reflections
    /// left before their own, read at gather level `level`: `level + bounces` is at most
    /// `max_bounces − 1` (each gather above and each mirror on the way took one reflection).
    fn slot(&self, bounces: u32, level: u32) -> usize {
        let levels = self.max_bounces.saturating_sub(1) as usize;
        (level as usize).min(levels - 1) * levels + (bounces - 1) as usize
    }

    /// The radiance leaving `p` towards its viewer that was reflected at least once before
    /// (by other surfaces), with up to `bounces` (≥ 1) reflections before `p`'s own.
    /// `from_camera`: the viewer is the camera's eye, not a gather's point or a mirror image.
    /// `level`: the gather bundles above `p` (0 for what the camera sees, directly or in
    /// mirrors): each halves the grid and doubles the spacing of the gathers `p` reads, as
    /// the thesis's §4.2 lets the accuracy fall with the bounces of the bundle, not with the
    /// mirrors on the way. `parent`: the bundle asking, in the bundle graph.
    ///
    /// A triangle longer than the gather spacing reads its own lattice
    /// (`Gather::read_lattice`); smaller triangles (dense meshes) share records placed in
    /// world space (`Gather::read_records`).
    #[must_use]
    pub fn indirect(
        &self,
        p: &SurfacePoint,
        bounces: u32,
        from_camera: bool,
        level: u32,
        parent: Option<&str>,
    ) -> Rgb {
        if bounces == 0 || p.bsdf.is_dirac() {
            return Rgb::ZERO;
        }
        if self.shading.quality.gather_nodes == 0 {
            // No lattice: every shading point gathers for itself.
            bump(&self.counters.own_gathers, level, 1);
            return self.own_gather(p, bounces, level, parent);
        }
        let kind = match p.bsdf {
            Bsdf::Diffuse { .. } => Kind::Diffuse,
            _ if from_camera && level == 0 => Kind::CameraGlossy,
            _ => Kind::Field,
        };
        let scale = if kind == Kind::CameraGlossy {
            lobe_scale(p.bsdf)
        } else {
            1.0
        };
        let step = self.spacing * f64::from(1u32 << level.min(16)) * scale;
        let n0 = lattice_steps(&self.scene.triangles[p.triangle as usize], step);
        let at = Lookup {
            bounces,
            level,
            kind,
            step,
        };
        let found = if n0 > 1 {
            self.read_lattice(p, &at, n0, parent)
        } else {
            self.read_records(p, &at, parent)
        };
        found.unwrap_or_else(|| {
            bump(&self.counters.own_gathers, level, 1);
            self.own_gather(p, bounces, level, parent)
        })
    }

    /// The value at `p` interpolated over the lattice triangle holding it ([`quadratic`],
    /// linearly over the usable nodes where one is not usable), on the first lattice of `n0`
    /// steps per edge or a finer one where that holds a node inside an object or curves
    /// faster than linear interpolation follows (`Gather::read_from`); `None` where no node
    /// is usable (the point then gathers for itself).
    fn read_lattice(
        &self,
        p: &SurfacePoint,
        at: &Lookup,
        n0: u32,
        parent: Option<&str>,
    ) -> Option<Rgb> {
        let tri = &self.scene.triangles[p.triangle as usize];
        let side = usize::from(p.ng.dot(tri.ng) < 0.0);
        let slots = self.triangle_lattices(at, p.triangle, side);
        // Every level refines where nodes lie inside objects (a later level's lattice is
        // coarser, so more of its triangles hold one), later levels once; only the first
        // refines for curvature.
        let read = LatticeRead {
            slots,
            p,
            tri,
            side,
            at,
            n0,
            parent,
            lattices: if at.level == 0 {
                LATTICE_REFINEMENTS
            } else {
                LATER_LATTICES
            },
            curvature: f64::from(self.shading.quality.gather_curvature) / 100.0,
        };
        self.read_from(&read, 0, tri.barycentric(p.x))
    }

    /// Triangle `t`'s lattices for `side` and the lookup's kind, one per refinement.
    fn triangle_lattices(
        &self,
        at: &Lookup,
        t: u32,
        side: usize,
    ) -> &[OnceLock<Lattice>; LATTICE_REFINEMENTS] {
        &self.lattices[self.slot(at.bounces, at.level)].get_or_init(|| {
            (0..self.scene.triangles.len())
                .map(|_| OnceLock::new())
                .collect()
        })[t as usize]
            .get_or_init(Box::default)[side + if at.kind == Kind::Field { 2 } else { 0 }]
    }

    /// Per triangle and edge (from corner `k` to corner `k + 1`), the one other triangle of
    /// its surface ([`crate::connectivity`]) sharing that edge, or `u32::MAX`.
    fn across(&self) -> &[[u32; 3]] {
        self.across.get_or_init(|| {
            let c = &self.scene.connectivity;
            let mut runs: HashMap<(u32, u32), Vec<(u32, usize)>> = HashMap::new();
            for (t, v) in c.corners.iter().enumerate() {
                for e in 0..3 {
                    let (a, b) = (v[e], v[(e + 1) % 3]);
                    runs.entry((a.min(b), a.max(b)))
                        .or_default()
                        .push((t as u32, e));
                }
            }
            let mut out = vec![[u32::MAX; 3]; c.corners.len()];
            for run in runs.values() {
                if let &[(s, e), (t, f)] = run.as_slice() {
                    if c.surface[s as usize] == c.surface[t as usize] {
                        out[s as usize][e] = t;
                        out[t as usize][f] = s;
                    }
                }
            }
            out
        })
    }

    /// The value at barycentric coordinates `b` of the read's triangle from its lattice `r0`
    /// on: over the lattice triangle holding `b`, or the next lattice where that triangle is
    /// refined ([`Gather::refines`]). An unrefined lattice triangle beside a refined one
    /// reads, along their shared edge, what the refined one reads there, and blends that in
    /// linearly towards its opposite corner (a transition element, as a conforming mesh
    /// closes a hanging node): the light read is continuous across lattice triangles
    /// whichever lattice each reads. (Switching lattices from one lattice triangle to the
    /// next had left facets up to ±10% of the indirect light on the smooth room's floor.)
    fn read_from(&self, read: &LatticeRead, r0: usize, b: [f64; 3]) -> Option<Rgb> {
        let (mut partial, mut plain_value) = (None, Rgb::ZERO);
        for r in r0..read.lattices {
            let n = read.n0 << (2 * r);
            let mut nodes = Nodes::new(self, read, r);
            let mut value = |ci: u32, cj: u32| nodes.value((ci, cj));
            let corners = lattice_triangle(n, b);
            let (sum, weight, plain) = interpolate(&corners, &mut value);
            if weight >= 1.0 - 1e-12 {
                if !self.refines(&mut nodes, &corners.map(|c| c.0)) {
                    // (Later levels interpolating linearly made a quarter fewer gathers at
                    // three bounces, but left the Cornell box's mean at −0.35%, from −0.25%.)
                    let v =
                        quadratic(n, &corners, |i, j| nodes.value((i, j))).unwrap_or(sum / weight);
                    return Some((v + self.transition(&mut nodes, &corners)).max(Rgb::ZERO));
                }
                partial = Some(sum / weight);
                plain_value = plain;
                continue;
            }
            partial = (weight > 0.0).then(|| sum / weight);
            plain_value = plain;
        }
        // After the finest lattice, the usable nodes alone (a sixteenth of a cell from the
        // object's edge); at later bounces, all nodes where none is usable.
        if partial.is_some() {
            return partial;
        }
        (read.at.level > 0).then_some(plain_value)
    }

    /// Node `key` of lattice `r` of the read's triangle, made on first use.
    fn lattice_node(&self, read: &LatticeRead, r: usize, key: (u32, u32)) -> NodeCell {
        let &LatticeRead {
            slots,
            p,
            tri,
            side,
            at,
            n0,
            parent,
            ..
        } = read;
        let lattice = slots[r].get_or_init(|| Lattice {
            n: n0 << (2 * r),
            nodes: RwLock::new(KeyMap::default()),
        });
        let id = self.graph.map(|g| {
            let id = format!(
                "gather b{} L{} t{} s{side} k{:?} n{} ({},{})",
                at.bounces, at.level, p.triangle, at.kind, lattice.n, key.0, key.1
            );
            g.edge(parent, &id);
            id
        });
        // A node's gathers read only lattices of fewer bounces: no thread waits for a node
        // that waits for it.
        let cell = shared_cell(&lattice.nodes, key);
        cell.get_or_init(|| self.node(p, tri, side, lattice.n, key, at, id.as_deref()));
        cell
    }

    /// Whether points of the lattice triangle `corners` of lattice `r` read the next
    /// lattice: where a corner is not usable, or (at the first lattice of level 0) where
    /// linear interpolation's estimated error ([`interpolation_error`]) exceeds
    /// [`Quality::gather_curvature`] percent of the light at its centroid. Never on the last
    /// lattice.
    fn refines(&self, nodes: &mut Nodes, corners: &[(u32, u32); 3]) -> bool {
        let (read, r) = (nodes.read, nodes.r);
        if r + 1 >= read.lattices {
            return false;
        }
        if !(r == 0 && read.at.level == 0 && read.curvature > 0.0) {
            // Refined only where a node is not usable: no value needed.
            return corners.iter().any(|&key| !nodes.usable(key));
        }
        let mut mean = Rgb::ZERO;
        for &key in corners {
            let (v, usable) = nodes.value(key);
            if !usable {
                return true;
            }
            mean += v / 3.0;
        }
        let n = read.n0 << (2 * r);
        interpolation_error(n, &corners.map(|c| (c, 0.0)), |i, j| nodes.value((i, j)))
            .is_some_and(|e| e > read.curvature * size(mean))
    }

    /// What the lattice triangle `corners` (of lattice `r`, not refined, its weights the
    /// point's barycentric coordinates in it) adds to its own interpolation beside refined
    /// neighbours: for each edge whose neighbour across it is refined, the difference
    /// between what the finer lattices read and what this one reads, at the point's
    /// projection onto the edge from the opposite corner, times one less that corner's
    /// weight. Zero at the triangle's corners and on its other edges; on the edge, the
    /// neighbour's reading.
    fn transition(&self, nodes: &mut Nodes, corners: &[((u32, u32), f64); 3]) -> Rgb {
        let (read, r) = (nodes.read, nodes.r);
        let n = read.n0 << (2 * r);
        let mut add = Rgb::ZERO;
        // For what the camera sees: later levels are seen through gathers, which smooth what
        // they read (and read lattices as often as the camera's points do, at 3 bounces and
        // more). Not where the curvature refinement is off (`low`): its coarse lattices and
        // few cells leave the finest lattices' usable-node readings by a contact biased, and a
        // transition spreads that over a whole coarse triangle (the smooth room at 64², low:
        // RMSE 6.29e-3 → 6.75e-3, mean −1.05% → −1.22%).
        if r + 1 >= read.lattices || read.at.level > 0 || read.curvature <= 0.0 {
            return add;
        }
        let at = |(a, b): (u32, u32)| {
            let (s, t) = (f64::from(a) / f64::from(n), f64::from(b) / f64::from(n));
            [1.0 - s - t, s, t]
        };
        for k in 0..3 {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let (wi, wj) = (corners[i].1.clamp(0.0, 1.0), corners[j].1.clamp(0.0, 1.0));
            let along = wi + wj;
            if along <= 0.0 {
                continue;
            }
            // The projection onto the edge, in this lattice triangle and in the mesh triangle.
            let (ti, tj) = (wi / along, wj / along);
            let mut on_edge = *corners;
            on_edge[i].1 = ti;
            on_edge[j].1 = tj;
            on_edge[k].1 = 0.0;
            let (bi, bj) = (at(corners[i].0), at(corners[j].0));
            let q = [0, 1, 2].map(|m| bi[m] * ti + bj[m] * tj);
            let (ci, cj, ck) = (
                signed(corners[i].0),
                signed(corners[j].0),
                signed(corners[k].0),
            );
            let across = (ci.0 + cj.0 - ck.0, ci.1 + cj.1 - ck.1);
            let there = if across.0 >= 0 && across.1 >= 0 && across.0 + across.1 <= i64::from(n) {
                let neighbour = [
                    (across.0 as u32, across.1 as u32),
                    corners[i].0,
                    corners[j].0,
                ];
                // (The corners it shares with this one are known already.)
                if !self.refines(nodes, &neighbour) {
                    continue;
                }
                // Just inside the neighbour, so that the finer lattice is read on its side,
                // from the nodes it reads itself.
                let bx = at(neighbour[0]);
                let q = [0, 1, 2].map(|m| q[m] * (1.0 - INTO) + bx[m] * INTO);
                self.read_from(read, r + 1, q)
            } else {
                // The edge lies on the mesh triangle's: the neighbour is on the triangle
                // across it, where that continues the surface with a lattice of as many steps.
                let edge = match (corners[i].0, corners[j].0) {
                    ((_, 0), (_, 0)) => 0,
                    ((a, b), (c, d)) if a + b == n && c + d == n => 1,
                    ((0, _), (0, _)) => 2,
                    _ => continue,
                };
                let t2 = self.across()[read.p.triangle as usize][edge];
                if t2 == u32::MAX {
                    continue;
                }
                let tri2 = &self.scene.triangles[t2 as usize];
                if lattice_steps(tri2, read.at.step) != read.n0 {
                    continue;
                }
                let side2 = usize::from(read.p.ng.dot(tri2.ng) < 0.0);
                let p2 = SurfacePoint {
                    triangle: t2,
                    ng: if side2 == 0 { tri2.ng } else { -tri2.ng },
                    ..*read.p
                };
                let read2 = LatticeRead {
                    slots: self.triangle_lattices(read.at, t2, side2),
                    p: &p2,
                    tri: tri2,
                    side: side2,
                    ..*read
                };
                // Points of this mesh triangle in the other's coordinates, just inside it.
                let centre = [1.0 / 3.0; 3];
                let inside = |b: [f64; 3]| {
                    let v = &read.tri.v;
                    let b2 = tri2.barycentric(v[0] * b[0] + v[1] * b[1] + v[2] * b[2]);
                    [0, 1, 2].map(|m| b2[m] * (1.0 - INTO) + centre[m] * INTO)
                };
                let mid = inside([0, 1, 2].map(|m| (bi[m] + bj[m]) / 2.0));
                let neighbour = lattice_triangle(n, mid).map(|c| c.0);
                if !self.refines(&mut Nodes::new(self, &read2, r), &neighbour) {
                    continue;
                }
                self.read_from(&read2, r + 1, inside(q))
            };
            let Some(there) = there else {
                continue;
            };
            let Some(here) = quadratic(n, &on_edge, |i, j| nodes.value((i, j))) else {
                continue;
            };
            add += (there - here) * along;
        }
        add
    }

    /// The value at `p` from the records near it ([`crate::records`]), fitted by [`fit`]
    /// over the records that weigh anything ([`record_weight`]: `R` is
    /// [`RADIUS_PER_HARMONIC`] times the harmonic mean distance of what the record's gather
    /// sees, at most [`LOOKUP`] spacings). Where the usable records' weights sum to less than
    /// [`MIN_WEIGHT`], the next refinement (half the spacing) is read; after the last, the
    /// usable records alone, and every record where none is usable. Later bounces read the
    /// first refinement only. `None` where no record is found.
    fn read_records(&self, p: &SurfacePoint, at: &Lookup, parent: Option<&str>) -> Option<Rgb> {
        let Lookup {
            bounces,
            level,
            kind,
            step,
        } = *at;
        let material = self.scene.triangles[p.triangle as usize].material;
        let (diffuse, glossy) = &self.records[self.slot(bounces, level)];
        let sets = match kind {
            Kind::Diffuse => diffuse,
            _ => glossy.get(&(material, kind))?,
        };
        let (mut partial, mut plain) = (None, None);
        // Later bounces, coarser, read the first refinement only.
        let refinements = if level == 0 { SITE_REFINEMENTS } else { 1 };
        // Diffuse refinements finer than the image shows are not read.
        let refinements = (1..refinements)
            .take_while(|&r| {
                kind != Kind::Diffuse || self.visible_spacing(p.x, step / f64::from(1u32 << r))
            })
            .count()
            + 1;
        for (r, set) in sets.iter().enumerate().take(refinements) {
            let sites = set.get_or_init(|| {
                let scene = self.scene;
                // Sites on the triangles that read records: those no longer than the step.
                Sites::new(scene, step / f64::from(1u32 << r), self.origin, |t| {
                    let tri = &scene.triangles[t as usize];
                    let ok = match kind {
                        Kind::Diffuse => {
                            matches!(scene.materials[tri.material].bsdf, Bsdf::Diffuse { .. })
                        }
                        _ => tri.material == material,
                    };
                    ok && lattice_steps(tri, step) == 1
                })
            });
            let max_radius = sites.spacing * LOOKUP;
            let (mut usable, mut every) = (Vec::new(), Vec::new());
            for (i, site) in sites.near(p.x) {
                // The most a record can weigh (at the largest radius), before making it.
                if record_weight(p, site, max_radius) == 0.0 {
                    continue;
                }
                let record = sites.record(i, |site| {
                    let id = self.graph.map(|g| {
                        let id = format!(
                            "gather b{bounces} L{level} {kind:?} m{material} r{r} site {i}"
                        );
                        g.edge(parent, &id);
                        id
                    });
                    self.record(site, at, max_radius, id.as_deref())
                });
                let w = record_weight(p, site, record.radius);
                if w == 0.0 {
                    continue;
                }
                let v = value_at(&record.value, p);
                if record.usable {
                    usable.push((site.x, v, w));
                }
                every.push((site.x, v, w));
            }
            let weight: f64 = usable.iter().map(|r| r.2).sum();
            if weight >= MIN_WEIGHT {
                return Some(fit(p, &usable));
            }
            if weight > 0.0 {
                partial = Some(fit(p, &usable));
            }
            if !every.is_empty() {
                plain = Some(fit(p, &every));
            }
        }
        // After the finest refinement: the usable records alone, else every record there
        // (a point next to where an object stands on a dense mesh; a gather of its own
        // would cost as much as all its neighbours' records).
        partial
            .or(plain)
            .or_else(|| self.nearest_records(p, at, &sets[0], parent))
    }

    /// Where no record weighs anything at any refinement (on a rough scan, a point whose
    /// normal differs by 30° or more from every site's near it, or that stands off their
    /// planes: folds, creases), the usable records of the first refinement's
    /// [`NEAREST_RECORDS`] nearest sites that face its way, weighted by inverse distance,
    /// rather than a gather of its own (which cost nefertiti's two-bounce render four fifths
    /// of its gathers: one per such shading point). `None` where there are none.
    fn nearest_records(
        &self,
        p: &SurfacePoint,
        at: &Lookup,
        set: &OnceLock<Sites<Record>>,
        parent: Option<&str>,
    ) -> Option<Rgb> {
        let sites = set.get()?;
        let max_radius = sites.spacing * LOOKUP;
        let mut near: Vec<(f64, u32)> = sites
            .near(p.x)
            .filter(|(_, site)| site.ns.dot(p.ns) > 0.0)
            .map(|(i, site)| ((p.x - site.x).length(), i))
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let (mut sum, mut weight) = (Rgb::ZERO, 0.0);
        for &(d, i) in near.iter().take(NEAREST_RECORDS) {
            let record = sites.record(i, |site| {
                let id = self.graph.map(|g| {
                    let id = format!("gather b{} L{} nearest site {i}", at.bounces, at.level);
                    g.edge(parent, &id);
                    id
                });
                self.record(site, at, max_radius, id.as_deref())
            });
            if record.usable {
                let w = 1.0 / (d + 0.1 * sites.spacing);
                sum += value_at(&record.value, p) * w;
                weight += w;
            }
        }
        (weight > 0.0).then(|| sum / weight)
    }

    /// The gather bundle at `p` itself, recorded in the bundle graph below `parent`.
    fn own_gather(&self, p: &SurfacePoint, bounces: u32, level: u32, parent: Option<&str>) -> Rgb {
        let id = self.graph.map(|g| {
            let id = format!("own gather b{bounces} t{} at {:.6}", p.triangle, p.x);
            g.edge(parent, &id);
            id
        });
        reflect(
            &self.incident(p, bounces, level, true, id.as_deref()).field,
            p,
        )
    }

    /// The gathered value at node `(i, j)` of a lattice of `n` steps on `tri` (side `side`).
    #[allow(clippy::too_many_arguments)]
    fn node(
        &self,
        p: &SurfacePoint,
        tri: &scene::flat::Triangle,
        side: usize,
        n: u32,
        (i, j): (u32, u32),
        at: &Lookup,
        id: Option<&str>,
    ) -> Node {
        // Nodes on the triangle's edges are moved a little inside: where a wall meets the
        // floor, a point on the meeting line sees the wall edge-on, while every point beside
        // it sees the wall fill a quarter of its view.
        let (u, v) = inset_node(n, i, j);
        let x = tri.v[0] + (tri.v[1] - tri.v[0]) * u + (tri.v[2] - tri.v[0]) * v;
        let ns = tri.shading_normal([1.0 - u - v, u, v]);
        let ns = if side == 0 { ns } else { -ns };
        let wo = match at.kind {
            Kind::CameraGlossy => (self.eye - x).normalize(),
            Kind::Diffuse | Kind::Field => ns,
        };
        // The node's own material (textured at the node), not the reading point's: a node's
        // value depends on the scene alone.
        let bsdf = self.bsdf_at(tri, x);
        let q = SurfacePoint {
            x,
            ns,
            wo,
            bsdf: &bsdf,
            ..*p
        };
        let seen = self.incident(&q, at.bounces, at.level, at.kind != Kind::Field, id);
        let value = stored(at.kind, &seen.field, &q);
        Node {
            value,
            usable: seen.inside <= INSIDE_FRACTION,
        }
    }

    /// The material of `tri` at point `x`, its textures read there.
    fn bsdf_at(&self, tri: &scene::flat::Triangle, x: DVec3) -> std::borrow::Cow<'a, Bsdf> {
        self.scene.materials[tri.material].bsdf_at(tri.uv.map(|m| m.at(x)))
    }

    /// The record of the gather made at `site`; its radius at most `max_radius`.
    fn record(&self, site: &Site, at: &Lookup, max_radius: f64, id: Option<&str>) -> Record {
        let tri = &self.scene.triangles[site.triangle as usize];
        let bsdf = &*self.bsdf_at(tri, site.x);
        let wo = match at.kind {
            Kind::CameraGlossy => (self.eye - site.x).normalize(),
            Kind::Diffuse | Kind::Field => site.ns,
        };
        let q = SurfacePoint {
            triangle: site.triangle,
            x: site.x,
            ng: site.ng,
            ns: site.ns,
            wo,
            bsdf,
        };
        let seen = self.incident(&q, at.bounces, at.level, at.kind == Kind::CameraGlossy, id);
        let value = stored(at.kind, &seen.field, &q);
        Record {
            value,
            usable: seen.inside <= INSIDE_FRACTION,
            radius: (RADIUS_PER_HARMONIC * seen.harmonic)
                .clamp(max_radius * MIN_RADIUS, max_radius),
        }
    }

    /// The light arriving at `p` through its gather bundle ([`Incident`]): `(ω_c, L · ∫cos
    /// dω)` per part (the finite sum's terms before the BRDF). `lobe`: the window may be
    /// `p`'s glossy lobe (for `p.wo` only); otherwise it is the hemicube, for any viewer.
    ///
    /// Each face's confined bundles go through the camera's shading kernel
    /// ([`crate::integrator`]'s `Shader`, with this gather's sink): the pieces of one window
    /// cell on one smooth or flat surface are shaded once, with area bundles shared by the
    /// face, so a gather seeing a dense mesh shades about one point per cell and surface, not
    /// one per triangle.
    fn incident(
        &self,
        p: &SurfacePoint,
        bounces: u32,
        level: u32,
        lobe: bool,
        id: Option<&str>,
    ) -> Incident {
        let g = (self.shading.quality.gather_grid >> level.min(16)).max(2) & !1;
        let tri = &self.scene.triangles[p.triangle as usize];
        let [a, b, c] = tri.v;
        let longest = (b - a).length().max((c - a).length()).max(1e-300);
        let side = orient3d(a, b, c, a + p.ng * longest);
        let mut field = Field::default();
        if side == Sign::Zero {
            return Incident {
                field,
                inside: 0.0,
                harmonic: 0.0,
            };
        }
        let clip = MirrorClip {
            triangle: p.triangle,
            verts: tri.v,
            side,
        };
        let (mut inside, mut all, mut per_distance) = (0.0, 0.0, 0.0);
        let (mut faces, mut confined) = (0, 0);
        let faces_of = windows(p, g, lobe);
        let hemicube = faces_of.len() > 1;
        let mut sample_first = true;
        for (frame, window) in faces_of {
            if window.is_empty() {
                continue;
            }
            if (self.stop)() {
                break;
            }
            bump(&self.counters.gathers, level, 1);
            let view = CameraView::lazy(self.scene, &frame);
            // Subdivided exactly, in tiles as the camera's image is (a fragment meets every
            // unconfined piece left in its window), unless the walk meets more fragments than
            // the face has sub-cells (and than DENSE_FRAGMENTS): then the face sees a dense
            // mesh and is sampled, for about its sub-cells' cost. In a scene of more fragments
            // than that the face is sampled first: a sampled walk visits fewer fragments than
            // the exact one (which culls by its uncovered rectangle alone, while the sampled
            // one also skips boxes no free sub-cell's ray meets), so one that visits more than
            // the budget decides the face without the exact walk's attempt. A gather whose
            // last face was subdivided exactly tries the exact walk first.
            let cells = crate::window::signed_area(&window.verts).abs();
            let subcells = cells * f64::from(SUBCELLS * SUBCELLS);
            let budget = (subcells as u64).max(DENSE_FRAGMENTS);
            let sample = || sample_window(self.scene, &frame, &view, &window, Some(clip), SUBCELLS);
            let sampled_first =
                (sample_first && self.scene.bsp.fragments.len() as u64 > budget).then(sample);
            let dense = sampled_first.as_ref().is_some_and(|s| s.visited > budget);
            let mut visited = 0;
            let exact: Option<Vec<_>> = if dense {
                None
            } else {
                tiles(&window, tiles_per_side(self.scene.triangles.len()))
                    .into_iter()
                    .map(|sub| {
                        subdivide_window_within(
                            self.scene,
                            &frame,
                            &view,
                            sub,
                            Some(clip),
                            &mut visited,
                            budget,
                        )
                        .map(|r| r.confined)
                    })
                    .collect::<Option<Vec<_>>>()
                    .map(|v| v.concat())
            };
            // A sampled face's sub-cells are quarters of its cells already.
            let quarters = hemicube && exact.is_some();
            sample_first = exact.is_none();
            let result = exact.unwrap_or_else(|| {
                bump(&self.counters.sampled, level, 1);
                sampled_first.unwrap_or_else(sample).confined
            });
            bump(&self.counters.confined, level, result.len() as u64);
            faces += 1;
            confined += result.len();
            let (cw, ch) = (frame.sensor.width, frame.sensor.height);
            let mut sink = GatherSink {
                scene: self.scene,
                frame: &frame,
                ng: p.ng,
                lobe,
                width: cw,
                cells: vec![(DVec3::ZERO, Rgb::ZERO); if lobe { 0 } else { (cw * ch) as usize }],
                field: &mut field.terms,
                vector: &mut field.vector,
                shaded: &mut field.shaded,
                ns: p.ns,
                all: 0.0,
                inside: 0.0,
                per_distance: 0.0,
            };
            let shader = Shader::for_gather(
                self.scene,
                &frame,
                &self.own_shading,
                self,
                &self.mirror_views,
                self.graph,
                self.stop,
                bounces,
                level + 1,
                (self.shading.quality.gather_nodes > 0).then_some(&self.direct),
                quarters,
            );
            let mut stats = LightStats::default();
            shader.shade(&result, &|_| DVec3::ZERO, id, &mut sink, &mut stats);
            bump(&self.counters.shading_points, level, stats.shading_points);
            all += sink.all;
            inside += sink.inside;
            per_distance += sink.per_distance;
            // A field (for any viewer) keeps one term per cell: the cosine-weighted mean
            // direction and the summed light of the parts in it; the widest cell with light
            // sets the spread.
            let cells = std::mem::take(&mut sink.cells);
            for (k, (d, l)) in cells.into_iter().enumerate() {
                if l == Rgb::ZERO {
                    continue;
                }
                let (x, y) = ((k as u32 % cw) as f64, (k as u32 / cw) as f64);
                field.spread = field.spread.max(cell_side(&frame, x, y));
                field.terms.push((d.normalize(), l));
            }
        }
        let inside = if all > 0.0 { inside / all } else { 0.0 };
        // Lights and what is seen past mirrors count as far away.
        let harmonic = if per_distance > 0.0 {
            all / per_distance
        } else {
            f64::INFINITY
        };
        if let (Some(g), Some(id)) = (self.graph, id) {
            g.node(id, NodeKind::Gather, || {
                format!(
                    "gather L{level} on triangle {}\n{faces} faces, {confined} confined\ninside {:.0}%",
                    p.triangle,
                    100.0 * inside
                )
            });
        }
        Incident {
            field,
            inside,
            harmonic,
        }
    }
}

/// A gather face's sink: each piece the shading kernel hands over weighs `∫cos θ dω` over its
/// directions (Lambert's closed form, exact); lit pieces add `(ω_c, L · ∫cos dω)` to the field
/// (per piece for a lobe, per cell for a field for any viewer), pieces on back faces of
/// one-sided surfaces count towards the inside fraction, and every piece towards the
/// harmonic mean distance (lights at their distance, what is seen in mirrors as far away).
struct GatherSink<'f> {
    scene: &'f PreparedScene,
    frame: &'f Frame,
    ng: DVec3,
    lobe: bool,
    width: u32,
    cells: Vec<(DVec3, Rgb)>,
    field: &'f mut Vec<(DVec3, Rgb)>,
    vector: &'f mut glam::DMat3,
    shaded: &'f mut Rgb,
    ns: DVec3,
    all: f64,
    inside: f64,
    per_distance: f64,
}

impl Sink for GatherSink<'_> {
    fn add(&mut self, cell: SinkPiece, v: DVec3, seen: Seen, depth: u32) {
        if cell.area < SLIVER_CELLS {
            return;
        }
        let frame = self.frame;
        let dirs: Vec<DVec3> = cell
            .part
            .iter()
            .map(|&q| frame.direction(q).normalize())
            .collect();
        let (w, omega) = cosine_integral_and_vector(&dirs, self.ng);
        let c = centroid(cell.part);
        if seen != Seen::Emission {
            let apex = frame.lens.apex;
            let distance = match seen {
                _ if depth > 0 => f64::INFINITY,
                Seen::Triangle(t) | Seen::Behind(t) => frame
                    .on_plane(&self.scene.triangles[t as usize], c)
                    .map_or(f64::INFINITY, |y| (y - apex).length()),
                Seen::Light(l) => self.scene.lights[l as usize].distance(apex).max(0.0),
                Seen::Emission => f64::INFINITY,
            };
            self.all += w;
            self.per_distance += w / distance;
            if matches!(seen, Seen::Behind(_)) {
                self.inside += w;
                return;
            }
        }
        let radiance = v / cell.area;
        if radiance == Rgb::ZERO {
            return;
        }
        *self.shaded += radiance * self.ns.dot(omega).max(0.0);
        *self.vector +=
            glam::DMat3::from_cols(radiance * omega.x, radiance * omega.y, radiance * omega.z);
        let d = frame.direction(c).normalize();
        if self.lobe {
            self.field.push((d, radiance * w));
        } else {
            let ch = self.cells.len() as u32 / self.width;
            let (x, y) = (cell.x.min(self.width - 1), cell.y.min(ch - 1));
            let slot = &mut self.cells[(y * self.width + x) as usize];
            slot.0 += d * w;
            slot.1 += radiance * w;
        }
    }
}

/// The lattice spacing of a material relative to a diffuse one's: a glossy reflection
/// changes over about twice its roughness (the lobe's width in radians) times the distance
/// to what it reflects, so glossy lattices are finer, down to an eighth.
fn lobe_scale(bsdf: &Bsdf) -> f64 {
    match *bsdf {
        Bsdf::Beckmann { alpha, .. }
        | Bsdf::RoughConductor { alpha, .. }
        | Bsdf::RoughPlastic { alpha, .. } => (2.0 * alpha).clamp(0.125, 1.0),
        Bsdf::Facet { sigma, .. } => (2.0 * sigma).clamp(0.125, 1.0),
        _ => 1.0,
    }
}

/// The weight of a record at `site` of radius `radius` for point `p`: `(1 − t)²` for
/// `t = d/R + √((1 − n·nᵢ)/(1 − cos 30°)) + 4 |(x − xᵢ)·nᵢ| / R` below 1, else 0. It only
/// grows with the radius.
fn record_weight(p: &SurfacePoint, site: &Site, radius: f64) -> f64 {
    if radius <= 0.0 {
        return 0.0;
    }
    let d = p.x - site.x;
    let cos = p.ns.dot(site.ns);
    if cos <= COS_NORMALS {
        return 0.0;
    }
    let t = d.length() / radius
        + ((1.0 - cos).max(0.0) / (1.0 - COS_NORMALS)).sqrt()
        + 4.0 * d.dot(site.ns).abs() / radius;
    if t >= 1.0 {
        0.0
    } else {
        (1.0 - t) * (1.0 - t)
    }
}

/// The value at `p` of the weighted records `(xᵢ, vᵢ, wᵢ)` (weights positive): a linear
/// function over `p`'s tangent plane fitted by weighted least squares (moving least squares:
/// it keeps a gradient where the weighted mean would flatten it), clamped to the records'
/// range; the weighted mean where the records do not span the plane.
fn fit(p: &SurfacePoint, records: &[(DVec3, Rgb, f64)]) -> Rgb {
    let total: f64 = records.iter().map(|r| r.2).sum();
    let mean = records.iter().map(|&(_, v, w)| v * w).sum::<Rgb>() / total;
    if records.len() < 3 {
        return mean;
    }
    let (t1, t2) = p.ns.any_orthonormal_pair();
    // Normal equations of [a, b₁, b₂]: Σ w [1 u₁ u₂]ᵀ[1 u₁ u₂] · c = Σ w [1 u₁ u₂]ᵀ v.
    let mut m = glam::DMat3::ZERO;
    let (mut r0, mut r1, mut r2) = (Rgb::ZERO, Rgb::ZERO, Rgb::ZERO);
    let mut scale = 0.0f64;
    for &(x, v, w) in records {
        let d = x - p.x;
        let u = DVec3::new(1.0, d.dot(t1), d.dot(t2));
        scale = scale.max(u.y.abs()).max(u.z.abs());
        m += glam::DMat3::from_cols(u * (w * u.x), u * (w * u.y), u * (w * u.z));
        r0 += v * (w * u.x);
        r1 += v * (w * u.y);
        r2 += v * (w * u.z);
    }
    // Ill-conditioned (records along a line, or one heavy record): the mean.
    let det = m.determinant();
    if det.is_nan() || det.abs() <= 1e-6 * total * total * total * scale.powi(4) {
        return mean;
    }
    let inv = m.inverse();
    // a = first row of M⁻¹ times the right-hand sides.
    let row = DVec3::new(inv.x_axis.x, inv.y_axis.x, inv.z_axis.x);
    let a = r0 * row.x + r1 * row.y + r2 * row.z;
    let (mut lo, mut hi) = (Rgb::splat(f64::INFINITY), Rgb::splat(f64::NEG_INFINITY));
    for &(_, v, _) in records {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    a.clamp(lo, hi)
}

/// The finite sum `Σ f(ω_c, ωo) · L_c ∫cos dω` of an incident field at `p`, the BRDF spread
/// over the field's cells ([`Bsdf::eval_local_spread`], [`Field`]): a lobe narrower than the
/// cells would otherwise be sampled at a few directions, bright where one falls near its
/// peak and dark between (the light within a cell is its mean anyway).
fn reflect(field: &Field, p: &SurfacePoint) -> Rgb {
    field
        .terms
        .iter()
        .map(|&(wi, l)| p.bsdf.eval_local_spread(p.ns, wi, p.wo, field.spread) * l)
        .sum()
}

/// The side in radians of the cell `(x, y)` of a gather window's frame: the square root of
/// the solid angle its four corners' directions span.
fn cell_side(frame: &Frame, x: f64, y: f64) -> f64 {
    let d = |u: f64, v: f64| frame.direction(glam::DVec2::new(u, v)).normalize();
    let (a, b, c, e) = (d(x, y), d(x + 1.0, y), d(x + 1.0, y + 1.0), d(x, y + 1.0));
    (0.5 * ((c - a).cross(e - b)).length()).sqrt()
}

/// The size of a colour: the sum of its channels' magnitudes.
fn size(c: Rgb) -> f64 {
    c.x.abs() + c.y.abs() + c.z.abs()
}

/// The lattice triangle of a lattice of `n` steps holding barycentric coordinates `b`: its
/// corners `(i, j)`, the first the one its two edges leave from, with their weights.
pub(crate) fn lattice_triangle(n: u32, b: [f64; 3]) -> [((u32, u32), f64); 3] {
    let (s, t) = (b[1] * f64::from(n), b[2] * f64::from(n));
    let i = (s.floor().max(0.0) as u32).min(n - 1);
    let j = (t.floor().max(0.0) as u32).min(n - 1 - i);
    let (fs, ft) = (s - f64::from(i), t - f64::from(j));
    if fs + ft <= 1.0 || i + j + 2 > n {
        [((i, j), 1.0 - fs - ft), ((i + 1, j), fs), ((i, j + 1), ft)]
    } else {
        [
            ((i + 1, j + 1), fs + ft - 1.0),
            ((i, j + 1), 1.0 - fs),
            ((i + 1, j), 1.0 - ft),
        ]
    }
}

/// Linear interpolation over the lattice triangle `corners` ([`lattice_triangle`]) whose
/// node values `value` gives (with whether each is usable): the weighted sum and the weight
/// of the usable nodes, and the interpolation over all nodes.
pub(crate) fn interpolate(
    corners: &[((u32, u32), f64); 3],
    mut value: impl FnMut(u32, u32) -> (Rgb, bool),
) -> (Rgb, f64, Rgb) {
    let (mut sum, mut weight, mut plain, mut total) = (Rgb::ZERO, 0.0, Rgb::ZERO, 0.0);
    for &((ci, cj), w) in corners {
        let w = w.clamp(0.0, 1.0);
        if w == 0.0 {
            continue;
        }
        let (v, usable) = value(ci, cj);
        if usable {
            sum += v * w;
            weight += w;
        }
        plain += v * w;
        total += w;
    }
    if total <= 0.0 {
        return (Rgb::ZERO, 0.0, Rgb::ZERO);
    }
    // Normalised by the total weight (clamping may leave it off 1 outside the triangle).
    (sum / total, weight / total, plain / total)
}

/// Lattice node `(i, j)` in signed coordinates, for stepping off the lattice.
fn signed((i, j): (u32, u32)) -> (i64, i64) {
    (i64::from(i), i64::from(j))
}

/// The value of node `x` of a lattice of `n` steps from `value`, `None` where `x` lies off
/// the lattice or the node is not usable.
fn usable_node(
    n: u32,
    value: &mut impl FnMut(u32, u32) -> (Rgb, bool),
    x: (i64, i64),
) -> Option<Rgb> {
    if x.0 < 0 || x.1 < 0 || x.0 + x.1 > i64::from(n) {
        return None;
    }
    let (v, usable) = value(x.0 as u32, x.1 as u32);
    usable.then_some(v)
}

/// An estimate of linear interpolation's error over the lattice triangle `corners` (of a
/// lattice of `n` steps), from the three nodes across its edges: with the triangle `P`,
/// `P + u`, `P + v`, the parallelograms it makes with them give the second differences
/// `Δ₁ = f(P) + f(P+u+v) − f(P+u) − f(P+v) = uHv`, `Δ₂ = f(P+v) + f(P+u−v) − f(P) − f(P+u)
/// = vHv − uHv` and `Δ₃ = f(P+u) + f(P+v−u) − f(P) − f(P+v) = uHu − uHv` (`H` the Hessian),
/// and the error at the midpoint of an edge `e` is `eHe / 8`: the largest of
/// `|Δ₁ + Δ₃|`, `|Δ₁ + Δ₂|`, `|Δ₂ + Δ₃|` over 8 (summed over the channels). Where a node
/// across an edge lies off the lattice or inside an object, the other differences alone
/// (each over 4). `None` where no difference is available.
fn interpolation_error(
    n: u32,
    corners: &[((u32, u32), f64); 3],
    mut value: impl FnMut(u32, u32) -> (Rgb, bool),
) -> Option<f64> {
    let (p, a, b) = (
        signed(corners[0].0),
        signed(corners[1].0),
        signed(corners[2].0),
    );
    let (u, v) = ((a.0 - p.0, a.1 - p.1), (b.0 - p.0, b.1 - p.1));
    let mut node = |x: (i64, i64)| usable_node(n, &mut value, x);
    let (fp, fa, fb) = (node(p)?, node(a)?, node(b)?);
    let d1 = node((p.0 + u.0 + v.0, p.1 + u.1 + v.1)).map(|f| fp + f - fa - fb);
    let d2 = node((p.0 + u.0 - v.0, p.1 + u.1 - v.1)).map(|f| fb + f - fp - fa);
    let d3 = node((p.0 + v.0 - u.0, p.1 + v.1 - u.1)).map(|f| fa + f - fp - fb);
    if let (Some(d1), Some(d2), Some(d3)) = (d1, d2, d3) {
        let e = size(d1 + d3).max(size(d1 + d2)).max(size(d2 + d3));
        return Some(e / 8.0);
    }
    [d1, d2, d3]
        .into_iter()
        .flatten()
        .map(|d| size(d) / 4.0)
        .reduce(f64::max)
}

/// Quadratic interpolation over the lattice triangle `corners` ([`lattice_triangle`]) of a
/// lattice of `n` steps, continuous from one lattice triangle to the next: the linear value
/// minus `Σ ½ c_ij λ_i λ_j` over the triangle's edges `ij` (`λ` the point's barycentric
/// coordinates in it), where `c_ij` is the light's second difference along the edge's own line
/// — the mean of those at its two ends, `f(P − e) − 2 f(P) + f(P + e)` and
/// `f(P) − 2 f(P + e) + f(P + 2e)`, from the nodes on that line (one of them where the other
/// leaves the lattice or meets a node that is not usable, none — by the lattice's three
/// corners, where an edge's line holds two nodes —: linear along it). Exact for a
/// quadratic (`c_ij = eHe`, the midpoint's value is the linear one minus `eHe / 8`); along an
/// edge only that edge's nodes count, so two triangles agree on the edge they share. Each
/// `|c_ij|` is at most four times the larger of its ends' values (so the midpoint moves by at
/// most half of it), and the value is at least zero. `None` where a corner is not usable.
fn quadratic(
    n: u32,
    corners: &[((u32, u32), f64); 3],
    mut value: impl FnMut(u32, u32) -> (Rgb, bool),
) -> Option<Rgb> {
    let mut node = |x: (i64, i64)| usable_node(n, &mut value, x);
    let idx = corners.map(|c| signed(c.0));
    let mut f = [Rgb::ZERO; 3];
    for (k, &x) in idx.iter().enumerate() {
        f[k] = node(x)?;
    }
    let mut q = Rgb::ZERO;
    for k in 0..3 {
        let (i, j) = (k, (k + 1) % 3);
        let (p, r) = (idx[i], idx[j]);
        let e = (r.0 - p.0, r.1 - p.1);
        let before = node((p.0 - e.0, p.1 - e.1)).map(|g| g - f[i] * 2.0 + f[j]);
        let after = node((r.0 + e.0, r.1 + e.1)).map(|g| f[i] - f[j] * 2.0 + g);
        let c = match (before, after) {
            (Some(a), Some(b)) => (a + b) * 0.5,
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => continue,
        };
        let bound = f[i].max(f[j]) * 4.0;
        q += c.clamp(-bound, bound) * (0.5 * corners[i].1 * corners[j].1);
    }
    let linear = f[0] * corners[0].1 + f[1] * corners[1].1 + f[2] * corners[2].1;
    Some((linear - q).max(Rgb::ZERO))
}

/// Triangles per tile of a gather window: a window is subdivided in `k × k` tiles for about
/// this many of the scene's triangles per tile (as the camera's tiles, [`crate::aov::tile_size`]).
pub const TRIANGLES_PER_TILE: usize = 96;

/// Tiles per side of a gather window for a scene of `triangles` triangles (after merging):
/// 1 up to [`TRIANGLES_PER_TILE`], at most 64.
fn tiles_per_side(triangles: usize) -> u32 {
    ((triangles as f64 / TRIANGLES_PER_TILE as f64).sqrt().ceil() as u32).clamp(1, 64)
}

/// `window` cut into the `k × k` tiles of its bounding box (the parts that are not empty);
/// the window itself for `k = 1`.
fn tiles(window: &Window, k: u32) -> Vec<Window> {
    if k <= 1 {
        return vec![window.clone()];
    }
    let (mut lo, mut hi) = (window.verts[0], window.verts[0]);
    for &p in &window.verts {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let at = |a: f64, b: f64, i: u32| a + (b - a) * f64::from(i) / f64::from(k);
    let mut out = Vec::new();
    for j in 0..k {
        let (v0, v1) = (at(lo.y, hi.y, j), at(lo.y, hi.y, j + 1));
        let (row, _) = split(
            window,
            &Line2 {
                a: 0.0,
                b: 1.0,
                c: -v0,
            },
            BORDER,
        );
        let (row, _) = split(
            &row,
            &Line2 {
                a: 0.0,
                b: -1.0,
                c: v1,
            },
            BORDER,
        );
        if row.is_empty() {
            continue;
        }
        for i in 0..k {
            let (u0, u1) = (at(lo.x, hi.x, i), at(lo.x, hi.x, i + 1));
            let (t, _) = split(
                &row,
                &Line2 {
                    a: 1.0,
                    b: 0.0,
                    c: -u0,
                },
                BORDER,
            );
            let (t, _) = split(
                &t,
                &Line2 {
                    a: -1.0,
                    b: 0.0,
                    c: u1,
                },
                BORDER,
            );
            if !t.is_empty() {
                out.push(t);
            }
        }
    }
    out
}

/// The windows of the gather bundle at `p` with `g` cells per side: the hemicube's five
/// faces over the geometric normal, or one face around the mirror direction for a glossy
/// lobe narrower than 60°, cut by the horizon.
fn windows(p: &SurfacePoint, g: u32, lobe: bool) -> Vec<(Frame, Window)> {
    let n = p.ng;
    let half_angle = match *p.bsdf {
        Bsdf::Beckmann { alpha, .. } | Bsdf::RoughConductor { alpha, .. } => {
            Some((3.0 * alpha).atan())
        }
        Bsdf::Facet { sigma, .. } => Some((3.0 * sigma).min(1.0).asin()),
        _ => None,
    };
    let gf = f64::from(g);
    if let Some(theta_h) = half_angle.filter(|t| lobe && 2.0 * t < 60f64.to_radians()) {
        let r = (p.ns * (2.0 * p.ns.dot(p.wo)) - p.wo).normalize();
        if r.is_finite() {
            let (right, up) = r.any_orthonormal_pair();
            let tan = (2.0 * theta_h).tan();
            // One face instead of five: twice the cells per side, for about as many in all.
            let frame = Frame::looking(p.x, r, right, up, tan, tan, 2 * g, 2 * g);
            let whole = Window::rect(0.0, 0.0, 2.0 * gf, 2.0 * gf);
            let (above, _) = split(&whole, &frame.film_line(n), BORDER);
            return vec![(frame, above)];
        }
    }
    let (t, b) = n.any_orthonormal_pair();
    let mut out = vec![(
        Frame::looking(p.x, n, t, b, 1.0, 1.0, g, g),
        Window::rect(0.0, 0.0, gf, gf),
    )];
    for f in [t, b, -t, -b] {
        let right = f.cross(n);
        out.push((
            Frame::looking(p.x, f, right, n, 1.0, 1.0, g, g),
            Window::rect(0.0, 0.0, gf, gf * 0.5),
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quadratic `f(i, j) = ½ xᵀHx + g·x + c` over lattice coordinates, the same in each
    /// channel.
    fn quadratic(h: [f64; 3], i: u32, j: u32) -> (Rgb, bool) {
        let (x, y) = (f64::from(i), f64::from(j));
        let f = 0.5 * (h[0] * x * x + 2.0 * h[1] * x * y + h[2] * y * y) + 0.3 * x - 0.7 * y + 5.0;
        (Rgb::splat(f), true)
    }

    /// Linear interpolation's largest error at an edge's midpoint over the lattice triangle
    /// `corners`, for the quadratic of Hessian `h`: `|eHe| / 8`.
    fn edge_error(h: [f64; 3], corners: &[((u32, u32), f64); 3]) -> f64 {
        let mut worst = 0.0f64;
        for (k, l) in [(0, 1), (1, 2), (2, 0)] {
            let (a, b) = (corners[k].0, corners[l].0);
            let e = (
                f64::from(b.0) - f64::from(a.0),
                f64::from(b.1) - f64::from(a.1),
            );
            let ehe = h[0] * e.0 * e.0 + 2.0 * h[1] * e.0 * e.1 + h[2] * e.1 * e.1;
            worst = worst.max(ehe.abs() / 8.0);
        }
        worst
    }

    /// The lattice's quadratic reading reproduces a quadratic on a lattice of 8 steps, on
    /// triangles at the lattice's border too (one-sided second differences there), except the
    /// six by its corners with an edge on a line of two nodes (linear along it).
    #[test]
    fn lattice_reading_reproduces_a_quadratic() {
        let n = 8;
        let h = [0.4, -0.3, 0.9];
        let exact = |x: f64, y: f64| {
            0.5 * (h[0] * x * x + 2.0 * h[1] * x * y + h[2] * y * y) + 0.3 * x - 0.7 * y + 5.0
        };
        let mut worst: f64 = 0.0;
        for a in 0..40 {
            for c in 0..(40 - a) {
                let b = [
                    1.0 - (f64::from(a) + 0.3) / 40.0 - (f64::from(c) + 0.3) / 40.0,
                    (f64::from(a) + 0.3) / 40.0,
                    (f64::from(c) + 0.3) / 40.0,
                ];
                let corners = lattice_triangle(n, b);
                let on = |(i, j): (i64, i64)| i >= 0 && j >= 0 && i + j <= i64::from(n);
                let short = (0..3).any(|k| {
                    let (p, r) = (signed(corners[k].0), signed(corners[(k + 1) % 3].0));
                    let e = (r.0 - p.0, r.1 - p.1);
                    !on((p.0 - e.0, p.1 - e.1)) && !on((r.0 + e.0, r.1 + e.1))
                });
                if short {
                    continue;
                }
                let q = super::quadratic(n, &corners, |i, j| quadratic(h, i, j)).unwrap();
                let f = exact(b[1] * f64::from(n), b[2] * f64::from(n));
                worst = worst.max((q.x - f).abs());
            }
        }
        assert!(worst < 1e-9, "off the quadratic by {worst}");
    }

    /// Two lattice triangles read the same value on the edge they share, for a light that is
    /// not quadratic (the reading is continuous across the lattice).
    #[test]
    fn lattice_reading_is_continuous_across_lattice_triangles() {
        let n = 8;
        let f = |i: u32, j: u32| {
            let (x, y) = (f64::from(i), f64::from(j));
            (
                Rgb::splat((0.3 * x - 0.2 * y).exp() + 0.1 * x * x * y),
                true,
            )
        };
        let mut checked = 0;
        for i in 0..n - 1 {
            for j in 0..n - 1 - i {
                for t in [0.2, 0.5, 0.9] {
                    // The edge from (i + 1, j) to (i, j + 1), seen from below and from above.
                    let below = [((i, j), 0.0), ((i + 1, j), 1.0 - t), ((i, j + 1), t)];
                    let above = [
                        ((i + 1, j + 1), 0.0),
                        ((i, j + 1), t),
                        ((i + 1, j), 1.0 - t),
                    ];
                    let a = super::quadratic(n, &below, f).unwrap();
                    let b = super::quadratic(n, &above, f).unwrap();
                    assert!(
                        (a.x - b.x).abs() < 1e-9,
                        "({i}, {j}) at {t}: {} against {}",
                        a.x,
                        b.x
                    );
                    checked += 1;
                }
            }
        }
        assert!(checked > 50);
    }

    #[test]
    fn the_interpolation_error_is_exact_for_quadratics() {
        let n = 8;
        for h in [
            [1.0, 0.0, 1.0],
            [0.0, 1.0, 0.0],
            [-2.0, 0.5, 0.3],
            [0.0, 0.0, 0.0],
        ] {
            // Up and down lattice triangles inside the lattice, where all three nodes across
            // their edges exist.
            for b in [[0.55, 0.3, 0.15], [0.4, 0.32, 0.28], [0.2, 0.41, 0.39]] {
                let corners = lattice_triangle(n, b);
                let e = interpolation_error(n, &corners, |i, j| quadratic(h, i, j)).unwrap();
                // Summed over the three channels.
                let want = 3.0 * edge_error(h, &corners);
                assert!(
                    (e - want).abs() < 1e-9,
                    "H {h:?} at {b:?}: {e} against {want}"
                );
                // Linear interpolation's actual error at the first edge's midpoint.
                let (a, c) = (corners[0].0, corners[1].0);
                let mid = |p: u32, q: u32| f64::from(p + q) / 2.0;
                let (x, y) = (mid(a.0, c.0), mid(a.1, c.1));
                let f = 0.5 * (h[0] * x * x + 2.0 * h[1] * x * y + h[2] * y * y) + 0.3 * x
                    - 0.7 * y
                    + 5.0;
                let lin = (quadratic(h, a.0, a.1).0.x + quadratic(h, c.0, c.1).0.x) / 2.0;
                assert!((lin - f).abs() <= e / 3.0 + 1e-9);
            }
        }
    }

    #[test]
    fn the_interpolation_error_skips_what_it_cannot_read() {
        let n = 4;
        // The corner triangle at (0, 0): the nodes across two of its edges lie off the
        // lattice; the one across the third gives uHv alone.
        let corners = lattice_triangle(n, [0.9, 0.05, 0.05]);
        assert_eq!(corners[0].0, (0, 0));
        let e = interpolation_error(n, &corners, |i, j| quadratic([0.0, 1.0, 0.0], i, j));
        assert!((e.unwrap() - 3.0 / 4.0).abs() < 1e-12);
        // Nodes inside an object are not read; with a corner of the triangle inside, none.
        let hidden = |i: u32, j: u32| (quadratic([1.0, 0.0, 1.0], i, j).0, (i, j) != (0, 0));
        assert!(interpolation_error(n, &corners, hidden).is_none());
    }
}
