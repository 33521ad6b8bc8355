//! Lights without extent (issue 14): point, spot and directional lights against their closed
//! forms, and hard shadows cut exactly on the film (`crates/core/src/hard_shadow.rs`): a
//! square occluder's shadow on a floor seen straight down, each pixel against the integral of
//! the closed form over the pixel's lit part, and the image against the reference tracer.

mod common;

use std::f64::consts::PI;

use bt_core::camera_bundles::Frame;
use bt_core::integrator::{render, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::{Quality, Shading};
use common::{assert_agrees, bundles_at, direct_image, oracle};
use glam::{DVec2, DVec3};
use scene::{Bsdf, Camera, Material, Mesh, PunctualLight, RenderHints, Rgb, SceneDesc};

fn grey(r: f64) -> Material {
    Material {
        name: "grey".into(),
        bsdf: Bsdf::Diffuse {
            reflectance: Rgb::splat(r),
        },
        two_sided: false,
        textures: Default::default(),
    }
}

/// The square `[-h, h]²` at height `y`, facing up.
fn square(h: f64, y: f64) -> Mesh {
    Mesh {
        name: format!("square {h} at {y}"),
        positions: vec![
            DVec3::new(-h, y, -h),
            DVec3::new(h, y, -h),
            DVec3::new(h, y, h),
            DVec3::new(-h, y, h),
        ],
        normals: None,
        triangles: vec![[0, 2, 1], [0, 3, 2]],
        material: 0,
        emission: None,
        uvs: None,
    }
}

fn desc(meshes: Vec<Mesh>, punctual: Vec<PunctualLight>, camera: Camera) -> SceneDesc {
    let black = Material {
        name: "black".into(),
        bsdf: Bsdf::Diffuse {
            reflectance: Rgb::ZERO,
        },
        two_sided: true,
        textures: Default::default(),
    };
    let mut d = SceneDesc {
        file: "test".into(),
        meshes,
        materials: vec![grey(0.5), black],
        lights: vec![],
        camera,
        hints: RenderHints::default(),
        warnings: vec![],
        punctual,
    };
    d.validate().unwrap();
    d
}

#[test]
fn point_spot_and_directional_lights_match_their_closed_forms() {
    let pos = DVec3::new(0.3, 2.0, -0.2);
    let spot_pos = DVec3::new(-1.0, 3.0, 0.5);
    let axis = DVec3::new(0.2, -1.0, 0.1).normalize();
    let dir = DVec3::new(0.3, -1.0, 0.2).normalize();
    let lights = vec![
        PunctualLight::Point {
            position: pos,
            intensity: Rgb::new(5.0, 4.0, 3.0),
        },
        PunctualLight::Spot {
            position: spot_pos,
            axis,
            intensity: Rgb::splat(7.0),
            beam_width: 10f64.to_radians(),
            cutoff: 25f64.to_radians(),
        },
        PunctualLight::Directional {
            direction: dir,
            irradiance: Rgb::splat(0.8),
        },
    ];
    let eye = DVec3::new(0.0, 4.0, 3.0);
    let d = desc(
        vec![square(10.0, 0.0)],
        lights.clone(),
        Camera::look_at(eye, DVec3::ZERO, DVec3::Y, 50.0, 8, 8).unwrap(),
    );
    let p = PreparedScene::new(&d);
    let mut in_beam = 0;
    let mut in_falloff = 0;
    for k in 0..40 {
        let t = f64::from(k) / 40.0;
        let x = DVec3::new(-2.0 + 3.0 * t, 0.0, 1.5 - 2.5 * t * t);
        let b = bundles_at(&p, 0, x, eye);
        let wo = (eye - x).normalize();
        let got = Shading::new(&p, Quality::DEFAULT)
            .shade_point(x, DVec3::Y, DVec3::Y, wo, &p.materials[0].bsdf, &b)
            .radiance;
        // ρ/π · (I cos θ / d² for the points, E cos θ for the directional light).
        let mut want = Rgb::ZERO;
        let to = pos - x;
        want += Rgb::new(5.0, 4.0, 3.0) * (to.y / to.length().powi(3));
        let to = spot_pos - x;
        let cos_axis = -to.normalize().dot(axis);
        let theta = cos_axis.acos();
        let falloff = if theta <= 10f64.to_radians() {
            in_beam += 1;
            1.0
        } else if theta < 25f64.to_radians() {
            in_falloff += 1;
            (25f64.to_radians() - theta) / 15f64.to_radians()
        } else {
            0.0
        };
        want += Rgb::splat(7.0) * (falloff * to.y / to.length().powi(3));
        want += Rgb::splat(0.8) * (-dir.y);
        want *= 0.5 / PI;
        let rel = ((got - want) / want).abs().max_element();
        assert!(rel < 1e-12, "{x}: {got} vs {want} ({rel:e})");
    }
    assert!(in_beam > 0 && in_falloff > 0, "{in_beam} {in_falloff}");
}

/// Gauss–Legendre nodes and weights on [0, 1], four points.
const GAUSS4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

#[test]
fn a_hard_shadow_is_cut_exactly_on_the_film() {
    // Light at height 1 over the origin; a square occluder of half-side 0.2 at height 0.5 casts
    // the shadow [−0.4, 0.4]² on the floor; the camera looks straight down from height 4, so
    // the floor maps linearly onto the film and the shadow is an axis-aligned rectangle there.
    let (hl, ho, s) = (1.0, 0.5, 0.2);
    let i = 3.0;
    let eye = DVec3::new(0.013, 4.0, 0.021);
    let (w, h) = (48, 48);
    let cam = Camera::look_at(eye, eye - DVec3::Y, DVec3::Z, 30.0, w, h).unwrap();
    let mut occluder = square(s, ho);
    // Two-sided and black: it casts the shadow and shows nothing itself.
    occluder.material = 1;
    let d = desc(
        vec![square(10.0, 0.0), occluder],
        vec![PunctualLight::Point {
            position: DVec3::new(0.0, hl, 0.0),
            intensity: Rgb::splat(i),
        }],
        cam.clone(),
    );
    let p = PreparedScene::new(&d);
    let (films, _) = render(&p, &cam, &[Output::Radiance], &Quality::LOW, &|_| {});
    let frame = Frame::new(&cam);
    let floor = &p.triangles[0];
    let on_floor = |f: DVec2| frame.on_plane(floor, f).unwrap();
    // The shadow's and the occluder's film rectangles.
    let rect = |half: f64, y: f64| {
        let a = frame.project(DVec3::new(-half, y, -half)).unwrap();
        let b = frame.project(DVec3::new(half, y, half)).unwrap();
        (a.min(b), a.max(b))
    };
    let shadow = rect(s * hl / (hl - ho), 0.0);
    let seen = rect(s, ho);
    let radiance = |x: DVec3| {
        let to = DVec3::new(0.0, hl, 0.0) - x;
        0.5 / PI * i * to.y / to.length().powi(3)
    };
    let inside = |q: DVec2, r: (DVec2, DVec2)| q.cmpge(r.0).all() && q.cmple(r.1).all();
    let (mut edge_pixels, mut worst, mut worst_edge) = (0, 0.0f64, 0.0f64);
    for y in 0..h {
        for x in 0..w {
            let (lo, hi) = (
                DVec2::new(f64::from(x), f64::from(y)),
                DVec2::new(f64::from(x + 1), f64::from(y + 1)),
            );
            // Pixels the occluder covers (in part) are left out: only the floor is compared.
            if lo.cmplt(seen.1).all() && hi.cmpgt(seen.0).all() {
                continue;
            }
            // The pixel cut along the shadow's film lines into rectangles, each wholly lit or
            // wholly in shadow; the closed form integrated over the lit ones (Gauss 4 × 4).
            let cuts = |a: f64, b: f64, c0: f64, c1: f64| {
                let mut v = vec![a];
                v.extend([c0, c1].into_iter().filter(|&c| c > a && c < b));
                v.push(b);
                v
            };
            let xs = cuts(lo.x, hi.x, shadow.0.x, shadow.1.x);
            let ys = cuts(lo.y, hi.y, shadow.0.y, shadow.1.y);
            let mut want = 0.0;
            for xw in xs.windows(2) {
                for yw in ys.windows(2) {
                    let mid = DVec2::new(0.5 * (xw[0] + xw[1]), 0.5 * (yw[0] + yw[1]));
                    if inside(mid, shadow) {
                        continue;
                    }
                    for (gx, wx) in GAUSS4 {
                        for (gy, wy) in GAUSS4 {
                            let f = DVec2::new(
                                xw[0] + gx * (xw[1] - xw[0]),
                                yw[0] + gy * (yw[1] - yw[0]),
                            );
                            want +=
                                wx * wy * (xw[1] - xw[0]) * (yw[1] - yw[0]) * radiance(on_floor(f));
                        }
                    }
                }
            }
            let got = f64::from(films[0].get(x, y)[0]);
            let lit = radiance(on_floor((lo + hi) * 0.5));
            let e = (got - want).abs() / lit;
            if xs.len() > 2 || ys.len() > 2 {
                edge_pixels += 1;
                worst_edge = worst_edge.max(e);
            } else {
                worst = worst.max(e);
            }
        }
    }
    assert!(
        edge_pixels >= 40,
        "{edge_pixels} pixels on the shadow's edge"
    );
    // Exact coverage: what is left is the shading of each part at its centroid, second order in
    // the part's size (2.5e-4 of the lit value at these pixels, as far from the shadow), so the
    // pixels on the shadow's edge are no worse than the others (without the cut, visibility
    // sampled at the refinement's points fails here).
    assert!(worst < 5e-4, "worst relative error off the edge {worst:e}");
    assert!(
        worst_edge < 1.5 * worst,
        "on the edge {worst_edge:e}, elsewhere {worst:e}"
    );
}

#[test]
fn hard_shadows_agree_with_the_reference_tracer() {
    let eye = DVec3::new(0.0, 3.0, 2.5);
    let mut block = scene::shapes::cube("block");
    block.transform(
        &(glam::DMat4::from_translation(DVec3::new(0.1, 0.6, 0.0))
            * glam::DMat4::from_scale(DVec3::new(0.3, 0.2, 0.4))),
    );
    let d = desc(
        vec![square(3.0, 0.0), block],
        vec![
            PunctualLight::Point {
                position: DVec3::new(0.3, 2.0, -0.2),
                intensity: Rgb::splat(5.0),
            },
            PunctualLight::Directional {
                direction: DVec3::new(0.5, -1.0, 0.3).normalize(),
                irradiance: Rgb::new(0.3, 0.3, 0.4),
            },
        ],
        Camera::look_at(eye, DVec3::ZERO, DVec3::Y, 60.0, 32, 32).unwrap(),
    );
    let o = oracle(&d, 1024, 1, [41, 42]);
    assert_agrees("point and directional", &direct_image(&d), &o, 2e-3, 1.5);
}
