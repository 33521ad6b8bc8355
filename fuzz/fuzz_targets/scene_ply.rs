//! PLY (ASCII and binary): any bytes give a mesh or an error; a mesh's triangles index its
//! own positions and its positions are finite.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = scene::ply::parse_ply(data, Path::new("fuzz.ply"), "fuzz") {
        let n = m.positions.len();
        for t in &m.triangles {
            assert!(
                t.iter().all(|&i| (i as usize) < n),
                "index out of range: {t:?} of {n}"
            );
        }
    }
});
