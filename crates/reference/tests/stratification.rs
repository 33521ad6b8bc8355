//! The oracle's pixel sampling where it is hardest, a light's silhouette (issue 13): a sphere
//! light of radiance `L` alone in view, so a pixel's value is `L` times the fraction of the
//! pixel whose rays meet the sphere. That fraction is integrated by brute force (a 256 × 256
//! midpoint grid per pixel), and so is each jittered-grid cell's, which predicts the
//! estimator's variance exactly: one uniform sample per cell of `N` cells gives
//! `Var = L² / N² Σ_c p_c (1 − p_c)`.

use glam::DVec3;
use reference::sampling::sphere_hit;
use reference::{render, Quantity, Settings};
use scene::{Bsdf, Camera, Material, Mesh, RenderHints, Rgb, SceneDesc, SphereLight};

const L: f64 = 200.0;
const SIZE: u32 = 48;
const SPP: u32 = 64;
const CELLS: u32 = 8; // √SPP
const SUB: u32 = 32; // brute-force points per cell side

fn scene() -> SceneDesc {
    let light = SphereLight {
        center: DVec3::new(0.3, -0.2, -6.0),
        radius: 1.0,
        radiance: Rgb::splat(L),
    };
    // One triangle behind the eye: nothing but the light is seen.
    let behind = Mesh {
        name: "behind".into(),
        positions: vec![
            DVec3::new(0.0, 0.0, 5.0),
            DVec3::new(1.0, 0.0, 5.0),
            DVec3::new(0.0, 1.0, 5.0),
        ],
        normals: None,
        triangles: vec![[0, 1, 2]],
        material: 0,
        emission: None,
        uvs: None,
    };
    let mut d = SceneDesc {
        file: "silhouette".into(),
        meshes: vec![behind],
        materials: vec![Material {
            name: "grey".into(),
            bsdf: Bsdf::Diffuse {
                reflectance: Rgb::splat(0.5),
            },
            two_sided: false,
            textures: Default::default(),
        }],
        lights: vec![light],
        camera: Camera::look_at(DVec3::ZERO, -DVec3::Z, DVec3::Y, 25.0, SIZE, SIZE).unwrap(),
        hints: RenderHints::default(),
        warnings: vec![],
        punctual: Vec::new(),
    };
    d.validate().unwrap();
    d
}

/// Per silhouette pixel (partly covered): its index, the exact value `L p`, and the
/// jittered-grid variance of one estimate.
fn silhouette(d: &SceneDesc) -> Vec<(usize, f64, f64)> {
    let cam = &d.camera;
    let l = &d.lights[0];
    let mut out = Vec::new();
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (mut total, mut var) = (0.0, 0.0);
            for cy in 0..CELLS {
                for cx in 0..CELLS {
                    let mut hits = 0u32;
                    for sy in 0..SUB {
                        for sx in 0..SUB {
                            let u = f64::from(x)
                                + (f64::from(cx) + (f64::from(sx) + 0.5) / f64::from(SUB))
                                    / f64::from(CELLS);
                            let v = f64::from(y)
                                + (f64::from(cy) + (f64::from(sy) + 0.5) / f64::from(SUB))
                                    / f64::from(CELLS);
                            let dir = cam.ray_direction(u, v).normalize();
                            if sphere_hit(cam.position, dir, l.center, l.radius).is_some() {
                                hits += 1;
                            }
                        }
                    }
                    let p = f64::from(hits) / f64::from(SUB * SUB);
                    total += p;
                    var += p * (1.0 - p);
                }
            }
            let n = f64::from(CELLS * CELLS);
            let p = total / n;
            if p > 0.0 && p < 1.0 {
                out.push(((y * SIZE + x) as usize, L * p, L * L * var / (n * n)));
            }
        }
    }
    out
}

fn estimate(d: &SceneDesc, seed: u64) -> Vec<f64> {
    let s = Settings {
        spp: SPP,
        max_bounces: 1,
        seed,
        quantity: Quantity::Radiance,
    };
    render(d, &s, &|_| {})
        .pixels
        .iter()
        .map(|p| f64::from(p[0]))
        .collect()
}

#[test]
fn two_seeds_differ_by_the_predicted_variance() {
    let d = scene();
    let sil = silhouette(&d);
    assert!(sil.len() > 100, "{} silhouette pixels", sil.len());
    let (mut sq, mut predicted) = (0.0, 0.0);
    for pair in 0..4 {
        let (a, b) = (estimate(&d, 2 * pair), estimate(&d, 2 * pair + 1));
        for &(i, _, var) in &sil {
            sq += (a[i] - b[i]).powi(2);
            predicted += 2.0 * var;
        }
    }
    // Equal seeds, or samples not independent per seed, give 0; a weaker stratification (a
    // Latin hypercube, independent samples) gives several times the jittered grid's variance.
    let ratio = sq / predicted;
    eprintln!("two seeds: ratio {ratio:.3}");
    assert!(
        (0.8..1.25).contains(&ratio),
        "squared differences of two seeds {sq:.1}, predicted {predicted:.1} (ratio {ratio:.3})"
    );
}

#[test]
fn the_mean_over_seeds_is_the_silhouette_integral() {
    let d = scene();
    let sil = silhouette(&d);
    let seeds = 48;
    let mut mean = vec![0.0; (SIZE * SIZE) as usize];
    for seed in 500..500 + seeds {
        for (m, v) in mean.iter_mut().zip(estimate(&d, seed)) {
            *m += v / f64::from(seeds as u32);
        }
    }
    // Pixel by pixel the error is within the noise (a χ² over the silhouette), and summed over
    // the silhouette it is within four standard errors: a bias of 0.2 % of the silhouette's
    // light would show.
    let (mut chi2, mut bias, mut var_sum, mut light) = (0.0, 0.0, 0.0, 0.0);
    for &(i, exact, var) in &sil {
        let var_mean = var / f64::from(seeds as u32);
        chi2 += (mean[i] - exact).powi(2) / var_mean;
        bias += mean[i] - exact;
        var_sum += var_mean;
        light += exact;
    }
    let k = sil.len() as f64;
    eprintln!(
        "mean of seeds: chi2/k {:.3}, summed error {bias:.4} (se {:.4}) of {light:.1}",
        chi2 / k,
        var_sum.sqrt()
    );
    assert!(
        chi2 / k < 1.3 && chi2 / k > 0.75,
        "χ²/k = {:.3} over {k} pixels",
        chi2 / k
    );
    assert!(
        bias.abs() < 4.0 * var_sum.sqrt(),
        "summed error {bias:.3} over a silhouette of {light:.1} (standard error {:.3})",
        var_sum.sqrt()
    );
    assert!(var_sum.sqrt() < 1e-3 * light);
}
