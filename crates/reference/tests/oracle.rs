//! The oracle checked against closed forms and invariants: a fully visible sphere light over
//! a Lambertian plane, BSDF sampling that never creates energy, more bounces that add less
//! and less in a closed room, and the same image on any number of threads.

use glam::DVec3;
use reference::integrator::{bsdf_pdf, sample_bsdf, trace, Quantity};
use reference::rng::Pcg32;
use reference::{render, Settings, TracerScene};
use scene::{Bsdf, Camera, Material, Mesh, RenderHints, Rgb, SceneDesc, SphereLight};

fn plane_scene(rho: f64, light: SphereLight) -> SceneDesc {
    let s = 100.0;
    SceneDesc {
        file: "test".into(),
        meshes: vec![Mesh {
            name: "floor".into(),
            positions: vec![
                DVec3::new(-s, 0.0, -s),
                DVec3::new(-s, 0.0, s),
                DVec3::new(s, 0.0, s),
                DVec3::new(s, 0.0, -s),
            ],
            normals: None,
            triangles: vec![[0, 1, 2], [0, 2, 3]],
            material: 0,
            emission: None,
            uvs: None,
        }],
        materials: vec![Material {
            name: "white".into(),
            bsdf: Bsdf::Diffuse {
                reflectance: Rgb::splat(rho),
            },
            two_sided: false,
            textures: Default::default(),
        }],
        lights: vec![light],
        camera: Camera::look_at(DVec3::new(0.0, 5.0, 5.0), DVec3::ZERO, DVec3::Y, 40.0, 8, 8)
            .unwrap(),
        hints: RenderHints::default(),
        warnings: vec![],
        punctual: Vec::new(),
    }
}

/// Mean and standard error of `n` samples of `f`.
fn estimate(n: usize, mut f: impl FnMut() -> f64) -> (f64, f64) {
    let (mut s, mut s2) = (0.0, 0.0);
    for _ in 0..n {
        let v = f();
        s += v;
        s2 += v * v;
    }
    let m = s / n as f64;
    let var = (s2 / n as f64 - m * m).max(0.0);
    (m, (var / n as f64).sqrt())
}

#[test]
fn unoccluded_sphere_light_over_lambertian_plane_matches_closed_form() {
    let light = SphereLight {
        center: DVec3::new(0.3, 2.0, -0.2),
        radius: 0.4,
        radiance: Rgb::splat(10.0),
    };
    let rho = 0.6;
    let desc = plane_scene(rho, light.clone());
    let s = TracerScene::new(&desc);
    let mut rng = Pcg32::new(7, 1);
    for x in [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.5, 0.0, 0.7),
        DVec3::new(-2.0, 0.0, -1.0),
    ] {
        // Look at x from a point that keeps the light out of the camera ray.
        let eye = x + DVec3::new(0.0, 1.0, 3.0);
        let dir = (x - eye).normalize();
        let (m, se) = estimate(40_000, || {
            trace(&s, eye, dir, 1, Quantity::Radiance, &mut rng).x
        });
        let to = light.center - x;
        let d = to.length();
        let cos = to.y / d;
        let e = std::f64::consts::PI * light.radiance.x * (light.radius / d).powi(2) * cos;
        let exact = rho / std::f64::consts::PI * e;
        assert!(
            (m - exact).abs() < 4.0 * se + 1e-6 * exact,
            "at {x:?}: {m} ± {se}, exact {exact}"
        );
    }
}

#[test]
fn bsdf_sampling_never_creates_energy_and_matches_its_density() {
    let n = DVec3::Z;
    let materials = [
        Bsdf::Diffuse {
            reflectance: Rgb::ONE,
        },
        Bsdf::Beckmann {
            specular: Rgb::ONE,
            alpha: 0.1,
        },
        Bsdf::Beckmann {
            specular: Rgb::ONE,
            alpha: 0.6,
        },
        Bsdf::Facet {
            reflectance: Rgb::splat(0.1),
            sigma: 0.3,
        },
    ];
    let mut rng = Pcg32::new(3, 9);
    for bsdf in &materials {
        for theta in [0.1f64, 0.7, 1.2] {
            let wo = DVec3::new(theta.sin(), 0.0, theta.cos());
            // Directional albedo by importance sampling.
            let (a, se) = estimate(100_000, || {
                sample_bsdf(bsdf, n, wo, &mut rng).map_or(0.0, |s| s.weight.x)
            });
            // The same integral by uniform hemisphere sampling of f cos.
            let (b, se_b) = estimate(400_000, || {
                let wi = reference::sampling::uniform_hemisphere(n, rng.next_f64(), rng.next_f64());
                bsdf.eval_local(n, wi, wo).x * wi.z * 2.0 * std::f64::consts::PI
            });
            assert!(
                (a - b).abs() < 4.0 * (se * se + se_b * se_b).sqrt() + 1e-3,
                "{bsdf:?} at θ={theta}: sampled {a} ± {se}, uniform {b} ± {se_b}"
            );
            if !matches!(bsdf, Bsdf::Facet { .. }) {
                assert!(a <= 1.0 + 4.0 * se, "{bsdf:?} at θ={theta}: albedo {a} > 1");
            }
            if matches!(bsdf, Bsdf::Diffuse { .. }) {
                assert!(
                    (a - 1.0).abs() < 4.0 * se + 1e-9,
                    "white diffuse albedo {a}"
                );
            }
            // The density integrates to at most one over the hemisphere.
            let (p, se_p) = estimate(200_000, || {
                let wi = reference::sampling::uniform_hemisphere(n, rng.next_f64(), rng.next_f64());
                bsdf_pdf(bsdf, n, wo, wi) * 2.0 * std::f64::consts::PI
            });
            assert!(p <= 1.0 + 4.0 * se_p, "{bsdf:?}: pdf integrates to {p}");
        }
    }
}

/// A closed room (a cube seen from inside) of albedo 0.5 with one light inside.
fn closed_room() -> SceneDesc {
    let mut room = scene::shapes::cube("room");
    room.flip();
    SceneDesc {
        file: "room".into(),
        meshes: vec![room],
        materials: vec![Material {
            name: "grey".into(),
            bsdf: Bsdf::Diffuse {
                reflectance: Rgb::splat(0.5),
            },
            two_sided: false,
            textures: Default::default(),
        }],
        lights: vec![SphereLight {
            center: DVec3::new(0.3, 0.6, 0.2),
            radius: 0.15,
            radiance: Rgb::splat(5.0),
        }],
        camera: Camera::look_at(
            DVec3::new(-0.8, -0.5, -0.8),
            DVec3::new(0.5, 0.2, 0.6),
            DVec3::Y,
            80.0,
            24,
            24,
        )
        .unwrap(),
        hints: RenderHints::default(),
        warnings: vec![],
        punctual: Vec::new(),
    }
}

#[test]
fn more_bounces_add_less_and_less_energy_in_a_closed_room() {
    let desc = closed_room();
    let means: Vec<f64> = (1..=4)
        .map(|b| {
            render(
                &desc,
                &Settings {
                    spp: 256,
                    max_bounces: b,
                    seed: 1,
                    quantity: Quantity::Radiance,
                },
                &|_| {},
            )
            .mean()[0]
        })
        .collect();
    let steps: Vec<f64> = means.windows(2).map(|w| w[1] - w[0]).collect();
    for (k, d) in steps.iter().enumerate() {
        assert!(*d > 0.0, "bounce {} added no light: {means:?}", k + 2);
    }
    // Each extra bounce passes on at most the albedo (0.5) of the light of the one before,
    // up to the room's geometry: never more than it.
    for w in steps.windows(2) {
        assert!(
            w[1] < w[0] * 0.8,
            "bounce contributions do not shrink: {steps:?}"
        );
    }
}

#[test]
fn same_seed_gives_the_same_image_on_one_and_two_threads() {
    let desc = scene::default_scene::load().unwrap();
    let mut desc = desc;
    desc.camera.width = 48;
    desc.camera.height = 40;
    let settings = Settings {
        spp: 4,
        max_bounces: 2,
        seed: 42,
        quantity: Quantity::Radiance,
    };
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&desc, &settings, &|_| {}))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.pixels, b.pixels);
    let c = render(
        &desc,
        &Settings {
            seed: 43,
            ..settings.clone()
        },
        &|_| {},
    );
    assert_ne!(
        a.pixels, c.pixels,
        "a different seed should give different noise"
    );
}

#[test]
fn a_light_inside_a_closed_box_leaks_nothing() {
    let mut desc = closed_room();
    // The camera outside the (one-sided, inward-facing) room looks at its outside: black.
    desc.camera = Camera::look_at(
        DVec3::new(3.0, 2.0, 4.0),
        DVec3::ZERO,
        DVec3::Y,
        50.0,
        16,
        16,
    )
    .unwrap();
    let film = render(
        &desc,
        &Settings {
            spp: 16,
            max_bounces: 3,
            seed: 0,
            quantity: Quantity::Radiance,
        },
        &|_| {},
    );
    assert!(film.pixels.iter().all(|p| *p == [0.0; 3]));
}

#[test]
fn albedo_of_the_first_surface_is_its_reflectance() {
    let light = SphereLight {
        center: DVec3::new(0.0, 50.0, 0.0),
        radius: 1.0,
        radiance: Rgb::ONE,
    };
    let desc = plane_scene(0.25, light);
    let film = render(
        &desc,
        &Settings {
            spp: 4,
            max_bounces: 1,
            seed: 0,
            quantity: Quantity::Albedo,
        },
        &|_| {},
    );
    assert!(film.pixels.iter().all(|p| (p[0] - 0.25).abs() < 1e-6));
}
