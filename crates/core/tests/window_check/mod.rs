//! The window kernel's invariants, shared by the property test
//! (`crates/core/tests/window_split.rs`) and the fuzz target
//! (`fuzz/fuzz_targets/window_split.rs`): a window cut by lines decoded from bytes keeps its
//! area, each part of a split lies on its side of the line, and every piece is
//! counter-clockwise, convex and inside it.

use bt_core::window::{signed_area, split, Line2, Window};

/// A line coefficient from a byte: -8..=7 in steps of 1/2, and a few extreme values.
pub fn coef(b: u8) -> f64 {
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

/// Cuts the window by the lines `data` encodes and checks the invariants (panics if one
/// fails).
pub fn check(data: &[u8]) {
    let whole = Window::rect(-4.0, -3.0, 4.0, 5.0);
    let total = signed_area(&whole.verts);
    let mut pieces = vec![whole];
    for (i, c) in data.chunks_exact(3).take(24).enumerate() {
        let line = Line2 {
            a: coef(c[0]),
            b: coef(c[1]),
            c: coef(c[2]) * 2.0,
        };
        let mut next = Vec::new();
        for w in &pieces {
            let (p, n) = split(w, &line, i as u32);
            // Each part lies on its side, up to the rounding of its crossing points (giving
            // a whole window to one side broke this: issue 13, the sliver_pyramid wedge).
            let tol = 1e-9 * (line.a.abs() * 4.0 + line.b.abs() * 5.0 + line.c.abs());
            for (part, sign) in [(&p, 1.0), (&n, -1.0)] {
                for v in &part.verts {
                    assert!(
                        sign * line.eval(*v) >= -tol,
                        "a vertex {v} of the part on the {sign} side of {line:?} is beyond it"
                    );
                }
            }
            next.extend([p, n].into_iter().filter(|x| !x.is_empty()));
        }
        if next.len() > 256 {
            break;
        }
        pieces = next;
    }
    let mut sum = 0.0;
    for w in &pieces {
        assert!(w.verts.len() >= 3 && w.verts.len() == w.edges.len());
        for p in &w.verts {
            // Inside, up to the rounding of a crossing point (the fuzzer found -3 - 4e-16).
            let (x, y) = (p.x, p.y);
            assert!(p.is_finite() && (-4.0 - 1e-9..=4.0 + 1e-9).contains(&x));
            assert!(
                (-3.0 - 1e-9..=5.0 + 1e-9).contains(&y),
                "vertex {p} outside the window"
            );
        }
        let n = w.verts.len();
        for k in 0..n {
            let (p, q, r) = (w.verts[k], w.verts[(k + 1) % n], w.verts[(k + 2) % n]);
            assert!(
                (q - p).perp_dot(r - q) >= -1e-9,
                "reflex corner in {:?}",
                w.verts
            );
        }
        let a = signed_area(&w.verts);
        assert!(a >= -1e-12);
        sum += a;
    }
    assert!(
        (sum - total).abs() <= 1e-9 * total,
        "pieces sum to {sum}, the window is {total}"
    );
}
