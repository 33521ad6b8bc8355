//! Materials and their reflectance functions (thesis §3 and `docs/design.md`, "Shading").
//!
//! | material | BRDF `f(ωi, ωo)` | as in Mitsuba 3 |
//! |---|---|---|
//! | `diffuse` | `ρ / π` | `diffuse` |
//! | `beckmann` | `ks · D(h) G(ωi, ωo) / (4 cos θi cos θo)`, Fresnel = 1 | `roughconductor`, `distribution="beckmann"`, `material="none"` |
//! | `roughconductor` | `beckmann` times a conductor's Fresnel term [`fresnel_conductor`] | `roughconductor` with a `material` preset or `eta`, `k` |
//! | `mirror` | a Dirac delta in the mirror direction, weight `ks` | `conductor`, `material="none"` |
//! | `conductor` | a Dirac delta in the mirror direction, weight `ks` times a conductor's Fresnel term | `conductor` with a `material` preset or `eta`, `k` |
//! | `facet` | the thesis's §3.2 model, see [`facet_brdf`] | — |
//! | `roughplastic` | a diffuse base under a rough (Beckmann) dielectric coat, see [`crate::plastic`] | `roughplastic`, `distribution="beckmann"` |
//! | `plastic` | a diffuse base under a smooth dielectric coat: a Dirac delta in the mirror direction, weight `ks F(cos θo)`, over `ρ / (1 − Fdr) · (1 − F(cos θi)) (1 − F(cos θo)) / (π η²)`, see [`crate::plastic::smooth_eval`] | `plastic` |
//!
//! Surfaces are one-sided unless `two_sided`: the front is where the counter-clockwise
//! normal `(v₁ − v₀) × (v₂ − v₀)` points, and seen from behind a one-sided surface is black.

use std::f64::consts::PI;

use glam::DVec3;

use crate::Rgb;

/// A named material: a BSDF and whether both faces reflect.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Material {
    /// The name the scene file gives it (for messages and AOVs).
    pub name: String,
    /// The reflectance model.
    pub bsdf: Bsdf,
    /// Whether the back face reflects too (Mitsuba's `twosided`).
    pub two_sided: bool,
    /// Parameters given by textures over the surface's UV coordinates (none by default).
    #[serde(default)]
    pub textures: crate::texture::MaterialTextures,
}

/// The reflectance models bundletrace renders.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Bsdf {
    /// Lambertian reflection with albedo `reflectance`.
    Diffuse {
        /// Albedo per channel, in `[0, 1]`.
        reflectance: Rgb,
    },
    /// Beckmann microfacet reflection, Smith shadowing with Walter's rational G1, Fresnel = 1.
    Beckmann {
        /// Specular reflectance factor per channel.
        specular: Rgb,
        /// Roughness α (the RMS slope of the microfacets), positive.
        alpha: f64,
    },
    /// Beckmann microfacet reflection with a conductor's Fresnel term (Mitsuba's
    /// `roughconductor` with a `material` preset or `eta`/`k`): `Beckmann`, times the
    /// unpolarised Fresnel reflectance of complex index `eta + i k` at the microfacet.
    RoughConductor {
        /// Specular reflectance factor per channel.
        specular: Rgb,
        /// Roughness α, positive.
        alpha: f64,
        /// Real part of the relative index of refraction, per channel.
        eta: Rgb,
        /// Imaginary part (absorption), per channel.
        k: Rgb,
    },
    /// A perfect mirror.
    Mirror {
        /// Reflectance per channel.
        reflectance: Rgb,
    },
    /// A smooth conductor (Mitsuba's `conductor` with a `material` preset or `eta`/`k`): a
    /// mirror whose reflectance is `specular` times the unpolarised Fresnel reflectance of
    /// complex index `eta + i k` at the angle of incidence ([`Bsdf::coat`]).
    Conductor {
        /// Specular reflectance factor per channel.
        specular: Rgb,
        /// Real part of the relative index of refraction, per channel.
        eta: Rgb,
        /// Imaginary part (absorption), per channel.
        k: Rgb,
    },
    /// A diffuse base under a rough dielectric coat (Mitsuba's `roughplastic`,
    /// [`crate::plastic`]); build it with [`Bsdf::rough_plastic`], which tabulates the coat.
    RoughPlastic {
        /// The base's albedo per channel.
        diffuse: Rgb,
        /// The coat's specular reflectance factor per channel (Mitsuba's default 1).
        specular: Rgb,
        /// The coat's Beckmann roughness α, positive.
        alpha: f64,
        /// Relative index of refraction, interior over exterior (Mitsuba's default 1.49 /
        /// 1.000277).
        eta: f64,
        /// Mitsuba's `nonlinear`: the base's colour shifts by internal scattering.
        nonlinear: bool,
        /// The coat's transmittance `1 − R(μ)` at the cosines `μ_i = i/63`.
        transmittance: Vec<f64>,
        /// The coat's internal diffuse reflectance.
        internal: f64,
    },
    /// A diffuse base under a smooth dielectric coat (Mitsuba's `plastic`): the coat
    /// reflects `specular · F(cos θo)` in the mirror direction (followed as a mirror is), and
    /// the base's light comes through it ([`crate::plastic::smooth_eval`]); build it with
    /// [`Bsdf::plastic`].
    Plastic {
        /// The base's albedo per channel.
        diffuse: Rgb,
        /// The coat's specular reflectance factor per channel (Mitsuba's default 1).
        specular: Rgb,
        /// Relative index of refraction, interior over exterior.
        eta: f64,
        /// Mitsuba's `nonlinear`: the base's colour shifts by internal scattering.
        nonlinear: bool,
        /// The coat's internal diffuse reflectance (Mitsuba's fit,
        /// [`crate::plastic::diffuse_fresnel`] of `1/η`).
        internal: f64,
    },
    /// The thesis's microfacet model of §3.2, with Gaussian slope deviation `sigma`.
    Facet {
        /// Reflectance factor per channel (the thesis has none: 1).
        reflectance: Rgb,
        /// Standard deviation σ of the microfacet slope, positive.
        sigma: f64,
    },
}

impl Bsdf {
    /// This model with the textured parameters `values` put in (each replaces the parameter
    /// [`crate::texture::MaterialTextures`] says it does; α is kept positive). Borrowed when
    /// nothing is textured.
    #[must_use]
    pub fn with_values(
        &self,
        values: &crate::texture::TextureValues,
    ) -> std::borrow::Cow<'_, Bsdf> {
        use std::borrow::Cow;
        if values.reflectance.is_none() && values.specular.is_none() && values.alpha.is_none() {
            return Cow::Borrowed(self);
        }
        let mut b = self.clone();
        let alpha_of = |a: f64| a.max(1e-4);
        match &mut b {
            Bsdf::Diffuse { reflectance }
            | Bsdf::Mirror { reflectance }
            | Bsdf::Facet { reflectance, .. } => {
                if let Some(r) = values.reflectance {
                    *reflectance = r;
                }
            }
            Bsdf::Conductor { specular, .. } => {
                if let Some(s) = values.specular.or(values.reflectance) {
                    *specular = s;
                }
            }
            Bsdf::Beckmann { specular, alpha }
            | Bsdf::RoughConductor {
                specular, alpha, ..
            } => {
                if let Some(s) = values.specular {
                    *specular = s;
                }
                if let Some(a) = values.alpha {
                    *alpha = alpha_of(a);
                }
            }
            Bsdf::RoughPlastic {
                diffuse, specular, ..
            }
            | Bsdf::Plastic {
                diffuse, specular, ..
            } => {
                if let Some(r) = values.reflectance {
                    *diffuse = r;
                }
                if let Some(s) = values.specular {
                    *specular = s;
                }
            }
        }
        Cow::Owned(b)
    }

    /// A smooth `plastic` with its coat's internal reflectance as Mitsuba computes it.
    #[must_use]
    pub fn plastic(diffuse: Rgb, specular: Rgb, eta: f64, nonlinear: bool) -> Self {
        Bsdf::Plastic {
            diffuse,
            specular,
            eta,
            nonlinear,
            internal: crate::plastic::diffuse_fresnel(1.0 / eta),
        }
    }

    /// The reflection in the mirror direction a model has, if any: a mirror's, a smooth
    /// conductor's, a smooth plastic's coat (beside its evaluable base); its weight is
    /// `specular · F(cos θ)` ([`Fresnel::eval`]; 1 for a mirror).
    #[must_use]
    pub fn coat(&self) -> Option<(Rgb, Fresnel)> {
        match *self {
            Bsdf::Mirror { reflectance } => Some((reflectance, Fresnel::One)),
            Bsdf::Plastic { specular, eta, .. } => Some((specular, Fresnel::Dielectric(eta))),
            Bsdf::Conductor { specular, eta, k } => Some((specular, Fresnel::Conductor(eta, k))),
            _ => None,
        }
    }

    /// A `roughplastic` with its coat tabulated ([`crate::plastic::coat_tables`]).
    #[must_use]
    pub fn rough_plastic(
        diffuse: Rgb,
        specular: Rgb,
        alpha: f64,
        eta: f64,
        nonlinear: bool,
    ) -> Self {
        let (transmittance, internal) = crate::plastic::coat_tables(eta, alpha);
        Bsdf::RoughPlastic {
            diffuse,
            specular,
            alpha,
            eta,
            nonlinear,
            transmittance,
            internal,
        }
    }

    /// The colour shown by the `albedo` AOV: the reflectance factor of the model (the base's
    /// for a plastic).
    #[must_use]
    pub fn albedo(&self) -> Rgb {
        match *self {
            Bsdf::Diffuse { reflectance }
            | Bsdf::Mirror { reflectance }
            | Bsdf::Facet { reflectance, .. } => reflectance,
            Bsdf::Beckmann { specular, .. } => specular,
            Bsdf::RoughConductor {
                specular, eta, k, ..
            }
            | Bsdf::Conductor { specular, eta, k } => specular * fresnel_conductor(1.0, eta, k),
            Bsdf::RoughPlastic { diffuse, .. } | Bsdf::Plastic { diffuse, .. } => diffuse,
        }
    }

    /// The microfacet roughness of a glossy lobe (`beckmann`, `roughplastic`), if any.
    #[must_use]
    pub fn roughness(&self) -> Option<f64> {
        match *self {
            Bsdf::Beckmann { alpha, .. }
            | Bsdf::RoughConductor { alpha, .. }
            | Bsdf::RoughPlastic { alpha, .. } => Some(alpha),
            _ => None,
        }
    }

    /// Whether the model is a Dirac delta (cannot be evaluated, only followed).
    #[must_use]
    pub fn is_dirac(&self) -> bool {
        matches!(self, Bsdf::Mirror { .. } | Bsdf::Conductor { .. })
    }

    /// [`Bsdf::eval_local`] with its glossy lobe spread over incident directions in a cell of
    /// side `side` radians around `wi`, for finite sums over cells that may be wider than the
    /// lobe (a gather's incident field): the lobe's slope distribution is convolved with a
    /// Gaussian of per-axis deviation `0.275 · side` in half-vector slopes (a cell's width in
    /// `ωi` is half that in the half vector; a Gaussian sampled at spacing `Δ` sums to its
    /// integral within 0.2% once its deviation reaches `0.55 Δ`). Beckmann lobes take
    /// `α'² = α² + 2 (0.275 side)²`, a facet lobe `σ'² = σ² + (0.275 side)²` (and its
    /// albedo, `∝ σ²`, kept); other models, and `side = 0`, are [`Bsdf::eval_local`].
    #[must_use]
    pub fn eval_local_spread(&self, n: DVec3, wi: DVec3, wo: DVec3, side: f64) -> Rgb {
        self.eval_spread(
            n,
            wi,
            wo,
            (SPREAD_PER_SIDE * side) * (SPREAD_PER_SIDE * side),
        )
    }

    /// The BRDF `f(ωi, ωo)` for unit directions on the front side of unit normal `n`
    /// (`ωi` towards the light, `ωo` towards the viewer); zero below the horizon and for a
    /// mirror.
    #[must_use]
    pub fn eval_local(&self, n: DVec3, wi: DVec3, wo: DVec3) -> Rgb {
        self.eval_spread(n, wi, wo, 0.0)
    }

    /// The BRDF with its lobe's slope distribution convolved with a Gaussian of per-axis
    /// variance `s2` (0: the BRDF itself, bit for bit).
    fn eval_spread(&self, n: DVec3, wi: DVec3, wo: DVec3, s2: f64) -> Rgb {
        let (ci, co) = (n.dot(wi), n.dot(wo));
        if ci <= 0.0 || co <= 0.0 {
            return Rgb::ZERO;
        }
        // Beckmann's per-axis slope variance is α²/2.
        let widen = |alpha: f64| {
            if s2 > 0.0 {
                (alpha * alpha + 2.0 * s2).sqrt()
            } else {
                alpha
            }
        };
        match *self {
            Bsdf::RoughPlastic {
                diffuse,
                specular,
                alpha,
                eta,
                nonlinear,
                ref transmittance,
                internal,
            } => crate::plastic::eval(
                n,
                wi,
                wo,
                diffuse,
                specular,
                // The coat's lobe spread; the base (through the coat's transmittance, a
                // function of the cosines alone) as it is.
                widen(alpha),
                eta,
                nonlinear,
                transmittance,
                internal,
            ),
            Bsdf::Diffuse { reflectance } => reflectance / PI,
            Bsdf::Plastic {
                diffuse,
                eta,
                nonlinear,
                internal,
                ..
            } => crate::plastic::smooth_eval(ci, co, diffuse, eta, nonlinear, internal),
            Bsdf::Beckmann { specular, alpha } => {
                let alpha = widen(alpha);
                let h = (wi + wo).normalize();
                if h.dot(wi) <= 0.0 {
                    return Rgb::ZERO;
                }
                let d = beckmann_d(n.dot(h), alpha);
                let g = smith_g1(wi, h, n, alpha) * smith_g1(wo, h, n, alpha);
                specular * (d * g / (4.0 * ci * co))
            }
            Bsdf::RoughConductor {
                specular,
                alpha,
                eta,
                k,
            } => {
                let alpha = widen(alpha);
                let h = (wi + wo).normalize();
                if h.dot(wi) <= 0.0 {
                    return Rgb::ZERO;
                }
                let d = beckmann_d(n.dot(h), alpha);
                let g = smith_g1(wi, h, n, alpha) * smith_g1(wo, h, n, alpha);
                specular * fresnel_conductor(h.dot(wi), eta, k) * (d * g / (4.0 * ci * co))
            }
            Bsdf::Mirror { .. } | Bsdf::Conductor { .. } => Rgb::ZERO,
            Bsdf::Facet { reflectance, sigma } if s2 > 0.0 => {
                // The facet lobe's albedo grows as σ²: kept.
                let wide = (sigma * sigma + s2).sqrt();
                reflectance * facet_brdf(n, wi, wo, wide) * (sigma * sigma / (wide * wide))
            }
            Bsdf::Facet { reflectance, sigma } => reflectance * facet_brdf(n, wi, wo, sigma),
        }
    }
}

impl Material {
    /// The reflectance model at a point with texture coordinates `uv` (none: the triangle has
    /// no UV map): its textures read there ([`crate::texture::Texture::eval`]); borrowed when
    /// nothing is textured.
    #[must_use]
    pub fn bsdf_at(&self, uv: Option<glam::DVec2>) -> std::borrow::Cow<'_, Bsdf> {
        match uv {
            Some(uv) if self.textures.any() => self.bsdf.with_values(&self.textures.eval(uv)),
            _ => std::borrow::Cow::Borrowed(&self.bsdf),
        }
    }

    /// The BRDF seen from direction `wo` for a surface with geometric normal `ng` and shading
    /// normal `ns` (both unit, pointing to the front): black from behind unless two-sided,
    /// black for light arriving from behind the geometric surface.
    #[must_use]
    pub fn eval(&self, ng: DVec3, ns: DVec3, wi: DVec3, wo: DVec3) -> Rgb {
        match self.oriented_normals(ng, ns, wo) {
            Some((ng, ns)) if ng.dot(wi) > 0.0 => self.bsdf.eval_local(ns, wi, wo),
            _ => Rgb::ZERO,
        }
    }

    /// The normals facing the viewer at `wo`: flipped for a two-sided material seen from
    /// behind, `None` for a one-sided material seen from behind (or edge-on).
    #[must_use]
    pub fn oriented_normals(&self, ng: DVec3, ns: DVec3, wo: DVec3) -> Option<(DVec3, DVec3)> {
        let side = ng.dot(wo);
        if side > 0.0 {
            Some((ng, ns))
        } else if side < 0.0 && self.two_sided {
            Some((-ng, -ns))
        } else {
            None
        }
    }
}

/// The Fresnel term of a reflection in the mirror direction ([`Bsdf::coat`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fresnel {
    /// None: a mirror reflects the same at every angle.
    One,
    /// A dielectric interface of relative index `η` (interior over exterior).
    Dielectric(f64),
    /// A conductor of complex relative index `eta + i k`, per channel.
    Conductor(Rgb, Rgb),
}

impl Fresnel {
    /// The reflectance at `cos θ` of the angle of incidence, per channel.
    #[must_use]
    pub fn eval(&self, cos: f64) -> Rgb {
        match *self {
            Fresnel::One => Rgb::ONE,
            Fresnel::Dielectric(eta) => Rgb::splat(crate::plastic::fresnel_dielectric(cos, eta)),
            Fresnel::Conductor(eta, k) => fresnel_conductor(cos, eta, k),
        }
    }
}

/// The unpolarised Fresnel reflectance of a conductor of complex relative index `eta + i k`
/// (per channel) for `cos_i = cos θ` of the incident direction (the exact formula, as in pbrt
/// and Mitsuba); 1 for `eta = 0, k = 1` (Mitsuba's `material="none"`).
#[must_use]
pub fn fresnel_conductor(cos_i: f64, eta: Rgb, k: Rgb) -> Rgb {
    let c = cos_i.clamp(0.0, 1.0);
    let (c2, s2) = (c * c, 1.0 - c * c);
    let one = |eta: f64, k: f64| {
        let (e2, k2) = (eta * eta, k * k);
        let t0 = e2 - k2 - s2;
        let a2b2 = (t0 * t0 + 4.0 * e2 * k2).sqrt();
        let a = (0.5 * (a2b2 + t0)).max(0.0).sqrt();
        let (t1, t2) = (a2b2 + c2, 2.0 * c * a);
        let rs = (t1 - t2) / (t1 + t2);
        let (t3, t4) = (c2 * a2b2 + s2 * s2, t2 * s2);
        let rp = rs * (t3 - t4) / (t3 + t4);
        0.5 * (rp + rs)
    };
    Rgb::new(one(eta.x, k.x), one(eta.y, k.y), one(eta.z, k.z))
}

/// The Beckmann distribution of microfacet normals, `D(m) = exp(−tan²θ/α²) / (π α² cos⁴θ)`,
/// for `cos θ = n · m`; normalised so that `∫ D(m) cos θ dω = 1`.
#[must_use]
pub fn beckmann_d(cos_theta: f64, alpha: f64) -> f64 {
    if cos_theta <= 0.0 {
        return 0.0;
    }
    let c2 = cos_theta * cos_theta;
    let tan2 = (1.0 - c2) / c2;
    (-tan2 / (alpha * alpha)).exp() / (PI * alpha * alpha * c2 * c2)
}

/// Smith's monodirectional shadowing for Beckmann with Walter et al.'s rational fit:
/// `a = 1/(α tan θ)`, `G1 = (3.535a + 2.181a²)/(1 + 2.276a + 2.577a²)` for `a < 1.6`, else 1;
/// zero when `v` and the microfacet normal `m` lie on different sides (as Mitsuba 3).
#[must_use]
pub fn smith_g1(v: DVec3, m: DVec3, n: DVec3, alpha: f64) -> f64 {
    let cos = n.dot(v);
    if cos <= 0.0 || v.dot(m) * cos <= 0.0 {
        return 0.0;
    }
    let sin = (1.0 - cos * cos).max(0.0).sqrt();
    if sin == 0.0 {
        return 1.0;
    }
    let a = cos / (alpha * sin);
    if a >= 1.6 {
        1.0
    } else {
        (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
    }
}

/// The deviation, in half-vector slopes per radian of a cell's side, of the Gaussian that
/// [`Bsdf::eval_local_spread`] convolves a lobe with.
pub const SPREAD_PER_SIDE: f64 = 0.275;

/// The thesis's reflection model (§3.2) as a BRDF.
///
/// The thesis gives, for light `I_i` arriving along `L` from distance `|L'|` and leaving along
/// `R`: `ñ = (L + R)/‖L + R‖`, `I_r = I_i (ñ · L) · SD(‖ñ ∧ n‖, 0, σ) · (σ/0.4) / (L' · L')`.
/// We read `SD(x, 0, σ)` as the normal (Gaussian) density `exp(−x²/2σ²)/(σ√(2π))` of the
/// microfacet slope `x = ‖ñ ∧ n‖ = sin θ_ñ`, so `SD · σ/0.4 = exp(−x²/2σ²)/(0.4√(2π))`
/// (≈ 1 at `x = 0`: the thesis's correction keeps the peak independent of σ). `I_i/(L'·L')`
/// is the light arriving per unit area perpendicular to the ray — `L_i dω` for a light of
/// radiance `L_i` in solid angle `dω` — so `L_r = ∫ L_i (ñ·L) g(x) dω`, which is the BRDF
/// `f = (ñ · L) g(x) / cos θ_i`. The model is the thesis's, not energy-conserving: for large σ
/// its albedo exceeds one.
#[must_use]
pub fn facet_brdf(n: DVec3, wi: DVec3, wo: DVec3, sigma: f64) -> f64 {
    let ci = n.dot(wi);
    if ci <= 0.0 || n.dot(wo) <= 0.0 {
        return 0.0;
    }
    let h = (wi + wo).normalize();
    let slope = h.cross(n).length();
    let g = (-slope * slope / (2.0 * sigma * sigma)).exp() / (0.4 * (2.0 * PI).sqrt());
    h.dot(wi) * g / ci
}
