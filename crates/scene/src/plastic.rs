//! Mitsuba 3's `roughplastic`: a diffuse base under a rough dielectric coat (Weidlich and
//! Wilkie 2007, as Mitsuba defines it), so that a file with a `roughplastic` renders as in
//! Mitsuba.
//!
//! `f(ωi, ωo) = ks F(ωi·h) D(h) G(ωi, ωo) / (4 cos θi cos θo)
//!            + ρ / (1 − Fdr) · t(cos θi) t(cos θo) / (π η²)`,
//!
//! with `F` the unpolarised dielectric Fresnel term for `η = int_ior / ext_ior`, `D` and `G`
//! Beckmann with Smith's separable shadowing (as `roughconductor`), `t(μ) = 1 − R(μ, η)` the
//! light the coat lets through (`R(μ, η)` its directional albedo: the specular lobe integrated
//! over the hemisphere), and `Fdr` the coat's internal diffuse reflectance,
//! `2 · mean_i R(μ_i, 1/η) μ_i` over Mitsuba's 64 cosines `μ_i = i/63`. With `nonlinear`,
//! `1 − Fdr` becomes `1 − ρ Fdr` per channel. Like Mitsuba, `t` is tabulated at the 64 cosines
//! and interpolated linearly.
//!
//! What the tables hold was measured through Mitsuba 3.6's own `eval` (`tests/plastic.rs`):
//! its transmittance is `1 −` the Fresnel reflectance averaged over the normals visible from
//! the incident direction (without the reflected direction's masking), its internal
//! reflectance integrates the masked lobe (within 2e-6 of its value; the transmittance's profile
//! within 1e-4), and the BSDF matches Mitsuba's to 3e-4
//! (Mitsuba's single precision). Mitsuba integrates by Gauss–Legendre quadrature over sampled
//! visible normals; here the same integrals are taken over half-vectors, by Gauss–Legendre in
//! `1 − exp(−tan²θ/α²)` and the trapezoid rule in φ.

use std::f64::consts::PI;

use glam::DVec3;

use crate::material::{beckmann_d, smith_g1};
use crate::Rgb;

/// The cosines Mitsuba tabulates the coat's transmittance at.
pub const TABLE: usize = 64;

/// The unpolarised Fresnel reflectance of a dielectric interface with relative index `eta`
/// (transmitted over incident side) for `cos_i = cos θ` of the incident direction, positive:
/// 1 under total internal reflection.
#[must_use]
pub fn fresnel_dielectric(cos_i: f64, eta: f64) -> f64 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The diffuse Fresnel reflectance of an interface of relative index `eta` (the hemispherical
/// average of [`fresnel_dielectric`] weighted by the cosine), by the fits Mitsuba 3 uses
/// (`fresnel_diffuse_reflectance`): Egan and Hilgeman's (1973) for `eta < 1`, d'Eon and
/// Irving's (2011) otherwise; within 0.1% of the integral for `eta` in 1–2.
#[must_use]
pub fn diffuse_fresnel(eta: f64) -> f64 {
    let inv = 1.0 / eta;
    if eta < 1.0 {
        0.0636 * inv + eta * (eta * -1.4399 + 0.7099) + 0.6681
    } else {
        let (i2, i3) = (inv * inv, inv * inv * inv);
        let (i4, i5) = (i3 * inv, i3 * inv * inv);
        0.919317 - 3.4793 * inv + 6.75335 * i2 - 7.80989 * i3 + 4.98554 * i4 - 1.36881 * i5
    }
}

/// A smooth `plastic`'s evaluable part (Mitsuba 3's `plastic`): the diffuse base seen
/// through the coat, `ρ' (1 − F(cos θi)) (1 − F(cos θo)) / (π η²)` with `ρ' = ρ / (1 − Fdr)`
/// (`nonlinear`: `ρ / (1 − ρ Fdr)` per channel), `Fdr` the coat's internal diffuse
/// reflectance (`internal`), for the cosines `ci`, `co` of the light's and the viewer's
/// directions (both positive). The coat's own reflection is a Dirac delta
/// ([`crate::Bsdf::coat`]).
#[must_use]
pub fn smooth_eval(
    ci: f64,
    co: f64,
    diffuse: Rgb,
    eta: f64,
    nonlinear: bool,
    internal: f64,
) -> Rgb {
    let t = (1.0 - fresnel_dielectric(ci, eta)) * (1.0 - fresnel_dielectric(co, eta));
    let base = if nonlinear {
        Rgb::new(
            diffuse.x / (1.0 - diffuse.x * internal),
            diffuse.y / (1.0 - diffuse.y * internal),
            diffuse.z / (1.0 - diffuse.z * internal),
        )
    } else {
        diffuse / (1.0 - internal)
    };
    base * (t / (PI * eta * eta))
}

/// Gauss–Legendre nodes and weights on `[0, 1]`.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            // Newton's iteration on P_n from Chebyshev's guess.
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let k = k as f64;
                    let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            (0.5 * (1.0 - x), 0.5 * w)
        })
        .collect()
}

/// The directional albedo `R(μ, η)` of a rough dielectric interface (Beckmann roughness
/// `alpha`) for incidence at `cos θ = mu`: the Fresnel reflectance averaged over the normals
/// visible from the incident direction (`D_wi(m) = G1(wi, m) (wi·m) D(m) / cos θi`), and with
/// `masked`, weighted by the masking of the reflected direction and zero where it points below
/// the surface — the specular lobe `F D G / (4 cos θi)` integrated over the hemisphere.
#[must_use]
pub fn coat_albedo(mu: f64, eta: f64, alpha: f64, masked: bool) -> f64 {
    let n = DVec3::Z;
    let wi = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
    // D cos θh dωh = e^{−u} du dφ / 2π with u = tan²θh / α²; s = 1 − e^{−u} is uniform.
    let nodes = gauss_legendre(if eta > 1.0 { 96 } else { 192 });
    let phis = if eta > 1.0 { 96 } else { 192 };
    let mut sum = 0.0;
    for &(s, w) in &nodes {
        let u = -(1.0 - s).ln();
        let tan = alpha * u.sqrt();
        let cos_h = 1.0 / (1.0 + tan * tan).sqrt();
        let sin_h = tan * cos_h;
        let mut ring = 0.0;
        for k in 0..phis {
            let phi = 2.0 * PI * (k as f64 + 0.5) / phis as f64;
            let h = DVec3::new(sin_h * phi.cos(), sin_h * phi.sin(), cos_h);
            let c = wi.dot(h);
            if c <= 0.0 {
                continue;
            }
            let wo = h * (2.0 * c) - wi;
            // Exact Smith masking towards `wi` (Mitsuba samples visible normals, whose
            // density integrates to one with the exact G1) and the rational fit towards `wo`
            // (Mitsuba's `smith_g1`).
            let g = smith_g1_exact(mu, alpha)
                * if !masked {
                    1.0
                } else if wo.z <= 0.0 {
                    0.0
                } else {
                    smith_g1(wo, h, n, alpha)
                };
            ring += fresnel_dielectric(c, eta) * g * c / (mu * cos_h);
        }
        sum += w * ring / phis as f64;
    }
    sum
}

/// The error function, to 1.5e-7 (Abramowitz and Stegun 7.1.26).
fn erf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.327_591_1 * x.abs());
    let y = 1.0
        - t * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))))
            * (-x * x).exp();
    y.copysign(x)
}

/// Smith's exact masking for Beckmann at `cos θ = mu`: `1 / (1 + Λ)`,
/// `Λ = (erf(a) − 1)/2 + e^{−a²} / (2a√π)`, `a = 1/(α tan θ)`.
fn smith_g1_exact(mu: f64, alpha: f64) -> f64 {
    let sin = (1.0 - mu * mu).max(0.0).sqrt();
    if sin == 0.0 {
        return 1.0;
    }
    let a = mu / (alpha * sin);
    let lambda = 0.5 * (erf(a) - 1.0) + (-a * a).exp() / (2.0 * a * PI.sqrt());
    1.0 / (1.0 + lambda)
}

/// The coat of a `roughplastic`, tabulated: the transmittance `t(μ_i)` at Mitsuba's 64
/// cosines and the internal diffuse reflectance `Fdr` (computed once per `(eta, alpha)` and
/// remembered: scenes repeat Mitsuba's defaults).
#[must_use]
pub fn coat_tables(eta: f64, alpha: f64) -> (Vec<f64>, f64) {
    type Memo = std::sync::Mutex<std::collections::HashMap<(u64, u64), (Vec<f64>, f64)>>;
    static MEMO: std::sync::OnceLock<Memo> = std::sync::OnceLock::new();
    let key = (eta.to_bits(), alpha.to_bits());
    let memo = MEMO.get_or_init(Default::default);
    if let Some(t) = memo.lock().ok().and_then(|m| m.get(&key).cloned()) {
        return t;
    }
    let t = compute_tables(eta, alpha);
    if let Ok(mut m) = memo.lock() {
        m.insert(key, t.clone());
    }
    t
}

fn compute_tables(eta: f64, alpha: f64) -> (Vec<f64>, f64) {
    let mus: Vec<f64> = (0..TABLE)
        .map(|i| (i as f64 / (TABLE - 1) as f64).max(1e-6))
        .collect();
    // What Mitsuba 3.6's tables hold, measured through its own `eval` (crates/scene/tests/
    // plastic.rs): the transmittance from the unmasked average, the internal reflectance from
    // the masked lobe.
    let transmittance = mus
        .iter()
        .map(|&m| 1.0 - coat_albedo(m, eta, alpha, false))
        .collect();
    let internal = 2.0
        * mus
            .iter()
            .map(|&m| coat_albedo(m, 1.0 / eta, alpha, true) * m)
            .sum::<f64>()
        / TABLE as f64;
    (transmittance, internal)
}

/// Linear interpolation in a table over `[0, 1]` (Mitsuba's `lerp_gather`).
#[must_use]
pub fn lerp_table(table: &[f64], x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0) * (table.len() - 1) as f64;
    let i = (x as usize).min(table.len() - 2);
    let f = x - i as f64;
    table[i] * (1.0 - f) + table[i + 1] * f
}

/// The `roughplastic` BRDF for unit `wi`, `wo` above the unit normal `n` (both cosines
/// positive).
#[allow(clippy::too_many_arguments)]
#[must_use]
pub fn eval(
    n: DVec3,
    wi: DVec3,
    wo: DVec3,
    diffuse: Rgb,
    specular: Rgb,
    alpha: f64,
    eta: f64,
    nonlinear: bool,
    transmittance: &[f64],
    internal: f64,
) -> Rgb {
    let (ci, co) = (n.dot(wi), n.dot(wo));
    let h = (wi + wo).normalize();
    let mut f = Rgb::ZERO;
    if h.dot(wi) > 0.0 {
        let d = beckmann_d(n.dot(h), alpha);
        let g = smith_g1(wi, h, n, alpha) * smith_g1(wo, h, n, alpha);
        f += specular * (fresnel_dielectric(h.dot(wi), eta) * d * g / (4.0 * ci * co));
    }
    let t = lerp_table(transmittance, ci) * lerp_table(transmittance, co);
    let base = if nonlinear {
        diffuse / (Rgb::ONE - diffuse * internal)
    } else {
        diffuse / (1.0 - internal)
    };
    f + base * (t / (PI * eta * eta))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_at_normal_incidence_and_beyond_the_critical_angle() {
        let r0 = ((1.5 - 1.0) / (1.5 + 1.0)) * ((1.5 - 1.0) / (1.5 + 1.0));
        assert!((fresnel_dielectric(1.0, 1.5) - r0).abs() < 1e-15);
        assert_eq!(fresnel_dielectric(0.1, 1.0 / 1.5), 1.0);
        assert!((fresnel_dielectric(0.0, 1.5) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let nodes = gauss_legendre(8);
        let s: f64 = nodes.iter().map(|&(x, w)| w * x.powi(15)).sum();
        assert!((s - 1.0 / 16.0).abs() < 1e-14);
    }

    #[test]
    fn a_smooth_coat_reflects_fresnel() {
        // As α → 0 the lobe's albedo tends to the Fresnel reflectance (G → 1).
        for mu in [0.3, 0.7, 1.0] {
            let r = coat_albedo(mu, 1.5, 1e-4, true);
            assert!((r - fresnel_dielectric(mu, 1.5)).abs() < 1e-5, "{mu}: {r}");
        }
    }
}
