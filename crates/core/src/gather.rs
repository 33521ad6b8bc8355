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
//! * The grid: the points are the nodes of a lattice on each triangle, `n` steps per edge,
//!   spaced about `diagonal / gather_nodes` (glossy: times twice the roughness, at least
//!   an eighth); a shading point reads its value by linear
//!   interpolation over the lattice triangle holding it. A node inside another object (more
//!   than [`INSIDE_FRACTION`] of its cosine-weighted view on back faces of one-sided
//!   surfaces) is not interpolated from: a point whose lattice triangle holds such a node
//!   (next to where an object stands on the surface) reads a lattice four times finer
//!   there, twice; on the finest it interpolates from the usable nodes alone, and with none
//!   it gathers for itself. Later bounces read the first lattice only, and use all of its
//!   nodes where none is usable.
//!   With `gather_nodes` 0 there is no lattice: every shading point gathers for itself (a
//!   reference for the lattice's error; slow).
//! * Coarsening (§4.2, "the accuracy should decrease as the bundle is the result of
//!   multiple bounces"): each further bounce halves the gather grid (down to 2) and doubles
//!   the node spacing.
//! * Caching: a diffuse node's value does not depend on the viewer, so each node is gathered
//!   once per render and bounce level, whichever tile asks first (two threads asking at the
//!   same moment may both compute it, with the same result). A glossy node's value
//!   does: for the camera's eye its lattice holds the radiance towards the eye, gathered
//!   through the lobe; for glossy surfaces seen by gathers or in mirrors it holds the
//!   incident light of a hemicube gather, one term per cell (its cosine-weighted mean
//!   direction and light), and the BRDF is summed over it for each viewer — the coarser
//!   finite sum of a later bounce.
//! * Lights seen by a gather add nothing (the light bundles count them as direct light),
//!   except through a mirror, which reflects them as a child bundle does for the camera.
//!
//! Every node is computed from the scene alone, so the image is the same on any number of
//! threads.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, OnceLock, RwLock};

use glam::{DVec2, DVec3};
use pga::predicates::orient3d;
use pga::Sign;
use scene::{Bsdf, Rgb};

use crate::area_bundle::{area_bundle, AreaBundle};
use crate::bundle::Target;
use crate::bundle_graph::{BundleGraph, NodeKind};
use crate::camera_bundles::{subdivide_window, CameraView, Confined, Frame, MirrorClip};
use crate::coverage::for_each_cell;
use crate::light_bundle::cosine_integral_of;
use crate::prepared::PreparedScene;
use crate::shading::Shading;
use crate::window::{centroid, signed_area, split, Window, BORDER};

/// A lattice node whose cosine-weighted view is more than this fraction back faces of
/// one-sided surfaces lies inside an object, and is not interpolated from.
pub const INSIDE_FRACTION: f64 = 0.1;

/// How far lattice nodes move towards the triangle's centroid, as a fraction of their
/// distance to it.
pub const NODE_INSET: f64 = 1e-6;

/// Lattices per triangle: where a lattice triangle holds a node inside an object, the point
/// reads the next lattice, with four times as many steps per edge; after the last, it gathers
/// for itself.
pub const REFINEMENTS: usize = 3;

/// The most lattice steps along a triangle's edge (of the first lattice).
pub const MAX_LATTICE: u32 = 64;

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
        }
    }
}

fn bump(a: &[AtomicU64; 8], level: u32, by: u64) {
    a[(level as usize).min(7)].fetch_add(by, Ordering::Relaxed);
}

/// A gathered value at a lattice node: the reflected radiance (diffuse surfaces, and glossy
/// ones for the camera's eye), or the incident field for any viewer (glossy surfaces seen
/// by gathers or in mirrors).
#[derive(Clone, Debug)]
struct Node {
    value: NodeValue,
    usable: bool,
}

/// What a lattice holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// Diffuse: reflected radiance, the same for every viewer.
    Diffuse,
    /// Glossy, seen by the camera: reflected radiance towards the eye.
    CameraGlossy,
    /// Glossy, seen by gathers or in mirrors: the incident field, reflected per viewer.
    Field,
}

#[derive(Clone, Debug)]
enum NodeValue {
    Radiance(Rgb),
    Field(Arc<[(DVec3, Rgb)]>),
}

/// One triangle's lattice for one side and bounce level: nodes `(i, j)` with `i + j ≤ n`,
/// each gathered on first use. A node's value depends on the scene alone; two threads that
/// both compute it store the same value.
struct Lattice {
    n: u32,
    nodes: RwLock<HashMap<(u32, u32), Node>>,
}

/// One triangle's lattices: per side (+ 2 for incident fields) and refinement.
type TriangleLattices = [[OnceLock<Lattice>; REFINEMENTS]; 4];

/// The gather bundles of one render: settings, the lattices, the counts.
pub struct Gather<'a> {
    scene: &'a PreparedScene,
    shading: &'a Shading<'a>,
    /// The camera's eye: the viewer of the glossy lattices.
    eye: DVec3,
    max_bounces: u32,
    /// Node spacing at level 0.
    spacing: f64,
    /// Lattices per (bounces left − 1, triangle, side + 2 for incident fields, refinement);
    /// a triangle's are allocated when first read.
    lattices: Vec<Vec<OnceLock<Box<TriangleLattices>>>>,
    /// The counts.
    pub counters: GatherCounters,
    /// The bundle graph, when one is recorded.
    graph: Option<&'a BundleGraph>,
    /// Polled before each gather face: once it returns `true` (a time limit), gathers return
    /// at once with what they have (the render discards every tile still running).
    stop: &'a (dyn Fn() -> bool + Sync),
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
        let diagonal = if scene.triangles.is_empty() {
            1.0
        } else {
            (hi - lo).length()
        };
        let levels = max_bounces.saturating_sub(1) as usize;
        let lattices = (0..levels)
            .map(|_| {
                (0..scene.triangles.len())
                    .map(|_| OnceLock::new())
                    .collect()
            })
            .collect();
        Self {
            scene,
            shading,
            eye,
            max_bounces,
            spacing: diagonal / f64::from(shading.quality.gather_nodes.max(1)),
            lattices,
            counters: GatherCounters::default(),
            graph: None,
            stop: &|| false,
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

    /// The level of a gather for a point with `bounces` reflections left after its own
    /// (0 for the points the camera sees directly).
    fn level(&self, bounces: u32) -> u32 {
        self.max_bounces.saturating_sub(1).saturating_sub(bounces)
    }

    /// The radiance leaving `p` towards its viewer that was reflected at least once before
    /// (by other surfaces), with up to `bounces` (≥ 1) reflections before `p`'s own.
    /// `from_camera`: the viewer is the camera's eye, not a gather's point or a mirror image.
    /// `parent`: the bundle asking, in the bundle graph.
    #[must_use]
    pub fn indirect(
        &self,
        p: &SurfacePoint,
        bounces: u32,
        from_camera: bool,
        parent: Option<&str>,
    ) -> Rgb {
        if bounces == 0 || p.bsdf.is_dirac() {
            return Rgb::ZERO;
        }
        let level = self.level(bounces);
        if self.shading.quality.gather_nodes == 0 {
            // No lattice: every shading point gathers for itself.
            bump(&self.counters.own_gathers, level, 1);
            return self.gather_at(p, bounces, level, None).0;
        }
        let kind = match p.bsdf {
            Bsdf::Diffuse { .. } => Kind::Diffuse,
            _ if from_camera && level == 0 => Kind::CameraGlossy,
            _ => Kind::Field,
        };
        let tri = &self.scene.triangles[p.triangle as usize];
        let side = usize::from(p.ng.dot(tri.ng) < 0.0);
        let slots = &self.lattices[(bounces - 1) as usize][p.triangle as usize]
            .get_or_init(Box::default)[side + if kind == Kind::Field { 2 } else { 0 }];
        let scale = if kind == Kind::CameraGlossy {
            lobe_scale(p.bsdf)
        } else {
            1.0
        };
        // The first lattice's steps per edge (computed when a lattice is first made).
        let n0 = || {
            let step = self.spacing * f64::from(1u32 << level.min(16)) * scale;
            let longest = (0..3)
                .map(|k| (tri.v[(k + 1) % 3] - tri.v[k]).length())
                .fold(0.0, f64::max);
            ((longest / step).ceil() as u32).clamp(1, MAX_LATTICE)
        };
        let b = tri.barycentric(p.x);
        let (mut partial, mut plain_value) = (None, Rgb::ZERO);
        // Later bounces, coarser, read the first lattice only.
        let lattices = if level == 0 { REFINEMENTS } else { 1 };
        for (r, slot) in slots.iter().enumerate().take(lattices) {
            let lattice = slot.get_or_init(|| Lattice {
                n: n0() << (2 * r),
                nodes: RwLock::new(HashMap::new()),
            });
            let value = |ci: u32, cj: u32| -> (Rgb, bool) {
                let key = (ci, cj);
                let id = self.graph.map(|g| {
                    let id = format!(
                        "gather b{bounces} t{} s{side} k{kind:?} n{} ({ci},{cj})",
                        p.triangle, lattice.n
                    );
                    g.edge(parent, &id);
                    id
                });
                let cached = lattice.nodes.read().ok().and_then(|m| m.get(&key).cloned());
                let node = cached.unwrap_or_else(|| {
                    let v = self.node(
                        p,
                        tri,
                        side,
                        lattice.n,
                        key,
                        (bounces, level),
                        kind,
                        id.as_deref(),
                    );
                    if let Ok(mut m) = lattice.nodes.write() {
                        m.insert(key, v.clone());
                    }
                    v
                });
                let v = match &node.value {
                    NodeValue::Radiance(r) => *r,
                    NodeValue::Field(f) => reflect(f, p),
                };
                (v, node.usable)
            };
            let (sum, weight, plain) = interpolate(lattice.n, b, value);
            if weight >= 1.0 - 1e-12 {
                return sum / weight;
            }
            partial = (weight > 0.0).then(|| sum / weight);
            plain_value = plain;
        }
        // After the finest lattice, the usable nodes alone (a sixteenth of a cell from the
        // object's edge); at later bounces, all nodes where none is usable.
        if let Some(v) = partial {
            return v;
        }
        if level > 0 {
            return plain_value;
        }
        bump(&self.counters.own_gathers, level, 1);
        let id = self.graph.map(|g| {
            let id = format!("own gather b{bounces} t{} at {:.6}", p.triangle, p.x);
            g.edge(parent, &id);
            id
        });
        self.gather_at(p, bounces, level, id.as_deref()).0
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
        (bounces, level): (u32, u32),
        kind: Kind,
        id: Option<&str>,
    ) -> Node {
        // Nodes on the triangle's edges are moved a little inside: where a wall meets the
        // floor, a point on the meeting line sees the wall edge-on, while every point beside
        // it sees the wall fill a quarter of its view.
        let (u, v) = (f64::from(i) / f64::from(n), f64::from(j) / f64::from(n));
        let (u, v) = (
            u + (1.0 / 3.0 - u) * NODE_INSET,
            v + (1.0 / 3.0 - v) * NODE_INSET,
        );
        let x = tri.v[0] + (tri.v[1] - tri.v[0]) * u + (tri.v[2] - tri.v[0]) * v;
        let ns = tri.shading_normal([1.0 - u - v, u, v]);
        let ns = if side == 0 { ns } else { -ns };
        let wo = match kind {
            Kind::CameraGlossy => (self.eye - x).normalize(),
            Kind::Diffuse | Kind::Field => ns,
        };
        let q = SurfacePoint { x, ns, wo, ..*p };
        let (value, inside) = match kind {
            Kind::Field => {
                let (field, inside) = self.incident(&q, bounces, level, false, id);
                (NodeValue::Field(field.into()), inside)
            }
            Kind::Diffuse | Kind::CameraGlossy => {
                let (r, inside) = self.gather_at(&q, bounces, level, id);
                (NodeValue::Radiance(r), inside)
            }
        };
        Node {
            value,
            usable: inside <= INSIDE_FRACTION,
        }
    }

    /// The gather bundle at `p`: the radiance reflected towards `p.wo` of the light arriving
    /// from the surfaces seen (with `bounces` reflections left for them), and the fraction of
    /// the cosine-weighted view that is back faces of one-sided surfaces.
    fn gather_at(
        &self,
        p: &SurfacePoint,
        bounces: u32,
        level: u32,
        id: Option<&str>,
    ) -> (Rgb, f64) {
        let (field, inside) = self.incident(p, bounces, level, true, id);
        (reflect(&field, p), inside)
    }

    /// The light arriving at `p` through its gather bundle, as `(ω_c, L · ∫cos dω)` per part
    /// (the finite sum's terms before the BRDF), and the fraction of the cosine-weighted view
    /// that is back faces of one-sided surfaces. `lobe`: the window may be `p`'s glossy
    /// lobe (for `p.wo` only); otherwise it is the hemicube, for any viewer.
    fn incident(
        &self,
        p: &SurfacePoint,
        bounces: u32,
        level: u32,
        lobe: bool,
        id: Option<&str>,
    ) -> (Vec<(DVec3, Rgb)>, f64) {
        let g = (self.shading.quality.gather_grid >> level.min(16)).max(2) & !1;
        let tri = &self.scene.triangles[p.triangle as usize];
        let [a, b, c] = tri.v;
        let longest = (b - a).length().max((c - a).length()).max(1e-300);
        let side = orient3d(a, b, c, a + p.ng * longest);
        let mut field = Vec::new();
        if side == Sign::Zero {
            return (field, 0.0);
        }
        let clip = MirrorClip {
            triangle: p.triangle,
            verts: tri.v,
            side,
        };
        let (mut inside, mut all) = (0.0, 0.0);
        let (mut faces, mut confined) = (0, 0);
        for (frame, window) in windows(p, g, lobe) {
            if window.is_empty() {
                continue;
            }
            if (self.stop)() {
                break;
            }
            bump(&self.counters.gathers, level, 1);
            let view = CameraView::lazy(self.scene, &frame);
            let result = subdivide_window(self.scene, &frame, &view, window, Some(clip));
            bump(&self.counters.confined, level, result.confined.len() as u64);
            faces += 1;
            confined += result.confined.len();
            // A field (for any viewer) keeps one term per cell: the cosine-weighted mean
            // direction and the summed light of the parts in it.
            let (cw, ch) = (frame.sensor.width, frame.sensor.height);
            let mut cells =
                vec![(DVec3::ZERO, Rgb::ZERO); if lobe { 0 } else { (cw * ch) as usize }];
            let mut sink = |part: &[DVec2], radiance: Rgb, behind: bool| {
                let dirs: Vec<DVec3> = part
                    .iter()
                    .map(|&q| frame.direction(q).normalize())
                    .collect();
                let w = cosine_integral_of(&dirs, p.ng);
                all += w;
                if behind {
                    inside += w;
                } else if radiance != Rgb::ZERO {
                    let c = centroid(part);
                    let d = frame.direction(c).normalize();
                    if lobe {
                        field.push((d, radiance * w));
                    } else {
                        let (x, y) = (
                            c.x.floor().clamp(0.0, f64::from(cw - 1)),
                            c.y.floor().clamp(0.0, f64::from(ch - 1)),
                        );
                        let cell = &mut cells[(y as u32 * cw + x as u32) as usize];
                        cell.0 += d * w;
                        cell.1 += radiance * w;
                    }
                }
            };
            for cc in &result.confined {
                let at = Arrival {
                    bounces,
                    emitted: false,
                    weight: Rgb::ONE,
                    level,
                };
                self.arriving(&frame, cc, at, id, &mut sink);
            }
            field.extend(
                cells
                    .into_iter()
                    .filter(|(_, l)| *l != Rgb::ZERO)
                    .map(|(d, l)| (d.normalize(), l)),
            );
        }
        let inside = if all > 0.0 { inside / all } else { 0.0 };
        if let (Some(g), Some(id)) = (self.graph, id) {
            g.node(id, NodeKind::Gather, || {
                format!(
                    "gather L{level} on triangle {}\n{faces} faces, {confined} confined\ninside {:.0}%",
                    p.triangle,
                    100.0 * inside
                )
            });
        }
        (field, inside)
    }

    /// Calls `sink(part, radiance, behind)` for each part of confined bundle `cc` of `frame`
    /// cut along the frame's cells: the radiance arriving at the apex through the part, with
    /// `bounces` reflections left for what it sees; `behind` where it sees the back of a
    /// one-sided surface. Lights add only when `emitted` (seen in a mirror); `weight` is the
    /// mirrors' reflectance on the way.
    fn arriving(
        &self,
        frame: &Frame,
        cc: &Confined,
        at: Arrival,
        id: Option<&str>,
        sink: &mut dyn FnMut(&[DVec2], Rgb, bool),
    ) {
        let Arrival {
            bounces,
            emitted,
            weight,
            level,
        } = at;
        let (w, h) = (frame.sensor.width, frame.sensor.height);
        let each_part = |sink: &mut dyn FnMut(&[DVec2], Rgb, bool), value: Rgb, behind: bool| {
            for_each_cell(&cc.window.verts, w, h, |_, _, part| {
                if signed_area(part).abs() >= SLIVER_CELLS {
                    sink(part, value, behind);
                }
            });
        };
        let t = match cc.target {
            Target::Light(l) => {
                let value = if emitted {
                    self.scene.lights[l as usize].radiance * weight
                } else {
                    Rgb::ZERO
                };
                return each_part(sink, value, false);
            }
            Target::Triangle(t) => t,
        };
        let scene = self.scene;
        let tri = &scene.triangles[t as usize];
        let material = &scene.materials[tri.material];
        // An emitting triangle seen from its front in a mirror adds its radiance, as a light.
        let emission = if emitted {
            scene.emission_towards(t, frame.lens.apex)
        } else {
            Rgb::ZERO
        };
        let mid = centroid(&cc.window.verts);
        let Some((ng, _)) = material.oriented_normals(tri.ng, tri.ng, -frame.direction(mid)) else {
            return each_part(sink, Rgb::ZERO, true);
        };
        if bounces == 0 {
            return each_part(sink, emission * weight, false);
        }
        if let Bsdf::Mirror { reflectance } = material.bsdf {
            let Some((mirrored, clip)) = frame.reflected_in(tri, t) else {
                return;
            };
            let view = CameraView::lazy(scene, &mirrored);
            let result = subdivide_window(scene, &mirrored, &view, cc.window.clone(), Some(clip));
            bump(&self.counters.confined, level, result.confined.len() as u64);
            for m in &result.confined {
                let next = Arrival {
                    bounces: bounces - 1,
                    emitted: true,
                    weight: weight * reflectance,
                    level,
                };
                self.arriving(&mirrored, m, next, id, sink);
            }
            return;
        }
        let region = frame
            .region_on(tri, &cc.window.verts)
            .unwrap_or_else(|| tri.v.to_vec());
        let bundles: Vec<AreaBundle> = (0..scene.lights.len() as u32)
            .map(|l| area_bundle(scene, t, &region, frame.lens.apex, l))
            .collect();
        for_each_cell(&cc.window.verts, w, h, |_, _, part| {
            if signed_area(part).abs() < SLIVER_CELLS {
                return;
            }
            let centre = centroid(part);
            let Some(y) = frame.on_plane(tri, centre) else {
                return;
            };
            let b = &bundles;
            let ns = tri.shading_normal(tri.barycentric(y));
            let ns = if ng == tri.ng { ns } else { -ns };
            let wo = (frame.lens.apex - y).normalize();
            bump(&self.counters.shading_points, level, 1);
            let mut radiance = self
                .shading
                .shade_point(y, ng, ns, wo, &material.bsdf, b)
                .radiance;
            if bounces >= 2 {
                let q = SurfacePoint {
                    triangle: t,
                    x: y,
                    ng,
                    ns,
                    wo,
                    bsdf: &material.bsdf,
                };
                radiance += self.indirect(&q, bounces - 1, false, id);
            }
            sink(part, (radiance + emission) * weight, false);
        });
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

/// The finite sum `Σ f(ω_c, ωo) · L_c ∫cos dω` of an incident field at `p`.
fn reflect(field: &[(DVec3, Rgb)], p: &SurfacePoint) -> Rgb {
    field
        .iter()
        .map(|&(wi, l)| p.bsdf.eval_local(p.ns, wi, p.wo) * l)
        .sum()
}

/// Linear interpolation at barycentric coordinates `b` over the lattice of `n` steps whose
/// node values `value` gives (with whether each is usable): the weighted sum and the weight
/// of the usable nodes, and the interpolation over all nodes.
fn interpolate(
    n: u32,
    b: [f64; 3],
    mut value: impl FnMut(u32, u32) -> (Rgb, bool),
) -> (Rgb, f64, Rgb) {
    let (s, t) = (b[1] * f64::from(n), b[2] * f64::from(n));
    let i = (s.floor().max(0.0) as u32).min(n - 1);
    let j = (t.floor().max(0.0) as u32).min(n - 1 - i);
    let (fs, ft) = (s - f64::from(i), t - f64::from(j));
    let corners: [((u32, u32), f64); 3] = if fs + ft <= 1.0 || i + j + 2 > n {
        [((i, j), 1.0 - fs - ft), ((i + 1, j), fs), ((i, j + 1), ft)]
    } else {
        [
            ((i + 1, j + 1), fs + ft - 1.0),
            ((i, j + 1), 1.0 - fs),
            ((i + 1, j), 1.0 - ft),
        ]
    };
    let (mut sum, mut weight, mut plain, mut total) = (Rgb::ZERO, 0.0, Rgb::ZERO, 0.0);
    for ((ci, cj), w) in corners {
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

/// What the light arriving through a confined bundle of a gather may still do: reflections
/// left for what it sees, whether lights count (seen in a mirror), the mirrors' reflectance
/// on the way, and the gather's level.
#[derive(Clone, Copy, Debug)]
struct Arrival {
    bounces: u32,
    emitted: bool,
    weight: Rgb,
    level: u32,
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
