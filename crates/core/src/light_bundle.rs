//! Light bundles per shading point (thesis §2.3, "light sources"; §2.5, cutting edges that
//! "separate the fully lit areas from the penumbra"; docs/design.md, "Lights and soft shadows").
//!
//! A light bundle has the shading point `x` as its apex and the light's silhouette as its
//! window. Every plane through `x` is a line on the *gnomonic plane* of the light (the plane
//! at distance 1 from `x` along the direction `w` to the light's centre, with coordinates
//! `(s, t)` along `u` and `v`), exactly as every plane through the eye is a line on the film.
//! So the bundle is subdivided by the same kernel as the camera's ([`crate::window::split`]):
//!
//! 1. the window starts as the silhouette: the tangent-cone circle, radius `tan α` with
//!    `sin α = r/d`, replaced by the regular polygon of the same area whose vertex count is the
//!    quality setting's;
//! 2. it is clipped by the tangent planes of the surface (the horizon): the geometric one,
//!    below which the surface itself blocks the light, and the shading normal's, below which
//!    the cosine is zero;
//! 3. each candidate occluder (the area bundle's cutting edges, [`crate::area_bundle`]) cuts
//!    the pieces left into the part inside its pyramid from `x`, which is dropped, and the
//!    parts outside each of its edges, which are kept (the thesis's Figure 5 with the
//!    confined part thrown away).
//!
//! What is left is the exactly visible part of the polygon. An occluder only counts in front
//! of the silhouette's plane (the plane of the tangent circle): a triangle that pierces the
//! light is cut there, and what lies behind the tangent circle cannot hide the light's near
//! side from `x` (lights are not obstacles, so nothing else is needed).
//!
//! [`cosine_integral`] is Lambert's closed form, `∫_P cos θ dω = ½ Σ Θ_i (n · γ_i)`, exact for
//! the polygon; [`solid_angle`] is the spherical polygon's area.

use glam::{DVec2, DVec3};
use pga::Sign;

use crate::area_bundle::{Candidate, Hull};
use crate::light::{Light, LightView, Shape};
use crate::silhouette::{push_runs, sum_runs, uncancelled_with, uncovered, Face};
use crate::window::{split, Line2, Window, BORDER};

/// The frame of a light bundle: apex `x`, and the orthonormal `u, v, w` with `w` towards the
/// light's centre. A direction `w + s u + t v` has gnomonic coordinates `(s, t)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightFrame {
    /// The apex: the shading point.
    pub apex: DVec3,
    /// First axis of the gnomonic plane.
    pub u: DVec3,
    /// Second axis of the gnomonic plane, `w × u`.
    pub v: DVec3,
    /// The unit direction from the apex to the light's centre.
    pub w: DVec3,
}

impl LightFrame {
    /// The frame at `apex` looking along the unit direction `w`.
    #[must_use]
    pub fn new(apex: DVec3, w: DVec3) -> Self {
        let u = w.any_orthonormal_vector();
        Self {
            apex,
            u,
            v: w.cross(u),
            w,
        }
    }

    /// The gnomonic line of the plane through the apex with normal `m`, positive where
    /// `m · d > 0`.
    #[must_use]
    pub fn line(&self, m: DVec3) -> Line2 {
        Line2 {
            a: m.dot(self.u),
            b: m.dot(self.v),
            c: m.dot(self.w),
        }
    }

    /// The direction (not unit) through gnomonic point `p`.
    #[must_use]
    pub fn direction(&self, p: DVec2) -> DVec3 {
        self.w + self.u * p.x + self.v * p.y
    }
}

/// The regular `sides`-gon of the same area as the circle of radius `rho` centred at the
/// origin, counter-clockwise (docs/design.md: the silhouette as an area-preserving polygon).
#[must_use]
pub fn area_preserving_polygon(rho: f64, sides: usize) -> Vec<DVec2> {
    let n = sides as f64;
    let tau = std::f64::consts::TAU;
    let big = rho * (tau / (n * (tau / n).sin())).sqrt();
    (0..sides)
        .map(|i| {
            let t = tau * i as f64 / n;
            DVec2::new(t.cos(), t.sin()) * big
        })
        .collect()
}

/// What a light bundle leaves of one light, seen from its apex.
#[derive(Clone, Debug, Default)]
pub struct VisibleLight {
    /// The silhouette clipped by the horizon: what would be seen without occluders (at most
    /// one window).
    pub unoccluded: Vec<Window>,
    /// The exactly visible part: disjoint convex windows.
    pub visible: Vec<Window>,
    /// Cutting-edge lines tested (three or four per occluder that was not skipped).
    pub edges_tested: u64,
    /// Edges left after the occluders' shared edges cancelled ([`crate::silhouette`]): what
    /// the subtraction cost.
    pub silhouette_edges: u64,
    /// Whether any occluder cut the window (otherwise `visible` is `unoccluded`).
    pub cut: bool,
    /// How far the apex may move (in scene units, conservatively) without any occluder
    /// starting or stopping to hide part of the light: 0 in a penumbra, infinite with no
    /// occluder. Horizons are not counted (the light they cut varies smoothly).
    pub stable: f64,
    /// How far the apex may move, at least, before an occluder that cuts the window has
    /// swept across all of it: a lower bound on the width of the penumbra around the apex
    /// (the least over the occluders cutting the window; infinite when none does). Near a
    /// contact shadow it is near zero.
    pub penumbra: f64,
}

/// The light bundle from `frame.apex` to a sphere light of radius `radius` whose centre lies
/// at distance `dist` along `frame.w`: the silhouette (`unit`, the area-preserving polygon of
/// the unit circle, scaled to the light), clipped by the planes through the apex with normals
/// `horizons` (kept where `n · d > 0`), minus the pyramids of `occluders`. `None` when the
/// apex is inside the light.
pub fn trace<'a>(
    frame: &LightFrame,
    dist: f64,
    radius: f64,
    unit: &[DVec2],
    horizons: &[DVec3],
    occluders: impl IntoIterator<Item = &'a Candidate>,
) -> Option<VisibleLight> {
    trace_with(
        frame,
        dist,
        radius,
        unit,
        horizons,
        occluders,
        Subtraction::Auto,
    )
}

/// The light bundle through `view` (any light seen from its apex, [`Light::view`]): the
/// window clipped by the planes through the apex with normals `horizons`, minus the pyramids
/// of `occluders`.
pub fn trace_view<'a>(
    view: &LightView,
    horizons: &[DVec3],
    occluders: impl IntoIterator<Item = &'a Candidate>,
) -> VisibleLight {
    trace_inner(
        view,
        horizons,
        occluders,
        Subtraction::Auto,
        None,
        f64::INFINITY,
        None,
    )
}

/// The occluders of one area bundle, prepared once for all its shading points: those whose
/// side and depth are the same seen from every point of the region (the region's ball) are
/// summed into their uncancelled edges — shared edges of faces turned the same way drop out
/// here, once — and the others (near the region's planes, or near the light) are left to each
/// light bundle ([`trace_shared`]). Exact: a point of the region sees each stable occluder
/// exactly as the per-point test would (turned the same way, wholly between its own plane's
/// `NEAR` margin and the silhouette's plane), and an edge's coefficient is a sum.
#[derive(Clone, Debug, Default)]
pub struct SharedEdges {
    /// Uncancelled edges of the stable occluders: vertex ids (lower, higher), coefficient
    /// along lower → higher, and the two ends (shared with the parts it is narrowed to,
    /// [`SharedEdges::narrowed`]).
    edges: std::sync::Arc<Vec<StableEdge>>,
    /// The occluders each light bundle tests itself, in spatial order (a Morton curve over
    /// their centroids), so that [`SharedEdges::clusters`] are compact.
    pub varying: Vec<Candidate>,
    /// Runs of [`CLUSTER`] consecutive `varying` occluders with a sphere around each run: a
    /// light bundle skips a run whose sphere lies wholly below its horizon or outside its cone
    /// to the light, without testing its occluders one by one.
    pub clusters: Vec<Cluster>,
    /// Stable occluders (summed into `edges`, or skipped: a closed mesh's faces turned
    /// away from the whole region), for the statistics.
    pub stable: usize,
}

/// An uncancelled edge of a region's stable occluders ([`SharedEdges`]): its vertex ids
/// (lower, higher), its coefficient along lower → higher, and its two ends.
type StableEdge = (u64, u64, i32, DVec3, DVec3);

/// A run of occluders with a bounding sphere ([`SharedEdges::clusters`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cluster {
    /// First occluder of the run in [`SharedEdges::varying`].
    pub start: u32,
    /// One past its last.
    pub end: u32,
    /// The sphere's centre.
    pub centre: DVec3,
    /// Its radius (enlarged by a relative 1e-9, for rounding).
    pub radius: f64,
}

/// Lists of more varying occluders than this are narrowed to a part that several points
/// share ([`SharedEdges::narrowed_all`]).
pub const NARROW_MIN: usize = 64;

/// Occluders per [`Cluster`].
pub const CLUSTER: usize = 16;

/// `varying` sorted along a Morton curve over the occluders' centroids, and its clusters.
fn clustered(mut varying: Vec<Candidate>) -> (Vec<Candidate>, Vec<Cluster>) {
    let centroid = |c: &Candidate| (c.v[0] + c.v[1] + c.v[2]) / 3.0;
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for c in &varying {
        lo = lo.min(centroid(c));
        hi = hi.max(centroid(c));
    }
    let extent = (hi - lo).max(DVec3::splat(1e-300));
    let spread = |x: u64| {
        // 21 bits to every third bit.
        let mut x = x & 0x1f_ffff;
        x = (x | x << 32) & 0x1f_0000_0000_ffff;
        x = (x | x << 16) & 0x1f_0000_ff00_00ff;
        x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
        x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
        (x | x << 2) & 0x1249_2492_4924_9249
    };
    let code = |c: &Candidate| {
        let q = ((centroid(c) - lo) / extent * 2_097_151.0)
            .clamp(DVec3::ZERO, DVec3::splat(2_097_151.0));
        spread(q.x as u64) | spread(q.y as u64) << 1 | spread(q.z as u64) << 2
    };
    varying.sort_by_cached_key(code);
    let clusters = clusters_of(&varying);
    (varying, clusters)
}

/// The [`Cluster`]s of `varying` (in spatial order): runs of [`CLUSTER`] occluders and the
/// spheres around them.
fn clusters_of(varying: &[Candidate]) -> Vec<Cluster> {
    varying
        .chunks(CLUSTER)
        .enumerate()
        .map(|(k, run)| {
            let (mut a, mut b) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for p in run.iter().flat_map(|c| c.v) {
                a = a.min(p);
                b = b.max(p);
            }
            let centre = (a + b) * 0.5;
            let radius = run
                .iter()
                .flat_map(|c| c.v)
                .map(|p| (p - centre).length())
                .fold(0.0, f64::max);
            Cluster {
                start: (k * CLUSTER) as u32,
                end: (k * CLUSTER + run.len()) as u32,
                centre,
                radius: radius * (1.0 + 1e-9) + 1e-12 * centre.abs().max_element(),
            }
        })
        .collect()
}

impl SharedEdges {
    /// Prepares `candidates` for shading points within distance `reach` of `centre`, lit by
    /// a sphere light at `light` of radius `radius`.
    #[must_use]
    pub fn new(
        candidates: &[Candidate],
        centre: DVec3,
        reach: f64,
        light: DVec3,
        radius: f64,
    ) -> Self {
        let dq = (light - centre).length();
        let dmin = dq - reach;
        if dmin <= radius * (1.0 + 1e-9) || candidates.len() < SILHOUETTE_MIN {
            return Self::all_varying(candidates);
        }
        // Every point within `reach`: its silhouette plane lies at least this deep.
        let depth_min = dmin - radius * radius / dmin;
        let near = NEAR * (dq + reach) * (dq + reach);
        let to_light = light - centre;
        Self::prepare(candidates, centre, reach, |c| {
            c.v.iter().all(|&p| {
                let r = (p - centre).length();
                let lower = (p - centre).dot(to_light) - reach * (r + dq);
                r + reach < depth_min && lower > near
            })
        })
    }

    /// The occluders of `bundles` (the area bundles of `region`, one per light) prepared for
    /// every point of `region`: [`SharedEdges::for_light`] for each penumbra bundle, nothing
    /// for the others.
    #[must_use]
    pub fn for_region(
        scene: &crate::prepared::PreparedScene,
        bundles: &[crate::area_bundle::AreaBundle],
        region: &[DVec3],
    ) -> Vec<Self> {
        let centre = region.iter().copied().sum::<DVec3>() / region.len() as f64;
        let reach = region
            .iter()
            .map(|p| (*p - centre).length())
            .fold(0.0, f64::max)
            * (1.0 + 1e-9);
        bundles
            .iter()
            .map(|b| {
                if b.class == crate::area_bundle::AreaClass::Penumbra {
                    Self::for_light(
                        &b.candidates,
                        centre,
                        reach,
                        &scene.lights[b.light as usize],
                    )
                } else {
                    Self::default()
                }
            })
            .collect()
    }

    /// [`SharedEdges::new`] for any light.
    #[must_use]
    pub fn for_light(candidates: &[Candidate], centre: DVec3, reach: f64, light: &Light) -> Self {
        let poly = match &light.shape {
            Shape::Sphere { center, radius } => {
                return Self::new(candidates, centre, reach, *center, *radius)
            }
            Shape::Polygon(p) => p,
            // A visibility test per point: nothing to sum.
            Shape::Point { .. } | Shape::Directional { .. } => {
                return Self::all_varying(candidates)
            }
        };
        // The frame looks along −n from every point, and the light's plane lies at depth
        // h = n · (x − c): an occluder corner p is in front of it for every apex when
        // n · (p − c) > 0, and beyond the apex's NEAR margin when n · (x − p) > NEAR h.
        let n = poly.normal;
        let h = n.dot(centre - poly.centroid);
        if h - reach <= 0.0 || candidates.len() < SILHOUETTE_MIN {
            return Self::all_varying(candidates);
        }
        let scale = centre.abs().max_element() + reach;
        Self::prepare(candidates, centre, reach, |c| {
            c.v.iter().all(|&p| {
                let tol = 1e-9 * (scale + p.abs().max_element());
                n.dot(p - poly.centroid) > tol
                    && n.dot(centre - p) - reach > NEAR * (h + reach) + tol
            })
        })
    }

    /// These occluders for the points of a part of the region: the stable edges all (an edge
    /// is not a face: its loop's other edges may lie elsewhere), the varying occluders only
    /// where they meet the convex hull of the part and the light. One that misses it projects
    /// outside the light's window from every point of the part, and adds nothing inside it —
    /// each face's outline adds its own depth, so leaving a face out changes no depth in the
    /// window — nor can it begin to hide the light anywhere on the part. A refined piece's
    /// points walk this shorter list: on nefertiti's scan a lit point of the bust tested 243
    /// occluders of its block's clusters (165 of them below its horizon), now 40.
    ///
    /// `part`: points whose convex hull holds it; `light`: the light's points and the radius
    /// they are grown by ([`Light::hull`]); `normal`: the part's normal (one more separating
    /// axis, any is sound).
    #[must_use]
    pub fn narrowed(&self, part: &[DVec3], light: (&[DVec3], f64), normal: DVec3) -> Self {
        let hull = crate::area_bundle::Hull::new(part, light.0, light.1, normal);
        let mut varying = Vec::new();
        for c in &self.clusters {
            let r = DVec3::splat(c.radius);
            if hull.misses_bounds(c.centre - r, c.centre + r) {
                continue;
            }
            varying.extend(
                self.varying[c.start as usize..c.end as usize]
                    .iter()
                    .filter(|o| !hull.misses_polygon(&o.v, Some(o.normal))),
            );
        }
        SharedEdges {
            edges: self.edges.clone(),
            clusters: clusters_of(&varying),
            varying,
            stable: self.stable,
        }
    }

    /// The lists `shared` (one per light, prepared for the area bundles `bundles`) narrowed to
    /// the hull of a part's points `part` and each light whose penumbra bundle takes its
    /// occluders from its list ([`crate::area_bundle::AreaBundle::uses_shared`]) and has more
    /// than [`NARROW_MIN`]
    /// varying ones ([`SharedEdges::narrowed`]; `normal`: the part's). `None` where no list
    /// is worth narrowing, or `part` gives no points.
    #[must_use]
    pub fn narrowed_all(
        shared: &[SharedEdges],
        bundles: &[crate::area_bundle::AreaBundle],
        lights: &[Light],
        normal: DVec3,
        part: impl FnOnce() -> Option<Vec<DVec3>>,
    ) -> Option<Vec<SharedEdges>> {
        let wide = |b: &crate::area_bundle::AreaBundle| {
            b.uses_shared() && shared[b.light as usize].varying.len() > NARROW_MIN
        };
        if !bundles.iter().any(wide) {
            return None;
        }
        let points = part()?;
        Some(
            (0..shared.len())
                .map(|l| match bundles.iter().find(|b| b.light as usize == l) {
                    Some(b) if wide(b) => shared[l].narrowed(&points, lights[l].hull(), normal),
                    _ => shared[l].clone(),
                })
                .collect(),
        )
    }

    fn all_varying(candidates: &[Candidate]) -> Self {
        let mut out = SharedEdges::default();
        (out.varying, out.clusters) = clustered(candidates.to_vec());
        out
    }

    /// Sums the candidates that are `regular` (wholly between every apex's near margin and
    /// the light's plane) and whose plane the region's ball does not reach; leaves the others
    /// varying.
    fn prepare(
        candidates: &[Candidate],
        centre: DVec3,
        reach: f64,
        regular: impl Fn(&Candidate) -> bool,
    ) -> Self {
        let mut out = SharedEdges::default();
        let scale = centre.abs().max_element() + reach;
        let mut runs: Vec<StableEdge> = Vec::new();
        for (k, c) in candidates.iter().enumerate() {
            let side = c.normal.dot(centre - c.v[0]);
            let clear = side.abs() > reach + 1e-9 * (scale + c.v[0].abs().max_element());
            if !(clear && regular(c)) {
                out.varying.push(*c);
                continue;
            }
            // Behind the face (orient3d positive): a closed mesh's face turned away is
            // hidden by the faces turned towards the point, and skipped.
            let back = side < 0.0;
            out.stable += 1;
            if back && c.cull_back {
                continue;
            }
            let ids = if c.corners[0] == u32::MAX {
                let base = (1u64 << 41) + 3 * k as u64;
                [base, base + 1, base + 2]
            } else {
                c.corners.map(u64::from)
            };
            // Seen from behind, a counter-clockwise face projects counter-clockwise.
            push_runs(ids, c.v, if back { 1 } else { -1 }, &mut runs);
        }
        out.edges = std::sync::Arc::new(sum_runs(runs));
        let varying = std::mem::take(&mut out.varying);
        (out.varying, out.clusters) = clustered(varying);
        out
    }
}

/// The part of a surface a light bundle's apex stands for (a pixel piece, or a quarter of
/// one), so that the bundle's stable margin can say whether any occluder may begin to hide
/// the light anywhere on it.
#[derive(Clone, Copy, Debug)]
pub struct Piece<'a> {
    /// Its size: the largest distance between two of its points.
    pub size: f64,
    /// Points whose convex hull holds it.
    pub region: &'a [DVec3],
}

/// [`trace`] at a point of the region `shared` was prepared for: its stable occluders by
/// their edges, the varying ones tested here, cluster by cluster.
///
/// `piece`: what the point stands for, when the caller compares the stable margin with its
/// size (`None`: the margin is not used). An occluder (or a cluster, or a stable edge) whose
/// margin is below the piece's size but which misses the hull of the piece and the light
/// cannot hide the light from any point of the piece: it does not lower the margin. A
/// cluster outside the light's cone is skipped whole when its own margin is at least the
/// size, and tested occluder by occluder otherwise (their margins are tighter).
#[allow(clippy::too_many_arguments)]
pub fn trace_shared(
    frame: &LightFrame,
    dist: f64,
    radius: f64,
    unit: &[DVec2],
    horizons: &[DVec3],
    shared: &SharedEdges,
    skip: Option<u32>,
    piece: Option<Piece>,
) -> Option<VisibleLight> {
    let view = LightView::sphere(frame, dist, radius, unit)?;
    Some(trace_shared_view(&view, horizons, shared, skip, piece))
}

/// [`trace_shared`] through `view` (any light, [`Light::view`]).
pub fn trace_shared_view(
    view: &LightView,
    horizons: &[DVec3],
    shared: &SharedEdges,
    skip: Option<u32>,
    piece: Option<Piece>,
) -> VisibleLight {
    let frame = &view.frame;
    let dist = view.dist;
    let hull = piece
        .filter(|p| p.size > 0.0 && p.region.len() >= 3)
        .map(|p| PieceHull {
            size: p.size,
            region: p.region,
            light: &view.hull,
            radius: view.radius,
            axis: horizons.first().copied().unwrap_or(frame.w),
            hull: std::cell::OnceCell::new(),
        });
    let need = hull.as_ref().map_or(0.0, |h| h.size);
    // The clusters that may matter: not wholly below a horizon (each of their occluders
    // would be skipped for that), not wholly outside the cone from the apex around the
    // window's circumcircle (none of their occluders could reach the window). A skipped
    // cluster bounds the stable margin by how far the apex must move for its sphere to
    // touch the cone: its directions turn by at most 1/(distance to the sphere) per unit,
    // the cone's axis by 1/dist.
    let cone = view.bound.atan();
    let mut stable = f64::INFINITY;
    let mut runs: Vec<&[Candidate]> = Vec::with_capacity(shared.clusters.len());
    for c in &shared.clusters {
        let q = c.centre - frame.apex;
        let below = horizons
            .iter()
            .any(|n| n.dot(q) < -c.radius * n.length() * (1.0 + 1e-9));
        if below {
            continue;
        }
        let l = q.length();
        if l > c.radius * (1.0 + 1e-9) {
            let cos_off = (q.dot(frame.w) / l).clamp(-1.0, 1.0);
            let sin_r = c.radius / l;
            // Most clusters lie far outside the cone, and their margins above the piece's size
            // and the margin so far change nothing: a lower bound on the clearance without
            // inverse sines decides them (asin s ≤ s/√(1 − s²)); the exact margin only where
            // it may count.
            let rate = 2.0 * (1.0 / (l - c.radius) + 1.0 / dist);
            let low = acos_below(cos_off) - sin_r / (1.0 - sin_r * sin_r).sqrt() - cone;
            if low > 1e-9 {
                let margin = low / rate * (1.0 - 1e-9);
                if margin >= need && margin >= stable {
                    continue;
                }
            }
            let off_axis = cos_off.acos();
            let clearance = off_axis - sin_r.asin() - cone;
            if clearance > 1e-9 {
                let margin = clearance / rate;
                if margin >= need {
                    stable = stable.min(margin);
                    continue;
                }
                let r = DVec3::splat(c.radius);
                if hull
                    .as_ref()
                    .is_some_and(|h| h.get().misses_bounds(c.centre - r, c.centre + r))
                {
                    continue;
                }
            }
        }
        runs.push(&shared.varying[c.start as usize..c.end as usize]);
    }
    trace_inner(
        view,
        horizons,
        runs.into_iter().flatten().filter(|c| Some(c.id) != skip),
        Subtraction::Auto,
        Some(shared),
        stable,
        hull.as_ref(),
    )
}

/// A lower bound on `acos x` for `x` in [−1, 1], within 2e-4 of it: Abramowitz and Stegun's
/// 4.4.45 (`√(1 − x)` times a cubic, within 5e-5 on [0, 1]; `π − acos(−x)` below 0), less
/// a margin.
fn acos_below(x: f64) -> f64 {
    let a = x.abs();
    let r = (1.0 - a).max(0.0).sqrt()
        * (1.570_728_8 + a * (-0.212_114_4 + a * (0.074_261 + a * -0.018_729_3)));
    (if x < 0.0 { std::f64::consts::PI - r } else { r }) - 1e-4
}

/// The hull of a piece and the light, built the first time an occluder's small margin asks
/// for it (most light bundles never do).
struct PieceHull<'r> {
    size: f64,
    region: &'r [DVec3],
    light: &'r [DVec3],
    radius: f64,
    axis: DVec3,
    hull: std::cell::OnceCell<Hull<'r>>,
}

impl<'r> PieceHull<'r> {
    fn get(&self) -> &Hull<'r> {
        self.hull
            .get_or_init(|| Hull::new(self.region, self.light, self.radius, self.axis))
    }
}

/// How a light bundle subtracts its occluders; the results agree to rounding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Subtraction {
    /// Silhouettes where at least [`SILHOUETTE_MIN`] occluders reach the window, else
    /// pyramids.
    Auto,
    /// Each occluder's pyramid in turn (the thesis's Figure 5 with the confined part dropped).
    Pyramids,
    /// The occluders' uncancelled edges, swept ([`crate::silhouette`]).
    Silhouettes,
}

/// [`trace`], subtracting as `how` says.
pub fn trace_with<'a>(
    frame: &LightFrame,
    dist: f64,
    radius: f64,
    unit: &[DVec2],
    horizons: &[DVec3],
    occluders: impl IntoIterator<Item = &'a Candidate>,
    how: Subtraction,
) -> Option<VisibleLight> {
    let view = LightView::sphere(frame, dist, radius, unit)?;
    Some(trace_inner(
        &view,
        horizons,
        occluders,
        how,
        None,
        f64::INFINITY,
        None,
    ))
}

fn trace_inner<'a>(
    view: &LightView,
    horizons: &[DVec3],
    occluders: impl IntoIterator<Item = &'a Candidate>,
    how: Subtraction,
    shared: Option<&SharedEdges>,
    stable: f64,
    piece: Option<&PieceHull>,
) -> VisibleLight {
    // A margin below the piece's size from an occluder that cannot reach the hull of the piece
    // and the light does not count.
    let counts = |margin: f64, poly: &[DVec3], normal: Option<DVec3>| {
        !piece.is_some_and(|h| margin < h.size && h.get().misses_polygon(poly, normal))
    };
    if view.is_point() {
        return trace_point(view, horizons, occluders, stable, &counts);
    }
    let (frame, dist) = (&view.frame, view.dist);
    // Every window lies in the polygon's circumcircle.
    let bound = view.bound;
    let mut window = Window {
        edges: vec![BORDER; view.window.len()],
        verts: view.window.clone(),
    };
    for (k, &n) in horizons.iter().enumerate() {
        let (pos, _) = split(&window, &frame.line(n), u32::MAX - 1 - k as u32);
        window = pos;
        if window.is_empty() {
            return VisibleLight {
                stable: f64::INFINITY,
                penumbra: f64::INFINITY,
                ..VisibleLight::default()
            };
        }
    }
    let sliver = SLIVER_AREA * crate::window::signed_area(&window.verts).abs();
    let mut out = VisibleLight {
        unoccluded: vec![window.clone()],
        visible: vec![window],
        edges_tested: 0,
        silhouette_edges: 0,
        cut: false,
        stable,
        penumbra: f64::INFINITY,
    };
    // The silhouette's plane (a sphere's tangent circle, a polygon's own plane).
    let depth = view.depth;
    let mut lines: Vec<Line2> = Vec::with_capacity(4);
    // Gnomonic coordinates move by at most `(1 + bound²)` times the angle a direction turns.
    let stretch = 2.0 * (1.0 + bound * bound);
    // Occluders wholly between the apex and the silhouette's plane, projected (subtracted
    // together by their uncancelled edges, [`crate::silhouette`]); the others (crossing the
    // silhouette's plane, or reaching the apex's own plane) by their clipped pyramids.
    let z_min = NEAR * depth;
    let mut faces: Vec<Face> = Vec::new();
    // Pyramids as ranges of one list of lines: (first line, lines, occluder).
    let mut flat: Vec<Line2> = Vec::new();
    let mut pyramids: Vec<(usize, usize, u32)> = Vec::new();
    let mut all: Vec<(usize, usize, u32)> = Vec::new();
    for (id, candidate) in occluders.into_iter().enumerate() {
        let tri = &candidate.v;
        let Some(back) = pyramid(
            frame,
            horizons,
            depth,
            candidate,
            &mut lines,
            &mut out.stable,
        ) else {
            continue;
        };
        out.edges_tested += lines.len() as u64;
        // How far the apex may move before this occluder's projection moves by one unit: its
        // directions turn by at most 1/(distance to its plane) per unit, the frame by 1/dist.
        // Computed where it is read: a margin cannot lower a stable margin that is zero.
        let per_unit = || stretch * (1.0 / distance_to_triangle(frame.apex, tri) + 1.0 / dist);
        // Against the circumcircle first (floating point, with a margin for rounding): an
        // occluder wholly outside one of its lines misses the light; one whose lines all hold
        // the whole circle hides all of it. The clearances give the stable margin; their
        // signs decide most occluders, so they are divided by each line's norm only where
        // they are read. A pyramid has at most four lines (a triangle clipped by one plane).
        let mut num = [(0.0, 0.0, 0.0); 4];
        for (n, l) in num.iter_mut().zip(&lines) {
            let norm = (l.a * l.a + l.b * l.b).sqrt();
            let reach = bound * norm;
            let margin = 1e-9 * (l.c.abs() + reach);
            *n = (-l.c - reach - margin, l.c - reach - margin, norm);
        }
        let num = &num[..lines.len()];
        // A line of zero or no finite norm: its quotient alone says what it does.
        let degenerate = num.iter().any(|n| !(n.2 > 0.0 && n.2.is_finite()));
        let (outside, inside) =
            if num.iter().any(|n| n.0 > 0.0) || num.iter().all(|n| n.1 > 0.0) || degenerate {
                num.iter().fold(
                    (f64::NEG_INFINITY, f64::INFINITY),
                    |(o, i), &(a, b, norm)| (o.max(a / norm), i.min(b / norm)),
                )
            } else {
                (f64::NEG_INFINITY, f64::NEG_INFINITY)
            };
        if outside > 0.0 {
            if out.stable > 0.0 {
                let margin = outside / per_unit();
                if margin < out.stable && counts(margin, tri, Some(candidate.normal)) {
                    out.stable = margin;
                }
            }
            continue;
        }
        out.cut = true;
        let per_unit = per_unit();
        if inside > 0.0 {
            out.visible.clear();
            out.stable = inside / per_unit;
            break;
        }
        out.stable = 0.0;
        out.penumbra = out.penumbra.min(2.0 * bound / per_unit);
        let range = (flat.len(), lines.len(), id as u32);
        flat.extend_from_slice(&lines);
        all.push(range);
        let rel = tri.map(|p| p - frame.apex);
        if rel.iter().all(|r| {
            let z = r.dot(frame.w);
            z >= z_min && z < depth
        }) {
            let ids = if candidate.corners[0] == u32::MAX {
                let base = (1u64 << 40) + 3 * id as u64;
                [base, base + 1, base + 2]
            } else {
                candidate.corners.map(u64::from)
            };
            faces.push(Face {
                p: rel.map(|r| {
                    let z = r.dot(frame.w);
                    DVec2::new(r.dot(frame.u) / z, r.dot(frame.v) / z)
                }),
                ids,
                // Seen from behind, a counter-clockwise face projects counter-clockwise.
                o: if back { 1 } else { -1 },
            });
        } else {
            pyramids.push(range);
        }
    }
    // The stable occluders' edges, projected (each end is in front of the apex: they are
    // regular for every point of the region).
    let mut runs: Vec<crate::silhouette::Run> = Vec::new();
    if let Some(sh) = shared {
        if !out.visible.is_empty() {
            let project = |p: DVec3| {
                let r = p - frame.apex;
                let z = r.dot(frame.w);
                DVec2::new(r.dot(frame.u) / z, r.dot(frame.v) / z)
            };
            runs.reserve(sh.edges.len());
            for &(lo, hi, c, p, q) in sh.edges.iter() {
                let (a, b) = (project(p), project(q));
                // The clearance of the segment from the circumcircle: the stable margin.
                let clearance = crate::silhouette::distance_from_origin(a, b) - bound;
                // The nearest point of the edge to the apex (not its nearer end: an edge
                // may pass much closer than either end).
                let per_unit =
                    || stretch * (1.0 / distance_to_segment(frame.apex, p, q) + 1.0 / dist);
                if clearance <= 0.0 {
                    out.stable = 0.0;
                    out.cut = true;
                    out.penumbra = out.penumbra.min(2.0 * bound / per_unit());
                } else if out.stable > 0.0 {
                    let per_unit = per_unit();
                    let margin = clearance / per_unit;
                    if margin < out.stable && counts(margin, &[p, q], None) {
                        out.stable = margin;
                    }
                }
                runs.push((lo, hi, c, a, b));
            }
            out.edges_tested += runs.len() as u64;
        }
    }
    let pyramids_only = match how {
        Subtraction::Auto => runs.is_empty() && faces.len() < SILHOUETTE_MIN,
        Subtraction::Pyramids => true,
        Subtraction::Silhouettes => false,
    };
    if pyramids_only {
        // Few occluders: one by one, nearest first, is cheaper than the sweep.
        faces.clear();
        pyramids = all;
    }
    if !out.visible.is_empty() && (!faces.is_empty() || !runs.is_empty()) {
        let edges = uncancelled_with(&faces, runs);
        out.silhouette_edges = edges.len() as u64;
        out.visible = uncovered(&out.visible[0].verts, &edges, sliver)
            .into_iter()
            .map(|verts| Window {
                edges: vec![BORDER; verts.len()],
                verts,
            })
            .collect();
    }
    for &(start, n, id) in &pyramids {
        if out.visible.is_empty() {
            break;
        }
        subtract(&mut out.visible, &flat[start..start + n], id, sliver);
    }
    if out.visible.is_empty() && out.cut && out.stable.is_infinite() {
        out.stable = 0.0;
    }
    out
}

/// Whether an occluder's stable margin counts (`margin`, its polygon, its normal): not when it
/// is below the piece's size but the occluder misses the hull of the piece and the light.
type Counts<'c> = dyn Fn(f64, &[DVec3], Option<DVec3>) -> bool + 'c;

/// The light bundle of a light without extent (a point or directional light): a visibility
/// test of the direction `w` (the gnomonic origin), which an occluder hides when the origin
/// lies inside all of its pyramid's lines. The stable margin is the origin's clearance from
/// the nearest line, as for a window's circumcircle of radius zero. `visible` is one window
/// holding only the origin, or none.
fn trace_point<'a>(
    view: &LightView,
    horizons: &[DVec3],
    occluders: impl IntoIterator<Item = &'a Candidate>,
    stable: f64,
    counts: &Counts<'_>,
) -> VisibleLight {
    let frame = &view.frame;
    let origin = Window {
        edges: vec![BORDER],
        verts: vec![DVec2::ZERO],
    };
    if horizons.iter().any(|n| n.dot(frame.w) <= 0.0) {
        return VisibleLight {
            stable: f64::INFINITY,
            penumbra: f64::INFINITY,
            ..VisibleLight::default()
        };
    }
    let mut out = VisibleLight {
        unoccluded: vec![origin.clone()],
        visible: vec![origin],
        edges_tested: 0,
        silhouette_edges: 0,
        cut: false,
        stable,
        penumbra: f64::INFINITY,
    };
    let mut lines: Vec<Line2> = Vec::with_capacity(4);
    for candidate in occluders {
        let tri = &candidate.v;
        if pyramid(
            frame,
            horizons,
            view.depth,
            candidate,
            &mut lines,
            &mut out.stable,
        )
        .is_none()
        {
            continue;
        }
        out.edges_tested += lines.len() as u64;
        let per_unit = 2.0 * (1.0 / distance_to_triangle(frame.apex, tri) + 1.0 / view.dist);
        // Each line's value at the origin is `c`: positive inside.
        let (mut outside, mut inside) = (f64::NEG_INFINITY, f64::INFINITY);
        for l in &lines {
            let norm = (l.a * l.a + l.b * l.b).sqrt();
            let margin = 1e-12 * l.c.abs();
            outside = outside.max((-l.c - margin) / norm);
            inside = inside.min((l.c - margin) / norm);
        }
        if outside > 0.0 {
            let margin = outside / per_unit;
            if margin < out.stable && counts(margin, tri, Some(candidate.normal)) {
                out.stable = margin;
            }
            continue;
        }
        out.cut = true;
        out.visible.clear();
        out.stable = if inside > 0.0 { inside / per_unit } else { 0.0 };
        if out.stable == 0.0 {
            // A hard shadow's edge: no width.
            out.penumbra = 0.0;
        }
        break;
    }
    out
}

/// The distance from `p` to the nearest point of segment `ab`.
#[must_use]
pub fn distance_to_segment(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).length()
}

/// The distance from `p` to the nearest point of triangle `t` (Ericson, *Real-Time Collision
/// Detection*, §5.1.5).
#[must_use]
pub fn distance_to_triangle(p: DVec3, t: &[DVec3; 3]) -> f64 {
    let [a, b, c] = *t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).length();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).length();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).length();
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (p - (a + ab * v + ac * w)).length()
}

/// The lines of `candidate`'s pyramid from the apex (into `lines`), and whether the apex lies
/// behind it; `None` when it hides nothing: wholly below a horizon (it hides only what the
/// horizon cut away already), a closed mesh's face turned away, in the apex's plane or wholly
/// behind the light's plane (those two bound `stable`).
fn pyramid(
    frame: &LightFrame,
    horizons: &[DVec3],
    depth: f64,
    candidate: &Candidate,
    lines: &mut Vec<Line2>,
    stable: &mut f64,
) -> Option<bool> {
    let tri = &candidate.v;
    if horizons
        .iter()
        .any(|n| tri.iter().all(|&p| n.dot(p - frame.apex) < 0.0))
    {
        return None;
    }
    match occluder_lines(frame, depth, candidate, lines) {
        Occluder::Away => None,
        Occluder::EdgeOn => {
            *stable = 0.0;
            None
        }
        Occluder::Behind(gap) => {
            *stable = stable.min(gap);
            None
        }
        Occluder::Lines { back } => Some(back),
    }
}

/// What an occluder is to a light bundle.
enum Occluder {
    /// A face of a closed mesh turned away from the apex: its mesh's faces turned towards
    /// the apex hide all it could.
    Away,
    /// The apex lies in its plane.
    EdgeOn,
    /// It lies wholly behind the silhouette's plane, this far (a lower bound on how far the
    /// apex must move for that to change).
    Behind(f64),
    /// Its pyramid is bounded by the lines written; `back`: the apex lies behind it.
    Lines {
        /// Whether the apex lies behind the face.
        back: bool,
    },
}

/// The gnomonic lines bounding the pyramid from the apex through the part of `tri` in front
/// of depth `depth`, each positive inside.
fn occluder_lines(
    frame: &LightFrame,
    depth: f64,
    candidate: &Candidate,
    lines: &mut Vec<Line2>,
) -> Occluder {
    lines.clear();
    let (tri, x) = (&candidate.v, frame.apex);
    // The apex behind the face: its exact side is negative.
    let back = match candidate.side(x) {
        Sign::Zero => return Occluder::EdgeOn,
        Sign::Negative if candidate.cull_back => return Occluder::Away,
        s => s == Sign::Negative,
    };
    let z: [f64; 3] = tri.map(|p| (p - x).dot(frame.w) - depth);
    if z.iter().all(|&d| d >= 0.0) {
        // Moving the apex by δ moves each z by at most δ plus the frame's turn, δ|p − x|/depth.
        let far = tri.iter().map(|&p| (p - x).length()).fold(0.0, f64::max);
        let min_z = z.iter().copied().fold(f64::INFINITY, f64::min);
        return Occluder::Behind(min_z / (2.0 * (1.0 + far / depth)));
    }
    // The polygon in front of the silhouette's plane, relative to the apex (Sutherland–Hodgman),
    // with, for each of its edges, the original edge it lies on (`CLIP` for the cut).
    const CLIP: usize = usize::MAX;
    let mut poly: [DVec3; 4] = [DVec3::ZERO; 4];
    let mut on: [usize; 4] = [CLIP; 4];
    let mut n = 0;
    for i in 0..3 {
        let j = (i + 1) % 3;
        let (a, b) = (tri[i] - x, tri[j] - x);
        if z[i] < 0.0 {
            poly[n] = a;
            on[n] = i;
            n += 1;
        }
        if (z[i] < 0.0) != (z[j] < 0.0) {
            let t = z[i] / (z[i] - z[j]);
            poly[n] = a + (b - a) * t;
            on[n] = if z[i] < 0.0 { CLIP } else { i };
            n += 1;
        }
    }
    if n < 3 {
        return Occluder::EdgeOn;
    }
    // Every edge plane holds the apex; the inside is the side of the vertex farthest from it.
    // An edge on an original edge takes that edge's plane from the original corners, so that
    // two occluders sharing an edge cut along exactly opposite lines (no crack between them).
    for k in 0..n {
        let m = if on[k] == CLIP {
            poly[k].cross(poly[(k + 1) % n])
        } else {
            let i = on[k];
            (tri[i] - x).cross(tri[(i + 1) % 3] - x)
        };
        let far = (0..n)
            .map(|q| m.dot(poly[q]))
            .max_by(|p, q| p.abs().total_cmp(&q.abs()))
            .unwrap_or(0.0);
        if far == 0.0 || !far.is_finite() {
            lines.clear();
            return Occluder::EdgeOn;
        }
        let l = frame.line(m);
        lines.push(if far > 0.0 { l } else { l.flipped() });
    }
    Occluder::Lines { back }
}

/// Below this many projected occluders, a light bundle subtracts them one by one.
pub const SILHOUETTE_MIN: usize = 16;

/// Occluders reaching nearer the apex than this fraction of the silhouette plane's depth
/// are subtracted by their pyramids rather than projected.
pub const NEAR: f64 = 1e-6;

/// Pieces left by an occluder whose area is below this fraction of the unoccluded window are
/// slivers made by rounding (for example along the edge two occluders share, whose lines are
/// exact twins but whose crossing points are rounded) and are dropped: no light leaks
/// through a closed mesh. A real gap of this size would change the result by less than the
/// rounding of the integral itself.
pub const SLIVER_AREA: f64 = 1e-12;

/// Removes from `pieces` the convex region where every line of `lines` is positive; pieces
/// cut off with less than `sliver` area are dropped.
fn subtract(pieces: &mut Vec<Window>, lines: &[Line2], id: u32, sliver: f64) {
    let mut kept = Vec::with_capacity(pieces.len() + lines.len());
    for piece in pieces.drain(..) {
        // Wholly outside one line, certainly (floating point with a margin): kept whole. The
        // exact split below gives the same answer; this only saves it.
        if lines.iter().any(|l| {
            let scale = l.a.abs() + l.b.abs() + l.c.abs();
            piece.verts.iter().all(|&p| l.eval(p) < -1e-12 * scale)
        }) {
            kept.push(piece);
            continue;
        }
        let mut inside = piece;
        for l in lines {
            let (pos, neg) = split(&inside, l, id);
            if !neg.is_empty() && crate::window::signed_area(&neg.verts).abs() >= sliver {
                kept.push(neg);
            }
            inside = pos;
            if inside.is_empty() {
                break;
            }
        }
    }
    *pieces = kept;
}

/// Unit directions of a gnomonic polygon's vertices.
fn directions(frame: &LightFrame, poly: &[DVec2]) -> Vec<DVec3> {
    poly.iter()
        .map(|&p| frame.direction(p).normalize())
        .collect()
}

/// Lambert's closed form (Lambert 1760; Arvo 1995): the integral of `n · ω` over the spherical
/// polygon that the convex gnomonic polygon `poly` subtends, `½ |Σ Θ_i (n · γ_i)|`, with `Θ_i`
/// the angle between consecutive vertex directions and `γ_i` the unit normal of the plane
/// through them. Exact for the polygon; `poly` must lie where `n · ω ≥ 0`.
#[must_use]
pub fn cosine_integral(frame: &LightFrame, poly: &[DVec2], n: DVec3) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    cosine_integral_of(&directions(frame, poly), n)
}

/// [`cosine_integral`] over the spherical polygon with unit vertex directions `d` (in order,
/// convex, where `n · ω ≥ 0`).
#[must_use]
pub fn cosine_integral_of(d: &[DVec3], n: DVec3) -> f64 {
    cosine_integral_and_vector(d, n).0
}

/// [`cosine_integral_of`] and the polygon's vector irradiance factor `∫ ω dω = ½ Σ Θ_i γ_i`
/// (Arvo 1995), turned to `n`'s side: the cosine integral for another normal `m` (on whose
/// side the polygon also lies) is `m ·` that vector.
#[must_use]
pub fn cosine_integral_and_vector(d: &[DVec3], n: DVec3) -> (f64, DVec3) {
    if d.len() < 3 {
        return (0.0, DVec3::ZERO);
    }
    let (mut sum, mut vector) = (0.0, DVec3::ZERO);
    for i in 0..d.len() {
        let (a, b) = (d[i], d[(i + 1) % d.len()]);
        let c = a.cross(b);
        let s = c.length();
        if s == 0.0 {
            continue;
        }
        let theta = s.atan2(a.dot(b));
        sum += theta * n.dot(c) / s;
        vector += c * (theta / s);
    }
    let vector = 0.5 * if sum < 0.0 { -vector } else { vector };
    (0.5 * sum.abs(), vector)
}

/// The solid angle of the spherical polygon that the convex gnomonic polygon `poly`
/// subtends: a fan of spherical triangles, each by Van Oosterom and Strackee's formula.
#[must_use]
pub fn solid_angle(frame: &LightFrame, poly: &[DVec2]) -> f64 {
    if poly.len() < 3 {
        return 0.0;
    }
    let d = directions(frame, poly);
    let mut sum = 0.0;
    for i in 1..d.len() - 1 {
        let (a, b, c) = (d[0], d[i], d[i + 1]);
        let num = a.dot(b.cross(c)).abs();
        let den = 1.0 + a.dot(b) + a.dot(c) + b.dot(c);
        sum += 2.0 * num.atan2(den);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acos_below_bounds_acos_from_below_closely() {
        for k in 0..=20_000 {
            let x = -1.0 + f64::from(k) * 1e-4;
            let (low, exact) = (acos_below(x.min(1.0)), x.min(1.0).acos());
            assert!(low <= exact && exact - low < 2e-4, "{x}: {low} {exact}");
        }
    }

    #[test]
    fn area_preserving_polygon_has_the_circle_area() {
        for sides in [3, 8, 64] {
            let p = area_preserving_polygon(0.3, sides);
            let a = crate::window::signed_area(&p);
            assert!(
                (a - std::f64::consts::PI * 0.09).abs() < 1e-14,
                "{sides}: {a}"
            );
        }
    }

    #[test]
    fn small_square_solid_angle_and_cosine() {
        let f = LightFrame::new(DVec3::ZERO, DVec3::Z);
        let h = 1e-3;
        let sq = crate::window::rect(-h, -h, h, h);
        let omega = solid_angle(&f, &sq);
        assert!((omega - 4.0 * h * h).abs() < 1e-11);
        // Seen along the normal, the cosine integral equals the solid angle to first order.
        let e = cosine_integral(&f, &sq, DVec3::Z);
        assert!((e - omega).abs() < 1e-11);
        // A whole hemisphere's worth: the gnomonic square of half-side 1e6 is almost all of it.
        let big = crate::window::rect(-1e6, -1e6, 1e6, 1e6);
        assert!((cosine_integral(&f, &big, DVec3::Z) - std::f64::consts::PI).abs() < 1e-5);
        assert!((solid_angle(&f, &big) - std::f64::consts::TAU).abs() < 1e-5);
    }

    #[test]
    fn the_cosine_vector_gives_the_cosine_integral_for_any_normal() {
        // A quadrilateral of directions, given in either order, seen from normals it lies
        // above: `m · ∫ω dω` is Lambert's integral for `m`, and for `n` it is the same value.
        let d = [
            DVec3::new(0.3, 0.1, 1.0).normalize(),
            DVec3::new(0.9, 0.2, 1.0).normalize(),
            DVec3::new(0.8, 0.7, 0.9).normalize(),
            DVec3::new(0.2, 0.6, 1.0).normalize(),
        ];
        let mut reversed = d;
        reversed.reverse();
        for poly in [&d[..], &reversed[..]] {
            let n = DVec3::Z;
            let (w, v) = cosine_integral_and_vector(poly, n);
            assert_eq!(w, cosine_integral_of(poly, n));
            assert!((n.dot(v) - w).abs() < 1e-15, "{} {w}", n.dot(v));
            for m in [
                DVec3::new(0.3, 0.0, 1.0).normalize(),
                DVec3::new(-0.2, 0.5, 1.0).normalize(),
                DVec3::new(1.0, 1.0, 0.2).normalize(),
            ] {
                let exact = cosine_integral_of(poly, m);
                assert!(
                    (m.dot(v) - exact).abs() < 1e-14,
                    "{m}: {} {exact}",
                    m.dot(v)
                );
            }
        }
    }
}
