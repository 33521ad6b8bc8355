//! Writing a [`Film`]: PNG with the thesis's gamma (§4.3), linear EXR and PFM.

use std::io::Write;
use std::path::Path;

use crate::Film;

/// An output file format, chosen by the file's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// 8-bit PNG, tone mapped.
    Png,
    /// Linear float OpenEXR.
    Exr,
    /// Linear float portable float map.
    Pfm,
}

impl OutputFormat {
    /// The format for a path's extension (`.png`, `.exr`, `.pfm`), if known.
    #[must_use]
    pub fn from_path(path: &Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "png" => Some(Self::Png),
            "exr" => Some(Self::Exr),
            "pfm" => Some(Self::Pfm),
            _ => None,
        }
    }
}

/// How linear values become 8-bit display values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToneMap {
    /// Exposure in stops: values are multiplied by `2^exposure` first.
    pub exposure: f64,
    /// The display gamma γ of `I_c = I_l^(1/γ)` (thesis §4.3); 2.2 by default.
    pub gamma: f64,
    /// Use the exact sRGB transfer curve instead of the pure power law.
    pub srgb: bool,
}

impl Default for ToneMap {
    fn default() -> Self {
        Self {
            exposure: 0.0,
            gamma: 2.2,
            srgb: false,
        }
    }
}

impl ToneMap {
    /// The 8-bit display value of one linear channel value (clamped to `[0, 1]` after exposure).
    #[must_use]
    pub fn encode(&self, v: f32) -> u8 {
        let x = (f64::from(v) * self.exposure.exp2()).clamp(0.0, 1.0);
        let x = if x.is_nan() { 0.0 } else { x };
        let c = if self.srgb {
            if x <= 0.003_130_8 {
                12.92 * x
            } else {
                1.055 * x.powf(1.0 / 2.4) - 0.055
            }
        } else {
            x.powf(1.0 / self.gamma)
        };
        (c * 255.0 + 0.5).floor().clamp(0.0, 255.0) as u8
    }
}

/// Why an image could not be written.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The extension names no format bundletrace writes.
    #[error("{0}: unknown image format: expected a file ending in .png, .exr or .pfm")]
    UnknownFormat(String),
    /// The file system refused.
    #[error("{path}: cannot write: {message}")]
    Io {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Writes `film` to `path` in the format its extension names.
pub fn write_image(film: &Film, path: &Path, tone: &ToneMap) -> Result<(), WriteError> {
    let name = path.display().to_string();
    let io = |e: String| WriteError::Io {
        path: name.clone(),
        message: e,
    };
    match OutputFormat::from_path(path) {
        Some(OutputFormat::Png) => {
            let mut bytes = Vec::with_capacity(film.pixels.len() * 3);
            for p in &film.pixels {
                bytes.extend(p.iter().map(|&v| tone.encode(v)));
            }
            image::save_buffer(
                path,
                &bytes,
                film.width,
                film.height,
                image::ExtendedColorType::Rgb8,
            )
            .map_err(|e| io(e.to_string()))
        }
        Some(OutputFormat::Exr) => {
            let w = film.width as usize;
            exr::prelude::write_rgb_file(path, w, film.height as usize, |x, y| {
                let p = film.pixels[y * w + x];
                (p[0], p[1], p[2])
            })
            .map_err(|e| io(e.to_string()))
        }
        Some(OutputFormat::Pfm) => write_pfm(film, path).map_err(|e| io(e.to_string())),
        None => Err(WriteError::UnknownFormat(name)),
    }
}

/// PFM stores rows bottom to top, little-endian when the scale is negative.
fn write_pfm(film: &Film, path: &Path) -> std::io::Result<()> {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    write!(out, "PF\n{} {}\n-1.0\n", film.width, film.height)?;
    let w = film.width as usize;
    for y in (0..film.height as usize).rev() {
        for p in &film.pixels[y * w..(y + 1) * w] {
            for c in p {
                out.write_all(&c.to_le_bytes())?;
            }
        }
    }
    out.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_curve_follows_the_thesis_formula() {
        let t = ToneMap::default();
        assert_eq!(t.encode(0.0), 0);
        assert_eq!(t.encode(1.0), 255);
        assert_eq!(t.encode(2.0), 255);
        // 0.5^(1/2.2) = 0.7297 → 186.
        assert_eq!(t.encode(0.5), 186);
        let e = ToneMap { exposure: 1.0, ..t };
        assert_eq!(e.encode(0.25), 186);
        let s = ToneMap { srgb: true, ..t };
        // sRGB(0.5) = 0.7354 → 188.
        assert_eq!(s.encode(0.5), 188);
    }

    #[test]
    fn pfm_round_trips_rows_bottom_to_top() {
        let mut f = Film::new(2, 2);
        f.set(0, 0, [1.0, 2.0, 3.0]);
        let dir = std::env::temp_dir().join(format!("bt-pfm-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("x.pfm");
        write_image(&f, &p, &ToneMap::default()).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        let header = b"PF\n2 2\n-1.0\n";
        assert_eq!(&bytes[..header.len()], header);
        // The top-left pixel is the first pixel of the last stored row.
        let off = header.len() + 2 * 3 * 4;
        let v = f32::from_le_bytes(bytes[off..off + 4].try_into().unwrap());
        assert_eq!(v, 1.0);
        std::fs::remove_dir_all(dir).ok();
    }
}
