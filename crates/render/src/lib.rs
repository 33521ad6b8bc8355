//! # bundletrace-render: one render entry point for every front end
//!
//! The command line (`bundletrace render`) and Python (`bundletrace.render`) render through
//! [`render`]: the same settings resolution ([`Settings::resolve`]: what the caller gives,
//! else what the scene file says — Mitsuba's `sample_count` and `max_depth`, the TOML
//! `[render]` table — else the defaults), the same choice of integrator, the same checks of
//! the options, and the same statistics ([`Rendered::stats`], one JSON layout). So one file
//! renders to the same bits and the same counts from either front end.
//!
//! The bundle integrator (`bt_core`) and the reference path tracer (`reference`) stay apart:
//! this crate calls one or the other, never both for one image.

#![warn(missing_docs)]

use std::time::Instant;

use bt_core::aov::Aov;
use bt_core::bundle_graph::BundleGraph;
use bt_core::integrator::Output;
use bt_core::shading::Quality;
use film::Film;
use scene::SceneDesc;

/// Which integrator renders.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// Bundle tracing: exact, noise-free.
    Bundle,
    /// The reference Monte Carlo path tracer (the oracle).
    Reference,
}

impl Integrator {
    /// The name used in options and statistics.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Bundle => "bundle",
            Integrator::Reference => "reference",
        }
    }

    /// The integrator called `name` (`bundle` or `reference`).
    ///
    /// # Errors
    /// Any other name.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "bundle" => Ok(Integrator::Bundle),
            "reference" => Ok(Integrator::Reference),
            other => Err(Error(format!(
                "integrator '{other}': expected 'bundle' or 'reference'"
            ))),
        }
    }
}

/// An option that does not fit the scene or the integrator: the caller's to fix.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Error(pub String);

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Error {}

/// What the caller asks for; `None` leaves a setting to the scene file, then the default.
#[derive(Clone, Debug)]
pub struct Request {
    /// The integrator.
    pub integrator: Integrator,
    /// The images to make, each distinct: `None` the shaded image, `Some(aov)` an AOV.
    pub outputs: Vec<Option<Aov>>,
    /// The bundle integrator's accuracy.
    pub quality: Quality,
    /// Samples per pixel of the reference tracer.
    pub spp: Option<u32>,
    /// Reflections per path (1 = direct light only).
    pub max_bounces: Option<u32>,
    /// The reference tracer's seed.
    pub seed: u64,
    /// Worker threads (`None`: all cores). The image does not depend on it.
    pub threads: Option<usize>,
    /// Renders only this window of the image (`None`: all of it): the films are its size, and
    /// its pixels are those of the whole render, bit for bit, so windows rendered apart (on
    /// other processes or machines) stitch into the whole image.
    pub crop: Option<film::Crop>,
}

/// Samples per pixel when neither the caller nor the file says.
pub const DEFAULT_SPP: u32 = 64;
/// Reflections per path when neither the caller nor the file says.
pub const DEFAULT_MAX_BOUNCES: u32 = 1;

/// The settings a render runs with, resolved from the request and the scene file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Settings {
    /// Samples per pixel (the reference tracer's).
    pub spp: u32,
    /// Reflections per path.
    pub max_bounces: u32,
}

impl Settings {
    /// The caller's value, else the file's, else the default, for each setting.
    ///
    /// # Errors
    /// `spp` 0.
    pub fn resolve(desc: &SceneDesc, req: &Request) -> Result<Self, Error> {
        let spp = req.spp.or(desc.hints.spp).unwrap_or(DEFAULT_SPP);
        if spp == 0 {
            return Err(Error("spp 0: expected at least 1 sample per pixel".into()));
        }
        let max_bounces = req
            .max_bounces
            .or(desc.hints.max_bounces)
            .unwrap_or(DEFAULT_MAX_BOUNCES);
        Ok(Self { spp, max_bounces })
    }
}

/// Progress, stop and recording hooks of a render.
#[derive(Clone, Copy)]
pub struct Controls<'a> {
    /// Called with the number of pixels finished, from any thread.
    pub progress: &'a (dyn Fn(u64) + Sync),
    /// Polled before each tile; `true` starts no more tiles (they stay black).
    pub stop: &'a (dyn Fn() -> bool + Sync),
    /// Records the bundle tree (bundle integrator only).
    pub graph: Option<&'a BundleGraph>,
}

impl Default for Controls<'_> {
    fn default() -> Self {
        Self {
            progress: &|_| {},
            stop: &|| false,
            graph: None,
        }
    }
}

/// A finished render.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// One film per requested output, in the request's order.
    pub films: Vec<Film>,
    /// The settings it ran with.
    pub settings: Settings,
    /// Tiles not rendered because `stop` said so (black in the films).
    pub tiles_skipped: u64,
    /// The statistics, one JSON object for both front ends: `integrator`, `scene`, `width`,
    /// `height`, `threads`, `triangles`, `lights`, `time_s` (seconds per stage), the resolved
    /// settings, `tiles_skipped`, and per integrator its counts (`light_bundles`, `bsp`,
    /// `camera_bundles`, `gather_bundles` for the bundle integrator).
    pub stats: serde_json::Value,
}

/// Checks `req` against the integrator before anything is computed.
///
/// # Errors
/// The reference tracer asked for an AOV other than albedo, or to record bundles.
pub fn check(req: &Request, controls: &Controls) -> Result<(), Error> {
    if req.integrator == Integrator::Reference {
        if let Some(a) = req.outputs.iter().flatten().find(|&&a| a != Aov::Albedo) {
            return Err(Error(format!(
                "aov '{}': the reference integrator renders only the albedo AOV; use the bundle integrator for the others",
                a.name()
            )));
        }
        if controls.graph.is_some() {
            return Err(Error(
                "bundle graph: the reference tracer traces rays, not bundles; use the bundle integrator".into(),
            ));
        }
    }
    Ok(())
}

/// Renders `desc` (validated) as `req` asks, through its own camera.
///
/// # Errors
/// An option that does not fit ([`check`], [`Settings::resolve`], a thread pool that cannot
/// be built).
pub fn render(desc: &SceneDesc, req: &Request, controls: &Controls) -> Result<Rendered, Error> {
    Prepared::new(desc.clone()).render(&desc.camera, req, controls)
}

/// A scene with what its renders need, built once on first use and kept for every further
/// render of it: the bundle integrator's flattened, merged triangles and BSP tree, the path
/// tracer's BVH. Neither depends on the camera or the window rendered, so frames of a camera
/// path and windows of one image ([`Request::crop`]) share them — and render the bits a
/// single render of each would.
pub struct Prepared {
    desc: SceneDesc,
    bundle: std::sync::OnceLock<bt_core::prepared::PreparedScene>,
    tracer: std::sync::OnceLock<reference::TracerScene>,
}

impl Clone for Prepared {
    /// The scene; what was built for it is built again when needed.
    fn clone(&self) -> Self {
        Self::new(self.desc.clone())
    }
}

impl std::fmt::Debug for Prepared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Prepared")
            .field("scene", &self.desc.file)
            .field("bundle", &self.bundle.get().is_some())
            .field("tracer", &self.tracer.get().is_some())
            .finish()
    }
}

impl Prepared {
    /// `desc` (validated), with nothing built yet.
    #[must_use]
    pub fn new(desc: SceneDesc) -> Self {
        Self {
            desc,
            bundle: std::sync::OnceLock::new(),
            tracer: std::sync::OnceLock::new(),
        }
    }

    /// The scene.
    #[must_use]
    pub fn desc(&self) -> &SceneDesc {
        &self.desc
    }

    /// The scene to change; what was built for it is dropped.
    pub fn desc_mut(&mut self) -> &mut SceneDesc {
        self.bundle = std::sync::OnceLock::new();
        self.tracer = std::sync::OnceLock::new();
        &mut self.desc
    }

    /// Renders the scene through `camera` as `req` asks.
    ///
    /// # Errors
    /// An option that does not fit ([`check`], [`Settings::resolve`], a crop outside the
    /// image, a thread pool that cannot be built).
    pub fn render(
        &self,
        camera: &scene::Camera,
        req: &Request,
        controls: &Controls,
    ) -> Result<Rendered, Error> {
        let desc = &self.desc;
        check(req, controls)?;
        if let Some(c) = &req.crop {
            c.check(camera.width, camera.height).map_err(Error)?;
        }
        let settings = Settings::resolve(desc, req)?;
        let threads = req.threads.unwrap_or(0);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error(format!("threads {threads}: {e}")))?;
        let mut stages = serde_json::Map::new();
        let mut stats = serde_json::json!({
            "integrator": req.integrator.name(),
            "crop": req.crop.map(|c| [c.x, c.y, c.width, c.height]),
            "scene": desc.file.display().to_string(),
            "width": camera.width,
            "height": camera.height,
            "threads": pool.current_num_threads(),
            "triangles": desc.triangle_count(),
            "lights": desc.light_count(),
            "max_bounces": settings.max_bounces,
        });
        let t_render = Instant::now();
        let (films, skipped) = match req.integrator {
            Integrator::Reference => {
                stats["spp"] = settings.spp.into();
                stats["seed"] = req.seed.into();
                let tracer = self
                    .tracer
                    .get_or_init(|| reference::TracerScene::new(desc));
                let crop = req
                    .crop
                    .unwrap_or(film::Crop::full(camera.width, camera.height));
                let mut skipped = 0;
                let films = req
                    .outputs
                    .iter()
                    .map(|k| {
                        let s = reference::Settings {
                            spp: settings.spp,
                            max_bounces: settings.max_bounces,
                            seed: req.seed,
                            quantity: if k.is_some() {
                                reference::Quantity::Albedo
                            } else {
                                reference::Quantity::Radiance
                            },
                        };
                        let (film, n) = pool.install(|| {
                            reference::render_region(
                                tracer,
                                camera,
                                &s,
                                crop,
                                controls.progress,
                                controls.stop,
                            )
                        });
                        skipped += n;
                        film
                    })
                    .collect();
                (films, skipped)
            }
            Integrator::Bundle => {
                let t_bsp = Instant::now();
                // Prepared on the request's threads (the BSP's subtrees are built in parallel).
                let prepared = pool.install(|| {
                    self.bundle
                        .get_or_init(|| bt_core::prepared::PreparedScene::new(desc))
                });
                stages.insert("bsp".into(), t_bsp.elapsed().as_secs_f64().into());
                let outputs: Vec<Output> = req
                    .outputs
                    .iter()
                    .map(|k| k.map_or(Output::Radiance, Output::Aov))
                    .collect();
                let core_controls = bt_core::integrator::Controls {
                    progress: controls.progress,
                    stop: controls.stop,
                    graph: controls.graph,
                    crop: req.crop,
                };
                let (films, rs) = pool.install(|| {
                    bt_core::integrator::render_with(
                        prepared,
                        camera,
                        &outputs,
                        &req.quality,
                        settings.max_bounces,
                        &core_controls,
                    )
                });
                bundle_stats(&mut stats, &mut stages, prepared, &rs, &req.quality);
                (films, rs.tiles_skipped)
            }
        };
        stages.insert("render".into(), t_render.elapsed().as_secs_f64().into());
        stats["time_s"] = stages.into();
        stats["tiles_skipped"] = skipped.into();
        Ok(Rendered {
            films,
            settings,
            tiles_skipped: skipped,
            stats,
        })
    }
}

/// The bundle integrator's counts and stage times.
fn bundle_stats(
    stats: &mut serde_json::Value,
    stages: &mut serde_json::Map<String, serde_json::Value>,
    prepared: &bt_core::prepared::PreparedScene,
    rs: &bt_core::integrator::RenderStats,
    quality: &Quality,
) {
    let (cs, ls) = (&rs.camera, &rs.light);
    stages.insert("camera_bundles_cpu".into(), cs.bundle_seconds.into());
    stages.insert("area_bundles_cpu".into(), ls.area_seconds.into());
    stages.insert(
        "light_bundles_and_shading_cpu".into(),
        (cs.shading_seconds - ls.area_seconds).into(),
    );
    let areas = ls.area_empty + ls.area_fully_lit + ls.area_penumbra;
    let nonempty = (ls.area_fully_lit + ls.area_penumbra).max(1);
    stats["light_bundles"] = serde_json::json!({
        "quality": {"shading_grid": quality.shading_grid, "light_sides": quality.light_sides, "glossy_grid": quality.glossy_grid, "max_refine": quality.max_refine},
        "area_bundles": areas, "area_empty": ls.area_empty,
        "area_fully_lit": ls.area_fully_lit, "area_penumbra": ls.area_penumbra,
        "candidates_mean": ls.candidates_total as f64 / nonempty as f64,
        "candidates_max": ls.candidates_max,
        "shading_points": ls.shading_points,
        "pieces_refined": ls.refined,
        "corner_cells": ls.corner_cells,
        "coarse_cells": ls.coarse_cells,
        "pixel_pieces": ls.pieces,
        "pixel_groups": ls.groups,
        "mirror_bundles": ls.mirror_bundles,
        "edges_tested_mean": ls.edges_tested_total as f64 / ls.shading_points.max(1) as f64,
        "edges_tested_max": ls.edges_tested_max,
        "scene_triangle_edges": 3 * prepared.triangles.len(),
    });
    let m = &prepared.remesh;
    stats["remesh"] = serde_json::json!({
        "triangles_in": m.input, "triangles_out": m.output, "flat_regions": m.regions,
        "regions_left_as_triangles": m.rejected, "seconds": m.seconds,
    });
    let b = &prepared.bsp.stats;
    stats["bsp"] = serde_json::json!({
        "nodes": b.nodes, "triangles": b.triangles, "fragments": b.fragments,
        "fragments_per_triangle": b.fragments as f64 / b.triangles.max(1) as f64,
        "depth": b.depth, "axis_splits": b.axis_splits, "build_seconds": b.build_seconds,
    });
    stats["camera_bundles"] = serde_json::json!({
        "tiles": cs.tiles, "confined": cs.confined, "empty_dropped": cs.empty_dropped,
        "fragments_visited": cs.fragments_visited,
        "cutting_edges_mean": cs.cutting_edges_mean, "cutting_edges_max": cs.cutting_edges_max,
        "confined_area": cs.confined_area, "escaped_area": cs.escaped_area,
    });
    let g = &rs.gather;
    stats["gather_bundles"] = serde_json::json!({
        "gather_grid": quality.gather_grid, "gather_nodes": quality.gather_nodes,
        "gather_curvature": quality.gather_curvature,
        "gathers_per_level": g.gathers, "confined_per_level": g.confined,
        "shading_points_per_level": g.shading_points,
        "own_gathers": g.own_gathers,
        "sampled_per_level": g.sampled, "direct_nodes": g.direct_nodes,
    });
}

/// The memory a render needs, estimated from its size before anything is allocated: the
/// scene as loaded, the render-time structures per triangle (for the bundle integrator the
/// flat triangles, BSP fragments with their edge lines and the per-view rectangles, about
/// 2 KiB; for the path tracer the triangles and BVH, about 0.4 KiB), and per pixel and output
/// the film and the tiles' sums (36 bytes for the bundle integrator, 32 for the path tracer).
#[must_use]
pub fn estimated_bytes(desc: &SceneDesc, integrator: Integrator, outputs: usize) -> u64 {
    let scene: u64 = desc
        .meshes
        .iter()
        .map(|m| m.positions.len() as u64 * 48 + m.triangles.len() as u64 * 12)
        .sum();
    let tris = desc.triangle_count() as u64;
    let pixels = u64::from(desc.camera.width) * u64::from(desc.camera.height);
    let (per_tri, per_pixel) = match integrator {
        Integrator::Bundle => (2048, 36),
        Integrator::Reference => (400, 32),
    };
    scene + tris * per_tri + pixels * per_pixel * outputs.max(1) as u64
}

/// The default memory limit in GiB: 80% of the machine's memory (`/proc/meminfo`), else 8.
#[must_use]
pub fn default_memory_limit() -> f64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|kb| kb.parse::<f64>().ok())
        })
        .map_or(8.0, |kb| 0.8 * kb / (1024.0 * 1024.0))
}

/// Refuses, before allocating, a render whose estimated memory exceeds `limit_gib` (`None`:
/// [`default_memory_limit`]).
///
/// # Errors
/// A limit that is not a positive number, or a render that needs more.
pub fn check_memory(desc: &SceneDesc, req: &Request, limit_gib: Option<f64>) -> Result<(), Error> {
    let limit = match limit_gib {
        Some(l) if l > 0.0 && l.is_finite() => l,
        Some(l) => {
            return Err(Error(format!(
                "max memory {l}: expected a positive number of GiB"
            )))
        }
        None => default_memory_limit(),
    };
    let outputs = req.outputs.len();
    let need = estimated_bytes(desc, req.integrator, outputs) as f64 / (1u64 << 30) as f64;
    if need > limit {
        return Err(Error(format!(
            "{}: this render needs about {need:.2} GiB ({} triangles, {}×{} pixels, {outputs} output(s)), over the memory limit of {limit:.2} GiB: render fewer pixels or raise the limit",
            desc.file.display(),
            desc.triangle_count(),
            desc.camera.width,
            desc.camera.height
        )));
    }
    Ok(())
}
