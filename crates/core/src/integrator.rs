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
//!
//! The shading of confined bundles is one kernel (`Shader`, as pbrt-v4 separates its driver
//! from `Li`): the camera's tiles, their mirrors and the gather bundles ([`crate::gather`])
//! all cut their confined bundles into pieces along their frame's cells and shade them in
//! groups; what differs is the sink the values go to (a tile's pixels, or a gather's finite
//! sum).

use std::time::Instant;

use film::Film;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use scene::texture::TextureValues;
use scene::Camera;

use crate::aov::{bundle_colour, lit_colour, shadow_colour, tile_size, unlit, Aov, CameraStats};
use crate::area_bundle::{
    area_bundle, area_bundle_of_surface, restrict_all, AreaBundle, AreaClass,
};
use crate::bundle::Target;
use crate::bundle_graph::{BundleGraph, NodeKind};
use crate::camera_bundles::{
    subdivide_tile, subdivide_window, CameraView, Confined, Frame, TileResult, SLIVER_PIXELS,
};
use crate::coverage::{for_each_cell, split_axis};
use crate::direct_cache::DirectCache;
use crate::gather::{Gather, GatherStats, SurfacePoint};
use crate::light_bundle::SharedEdges;
use crate::prepared::PreparedScene;
use crate::shading::{LitClass, PointShade, Quality, Shading};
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
    /// Shading cells integrated by the corner rule (centre and shared corners).
    pub corner_cells: u64,
    /// Coarse cells ([`COARSE`]² shading cells) integrated from a shared 3 × 3 lattice.
    pub coarse_cells: u64,
    /// Confined bundles of reflected (mirror) bundles.
    pub mirror_bundles: u64,
    /// Lit pixel pieces (a confined bundle's part in one shading cell).
    pub pieces: u64,
    /// Shading groups: the pieces of one shading cell on one smooth or flat surface, shaded
    /// together.
    pub groups: u64,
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
        self.corner_cells += o.corner_cells;
        self.coarse_cells += o.coarse_cells;
        self.mirror_bundles += o.mirror_bundles;
        self.pieces += o.pieces;
        self.groups += o.groups;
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

/// The shading kernel: the confined bundles of one frame (the camera's tile, a gather bundle's
/// face, or either mirrored) cut into pieces along the frame's cells, shaded in groups
/// ([`Shader::shade_batch`]), and handed to a [`Sink`]: the tile's pixels for the camera, the
/// gather's finite sum for a gather ([`crate::gather`]). It also knows how many mirror
/// reflections led to the frame, and what they let through.
pub(crate) struct Shader<'a> {
    scene: &'a PreparedScene,
    frame: &'a Frame,
    shading: &'a Shading<'a>,
    outputs: &'a [Output],
    lighting: bool,
    /// Mirror reflections on the way from the eye (0 for the camera's bundles).
    depth: u32,
    /// Reflections a path may make (1 = direct light only).
    max_bounces: u32,
    /// The gather bundles above this frame: 0 for the camera's (and its mirrors'), one more
    /// than its gather's level for a gather's face. What it shades reads gathers of this level.
    level: u32,
    /// The mirror reflections on the way (mirrors, smooth conductors, plastics' coats), whose
    /// reflectances weigh what is seen in them piece by piece ([`Coat::weight`]).
    coats: &'a [Coat<'a>],
    /// The camera's views in its mirrors, built once per mirror triangle on first use and
    /// shared by every tile (a view walks the whole BSP tree).
    mirror_views: &'a MirrorViews,
    /// Light reflected more than once: the gather bundles and their lattices.
    gather: &'a Gather<'a>,
    /// The bundle graph, when one is recorded.
    graph: Option<&'a BundleGraph>,
    /// The render's stop signal, polled inside tiles too (per confined bundle and per pixel
    /// group): a tile still running when it turns `true` is discarded.
    stop: &'a (dyn Fn() -> bool + Sync),
    /// The lights whose hard shadows are cut on the film ([`crate::hard_shadow::exact_lights`]).
    exact: u64,
    /// Whether the frame is the camera's (or mirrored from it): lights seen add their
    /// radiance, mirrors add their own pieces (for the AOVs). A gather's frame sees lights
    /// only in mirrors.
    camera: bool,
    /// For a gather face: the cached direct light that its diffuse surfaces read instead of
    /// their own light bundles ([`crate::direct_cache`]).
    direct: Option<&'a DirectCache<'a>>,
    /// For a gather's hemicube face subdivided exactly: its groups on surfaces whose direct
    /// light is cached are shaded at their quarters' centroids ([`Shader::quartered`]). (A
    /// glossy lobe's face has four times the cells already, a sampled face's sub-cells are
    /// quarters of its cells; quartering those too made the smooth room's dense model at
    /// 64², low quality, 1.43 s → 2.15 s, and at 128², default, 6.1 s → 10.0 s, for the same
    /// error.)
    quarters: bool,
}

/// What a piece handed to a [`Sink`] sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Seen {
    /// A triangle's front (or a two-sided one's back).
    Triangle(u32),
    /// The back of a one-sided triangle.
    Behind(u32),
    /// A light.
    Light(u32),
    /// The emission of a triangle whose piece is handed over again, as `Triangle`.
    Emission,
}

/// A piece of a confined bundle in one cell of its frame, for one output.
pub(crate) struct SinkPiece<'p> {
    /// The cell's column.
    pub x: u32,
    /// The cell's row.
    pub y: u32,
    /// The output's index.
    pub output: usize,
    /// The piece, in film coordinates.
    pub part: &'p [DVec2],
    /// Its area.
    pub area: f64,
}

/// Where the shading kernel puts what it computes: `add(cell, v, seen, depth)` with `v` the
/// value integrated over the cell's piece (film area times the value), `depth` the mirror
/// reflections on the way.
pub(crate) trait Sink {
    /// Adds one piece's value.
    fn add(&mut self, cell: SinkPiece, v: DVec3, seen: Seen, depth: u32);
}

/// The camera's sink: a tile's pixels, one vector per output; a pixel's value is the sum of
/// its pieces' integrals (the exact box filter).
struct TileSink {
    rect: (u32, u32, u32, u32),
    values: Vec<Vec<DVec3>>,
}

impl Sink for TileSink {
    fn add(&mut self, cell: SinkPiece, v: DVec3, _: Seen, _: u32) {
        let (x0, y0, x1, y1) = self.rect;
        let (x, y) = (cell.x, cell.y);
        // A window lies inside its tile; a pixel outside it would be a bug, and must not
        // land in another pixel's slot.
        debug_assert!((x0..x1).contains(&x) && (y0..y1).contains(&y));
        if (x0..x1).contains(&x) && (y0..y1).contains(&y) {
            self.values[cell.output][((y - y0) * (x1 - x0) + (x - x0)) as usize] += v;
        }
    }
}

/// For each mirror triangle, its slot in a list of lazily built views of the camera's frame
/// mirrored in it.
pub(crate) struct MirrorViews {
    slot: std::collections::HashMap<u32, usize>,
    views: Vec<std::sync::OnceLock<CameraView>>,
}

impl MirrorViews {
    /// No mirror views: every mirrored frame is built when needed (gathers).
    pub(crate) fn none() -> Self {
        Self {
            slot: Default::default(),
            views: Vec::new(),
        }
    }

    fn new(scene: &PreparedScene) -> Self {
        let slot: std::collections::HashMap<u32, usize> = scene
            .triangles
            .iter()
            .enumerate()
            .filter(|(_, t)| scene.materials[t.material].bsdf.coat().is_some())
            .enumerate()
            .map(|(k, (i, _))| (i as u32, k))
            .collect();
        let views = (0..slot.len())
            .map(|_| std::sync::OnceLock::new())
            .collect();
        Self { slot, views }
    }
}

impl<'a> Shader<'a> {
    /// The kernel for one face of a gather bundle ([`crate::gather`]) with `bounces`
    /// reflections left for what it sees, whose points read gathers of `level`: radiance
    /// only, lights seen only in mirrors, the gather's `shading` (one shading cell per window
    /// cell, no refinement), hard shadows tested per point.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn for_gather(
        scene: &'a PreparedScene,
        frame: &'a Frame,
        shading: &'a Shading<'a>,
        gather: &'a Gather<'a>,
        mirror_views: &'a MirrorViews,
        graph: Option<&'a BundleGraph>,
        stop: &'a (dyn Fn() -> bool + Sync),
        bounces: u32,
        level: u32,
        direct: Option<&'a DirectCache<'a>>,
        quarters: bool,
    ) -> Self {
        Shader {
            scene,
            frame,
            shading,
            outputs: &[Output::Radiance],
            lighting: true,
            depth: 0,
            max_bounces: bounces,
            level,
            coats: &[],
            mirror_views,
            gather,
            graph,
            stop,
            exact: 0,
            camera: false,
            direct,
            quarters,
        }
    }

    /// Shades the confined bundles `confined` of the frame into `sink`: each is cut into
    /// pieces ([`Shader::confined`], `colour(k)` the `k`-th one's colour for the `bundles`
    /// AOV, recorded as `parent #k` in the bundle graph), then the pieces are shaded in
    /// groups ([`Shader::shade_batch`]). `false` if the stop signal came first.
    pub(crate) fn shade(
        &self,
        confined: &[Confined],
        colour: &dyn Fn(usize) -> DVec3,
        parent: Option<&str>,
        sink: &mut dyn Sink,
        stats: &mut LightStats,
    ) -> bool {
        let mut batch = Vec::new();
        for (k, c) in confined.iter().enumerate() {
            if (self.stop)() {
                return false;
            }
            let id = parent.map(|t| format!("{t} #{k}"));
            self.record(id.as_deref(), parent, c);
            self.confined(c, colour(k), sink, stats, &mut batch, id.as_deref());
        }
        self.shade_batch(&mut batch, sink, stats);
        true
    }

    /// Adds the bundle's contribution to the tile's `values` (one vector per output).
    /// `group`: the area bundles of a region holding this bundle's (several confined
    /// bundles of one tile on one triangle share them), restricted here instead of querying
    /// the BSP tree again.
    #[allow(clippy::too_many_arguments)]
    fn confined(
        &self,
        c: &Confined,
        colour: DVec3,
        sink: &mut dyn Sink,
        stats: &mut LightStats,
        batch: &mut Vec<Piece>,
        node: Option<&str>,
    ) {
        if let Target::Triangle(t) = c.target {
            let tri = &self.scene.triangles[t as usize];
            let material = &self.scene.materials[tri.material];
            let mid = crate::window::centroid(&c.window.verts);
            let wo = -self.frame.direction(mid);
            let facing = material.oriented_normals(tri.ng, tri.ng, wo);
            // A mirror, a smooth conductor or a plastic's coat reflects by its Fresnel term per
            // piece; what comes through a coat is shaded below.
            if let (Some((specular, fresnel)), Some((normal, _))) = (material.bsdf.coat(), facing) {
                let coat = Coat {
                    frame: *self.frame,
                    normal,
                    fresnel,
                    specular,
                    textured: material.textures.any().then_some((tri, material)),
                };
                self.mirror(c, t, coat, colour, sink, stats, node);
            }
        }
        let (w, h) = (self.frame.sensor.width, self.frame.sensor.height);
        let reflected = self.depth > 0;
        // The unlit AOVs at the centroid of film polygon `part`; a textured albedo is the
        // texture's average over it ([`crate::texturing`]).
        let unlit_value = |o: Output, part: &[DVec2]| match (o, c.target) {
            (Output::Aov(Aov::Albedo), Target::Triangle(t))
                if self.scene.materials[self.scene.triangles[t as usize].material]
                    .textures
                    .any() =>
            {
                let tri = &self.scene.triangles[t as usize];
                let material = &self.scene.materials[tri.material];
                let values = crate::texturing::values_on(self.frame, &material.textures, tri, part);
                material.bsdf.with_values(&values).albedo()
            }
            (Output::Aov(a), _) => {
                unlit(self.scene, self.frame, c.target, centroid(part), a, colour)
            }
            (Output::Radiance, _) => DVec3::ZERO,
        };
        // Every pixel piece gets `radiance` and the unlit AOVs at its centroid (the lit AOVs
        // are black): a light seen directly, or a surface that receives no light here.
        let flat = |radiance: DVec3, seen: Seen, sink: &mut dyn Sink| {
            for_each_cell(&c.window.verts, w, h, |x, y, part| {
                let area = signed_area(part).abs();
                if area <= 0.0 {
                    return;
                }
                for (k, &o) in self.outputs.iter().enumerate() {
                    let v = if o == Output::Radiance {
                        radiance
                    } else {
                        unlit_value(o, part)
                    };
                    self.add_value(sink, (x, y, k), part, area, v * area, seen);
                }
            });
        };
        // An emitting triangle seen from its front adds its radiance (seen directly or in
        // mirrors: light bundles never carry it there).
        if let Target::Triangle(t) = c.target {
            let radiance = self.scene.emission_towards(t, self.frame.lens.apex);
            if self.lighting && self.sees_lights() && radiance != DVec3::ZERO {
                for_each_cell(&c.window.verts, w, h, |x, y, part| {
                    let area = signed_area(part).abs();
                    if area <= 0.0 {
                        return;
                    }
                    for (k, &o) in self.outputs.iter().enumerate() {
                        if o == Output::Radiance {
                            let v = radiance * area;
                            self.add_value(sink, (x, y, k), part, area, v, Seen::Emission);
                        }
                    }
                });
            }
        }
        let tri_id = match c.target {
            Target::Triangle(t) if self.lighting => t,
            Target::Light(l) => {
                let radiance = if self.sees_lights() {
                    self.scene.lights[l as usize].radiance
                } else {
                    DVec3::ZERO
                };
                return flat(radiance, Seen::Light(l), sink);
            }
            Target::Triangle(t) => return flat(DVec3::ZERO, Seen::Triangle(t), sink),
        };
        let scene = self.scene;
        let tri = &scene.triangles[tri_id as usize];
        let material = &scene.materials[tri.material];
        let mid = crate::window::centroid(&c.window.verts);
        // The side the camera sees; a one-sided surface seen from behind reflects nothing.
        let facing = material.oriented_normals(tri.ng, tri.ng, -self.frame.direction(mid));
        // Seen after as many reflections as a path may make, a surface adds no light; a
        // gather sees a mirror only through its reflected bundle.
        if (reflected || !self.camera)
            && (self.depth >= self.max_bounces || material.bsdf.is_dirac())
        {
            return;
        }
        let Some((ng, _)) = facing else {
            return flat(DVec3::ZERO, Seen::Behind(tri_id), sink);
        };
        // The unlit AOVs are exact per pixel piece; the lit outputs are shaded per pixel and
        // surface ([`Shader::shade_batch`]).
        let n = self.shading.quality.shading_grid;
        let scale = f64::from(n);
        let scaled: Vec<DVec2> = c.window.verts.iter().map(|&p| p * scale).collect();
        // The hard shadows of lights without extent, cut exactly ([`crate::hard_shadow`]).
        let exact = self.exact;
        let shadows = if exact == 0 {
            Vec::new()
        } else {
            self.frame
                .region_on(tri, &c.window.verts)
                .map(|r| crate::hard_shadow::shadows(scene, self.frame, tri_id, &r, exact))
                .unwrap_or_default()
        };
        for_each_cell(&scaled, w * n, h * n, |sx, sy, part| {
            let part: Vec<DVec2> = part.iter().map(|&q| q / scale).collect();
            let area = signed_area(&part).abs();
            // Slivers (rounding along an edge) are not shaded: their centroid may round to the
            // far side of the edge, and they cover nothing visible.
            if area < SLIVER_PIXELS {
                return;
            }
            let (x, y) = (sx / n, sy / n);
            for (k, &o) in self.outputs.iter().enumerate() {
                if !o.needs_light() {
                    let v = unlit_value(o, &part) * area;
                    self.add_value(sink, (x, y, k), &part, area, v, Seen::Triangle(tri_id));
                }
            }
            let parts = if shadows.is_empty() {
                vec![(part, 0)]
            } else {
                crate::hard_shadow::split_part(&part, &shadows, SLIVER_PIXELS)
            };
            let cut = parts.len() > 1;
            for (k, (part, hidden)) in parts.into_iter().enumerate() {
                let area = signed_area(&part).abs();
                if area < SLIVER_PIXELS {
                    continue;
                }
                let centre = centroid(&part);
                let ns = self.frame.on_plane(tri, centre).map_or(ng, |x| {
                    let n = tri.shading_normal(tri.barycentric(x));
                    if ng == tri.ng {
                        n
                    } else {
                        -n
                    }
                });
                batch.push(Piece {
                    cell: (sy, sx),
                    surface: scene.connectivity.surface[tri_id as usize],
                    triangle: tri_id,
                    ng,
                    ns,
                    part,
                    area,
                    node: node.map(str::to_owned),
                    hidden,
                    cut: if cut { k as u32 + 1 } else { 0 },
                });
            }
        });
    }

    /// Shades the lit pixel pieces of `batch` (in the order they were made) and adds them to
    /// the tile's `values`.
    ///
    /// The pieces of one shading cell (a pixel, or a cell of the finer shading grid) that lie
    /// on one smooth or flat surface ([`crate::connectivity`]) and touch through shared edges
    /// or one triangle form a **group** ([`split_group`] says where they may not), and a
    /// group is shaded once: the shading points (the centroid of the pieces' union, and
    /// those of adaptive refinement over the pieces: [`Region`]) are placed on the piece each
    /// falls in, and a diffuse group is shaded with its pieces' mean normal. Area bundles are found
    /// per block of [`BLOCK`] × [`BLOCK`] cells and surface, for the union of its pieces, with
    /// their occluders prepared once for all of the block's points ([`SharedEdges`]). On a
    /// dense mesh, with many triangles to a pixel, this shades each pixel of a surface as if
    /// it were one triangle; a flat face cut into many triangles is shaded as the face.
    fn shade_batch(&self, batch: &mut [Piece], sink: &mut dyn Sink, stats: &mut LightStats) {
        if batch.is_empty() {
            return;
        }
        let scene = self.scene;
        let eye = self.frame.lens.apex;
        let region_of = |p: &Piece| {
            let tri = &scene.triangles[p.triangle as usize];
            self.frame
                .region_on(tri, &p.part)
                .unwrap_or_else(|| tri.v.to_vec())
        };
        // The area bundles of each block of BLOCK × BLOCK shading cells and surface, from
        // the union of its pieces' regions, with their occluders prepared for every point of
        // that region ([`SharedEdges`]); the groups of the block use them.
        let t0 = Instant::now();
        let block_of = |p: &Piece| (p.cell.0 / BLOCK, p.cell.1 / BLOCK, p.surface);
        let mut members: std::collections::BTreeMap<(u32, u32, u32), Vec<usize>> =
            Default::default();
        for (i, p) in batch.iter().enumerate() {
            members.entry(block_of(p)).or_default().push(i);
        }
        let blocks: std::collections::BTreeMap<(u32, u32, u32), Block> = members
            .into_iter()
            .map(|(key, idx)| {
                let region: Vec<DVec3> = idx.iter().flat_map(|&i| region_of(&batch[i])).collect();
                let first = &batch[idx[0]];
                let one_triangle = idx.iter().all(|&i| batch[i].triangle == first.triangle);
                // A surface (one material) whose direct light is cached needs none.
                let cached = self.direct.is_some()
                    && matches!(
                        scene.materials[scene.triangles[first.triangle as usize].material].bsdf,
                        scene::Bsdf::Diffuse { .. }
                    );
                let bundles: Vec<AreaBundle> = if cached {
                    Vec::new()
                } else if one_triangle {
                    (0..scene.lights.len() as u32)
                        .map(|l| area_bundle(scene, first.triangle, &region, eye, l))
                        .collect()
                } else {
                    let sources: Vec<(u32, DVec3)> = idx
                        .iter()
                        .map(|&i| (batch[i].triangle, batch[i].ng))
                        .collect();
                    (0..scene.lights.len() as u32)
                        .map(|l| area_bundle_of_surface(scene, &sources, &region, l))
                        .collect()
                };
                for b in &bundles {
                    stats.count(b);
                }
                let shared = SharedEdges::for_region(scene, &bundles, &region);
                (key, Block { bundles, shared })
            })
            .collect();
        stats.area_seconds += t0.elapsed().as_secs_f64();
        // Stable: pieces of a cell and surface keep the order they were made in. Pieces hidden
        // from different lights without extent are shaded apart.
        // The parts of a piece cut along hard shadows are shaded each at its own centroid.
        let key_of = |p: &Piece| {
            (
                p.cell,
                p.surface,
                p.hidden,
                p.cut,
                if p.cut > 0 { p.triangle } else { 0 },
            )
        };
        batch.sort_by_key(key_of);
        // The values at the cells' corners, shared by the cells around them
        // ([`Shader::corner_rule`]).
        let mut corners = Corners::new();
        let cell_side = 1.0 / f64::from(self.shading.quality.shading_grid);
        let cell_area = cell_side * cell_side;
        // Whole cells on one untextured triangle, by cell: the piece.
        let whole = |p: &Piece| {
            p.cut == 0
                && p.area >= cell_area * (1.0 - 1e-9)
                && !scene.materials[scene.triangles[p.triangle as usize].material]
                    .textures
                    .any()
        };
        let runs: Vec<(usize, usize)> = {
            let (mut out, mut start) = (Vec::new(), 0);
            while start < batch.len() {
                let key = key_of(&batch[start]);
                let end = start
                    + batch[start..]
                        .iter()
                        .take_while(|p| key_of(p) == key)
                        .count();
                out.push((start, end));
                start = end;
            }
            out
        };
        // Coarse cells first (`Shader::coarse_cell`): the pieces they shade are done.
        let mut done = vec![false; batch.len()];
        if self.camera && self.shading.quality.max_refine > 0 {
            let cells: std::collections::HashMap<(u32, u32), usize> = runs
                .iter()
                .filter(|&&(a, b)| b - a == 1 && whole(&batch[a]))
                .map(|&(a, _)| (batch[a].cell, a))
                .collect();
            let origins: std::collections::BTreeSet<(u32, u32)> = cells
                .keys()
                .map(|&(r, c)| (r / COARSE * COARSE, c / COARSE * COARSE))
                .collect();
            for (r0, c0) in origins {
                if (self.stop)() {
                    return;
                }
                let Some(idx) = (0..COARSE * COARSE)
                    .map(|k| cells.get(&(r0 + k / COARSE, c0 + k % COARSE)).copied())
                    .collect::<Option<Vec<usize>>>()
                else {
                    continue;
                };
                let first = &batch[idx[0]];
                if !idx.iter().all(|&i| {
                    let p = &batch[i];
                    p.triangle == first.triangle
                        && p.hidden == first.hidden
                        && p.ng == first.ng
                        && block_of(p) == block_of(first)
                }) {
                    continue;
                }
                let block = &blocks[&block_of(first)];
                let means = self.coarse_cell(first, (r0, c0), block, &mut corners, stats);
                for (&i, lit) in idx.iter().zip(means) {
                    let Some(lit) = lit else {
                        continue;
                    };
                    done[i] = true;
                    stats.pieces += 1;
                    stats.groups += 1;
                    self.add_lit(sink, &batch[i], &lit);
                }
            }
        }
        for (start, end) in runs {
            if end - start == 1 && done[start] {
                continue;
            }
            let run = &batch[start..end];
            let sides: Vec<u64> = run
                .iter()
                .map(|p| light_sides(scene, &scene.triangles[p.triangle as usize], p.ng))
                .collect();
            let mut groups = Vec::new();
            for g in touching_groups(&scene.connectivity, run) {
                split_group(run, &sides, g, &mut groups);
            }
            if !self.camera {
                spread(run, &mut groups, GATHER_POINTS);
            }
            for group in groups {
                if (self.stop)() {
                    return;
                }
                let pieces: Vec<&Piece> = group.iter().map(|&i| &run[i]).collect();
                let first = pieces[0];
                let block = &blocks[&block_of(first)];
                stats.pieces += pieces.len() as u64;
                stats.groups += 1;
                // The block's bundles, restricted to the group's region where that may leave
                // out candidates (few enough to test).
                let t0 = Instant::now();
                let bundles = restrict_all(scene, &block.bundles, || {
                    Some(pieces.iter().flat_map(|p| region_of(p)).collect())
                });
                stats.area_seconds += t0.elapsed().as_secs_f64();
                let shared = &block.shared;
                let parts: Vec<GroupPiece> = pieces
                    .iter()
                    .map(|p| GroupPiece {
                        triangle: p.triangle,
                        ng: p.ng,
                        part: &p.part,
                    })
                    .collect();
                let group = (pieces.len() > 1).then_some(&parts[..]);
                let surface = self.surface_of(first, group, shared);
                // A group is integrated over its pieces (their union), bounded by their hull.
                let mut region = if pieces.len() == 1 {
                    Region::whole(first.part.clone())
                } else {
                    Region::of_parts(
                        pieces
                            .iter()
                            .map(|p| Part {
                                triangle: p.triangle,
                                ng: p.ng,
                                poly: p.part.clone(),
                            })
                            .collect(),
                    )
                };
                if !self.camera {
                    // A gather's group is shaded at its hull's centroid (it is not refined):
                    // at the union's, Cornell's mean at three bounces moved from −0.12% to
                    // −0.23% of the path tracer's (measured, not explained).
                    region.centroid = centroid(&region.bound);
                }
                // The bundles are those of the pieces' region already.
                // Refinement compares the light's stable margin with the piece's size.
                let refines = self.shading.quality.max_refine > 0;
                // A gather's group on a surface whose direct light is cached (a lookup, not
                // light bundles) is shaded at its quarters' centroids.
                if self.quarters
                    && self.direct.is_some()
                    && matches!(surface.bsdf, scene::Bsdf::Diffuse { .. })
                {
                    let lit = self.quartered(&surface, region, &bundles, stats);
                    for p in &pieces {
                        self.add_lit(sink, p, &lit);
                    }
                    continue;
                }
                let v0 = self.eval(&surface, &region, refines, &bundles, stats);
                // A whole cell on one untextured triangle may take the corner rule.
                let whole_cell = self.camera && refines && pieces.len() == 1 && whole(first);
                let lit = whole_cell
                    .then(|| {
                        self.corner_rule(
                            &surface,
                            &region,
                            &v0,
                            &bundles,
                            first,
                            &mut corners,
                            stats,
                        )
                    })
                    .flatten()
                    .unwrap_or_else(|| {
                        let max = self.shading.quality.max_refine;
                        let skipped = region.levels_skipped(cell_side, max);
                        self.refine(&surface, &region, v0, &bundles, (0, skipped), stats)
                            * (1.0 / region.area)
                    });
                for p in &pieces {
                    self.add_lit(sink, p, &lit);
                }
            }
        }
    }

    /// The mean of the lit outputs over `region` from the centroids of its quarters (along
    /// its bounding box's midlines; the region itself where it has none), each weighing its
    /// area: a gather's cell seeing a surface whose direct light is cached, where a centroid's
    /// value alone errs by how the light curves over the cell (the centroid alone, on the
    /// Cornell box at two bounces: 7.9e-3 RMSE against Mitsuba instead of 3.4e-3, in 0.8× the
    /// time).
    fn quartered(
        &self,
        s: &Surface,
        region: Region,
        bundles: &[AreaBundle],
        stats: &mut LightStats,
    ) -> Lit {
        let mut quarters = region.quarters();
        if quarters.is_empty() {
            quarters.push(region);
        }
        let (mut sum, mut area) = (Lit::default(), 0.0);
        for q in &quarters {
            sum = sum + self.eval(s, q, false, bundles, stats) * q.area;
            area += q.area;
        }
        sum * (1.0 / area)
    }

    /// The surface a group whose first piece is `first` is shaded on (`group`: its pieces,
    /// when several), with the block's prepared occluders `shared`.
    fn surface_of<'s>(
        &'s self,
        first: &'s Piece,
        group: Option<&'s [GroupPiece<'s>]>,
        shared: &'s [SharedEdges],
    ) -> Surface<'s> {
        let tri = &self.scene.triangles[first.triangle as usize];
        Surface {
            node: first.node.as_deref(),
            id: first.triangle,
            tri,
            ng: first.ng,
            bsdf: &self.scene.materials[tri.material].bsdf,
            group,
            shared: Some(shared),
            hidden: Some((self.exact, first.hidden)),
        }
    }

    /// Adds the lit outputs `lit` (means over the piece) of pixel piece `p` to its cell.
    fn add_lit(&self, sink: &mut dyn Sink, p: &Piece, lit: &Lit) {
        let n = self.shading.quality.shading_grid;
        let (x, y) = (p.cell.1 / n, p.cell.0 / n);
        for (k, &o) in self.outputs.iter().enumerate() {
            let v = match o {
                Output::Radiance => lit.radiance,
                Output::Aov(Aov::Shadow) => lit.shadow,
                Output::Aov(Aov::Lit) => lit.class,
                Output::Aov(_) => continue,
            };
            let seen = Seen::Triangle(p.triangle);
            self.add_value(sink, (x, y, k), &p.part, p.area, v * p.area, seen);
        }
    }

    /// Adds `v` (the value integrated over film polygon `part` of area `area`, seeing
    /// `seen`) to output `k` of cell `(x, y)` of `sink`. Seen in a mirror, only the radiance
    /// adds (the AOVs are the mirror's own), times the mirrors' reflectance.
    fn add_value(
        &self,
        sink: &mut dyn Sink,
        (x, y, k): (u32, u32, usize),
        part: &[DVec2],
        area: f64,
        v: DVec3,
        seen: Seen,
    ) {
        let radiance = self.outputs[k] == Output::Radiance;
        if self.depth > 0 && !radiance {
            return;
        }
        let v = if radiance {
            let p = centroid(part);
            self.coats.iter().fold(v, |v, coat| v * coat.weight(p))
        } else {
            v
        };
        sink.add(
            SinkPiece {
                x,
                y,
                output: k,
                part,
                area,
            },
            v,
            seen,
            self.depth,
        );
    }

    /// Whether lights (and emitting triangles) seen add their radiance: for the camera, and
    /// for a gather only in its mirrors (the light bundles count what it sees directly).
    fn sees_lights(&self) -> bool {
        self.camera || self.depth > 0
    }

    /// The reflected bundle of confined bundle `c` on mirror triangle `tri_id` (thesis §2.6):
    /// from the mirrored apex through the same window, subdivided front to back on the
    /// mirror's reflecting side, each confined piece shaded in the mirrored frame and added,
    /// times the `coat`'s reflectance at the piece, to the same pixels. Up to `max_bounces`
    /// reflections in all.
    #[allow(clippy::too_many_arguments)]
    fn mirror(
        &self,
        c: &Confined,
        tri_id: u32,
        coat: Coat<'a>,
        colour: DVec3,
        sink: &mut dyn Sink,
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
        let slot = self.mirror_views.slot.get(&tri_id).filter(|_| self.camera);
        let view = match (self.depth, slot) {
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
        let coats: Vec<Coat<'a>> = self.coats.iter().copied().chain([coat]).collect();
        let child = Shader {
            frame: &frame,
            depth: self.depth + 1,
            coats: &coats,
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
        child.shade(&result.confined, &|_| colour, id.as_deref(), sink, stats);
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
    /// A group's shading points may be moved onto its pieces ([`locate`]), out of `poly`:
    /// its bundles are kept whole.
    /// Bundles that restricting would not change are lent, not copied; a group's shading
    /// points may be moved onto its pieces ([`locate`]), out of `poly`: its bundles are kept
    /// whole.
    fn restrict<'b>(
        &self,
        s: &Surface,
        bundles: &'b [AreaBundle],
        poly: &[DVec2],
    ) -> std::borrow::Cow<'b, [AreaBundle]> {
        if s.group.is_some() {
            return std::borrow::Cow::Borrowed(bundles);
        }
        restrict_all(self.scene, bundles, || self.on_surface(s, poly))
    }

    /// The part of the surface seen through film polygon `poly`, as the size and points of a
    /// [`crate::light_bundle::Piece`]: its corners on the surface's plane (the size is
    /// measured there, as [`Shader::variation`] measures it) and, for a group, on each of its
    /// pieces' planes too (the hull must hold every point the group's pieces put there).
    /// `None` if it is not seen.
    fn piece_points(&self, s: &Surface, poly: &[DVec2]) -> Option<(f64, Vec<DVec3>)> {
        let mut points = self.on_surface(s, poly)?;
        let size = diameter(&points);
        if let Some(g) = s.group {
            let mut seen: Vec<u32> = vec![s.id];
            for gp in g {
                if seen.contains(&gp.triangle) {
                    continue;
                }
                seen.push(gp.triangle);
                let tri = &self.scene.triangles[gp.triangle as usize];
                points.extend(self.frame.region_on(tri, poly)?);
            }
        }
        Some((size, points))
    }

    /// The lit outputs at the shading point seen through the centroid of `region`;
    /// `refines`: whether its light's stable margin will be compared with the piece's size
    /// ([`crate::light_bundle::trace_shared`]).
    fn eval(
        &self,
        s: &Surface,
        region: &Region,
        refines: bool,
        bundles: &[AreaBundle],
        stats: &mut LightStats,
    ) -> Lit {
        let (poly, p) = (&region.bound[..], region.centroid);
        let values = self.texture_values(s, poly);
        let bsdf = s.bsdf.with_values(&values);
        let bounds = refines.then(|| self.piece_points(s, poly)).flatten();
        let piece = bounds
            .as_ref()
            .map(|(size, points)| crate::light_bundle::Piece {
                size: *size,
                region: points,
            });
        let located;
        let (s, p) = match s.group {
            Some(g) => {
                let (gp, p) = locate(g, p);
                located = Surface {
                    id: gp.triangle,
                    tri: &self.scene.triangles[gp.triangle as usize],
                    ng: gp.ng,
                    group: None,
                    ..*s
                };
                (&located, p)
            }
            None => (s, p),
        };
        let Some(x) = self.frame.on_plane(s.tri, p) else {
            return Lit::default();
        };
        let ns = s.tri.shading_normal(s.tri.barycentric(x));
        let ns = if s.ng == s.tri.ng { ns } else { -ns };
        // A diffuse group is shaded with its pieces' mean normal (over the region's area,
        // not of unit length): the cosine integral over a light's visible window is linear in
        // the normal, so this is the region's mean exactly where the window is the same from
        // each of its points — on a scan, neighbouring triangles' normals differ by several
        // degrees, and one of them at the centroid was off by up to 12% (docs/design.md).
        let mean = match s.bsdf {
            scene::Bsdf::Diffuse { .. } => self.mean_normal(region),
            _ => None,
        };
        let (ns, scale) = mean.map_or((ns, 1.0), |n| (n.normalize(), n.length()));
        let wo = (self.frame.lens.apex - x).normalize();
        let cached = match (self.direct, &*bsdf) {
            (Some(cache), scene::Bsdf::Diffuse { reflectance }) if self.lighting => {
                Some(*reflectance * cache.white_radiance(s.id, s.ng, x))
            }
            _ => None,
        };
        let mut r = if let Some(radiance) = cached {
            PointShade {
                radiance,
                fractions: [0.0; 3],
                class: LitClass::Lit,
                edges_tested: 0,
                stable: f64::INFINITY,
                penumbra: f64::INFINITY,
                horizon: false,
            }
        } else {
            self.shading.shade_point_shared(
                x,
                Some(s.id),
                s.ng,
                ns,
                wo,
                &bsdf,
                bundles,
                s.shared,
                piece,
                s.hidden,
            )
        };
        if cached.is_none() {
            r.radiance *= scale;
        }
        // Light reflected before: `max_bounces − depth − 1` reflections may precede this one.
        let before = self.max_bounces.saturating_sub(self.depth + 1);
        let indirect = if before >= 1 && self.outputs.contains(&Output::Radiance) {
            let p = SurfacePoint {
                triangle: s.id,
                x,
                ng: s.ng,
                ns,
                wo,
                bsdf: &bsdf,
            };
            self.gather.indirect(
                &p,
                before,
                self.camera && self.depth == 0,
                self.level,
                s.node,
            )
        } else {
            DVec3::ZERO
        };
        stats.shading_points += 1;
        stats.edges_tested_total += r.edges_tested;
        stats.edges_tested_max = stats.edges_tested_max.max(r.edges_tested);
        // The scale the refinement's tolerance is relative to: the light the point would
        // receive unshadowed (near an umbra, its radiance tends to zero).
        let visible = r.fractions.iter().copied().fold(0.0, f64::max);
        let direct = r.radiance.max_element();
        let unshadowed = if self.scene.lights.len() <= 3 && visible > 0.0 {
            direct / visible
        } else {
            direct
        };
        Lit {
            radiance: r.radiance + indirect,
            unshadowed: unshadowed + indirect.max_element(),
            shadow: shadow_colour(r.fractions, self.scene.lights.len()),
            class: lit_colour(r.class),
            stable: r.stable,
            penumbra: r.penumbra,
            horizon: r.horizon,
        }
    }

    /// The area-weighted mean of the shading normals of a group's region, on the side the
    /// camera sees, each part's taken at its centroid (not of unit length); `None` for one
    /// piece (its own normal is used).
    fn mean_normal(&self, region: &Region) -> Option<DVec3> {
        if region.parts.is_empty() || region.area <= 0.0 {
            return None;
        }
        let mut sum = DVec3::ZERO;
        for part in &region.parts {
            let tri = &self.scene.triangles[part.triangle as usize];
            let Some(x) = self.frame.on_plane(tri, centroid(&part.poly)) else {
                continue;
            };
            let n = tri.shading_normal(tri.barycentric(x));
            let n = if part.ng == tri.ng { n } else { -n };
            sum += n * signed_area(&part.poly).abs();
        }
        (sum != DVec3::ZERO).then(|| sum / region.area)
    }

    /// The surface's textured parameters averaged over film polygon `poly` (over the part of
    /// each of a group's pieces inside it: [`crate::texturing`]); none if it is not textured.
    fn texture_values(&self, s: &Surface, poly: &[DVec2]) -> TextureValues {
        let textures = &self.scene.materials[s.tri.material].textures;
        if !textures.any() {
            return TextureValues::default();
        }
        let scene = self.scene;
        let Some(g) = s.group else {
            return crate::texturing::values_on(self.frame, textures, s.tri, poly);
        };
        let parts: Vec<(u32, Vec<DVec2>)> = g
            .iter()
            .map(|gp| (gp.triangle, crate::texturing::intersect(gp.part, poly)))
            .collect();
        crate::texturing::values_over(
            self.frame,
            textures,
            &mut parts
                .iter()
                .map(|(t, q)| (&scene.triangles[*t as usize], q.as_slice())),
        )
        .or_else(|| crate::texturing::values_at(self.frame, textures, s.tri, centroid(poly)))
        .unwrap_or_default()
    }

    /// How the light received over film polygon `poly`, whose centroid's value is `v0`, may
    /// vary within it. Where the view crosses the shading normals' horizon inside it
    /// ([`Shader::view_horizon_crosses`], tested only where the light alone is no edge), the
    /// reflected light jumps there: an edge.
    fn variation(
        &self,
        s: &Surface,
        bundles: &[AreaBundle],
        poly: &[DVec2],
        v0: &Lit,
    ) -> Variation {
        match self.light_variation(s, bundles, poly, v0) {
            Variation::Edge => Variation::Edge,
            _ if self.view_horizon_crosses(s, poly) => Variation::Edge,
            v => v,
        }
    }

    /// How the light arriving over film polygon `poly` (its value `v0` at the centroid) may
    /// vary within it.
    fn light_variation(
        &self,
        s: &Surface,
        bundles: &[AreaBundle],
        poly: &[DVec2],
        v0: &Lit,
    ) -> Variation {
        let Some(region) = self.on_surface(s, poly) else {
            return Variation::Smooth;
        };
        let size = diameter(&region);
        if bundles.iter().any(|b| b.class == AreaClass::Penumbra) {
            if v0.stable > 0.0 && size >= v0.stable {
                // Wholly lit (or hidden) at the centroid, but an occluder may begin to hide
                // (or show) a light within the piece: values at a few points cannot tell.
                return Variation::Edge;
            }
            if v0.stable == 0.0 {
                // A penumbra narrower than the piece (a contact shadow) is an edge to the
                // quadrature: a few points that agree may all miss it.
                return if size > PENUMBRA_SPAN * v0.penumbra {
                    Variation::Edge
                } else {
                    Variation::Curved
                };
            }
        }
        if v0.horizon {
            // The surface's own horizon (or its shading normal's) cuts the light: the part of
            // it above the horizon varies across the piece faster than the distance says.
            return Variation::Curved;
        }
        let near = bundles
            .iter()
            .filter(|b| b.class != AreaClass::Empty)
            .any(|b| {
                let l = &self.scene.lights[b.light as usize];
                let gap = l.distance(region[0]) - size;
                gap <= 0.0 || size > NEAR_LIGHT * gap
            });
        if near {
            Variation::Curved
        } else {
            Variation::Smooth
        }
    }

    /// Whether the shading normals over the surface seen through `poly` face the eye at some
    /// of its points and away from it at others (tested at the corners of each of its pieces):
    /// a BSDF is zero where the direction to the viewer lies below the shading normal's
    /// horizon, so at a smooth mesh's silhouette the integrand jumps inside the piece, and a
    /// group's mean normal at one point cannot stand for it.
    fn view_horizon_crosses(&self, s: &Surface, poly: &[DVec2]) -> bool {
        let eye = self.frame.lens.apex;
        let (mut front, mut back) = (false, false);
        let mut visit = |tri: &scene::flat::Triangle, ng: DVec3, part: &[DVec2]| {
            if tri.n.is_none() {
                front = true;
                return;
            }
            for &p in part {
                let Some(x) = self.frame.on_plane(tri, p) else {
                    continue;
                };
                let n = tri.shading_normal(tri.barycentric(x));
                let n = if ng == tri.ng { n } else { -n };
                if n.dot(eye - x) > 0.0 {
                    front = true;
                } else {
                    back = true;
                }
            }
        };
        match s.group {
            Some(g) => {
                for gp in g {
                    let part = crate::texturing::intersect(gp.part, poly);
                    if part.len() >= 3 {
                        visit(&self.scene.triangles[gp.triangle as usize], gp.ng, &part);
                    }
                }
            }
            None => visit(s.tri, s.ng, poly),
        }
        front && back
    }

    /// The lit outputs at corner `(column, row)` of the shading grid on surface `s`'s
    /// triangle, hidden from the lights `hidden` (`at`), from `corners` or shaded there and
    /// kept. `bound` (a polygon holding it) is the textures' domain only: the point is shaded
    /// without a piece's hull, so its stable margin holds for any cell that shares it.
    fn lattice_value(
        &self,
        s: &Surface,
        (hidden, column, row): (u64, u32, u32),
        bound: &[DVec2],
        bundles: &[AreaBundle],
        corners: &mut Corners,
        stats: &mut LightStats,
    ) -> Lit {
        let key = (s.id, hidden, column, row);
        if let Some(v) = corners.get(&key) {
            return *v;
        }
        let n = f64::from(self.shading.quality.shading_grid);
        let at = Region {
            centroid: DVec2::new(f64::from(column), f64::from(row)) / n,
            bound: bound.to_vec(),
            parts: Vec::new(),
            area: signed_area(bound).abs(),
        };
        let v = self.eval(s, &at, false, bundles, stats);
        corners.insert(key, v);
        v
    }

    /// The means of the lit outputs over the [`COARSE`] × [`COARSE`] whole cells from cell
    /// `(r0, c0)` (row, column), all on `first`'s triangle, seen from one side and hidden from
    /// the same lights, in one `block`, row by row: each from [`Shader::quadratic_cell`] over
    /// the whole coarse cell, or where that is refused, over the quarter of it that holds the
    /// cell (a lattice of half the spacing, whose nodes are the cells' own corners); `None`
    /// for the cells of a quarter refused too, which are shaded cell by cell.
    fn coarse_cell(
        &self,
        first: &Piece,
        (r0, c0): (u32, u32),
        block: &Block,
        corners: &mut Corners,
        stats: &mut LightStats,
    ) -> Vec<Option<Lit>> {
        if let Some(means) = self.quadratic_cell(first, (r0, c0), COARSE, block, corners, stats) {
            return means.into_iter().map(Some).collect();
        }
        let half = COARSE / 2;
        let mut out = vec![None; (COARSE * COARSE) as usize];
        for (qr, qc) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let (r, c) = (r0 + qr * half, c0 + qc * half);
            let Some(means) = self.quadratic_cell(first, (r, c), half, block, corners, stats)
            else {
                continue;
            };
            for (k, lit) in means.into_iter().enumerate() {
                let (dr, dc) = (k as u32 / half, k as u32 % half);
                out[((qr * half + dr) * COARSE + qc * half + dc) as usize] = Some(lit);
            }
        }
        out
    }

    /// The means of the lit outputs over the `cells` × `cells` whole cells (`cells` even) from
    /// cell `(r0, c0)`, as `Shader::coarse_cell` asks, row by row — or `None`. The outputs
    /// are read at the 3 × 3 lattice of the block's corners, edge midpoints and centre
    /// (shared with the blocks around it and with the cells' corners, `corners`), and each
    /// cell's mean is the integral over it of their biquadratic interpolant (exact for
    /// quadratics). Refused where a lattice point lies in a penumbra narrower than twice the
    /// block, where one lies lit near a penumbra's start and none in a penumbra wider than
    /// that, or where a second difference along a row or a column of the lattice exceeds the
    /// tolerance refinement accepts ([`Lit::close_to`] of the midpoint and its neighbours'
    /// mean at half of it): there the light is not close to quadratic over the block
    /// (docs/design.md, "Coarse cells").
    fn quadratic_cell(
        &self,
        first: &Piece,
        (r0, c0): (u32, u32),
        cells: u32,
        block: &Block,
        corners: &mut Corners,
        stats: &mut LightStats,
    ) -> Option<Vec<Lit>> {
        let scene = self.scene;
        let tri = &scene.triangles[first.triangle as usize];
        let n = f64::from(self.shading.quality.shading_grid);
        let (x0, y0) = (f64::from(c0) / n, f64::from(r0) / n);
        let side = f64::from(cells) / n;
        let bound = vec![
            DVec2::new(x0, y0),
            DVec2::new(x0 + side, y0),
            DVec2::new(x0 + side, y0 + side),
            DVec2::new(x0, y0 + side),
        ];
        let t0 = Instant::now();
        let bundles = restrict_all(scene, &block.bundles, || self.frame.region_on(tri, &bound));
        stats.area_seconds += t0.elapsed().as_secs_f64();
        let surface = self.surface_of(first, None, &block.shared);
        let half = cells / 2;
        let (mut lit_edge, mut wide) = (false, false);
        let mut f = [[Lit::default(); 3]; 3];
        for (l, row) in f.iter_mut().enumerate() {
            for (k, value) in row.iter_mut().enumerate() {
                let (c, r) = (c0 + k as u32 * half, r0 + l as u32 * half);
                let at = (first.hidden, c, r);
                let v = self.lattice_value(&surface, at, &bound, &bundles, corners, stats);
                match self.variation(&surface, &bundles, &bound, &v) {
                    Variation::Edge if v.stable == 0.0 => return None,
                    Variation::Edge => lit_edge = true,
                    Variation::Curved if v.stable == 0.0 => wide = true,
                    _ => {}
                }
                *value = v;
            }
        }
        if lit_edge && !wide {
            return None;
        }
        let quadratic = |a: &Lit, b: &Lit, c: &Lit| ((*a + *c) * 0.5).close_to_within(b, 0.5);
        let rows = f.iter().all(|r| quadratic(&r[0], &r[1], &r[2]));
        let columns = (0..3).all(|k| quadratic(&f[0][k], &f[1][k], &f[2][k]));
        if !(rows && columns) {
            return None;
        }
        // The means of the quadratic Lagrange basis on the nodes 0, ½, 1 over each of the
        // cells' intervals [j/cells, (j+1)/cells].
        let antiderivatives = |u: f64| {
            [
                (2.0 / 3.0) * u * u * u - 1.5 * u * u + u,
                -(4.0 / 3.0) * u * u * u + 2.0 * u * u,
                (2.0 / 3.0) * u * u * u - 0.5 * u * u,
            ]
        };
        let steps = f64::from(cells);
        let weights: Vec<[f64; 3]> = (0..cells)
            .map(|j| {
                let (a, b) = (
                    antiderivatives(f64::from(j) / steps),
                    antiderivatives(f64::from(j + 1) / steps),
                );
                [0, 1, 2].map(|k| (b[k] - a[k]) * steps)
            })
            .collect();
        stats.coarse_cells += 1;
        Some(
            (0..cells * cells)
                .map(|cell| {
                    let (wr, wc) = (
                        &weights[(cell / cells) as usize],
                        &weights[(cell % cells) as usize],
                    );
                    let mut sum = Lit::default();
                    for (l, row) in f.iter().enumerate() {
                        for (k, v) in row.iter().enumerate() {
                            sum = sum + *v * (wr[l] * wc[k]);
                        }
                    }
                    sum
                })
                .collect(),
        )
    }

    /// The mean of the lit outputs over a whole shading cell (`region`, the only piece of its
    /// group: `piece`) whose light varies smoothly, by the cubature that weighs its centre
    /// (value `v0`) by 2/3 and the mean of its four corners by 1/3 — exact for cubic
    /// integrands, where the midpoint rule is exact only for linear ones. The corners lie on
    /// the piece's triangle (the cell is wholly on it) and are shared by the cells around
    /// them (`corners`), so a smooth penumbra costs about two shading points per cell
    /// instead of five (docs/design.md, "The corner rule"). `None` where it may not be
    /// used, and the cell is refined instead: where the light is neither
    /// [`Variation::Curved`] at the centre nor lit there near where a penumbra begins, where
    /// a corner lies in a penumbra narrower than twice the cell, where none of the five
    /// points shows a penumbra wider than that (a lit centre near a penumbra's start), or
    /// where the corners' mean differs from the centre by more than the curvature
    /// refinement accepts ([`Lit::close_to`] at four times its tolerance: the corners lie
    /// twice as far out as the quarters' centres).
    #[allow(clippy::too_many_arguments)]
    fn corner_rule(
        &self,
        s: &Surface,
        region: &Region,
        v0: &Lit,
        bundles: &[AreaBundle],
        piece: &Piece,
        corners: &mut Corners,
        stats: &mut LightStats,
    ) -> Option<Lit> {
        // Lit at the centre but near where an occluder begins to hide the light: the rule
        // holds if a corner lies in a penumbra wider than the cell.
        let centre = self.variation(s, bundles, &region.bound, v0);
        let lit_edge = centre == Variation::Edge && v0.stable > 0.0;
        if centre != Variation::Curved && !lit_edge {
            return None;
        }
        let mut wide = !lit_edge;
        let (row, col) = piece.cell;
        let mut mean = Lit::default();
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let at = (piece.hidden, col + dx, row + dy);
            let v = self.lattice_value(s, at, &region.bound, bundles, corners, stats);
            match self.variation(s, bundles, &region.bound, &v) {
                Variation::Edge if v.stable == 0.0 => {
                    return None;
                }
                Variation::Curved if v.stable == 0.0 => wide = true,
                _ => {}
            }
            mean = mean + v * 0.25;
        }
        if !wide {
            return None;
        }
        if !mean.close_to_within(v0, 4.0) {
            return None;
        }
        stats.corner_cells += 1;
        Some(*v0 * (2.0 / 3.0) + mean * (1.0 / 3.0))
    }

    /// The occluders of `s`'s prepared lists ([`SharedEdges`]) that may matter to the points
    /// of `region`, for each light ([`SharedEdges::narrowed_all`]).
    fn narrowed(
        &self,
        s: &Surface,
        region: &Region,
        bundles: &[AreaBundle],
    ) -> Option<Vec<SharedEdges>> {
        SharedEdges::narrowed_all(s.shared?, bundles, &self.scene.lights, s.ng, || {
            self.piece_points(s, &region.bound).map(|(_, p)| p)
        })
    }

    /// The integral (area-weighted sum) of the lit outputs over `region`, whose centroid's
    /// value is `v0`: adaptive quadrature, up to the quality's `max_refine` levels. A region
    /// is quartered along its bounding box's midlines where its light may vary
    /// ([`Variation`]). The quarters' sum is taken where none of them may hold a shadow's
    /// edge and, if the light is curved, where they agree with `v0` (to
    /// [`REFINE_TOLERANCE`]); otherwise each quarter is refined in turn. `depth`: the
    /// region's level; `skipped`: the levels of light refinement its size skips
    /// ([`Region::levels_skipped`]) — from level `max_refine − skipped` on, only the view's
    /// horizon refines it.
    fn refine(
        &self,
        s: &Surface,
        region: &Region,
        v0: Lit,
        bundles: &[AreaBundle],
        (depth, skipped): (u32, u32),
        stats: &mut LightStats,
    ) -> Lit {
        let area = region.area;
        let max = self.shading.quality.max_refine;
        if depth >= max {
            return v0 * area;
        }
        let light = depth + skipped < max;
        let vary = |b: &[AreaBundle], poly: &[DVec2], v: &Lit| {
            if light {
                self.variation(s, b, poly, v)
            } else if self.view_horizon_crosses(s, poly) {
                Variation::Edge
            } else {
                Variation::Smooth
            }
        };
        let variation = vary(bundles, &region.bound, &v0);
        if variation == Variation::Smooth {
            return v0 * area;
        }
        // The occluders that may matter to the region's points, once for all of them.
        let narrowed = (depth == 0)
            .then(|| self.narrowed(s, region, bundles))
            .flatten();
        let local;
        let s = match &narrowed {
            Some(shared) => {
                local = Surface {
                    shared: Some(&shared[..]),
                    ..*s
                };
                &local
            }
            None => s,
        };
        let mut parts = Vec::with_capacity(4);
        for q in region.quarters() {
            let b = self.restrict(s, bundles, &q.bound);
            let v = self.eval(s, &q, true, &b, stats);
            parts.push((q, v, b));
        }
        stats.refined += 1;
        let sum = parts
            .iter()
            .fold(Lit::default(), |acc, (q, v, _)| acc + *v * q.area);
        let settled = variation == Variation::Curved
            && (sum * (1.0 / area)).close_to(&v0)
            && parts
                .iter()
                .all(|(q, v, b)| vary(b, &q.bound, v) != Variation::Edge);
        if settled {
            return sum;
        }
        parts.iter().fold(Lit::default(), |acc, (q, v, b)| {
            acc + self.refine(s, q, *v, b, (depth + 1, skipped), stats)
        })
    }
}

/// A mirror reflection on the way from the eye (a mirror, a smooth conductor, a `plastic`'s
/// coat: [`scene::Bsdf::coat`]): the frame that saw it, its normal on the side seen, its Fresnel
/// term and specular factor, and its triangle and material where a texture gives the factor.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Coat<'a> {
    frame: Frame,
    normal: DVec3,
    fresnel: scene::material::Fresnel,
    specular: DVec3,
    textured: Option<(&'a crate::prepared::Triangle, &'a scene::Material)>,
}

impl Coat<'_> {
    /// What it reflects towards film point `p`: `specular · F(cos θ)`, with `θ` the
    /// angle between the coat's normal and the ray through `p` of the frame that saw it (the
    /// same on the mirrored side). Taken at each piece's centroid: within a pixel the angle
    /// varies little, and the Fresnel term slowly.
    /// A textured factor is read where the ray meets the surface.
    fn weight(&self, p: DVec2) -> DVec3 {
        let d = self.frame.direction(p).normalize();
        let specular = self
            .textured
            .and_then(|(tri, m)| {
                let values = crate::texturing::values_at(&self.frame, &m.textures, tri, p)?;
                m.bsdf.with_values(&values).coat()
            })
            .map_or(self.specular, |(s, _)| s);
        specular * self.fresnel.eval(d.dot(self.normal).abs())
    }
}

/// What a shading point stands for in the film: one pixel piece, or the pieces of a group
/// (their union, which their hull bounds; the hull may exceed the union by up to
/// [`GROUP_SLACK`], and its excess is not integrated over: it may hold another surface).
struct Region {
    /// A convex polygon holding the region (the piece itself, or the hull of the parts).
    bound: Vec<DVec2>,
    /// The group's pieces inside `bound` (empty for one piece: `bound` is the region).
    parts: Vec<Part>,
    /// The region's area.
    area: f64,
    /// Its centroid: where it is shaded.
    centroid: DVec2,
}

impl Region {
    /// One convex piece.
    fn whole(poly: Vec<DVec2>) -> Self {
        Self {
            area: signed_area(&poly).abs(),
            centroid: centroid(&poly),
            bound: poly,
            parts: Vec::new(),
        }
    }

    /// The union of `parts` (convex, disjoint, at least one), bounded by their hull.
    fn of_parts(parts: Vec<Part>) -> Self {
        let (mut area, mut moment) = (0.0, DVec2::ZERO);
        for p in &parts {
            let a = signed_area(&p.poly).abs();
            area += a;
            moment += centroid(&p.poly) * a;
        }
        let bound = crate::window::convex_hull(
            &parts
                .iter()
                .flat_map(|p| p.poly.iter().copied())
                .collect::<Vec<_>>(),
        );
        let centroid = if area > 0.0 {
            moment / area
        } else {
            centroid(&bound)
        };
        Self {
            bound,
            parts,
            area,
            centroid,
        }
    }

    /// The corners of the bounding box of `bound`.
    fn bounding_box(&self) -> (DVec2, DVec2) {
        self.bound[1..]
            .iter()
            .fold((self.bound[0], self.bound[0]), |(lo, hi), &p| {
                (lo.min(p), hi.max(p))
            })
    }

    /// The levels of light refinement a region skips (at most `max − 1`): how often a
    /// quarter of a shading cell's side (`cell`) halves and stays at least the longer side of
    /// the region's bounding box. A whole cell skips none; a group of a few of a dense mesh's
    /// tiny triangles, a quarter of the cell across or less, is refined for the light one
    /// level finer than a whole cell's finest pieces and no further. Refining every small
    /// group of a pixel as deep as a whole pixel made up to 1,450 shading points in one
    /// pixel of the nefertiti scan (docs/design.md, "Refinement follows the cell").
    fn levels_skipped(&self, cell: f64, max: u32) -> u32 {
        let (lo, hi) = self.bounding_box();
        let side = (hi - lo).max_element();
        let (mut skipped, mut quarter) = (0, 0.25 * cell);
        while skipped + 1 < max && side <= quarter {
            skipped += 1;
            quarter *= 0.5;
        }
        skipped
    }

    /// The region cut along the midlines of its bounding box: the quarters with area (at
    /// least [`SLIVER_PIXELS`]).
    fn quarters(&self) -> Vec<Region> {
        let (lo, hi) = self.bounding_box();
        let mid = (lo + hi) * 0.5;
        let cut = |poly: &[DVec2]| -> [Vec<DVec2>; 4] {
            let (left, right) = split_axis(poly, 0, mid.x);
            let (a, b) = split_axis(&left, 1, mid.y);
            let (c, d) = split_axis(&right, 1, mid.y);
            [a, b, c, d]
        };
        if self.parts.is_empty() {
            return cut(&self.bound)
                .into_iter()
                .filter(|q| q.len() >= 3)
                .map(Region::whole)
                .filter(|q| q.area >= SLIVER_PIXELS)
                .collect();
        }
        let mut quarters: [Vec<Part>; 4] = Default::default();
        for p in &self.parts {
            for (k, q) in cut(&p.poly).into_iter().enumerate() {
                if q.len() >= 3 {
                    quarters[k].push(Part { poly: q, ..*p });
                }
            }
        }
        quarters
            .into_iter()
            .filter(|parts| !parts.is_empty())
            .map(Region::of_parts)
            .filter(|q| q.area >= SLIVER_PIXELS)
            .collect()
    }
}

/// A group's piece inside a [`Region`]: its triangle, the triangle's normal on the side the
/// camera sees, and the film polygon.
struct Part {
    triangle: u32,
    ng: DVec3,
    poly: Vec<DVec2>,
}

/// The largest distance between two of `points`.
fn diameter(points: &[DVec3]) -> f64 {
    let mut size: f64 = 0.0;
    for (i, a) in points.iter().enumerate() {
        for b in &points[i + 1..] {
            size = size.max((*a - *b).length());
        }
    }
    size
}

/// Pieces of a shading cell on one surface are shaded together when the convex hull of their
/// union exceeds the union's area by at most this fraction (see `split_group`).
pub const GROUP_SLACK: f64 = 0.25;

/// How the light may vary over a pixel piece.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Variation {
    /// Slowly: one shading point is enough.
    Smooth,
    /// Smoothly but not slowly (inside a penumbra, or near a light): refine until the
    /// estimates agree.
    Curved,
    /// An occluder may start or stop hiding a light inside the piece, or the view passes
    /// below the shading normals' horizon there: refine.
    Edge,
}

/// A piece in a penumbra is refined as across a shadow's edge where its size exceeds this
/// many times the penumbra's width (a lower bound: `Lit::penumbra`). On nefertiti, 0.5 and
/// 2 give the same error (RMSE 1.95e-4 against the path tracer), 2 with 10% fewer points; 8
/// misses contact shadows (2.56e-4).
pub const PENUMBRA_SPAN: f64 = 2.0;

/// Refinement is considered where a piece's size exceeds this fraction of its distance to a
/// light's surface.
pub const NEAR_LIGHT: f64 = 0.05;

/// Adaptive refinement stops where the parts agree with the whole to this fraction of the
/// larger radiance (and of a light's full visibility, for the `shadow` AOV).
pub const REFINE_TOLERANCE: f64 = 1e-3;

/// A surface seen by one confined bundle (or by a group of pixel pieces).
#[derive(Clone, Copy)]
struct Surface<'a> {
    /// The confined bundle's name in the bundle graph.
    node: Option<&'a str>,
    id: u32,
    tri: &'a scene::flat::Triangle,
    /// The geometric normal on the side the camera sees.
    ng: DVec3,
    bsdf: &'a scene::Bsdf,
    /// The pieces of a group of several: a shading point is placed on the piece it falls in
    /// (`id`, `tri` and `ng` are then the first piece's).
    group: Option<&'a [GroupPiece<'a>]>,
    /// The group's occluders prepared once per light ([`SharedEdges`]).
    shared: Option<&'a [SharedEdges]>,
    /// Lights without extent whose visibility over the pieces is known (a mask), and those
    /// they are hidden from ([`crate::hard_shadow`]).
    hidden: Option<(u64, u64)>,
}

/// Pieces of a shading cell are shaded together only where every piece's shading normal is
/// within this cosine of their mean (about 8°).
pub const NORMALS_AGREE: f64 = 0.99;

/// Shading cells per side of a block whose pieces on one surface share their area bundles
/// (a tile holds several only when it is larger). Nefertiti at 1024² (32-pixel tiles): 16
/// spent 24.5 CPU-s finding area bundles and 94.6 shading, 65.9 s in all; 32 spends 7.8 and
/// 104.3 (its points test more occluders that vary across the block), 62.4 s.
pub const BLOCK: u32 = 32;

/// The area bundles of a block of shading cells on one surface, per light, with their
/// occluders prepared for every point of the block's region.
struct Block {
    bundles: Vec<AreaBundle>,
    shared: Vec<SharedEdges>,
}

/// A lit pixel piece waiting to be shaded with its pixel's group ([`Shader::shade_batch`]).
struct Piece {
    /// The shading cell (row, column) at the shading grid's resolution.
    cell: (u32, u32),
    /// The triangle's surface ([`crate::connectivity::Connectivity::surface`]).
    surface: u32,
    triangle: u32,
    /// The geometric normal on the side the camera sees.
    ng: DVec3,
    /// The shading normal at the piece's centroid, on that side.
    ns: DVec3,
    /// The piece, in film coordinates.
    part: Vec<DVec2>,
    area: f64,
    /// Its confined bundle's name in the bundle graph.
    node: Option<String>,
    /// The lights without extent it is hidden from, of those whose shadows are cut
    /// ([`Shader::exact`], [`crate::hard_shadow::split_part`]).
    hidden: u64,
    /// Which part of a pixel piece cut along hard shadows it is (from 1), or 0.
    cut: u32,
}

/// The side, in shading cells, of a coarse cell (`Shader::coarse_cell`): even, and a
/// divisor of [`BLOCK`].
pub const COARSE: u32 = 4;

/// Values at the corners of shading cells, by triangle, hidden lights and the corner's
/// column and row in the shading grid ([`Shader::corner_rule`]).
type Corners = std::collections::HashMap<(u32, u64, u32, u32), Lit>;

/// One piece of a shading group on several triangles.
struct GroupPiece<'a> {
    triangle: u32,
    ng: DVec3,
    part: &'a [DVec2],
}

/// Where the lights lie from a triangle's plane (normal `ng`, on the viewer's side): two bits
/// per light (of the first 32): 0 wholly above, 1 wholly below or level, 2 on both sides
/// ([`Light::side_of_plane`]). Pieces of one group must agree: a shading point on a piece whose
/// plane hides a light cannot stand for pieces that see it (a scan's folded triangles, next
/// to smooth neighbours, face away from a light their shading normals face).
fn light_sides(scene: &PreparedScene, tri: &scene::flat::Triangle, ng: DVec3) -> u64 {
    scene
        .lights
        .iter()
        .take(32)
        .enumerate()
        .fold(0, |acc, (k, l)| {
            acc | u64::from(l.side_of_plane(ng, tri.v[0])) << (2 * k)
        })
}

/// Adds `group` (pieces of `run` that touch on one surface) to `out` as the groups to shade:
/// first split by shading normal and by the side of their planes the lights lie on
/// (`sides`, [`light_sides`]) — greedily, each piece joining the first part whose first
/// piece's normal is within [`NORMALS_AGREE`] of its own and whose sides are the same (one
/// point cannot stand for a crease smoothed across the cell: its light may be below one
/// side's horizon) — then each part is made hull-tight by [`bisect`].
fn split_group(run: &[Piece], sides: &[u64], group: Vec<usize>, out: &mut Vec<Vec<usize>>) {
    let mut parts: Vec<Vec<usize>> = Vec::new();
    for i in group {
        match parts
            .iter_mut()
            .find(|p| run[p[0]].ns.dot(run[i].ns) >= NORMALS_AGREE && sides[p[0]] == sides[i])
        {
            Some(p) => p.push(i),
            None => parts.push(vec![i]),
        }
    }
    for part in parts {
        bisect(run, part, out);
    }
}

/// Adds `part` to `out` as one group when the convex hull of its pieces exceeds their union
/// by at most [`GROUP_SLACK`]; when the hull is much larger (an occluder cuts into the cell,
/// or the surface curves out of it, and the hull would sample light where the surface is not
/// seen), halves it — by the median of the pieces' centroids along the longer side of their
/// bounding box — and does the same with each half; when it is smaller (rounding on slivers
/// along one line: no area to shade over), adds single pieces. Halving keeps the groups few
/// where a dense mesh puts tens of pieces in one pixel: giving up on the whole part at once
/// (single pieces) made 14 groups per pixel and surface on a 100k-triangle scan.
fn bisect(run: &[Piece], mut part: Vec<usize>, out: &mut Vec<Vec<usize>>) {
    if part.len() == 1 {
        out.push(part);
        return;
    }
    let pts: Vec<DVec2> = part
        .iter()
        .flat_map(|&i| run[i].part.iter().copied())
        .collect();
    let hull = signed_area(&crate::window::convex_hull(&pts)).abs();
    let union: f64 = part.iter().map(|&i| run[i].area).sum();
    if hull < union * (1.0 - 1e-6) {
        out.extend(part.into_iter().map(|i| vec![i]));
        return;
    }
    if hull <= union * (1.0 + GROUP_SLACK) {
        out.push(part);
        return;
    }
    let second = halve(run, &mut part);
    bisect(run, part, out);
    bisect(run, second, out);
}

/// Splits `part` (two pieces or more) by the median of its pieces' centroids along the longer
/// side of their bounding box: `part` keeps the first half, the second is returned.
fn halve(run: &[Piece], part: &mut Vec<usize>) -> Vec<usize> {
    let mut by_centre: Vec<(DVec2, usize)> =
        part.iter().map(|&i| (centroid(&run[i].part), i)).collect();
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for (c, _) in &by_centre {
        lo = lo.min(*c);
        hi = hi.max(*c);
    }
    let axis = usize::from(hi.y - lo.y > hi.x - lo.x);
    by_centre.sort_by(|a, b| a.0[axis].total_cmp(&b.0[axis]).then(a.1.cmp(&b.1)));
    *part = by_centre.into_iter().map(|(_, i)| i).collect();
    part.split_off(part.len() / 2)
}

/// Shading points per gather cell and surface: a gather's cell is large (an eighth of a
/// hemicube face across), and the light over it may vary fast (next to a light), so its
/// groups are halved (`halve`, the largest first) until there are this many or each is one
/// piece. A cell seeing a dense mesh still costs a bounded number of points.
pub const GATHER_POINTS: usize = 4;

/// Halves the largest group of `groups` (of pieces of `run`) until there are `count` groups
/// or every group is one piece.
fn spread(run: &[Piece], groups: &mut Vec<Vec<usize>>, count: usize) {
    let area = |g: &Vec<usize>| g.iter().map(|&i| run[i].area).sum::<f64>();
    while groups.len() < count {
        let Some(k) = (0..groups.len())
            .filter(|&k| groups[k].len() > 1)
            .max_by(|&a, &b| {
                area(&groups[a])
                    .total_cmp(&area(&groups[b]))
                    .then(b.cmp(&a))
            })
        else {
            return;
        };
        let second = halve(run, &mut groups[k]);
        groups.insert(k + 1, second);
    }
}

/// The piece of `group` that film point `p` falls in (within rounding), and `p`; else the
/// piece whose centroid is nearest, and that centroid. A shading point is always on a piece:
/// a point of the pieces' hull outside them may lie on the triangle's plane where something
/// else is seen, behind it (inside a closed mesh, for one).
fn locate<'a>(group: &'a [GroupPiece<'a>], p: DVec2) -> (&'a GroupPiece<'a>, DVec2) {
    let inside = |poly: &[DVec2]| {
        let sides =
            (0..poly.len()).map(|i| (poly[(i + 1) % poly.len()] - poly[i]).perp_dot(p - poly[i]));
        let (mut pos, mut neg) = (false, false);
        for d in sides {
            pos |= d > 0.0;
            neg |= d < 0.0;
        }
        !(pos && neg)
    };
    if let Some(g) = group.iter().find(|g| inside(g.part)) {
        return (g, p);
    }
    // The nearest point of the nearest piece, moved a millionth of the way to its centroid
    // to be inside it.
    let nearest = |poly: &[DVec2]| {
        (0..poly.len())
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                let ab = b - a;
                let t = if ab.length_squared() > 0.0 {
                    ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                a + ab * t
            })
            .min_by(|q, r| {
                (*q - p)
                    .length_squared()
                    .total_cmp(&(*r - p).length_squared())
            })
            .unwrap_or(p)
    };
    let (g, q) = group
        .iter()
        .map(|g| (g, nearest(g.part)))
        .min_by(|(_, q), (_, r)| {
            (*q - p)
                .length_squared()
                .total_cmp(&(*r - p).length_squared())
        })
        .unwrap_or((&group[0], centroid(group[0].part)));
    (g, q + (centroid(g.part) - q) * 1e-6)
}

/// The groups of `run` (pieces of one shading cell and surface, in order): pieces joined when
/// they lie on one triangle or on two that share an edge (two welded vertices). Each group
/// lists its pieces in order; groups are ordered by their first piece. Pieces meet through
/// their triangles' edges, so a cell seeing thousands of pieces of a dense mesh (a gather's)
/// costs about their number, not its square.
fn touching_groups(conn: &crate::connectivity::Connectivity, run: &[Piece]) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..run.len()).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    let mut first_on_edge: std::collections::HashMap<(u32, u32), usize> = Default::default();
    for (i, p) in run.iter().enumerate() {
        let c = conn.corners[p.triangle as usize];
        for k in 0..3 {
            let (a, b) = (c[k], c[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            let j = *first_on_edge.entry(key).or_insert(i);
            let (a, b) = (find(&mut parent, i), find(&mut parent, j));
            if a != b {
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut slot: Vec<usize> = vec![usize::MAX; run.len()];
    for i in 0..run.len() {
        let r = find(&mut parent, i);
        if slot[r] == usize::MAX {
            slot[r] = groups.len();
            groups.push(Vec::new());
        }
        groups[slot[r]].push(i);
    }
    groups
}

/// The lit outputs at a point (or their integral over an area), and how far the point may
/// move before an occluder starts or stops hiding part of a light.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Lit {
    radiance: DVec3,
    /// The largest channel of the radiance as if no occluder hid the lights (estimated: the
    /// direct part over the largest visible fraction), the scale of [`Lit::close_to`].
    unshadowed: f64,
    shadow: DVec3,
    class: DVec3,
    stable: f64,
    /// A lower bound on the penumbra's width around the point
    /// ([`crate::shading::PointShade::penumbra`]).
    penumbra: f64,
    /// A horizon cuts a light ([`crate::shading::PointShade::horizon`]).
    horizon: bool,
}

impl std::ops::Add for Lit {
    type Output = Lit;
    fn add(self, o: Lit) -> Lit {
        Lit {
            radiance: self.radiance + o.radiance,
            unshadowed: self.unshadowed + o.unshadowed,
            shadow: self.shadow + o.shadow,
            class: self.class + o.class,
            stable: self.stable.min(o.stable),
            penumbra: self.penumbra.min(o.penumbra),
            horizon: self.horizon || o.horizon,
        }
    }
}

impl std::ops::Mul<f64> for Lit {
    type Output = Lit;
    fn mul(self, k: f64) -> Lit {
        Lit {
            radiance: self.radiance * k,
            unshadowed: self.unshadowed * k,
            shadow: self.shadow * k,
            class: self.class * k,
            stable: self.stable,
            penumbra: self.penumbra,
            horizon: self.horizon,
        }
    }
}

impl Lit {
    /// Whether the quartered estimate `self` may replace the one-point estimate `o`: for a
    /// smooth integrand the midpoint rule's error shrinks four times per quartering, so the
    /// error left in `self` is about a third of the difference. The radiance's tolerance is
    /// relative to the light the points would receive unshadowed ([`Lit::unshadowed`]), not
    /// to their radiance: near an umbra, where that tends to zero, a relative tolerance asked
    /// for ever finer refinement of ever smaller values.
    fn close_to(&self, o: &Lit) -> bool {
        self.close_to_within(o, 1.0)
    }

    /// [`Lit::close_to`] with `factor` times its tolerance.
    fn close_to_within(&self, o: &Lit, factor: f64) -> bool {
        let scale = self.unshadowed.max(o.unshadowed);
        let tol = 3.0 * REFINE_TOLERANCE * factor;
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

/// [`render_bounces`] that stops once `stop` returns `true` (a time limit, see
/// [`Controls::stop`]): the tiles not finished stay black and are counted in
/// [`RenderStats::tiles_skipped`].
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
        crop: None,
    };
    render_with(scene, camera, outputs, quality, max_bounces, &controls)
}

/// What a caller can watch or steer in a render: progress (pixels finished, after each
/// tile), a stop signal (a render stops within one confined bundle, pixel group or gather
/// face of it returning `true`), and a bundle graph to record.
pub struct Controls<'a> {
    /// Called with the number of pixels finished after each tile.
    pub progress: &'a (dyn Fn(u64) + Sync),
    /// Polled before each tile and inside tiles (per confined bundle, pixel group and gather
    /// face); once it returns `true` no tile is started and every tile still running is
    /// discarded (black, counted as skipped). It must stay `true` once it is (a deadline).
    pub stop: &'a (dyn Fn() -> bool + Sync),
    /// Records the bundle tree when given.
    pub graph: Option<&'a BundleGraph>,
    /// Renders only this window of the image (the films are its size): the tiles that meet
    /// it, tiled as for the whole image, so its pixels are the whole render's, bit for bit.
    /// `None`: the whole image. It must lie in the image ([`film::Crop::check`]).
    pub crop: Option<film::Crop>,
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
        crop,
    } = *controls;
    let frame = Frame::new(camera);
    let view = CameraView::new(scene, &frame);
    let (w, h) = (frame.sensor.width, frame.sensor.height);
    let crop = crop.unwrap_or(film::Crop::full(w, h));
    // Tiled as the whole image is (the tile size and every tile's index), whatever the crop.
    let tile = tile_size(u64::from(w) * u64::from(h), scene.triangles.len());
    let tiles_x = w.div_ceil(tile);
    let meets = |tx: u32, ty: u32| {
        let (x0, y0) = (tx * tile, ty * tile);
        x0 < crop.x + crop.width
            && y0 < crop.y + crop.height
            && x0 + tile > crop.x
            && y0 + tile > crop.y
    };
    let tiles: Vec<(usize, (u32, u32))> = (0..h.div_ceil(tile))
        .flat_map(|ty| (0..tiles_x).map(move |tx| (tx, ty)))
        .enumerate()
        .filter(|&(_, (tx, ty))| meets(tx, ty))
        .collect();
    let shading = Shading::new(scene, *quality);
    let mirror_views = MirrorViews::new(scene);
    let max_bounces = max_bounces.max(1);
    let gather = Gather::new(scene, &shading, frame.lens.apex, max_bounces)
        .seen_through(camera.forward, camera.pixel_pitch())
        .recording(graph)
        .stopping(stop);
    let shader = Shader {
        scene,
        frame: &frame,
        shading: &shading,
        outputs,
        lighting: outputs.iter().any(|o| o.needs_light()),
        depth: 0,
        max_bounces,
        level: 0,
        coats: &[],
        mirror_views: &mirror_views,
        gather: &gather,
        graph,
        stop,
        exact: crate::hard_shadow::exact_lights(scene),
        camera: true,
        direct: None,
        quarters: false,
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
    // One tile per job: rayon would otherwise split the tiles into halves that it does not
    // split further unless a thread steals, and a thread whose half was cheap (the sky, a
    // lit wall) idled while the other shaded the penumbrae (nefertiti 256²: 9.5 s against
    // 7.3 s of tiles, now 8.4 s against 8.3 s).
    let outs: Vec<Option<TileOut>> = tiles
        .par_iter()
        .with_max_len(1)
        .map(|&(ti, (tx, ty))| {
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
            let mut sink = TileSink {
                rect: (x0, y0, x1, y1),
                values: vec![vec![DVec3::ZERO; (tw * (y1 - y0)) as usize]; outputs.len()],
            };
            let mut light = LightStats::default();
            let tile_id = graph.map(|g| {
                let id = format!("tile ({x0},{y0})");
                g.node(&id, NodeKind::Camera, || {
                    format!("camera bundle\ntile ({x0},{y0})–({x1},{y1})")
                });
                id
            });
            let colour = |k: usize| bundle_colour(ti as u64, k as u64);
            let done = shader.shade(
                &result.confined,
                &colour,
                tile_id.as_deref(),
                &mut sink,
                &mut light,
            );
            // Stopped while it ran: what it computed may read incomplete gathers.
            if !done || stop() {
                return None;
            }
            let shade_s = t1.elapsed().as_secs_f64();
            let wanted = (x0.max(crop.x)..x1.min(crop.x + crop.width)).len()
                * (y0.max(crop.y)..y1.min(crop.y + crop.height)).len();
            progress(wanted as u64);
            Some(TileOut {
                x0,
                y0,
                tw,
                values: sink.values,
                result,
                light,
                bundle_s,
                shade_s,
            })
        })
        .collect();
    let skipped = outs.iter().filter(|o| o.is_none()).count() as u64;
    let outs: Vec<TileOut> = outs.into_iter().flatten().collect();
    let mut films: Vec<Film> = outputs
        .iter()
        .map(|_| Film::new(crop.width, crop.height))
        .collect();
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
                if crop.contains(x, y) {
                    films[a].set(x - crop.x, y - crop.y, [v.x as f32, v.y as f32, v.z as f32]);
                }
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
    stats.gather = gather.stats();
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
