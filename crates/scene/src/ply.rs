//! PLY meshes (ASCII, binary little- and big-endian), as Mitsuba's `<shape type="ply">` reads
//! them: `vertex` elements with `x y z` (and optionally `nx ny nz`, and texture coordinates
//! `u v`, `s t` or `texture_u texture_v`, kept as they are, as Mitsuba does), `face` elements with a
//! `vertex_indices` (or `vertex_index`) list, polygons split into fans. Other elements and
//! properties are skipped. Errors name the header line, or the element and its index.

use std::path::Path;

use glam::DVec3;

use crate::{Mesh, SceneError};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    /// `Some(count type)` for a list property.
    list: Option<Scalar>,
    ty: Scalar,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

#[derive(Clone, Copy, PartialEq)]
enum Format {
    Ascii,
    Little,
    Big,
}

/// Reads values one at a time from the body of the file.
struct Body<'a> {
    format: Format,
    bytes: &'a [u8],
    pos: usize,
    tokens: std::str::SplitAsciiWhitespace<'a>,
}

impl Body<'_> {
    fn next(&mut self, ty: Scalar) -> Option<f64> {
        if self.format == Format::Ascii {
            return self.tokens.next()?.parse().ok();
        }
        let n = ty.size();
        let raw = self.bytes.get(self.pos..self.pos + n)?;
        self.pos += n;
        let mut b = [0u8; 8];
        b[..n].copy_from_slice(raw);
        if self.format == Format::Big {
            b[..n].reverse();
        }
        Some(match ty {
            Scalar::I8 => f64::from(b[0] as i8),
            Scalar::U8 => f64::from(b[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            Scalar::F64 => f64::from_le_bytes(b),
        })
    }
}

/// The most list entries one face may have.
const MAX_FACE_VERTICES: usize = 1 << 16;

/// Parses a PLY file into a mesh named `name`.
pub fn parse_ply(bytes: &[u8], file: &Path, name: &str) -> Result<Mesh, SceneError> {
    let header_err = |line: usize, m: String| SceneError::at_line(file, line, m);
    let end = find_header_end(bytes)
        .ok_or_else(|| header_err(1, "no 'end_header' line: expected a PLY header".into()))?;
    let header = std::str::from_utf8(&bytes[..end.0])
        .map_err(|_| header_err(1, "the PLY header is not text".into()))?;
    let mut lines = header.lines().enumerate();
    match lines.next() {
        Some((_, l)) if l.trim() == "ply" => {}
        _ => return Err(header_err(1, "expected 'ply' on the first line".into())),
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for (i, l) in lines {
        let line = i + 1;
        let t: Vec<&str> = l.split_whitespace().collect();
        match t.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] | ["end_header"] => {}
            ["format", f, _v] => {
                format = Some(match *f {
                    "ascii" => Format::Ascii,
                    "binary_little_endian" => Format::Little,
                    "binary_big_endian" => Format::Big,
                    other => return Err(header_err(line, format!("unknown PLY format '{other}'"))),
                })
            }
            ["element", n, c] => {
                let count = c.parse().map_err(|_| {
                    header_err(line, format!("element count '{c}' is not a number"))
                })?;
                elements.push(Element {
                    name: n.to_string(),
                    count,
                    props: Vec::new(),
                });
            }
            ["property", "list", ct, ty, n] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| header_err(line, "property before any element".into()))?;
                let (Some(ct), Some(ty)) = (Scalar::parse(ct), Scalar::parse(ty)) else {
                    return Err(header_err(line, format!("unknown property type in '{l}'")));
                };
                el.props.push(Property {
                    name: n.to_string(),
                    list: Some(ct),
                    ty,
                });
            }
            ["property", ty, n] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| header_err(line, "property before any element".into()))?;
                let ty = Scalar::parse(ty)
                    .ok_or_else(|| header_err(line, format!("unknown property type '{ty}'")))?;
                el.props.push(Property {
                    name: n.to_string(),
                    list: None,
                    ty,
                });
            }
            _ => return Err(header_err(line, format!("cannot read header line '{l}'"))),
        }
    }
    let format =
        format.ok_or_else(|| header_err(1, "no 'format' line in the PLY header".into()))?;
    let rest = &bytes[end.1..];
    let text = if format == Format::Ascii {
        std::str::from_utf8(rest).map_err(|_| {
            SceneError::new(file, crate::Location::None, "ASCII PLY body is not text")
        })?
    } else {
        ""
    };
    let mut body = Body {
        format,
        bytes: rest,
        pos: 0,
        tokens: text.split_ascii_whitespace(),
    };
    let mut mesh = Mesh {
        name: name.to_string(),
        ..Mesh::default()
    };
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    // The face each triangle came from, for messages.
    let mut face_of: Vec<usize> = Vec::new();
    for el in &elements {
        let min_size: usize = el
            .props
            .iter()
            .map(|p| p.list.map_or(p.ty.size(), |c| c.size()))
            .sum();
        if format != Format::Ascii && el.count.saturating_mul(min_size) > rest.len() {
            return Err(SceneError::at_element(
                file,
                format!("element '{}'", el.name),
                format!(
                    "{} entries do not fit in the {} bytes of the file body (truncated file?)",
                    el.count,
                    rest.len()
                ),
            ));
        }
        if el.name == "vertex" {
            mesh.positions.reserve(el.count.min(1 << 24));
        }
        // An element without properties holds no data, whatever its count says (found by
        // fuzzing: a count of 10^14 was a loop of 10^14 empty steps).
        if el.props.is_empty() {
            continue;
        }
        for k in 0..el.count {
            let trunc = || {
                SceneError::at_element(
                    file,
                    format!("{} {}", el.name, k + 1),
                    "unexpected end of data or a value that is not a number",
                )
            };
            let mut xyz = [0.0; 3];
            let mut nxyz = [f64::NAN; 3];
            let mut uv = [f64::NAN; 2];
            for p in &el.props {
                match p.list {
                    None => {
                        let v = body.next(p.ty).ok_or_else(trunc)?;
                        match (el.name.as_str(), p.name.as_str()) {
                            ("vertex", "x") => xyz[0] = v,
                            ("vertex", "y") => xyz[1] = v,
                            ("vertex", "z") => xyz[2] = v,
                            ("vertex", "nx") => nxyz[0] = v,
                            ("vertex", "ny") => nxyz[1] = v,
                            ("vertex", "nz") => nxyz[2] = v,
                            ("vertex", "u" | "s" | "texture_u" | "texture_s") => uv[0] = v,
                            ("vertex", "v" | "t" | "texture_v" | "texture_t") => uv[1] = v,
                            _ => {}
                        }
                    }
                    Some(ct) => {
                        let n = body.next(ct).ok_or_else(trunc)?;
                        if !(0.0..=MAX_FACE_VERTICES as f64).contains(&n) {
                            return Err(SceneError::at_element(
                                file,
                                format!("{} {}", el.name, k + 1),
                                format!("list length {n} is not in 0..={MAX_FACE_VERTICES}"),
                            ));
                        }
                        let mut idx = Vec::with_capacity(n as usize);
                        for _ in 0..n as usize {
                            idx.push(body.next(p.ty).ok_or_else(trunc)?);
                        }
                        if el.name == "face"
                            && (p.name == "vertex_indices" || p.name == "vertex_index")
                        {
                            if idx.len() < 3 {
                                continue;
                            }
                            if let Some(bad) = idx
                                .iter()
                                .find(|&&i| i < 0.0 || i >= u32::MAX as f64 || i.fract() != 0.0)
                            {
                                return Err(SceneError::at_element(
                                    file,
                                    format!("face {}", k + 1),
                                    format!("vertex index {bad} is not a valid index"),
                                ));
                            }
                            for j in 1..idx.len() - 1 {
                                face_of.push(k + 1);
                                mesh.triangles.push([
                                    idx[0] as u32,
                                    idx[j] as u32,
                                    idx[j + 1] as u32,
                                ]);
                            }
                        }
                    }
                }
            }
            if el.name == "vertex" {
                mesh.positions.push(DVec3::from_array(xyz));
                normals.push(DVec3::from_array(nxyz));
                uvs.push(glam::DVec2::from_array(uv));
            }
        }
    }
    let n = mesh.positions.len();
    if let Some((t, &i)) = mesh
        .triangles
        .iter()
        .enumerate()
        .find_map(|(t, tri)| tri.iter().find(|&&i| i as usize >= n).map(|i| (t, i)))
    {
        return Err(SceneError::at_element(
            file,
            format!("face {}", face_of[t]),
            format!("vertex index {i}: expected an index below the file's {n} vertices"),
        ));
    }
    if !normals.is_empty()
        && normals
            .iter()
            .all(|n| n.is_finite() && n.length_squared() > 0.0)
    {
        mesh.normals = Some(normals.into_iter().map(|n| n.normalize()).collect());
    }
    if !uvs.is_empty() && uvs.iter().all(|t| t.is_finite()) {
        mesh.uvs = Some(uvs);
    }
    Ok(mesh)
}

/// The end of the header text and the start of the body.
fn find_header_end(bytes: &[u8]) -> Option<(usize, usize)> {
    let key = b"end_header";
    let at = bytes
        .windows(key.len())
        .take(1 << 20)
        .position(|w| w == key)?;
    let mut body = at + key.len();
    if bytes.get(body) == Some(&b'\r') {
        body += 1;
    }
    if bytes.get(body) == Some(&b'\n') {
        body += 1;
    }
    Some((at, body))
}
