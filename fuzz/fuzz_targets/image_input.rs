//! Images read by `bundletrace compare`: PFM, OpenEXR and PNG. Any bytes give an image or an
//! error, never a panic, and no allocation beyond the stated pixel limit.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let ext = ["pfm", "exr", "png"][usize::from(which) % 3];
    let dir = std::env::temp_dir();
    let path = dir.join(format!("bundletrace-fuzz-{}.{ext}", std::process::id()));
    std::fs::write(&path, rest).unwrap();
    if let Ok(f) = film::input::read_image(&path) {
        assert_eq!(f.pixels.len(), f.width as usize * f.height as usize);
    }
});
