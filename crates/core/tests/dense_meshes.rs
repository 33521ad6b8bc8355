//! A real scan (the nefertiti bust, 99,938 triangles, smooth vertex normals as Mitsuba
//! computes them) against Mitsuba 3's own render of the same file: every pixel finite, the
//! mean and the per-pixel error within what pixel groups cost. Regressions: pieces along one
//! line in a pixel made a hull of no area (0/0: 17 NaN pixels at 256²), and a pixel whose
//! shading normals span a smoothed crease was shaded at one point below the light's horizon
//! (black against Mitsuba's 0.78).

use std::path::Path;

use bt_core::integrator::{render, Output, RenderStats};
use bt_core::prepared::PreparedScene;
use bt_core::shading::Quality;

/// 16 × 16 exact shading points per pixel, unrefined: the truth the windows are held to (its
/// render matches the reference path tracer to its noise).
const TRUTH: Quality = Quality {
    shading_grid: 16,
    max_refine: 0,
    ..Quality::DEFAULT
};

/// The largest difference of a pixel of `ours` from `truth` (the mean over its channels), and
/// the range of `truth`'s first channel.
fn compare(ours: &film::Film, truth: &film::Film) -> (f32, (f32, f32)) {
    let (mut worst, mut dark, mut bright) = (0.0f32, f32::INFINITY, 0.0f32);
    for (a, b) in ours.pixels.iter().zip(&truth.pixels) {
        worst = worst.max((0..3).map(|k| (a[k] - b[k]).abs()).sum::<f32>() / 3.0);
        dark = dark.min(b[0]);
        bright = bright.max(b[0]);
    }
    (worst, (dark, bright))
}

/// The radiance of window `(x, y, width, height)` of `d`'s image at quality `q`, direct
/// light only, and the render's statistics.
fn render_window(
    p: &PreparedScene,
    d: &scene::SceneDesc,
    q: &Quality,
    (x, y, width, height): (u32, u32, u32, u32),
) -> (film::Film, RenderStats) {
    let controls = bt_core::integrator::Controls {
        progress: &|_| {},
        stop: &|| false,
        graph: None,
        crop: Some(film::Crop {
            x,
            y,
            width,
            height,
        }),
    };
    let (mut films, stats) =
        bt_core::integrator::render_with(p, &d.camera, &[Output::Radiance], q, 1, &controls);
    (films.remove(0), stats)
}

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
    // Measured: RMSE 2.0e-3, largest 0.088, mean +7e-5 (Mitsuba's own noise at 8,281 spp is
    // part of it; session 9: 2.7e-3 and 0.17, before pixel groups integrated over their
    // pieces with their mean normal). Before the two fixes: NaN, and RMSE 7.1e-3 with a pixel
    // off by 0.78.
    assert!(rel.abs() < 1e-3, "mean {rel:+.2e} off Mitsuba's");
    assert!(rmse < 4e-3, "RMSE {rmse:.2e}");
    assert!(worst < 0.3, "a pixel off by {worst}");
    // Pixel groups shade several pieces at once on a dense mesh.
    assert!(stats.light.pieces > 2 * stats.light.groups);
}

/// Pixel groups integrate over their pieces, not over their hull; a group's pieces agree on
/// which side of their planes the light lies; a diffuse group is shaded with its pieces' mean
/// normal; and a penumbra narrower than a piece is refined as a shadow's edge. In three
/// windows of the scan at 256² and the default quality — its crown, its cheek, the contact
/// shadow where its base meets the floor — every pixel must agree with 16 × 16 shading points
/// per pixel (each an exact light bundle; that render matches the reference path tracer to
/// its noise). Before, in turn: a refined group weighted a quarter of its hull by the value at
/// a point moved onto a folded triangle facing away from the light, for a quarter of the
/// pixel that was mostly another surface (refining took a pixel from 0.257 to 0.189; the
/// tracer: 0.258); a group's centroid normal was 12% off its pieces' mean cosine (0.256
/// against 0.283); five agreeing points missed a contact shadow narrower than the pixel (0.268
/// against 0.251); a piece whose shading normals face the eye at some of its corners and away
/// at others (the BSDF is zero past the view's horizon) was shaded at one point — the
/// largest difference in the cheek's window 0.0108, then 0.0014; the crown's silhouette 0.0075,
/// then 0.0062 (the others: 0.0002 and 0.0029). Session 16 tightened the area bundles' hulls
/// (fewer stable margins from occluders that can hide nothing refine pieces by accident) and
/// refines a piece whose horizon cuts the light as curved: on the chest's terminator, with
/// the light straddling the shading normal's horizon, a pixel's value halves between its
/// corners; the largest difference in that window is 0.0001 with the rule and 0.0025 without
/// (its own bound, 0.0008, fails without). Now: crown 0.0003, cheek 0.0020, contact shadow
/// 0.0029, silhouette 0.0062.
#[test]
fn pixel_groups_converge_to_the_pixel_integral() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/nefertiti");
    let d = scene::load_scene(&root.join("scene.xml")).unwrap();
    assert_eq!((d.camera.width, d.camera.height), (256, 256));
    let p = PreparedScene::new(&d);
    let render = |q: &Quality, w| render_window(&p, &d, q, w).0;
    for (name, window, bound) in [
        ("crown", (118, 42, 12, 12), 0.008),
        ("cheek", (100, 120, 8, 8), 0.008),
        ("contact shadow", (106, 218, 16, 6), 0.008),
        ("silhouette", (82, 40, 10, 40), 0.008),
        ("terminator", (126, 172, 12, 10), 0.0008),
    ] {
        let (ours, truth) = (render(&Quality::DEFAULT, window), render(&TRUTH, window));
        let (worst, _) = compare(&ours, &truth);
        eprintln!("{name}: largest difference {worst:.4} from 16 × 16 points per pixel");
        assert!(worst < bound, "{name}: a pixel off by {worst}");
    }
}

/// The corner rule: whole pixels of the wall in the bust's wide penumbra are integrated from
/// their centres and their shared corners (`Shader::corner_rule`), and must agree with 16 × 16
/// exact shading points per pixel. Measured: largest difference 5.6e-7 (the centre alone, the
/// midpoint rule: 3.0e-5, so the bound fails without the corners), 521 shading points for the
/// 240 whole pixels the crop's tiles shade by the rule (about 2.2 a pixel). Since session 15 a
/// refused 4 × 4 coarse cell tries its 2 × 2 quarters first, which take most of these tiles
/// (12 pixels by the corner rule, 58 coarse cells, 293 shading points; largest difference
/// 3.3e-6): both rules are held to the same bound here.
#[test]
fn the_corner_rule_integrates_a_wide_penumbra() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/nefertiti");
    let d = scene::load_scene(&root.join("scene.xml")).unwrap();
    let p = PreparedScene::new(&d);
    let area = (196, 146, 12, 6);
    let render = |q: &Quality| render_window(&p, &d, q, area);
    let ((ours, stats), (truth, _)) = (render(&Quality::DEFAULT), render(&TRUTH));
    let (worst, (dark, bright)) = compare(&ours, &truth);
    let cells = stats.light.corner_cells;
    // Each coarse cell covers at least 2 × 2 pixels.
    let lattice = 4 * stats.light.coarse_cells;
    let pixels = area.2 * area.3;
    eprintln!(
        "wall penumbra: largest difference {worst:.1e} from 16 × 16 points per pixel; {cells} \
         pixels by the corner rule and at least {lattice} by coarse cells ({pixels} in the \
         window), {} shading points; truth {dark:.4}..{bright:.4}",
        stats.light.shading_points
    );
    // The window spans the umbra's edge and the penumbra (the light varies across it).
    assert!(
        dark < 0.02 && bright > 0.05,
        "the window is not in a penumbra"
    );
    assert!(cells > 0, "the corner rule took no pixel");
    assert!(
        cells + lattice >= u64::from(pixels / 2),
        "the corner rule took {cells} pixels, coarse cells {lattice}"
    );
    assert!(worst < 5e-6, "a pixel off by {worst}");
}

/// Coarse cells: 4 × 4 whole pixels on one triangle, shaded from the 3 × 3 lattice of their
/// corners, edge midpoints and centre (`Shader::coarse_cell`), on the lit floor before the bust
/// and on the wall where its shadow's umbra meets the penumbra, against 16 × 16 exact shading
/// points per pixel. Measured: largest difference 5.0e-6 / 9.1e-6 (each coarse cell's 16
/// pixels given its centre's value instead: 8.8e-3 on the floor).
#[test]
fn coarse_cells_follow_the_light_across_a_floor_and_a_shadow() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/nefertiti");
    let d = scene::load_scene(&root.join("scene.xml")).unwrap();
    let p = PreparedScene::new(&d);
    let render = |q: &Quality, w| render_window(&p, &d, q, w);
    for (name, window) in [
        ("lit floor", (32, 200, 16, 16)),
        ("wall shadow", (200, 160, 16, 16)),
    ] {
        let ((ours, stats), (truth, _)) =
            (render(&Quality::DEFAULT, window), render(&TRUTH, window));
        let (worst, (dark, bright)) = compare(&ours, &truth);
        let coarse = stats.light.coarse_cells;
        eprintln!(
            "{name}: largest difference {worst:.1e} from 16 × 16 points per pixel; {coarse} \
             coarse cells, {} shading points; truth {dark:.4}..{bright:.4}",
            stats.light.shading_points
        );
        assert!(coarse >= 4, "{name}: {coarse} coarse cells");
        assert!(worst < 5e-5, "{name}: a pixel off by {worst}");
    }
}
