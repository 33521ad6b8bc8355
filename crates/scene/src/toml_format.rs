//! The native scene format: TOML, documented with a complete example in
//! `docs/scene-format.md`.
//!
//! ```toml
//! [camera]
//! position = [1.6, 1.6, 1.9]
//! look_at = [0.1, 0.5, -0.3]
//! up = [0, 1, 0]            # optional, default +y
//! fov = 65                  # full horizontal angle, degrees
//! width = 256
//! height = 256
//!
//! [render]                  # optional
//! spp = 64
//! max_bounces = 1
//!
//! [material.grey]
//! type = "diffuse"          # diffuse | beckmann | mirror | facet | plastic | roughplastic
//! reflectance = [0.7, 0.7, 0.7]
//!
//! [[mesh]]
//! file = "meshes/room.obj"  # .obj or .ply; or inline `positions` + `triangles` (+ `normals`)
//! material = "grey"
//! emission = [10, 10, 10]   # optional: an area light, emitting from the front faces
//!
//! [[light]]
//! center = [-1, 2.5, 0.8]
//! radius = 0.2
//! radiance = [130, 130, 130]  # or `power = [...]` (W), converted by Φ = 4π² r² L
//!
//! [[point_light]]           # no extent: hard shadows, not seen by the camera
//! position = [0, 2, 0]
//! intensity = [5, 5, 5]     # W/sr
//! ```
//!
//! Materials may give `reflectance_texture`, `specular_texture` or `alpha_texture` tables
//! (`file` or `checkerboard`, `filter`, `wrap`, `raw`, `uv_scale`, `uv_offset`), and inline
//! meshes `uvs` ([`crate::texture`]).
//!
//! Also `[[spot_light]]` (`position`, `look_at`, `intensity`, `cutoff` and `beam_width` in
//! degrees, Mitsuba's defaults 20 and ¾ of it) and `[[directional_light]]` (`direction`, the
//! way the light travels, and `irradiance`).

use std::collections::BTreeMap;
use std::path::Path;

use glam::DVec3;
use serde::Deserialize;

use crate::source::Source;
use crate::texture::{Filter, Image, MaterialTextures, ScalarTexture, Texture, UvTransform, Wrap};
use crate::transform::TransformBuilder;
use crate::{
    Bsdf, Camera, Location, Material, Mesh, PunctualLight, RenderHints, SceneDesc, SceneError,
    SphereLight,
};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    camera: CameraToml,
    #[serde(default)]
    render: RenderToml,
    #[serde(default)]
    material: BTreeMap<String, MaterialToml>,
    #[serde(default)]
    mesh: Vec<MeshToml>,
    #[serde(default)]
    light: Vec<LightToml>,
    #[serde(default)]
    point_light: Vec<PointToml>,
    #[serde(default)]
    spot_light: Vec<SpotToml>,
    #[serde(default)]
    directional_light: Vec<DirectionalToml>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PointToml {
    position: [f64; 3],
    intensity: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpotToml {
    position: [f64; 3],
    look_at: [f64; 3],
    intensity: [f64; 3],
    #[serde(default = "spot_cutoff")]
    cutoff: f64,
    beam_width: Option<f64>,
}

fn spot_cutoff() -> f64 {
    20.0
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DirectionalToml {
    direction: [f64; 3],
    irradiance: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraToml {
    position: [f64; 3],
    look_at: [f64; 3],
    #[serde(default = "default_up")]
    up: [f64; 3],
    fov: f64,
    width: u32,
    height: u32,
}

fn default_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RenderToml {
    spp: Option<u32>,
    max_bounces: Option<u32>,
}

#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "lowercase", deny_unknown_fields)]
enum MaterialToml {
    Diffuse {
        #[serde(default = "white")]
        reflectance: [f64; 3],
        reflectance_texture: Option<TextureToml>,
        #[serde(default)]
        two_sided: bool,
    },
    Beckmann {
        #[serde(default = "white")]
        specular: [f64; 3],
        specular_texture: Option<TextureToml>,
        #[serde(default = "plastic_alpha")]
        alpha: f64,
        alpha_texture: Option<TextureToml>,
        #[serde(default)]
        two_sided: bool,
    },
    Mirror {
        #[serde(default = "white")]
        reflectance: [f64; 3],
        reflectance_texture: Option<TextureToml>,
        #[serde(default)]
        two_sided: bool,
    },
    Facet {
        #[serde(default = "white")]
        reflectance: [f64; 3],
        reflectance_texture: Option<TextureToml>,
        sigma: f64,
        #[serde(default)]
        two_sided: bool,
    },
    /// Mitsuba's `plastic` (its defaults): a diffuse base under a smooth coat.
    Plastic {
        #[serde(default = "white")]
        reflectance: [f64; 3],
        reflectance_texture: Option<TextureToml>,
        #[serde(default = "white")]
        specular: [f64; 3],
        #[serde(default = "plastic_ior")]
        ior: f64,
        #[serde(default)]
        nonlinear: bool,
        #[serde(default)]
        two_sided: bool,
    },
    /// Mitsuba's `roughplastic` (its defaults).
    Roughplastic {
        #[serde(default = "white")]
        reflectance: [f64; 3],
        reflectance_texture: Option<TextureToml>,
        #[serde(default = "white")]
        specular: [f64; 3],
        specular_texture: Option<TextureToml>,
        #[serde(default = "plastic_alpha")]
        alpha: f64,
        #[serde(default = "plastic_ior")]
        ior: f64,
        #[serde(default)]
        nonlinear: bool,
        #[serde(default)]
        two_sided: bool,
    },
}

/// A texture ([`crate::texture`]): an image `file` (relative to the scene) or a
/// `checkerboard` of two colours; `uv_scale` and `uv_offset` map the surface's UV first.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TextureToml {
    file: Option<String>,
    checkerboard: Option<[[f64; 3]; 2]>,
    filter: Option<String>,
    wrap: Option<String>,
    #[serde(default)]
    raw: bool,
    uv_scale: Option<[f64; 2]>,
    uv_offset: Option<[f64; 2]>,
}

impl TextureToml {
    fn build(&self, dir: &Path, path: &Path, elem: &str) -> Result<Texture, SceneError> {
        let bad = |m: String| SceneError::at_element(path, elem, m);
        let mut t = match (&self.file, &self.checkerboard) {
            (Some(f), None) => {
                let file = dir.join(f);
                let filter = match self.filter.as_deref() {
                    None | Some("bilinear") => Filter::Bilinear,
                    Some("nearest") => Filter::Nearest,
                    Some(o) => {
                        return Err(bad(format!(
                            "filter = \"{o}\": expected \"bilinear\" or \"nearest\""
                        )))
                    }
                };
                let image = Image::load(&file, self.raw)
                    .map_err(|e| bad(format!("texture '{}': {e}", file.display())))?;
                Texture::image(&file.display().to_string(), image, filter)
            }
            (None, Some([a, b])) => Texture::checkerboard(v3(*a), v3(*b)),
            _ => {
                return Err(bad(
                    "a texture needs exactly one of `file` and `checkerboard`".into(),
                ))
            }
        };
        let wrap = match self.wrap.as_deref() {
            None | Some("repeat") => Wrap::Repeat,
            Some("mirror") => Wrap::Mirror,
            Some("clamp") => Wrap::Clamp,
            Some(o) => {
                return Err(bad(format!(
                    "wrap = \"{o}\": expected \"repeat\", \"mirror\" or \"clamp\""
                )))
            }
        };
        t.wrap = [wrap; 2];
        let [sx, sy] = self.uv_scale.unwrap_or([1.0, 1.0]);
        let [ox, oy] = self.uv_offset.unwrap_or([0.0, 0.0]);
        if ![sx, sy, ox, oy].iter().all(|v| v.is_finite()) {
            return Err(bad("uv_scale and uv_offset must be finite".into()));
        }
        t.transform = UvTransform([[sx, 0.0, ox], [0.0, sy, oy]]);
        Ok(t)
    }
}

fn plastic_alpha() -> f64 {
    0.1
}

/// A plastic's `ior`: positive, finite and not 1 (an interface that is there).
fn check_ior(path: &Path, name: &str, ior: f64) -> Result<(), SceneError> {
    if ior > 0.0 && ior.is_finite() && ior != 1.0 {
        return Ok(());
    }
    Err(SceneError::at_element(
        path,
        format!("[material.{name}]"),
        format!("ior = {ior}: expected a positive index of refraction other than 1"),
    ))
}

fn plastic_ior() -> f64 {
    1.49 / 1.000277
}

fn white() -> [f64; 3] {
    [1.0; 3]
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeshToml {
    material: String,
    file: Option<String>,
    positions: Option<Vec<[f64; 3]>>,
    triangles: Option<Vec<[u32; 3]>>,
    normals: Option<Vec<[f64; 3]>>,
    uvs: Option<Vec<[f64; 2]>>,
    #[serde(default)]
    face_normals: bool,
    #[serde(default)]
    flip_normals: bool,
    transform: Option<TransformToml>,
    /// Radiance emitted from the front of every triangle (an area light).
    emission: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TransformToml {
    scale: Option<[f64; 3]>,
    rotate_axis: Option<[f64; 3]>,
    rotate_degrees: Option<f64>,
    translate: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightToml {
    center: [f64; 3],
    radius: f64,
    radiance: Option<[f64; 3]>,
    power: Option<[f64; 3]>,
}

fn v3(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

/// Converts a byte offset into a 1-based (line, column).
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Loads a TOML scene file from disk.
pub fn load(path: &Path) -> Result<SceneDesc, SceneError> {
    let text = Source::Disk.read_text(path)?;
    parse(&text, path, &Source::Disk)
}

/// Parses TOML scene text; mesh files are read through `source`, relative to `path`'s folder.
pub fn parse(text: &str, path: &Path, source: &Source) -> Result<SceneDesc, SceneError> {
    let file: File = toml::from_str(text).map_err(|e| {
        let loc = e.span().map_or(Location::None, |s| {
            let (l, c) = line_col(text, s.start);
            Location::LineCol(l, c)
        });
        SceneError::new(path, loc, e.message().trim().to_string())
    })?;
    let c = &file.camera;
    let camera = Camera::look_at(
        v3(c.position),
        v3(c.look_at),
        v3(c.up),
        c.fov,
        c.width,
        c.height,
    )
    .ok_or_else(|| {
        SceneError::at_element(
            path,
            "[camera]",
            "position equals look_at, or up is parallel to the view direction",
        )
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut materials = Vec::new();
    for (name, m) in &file.material {
        let elem = format!("[material.{name}]");
        let tex =
            |t: &Option<TextureToml>| t.as_ref().map(|t| t.build(dir, path, &elem)).transpose();
        let mut textures = MaterialTextures::default();
        let (bsdf, two_sided) = match *m {
            MaterialToml::Diffuse {
                reflectance,
                ref reflectance_texture,
                two_sided,
            } => {
                textures.reflectance = tex(reflectance_texture)?;
                (
                    Bsdf::Diffuse {
                        reflectance: v3(reflectance),
                    },
                    two_sided,
                )
            }
            MaterialToml::Beckmann {
                specular,
                ref specular_texture,
                alpha,
                ref alpha_texture,
                two_sided,
            } => {
                textures.specular = tex(specular_texture)?;
                textures.alpha = tex(alpha_texture)?.map(|texture| ScalarTexture {
                    texture,
                    channel: 0,
                    factor: 1.0,
                    squared: false,
                });
                (
                    Bsdf::Beckmann {
                        specular: v3(specular),
                        alpha,
                    },
                    two_sided,
                )
            }
            MaterialToml::Mirror {
                reflectance,
                ref reflectance_texture,
                two_sided,
            } => {
                textures.reflectance = tex(reflectance_texture)?;
                (
                    Bsdf::Mirror {
                        reflectance: v3(reflectance),
                    },
                    two_sided,
                )
            }
            MaterialToml::Facet {
                reflectance,
                ref reflectance_texture,
                sigma,
                two_sided,
            } => {
                textures.reflectance = tex(reflectance_texture)?;
                (
                    Bsdf::Facet {
                        reflectance: v3(reflectance),
                        sigma,
                    },
                    two_sided,
                )
            }
            MaterialToml::Plastic {
                reflectance,
                ref reflectance_texture,
                specular,
                ior,
                nonlinear,
                two_sided,
            } => {
                check_ior(path, name, ior)?;
                textures.reflectance = tex(reflectance_texture)?;
                (
                    Bsdf::plastic(v3(reflectance), v3(specular), ior, nonlinear),
                    two_sided,
                )
            }
            MaterialToml::Roughplastic {
                reflectance,
                ref reflectance_texture,
                specular,
                ref specular_texture,
                alpha,
                ior,
                nonlinear,
                two_sided,
            } => {
                check_ior(path, name, ior)?;
                if !(alpha > 0.0 && alpha.is_finite()) {
                    return Err(SceneError::at_element(
                        path,
                        format!("[material.{name}]"),
                        format!("alpha = {alpha}: expected a positive roughness"),
                    ));
                }
                textures.reflectance = tex(reflectance_texture)?;
                textures.specular = tex(specular_texture)?;
                (
                    Bsdf::rough_plastic(v3(reflectance), v3(specular), alpha, ior, nonlinear),
                    two_sided,
                )
            }
        };
        materials.push(Material {
            name: name.clone(),
            bsdf,
            two_sided,
            textures,
        });
    }
    let mut meshes = Vec::new();
    for (i, m) in file.mesh.iter().enumerate() {
        let elem = format!("[[mesh]] #{}", i + 1);
        let material = materials
            .iter()
            .position(|x| x.name == m.material)
            .ok_or_else(|| {
                SceneError::at_element(
                    path,
                    &elem,
                    format!(
                        "material '{}' is not defined: expected one of the [material.NAME] tables",
                        m.material
                    ),
                )
            })?;
        let mut mesh = match (&m.file, &m.positions, &m.triangles) {
            (Some(f), None, None) => {
                let p = dir.join(f);
                let ext = p
                    .extension()
                    .and_then(|e| e.to_str())
                    .map(str::to_ascii_lowercase);
                match ext.as_deref() {
                    Some("obj") => crate::obj::parse_obj(&source.read_text(&p)?, &p)?.merged(f),
                    Some("ply") => crate::ply::parse_ply(&source.read_bytes(&p)?, &p, f)?,
                    _ => {
                        return Err(SceneError::at_element(
                            path,
                            &elem,
                            format!("mesh file '{f}': expected a .obj or .ply file"),
                        ))
                    }
                }
            }
            (None, Some(pos), Some(tris)) => Mesh {
                name: format!("inline mesh #{}", i + 1),
                positions: pos.iter().copied().map(v3).collect(),
                normals: m
                    .normals
                    .as_ref()
                    .map(|n| n.iter().copied().map(v3).collect()),
                triangles: tris.clone(),
                material: 0,
                emission: None,
                uvs: m
                    .uvs
                    .as_ref()
                    .map(|t| t.iter().map(|&[u, v]| glam::DVec2::new(u, v)).collect()),
            },
            _ => {
                return Err(SceneError::at_element(
                    path,
                    &elem,
                    "expected either `file` or both `positions` and `triangles`",
                ))
            }
        };
        mesh.material = material;
        mesh.emission = m.emission.map(v3);
        if m.face_normals {
            mesh.normals = None;
        }
        if let Some(t) = &m.transform {
            let mut b = TransformBuilder::default();
            if let Some(s) = t.scale {
                b.scale(v3(s));
            }
            if let Some(angle) = t.rotate_degrees {
                if !b.rotate(v3(t.rotate_axis.unwrap_or([0.0, 1.0, 0.0])), angle) {
                    return Err(SceneError::at_element(path, &elem, "rotate_axis is zero"));
                }
            }
            if let Some(tr) = t.translate {
                b.translate(v3(tr));
            }
            mesh.transform(&b.matrix);
        }
        if m.flip_normals {
            mesh.flip();
        }
        meshes.push(mesh);
    }
    let mut lights = Vec::new();
    for (i, l) in file.light.iter().enumerate() {
        let radiance = match (l.radiance, l.power) {
            (Some(r), None) => v3(r),
            (None, Some(p)) => SphereLight::radiance_from_power(v3(p), l.radius),
            _ => {
                return Err(SceneError::at_element(
                    path,
                    format!("[[light]] #{}", i + 1),
                    "expected exactly one of `radiance` and `power`",
                ))
            }
        };
        lights.push(SphereLight {
            center: v3(l.center),
            radius: l.radius,
            radiance,
        });
    }
    let mut punctual: Vec<PunctualLight> = file
        .point_light
        .iter()
        .map(|l| PunctualLight::Point {
            position: v3(l.position),
            intensity: v3(l.intensity),
        })
        .collect();
    punctual.extend(file.spot_light.iter().map(|l| PunctualLight::Spot {
        position: v3(l.position),
        axis: v3(l.look_at) - v3(l.position),
        intensity: v3(l.intensity),
        beam_width: l.beam_width.unwrap_or(0.75 * l.cutoff).to_radians(),
        cutoff: l.cutoff.to_radians(),
    }));
    punctual.extend(
        file.directional_light
            .iter()
            .map(|l| PunctualLight::Directional {
                direction: v3(l.direction),
                irradiance: v3(l.irradiance),
            }),
    );
    Ok(SceneDesc {
        file: path.to_path_buf(),
        meshes,
        materials,
        lights,
        camera,
        hints: RenderHints {
            spp: file.render.spp,
            max_bounces: file.render.max_bounces,
        },
        warnings: Vec::new(),
        punctual,
    })
}
