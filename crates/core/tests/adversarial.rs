//! Adversarial geometry (issue 7): scales, coplanar overlaps, T-junctions, a camera on a wall,
//! lights touching surfaces. Invariants: no NaN, no negative pixel, coverage 1 in a closed
//! room, the same image at any scale, the box-in-box image's mean against the path tracer.

use bt_core::aov::Aov;
use bt_core::integrator::{render, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::Quality;
use film::Film;
use glam::DVec3;
use scene::SceneDesc;

fn scaled(d: &SceneDesc, k: f64) -> SceneDesc {
    let mut d = d.clone();
    for m in &mut d.meshes {
        for p in &mut m.positions {
            *p *= k;
        }
    }
    for l in &mut d.lights {
        l.center *= k;
        l.radius *= k;
    }
    d.camera = scene::Camera::look_at(
        d.camera.position * k,
        d.camera.position * k + d.camera.forward,
        d.camera.up,
        2.0 * d.camera.tan_half_x().atan().to_degrees(),
        d.camera.width,
        d.camera.height,
    )
    .unwrap();
    d.validate().unwrap();
    d
}

fn images(d: &SceneDesc) -> Vec<Film> {
    let p = PreparedScene::new(d);
    render(
        &p,
        &d.camera,
        &[Output::Radiance, Output::Aov(Aov::Coverage)],
        &Quality::DEFAULT,
        &|_| {},
    )
    .0
}

fn sane(f: &Film, what: &str) {
    for (i, p) in f.pixels.iter().enumerate() {
        assert!(
            p.iter().all(|c| c.is_finite() && *c >= 0.0),
            "{what}: pixel {i} is {p:?}"
        );
    }
}

fn mean(f: &Film) -> f64 {
    f.mean().iter().sum::<f64>() / 3.0
}

#[test]
fn the_image_does_not_depend_on_the_scene_scale() {
    let mut d = scene::default_scene::load().unwrap();
    d.camera.width = 40;
    d.camera.height = 40;
    let base = images(&d);
    sane(&base[0], "scale 1");
    for k in [1e-8, 1e8] {
        let im = images(&scaled(&d, k));
        sane(&im[0], &format!("scale {k}"));
        // Radiance is scale-free (the same solid angles); coverage stays 1 in the closed room.
        let rel = (mean(&im[0]) - mean(&base[0])).abs() / mean(&base[0]);
        assert!(
            rel < 1e-3,
            "scale {k}: mean {} vs {} ({rel:e})",
            mean(&im[0]),
            mean(&base[0])
        );
        for p in &im[1].pixels {
            assert!(
                (f64::from(p[0]) - 1.0).abs() < 1e-6,
                "scale {k}: coverage {}",
                p[0]
            );
        }
    }
}

/// The box-in-box room (closed) with extra meshes and lights.
fn room_with(
    extra: Vec<scene::Mesh>,
    lights: Vec<scene::SphereLight>,
    eye: DVec3,
    target: DVec3,
) -> SceneDesc {
    let mut d = scene::default_scene::load().unwrap();
    d.meshes.extend(extra);
    d.lights.extend(lights);
    d.camera = scene::Camera::look_at(eye, target, DVec3::Y, 70.0, 36, 30).unwrap();
    d.validate().unwrap();
    d
}

fn quad(c: [DVec3; 4], material: usize) -> scene::Mesh {
    scene::Mesh {
        name: "quad".into(),
        positions: c.to_vec(),
        normals: None,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material,
        emission: None,
        uvs: None,
    }
}

/// Two overlapping coplanar quads on the floor.
fn coplanar_quads() -> Vec<scene::Mesh> {
    let up = |x: f64, z: f64, y: f64| DVec3::new(x, y, z);
    vec![
        quad(
            [
                up(-1.0, -1.0, 0.0),
                up(-1.0, 1.0, 0.0),
                up(1.0, 1.0, 0.0),
                up(1.0, -1.0, 0.0),
            ],
            1,
        ),
        quad(
            [
                up(-0.5, -1.5, 0.0),
                up(-0.5, 0.5, 0.0),
                up(1.5, 0.5, 0.0),
                up(1.5, -1.5, 0.0),
            ],
            2,
        ),
    ]
}

/// Three quads at height 0.5 meeting in T-junctions: a vertex on another quad's edge.
fn t_junction_quads() -> Vec<scene::Mesh> {
    let up = |x: f64, z: f64, y: f64| DVec3::new(x, y, z);
    vec![
        quad(
            [
                up(-1.0, -1.0, 0.5),
                up(-1.0, 1.0, 0.5),
                up(0.0, 1.0, 0.5),
                up(0.0, -1.0, 0.5),
            ],
            1,
        ),
        quad(
            [
                up(0.0, -1.0, 0.5),
                up(0.0, 0.0, 0.5),
                up(1.0, 0.0, 0.5),
                up(1.0, -1.0, 0.5),
            ],
            2,
        ),
        quad(
            [
                up(0.0, 0.0, 0.5),
                up(0.0, 1.0, 0.5),
                up(1.0, 1.0, 0.5),
                up(1.0, 0.0, 0.5),
            ],
            2,
        ),
    ]
}

#[test]
fn hard_cases_keep_images_sane_and_rooms_covered() {
    let cases: Vec<(&str, SceneDesc)> = vec![
        (
            "camera exactly on a wall, looking in",
            room_with(
                vec![],
                vec![],
                DVec3::new(0.0, 1.5, 2.0),
                DVec3::new(0.0, 1.0, 0.0),
            ),
        ),
        (
            "camera exactly on a wall, looking along it",
            room_with(
                vec![],
                vec![],
                DVec3::new(0.0, 1.5, 2.0),
                DVec3::new(1.0, 1.5, 2.0),
            ),
        ),
        (
            "coplanar overlapping quads on the floor",
            room_with(
                coplanar_quads(),
                vec![],
                DVec3::new(1.6, 1.6, 1.9),
                DVec3::new(0.0, 0.0, 0.0),
            ),
        ),
        (
            "T-junctions: a vertex on another quad's edge",
            room_with(
                t_junction_quads(),
                vec![],
                DVec3::new(1.6, 1.6, 1.9),
                DVec3::new(0.0, 0.5, 0.0),
            ),
        ),
        (
            "a light touching the floor and one through a wall",
            room_with(
                vec![],
                vec![
                    scene::SphereLight {
                        center: DVec3::new(0.8, 0.3, 0.8),
                        radius: 0.3,
                        radiance: DVec3::splat(20.0),
                    },
                    scene::SphereLight {
                        center: DVec3::new(-2.0, 1.5, 0.0),
                        radius: 0.25,
                        radiance: DVec3::splat(20.0),
                    },
                ],
                DVec3::new(1.6, 1.6, 1.9),
                DVec3::new(0.0, 0.5, 0.0),
            ),
        ),
    ];
    for (what, d) in cases {
        let im = images(&d);
        sane(&im[0], what);
        assert!(mean(&im[0]) > 0.0, "{what}: black");
        if what.contains("along it") {
            // The wall holds the eye: it is seen edge-on, and the rays on its far side leave
            // the room (the eye is on the wall, so nothing stops them). The wall's line is the
            // image's middle column boundary: each pixel is wholly in or wholly out.
            let covered = im[1]
                .pixels
                .iter()
                .filter(|p| (f64::from(p[0]) - 1.0).abs() < 1e-6)
                .count();
            let empty = im[1].pixels.iter().filter(|p| p[0] == 0.0).count();
            assert_eq!(
                covered + empty,
                im[1].pixels.len(),
                "{what}: partial coverage"
            );
            assert_eq!(
                covered,
                im[1].pixels.len() / 2,
                "{what}: half the image is the room"
            );
            continue;
        }
        // The room is closed: every pixel is covered (up to slivers dropped, under 1e-9).
        for (i, p) in im[1].pixels.iter().enumerate() {
            assert!(
                (f64::from(p[0]) - 1.0).abs() < 1e-6,
                "{what}: coverage {} at pixel {i}",
                p[0]
            );
        }
    }
}

/// A fan of `n` needle triangles on the floor sharing the apex `c`, covering the sector from
/// angle `a0` to `a1` out to radius `r` (its outer edge a polyline), 1 mm above the floor.
fn fan(c: DVec3, r: f64, a0: f64, a1: f64, n: usize, material: usize) -> scene::Mesh {
    let mut positions = vec![c];
    for k in 0..=n {
        let a = a0 + (a1 - a0) * k as f64 / n as f64;
        positions.push(c + DVec3::new(r * a.cos(), 0.0, -r * a.sin()));
    }
    let triangles = (0..n as u32).map(|k| [0, k + 1, k + 2]).collect();
    scene::Mesh {
        name: "fan".into(),
        positions,
        normals: None,
        triangles,
        material,
        emission: None,
        uvs: None,
    }
}

#[test]
fn a_fan_of_needles_covers_what_its_outline_covers() {
    let c = DVec3::new(-1.0, 0.001, 1.0);
    let eye = DVec3::new(1.6, 1.6, 1.9);
    let target = DVec3::new(0.0, 0.0, 0.0);
    // 300 needles of 2 mrad each (a 0.6 rad sector of radius 1.5 m, red, 1 mm above the grey
    // floor), against the same sector in 8 triangles: the outer polylines differ by under
    // 3 mm, the rest is the same surface cut differently. A gap between needles would show
    // the floor's grey in the green and blue channels.
    let needles = room_with(vec![fan(c, 1.5, 0.1, 0.7, 300, 1)], vec![], eye, target);
    let coarse = room_with(vec![fan(c, 1.5, 0.1, 0.7, 8, 1)], vec![], eye, target);
    let (a, b) = (images(&needles), images(&coarse));
    sane(&a[0], "needle fan");
    for (i, p) in a[1].pixels.iter().enumerate() {
        assert!(
            (f64::from(p[0]) - 1.0).abs() < 1e-6,
            "needle fan: coverage {} at pixel {i}",
            p[0]
        );
    }
    let rel = (mean(&a[0]) - mean(&b[0])).abs() / mean(&b[0]);
    assert!(
        rel < 1e-3,
        "needles {} vs outline {}",
        mean(&a[0]),
        mean(&b[0])
    );
    // Pixel by pixel, up to the shading's quadrature: the needles cut each pixel into many
    // pieces, each shaded at its centroid, and the fan's shadow (1 mm above the floor) is
    // refined differently when 300 occluders cast it; measured up to 1.5% in penumbra pixels.
    // A gap of 2% of a fan pixel would show the grey floor as 3.5% more green.
    let mut worst: f32 = 0.0;
    for (p, q) in a[0].pixels.iter().zip(&b[0].pixels) {
        for k in 0..3 {
            // Relative to the value, and to a tenth of the mean where the outlines differ.
            worst = worst.max((p[k] - q[k]).abs() / (q[k].abs() + 0.025));
        }
    }
    eprintln!(
        "needle fan: means {} vs {}, largest relative pixel difference {worst}",
        mean(&a[0]),
        mean(&b[0])
    );
    assert!(worst < 3e-2, "largest relative pixel difference {worst}");
}

#[test]
fn triangles_through_the_eye_keep_the_image_sane() {
    let eye = DVec3::new(1.0, 1.5, 1.0);
    // One triangle holds the eye inside it, one has the eye on an edge, one is edge-on
    // (its plane through the eye), all inside the closed room.
    let tri = |p: [DVec3; 3], m: usize| scene::Mesh {
        name: "through the eye".into(),
        positions: p.to_vec(),
        normals: None,
        triangles: vec![[0, 1, 2]],
        material: m,
        emission: None,
        uvs: None,
    };
    let extra = vec![
        tri(
            [
                eye + DVec3::new(-0.5, -0.3, 0.0),
                eye + DVec3::new(0.5, -0.3, 0.0),
                eye + DVec3::new(0.0, 0.6, 0.0),
            ],
            1,
        ),
        tri(
            [
                eye + DVec3::new(-0.4, 0.0, -0.4),
                eye + DVec3::new(0.4, 0.0, 0.4),
                eye + DVec3::new(0.0, -0.5, -1.0),
            ],
            2,
        ),
        tri(
            [
                eye + DVec3::new(0.2, 0.0, -1.0),
                eye + DVec3::new(0.6, 0.0, -1.5),
                eye + DVec3::new(0.4, 0.0, -2.0),
            ],
            1,
        ),
    ];
    let d = room_with(extra, vec![], eye, DVec3::new(-1.0, 0.5, -1.0));
    let im = images(&d);
    sane(&im[0], "triangles through the eye");
    for (i, p) in im[1].pixels.iter().enumerate() {
        assert!(
            (f64::from(p[0]) - 1.0).abs() < 1e-6,
            "coverage {} at pixel {i}",
            p[0]
        );
    }
}

#[test]
fn t_junctions_and_coplanar_overlaps_agree_with_the_reference_tracer() {
    let d = room_with(
        [coplanar_quads(), t_junction_quads()].concat(),
        vec![],
        DVec3::new(1.6, 1.6, 1.9),
        DVec3::new(0.0, 0.3, 0.0),
    );
    let b = mean(&images(&d)[0]);
    let o = reference::render(
        &d,
        &reference::Settings {
            spp: 256,
            max_bounces: 1,
            seed: 5,
            quantity: reference::Quantity::Radiance,
        },
        &|_| {},
    );
    let rel = (b - mean(&o)).abs() / mean(&o);
    assert!(
        rel < 1e-2,
        "bundle {b} vs path tracer {} ({rel:e})",
        mean(&o)
    );
}
