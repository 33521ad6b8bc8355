//! The error catalogue (issue 7): every case triggers one user-facing error through the
//! `bundletrace` binary and checks that it exits with code 2, without a panic or backtrace,
//! and that its message names the file (and line or element where there is one) and what was
//! expected. `docs/reliability.md` lists the same cases by id; a test checks that it does.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

const SENSOR: &str = r#"<sensor type="perspective"><float name="fov" value="40"/>
<transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
<film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>"#;
const LIGHT: &str = r#"<shape type="sphere"><point name="center" x="0" y="0" z="2"/><float name="radius" value="0.1"/>
<emitter type="area"><rgb name="radiance" value="1,1,1"/></emitter></shape>"#;
const RECT: &str = r#"<shape type="rectangle"><bsdf type="diffuse"/></shape>"#;

/// A Mitsuba scene with `body` in place of the rectangle.
fn xml(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n{SENSOR}\n{body}\n{LIGHT}\n</scene>\n")
}

const TOML_CAMERA: &str =
    "[camera]\nposition = [0, 1, 5]\nlook_at = [0, 0, 0]\nfov = 40\nwidth = 8\nheight = 8\n";
const TOML_REST: &str = "[material.m]\ntype = \"diffuse\"\nreflectance = [0.5, 0.5, 0.5]\n[[mesh]]\npositions = [[-1, 0, -1], [1, 0, -1], [0, 0, 1]]\ntriangles = [[0, 2, 1]]\nmaterial = \"m\"\n[[light]]\ncenter = [0, 2, 0]\nradius = 0.1\nradiance = [1, 1, 1]\n";

const OBJ: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
const PLY_HEAD: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";

/// One catalogue entry: the files to write (name, contents; the first is the scene), extra
/// command-line arguments, and what the message must say besides the scene file's name.
struct Case {
    id: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    args: Vec<&'static str>,
    says: Vec<&'static str>,
    /// The file the message must name, when it is not the scene (an error in a file the
    /// scene refers to names that file).
    names: Option<&'static str>,
}

fn case(id: &'static str, name: &'static str, text: &str, says: &[&'static str]) -> Case {
    Case {
        id,
        files: vec![(name, text.as_bytes().to_vec())],
        args: vec![],
        says: says.to_vec(),
        names: None,
    }
}

/// A PLY file `text`, read through a Mitsuba scene; the message names the PLY file.
fn ply(id: &'static str, text: &str, says: &[&'static str]) -> Case {
    let scene = xml("<shape type=\"ply\"><string name=\"filename\" value=\"m.ply\"/><bsdf type=\"diffuse\"/></shape>");
    Case {
        id,
        files: vec![
            ("s.xml", scene.into_bytes()),
            ("m.ply", text.as_bytes().to_vec()),
        ],
        args: vec![],
        says: says.to_vec(),
        names: Some("m.ply"),
    }
}

/// Command-line arguments on the built-in scene.
fn cli(id: &'static str, args: &[&'static str], says: &[&'static str]) -> Case {
    Case {
        id,
        files: vec![],
        args: args.to_vec(),
        says: says.to_vec(),
        names: None,
    }
}

fn cases() -> Vec<Case> {
    let toml = |s: &str| format!("{TOML_CAMERA}{TOML_REST}{s}");
    vec![
        // The scene file itself.
        case("file-missing", "", "", &["cannot open", "missing.xml"]),
        case("format-unknown", "s.blend", "x", &["unknown scene format", "expected a file ending in .toml"]),
        Case {
            id: "not-utf8",
            files: vec![("s.toml", b"\xff\xfe[camera]\n".to_vec())],
            args: vec![],
            says: vec!["not UTF-8"],
            names: None,
        },
        // Mitsuba 3 XML.
        case("xml-malformed", "s.xml", "<scene><shape>", &["not well-formed XML"]),
        case("xml-root", "s.xml", "<film/>", &["expected <scene>"]),
        case("xml-no-sensor", "s.xml", &format!("<scene version=\"3.0.0\">{RECT}{LIGHT}</scene>"), &["no <sensor>", "expected a perspective sensor"]),
        case("xml-unknown-element", "s.xml", &xml("<volume/>"), &["<volume>", "expected integrator, sensor, shape, bsdf, texture, default, path or include"]),
        case("xml-shape-type", "s.xml", &xml("<shape type=\"hair\"/>"), &["shape type 'hair'", "expected obj, ply, serialized, rectangle, cube, disk, cylinder or sphere"]),
        case("xml-bsdf-type", "s.xml", &xml("<shape type=\"rectangle\"><bsdf type=\"dielectric\"/></shape>"), &["bsdf type 'dielectric'", "expected diffuse, roughconductor, conductor, plastic, roughplastic or twosided"]),
        case("xml-bsdf-ref", "s.xml", &xml("<shape type=\"rectangle\"><ref id=\"nope\"/></shape>"), &["no bsdf with id 'nope'"]),
        case("xml-texture", "s.xml", &xml("<shape type=\"rectangle\"><bsdf type=\"diffuse\"><texture name=\"reflectance\" type=\"bitmap\"/></bsdf></shape>"), &["bitmap texture needs a 'filename'"]),
        case("xml-texture-type", "s.xml", &xml("<shape type=\"rectangle\"><bsdf type=\"diffuse\"><texture name=\"reflectance\" type=\"mesh_attribute\"/></bsdf></shape>"), &["texture type 'mesh_attribute'", "expected bitmap or checkerboard"]),
        case("xml-texture-slot", "s.xml", &xml("<shape type=\"rectangle\"><bsdf type=\"roughplastic\"><texture name=\"alpha\" type=\"checkerboard\"/></bsdf></shape>"), &["'alpha' is a <texture>", "expected <float>"]),
        case("xml-bitmap-broken", "s.xml", &xml("<shape type=\"rectangle\"><bsdf type=\"diffuse\"><texture name=\"reflectance\" type=\"bitmap\"><string name=\"filename\" value=\"s.xml\"/></texture></bsdf></shape>"), &["bitmap", "not a readable PNG or JPEG image"]),
        case("xml-number", "s.xml", &xml("<shape type=\"rectangle\"><bsdf type=\"roughconductor\"><string name=\"material\" value=\"none\"/><float name=\"alpha\" value=\"rough\"/></bsdf></shape>"), &["'rough'", "not a finite number"]),
        case("xml-rgb", "s.xml", &xml("<shape type=\"rectangle\"><bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"1, 2\"/></bsdf></shape>"), &["'1, 2'", "expected <rgb value="]),
        case("xml-transform", "s.xml", &xml("<shape type=\"rectangle\"><transform name=\"to_world\"><shear/></transform><bsdf type=\"diffuse\"/></shape>"), &["<shear>", "expected translate, rotate, scale, matrix or lookat"]),
        case("xml-matrix", "s.xml", &xml("<shape type=\"rectangle\"><transform name=\"to_world\"><matrix value=\"1 2 3\"/></transform><bsdf type=\"diffuse\"/></shape>"), &["expected 16 (or 9) numbers"]),
        case("xml-rotate-axis", "s.xml", &xml("<shape type=\"rectangle\"><transform name=\"to_world\"><rotate angle=\"30\"/></transform><bsdf type=\"diffuse\"/></shape>"), &["<rotate> axis is zero"]),
        case("xml-obj-missing", "s.xml", &xml("<shape type=\"obj\"><string name=\"filename\" value=\"none.obj\"/><bsdf type=\"diffuse\"/></shape>"), &["none.obj", "cannot open"]),
        case("xml-shape-filename", "s.xml", &xml("<shape type=\"obj\"><bsdf type=\"diffuse\"/></shape>"), &["shape 'obj'", "filename"]),
        case("xml-emitter", "s.xml", &xml("<emitter type=\"constant\"/>"), &["emitter type 'constant'", "expected 'area' emitters on shapes"]),
        case("xml-area-no-id", "s.xml", &xml("<emitter type=\"area\"><rgb name=\"radiance\" value=\"1\"/></emitter>"), &["area emitter at the top level needs an 'id'"]),
        case("xml-emission", "s.xml", &xml("<shape type=\"rectangle\"><emitter type=\"area\"><rgb name=\"radiance\" value=\"-1\"/></emitter></shape>"), &["emission", "expected finite values >= 0"]),
        case("xml-parameter", "s.xml", &xml("<shape type=\"rectangle\"><bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"$albedo\"/></bsdf></shape>"), &["parameter '$albedo' has no value"]),
        case("xml-integrator", "s.xml", &xml("<integrator type=\"bdpt\"/>"), &["integrator type 'bdpt'", "expected 'path'"]),
        case("xml-max-depth", "s.xml", &xml("<integrator type=\"path\"><integer name=\"max_depth\" value=\"0\"/></integrator>"), &["max_depth = 0", "expected -1 or a positive integer"]),
        case("xml-film-size", "s.xml", &format!("<scene version=\"3.0.0\">{}{RECT}{LIGHT}</scene>", SENSOR.replace("value=\"8\"/><integer", "value=\"0\"/><integer")), &["film size 0×8", "expected width and height of at least 1"]),
        case("xml-fov-axis", "s.xml", &format!("<scene version=\"3.0.0\">{}{RECT}{LIGHT}</scene>", SENSOR.replace("<transform", "<string name=\"fov_axis\" value=\"z\"/><transform")), &["fov_axis 'z'", "expected x, y, diagonal, smaller or larger"]),
        // TOML.
        case("toml-syntax", "s.toml", "[camera\n", &["s.toml:1:8", "expected `]`"]),
        case("toml-material", "s.toml", &toml("[[mesh]]\npositions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\ntriangles = [[0, 1, 2]]\nmaterial = \"gold\"\n"), &["material 'gold' is not defined", "expected one of the [material.NAME] tables"]),
        case("toml-mesh-source", "s.toml", &toml("[[mesh]]\nmaterial = \"m\"\n"), &["expected either `file` or both `positions` and `triangles`"]),
        case("toml-texture", "s.toml", &toml("[material.t]\ntype = \"diffuse\"\nreflectance_texture = { wrap = \"repeat\" }\n"), &["[material.t]", "a texture needs exactly one of `file` and `checkerboard`"]),
        case("toml-texture-file", "s.toml", &toml("[material.t]\ntype = \"diffuse\"\nreflectance_texture = { file = \"none.png\" }\n"), &["[material.t]", "none.png", "cannot open"]),
        case("toml-light", "s.toml", &toml("[[light]]\ncenter = [0, 2, 0]\nradius = 0.1\n"), &["expected exactly one of `radiance` and `power`"]),
        case("toml-light-radius", "s.toml", &toml("[[light]]\ncenter = [0, 2, 0]\nradius = -1\nradiance = [1, 1, 1]\n"), &["radius -1", "expected a positive radius"]),
        case("toml-index", "s.toml", &toml("[[mesh]]\npositions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]\ntriangles = [[0, 1, 7]]\nmaterial = \"m\"\n"), &["vertex index 7", "there are 3 vertices"]),
        case("toml-fov", "s.toml", &format!("{}{TOML_REST}", TOML_CAMERA.replace("fov = 40", "fov = 200")), &["field of view 200", "expected degrees in (0, 180)"]),
        case("toml-reflectance", "s.toml", &format!("{TOML_CAMERA}{}", TOML_REST.replace("[0.5, 0.5, 0.5]", "[0.5, -1, 0.5]")), &["reflectance", "expected finite values >= 0"]),
        // OBJ and MTL.
        case("obj-statement", "s.obj", &format!("{OBJ}q 1 2\n"), &["s.obj:5", "unknown OBJ statement 'q'"]),
        case("obj-index", "s.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n", &["s.obj:3", "vertex index 9 is out of range"]),
        case("obj-short-face", "s.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", &["s.obj:3", "expected at least 3"]),
        case("obj-no-faces", "s.obj", "v 0 0 0\n", &["has no faces", "expected at least one 'f' line"]),
        case("obj-number", "s.obj", "v 0 zero 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", &["s.obj:1", "'zero' is not a number"]),
        // PLY (through a Mitsuba shape).
        ply("ply-index", &format!("{PLY_HEAD}0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"), &["face 1", "vertex index 5", "below the file's 3 vertices"]),
        ply("ply-truncated", &PLY_HEAD.replace("ascii", "binary_little_endian"), &["element 'vertex'", "truncated"]),
        // glTF.
        case("gltf-json", "s.gltf", "{\"asset\": ", &["not a valid glTF 2.0 file"]),
        case("gltf-no-scene", "s.gltf", "{\"asset\": {\"version\": \"2.0\"}}", &["expected"]),
        case("gltf-uri", "s.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"buffers\": [{\"byteLength\": 4, \"uri\": \"http://example.com/b.bin\"}]}", &["buffer 0", "expected a relative file path or a data URI"]),
        // Command-line options.
        cli("cli-quality", &["--quality", "best"], &["--quality best", "expected low, default, high"]),
        cli("cli-spp", &["--spp", "0"], &["--spp 0", "expected at least 1"]),
        cli("cli-size", &["--width", "100000"], &["--width/--height", "expected 1 to"]),
        cli("cli-aov", &["--aov", "depthx"], &["--aov depthx", "expected one of"]),
        cli("cli-output-format", &["-o", "out.jpg"], &["out.jpg", "expected a file ending in .png, .exr or .pfm"]),
        cli("cli-gamma", &["--gamma", "0"], &["--gamma 0", "expected a positive number"]),
        cli("cli-time-limit", &["--time-limit", "-1"], &["--time-limit", "expected a number of seconds"]),
        cli("cli-max-memory", &["--max-memory", "0.000001"], &["--max-memory"]),
        cli("cli-reference-aov", &["--integrator", "reference", "--aov", "lit"], &["--integrator reference renders only the albedo AOV"]),
        cli("cli-graph-reference", &["--integrator", "reference", "--bundle-graph", "g.dot"], &["--bundle-graph", "reference"]),
    ]
}

#[test]
fn every_catalogued_error_names_the_file_and_what_was_expected() {
    let dir = std::env::temp_dir().join(format!("bt-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut failures = Vec::new();
    for c in cases() {
        let d = dir.join(c.id);
        std::fs::create_dir_all(&d).unwrap();
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_bundletrace"));
        cmd.current_dir(&d).arg("render");
        let scene_name = match c.files.first() {
            Some(("", _)) => {
                cmd.arg(d.join("missing.xml"));
                Some("missing.xml".to_string())
            }
            Some(_) => {
                for (name, bytes) in &c.files {
                    std::fs::write(d.join(name), bytes).unwrap();
                }
                cmd.arg(d.join(c.files[0].0));
                Some(c.names.unwrap_or(c.files[0].0).to_string())
            }
            None => None,
        };
        if !c.args.contains(&"--width") {
            cmd.args(["--width", "8"]);
        }
        cmd.args(&c.args);
        if !c.args.contains(&"-o") {
            cmd.arg("-o").arg(d.join("out.png"));
        }
        let o = cmd.output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr).into_owned();
        let mut wrong = Vec::new();
        if o.status.code() != Some(2) {
            wrong.push(format!("exit code {:?}", o.status.code()));
        }
        if e.contains("panicked") || e.contains("RUST_BACKTRACE") {
            wrong.push("a panic".into());
        }
        if let Some(name) = &scene_name {
            if !e.contains(name.as_str()) {
                wrong.push(format!("no file name '{name}'"));
            }
        }
        for s in &c.says {
            if !e.contains(s) {
                wrong.push(format!("does not say '{s}'"));
            }
        }
        if !wrong.is_empty() {
            failures.push(format!(
                "{}: {} — stderr: {}",
                c.id,
                wrong.join(", "),
                e.trim()
            ));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn the_reliability_page_lists_every_catalogued_error() {
    let doc = std::fs::read_to_string(repo("docs/reliability.md")).unwrap();
    let missing: Vec<&str> = cases()
        .iter()
        .map(|c| c.id)
        .filter(|id| !doc.contains(&format!("`{id}`")))
        .collect();
    assert!(missing.is_empty(), "docs/reliability.md lacks {missing:?}");
}
