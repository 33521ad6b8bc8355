//! Comparing two images of the same size: the error figures the benchmarks and tests quote,
//! and a false-colour difference image.

use crate::Film;

/// Error figures of an image `a` against a reference `b`, over the pixels compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// Pixels compared (not masked).
    pub pixels: u64,
    /// Root mean squared difference over pixels and channels.
    pub rmse: f64,
    /// Mean of `(a − b)² / (b² + 0.01)` over pixels and channels (relative MSE).
    pub rel_mse: f64,
    /// Largest absolute difference of one channel.
    pub max_abs: f64,
    /// Mean of `a` over the compared pixels and channels.
    pub mean_a: f64,
    /// Mean of `b` over the compared pixels and channels.
    pub mean_b: f64,
}

/// Pixels to leave out of a comparison: those where the reference `b` exceeds `above` in some
/// channel (lights seen directly), grown by `grow` pixels (their rims).
#[must_use]
pub fn mask_above(b: &Film, above: f32, grow: u32) -> Vec<bool> {
    let (w, h) = (b.width as i64, b.height as i64);
    let bright: Vec<bool> = b
        .pixels
        .iter()
        .map(|p| p.iter().any(|&c| c > above))
        .collect();
    let g = i64::from(grow);
    let mut out = vec![false; bright.len()];
    for y in 0..h {
        for x in 0..w {
            if bright[(y * w + x) as usize] {
                for yy in (y - g).max(0)..=(y + g).min(h - 1) {
                    for xx in (x - g).max(0)..=(x + g).min(w - 1) {
                        out[(yy * w + xx) as usize] = true;
                    }
                }
            }
        }
    }
    out
}

/// Compares `a` with `b` (same size) over the pixels not `masked`.
///
/// # Errors
/// The sizes differ, or every pixel is masked.
pub fn compare(a: &Film, b: &Film, masked: Option<&[bool]>) -> Result<Comparison, String> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(format!(
            "images of {}×{} and {}×{} pixels: expected the same size",
            a.width, a.height, b.width, b.height
        ));
    }
    let (mut n, mut se, mut rel, mut max, mut sa, mut sb) = (0u64, 0.0, 0.0, 0.0f64, 0.0, 0.0);
    for (i, (p, q)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        if masked.is_some_and(|m| m[i]) {
            continue;
        }
        n += 1;
        for c in 0..3 {
            let (x, y) = (f64::from(p[c]), f64::from(q[c]));
            let d = x - y;
            se += d * d;
            rel += d * d / (y * y + 0.01);
            max = max.max(d.abs());
            sa += x;
            sb += y;
        }
    }
    if n == 0 {
        return Err("every pixel is masked: nothing to compare".into());
    }
    let k = 3.0 * n as f64;
    Ok(Comparison {
        pixels: n,
        rmse: (se / k).sqrt(),
        rel_mse: rel / k,
        max_abs: max,
        mean_a: sa / k,
        mean_b: sb / k,
    })
}

/// A false-colour image of `|a − b|` (mean over channels) divided by `scale`: black for no
/// difference, through blue, magenta and orange, to white at `scale` and above; masked pixels
/// grey. Written with gamma 1 it shows the ramp as it is.
#[must_use]
pub fn difference_image(a: &Film, b: &Film, scale: f64, masked: Option<&[bool]>) -> Film {
    const RAMP: [[f32; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [0.1, 0.1, 0.8],
        [0.8, 0.1, 0.7],
        [1.0, 0.6, 0.1],
        [1.0, 1.0, 1.0],
    ];
    let mut out = Film::new(a.width, a.height);
    for (i, (p, q)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        if masked.is_some_and(|m| m[i]) {
            out.pixels[i] = [0.5, 0.5, 0.5];
            continue;
        }
        let d: f64 = (0..3)
            .map(|c| (f64::from(p[c]) - f64::from(q[c])).abs())
            .sum::<f64>()
            / 3.0;
        let t = if scale > 0.0 {
            (d / scale).clamp(0.0, 1.0)
        } else {
            0.0
        } * 4.0;
        let k = (t.floor() as usize).min(3);
        let f = (t - k as f64) as f32;
        let (lo, hi) = (RAMP[k], RAMP[k + 1]);
        out.pixels[i] = [0, 1, 2].map(|c| lo[c] + (hi[c] - lo[c]) * f);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_differences_give_known_figures() {
        let mut a = Film::new(2, 1);
        let b = Film::new(2, 1);
        a.set(0, 0, [0.3, 0.0, 0.0]);
        let c = compare(&a, &b, None).unwrap();
        assert_eq!(c.pixels, 2);
        assert!((c.rmse - (0.09f64 / 6.0).sqrt()).abs() < 1e-7);
        assert!((c.max_abs - 0.3).abs() < 1e-7);
        assert!((c.rel_mse - 0.09 / 0.01 / 6.0).abs() < 1e-5);
        assert!((c.mean_a - 0.05).abs() < 1e-7);
        // Masking the differing pixel leaves no difference.
        let m = [true, false];
        assert_eq!(compare(&a, &b, Some(&m)).unwrap().rmse, 0.0);
        assert!(compare(&a, &Film::new(1, 1), None)
            .unwrap_err()
            .contains("same size"));
        assert!(compare(&a, &b, Some(&[true, true]))
            .unwrap_err()
            .contains("masked"));
    }

    #[test]
    fn mask_grows_around_bright_pixels() {
        let mut b = Film::new(5, 5);
        b.set(2, 2, [10.0, 0.0, 0.0]);
        let m = mask_above(&b, 5.0, 1);
        assert_eq!(m.iter().filter(|&&x| x).count(), 9);
        assert!(m[2 * 5 + 2] && m[5 + 1] && !m[0]);
    }

    #[test]
    fn difference_ramp_ends_white_and_starts_black() {
        let mut a = Film::new(2, 1);
        a.set(1, 0, [2.0, 2.0, 2.0]);
        let d = difference_image(&a, &Film::new(2, 1), 1.0, None);
        assert_eq!(d.get(0, 0), [0.0, 0.0, 0.0]);
        assert_eq!(d.get(1, 0), [1.0, 1.0, 1.0]);
    }
}
