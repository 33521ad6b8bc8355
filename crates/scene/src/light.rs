//! Lights of the scene model: sphere lights (thesis §2.3: "the light sources used in this
//! project are spherical and omnidirectional") and lights without extent ([`PunctualLight`]).
//! A sphere emits a uniform radiance from every point of its surface, in every outward
//! direction; it is seen by the camera, but it casts no shadow (as in the thesis, lights "are
//! not physical objects, but solely emitters of light"). Emitting meshes are meshes
//! ([`crate::Mesh::emission`]). The renderers' one light type is `bt_core::light::Light`.

use glam::DVec3;

use crate::Rgb;

/// A spherical light of uniform radiance.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SphereLight {
    /// The centre.
    pub center: DVec3,
    /// The radius, positive.
    pub radius: f64,
    /// Emitted radiance `L` (W m⁻² sr⁻¹ per channel), the same at every surface point and
    /// outward direction.
    pub radiance: Rgb,
}

impl SphereLight {
    /// The radiance of a sphere of radius `r` emitting total power `Φ` uniformly:
    /// `L = Φ / (4π² r²)`, since each of the sphere's `4π r²` surface points emits `π L`
    /// (Lambertian exitance).
    #[must_use]
    pub fn radiance_from_power(power: Rgb, radius: f64) -> Rgb {
        power / (4.0 * std::f64::consts::PI.powi(2) * radius * radius)
    }

    /// The total emitted power `Φ = 4π² r² L`.
    #[must_use]
    pub fn power(&self) -> Rgb {
        self.radiance * (4.0 * std::f64::consts::PI.powi(2) * self.radius * self.radius)
    }

    /// The solid angle the sphere subtends from `x`: `2π (1 − √(1 − r²/d²))`; `None` when `x`
    /// is inside or on the sphere.
    #[must_use]
    pub fn solid_angle_from(&self, x: DVec3) -> Option<f64> {
        let d2 = (self.center - x).length_squared();
        let r2 = self.radius * self.radius;
        (d2 > r2).then(|| 2.0 * std::f64::consts::PI * (1.0 - (1.0 - r2 / d2).sqrt()))
    }
}

/// A light without extent (Mitsuba's `point`, `spot` and `directional` emitters; glTF's
/// punctual lights): it casts hard shadows, and the camera does not see it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum PunctualLight {
    /// Emits `intensity` (W sr⁻¹ per channel) from `position` in every direction: irradiance
    /// `I cos θ / d²` at distance `d`.
    Point {
        /// Where it is.
        position: DVec3,
        /// Radiant intensity per channel.
        intensity: Rgb,
    },
    /// A point light emitting into a cone around `axis` (unit), with Mitsuba's falloff: full
    /// within `beam_width` of the axis, falling linearly in angle to zero at `cutoff` (both in
    /// radians, `beam_width ≤ cutoff`).
    Spot {
        /// Where it is.
        position: DVec3,
        /// The unit direction of the cone's axis.
        axis: DVec3,
        /// Radiant intensity per channel on the axis.
        intensity: Rgb,
        /// Half-angle of the cone of full intensity.
        beam_width: f64,
        /// Half-angle beyond which it emits nothing.
        cutoff: f64,
    },
    /// Light arriving from infinitely far along `direction` (unit, the way the light travels):
    /// irradiance `E cos θ` on a surface.
    Directional {
        /// The unit direction the light travels in.
        direction: DVec3,
        /// Irradiance per channel on a surface facing the light.
        irradiance: Rgb,
    },
}

impl PunctualLight {
    /// Mitsuba's spot falloff for the cosine `cos` between the axis and the direction of
    /// emission: 1 within `beam_width`, `(cutoff − θ)/(cutoff − beam_width)` out to `cutoff`,
    /// then 0 (1 for other lights).
    #[must_use]
    pub fn falloff(&self, cos: f64) -> f64 {
        match *self {
            PunctualLight::Spot {
                beam_width, cutoff, ..
            } => {
                if cos <= cutoff.cos() {
                    0.0
                } else if cos >= beam_width.cos() || cutoff <= beam_width {
                    1.0
                } else {
                    (cutoff - cos.clamp(-1.0, 1.0).acos()) / (cutoff - beam_width)
                }
            }
            _ => 1.0,
        }
    }
}
