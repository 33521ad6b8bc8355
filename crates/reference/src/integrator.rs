//! The per-sample kernel: a unidirectional path tracer with next-event estimation of sphere
//! lights (uniform cone sampling) and of emitting triangles (one point per vertex, uniform
//! over their total area), and BSDF sampling, combined by multiple importance sampling with
//! the power heuristic.
//!
//! Emitting triangles (meshes with `emission`, Mitsuba's `area` emitter on a mesh) emit from
//! their front only, are seen by every ray, reflect by their own material, and block shadow
//! rays like any triangle.
//! Bounces: a path may reflect `max_bounces` times (1 = direct light only, Mitsuba's
//! `max_depth = 2`). Lights are seen by camera and path rays, which end at them (as
//! Mitsuba's black-BSDF emitter spheres do); they are not obstacles to shadow rays, so one
//! light never shadows another (thesis §2.3).

use glam::DVec3;
use scene::{Bsdf, PunctualLight, Rgb};

use crate::sampler::Sampler;
use crate::sampling::{
    beckmann_normal, cosine_hemisphere, one_minus_cos_cone, sphere_hit, uniform_cone,
    uniform_hemisphere,
};
use crate::scene::TracerScene;
use crate::triangle::ShearedRay;

/// What the kernel returns per camera ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Radiance arriving along the ray.
    Radiance,
    /// The albedo of the first surface seen (black for lights, background and back faces of
    /// one-sided surfaces).
    Albedo,
}

/// The relative size of the offset along the geometric normal for spawned rays.
const OFFSET: f64 = 1e-9;

fn power_heuristic(a: f64, b: f64) -> f64 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 == 0.0 {
        0.0
    } else {
        a2 / (a2 + b2)
    }
}

/// The nearest light whose outside the ray enters before `t_max`.
fn nearest_light(s: &TracerScene, o: DVec3, d: DVec3, t_max: f64) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for (i, l) in s.lights.iter().enumerate() {
        if let Some(t) = sphere_hit(o, d, l.center, l.radius) {
            if t < t_max && best.is_none_or(|(_, bt)| t < bt) {
                best = Some((i, t));
            }
        }
    }
    best
}

/// The solid-angle density with which next-event estimation picks direction towards light
/// `i` from `x` (zero inside the light).
fn light_pdf(s: &TracerScene, i: usize, x: DVec3) -> f64 {
    let l = &s.lights[i];
    let d = (l.center - x).length();
    if d <= l.radius {
        return 0.0;
    }
    1.0 / (2.0 * std::f64::consts::PI * one_minus_cos_cone(l.radius, d))
}

/// The solid-angle density with which next-event estimation picks a direction that meets an
/// emitting triangle at distance `t`, with `cos` the cosine between the direction and the
/// triangle's normal.
fn emitter_pdf(s: &TracerScene, t: f64, cos: f64) -> f64 {
    t * t / (cos.abs() * s.emitting_area)
}

/// Next-event estimation of the emitting triangles from `p` (on triangle `own`): one point,
/// uniform over their total area, weighted against BSDF sampling.
#[allow(clippy::too_many_arguments)]
fn sample_emitter(
    s: &TracerScene,
    p: DVec3,
    ng: DVec3,
    ns: DVec3,
    wo: DVec3,
    bsdf: &Bsdf,
    own: u32,
    sampler: &mut impl Sampler,
) -> Rgb {
    let (u, v) = sampler.next_2d();
    // One 2D sample picks the triangle (by area) and, rescaled within its share, the point.
    let target = u * s.emitting_area;
    let k = s
        .emitters
        .partition_point(|&(_, sum)| sum <= target)
        .min(s.emitters.len() - 1);
    let (e, hi) = s.emitters[k];
    let lo = if k == 0 { 0.0 } else { s.emitters[k - 1].1 };
    let u = ((target - lo) / (hi - lo)).clamp(0.0, 1.0);
    let tri = &s.tris[e as usize];
    let su = u.sqrt();
    let q = tri.v[0] * (1.0 - su) + tri.v[1] * (su * (1.0 - v)) + tri.v[2] * (su * v);
    let to = q - p;
    let dist = to.length();
    if dist <= 0.0 {
        return Rgb::ZERO;
    }
    let wi = to / dist;
    let cos_l = -wi.dot(tri.ng);
    if cos_l <= 0.0 || ng.dot(wi) <= 0.0 {
        return Rgb::ZERO;
    }
    let f = bsdf.eval_local(ns, wi, wo);
    if f == Rgb::ZERO {
        return Rgb::ZERO;
    }
    if s.bvh
        .occluded(&ShearedRay::new(p, wi), 0.0, dist * (1.0 - 1e-9), Some(own))
    {
        return Rgb::ZERO;
    }
    let pdf_l = emitter_pdf(s, dist, cos_l);
    let w = power_heuristic(pdf_l, bsdf_pdf(bsdf, ns, wo, wi));
    f * s.emission[e as usize] * (ns.dot(wi) * w / pdf_l)
}

/// The light a point, spot or directional light sends from `p` (on triangle `own`) towards
/// the viewer: one shadow ray, no sampling (the light is a delta).
#[allow(clippy::too_many_arguments)]
fn punctual(
    s: &TracerScene,
    l: &PunctualLight,
    p: DVec3,
    ng: DVec3,
    ns: DVec3,
    wo: DVec3,
    bsdf: &Bsdf,
    own: u32,
) -> Rgb {
    let (wi, t_max, weight, power) = match *l {
        PunctualLight::Point {
            position,
            intensity,
        }
        | PunctualLight::Spot {
            position,
            intensity,
            ..
        } => {
            let to = position - p;
            let d = to.length();
            if d <= 0.0 {
                return Rgb::ZERO;
            }
            let wi = to / d;
            let falloff = match *l {
                PunctualLight::Spot { axis, .. } => l.falloff(-wi.dot(axis)),
                _ => 1.0,
            };
            (wi, d * (1.0 - 1e-9), falloff / (d * d), intensity)
        }
        PunctualLight::Directional {
            direction,
            irradiance,
        } => (-direction, f64::INFINITY, 1.0, irradiance),
    };
    if weight <= 0.0 || ng.dot(wi) <= 0.0 {
        return Rgb::ZERO;
    }
    let f = bsdf.eval_local(ns, wi, wo);
    if f == Rgb::ZERO
        || s.bvh
            .occluded(&ShearedRay::new(p, wi), 0.0, t_max, Some(own))
    {
        return Rgb::ZERO;
    }
    f * power * (ns.dot(wi) * weight)
}

/// BSDF sampling result: direction, weight `f cos / pdf`, density (0 for a Dirac delta).
pub struct BsdfSample {
    /// Sampled incident direction (towards the light).
    pub wi: DVec3,
    /// `f cos θi / pdf`.
    pub weight: Rgb,
    /// Solid-angle density; 0 for a Dirac delta.
    pub pdf: f64,
}

/// Samples an incident direction for `bsdf` seen from `wo` about unit normal `ns`.
pub fn sample_bsdf(
    bsdf: &Bsdf,
    ns: DVec3,
    wo: DVec3,
    sampler: &mut impl Sampler,
) -> Option<BsdfSample> {
    let (u, v) = sampler.next_2d();
    let wi = match *bsdf {
        Bsdf::Mirror { .. } | Bsdf::Conductor { .. } => {
            return Some(mirror_sample(bsdf, ns, wo, 1.0))
        }
        Bsdf::Diffuse { .. } => cosine_hemisphere(ns, u, v),
        Bsdf::Facet { .. } => uniform_hemisphere(ns, u, v),
        Bsdf::Beckmann { alpha, .. } | Bsdf::RoughConductor { alpha, .. } => {
            let m = beckmann_normal(ns, alpha, u, v);
            m * (2.0 * m.dot(wo)) - wo
        }
        Bsdf::Plastic { .. } => {
            // The coat's Dirac reflection with probability `p`, else the base by the cosine.
            let p = plastic_specular_probability(bsdf, ns.dot(wo));
            if u < p {
                return Some(mirror_sample(bsdf, ns, wo, p));
            }
            cosine_hemisphere(ns, ((u - p) / (1.0 - p)).min(1.0 - 1e-16), v)
        }
        Bsdf::RoughPlastic { alpha, .. } => {
            // One 2D sample: `u` picks the lobe and, rescaled, samples it.
            let p = plastic_specular_probability(bsdf, ns.dot(wo));
            if u < p {
                let m = beckmann_normal(ns, alpha, u / p, v);
                m * (2.0 * m.dot(wo)) - wo
            } else {
                cosine_hemisphere(ns, ((u - p) / (1.0 - p)).min(1.0 - 1e-16), v)
            }
        }
    };
    let pdf = bsdf_pdf(bsdf, ns, wo, wi);
    if pdf <= 0.0 || ns.dot(wi) <= 0.0 {
        return None;
    }
    let weight = bsdf.eval_local(ns, wi, wo) * (ns.dot(wi) / pdf);
    Some(BsdfSample { wi, weight, pdf })
}

/// The reflection in the mirror direction of `bsdf` ([`Bsdf::coat`]: a mirror, a smooth
/// conductor, a plastic's coat), chosen with probability `p`: weight `specular · F(cos θ) / p`.
fn mirror_sample(bsdf: &Bsdf, ns: DVec3, wo: DVec3, p: f64) -> BsdfSample {
    let co = ns.dot(wo);
    let (specular, fresnel) = bsdf.coat().expect("a model with a mirror reflection");
    BsdfSample {
        wi: ns * (2.0 * co) - wo,
        weight: specular * fresnel.eval(co) / p,
        pdf: 0.0,
    }
}

/// The solid-angle density of [`sample_bsdf`] choosing `wi`.
pub fn bsdf_pdf(bsdf: &Bsdf, ns: DVec3, wo: DVec3, wi: DVec3) -> f64 {
    let c = ns.dot(wi);
    if c <= 0.0 {
        return 0.0;
    }
    match *bsdf {
        Bsdf::Mirror { .. } | Bsdf::Conductor { .. } => 0.0,
        Bsdf::Diffuse { .. } => c / std::f64::consts::PI,
        Bsdf::Facet { .. } => 1.0 / (2.0 * std::f64::consts::PI),
        Bsdf::Beckmann { alpha, .. } | Bsdf::RoughConductor { alpha, .. } => {
            beckmann_pdf(ns, wo, wi, alpha)
        }
        Bsdf::RoughPlastic { alpha, .. } => {
            let p = plastic_specular_probability(bsdf, ns.dot(wo));
            p * beckmann_pdf(ns, wo, wi, alpha) + (1.0 - p) * c / std::f64::consts::PI
        }
        // The coat's Dirac part has no density.
        Bsdf::Plastic { .. } => {
            (1.0 - plastic_specular_probability(bsdf, ns.dot(wo))) * c / std::f64::consts::PI
        }
    }
}

/// The density of a reflection about a Beckmann microfacet normal sampled by `D cos θ`.
fn beckmann_pdf(ns: DVec3, wo: DVec3, wi: DVec3, alpha: f64) -> f64 {
    let h = (wi + wo).normalize();
    let hw = h.dot(wo);
    if hw <= 0.0 {
        return 0.0;
    }
    scene::material::beckmann_d(ns.dot(h), alpha) * ns.dot(h) / (4.0 * hw)
}

/// How often a `plastic` or `roughplastic` seen at `cos θ = cos_o` samples its coat rather
/// than its base: Mitsuba's weighting, the coat's reflectance `1 − t` against the
/// transmittance `t`, each weighted by the mean specular and diffuse reflectance.
fn plastic_specular_probability(bsdf: &Bsdf, cos_o: f64) -> f64 {
    let (diffuse, specular, t) = match *bsdf {
        Bsdf::RoughPlastic {
            diffuse,
            specular,
            ref transmittance,
            ..
        } => (
            diffuse,
            specular,
            scene::plastic::lerp_table(transmittance, cos_o),
        ),
        Bsdf::Plastic {
            diffuse,
            specular,
            eta,
            ..
        } => (
            diffuse,
            specular,
            1.0 - scene::plastic::fresnel_dielectric(cos_o, eta),
        ),
        _ => return 0.0,
    };
    let (d, s) = (diffuse.element_sum() / 3.0, specular.element_sum() / 3.0);
    let w = if d + s > 0.0 { s / (d + s) } else { 0.5 };
    let (ps, pd) = ((1.0 - t) * w, t * (1.0 - w));
    if ps + pd > 0.0 {
        (ps / (ps + pd)).clamp(0.0, 1.0)
    } else {
        0.5
    }
}

/// Traces one camera ray from `origin` along `dir` (unit) and returns the requested quantity.
pub fn trace(
    s: &TracerScene,
    origin: DVec3,
    dir: DVec3,
    max_bounces: u32,
    what: Quantity,
    sampler: &mut impl Sampler,
) -> Rgb {
    let mut radiance = Rgb::ZERO;
    let mut beta = Rgb::ONE;
    let (mut o, mut d) = (origin, dir);
    let mut skip: Option<u32> = None;
    let mut prev_pdf = 0.0; // 0: the previous vertex was the camera or a Dirac delta
    let mut depth = 0u32;
    loop {
        let ray = ShearedRay::new(o, d);
        let hit = s.bvh.intersect(&ray, 0.0, f64::INFINITY, skip);
        let t_surface = hit.map_or(f64::INFINITY, |h| h.hit.t);
        if let Some((li, _)) = nearest_light(s, o, d, t_surface) {
            if what == Quantity::Albedo {
                return Rgb::ZERO;
            }
            let w = if prev_pdf == 0.0 {
                1.0
            } else {
                power_heuristic(prev_pdf, light_pdf(s, li, o))
            };
            radiance += beta * s.lights[li].radiance * w;
            return radiance;
        }
        let Some(h) = hit else { return radiance };
        let tri = &s.tris[h.tri as usize];
        let material = &s.materials[tri.material];
        let wo = -d;
        let le = s.emission[h.tri as usize];
        if le != Rgb::ZERO && what == Quantity::Radiance && tri.ng.dot(d) < 0.0 {
            let w = if prev_pdf == 0.0 {
                1.0
            } else {
                power_heuristic(prev_pdf, emitter_pdf(s, h.hit.t, tri.ng.dot(d)))
            };
            radiance += beta * le * w;
        }
        let ns = tri.shading_normal(h.hit.bary);
        let Some((ng, ns)) = material.oriented_normals(tri.ng, ns, wo) else {
            return radiance;
        };
        let b = h.hit.bary;
        let x = tri.v[0] * b[0] + tri.v[1] * b[1] + tri.v[2] * b[2];
        // Textured parameters read at the hit ([`scene::Material::bsdf_at`]).
        let bsdf = material.bsdf_at(tri.uv.map(|m| m.at(x)));
        let bsdf: &scene::Bsdf = &bsdf;
        if what == Quantity::Albedo {
            return bsdf.albedo();
        }
        if depth >= max_bounces {
            return radiance;
        }
        let p = x;
        let p = p + ng * (OFFSET * (s.scale + p.abs().max_element()));
        // Next-event estimation: one cone sample per light.
        if !bsdf.is_dirac() {
            for l in &s.lights {
                let to = l.center - p;
                let dist = to.length();
                if dist <= l.radius {
                    continue;
                }
                let omc = one_minus_cos_cone(l.radius, dist);
                let (u, v) = sampler.next_2d();
                let wi = uniform_cone(to / dist, omc, u, v);
                if ng.dot(wi) <= 0.0 {
                    continue;
                }
                let Some(t_light) = sphere_hit(p, wi, l.center, l.radius) else {
                    continue;
                };
                let f = bsdf.eval_local(ns, wi, wo);
                if f == Rgb::ZERO {
                    continue;
                }
                if s.bvh
                    .occluded(&ShearedRay::new(p, wi), 0.0, t_light, Some(h.tri))
                {
                    continue;
                }
                let pdf_l = 1.0 / (2.0 * std::f64::consts::PI * omc);
                let w = power_heuristic(pdf_l, bsdf_pdf(bsdf, ns, wo, wi));
                radiance += beta * f * l.radiance * (ns.dot(wi) * w / pdf_l);
            }
            if !s.emitters.is_empty() {
                radiance += beta * sample_emitter(s, p, ng, ns, wo, bsdf, h.tri, sampler);
            }
            for l in &s.punctual {
                radiance += beta * punctual(s, l, p, ng, ns, wo, bsdf, h.tri);
            }
        }
        let Some(bs) = sample_bsdf(bsdf, ns, wo, sampler) else {
            return radiance;
        };
        if ng.dot(bs.wi) <= 0.0 {
            return radiance;
        }
        beta *= bs.weight;
        if beta == Rgb::ZERO {
            return radiance;
        }
        o = p;
        d = bs.wi.normalize();
        skip = Some(h.tri);
        prev_pdf = bs.pdf;
        depth += 1;
    }
}
