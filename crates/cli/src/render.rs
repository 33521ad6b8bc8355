//! `bundletrace render`: options checked against the scene, the render, the outputs, the
//! statistics.

use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use film::{write_image, OutputFormat, ToneMap};
use scene::SceneDesc;

use bt_core::aov::Aov;
use bt_core::integrator::Output;

use crate::args::{Integrator, RenderArgs};
use crate::UserError;

/// Loads `path`, or the built-in scene, as a user error on failure.
pub fn load(path: Option<&Path>) -> anyhow::Result<SceneDesc> {
    let r = match path {
        Some(p) => scene::load_scene(p),
        None => scene::default_scene::load(),
    };
    r.map_err(|e| UserError(e.to_string()).into())
}

fn user(msg: impl Into<String>) -> anyhow::Error {
    UserError(msg.into()).into()
}

/// The render size after `--width` / `--height`: one alone keeps the scene's aspect ratio.
fn resolve_size(desc: &SceneDesc, w: Option<u32>, h: Option<u32>) -> anyhow::Result<(u32, u32)> {
    let (sw, sh) = (desc.camera.width, desc.camera.height);
    let (w, h) = match (w, h) {
        (Some(w), Some(h)) => (w, h),
        (Some(w), None) => (
            w,
            ((u64::from(w) * u64::from(sh) + u64::from(sw) / 2) / u64::from(sw)).max(1) as u32,
        ),
        (None, Some(h)) => (
            ((u64::from(h) * u64::from(sw) + u64::from(sh) / 2) / u64::from(sh)).max(1) as u32,
            h,
        ),
        (None, None) => (sw, sh),
    };
    if w == 0 || h == 0 || w > scene::desc::MAX_IMAGE_SIDE || h > scene::desc::MAX_IMAGE_SIDE {
        return Err(user(format!(
            "--width/--height {w}×{h}: expected 1 to {} pixels a side",
            scene::desc::MAX_IMAGE_SIDE
        )));
    }
    Ok((w, h))
}

/// What one `-o` receives: the shaded image or an AOV.
type Target = (std::path::PathBuf, Option<Aov>);

/// Pairs each `--aov` with the `-o` at the same position.
fn targets(a: &RenderArgs) -> anyhow::Result<Vec<Target>> {
    if a.aovs.len() > a.outputs.len() {
        return Err(user(format!(
            "{} --aov but {} -o: give one -o for each --aov (the k-th --aov goes to the k-th -o)",
            a.aovs.len(),
            a.outputs.len()
        )));
    }
    let mut out = Vec::new();
    for (k, o) in a.outputs.iter().enumerate() {
        let aov = match a.aovs.get(k) {
            None => None,
            Some(name) => Some(Aov::from_name(name).ok_or_else(|| {
                let names: Vec<&str> = Aov::ALL.iter().map(|(n, _)| *n).collect();
                user(format!(
                    "--aov {name}: expected one of {}",
                    names.join(", ")
                ))
            })?),
        };
        out.push((o.clone(), aov));
    }
    Ok(out)
}

/// Runs `bundletrace render`.
pub fn run(a: RenderArgs) -> anyhow::Result<()> {
    for o in &a.outputs {
        if OutputFormat::from_path(o).is_none() {
            return Err(user(format!(
                "{}: unknown image format: expected a file ending in .png, .exr or .pfm",
                o.display()
            )));
        }
    }
    if !(a.gamma > 0.0 && a.gamma.is_finite()) {
        return Err(user(format!(
            "--gamma {}: expected a positive number",
            a.gamma
        )));
    }
    if !a.exposure.is_finite() {
        return Err(user("--exposure: expected a finite number"));
    }
    if a.time_limit.is_some_and(|t| !(t >= 0.0 && t.is_finite())) {
        return Err(user(
            "--time-limit: expected a number of seconds, 0 or more",
        ));
    }
    if a.spp == Some(0) {
        return Err(user("--spp 0: expected at least 1 sample per pixel"));
    }
    let targets = targets(&a)?;
    let integrator = a.integrator;
    let quality = bt_core::shading::Quality::parse(&a.quality).map_err(user)?;
    match integrator {
        Integrator::Reference if targets.iter().any(|(_, aov)| aov.is_some_and(|x| x != Aov::Albedo)) => {
            return Err(user("--integrator reference renders only the albedo AOV; use --integrator bundle for the others"))
        }
        Integrator::Reference if a.bundle_graph.is_some() => {
            return Err(user("--bundle-graph: the reference tracer traces rays, not bundles; use --integrator bundle"))
        }
        _ => {}
    }
    let t_load = Instant::now();
    let mut desc = load(a.scene.as_deref())?;
    let load_s = t_load.elapsed().as_secs_f64();
    let (w, h) = resolve_size(&desc, a.width, a.height)?;
    desc.camera.width = w;
    desc.camera.height = h;
    if !a.quiet {
        for warning in &desc.warnings {
            eprintln!("warning: {warning}");
        }
    }
    let spp = a.spp.or(desc.hints.spp).unwrap_or(64);
    let max_bounces = a.max_bounces.or(desc.hints.max_bounces).unwrap_or(1);
    if integrator == Integrator::Bundle && !a.quiet && a.spp.is_some() {
        eprintln!("warning: --spp is for the reference tracer: the bundle integrator takes no samples (its accuracy is --quality)");
    }
    let threads = a.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| user(format!("--threads {threads}: {e}")))?;
    // One distinct image per distinct target kind.
    let mut kinds: Vec<Option<Aov>> = Vec::new();
    for (_, k) in &targets {
        if !kinds.contains(k) {
            kinds.push(*k);
        }
    }
    let passes = match integrator {
        Integrator::Bundle => 1,
        Integrator::Reference => kinds.len() as u64,
    };
    let bar = if !a.quiet && std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(u64::from(w) * u64::from(h) * passes);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {percent}% eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let progress = |n| bar.inc(n);
    let mut stages = serde_json::Map::new();
    stages.insert("load".into(), load_s.into());
    let mut extra = serde_json::Map::new();
    check_memory(&desc, integrator, kinds.len(), a.max_memory)?;
    let t_render = Instant::now();
    let deadline = a
        .time_limit
        .map(|s| t_render + std::time::Duration::from_secs_f64(s));
    let stop = || deadline.is_some_and(|d| Instant::now() >= d);
    let mut skipped = 0u64;
    let films: Vec<film::Film> = match integrator {
        Integrator::Reference => {
            let tracer = reference::TracerScene::new(&desc);
            kinds
                .iter()
                .map(|k| {
                    let quantity = if k.is_some() {
                        reference::Quantity::Albedo
                    } else {
                        reference::Quantity::Radiance
                    };
                    let settings = reference::Settings {
                        spp,
                        max_bounces,
                        seed: a.seed,
                        quantity,
                    };
                    let (film, s) = pool.install(|| {
                        reference::render_controlled(
                            &tracer,
                            &desc.camera,
                            &settings,
                            &progress,
                            &stop,
                        )
                    });
                    skipped += s;
                    film
                })
                .collect()
        }
        Integrator::Bundle => {
            let t_bsp = Instant::now();
            let prepared = bt_core::prepared::PreparedScene::new(&desc);
            stages.insert("bsp".into(), t_bsp.elapsed().as_secs_f64().into());
            let outputs: Vec<Output> = kinds
                .iter()
                .map(|k| k.map_or(Output::Radiance, Output::Aov))
                .collect();
            let graph = a
                .bundle_graph
                .as_ref()
                .map(|_| bt_core::bundle_graph::BundleGraph::new(GRAPH_LIMIT));
            let controls = bt_core::integrator::Controls {
                progress: &progress,
                stop: &stop,
                graph: graph.as_ref(),
            };
            let (films, rs) = pool.install(|| {
                bt_core::integrator::render_with(
                    &prepared,
                    &desc.camera,
                    &outputs,
                    &quality,
                    max_bounces,
                    &controls,
                )
            });
            if let (Some(path), Some(g)) = (&a.bundle_graph, &graph) {
                std::fs::write(path, g.to_dot())
                    .map_err(|e| user(format!("{}: cannot write: {e}", path.display())))?;
                if g.truncated() && !a.quiet {
                    eprintln!("warning: {}: the bundle graph holds the first {GRAPH_LIMIT} bundles only; use a smaller image or scene for the whole tree", path.display());
                }
                let counts: serde_json::Map<String, serde_json::Value> = g
                    .counts()
                    .into_iter()
                    .map(|(k, n)| (format!("{k:?}").to_lowercase(), n.into()))
                    .collect();
                extra.insert("bundle_graph".into(), counts.into());
            }
            skipped += rs.tiles_skipped;
            let (cs, ls) = (&rs.camera, &rs.light);
            stages.insert("camera_bundles_cpu".into(), cs.bundle_seconds.into());
            stages.insert("area_bundles_cpu".into(), ls.area_seconds.into());
            stages.insert(
                "light_bundles_and_shading_cpu".into(),
                (cs.shading_seconds - ls.area_seconds).into(),
            );
            let areas = ls.area_empty + ls.area_fully_lit + ls.area_penumbra;
            let nonempty = (ls.area_fully_lit + ls.area_penumbra).max(1);
            extra.insert(
                "light_bundles".into(),
                serde_json::json!({
                    "quality": {"shading_grid": quality.shading_grid, "light_sides": quality.light_sides, "glossy_grid": quality.glossy_grid, "max_refine": quality.max_refine},
                    "area_bundles": areas, "area_empty": ls.area_empty,
                    "area_fully_lit": ls.area_fully_lit, "area_penumbra": ls.area_penumbra,
                    "candidates_mean": ls.candidates_total as f64 / nonempty as f64,
                    "candidates_max": ls.candidates_max,
                    "shading_points": ls.shading_points,
                    "pieces_refined": ls.refined,
                    "pixel_pieces": ls.pieces,
                    "pixel_groups": ls.groups,
                    "mirror_bundles": ls.mirror_bundles,
                    "edges_tested_mean": ls.edges_tested_total as f64 / ls.shading_points.max(1) as f64,
                    "edges_tested_max": ls.edges_tested_max,
                    "scene_triangle_edges": 3 * prepared.triangles.len(),
                }),
            );
            let b = &prepared.bsp.stats;
            extra.insert(
                "bsp".into(),
                serde_json::json!({
                    "nodes": b.nodes, "triangles": b.triangles, "fragments": b.fragments,
                    "fragments_per_triangle": b.fragments as f64 / b.triangles.max(1) as f64,
                    "depth": b.depth, "axis_splits": b.axis_splits, "build_seconds": b.build_seconds,
                }),
            );
            extra.insert(
                "camera_bundles".into(),
                serde_json::json!({
                    "tiles": cs.tiles, "confined": cs.confined, "empty_dropped": cs.empty_dropped,
                    "fragments_visited": cs.fragments_visited,
                    "cutting_edges_mean": cs.cutting_edges_mean, "cutting_edges_max": cs.cutting_edges_max,
                    "confined_area": cs.confined_area, "escaped_area": cs.escaped_area,
                }),
            );
            let g = &rs.gather;
            extra.insert(
                "gather_bundles".into(),
                serde_json::json!({
                    "max_bounces": max_bounces,
                    "gather_grid": quality.gather_grid, "gather_nodes": quality.gather_nodes,
                    "gathers_per_level": g.gathers, "confined_per_level": g.confined,
                    "shading_points_per_level": g.shading_points,
                    "own_gathers": g.own_gathers,
                }),
            );
            films
        }
    };
    bar.finish_and_clear();
    let render_s = t_render.elapsed().as_secs_f64();
    stages.insert("render".into(), render_s.into());
    let t_out = Instant::now();
    let tone = ToneMap {
        exposure: a.exposure,
        gamma: a.gamma,
        srgb: a.srgb,
    };
    for (path, kind) in &targets {
        let k = kinds
            .iter()
            .position(|x| x == kind)
            .expect("every target kind was rendered");
        write_image(&films[k], path, &tone).map_err(|e| user(e.to_string()))?;
    }
    let output_s = t_out.elapsed().as_secs_f64();
    stages.insert("output".into(), output_s.into());
    let name = match integrator {
        Integrator::Bundle => "bundle",
        Integrator::Reference => "reference",
    };
    let mut stats = serde_json::json!({
        "integrator": name,
        "scene": desc.file.display().to_string(),
        "width": w,
        "height": h,
        "threads": pool.current_num_threads(),
        "triangles": desc.triangle_count(),
        "lights": desc.lights.len(),
        "time_s": stages,
    });
    if integrator == Integrator::Reference {
        stats["spp"] = spp.into();
        stats["max_bounces"] = max_bounces.into();
        stats["seed"] = a.seed.into();
    }
    for (k, v) in extra {
        stats[k] = v;
    }
    stats["tiles_skipped"] = skipped.into();
    if let Some(p) = &a.stats {
        let text = serde_json::to_string_pretty(&stats).context("serialising statistics")?;
        std::fs::write(p, text + "\n")
            .map_err(|e| user(format!("{}: cannot write: {e}", p.display())))?;
    }
    if !a.quiet {
        let detail = match integrator {
            Integrator::Reference => format!("{spp} spp, max_bounces {max_bounces}"),
            Integrator::Bundle => format!(
                "{} confined bundles, area bundles {} fully lit / {} penumbra / {} empty, {} shading points testing {:.1} cutting edges each (max {}), BSP {} nodes depth {}",
                stats["camera_bundles"]["confined"],
                stats["light_bundles"]["area_fully_lit"], stats["light_bundles"]["area_penumbra"], stats["light_bundles"]["area_empty"],
                stats["light_bundles"]["shading_points"],
                stats["light_bundles"]["edges_tested_mean"].as_f64().unwrap_or(0.0), stats["light_bundles"]["edges_tested_max"],
                stats["bsp"]["nodes"], stats["bsp"]["depth"]
            ),
        };
        eprintln!(
            "{name}: {w}×{h}, {detail}, {} triangles, {} lights: load {load_s:.3}s, render {render_s:.3}s, output {output_s:.3}s",
            desc.triangle_count(),
            desc.lights.len()
        );
    }
    if skipped > 0 {
        return Err(crate::Stopped(format!(
            "--time-limit {} s reached: {skipped} image tiles were not rendered and are black in the outputs written",
            a.time_limit.unwrap_or(0.0)
        ))
        .into());
    }
    Ok(())
}

/// The memory a render needs, estimated from its size before anything is allocated: the
/// scene as loaded, the render-time structures per triangle (for the bundle integrator the
/// flat triangles, BSP fragments with their edge lines and the per-view rectangles, about
/// 2 KiB; for the path tracer the triangles and BVH, about 0.4 KiB), and per pixel and output
/// the film and the tiles' sums (36 bytes for the bundle integrator, 32 for the path tracer).
fn estimated_bytes(desc: &SceneDesc, integrator: Integrator, outputs: usize) -> u64 {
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

/// The default memory limit: 80% of the machine's memory (`/proc/meminfo`), else 8 GiB.
fn default_memory_limit() -> f64 {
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

/// The most bundles `--bundle-graph` keeps.
const GRAPH_LIMIT: usize = 20_000;

/// Refuses, before allocating, a render whose estimated memory exceeds `--max-memory`.
fn check_memory(
    desc: &SceneDesc,
    integrator: Integrator,
    outputs: usize,
    limit: Option<f64>,
) -> anyhow::Result<()> {
    let limit_gib = match limit {
        Some(l) if l > 0.0 && l.is_finite() => l,
        Some(l) => {
            return Err(user(format!(
                "--max-memory {l}: expected a positive number of GiB"
            )))
        }
        None => default_memory_limit(),
    };
    let need = estimated_bytes(desc, integrator, outputs) as f64 / (1u64 << 30) as f64;
    if need > limit_gib {
        return Err(user(format!(
            "{}: this render needs about {need:.2} GiB ({} triangles, {}×{} pixels, {outputs} output(s)), over the memory limit of {limit_gib:.2} GiB: lower --width/--height or raise --max-memory",
            desc.file.display(),
            desc.triangle_count(),
            desc.camera.width,
            desc.camera.height
        )));
    }
    Ok(())
}
