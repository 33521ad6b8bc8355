//! Affine transforms as Mitsuba composes them (`to_world`): each operation in document order
//! is applied after the ones before it, `M ← op · M`.

use glam::{DMat4, DVec3};

/// Builds affine transforms step by step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransformBuilder {
    /// The transform so far (world from object).
    pub matrix: DMat4,
}

impl Default for TransformBuilder {
    fn default() -> Self {
        Self {
            matrix: DMat4::IDENTITY,
        }
    }
}

impl TransformBuilder {
    /// Applies `op` after the current transform.
    pub fn then(&mut self, op: DMat4) {
        self.matrix = op * self.matrix;
    }

    /// Then translates by `t`.
    pub fn translate(&mut self, t: DVec3) {
        self.then(DMat4::from_translation(t));
    }

    /// Then scales by `s` per axis.
    pub fn scale(&mut self, s: DVec3) {
        self.then(DMat4::from_scale(s));
    }

    /// Then rotates by `angle_deg` degrees counter-clockwise about `axis` (right-handed).
    /// Returns `false` when the axis is zero.
    pub fn rotate(&mut self, axis: DVec3, angle_deg: f64) -> bool {
        match axis.try_normalize() {
            Some(a) => {
                self.then(DMat4::from_axis_angle(a, angle_deg.to_radians()));
                true
            }
            None => false,
        }
    }

    /// Then applies Mitsuba's `lookat`: the camera frame at `origin` whose +z looks at
    /// `target`, +y is `up` and +x is `up × dir` (to the image's left). Returns `false` when
    /// the frame is degenerate.
    pub fn look_at(&mut self, origin: DVec3, target: DVec3, up: DVec3) -> bool {
        let Some(dir) = (target - origin).try_normalize() else {
            return false;
        };
        let Some(left) = up.cross(dir).try_normalize() else {
            return false;
        };
        let new_up = dir.cross(left);
        self.then(DMat4::from_cols(
            left.extend(0.0),
            new_up.extend(0.0),
            dir.extend(0.0),
            origin.extend(1.0),
        ));
        true
    }
}
