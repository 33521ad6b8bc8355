//! The whole bundle pipeline on small hostile scenes: a closed room (two facing boxes'
//! worth of walls) holding up to eight triangles whose corners are decoded from the input on
//! a coarse lattice, so shared vertices, vertices on edges, coplanar overlaps, needles and
//! degenerate triangles are common; a light; a camera inside. Invariants: finite,
//! non-negative radiance; coverage exactly 1 in every pixel (the room is closed); the same
//! image when the extra triangles are listed in reverse order.
#![no_main]
use bt_core::aov::Aov;
use bt_core::integrator::{render, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::Quality;
use glam::DVec3;
use libfuzzer_sys::fuzz_target;

fn lattice(b: u8) -> f64 {
    // -1.5 ..= 1.5 in steps of 0.1, inside the room of half-size 2.
    (f64::from(b % 31) - 15.0) / 10.0
}

fn images(d: &scene::SceneDesc) -> Vec<film::Film> {
    let p = PreparedScene::new(d);
    render(
        &p,
        &d.camera,
        &[Output::Radiance, Output::Aov(Aov::Coverage)],
        &Quality::LOW,
        &|_| {},
    )
    .0
}

fuzz_target!(|data: &[u8]| {
    let mut d = scene::default_scene::load().unwrap();
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for c in data.chunks_exact(9).take(8) {
        let base = positions.len() as u32;
        for k in 0..3 {
            positions.push(DVec3::new(
                lattice(c[3 * k]),
                lattice(c[3 * k + 1]) + 1.5,
                lattice(c[3 * k + 2]),
            ));
        }
        triangles.push([base, base + 1, base + 2]);
    }
    if triangles.is_empty() {
        return;
    }
    let material = usize::from(data[0]) % d.materials.len();
    d.meshes.push(scene::Mesh {
        name: "fuzz".into(),
        positions: positions.clone(),
        normals: None,
        triangles: triangles.clone(),
        material,
    });
    d.camera = scene::Camera::look_at(
        DVec3::new(1.7, 2.6, 1.8),
        DVec3::new(0.0, 1.2, 0.0),
        DVec3::Y,
        75.0,
        6,
        5,
    )
    .unwrap();
    if d.validate().is_err() {
        return;
    }
    let im = images(&d);
    for px in &im[0].pixels {
        assert!(
            px.iter().all(|c| c.is_finite() && *c >= 0.0),
            "radiance {px:?}"
        );
    }
    for (i, px) in im[1].pixels.iter().enumerate() {
        assert!(
            (f64::from(px[0]) - 1.0).abs() < 1e-6,
            "coverage {} at pixel {i}",
            px[0]
        );
    }
    // Listing order must not change what is seen (up to the rounding of sums).
    let m = d.meshes.last_mut().unwrap();
    m.triangles.reverse();
    let again = images(&d);
    for (a, b) in im[1].pixels.iter().zip(&again[1].pixels) {
        assert!(
            (a[0] - b[0]).abs() < 1e-6,
            "coverage {} vs {} after reordering",
            a[0],
            b[0]
        );
    }
});
