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
//! | `TEXCOORD_0` (or the set a texture names) | texture coordinates (glTF's and ours agree: `(0, 0)` is the image's top-left corner) |
//! | `baseColorTexture` (sRGB) × `baseColorFactor` | the diffuse or mirror reflectance, or the Beckmann specular factor ([`crate::texture`]) |
//! | `metallicRoughnessTexture` (linear) | for a `beckmann` material, α = (G · `roughnessFactor`)² per texel; the metallic channel does not switch the model per texel (the factor chooses it) |
//! | samplers | `magFilter` `NEAREST` → nearest, else bilinear; `wrapS`/`wrapT` repeat, mirrored repeat, clamp to edge; images embedded (buffer views, data URIs) or files |
//! | `KHR_texture_transform` | `offset`, `rotation`, `scale` as the extension defines them |
//! | `normalTexture`, `occlusionTexture`, `emissiveTexture` | ignored, with a warning |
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
use crate::texture::{Filter, Image, MaterialTextures, ScalarTexture, Texture, UvTransform, Wrap};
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
    let images = Images {
        buffers: &buffers,
        dir,
        source,
        path,
    };
    let mut materials: Vec<Material> = gltf
        .materials()
        .map(|m| material(&m, &images, &mut warnings))
        .collect::<Result<_, _>>()?;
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
                let set = p
                    .material()
                    .pbr_metallic_roughness()
                    .base_color_texture()
                    .map_or(0, |t| {
                        t.texture_transform()
                            .and_then(|x| x.tex_coord())
                            .unwrap_or(t.tex_coord())
                    });
                let mut mesh = primitive(&p, &buffers, &name, set)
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
fn primitive(
    p: &gltf::Primitive,
    buffers: &[Vec<u8>],
    name: &str,
    set: u32,
) -> Result<Mesh, String> {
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
    let uvs: Option<Vec<glam::DVec2>> = reader.read_tex_coords(set).map(|t| {
        t.into_f32()
            .map(|[u, v]| glam::DVec2::new(f64::from(u), f64::from(v)))
            .collect()
    });
    if uvs.as_ref().is_some_and(|t| t.len() != positions.len()) {
        return Err(format!(
            "TEXCOORD_{set} count differs from POSITION count: expected one per vertex"
        ));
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
        uvs,
    })
}

/// The radiance a glTF material emits: `emissiveFactor` times
/// `KHR_materials_emissive_strength` (default 1); `None` when black.
fn emission(m: &gltf::Material) -> Option<Rgb> {
    let e = Rgb::from_array(m.emissive_factor().map(f64::from))
        * f64::from(m.emissive_strength().unwrap_or(1.0));
    (e.max_element() > 0.0).then_some(e)
}

/// Where a glTF file's images are read from.
struct Images<'a> {
    buffers: &'a [Vec<u8>],
    dir: &'a Path,
    source: &'a Source,
    path: &'a Path,
}

impl Images<'_> {
    /// The texture of `info` (its image decoded, sRGB unless `raw`, its sampler and transform).
    fn texture(
        &self,
        tex: gltf::Texture,
        transform: Option<gltf::texture::TextureTransform>,
        raw: bool,
        what: &str,
    ) -> Result<Texture, SceneError> {
        use gltf::texture::{MagFilter, WrappingMode};
        let img = tex.source();
        let el = || Location::Element(format!("{what}: image {}", img.index()));
        let err = |m: String| SceneError::new(self.path, el(), m);
        let bytes: Vec<u8> = match img.source() {
            gltf::image::Source::View { view, .. } => {
                let buf = self
                    .buffers
                    .get(view.buffer().index())
                    .ok_or_else(|| err("its buffer view names a missing buffer".into()))?;
                buf.get(view.offset()..view.offset() + view.length())
                    .ok_or_else(|| err("its buffer view lies outside its buffer".into()))?
                    .to_vec()
            }
            gltf::image::Source::Uri { uri, .. } => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, b64) = rest
                        .split_once(";base64,")
                        .ok_or_else(|| err("data URI: expected ';base64,' data".into()))?;
                    base64::engine::general_purpose::STANDARD
                        .decode(b64)
                        .map_err(|e| err(format!("data URI: not valid base64: {e}")))?
                } else if uri.contains("://") {
                    return Err(err(format!(
                        "URI '{uri}': expected a relative file path or a data URI"
                    )));
                } else {
                    self.source
                        .read_bytes(&self.dir.join(percent_decode(uri)))?
                }
            }
        };
        let image = Image::from_bytes(&bytes, raw).map_err(err)?;
        let sampler = tex.sampler();
        let filter = match sampler.mag_filter() {
            Some(MagFilter::Nearest) => Filter::Nearest,
            _ => Filter::Bilinear,
        };
        let wrap = |w: WrappingMode| match w {
            WrappingMode::ClampToEdge => Wrap::Clamp,
            WrappingMode::MirroredRepeat => Wrap::Mirror,
            WrappingMode::Repeat => Wrap::Repeat,
        };
        let mut t = Texture::image(&format!("{what} image {}", img.index()), image, filter);
        t.wrap = [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())];
        if let Some(x) = transform {
            let [ox, oy] = x.offset().map(f64::from);
            let r = f64::from(x.rotation());
            let [sx, sy] = x.scale().map(f64::from);
            let (c, s) = (r.cos(), r.sin());
            // translation · rotation · scale, as KHR_texture_transform defines it.
            t.transform = UvTransform([[c * sx, s * sy, ox], [-s * sx, c * sy, oy]]);
        }
        Ok(t)
    }
}

/// Our material for a glTF material (see the module's table).
fn material(
    m: &gltf::Material,
    images: &Images,
    warnings: &mut Vec<String>,
) -> Result<Material, SceneError> {
    let name = m.name().map_or_else(
        || format!("material {}", m.index().unwrap_or(0)),
        str::to_string,
    );
    let pbr = m.pbr_metallic_roughness();
    let what = format!("material '{name}'");
    let base = pbr
        .base_color_texture()
        .map(|t| images.texture(t.texture(), t.texture_transform(), false, &what))
        .transpose()?;
    let rough_tex = pbr
        .metallic_roughness_texture()
        .map(|t| images.texture(t.texture(), t.texture_transform(), true, &what))
        .transpose()?;
    if m.normal_texture().is_some()
        || m.occlusion_texture().is_some()
        || m.emissive_texture().is_some()
    {
        warnings.push(format!(
            "{what}: normal, occlusion and emissive textures are not applied"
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
    } else if rough < 0.02 && rough_tex.is_none() {
        Bsdf::Mirror {
            reflectance: colour,
        }
    } else {
        Bsdf::Beckmann {
            specular: colour,
            alpha: (rough * rough).max(1e-4),
        }
    };
    let mut textures = MaterialTextures::default();
    let base = base.map(|mut t| {
        t.scale = colour;
        t
    });
    match bsdf {
        Bsdf::Beckmann { .. } => {
            textures.specular = base;
            textures.alpha = rough_tex.map(|texture| ScalarTexture {
                texture,
                channel: 1,
                factor: rough,
                squared: true,
            });
        }
        _ => textures.reflectance = base,
    }
    Ok(Material {
        name,
        bsdf,
        two_sided: m.double_sided(),
        textures,
    })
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
