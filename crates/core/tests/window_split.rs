//! The window kernel (`window::split`) under the fuzz target's invariants, on stable Rust in
//! CI (issue 7): a window cut by lines decoded from small integers (so lines through
//! vertices, parallel, repeated and degenerate lines are common) keeps its area, and every
//! piece is counter-clockwise, convex and inside it.

mod window_check;

use bt_core::window::{signed_area, split, Line2, Window};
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

#[test]
fn a_cluster_of_vertices_is_split_by_what_lies_on_each_side() {
    // From sliver_pyramid (issue 13): a piece left by a fan of needles has five vertices
    // within 1e-12 of the fans' apex, not quite convex; the back wall's edge line through it
    // gives the signs + − + − no convex polygon has. The piece was given whole to the line's
    // negative side, and the part on its positive side (2.6 pixel²) was never confined.
    let p = glam::DVec2::new;
    let w = Window {
        verts: vec![
            p(57.66030491782964, 51.3261115213062),
            p(55.696628094127746, 53.75012076946585),
            p(55.6725643579942, 53.779825616123375),
            p(49.12994718054746, 56.73477998236764),
            p(42.58733000310073, 59.68973434861191),
            p(42.5873300031007, 59.68973434861189),
            p(42.58733000310072, 59.68973434861187),
            p(42.58733000310076, 59.68973434861185),
            p(42.58733000310162, 59.68973434861134),
            p(56.8068990538808, 51.388709065311126),
        ],
        edges: (0..10).collect(),
    };
    let line = Line2 {
        a: -0.0971827289709028,
        b: -0.17000245284700236,
        c: 14.286154198335721,
    };
    let (pos, neg) = split(&w, &line, 99);
    let (a, ap, an) = (
        signed_area(&w.verts),
        signed_area(&pos.verts),
        signed_area(&neg.verts),
    );
    assert!(ap > 1.0 && an > 1.0, "parts {ap} and {an} of {a}");
    assert!((ap + an - a).abs() < 1e-9 * a);
    for v in &pos.verts {
        assert!(line.eval(*v) > -1e-9);
    }
    for v in &neg.verts {
        assert!(line.eval(*v) < 1e-9);
    }
}
