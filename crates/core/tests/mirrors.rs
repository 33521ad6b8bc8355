//! Mirror reflection by reflected bundles (thesis §2.6): exact against the mirrored view, and
//! against the reference path tracer.

mod common;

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
    let o = common::oracle(&d, 1024, 2, [3, 4]);
    // Leave out the light's reflection and 2 pixels around it: a few such pixels hold nearly
    // all of the oracle's variance, which two seeds measure poorly (see `near_lights`).
    let bright: Vec<bool> = b.pixels.iter().map(|p| p[1] > 3.0).collect();
    let skip: Vec<bool> = (0..b.pixels.len())
        .map(|i| {
            let (x, y) = ((i as u32 % W) as i64, (i as u32 / W) as i64);
            (-2..=2).any(|dy| {
                (-2..=2).any(|dx| {
                    let (xx, yy) = (x + dx, y + dy);
                    (0..i64::from(W)).contains(&xx)
                        && (0..i64::from(H)).contains(&yy)
                        && bright[(yy * i64::from(W) + xx) as usize]
                })
            })
        })
        .collect();
    let a = common::agreement(&b, &o, &skip);
    let (rms, oracle_rms, rel) = (a.rms, a.noise, a.relative_mean_error());
    eprintln!(
        "mirror: mean {:.5} vs {:.5} ({rel:.2e}); rms {rms:.3e} vs noise {oracle_rms:.3e}",
        a.mean, a.oracle_mean
    );
    assert!(rel < 1e-2, "mean relative error {rel}");
    assert!(
        rms < 1.3 * oracle_rms + 1e-4,
        "rms {rms} vs oracle noise {oracle_rms}"
    );
}

/// A smooth plastic (Mitsuba's `plastic`): a wall of it seen at grazing angles, where its
/// coat's Fresnel term varies threefold across the image, reflecting a lit floor and a box.
fn plastic_scene(diffuse: Rgb) -> SceneDesc {
    let (mut cube, light) = objects();
    cube.transform(&DMat4::from_translation(DVec3::new(-4.0, 0.0, -5.0)));
    let floor = Mesh {
        name: "floor".into(),
        positions: vec![
            DVec3::new(-20.0, 0.0, 20.0),
            DVec3::new(20.0, 0.0, 20.0),
            DVec3::new(20.0, 0.0, 0.0),
            DVec3::new(-20.0, 0.0, 0.0),
        ],
        normals: None,
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        material: 0,
        emission: None,
        uvs: None,
    };
    let mut d = desc(
        vec![cube, mirror_quad(), floor],
        light,
        DVec3::new(3.0, 1.0, 1.0),
        DVec3::new(-1.0, 0.7, 0.0),
    );
    d.materials[1] = Material {
        name: "plastic".into(),
        bsdf: Bsdf::plastic(diffuse, Rgb::ONE, 1.49 / 1.000277, false),
        two_sided: false,
        textures: Default::default(),
    };
    d.validate().unwrap();
    d
}

/// A black plastic shows only its coat's reflection, and a smooth gold conductor only its
/// own: the mirrored view (a mirror of reflectance 1) times the Fresnel term at each pixel's
/// angle of incidence, channel by channel.
#[test]
fn coats_and_conductors_reflect_by_their_fresnel_term() {
    let gold = Bsdf::Conductor {
        specular: Rgb::ONE,
        eta: Rgb::new(0.143_036, 0.375_307, 1.442_045),
        k: Rgb::new(3.982_997, 2.385_556, 1.603_359),
    };
    let base = plastic_scene(Rgb::ZERO);
    let mut mirror = base.clone();
    mirror.materials[1].bsdf = Bsdf::Mirror {
        reflectance: Rgb::ONE,
    };
    let b = image(&mirror, 2);
    let frame = bt_core::camera_bundles::Frame::new(&base.camera);
    for bsdf in [base.materials[1].bsdf.clone(), gold] {
        let (_, fresnel) = bsdf.coat().unwrap();
        let mut d = base.clone();
        d.materials[1].bsdf = bsdf;
        let a = image(&d, 2);
        let (mut seen, mut lo, mut hi) = (0, Rgb::INFINITY, Rgb::ZERO);
        for y in 0..H {
            for x in 0..W {
                let (p, q) = (a.get(x, y), b.get(x, y));
                if q[1] <= 0.01 {
                    assert!(
                        p[1] <= q[1] + 1e-6,
                        "pixel ({x}, {y}): {} over the mirror's {}",
                        p[1],
                        q[1]
                    );
                    continue;
                }
                // Where the mirrored view has an edge in the pixel, what it shows there sits
                // off the pixel's centre: compare where it is smooth (neighbours within 10%).
                let smooth = [(-1i64, 0i64), (1, 0), (0, -1), (0, 1)]
                    .iter()
                    .all(|&(dx, dy)| {
                        let (xx, yy) = (i64::from(x) + dx, i64::from(y) + dy);
                        (0..i64::from(W)).contains(&xx)
                            && (0..i64::from(H)).contains(&yy)
                            && (b.get(xx as u32, yy as u32)[1] - q[1]).abs() <= 0.1 * q[1]
                    });
                if !smooth {
                    continue;
                }
                let dir = frame
                    .direction(glam::DVec2::new(f64::from(x) + 0.5, f64::from(y) + 0.5))
                    .normalize();
                // Only rays that meet the wall (z = 0, within the quad, above the floor) see
                // it; the others see the floor, whose light reflected by the wall differs.
                let hit = base.camera.position - dir * (base.camera.position.z / dir.z);
                if dir.z >= 0.0 || hit.x.abs() > 20.0 || hit.y.abs() > 20.0 || hit.y < 0.0 {
                    continue;
                }
                let f = fresnel.eval(-dir.z);
                (lo, hi) = (lo.min(f), hi.max(f));
                for c in 0..3 {
                    let ratio = f64::from(p[c]) / f64::from(q[c]);
                    // The term is taken at each piece's centroid, the pixel's centre here up
                    // to the pieces a silhouette cuts.
                    assert!(
                        (ratio - f[c]).abs() <= 2e-3 * f[c] + 1e-4,
                        "pixel ({x}, {y}) channel {c}: {fresnel:?} / mirror {ratio} vs F {}",
                        f[c]
                    );
                }
                seen += 1;
            }
        }
        // Over these angles the dielectric's term varies threefold, gold's blue by 30%.
        let spread = (hi / lo).max_element();
        assert!(
            seen > 40 && spread > 1.25,
            "{seen} pixels, F from {lo} to {hi}"
        );
    }
}

/// A plastic wall against the reference path tracer (its coat sampled by its Fresnel term,
/// its base by the cosine): base and coat in direct light (the light seen in the coat), and a
/// black base's coat reflecting the lit floor and box, which also light the floor through
/// it. (Two bounces off a coloured base add the floor's and the wall's diffuse
/// interreflection, where the gathers of this 40-unit corner are 4% dark: a gathers' matter,
/// `docs/interreflection.md`.)
#[test]
fn a_plastic_agrees_with_the_reference_tracer() {
    for (diffuse, bounces) in [(Rgb::new(0.3, 0.5, 0.2), 1), (Rgb::ZERO, 2)] {
        let d = plastic_scene(diffuse);
        let b = image(&d, bounces);
        let o = common::oracle(&d, 1024, bounces, [5, 6]);
        // The light seen in the coat: a few pixels that hold most of the oracle's variance.
        let skip: Vec<bool> = b.pixels.iter().map(|p| p[1] > 3.0).collect();
        let a = common::agreement(&b, &o, &skip);
        let (rms, oracle_rms, rel) = (a.rms, a.noise, a.relative_mean_error());
        eprintln!(
            "plastic {diffuse}, {bounces} bounces: mean {:.5} vs {:.5} ({rel:.2e}); rms {rms:.3e} vs noise {oracle_rms:.3e}",
            a.mean, a.oracle_mean
        );
        assert!(rel < 1e-2, "mean relative error {rel}");
        assert!(
            rms < 1.3 * oracle_rms + 1e-4,
            "rms {rms} vs oracle noise {oracle_rms}"
        );
    }
}

/// Mitsuba's Cornell box with its white surfaces and blocks in smooth `plastic`
/// (`scenes/mitsuba_cbox/cbox-plastic.xml`, ours) against Mitsuba 3's own render of the file
/// (`llvm_ad_rgb`, 16,384 samples per pixel, 128², stored beside it): direct light and two
/// bounces within 0.5% of its mean, the per-pixel RMSE at its noise (without the coats'
/// reflections the RMSE is 1.9e-2).
#[test]
fn a_plastic_cornell_box_agrees_with_mitsuba() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/mitsuba_cbox");
    let mut d = scene::load_scene(&root.join("cbox-plastic.xml")).unwrap();
    (d.camera.width, d.camera.height) = (128, 128);
    for (bounces, file) in [(1, "mitsuba_plastic_d1.exr"), (2, "mitsuba_plastic_d2.exr")] {
        let ours = image(&d, bounces);
        let theirs = film::input::read_image(&root.join(file)).unwrap();
        let (rel, rmse) = common::against_image(&ours, &theirs);
        eprintln!("cbox-plastic.xml, {bounces} bounce(s), against Mitsuba: mean {rel:+.3e}, RMSE {rmse:.2e}");
        assert!(rel.abs() < 5e-3, "mean {rel:+.2e} off Mitsuba's");
        assert!(rmse < 3e-3, "RMSE {rmse:.2e}");
    }
}

/// A mirror's reflectance given by a texture is read where each ray meets it: a checkerboard
/// of one colour on a mirror of reflectance 1 shows what a mirror of that colour shows, and a
/// checkerboard of two colours shows each where its checks are.
#[test]
fn a_textured_mirror_reflects_by_its_texture() {
    let (cube, light) = objects();
    let eye = DVec3::new(0.0, 1.0, 4.0);
    let mut quad = mirror_quad();
    quad.uvs = Some(
        quad.positions
            .iter()
            .map(|p| glam::DVec2::new(p.x, p.y) * 0.25)
            .collect(),
    );
    let plain = |reflectance: Rgb| {
        let mut d = desc(
            vec![cube.clone(), quad.clone()],
            light.clone(),
            eye,
            DVec3::new(0.0, 1.0, 0.0),
        );
        d.materials[1].bsdf = Bsdf::Mirror { reflectance };
        d
    };
    let (c0, c1) = (Rgb::new(0.5, 0.25, 0.1), Rgb::new(0.2, 0.6, 0.3));
    let textured = |a: Rgb, b: Rgb| {
        let mut d = plain(Rgb::ONE);
        d.materials[1].textures.reflectance = Some(scene::texture::Texture::checkerboard(a, b));
        image(&d, 2)
    };
    let (one, want) = (image(&plain(Rgb::ONE), 2), image(&plain(c0), 2));
    let same = textured(c0, c0);
    let mut seen = 0;
    for (k, (p, q)) in same.pixels.iter().zip(&want.pixels).enumerate() {
        for c in 0..3 {
            assert!(
                (p[c] - q[c]).abs() <= 1e-6 * q[c].abs().max(1e-3),
                "pixel {k} channel {c}: {} vs {}",
                p[c],
                q[c]
            );
        }
        seen += usize::from(q[1] > 0.01);
    }
    assert!(seen > 30, "{seen} pixels show the box in the mirror");
    // Two colours: every pixel shows one check's colour, or a mix of the two where a check's
    // edge crosses it.
    let two = textured(c0, c1);
    for (p, q) in two.pixels.iter().zip(&one.pixels) {
        if q[1] <= 0.01 || q[1] > 3.0 {
            continue;
        }
        let r = [0, 1, 2].map(|c| f64::from(p[c]) / f64::from(q[c]));
        let t = (r[0] - c1.x) / (c0.x - c1.x);
        assert!((-1e-3..=1.0 + 1e-3).contains(&t), "{r:?}");
        for c in 0..3 {
            let mix = c1[c] + t * (c0[c] - c1[c]);
            assert!(
                (r[c] - mix).abs() <= 2e-3,
                "{r:?} vs a mix {t} of the checks"
            );
        }
    }
}
