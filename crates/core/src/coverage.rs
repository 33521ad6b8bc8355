//! Exact pixel coverage (docs/design.md: "pixel coverage is an area, not a sample count").
//!
//! A confined bundle's window is cut along the pixel grid: first into rows, then each row
//! into pixels, by Sutherland–Hodgman against axis-aligned lines (whose side tests are exact
//! comparisons). Each pixel receives the area of the window inside it and the centroid of
//! that part; with a box filter a pixel's value is the area-weighted sum over the bundles
//! that cover it (the sensor bundle's cells are the pixels, thesis §2.3).

use glam::DVec2;

use crate::window::{centroid, signed_area};

/// Keeps the part of `poly` with `p[axis] >= value` (`upper`) or `<= value` (not `upper`).
fn clip_axis(poly: &[DVec2], axis: usize, value: f64, upper: bool) -> Vec<DVec2> {
    let inside = |p: DVec2| {
        if upper {
            p[axis] >= value
        } else {
            p[axis] <= value
        }
    };
    let n = poly.len();
    let mut out = Vec::with_capacity(n + 2);
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (ia, ib) = (inside(a), inside(b));
        if ia {
            out.push(a);
        }
        if ia != ib && a[axis] != value && b[axis] != value {
            // The crossing, interpolated from the lexicographically smaller end.
            let (p, q) = if (a.x, a.y) < (b.x, b.y) {
                (a, b)
            } else {
                (b, a)
            };
            let t = (value - p[axis]) / (q[axis] - p[axis]);
            let mut x = p + (q - p) * t;
            x[axis] = value;
            out.push(x);
        }
    }
    if out.len() < 3 {
        out.clear();
    }
    out
}

/// The parts of convex polygon `poly` on either side of the axis-aligned line
/// `p[axis] = value`: `(below, above)`, each empty (no vertices) when nothing lies there.
#[must_use]
pub fn split_axis(poly: &[DVec2], axis: usize, value: f64) -> (Vec<DVec2>, Vec<DVec2>) {
    (
        clip_axis(poly, axis, value, false),
        clip_axis(poly, axis, value, true),
    )
}

/// Calls `f(x, y, area, centroid)` for every pixel `(x, y)` of the `width × height` grid that
/// `poly` (a convex polygon in film coordinates) covers with non-zero area.
pub fn for_each_pixel(
    poly: &[DVec2],
    width: u32,
    height: u32,
    mut f: impl FnMut(u32, u32, f64, DVec2),
) {
    for_each_cell(poly, width, height, |x, y, cell| {
        let a = signed_area(cell).abs();
        if a > 0.0 {
            f(x, y, a, centroid(cell));
        }
    });
}

/// Calls `f(x, y, part)` with the part of the convex polygon `poly` inside each unit cell
/// `[x, x+1] × [y, y+1]` of the `width × height` grid that it reaches (parts may have zero
/// area).
pub fn for_each_cell(
    poly: &[DVec2],
    width: u32,
    height: u32,
    mut f: impl FnMut(u32, u32, &[DVec2]),
) {
    if poly.len() < 3 {
        return;
    }
    let (mut lo, mut hi) = (poly[0], poly[0]);
    for &p in poly {
        lo = lo.min(p);
        hi = hi.max(p);
    }
    let y0 = lo.y.floor().max(0.0) as u32;
    let y1 = (hi.y.ceil().min(f64::from(height))) as u32;
    for y in y0..y1 {
        let fy = f64::from(y);
        let row = clip_axis(&clip_axis(poly, 1, fy, true), 1, fy + 1.0, false);
        if row.is_empty() {
            continue;
        }
        let (mut rlo, mut rhi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in &row {
            rlo = rlo.min(p.x);
            rhi = rhi.max(p.x);
        }
        let x0 = rlo.floor().max(0.0) as u32;
        let x1 = (rhi.ceil().min(f64::from(width))) as u32;
        for x in x0..x1 {
            let fx = f64::from(x);
            let cell = clip_axis(&clip_axis(&row, 0, fx, true), 0, fx + 1.0, false);
            if !cell.is_empty() {
                f(x, y, &cell);
            }
        }
    }
}
