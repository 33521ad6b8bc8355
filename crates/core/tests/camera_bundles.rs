//! Camera bundles (thesis §2.4–2.5): exact coverage, no cracks along shared edges, agreement
//! with the reference tracer's albedo, the same bits on any number of threads, and no failure
//! on degenerate input.

use bt_core::aov::Aov;
use bt_core::integrator::render_aovs;
use bt_core::prepared::PreparedScene;
use film::Film;
use glam::{DVec2, DVec3};
use scene::{Bsdf, Camera, Material, Mesh, RenderHints, Rgb, SceneDesc};

fn material(r: f64) -> Material {
    Material {
        name: format!("grey {r}"),
        bsdf: Bsdf::Diffuse {
            reflectance: Rgb::splat(r),
        },
        two_sided: false,
        textures: Default::default(),
    }
}

fn desc(meshes: Vec<Mesh>, materials: Vec<Material>, camera: Camera) -> SceneDesc {
    let mut d = SceneDesc {
        file: "test".into(),
        meshes,
        materials,
        lights: vec![],
        camera,
        hints: RenderHints::default(),
        warnings: vec![],
        punctual: Vec::new(),
    };
    d.validate().unwrap();
    d
}

fn render(d: &SceneDesc, aovs: &[Aov]) -> (Vec<Film>, bt_core::aov::CameraStats) {
    render_aovs(&PreparedScene::new(d), &d.camera, aovs, &|_| {})
}

/// A closed room: a cube seen from inside.
fn room() -> Mesh {
    let mut m = scene::shapes::cube("room");
    m.flip();
    m
}

#[test]
fn closed_room_coverage_is_one_in_every_pixel() {
    for (eye, target) in [
        (DVec3::new(-0.3, 0.2, -0.5), DVec3::new(0.5, -0.1, 0.7)),
        (DVec3::new(0.9, 0.9, 0.9), DVec3::new(-1.0, -1.0, -0.8)),
        (DVec3::ZERO, DVec3::new(0.0, 0.0, 1.0)),
    ] {
        let cam = Camera::look_at(eye, target, DVec3::Y, 100.0, 97, 61).unwrap();
        let d = desc(vec![room()], vec![material(0.5)], cam);
        let (films, stats) = render(&d, &[Aov::Coverage]);
        for p in &films[0].pixels {
            assert!(
                (f64::from(p[0]) - 1.0).abs() < 1e-9,
                "coverage {} from {eye:?}",
                p[0]
            );
        }
        assert!(
            (stats.confined_area - 97.0 * 61.0).abs() < 1e-9 * 97.0 * 61.0,
            "areas sum to {}",
            stats.confined_area
        );
        assert!(stats.escaped_area < 1e-9);
    }
}

/// The area of convex polygon `poly` inside pixel `(x, y)`, by clipping against the four
/// sides in the plainest way (independent of the renderer's code).
fn area_in_pixel(poly: &[DVec2], x: f64, y: f64) -> f64 {
    let mut p = poly.to_vec();
    let planes: [(DVec2, f64); 4] = [
        (DVec2::X, x),
        (-DVec2::X, -(x + 1.0)),
        (DVec2::Y, y),
        (-DVec2::Y, -(y + 1.0)),
    ];
    for (n, c) in planes {
        let mut out = Vec::new();
        for i in 0..p.len() {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            let (fa, fb) = (n.dot(a) - c, n.dot(b) - c);
            if fa >= 0.0 {
                out.push(a);
            }
            if (fa >= 0.0) != (fb >= 0.0) {
                out.push(a + (b - a) * (fa / (fa - fb)));
            }
        }
        p = out;
        if p.len() < 3 {
            return 0.0;
        }
    }
    let mut s = 0.0;
    for i in 0..p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        s += a.x * b.y - b.x * a.y;
    }
    0.5 * s.abs()
}

#[test]
fn single_triangle_coverage_is_its_projected_area_per_pixel() {
    let cam = Camera::look_at(
        DVec3::new(0.2, 0.1, 4.0),
        DVec3::ZERO,
        DVec3::Y,
        50.0,
        40,
        30,
    )
    .unwrap();
    let v = [
        DVec3::new(-1.3, -0.9, 0.2),
        DVec3::new(1.1, -0.4, -0.6),
        DVec3::new(0.1, 1.2, 0.3),
    ];
    let mesh = Mesh {
        name: "t".into(),
        positions: v.to_vec(),
        normals: None,
        triangles: vec![[0, 1, 2]],
        material: 0,
        emission: None,
        uvs: None,
    };
    let d = desc(vec![mesh], vec![material(1.0)], cam.clone());
    let (films, _) = render(&d, &[Aov::Coverage]);
    let proj: Vec<DVec2> = v
        .iter()
        .map(|&p| {
            let (u, w) = cam.project(p).unwrap();
            DVec2::new(u, w)
        })
        .collect();
    let mut total = 0.0;
    for y in 0..30 {
        for x in 0..40 {
            let exact = area_in_pixel(&proj, f64::from(x), f64::from(y));
            total += exact;
            let got = f64::from(films[0].get(x, y)[0]);
            assert!(
                (got - exact).abs() < 1e-6,
                "pixel ({x}, {y}): {got} vs {exact}"
            );
        }
    }
    assert!(
        total > 100.0,
        "the triangle should cover many pixels, covers {total}"
    );
}

#[test]
fn a_fan_of_triangles_has_no_crack_and_no_overlap_on_its_seams() {
    // A regular 40-gon of triangles around an off-centre hub, far bigger than the pixels,
    // seen at an angle: every pixel well inside it is covered exactly once.
    let n = 40;
    let mut positions = vec![DVec3::new(0.13, 0.07, 0.0)];
    for k in 0..n {
        let a = std::f64::consts::TAU * k as f64 / n as f64;
        positions.push(DVec3::new(3.0 * a.cos(), 3.0 * a.sin(), 0.0));
    }
    let triangles = (0..n)
        .map(|k| [0, 1 + k as u32, 1 + ((k + 1) % n) as u32])
        .collect();
    let mesh = Mesh {
        name: "fan".into(),
        positions,
        normals: None,
        triangles,
        material: 0,
        emission: None,
        uvs: None,
    };
    let cam = Camera::look_at(
        DVec3::new(0.4, -0.7, 2.2),
        DVec3::new(0.1, 0.05, 0.0),
        DVec3::Y,
        60.0,
        120,
        90,
    )
    .unwrap();
    let d = desc(vec![mesh], vec![material(1.0)], cam);
    let (films, stats) = render(&d, &[Aov::Coverage]);
    // The fan fills the view: every pixel is inside it.
    for (i, p) in films[0].pixels.iter().enumerate() {
        assert!(
            (f64::from(p[0]) - 1.0).abs() < 1e-9,
            "pixel {i}: coverage {}",
            p[0]
        );
    }
    assert!(stats.confined >= 40);
}

#[test]
fn albedo_agrees_with_the_reference_tracer_on_the_public_scenes() {
    let spp = 4096;
    for file in ["cornell/scene.xml", "box_in_box/scene.xml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(file);
        let mut d = scene::load_scene(&path).unwrap();
        d.camera.width = 48;
        d.camera.height = 48;
        let (films, _) = render(&d, &[Aov::Albedo]);
        let settings = reference::Settings {
            spp,
            max_bounces: 1,
            seed: 5,
            quantity: reference::Quantity::Albedo,
        };
        let oracle = reference::render(&d, &settings, &|_| {});
        // Lights are seen by both (black in the albedo): the camera bundles cut their
        // silhouettes as 64-gons, whose boundary error is far below the tolerance.
        // Stratified estimate of a covered fraction: its standard deviation is below
        // 0.5 / √spp times the largest albedo step.
        let tol = 5.0 * 0.5 / f64::from(spp).sqrt();
        let (mut sum, mut n) = (0.0, 0);
        for y in 0..48 {
            for x in 0..48 {
                let (a, b) = (films[0].get(x, y), oracle.get(x, y));
                for c in 0..3 {
                    let diff = (f64::from(a[c]) - f64::from(b[c])).abs();
                    assert!(
                        diff < tol,
                        "{file} pixel ({x}, {y}) channel {c}: bundle {} oracle {}",
                        a[c],
                        b[c]
                    );
                    sum += diff;
                    n += 1;
                }
            }
        }
        assert!(
            sum / f64::from(n) < 2e-3,
            "{file}: mean difference {}",
            sum / f64::from(n)
        );
    }
}

#[test]
fn same_image_bit_for_bit_on_one_and_two_threads() {
    let mut d = scene::default_scene::load().unwrap();
    d.camera.width = 100;
    d.camera.height = 70;
    let p = PreparedScene::new(&d);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                render_aovs(
                    &p,
                    &d.camera,
                    &[Aov::Albedo, Aov::Normal, Aov::Depth, Aov::Bundles],
                    &|_| {},
                )
                .0
            })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn degenerate_input_keeps_coverage_one_in_a_closed_room() {
    let mut extra = Mesh {
        name: "degenerate".into(),
        ..Mesh::default()
    };
    let mut add = |tri: [DVec3; 3]| {
        let b = extra.positions.len() as u32;
        extra.positions.extend(tri);
        extra.triangles.push([b, b + 1, b + 2]);
    };
    // Slivers.
    add([
        DVec3::new(-0.5, -0.5, 0.3),
        DVec3::new(0.5, 0.5, 0.3),
        DVec3::new(0.5, 0.5 + 1e-9, 0.3),
    ]);
    add([
        DVec3::new(-0.9, 0.0, 0.0),
        DVec3::new(0.9, 1e-12, 0.0),
        DVec3::new(0.0, 1e-7, 0.5),
    ]);
    // Coplanar overlapping triangles on the back wall (z = 1, facing -z like the wall).
    add([
        DVec3::new(-0.5, -0.5, 1.0),
        DVec3::new(0.0, 0.5, 1.0),
        DVec3::new(0.5, -0.5, 1.0),
    ]);
    add([
        DVec3::new(-0.3, -0.6, 1.0),
        DVec3::new(0.2, 0.4, 1.0),
        DVec3::new(0.6, -0.4, 1.0),
    ]);
    // A vertex exactly on another triangle's edge (a T-junction).
    add([
        DVec3::new(-0.6, 0.2, 0.6),
        DVec3::new(0.6, 0.2, 0.6),
        DVec3::new(0.0, 0.8, 0.6),
    ]);
    add([
        DVec3::new(0.0, 0.2, 0.6),
        DVec3::new(0.3, -0.4, 0.6),
        DVec3::new(-0.3, -0.4, 0.6),
    ]);
    // A triangle whose plane contains the eye (the eye is at the origin).
    add([
        DVec3::new(0.2, -0.2, 0.4),
        DVec3::new(0.4, -0.4, 0.8),
        DVec3::new(0.2, -0.2, 0.9),
    ]);
    // A triangle through the eye's plane.
    add([
        DVec3::new(-0.7, 0.5, -0.5),
        DVec3::new(-0.6, 0.6, 0.8),
        DVec3::new(-0.8, 0.4, 0.7),
    ]);
    let cam = Camera::look_at(
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::Y,
        110.0,
        80,
        80,
    )
    .unwrap();
    let mut m = extra;
    m.material = 0;
    let d = desc(vec![room(), m], vec![material(0.5)], cam);
    let (films, stats) = render(&d, &[Aov::Coverage, Aov::Albedo]);
    for (i, p) in films[0].pixels.iter().enumerate() {
        assert!(
            (f64::from(p[0]) - 1.0).abs() < 1e-9,
            "pixel {i}: coverage {}",
            p[0]
        );
    }
    assert!(films[1]
        .pixels
        .iter()
        .all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)));
    assert!((stats.confined_area - 6400.0).abs() < 1e-6);
}

/// A gently curved height field: neighbouring triangles are nearly coplanar, so BSP planes
/// cut them at grazing angles.
fn terrain(n: usize) -> Mesh {
    let mut m = Mesh {
        name: "terrain".into(),
        ..Mesh::default()
    };
    for j in 0..=n {
        for i in 0..=n {
            let (x, z) = (
                -1.0 + 2.0 * i as f64 / n as f64,
                -1.0 + 2.0 * j as f64 / n as f64,
            );
            let y = 0.08 * (5.0 * x).sin() * (4.0 * z).cos() + 0.03 * (17.0 * x + 3.0 * z).sin();
            m.positions.push(DVec3::new(x, y, z));
        }
    }
    for j in 0..n {
        for i in 0..n {
            let a = (j * (n + 1) + i) as u32;
            let (b, c, d) = (a + 1, a + n as u32 + 2, a + n as u32 + 1);
            m.triangles.push([a, d, c]);
            m.triangles.push([a, c, b]);
        }
    }
    m
}

#[test]
fn regression_grazing_bsp_splits_of_a_height_field_leave_no_hole() {
    // Split edges used to be the line through two crossing points that can round to almost
    // the same point; a near-degenerate line then cut away part of the fragment's window.
    let cam = Camera::look_at(
        DVec3::new(0.05, 1.4, 0.3),
        DVec3::new(0.0, 0.0, -0.05),
        DVec3::new(0.0, 0.0, -1.0),
        50.0,
        96,
        96,
    )
    .unwrap();
    let d = desc(vec![terrain(40)], vec![material(0.6)], cam);
    let p = PreparedScene::new(&d);
    assert!(
        p.bsp.stats.fragments > p.bsp.stats.triangles,
        "the BSP should split this terrain"
    );
    let (films, stats) = render_aovs(&p, &d.camera, &[Aov::Coverage], &|_| {});
    for (i, px) in films[0].pixels.iter().enumerate() {
        assert!(
            (f64::from(px[0]) - 1.0).abs() < 1e-9,
            "pixel {i}: coverage {}",
            px[0]
        );
    }
    assert!(stats.escaped_area < 1e-6);
}

#[test]
fn height_field_albedo_agrees_with_the_reference_tracer() {
    // Seen at an angle: silhouettes against the background, back faces behind ridges.
    // 51,200 triangles: BSP splits by nearly coplanar neighbours are common at this density.
    let cam = Camera::look_at(
        DVec3::new(0.0, 1.2, 2.0),
        DVec3::ZERO,
        DVec3::Y,
        60.0,
        64,
        64,
    )
    .unwrap();
    let d = desc(vec![terrain(160)], vec![material(0.6)], cam);
    let (films, _) = render(&d, &[Aov::Albedo]);
    let spp = 1024;
    let oracle = reference::render(
        &d,
        &reference::Settings {
            spp,
            max_bounces: 1,
            seed: 3,
            quantity: reference::Quantity::Albedo,
        },
        &|_| {},
    );
    let tol = 5.0 * 0.6 * 0.5 / f64::from(spp).sqrt();
    let mut sq = 0.0;
    for y in 0..64 {
        for x in 0..64 {
            let (a, b) = (
                f64::from(films[0].get(x, y)[0]),
                f64::from(oracle.get(x, y)[0]),
            );
            assert!(
                (a - b).abs() < tol,
                "pixel ({x}, {y}): bundle {a} oracle {b}"
            );
            sq += (a - b).powi(2);
        }
    }
    assert!((sq / 4096.0).sqrt() < 0.01);
}

#[test]
fn confined_bundles_are_generic_bundles_whose_rays_pass_their_cutting_edges() {
    let d = scene::load_scene(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell/scene.xml"),
    )
    .unwrap();
    let p = PreparedScene::new(&d);
    let frame = bt_core::camera_bundles::Frame::new(&d.camera);
    let view = bt_core::camera_bundles::CameraView::new(&p, &frame);
    let tile = bt_core::camera_bundles::subdivide_tile(&p, &frame, &view, 96.0, 96.0, 160.0, 160.0);
    assert!(tile.confined.len() >= 8, "{} confined", tile.confined.len());
    let eye = d.camera.position;
    let mut edges_seen = 0;
    for k in 0..tile.confined.len() {
        let b = tile.bundle(k, eye);
        assert!(b.is_confined() && !b.is_empty());
        assert_eq!(b.source, bt_core::bundle::Source::Point(eye));
        // A ray through the middle of the window passes every cutting edge on the bundle's
        // side: the thesis's test (Λ ∨ p1) ∨ p2 with p1 the eye, p2 a point on the ray.
        // Slivers left by rounding (areas of 1e-20 px², which cover nothing) have no
        // interior to test.
        if bt_core::window::signed_area(&b.window).abs() < 1e-9 {
            continue;
        }
        let c = bt_core::window::centroid(&b.window);
        let p2 = pga::Point::from_vec(eye + frame.direction(c));
        for e in &b.cutting_edges {
            let s = pga::join::cutting_edge_side(e.line, pga::Point::from_vec(eye), p2);
            assert_eq!(
                s > 0.0,
                e.positive,
                "bundle {k}: ray on the wrong side of a cutting edge {e:?}, value {s}, window {:?}",
                b.window
            );
            edges_seen += 1;
        }
        // And it hits the target triangle.
        let Some(bt_core::bundle::Target::Triangle(ti)) = b.target else {
            continue;
        };
        let t = &p.triangles[ti as usize];
        let dir = frame.direction(c);
        let s = t.ng.dot(t.v[0] - eye) / t.ng.dot(dir);
        let w = t.barycentric(eye + dir * s);
        assert!(
            s > 0.0 && w.iter().all(|&x| x > -1e-9),
            "bundle {k} misses its target: {w:?}"
        );
    }
    assert!(edges_seen > 0);
}

#[test]
fn a_light_seen_head_on_covers_its_projected_disk() {
    // Silhouette half-angle α with sin α = r/d projects to a circle of radius
    // tan α / tan(fov/2) · W/2 pixels on the image plane; the area-preserving polygon keeps
    // its area exactly.
    let (r, d) = (0.3, 5.0);
    // 70×70 pixels in 32-pixel tiles: the centre (35, 35) lies in one tile, the disk
    // (radius 7.8) reaches three more, so the BSP leaf's bounds must hold the whole sphere.
    let cam =
        Camera::look_at(DVec3::new(0.0, 0.0, d), DVec3::ZERO, DVec3::Y, 30.0, 70, 70).unwrap();
    let mut s = desc(vec![], vec![material(0.5)], cam.clone());
    s.lights.push(scene::SphereLight {
        center: DVec3::ZERO,
        radius: r,
        radiance: Rgb::ONE,
    });
    let (films, stats) = render(&s, &[Aov::Coverage, Aov::Albedo]);
    let covered: f64 = films[0].pixels.iter().map(|p| f64::from(p[0])).sum();
    let alpha = (r / d).asin();
    let radius_px = alpha.tan() / cam.tan_half_x() * 70.0 / 2.0;
    let exact = std::f64::consts::PI * radius_px * radius_px;
    assert!(
        (covered - exact).abs() < 1e-6 * exact,
        "covered {covered}, disk {exact}"
    );
    assert!(
        films[1].pixels.iter().all(|p| *p == [0.0; 3]),
        "a light has no albedo"
    );
    assert!(stats.confined > 0);
}

/// An 8 × 8 camera in the room (the sampled-view tests use frames of their own).
fn small_camera() -> Camera {
    Camera::look_at(
        DVec3::new(0.0, 0.0, -0.9),
        DVec3::ZERO,
        DVec3::Y,
        60.0,
        8,
        8,
    )
    .unwrap()
}

/// Whether film point `p` lies inside convex `poly` (either winding), by more than `margin`
/// from every edge; `None` when it is within `margin` of one. Edges shorter than `1e-9` are
/// skipped.
fn inside_by(poly: &[DVec2], p: DVec2, margin: f64) -> Option<bool> {
    let area: f64 = (0..poly.len())
        .map(|i| poly[i].perp_dot(poly[(i + 1) % poly.len()]))
        .sum();
    let mut near = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let e = b - a;
        // Edges shorter than rounding (pieces keep such spurs) have no direction.
        if e.length() < 1e-9 {
            continue;
        }
        let d = e.perp_dot(p - a) * area.signum() / e.length();
        if d < -margin {
            return Some(false);
        }
        near |= d <= margin;
    }
    (!near).then_some(true)
}

/// A gather face's sampled view ([`sample_window`]) gives each sub-cell to what the ray through
/// its centroid hits first: the exact subdivision's piece holding that centroid has the same
/// target, on a dense sphere in a room, seen freely and clipped to a floor triangle's front
/// side (a gather's own surface); and the sub-cells tile the window.
#[test]
fn a_sampled_view_gives_each_sub_cell_to_the_exact_first_hit_of_its_centre_ray() {
    use bt_core::bundle::Target;
    use bt_core::camera_bundles::{sample_window, subdivide_window, CameraView, Frame, MirrorClip};
    use bt_core::window::{signed_area, Window};
    let mut ball = scene::shapes::icosphere("ball", 3);
    ball.transform(&glam::DMat4::from_scale_rotation_translation(
        DVec3::splat(0.35),
        glam::DQuat::IDENTITY,
        DVec3::new(0.1, -0.6, 0.2),
    ));
    let cam = small_camera();
    let d = desc(vec![room(), ball], vec![material(0.5)], cam);
    let p = PreparedScene::new(&d);
    // A triangle of the room's floor (y = −1) under the apex, to clip to.
    let floor = (0..p.triangles.len() as u32)
        .find(|&t| {
            let tri = &p.triangles[t as usize];
            tri.v.iter().all(|v| (v.y + 1.0).abs() < 1e-9)
                && tri
                    .barycentric(DVec3::new(-0.4, -1.0, -0.3))
                    .iter()
                    .all(|&b| b >= 0.0)
        })
        .expect("a floor triangle under the apex");
    let tri = &p.triangles[floor as usize];
    let apex = DVec3::new(-0.4, -1.0, -0.3);
    let side = pga::predicates::orient3d(tri.v[0], tri.v[1], tri.v[2], apex + DVec3::Y);
    let clip = MirrorClip {
        triangle: floor,
        verts: tri.v,
        side,
    };
    let up = DVec3::Y;
    let towards = (DVec3::new(0.1, -0.6, 0.2) - DVec3::new(-0.4, -0.99, -0.3)).normalize();
    let right = towards.cross(up).normalize();
    for (frame, mirror) in [
        (
            Frame::looking(apex, up, DVec3::X, DVec3::Z, 1.0, 1.0, 8, 8),
            Some(clip),
        ),
        (
            Frame::looking(
                DVec3::new(-0.4, -0.99, -0.3),
                towards,
                right,
                right.cross(towards),
                0.6,
                0.6,
                8,
                8,
            ),
            None,
        ),
    ] {
        let view = CameraView::lazy(&p, &frame);
        let window = Window::rect(0.0, 0.0, 8.0, 8.0);
        let exact = subdivide_window(&p, &frame, &view, window.clone(), mirror);
        let sampled = sample_window(&p, &frame, &view, &window, mirror, 4);
        assert!(
            sampled.triangles > 30,
            "{} triangles seen",
            sampled.triangles
        );
        let area: f64 = sampled
            .confined
            .iter()
            .map(|c| signed_area(&c.window.verts).abs())
            .sum();
        assert!((area - 64.0).abs() < 1e-9, "sub-cells cover {area} of 64");
        let (mut checked, mut on_edges) = (0, 0);
        for c in &sampled.confined {
            let centre = bt_core::window::centroid(&c.window.verts);
            let holders: Vec<Target> = exact
                .confined
                .iter()
                .filter_map(|e| match inside_by(&e.window.verts, centre, 1e-9) {
                    Some(true) => Some(Some(e.target)),
                    Some(false) => None,
                    None => Some(None),
                })
                .map(|t| t.unwrap_or(Target::Light(u32::MAX)))
                .collect();
            if holders.contains(&Target::Light(u32::MAX)) {
                on_edges += 1;
                continue;
            }
            assert_eq!(holders, vec![c.target], "sub-cell at {centre}");
            checked += 1;
        }
        assert!(
            on_edges * 100 <= checked,
            "{on_edges} centres on edges, {checked} checked"
        );
    }
}

/// A light in a sampled view takes its own area of the sub-cells it covers, not the
/// sub-cells ([`sample_window`]): with a sphere light in front of a room's wall, the sub-cells
/// left to the room plus the light's exact area (the subdivision's) tile the window, and what
/// the light does not cover goes to the wall behind it.
#[test]
fn a_light_in_a_sampled_view_takes_its_own_area() {
    use bt_core::bundle::Target;
    use bt_core::camera_bundles::{sample_window, subdivide_window, CameraView, Frame};
    use bt_core::window::{signed_area, Window};
    let cam = small_camera();
    let mut d = desc(vec![room()], vec![material(0.5)], cam);
    d.lights.push(scene::SphereLight {
        center: DVec3::new(0.13, 0.07, 0.5),
        radius: 0.11,
        radiance: Rgb::splat(10.0),
    });
    d.validate().unwrap();
    let p = PreparedScene::new(&d);
    let frame = Frame::looking(
        DVec3::new(0.0, 0.0, -0.9),
        DVec3::Z,
        DVec3::X,
        DVec3::Y,
        0.5,
        0.5,
        8,
        8,
    );
    let view = CameraView::lazy(&p, &frame);
    let window = Window::rect(0.0, 0.0, 8.0, 8.0);
    let area_of = |c: &[bt_core::camera_bundles::Confined], light: bool| -> f64 {
        c.iter()
            .filter(|c| matches!(c.target, Target::Light(_)) == light)
            .map(|c| signed_area(&c.window.verts).abs())
            .sum()
    };
    let exact = subdivide_window(&p, &frame, &view, window.clone(), None);
    let light = area_of(&exact.confined, true);
    assert!(light > 1.0, "the light covers {light} cells");
    for per_cell in [1, 2, 4] {
        let sampled = sample_window(&p, &frame, &view, &window, None, per_cell);
        let room = area_of(&sampled.confined, false);
        assert!(
            (room + light - 64.0).abs() < 1e-6,
            "{per_cell}: room {room} + light {light} of 64"
        );
    }
}
