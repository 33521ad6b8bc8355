//! The Mitsuba corpus (`scenes/mitsuba_corpus/`, `scenes/mitsuba_cbox/`): which of Mitsuba's own
//! scene files load, and the first thing each of the others needs. The table in
//! `docs/scene-format.md` ("Corpus") says the same; a change in what loads fails here first.

use std::path::PathBuf;

use scene::load_scene;

fn repo(p: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p)
}

/// Each file and what loading it must give: `Ok` (loads, with its emitting meshes) or the
/// first error's telling words.
const CORPUS: &[(&str, Result<usize, &str>)] = &[
    ("scenes/mitsuba_cbox/cbox-rgb.xml", Ok(1)),
    ("scenes/mitsuba_cbox/cbox.xml", Ok(1)),
    ("scenes/mitsuba_cbox/cbox-spectral.xml", Ok(1)),
    (
        "scenes/mitsuba_corpus/docs/scenes/shape_disk.xml",
        Err("include/shape_scene.xml:32: emitter type 'envmap'"),
    ),
    (
        "scenes/mitsuba_corpus/docs/scenes/emitter_spot_no_texture.xml",
        Err("emitter_spot_no_texture.xml:28: emitter type 'constant'"),
    ),
    (
        "scenes/mitsuba_corpus/docs/scenes/shape_sphere_light_mesh.xml",
        Err("shape_sphere_light_mesh.xml:29: emitter type 'constant'"),
    ),
];

#[test]
fn the_corpus_loads_as_the_table_says() {
    for (file, want) in CORPUS {
        let got = load_scene(&repo(file));
        match (want, got) {
            (Ok(emitters), Ok(d)) => {
                let n = d.meshes.iter().filter(|m| m.emission.is_some()).count();
                assert_eq!(n, *emitters, "{file}: emitting meshes");
            }
            (Err(words), Err(e)) => {
                let e = e.to_string();
                assert!(e.contains(words), "{file}: {e}\n  expected: {words}");
            }
            (Ok(_), Err(e)) => panic!("{file} should load: {e}"),
            (Err(words), Ok(_)) => panic!("{file} loads now (expected: {words}): update the table"),
        }
    }
    // The table in the docs lists every file.
    let doc = std::fs::read_to_string(repo("docs/scene-format.md")).unwrap();
    for (file, _) in CORPUS {
        let name = file.rsplit('/').next().unwrap();
        assert!(
            doc.contains(name),
            "docs/scene-format.md, Corpus: {name} is missing"
        );
    }
}
