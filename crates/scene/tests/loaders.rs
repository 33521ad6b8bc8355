//! Every loader: the example scenes load with the right content, and each kind of broken
//! input gives its own error naming the file, the line or element, and what was expected.

use std::path::{Path, PathBuf};

use glam::DVec3;
use scene::{load_scene, Bsdf, SceneError};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

/// A scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bt-loaders-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn error_of(path: &Path) -> SceneError {
    match load_scene(path) {
        Ok(_) => panic!("{} loaded, expected an error", path.display()),
        Err(e) => e,
    }
}

/// Asserts the message names the file and contains every fragment.
fn assert_error(e: &SceneError, file: &str, fragments: &[&str]) {
    let msg = e.to_string();
    assert!(msg.contains(file), "'{msg}' does not name {file}");
    for f in fragments {
        assert!(msg.contains(f), "'{msg}' does not say '{f}'");
    }
}

#[test]
fn public_cornell_scene_loads_with_its_published_geometry() {
    let d = load_scene(&repo("scenes/cornell/scene.xml")).unwrap();
    assert_eq!(d.triangle_count(), 30);
    assert_eq!(d.lights.len(), 1);
    assert_eq!(d.lights[0].center, DVec3::new(278.0, 468.8, 279.6));
    assert_eq!(d.lights[0].radius, 40.0);
    assert_eq!(d.lights[0].radiance, DVec3::new(130.0, 120.0, 100.0));
    assert!((d.camera.fov_x_deg - 39.3076).abs() < 1e-9);
    assert_eq!((d.camera.width, d.camera.height), (256, 256));
    assert_eq!(d.hints.max_bounces, Some(1));
    assert_eq!(d.hints.spp, Some(16));
    // Mitsuba's image right is direction × up: -x for a camera looking along +z.
    assert!((d.camera.right - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
    assert!(
        matches!(d.materials[d.meshes[1].material].bsdf, Bsdf::Diffuse { reflectance } if reflectance == DVec3::new(0.63, 0.065, 0.05))
    );
    // face_normals = true: no vertex normals.
    assert!(d.meshes.iter().all(|m| m.normals.is_none()));
}

#[test]
fn default_scene_is_the_box_in_box_and_matches_its_toml_version() {
    let xml = scene::default_scene::load().unwrap();
    let toml = load_scene(&repo("scenes/examples/box.toml")).unwrap();
    assert_eq!(xml.triangle_count(), 22);
    assert_eq!(xml.triangle_count(), toml.triangle_count());
    assert_eq!(xml.lights, toml.lights);
    assert!((xml.camera.forward - toml.camera.forward).length() < 1e-12);
    assert!((xml.camera.right - toml.camera.right).length() < 1e-12);
    let positions = |d: &scene::SceneDesc| {
        d.meshes
            .iter()
            .flat_map(|m| m.positions.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(positions(&xml), positions(&toml));
}

#[test]
fn obj_scene_gets_materials_a_camera_and_a_light() {
    let dir = scratch("objscene");
    write(&dir, "m.mtl", "newmtl red\nKd 0.8 0.1 0.1\nnewmtl shiny\nKd 0 0 0\nKs 1 1 1\nNs 198\nnewmtl glass_mirror\nKd 1 1 1\n");
    let p = write(
        &dir,
        "m.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nusemtl red\nf 1//1 2//1 3//1 4//1\nusemtl shiny\nf -4 -2 -1\nusemtl glass_mirror\nf 1 2 3\n",
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.triangle_count(), 4);
    assert_eq!(d.materials.len(), 3);
    assert!(matches!(d.materials[0].bsdf, Bsdf::Diffuse { .. }));
    assert!(
        matches!(d.materials[1].bsdf, Bsdf::Beckmann { alpha, .. } if (alpha - 0.1).abs() < 1e-12)
    );
    assert!(matches!(d.materials[2].bsdf, Bsdf::Mirror { .. }));
    assert!(d.meshes[0].normals.is_some());
    assert_eq!(d.lights.len(), 1);
    // The camera sees the centre of the bounds.
    let (u, v) = d.camera.project(DVec3::new(0.5, 0.5, 0.0)).unwrap();
    assert!((u - 256.0).abs() < 1e-6 && (v - 256.0).abs() < 1e-6);
}

#[test]
fn mitsuba_transforms_shapes_and_refs() {
    let dir = scratch("mitsuba-shapes");
    let ply = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
    std::fs::write(dir.join("q.ply"), ply).unwrap();
    let p = write(
        &dir,
        "s.xml",
        r#"<scene version="3.0.0">
  <default name="w" value="64"/>
  <bsdf type="roughconductor" id="metal"><string name="material" value="none"/><float name="alpha" value="0.2"/></bsdf>
  <bsdf type="twosided" id="two"><bsdf type="diffuse"><rgb name="reflectance" value="0.3"/></bsdf></bsdf>
  <sensor type="perspective"><float name="fov" value="45"/><string name="fov_axis" value="y"/>
    <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="$w"/><integer name="height" value="32"/><rfilter type="box"/></film>
  </sensor>
  <shape type="rectangle"><transform name="to_world"><scale value="2"/><rotate x="1" angle="90"/><translate y="-1"/></transform><ref id="metal"/></shape>
  <shape type="cube"><ref id="two"/></shape>
  <shape type="ply"><string name="filename" value="q.ply"/><bsdf type="conductor"><string name="material" value="none"/></bsdf></shape>
  <shape type="sphere"><point name="center" x="0" y="3" z="0"/><float name="radius" value="0.5"/>
    <emitter type="area"><rgb name="radiance" value="1, 2, 3"/></emitter></shape>
</scene>"#,
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.camera.width, 64);
    // fov_axis y: tan(fx/2) = tan(22.5°) · 64/32.
    assert!((d.camera.tan_half_x() - 22.5f64.to_radians().tan() * 2.0).abs() < 1e-12);
    // Rectangle scaled by 2, rotated 90° about x (z=0 plane becomes y=0), moved down by one.
    let r = &d.meshes[0];
    assert!(r
        .positions
        .iter()
        .all(|p| (p.y + 1.0).abs() < 1e-12 && p.x.abs() == 2.0));
    assert!(matches!(d.materials[r.material].bsdf, Bsdf::Beckmann { alpha, .. } if alpha == 0.2));
    assert!(d.materials[d.meshes[1].material].two_sided);
    assert_eq!(d.meshes[1].triangles.len(), 12);
    assert_eq!(d.meshes[2].triangles.len(), 2);
    assert!(matches!(
        d.materials[d.meshes[2].material].bsdf,
        Bsdf::Mirror { .. }
    ));
    assert_eq!(d.lights[0].radiance, DVec3::new(1.0, 2.0, 3.0));
    // The cube faces outward: every triangle's normal points away from the centre.
    let c = &d.meshes[1];
    for t in 0..c.triangles.len() {
        let [a, b, e] = c.corners(t);
        assert!((b - a).cross(e - a).dot(a + b + e) > 0.0);
    }
}

#[test]
fn icosphere_faces_outward() {
    let s = scene::shapes::icosphere("s", 2);
    assert_eq!(s.triangles.len(), 320);
    for t in 0..s.triangles.len() {
        let [a, b, c] = s.corners(t);
        assert!((b - a).cross(c - a).dot(a + b + c) > 0.0);
    }
}

#[test]
fn degenerate_triangles_are_dropped_with_a_warning() {
    let dir = scratch("degenerate");
    let p = write(
        &dir,
        "d.obj",
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 4\n",
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.triangle_count(), 1);
    assert!(d
        .warnings
        .iter()
        .any(|w| w.contains("dropped 1 degenerate")));
}

const SENSOR: &str = r#"<sensor type="perspective"><float name="fov" value="45"/><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film></sensor>"#;

/// A Mitsuba scene of `body` with a small sensor ([`SENSOR`]): the sensor is line 2, `body`
/// starts on line 3.
fn xml_scene(body: &str) -> String {
    format!("<scene version=\"3.0.0\">\n{SENSOR}\n{body}\n</scene>\n")
}

fn xml_error(name: &str, body: &str) -> SceneError {
    let dir = scratch(name);
    let p = write(&dir, "scene.xml", &xml_scene(body));
    error_of(&p)
}

#[test]
fn broken_xml_is_reported_with_its_line() {
    let e = xml_error(
        "malformed",
        "<shape type=\"obj\">\n<string name=\"filename\" value=\"x.obj\">\n</shape>",
    );
    assert_error(&e, "scene.xml", &["not well-formed XML"]);
    assert!(matches!(e.location, scene::Location::LineCol(5, _)), "{e}");
}

#[test]
fn unsupported_plugins_are_named() {
    assert_error(
        &xml_error("shape", "<shape type=\"bsplinecurve\"/>"),
        "scene.xml:3",
        &["shape type 'bsplinecurve' is not supported", "expected obj"],
    );
    assert_error(
        &xml_error(
            "bsdf",
            "<shape type=\"cube\"><bsdf type=\"dielectric\"/></shape>",
        ),
        "scene.xml:3",
        &["bsdf type 'dielectric' is not supported"],
    );
    assert_error(
        &xml_error("emitter", "<emitter type=\"constant\"/>"),
        "scene.xml:3",
        &["emitter type 'constant' is not supported"],
    );
    assert_error(
        &xml_error(
            "mesh-emitter",
            "<shape type=\"cube\"><emitter type=\"point\"/></shape>",
        ),
        "scene.xml:3",
        &["emitter type 'point' inside a shape"],
    );
    assert_error(
        &xml_error("texture", "<texture type=\"bitmap\"/>"),
        "scene.xml:3",
        &["<texture> at the top level needs an 'id'"],
    );
    assert_error(
        &xml_error(
            "texture-type",
            "<shape type=\"cube\"><bsdf type=\"diffuse\"><texture type=\"mesh_attribute\" name=\"reflectance\"/></bsdf></shape>",
        ),
        "scene.xml:3",
        &["texture type 'mesh_attribute' is not supported"],
    );
    assert_error(
        &xml_error(
            "bitmap-file",
            "<shape type=\"cube\"><bsdf type=\"diffuse\"><texture type=\"bitmap\" name=\"reflectance\"><string name=\"filename\" value=\"missing.png\"/></texture></bsdf></shape>",
        ),
        "scene.xml:3",
        &["bitmap", "missing.png", "cannot open"],
    );
}

#[test]
fn missing_references_and_parameters_are_named() {
    assert_error(
        &xml_error("ref", "<shape type=\"cube\"><ref id=\"nope\"/></shape>"),
        "scene.xml:3",
        &["no bsdf with id 'nope'"],
    );
    assert_error(
        &xml_error(
            "param",
            "<shape type=\"sphere\"><float name=\"radius\" value=\"$r\"/></shape>",
        ),
        "scene.xml:3",
        &["'$r' has no value"],
    );
    assert_error(
        &xml_error(
            "file",
            "<shape type=\"obj\"><string name=\"filename\" value=\"missing.obj\"/></shape>",
        ),
        "missing.obj",
        &["cannot open"],
    );
}

#[test]
fn bad_values_say_what_was_expected() {
    assert_error(
        &xml_error("rgb", "<shape type=\"cube\"><bsdf type=\"diffuse\"><rgb name=\"reflectance\" value=\"0.1, x, 0.3\"/></bsdf></shape>"),
        "scene.xml:3",
        &["expected <rgb value=\"r, g, b\"/>"],
    );
    assert_error(&xml_error("angle", "<shape type=\"cube\"><transform name=\"to_world\"><rotate x=\"1\" angle=\"ninety\"/></transform></shape>"), "scene.xml:3", &["'ninety' is not a finite number"]);
    assert_error(&xml_error("radius", "<shape type=\"sphere\"><float name=\"radius\" value=\"0\"/><emitter type=\"area\"/></shape>"), "scene.xml", &["light #1", "expected a positive radius"]);
}

#[test]
fn broken_obj_files_name_the_line() {
    let dir = scratch("obj");
    let e = error_of(&write(&dir, "a.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n"));
    assert_error(
        &e,
        "a.obj:3",
        &["vertex index 3 is out of range", "2 defined so far"],
    );
    let e = error_of(&write(&dir, "b.obj", "v 0 0 0\nv 1 zero 0\n"));
    assert_error(&e, "b.obj:2", &["'zero' is not a number"]);
    let e = error_of(&write(&dir, "c.obj", "v 0 0 0\nv nan 0 0\n"));
    assert_error(&e, "c.obj:2", &["not a finite number"]);
    let e = error_of(&write(&dir, "d.obj", "v 0 0 0\nbogus 1\n"));
    assert_error(&e, "d.obj:2", &["unknown OBJ statement 'bogus'"]);
    let e = error_of(&write(&dir, "e.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n"));
    assert_error(&e, "e.obj:3", &["expected at least 3"]);
    let e = error_of(&write(&dir, "f.obj", "v 0 0 0\n"));
    assert_error(&e, "f.obj", &["no faces"]);
}

#[test]
fn broken_toml_files_name_the_line_or_element() {
    let dir = scratch("toml");
    let cam =
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\nwidth = 8\nheight = 8\n";
    let e = error_of(&write(&dir, "a.toml", &format!("{cam}colour = 3\n")));
    assert_error(&e, "a.toml:7", &["unknown field `colour`"]);
    let e = error_of(&write(&dir, "b.toml", &format!("{cam}[[mesh]]\npositions = [[0,0,0],[1,0,0],[0,1,0]]\ntriangles = [[0,1,2]]\nmaterial = \"nope\"\n")));
    assert_error(
        &e,
        "b.toml",
        &["[[mesh]] #1", "material 'nope' is not defined"],
    );
    let e = error_of(&write(&dir, "c.toml", &format!("{cam}[material.m]\ntype = \"diffuse\"\nreflectance = [1,1,1]\n[[mesh]]\npositions = [[0,0,0],[1,0,0],[0,1,0]]\ntriangles = [[0,1,7]]\nmaterial = \"m\"\n")));
    assert_error(&e, "c.toml", &["triangle 1 uses vertex index 7"]);
    let e = error_of(&write(
        &dir,
        "d.toml",
        &cam.replace("width = 8", "width = 0"),
    ));
    assert_error(
        &e,
        "d.toml",
        &["camera", "expected width and height of at least 1"],
    );
    let e = error_of(&write(
        &dir,
        "e.toml",
        &format!("{cam}[material.m]\ntype = \"glass\"\n"),
    ));
    assert_error(&e, "e.toml:8", &["glass"]);
    let e = error_of(&write(
        &dir,
        "f.toml",
        &format!("{cam}[[light]]\ncenter = [0,0,0]\nradius = 1\n"),
    ));
    assert_error(
        &e,
        "f.toml",
        &["[[light]] #1", "exactly one of `radiance` and `power`"],
    );
    let e = error_of(&write(
        &dir,
        "g.toml",
        &format!("{cam}[[light]]\ncenter = [0,0,0]\nradius = -1\nradiance = [1,1,1]\n"),
    ));
    assert_error(&e, "g.toml", &["light #1", "positive radius"]);
}

#[test]
fn files_that_are_not_scenes_fail_fast() {
    let dir = scratch("notfiles");
    assert_error(&error_of(&dir), "notfiles", &["unknown scene format"]);
    let d2 = dir.join("folder.obj");
    std::fs::create_dir_all(&d2).unwrap();
    assert_error(&error_of(&d2), "folder.obj", &["is a directory"]);
    assert_error(
        &error_of(Path::new("/nonexistent/x.xml")),
        "x.xml",
        &["cannot open"],
    );
    let e = scene::source::Source::Disk
        .read_bytes(Path::new("/dev/zero"))
        .unwrap_err();
    assert!(e.to_string().contains("not a regular file"), "{e}");
}

#[test]
fn broken_ply_files_are_reported() {
    let dir = scratch("ply");
    let err = |bytes: &[u8]| {
        scene::ply::parse_ply(bytes, &dir.join("m.ply"), "m")
            .unwrap_err()
            .to_string()
    };
    assert!(err(b"plx\nend_header\n").contains("expected 'ply'"));
    let header = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    let mut truncated = header.to_vec();
    truncated.extend([0u8; 12]);
    assert!(err(&truncated).contains("truncated"));
    let ascii = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -2\n";
    assert!(err(ascii).contains("vertex index -2"));
    // Found by fuzzing (fuzz/regressions/scene_ply-index-beyond-vertices.ply): a face that
    // indexes past the vertices (here a misspelt vertex element, so none) is an error.
    let no_vertices =
        std::fs::read(repo("fuzz/regressions/scene_ply-index-beyond-vertices.ply")).unwrap();
    let e = err(&no_vertices);
    assert!(
        e.contains("face 1") && e.contains("below the file's 0 vertices"),
        "{e}"
    );
    // Found by fuzzing (fuzz/regressions/scene_ply-empty-element-hang.ply): an element
    // without properties and a count of 10^14 used to spin through 10^14 empty entries.
    let hang = std::fs::read(repo("fuzz/regressions/scene_ply-empty-element-hang.ply")).unwrap();
    let m = scene::ply::parse_ply(&hang, &dir.join("h.ply"), "h").unwrap();
    assert_eq!(m.positions.len(), 3);
}

#[test]
fn power_is_converted_to_radiance() {
    let l = scene::SphereLight {
        center: DVec3::ZERO,
        radius: 0.5,
        radiance: scene::SphereLight::radiance_from_power(DVec3::splat(100.0), 0.5),
    };
    assert!((l.power().x - 100.0).abs() < 1e-9);
    // L = Φ / (4π² r²).
    assert!((l.radiance.x - 100.0 / (4.0 * std::f64::consts::PI.powi(2) * 0.25)).abs() < 1e-12);
}

#[test]
fn the_documented_example_loads() {
    let doc = std::fs::read_to_string(repo("docs/scene-format.md")).unwrap();
    let start = doc.find("```toml\n").unwrap() + "```toml\n".len();
    let end = start + doc[start..].find("```").unwrap();
    let path = repo("docs/example.toml");
    let mut d =
        scene::toml_format::parse(&doc[start..end], &path, &scene::source::Source::Disk).unwrap();
    d.validate().unwrap();
    assert_eq!(d.materials.len(), 5);
    // The checkerboard-textured material and the inline quad's UVs.
    let tiles = d.materials.iter().find(|m| m.name == "tiles").unwrap();
    let t = tiles.textures.reflectance.as_ref().expect("a checkerboard");
    assert_eq!(t.size(), (2, 2));
    assert_eq!(t.transform.0[0][0], 4.0);
    assert_eq!(d.meshes[1].uvs.as_ref().map(Vec::len), Some(4));
    // Two meshes and the emitting quad (an area light).
    assert_eq!(d.meshes.len(), 3);
    assert_eq!(d.meshes.iter().filter(|m| m.emission.is_some()).count(), 1);
    assert_eq!(d.lights.len(), 2);
    assert!(d
        .materials
        .iter()
        .any(|m| matches!(m.bsdf, Bsdf::Facet { sigma, .. } if sigma == 0.2)));
    // The inline quad was rotated by 30° about y and lifted by 0.01.
    assert!(d.meshes[1]
        .positions
        .iter()
        .all(|p| (p.y - 0.01).abs() < 1e-12));
}

/// A Mitsuba `obj` without normals is smooth (angle-weighted vertex normals over the file's
/// shared vertices, as Mitsuba 3 computes them); `face_normals="true"` keeps it flat; the
/// same OBJ loaded on its own stays flat.
#[test]
fn mitsuba_meshes_without_normals_are_smoothed_unless_face_normals() {
    let d = scratch("smooth");
    // A roof: two faces meeting at a ridge along x at 90°.
    write(
        &d,
        "roof.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 1\nv 0 1 1\nv 0 0 2\nv 1 0 2\nf 1 3 2\nf 1 4 3\nf 4 6 3\nf 4 5 6\n",
    );
    let scene = |extra: &str| {
        format!(
            r#"<scene version="3.0.0"><sensor type="perspective"><float name="fov" value="40"/><transform name="to_world"><lookat origin="0.5, 3, 1" target="0.5, 0, 1" up="0, 0, 1"/></transform></sensor>
            <shape type="obj"><string name="filename" value="roof.obj"/>{extra}</shape>
            <shape type="sphere"><point name="center" x="0" y="5" z="0"/><float name="radius" value="0.5"/><emitter type="area"><rgb name="radiance" value="1"/></emitter></shape></scene>"#
        )
    };
    let smooth = load_scene(&write(&d, "smooth.xml", &scene(""))).unwrap();
    let m = &smooth.meshes[0];
    let n = m.normals.as_ref().expect("vertex normals");
    let at = |p: DVec3| n[m.positions.iter().position(|q| *q == p).unwrap()];
    // The ridge vertices see both slopes at equal angles: the normal points up.
    for p in [DVec3::new(1.0, 1.0, 1.0), DVec3::new(0.0, 1.0, 1.0)] {
        assert!((at(p) - DVec3::Y).length() < 1e-12, "{p}: {}", at(p));
    }
    // The eaves see one slope only.
    let slope = DVec3::new(0.0, 1.0, -1.0).normalize();
    assert!(
        (at(DVec3::ZERO) - slope).length() < 1e-12,
        "{}",
        at(DVec3::ZERO)
    );
    let flat = load_scene(&write(
        &d,
        "flat.xml",
        &scene(r#"<boolean name="face_normals" value="true"/>"#),
    ))
    .unwrap();
    assert!(flat.meshes[0].normals.is_none());
    let own = load_scene(&d.join("roof.obj")).unwrap();
    assert!(own.meshes.iter().all(|m| m.normals.is_none()));
}

/// Spectra as wavelength:value lists (Mitsuba's Cornell box, `cbox.xml`): reflectances and a
/// radiance converted to linear sRGB as Mitsuba's RGB variants convert them (its own values,
/// printed by `mi.spectrum_list_to_srgb`), and a bad list named with its line.
#[test]
fn mitsuba_spectra_convert_as_mitsuba_does() {
    let dir = scratch("mitsuba-spectra");
    let p = write(
        &dir,
        "s.xml",
        r#"<scene version="3.0.0">
  <bsdf type="diffuse" id="light"><spectrum name="reflectance" value="400:0.78, 500:0.78, 600:0.78, 700:0.78"/></bsdf>
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/><rfilter type="box"/></film>
  </sensor>
  <shape type="rectangle"><ref id="light"/></shape>
  <shape type="sphere"><point name="center" x="0" y="3" z="0"/><float name="radius" value="0.5"/>
    <emitter type="area"><spectrum name="radiance" value="400:0, 500:8, 600:15.6, 700:18.4"/></emitter></shape>
</scene>"#,
    );
    let d = load_scene(&p).unwrap();
    let Bsdf::Diffuse { reflectance } = d.materials[d.meshes[0].material].bsdf else {
        panic!("not diffuse");
    };
    let near = |a: DVec3, b: [f64; 3]| (0..3).all(|k| (a[k] - b[k]).abs() < 1e-5 * b[k].max(1.0));
    assert!(
        near(
            reflectance,
            [0.776367723941803, 0.7798091173171997, 0.7760289311408997]
        ),
        "{reflectance}"
    );
    let l = d.lights[0].radiance;
    assert!(
        near(l, [20.7108211517334, 10.854641914367676, 2.771151065826416]),
        "{l}"
    );
    let bad = write(
        &dir,
        "bad.xml",
        r#"<scene version="3.0.0">
  <bsdf type="diffuse" id="b">
    <spectrum name="reflectance" value="500:0.5, 400:0.5"/></bsdf>
</scene>"#,
    );
    let e = load_scene(&bad).unwrap_err().to_string();
    assert!(e.contains("bad.xml:3") && e.contains("increase"), "{e}");
}

/// `<include>` (Mitsuba's Cornell box is written with it): the included `<scene>`'s elements
/// are spliced in, paths relative to the scene's folder; an error inside an included file
/// names that file and line; a missing file and a cycle are errors naming the `<include>`.
#[test]
fn mitsuba_includes_splice_in_their_scenes() {
    let dir = scratch("mitsuba-include");
    std::fs::create_dir_all(dir.join("fragments")).unwrap();
    write(
        &dir.join("fragments"),
        "bsdfs.xml",
        r#"<scene version="3.0.0">
  <bsdf type="diffuse" id="grey"><rgb name="reflectance" value="0.25"/></bsdf>
</scene>"#,
    );
    write(
        &dir.join("fragments"),
        "base.xml",
        r#"<scene version="3.0.0">
  <include filename="fragments/bsdfs.xml"/>
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="16"/><integer name="height" value="16"/><rfilter type="box"/></film>
  </sensor>
</scene>"#,
    );
    let p = write(
        &dir,
        "main.xml",
        r#"<scene version="3.0.0">
  <include filename="fragments/base.xml"/>
  <shape type="rectangle"><ref id="grey"/></shape>
  <shape type="sphere"><point name="center" x="0" y="3" z="0"/><float name="radius" value="0.5"/>
    <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
</scene>"#,
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.camera.width, 16);
    assert!(
        matches!(d.materials[d.meshes[0].material].bsdf, Bsdf::Diffuse { reflectance } if reflectance == DVec3::splat(0.25))
    );
    // An error inside the included file names it and its line.
    write(
        &dir.join("fragments"),
        "bsdfs.xml",
        "<scene version=\"3.0.0\">\n\n  <bsdf type=\"plasticky\" id=\"grey\"/>\n</scene>",
    );
    let e = load_scene(&p).unwrap_err().to_string();
    assert!(e.contains("bsdfs.xml:3") && e.contains("plasticky"), "{e}");
    // Missing, and a cycle.
    let m = write(
        &dir,
        "missing.xml",
        "<scene version=\"3.0.0\">\n  <include filename=\"nope.xml\"/>\n</scene>",
    );
    let e = load_scene(&m).unwrap_err().to_string();
    assert!(e.contains("missing.xml:2") && e.contains("nope.xml"), "{e}");
    let c = write(
        &dir,
        "cycle.xml",
        "<scene version=\"3.0.0\">\n  <include filename=\"cycle.xml\"/>\n</scene>",
    );
    let e = load_scene(&c).unwrap_err().to_string();
    assert!(e.contains("cycle.xml") && e.contains("too deep"), "{e}");
}

/// `<path value=…>` (the first error of most of Mitsuba's own scenes before it was read): a
/// folder searched for mesh and included files before the scene's own.
#[test]
fn mitsuba_paths_are_searched_for_files() {
    let dir = scratch("mitsuba-path");
    std::fs::create_dir_all(dir.join("assets/meshes")).unwrap();
    write(
        &dir.join("assets/meshes"),
        "tri.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    let p = write(
        &dir,
        "s.xml",
        r#"<scene version="3.0.0">
  <path value="assets"/>
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film>
  </sensor>
  <shape type="obj"><string name="filename" value="meshes/tri.obj"/></shape>
  <shape type="sphere"><point name="center" x="0" y="3" z="0"/><float name="radius" value="0.5"/>
    <emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
</scene>"#,
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.meshes[0].triangles.len(), 1);
    // Without the <path>, the same file is not found, and the error names it.
    let q = write(
        &dir,
        "t.xml",
        &std::fs::read_to_string(&p)
            .unwrap()
            .replace("<path value=\"assets\"/>", ""),
    );
    let e = load_scene(&q).unwrap_err().to_string();
    assert!(e.contains("tri.obj"), "{e}");
}

/// Mitsuba's own Cornell box as its users write it: the luminaire is an `obj` shape with a
/// `<ref>` to a top-level `area` emitter; it loads as an emitting mesh, its front (the face
/// the emitter lights from) turned down into the box. All three files load.
#[test]
fn mitsuba_area_emitters_on_meshes_emit_from_their_front() {
    for file in ["cbox-rgb.xml", "cbox.xml", "cbox-spectral.xml"] {
        let d = load_scene(&repo(&format!("scenes/mitsuba_cbox/{file}"))).unwrap();
        let lamps: Vec<&scene::Mesh> = d.meshes.iter().filter(|m| m.emission.is_some()).collect();
        assert_eq!(lamps.len(), 1, "{file}");
        assert!(d.lights.is_empty(), "{file}");
        let [a, b, c] = lamps[0].corners(0);
        assert!((b - a).cross(c - a).y < 0.0, "{file}: the front faces down");
        if file == "cbox-rgb.xml" {
            assert_eq!(
                lamps[0].emission,
                Some(DVec3::new(18.387, 10.9873, 2.75357))
            );
        }
    }
    // A nested emitter on a built-in shape; Mitsuba's default radiance is 1.
    let dir = scratch("mitsuba-mesh-emitter");
    let p = write(
        &dir,
        "s.xml",
        &xml_scene(
            r#"  <shape type="disk"><emitter type="area"/></shape>
  <shape type="rectangle"><emitter type="area"><rgb name="radiance" value="0, 0, 0"/></emitter></shape>"#,
        ),
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.meshes[0].emission, Some(DVec3::ONE));
    assert_eq!(d.meshes[0].triangles.len(), 256);
    // Zero radiance emits nothing.
    assert_eq!(d.meshes[1].emission, None);
}

/// TOML meshes take `emission`.
#[test]
fn toml_meshes_may_emit() {
    let dir = scratch("toml-emission");
    let p = write(
        &dir,
        "s.toml",
        r#"[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40
width = 8
height = 8
[material.m]
type = "diffuse"
reflectance = [0.5, 0.5, 0.5]
[[mesh]]
material = "m"
emission = [1, 2, 3]
positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
triangles = [[0, 1, 2]]
"#,
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.meshes[0].emission, Some(DVec3::new(1.0, 2.0, 3.0)));
}

/// An MTL `Ke` makes its faces an area light; then no default sphere light is added.
#[test]
fn obj_ke_materials_emit() {
    let dir = scratch("obj-ke");
    write(
        &dir,
        "m.mtl",
        "newmtl lamp\nKd 0 0 0\nKe 5 4 3\nnewmtl wall\nKd 0.5 0.5 0.5\n",
    );
    let p = write(
        &dir,
        "s.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nusemtl lamp\nf 1 2 3\nusemtl wall\nf 1 3 4\n",
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.meshes[0].emission, Some(DVec3::new(5.0, 4.0, 3.0)));
    assert_eq!(d.meshes[1].emission, None);
    assert!(d.lights.is_empty());
}

/// `roughplastic` with Mitsuba's defaults and named indices of refraction; an unknown name is
/// an error naming the line.
#[test]
fn mitsuba_roughplastic_loads_with_its_defaults_and_named_iors() {
    let d = load_scene(&repo("scenes/mitsuba_cbox/cbox-roughplastic.xml")).unwrap();
    let white = d.materials.iter().find(|m| m.name == "white").unwrap();
    let Bsdf::RoughPlastic {
        alpha,
        eta,
        specular,
        nonlinear,
        ..
    } = white.bsdf
    else {
        panic!("{:?}", white.bsdf)
    };
    assert_eq!(alpha, 0.3);
    assert!((eta - 1.5046 / 1.000277).abs() < 1e-12);
    assert_eq!(specular, DVec3::ONE);
    assert!(!nonlinear);
    let boxes = d.materials.iter().find(|m| m.name == "box").unwrap();
    assert!(
        matches!(boxes.bsdf, Bsdf::RoughPlastic { eta, .. } if (eta - 1.49 / 1.000277).abs() < 1e-12)
    );
    assert_error(
        &xml_error(
            "ior",
            "<shape type=\"cube\"><bsdf type=\"roughplastic\"><string name=\"int_ior\" value=\"unobtainium\"/></bsdf></shape>",
        ),
        "scene.xml:3",
        &["unknown index of refraction 'unobtainium'", "bk7"],
    );
}

/// Smooth `plastic` from Mitsuba (the plastic Cornell box: Mitsuba's defaults and a named
/// index) and from TOML; an index of 1 is an error naming the material, a textured specular
/// reflectance one naming the line.
#[test]
fn plastic_loads_from_mitsuba_and_toml() {
    let d = load_scene(&repo("scenes/mitsuba_cbox/cbox-plastic.xml")).unwrap();
    let white = d.materials.iter().find(|m| m.name == "white").unwrap();
    let Bsdf::Plastic {
        eta,
        specular,
        nonlinear,
        ..
    } = white.bsdf
    else {
        panic!("{:?}", white.bsdf)
    };
    assert!((eta - 1.5046 / 1.000277).abs() < 1e-12);
    assert_eq!(specular, DVec3::ONE);
    assert!(!nonlinear);
    let dir = scratch("plastic");
    let cam =
        "[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\nwidth = 8\nheight = 8\n";
    let mesh = "[[mesh]]\npositions = [[0,0,0],[1,0,0],[0,1,0]]\ntriangles = [[0,1,2]]\nmaterial = \"m\"\n";
    let p = write(
        &dir,
        "a.toml",
        &format!("{cam}[material.m]\ntype = \"plastic\"\nreflectance = [0.5, 0.3, 0.2]\nnonlinear = true\n{mesh}"),
    );
    let d = load_scene(&p).unwrap();
    assert!(matches!(
        d.materials[0].bsdf,
        Bsdf::Plastic { diffuse, nonlinear: true, eta, .. }
            if diffuse == DVec3::new(0.5, 0.3, 0.2) && (eta - 1.49 / 1.000277).abs() < 1e-12
    ));
    let e = error_of(&write(
        &dir,
        "b.toml",
        &format!("{cam}[material.m]\ntype = \"plastic\"\nior = 1.0\n{mesh}"),
    ));
    assert_error(&e, "b.toml", &["[material.m]", "ior = 1"]);
    assert_error(
        &xml_error(
            "plastic-texture",
            "<shape type=\"cube\"><bsdf type=\"plastic\"><texture type=\"checkerboard\" name=\"specular_reflectance\"/></bsdf></shape>",
        ),
        "scene.xml:3",
        &["textured specular_reflectance on plastic is not supported"],
    );
}

/// Mitsuba's `point`, `spot` and `directional` emitters, and TOML's point, spot and directional
/// lights, load as lights without extent.
#[test]
fn punctual_lights_load_from_mitsuba_and_toml() {
    use scene::PunctualLight;
    let dir = scratch("punctual");
    let p = write(
        &dir,
        "s.xml",
        &xml_scene(
            r#"  <shape type="rectangle"/>
  <emitter type="point"><point name="position" x="1" y="2" z="3"/><rgb name="intensity" value="4, 5, 6"/></emitter>
  <emitter type="spot">
    <transform name="to_world"><lookat origin="0,3,0" target="0,0,0" up="0,0,1"/></transform>
    <float name="cutoff_angle" value="30"/><rgb name="intensity" value="2"/>
  </emitter>
  <emitter type="directional"><vector name="direction" x="0" y="-1" z="0"/><rgb name="irradiance" value="0.5"/></emitter>"#,
        ),
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.punctual.len(), 3);
    assert_eq!(
        d.punctual[0],
        PunctualLight::Point {
            position: DVec3::new(1.0, 2.0, 3.0),
            intensity: DVec3::new(4.0, 5.0, 6.0)
        }
    );
    let PunctualLight::Spot {
        position,
        axis,
        beam_width,
        cutoff,
        ..
    } = d.punctual[1]
    else {
        panic!("{:?}", d.punctual[1])
    };
    assert!((position - DVec3::new(0.0, 3.0, 0.0)).length() < 1e-12);
    assert!((axis - DVec3::NEG_Y).length() < 1e-12);
    assert!((cutoff - 30f64.to_radians()).abs() < 1e-12);
    assert!((beam_width - 22.5f64.to_radians()).abs() < 1e-12);
    assert!(
        matches!(d.punctual[2], PunctualLight::Directional { direction, .. } if direction == DVec3::NEG_Y)
    );
    let t = write(
        &dir,
        "s.toml",
        r#"[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40
width = 8
height = 8
[material.m]
type = "diffuse"
reflectance = [0.5, 0.5, 0.5]
[[mesh]]
material = "m"
positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
triangles = [[0, 1, 2]]
[[point_light]]
position = [0, 2, 0]
intensity = [1, 1, 1]
[[spot_light]]
position = [0, 2, 0]
look_at = [0, 0, 0]
intensity = [1, 1, 1]
cutoff = 40
[[directional_light]]
direction = [0, -2, 0]
irradiance = [1, 1, 1]
"#,
    );
    let d = load_scene(&t).unwrap();
    assert_eq!(d.punctual.len(), 3);
    // Directions are made unit by validation.
    assert!(
        matches!(d.punctual[2], PunctualLight::Directional { direction, .. } if direction == DVec3::NEG_Y)
    );
    let bad = write(
        &dir,
        "bad.toml",
        &std::fs::read_to_string(&t)
            .unwrap()
            .replace("cutoff = 40", "cutoff = 400"),
    );
    let e = load_scene(&bad).unwrap_err().to_string();
    assert!(
        e.contains("punctual light #2") && e.contains("cutoff"),
        "{e}"
    );
}

/// Mitsuba's `serialized` meshes (zlib-compressed, several per file), by `shape_index`.
#[test]
fn mitsuba_serialized_meshes_load() {
    use std::io::Write;
    let dir = scratch("serialized");
    // Two meshes: a triangle, then a quad (single precision, version 4), and the offsets.
    let record = |positions: &[[f32; 3]], tris: &[[u32; 3]]| {
        let mut body = Vec::new();
        body.extend(0x1000u32.to_le_bytes());
        body.extend(b"part\0");
        body.extend((positions.len() as u64).to_le_bytes());
        body.extend((tris.len() as u64).to_le_bytes());
        for p in positions.iter().flatten() {
            body.extend(p.to_le_bytes());
        }
        for i in tris.iter().flatten() {
            body.extend(i.to_le_bytes());
        }
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(&body).unwrap();
        let mut out = vec![0x1C, 0x04, 4, 0];
        out.extend(z.finish().unwrap());
        out
    };
    let a = record(
        &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        &[[0, 1, 2]],
    );
    let b = record(
        &[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        &[[0, 1, 2], [0, 2, 3]],
    );
    let mut file = a.clone();
    file.extend(&b);
    file.extend(0u64.to_le_bytes());
    file.extend((a.len() as u64).to_le_bytes());
    file.extend(2u32.to_le_bytes());
    std::fs::write(dir.join("m.serialized"), file).unwrap();
    let p = write(
        &dir,
        "s.xml",
        &xml_scene(
            r#"  <shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shape_index" value="1"/></shape>
  <shape type="serialized"><string name="filename" value="m.serialized"/></shape>"#,
        ),
    );
    let d = load_scene(&p).unwrap();
    assert_eq!(d.meshes[0].triangles.len(), 2);
    assert_eq!(d.meshes[1].triangles.len(), 1);
    // No normals in the file: smoothed, as Mitsuba does.
    assert!(d.meshes[0].normals.is_some());
    let bad = write(
        &dir,
        "bad.xml",
        &std::fs::read_to_string(&p)
            .unwrap()
            .replace("value=\"1\"", "value=\"5\""),
    );
    let e = load_scene(&bad).unwrap_err().to_string();
    assert!(e.contains("shape_index 5") && e.contains("holds 2"), "{e}");
}

/// `<spectrum filename=...>`: a Mitsuba `.spd` file converts as the same list given inline.
#[test]
fn mitsuba_spectrum_files_convert_as_inline_lists() {
    let dir = scratch("spd");
    write(
        &dir,
        "lamp.spd",
        "# Mitsuba spectrum file\n400 0\n500 8\n600 15.6\n700 18.4\n",
    );
    write(&dir, "bad.spd", "400 0\n500\n");
    let scene_with = |radiance: &str| {
        xml_scene(&format!(
            r#"<shape type="rectangle"><emitter type="area">{radiance}</emitter></shape>"#
        ))
    };
    let file = write(
        &dir,
        "f.xml",
        &scene_with(r#"<spectrum name="radiance" filename="lamp.spd"/>"#),
    );
    let inline = write(
        &dir,
        "i.xml",
        &scene_with(r#"<spectrum name="radiance" value="400:0, 500:8, 600:15.6, 700:18.4"/>"#),
    );
    let a = load_scene(&file).unwrap().meshes[0].emission;
    let b = load_scene(&inline).unwrap().meshes[0].emission;
    assert!(a.is_some() && a == b, "{a:?} vs {b:?}");
    let bad = write(
        &dir,
        "b.xml",
        &scene_with(r#"<spectrum name="radiance" filename="bad.spd"/>"#),
    );
    let e = load_scene(&bad).unwrap_err().to_string();
    assert!(
        e.contains("bad.spd:2") && e.contains("expected a wavelength and a value"),
        "{e}"
    );
}

/// Mitsuba's `cylinder`: an open tube from `p0` to `p1`, tessellated, facing outward.
#[test]
fn mitsuba_cylinders_are_tessellated_tubes() {
    let dir = scratch("cylinder");
    let p = write(
        &dir,
        "s.xml",
        &xml_scene(
            r#"  <shape type="cylinder"><point name="p0" x="1" y="0" z="0"/><point name="p1" x="1" y="2" z="0"/>
    <float name="radius" value="0.5"/></shape>"#,
        ),
    );
    let d = load_scene(&p).unwrap();
    let m = &d.meshes[0];
    assert_eq!(m.triangles.len(), 256);
    for q in &m.positions {
        let r = ((q.x - 1.0).powi(2) + q.z.powi(2)).sqrt();
        assert!(
            (r - 0.5).abs() < 1e-12 && (q.y.abs() < 1e-12 || (q.y - 2.0).abs() < 1e-12),
            "{q}"
        );
    }
    for t in 0..m.triangles.len() {
        let [a, b, c] = m.corners(t);
        let centre = (a + b + c) / 3.0;
        let out = DVec3::new(centre.x - 1.0, 0.0, centre.z);
        assert!(
            (b - a).cross(c - a).dot(out) > 0.0,
            "triangle {t} faces inward"
        );
    }
}

/// Texture coordinates as Mitsuba reads them: an OBJ's `vt` turned upside down per corner
/// (each face of `scenes/textures/box.obj` maps the whole image once), and every triangle of
/// the textured scene gets an affine map that reproduces its corners' coordinates.
#[test]
fn texture_coordinates_follow_their_corners() {
    let d = load_scene(&repo("scenes/textures/textured.xml")).unwrap();
    let box_mesh = d
        .meshes
        .iter()
        .find(|m| m.name.contains("box.obj"))
        .expect("the box");
    let uvs = box_mesh.uvs.as_ref().expect("vt read");
    assert_eq!(uvs.len(), 20, "one vertex per distinct (position, vt) pair");
    let flat = scene::flat::triangles(&d);
    for (k, t) in flat.iter().enumerate() {
        let map = t.uv.as_ref().expect("textured triangles have a map");
        let mesh = d.meshes.iter().scan(0, |s, m| {
            let r = (*s, m);
            *s += m.triangles.len();
            Some(r)
        });
        for (start, m) in mesh {
            if k >= start && k < start + m.triangles.len() {
                let idx = m.triangles[k - start];
                for (c, &i) in idx.iter().enumerate() {
                    let want = match &m.uvs {
                        Some(u) => u[i as usize],
                        None => continue,
                    };
                    let got = map.at(t.v[c]);
                    assert!(
                        (got - want).length() < 1e-9,
                        "triangle {k} corner {c}: {got} vs {want}"
                    );
                }
            }
        }
    }
    let front: Vec<_> = (0..box_mesh.positions.len())
        .filter(|&i| uvs[i] == glam::DVec2::new(0.0, 1.0))
        .collect();
    assert_eq!(
        front.len(),
        5,
        "vt (0, 0) flipped, at five distinct corners"
    );
}

/// glTF textures: the embedded images with their samplers (nearest and repeating; bilinear,
/// clamped in s and mirrored in t), `KHR_texture_transform`, the base colour factor as the
/// texture's scale, and a metallic-roughness map as Beckmann α = (G · roughnessFactor)².
#[test]
fn gltf_textures_keep_their_samplers_and_transforms() {
    use scene::texture::{Filter, Wrap};
    let d = load_scene(&repo("scenes/textures/textured.gltf")).unwrap();
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    let tiles = d.materials.iter().find(|m| m.name == "tiles").unwrap();
    let t = tiles
        .textures
        .reflectance
        .as_ref()
        .expect("base colour texture");
    assert_eq!(
        (t.filter, t.wrap, t.size()),
        (Filter::Nearest, [Wrap::Repeat; 2], (16, 16))
    );
    // translation · rotation(0.3) · scale(3): the first row is (3 cos 0.3, 3 sin 0.3, 0.1).
    let [a, _] = t.transform.0;
    assert!(
        (a[0] - 3.0 * 0.3f64.cos()).abs() < 1e-6 && (a[2] - 0.1).abs() < 1e-7,
        "{a:?}"
    );
    let ramp = d.materials.iter().find(|m| m.name == "ramp").unwrap();
    let r = ramp.textures.reflectance.as_ref().unwrap();
    assert_eq!(
        (r.filter, r.wrap),
        (Filter::Bilinear, [Wrap::Clamp, Wrap::Mirror])
    );
    assert!((r.scale - DVec3::splat(0.9)).length() < 1e-6);
    let brushed = d.materials.iter().find(|m| m.name == "brushed").unwrap();
    assert!(matches!(brushed.bsdf, Bsdf::Beckmann { .. }));
    assert!(brushed.textures.specular.is_some() && brushed.textures.reflectance.is_none());
    let alpha = brushed.textures.alpha.as_ref().unwrap();
    assert_eq!((alpha.channel, alpha.squared), (1, true));
    // Texel (3, 0) has G = 40 + 75 = 115: α = (115/255)².
    let g = alpha.texture.texel(3, 0).y;
    assert!((alpha.of(alpha.texture.texel(3, 0)) - g * g).abs() < 1e-12);
    assert!((g - 115.0 / 255.0).abs() < 1e-6);
    assert!(d.meshes.iter().all(|m| m.uvs.is_some()));
}

/// OBJ `map_Kd`: the image next to the MTL file textures the diffuse colour; a missing one is
/// named in a warning and `Kd` is used.
#[test]
fn obj_map_kd_textures_the_diffuse_colour() {
    let dir = scratch("map-kd");
    image::RgbImage::from_pixel(2, 2, image::Rgb([255, 0, 0]))
        .save(dir.join("red.png"))
        .unwrap();
    write(
        &dir,
        "m.mtl",
        "newmtl a\nKd 0.5 0.5 0.5\nmap_Kd -s 1 1 1 red.png\nnewmtl b\nmap_Kd gone.png\n",
    );
    let obj = write(
        &dir,
        "m.obj",
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nusemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 1/1 3/3 2/2\n",
    );
    let d = load_scene(&obj).unwrap();
    let a = d.materials.iter().find(|m| m.name == "a").unwrap();
    let t = a.textures.reflectance.as_ref().expect("map_Kd read");
    assert_eq!(t.texel(0, 0), DVec3::new(1.0, 0.0, 0.0));
    assert!(
        d.warnings.iter().any(|w| w.contains("gone.png")),
        "{:?}",
        d.warnings
    );
    assert!(d.meshes.iter().all(|m| m.uvs.is_some()));
}

/// Corners are shared within a part exactly where they name the same position, texture
/// coordinate and normal: a bare position used by two materials is a vertex in each, one used
/// bare and with a normal in one part is two vertices there.
#[test]
fn obj_parts_share_vertices_by_what_the_corners_name() {
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\n\
                usemtl a\nf 1 2 3\nf 2 4 3\n\
                usemtl b\nf 2 4 3\n\
                usemtl a\nf 1//1 2//1 3//1\nf 1 3 2\n";
    let obj = scene::obj::parse_obj(text, Path::new("parts.obj")).unwrap();
    let by = |m: &str| {
        let p = obj
            .parts
            .iter()
            .find(|p| p.material.as_deref() == Some(m))
            .unwrap();
        &p.mesh
    };
    let (a, b) = (by("a"), by("b"));
    // a: four bare vertices, then three with the normal.
    assert_eq!(a.positions.len(), 7);
    assert_eq!(
        a.triangles,
        vec![[0, 1, 2], [1, 3, 2], [4, 5, 6], [0, 2, 1]]
    );
    assert_eq!(a.positions[4..], a.positions[..3]);
    // b: its own three vertices, in the order first used.
    assert_eq!(
        b.positions,
        vec![DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y]
    );
    assert_eq!(b.triangles, vec![[0, 1, 2]]);
    // Every corner is at the position its face names.
    let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
    assert_eq!(
        a.triangles[1].map(|i| a.positions[i as usize]),
        [p[1], p[3], p[2]]
    );
}

/// Large OBJ files are read in parallel runs of lines: errors still name their line, and the
/// first error in the file is the one reported, whichever run finds it first.
#[test]
fn long_obj_files_name_the_line_of_the_first_error() {
    let dir = scratch("long_obj");
    let verts = "v 0 0 0\nv 1 0 0\nv 0 1 0\n".repeat(40_000); // 120,000 lines, ~1 MB
    let e = error_of(&write(&dir, "a.obj", &format!("{verts}f 1 2 3\nv 1 x 0\n")));
    assert_error(&e, "a.obj:120002", &["'x' is not a number"]);
    let half = "v 0 0 0\n".repeat(60_000);
    let e = error_of(&write(
        &dir,
        "b.obj",
        &format!("{half}f 1 2 60001\n{half}v 1 x 0\n"),
    ));
    assert_error(&e, "b.obj:60001", &["vertex index 60001 is out of range"]);
    // Windows line ends, faces spread over every run.
    let soup: String = (0..40_000)
        .map(|i| format!("v {i} 0 0\r\nv {i} 1 0\r\nv {i} 0 1\r\nf -3 -2 -1\r\n"))
        .collect();
    let obj = scene::obj::parse_obj(&soup, Path::new("c.obj")).unwrap();
    let m = &obj.parts[0].mesh;
    assert_eq!((m.positions.len(), m.triangles.len()), (120_000, 40_000));
    assert_eq!(m.positions[3 * 39_999 + 2], DVec3::new(39_999.0, 0.0, 1.0));
    assert_eq!(m.triangles[39_999], [119_997, 119_998, 119_999]);
}

/// A TOML mesh `file` is read by its extension: OBJ or PLY (the same quad either way);
/// anything else is an error naming the mesh.
#[test]
fn toml_mesh_files_are_obj_or_ply() {
    let dir = scratch("toml_mesh_files");
    let ply = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
    std::fs::write(dir.join("q.PLY"), ply).unwrap();
    write(
        &dir,
        "q.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n",
    );
    write(&dir, "q.stl", "solid q\n");
    let scene = |file: &str| {
        format!("[camera]\nposition = [0, 0, 5]\nlook_at = [0, 0, 0]\nfov = 40\nwidth = 8\nheight = 8\n[material.m]\ntype = \"diffuse\"\nreflectance = [1, 1, 1]\n[[mesh]]\nfile = \"{file}\"\nmaterial = \"m\"\n[[light]]\ncenter = [0, 0, 3]\nradius = 0.5\nradiance = [1, 1, 1]\n")
    };
    let quad = |file: &str| {
        let d = load_scene(&write(&dir, "s.toml", &scene(file))).unwrap();
        let m = &d.meshes[0];
        let corners: Vec<[DVec3; 3]> = m
            .triangles
            .iter()
            .map(|t| t.map(|i| m.positions[i as usize]))
            .collect();
        corners
    };
    assert_eq!(quad("q.PLY"), quad("q.obj"));
    assert_eq!(quad("q.obj").len(), 2);
    let e = error_of(&write(&dir, "s.toml", &scene("q.stl")));
    assert_error(
        &e,
        "s.toml",
        &["[[mesh]] #1", "'q.stl'", "expected a .obj or .ply file"],
    );
}
