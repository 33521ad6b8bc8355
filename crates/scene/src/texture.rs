//! Textures: images and checkerboards over a surface's UV coordinates (issue 17; thesis §3
//! shades with constant reflectances, textures are ours).
//!
//! A [`Texture`] is a grid of texels in `[0, 1)²` of UV space, as Mitsuba 3's `bitmap` defines
//! it: texel `(i, j)` of a `W × H` image covers `u ∈ [i/W, (i+1)/W)`, `v ∈ [j/H, (j+1)/H)`,
//! with row `j = 0` the **top** row of the image file (Mitsuba's convention; the OBJ loader
//! turns `vt` upside down, as Mitsuba's does). Outside `[0, 1)` the grid repeats, mirrors or
//! clamps ([`Wrap`], per axis as glTF samplers have it). A point value is the texel
//! (`nearest`) or the bilinear interpolation of the four nearest texel centres (`bilinear`,
//! Mitsuba's default): [`Texture::eval`], what the reference path tracer reads per hit.
//!
//! The bundle integrator integrates a texture over a piece's footprint instead
//! (`bundletrace-core`, `texturing`): it needs sums over blocks of texels in O(1), which a
//! summed-area table gives ([`Texture::block_sum`], any wrap mode, any block size).
//!
//! | parameter | as in Mitsuba 3 |
//! |---|---|
//! | `filter` | `filter_type`: `bilinear` (default) or `nearest` |
//! | `wrap` | `wrap_mode`: `repeat` (default), `mirror`, `clamp` |
//! | `transform` | `to_uv`: an affine map applied to the surface's UV before lookup |
//! | `scale` | a factor on every texel (glTF's `baseColorFactor`; 1 otherwise) |
//! | image decoding | 8- and 16-bit PNG and JPEG are sRGB-encoded unless `raw`; OpenEXR is linear |
//!
//! A `checkerboard` (Mitsuba's: `color0` where `u mod 1` and `v mod 1` are on the same side
//! of ½, `color1` elsewhere) is the 2 × 2 nearest-filtered repeating image it equals.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use glam::DVec2;

use crate::Rgb;

/// How a texture is read between texel centres (Mitsuba's `filter_type`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Filter {
    /// The texel the point lies in.
    Nearest,
    /// Bilinear interpolation of the four nearest texel centres.
    Bilinear,
}

/// What a texture is outside `[0, 1)` along one axis (Mitsuba's `wrap_mode`, glTF's
/// `wrapS`/`wrapT`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Wrap {
    /// Periodic, period 1.
    Repeat,
    /// Periodic with period 2, every other period mirrored.
    Mirror,
    /// The edge texels extend outwards.
    Clamp,
}

impl Wrap {
    /// The texel index in `0..n` that global texel index `i` reads.
    #[must_use]
    pub fn index(self, i: i64, n: u32) -> u32 {
        let n = i64::from(n);
        let k = match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Mirror => {
                let m = i.rem_euclid(2 * n);
                if m < n {
                    m
                } else {
                    2 * n - 1 - m
                }
            }
            Wrap::Clamp => i.clamp(0, n - 1),
        };
        k as u32
    }

    /// Global texel range `[a, b)` as ranges of texel indices in `0..n`, each with the number
    /// of times it is read: at most four entries (a partial period, whole periods, a partial
    /// period; mirroring splits a period in two).
    fn ranges(self, a: i64, b: i64, n: u32) -> Vec<(u32, u32, i64)> {
        let mut out: Vec<(u32, u32, i64)> = Vec::new();
        if b <= a {
            return out;
        }
        let ni = i64::from(n);
        match self {
            Wrap::Clamp => {
                let lo = a.max(0);
                let hi = b.min(ni);
                if a < 0 {
                    out.push((0, 1, (b.min(0) - a).max(0)));
                }
                if hi > lo {
                    out.push((lo as u32, hi as u32, 1));
                }
                if b > ni {
                    out.push((n - 1, n, b - a.max(ni)));
                }
            }
            Wrap::Repeat | Wrap::Mirror => {
                let period = if self == Wrap::Repeat { ni } else { 2 * ni };
                let (pa, pb) = (a.div_euclid(period), (b - 1).div_euclid(period));
                let mut push_local = |lo: i64, hi: i64, times: i64| {
                    // `[lo, hi)` within one period.
                    if hi <= lo || times == 0 {
                        return;
                    }
                    if self == Wrap::Repeat {
                        out.push((lo as u32, hi as u32, times));
                    } else {
                        if lo < ni {
                            out.push((lo as u32, hi.min(ni) as u32, times));
                        }
                        if hi > ni {
                            let (l, h) = (lo.max(ni), hi);
                            out.push(((2 * ni - h) as u32, (2 * ni - l) as u32, times));
                        }
                    }
                };
                if pa == pb {
                    push_local(a - pa * period, b - pa * period, 1);
                } else {
                    push_local(a - pa * period, period, 1);
                    push_local(0, period, pb - pa - 1);
                    push_local(0, b - pb * period, 1);
                }
            }
        }
        out
    }
}

/// A decoded image: linear RGB texels, row 0 at the top.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub struct Image {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Linear RGB, row by row from the top.
    pub texels: Vec<[f32; 3]>,
    /// The summed-area table, `(width + 1) × (height + 1)`, built on first use.
    #[serde(skip)]
    sat: OnceLock<Vec<[f64; 3]>>,
}

impl PartialEq for Image {
    fn eq(&self, o: &Self) -> bool {
        self.width == o.width && self.height == o.height && self.texels == o.texels
    }
}

impl Clone for Image {
    fn clone(&self) -> Self {
        Image::new(self.width, self.height, self.texels.clone())
    }
}

/// The largest image side accepted (a 16k texture is larger than any asset needs).
pub const MAX_SIDE: u32 = 16_384;

impl Image {
    /// An image from its texels (row by row from the top); `texels.len()` must be
    /// `width × height`, both positive.
    #[must_use]
    pub fn new(width: u32, height: u32, texels: Vec<[f32; 3]>) -> Self {
        assert!(width > 0 && height > 0 && texels.len() == (width * height) as usize);
        Image {
            width,
            height,
            texels,
            sat: OnceLock::new(),
        }
    }

    /// Reads a PNG, JPEG or OpenEXR file. 8- and 16-bit images are sRGB-decoded unless
    /// `raw` (Mitsuba's `raw`); EXR is linear. Grey images give equal channels, alpha is
    /// ignored. The error says what is wrong with the file.
    pub fn load(path: &Path, raw: bool) -> Result<Image, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        if ext == "exr" {
            return Self::load_exr(path);
        }
        let bytes = std::fs::read(path).map_err(|e| format!("cannot open: {e}"))?;
        Self::from_bytes(&bytes, raw)
    }

    /// Decodes a PNG or JPEG image held in memory (glTF's embedded images), sRGB-decoded unless
    /// `raw`.
    pub fn from_bytes(bytes: &[u8], raw: bool) -> Result<Image, String> {
        let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| format!("cannot read: {e}"))?;
        let (w, h) = reader
            .into_dimensions()
            .map_err(|e| format!("not a readable PNG or JPEG image: {e}"))?;
        check_size(w, h)?;
        let img = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| format!("cannot read: {e}"))?
            .decode()
            .map_err(|e| format!("not a readable PNG or JPEG image: {e}"))?;
        let rgb = img.to_rgb32f();
        let decode = |c: f32| {
            if raw {
                c
            } else {
                srgb_to_linear(c)
            }
        };
        let texels = rgb.pixels().map(|p| p.0.map(decode)).collect();
        Ok(Image::new(w, h, texels))
    }

    fn load_exr(path: &Path) -> Result<Image, String> {
        let film = film::input::read_image(path).map_err(|e| e.to_string())?;
        check_size(film.width, film.height)?;
        if film.pixels.iter().flatten().any(|c| !c.is_finite()) {
            return Err("texels must be finite numbers".into());
        }
        Ok(Image::new(film.width, film.height, film.pixels))
    }

    /// Texel `(x, y)` (in range).
    #[must_use]
    pub fn texel(&self, x: u32, y: u32) -> Rgb {
        let t = self.texels[(y * self.width + x) as usize];
        Rgb::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]))
    }

    fn sat(&self) -> &[[f64; 3]] {
        self.sat.get_or_init(|| {
            let (w, h) = (self.width as usize, self.height as usize);
            let mut s = vec![[0.0f64; 3]; (w + 1) * (h + 1)];
            for y in 0..h {
                let mut row = [0.0f64; 3];
                for x in 0..w {
                    let t = self.texels[y * w + x];
                    for c in 0..3 {
                        row[c] += f64::from(t[c]);
                        s[(y + 1) * (w + 1) + x + 1][c] = s[y * (w + 1) + x + 1][c] + row[c];
                    }
                }
            }
            s
        })
    }

    /// The sum of texels `[x0, x1) × [y0, y1)` (in range).
    fn rect_sum(&self, x0: u32, x1: u32, y0: u32, y1: u32) -> Rgb {
        let s = self.sat();
        let w = self.width as usize + 1;
        let at = |x: u32, y: u32| {
            let v = s[y as usize * w + x as usize];
            Rgb::new(v[0], v[1], v[2])
        };
        at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0)
    }
}

fn check_size(w: u32, h: u32) -> Result<(), String> {
    if w == 0 || h == 0 || w > MAX_SIDE || h > MAX_SIDE {
        Err(format!(
            "image is {w} × {h} texels: expected 1 to {MAX_SIDE} on each side"
        ))
    } else {
        Ok(())
    }
}

/// The sRGB transfer function, inverted (IEC 61966-2-1), as Mitsuba decodes 8-bit images.
#[must_use]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.040_45 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// An affine map of UV coordinates, `(u, v) ↦ (a·(u, v, 1), b·(u, v, 1))` (Mitsuba's
/// `to_uv`, glTF's `KHR_texture_transform`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UvTransform(pub [[f64; 3]; 2]);

impl UvTransform {
    /// The identity.
    pub const IDENTITY: UvTransform = UvTransform([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);

    /// Applies the map.
    #[must_use]
    pub fn apply(&self, uv: DVec2) -> DVec2 {
        let [a, b] = self.0;
        DVec2::new(
            a[0] * uv.x + a[1] * uv.y + a[2],
            b[0] * uv.x + b[1] * uv.y + b[2],
        )
    }

    /// `self` after `first`.
    #[must_use]
    pub fn after(&self, first: &UvTransform) -> UvTransform {
        let [a, b] = self.0;
        let [c, d] = first.0;
        let row = |r: [f64; 3]| {
            [
                r[0] * c[0] + r[1] * d[0],
                r[0] * c[1] + r[1] * d[1],
                r[0] * c[2] + r[1] * d[2] + r[2],
            ]
        };
        UvTransform([row(a), row(b)])
    }
}

/// A texture: an image (or a checkerboard's 2 × 2 image), how it is read, and the map from the
/// surface's UV to its own.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Texture {
    /// A name for messages (the file, or `checkerboard`).
    pub name: String,
    /// The texels.
    pub image: Arc<Image>,
    /// Nearest or bilinear.
    pub filter: Filter,
    /// Wrap modes along `u` and `v`.
    pub wrap: [Wrap; 2],
    /// Surface UV to texture UV.
    pub transform: UvTransform,
    /// A factor on every texel.
    pub scale: Rgb,
}

impl Texture {
    /// An image texture read with `filter`, repeating, untransformed.
    #[must_use]
    pub fn image(name: &str, image: Image, filter: Filter) -> Texture {
        Texture {
            name: name.to_string(),
            image: Arc::new(image),
            filter,
            wrap: [Wrap::Repeat; 2],
            transform: UvTransform::IDENTITY,
            scale: Rgb::ONE,
        }
    }

    /// Mitsuba's `checkerboard`: `color0` where `u mod 1 < ½` and `v mod 1 < ½` agree,
    /// `color1` elsewhere.
    #[must_use]
    pub fn checkerboard(color0: Rgb, color1: Rgb) -> Texture {
        let t = |c: Rgb| [c.x as f32, c.y as f32, c.z as f32];
        let image = Image::new(2, 2, vec![t(color0), t(color1), t(color1), t(color0)]);
        Texture::image("checkerboard", image, Filter::Nearest)
    }

    /// Image width and height in texels.
    #[must_use]
    pub fn size(&self) -> (u32, u32) {
        (self.image.width, self.image.height)
    }

    /// The texel at global texel indices `(x, y)` (wrapped), times the scale.
    #[must_use]
    pub fn texel(&self, x: i64, y: i64) -> Rgb {
        let (w, h) = self.size();
        self.image
            .texel(self.wrap[0].index(x, w), self.wrap[1].index(y, h))
            * self.scale
    }

    /// The sum of the texels of global block `[x0, x1) × [y0, y1)` (wrapped), times the scale.
    #[must_use]
    pub fn block_sum(&self, x0: i64, x1: i64, y0: i64, y1: i64) -> Rgb {
        let (w, h) = self.size();
        let mut sum = Rgb::ZERO;
        for (a, b, nx) in self.wrap[0].ranges(x0, x1, w) {
            for (c, d, ny) in self.wrap[1].ranges(y0, y1, h) {
                sum += self.image.rect_sum(a, b, c, d) * ((nx * ny) as f64);
            }
        }
        sum * self.scale
    }

    /// The integral of the texture as it is read ([`Texture::at_texel_coords`]) over the
    /// block `[x0, x1) × [y0, y1)` of texel coordinates (integers, `x0 < x1`, `y0 < y1`):
    /// the texel sum for `nearest`; for `bilinear`, the sum of the texels weighted by the
    /// integral of their tent functions over the block — 1 inside, 7/8 on the block's border
    /// rows and columns and 1/8 on those just outside (in each axis; the weights multiply).
    #[must_use]
    pub fn block_integral(&self, x0: i64, x1: i64, y0: i64, y1: i64) -> Rgb {
        let sum = self.block_sum(x0, x1, y0, y1);
        if self.filter == Filter::Nearest {
            return sum;
        }
        // Corrections along x: +1/8 just outside, −1/8 on the border columns.
        let cols = [(x0 - 1, 1.0), (x0, -1.0), (x1 - 1, -1.0), (x1, 1.0)];
        let rows = [(y0 - 1, 1.0), (y0, -1.0), (y1 - 1, -1.0), (y1, 1.0)];
        let mut c = Rgb::ZERO;
        for &(x, sx) in &cols {
            c += self.block_sum(x, x + 1, y0, y1) * (sx / 8.0);
        }
        for &(y, sy) in &rows {
            c += self.block_sum(x0, x1, y, y + 1) * (sy / 8.0);
        }
        for &(x, sx) in &cols {
            for &(y, sy) in &rows {
                c += self.texel(x, y) * (sx * sy / 64.0);
            }
        }
        sum + c
    }

    /// The value at continuous texel coordinates `p` (texel `(i, j)` spans `[i, i+1) × [j,
    /// j+1)`): the texel there, or the bilinear interpolation of the nearest centres.
    #[must_use]
    pub fn at_texel_coords(&self, p: DVec2) -> Rgb {
        match self.filter {
            Filter::Nearest => self.texel(p.x.floor() as i64, p.y.floor() as i64),
            Filter::Bilinear => {
                let q = p - DVec2::splat(0.5);
                let (x0, y0) = (q.x.floor(), q.y.floor());
                let (fx, fy) = (q.x - x0, q.y - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                self.texel(x0, y0) * ((1.0 - fx) * (1.0 - fy))
                    + self.texel(x0 + 1, y0) * (fx * (1.0 - fy))
                    + self.texel(x0, y0 + 1) * ((1.0 - fx) * fy)
                    + self.texel(x0 + 1, y0 + 1) * (fx * fy)
            }
        }
    }

    /// Continuous texel coordinates of surface coordinates `uv`.
    #[must_use]
    pub fn texel_coords(&self, uv: DVec2) -> DVec2 {
        let (w, h) = self.size();
        let t = self.transform.apply(uv);
        DVec2::new(t.x * f64::from(w), t.y * f64::from(h))
    }

    /// The value at surface coordinates `uv` (the reference tracer's lookup).
    #[must_use]
    pub fn eval(&self, uv: DVec2) -> Rgb {
        let p = self.texel_coords(uv);
        if !p.is_finite() || p.abs().max_element() > 1e15 {
            return self.texel(0, 0);
        }
        self.at_texel_coords(p)
    }
}

/// A scalar read from a texture: one channel, times a factor, squared or not (glTF's
/// roughness to Beckmann α: `α = (G · roughnessFactor)²`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ScalarTexture {
    /// The texture.
    pub texture: Texture,
    /// Which channel (0 red, 1 green, 2 blue).
    pub channel: usize,
    /// A factor.
    pub factor: f64,
    /// Whether the value is squared after the factor.
    pub squared: bool,
}

impl ScalarTexture {
    /// The scalar from a texture value.
    #[must_use]
    pub fn of(&self, v: Rgb) -> f64 {
        let x = v[self.channel.min(2)] * self.factor;
        if self.squared {
            x * x
        } else {
            x
        }
    }
}

/// The textured parameters of a material; each replaces the parameter of the [`crate::Bsdf`]
/// it names wherever the surface has UV coordinates.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MaterialTextures {
    /// The albedo: `diffuse`'s reflectance, a plastic's base, a mirror's or the thesis model's
    /// reflectance factor.
    pub reflectance: Option<Texture>,
    /// The specular reflectance factor of `beckmann`, `roughconductor` and a plastic's coat.
    pub specular: Option<Texture>,
    /// Beckmann α of `beckmann` and `roughconductor`.
    pub alpha: Option<ScalarTexture>,
}

impl MaterialTextures {
    /// Whether any parameter is textured.
    #[must_use]
    pub fn any(&self) -> bool {
        self.reflectance.is_some() || self.specular.is_some() || self.alpha.is_some()
    }
}

/// Values of a material's textured parameters at one point (or averaged over a footprint).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TextureValues {
    /// The albedo, if textured.
    pub reflectance: Option<Rgb>,
    /// The specular factor, if textured.
    pub specular: Option<Rgb>,
    /// The roughness α, if textured.
    pub alpha: Option<f64>,
}

impl MaterialTextures {
    /// Point values at surface coordinates `uv` (the reference tracer).
    #[must_use]
    pub fn eval(&self, uv: DVec2) -> TextureValues {
        TextureValues {
            reflectance: self.reflectance.as_ref().map(|t| t.eval(uv)),
            specular: self.specular.as_ref().map(|t| t.eval(uv)),
            alpha: self.alpha.as_ref().map(|t| t.of(t.texture.eval(uv))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp(w: u32, h: u32) -> Texture {
        let texels = (0..w * h)
            .map(|i| [(i % w) as f32, (i / w) as f32, 1.0])
            .collect();
        Texture::image("ramp", Image::new(w, h, texels), Filter::Nearest)
    }

    /// Block sums agree with summing texels one by one, for every wrap mode, blocks inside,
    /// across and many periods beyond the image.
    #[test]
    fn block_sums_agree_with_texel_sums() {
        for wrap in [Wrap::Repeat, Wrap::Mirror, Wrap::Clamp] {
            let mut t = ramp(5, 3);
            t.wrap = [wrap, wrap];
            for &(x0, x1, y0, y1) in &[
                (0, 5, 0, 3),
                (1, 3, 1, 2),
                (-7, 12, -4, 9),
                (3, 23, 2, 3),
                (-11, -2, 5, 8),
            ] {
                let mut direct = Rgb::ZERO;
                for y in y0..y1 {
                    for x in x0..x1 {
                        direct += t.texel(x, y);
                    }
                }
                let s = t.block_sum(x0, x1, y0, y1);
                assert!(
                    (s - direct).abs().max_element() < 1e-9,
                    "{wrap:?} {s} {direct}"
                );
            }
        }
    }

    /// The bilinear block integral agrees with integrating the interpolant numerically, for
    /// blocks of one texel and of several, inside the image and across its wrap.
    #[test]
    fn bilinear_block_integrals_agree_with_quadrature() {
        let mut t = ramp(5, 3);
        t.image = Arc::new(Image::new(
            5,
            3,
            (0..15)
                .map(|i| [((i * 7) % 5) as f32, (i % 3) as f32, 1.0])
                .collect(),
        ));
        t.filter = Filter::Bilinear;
        for &(x0, x1, y0, y1) in &[(1, 2, 1, 2), (0, 5, 0, 3), (-2, 3, 1, 5), (3, 4, -1, 2)] {
            let n = 200;
            let mut q = Rgb::ZERO;
            for i in 0..n * (x1 - x0) {
                for j in 0..n * (y1 - y0) {
                    let p = DVec2::new(
                        x0 as f64 + (i as f64 + 0.5) / n as f64,
                        y0 as f64 + (j as f64 + 0.5) / n as f64,
                    );
                    q += t.at_texel_coords(p);
                }
            }
            let q = q / (n * n) as f64;
            let b = t.block_integral(x0, x1, y0, y1);
            assert!((b - q).abs().max_element() < 1e-4, "{b} {q}");
        }
    }

    /// Image files: an EXR is read linear, a PNG sRGB-decoded unless `raw`, a file that is
    /// neither says so.
    #[test]
    fn image_files_decode_as_mitsuba_reads_them() {
        let dir = std::env::temp_dir().join(format!("bt-texture-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut f = film::Film::new(3, 2);
        f.set(2, 1, [0.25, 2.5, 0.0]);
        let exr = dir.join("t.exr");
        film::output::write_image(&f, &exr, &film::output::ToneMap::default()).unwrap();
        let img = Image::load(&exr, false).unwrap();
        assert_eq!((img.width, img.height), (3, 2));
        assert_eq!(img.texel(2, 1), Rgb::new(0.25, 2.5, 0.0));
        let png = dir.join("t.png");
        image::RgbImage::from_pixel(1, 1, image::Rgb([180, 0, 255]))
            .save(&png)
            .unwrap();
        let srgb = Image::load(&png, false).unwrap().texel(0, 0);
        assert!((srgb.x - 0.456_411).abs() < 1e-5 && (srgb.z - 1.0).abs() < 1e-6);
        let raw = Image::load(&png, true).unwrap().texel(0, 0);
        assert!((raw.x - 180.0 / 255.0).abs() < 1e-6);
        std::fs::write(dir.join("t.jpg"), b"not an image").unwrap();
        assert!(Image::load(&dir.join("t.jpg"), false)
            .unwrap_err()
            .contains("not a readable PNG or JPEG"));
    }

    /// Mitsuba's conventions, probed with Mitsuba 3 itself: row 0 is at the top (v = 0.1 of a
    /// two-row image reads row 0), bilinear reads `uv · size − ½` and wraps its neighbours,
    /// the checkerboard's `color0` is where both coordinates are below ½ or both above.
    #[test]
    fn lookups_follow_mitsuba() {
        let texels = (0..8)
            .map(|i| {
                [
                    (i % 4) as f32 * 60.0 / 255.0,
                    (i / 4) as f32 * 200.0 / 255.0,
                    0.0,
                ]
            })
            .collect();
        let mut t = Texture::image("probe", Image::new(4, 2, texels), Filter::Nearest);
        let near = t.eval(DVec2::new(0.05, 0.9));
        assert!((near.y - 0.784_314).abs() < 1e-6);
        t.filter = Filter::Bilinear;
        let b = t.eval(DVec2::new(0.05, 0.1));
        assert!(
            (b.x - 0.211_765).abs() < 1e-6 && (b.y - 0.235_294).abs() < 1e-6,
            "{b}"
        );
        let b = t.eval(DVec2::new(0.0, 0.0));
        assert!(
            (b.x - 0.352_941).abs() < 1e-6 && (b.y - 0.392_157).abs() < 1e-6,
            "{b}"
        );
        let c = Texture::checkerboard(Rgb::splat(0.4), Rgb::splat(0.2));
        for (uv, v) in [
            ((0.1, 0.1), 0.4),
            ((0.6, 0.1), 0.2),
            ((0.1, 0.6), 0.2),
            ((0.6, 0.6), 0.4),
        ] {
            assert!((c.eval(DVec2::new(uv.0, uv.1)).x - v).abs() < 1e-7);
        }
        assert!((srgb_to_linear(180.0 / 255.0) - 0.456_411).abs() < 1e-6);
    }
}
