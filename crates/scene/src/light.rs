//! Sphere lights (thesis §2.3: "the light sources used in this project are spherical and
//! omnidirectional"). A light emits a uniform radiance from every point of its surface, in
//! every outward direction; it is seen by the camera, but it casts no shadow (as in the
//! thesis, lights "are not physical objects, but solely emitters of light").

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
