//! Textured surfaces (issue 17): the bundle integrator integrates textures over each piece's
//! footprint (`bt_core::texturing`). Checked against an independent supersampling of the
//! pixel footprints, against the reference path tracer (which reads textures per hit), and
//! against Mitsuba 3's own renders of the same file.

mod common;

use std::path::{Path, PathBuf};

use bt_core::integrator::{render, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::Quality;
use glam::DVec3;
use rayon::prelude::*;
use scene::SceneDesc;

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/textures")
}

fn load(name: &str, width: u32, height: u32) -> SceneDesc {
    let mut d = scene::load_scene(&scenes().join(name)).unwrap();
    d.camera.width = width;
    d.camera.height = height;
    d
}

fn bundle_image(d: &SceneDesc, max_bounces: u32) -> film::Film {
    let p = PreparedScene::new(d);
    let outputs = [Output::Radiance];
    bt_core::integrator::render_bounces(
        &p,
        &d.camera,
        &outputs,
        &Quality::DEFAULT,
        max_bounces,
        &|_| {},
    )
    .0
    .remove(0)
}

/// A checkerboard floor to the horizon under a directional light: every pixel is the floor's
/// texture averaged over the pixel's footprint times a constant, so the bundle image can be
/// checked pixel by pixel against a dense stratified supersampling of each footprint
/// (160 × 160 jittered rays per pixel through `Texture::eval`), within 1% of the checkers'
/// contrast — at the horizon too, where a pixel covers hundreds of checks.
#[test]
fn a_checkerboard_to_the_horizon_is_filtered_exactly() {
    let d = load("checker_horizon.xml", 96, 54);
    let ours = common::direct_image(&d);
    let scene::PunctualLight::Directional {
        direction,
        irradiance,
    } = d.punctual[0]
    else {
        panic!("the scene's light is directional")
    };
    let e = irradiance.x * (-direction.normalize()).dot(DVec3::Y);
    let material = &d.materials[d.meshes[0].material];
    let texture = material.textures.reflectance.as_ref().unwrap();
    let (c0, c1) = (texture.texel(0, 0).x, texture.texel(1, 0).x);
    let contrast = (c0 - c1) * e / std::f64::consts::PI;
    let flat = scene::flat::triangles(&d);
    let map = flat[0].uv.unwrap();
    let cam = &d.camera;
    let n = 160;
    let truth: Vec<f64> = (0..cam.width * cam.height)
        .into_par_iter()
        .map(|i| {
            let (px, py) = (i % cam.width, i / cam.width);
            // A fixed low-discrepancy jitter per stratum (deterministic).
            let mut sum = 0.0;
            let mut seed = u64::from(i) * 0x9e37_79b9_7f4a_7c15 + 1;
            let mut next = || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 11) as f64 / (1u64 << 53) as f64
            };
            for a in 0..n {
                for b in 0..n {
                    let x = f64::from(px) + (f64::from(a) + next()) / f64::from(n);
                    let y = f64::from(py) + (f64::from(b) + next()) / f64::from(n);
                    let dir = cam.ray_direction(x, y);
                    if dir.y >= 0.0 {
                        continue;
                    }
                    let t = -cam.position.y / dir.y;
                    let hit = cam.position + dir * t;
                    if hit.x.abs() > 200.0 || hit.z.abs() > 200.0 {
                        continue;
                    }
                    sum += texture.eval(map.at(hit)).x;
                }
            }
            sum / f64::from(n * n) * e / std::f64::consts::PI
        })
        .collect();
    let mut worst: (f64, u32) = (0.0, 0);
    for (i, &t) in truth.iter().enumerate() {
        let err = (f64::from(ours.pixels[i][0]) - t).abs() / contrast;
        if err > worst.0 {
            worst = (err, i as u32);
        }
    }
    eprintln!(
        "checkerboard: largest error {:.3}% of the contrast at pixel ({}, {})",
        worst.0 * 100.0,
        worst.1 % cam.width,
        worst.1 / cam.width
    );
    assert!(
        worst.0 < 0.01,
        "a pixel is off by {:.2}% of the contrast",
        worst.0 * 100.0
    );
    // And the reference path tracer, which reads the texture per hit, agrees within its noise.
    let o = common::oracle(&d, 1024, 1, [3, 4]);
    common::assert_agrees("checkerboard", &ours, &o, 2e-3, 1.3);
}

/// Bitmaps (bilinear and nearest, repeating and mirrored, transformed by `to_uv`), a
/// checkerboard on an OBJ's `vt` and a textured rough conductor agree with the reference path
/// tracer, with direct light and with two bounces; so does a textured glTF model (embedded
/// images, samplers, `KHR_texture_transform`, a metallic-roughness map).
#[test]
fn textured_scenes_agree_with_the_reference_tracer() {
    let agreement = |d: &SceneDesc, bounces: u32, label: &str| {
        let ours = bundle_image(d, bounces);
        let o = common::oracle(d, 512, bounces, [5, 6]);
        let a = common::agreement(&ours, &o, &common::near_lights(d));
        eprintln!(
            "{label}, {bounces} bounce(s): mean {:+.3}% of {:.4}, rms {:.2e} vs noise {:.2e}",
            (a.mean / a.oracle_mean - 1.0) * 100.0,
            a.oracle_mean,
            a.rms,
            a.noise
        );
        a
    };
    for name in ["textured.xml", "textured.gltf"] {
        let d = load(name, 80, 60);
        let a = agreement(&d, 1, name);
        assert!(
            a.relative_mean_error() < 3e-3,
            "{name}: mean {} vs {}",
            a.mean,
            a.oracle_mean
        );
        assert!(
            a.rms < 1.3 * a.noise,
            "{name}: rms {} vs noise {}",
            a.rms,
            a.noise
        );
    }
    // Two bounces: the gathers' own error (contact shadows, light reflected by the glossy box
    // onto the floor) is above the tracer's noise here with or without textures; textures
    // must not add much to it. The bias is the RMS difference with the tracer's noise taken
    // out. Measured (session 13, after glossy fields spread the lobe over their cells): mean
    // +0.08%, bias 8.8e-4 (1.5% of the mean); untextured (each texture replaced by its mean)
    // 2.9e-4. Before, rms 2.05e-3 and 1.4e-3 (with noise), and the test asked for a ratio
    // under 2; the untextured error fell further than the textured one, so the bound is now
    // twice the untextured bias plus 1% of the mean (1.2e-3), below the old one (2.8e-3).
    let d = load("textured.xml", 80, 60);
    let a = agreement(&d, 2, "textured.xml");
    let plain = agreement(&untextured(&d), 2, "textured.xml untextured");
    assert!(
        a.relative_mean_error() < 1e-2,
        "mean {} vs {}",
        a.mean,
        a.oracle_mean
    );
    let bias = |a: &common::Agreement| (a.rms * a.rms - a.noise * a.noise).max(0.0).sqrt();
    assert!(
        bias(&a) < 2.0 * bias(&plain) + 0.01 * a.oracle_mean,
        "bias {} vs untextured {}",
        bias(&a),
        bias(&plain)
    );
}

/// `d` with every textured parameter replaced by the texture's mean.
fn untextured(d: &SceneDesc) -> SceneDesc {
    let mut p = d.clone();
    let mean = |t: &scene::texture::Texture| {
        let (w, h) = t.size();
        t.block_integral(0, i64::from(w), 0, i64::from(h)) / f64::from(w * h)
    };
    for m in &mut p.materials {
        let values = scene::texture::TextureValues {
            reflectance: m.textures.reflectance.as_ref().map(mean),
            specular: m.textures.specular.as_ref().map(mean),
            alpha: m.textures.alpha.as_ref().map(|a| a.of(mean(&a.texture))),
        };
        m.bsdf = m.bsdf.with_values(&values).into_owned();
        m.textures = Default::default();
    }
    p
}

/// `scenes/textures/textured.xml` against Mitsuba 3's own render of the same file
/// (`llvm_ad_rgb`, 16,384 stratified samples per pixel, stored by `bench/texture_bench.py`):
/// direct light and two bounces within 0.5% of its mean, the per-pixel RMSE at its noise.
#[test]
fn a_textured_mitsuba_scene_agrees_with_mitsuba() {
    for (bounces, file) in [(1, "mitsuba_d1.exr"), (2, "mitsuba_d2.exr")] {
        let d = load("textured.xml", 160, 120);
        let ours = bundle_image(&d, bounces);
        let theirs = film::input::read_image(&scenes().join(file)).unwrap();
        assert_eq!((theirs.width, theirs.height), (160, 120));
        let (rel, rmse) = common::against_image(&ours, &theirs);
        eprintln!(
            "textured.xml, {bounces} bounce(s), against Mitsuba: mean {rel:+.3e}, RMSE {rmse:.2e}"
        );
        assert!(rel.abs() < 5e-3, "mean {rel:+.2e} off Mitsuba's");
        assert!(rmse < 3e-3, "RMSE {rmse:.2e}");
    }
}

/// The albedo AOV of a textured surface is the texture averaged over each pixel piece: on
/// the checkerboard floor seen head-on from far above, a pixel straddling four checks reads
/// their area-weighted mean, and the image's mean is the texture's mean.
#[test]
fn the_albedo_aov_is_the_filtered_texture() {
    let mut d = load("checker_horizon.xml", 64, 64);
    d.camera = scene::Camera::look_at(
        DVec3::new(0.0, 10.0, 0.0),
        DVec3::ZERO,
        DVec3::NEG_Z,
        60.0,
        64,
        64,
    )
    .unwrap();
    let p = PreparedScene::new(&d);
    let (films, _) = render(
        &p,
        &d.camera,
        &[Output::Aov(bt_core::aov::Aov::Albedo)],
        &Quality::LOW,
        &|_| {},
    );
    let mean = films[0].mean()[0];
    // Checks of one unit, 0.8 and 0.1: over the 11.5-unit square seen, close to 0.45.
    assert!((mean - 0.45).abs() < 0.01, "albedo mean {mean}");
}
