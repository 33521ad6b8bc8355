//! Light reflected more than once (issue 5): gather bundles for diffuse and glossy surfaces,
//! with mirrors, against the reference path tracer; energy; threads.

mod common;

use bt_core::integrator::{render_bounces, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::Quality;
use common::{agreement, mean, near_lights, oracle};
use film::Film;
use glam::DVec3;
use scene::{Bsdf, Rgb, SceneDesc};

fn repo(p: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p)
}

fn load(file: &str, w: u32, h: u32) -> SceneDesc {
    let mut d = scene::load_scene(&repo(file)).unwrap();
    d.camera.width = w;
    d.camera.height = h;
    d.validate().unwrap();
    d
}

fn image(d: &SceneDesc, q: &Quality, bounces: u32) -> Film {
    let p = PreparedScene::new(d);
    render_bounces(&p, &d.camera, &[Output::Radiance], q, bounces, &|_| {})
        .0
        .remove(0)
}

/// The bundle image with `bounces` against the oracle's: the mean relative error under
/// `mean_tol`, the per-pixel RMS difference under the oracle's noise plus `grid` times the
/// mean (the gather grid's documented error), and the light reflected more than once a real
/// part of the image (so that leaving it out fails).
fn check(file: &str, bounces: u32, mean_tol: f64, grid: f64) -> common::Agreement {
    check_scene(file, &load(file, 48, 48), bounces, mean_tol, grid)
}

/// [`check`] for a scene already loaded (`file` names it).
fn check_scene(
    file: &str,
    d: &SceneDesc,
    bounces: u32,
    mean_tol: f64,
    grid: f64,
) -> common::Agreement {
    let d = d.clone();
    let b = image(&d, &Quality::DEFAULT, bounces);
    let direct = image(&d, &Quality::DEFAULT, 1);
    let o = oracle(&d, 1024, bounces, [11, 12]);
    let skip = near_lights(&d);
    let a = agreement(&b, &o, &skip);
    let rel = a.relative_mean_error();
    let share = 1.0 - mean(&direct) / mean(&b);
    eprintln!(
        "{file} max_bounces {bounces}: mean {:.5} vs oracle {:.5} ({rel:.2e}); rms {:.3e} vs noise {:.3e}; interreflection {:.1}% of the mean",
        a.mean,
        a.oracle_mean,
        a.rms,
        a.noise,
        100.0 * share
    );
    assert!(
        share > 0.05,
        "{file}: interreflection is {share} of the image"
    );
    assert!(rel < mean_tol, "{file}: mean relative error {rel}");
    assert!(
        a.rms < 1.3 * a.noise + grid * a.oracle_mean,
        "{file}: rms {} vs oracle noise {} + grid error {}",
        a.rms,
        a.noise,
        grid * a.oracle_mean
    );
    a
}

#[test]
fn the_cornell_box_with_two_bounces_agrees_with_the_reference_tracer() {
    check("scenes/cornell/scene.xml", 2, 1e-2, 0.02);
}

#[test]
fn the_cornell_box_with_three_bounces_agrees_with_the_reference_tracer() {
    check("scenes/cornell/scene.xml", 3, 1e-2, 0.02);
}

#[test]
fn a_glossy_floor_a_mirror_and_a_box_agree_with_the_reference_tracer() {
    check("scenes/glossy/scene.xml", 2, 1e-2, 0.03);
}

/// Three bounces on the glossy floor with the mirror: what the camera sees in the mirror reads
/// gathers as fine as what it sees directly (a mirror is not a gather bounce), and the glossy
/// fields of later gathers spread the lobe over their cells.
#[test]
fn a_glossy_floor_and_a_mirror_with_three_bounces_agree_with_the_reference_tracer() {
    let a = check("scenes/glossy/scene.xml", 3, 1e-2, 0.03);
    // The bias (the RMS difference with the tracer's noise taken out) under 2% of the mean:
    // measured 1.15e-2 (1.1%); 3.3e-2 when mirrored points read the coarser gathers of the
    // next level and fields were summed at their cells' centres.
    let bias = (a.rms * a.rms - a.noise * a.noise).max(0.0).sqrt();
    assert!(
        bias < 0.02 * a.oracle_mean,
        "bias {bias} of {}",
        a.oracle_mean
    );
}

/// A wall and a floor 40 units wide meeting at a corner, lit by a small light close to the
/// floor: the wall's light from the floor curves faster than the scene's lattice is spaced,
/// and the lattice refines there (without it, 4.1% dark).
#[test]
fn a_corner_lit_from_close_by_agrees_with_the_reference_tracer() {
    check("scenes/corner/scene.toml", 2, 1e-2, 0.02);
}

/// A closed room of one diffuse albedo `rho` lit from inside: with each bounce the image
/// gains less than before, by about `rho` (every reflected ray meets a wall again), and stays
/// under the geometric series' bound `m₁ / (1 − ρ)`.
#[test]
fn a_closed_room_never_gains_energy_with_more_bounces() {
    let rho = 0.6;
    let mut d = scene::default_scene::load().unwrap();
    for m in &mut d.materials {
        m.bsdf = Bsdf::Diffuse {
            reflectance: Rgb::splat(rho),
        };
    }
    d.camera = scene::Camera::look_at(
        DVec3::new(1.6, 1.6, 1.9),
        DVec3::new(0.0, 0.8, 0.0),
        DVec3::Y,
        70.0,
        24,
        20,
    )
    .unwrap();
    d.validate().unwrap();
    let m: Vec<f64> = (1..=3)
        .map(|n| mean(&image(&d, &Quality::LOW, n)))
        .collect();
    let (d2, d3) = (m[1] - m[0], m[2] - m[1]);
    eprintln!(
        "closed room: means {m:?}, gains {d2:.4e} then {d3:.4e} (ratio {:.3})",
        d3 / d2
    );
    assert!(d2 > 0.0 && d3 > 0.0, "each bounce adds light: {m:?}");
    assert!(d3 < d2, "the third bounce adds less than the second: {m:?}");
    assert!(
        (0.5 * rho..1.2 * rho).contains(&(d3 / d2)),
        "gain ratio {} for albedo {rho}",
        d3 / d2
    );
    assert!(
        m[2] < m[0] / (1.0 - rho),
        "{m:?} over the bound {}",
        m[0] / (1.0 - rho)
    );
}

#[test]
fn interreflection_is_the_same_on_one_and_two_threads() {
    let d = load("scenes/glossy/scene.xml", 24, 24);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| image(&d, &Quality::LOW, 3))
    };
    let (a, b) = (run(1), run(2));
    assert!(a
        .pixels
        .iter()
        .zip(&b.pixels)
        .all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits)));
}

/// A stop signal (a time limit) is heard inside a tile, not only between tiles (issue 15): a
/// one-tile render whose signal turns on after its first polls is discarded whole, however
/// long its gathers would run; and the polls reach the gathers themselves. Counted, not
/// timed: the signal turns on after `after` polls.
#[test]
fn a_stop_signal_is_heard_inside_tiles_and_gathers() {
    use std::sync::atomic::{AtomicU64, Ordering};
    let d = load("scenes/cornell/scene.xml", 12, 12);
    let p = PreparedScene::new(&d);
    let q = Quality::LOW;
    let run = |after: u64| {
        let polls = AtomicU64::new(0);
        let stop = || polls.fetch_add(1, Ordering::Relaxed) >= after;
        let controls = bt_core::integrator::Controls {
            progress: &|_| {},
            stop: &stop,
            graph: None,
            crop: None,
        };
        let (films, stats) =
            bt_core::integrator::render_with(&p, &d.camera, &[Output::Radiance], &q, 2, &controls);
        (films, stats, polls.load(Ordering::Relaxed))
    };
    // Never stopped: count the polls of a whole render (one tile: 12² pixels).
    let (whole, stats, polls) = run(u64::MAX);
    assert_eq!(stats.tiles_skipped, 0);
    assert_eq!(stats.camera.tiles, 1);
    // One poll before the tile, then one per confined bundle, pixel group and gather face.
    assert!(polls > 100, "only {polls} polls in a render with gathers");
    // Turned on after the tile started: the tile is discarded, black.
    let (films, stats, _) = run(2);
    assert_eq!(stats.tiles_skipped, 1);
    assert!(films[0].pixels.iter().all(|p| *p == [0.0; 3]));
    // Turned on half way (inside the gathers): discarded too.
    let (_, stats, _) = run(polls / 2);
    assert_eq!(stats.tiles_skipped, 1);
    // Never on: the image is the one rendered without a signal.
    assert_eq!(whole[0].pixels, image(&d, &q, 2).pixels);
}

/// A window of the image (a crop) holds the whole render's pixels bit for bit, with light
/// reflected twice (gathers computed by whichever tiles need them), and windows stitch into
/// the whole image.
#[test]
fn crops_are_the_whole_renders_pixels_with_gathers() {
    let d = load("scenes/cornell/scene.xml", 40, 40);
    let p = PreparedScene::new(&d);
    let q = Quality::LOW;
    let render = |crop: Option<film::Crop>| {
        let controls = bt_core::integrator::Controls {
            progress: &|_| {},
            stop: &|| false,
            graph: None,
            crop,
        };
        bt_core::integrator::render_with(&p, &d.camera, &[Output::Radiance], &q, 2, &controls)
            .0
            .remove(0)
    };
    let whole = render(None);
    let mut stitched = film::Film::new(40, 40);
    for (x, y, w, h) in [(0, 0, 23, 17), (23, 0, 17, 17), (0, 17, 40, 23)] {
        let part = render(Some(film::Crop {
            x,
            y,
            width: w,
            height: h,
        }));
        assert_eq!((part.width, part.height), (w, h));
        for j in 0..h {
            for i in 0..w {
                assert_eq!(
                    part.get(i, j),
                    whole.get(x + i, y + j),
                    "pixel ({}, {})",
                    x + i,
                    y + j
                );
                stitched.set(x + i, y + j, part.get(i, j));
            }
        }
    }
    assert_eq!(stitched.pixels, whole.pixels);
}

/// A smooth model whose triangles are smaller than the gather spacing (they read the records
/// shared in world space, not lattices of their own) in a closed room.
#[test]
fn a_smooth_model_in_a_closed_room_agrees_with_the_reference_tracer() {
    check("scenes/smooth_room/scene.xml", 2, 1e-2, 0.02);
}

/// `scenes/smooth_room` with its model cut into four times the triangles (1,280), in a
/// temporary folder.
fn fine_smooth_room(tag: &str) -> SceneDesc {
    let dir = std::env::temp_dir().join(format!("bt_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    let xml = std::fs::read_to_string(repo("scenes/smooth_room/scene.xml")).unwrap();
    std::fs::write(
        dir.join("scene.xml"),
        xml.replace("meshes/blob.obj", "meshes/blob3.obj"),
    )
    .unwrap();
    std::fs::copy(
        repo("scenes/smooth_room/meshes/blob3.obj"),
        dir.join("meshes/blob3.obj"),
    )
    .unwrap();
    scene::load_scene(&dir.join("scene.xml")).unwrap()
}

/// Gathers that see a dense mesh sample their faces through sub-cells and read the cached
/// direct light (`gather::SUBCELLS`, `direct_cache`): the 1,280-triangle model in the closed
/// room, where most gather faces are sampled, agrees with the path tracer as the exact
/// gathers do.
#[test]
fn a_dense_model_in_a_closed_room_agrees_with_the_reference_tracer() {
    let mut d = fine_smooth_room("dense");
    d.camera.width = 48;
    d.camera.height = 48;
    d.validate().unwrap();
    let p = PreparedScene::new(&d);
    let (_, stats) = render_bounces(
        &p,
        &d.camera,
        &[Output::Radiance],
        &Quality::DEFAULT,
        2,
        &|_| {},
    );
    let (sampled, faces) = (
        stats.gather.sampled.iter().sum::<u64>(),
        stats.gather.gathers.iter().sum::<u64>(),
    );
    eprintln!(
        "{sampled} of {faces} gather faces sampled, {} direct nodes",
        stats.gather.direct_nodes
    );
    assert!(
        2 * sampled > faces,
        "{sampled} of {faces} gather faces sampled"
    );
    check_scene("smooth_room with blob3", &d, 2, 1e-2, 0.02);
}

/// The records' sites follow the surfaces, not their tessellation: the same model cut into
/// four times the triangles gets about as many sites, and sites are the same on every build.
#[test]
fn record_sites_follow_surfaces_not_triangles() {
    use bt_core::records::Sites;
    let coarse = load("scenes/smooth_room/scene.xml", 8, 8);
    let fine = fine_smooth_room("sites");
    let count = |d: &SceneDesc| {
        let p = PreparedScene::new(d);
        // The model's triangles: those off the walls (the room spans y in [0, 3]).
        let model = |t: u32| {
            let tri = &p.triangles[t as usize];
            tri.v
                .iter()
                .all(|v| v.y > 1e-6 && v.y < 3.0 - 1e-6 && v.x.abs() < 1.9)
        };
        let (lo, spacing) = (DVec3::new(-2.0, 0.0, -2.0), 0.1);
        let a: Sites<()> = Sites::new(&p, spacing, lo, model);
        let b: Sites<()> = Sites::new(&p, spacing, lo, model);
        assert_eq!(a.sites(), b.sites(), "sites differ between builds");
        // Every site lies on its triangle's plane, on the side it faces.
        for s in a.sites() {
            let tri = &p.triangles[s.triangle as usize];
            assert!((s.x - tri.v[0]).dot(tri.ng).abs() < 1e-9);
            assert!((s.ng.dot(tri.ng).abs() - 1.0).abs() < 1e-12 && s.ns.dot(s.ng) > 0.0);
        }
        (
            a.len(),
            p.triangles
                .iter()
                .enumerate()
                .filter(|(t, _)| model(*t as u32))
                .count(),
        )
    };
    let ((sc, tc), (sf, tf)) = (count(&coarse), count(&fine));
    eprintln!("sites: {sc} on {tc} triangles, {sf} on {tf} triangles");
    assert!(tf >= 4 * tc - 40, "{tc} and {tf} model triangles");
    assert!(sc > 50, "{sc} sites");
    let ratio = sf as f64 / sc as f64;
    assert!(
        (0.85..1.2).contains(&ratio),
        "sites {sc} -> {sf} for 4x the triangles"
    );
}

/// Records are refined no finer than the image shows (`Gather::seen_through`,
/// `gather::RECORD_FOOTPRINT`): on the smooth room's model seen by a 48-pixel-wide camera,
/// points read fewer records' gathers than without the footprint, and about the same light
/// (within 3% on the mean; measured: 1,575 → 625 gather faces, −0.05%); with pixels a
/// thousandth as large the footprint changes nothing (every refinement is read, the same
/// bits).
#[test]
fn records_are_refined_no_finer_than_the_image_shows() {
    use bt_core::gather::{Gather, SurfacePoint};
    use bt_core::shading::Shading;
    let d = load("scenes/smooth_room/scene.xml", 48, 48);
    let scene = PreparedScene::new(&d);
    let shading = Shading::new(&scene, Quality::DEFAULT);
    let (eye, forward) = (d.camera.position, d.camera.forward);
    let pitch = d.camera.pixel_pitch();
    // Points on the model (off the walls: the room spans y in [0, 3]) that face the eye.
    let points: Vec<(u32, DVec3, DVec3, DVec3)> = scene
        .triangles
        .iter()
        .enumerate()
        .filter(|(_, t)| {
            t.v.iter()
                .all(|v| v.y > 1e-6 && v.y < 3.0 - 1e-6 && v.x.abs() < 1.9)
        })
        .filter_map(|(i, t)| {
            let x = (t.v[0] + t.v[1] + t.v[2]) / 3.0;
            let ns = t.shading_normal([1.0 / 3.0; 3]);
            (t.ng.dot(eye - x) > 0.0 && ns.dot(eye - x) > 0.0).then_some((i as u32, x, t.ng, ns))
        })
        .collect();
    assert!(points.len() > 50, "{} points", points.len());
    let read = |gather: &Gather| -> (Vec<Rgb>, u64) {
        let light = points
            .iter()
            .map(|&(triangle, x, ng, ns)| {
                let p = SurfacePoint {
                    triangle,
                    x,
                    ng,
                    ns,
                    wo: (eye - x).normalize(),
                    bsdf: &scene.materials[scene.triangles[triangle as usize].material].bsdf,
                };
                gather.indirect(&p, 1, true, 0, None)
            })
            .collect();
        (light, gather.stats().gathers.iter().sum())
    };
    let (all, all_faces) = read(&Gather::new(&scene, &shading, eye, 2));
    let (coarse, coarse_faces) =
        read(&Gather::new(&scene, &shading, eye, 2).seen_through(forward, pitch));
    let (fine, fine_faces) =
        read(&Gather::new(&scene, &shading, eye, 2).seen_through(forward, pitch * 1e-3));
    let sum = |v: &[Rgb]| v.iter().map(|c| c.x + c.y + c.z).sum::<f64>();
    let shift = sum(&coarse) / sum(&all) - 1.0;
    eprintln!(
        "{} points: {all_faces} gather faces, {coarse_faces} at 48 px ({:+.3}% light), \
         {fine_faces} at 48,000",
        points.len(),
        100.0 * shift
    );
    assert!(
        coarse_faces < all_faces,
        "{coarse_faces} against {all_faces} gather faces"
    );
    assert!(
        shift.abs() < 0.03,
        "the light moved by {:.2}%",
        100.0 * shift
    );
    assert_eq!(fine, all, "pixels a thousandth as large changed the light");
    assert_eq!(fine_faces, all_faces);
}

/// The largest relative step between neighbouring points `1e-3` apart along `line` (from,
/// to) on the surface of material `material` (facing `+normal`), of the light reflected
/// once before (the gather lattice's reading, as the camera's points read it).
fn largest_step(
    scene: &PreparedScene,
    eye: DVec3,
    material: usize,
    normal: DVec3,
    (from, to): (DVec3, DVec3),
) -> f64 {
    use bt_core::gather::{Gather, SurfacePoint};
    use bt_core::shading::Shading;
    let shading = Shading::new(scene, Quality::DEFAULT);
    let gather = Gather::new(scene, &shading, eye, 2);
    let bsdf = &scene.materials[material].bsdf;
    let steps = ((to - from).length() / 1e-3).ceil() as usize;
    let mut last: Option<f64> = None;
    let mut worst = 0.0f64;
    for k in 0..=steps {
        let x = from + (to - from) * (k as f64 / steps as f64);
        let triangle = scene
            .triangles
            .iter()
            .position(|t| {
                t.material == material
                    && t.ng.dot(normal) > 0.999
                    && t.barycentric(x).iter().all(|&b| b >= 0.0)
            })
            .expect("a triangle of the surface holds the point") as u32;
        let p = SurfacePoint {
            triangle,
            x,
            ng: normal,
            ns: normal,
            wo: (eye - x).normalize(),
            bsdf,
        };
        let v = gather.indirect(&p, 1, true, 0, None);
        let v = v.x + v.y + v.z;
        if let Some(u) = last {
            worst = worst.max((v - u).abs() / u.max(v));
        }
        last = Some(v);
    }
    worst
}

/// The lattice reading is continuous where one lattice triangle reads a finer lattice (the
/// light curves fast above the corner) and its neighbour does not, within a mesh triangle and
/// across the diagonal between a quad's two: neighbouring points 1e-3 apart differ by less
/// than 0.5% (measured: under 0.2%; a lattice spacing is 2.5). Switching lattices from one
/// lattice triangle to the next had made steps of 3.8%. The lines keep clear of the wall's
/// crossing of the floor on the diagonal (x = y = 0): the node there is inset above the floor
/// in one triangle's lattice and below it in the other's, usable in one only, and the reading
/// along the diagonal steps by 1.4% near it (docs/interreflection.md, "Session 22").
#[test]
fn the_gather_lattice_is_continuous_where_it_refines() {
    let d = load("scenes/corner/scene.toml", 32, 24);
    let scene = PreparedScene::new(&d);
    let wall = d.materials.iter().position(|m| m.name == "wall").unwrap();
    let floor = d.materials.iter().position(|m| m.name == "floor").unwrap();
    let eye = d.camera.position;
    let z = DVec3::Z;
    for line in [
        (DVec3::new(1.3, 0.02, 0.0), DVec3::new(1.3, 4.0, 0.0)),
        (DVec3::new(-1.5, 0.02, 0.0), DVec3::new(-1.5, 4.0, 0.0)),
        (DVec3::new(-3.0, 1.5, 0.0), DVec3::new(4.0, 1.5, 0.0)),
        (DVec3::new(-4.0, 1.5, 0.0), DVec3::new(4.0, 3.5, 0.0)),
    ] {
        let step = largest_step(&scene, eye, wall, z, line);
        assert!(step < 5e-3, "wall {line:?}: a step of {step:.2e}");
    }
    let line = (DVec3::new(-2.0, 0.0, 0.05), DVec3::new(4.0, 0.0, 3.0));
    let step = largest_step(&scene, eye, floor, DVec3::Y, line);
    assert!(step < 5e-3, "floor: a step of {step:.2e}");
}
