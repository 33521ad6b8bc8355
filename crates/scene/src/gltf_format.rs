//! glTF 2.0 scenes (`.gltf` with its buffers, or a binary `.glb`), through the `gltf` crate.
//!
//! | glTF | bundletrace |
//! |---|---|
//! | the default scene (else the first), its nodes and their transforms | meshes in world space |
//! | primitives of mode `TRIANGLES`: `POSITION`, `NORMAL` (smooth shading), indices | triangle meshes; other modes are skipped with a warning |
//! | `pbrMetallicRoughness` with `metallicFactor < 0.5` | `diffuse`, reflectance = `baseColorFactor` |
//! | `metallicFactor ≥ 0.5`, `roughnessFactor < 0.02` | `mirror`, reflectance = `baseColorFactor` |
//! | `metallicFactor ≥ 0.5` otherwise | `beckmann`, specular = `baseColorFactor`, α = `roughnessFactor²` (the usual glTF reading of roughness) |
//! | `doubleSided` | two-sided |
//! | `emissiveFactor` × `KHR_materials_emissive_strength` | the primitive is an area light, emitting from its front faces |
//! | textures | ignored, with a warning (the factors are used) |
//! | the first node with a perspective camera | the camera: its `yfov`, looking along its −Z with +Y up; 512 pixels wide, the height from `aspectRatio` (else square) |
//! | `KHR_lights_punctual` point lights | with `extras.radius`, sphere lights of that radius (a sphere of radius `r` and radiance `L` has intensity `π r² L`, so `L = colour · intensity / (π r²)`, the intensity read as W/sr); without, point lights of intensity `colour · intensity` (hard shadows) |
//! | spot lights | spot lights along the node's −Z, `innerConeAngle` and `outerConeAngle` as Mitsuba's `beam_width` and `cutoff_angle` (its linear falloff in angle between them, not glTF's smooth one) |
//! | directional lights | directional lights along the node's −Z, irradiance `colour · intensity` |
//!
//! No camera, or no light (no point light and no emissive material): the OBJ loader's defaults ([`crate::obj::default_camera`],
//! [`crate::obj::default_light`]), with a warning. Errors name the file and the element
//! (`mesh 'Cube' primitive 0`, `buffer 1`, …).

use std::path::Path;

use base64::Engine;
use glam::{DMat4, DVec3};

use crate::obj::{default_camera, default_light};
use crate::source::Source;
use crate::{
    Bsdf, Camera, Location, Material, Mesh, PunctualLight, RenderHints, Rgb, SceneDesc, SceneError,
    SphereLight,
};

/// Loads a `.gltf` or `.glb` file as a whole scene.
///
/// # Errors
/// A [`SceneError`] naming the file and element: unreadable or malformed files, missing or
/// short buffers, primitives without positions, indices out of range.
pub fn load(path: &Path) -> Result<SceneDesc, SceneError> {
    let source = Source::Disk;
    let bytes = source.read_bytes(path)?;
    parse(&bytes, path, &source)
}

/// Reads a glTF scene from the bytes of `path` (a `.gltf` JSON text or a `.glb` container);
/// external buffers are read through `source`, relative to `path`'s folder.
///
/// # Errors
/// As [`load`].
pub fn parse(bytes: &[u8], path: &Path, source: &Source) -> Result<SceneDesc, SceneError> {
    let err = |loc: Location, m: String| SceneError::new(path, loc, m);
    let gltf = gltf::Gltf::from_slice(bytes)
        .map_err(|e| err(Location::None, format!("not a valid glTF 2.0 file: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for b in gltf.buffers() {
        let el = || Location::Element(format!("buffer {}", b.index()));
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                err(
                    el(),
                    "refers to the GLB binary chunk, which the file does not have".into(),
                )
            })?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, b64) = rest
                        .split_once(";base64,")
                        .ok_or_else(|| err(el(), "data URI: expected ';base64,' data".into()))?;
                    base64::engine::general_purpose::STANDARD
                        .decode(b64)
                        .map_err(|e| err(el(), format!("data URI: not valid base64: {e}")))?
                } else if uri.contains("://") {
                    return Err(err(
                        el(),
                        format!("URI '{uri}': expected a relative file path or a data URI"),
                    ));
                } else {
                    source.read_bytes(&dir.join(percent_decode(uri)))?
                }
            }
        };
        if data.len() < b.length() {
            return Err(err(
                el(),
                format!(
                    "holds {} bytes: expected at least {}",
                    data.len(),
                    b.length()
                ),
            ));
        }
        buffers.push(data);
    }
    let mut warnings = Vec::new();
    let mut materials: Vec<Material> = gltf
        .materials()
        .map(|m| material(&m, &mut warnings))
        .collect();
    let default_material = materials.len();
    materials.push(Material {
        name: "glTF default".into(),
        bsdf: Bsdf::Diffuse {
            reflectance: Rgb::splat(0.8),
        },
        two_sided: false,
        textures: Default::default(),
    });
    let scene = gltf
        .default_scene()
        .or_else(|| gltf.scenes().next())
        .ok_or_else(|| {
            err(
                Location::None,
                "no scene: expected at least one entry in 'scenes'".into(),
            )
        })?;
    let mut meshes = Vec::new();
    let mut camera: Option<(DMat4, f64, Option<f64>)> = None;
    let mut lights: Vec<(DMat4, gltf::khr_lights_punctual::Light)> = Vec::new();
    // Depth-first over the node tree, with the accumulated transform.
    let mut stack: Vec<(gltf::Node, DMat4)> = scene.nodes().map(|n| (n, DMat4::IDENTITY)).collect();
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > 1_000_000 {
            return Err(err(
                Location::None,
                "over a million node instances: expected a node tree of sane size".into(),
            ));
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if let Some(m) = node.mesh() {
            for p in m.primitives() {
                let name = format!(
                    "mesh '{}' primitive {}",
                    m.name().unwrap_or("unnamed"),
                    p.index()
                );
                if p.mode() != gltf::mesh::Mode::Triangles {
                    warnings.push(format!(
                        "{name}: mode {:?} is not triangles: skipped",
                        p.mode()
                    ));
                    continue;
                }
                let mut mesh = primitive(&p, &buffers, &name)
                    .map_err(|e| err(Location::Element(name.clone()), e))?;
                mesh.material = p.material().index().unwrap_or(default_material);
                mesh.emission = emission(&p.material());
                mesh.transform(&world);
                meshes.push(mesh);
            }
        }
        if camera.is_none() {
            if let Some(c) = node.camera() {
                match c.projection() {
                    gltf::camera::Projection::Perspective(p) => {
                        camera =
                            Some((world, f64::from(p.yfov()), p.aspect_ratio().map(f64::from)));
                    }
                    gltf::camera::Projection::Orthographic(_) => warnings.push(format!(
                        "camera {}: orthographic cameras are not supported: skipped",
                        c.index()
                    )),
                }
            }
        }
        if let Some(l) = node.light() {
            lights.push((world, l));
        }
        for child in node.children() {
            stack.push((child, world));
        }
    }
    let mut desc = SceneDesc {
        file: path.to_path_buf(),
        meshes,
        materials,
        lights: Vec::new(),
        camera: Camera::look_at(DVec3::Z, DVec3::ZERO, DVec3::Y, 45.0, 512, 512)
            .expect("fixed frame"),
        hints: RenderHints::default(),
        warnings,
        punctual: Vec::new(),
    };
    let (lo, hi) = desc.bounds().ok_or_else(|| {
        err(
            Location::None,
            "no triangles: expected at least one mesh primitive of mode TRIANGLES".into(),
        )
    })?;
    match camera {
        Some((m, yfov, aspect)) => {
            let eye = m.transform_point3(DVec3::ZERO);
            let forward = m.transform_vector3(-DVec3::Z);
            let up = m.transform_vector3(DVec3::Y);
            let aspect = aspect.unwrap_or(1.0);
            if !(aspect > 0.0 && aspect.is_finite() && yfov > 0.0 && yfov < std::f64::consts::PI) {
                return Err(err(
                    Location::Element("camera".into()),
                    format!("yfov {yfov}, aspectRatio {aspect}: expected 0 < yfov < π and a positive aspect ratio"),
                ));
            }
            let height = ((512.0 / aspect).round() as u32).clamp(1, crate::desc::MAX_IMAGE_SIDE);
            let tan_y = (yfov * 0.5).tan();
            let fov_x = 2.0 * (tan_y * aspect).atan().to_degrees();
            desc.camera =
                Camera::look_at(eye, eye + forward, up, fov_x, 512, height).ok_or_else(|| {
                    err(
                        Location::Element("camera".into()),
                        "degenerate frame: its forward and up directions are parallel or zero"
                            .into(),
                    )
                })?;
        }
        None => {
            desc.camera = default_camera(lo, hi);
            desc.warnings
                .push("no perspective camera in the glTF file: added a default camera".into());
        }
    }
    for (m, l) in lights {
        let name = format!("light {} ('{}')", l.index(), l.name().unwrap_or("unnamed"));
        let colour = Rgb::from_array(l.color().map(f64::from));
        let intensity = f64::from(l.intensity());
        let position = m.transform_point3(DVec3::ZERO);
        // glTF lights shine along their node's −Z.
        let axis = m.transform_vector3(DVec3::NEG_Z);
        match l.kind() {
            gltf::khr_lights_punctual::Kind::Point => {}
            gltf::khr_lights_punctual::Kind::Directional => {
                desc.punctual.push(PunctualLight::Directional {
                    direction: axis,
                    irradiance: colour * intensity,
                });
                continue;
            }
            gltf::khr_lights_punctual::Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => {
                let cutoff = f64::from(outer_cone_angle).max(1e-6);
                desc.punctual.push(PunctualLight::Spot {
                    position,
                    axis,
                    intensity: colour * intensity,
                    beam_width: f64::from(inner_cone_angle).clamp(1e-6, cutoff),
                    cutoff,
                });
                continue;
            }
        }
        let radius = match l.extras() {
            Some(raw) => serde_json::from_str::<serde_json::Value>(raw.get())
                .ok()
                .and_then(|v| v.get("radius").and_then(serde_json::Value::as_f64)),
            None => None,
        };
        let radius = match radius {
            Some(r) if r > 0.0 && r.is_finite() => r,
            Some(r) => {
                return Err(err(
                    Location::Element(name),
                    format!("extras.radius {r}: expected a positive number"),
                ));
            }
            // No radius: a point light, with hard shadows.
            None => {
                desc.punctual.push(PunctualLight::Point {
                    position,
                    intensity: colour * intensity,
                });
                continue;
            }
        };
        desc.lights.push(SphereLight {
            center: position,
            radius,
            radiance: colour * (intensity / (std::f64::consts::PI * radius * radius)),
        });
    }
    if desc.light_count() == 0 {
        desc.lights.push(default_light(lo, hi));
        desc.warnings
            .push("no point light in the glTF file: added a default sphere light".into());
    }
    Ok(desc)
}

/// The triangles of one primitive, in its mesh's local frame.
fn primitive(p: &gltf::Primitive, buffers: &[Vec<u8>], name: &str) -> Result<Mesh, String> {
    let reader = p.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<DVec3> = reader
        .read_positions()
        .ok_or("no POSITION attribute: expected vertex positions")?
        .map(|v| DVec3::from_array(v.map(f64::from)))
        .collect();
    let normals: Option<Vec<DVec3>> = reader
        .read_normals()
        .map(|n| n.map(|v| DVec3::from_array(v.map(f64::from))).collect());
    if normals.as_ref().is_some_and(|n| n.len() != positions.len()) {
        return Err(
            "NORMAL count differs from POSITION count: expected one normal per vertex".into(),
        );
    }
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..positions.len() as u32).collect(),
    };
    if !indices.len().is_multiple_of(3) {
        return Err(format!(
            "{} indices: expected a multiple of 3",
            indices.len()
        ));
    }
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(format!(
            "index {bad} out of range: expected below {} (the vertex count)",
            positions.len()
        ));
    }
    Ok(Mesh {
        name: name.to_string(),
        positions,
        normals,
        triangles: indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
        material: 0,
        emission: None,
        uvs: None,
    })
}

/// The radiance a glTF material emits: `emissiveFactor` times
/// `KHR_materials_emissive_strength` (default 1); `None` when black.
fn emission(m: &gltf::Material) -> Option<Rgb> {
    let e = Rgb::from_array(m.emissive_factor().map(f64::from))
        * f64::from(m.emissive_strength().unwrap_or(1.0));
    (e.max_element() > 0.0).then_some(e)
}

/// Our material for a glTF material (see the module's table).
fn material(m: &gltf::Material, warnings: &mut Vec<String>) -> Material {
    let name = m.name().map_or_else(
        || format!("material {}", m.index().unwrap_or(0)),
        str::to_string,
    );
    let pbr = m.pbr_metallic_roughness();
    if pbr.base_color_texture().is_some() || pbr.metallic_roughness_texture().is_some() {
        warnings.push(format!(
            "material '{name}': textures are ignored (their factors are used)"
        ));
    }
    let [r, g, b, _] = pbr.base_color_factor();
    let colour = Rgb::new(f64::from(r), f64::from(g), f64::from(b));
    let (metal, rough) = (
        f64::from(pbr.metallic_factor()),
        f64::from(pbr.roughness_factor()),
    );
    let bsdf = if metal < 0.5 {
        Bsdf::Diffuse {
            reflectance: colour,
        }
    } else if rough < 0.02 {
        Bsdf::Mirror {
            reflectance: colour,
        }
    } else {
        Bsdf::Beckmann {
            specular: colour,
            alpha: rough * rough,
        }
    };
    Material {
        name,
        bsdf,
        two_sided: m.double_sided(),
        textures: Default::default(),
    }
}

/// `%XX` escapes in a relative URI.
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let Ok(v) = u8::from_str_radix(&uri[i + 1..i + 3], 16) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}
