//! # bundletrace-scene: what a scene is, and how it is read
//!
//! ## Brief overview
//!
//! Loaders turn files into a [`SceneDesc`]: indexed triangle meshes (some of them emitting:
//! area lights), named materials, sphere lights, lights without extent ([`PunctualLight`]) and a
//! pinhole camera, plus render hints (`spp`, `max_bounces`) the file may carry.
//! [`SceneDesc::validate`] then checks it (finite numbers, indices in range, positive light
//! radii, non-zero image size) and drops degenerate triangles with a warning. Renderers read a
//! validated `SceneDesc` and build their own render-time structures from it (the bundle
//! tracer its BSP tree, the reference path tracer its BVH); they never change it.
//!
//! The thesis (§1.2) renders "a scene with triangles, light sources and a camera"; its lights
//! are spheres (§2.3), which is what [`SphereLight`] is. Scenes people have are also lit by
//! emitting meshes ([`Mesh::emission`]) and by point, spot and directional lights.
//!
//! | format | module | entry point |
//! |---|---|---|
//! | native TOML (`docs/scene-format.md`) | [`toml_format`] | [`load_scene`] on `*.toml` |
//! | Mitsuba 3 XML (a subset) | [`mitsuba`] | [`load_scene`] on `*.xml` |
//! | Wavefront OBJ + MTL | [`obj`] | [`load_scene`] on `*.obj` |
//! | glTF 2.0 (`.gltf`, `.glb`) | [`gltf_format`] | [`load_scene`] on `*.gltf`, `*.glb` |
//! | PLY (ASCII and binary) | [`ply`] | via Mitsuba `<shape type="ply">` |
//!
//! Every loader error is a [`SceneError`] naming the file, the line or element, and what was
//! expected; no input makes a loader panic.

#![warn(missing_docs)]

pub mod camera;
pub mod camera_path;
pub mod cie_tables;
pub mod default_scene;
pub mod desc;
pub mod error;
pub mod flat;
pub mod gltf_format;
pub mod light;
pub mod material;
pub mod mesh;
pub mod mitsuba;
pub mod obj;
pub mod plastic;
pub mod ply;
pub mod serialized;
pub mod shapes;
pub mod source;
pub mod spectrum;
pub mod texture;
pub mod toml_format;
pub mod transform;
mod values;

use std::path::Path;

pub use camera::Camera;
pub use desc::{RenderHints, SceneDesc};
pub use error::{Location, SceneError};
pub use light::{PunctualLight, SphereLight};
pub use material::{Bsdf, Material};
pub use mesh::Mesh;

/// An RGB triple of linear values (reflectance, radiance).
pub type Rgb = glam::DVec3;

/// Loads and validates a scene file, choosing the loader by extension (`.toml`, `.xml`,
/// `.obj`, `.gltf`, `.glb`).
pub fn load_scene(path: &Path) -> Result<SceneDesc, SceneError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let mut desc =
        match ext.as_str() {
            "toml" => toml_format::load(path)?,
            "xml" => mitsuba::load(path)?,
            "obj" => obj::load_scene(path)?,
            "gltf" | "glb" => gltf_format::load(path)?,
            _ => return Err(SceneError::new(
                path,
                Location::None,
                "unknown scene format: expected a file ending in .toml, .xml (Mitsuba 3), .obj, .gltf or .glb",
            )),
        };
    desc.validate()?;
    Ok(desc)
}
