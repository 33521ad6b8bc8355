//! # bundletrace-film: the image, and how it leaves the renderer
//!
//! Thesis §4.3: the renderer computes linear light intensities on the sensor plane (an
//! "intermediate image"); a display needs colour values, `I_c = I_l^(1/γ)` with γ = 2.2.
//! [`Film`] holds the linear image (f32 RGB); [`output`] writes it as
//!
//! * PNG: 8-bit, exposure `2^e`, then the thesis's gamma curve (or the exact sRGB curve);
//! * OpenEXR: linear 32-bit float RGB, for comparisons and compositing;
//! * PFM: linear 32-bit float RGB, the simplest format other tools read.
//!
//! [`input`] reads them back and [`compare`] measures one against another.

#![warn(missing_docs)]

pub mod compare;
pub mod input;
pub mod output;

pub use input::{read_image, ReadError};
pub use output::{write_image, OutputFormat, ToneMap, WriteError};

/// A window of an image: the pixels `x..x + width` of rows `y..y + height` (a render region,
/// for splitting one image over several processes or machines).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Crop {
    /// First column.
    pub x: u32,
    /// First row.
    pub y: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl Crop {
    /// The whole `width × height` image.
    #[must_use]
    pub fn full(width: u32, height: u32) -> Self {
        Self {
            x: 0,
            y: 0,
            width,
            height,
        }
    }

    /// Whether pixel `(x, y)` lies in the window.
    #[must_use]
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x >= self.x && y >= self.y && x - self.x < self.width && y - self.y < self.height
    }

    /// Checks that the window is not empty and lies in a `width × height` image.
    ///
    /// # Errors
    /// What is wrong, for a message: an empty window, or one reaching outside the image.
    pub fn check(&self, width: u32, height: u32) -> Result<(), String> {
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "crop {},{},{},{}: expected a width and height of at least 1 pixel",
                self.x, self.y, self.width, self.height
            ));
        }
        let fits = |o: u32, n: u32, size: u32| o.checked_add(n).is_some_and(|e| e <= size);
        if !fits(self.x, self.width, width) || !fits(self.y, self.height, height) {
            return Err(format!(
                "crop {},{},{},{}: reaches outside the {width}×{height} image (expected X + W ≤ {width} and Y + H ≤ {height})",
                self.x, self.y, self.width, self.height
            ));
        }
        Ok(())
    }
}

/// A linear RGB image, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Pixels in row-major order, linear radiance per channel.
    pub pixels: Vec<[f32; 3]>,
}

impl Film {
    /// A black film of `width × height` pixels.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            pixels: vec![[0.0; 3]; width as usize * height as usize],
        }
    }

    /// The pixel at column `x`, row `y`.
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Sets the pixel at column `x`, row `y`.
    pub fn set(&mut self, x: u32, y: u32, v: [f32; 3]) {
        let w = self.width as usize;
        self.pixels[y as usize * w + x as usize] = v;
    }

    /// The mean of every channel over the image.
    #[must_use]
    pub fn mean(&self) -> [f64; 3] {
        let mut s = [0.0f64; 3];
        for p in &self.pixels {
            for k in 0..3 {
                s[k] += f64::from(p[k]);
            }
        }
        let n = self.pixels.len().max(1) as f64;
        s.map(|v| v / n)
    }
}
