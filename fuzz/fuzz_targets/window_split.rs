//! The window kernel (`window::split`, the exact-sign cut every bundle uses): a window is cut
//! by lines decoded from the input — small integers, so lines through vertices, parallel and
//! repeated lines are common — into a set of pieces. Invariants: the pieces' areas sum to
//! the window's, every piece is counter-clockwise, convex and inside the window, and no
//! coordinate is NaN.
#![no_main]
use bt_core::window::{signed_area, split, Line2, Window};
use libfuzzer_sys::fuzz_target;

fn coef(b: u8) -> f64 {
    // -8..=7 in steps of 1/2, with a few extreme magnitudes.
    match b {
        250 => 1e-300,
        251 => -1e-300,
        252 => 1e300,
        253 => -1e300,
        254 => 1.0 + f64::EPSILON,
        255 => 1e-9,
        _ => (f64::from(b % 32) - 16.0) / 2.0,
    }
}

fuzz_target!(|data: &[u8]| {
    let whole = Window::rect(-4.0, -3.0, 4.0, 5.0);
    let total = signed_area(&whole.verts);
    let mut pieces = vec![whole];
    for (i, c) in data.chunks_exact(3).take(24).enumerate() {
        let line = Line2 {
            a: coef(c[0]),
            b: coef(c[1]),
            c: coef(c[2]) * 2.0,
        };
        let mut next = Vec::with_capacity(pieces.len() * 2);
        for w in &pieces {
            let (p, n) = split(w, &line, i as u32);
            for part in [p, n] {
                if !part.is_empty() {
                    next.push(part);
                }
            }
        }
        if next.len() > 256 {
            break;
        }
        pieces = next;
    }
    let mut sum = 0.0;
    for w in &pieces {
        assert_eq!(w.verts.len(), w.edges.len());
        assert!(
            w.verts.len() >= 3,
            "a kept piece has {} vertices",
            w.verts.len()
        );
        for p in &w.verts {
            assert!(p.is_finite(), "vertex {p}");
            // Inside, up to the rounding of a crossing point (found by fuzzing: -3 - 4e-16).
            assert!(
                (-4.0 - 1e-9..=4.0 + 1e-9).contains(&p.x)
                    && (-3.0 - 1e-9..=5.0 + 1e-9).contains(&p.y),
                "vertex {p} outside the window"
            );
        }
        let a = signed_area(&w.verts);
        assert!(a >= -1e-12, "clockwise piece, area {a}");
        let n = w.verts.len();
        for k in 0..n {
            let (p, q, r) = (w.verts[k], w.verts[(k + 1) % n], w.verts[(k + 2) % n]);
            let cross = (q - p).perp_dot(r - q);
            assert!(cross >= -1e-9, "reflex corner {cross} in {:?}", w.verts);
        }
        sum += a;
    }
    assert!(
        (sum - total).abs() <= 1e-9 * total,
        "pieces sum to {sum}, the window is {total}"
    );
});
