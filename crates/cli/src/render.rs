//! `bundletrace render`: options checked against the scene, the render, the outputs, the
//! statistics.

use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use film::{write_image, OutputFormat, ToneMap};
use scene::SceneDesc;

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
    if a.spp == Some(0) {
        return Err(user("--spp 0: expected at least 1 sample per pixel"));
    }
    let integrator = a.integrator.unwrap_or(Integrator::Reference);
    if integrator == Integrator::Bundle {
        return Err(user(
            "--integrator bundle: the bundle integrator is not implemented yet in this version; use --integrator reference",
        ));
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
    let threads = a.threads.unwrap_or(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| user(format!("--threads {threads}: {e}")))?;
    let settings = reference::Settings {
        spp,
        max_bounces,
        seed: a.seed,
        quantity: reference::Quantity::Radiance,
    };
    let bar = if !a.quiet && std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(u64::from(w) * u64::from(h));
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
    let t_render = Instant::now();
    let film = pool.install(|| reference::render(&desc, &settings, &|n| bar.inc(n)));
    bar.finish_and_clear();
    let render_s = t_render.elapsed().as_secs_f64();
    let t_out = Instant::now();
    let tone = ToneMap {
        exposure: a.exposure,
        gamma: a.gamma,
        srgb: a.srgb,
    };
    for o in &a.outputs {
        write_image(&film, o, &tone).map_err(|e| user(e.to_string()))?;
    }
    let output_s = t_out.elapsed().as_secs_f64();
    let stats = serde_json::json!({
        "integrator": "reference",
        "scene": desc.file.display().to_string(),
        "width": w,
        "height": h,
        "spp": spp,
        "max_bounces": max_bounces,
        "seed": a.seed,
        "threads": pool.current_num_threads(),
        "triangles": desc.triangle_count(),
        "lights": desc.lights.len(),
        "time_s": { "load": load_s, "render": render_s, "output": output_s },
        "mean_rgb": film.mean(),
    });
    if let Some(p) = &a.stats {
        let text = serde_json::to_string_pretty(&stats).context("serialising statistics")?;
        std::fs::write(p, text + "\n")
            .map_err(|e| user(format!("{}: cannot write: {e}", p.display())))?;
    }
    if !a.quiet {
        eprintln!(
            "reference: {w}×{h}, {spp} spp, max_bounces {max_bounces}, {} triangles, {} lights: load {load_s:.3}s, render {render_s:.3}s, output {output_s:.3}s",
            desc.triangle_count(),
            desc.lights.len()
        );
    }
    Ok(())
}
