//! Light bundles (thesis §2.3, §2.5, §3, §4.2): closed forms for a visible, a half-hidden
//! and a partly hidden light; the area bundles' candidates are conservative; no light leaks
//! out of a closed box; the image agrees with the reference tracer; the same bits on any
//! number of threads; raising the quality moves the mean by less than the stated accuracy.

mod common;

use std::f64::consts::PI;

use bt_core::area_bundle::{area_bundle, AreaBundle, AreaClass, Candidate};
use bt_core::integrator::{render, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::{LitClass, Quality, Shading};
use common::{bundles_at, mean, near_lights};
use film::Film;
use glam::DVec3;
use scene::{Bsdf, Camera, Material, Mesh, RenderHints, Rgb, SceneDesc, SphereLight};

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

fn mesh(name: &str, positions: Vec<DVec3>, triangles: Vec<[u32; 3]>, material: usize) -> Mesh {
    Mesh {
        name: name.into(),
        positions,
        normals: None,
        triangles,
        material,
        emission: None,
        uvs: None,
    }
}

/// The square `[-h, h]²` at height `y`, facing up.
fn floor(h: f64, y: f64, material: usize) -> Mesh {
    mesh(
        "floor",
        vec![
            DVec3::new(-h, y, -h),
            DVec3::new(-h, y, h),
            DVec3::new(h, y, h),
            DVec3::new(h, y, -h),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
        material,
    )
}

fn desc(
    meshes: Vec<Mesh>,
    materials: Vec<Material>,
    lights: Vec<SphereLight>,
    camera: Camera,
) -> SceneDesc {
    let mut d = SceneDesc {
        file: "test".into(),
        meshes,
        materials,
        lights,
        camera,
        hints: RenderHints::default(),
        warnings: vec![],
        punctual: Vec::new(),
    };
    d.validate().unwrap();
    d
}

fn light(c: DVec3, r: f64, l: Rgb) -> SphereLight {
    SphereLight {
        center: c,
        radius: r,
        radiance: l,
    }
}

fn camera(eye: DVec3, target: DVec3, w: u32, h: u32) -> Camera {
    Camera::look_at(eye, target, DVec3::Y, 50.0, w, h).unwrap()
}

const FINE: Quality = Quality {
    shading_grid: 1,
    light_sides: 4096,
    glossy_grid: 1,
    max_refine: 0,
    ..Quality::DEFAULT
};

#[test]
fn a_fully_visible_sphere_over_a_lambertian_plane_matches_the_closed_form() {
    let (rho, l) = (0.6, Rgb::new(3.0, 2.0, 1.0));
    let c = DVec3::new(1.0, 2.0, 0.5);
    let r = 0.3;
    let eye = DVec3::new(0.0, 3.0, 6.0);
    let d = desc(
        vec![floor(10.0, 0.0, 0)],
        vec![diffuse("floor", rho, false)],
        vec![light(c, r, l)],
        camera(eye, DVec3::ZERO, 32, 24),
    );
    let p = PreparedScene::new(&d);
    for x in [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.0, 0.5),
        DVec3::new(-3.0, 0.0, 2.0),
        DVec3::new(4.0, 0.0, -5.0),
    ] {
        let b = bundles_at(&p, 0, x, eye);
        assert_eq!(b[0].class, AreaClass::FullyLit);
        let dist = (c - x).length();
        // E = π L sin²α cos θ for a sphere wholly above the horizon; L_o = ρ/π E.
        let exact = l * (rho * (r / dist).powi(2) * (c.y - x.y) / dist);
        let wo = (eye - x).normalize();
        for (q, tol) in [(FINE, 1e-6), (Quality::DEFAULT, 2e-3), (Quality::LOW, 2e-2)] {
            let s = Shading::new(&p, q).shade_point(
                x,
                DVec3::Y,
                DVec3::Y,
                wo,
                &p.materials[0].bsdf,
                &b,
            );
            let rel = ((s.radiance - exact) / exact).abs().max_element();
            assert!(
                rel < tol,
                "{x:?} sides {}: {:?} vs {exact:?} ({rel:e})",
                q.light_sides,
                s.radiance
            );
            assert_eq!(s.class, LitClass::Lit);
            assert!((s.fractions[0] - 1.0).abs() < 1e-12);
        }
    }
    // Through the whole pipeline: each pixel against the closed form at its centre's ray.
    let (films, _) = render(
        &p,
        &d.camera,
        &[Output::Radiance],
        &Quality::DEFAULT,
        &|_| {},
    );
    let frame = bt_core::camera_bundles::Frame::new(&d.camera);
    for y in 0..24 {
        for x in 0..32 {
            // The closed form averaged over the pixel (the box filter), on a 16 × 16 grid.
            let mut exact = 0.0;
            let mut inside = true;
            for k in 0..256 {
                let (i, j) = (f64::from(k % 16), f64::from(k / 16));
                let p = glam::DVec2::new(
                    f64::from(x) + (i + 0.5) / 16.0,
                    f64::from(y) + (j + 0.5) / 16.0,
                );
                let dir = frame.direction(p);
                let hit = eye + dir * (-eye.y / dir.y);
                inside &= dir.y < 0.0 && hit.x.abs() < 9.0 && hit.z.abs() < 9.0;
                // Not where the light itself is seen.
                inside &= (c - eye).cross(dir.normalize()).length() > 1.5 * r;
                let dist = (c - hit).length();
                exact += rho * 3.0 * (r / dist).powi(2) * c.y / dist / 256.0;
            }
            if !inside {
                continue;
            }
            let got = f64::from(films[0].get(x, y)[0]);
            assert!(
                ((got - exact) / exact).abs() < 3e-3,
                "pixel ({x}, {y}): {got} vs {exact}"
            );
        }
    }
}

/// A large occluder at height `h` over the origin, with one straight edge along the x axis,
/// covering `z > z_edge`.
fn half_plane(h: f64, z_edge: f64) -> Mesh {
    mesh(
        "occluder",
        vec![
            DVec3::new(-100.0, h, z_edge),
            DVec3::new(100.0, h, z_edge),
            DVec3::new(0.0, h, z_edge + 100.0),
        ],
        vec![[0, 1, 2]],
        1,
    )
}

#[test]
fn a_light_half_hidden_by_an_edge_through_its_centre_gives_exactly_half() {
    let c = DVec3::new(0.0, 4.0, 0.0);
    let eye = DVec3::new(0.0, 3.0, -6.0);
    let d = desc(
        vec![floor(10.0, 0.0, 0), half_plane(2.0, 0.0)],
        vec![diffuse("floor", 0.5, false), diffuse("occluder", 0.5, true)],
        vec![light(c, 0.5, Rgb::ONE)],
        camera(eye, DVec3::ZERO, 8, 8),
    );
    let p = PreparedScene::new(&d);
    let x = DVec3::ZERO;
    let b = bundles_at(&p, 0, x, eye);
    assert_eq!(b[0].class, AreaClass::Penumbra);
    let wo = (eye - x).normalize();
    for q in [Quality::LOW, Quality::DEFAULT, FINE] {
        let s =
            Shading::new(&p, q).shade_point(x, DVec3::Y, DVec3::Y, wo, &p.materials[0].bsdf, &b);
        let unoccluded = bundles_at(&p, 0, x, eye)
            .into_iter()
            .map(|mut a| {
                a.candidates.clear();
                a.class = AreaClass::FullyLit;
                a
            })
            .collect::<Vec<_>>();
        let full = Shading::new(&p, q).shade_point(
            x,
            DVec3::Y,
            DVec3::Y,
            wo,
            &p.materials[0].bsdf,
            &unoccluded,
        );
        // The edge's plane holds the axis from x to the light's centre, the light is straight
        // above, and the polygon is centrally symmetric: exactly half, up to rounding.
        assert!(
            (s.fractions[0] - 0.5).abs() < 1e-12,
            "fraction {}",
            s.fractions[0]
        );
        assert!((s.radiance.x / full.radiance.x - 0.5).abs() < 1e-12);
        assert_eq!(s.class, LitClass::Penumbra);
    }
}

/// `∫ n·ω dω` over the directions from `x` that reach the sphere `(c, r)` and pass the
/// half-plane `y = h, z > 0` on its open side, by an independent method: in polar coordinates
/// about the axis to the centre the visible polar angle is an interval for every azimuth,
/// found in closed form, and the polar integral is closed-form too; only the azimuth is
/// summed (midpoint rule).
fn penumbra_reference(x: DVec3, n: DVec3, c: DVec3, r: f64, h: f64) -> f64 {
    let to = c - x;
    let dist = to.length();
    let w = to / dist;
    let u = w.cross(DVec3::X).normalize();
    let v = w.cross(u);
    let alpha = (r / dist).asin();
    // A ray d passes the occluder iff it crosses y = h at z ≤ 0: d_z + k d_y < 0 with k = z0/(h − y0).
    let e = DVec3::new(0.0, x.z / (h - x.y), 1.0);
    let steps = 200_000;
    let mut sum = 0.0;
    for i in 0..steps {
        let phi = (f64::from(i) + 0.5) * std::f64::consts::TAU / f64::from(steps);
        let a_phi = u * phi.cos() + v * phi.sin();
        let (a, b) = (e.dot(w), e.dot(a_phi));
        // f(θ) = a cos θ + b sin θ < 0 is visible, on [0, α] with α < π/2.
        let (lo, hi) = if a < 0.0 {
            if b > 0.0 {
                (0.0, alpha.min((-a / b).atan()))
            } else {
                (0.0, alpha)
            }
        } else if b < 0.0 {
            ((a / -b).atan().min(alpha), alpha)
        } else {
            (0.0, 0.0)
        };
        let prim = |t: f64| {
            n.dot(w) * t.sin().powi(2) / 2.0 + n.dot(a_phi) * (t / 2.0 - (2.0 * t).sin() / 4.0)
        };
        sum += prim(hi) - prim(lo);
    }
    sum * std::f64::consts::TAU / f64::from(steps)
}

#[test]
fn the_penumbra_of_one_straight_edge_follows_its_integral() {
    let (c, r, h) = (DVec3::new(0.3, 3.0, 0.0), 0.4, 1.5);
    let eye = DVec3::new(0.0, 3.0, -6.0);
    let d = desc(
        vec![floor(10.0, 0.0, 0), half_plane(h, 0.0)],
        vec![diffuse("floor", 1.0, false), diffuse("occluder", 0.5, true)],
        vec![light(c, r, Rgb::ONE)],
        camera(eye, DVec3::ZERO, 8, 8),
    );
    let p = PreparedScene::new(&d);
    let mut seen_partial = 0;
    for k in 0..=40 {
        let x = DVec3::new(0.1, 0.0, -0.6 + 1.2 * f64::from(k) / 40.0);
        let b = bundles_at(&p, 0, x, eye);
        let wo = (eye - x).normalize();
        let s =
            Shading::new(&p, FINE).shade_point(x, DVec3::Y, DVec3::Y, wo, &p.materials[0].bsdf, &b);
        // ρ = 1, L = 1: the reflected radiance is E/π.
        let e = s.radiance.x * PI;
        let reference = penumbra_reference(x, DVec3::Y, c, r, h);
        let full = PI * (r / (c - x).length()).powi(2) * (c.y / (c - x).length());
        assert!(
            (e - reference).abs() < 2e-5 * full,
            "z = {}: {e} vs {reference} (unoccluded {full})",
            x.z
        );
        if s.fractions[0] > 0.01 && s.fractions[0] < 0.99 {
            seen_partial += 1;
        }
    }
    assert!(
        seen_partial >= 10,
        "the profile crosses the penumbra ({seen_partial} points)"
    );
}

/// A deterministic stream of numbers in [0, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn scene_path(file: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(file)
}

/// Whether the open segment from `a` to `b` crosses triangle `t` (Möller–Trumbore).
fn segment_hits(a: DVec3, b: DVec3, t: &[DVec3; 3]) -> bool {
    let d = b - a;
    let (e1, e2) = (t[1] - t[0], t[2] - t[0]);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-14 {
        return false;
    }
    let s = a - t[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    let w = e2.dot(q) / det;
    u >= 0.0 && v >= 0.0 && u + v <= 1.0 && w > 1e-9 && w < 1.0 - 1e-9
}

#[test]
fn area_bundle_candidates_hide_exactly_what_every_triangle_hides() {
    let d = scene::load_scene(&scene_path("pillars/scene.xml")).unwrap();
    let p = PreparedScene::new(&d);
    let eye = d.camera.position;
    let all: Vec<Candidate> = p.triangles.iter().map(|t| Candidate::new(t.v)).collect();
    let mut rng = Lcg(7);
    let (mut penumbra, mut lit, mut on_pillars) = (0, 0, 0);
    for k in 0..600 {
        // Half the points on the floor, half on the pillars (closed meshes).
        let (src, x) = if k % 2 == 0 {
            let x = DVec3::new(rng.next() * 8.0 - 4.0, 0.0, rng.next() * 8.0 - 4.0);
            // The floor's triangle holding x (the floor lies at y = 0 up to rounding).
            let Some(src) = (0..p.triangles.len() as u32).find(|&t| {
                let tri = &p.triangles[t as usize];
                tri.ng.y > 0.99
                    && tri.v[0].y.abs() < 1e-9
                    && tri.barycentric(x).iter().all(|&w| w > 1e-6)
            }) else {
                continue;
            };
            (src, DVec3::new(x.x, p.triangles[src as usize].v[0].y, x.z))
        } else {
            let src = 2 + (rng.next() * (p.triangles.len() - 2) as f64) as u32;
            let v = p.triangles[src as usize].v;
            let (u, w) = (rng.next(), rng.next());
            let (u, w) = if u + w > 1.0 {
                (1.0 - u, 1.0 - w)
            } else {
                (u, w)
            };
            (src, v[0] + (v[1] - v[0]) * u + (v[2] - v[0]) * w)
        };
        let tri = &p.triangles[src as usize];
        if tri.ng.dot(eye - x) <= 0.0 {
            continue;
        }
        // Only points the camera can see: not the floor under a pillar, which lies inside a
        // closed mesh (its faces turned away from such a point are skipped, as they may be
        // only for points outside).
        if p.triangles
            .iter()
            .enumerate()
            .any(|(i, t)| i as u32 != src && segment_hits(eye, x, &t.v))
        {
            continue;
        }
        on_pillars += k % 2;
        // A small region around x on its triangle.
        let region: Vec<DVec3> = tri.v.iter().map(|&c| x + (c - x) * 1e-3).collect();
        let b: Vec<AreaBundle> = (0..p.lights.len() as u32)
            .map(|l| area_bundle(&p, src, &region, eye, l))
            .collect();
        let everything: Vec<AreaBundle> = b
            .iter()
            .map(|a| AreaBundle {
                light: a.light,
                normal: a.normal,
                class: AreaClass::Penumbra,
                candidates: all
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i as u32 != src)
                    .map(|(_, t)| *t)
                    .collect(),
            })
            .collect();
        let wo = (eye - x).normalize();
        let bsdf = &p.materials[tri.material].bsdf;
        let q = Quality::DEFAULT;
        let n = tri.ng;
        let s = Shading::new(&p, q).shade_point(x, n, n, wo, bsdf, &b);
        let t = Shading::new(&p, q).shade_point(x, n, n, wo, bsdf, &everything);
        for (l, bundle) in b.iter().enumerate() {
            assert!(
                (s.fractions[l] - t.fractions[l]).abs() < 1e-12,
                "{x:?} light {l}: candidates give {}, every triangle {}",
                s.fractions[l],
                t.fractions[l]
            );
            if bundle.class == AreaClass::FullyLit {
                lit += 1;
            } else {
                penumbra += 1;
            }
        }
        assert!(b.iter().all(|a| a.candidates.len() < all.len() / 4));
    }
    assert!(
        lit > 20 && penumbra > 20 && on_pillars > 20,
        "{lit} fully lit, {penumbra} penumbra, {on_pillars} points on pillars"
    );
}

fn image(d: &SceneDesc, q: &Quality) -> Film {
    let p = PreparedScene::new(d);
    render(&p, &d.camera, &[Output::Radiance], q, &|_| {})
        .0
        .remove(0)
}

#[test]
fn no_light_leaks_out_of_a_closed_box() {
    let eye = DVec3::new(2.5, 3.0, 4.0);
    let materials = vec![diffuse("box", 0.8, false), diffuse("floor", 0.8, false)];
    let lights = vec![light(DVec3::new(0.1, -0.2, 0.3), 0.4, Rgb::splat(50.0))];
    // Seen from outside, every face has the light behind it: exact black.
    let d = desc(
        vec![scene::shapes::cube("box")],
        materials.clone(),
        lights.clone(),
        camera(eye, DVec3::ZERO, 40, 30),
    );
    let f = image(&d, &Quality::DEFAULT);
    assert!(f.pixels.iter().all(|p| p == &[0.0; 3]));
    // Standing on a floor: the box hides the light from the floor as well.
    let mut floor_mesh = floor(6.0, -1.0, 1);
    floor_mesh.positions.iter_mut().for_each(|p| p.y = -1.0);
    let d = desc(
        vec![scene::shapes::cube("box"), floor_mesh],
        materials,
        lights,
        camera(eye, DVec3::ZERO, 40, 30),
    );
    let f = image(&d, &Quality::DEFAULT);
    let worst = f
        .pixels
        .iter()
        .map(|p| p[0].max(p[1]).max(p[2]))
        .fold(0.0f32, f32::max);
    // Unshadowed, the floor would receive about 50 · 0.8 · (0.4/1.5)² ≈ 2.8.
    assert!(worst == 0.0, "light leaks: {worst}");
}

/// The bundle image of `d` against two path-tracer images (1024 spp, direct light, the given
/// seeds): the relative error of the mean at the default quality, and the per-pixel RMS
/// difference at the high quality beside the path tracer's own noise, away from lights seen
/// directly ([`near_lights`]). The high quality for pixels, since a pixel of these small
/// images is as large as a hundred of a 512² one and holds whole penumbras.
fn against_oracle(d: &SceneDesc, seeds: [u64; 2]) -> (f64, f64, f64) {
    let b = image(d, &Quality::HIGH);
    let default_mean = mean(&image(d, &Quality::DEFAULT));
    let [o1, o2] = seeds.map(|seed| {
        let s = reference::Settings {
            spp: 1024,
            max_bounces: 1,
            seed,
            quantity: reference::Quantity::Radiance,
        };
        reference::render(d, &s, &|_| {})
    });
    let near = near_lights(d);
    let (mut bias, mut noise, mut n) = (0.0, 0.0, 0.0);
    for i in (0..b.pixels.len()).filter(|&i| !near[i]) {
        for ch in 0..3 {
            let (x, y1, y2) = (
                f64::from(b.pixels[i][ch]),
                f64::from(o1.pixels[i][ch]),
                f64::from(o2.pixels[i][ch]),
            );
            // Two independent oracle images: (y1 − y2)/2 has the variance of their mean.
            bias += (x - (y1 + y2) / 2.0).powi(2);
            noise += ((y1 - y2) / 2.0).powi(2);
            n += 1.0;
        }
    }
    let mo = (mean(&o1) + mean(&o2)) / 2.0;
    (
        (default_mean - mo).abs() / mo,
        (bias / n).sqrt(),
        (noise / n).sqrt(),
    )
}

#[test]
fn the_image_agrees_with_the_reference_tracer() {
    for file in [
        "cornell/scene.xml",
        "box_in_box/scene.xml",
        "pillars/scene.xml",
    ] {
        let mut d = scene::load_scene(&scene_path(file)).unwrap();
        d.camera.width = 48;
        d.camera.height = 48;
        let (rel, rms, oracle_rms) = against_oracle(&d, [11, 12]);
        eprintln!(
            "{file}: mean relative error {rel:.2e}; rms {rms:.4e} vs oracle noise {oracle_rms:.4e}"
        );
        assert!(rel < 5e-3, "{file}: mean relative error {rel}");
        assert!(
            rms < 1.3 * oracle_rms,
            "{file}: per-pixel rms difference {rms} exceeds the oracle's own noise {oracle_rms}"
        );
    }
}

#[test]
fn the_same_image_bit_for_bit_on_one_and_two_threads() {
    let mut d = scene::load_scene(&scene_path("pillars/scene.xml")).unwrap();
    d.camera.width = 64;
    d.camera.height = 48;
    let p = PreparedScene::new(&d);
    let outputs = [
        Output::Radiance,
        Output::Aov(bt_core::aov::Aov::Shadow),
        Output::Aov(bt_core::aov::Aov::Lit),
    ];
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| render(&p, &d.camera, &outputs, &Quality::DEFAULT, &|_| {}).0)
    };
    let (a, b) = (run(1), run(2));
    for (fa, fb) in a.iter().zip(&b) {
        assert!(fa
            .pixels
            .iter()
            .zip(&fb.pixels)
            .all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits)));
    }
    assert!(mean(&a[0]) > 0.0);
}

/// The accuracy the quality settings state (docs/performance.md): the image mean moves by less
/// than this fraction when the quality is raised from the given setting.
const STATED_ACCURACY: [(Quality, f64); 2] = [(Quality::LOW, 5e-3), (Quality::DEFAULT, 1e-3)];

#[test]
fn raising_the_quality_moves_the_mean_by_less_than_the_stated_accuracy() {
    for file in ["cornell/scene.xml", "pillars/scene.xml"] {
        let mut d = scene::load_scene(&scene_path(file)).unwrap();
        d.camera.width = 40;
        d.camera.height = 40;
        let high = mean(&image(&d, &Quality::HIGH));
        for (q, acc) in STATED_ACCURACY {
            let m = mean(&image(&d, &q));
            let rel = (m - high).abs() / high;
            eprintln!("{file}: {q:?} mean {m} vs high {high} ({rel:.2e})");
            assert!(rel < acc, "{file}: {q:?} moves the mean by {rel}");
        }
    }
}

/// A glossy test scene: a floor of Beckmann (left) and facet (right) microfacets, a smooth
/// (per-vertex normals) diffuse icosphere, a diffuse box, one light placed so that the camera
/// sees its highlight on both halves.
fn glossy_scene(w: u32, h: u32) -> SceneDesc {
    let materials = vec![
        Material {
            name: "beckmann".into(),
            bsdf: Bsdf::Beckmann {
                specular: Rgb::new(0.9, 0.8, 0.7),
                alpha: 0.2,
            },
            two_sided: false,
            textures: Default::default(),
        },
        Material {
            name: "facet".into(),
            bsdf: Bsdf::Facet {
                reflectance: Rgb::new(0.5, 0.6, 0.7),
                sigma: 0.25,
            },
            two_sided: false,
            textures: Default::default(),
        },
        diffuse("ball", 0.7, false),
        diffuse("box", 0.5, false),
    ];
    let half = |x0: f64, x1: f64, m: usize| {
        mesh(
            "floor",
            vec![
                DVec3::new(x0, 0.0, -3.0),
                DVec3::new(x0, 0.0, 3.0),
                DVec3::new(x1, 0.0, 3.0),
                DVec3::new(x1, 0.0, -3.0),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
            m,
        )
    };
    let mut ball = scene::shapes::icosphere("ball", 1);
    ball.transform(&glam::DMat4::from_scale_rotation_translation(
        DVec3::splat(0.5),
        glam::DQuat::IDENTITY,
        DVec3::new(-0.6, 0.5, -0.3),
    ));
    ball.material = 2;
    let mut cube = scene::shapes::cube("box");
    cube.transform(&glam::DMat4::from_scale_rotation_translation(
        DVec3::new(0.3, 0.4, 0.3),
        glam::DQuat::from_rotation_y(0.5),
        DVec3::new(0.7, 0.4, -0.6),
    ));
    cube.material = 3;
    desc(
        vec![half(-3.0, 0.0, 0), half(0.0, 3.0, 1), ball, cube],
        materials,
        vec![light(DVec3::new(0.2, 1.6, -2.2), 0.3, Rgb::splat(40.0))],
        Camera::look_at(
            DVec3::new(0.0, 1.3, 3.0),
            DVec3::new(0.0, 0.2, -0.5),
            DVec3::Y,
            60.0,
            w,
            h,
        )
        .unwrap(),
    )
}

#[test]
fn glossy_and_smooth_surfaces_agree_with_the_reference_tracer() {
    let d = glossy_scene(48, 36);
    let (rel, rms, oracle_rms) = against_oracle(&d, [21, 22]);
    eprintln!(
        "glossy: mean relative error {rel:.2e}; rms {rms:.4e} vs oracle noise {oracle_rms:.4e}"
    );
    assert!(rel < 5e-3, "mean relative error {rel}");
    assert!(
        rms < 1.3 * oracle_rms,
        "rms {rms} vs oracle noise {oracle_rms}"
    );
}
