//! A real scan (the nefertiti bust, 99,938 triangles, smooth vertex normals as Mitsuba
//! computes them) against Mitsuba 3's own render of the same file: every pixel finite, the
//! mean and the per-pixel error within what pixel groups cost. Regressions: pieces along one
//! line in a pixel made a hull of no area (0/0: 17 NaN pixels at 256²), and a pixel whose
//! shading normals span a smoothed crease was shaded at one point below the light's horizon
//! (black against Mitsuba's 0.78).

use std::path::Path;

use bt_core::integrator::{render, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::Quality;

#[test]
fn a_scanned_bust_agrees_with_mitsuba_pixel_by_pixel() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/nefertiti");
    let mut d = scene::load_scene(&root.join("scene.xml")).unwrap();
    d.camera.width = 192;
    d.camera.height = 192;
    let p = PreparedScene::new(&d);
    let (films, stats) = render(&p, &d.camera, &[Output::Radiance], &Quality::LOW, &|_| {});
    let ours = &films[0];
    let theirs = film::input::read_image(&root.join("mitsuba_192.exr")).unwrap();
    assert_eq!((theirs.width, theirs.height), (192, 192));
    let (mut sq, mut worst, mut a, mut b) = (0.0, 0.0f64, 0.0, 0.0);
    for (p, q) in ours.pixels.iter().zip(&theirs.pixels) {
        for k in 0..3 {
            assert!(p[k].is_finite(), "a pixel is not finite");
            let (x, y) = (f64::from(p[k]), f64::from(q[k]));
            sq += (x - y) * (x - y);
            worst = worst.max((x - y).abs());
            a += x;
            b += y;
        }
    }
    let n = (ours.pixels.len() * 3) as f64;
    let rmse = (sq / n).sqrt();
    let rel = (a - b) / b;
    eprintln!(
        "nefertiti 192² low: RMSE {rmse:.2e}, largest {worst:.3}, mean {rel:+.2e}; {} groups of {} pieces",
        stats.light.groups, stats.light.pieces
    );
    // Measured: RMSE 2.7e-3, largest 0.17, mean +7e-5 (Mitsuba's own noise at 8,281 spp is
    // part of it). Before the two fixes: NaN, and RMSE 7.1e-3 with a pixel off by 0.78.
    assert!(rel.abs() < 1e-3, "mean {rel:+.2e} off Mitsuba's");
    assert!(rmse < 4e-3, "RMSE {rmse:.2e}");
    assert!(worst < 0.3, "a pixel off by {worst}");
    // Pixel groups shade several pieces at once on a dense mesh.
    assert!(stats.light.pieces > 2 * stats.light.groups);
}
