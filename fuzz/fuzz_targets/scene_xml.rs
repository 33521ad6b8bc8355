//! Mitsuba 3 XML: any text gives a scene or an error, never a panic. The scene's folder is
//! the Cornell box's, so its mesh references can resolve.
#![no_main]
#[path = "common.rs"]
mod common;
use libfuzzer_sys::fuzz_target;
use scene::source::Source;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let path = common::repo("scenes/cornell/scene.xml");
    common::check_scene(scene::mitsuba::parse(&text, &path, &Source::Disk));
});
