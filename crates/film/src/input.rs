//! Reading images back (for `bundletrace compare`): PFM and OpenEXR as linear values, PNG as
//! its stored 8-bit values divided by 255 (display values: a PNG says nothing reliable about
//! the curve that encoded it, so two PNGs are compared as they are shown).

use std::path::Path;

use crate::{Film, OutputFormat};

/// Why an image could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    /// The extension is not one of ours.
    #[error("{0}: unknown image format: expected a file ending in .png, .exr or .pfm")]
    Format(String),
    /// The file could not be read or decoded.
    #[error("{path}: {message}")]
    Decode {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// The most pixels an image read for comparison may have (16384², 3 GiB as f32 RGB).
pub const MAX_PIXELS: u64 = 1 << 28;

/// Reads `path` as a film.
///
/// # Errors
/// An unknown extension, an unreadable or malformed file, or an image over [`MAX_PIXELS`].
pub fn read_image(path: &Path) -> Result<Film, ReadError> {
    let name = path.display().to_string();
    let bad = |m: String| ReadError::Decode {
        path: name.clone(),
        message: m,
    };
    match OutputFormat::from_path(path) {
        None => Err(ReadError::Format(name.clone())),
        Some(OutputFormat::Pfm) => {
            let bytes = std::fs::read(path).map_err(|e| bad(format!("cannot read: {e}")))?;
            read_pfm(&bytes).map_err(bad)
        }
        Some(OutputFormat::Png) => {
            let img = image::open(path).map_err(|e| bad(format!("not a readable PNG: {e}")))?;
            let rgb = img.to_rgb8();
            let (w, h) = rgb.dimensions();
            check_size(u64::from(w), u64::from(h)).map_err(bad)?;
            let mut f = Film::new(w, h);
            for (x, y, p) in rgb.enumerate_pixels() {
                f.set(x, y, p.0.map(|c| f32::from(c) / 255.0));
            }
            Ok(f)
        }
        Some(OutputFormat::Exr) => {
            // The header's size is checked before the pixels are allocated: a file claiming
            // a huge image fails with a message, not by exhausting memory.
            let image = exr::prelude::read_first_rgba_layer_from_file(
                path,
                |size, _| {
                    let (w, h) = (size.0, size.1);
                    match check_size(w as u64, h as u64) {
                        Ok(()) => (w, h, vec![[0f32; 3]; w * h]),
                        Err(_) => (w, h, Vec::new()),
                    }
                },
                |(w, _, px): &mut (usize, usize, Vec<[f32; 3]>),
                 pos,
                 (r, g, b, _a): (f32, f32, f32, f32)| {
                    if let Some(p) = px.get_mut(pos.1 * *w + pos.0) {
                        *p = [r, g, b];
                    }
                },
            )
            .map_err(|e| bad(format!("not a readable OpenEXR file: {e}")))?;
            let (w, h, px) = image.layer_data.channel_data.pixels;
            check_size(w as u64, h as u64).map_err(bad)?;
            Ok(Film {
                width: w as u32,
                height: h as u32,
                pixels: px,
            })
        }
    }
}

fn check_size(w: u64, h: u64) -> Result<(), String> {
    if w == 0 || h == 0 || w.checked_mul(h).is_none_or(|n| n > MAX_PIXELS) {
        return Err(format!(
            "image of {w}×{h} pixels: expected 1 to {MAX_PIXELS} pixels"
        ));
    }
    Ok(())
}

/// Parses a colour PFM (`PF`, width height, scale; rows bottom to top).
fn read_pfm(bytes: &[u8]) -> Result<Film, String> {
    let mut fields = Vec::new();
    let mut pos = 0;
    while fields.len() < 4 {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err("truncated PFM header: expected PF, width, height and scale".into());
        }
        fields.push(String::from_utf8_lossy(&bytes[start..pos]).into_owned());
    }
    pos += 1; // the single whitespace byte after the scale
    if fields[0] != "PF" {
        return Err(format!(
            "PFM header starts with '{}': expected 'PF' (colour)",
            fields[0]
        ));
    }
    let num = |s: &str, what: &str| -> Result<u64, String> {
        s.parse()
            .map_err(|_| format!("PFM {what} '{s}': expected a whole number"))
    };
    let (w, h) = (num(&fields[1], "width")?, num(&fields[2], "height")?);
    check_size(w, h)?;
    let scale: f64 = fields[3]
        .parse()
        .map_err(|_| format!("PFM scale '{}': expected a number", fields[3]))?;
    let need = (w * h * 12) as usize;
    let data = bytes.get(pos..pos + need).ok_or_else(|| {
        format!(
            "PFM data holds {} bytes: expected {need} for {w}×{h} pixels",
            bytes.len().saturating_sub(pos)
        )
    })?;
    let mut f = Film::new(w as u32, h as u32);
    for (i, c) in data.chunks_exact(4).enumerate() {
        let b: [u8; 4] = c.try_into().expect("chunks of 4");
        let v = if scale < 0.0 {
            f32::from_le_bytes(b)
        } else {
            f32::from_be_bytes(b)
        };
        let (p, ch) = (i / 3, i % 3);
        let (x, row) = (p as u64 % w, p as u64 / w);
        let y = h - 1 - row;
        f.pixels[(y * w + x) as usize][ch] = v;
    }
    Ok(f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_images_read_back() {
        let dir = std::env::temp_dir().join(format!("bt-read-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut f = Film::new(3, 2);
        f.set(0, 0, [0.25, 0.5, 2.0]);
        f.set(2, 1, [1.0, 0.0, 0.125]);
        for ext in ["pfm", "exr"] {
            let p = dir.join(format!("x.{ext}"));
            crate::write_image(&f, &p, &crate::ToneMap::default()).unwrap();
            assert_eq!(read_image(&p).unwrap(), f, "{ext}");
        }
        let p = dir.join("x.png");
        crate::write_image(&f, &p, &crate::ToneMap::default()).unwrap();
        let g = read_image(&p).unwrap();
        assert_eq!(g.get(2, 1), [1.0, 0.0, 99.0 / 255.0]); // 0.125^(1/2.2) = 0.3886 → 99
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn broken_pfm_says_what_was_expected() {
        assert!(read_pfm(b"P5\n1 1\n-1\n")
            .unwrap_err()
            .contains("expected 'PF'"));
        assert!(read_pfm(b"PF\n2 2\n-1\n\0\0\0\0")
            .unwrap_err()
            .contains("expected 48"));
        assert!(read_pfm(b"PF\n0 2\n-1\n")
            .unwrap_err()
            .contains("expected 1 to"));
        assert!(read_pfm(b"PF\n2").unwrap_err().contains("truncated"));
    }
}
