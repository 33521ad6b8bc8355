//! Textures integrated exactly over a piece's footprint (issue 17; the thesis shades constant
//! reflectances, §3: textures are ours, filtered in the spirit of its exact coverage).
//!
//! A pixel's value is an integral over its pieces, so a texture is integrated over each
//! shading polygon rather than sampled at its centre. The polygon lies on one triangle's plane
//! and is given in a frame's film coordinates (the camera's, a mirror's, a gather face's). The
//! map from film to the plane is a projective one, and texture coordinates are affine on the
//! plane, so **film → texel coordinates is a homography** ([`FilmToTexels`]): it maps lines to
//! lines. The film-space preimage of a texel boundary `X = c` is a film line, so the polygon can
//! be cut along texel boundaries *in film space* and each part's film area — the pixel filter's
//! weight, perspective included — computed exactly.
//!
//! [`average`] does that as a quadtree over blocks of `2^L × 2^L` texels: it starts at the
//! level where the polygon's texel bounding box spans at most two blocks per axis, and
//! descends into a block only while the polygon covers it partly. A block covered wholly adds
//! its mean (from a summed-area table, [`scene::texture::Texture::block_integral`]) times
//! the film area; so does a partly covered block smaller than [`STOP`] of the polygon's film area
//! (its texels are taken as uniform over the covered part: the only approximation of the
//! box reconstruction, bounded by the variation inside such blocks, which hold at most
//! `STOP` of the polygon's weight each). With a `nearest` filter and polygons spanning a few
//! texels the result is therefore exact; with many texels per pixel (minification, the
//! horizon) it costs about the polygon's perimeter in blocks, not its area in texels.
//!
//! A `bilinear` texture cuts each part of a single texel once more, at the texel's centre
//! lines, so that every part lies in one patch of the interpolant, and reads the bilinear
//! interpolation at the part's film centroid mapped to texels (exact for the linear part of
//! the patch; its cross term `xy` and the variation of the perspective weight inside the part
//! are what remains). Whole blocks add the interpolant's exact integral over them
//! ([`scene::texture::Texture::block_integral`]: the texel sum with the tent functions'
//! weights at the block's border).
//!
//! Shading uses the average over a shading polygon as the parameter of the BSDF there
//! ("the average albedo times the light at the centroid": exact where the light is constant
//! over the polygon, and the polygons are refined where the light varies).

use glam::{DVec2, DVec3};
use scene::flat::{Triangle, UvMap};
use scene::texture::{Filter, MaterialTextures, Texture, TextureValues};

use crate::camera_bundles::Frame;
use crate::window::{centroid, signed_area};

/// A partly covered block whose film area is below this fraction of the polygon's is read as
/// uniform (see the module's documentation).
pub const STOP: f64 = 1.0 / 4096.0;

/// The largest blocks, `2^MAX_LEVEL` texels a side; a polygon spanning more than twice that
/// reads the texture's mean.
const MAX_LEVEL: u32 = 24;

/// The homography from a frame's film coordinates to a texture's continuous texel coordinates
/// on one triangle's plane: `(X, Y) = (r₀(p), r₁(p)) / r₂(p)` with affine rows `r`, and
/// `r₂ > 0` where the plane is in front of the apex.
#[derive(Clone, Copy, Debug)]
pub struct FilmToTexels {
    rows: [[f64; 3]; 3],
}

impl FilmToTexels {
    /// The map for `texture` on the plane of `tri` (texture coordinates `map`) seen in
    /// `frame`; `None` when the plane passes through the apex.
    #[must_use]
    pub fn new(frame: &Frame, tri: &Triangle, map: &UvMap, texture: &Texture) -> Option<Self> {
        let eye = frame.lens.apex;
        let k = tri.ng.dot(tri.v[0] - eye);
        if k == 0.0 || !k.is_finite() {
            return None;
        }
        let (w, h) = texture.size();
        let [a, b] = texture.transform.0;
        // Texel coordinates as affine functions of the point on the plane: X = g·x + c.
        let gx = (map.u * a[0] + map.v * a[1]) * f64::from(w);
        let cx = (map.u0 * a[0] + map.v0 * a[1] + a[2]) * f64::from(w);
        let gy = (map.u * b[0] + map.v * b[1]) * f64::from(h);
        let cy = (map.u0 * b[0] + map.v0 * b[1] + b[2]) * f64::from(h);
        // x(p) = eye + d(p) k / (n·d(p)); with D = n·d / k, X·D = (g·eye + c) D + g·d.
        let row = |d: DVec3| {
            let den = tri.ng.dot(d) / k;
            [
                (gx.dot(eye) + cx) * den + gx.dot(d),
                (gy.dot(eye) + cy) * den + gy.dot(d),
                den,
            ]
        };
        let r0 = row(frame.direction(DVec2::ZERO));
        let r1 = row(frame.direction(DVec2::X));
        let r2 = row(frame.direction(DVec2::Y));
        let mut rows = [[0.0; 3]; 3];
        for i in 0..3 {
            rows[i] = [r1[i] - r0[i], r2[i] - r0[i], r0[i]];
        }
        rows.iter()
            .flatten()
            .all(|v| v.is_finite())
            .then_some(FilmToTexels { rows })
    }

    fn eval(&self, i: usize, p: DVec2) -> f64 {
        let r = self.rows[i];
        r[0] * p.x + r[1] * p.y + r[2]
    }

    /// Texel coordinates of film point `p`.
    #[must_use]
    pub fn at(&self, p: DVec2) -> DVec2 {
        let d = self.eval(2, p);
        DVec2::new(self.eval(0, p) / d, self.eval(1, p) / d)
    }

    /// The part of `poly` where texel coordinate `axis` is at most `c` (`below`) or at least.
    fn clip(&self, poly: &[DVec2], axis: usize, c: f64, below: bool) -> Vec<DVec2> {
        let s = if below { 1.0 } else { -1.0 };
        // X ≤ c  ⇔  r_axis − c r₂ ≤ 0 where r₂ > 0.
        let f = |p: DVec2| s * (self.eval(axis, p) - c * self.eval(2, p));
        let mut out = Vec::with_capacity(poly.len() + 2);
        for i in 0..poly.len() {
            let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
            let (fp, fq) = (f(p), f(q));
            if fp <= 0.0 {
                out.push(p);
            }
            if (fp < 0.0 && fq > 0.0) || (fp > 0.0 && fq < 0.0) {
                let t = fp / (fp - fq);
                out.push(p + (q - p) * t);
            }
        }
        out
    }
}

/// The average of `texture` over film polygon `poly` (convex) of `frame` on triangle `tri`
/// with texture coordinates `map`, weighted by film area; `None` if the polygon has no area or
/// the plane is edge-on.
#[must_use]
pub fn average(
    frame: &Frame,
    tri: &Triangle,
    map: &UvMap,
    texture: &Texture,
    poly: &[DVec2],
) -> Option<(DVec3, f64)> {
    let h = FilmToTexels::new(frame, tri, map, texture)?;
    let area = signed_area(poly).abs();
    if area.is_nan() || area <= 0.0 {
        return None;
    }
    let q: Vec<DVec2> = poly.iter().map(|&p| h.at(p)).collect();
    if q.iter().any(|p| !p.is_finite()) {
        return None;
    }
    let (lo, hi) = q.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    if (hi - lo).max_element() > 1e15 || lo.abs().max_element() > 1e15 {
        return Some((texture.at_texel_coords(h.at(centroid(poly))), area));
    }
    // Within one texel (or one bilinear patch): one value, no cutting.
    let one = |o: f64| {
        (lo.x - o).floor() == (hi.x - o).floor() && (lo.y - o).floor() == (hi.y - o).floor()
    };
    match texture.filter {
        Filter::Nearest if one(0.0) => {
            return Some((
                texture.texel(lo.x.floor() as i64, lo.y.floor() as i64),
                area,
            ));
        }
        Filter::Bilinear if one(0.5) => {
            return Some((texture.at_texel_coords(h.at(centroid(poly))), area));
        }
        _ => {}
    }
    let span = (hi - lo).max_element();
    if span > 2.0 * 2f64.powi(MAX_LEVEL as i32) {
        // Spanning the texture millions of times: its mean.
        let (w, h) = texture.size();
        let mean = texture.block_integral(0, i64::from(w), 0, i64::from(h)) / f64::from(w * h);
        return Some((mean, area));
    }
    let mut level = 0u32;
    while level < MAX_LEVEL && span > 2.0 * 2f64.powi(level as i32) {
        level += 1;
    }
    let s = 2f64.powi(level as i32);
    let mut walk = Walk {
        h: &h,
        texture,
        stop: area * STOP,
        sum: DVec3::ZERO,
    };
    let (bx0, bx1) = ((lo.x / s).floor() as i64, (hi.x / s).floor() as i64);
    let (by0, by1) = ((lo.y / s).floor() as i64, (hi.y / s).floor() as i64);
    for bx in bx0..=bx1 {
        let strip = h.clip(poly, 0, bx as f64 * s, false);
        let strip = h.clip(&strip, 0, (bx + 1) as f64 * s, true);
        if strip.len() < 3 {
            continue;
        }
        for by in by0..=by1 {
            let part = h.clip(&strip, 1, by as f64 * s, false);
            let part = h.clip(&part, 1, (by + 1) as f64 * s, true);
            walk.block(bx, by, level, &part);
        }
    }
    Some((walk.sum / area, area))
}

struct Walk<'a> {
    h: &'a FilmToTexels,
    texture: &'a Texture,
    stop: f64,
    sum: DVec3,
}

impl Walk<'_> {
    /// Adds the integral over `part` (within block `(bx, by)` of level `level`).
    fn block(&mut self, bx: i64, by: i64, level: u32, part: &[DVec2]) {
        if part.len() < 3 {
            return;
        }
        let a = signed_area(part).abs();
        if a.is_nan() || a <= 0.0 {
            return;
        }
        if level == 0 {
            match self.texture.filter {
                Filter::Nearest => self.sum += self.texture.texel(bx, by) * a,
                Filter::Bilinear => {
                    // The interpolant is one bilinear patch between texel centres: cut the part
                    // at the centre lines, read each patch's part at its centroid.
                    let (cx, cy) = (bx as f64 + 0.5, by as f64 + 0.5);
                    for below_x in [true, false] {
                        let strip = self.h.clip(part, 0, cx, below_x);
                        if strip.len() < 3 {
                            continue;
                        }
                        for below_y in [true, false] {
                            let q = self.h.clip(&strip, 1, cy, below_y);
                            if q.len() < 3 {
                                continue;
                            }
                            let qa = signed_area(&q).abs();
                            if qa > 0.0 {
                                self.sum +=
                                    self.texture.at_texel_coords(self.h.at(centroid(&q))) * qa;
                            }
                        }
                    }
                }
            }
            return;
        }
        let s = 2f64.powi(level as i32);
        let texel_area = {
            let q: Vec<DVec2> = part.iter().map(|&p| self.h.at(p)).collect();
            signed_area(&q).abs()
        };
        let n = 1i64 << level;
        if texel_area >= s * s * (1.0 - 1e-9) || a < self.stop {
            let (x0, y0) = (bx * n, by * n);
            let v = self.texture.block_integral(x0, x0 + n, y0, y0 + n) / (s * s);
            self.sum += v * a;
            return;
        }
        let half = s * 0.5;
        let mid_x = (bx as f64 * s) + half;
        let mid_y = (by as f64 * s) + half;
        for (cx, below_x) in [(2 * bx, true), (2 * bx + 1, false)] {
            let strip = self.h.clip(part, 0, mid_x, below_x);
            if strip.len() < 3 {
                continue;
            }
            for (cy, below_y) in [(2 * by, true), (2 * by + 1, false)] {
                let q = self.h.clip(&strip, 1, mid_y, below_y);
                self.block(cx, cy, level - 1, &q);
            }
        }
    }
}

/// The textured parameters of `textures` averaged over film polygons: `parts` lists, per
/// triangle, the convex film polygon seen on it. Parts on triangles without texture
/// coordinates are skipped; with nothing to average, `None`.
#[must_use]
pub fn values_over(
    frame: &Frame,
    textures: &MaterialTextures,
    parts: &mut dyn Iterator<Item = (&Triangle, &[DVec2])>,
) -> Option<TextureValues> {
    let mut sums = [DVec3::ZERO; 3];
    let mut total = 0.0;
    for (tri, part) in parts {
        let Some(map) = &tri.uv else { continue };
        let slots = [
            textures.reflectance.as_ref(),
            textures.specular.as_ref(),
            textures.alpha.as_ref().map(|a| &a.texture),
        ];
        let mut area = 0.0;
        for (k, t) in slots.iter().enumerate() {
            if let Some(t) = t {
                if let Some((v, a)) = average(frame, tri, map, t, part) {
                    sums[k] += v * a;
                    area = a;
                }
            }
        }
        total += area;
    }
    if total.is_nan() || total <= 0.0 {
        return None;
    }
    let avg = |k: usize| sums[k] / total;
    Some(TextureValues {
        reflectance: textures.reflectance.as_ref().map(|_| avg(0)),
        specular: textures.specular.as_ref().map(|_| avg(1)),
        alpha: textures.alpha.as_ref().map(|a| a.of(avg(2))),
    })
}

/// The textured parameters averaged over film polygon `part` of `frame` on `tri`, or read at
/// its centroid where it has no area; none without texture coordinates.
#[must_use]
pub fn values_on(
    frame: &Frame,
    textures: &MaterialTextures,
    tri: &Triangle,
    part: &[DVec2],
) -> TextureValues {
    values_over(frame, textures, &mut std::iter::once((tri, part)))
        .or_else(|| values_at(frame, textures, tri, centroid(part)))
        .unwrap_or_default()
}

/// The textured parameters at one film point `p` of `frame` on `tri` (a point lookup: where a
/// polygon has no area).
#[must_use]
pub fn values_at(
    frame: &Frame,
    textures: &MaterialTextures,
    tri: &Triangle,
    p: DVec2,
) -> Option<TextureValues> {
    let map = tri.uv.as_ref()?;
    let x = frame.on_plane(tri, p)?;
    Some(textures.eval(map.at(x)))
}

/// The part of convex polygon `a` inside convex polygon `b` (both counter-clockwise or both
/// clockwise in the film).
#[must_use]
pub fn intersect(a: &[DVec2], b: &[DVec2]) -> Vec<DVec2> {
    let orient = signed_area(b).signum();
    let mut out = a.to_vec();
    for i in 0..b.len() {
        if out.len() < 3 {
            return Vec::new();
        }
        let (p, q) = (b[i], b[(i + 1) % b.len()]);
        let e = q - p;
        let f = |x: DVec2| orient * e.perp_dot(x - p);
        let input = std::mem::take(&mut out);
        for j in 0..input.len() {
            let (s, t) = (input[j], input[(j + 1) % input.len()]);
            let (fs, ft) = (f(s), f(t));
            if fs >= 0.0 {
                out.push(s);
            }
            if (fs > 0.0 && ft < 0.0) || (fs < 0.0 && ft > 0.0) {
                out.push(s + (t - s) * (fs / (fs - ft)));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::texture::{Image, Wrap};

    /// A frame looking down −z from height 1 over the plane z = 0, 64 × 64 film cells
    /// spanning `[-1, 1]²` of the plane.
    fn frame() -> Frame {
        Frame::looking(
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::NEG_Z,
            DVec3::X,
            DVec3::Y,
            1.0,
            1.0,
            64,
            64,
        )
    }

    fn floor() -> Triangle {
        let v = [
            DVec3::new(-4.0, -4.0, 0.0),
            DVec3::new(4.0, -4.0, 0.0),
            DVec3::new(0.0, 4.0, 0.0),
        ];
        let uv = UvMap::new(
            v,
            [
                DVec2::new(-4.0, -4.0),
                DVec2::new(4.0, -4.0),
                DVec2::new(0.0, 4.0),
            ],
        );
        Triangle {
            v,
            n: None,
            ng: DVec3::Z,
            material: 0,
            uv,
        }
    }

    /// Film square `[x0, x1] × [y0, y1]`.
    fn square(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<DVec2> {
        vec![
            DVec2::new(x0, y0),
            DVec2::new(x1, y0),
            DVec2::new(x1, y1),
            DVec2::new(x0, y1),
        ]
    }

    /// Seen head-on (affine), a nearest checkerboard's average over any rectangle is the
    /// exact area fraction of each colour, computed independently by counting.
    #[test]
    fn a_checkerboard_head_on_averages_exactly() {
        let (f, tri) = (frame(), floor());
        let t = Texture::checkerboard(DVec3::ONE, DVec3::ZERO);
        // The plane's u = x (UV = position), so a film cell is 1/32 of a UV unit and a check
        // (½ unit) is 16 cells.
        for &(x0, y0, x1, y1) in &[
            (3.0, 5.0, 20.0, 9.0),
            (0.0, 0.0, 64.0, 64.0),
            (10.3, 2.2, 11.1, 40.9),
        ] {
            let poly = square(x0, y0, x1, y1);
            let (v, _) = average(&f, &tri, tri.uv.as_ref().unwrap(), &t, &poly).unwrap();
            let brute = sampled(&f, &tri, &t, (x0, y0, x1, y1), 400);
            assert!((v.x - brute).abs() < 4e-3, "{v} {brute}");
        }
    }

    /// In perspective, the average over a polygon spanning thousands of texels (the horizon's
    /// case) agrees with a dense sample of the film within the [`STOP`] bound, and a uniform
    /// texture averages to its value exactly.
    #[test]
    fn minified_perspective_averages_agree_with_dense_sampling() {
        let f = Frame::looking(
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(0.0, 1.0, -0.2).normalize(),
            DVec3::X,
            DVec3::new(0.0, 0.2, 1.0).normalize(),
            1.0,
            1.0,
            64,
            64,
        );
        let v = [
            DVec3::new(-1e4, -1.0, 0.0),
            DVec3::new(1e4, -1.0, 0.0),
            DVec3::new(0.0, 1e4, 0.0),
        ];
        let tri = Triangle {
            v,
            n: None,
            ng: DVec3::Z,
            material: 0,
            uv: UvMap::new(v, v.map(|p| DVec2::new(p.x, p.y) * 8.0)),
        };
        let mut t = Texture::checkerboard(DVec3::ONE, DVec3::ZERO);
        t.wrap = [Wrap::Repeat; 2];
        let poly = square(20.0, 30.0, 21.0, 31.0);
        let (v, _) = average(&f, &tri, tri.uv.as_ref().unwrap(), &t, &poly).unwrap();
        let brute = sampled(&f, &tri, &t, (20.0, 30.0, 21.0, 31.0), 1500);
        assert!((v.x - brute).abs() < 1e-2, "{v} {brute}");
        let grey = Texture::image(
            "grey",
            Image::new(1, 1, vec![[0.3, 0.3, 0.3]]),
            Filter::Bilinear,
        );
        let (g, _) = average(&f, &tri, tri.uv.as_ref().unwrap(), &grey, &poly).unwrap();
        assert!((g.x - 0.3).abs() < 1e-6, "{g}");
    }

    /// The texture's first channel averaged by brute force over an `n × n` grid of the film
    /// rectangle `(x0, y0, x1, y1)`, read where each sample meets `tri`.
    fn sampled(
        f: &Frame,
        tri: &Triangle,
        t: &Texture,
        (x0, y0, x1, y1): (f64, f64, f64, f64),
        n: usize,
    ) -> f64 {
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let p = DVec2::new(
                    x0 + (x1 - x0) * (i as f64 + 0.5) / n as f64,
                    y0 + (y1 - y0) * (j as f64 + 0.5) / n as f64,
                );
                let x = f.on_plane(tri, p).unwrap();
                sum += t.eval(tri.uv.unwrap().at(x)).x;
            }
        }
        sum / (n * n) as f64
    }

    #[test]
    fn convex_intersections_keep_the_common_part() {
        let a = square(0.0, 0.0, 2.0, 2.0);
        let b = square(1.0, 1.0, 3.0, 3.0);
        assert!((signed_area(&intersect(&a, &b)).abs() - 1.0).abs() < 1e-12);
        assert!(intersect(&a, &square(5.0, 5.0, 6.0, 6.0)).len() < 3);
    }
}
