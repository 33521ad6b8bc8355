//! Helpers shared by the integration tests that compare the bundle integrator with the
//! reference path tracer.

#![allow(dead_code)]

use film::Film;
use scene::SceneDesc;

/// Pixels within 2.5 pixels of a light seen directly, left out of per-pixel comparisons
/// with two oracle images: there a few pixels hold nearly all of the oracle's variance (a
/// light of radiance 300 a pixel wide), so two seeds' difference is an estimate of it with
/// a handful of degrees of freedom. On pillars at 48², seeds 11 and 12 put the RMS
/// difference at 1.8× their own spread; 32 seeds agree with the bundle image there within
/// 1.3 standard errors (issue 13). The oracle is unbiased at lights' silhouettes
/// (`crates/reference/tests/stratification.rs`).
pub fn near_lights(d: &SceneDesc) -> Vec<bool> {
    let cam = &d.camera;
    let pixel_angle = cam.pixel_pitch();
    let mut out = Vec::new();
    for y in 0..cam.height {
        for x in 0..cam.width {
            let dir = cam
                .ray_direction(f64::from(x) + 0.5, f64::from(y) + 0.5)
                .normalize();
            out.push(d.lights.iter().any(|l| {
                let to = l.center - cam.position;
                let dist = to.length();
                let angle = to.normalize().dot(dir).clamp(-1.0, 1.0).acos();
                angle < (l.radius / dist).asin() + 2.5 * pixel_angle
            }));
        }
    }
    out
}

/// Mean over pixels and channels.
pub fn mean(f: &Film) -> f64 {
    f.mean().iter().sum::<f64>() / 3.0
}

/// Two path-tracer images of `d` (the given seeds) at `spp` with `max_bounces`.
pub fn oracle(d: &SceneDesc, spp: u32, max_bounces: u32, seeds: [u64; 2]) -> [Film; 2] {
    seeds.map(|seed| {
        let s = reference::Settings {
            spp,
            max_bounces,
            seed,
            quantity: reference::Quantity::Radiance,
        };
        reference::render(d, &s, &|_| {})
    })
}

/// How image `b` differs from two oracle images away from `skip`ped pixels: the per-pixel
/// RMS difference from the oracles' mean, the oracles' own noise (the RMS of half their
/// difference, which has the variance of their mean) and the means of `b` and the oracles.
pub struct Agreement {
    /// RMS of `b − (o1 + o2)/2`.
    pub rms: f64,
    /// RMS of `(o1 − o2)/2`.
    pub noise: f64,
    /// Mean of `b`.
    pub mean: f64,
    /// Mean of the oracles.
    pub oracle_mean: f64,
}

impl Agreement {
    /// The relative error of the mean.
    pub fn relative_mean_error(&self) -> f64 {
        (self.mean - self.oracle_mean).abs() / self.oracle_mean
    }
}

/// [`Agreement`] of `b` with `o` over the pixels not in `skip`.
pub fn agreement(b: &Film, o: &[Film; 2], skip: &[bool]) -> Agreement {
    let (mut bias, mut noise, mut n, mut sb, mut so) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in (0..b.pixels.len()).filter(|&i| !skip[i]) {
        for ch in 0..3 {
            let (x, y1, y2) = (
                f64::from(b.pixels[i][ch]),
                f64::from(o[0].pixels[i][ch]),
                f64::from(o[1].pixels[i][ch]),
            );
            bias += (x - (y1 + y2) / 2.0).powi(2);
            noise += ((y1 - y2) / 2.0).powi(2);
            sb += x;
            so += (y1 + y2) / 2.0;
            n += 1.0;
        }
    }
    Agreement {
        rms: (bias / n).sqrt(),
        noise: (noise / n).sqrt(),
        mean: sb / n,
        oracle_mean: so / n,
    }
}

/// The area bundles, per light, of a small square region (half-side 1e-3) around `x` on a
/// horizontal surface, triangle `source`, seen from `eye`.
pub fn bundles_at(
    p: &bt_core::prepared::PreparedScene,
    source: u32,
    x: glam::DVec3,
    eye: glam::DVec3,
) -> Vec<bt_core::area_bundle::AreaBundle> {
    use glam::DVec3;
    let e = 1e-3;
    let region = [
        x + DVec3::new(-e, 0.0, -e),
        x + DVec3::new(-e, 0.0, e),
        x + DVec3::new(e, 0.0, e),
        x + DVec3::new(e, 0.0, -e),
    ];
    (0..p.lights.len() as u32)
        .map(|l| bt_core::area_bundle::area_bundle(p, source, &region, eye, l))
        .collect()
}

/// Asserts that `b` agrees with the two oracle images `o` over every pixel: the mean within
/// `mean_tol` (relative), the per-pixel RMS difference within `noise_factor` times the
/// oracles' own noise ([`agreement`]).
pub fn assert_agrees(label: &str, b: &Film, o: &[Film; 2], mean_tol: f64, noise_factor: f64) {
    let a = agreement(b, o, &vec![false; b.pixels.len()]);
    assert!(
        a.relative_mean_error() < mean_tol,
        "{label}: mean {} vs {}",
        a.mean,
        a.oracle_mean
    );
    assert!(
        a.rms < noise_factor * a.noise,
        "{label}: rms {} vs noise {}",
        a.rms,
        a.noise
    );
}

/// The bundle integrator's image of `d` (direct light, default quality).
pub fn direct_image(d: &SceneDesc) -> Film {
    let p = bt_core::prepared::PreparedScene::new(d);
    let outputs = [bt_core::integrator::Output::Radiance];
    let q = bt_core::shading::Quality::DEFAULT;
    bt_core::integrator::render(&p, &d.camera, &outputs, &q, &|_| {})
        .0
        .remove(0)
}

/// The relative difference of the means and the per-pixel RMSE of `ours` against another
/// renderer's image `theirs` of the same size (Mitsuba's, stored beside a scene).
pub fn against_image(ours: &Film, theirs: &Film) -> (f64, f64) {
    assert_eq!((ours.width, ours.height), (theirs.width, theirs.height));
    let (mut sq, mut a, mut b) = (0.0, 0.0, 0.0);
    for (p, q) in ours.pixels.iter().zip(&theirs.pixels) {
        for k in 0..3 {
            let (x, y) = (f64::from(p[k]), f64::from(q[k]));
            sq += (x - y) * (x - y);
            a += x;
            b += y;
        }
    }
    ((a - b) / b, (sq / (ours.pixels.len() * 3) as f64).sqrt())
}
