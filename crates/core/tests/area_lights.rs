//! Polygon lights made of emitting triangles (issue 14; docs/design.md, "Lights of any shape"):
//! the classic closed form for the irradiance under a square light, the penumbra of a square
//! light behind a straight edge against the same closed form on the part it leaves, exact
//! coverage of a light seen by the camera, one-sidedness, and the whole image against the
//! reference tracer (which samples the emitting triangles by area, with MIS).

mod common;

use std::f64::consts::PI;

use bt_core::area_bundle::AreaClass;
use bt_core::integrator::{render, Output};
use bt_core::light::Shape;
use bt_core::prepared::PreparedScene;
use bt_core::shading::{Quality, Shading};
use common::{assert_agrees, bundles_at, direct_image, oracle};
use glam::DVec3;
use scene::{Bsdf, Camera, Material, Mesh, RenderHints, Rgb, SceneDesc};

fn diffuse(name: &str, r: f64, two_sided: bool) -> Material {
    Material {
        name: name.into(),
        bsdf: Bsdf::Diffuse {
            reflectance: Rgb::splat(r),
        },
        two_sided,
        textures: Default::default(),
    }
}

/// The rectangle `[x0, x1] × [z0, z1]` at height `y`, facing down (`down`) or up.
fn rect(x0: f64, x1: f64, z0: f64, z1: f64, y: f64, down: bool, material: usize) -> Mesh {
    let positions = vec![
        DVec3::new(x0, y, z0),
        DVec3::new(x1, y, z0),
        DVec3::new(x1, y, z1),
        DVec3::new(x0, y, z1),
    ];
    let triangles = if down {
        vec![[0, 1, 2], [0, 2, 3]]
    } else {
        vec![[0, 2, 1], [0, 3, 2]]
    };
    Mesh {
        name: format!("rect at {y}"),
        positions,
        normals: None,
        triangles,
        material,
        emission: None,
        uvs: None,
    }
}

fn lamp(x0: f64, x1: f64, z0: f64, z1: f64, y: f64, l: Rgb, material: usize) -> Mesh {
    Mesh {
        emission: Some(l),
        ..rect(x0, x1, z0, z1, y, true, material)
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

/// `∫ cos θ dω` at the origin of the plane y = 0 (normal +y) over the rectangle from `(0, 0)`
/// to `(a, b)` in x, z at height `h`: the corner form factor (π F, with
/// `F = 1/2π [X/√(1+X²) atan(Y/√(1+X²)) + Y/√(1+Y²) atan(X/√(1+Y²))]`), odd in `a` and `b`.
fn corner(a: f64, b: f64, h: f64) -> f64 {
    let (x, y) = (a.abs() / h, b.abs() / h);
    let f = (x / (1.0 + x * x).sqrt() * (y / (1.0 + x * x).sqrt()).atan()
        + y / (1.0 + y * y).sqrt() * (x / (1.0 + y * y).sqrt()).atan())
        / (2.0 * PI);
    PI * f * a.signum() * b.signum()
}

/// `∫ cos θ dω` at `p` (on y = 0, normal +y) over the rectangle `[x0, x1] × [z0, z1]` at
/// height `h`, by superposition of corner rectangles.
fn rect_integral(p: DVec3, x0: f64, x1: f64, z0: f64, z1: f64, h: f64) -> f64 {
    let (a0, a1, b0, b1) = (x0 - p.x, x1 - p.x, z0 - p.z, z1 - p.z);
    corner(a1, b1, h) - corner(a0, b1, h) - corner(a1, b0, h) + corner(a0, b0, h)
}

fn camera(eye: DVec3, target: DVec3, w: u32, h: u32) -> Camera {
    Camera::look_at(eye, target, DVec3::Z, 50.0, w, h).unwrap()
}

#[test]
fn irradiance_under_a_square_light_is_the_polygon_formula() {
    let (rho, l, h) = (0.6, Rgb::new(3.0, 2.0, 1.0), 1.5);
    let eye = DVec3::new(0.0, 3.0, 0.1);
    let d = desc(
        vec![
            rect(-10.0, 10.0, -10.0, 10.0, 0.0, false, 0),
            lamp(-0.5, 0.5, -0.5, 0.5, h, l, 1),
        ],
        vec![diffuse("floor", rho, false), diffuse("lamp", 0.0, false)],
        camera(eye, DVec3::ZERO, 16, 16),
    );
    let p = PreparedScene::new(&d);
    // The two triangles of the lamp are one square light.
    assert_eq!(p.lights.len(), 1);
    let Shape::Polygon(poly) = &p.lights[0].shape else {
        panic!("not a polygon")
    };
    assert_eq!(poly.verts.len(), 4);
    let floor = (0..p.triangles.len() as u32)
        .find(|&t| p.triangles[t as usize].ng.y > 0.5)
        .unwrap();
    for x in [
        DVec3::ZERO,
        DVec3::new(0.3, 0.0, -0.2),
        DVec3::new(2.0, 0.0, 1.0),
        DVec3::new(-6.0, 0.0, 7.0),
    ] {
        let b = bundles_at(&p, floor, x, eye);
        assert_eq!(b[0].class, AreaClass::FullyLit, "{x}");
        let exact = l * (rho / PI * rect_integral(x, -0.5, 0.5, -0.5, 0.5, h));
        let wo = (eye - x).normalize();
        // Any quality: the polygon is the light itself, not an approximation.
        for q in [Quality::LOW, Quality::DEFAULT] {
            let s = Shading::new(&p, q).shade_point(
                x,
                DVec3::Y,
                DVec3::Y,
                wo,
                &p.materials[0].bsdf,
                &b,
            );
            let rel = ((s.radiance - exact) / exact).abs().max_element();
            assert!(rel < 1e-12, "{x}: {:?} vs {exact:?} ({rel:e})", s.radiance);
        }
    }
    // Behind the light (above it, or level with it), nothing.
    let above = DVec3::new(0.0, 2.0, 0.0);
    let s = Shading::new(&p, Quality::DEFAULT).shade_point(
        above,
        DVec3::Y,
        DVec3::Y,
        DVec3::Y,
        &p.materials[0].bsdf,
        &bundles_at(&p, floor, above, above + DVec3::Y),
    );
    assert_eq!(s.radiance, Rgb::ZERO);
}

#[test]
fn the_penumbra_of_a_square_light_behind_a_straight_edge_is_the_formula_on_what_it_leaves() {
    // A square light [-s, s]² at height H; an occluder at height h covering z > 0. From x on
    // the floor, a point q of the light is seen when the segment crosses y = h at z ≤ 0:
    // q.z ≤ x.z (1 − H/h). The visible part is a rectangle, and its integral the closed form.
    let (s, big_h, h) = (0.5, 2.0, 1.0);
    let eye = DVec3::new(0.0, 3.0, -4.0);
    let d = desc(
        vec![
            rect(-10.0, 10.0, -10.0, 10.0, 0.0, false, 0),
            rect(-10.0, 10.0, 0.0, 10.0, h, false, 2),
            lamp(-s, s, -s, s, big_h, Rgb::ONE, 1),
        ],
        vec![
            diffuse("floor", 1.0, false),
            diffuse("lamp", 0.0, false),
            diffuse("occluder", 0.5, true),
        ],
        camera(eye, DVec3::ZERO, 8, 8),
    );
    let p = PreparedScene::new(&d);
    let floor = (0..p.triangles.len() as u32)
        .find(|&t| p.triangles[t as usize].v[0].y == 0.0)
        .unwrap();
    let mut partial = 0;
    for k in 0..=40 {
        let x = DVec3::new(0.2, 0.0, -0.8 + 1.2 * f64::from(k) / 40.0);
        let z_cut = (x.z * (1.0 - big_h / h)).clamp(-s, s);
        let exact = rect_integral(x, -s, s, -s, z_cut, big_h) / PI;
        let b = bundles_at(&p, floor, x, eye);
        let wo = (eye - x).normalize();
        let got = Shading::new(&p, Quality::DEFAULT)
            .shade_point(x, DVec3::Y, DVec3::Y, wo, &p.materials[0].bsdf, &b)
            .radiance
            .x;
        let full = rect_integral(x, -s, s, -s, s, big_h) / PI;
        assert!(
            (got - exact).abs() < 1e-12 * full,
            "z = {}: {got} vs {exact} (unoccluded {full})",
            x.z
        );
        if exact > 0.01 * full && exact < 0.99 * full {
            partial += 1;
        }
    }
    assert!(
        partial >= 10,
        "the profile crosses the penumbra ({partial})"
    );
}

#[test]
fn the_camera_sees_a_polygon_light_exactly_and_only_from_its_front() {
    // Looking up at the lamp from below, with nothing else in view: the image's sum is the
    // radiance times the lamp's projected area in pixels.
    let l = Rgb::new(5.0, 4.0, 3.0);
    let (w, hgt) = (40, 30);
    let eye = DVec3::new(0.1, 0.0, 0.05);
    let cam = Camera::look_at(eye, DVec3::new(0.0, 2.0, 0.0), DVec3::Z, 60.0, w, hgt).unwrap();
    let d = desc(
        vec![lamp(-0.4, 0.7, -0.3, 0.5, 2.0, l, 0)],
        vec![diffuse("lamp", 0.5, false)],
        cam.clone(),
    );
    let p = PreparedScene::new(&d);
    let (films, _) = render(&p, &cam, &[Output::Radiance], &Quality::DEFAULT, &|_| {});
    let frame = bt_core::camera_bundles::Frame::new(&cam);
    let corners = [(-0.4, -0.3), (0.7, -0.3), (0.7, 0.5), (-0.4, 0.5)];
    let film: Vec<glam::DVec2> = corners
        .iter()
        .map(|&(x, z)| frame.project(DVec3::new(x, 2.0, z)).unwrap())
        .collect();
    let area: f64 = (0..4)
        .map(|i| film[i].perp_dot(film[(i + 1) % 4]))
        .sum::<f64>()
        .abs()
        / 2.0;
    let sum: f64 = films[0].pixels.iter().map(|p| f64::from(p[0])).sum();
    assert!(
        (sum - l.x * area).abs() < 1e-5 * l.x * area,
        "{sum} vs {}",
        l.x * area
    );
    // From above, the camera sees its back: black (one-sided, as Mitsuba's area emitter).
    let top = Camera::look_at(
        DVec3::new(0.1, 4.0, 0.05),
        DVec3::new(0.0, 2.0, 0.0),
        DVec3::Z,
        60.0,
        w,
        hgt,
    )
    .unwrap();
    let (films, _) = render(&p, &top, &[Output::Radiance], &Quality::DEFAULT, &|_| {});
    assert!(films[0].pixels.iter().all(|p| p[0] == 0.0));
}

/// A room lit by a square lamp under its ceiling, with a block casting a soft shadow.
fn lamp_room(w: u32, h: u32) -> SceneDesc {
    let mut meshes = vec![
        rect(-2.0, 2.0, -2.0, 2.0, 0.0, false, 0),
        rect(-2.0, 2.0, -2.0, 2.0, 2.5, true, 0),
        lamp(-0.4, 0.4, -0.3, 0.3, 2.45, Rgb::new(12.0, 10.0, 8.0), 1),
    ];
    // A block [−0.4, 0.4] × [0, 0.8] × [−0.4, 0.4], faces outward.
    let mut block = scene::shapes::cube("block");
    block.transform(
        &(glam::DMat4::from_translation(DVec3::new(0.3, 0.4, 0.2))
            * glam::DMat4::from_scale(DVec3::splat(0.4))),
    );
    block.material = 2;
    meshes.push(block);
    desc(
        meshes,
        vec![
            diffuse("white", 0.7, false),
            diffuse("lamp", 0.3, false),
            diffuse("block", 0.5, false),
        ],
        Camera::look_at(
            DVec3::new(-1.6, 1.2, 1.9),
            DVec3::new(0.2, 1.0, 0.0),
            DVec3::Y,
            80.0,
            w,
            h,
        )
        .unwrap(),
    )
}

#[test]
fn a_lamp_room_agrees_with_the_reference_tracer() {
    let d = lamp_room(32, 24);
    let p = PreparedScene::new(&d);
    let (b, _) = render(
        &p,
        &d.camera,
        &[Output::Radiance],
        &Quality::DEFAULT,
        &|_| {},
    );
    let o = oracle(&d, 1024, 1, [21, 22]);
    // Per pixel within the oracle's own noise (its mean's spread, with room for the sum).
    assert_agrees("lamp room", &b[0], &o, 5e-3, 2.0);
    // The lamp is seen (from below) and lights the room.
    assert!(b[0].pixels.iter().any(|p| p[0] > 10.0));
    // The same bits on one thread as on two.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| {
            render(
                &p,
                &d.camera,
                &[Output::Radiance],
                &Quality::DEFAULT,
                &|_| {},
            )
            .0
        });
    assert_eq!(one[0].pixels, b[0].pixels);
}

#[test]
fn roughplastic_and_gold_floors_agree_with_the_reference_tracer() {
    // Mitsuba's `roughplastic` (a glossy coat over a diffuse base) and gold (a conductor
    // preset's Fresnel on Beckmann microfacets) on the floor of the lamp room: the lobes through
    // the finite sums over the light, the plastic's base exactly.
    let gold = Bsdf::RoughConductor {
        specular: Rgb::ONE,
        alpha: 0.2,
        eta: Rgb::new(0.143, 0.375, 1.442),
        k: Rgb::new(3.983, 2.386, 1.603),
    };
    for bsdf in [
        Bsdf::rough_plastic(Rgb::new(0.6, 0.4, 0.3), Rgb::ONE, 0.15, 1.49, false),
        gold,
    ] {
        let mut d = lamp_room(32, 24);
        d.materials[0].bsdf = bsdf;
        let o = oracle(&d, 1024, 1, [31, 32]);
        let label = format!("{:?}", d.materials[0].bsdf);
        assert_agrees(&label, &direct_image(&d), &o, 5e-3, 2.0);
    }
}

/// The triangle of `among` holding point `x`.
fn holding(p: &PreparedScene, among: &[u32], x: DVec3) -> u32 {
    *among
        .iter()
        .find(|&&t| {
            p.triangles[t as usize]
                .barycentric(x)
                .iter()
                .all(|&b| b >= -1e-12)
        })
        .unwrap()
}

/// The direct light that dense gathers read from lattices ([`bt_core::direct_cache`]): under a
/// square lamp, the interpolated irradiance on a floor stays within 1% of the polygon formula
/// (and equals it at the lattice's nodes, which lie at the triangle's corners for a one-step
/// lattice); behind a straight edge it blurs the penumbra, but its mean over the floor stays
/// within 1% of the exact one.
#[test]
fn the_cached_direct_light_interpolates_the_exact_one() {
    use bt_core::direct_cache::DirectCache;
    let h = 1.5;
    let eye = DVec3::new(0.0, 3.0, 0.1);
    let d = desc(
        vec![
            rect(-4.0, 4.0, -4.0, 4.0, 0.0, false, 0),
            lamp(-0.5, 0.5, -0.5, 0.5, h, Rgb::ONE, 1),
        ],
        vec![diffuse("floor", 1.0, false), diffuse("lamp", 0.0, false)],
        camera(eye, DVec3::ZERO, 16, 16),
    );
    let p = PreparedScene::new(&d);
    let floor: Vec<u32> = (0..p.triangles.len() as u32)
        .filter(|&t| p.triangles[t as usize].ng.y > 0.5)
        .collect();
    let formula = |x: DVec3| rect_integral(x, -0.5, 0.5, -0.5, 0.5, h) / PI;
    // Nodes 0.1 apart: a lattice of 114 steps on each floor triangle.
    let cache = DirectCache::new(&p, Shading::new(&p, Quality::DEFAULT), 0.1);
    let mut worst: f64 = 0.0;
    for i in 0..40 {
        for j in 0..40 {
            let x = DVec3::new(
                -3.9 + 0.195 * f64::from(i),
                0.0,
                -3.9 + 0.195 * f64::from(j),
            );
            let t = holding(&p, &floor, x);
            let cached = cache.white_radiance(t, DVec3::Y, x).x;
            worst = worst.max((cached - formula(x)).abs() / formula(x));
        }
    }
    assert!(worst < 0.01, "cached irradiance off by {worst:.2e}");
    // A one-step lattice: its nodes are the corners, exact there.
    let coarse = DirectCache::new(&p, Shading::new(&p, Quality::DEFAULT), 100.0);
    let tri = &p.triangles[floor[0] as usize];
    for v in tri.v {
        let x = v + (tri.v.iter().sum::<DVec3>() / 3.0 - v) * 1e-6;
        let rel = (coarse.white_radiance(floor[0], DVec3::Y, x).x - formula(x)).abs() / formula(x);
        assert!(rel < 1e-5, "at corner {v}: {rel:e}");
    }

    // Behind a straight edge (an occluder at height 0.75 over z > 0): the mean over the floor.
    let d = desc(
        vec![
            rect(-4.0, 4.0, -4.0, 4.0, 0.0, false, 0),
            rect(-4.0, 4.0, 0.0, 4.0, 0.75, false, 2),
            lamp(-0.5, 0.5, -0.5, 0.5, h, Rgb::ONE, 1),
        ],
        vec![
            diffuse("floor", 1.0, false),
            diffuse("lamp", 0.0, false),
            diffuse("occluder", 0.5, true),
        ],
        camera(eye, DVec3::new(0.0, 0.0, 0.5), 16, 16),
    );
    let p = PreparedScene::new(&d);
    let floor: Vec<u32> = (0..p.triangles.len() as u32)
        .filter(|&t| {
            let tri = &p.triangles[t as usize];
            tri.ng.y > 0.5 && tri.v.iter().all(|v| v.y.abs() < 1e-12)
        })
        .collect();
    let shading = Shading::new(&p, Quality::DEFAULT);
    let cache = DirectCache::new(&p, shading.clone(), 0.1);
    let (mut exact, mut cached) = (0.0, 0.0);
    for i in 0..60 {
        for j in 0..60 {
            let x = DVec3::new(-2.95 + 0.1 * f64::from(i), 0.0, -2.95 + 0.1 * f64::from(j));
            let t = holding(&p, &floor, x);
            cached += cache.white_radiance(t, DVec3::Y, x).x;
            let b = bundles_at(&p, t, x, eye);
            exact += shading
                .shade_point(x, DVec3::Y, DVec3::Y, DVec3::Y, &p.materials[0].bsdf, &b)
                .radiance
                .x;
        }
    }
    assert!(exact > 0.0);
    let rel = (cached - exact).abs() / exact;
    assert!(
        rel < 1e-3,
        "mean cached {cached} vs exact {exact}: {rel:.2e}"
    );
}

/// The direct light a gather reads from the cache ([`bt_core::direct_cache`]) where a shadow's
/// edge crosses a large triangle's lattice: a plate's straight edge between a square lamp and
/// a floor casts a penumbra (x from 1.17 to 1.5) narrower than the lattice's spacing (1.3), so
/// interpolating the nodes there would blur it across a node spacing (0.46 of the light off);
/// the cache reads a sub-lattice, computed exactly, on the lattice triangles the edge
/// crosses, and computes a point exactly where even its sub-lattice triangle is not smooth,
/// with the light bundles its nodes were made with (3.2e-3 off at most).
#[test]
fn the_direct_light_cache_is_exact_across_a_shadow_edge() {
    let (l, h) = (Rgb::splat(4.0), 4.0);
    let eye = DVec3::new(0.0, 6.0, 0.1);
    let d = desc(
        vec![
            rect(-10.0, 10.0, -10.0, 10.0, 0.0, false, 0),
            rect(1.0, 6.0, -6.0, 6.0, 1.0, false, 0),
            lamp(-0.5, 0.5, -0.5, 0.5, h, l, 1),
        ],
        vec![diffuse("grey", 0.5, false), diffuse("lamp", 0.0, false)],
        camera(eye, DVec3::ZERO, 16, 16),
    );
    let p = PreparedScene::new(&d);
    let floor = (0..p.triangles.len() as u32)
        .filter(|&t| {
            let tri = &p.triangles[t as usize];
            tri.ng.y > 0.5 && tri.v.iter().all(|v| v.y == 0.0)
        })
        .collect::<Vec<_>>();
    let shading = Shading::new(&p, Quality::DEFAULT);
    let cache = bt_core::direct_cache::DirectCache::new(&p, shading.clone(), 2.0);
    let white = Bsdf::Diffuse {
        reflectance: Rgb::ONE,
    };
    let mut worst: f64 = 0.0;
    for i in 0..=40 {
        for z in [-2.0, -0.7, 0.3, 1.9] {
            let x = DVec3::new(0.9 + 0.02 * f64::from(i), 0.0, z);
            let &t = floor
                .iter()
                .find(|&&t| {
                    let b = p.triangles[t as usize].barycentric(x);
                    b.iter().all(|&w| w >= 0.0)
                })
                .unwrap();
            let cached = cache.white_radiance(t, DVec3::Y, x);
            let exact = shading
                .shade_point(
                    x,
                    DVec3::Y,
                    DVec3::Y,
                    DVec3::Y,
                    &white,
                    &bundles_at(&p, t, x, eye),
                )
                .radiance;
            // Relative to the light there without the plate.
            let lit = l.x / PI * rect_integral(x, -0.5, 0.5, -0.5, 0.5, h);
            worst = worst.max((cached.x - exact.x).abs() / lit);
        }
    }
    assert!(
        worst < 1e-2,
        "cached direct light off by {worst} of the unshadowed light"
    );
}
