//! Mitsuba's `serialized` meshes: the format its documentation specifies (`serialized` shape
//! plugin): little endian; a `u16` identifier `0x041C` and a `u16` version (3 or 4), then a
//! zlib stream holding a `u32` flag word, (version 4) a null-terminated name, `u64` vertex and
//! triangle counts, the positions, the normals (flag `0x0001`), texture coordinates (`0x0002`)
//! and vertex colours (`0x0008`) in single (`0x1000`) or double (`0x2000`) precision, and `u32`
//! triangle indices. Several meshes are concatenated, each with its own header; the file ends
//! with each mesh's byte offset (`u64`, or `u32` in version 3) and a `u32` count. `0x0010` asks
//! for face normals.

use std::io::Read;
use std::path::Path;

use glam::DVec3;

use crate::{Mesh, SceneError};

const HEADER: u16 = 0x041C;

/// Mesh number `index` of the serialized file `bytes` (read from `file`), named `name`; the
/// flag asking for face normals comes back with it.
pub fn parse_serialized(
    bytes: &[u8],
    file: &Path,
    name: &str,
    index: usize,
) -> Result<(Mesh, bool), SceneError> {
    let err = |msg: String| SceneError::new(file, crate::Location::None, msg);
    let u16_at = |o: usize| {
        bytes
            .get(o..o + 2)
            .map(|b| u16::from_le_bytes([b[0], b[1]]))
    };
    let (Some(format), Some(version)) = (u16_at(0), u16_at(2)) else {
        return Err(err("too short for a serialized mesh header".into()));
    };
    if format != HEADER {
        return Err(err(format!(
            "file format identifier {format:#06x}: expected 0x041c (a Mitsuba serialized mesh)"
        )));
    }
    if version != 3 && version != 4 {
        return Err(err(format!(
            "serialized version {version}: expected 3 or 4"
        )));
    }
    let start = if index == 0 {
        0
    } else {
        let n = bytes.len();
        let count = bytes
            .get(n.saturating_sub(4)..)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
            .unwrap_or(0);
        if index >= count {
            return Err(err(format!(
                "shape_index {index}: the file holds {count} mesh(es)"
            )));
        }
        let width: usize = if version == 4 { 8 } else { 4 };
        let Some(at) = width
            .checked_mul(count - index)
            .and_then(|w| n.checked_sub(4 + w))
        else {
            return Err(err(format!(
                "{count} meshes: the file is too short for their offsets"
            )));
        };
        let raw = &bytes[at..at + width];
        let offset = if version == 4 {
            u64::from_le_bytes(raw.try_into().unwrap_or([0; 8])) as usize
        } else {
            u32::from_le_bytes(raw.try_into().unwrap_or([0; 4])) as usize
        };
        if offset.saturating_add(4) > bytes.len() || u16_at(offset) != Some(HEADER) {
            return Err(err(format!(
                "mesh {index} at byte {offset}: no serialized header there"
            )));
        }
        offset
    };
    let mut z = flate2::read::ZlibDecoder::new(&bytes[start + 4..]);
    // Read as the data arrives (a count in a broken file cannot make it allocate more than
    // the file decompresses to).
    let mut read = |n: usize, what: &str| -> Result<Vec<u8>, SceneError> {
        let mut buf = Vec::new();
        (&mut z)
            .take(n as u64)
            .read_to_end(&mut buf)
            .map_err(|e| err(format!("mesh {index}: {what}: {e}")))?;
        if buf.len() < n {
            return Err(err(format!(
                "mesh {index}: {what}: the file ends after {} of {n} bytes",
                buf.len()
            )));
        }
        Ok(buf)
    };
    let flags = u32::from_le_bytes(read(4, "flags")?.try_into().unwrap_or([0; 4]));
    if version == 4 {
        // The shape's name, null-terminated.
        for _ in 0..1 << 16 {
            if read(1, "name")?[0] == 0 {
                break;
            }
        }
    }
    let counts = read(16, "counts")?;
    let vertices = u64::from_le_bytes(counts[..8].try_into().unwrap_or([0; 8]));
    let faces = u64::from_le_bytes(counts[8..].try_into().unwrap_or([0; 8]));
    // More than 2^32 vertices would need u64 indices; no mesh here is near that.
    if vertices > u64::from(u32::MAX) || faces > 1 << 32 {
        return Err(err(format!(
            "mesh {index}: {vertices} vertices and {faces} triangles: too large"
        )));
    }
    let (v, f) = (vertices as usize, faces as usize);
    let double = flags & 0x2000 != 0;
    let width = if double { 8 } else { 4 };
    let mut floats = |k: usize, what: &str| -> Result<Vec<f64>, SceneError> {
        let raw = read(v.saturating_mul(k * width), what)?;
        Ok(raw
            .chunks_exact(width)
            .map(|c| {
                if double {
                    f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))
                } else {
                    f64::from(f32::from_le_bytes(c.try_into().unwrap_or([0; 4])))
                }
            })
            .collect())
    };
    let to_points = |a: Vec<f64>| -> Vec<DVec3> {
        a.chunks_exact(3)
            .map(|c| DVec3::new(c[0], c[1], c[2]))
            .collect()
    };
    let positions = to_points(floats(3, "positions")?);
    let normals = if flags & 0x0001 != 0 {
        Some(to_points(floats(3, "normals")?))
    } else {
        None
    };
    if flags & 0x0002 != 0 {
        floats(2, "texture coordinates")?;
    }
    if flags & 0x0008 != 0 {
        floats(3, "vertex colours")?;
    }
    let raw = read(f.saturating_mul(12), "triangles")?;
    let triangles: Vec<[u32; 3]> = raw
        .chunks_exact(12)
        .map(|c| {
            let i = |k: usize| u32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
            [i(0), i(4), i(8)]
        })
        .collect();
    if let Some(bad) = triangles.iter().flatten().find(|&&i| i as usize >= v) {
        return Err(err(format!(
            "mesh {index}: vertex index {bad}, but there are {v} vertices"
        )));
    }
    Ok((
        Mesh {
            name: name.into(),
            positions,
            normals,
            triangles,
            material: 0,
            emission: None,
            uvs: None,
        },
        flags & 0x0010 != 0,
    ))
}

#[cfg(test)]
mod tests {
    use std::io::Write;

    use super::*;

    /// One mesh record as the format describes it.
    fn record(version: u16, flags: u32, positions: &[[f64; 3]], tris: &[[u32; 3]]) -> Vec<u8> {
        let mut body = Vec::new();
        body.extend(flags.to_le_bytes());
        if version == 4 {
            body.extend(b"shape\0");
        }
        body.extend((positions.len() as u64).to_le_bytes());
        body.extend((tris.len() as u64).to_le_bytes());
        for p in positions.iter().flatten() {
            if flags & 0x2000 != 0 {
                body.extend(p.to_le_bytes());
            } else {
                body.extend((*p as f32).to_le_bytes());
            }
        }
        if flags & 0x0002 != 0 {
            for _ in 0..positions.len() * 2 {
                if flags & 0x2000 != 0 {
                    body.extend(0.5f64.to_le_bytes());
                } else {
                    body.extend(0.5f32.to_le_bytes());
                }
            }
        }
        for i in tris.iter().flatten() {
            body.extend(i.to_le_bytes());
        }
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&body).unwrap();
        let mut out = Vec::new();
        out.extend(HEADER.to_le_bytes());
        out.extend(version.to_le_bytes());
        out.extend(z.finish().unwrap());
        out
    }

    #[test]
    fn meshes_are_read_by_index_in_both_versions_and_precisions() {
        let tri = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let quad = [
            [0.0, 0.0, 1.0],
            [2.0, 0.0, 1.0],
            [2.0, 2.0, 1.0],
            [0.0, 2.0, 1.0],
        ];
        for version in [3u16, 4] {
            let a = record(version, 0x1000, &tri, &[[0, 1, 2]]);
            let b = record(
                version,
                0x2000 | 0x0002 | 0x0010,
                &quad,
                &[[0, 1, 2], [0, 2, 3]],
            );
            let mut file = a.clone();
            file.extend(&b);
            if version == 4 {
                file.extend(0u64.to_le_bytes());
                file.extend((a.len() as u64).to_le_bytes());
            } else {
                file.extend(0u32.to_le_bytes());
                file.extend((a.len() as u32).to_le_bytes());
            }
            file.extend(2u32.to_le_bytes());
            let p = Path::new("m.serialized");
            let (m0, flat0) = parse_serialized(&file, p, "m", 0).unwrap();
            assert_eq!(m0.positions[1], DVec3::X);
            assert_eq!(m0.triangles, vec![[0, 1, 2]]);
            assert!(!flat0);
            let (m1, flat1) = parse_serialized(&file, p, "m", 1).unwrap();
            assert_eq!(m1.positions[2], DVec3::new(2.0, 2.0, 1.0));
            assert_eq!(m1.triangles.len(), 2);
            assert!(flat1);
            let e = parse_serialized(&file, p, "m", 2).unwrap_err().to_string();
            assert!(e.contains("holds 2 mesh"), "{e}");
        }
        let e = parse_serialized(b"PLY!", Path::new("x"), "x", 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected 0x041c"), "{e}");
        let mut bad = record(4, 0x1000, &tri, &[[0, 1, 7]]);
        bad.extend(0u64.to_le_bytes());
        bad.extend(1u32.to_le_bytes());
        let e = parse_serialized(&bad, Path::new("x"), "x", 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("vertex index 7"), "{e}");
        // Cut short: an error, not a panic.
        let e = parse_serialized(&bad[..20], Path::new("x"), "x", 0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("mesh 0"), "{e}");
    }
}
