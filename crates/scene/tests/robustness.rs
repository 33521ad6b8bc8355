//! Loaders never panic (issue 7): random bytes, and the public scenes' files with random bytes
//! changed, cut short or spliced, give a scene or an error, and after `validate` any scene is
//! one the renderers accept. The same invariants a fuzzer checks, run by proptest on stable
//! Rust in CI.

use std::path::Path;

use proptest::prelude::*;
use scene::source::Source;

fn repo(p: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

/// A text mutated at a few places: bytes replaced, a cut, a slice repeated.
fn mutate(
    base: &[u8],
    edits: &[(usize, u8)],
    cut: Option<usize>,
    dup: Option<(usize, usize)>,
) -> Vec<u8> {
    let mut b = base.to_vec();
    for &(at, v) in edits {
        if !b.is_empty() {
            let i = at % b.len();
            b[i] = v;
        }
    }
    if let Some((at, len)) = dup {
        if !b.is_empty() {
            let i = at % b.len();
            let j = (i + len % 64).min(b.len());
            let piece = b[i..j].to_vec();
            b.splice(i..i, piece);
        }
    }
    if let Some(c) = cut {
        if !b.is_empty() {
            b.truncate(c % b.len());
        }
    }
    b
}

fn check_text(kind: &str, bytes: &[u8]) {
    let text = String::from_utf8_lossy(bytes);
    let path = repo("scenes/box_in_box/scene.xml");
    let result = match kind {
        "xml" => scene::mitsuba::parse(&text, &path, &Source::Disk),
        "toml" => {
            scene::toml_format::parse(&text, &repo("scenes/examples/box.toml"), &Source::Disk)
        }
        "obj" => scene::obj::parse_obj(&text, Path::new("fuzz.obj"))
            .map(|_| scene::default_scene::load().unwrap()),
        "mtl" => scene::obj::parse_mtl(&text, Path::new("fuzz.mtl"))
            .map(|_| scene::default_scene::load().unwrap()),
        _ => unreachable!(),
    };
    if let Ok(mut d) = result {
        // A loaded scene either validates or says why; a valid one renders a tiny image.
        if d.validate().is_ok() && d.triangle_count() < 10_000 {
            d.camera.width = 4;
            d.camera.height = 4;
            let _ = scene::flat::triangles(&d);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), kind in 0usize..4) {
        check_text(["xml", "toml", "obj", "mtl"][kind], &bytes);
        let _ = scene::ply::parse_ply(&bytes, Path::new("fuzz.ply"), "fuzz");
        // Past the serialized header, into the zlib stream and the offsets at the end.
        let mut s = vec![0x1C, 0x04, 4, 0];
        s.extend(&bytes);
        for index in 0..3 {
            let _ = scene::serialized::parse_serialized(&s, Path::new("fuzz.serialized"), "fuzz", index);
        }
    }

    #[test]
    fn mutated_scene_files_never_panic(
        which in 0usize..4,
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 0..6),
        cut in proptest::option::of(any::<usize>()),
        dup in proptest::option::of((any::<usize>(), any::<usize>())),
    ) {
        let (kind, file) = [
            ("xml", "scenes/cornell/scene.xml"),
            ("xml", "scenes/pillars/scene.xml"),
            ("toml", "scenes/examples/box.toml"),
            ("obj", "scenes/cornell/meshes/tall_block.obj"),
        ][which];
        let base = std::fs::read(repo(file)).unwrap();
        check_text(kind, &mutate(&base, &edits, cut, dup));
    }
}
