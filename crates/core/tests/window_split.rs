//! The window kernel (`window::split`) under the fuzz target's invariants, on stable Rust in
//! CI (issue 7): a window cut by lines decoded from small integers (so lines through
//! vertices, parallel, repeated and degenerate lines are common) keeps its area, and every
//! piece is counter-clockwise, convex and inside it.

mod window_check;

use bt_core::window::{split, Line2, Window};
use proptest::prelude::*;
use window_check::check;

#[test]
fn a_degenerate_line_splits_nothing() {
    // Found by the fuzzer (fuzz/regressions/window_split-zero-line.bin): the line
    // 0·u + 0·v + 0 = 0 used to leave both sides empty, losing the window.
    let w = Window::rect(0.0, 0.0, 2.0, 1.0);
    let zero = Line2 {
        a: 0.0,
        b: 0.0,
        c: 0.0,
    };
    let (p, n) = split(&w, &zero, 7);
    assert_eq!(p, w);
    assert!(n.is_empty());
    let data = std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fuzz/regressions/window_split-zero-line.bin"),
    )
    .unwrap();
    check(&data);
    // Found by the fuzzer: a crossing point 4e-16 outside the window, rounding, not a bug;
    // the invariant allows 1e-9.
    let data = std::fs::read(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fuzz/regressions/window_split-rounded-crossing.bin"),
    )
    .unwrap();
    check(&data);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn cut_windows_keep_their_area(data in proptest::collection::vec(any::<u8>(), 0..72)) {
        check(&data);
    }
}
