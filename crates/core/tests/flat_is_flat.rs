//! Flat is flat (issue 12; [`bt_core::remesh`]): cutting a scene's flat faces into 4^k
//! triangles changes neither the bundle image nor the work done for it — direct light, and
//! light reflected twice (gathers are placed on the merged faces, not on the pieces). And the
//! merged scene agrees with the reference tracer, which sees the triangles as given.

use std::path::Path;

use bt_core::integrator::{render_bounces, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::Quality;
use glam::DVec3;
use scene::SceneDesc;

fn load(file: &str, w: u32, h: u32) -> SceneDesc {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(file);
    let mut d = scene::load_scene(&path).unwrap();
    d.camera.width = w;
    d.camera.height = h;
    d
}

/// Every triangle of every mesh split into four at its edges' midpoints, `k` times, written as
/// a triangle soup (no shared indices: the welding must find the sharing).
fn subdivided(d: &SceneDesc, k: u32) -> SceneDesc {
    let mut out = d.clone();
    for m in &mut out.meshes {
        let mut tris: Vec<[DVec3; 3]> = (0..m.triangles.len()).map(|t| m.corners(t)).collect();
        for _ in 0..k {
            tris = tris
                .iter()
                .flat_map(|&[a, b, c]| {
                    let (ab, bc, ca) = ((a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5);
                    [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
                })
                .collect();
        }
        m.positions = tris.iter().flatten().copied().collect();
        m.triangles = (0..tris.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect();
        m.normals = None;
        m.uvs = None;
    }
    out.validate().unwrap();
    out
}

#[test]
fn subdividing_flat_faces_changes_neither_the_image_nor_the_work() {
    for (file, bounces) in [("pillars/scene.xml", 1), ("cornell/scene.xml", 2)] {
        let d = load(file, 48, 48);
        let fine = subdivided(&d, 3);
        assert_eq!(fine.triangle_count(), 64 * d.triangle_count());
        let render = |d: &SceneDesc| {
            let p = PreparedScene::new(d);
            let (films, stats) = render_bounces(
                &p,
                &d.camera,
                &[Output::Radiance],
                &Quality::LOW,
                bounces,
                &|_| {},
            );
            (films.into_iter().next().unwrap(), stats, p.triangles.len())
        };
        let (a, sa, na) = render(&d);
        let (b, sb, nb) = render(&fine);
        assert_eq!(na, nb, "{file}: merged triangle counts differ");
        let worst = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
            .fold(0.0f32, f32::max);
        assert!(worst == 0.0, "{file}: the images differ by up to {worst}");
        assert_eq!(
            (sa.light.shading_points, sa.camera.confined),
            (sb.light.shading_points, sb.camera.confined),
            "{file}: the work differs"
        );
        assert_eq!(
            sa.gather.gathers, sb.gather.gathers,
            "{file}: the gathers differ"
        );
    }
}

/// The merged, subdivided pillars against the reference path tracer on the triangles as
/// given: the mean within its noise.
#[test]
fn merged_faces_agree_with_the_reference_tracer_on_the_triangles_given() {
    let d = subdivided(&load("pillars/scene.xml", 40, 40), 2);
    let p = PreparedScene::new(&d);
    assert!(p.remesh.output * 16 == p.remesh.input, "{:?}", p.remesh);
    let (films, _) = render_bounces(
        &p,
        &d.camera,
        &[Output::Radiance],
        &Quality::DEFAULT,
        1,
        &|_| {},
    );
    let tracer = reference::TracerScene::new(&d);
    let s = reference::Settings {
        spp: 256,
        max_bounces: 1,
        seed: 3,
        quantity: reference::Quantity::Radiance,
    };
    let (r, _) = reference::render_controlled(&tracer, &d.camera, &s, &|_| {}, &|| false);
    let mean = |f: &film::Film| {
        f.pixels
            .iter()
            .map(|p| f64::from(p[0] + p[1] + p[2]))
            .sum::<f64>()
            / f.pixels.len() as f64
    };
    let (ours, theirs) = (mean(&films[0]), mean(&r));
    let rel = (ours - theirs) / theirs;
    eprintln!("pillars 4^2 merged: mean {ours:.5} vs reference {theirs:.5} ({rel:+.2e})");
    assert!(
        rel.abs() < 5e-3,
        "mean {rel:+.2e} off the reference tracer's"
    );
}
