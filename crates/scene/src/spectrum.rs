//! Spectra given as wavelength:value lists, converted to linear sRGB the way Mitsuba 3's RGB
//! variants convert them when they load a file (`spectrum_list_to_srgb`): the spectrum,
//! linear between its samples and zero outside them, times the CIE 1931 colour-matching
//! functions — and, for a reflectance, the D65 illuminant — summed at 1,000 wavelengths over
//! 360–830 nm and normalised by 1 / ∫ ȳ, then XYZ → linear sRGB. Reflectances are clamped to [0, 1], radiances to ≥ 0.
//! The tables are Mitsuba's own ([`crate::cie_tables`], written by `bench/gen_cie.py`).

use crate::cie_tables::{D65, MAX, MIN, STEP, XYZ, XYZ_TO_SRGB_COLUMNS, Y_NORMALIZATION};
use crate::Rgb;

/// What a spectrum describes: it decides the illuminant and the clamping, as in Mitsuba.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A reflectance (bounded by 1; weighted by D65).
    Reflectance,
    /// An emitter's radiance (unbounded; not weighted).
    Radiance,
}

fn table_at<const N: usize, T: Copy>(table: &[T; N], w: f64, lerp: impl Fn(T, T, f64) -> T) -> T {
    let t = ((w - MIN) / STEP).clamp(0.0, (N - 1) as f64);
    let k = (t as usize).min(N - 2);
    lerp(table[k], table[k + 1], t - k as f64)
}

/// The linear sRGB colour of the spectrum sampled at `wavelengths` (nm, increasing) with
/// `values`, and whether it had to be clamped into range.
///
/// # Panics
/// Fewer than two samples, or lists of different lengths (callers check; see [`parse`]).
#[must_use]
pub fn to_srgb(wavelengths: &[f64], values: &[f64], kind: Kind) -> (Rgb, bool) {
    assert!(wavelengths.len() >= 2 && wavelengths.len() == values.len());
    let steps = 1000;
    let mut xyz = Rgb::ZERO;
    let (first, last) = (wavelengths[0], wavelengths[wavelengths.len() - 1]);
    for i in 0..steps {
        let w = MIN + (f64::from(i) / f64::from(steps - 1)) * (MAX - MIN);
        if w < first || w > last {
            continue;
        }
        // The last sample at or below w, kept below the last interval's start.
        let k = (wavelengths.partition_point(|&x| x <= w).max(1) - 1).min(wavelengths.len() - 2);
        let (w0, w1, v0, v1) = (wavelengths[k], wavelengths[k + 1], values[k], values[k + 1]);
        let v = ((w - w1) * v0 + (w0 - w) * v1) / (w0 - w1);
        let cmf = table_at(&XYZ, w, |a, b, f| {
            [0, 1, 2].map(|c| a[c] * (1.0 - f) + b[c] * f)
        });
        let illum = match kind {
            Kind::Reflectance => table_at(&D65, w, |a, b, f| a * (1.0 - f) + b * f),
            Kind::Radiance => 1.0,
        };
        xyz += Rgb::from_array(cmf) * (v * illum);
    }
    xyz *= (MAX - MIN) / f64::from(steps) * Y_NORMALIZATION;
    let [cx, cy, cz] = XYZ_TO_SRGB_COLUMNS.map(Rgb::from_array);
    let rgb = cx * xyz.x + cy * xyz.y + cz * xyz.z;
    let clamped = match kind {
        Kind::Reflectance => rgb.clamp(Rgb::ZERO, Rgb::ONE),
        Kind::Radiance => rgb.max(Rgb::ZERO),
    };
    (clamped, clamped != rgb)
}

/// Parses `"400:0.343, 404:0.445, ..."` into wavelengths and values.
///
/// # Errors
/// What is wrong, for a message: a pair that is not `wavelength:value`, a non-finite number,
/// fewer than two pairs, or wavelengths that do not increase.
pub fn parse(text: &str) -> Result<(Vec<f64>, Vec<f64>), String> {
    let (mut w, mut v) = (Vec::new(), Vec::new());
    for pair in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let Some((a, b)) = pair.split_once(':') else {
            return Err(format!("'{pair}': expected wavelength:value"));
        };
        let (Ok(a), Ok(b)) = (a.trim().parse::<f64>(), b.trim().parse::<f64>()) else {
            return Err(format!("'{pair}': expected two numbers, wavelength:value"));
        };
        if !(a.is_finite() && b.is_finite()) {
            return Err(format!("'{pair}': expected finite numbers"));
        }
        if w.last().is_some_and(|&l| a <= l) {
            return Err(format!("'{pair}': wavelengths must increase"));
        }
        w.push(a);
        v.push(b);
    }
    if w.len() < 2 {
        return Err("expected at least two wavelength:value pairs".into());
    }
    Ok((w, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: &str = "400:0.343, 404:0.445, 408:0.551, 412:0.624, 416:0.665, 420:0.687, 424:0.708, 428:0.723, 432:0.715, 436:0.71, 440:0.745, 444:0.758, 448:0.739, 452:0.767, 456:0.777, 460:0.765, 464:0.751, 468:0.745, 472:0.748, 476:0.729, 480:0.745, 484:0.757, 488:0.753, 492:0.75, 496:0.746, 500:0.747, 504:0.735, 508:0.732, 512:0.739, 516:0.734, 520:0.725, 524:0.721, 528:0.733, 532:0.725, 536:0.732, 540:0.743, 544:0.744, 548:0.748, 552:0.728, 556:0.716, 560:0.733, 564:0.726, 568:0.713, 572:0.74, 576:0.754, 580:0.764, 584:0.752, 588:0.736, 592:0.734, 596:0.741, 600:0.74, 604:0.732, 608:0.745, 612:0.755, 616:0.751, 620:0.744, 624:0.731, 628:0.733, 632:0.744, 636:0.731, 640:0.712, 644:0.708, 648:0.729, 652:0.73, 656:0.727, 660:0.707, 664:0.703, 668:0.729, 672:0.75, 676:0.76, 680:0.751, 684:0.739, 688:0.724, 692:0.73, 696:0.74, 700:0.737";
    const RED: &str = "400:0.04, 404:0.046, 408:0.048, 412:0.053, 416:0.049, 420:0.05, 424:0.053, 428:0.055, 432:0.057, 436:0.056, 440:0.059, 444:0.057, 448:0.061, 452:0.061, 456:0.06, 460:0.062, 464:0.062, 468:0.062, 472:0.061, 476:0.062, 480:0.06, 484:0.059, 488:0.057, 492:0.058, 496:0.058, 500:0.058, 504:0.056, 508:0.055, 512:0.056, 516:0.059, 520:0.057, 524:0.055, 528:0.059, 532:0.059, 536:0.058, 540:0.059, 544:0.061, 548:0.061, 552:0.063, 556:0.063, 560:0.067, 564:0.068, 568:0.072, 572:0.08, 576:0.09, 580:0.099, 584:0.124, 588:0.154, 592:0.192, 596:0.255, 600:0.287, 604:0.349, 608:0.402, 612:0.443, 616:0.487, 620:0.513, 624:0.558, 628:0.584, 632:0.62, 636:0.606, 640:0.609, 644:0.651, 648:0.612, 652:0.61, 656:0.65, 660:0.638, 664:0.627, 668:0.62, 672:0.63, 676:0.628, 680:0.642, 684:0.639, 688:0.657, 692:0.639, 696:0.635, 700:0.642";

    /// Mitsuba 3's own `spectrum_list_to_srgb` (scalar_rgb, its tables in float) on the
    /// spectra of its Cornell box (`cbox.xml`), as printed by it: ours within 1e-5.
    #[test]
    fn the_cornell_box_spectra_convert_as_mitsuba_converts_them() {
        let cases: [(&str, Kind, [f64; 3]); 4] = [
            (
                WHITE,
                Kind::Reflectance,
                [0.7350127696990967, 0.735625147819519, 0.7362642288208008],
            ),
            (
                RED,
                Kind::Reflectance,
                [
                    0.49132004380226135,
                    0.04922797903418541,
                    0.05092189460992813,
                ],
            ),
            (
                "400:0.78, 500:0.78, 600:0.78, 700:0.78",
                Kind::Reflectance,
                [0.776367723941803, 0.7798091173171997, 0.7760289311408997],
            ),
            (
                "400:0, 500:8, 600:15.6, 700:18.4",
                Kind::Radiance,
                [20.7108211517334, 10.854641914367676, 2.771151065826416],
            ),
        ];
        for (text, kind, want) in cases {
            let (w, v) = parse(text).unwrap();
            let (got, _) = to_srgb(&w, &v, kind);
            for c in 0..3 {
                let tol = 1e-5 * want[c].abs().max(1.0);
                assert!(
                    (got[c] - want[c]).abs() < tol,
                    "{kind:?} {text:.30}: {got} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn bad_lists_say_what_is_wrong() {
        assert!(parse("400:0.5").unwrap_err().contains("at least two"));
        assert!(parse("400:0.5, 390:0.5").unwrap_err().contains("increase"));
        assert!(parse("400 0.5, 500:1")
            .unwrap_err()
            .contains("wavelength:value"));
        assert!(parse("400:x, 500:1").unwrap_err().contains("two numbers"));
    }
}
