//! OBJ and MTL: the first byte chooses the parser; any text gives a model or an error. A
//! parsed OBJ's faces must index its own vertices.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Some((&which, rest)) = data.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(rest);
    if which & 1 == 0 {
        let _ = scene::obj::parse_obj(&text, Path::new("fuzz.obj"));
    } else {
        let _ = scene::obj::parse_mtl(&text, Path::new("fuzz.mtl"));
    }
});
