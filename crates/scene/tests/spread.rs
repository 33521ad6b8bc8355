//! `Bsdf::eval_local_spread`: a glossy lobe spread over the cells of a finite sum. Over cells
//! wider than the lobe, a sum of the BRDF at the cells' centres depends on where the lobe's
//! peak falls among them; the spread sum does not, and stays at the lobe's integral.

use glam::DVec3;
use scene::{Bsdf, Rgb};

/// `Σ f(ω_c, ωo) cos θ_c Ω_c` over square cells of side `h` on the plane `z = 1` (a hemicube's
/// top face, `|x|, |y| ≤ 1.5`), offset by `(ox, oy)` cells, the BRDF spread over the largest
/// cell's side (`h` radians, at the face's centre) when `spread`: one lobe for the whole sum
/// (spread by each cell's own size, the lobe would differ from cell to cell, and the sum lose
/// 4% here).
fn cell_sum(b: &Bsdf, wo: DVec3, h: f64, (ox, oy): (f64, f64), spread: bool) -> f64 {
    let n = DVec3::Z;
    let k = (3.0 / h).round() as i64;
    let mut sum = 0.0;
    for i in -k..k {
        for j in -k..k {
            let (x, y) = ((i as f64 + 0.5 + ox) * h, (j as f64 + 0.5 + oy) * h);
            let r2 = 1.0 + x * x + y * y;
            let wi = DVec3::new(x, y, 1.0) / r2.sqrt();
            // Solid angle of the cell: h² cos³ / 1; the cosine: 1/√r2.
            let omega = h * h / (r2 * r2.sqrt());
            let f = if spread {
                b.eval_local_spread(n, wi, wo, h)
            } else {
                b.eval_local(n, wi, wo)
            };
            sum += f.x * wi.z * omega;
        }
    }
    sum
}

fn check(b: &Bsdf, wo: DVec3) {
    // The lobe's integral over the face, by cells far smaller than the lobe.
    let truth = cell_sum(b, wo, 0.004, (0.0, 0.0), false);
    let (mut point, mut spread) = (Vec::new(), Vec::new());
    for o in [(0.0, 0.0), (0.5, 0.0), (0.5, 0.5), (0.25, 0.1)] {
        point.push(cell_sum(b, wo, 0.25, o, false) / truth);
        spread.push(cell_sum(b, wo, 0.25, o, true) / truth);
    }
    let range = |v: &[f64]| {
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        (lo, hi)
    };
    let (plo, phi) = range(&point);
    let (slo, shi) = range(&spread);
    eprintln!("{b:?}: point sums {plo:.3}–{phi:.3}, spread sums {slo:.3}–{shi:.3} of the integral");
    // The point sums swing with the cells' offset; the spread sums stay within 1.5%.
    assert!(phi - plo > 0.3, "point sums {point:?}");
    assert!(slo > 0.985 && shi < 1.015, "spread sums {spread:?}");
}

#[test]
fn a_lobe_narrower_than_the_cells_sums_to_its_integral() {
    let wo = DVec3::new(0.2, 0.1, 1.0).normalize();
    check(
        &Bsdf::Beckmann {
            specular: Rgb::ONE,
            alpha: 0.05,
        },
        wo,
    );
    check(
        &Bsdf::Facet {
            reflectance: Rgb::ONE,
            sigma: 0.03,
        },
        wo,
    );
}

#[test]
fn no_spread_is_the_plain_brdf_and_diffuse_is_unchanged() {
    let (n, wi, wo) = (
        DVec3::Z,
        DVec3::new(0.3, -0.2, 1.0).normalize(),
        DVec3::new(-0.1, 0.4, 1.0).normalize(),
    );
    let b = Bsdf::Beckmann {
        specular: Rgb::splat(0.8),
        alpha: 0.2,
    };
    assert_eq!(b.eval_local_spread(n, wi, wo, 0.0), b.eval_local(n, wi, wo));
    let d = Bsdf::Diffuse {
        reflectance: Rgb::splat(0.5),
    };
    assert_eq!(d.eval_local_spread(n, wi, wo, 0.3), d.eval_local(n, wi, wo));
}
