//! `bundletrace compare`: error figures of an image against a reference, and a difference
//! image.

use film::compare::{compare, difference_image, mask_above};
use film::{read_image, write_image, OutputFormat, ToneMap};

use crate::args::CompareArgs;
use crate::UserError;

/// Reads both images, prints the figures, writes the difference image if asked.
pub fn run(a: &CompareArgs) -> anyhow::Result<()> {
    let user = |m: String| anyhow::Error::from(UserError(m));
    if let Some(o) = &a.output {
        if OutputFormat::from_path(o).is_none() {
            return Err(user(format!(
                "{}: unknown image format: expected a file ending in .png, .exr or .pfm",
                o.display()
            )));
        }
    }
    if a.scale.is_some_and(|s| !(s > 0.0 && s.is_finite())) {
        return Err(user("--scale: expected a positive number".into()));
    }
    let img = read_image(&a.image).map_err(|e| user(e.to_string()))?;
    let reference = read_image(&a.reference).map_err(|e| user(e.to_string()))?;
    let mask = a.mask_above.map(|v| mask_above(&reference, v, a.mask_grow));
    let c = compare(&img, &reference, mask.as_deref()).map_err(|e| {
        user(format!(
            "{} against {}: {e}",
            a.image.display(),
            a.reference.display()
        ))
    })?;
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "pixels": c.pixels, "rmse": c.rmse, "rel_mse": c.rel_mse,
                "max_abs": c.max_abs, "mean": c.mean_a, "reference_mean": c.mean_b,
            })
        );
    } else {
        println!("pixels compared: {}", c.pixels);
        println!("RMSE:            {:.6e}", c.rmse);
        println!("relative MSE:    {:.6e}", c.rel_mse);
        println!("max abs error:   {:.6e}", c.max_abs);
        println!(
            "means:           {:.6e} vs {:.6e} ({:+.3e} relative)",
            c.mean_a,
            c.mean_b,
            (c.mean_a - c.mean_b) / c.mean_b
        );
    }
    if let Some(o) = &a.output {
        let scale = a.scale.unwrap_or(c.max_abs.max(f64::MIN_POSITIVE));
        let d = difference_image(&img, &reference, scale, mask.as_deref());
        let tone = ToneMap {
            gamma: 1.0,
            ..ToneMap::default()
        };
        write_image(&d, o, &tone).map_err(|e| user(e.to_string()))?;
    }
    Ok(())
}
