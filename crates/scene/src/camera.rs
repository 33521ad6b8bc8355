//! The pinhole camera: the thesis's camera obscura (§2.3, "only the rays passing through the
//! center of the lens are traced"), with a horizontal field of view as Mitsuba's
//! `fov_axis="x"`.
//!
//! Film coordinates `(u, v)` run from `(0, 0)` at the top-left corner of the image to
//! `(width, height)` at the bottom-right; pixel `(i, j)` covers `[i, i+1] × [j, j+1]`.

use glam::DVec3;

/// A pinhole camera with an orthonormal frame.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Camera {
    /// The eye: the apex of every camera bundle.
    pub position: DVec3,
    /// Unit viewing direction.
    pub forward: DVec3,
    /// Unit vector to the right of the image (`forward × up` for an ordinary frame).
    pub right: DVec3,
    /// Unit vector to the top of the image.
    pub up: DVec3,
    /// Full horizontal field of view in degrees, in `(0, 180)`.
    pub fov_x_deg: f64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl Camera {
    /// A camera at `position` looking at `target`, with `up` giving the image's vertical.
    /// `None` when the view direction is zero or parallel to `up`.
    pub fn look_at(
        position: DVec3,
        target: DVec3,
        up: DVec3,
        fov_x_deg: f64,
        width: u32,
        height: u32,
    ) -> Option<Self> {
        let forward = (target - position).try_normalize()?;
        let right = forward.cross(up).try_normalize()?;
        let up = right.cross(forward);
        Some(Self {
            position,
            forward,
            right,
            up,
            fov_x_deg,
            width,
            height,
        })
    }

    /// `tan(fov_x / 2)`: the half-width of the image plane at unit distance.
    #[must_use]
    pub fn tan_half_x(&self) -> f64 {
        (self.fov_x_deg.to_radians() * 0.5).tan()
    }

    /// A pixel's width on the image plane at unit distance, `2 tan(fov_x / 2) / W`: at depth
    /// `z` along `forward` a pixel spans `z` times this (about the angle it subtends).
    #[must_use]
    pub fn pixel_pitch(&self) -> f64 {
        2.0 * self.tan_half_x() / f64::from(self.width)
    }

    /// The half-height of the image plane at unit distance: `tan(fov_x/2) · H / W`.
    #[must_use]
    pub fn tan_half_y(&self) -> f64 {
        self.tan_half_x() * f64::from(self.height) / f64::from(self.width)
    }

    /// The point of the image plane at unit distance in front of the eye for film coordinates
    /// `(u, v)` (pixels, origin top-left).
    #[must_use]
    pub fn film_point(&self, u: f64, v: f64) -> DVec3 {
        let sx = (2.0 * u / f64::from(self.width) - 1.0) * self.tan_half_x();
        let sy = (1.0 - 2.0 * v / f64::from(self.height)) * self.tan_half_y();
        self.position + self.forward + self.right * sx + self.up * sy
    }

    /// The (unnormalised) direction of the ray through film coordinates `(u, v)`.
    #[must_use]
    pub fn ray_direction(&self, u: f64, v: f64) -> DVec3 {
        self.film_point(u, v) - self.position
    }

    /// Film coordinates `(u, v)` of a point in front of the eye, `None` behind it or on the
    /// eye's plane.
    #[must_use]
    pub fn project(&self, p: DVec3) -> Option<(f64, f64)> {
        let d = p - self.position;
        let z = d.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let sx = d.dot(self.right) / (z * self.tan_half_x());
        let sy = d.dot(self.up) / (z * self.tan_half_y());
        Some((
            (sx + 1.0) * 0.5 * f64::from(self.width),
            (1.0 - sy) * 0.5 * f64::from(self.height),
        ))
    }
}
