//! The window kernel (`window::split`, the exact-sign cut every bundle uses): a window is cut
//! by lines decoded from the input — small integers, so lines through vertices, parallel,
//! repeated and degenerate lines are common — into a set of pieces. The invariants (the
//! pieces' areas sum to the window's, every piece is counter-clockwise, convex and inside
//! the window, no NaN) are shared with the stable property test in CI.
#![no_main]
#[path = "../../crates/core/tests/window_check/mod.rs"]
mod window_check;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| window_check::check(data));
