//! Wavefront OBJ and MTL, read by our own line-by-line parser so that every error names its
//! line (`v`, `vn`, `vt`, `f` with `v`, `v/vt`, `v//vn`, `v/vt/vn`, negative indices, polygons
//! as fans; `usemtl`, `mtllib`; `o`, `g`, `s`, `l`, `p` are read and ignored). Texture
//! coordinates are kept when every corner of a part has one, turned upside down (`v ↦ 1 − v`)
//! as Mitsuba's OBJ loader does, so that images read the same way in both. Large files are
//! read in two passes: runs of about 256 KiB of whole lines in parallel (numbers and indices
//! as written), then the statements in order (indices resolved, vertices shared, parts built);
//! the first error in the file is the one reported.
//!
//! As a scene (`bundletrace render model.obj`): each `usemtl` material becomes a mesh, MTL
//! materials map to ours (see [`mtl_to_bsdf`]), surfaces are two-sided (exported models rarely
//! have consistent winding), and a camera framing the bounds and one sphere light are added.
//! A material with a non-zero `Ke` makes its faces an area light, emitting `Ke` from their
//! front (counter-clockwise) side; then no sphere light is added. `map_Kd` (the file named by
//! its last field, relative to the MTL file; its options are ignored) textures the diffuse
//! colour, bilinear, repeating, sRGB-decoded; the texture replaces `Kd` (as most viewers show
//! it).

use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;
use std::path::Path;

use glam::{DVec2, DVec3};

use crate::source::Source;
use crate::{Bsdf, Camera, Material, Mesh, RenderHints, Rgb, SceneDesc, SceneError, SphereLight};

/// One `usemtl` group of an OBJ file as a mesh (its `material` index not yet assigned).
#[derive(Clone, Debug, Default)]
pub struct ObjPart {
    /// The `usemtl` name, if any.
    pub material: Option<String>,
    /// The triangles, with vertices shared where position and normal agree.
    pub mesh: Mesh,
}

/// The parsed content of an OBJ file.
#[derive(Clone, Debug, Default)]
pub struct ObjFile {
    /// Groups by material, in order of first use.
    pub parts: Vec<ObjPart>,
    /// The `mtllib` files named.
    pub mtllibs: Vec<String>,
}

impl ObjFile {
    /// All parts merged into one mesh (Mitsuba's `obj` shape ignores `usemtl`).
    #[must_use]
    pub fn merged(self, name: &str) -> Mesh {
        let mut out = Mesh {
            name: name.to_string(),
            ..Mesh::default()
        };
        let all_normals = self.parts.iter().all(|p| p.mesh.normals.is_some());
        let all_uvs = self.parts.iter().all(|p| p.mesh.uvs.is_some());
        let mut normals = Vec::new();
        let mut uvs = Vec::new();
        for part in self.parts {
            let base = out.positions.len() as u32;
            out.positions.extend(&part.mesh.positions);
            if let Some(n) = part.mesh.normals {
                normals.extend(n);
            }
            if let Some(t) = part.mesh.uvs {
                uvs.extend(t);
            }
            out.triangles
                .extend(part.mesh.triangles.iter().map(|t| t.map(|i| i + base)));
        }
        if all_normals && !out.positions.is_empty() {
            out.normals = Some(normals);
        }
        if all_uvs && !out.positions.is_empty() {
            out.uvs = Some(uvs);
        }
        out
    }
}

struct PartBuilder {
    part: ObjPart,
    map: HashMap<(usize, Option<usize>, Option<usize>), u32>,
    missing_normal: bool,
    normals: Vec<DVec3>,
    missing_uv: bool,
    uvs: Vec<DVec2>,
}

/// A corner's index as written (1-based, or negative: from the end), not yet checked against
/// what is defined.
fn index(text: &str, what: &str) -> Result<i64, String> {
    text.parse()
        .map_err(|_| format!("'{text}' is not a {what} index: expected an integer"))
}

/// Index `i` (as written) among the `count` defined so far, from 0.
fn resolve(i: i64, count: usize, what: &str) -> Result<usize, String> {
    let n = count as i64;
    let r = if i > 0 {
        i - 1
    } else if i < 0 {
        n.saturating_add(i)
    } else {
        -1
    };
    if r < 0 || r >= n {
        return Err(format!(
            "{what} index {i} is out of range: {count} defined so far"
        ));
    }
    Ok(r as usize)
}

fn parse_vec3(rest: &[&str], line: usize, file: &Path, what: &str) -> Result<DVec3, SceneError> {
    if rest.len() < 3 {
        return Err(SceneError::at_line(
            file,
            line,
            format!("{what} needs three numbers, found {}", rest.len()),
        ));
    }
    let mut v = [0.0f64; 3];
    for (k, t) in rest.iter().take(3).enumerate() {
        v[k] = t.parse().map_err(|_| {
            SceneError::at_line(file, line, format!("'{t}' is not a number in {what}"))
        })?;
        if !v[k].is_finite() {
            return Err(SceneError::at_line(
                file,
                line,
                format!("'{t}' in {what} is not a finite number"),
            ));
        }
    }
    Ok(DVec3::from_array(v))
}

/// The statements of an OBJ or MTL text: (1-based line, keyword, arguments), comments and
/// blank lines skipped.
fn statements(text: &str) -> impl Iterator<Item = (usize, &str, Vec<&str>)> {
    text.lines().enumerate().filter_map(|(ln, raw)| {
        let content = raw.split('#').next().unwrap_or("").trim();
        let mut tokens = content.split_whitespace();
        let keyword = tokens.next()?;
        Some((ln + 1, keyword, tokens.collect()))
    })
}

/// A statement read on its own, before the statements around it give it a meaning.
enum Stmt<'a> {
    Position(DVec3),
    Normal(DVec3),
    Texcoord(DVec2),
    /// A face: its corners are `corners[start..start + len]` of its chunk.
    Face {
        start: usize,
        len: usize,
    },
    Other {
        keyword: &'a str,
        rest: Vec<&'a str>,
    },
}

/// A face corner's indices as written: position, texture coordinate, normal.
type Corner = (i64, Option<i64>, Option<i64>);

/// The statements of a run of whole lines, read in parallel with the others: each ends at
/// the first that does not parse (`error`), where reading in order stops too.
struct Chunk<'a> {
    stmts: Vec<(usize, Stmt<'a>)>,
    corners: Vec<Corner>,
    error: Option<SceneError>,
}

/// About how many bytes of OBJ text one parallel task reads.
const CHUNK_BYTES: usize = 1 << 18;

/// `text` cut into runs of whole lines of about [`CHUNK_BYTES`], each with the number of lines
/// before it.
fn chunks(text: &str) -> Vec<(usize, &str)> {
    let mut pieces = Vec::new();
    let mut rest = text;
    while !rest.is_empty() {
        let cut = if rest.len() <= CHUNK_BYTES {
            rest.len()
        } else {
            rest.as_bytes()[CHUNK_BYTES..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(rest.len(), |i| CHUNK_BYTES + i + 1)
        };
        let (piece, tail) = rest.split_at(cut);
        pieces.push(piece);
        rest = tail;
    }
    let lines: Vec<usize> = pieces
        .par_iter()
        .map(|p| p.bytes().filter(|&b| b == b'\n').count())
        .collect();
    let mut before = 0;
    pieces
        .into_iter()
        .zip(lines)
        .map(|(p, n)| {
            let first = before;
            before += n;
            (first, p)
        })
        .collect()
}

/// Reads the statements of `text`, whose first line is line `first + 1` of `file`.
fn read_chunk<'a>(text: &'a str, first: usize, file: &Path) -> Chunk<'a> {
    let mut c = Chunk {
        stmts: Vec::new(),
        corners: Vec::new(),
        error: None,
    };
    let result = (|| {
        // As `statements`, without a list per line: a triangle soup is millions of lines.
        let mut tokens: Vec<&'a str> = Vec::new();
        for (k, raw) in text.split('\n').enumerate() {
            let line = first + k + 1;
            let content = raw.find('#').map_or(raw, |h| &raw[..h]);
            tokens.clear();
            tokens.extend(content.split_ascii_whitespace());
            let Some((&keyword, rest)) = tokens.split_first() else {
                continue;
            };
            let stmt = match keyword {
                "v" => Stmt::Position(parse_vec3(rest, line, file, "vertex 'v'")?),
                "vn" => Stmt::Normal(parse_vec3(rest, line, file, "normal 'vn'")?),
                "vt" => {
                    let number = |t: &str| {
                        t.parse::<f64>()
                            .ok()
                            .filter(|v| v.is_finite())
                            .ok_or_else(|| {
                                SceneError::at_line(
                                    file,
                                    line,
                                    format!("'{t}' is not a number in 'vt'"),
                                )
                            })
                    };
                    let u = number(rest.first().copied().ok_or_else(|| {
                        SceneError::at_line(
                            file,
                            line,
                            "'vt' needs at least one number".to_string(),
                        )
                    })?)?;
                    let v = rest.get(1).map_or(Ok(0.0), |t| number(t))?;
                    Stmt::Texcoord(DVec2::new(u, 1.0 - v))
                }
                "f" => {
                    if rest.len() < 3 {
                        return Err(SceneError::at_line(
                            file,
                            line,
                            format!("face has {} vertices: expected at least 3", rest.len()),
                        ));
                    }
                    let at = |m| SceneError::at_line(file, line, m);
                    let start = c.corners.len();
                    for corner in rest {
                        let mut fields = corner.split('/');
                        let v = index(fields.next().unwrap_or(""), "vertex").map_err(at)?;
                        let mut optional = |what| {
                            fields
                                .next()
                                .filter(|t| !t.is_empty())
                                .map(|t| index(t, what))
                                .transpose()
                                .map_err(at)
                        };
                        let vt = optional("texture coordinate")?;
                        let vn = optional("normal")?;
                        c.corners.push((v, vt, vn));
                    }
                    Stmt::Face {
                        start,
                        len: rest.len(),
                    }
                }
                keyword => Stmt::Other {
                    keyword,
                    rest: rest.to_vec(),
                },
            };
            c.stmts.push((line, stmt));
        }
        Ok(())
    })();
    c.error = result.err();
    c
}

/// Parses OBJ text; `file` names it in errors.
pub fn parse_obj(text: &str, file: &Path) -> Result<ObjFile, SceneError> {
    let chunks: Vec<Chunk> = chunks(text)
        .into_par_iter()
        .map(|(first, piece)| read_chunk(piece, first, file))
        .collect();
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut texcoords: Vec<DVec2> = Vec::new();
    let mut builders: Vec<PartBuilder> = Vec::new();
    let mut by_name: HashMap<Option<String>, usize> = HashMap::default();
    let mut current: Option<usize> = None;
    let mut current_name: Option<String> = None;
    let mut mtllibs = Vec::new();
    // Per position: the part (from 1; 0: none yet) that first used it without texture
    // coordinates or a normal, and its vertex there.
    let mut bare: Vec<(u32, u32)> = Vec::new();
    // A face's vertex ids (one list for all faces).
    let mut corners: Vec<u32> = Vec::new();
    for chunk in chunks {
        for (line, stmt) in chunk.stmts {
            let rest = match stmt {
                Stmt::Position(p) => {
                    positions.push(p);
                    continue;
                }
                Stmt::Normal(n) => {
                    normals.push(n);
                    continue;
                }
                Stmt::Texcoord(t) => {
                    texcoords.push(t);
                    continue;
                }
                Stmt::Face { start, len } => &chunk.corners[start..start + len],
                Stmt::Other { keyword, rest } => {
                    match keyword {
                        "usemtl" => {
                            current_name = Some(rest.join(" "));
                            current = None;
                        }
                        "mtllib" => mtllibs.extend(rest.iter().map(|s| s.to_string())),
                        "o" | "g" | "s" | "l" | "p" | "cstype" | "deg" | "curv" | "surf" | "end"
                        | "parm" => {}
                        other => {
                            return Err(SceneError::at_line(
                                file,
                                line,
                                format!("unknown OBJ statement '{other}': expected v, vn, vt, f, usemtl, mtllib, o, g or s"),
                            ))
                        }
                    }
                    continue;
                }
            };
            let idx = *current.get_or_insert_with(|| {
                *by_name.entry(current_name.clone()).or_insert_with(|| {
                    builders.push(PartBuilder {
                        part: ObjPart {
                            material: current_name.clone(),
                            mesh: Mesh::default(),
                        },
                        map: HashMap::default(),
                        missing_normal: false,
                        normals: Vec::new(),
                        missing_uv: false,
                        uvs: Vec::new(),
                    });
                    builders.len() - 1
                })
            });
            let b = &mut builders[idx];
            let at = |m| SceneError::at_line(file, line, m);
            corners.clear();
            for &(v, vt, vn) in rest {
                let pos = resolve(v, positions.len(), "vertex").map_err(at)?;
                let optional = |i: Option<i64>, count, what| {
                    i.map(|i| resolve(i, count, what)).transpose().map_err(at)
                };
                let tex = optional(vt, texcoords.len(), "texture coordinate")?;
                let nrm = optional(vn, normals.len(), "normal")?;
                b.missing_uv |= tex.is_none();
                b.missing_normal |= nrm.is_none();
                let next = b.part.mesh.positions.len() as u32;
                let add = |b: &mut PartBuilder| {
                    b.part.mesh.positions.push(positions[pos]);
                    b.normals.push(nrm.map_or(DVec3::ZERO, |k| normals[k]));
                    b.uvs.push(tex.map_or(DVec2::ZERO, |k| texcoords[k]));
                    next
                };
                // A bare position: its first part's vertex is found by index, without
                // hashing (a triangle soup has as many corners as faces times three).
                let first = (tex.is_none() && nrm.is_none()).then(|| {
                    if bare.len() <= pos {
                        bare.resize(positions.len(), (0, 0));
                    }
                    &mut bare[pos]
                });
                let id = match first {
                    Some(&mut (part, id)) if part == idx as u32 + 1 => id,
                    Some(slot @ &mut (0, _)) => {
                        let id = add(b);
                        *slot = (idx as u32 + 1, id);
                        id
                    }
                    _ => match b.map.get(&(pos, tex, nrm)) {
                        Some(&id) => id,
                        None => {
                            let id = add(b);
                            b.map.insert((pos, tex, nrm), id);
                            id
                        }
                    },
                };
                corners.push(id);
            }
            for k in 1..corners.len() - 1 {
                b.part
                    .mesh
                    .triangles
                    .push([corners[0], corners[k], corners[k + 1]]);
            }
        }
        if let Some(e) = chunk.error {
            return Err(e);
        }
    }
    let parts = builders
        .into_iter()
        .map(|mut b| {
            if !b.missing_normal && b.normals.iter().all(|n| n.length_squared() > 0.0) {
                b.part.mesh.normals = Some(b.normals.iter().map(|n| n.normalize()).collect());
            }
            if !b.missing_uv {
                b.part.mesh.uvs = Some(b.uvs);
            }
            b.part
        })
        .collect();
    Ok(ObjFile { parts, mtllibs })
}

/// An MTL material as read: the statements bundletrace uses.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlMaterial {
    /// `Kd`, diffuse colour.
    pub kd: Option<Rgb>,
    /// `Ks`, specular colour.
    pub ks: Option<Rgb>,
    /// `Ns`, Phong exponent.
    pub ns: Option<f64>,
    /// `illum` model number.
    pub illum: Option<u32>,
    /// `Ke`, emitted radiance: the material's faces are an area light (from their front).
    pub ke: Option<Rgb>,
    /// `map_Kd`: the diffuse colour's image, resolved against the MTL file's folder.
    pub map_kd: Option<std::path::PathBuf>,
}

/// Parses MTL text into materials by name.
pub fn parse_mtl(text: &str, file: &Path) -> Result<Vec<(String, MtlMaterial)>, SceneError> {
    let mut out: Vec<(String, MtlMaterial)> = Vec::new();
    for (line, keyword, rest) in statements(text) {
        if keyword == "newmtl" {
            out.push((rest.join(" "), MtlMaterial::default()));
            continue;
        }
        let Some((_, m)) = out.last_mut() else {
            return Err(SceneError::at_line(
                file,
                line,
                format!("'{keyword}' before any 'newmtl'"),
            ));
        };
        let number = |t: &str| {
            t.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    SceneError::at_line(file, line, format!("'{t}' is not a number in '{keyword}'"))
                })
        };
        match keyword {
            "Kd" => m.kd = Some(parse_vec3(&rest, line, file, "'Kd'")?),
            "Ks" => m.ks = Some(parse_vec3(&rest, line, file, "'Ks'")?),
            "Ns" => m.ns = Some(number(rest.first().copied().unwrap_or(""))?),
            "illum" => m.illum = Some(number(rest.first().copied().unwrap_or(""))? as u32),
            "Ke" => m.ke = Some(parse_vec3(&rest, line, file, "'Ke'")?),
            "map_Kd" => {
                let name = rest.last().ok_or_else(|| {
                    SceneError::at_line(file, line, "'map_Kd' needs a file name".to_string())
                })?;
                let dir = file.parent().unwrap_or(Path::new("."));
                m.map_kd = Some(dir.join(name.replace('\\', "/")));
            }
            _ => {}
        }
    }
    Ok(out)
}

/// Maps an MTL material to a BSDF: `illum` 3 or 5 (or a name containing "mirror") is a
/// mirror of colour `Ks`; a black `Kd` with a non-zero `Ks` is Beckmann with
/// `α = √(2 / (Ns + 2))`; everything else is diffuse `Kd` (default 0.8 grey).
#[must_use]
pub fn mtl_to_bsdf(name: &str, m: &MtlMaterial) -> Bsdf {
    let kd = m.kd.unwrap_or(Rgb::splat(0.8));
    let ks = m.ks.unwrap_or(Rgb::ZERO);
    if matches!(m.illum, Some(3) | Some(5)) || name.to_ascii_lowercase().contains("mirror") {
        let r = if ks.max_element() > 0.0 { ks } else { kd };
        return Bsdf::Mirror { reflectance: r };
    }
    if kd.max_element() == 0.0 && ks.max_element() > 0.0 {
        let ns = m.ns.unwrap_or(100.0).max(0.0);
        return Bsdf::Beckmann {
            specular: ks,
            alpha: (2.0 / (ns + 2.0)).sqrt(),
        };
    }
    Bsdf::Diffuse { reflectance: kd }
}

/// Loads an OBJ file as a whole scene: its meshes and MTL materials, a camera framing the
/// bounds from the front and above, and one sphere light above and beside the camera.
pub fn load_scene(path: &Path) -> Result<SceneDesc, SceneError> {
    let source = Source::Disk;
    let obj = parse_obj(&source.read_text(path)?, path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut library: HashMap<String, MtlMaterial> = HashMap::default();
    let mut warnings = Vec::new();
    for lib in &obj.mtllibs {
        let p = dir.join(lib);
        match source.read_text(&p) {
            Ok(text) => library.extend(parse_mtl(&text, &p)?),
            Err(e) => warnings.push(format!("{e} (materials from it are grey diffuse)")),
        }
    }
    let mut materials: Vec<Material> = Vec::new();
    let mut meshes = Vec::new();
    for (k, part) in obj.parts.into_iter().enumerate() {
        let name = part.material.clone().unwrap_or_else(|| "default".into());
        let mtl = library.get(&name).cloned().unwrap_or_default();
        if part.material.is_some() && !library.contains_key(&name) {
            warnings.push(format!(
                "material '{name}' is not in any mtllib: grey diffuse"
            ));
        }
        let index = materials
            .iter()
            .position(|m| m.name == name)
            .unwrap_or_else(|| {
                let mut textures = crate::texture::MaterialTextures::default();
                if let Some(f) = &mtl.map_kd {
                    match crate::texture::Image::load(f, false) {
                        Ok(img) => {
                            textures.reflectance = Some(crate::texture::Texture::image(
                                &f.display().to_string(),
                                img,
                                crate::texture::Filter::Bilinear,
                            ));
                        }
                        Err(e) => warnings.push(format!(
                            "material '{name}': map_Kd {}: {e} (Kd is used)",
                            f.display()
                        )),
                    }
                }
                materials.push(Material {
                    name: name.clone(),
                    bsdf: mtl_to_bsdf(&name, &mtl),
                    two_sided: true,
                    textures,
                });
                materials.len() - 1
            });
        let mut mesh = part.mesh;
        mesh.name = format!("{} part {} ({name})", path.display(), k + 1);
        mesh.material = index;
        mesh.emission = mtl.ke.filter(|k| k.max_element() > 0.0);
        meshes.push(mesh);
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
        SceneError::new(
            path,
            crate::Location::None,
            "the OBJ file has no faces: expected at least one 'f' line",
        )
    })?;
    frame_default_view(&mut desc, lo, hi);
    Ok(desc)
}

/// Adds the default camera ([`default_camera`]) and, unless a mesh emits (an MTL `Ke`), the
/// default light ([`default_light`]), with a warning.
pub fn frame_default_view(desc: &mut SceneDesc, lo: DVec3, hi: DVec3) {
    desc.camera = default_camera(lo, hi);
    if desc.meshes.iter().any(|m| m.emission.is_some()) {
        desc.warnings.push(
            "no camera in an OBJ file: added a default camera (the file's Ke materials light it)"
                .into(),
        );
        return;
    }
    desc.lights.push(default_light(lo, hi));
    desc.warnings.push(
        "no camera or light in an OBJ file: added a default camera and one sphere light".into(),
    );
}

/// The default camera for a scene with bounds `lo..hi`: 45° field of view, 512×512, looking at
/// the centre of the bounds from the front and above.
#[must_use]
pub fn default_camera(lo: DVec3, hi: DVec3) -> Camera {
    let center = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-6);
    let view = DVec3::new(0.35, 0.45, 1.0).normalize();
    let eye = center + view * (radius / (22.5f64.to_radians().sin()) * 1.05);
    Camera::look_at(eye, center, DVec3::Y, 45.0, 512, 512).expect("non-degenerate frame")
}

/// The default light for a scene with bounds `lo..hi`: one white sphere above and beside the
/// default camera, giving an irradiance of about 3 at the centre of the bounds.
#[must_use]
pub fn default_light(lo: DVec3, hi: DVec3) -> SphereLight {
    let center = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-6);
    let light_dir = DVec3::new(-0.6, 1.2, 0.8).normalize();
    let r = 0.1 * radius;
    let d = 2.0 * radius;
    SphereLight {
        center: center + light_dir * d,
        radius: r,
        radiance: Rgb::splat(3.0 / (std::f64::consts::PI * (r / d).powi(2))),
    }
}
