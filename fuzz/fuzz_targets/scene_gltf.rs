//! glTF 2.0 (JSON or GLB): any bytes give a scene or an error, never a panic. External
//! buffers resolve nowhere (an empty embedded file system), so only data URIs load.
#![no_main]
#[path = "common.rs"]
mod common;
use libfuzzer_sys::fuzz_target;
use scene::source::Source;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let source = Source::Embedded(Default::default());
    common::check_scene(scene::gltf_format::parse(
        data,
        Path::new("fuzz.gltf"),
        &source,
    ));
});
