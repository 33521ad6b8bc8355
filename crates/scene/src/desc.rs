//! The parsed scene, [`SceneDesc`], and its validation.
//!
//! Loaders produce a `SceneDesc`; [`SceneDesc::validate`] makes it safe to render: every number
//! finite, every index in range, every light a real sphere, a non-empty image. Degenerate
//! (zero-area) triangles are dropped and counted in a warning rather than refused, since
//! exported meshes often carry a few.

use std::path::PathBuf;

use glam::DVec3;

use crate::{Camera, Material, Mesh, PunctualLight, SceneError, SphereLight};

/// Render settings a scene file may carry; command-line options override them.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RenderHints {
    /// Samples per pixel for stochastic integrators (Mitsuba `sample_count`).
    pub spp: Option<u32>,
    /// Bounce limit: 1 = direct light only (Mitsuba's `max_depth = N + 1`).
    pub max_bounces: Option<u32>,
}

/// A scene as loaded: meshes (some of them emitting), materials, sphere lights and a camera.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SceneDesc {
    /// The file the scene came from (for messages).
    pub file: PathBuf,
    /// Triangle meshes, each with one material.
    pub meshes: Vec<Mesh>,
    /// Materials, referenced by index from the meshes.
    pub materials: Vec<Material>,
    /// Sphere lights.
    pub lights: Vec<SphereLight>,
    /// Lights without extent: point, spot and directional.
    #[serde(default)]
    pub punctual: Vec<PunctualLight>,
    /// The pinhole camera and image size.
    pub camera: Camera,
    /// Settings the file carries.
    pub hints: RenderHints,
    /// Things the loader honoured only in part or not at all, for the user to read.
    pub warnings: Vec<String>,
}

/// The largest image side accepted, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 65_536;

fn finite(v: DVec3) -> bool {
    v.is_finite()
}

impl SceneDesc {
    /// The total number of triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.triangles.len()).sum()
    }

    /// The number of lights: sphere lights and emitting meshes.
    #[must_use]
    pub fn light_count(&self) -> usize {
        self.lights.len()
            + self.punctual.len()
            + self.meshes.iter().filter(|m| m.emission.is_some()).count()
    }

    /// The axis-aligned bounds `(min, max)` of all mesh vertices (and lights), or `None` for an
    /// empty scene.
    #[must_use]
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        for m in &self.meshes {
            for t in &m.triangles {
                for &i in t {
                    let p = m.positions[i as usize];
                    lo = lo.min(p);
                    hi = hi.max(p);
                }
            }
        }
        for l in &self.lights {
            lo = lo.min(l.center - DVec3::splat(l.radius));
            hi = hi.max(l.center + DVec3::splat(l.radius));
        }
        for l in &self.punctual {
            if let PunctualLight::Point { position, .. } | PunctualLight::Spot { position, .. } = l
            {
                lo = lo.min(*position);
                hi = hi.max(*position);
            }
        }
        (lo.x <= hi.x).then_some((lo, hi))
    }

    /// Checks the scene and drops degenerate triangles (with a warning).
    ///
    /// Errors: non-finite coordinates, normals or colours; triangle indices out of range; a
    /// normal count that differs from the position count; a material index out of range;
    /// a light with a non-positive or non-finite radius or negative radiance; a zero-size or
    /// oversized image; a field of view outside (0°, 180°); negative reflectances; roughness
    /// that is not positive.
    pub fn validate(&mut self) -> Result<(), SceneError> {
        let file = self.file.clone();
        let err = |elem: String, msg: String| SceneError::at_element(&file, elem, msg);
        let cam = &self.camera;
        if cam.width == 0 || cam.height == 0 {
            return Err(err(
                "camera".into(),
                format!(
                    "image size {}×{}: expected width and height of at least 1",
                    cam.width, cam.height
                ),
            ));
        }
        if cam.width > MAX_IMAGE_SIDE || cam.height > MAX_IMAGE_SIDE {
            return Err(err(
                "camera".into(),
                format!(
                    "image size {}×{}: at most {MAX_IMAGE_SIDE} pixels a side",
                    cam.width, cam.height
                ),
            ));
        }
        if !(cam.fov_x_deg > 0.0 && cam.fov_x_deg < 180.0) {
            return Err(err(
                "camera".into(),
                format!(
                    "field of view {}: expected degrees in (0, 180)",
                    cam.fov_x_deg
                ),
            ));
        }
        if !(finite(cam.position) && finite(cam.forward) && finite(cam.up) && finite(cam.right)) {
            return Err(err(
                "camera".into(),
                "camera position or orientation is not finite".into(),
            ));
        }
        for (i, m) in self.materials.iter().enumerate() {
            let elem = format!("material '{}' (#{})", m.name, i + 1);
            let colour = m.bsdf.albedo();
            if !colour.is_finite() || colour.min_element() < 0.0 {
                return Err(err(
                    elem,
                    format!("reflectance {colour:?}: expected finite values >= 0"),
                ));
            }
            if let crate::Bsdf::RoughConductor { eta, k, .. }
            | crate::Bsdf::Conductor { eta, k, .. } = m.bsdf
            {
                if !(eta.is_finite() && k.is_finite())
                    || eta.min_element() < 0.0
                    || k.min_element() < 0.0
                {
                    return Err(err(
                        elem,
                        format!("conductor eta {eta:?}, k {k:?}: expected finite values >= 0"),
                    ));
                }
            }
            if let crate::Bsdf::RoughPlastic { specular, eta, .. }
            | crate::Bsdf::Plastic { specular, eta, .. } = m.bsdf
            {
                if !specular.is_finite() || specular.min_element() < 0.0 {
                    return Err(err(
                        elem,
                        format!("specular reflectance {specular:?}: expected finite values >= 0"),
                    ));
                }
                if !(eta > 0.0 && eta.is_finite() && eta != 1.0) {
                    return Err(err(
                        elem,
                        format!("relative index of refraction {eta}: expected a positive number other than 1"),
                    ));
                }
            }
            let rough = match m.bsdf {
                crate::Bsdf::Beckmann { alpha, .. }
                | crate::Bsdf::RoughConductor { alpha, .. }
                | crate::Bsdf::RoughPlastic { alpha, .. } => Some(("alpha", alpha)),
                crate::Bsdf::Facet { sigma, .. } => Some(("sigma", sigma)),
                _ => None,
            };
            if let Some((name, v)) = rough {
                if !(v > 0.0 && v.is_finite()) {
                    return Err(err(
                        elem,
                        format!("{name} = {v}: expected a positive roughness"),
                    ));
                }
            }
        }
        for (i, l) in self.lights.iter().enumerate() {
            let elem = format!("light #{}", i + 1);
            if !finite(l.center) {
                return Err(err(elem, "centre is not finite".into()));
            }
            if !(l.radius > 0.0 && l.radius.is_finite()) {
                return Err(err(
                    elem,
                    format!("radius {}: expected a positive radius", l.radius),
                ));
            }
            if !l.radiance.is_finite() || l.radiance.min_element() < 0.0 {
                return Err(err(
                    elem,
                    format!("radiance {:?}: expected finite values >= 0", l.radiance),
                ));
            }
        }
        for (i, l) in self.punctual.iter_mut().enumerate() {
            let elem = format!("punctual light #{}", i + 1);
            let (power, points) = match l {
                PunctualLight::Point {
                    position,
                    intensity,
                } => (*intensity, vec![*position]),
                PunctualLight::Spot {
                    position,
                    axis,
                    intensity,
                    beam_width,
                    cutoff,
                } => {
                    *axis = axis.normalize_or_zero();
                    if *axis == DVec3::ZERO {
                        return Err(err(elem, "the spot's axis is zero or not finite".into()));
                    }
                    let ordered = *beam_width > 0.0 && *beam_width <= *cutoff;
                    if !(ordered && *cutoff <= std::f64::consts::PI) {
                        return Err(err(
                            elem,
                            format!(
                                "cutoff {}° and beam width {}°: expected 0 < beam width <= cutoff <= 180°",
                                cutoff.to_degrees(),
                                beam_width.to_degrees()
                            ),
                        ));
                    }
                    (*intensity, vec![*position])
                }
                PunctualLight::Directional {
                    direction,
                    irradiance,
                } => {
                    *direction = direction.normalize_or_zero();
                    if *direction == DVec3::ZERO {
                        return Err(err(elem, "the direction is zero or not finite".into()));
                    }
                    (*irradiance, vec![])
                }
            };
            if points.iter().any(|p| !finite(*p)) {
                return Err(err(elem, "position is not finite".into()));
            }
            if !power.is_finite() || power.min_element() < 0.0 {
                return Err(err(
                    elem,
                    format!("intensity {power:?}: expected finite values >= 0"),
                ));
            }
        }
        let mut dropped = 0usize;
        for m in &mut self.meshes {
            let elem = format!("mesh '{}'", m.name);
            if m.material >= self.materials.len() {
                return Err(err(
                    elem,
                    format!("material #{} does not exist", m.material + 1),
                ));
            }
            if let Some(e) = m.emission {
                if !e.is_finite() || e.min_element() < 0.0 {
                    return Err(err(
                        elem,
                        format!("emission {e:?}: expected finite values >= 0"),
                    ));
                }
                if e == DVec3::ZERO {
                    m.emission = None;
                }
            }
            if let Some(p) = m.positions.iter().position(|p| !finite(*p)) {
                return Err(err(
                    elem,
                    format!("vertex {} has a non-finite coordinate", p + 1),
                ));
            }
            if let Some(n) = &m.normals {
                if n.len() != m.positions.len() {
                    return Err(err(
                        elem,
                        format!(
                            "{} normals for {} vertices: expected one per vertex",
                            n.len(),
                            m.positions.len()
                        ),
                    ));
                }
                if let Some(i) = n.iter().position(|v| !finite(*v)) {
                    return Err(err(elem, format!("normal {} is not finite", i + 1)));
                }
            }
            if let Some(t) = &m.uvs {
                if t.len() != m.positions.len() {
                    return Err(err(
                        elem,
                        format!(
                            "{} texture coordinates for {} vertices: expected one per vertex",
                            t.len(),
                            m.positions.len()
                        ),
                    ));
                }
                if let Some(i) = t.iter().position(|v| !v.is_finite()) {
                    return Err(err(
                        elem,
                        format!("texture coordinate {} is not finite", i + 1),
                    ));
                }
            }
            let count = m.positions.len() as u64;
            for (t, tri) in m.triangles.iter().enumerate() {
                if let Some(&bad) = tri.iter().find(|&&i| u64::from(i) >= count) {
                    return Err(err(
                        elem,
                        format!(
                            "triangle {} uses vertex index {bad}, but there are {count} vertices",
                            t + 1
                        ),
                    ));
                }
            }
            let before = m.triangles.len();
            let positions = &m.positions;
            m.triangles.retain(|t| {
                let [a, b, c] = t.map(|i| positions[i as usize]);
                (b - a).cross(c - a).length_squared() > 0.0
            });
            dropped += before - m.triangles.len();
        }
        self.meshes.retain(|m| !m.triangles.is_empty());
        if dropped > 0 {
            self.warnings.push(format!(
                "dropped {dropped} degenerate (zero-area) triangle(s)"
            ));
        }
        Ok(())
    }
}
