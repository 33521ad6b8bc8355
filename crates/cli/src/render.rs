//! `bundletrace render`: options checked against the scene, the render, the outputs, the
//! statistics.

use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use film::{write_image, OutputFormat, ToneMap};
use scene::SceneDesc;

use bt_core::aov::Aov;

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

/// `--crop X,Y,W,H` checked against the `w × h` image.
fn parse_crop(text: &str, w: u32, h: u32) -> anyhow::Result<film::Crop> {
    let v: Vec<Option<u32>> = text.split(',').map(|p| p.trim().parse().ok()).collect();
    let [Some(x), Some(y), Some(width), Some(height)] = v[..] else {
        return Err(user(format!(
            "--crop {text}: expected X,Y,W,H (four whole numbers of pixels)"
        )));
    };
    let c = film::Crop {
        x,
        y,
        width,
        height,
    };
    c.check(w, h).map_err(|e| user(format!("--{e}")))?;
    Ok(c)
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
        let aov =
            match a.aovs.get(k) {
                None => None,
                Some(name) => Some(Aov::from_name(name).ok_or_else(|| {
                    user(format!("--aov {name}: expected one of {}", Aov::names()))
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
    // Large scene files are read on rayon's global pool: as many threads as the render uses.
    if let Some(n) = a.threads.filter(|&n| n > 0) {
        // Fails only if the pool exists already, which it cannot before the scene is read.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    let mut desc = load(a.scene.as_deref())?;
    let load_s = t_load.elapsed().as_secs_f64();
    let (w, h) = resolve_size(&desc, a.width, a.height)?;
    desc.camera.width = w;
    desc.camera.height = h;
    let crop = a.crop.as_deref().map(|c| parse_crop(c, w, h)).transpose()?;
    let cameras = match &a.cameras {
        Some(p) => scene::camera_path::load(p, &desc.camera).map_err(|e| user(e.to_string()))?,
        None => vec![desc.camera.clone()],
    };
    let frames = a.cameras.is_some();
    let (ow, oh) = crop.map_or((w, h), |c| (c.width, c.height));
    if !a.quiet {
        for warning in &desc.warnings {
            eprintln!("warning: {warning}");
        }
    }
    if integrator == Integrator::Bundle && !a.quiet && a.spp.is_some() {
        eprintln!("warning: --spp is for the reference tracer: the bundle integrator takes no samples (its accuracy is --quality)");
    }
    // One distinct image per distinct target kind.
    let mut kinds: Vec<Option<Aov>> = Vec::new();
    for (_, k) in &targets {
        if !kinds.contains(k) {
            kinds.push(*k);
        }
    }
    let request = bt_render::Request {
        integrator: match integrator {
            Integrator::Bundle => bt_render::Integrator::Bundle,
            Integrator::Reference => bt_render::Integrator::Reference,
        },
        outputs: kinds.clone(),
        quality,
        spp: a.spp,
        max_bounces: a.max_bounces,
        seed: a.seed,
        threads: a.threads,
        crop,
    };
    let passes = match integrator {
        Integrator::Bundle => 1,
        Integrator::Reference => kinds.len() as u64,
    };
    let bar = if !a.quiet && std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(
            u64::from(ow) * u64::from(oh) * passes * cameras.len() as u64,
        );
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
    bt_render::check_memory(&desc, &request, a.max_memory).map_err(|e| {
        user(if e.0.starts_with("max memory") {
            e.0.replacen("max memory", "--max-memory", 1)
        } else {
            format!("{e} (--width/--height, --max-memory)")
        })
    })?;
    let t_render = Instant::now();
    let deadline = a
        .time_limit
        .map(|s| t_render + std::time::Duration::from_secs_f64(s));
    let stop = || deadline.is_some_and(|d| Instant::now() >= d);
    let graph = a
        .bundle_graph
        .as_ref()
        .map(|_| bt_core::bundle_graph::BundleGraph::new(GRAPH_LIMIT));
    let controls = bt_render::Controls {
        progress: &progress,
        stop: &stop,
        graph: graph.as_ref(),
    };
    let tone = ToneMap {
        exposure: a.exposure,
        gamma: a.gamma,
        srgb: a.srgb,
    };
    let prepared = bt_render::Prepared::new(desc);
    let mut all_stats = Vec::with_capacity(cameras.len());
    let (mut skipped, mut output_s) = (0, 0.0);
    let mut settings = None;
    for (frame, camera) in cameras.iter().enumerate() {
        let rendered = prepared
            .render(camera, &request, &controls)
            .map_err(|e| user(e.0))?;
        let mut stats = rendered.stats;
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
            stats["bundle_graph"] = counts.into();
        }
        skipped += rendered.tiles_skipped;
        settings = Some(rendered.settings);
        let t_out = Instant::now();
        for (path, kind) in &targets {
            let k = kinds
                .iter()
                .position(|x| x == kind)
                .expect("every target kind was rendered");
            let path = if frames {
                scene::camera_path::frame_file(path, frame)
            } else {
                path.clone()
            };
            write_image(&rendered.films[k], &path, &tone).map_err(|e| user(e.to_string()))?;
        }
        output_s += t_out.elapsed().as_secs_f64();
        if frames {
            stats["frame"] = frame.into();
        }
        all_stats.push(stats);
    }
    let desc = prepared.desc();
    let settings = settings.expect("a camera path holds at least one camera");
    let (spp, max_bounces) = (settings.spp, settings.max_bounces);
    bar.finish_and_clear();
    let render_s = t_render.elapsed().as_secs_f64() - output_s;
    let mut stats = all_stats.last().cloned().unwrap_or_default();
    stats["time_s"]["load"] = load_s.into();
    stats["time_s"]["output"] = output_s.into();
    let name = request.integrator.name();
    if let Some(p) = &a.stats {
        // One object for one image; with a camera path, {"frames": [one per frame]}.
        let value = if frames {
            serde_json::json!({ "frames": all_stats })
        } else {
            stats.clone()
        };
        let text = serde_json::to_string_pretty(&value).context("serialising statistics")?;
        std::fs::write(p, text + "\n")
            .map_err(|e| user(format!("{}: cannot write: {e}", p.display())))?;
    }
    if !a.quiet {
        let detail = match integrator {
            Integrator::Reference => format!("{spp} spp, max_bounces {max_bounces}"),
            Integrator::Bundle => format!(
                "{} triangles rendered (flat regions merged), {} confined bundles, area bundles {} fully lit / {} penumbra / {} empty, {} shading points testing {:.1} cutting edges each (max {}), BSP {} nodes depth {}",
                stats["remesh"]["triangles_out"],
                stats["camera_bundles"]["confined"],
                stats["light_bundles"]["area_fully_lit"], stats["light_bundles"]["area_penumbra"], stats["light_bundles"]["area_empty"],
                stats["light_bundles"]["shading_points"],
                stats["light_bundles"]["edges_tested_mean"].as_f64().unwrap_or(0.0), stats["light_bundles"]["edges_tested_max"],
                stats["bsp"]["nodes"], stats["bsp"]["depth"]
            ),
        };
        let frames = if frames {
            format!("{} frames, last: ", cameras.len())
        } else {
            String::new()
        };
        eprintln!(
            "{name}: {frames}{ow}×{oh}, {detail}, {} triangles, {} lights: load {load_s:.3}s, render {render_s:.3}s, output {output_s:.3}s",
            desc.triangle_count(),
            desc.light_count()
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

/// The most bundles `--bundle-graph` keeps.
const GRAPH_LIMIT: usize = 20_000;
