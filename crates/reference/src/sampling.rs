//! Sampling routines: directions on the hemisphere, in a cone towards a sphere light, and
//! microfacet normals of the Beckmann distribution; each with its density.

use std::f64::consts::PI;

use glam::DVec3;

/// An orthonormal frame `(t, b, n)` around unit vector `n` (Duff et al. 2017).
#[must_use]
pub fn frame(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// Local coordinates `(x, y, z)` about `n` to world.
#[must_use]
pub fn to_world(n: DVec3, local: DVec3) -> DVec3 {
    let (t, b) = frame(n);
    t * local.x + b * local.y + n * local.z
}

/// A cosine-weighted direction about `n`; density `cos θ / π`.
#[must_use]
pub fn cosine_hemisphere(n: DVec3, u: f64, v: f64) -> DVec3 {
    let r = u.sqrt();
    let phi = 2.0 * PI * v;
    to_world(
        n,
        DVec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u).max(0.0).sqrt()),
    )
}

/// A uniform direction on the hemisphere about `n`; density `1 / 2π`.
#[must_use]
pub fn uniform_hemisphere(n: DVec3, u: f64, v: f64) -> DVec3 {
    let z = u;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = 2.0 * PI * v;
    to_world(n, DVec3::new(r * phi.cos(), r * phi.sin(), z))
}

/// `1 − cos θ_max` of the cone subtended by a sphere of radius `r` at distance `d > r`,
/// computed without cancellation: `s / (1 + √(1 − s))` with `s = r²/d²`.
#[must_use]
pub fn one_minus_cos_cone(r: f64, d: f64) -> f64 {
    let s = (r * r) / (d * d);
    s / (1.0 + (1.0 - s).max(0.0).sqrt())
}

/// A uniform direction in the cone about unit `axis` with `1 − cos θ_max = omc`;
/// density `1 / (2π omc)`.
#[must_use]
pub fn uniform_cone(axis: DVec3, omc: f64, u: f64, v: f64) -> DVec3 {
    let one_minus_cos = u * omc;
    let cos = 1.0 - one_minus_cos;
    let sin = (one_minus_cos * (2.0 - one_minus_cos)).max(0.0).sqrt();
    let phi = 2.0 * PI * v;
    to_world(axis, DVec3::new(sin * phi.cos(), sin * phi.sin(), cos))
}

/// A Beckmann microfacet normal about `n` with density `D(m) cos θ_m`.
#[must_use]
pub fn beckmann_normal(n: DVec3, alpha: f64, u: f64, v: f64) -> DVec3 {
    let tan2 = -alpha * alpha * (1.0 - u).ln();
    let cos = 1.0 / (1.0 + tan2).sqrt();
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    let phi = 2.0 * PI * v;
    to_world(n, DVec3::new(sin * phi.cos(), sin * phi.sin(), cos))
}

/// The distance along unit `dir` from `o` to the outside of sphere `(c, r)`, where the ray
/// enters it; `None` when it misses, or starts inside (emitters emit outward only).
#[must_use]
pub fn sphere_hit(o: DVec3, dir: DVec3, c: DVec3, r: f64) -> Option<f64> {
    let oc = o - c;
    let b = oc.dot(dir);
    // Stable discriminant: r² − |oc − b dir|².
    let perp = oc - dir * b;
    let disc = r * r - perp.length_squared();
    if disc < 0.0 {
        return None;
    }
    let t0 = -b - disc.sqrt();
    (t0 > 0.0).then_some(t0)
}
