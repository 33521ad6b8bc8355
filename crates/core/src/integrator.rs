//! The bundle integrator: camera bundles, area bundles, light bundles and the film, tile by
//! tile in parallel (thesis §4.1, Algorithm 1's first loop, and §4.2, Algorithm 2 for direct
//! light; §4.3, the image).
//!
//! Per tile: the camera bundle through the tile is subdivided into confined bundles
//! ([`crate::camera_bundles`]). Each confined bundle on a triangle gets, per light, its area
//! bundle ([`crate::area_bundle`]); it is cut along the pixel grid (and, at higher quality,
//! a finer grid) and each part is shaded at its centroid ([`crate::shading`]). A confined
//! bundle on a light is the light's radiance. A pixel's value is `Σ area · value` over the
//! parts inside it: the exact box filter.
//!
//! Tiles cover whole pixels, so each pixel is summed by one tile in a fixed order: the image
//! is the same on any number of threads.

use std::time::Instant;

use film::Film;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use scene::{Bsdf, Camera};

use crate::aov::{bundle_colour, lit_colour, shadow_colour, tile_size, unlit, Aov, CameraStats};
use crate::area_bundle::{area_bundle, AreaBundle, AreaClass};
use crate::bundle::Target;
use crate::bundle_graph::{BundleGraph, NodeKind};
use crate::camera_bundles::{
    subdivide_tile, subdivide_window, CameraView, Confined, Frame, TileResult, SLIVER_PIXELS,
};
use crate::coverage::{for_each_cell, for_each_pixel, split_axis};
use crate::gather::{Gather, GatherStats, SurfacePoint};
use crate::prepared::PreparedScene;
use crate::shading::{Quality, Shading};
use crate::window::{centroid, signed_area};

/// One image the integrator writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Output {
    /// The shaded image: linear radiance.
    Radiance,
    /// An arbitrary output variable.
    Aov(Aov),
}

impl Output {
    fn needs_light(self) -> bool {
        match self {
            Output::Radiance => true,
            Output::Aov(a) => a.needs_light(),
        }
    }
}

/// Figures from the area and light bundles of one render.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LightStats {
    /// Area bundles whose light lies wholly behind the surface.
    pub area_empty: u64,
    /// Area bundles with no candidate occluder.
    pub area_fully_lit: u64,
    /// Area bundles with candidate occluders.
    pub area_penumbra: u64,
    /// Candidate occluders summed over the non-empty area bundles.
    pub candidates_total: u64,
    /// The most candidates of one area bundle.
    pub candidates_max: u64,
    /// Shading points.
    pub shading_points: u64,
    /// Cutting-edge lines tested by light bundles, over all shading points.
    pub edges_tested_total: u64,
    /// The most cutting-edge lines tested at one shading point.
    pub edges_tested_max: u64,
    /// Seconds spent finding area bundles' candidates.
    pub area_seconds: f64,
    /// Pixel pieces quartered by adaptive refinement.
    pub refined: u64,
    /// Confined bundles of reflected (mirror) bundles.
    pub mirror_bundles: u64,
}

impl LightStats {
    fn add(&mut self, o: &LightStats) {
        self.area_empty += o.area_empty;
        self.area_fully_lit += o.area_fully_lit;
        self.area_penumbra += o.area_penumbra;
        self.candidates_total += o.candidates_total;
        self.candidates_max = self.candidates_max.max(o.candidates_max);
        self.shading_points += o.shading_points;
        self.edges_tested_total += o.edges_tested_total;
        self.edges_tested_max = self.edges_tested_max.max(o.edges_tested_max);
        self.area_seconds += o.area_seconds;
        self.refined += o.refined;
        self.mirror_bundles += o.mirror_bundles;
    }

    fn count(&mut self, b: &AreaBundle) {
        match b.class {
            AreaClass::Empty => self.area_empty += 1,
            AreaClass::FullyLit => self.area_fully_lit += 1,
            AreaClass::Penumbra => self.area_penumbra += 1,
        }
        self.candidates_total += b.candidates.len() as u64;
        self.candidates_max = self.candidates_max.max(b.candidates.len() as u64);
    }
}

/// Figures from one render.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// The camera bundles.
    pub camera: CameraStats,
    /// The area and light bundles.
    pub light: LightStats,
    /// Tiles not rendered because the render was told to stop.
    pub tiles_skipped: u64,
    /// The gather bundles (light reflected more than once), per bounce level.
    pub gather: GatherStats,
}

/// The per-tile shading context: the bundles of one frame (the camera's, or a mirrored
/// one's), how many mirror reflections led to it, and what they let through.
struct Shader<'a> {
    scene: &'a PreparedScene,
    frame: &'a Frame,
    shading: &'a Shading<'a>,
    outputs: &'a [Output],
    lighting: bool,
    /// Mirror reflections on the way from the eye (0 for the camera's bundles).
    depth: u32,
    /// Reflections a path may make (1 = direct light only).
    max_bounces: u32,
    /// The product of the mirrors' reflectances on the way.
    weight: DVec3,
    /// The camera's views in its mirrors, built once per mirror triangle on first use and
    /// shared by every tile (a view walks the whole BSP tree).
    mirror_views: &'a MirrorViews,
    /// Light reflected more than once: the gather bundles and their lattices.
    gather: &'a Gather<'a>,
    /// The bundle graph, when one is recorded.
    graph: Option<&'a BundleGraph>,
}

/// For each mirror triangle, its slot in a list of lazily built views of the camera's frame
/// mirrored in it.
struct MirrorViews {
    slot: std::collections::HashMap<u32, usize>,
    views: Vec<std::sync::OnceLock<CameraView>>,
}

impl MirrorViews {
    fn new(scene: &PreparedScene) -> Self {
        let slot: std::collections::HashMap<u32, usize> = scene
            .triangles
            .iter()
            .enumerate()
            .filter(|(_, t)| scene.materials[t.material].bsdf.is_dirac())
            .enumerate()
            .map(|(k, (i, _))| (i as u32, k))
            .collect();
        let views = (0..slot.len())
            .map(|_| std::sync::OnceLock::new())
            .collect();
        Self { slot, views }
    }
}

impl Shader<'_> {
    /// Adds the bundle's contribution to the tile's `values` (one vector per output).
    /// `group`: the area bundles of a region holding this bundle's (several confined
    /// bundles of one tile on one triangle share them), restricted here instead of querying
    /// the BSP tree again.
    #[allow(clippy::too_many_arguments)]
    fn confined(
        &self,
        c: &Confined,
        colour: DVec3,
        rect: (u32, u32, u32, u32),
        values: &mut [Vec<DVec3>],
        stats: &mut LightStats,
        group: Option<&[AreaBundle]>,
        node: Option<&str>,
    ) {
        if let Target::Triangle(t) = c.target {
            let tri = &self.scene.triangles[t as usize];
            let material = &self.scene.materials[tri.material];
            if let Bsdf::Mirror { reflectance } = material.bsdf {
                let mid = crate::window::centroid(&c.window.verts);
                let wo = -self.frame.direction(mid);
                if material.oriented_normals(tri.ng, tri.ng, wo).is_some() {
                    self.mirror(c, t, reflectance, colour, rect, values, stats, node);
                }
            }
        }
        let (x0, y0, x1, y1) = rect;
        let (w, h) = (self.frame.sensor.width, self.frame.sensor.height);
        let tw = x1 - x0;
        let reflected = self.depth > 0;
        let outputs = self.outputs;
        let weight = self.weight;
        let mut add = |x: u32, y: u32, k: usize, v: DVec3| {
            // Seen in a mirror, only the radiance adds (the AOVs are the mirror's own).
            if reflected && outputs[k] != Output::Radiance {
                return;
            }
            let v = if outputs[k] == Output::Radiance {
                v * weight
            } else {
                v
            };
            // A window lies inside its tile; a pixel outside it would be a bug, and must not
            // land in another pixel's slot.
            debug_assert!((x0..x1).contains(&x) && (y0..y1).contains(&y));
            if (x0..x1).contains(&x) && (y0..y1).contains(&y) {
                values[k][((y - y0) * tw + (x - x0)) as usize] += v;
            }
        };
        let unlit_value = |o: Output, p: DVec2| match o {
            Output::Aov(a) => unlit(self.scene, self.frame, c.target, p, a, colour),
            Output::Radiance => DVec3::ZERO,
        };
        // Every pixel piece gets `radiance` and the unlit AOVs at its centroid (the lit AOVs
        // are black): a light seen directly, or a surface that receives no light here.
        let flat = |radiance: DVec3, add: &mut dyn FnMut(u32, u32, usize, DVec3)| {
            for_each_pixel(&c.window.verts, w, h, |x, y, area, p| {
                for (k, &o) in self.outputs.iter().enumerate() {
                    let v = if o == Output::Radiance {
                        radiance
                    } else {
                        unlit_value(o, p)
                    };
                    add(x, y, k, v * area);
                }
            });
        };
        let tri_id = match c.target {
            Target::Triangle(t) if self.lighting => t,
            Target::Light(l) => return flat(self.scene.lights[l as usize].radiance, &mut add),
            Target::Triangle(_) => return flat(DVec3::ZERO, &mut add),
        };
        let scene = self.scene;
        let tri = &scene.triangles[tri_id as usize];
        let material = &scene.materials[tri.material];
        let eye = self.frame.lens.apex;
        let mid = crate::window::centroid(&c.window.verts);
        // The side the camera sees; a one-sided surface seen from behind reflects nothing.
        let facing = material.oriented_normals(tri.ng, tri.ng, -self.frame.direction(mid));
        // Seen after as many reflections as a path may make, a surface adds no light.
        if reflected && (self.depth >= self.max_bounces || material.bsdf.is_dirac()) {
            return;
        }
        let Some((ng, _)) = facing else {
            return flat(DVec3::ZERO, &mut add);
        };
        let t0 = Instant::now();
        // The region Q seen through the window; the whole triangle if rounding puts a corner's
        // ray parallel to the plane.
        let region = self
            .frame
            .region_on(tri, &c.window.verts)
            .unwrap_or_else(|| tri.v.to_vec());
        let bundles: Vec<AreaBundle> = match group {
            Some(g) => g.iter().map(|b| b.restrict(scene, &region)).collect(),
            None => (0..scene.lights.len() as u32)
                .map(|l| area_bundle(scene, tri_id, &region, eye, l))
                .collect(),
        };
        for b in &bundles {
            stats.count(b);
        }
        stats.area_seconds += t0.elapsed().as_secs_f64();
        let surface = Surface {
            node,
            id: tri_id,
            tri,
            ng,
            bsdf: &material.bsdf,
        };
        let n = self.shading.quality.shading_grid;
        let scale = f64::from(n);
        let scaled: Vec<DVec2> = c.window.verts.iter().map(|&p| p * scale).collect();
        for_each_cell(&scaled, w * n, h * n, |sx, sy, part| {
            let part: Vec<DVec2> = part.iter().map(|&q| q / scale).collect();
            let area = signed_area(&part).abs();
            // Slivers (rounding along an edge) are not shaded: their centroid may round to the
            // far side of the edge, and they cover nothing visible.
            if area < SLIVER_PIXELS {
                return;
            }
            let (x, y) = (sx / n, sy / n);
            let centre = centroid(&part);
            let b = self.restrict(&surface, &bundles, &part);
            let v0 = self.eval(&surface, centre, &b, stats);
            let lit = self.refine(&surface, &part, area, v0, &b, 0, stats) * (1.0 / area);
            for (k, &o) in self.outputs.iter().enumerate() {
                let v = match o {
                    Output::Radiance => lit.radiance,
                    Output::Aov(Aov::Shadow) => lit.shadow,
                    Output::Aov(Aov::Lit) => lit.class,
                    Output::Aov(_) => unlit_value(o, centre),
                };
                add(x, y, k, v * area);
            }
        });
    }

    /// The area bundles, per light, of every triangle that two or more of a tile's confined
    /// bundles end on: from the region spanned by all their windows (a superset of each
    /// one's, so each one's candidates are among these).
    fn group_bundles(
        &self,
        confined: &[Confined],
        stats: &mut LightStats,
    ) -> std::collections::BTreeMap<u32, Vec<AreaBundle>> {
        let t0 = Instant::now();
        let mut points: std::collections::BTreeMap<u32, (u32, Vec<DVec3>)> = Default::default();
        for c in confined {
            if let Target::Triangle(t) = c.target {
                let tri = &self.scene.triangles[t as usize];
                let e = points.entry(t).or_insert((0, Vec::new()));
                e.0 += 1;
                match self.frame.region_on(tri, &c.window.verts) {
                    Some(pts) => e.1.extend(pts),
                    None => e.1.extend(tri.v),
                }
            }
        }
        let eye = self.frame.lens.apex;
        let out = points
            .into_iter()
            .filter(|(_, (n, _))| *n >= 2)
            .map(|(t, (_, pts))| {
                let b = (0..self.scene.lights.len() as u32)
                    .map(|l| area_bundle(self.scene, t, &pts, eye, l))
                    .collect();
                (t, b)
            })
            .collect();
        stats.area_seconds += t0.elapsed().as_secs_f64();
        out
    }

    /// The reflected bundle of confined bundle `c` on mirror triangle `tri_id` (thesis §2.6):
    /// from the mirrored apex through the same window, subdivided front to back on the
    /// mirror's reflecting side, each confined piece shaded in the mirrored frame and added,
    /// times the reflectance, to the same pixels. Up to `max_bounces` reflections in all.
    #[allow(clippy::too_many_arguments)]
    fn mirror(
        &self,
        c: &Confined,
        tri_id: u32,
        reflectance: DVec3,
        colour: DVec3,
        rect: (u32, u32, u32, u32),
        values: &mut [Vec<DVec3>],
        stats: &mut LightStats,
        node: Option<&str>,
    ) {
        if self.depth >= self.max_bounces || !self.outputs.contains(&Output::Radiance) {
            return;
        }
        let tri = &self.scene.triangles[tri_id as usize];
        let Some((frame, clip)) = self.frame.reflected_in(tri, tri_id) else {
            return;
        };
        let built;
        let view = match (self.depth, self.mirror_views.slot.get(&tri_id)) {
            // Seen from the camera, the mirrored frame depends on the mirror alone.
            (0, Some(&k)) => {
                self.mirror_views.views[k].get_or_init(|| CameraView::new(self.scene, &frame))
            }
            _ => {
                built = CameraView::lazy(self.scene, &frame);
                &built
            }
        };
        let result = subdivide_window(self.scene, &frame, view, c.window.clone(), Some(clip));
        stats.mirror_bundles += result.confined.len() as u64;
        let child = Shader {
            frame: &frame,
            depth: self.depth + 1,
            weight: self.weight * reflectance,
            lighting: true,
            ..*self
        };
        let id = node.map(|n| format!("{n} reflected"));
        if let (Some(g), Some(id)) = (self.graph, &id) {
            g.node(id, NodeKind::Reflected, || {
                format!("reflected in mirror {tri_id}\n(bounce {})", self.depth + 1)
            });
            g.edge(node, id);
        }
        for (k, cc) in result.confined.iter().enumerate() {
            let cid = id.as_ref().map(|i| format!("{i} #{k}"));
            child.record(cid.as_deref(), id.as_deref(), cc);
            child.confined(cc, colour, rect, values, stats, None, cid.as_deref());
        }
    }

    /// Records confined bundle `c` as `id`, the child of `parent`, in the bundle graph.
    fn record(&self, id: Option<&str>, parent: Option<&str>, c: &Confined) {
        let (Some(g), Some(id)) = (self.graph, id) else {
            return;
        };
        g.node(id, NodeKind::Confined, || {
            let area = signed_area(&c.window.verts).abs();
            match c.target {
                Target::Triangle(t) => {
                    let m = &self.scene.materials[self.scene.triangles[t as usize].material];
                    format!("confined on triangle {t}\n{} ({area:.3} px²)", m.name)
                }
                Target::Light(l) => format!("confined on light {l}\n({area:.3} px²)"),
            }
        });
        g.edge(parent, id);
    }

    /// The points of the surface's plane seen through film polygon `poly`.
    fn on_surface(&self, s: &Surface, poly: &[DVec2]) -> Option<Vec<DVec3>> {
        self.frame.region_on(s.tri, poly)
    }

    /// The area bundles of the part of the surface seen through `poly`.
    fn restrict(&self, s: &Surface, bundles: &[AreaBundle], poly: &[DVec2]) -> Vec<AreaBundle> {
        match self.on_surface(s, poly) {
            Some(region) => bundles
                .iter()
                .map(|b| b.restrict(self.scene, &region))
                .collect(),
            None => bundles.to_vec(),
        }
    }

    /// The lit outputs at the shading point seen through film point `p`.
    fn eval(&self, s: &Surface, p: DVec2, bundles: &[AreaBundle], stats: &mut LightStats) -> Lit {
        let Some(x) = self.frame.on_plane(s.tri, p) else {
            return Lit::default();
        };
        let ns = s.tri.shading_normal(s.tri.barycentric(x));
        let ns = if s.ng == s.tri.ng { ns } else { -ns };
        let wo = (self.frame.lens.apex - x).normalize();
        let r = self.shading.shade_point(x, s.ng, ns, wo, s.bsdf, bundles);
        // Light reflected before: `max_bounces − depth − 1` reflections may precede this one.
        let before = self.max_bounces.saturating_sub(self.depth + 1);
        let indirect = if before >= 1 && self.outputs.contains(&Output::Radiance) {
            let p = SurfacePoint {
                triangle: s.id,
                x,
                ng: s.ng,
                ns,
                wo,
                bsdf: s.bsdf,
            };
            self.gather.indirect(&p, before, self.depth == 0, s.node)
        } else {
            DVec3::ZERO
        };
        stats.shading_points += 1;
        stats.edges_tested_total += r.edges_tested;
        stats.edges_tested_max = stats.edges_tested_max.max(r.edges_tested);
        Lit {
            radiance: r.radiance + indirect,
            shadow: shadow_colour(r.fractions, self.scene.lights.len()),
            class: lit_colour(r.class),
            stable: r.stable,
        }
    }

    /// How the light received over film polygon `poly`, whose centroid's value is `v0`, may
    /// vary within it.
    fn variation(
        &self,
        s: &Surface,
        bundles: &[AreaBundle],
        poly: &[DVec2],
        v0: &Lit,
    ) -> Variation {
        let Some(region) = self.on_surface(s, poly) else {
            return Variation::Smooth;
        };
        let mut size: f64 = 0.0;
        for (i, a) in region.iter().enumerate() {
            for b in &region[i + 1..] {
                size = size.max((*a - *b).length());
            }
        }
        if bundles.iter().any(|b| b.class == AreaClass::Penumbra) {
            if v0.stable > 0.0 && size >= v0.stable {
                // Wholly lit (or hidden) at the centroid, but an occluder may begin to hide
                // (or show) a light within the piece: values at a few points cannot tell.
                return Variation::Edge;
            }
            if v0.stable == 0.0 {
                return Variation::Curved;
            }
        }
        let near = bundles
            .iter()
            .filter(|b| b.class != AreaClass::Empty)
            .any(|b| {
                let l = &self.scene.lights[b.light as usize];
                let gap = (l.center - region[0]).length() - l.radius - size;
                gap <= 0.0 || size > NEAR_LIGHT * gap
            });
        if near {
            Variation::Curved
        } else {
            Variation::Smooth
        }
    }

    /// The integral (area-weighted sum) of the lit outputs over film polygon `poly` of area
    /// `area`, whose centroid's value is `v0`: adaptive quadrature, up to the quality's
    /// `max_refine` levels. A piece is quartered along its bounding box's midlines where its
    /// light may vary ([`Variation`]). The quarters' sum is taken where none of them may hold
    /// a shadow's edge and, if the light is curved, where they agree with `v0` (to
    /// [`REFINE_TOLERANCE`]); otherwise each quarter is refined in turn.
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &self,
        s: &Surface,
        poly: &[DVec2],
        area: f64,
        v0: Lit,
        bundles: &[AreaBundle],
        depth: u32,
        stats: &mut LightStats,
    ) -> Lit {
        if depth >= self.shading.quality.max_refine {
            return v0 * area;
        }
        let variation = self.variation(s, bundles, poly, &v0);
        if variation == Variation::Smooth {
            return v0 * area;
        }
        let (mut lo, mut hi) = (poly[0], poly[0]);
        for &p in poly {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let mid = (lo + hi) * 0.5;
        let (left, right) = split_axis(poly, 0, mid.x);
        let mut parts = Vec::with_capacity(4);
        for half in [left, right] {
            let (a, b) = split_axis(&half, 1, mid.y);
            for q in [a, b] {
                let a = signed_area(&q).abs();
                if a >= SLIVER_PIXELS {
                    let b = self.restrict(s, bundles, &q);
                    let v = self.eval(s, centroid(&q), &b, stats);
                    parts.push((q, a, v, b));
                }
            }
        }
        stats.refined += 1;
        let sum = parts
            .iter()
            .fold(Lit::default(), |acc, (_, a, v, _)| acc + *v * *a);
        let settled = variation == Variation::Curved
            && (sum * (1.0 / area)).close_to(&v0)
            && parts
                .iter()
                .all(|(q, _, v, b)| self.variation(s, b, q, v) != Variation::Edge);
        if settled {
            return sum;
        }
        parts.iter().fold(Lit::default(), |acc, (q, a, v, b)| {
            acc + self.refine(s, q, *a, *v, b, depth + 1, stats)
        })
    }
}

/// How the light may vary over a pixel piece.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Variation {
    /// Slowly: one shading point is enough.
    Smooth,
    /// Smoothly but not slowly (inside a penumbra, or near a light): refine until the
    /// estimates agree.
    Curved,
    /// An occluder may start or stop hiding a light inside the piece: refine.
    Edge,
}

/// Refinement is considered where a piece's size exceeds this fraction of its distance to a
/// light's surface.
pub const NEAR_LIGHT: f64 = 0.05;

/// Adaptive refinement stops where the parts agree with the whole to this fraction of the
/// larger radiance (and of a light's full visibility, for the `shadow` AOV).
pub const REFINE_TOLERANCE: f64 = 1e-3;

/// A surface seen by one confined bundle.
struct Surface<'a> {
    /// The confined bundle's name in the bundle graph.
    node: Option<&'a str>,
    id: u32,
    tri: &'a scene::flat::Triangle,
    /// The geometric normal on the side the camera sees.
    ng: DVec3,
    bsdf: &'a scene::Bsdf,
}

/// The lit outputs at a point (or their integral over an area), and how far the point may
/// move before an occluder starts or stops hiding part of a light.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Lit {
    radiance: DVec3,
    shadow: DVec3,
    class: DVec3,
    stable: f64,
}

impl std::ops::Add for Lit {
    type Output = Lit;
    fn add(self, o: Lit) -> Lit {
        Lit {
            radiance: self.radiance + o.radiance,
            shadow: self.shadow + o.shadow,
            class: self.class + o.class,
            stable: self.stable.min(o.stable),
        }
    }
}

impl std::ops::Mul<f64> for Lit {
    type Output = Lit;
    fn mul(self, k: f64) -> Lit {
        Lit {
            radiance: self.radiance * k,
            shadow: self.shadow * k,
            class: self.class * k,
            stable: self.stable,
        }
    }
}

impl Lit {
    /// Whether the quartered estimate `self` may replace the one-point estimate `o`: for a
    /// smooth integrand the midpoint rule's error shrinks four times per quartering, so the
    /// error left in `self` is about a third of the difference.
    fn close_to(&self, o: &Lit) -> bool {
        let scale = self.radiance.max_element().max(o.radiance.max_element());
        let tol = 3.0 * REFINE_TOLERANCE;
        (self.radiance - o.radiance).abs().max_element() <= tol * scale
            && (self.shadow - o.shadow).abs().max_element() <= tol
    }
}

/// Renders `outputs` of `scene` seen by `camera` at `quality`, direct light only (mirrors
/// show the lights they reflect), one film each. `progress` is called with the number of
/// pixels finished after each tile.
pub fn render(
    scene: &PreparedScene,
    camera: &Camera,
    outputs: &[Output],
    quality: &Quality,
    progress: &(dyn Fn(u64) + Sync),
) -> (Vec<Film>, RenderStats) {
    render_bounces(scene, camera, outputs, quality, 1, progress)
}

/// [`render`] with paths of up to `max_bounces` reflections (1 = direct light only): mirrors
/// are followed by reflected bundles, glossy and diffuse surfaces by gather bundles
/// ([`crate::gather`]).
pub fn render_bounces(
    scene: &PreparedScene,
    camera: &Camera,
    outputs: &[Output],
    quality: &Quality,
    max_bounces: u32,
    progress: &(dyn Fn(u64) + Sync),
) -> (Vec<Film>, RenderStats) {
    render_controlled(
        scene,
        camera,
        outputs,
        quality,
        max_bounces,
        progress,
        &|| false,
    )
}

/// [`render_bounces`] that starts no more tiles once `stop` returns `true` (a time limit): the
/// tiles not rendered stay black and are counted in [`RenderStats::tiles_skipped`].
pub fn render_controlled(
    scene: &PreparedScene,
    camera: &Camera,
    outputs: &[Output],
    quality: &Quality,
    max_bounces: u32,
    progress: &(dyn Fn(u64) + Sync),
    stop: &(dyn Fn() -> bool + Sync),
) -> (Vec<Film>, RenderStats) {
    let controls = Controls {
        progress,
        stop,
        graph: None,
    };
    render_with(scene, camera, outputs, quality, max_bounces, &controls)
}

/// What a caller can watch or steer in a render: progress (pixels finished, after each
/// tile), a stop signal (no more tiles are started once it returns `true`), and a bundle
/// graph to record.
pub struct Controls<'a> {
    /// Called with the number of pixels finished after each tile.
    pub progress: &'a (dyn Fn(u64) + Sync),
    /// Polled before each tile.
    pub stop: &'a (dyn Fn() -> bool + Sync),
    /// Records the bundle tree when given.
    pub graph: Option<&'a BundleGraph>,
}

/// [`render_controlled`] with every control.
pub fn render_with(
    scene: &PreparedScene,
    camera: &Camera,
    outputs: &[Output],
    quality: &Quality,
    max_bounces: u32,
    controls: &Controls,
) -> (Vec<Film>, RenderStats) {
    let Controls {
        progress,
        stop,
        graph,
    } = *controls;
    let frame = Frame::new(camera);
    let view = CameraView::new(scene, &frame);
    let (w, h) = (frame.sensor.width, frame.sensor.height);
    let tile = tile_size(u64::from(w) * u64::from(h), scene.triangles.len());
    let tiles_x = w.div_ceil(tile);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(tile))
        .flat_map(|ty| (0..tiles_x).map(move |tx| (tx, ty)))
        .collect();
    let shading = Shading::new(scene, *quality);
    let mirror_views = MirrorViews::new(scene);
    let max_bounces = max_bounces.max(1);
    let gather = Gather::new(scene, &shading, frame.lens.apex, max_bounces).recording(graph);
    let shader = Shader {
        scene,
        frame: &frame,
        shading: &shading,
        outputs,
        lighting: outputs.iter().any(|o| o.needs_light()),
        depth: 0,
        max_bounces,
        weight: DVec3::ONE,
        mirror_views: &mirror_views,
        gather: &gather,
        graph,
    };
    struct TileOut {
        x0: u32,
        y0: u32,
        tw: u32,
        values: Vec<Vec<DVec3>>,
        result: TileResult,
        light: LightStats,
        bundle_s: f64,
        shade_s: f64,
    }
    let outs: Vec<Option<TileOut>> = tiles
        .par_iter()
        .enumerate()
        .map(|(ti, &(tx, ty))| {
            let (x0, y0) = (tx * tile, ty * tile);
            let (x1, y1) = ((x0 + tile).min(w), (y0 + tile).min(h));
            if stop() {
                return None;
            }
            let t0 = Instant::now();
            let result = subdivide_tile(
                scene,
                &frame,
                &view,
                f64::from(x0),
                f64::from(y0),
                f64::from(x1),
                f64::from(y1),
            );
            let bundle_s = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let tw = x1 - x0;
            let mut values = vec![vec![DVec3::ZERO; (tw * (y1 - y0)) as usize]; outputs.len()];
            let mut light = LightStats::default();
            let groups = if shader.lighting {
                shader.group_bundles(&result.confined, &mut light)
            } else {
                std::collections::BTreeMap::new()
            };
            let tile_id = graph.map(|g| {
                let id = format!("tile ({x0},{y0})");
                g.node(&id, NodeKind::Camera, || {
                    format!("camera bundle\ntile ({x0},{y0})–({x1},{y1})")
                });
                id
            });
            for (k, c) in result.confined.iter().enumerate() {
                let colour = bundle_colour(ti as u64, k as u64);
                let group = match c.target {
                    Target::Triangle(t) => groups.get(&t).map(Vec::as_slice),
                    Target::Light(_) => None,
                };
                let id = tile_id.as_ref().map(|t| format!("{t} #{k}"));
                shader.record(id.as_deref(), tile_id.as_deref(), c);
                let rect = (x0, y0, x1, y1);
                shader.confined(
                    c,
                    colour,
                    rect,
                    &mut values,
                    &mut light,
                    group,
                    id.as_deref(),
                );
            }
            let shade_s = t1.elapsed().as_secs_f64();
            progress(u64::from(tw * (y1 - y0)));
            Some(TileOut {
                x0,
                y0,
                tw,
                values,
                result,
                light,
                bundle_s,
                shade_s,
            })
        })
        .collect();
    let skipped = outs.iter().filter(|o| o.is_none()).count() as u64;
    let outs: Vec<TileOut> = outs.into_iter().flatten().collect();
    let mut films: Vec<Film> = outputs.iter().map(|_| Film::new(w, h)).collect();
    let mut stats = RenderStats {
        tiles_skipped: skipped,
        ..RenderStats::default()
    };
    stats.camera.tiles = outs.len() as u64;
    let mut edges_total = 0u64;
    for o in &outs {
        for (a, vals) in o.values.iter().enumerate() {
            for (i, v) in vals.iter().enumerate() {
                let (x, y) = (o.x0 + i as u32 % o.tw, o.y0 + i as u32 / o.tw);
                films[a].set(x, y, [v.x as f32, v.y as f32, v.z as f32]);
            }
        }
        let r = &o.result;
        let cs = &mut stats.camera;
        cs.confined += r.confined.len() as u64;
        cs.empty_dropped += r.empty_dropped;
        cs.fragments_visited += r.fragments_visited;
        cs.escaped_area += r.escaped_area;
        for c in &r.confined {
            let mut ids: Vec<u32> = c
                .window
                .edges
                .iter()
                .copied()
                .filter(|&e| e != crate::window::BORDER)
                .collect();
            ids.sort_unstable();
            ids.dedup();
            edges_total += ids.len() as u64;
            cs.cutting_edges_max = cs.cutting_edges_max.max(ids.len() as u64);
            cs.confined_area += crate::window::signed_area(&c.window.verts).abs();
        }
        cs.bundle_seconds += o.bundle_s;
        cs.shading_seconds += o.shade_s;
        stats.light.add(&o.light);
    }
    stats.gather = gather.counters.snapshot();
    stats.camera.cutting_edges_mean = if stats.camera.confined > 0 {
        edges_total as f64 / stats.camera.confined as f64
    } else {
        0.0
    };
    (films, stats)
}

/// Renders unlit `aovs` only (no light bundles unless `shadow` or `lit` is asked for), at
/// the default quality.
pub fn render_aovs(
    scene: &PreparedScene,
    camera: &Camera,
    aovs: &[Aov],
    progress: &(dyn Fn(u64) + Sync),
) -> (Vec<Film>, CameraStats) {
    let outputs: Vec<Output> = aovs.iter().map(|&a| Output::Aov(a)).collect();
    let (films, stats) = render(scene, camera, &outputs, &Quality::DEFAULT, progress);
    (films, stats.camera)
}
