//! The TOML scene format: any text gives a scene or an error, never a panic.
#![no_main]
#[path = "common.rs"]
mod common;
use libfuzzer_sys::fuzz_target;
use scene::source::Source;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    let path = common::repo("scenes/examples/box.toml");
    common::check_scene(scene::toml_format::parse(&text, &path, &Source::Disk));
});
