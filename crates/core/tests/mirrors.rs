//! Mirror reflection by reflected bundles (thesis §2.6): exact against the mirrored view, and
//! against the reference path tracer.

use bt_core::integrator::{render_bounces, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::Quality;
use film::Film;
use glam::{DMat4, DQuat, DVec3};
use scene::{Bsdf, Camera, Material, Mesh, RenderHints, Rgb, SceneDesc, SphereLight};

const W: u32 = 32;
const H: u32 = 24;

fn materials() -> Vec<Material> {
    vec![
        Material {
            name: "box".into(),
            bsdf: Bsdf::Diffuse {
                reflectance: Rgb::new(0.7, 0.5, 0.3),
            },
            two_sided: false,
            textures: Default::default(),
        },
        Material {
            name: "mirror".into(),
            bsdf: Bsdf::Mirror {
                reflectance: Rgb::new(0.9, 0.85, 0.8),
            },
            two_sided: false,
            textures: Default::default(),
        },
    ]
}

/// A box and a light behind the camera, which sees only the mirror.
fn objects() -> (Mesh, SphereLight) {
    let mut cube = scene::shapes::cube("box");
    cube.transform(&DMat4::from_scale_rotation_translation(
        DVec3::new(1.2, 1.0, 0.8),
        DQuat::from_rotation_y(0.6),
        DVec3::new(0.3, 0.6, 7.5),
    ));
    let light = SphereLight {
        center: DVec3::new(1.6, 2.6, 4.6),
        radius: 0.3,
        radiance: Rgb::splat(30.0),
    };
    (cube, light)
}

fn mirror_quad() -> Mesh {
    Mesh {
        name: "mirror".into(),
        positions: vec![
            DVec3::new(-20.0, -20.0, 0.0),
            DVec3::new(20.0, -20.0, 0.0),
            DVec3::new(20.0, 20.0, 0.0),
            DVec3::new(-20.0, 20.0, 0.0),
        ],
        normals: None,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material: 1,
        emission: None,
        uvs: None,
    }
}

fn desc(meshes: Vec<Mesh>, light: SphereLight, eye: DVec3, target: DVec3) -> SceneDesc {
    let mut d = SceneDesc {
        file: "mirror test".into(),
        meshes,
        materials: materials(),
        lights: vec![light],
        camera: Camera::look_at(eye, target, DVec3::Y, 50.0, W, H).unwrap(),
        hints: RenderHints::default(),
        warnings: vec![],
        punctual: Vec::new(),
    };
    d.validate().unwrap();
    d
}

fn image(d: &SceneDesc, bounces: u32) -> Film {
    let p = PreparedScene::new(d);
    render_bounces(
        &p,
        &d.camera,
        &[Output::Radiance],
        &Quality::DEFAULT,
        bounces,
        &|_| {},
    )
    .0
    .remove(0)
}

#[test]
fn a_mirror_shows_the_mirrored_view_pixel_for_pixel() {
    let (cube, light) = objects();
    let eye = DVec3::new(0.0, 1.0, 4.0);
    let with_mirror = desc(
        vec![cube.clone(), mirror_quad()],
        light.clone(),
        eye,
        DVec3::new(0.0, 1.0, 0.0),
    );
    let seen = image(&with_mirror, 2);
    // The same rays from the eye mirrored in z = 0, looking along +z, without the mirror: the
    // mirror's frame is that camera's, left and right swapped.
    let direct = desc(
        vec![cube],
        light,
        DVec3::new(0.0, 1.0, -4.0),
        DVec3::new(0.0, 1.0, 0.0),
    );
    let truth = image(&direct, 1);
    let k = [0.9f32, 0.85, 0.8];
    let mut lit = 0;
    for y in 0..H {
        for x in 0..W {
            let (a, b) = (seen.get(x, y), truth.get(W - 1 - x, y));
            for c in 0..3 {
                let want = b[c] * k[c];
                // Equal up to the adaptive refinement's tolerance: the mirror is a candidate
                // occluder too, which changes where pixel pieces are refined.
                assert!(
                    (a[c] - want).abs() <= 3e-3 * want.abs().max(0.01),
                    "pixel ({x}, {y}) channel {c}: in the mirror {} vs mirrored view {want}",
                    a[c]
                );
            }
            if a[1] > 0.01 && a[1] < 20.0 {
                lit += 1;
            }
        }
    }
    assert!(lit > 30, "the box is seen in the mirror ({lit} pixels)");
    // One bounce: the mirror shows the light only.
    let one = image(&with_mirror, 1);
    let light_pixels = one.pixels.iter().filter(|p| p[1] > 0.0).count();
    assert!(
        light_pixels > 0 && light_pixels < 40,
        "{light_pixels} light pixels"
    );
    for (p, q) in one.pixels.iter().zip(&seen.pixels) {
        assert!(p[1] == 0.0 || (p[1] - q[1]).abs() <= 3e-3 * q[1]);
    }
}

#[test]
fn a_mirror_agrees_with_the_reference_tracer() {
    let (cube, light) = objects();
    let eye = DVec3::new(0.0, 1.0, 4.0);
    let d = desc(
        vec![cube, mirror_quad()],
        light,
        eye,
        DVec3::new(0.0, 1.0, 0.0),
    );
    let b = image(&d, 2);
    let oracle = |seed| {
        reference::render(
            &d,
            &reference::Settings {
                spp: 1024,
                max_bounces: 2,
                seed,
                quantity: reference::Quantity::Radiance,
            },
            &|_| {},
        )
    };
    let (o1, o2) = (oracle(3), oracle(4));
    // Leave out the light's reflection and 2 pixels around it: a few such pixels hold nearly
    // all of the oracle's variance, which two seeds measure poorly (see `near_lights`).
    let bright: Vec<bool> = b.pixels.iter().map(|p| p[1] > 3.0).collect();
    let keep: Vec<bool> = (0..b.pixels.len())
        .map(|i| {
            let (x, y) = ((i as u32 % W) as i64, (i as u32 / W) as i64);
            !(-2..=2).any(|dy| {
                (-2..=2).any(|dx| {
                    let (xx, yy) = (x + dx, y + dy);
                    (0..i64::from(W)).contains(&xx)
                        && (0..i64::from(H)).contains(&yy)
                        && bright[(yy * i64::from(W) + xx) as usize]
                })
            })
        })
        .collect();
    let (mut bias, mut noise, mut n, mut sb, mut so) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for i in (0..b.pixels.len()).filter(|&i| keep[i]) {
        for c in 0..3 {
            let (x, y1, y2) = (
                f64::from(b.pixels[i][c]),
                f64::from(o1.pixels[i][c]),
                f64::from(o2.pixels[i][c]),
            );
            bias += (x - (y1 + y2) / 2.0).powi(2);
            noise += ((y1 - y2) / 2.0).powi(2);
            n += 1.0;
            sb += x;
            so += (y1 + y2) / 2.0;
        }
    }
    let (rms, oracle_rms) = ((bias / n).sqrt(), (noise / n).sqrt());
    let rel = (sb - so).abs() / so;
    eprintln!(
        "mirror: mean {:.5} vs {:.5} ({rel:.2e}); rms {rms:.3e} vs noise {oracle_rms:.3e}",
        sb / n,
        so / n
    );
    assert!(rel < 1e-2, "mean relative error {rel}");
    assert!(
        rms < 1.3 * oracle_rms + 1e-4,
        "rms {rms} vs oracle noise {oracle_rms}"
    );
}
