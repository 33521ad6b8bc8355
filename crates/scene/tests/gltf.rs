//! glTF 2.0 loading: transforms, camera, point lights, materials, and clear errors.

use base64::Engine;
use glam::DVec3;
use scene::{load_scene, Bsdf};

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("bt-gltf-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One triangle (0,0,0), (1,0,0), (0,1,0) with indices, as a base64 buffer.
fn buffer(indices: [u16; 3]) -> String {
    let mut b: Vec<u8> = Vec::new();
    for v in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            b.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in indices {
        b.extend_from_slice(&i.to_le_bytes());
    }
    b.extend_from_slice(&[0, 0]); // pad to 4 bytes
    base64::engine::general_purpose::STANDARD.encode(b)
}

fn gltf(indices: [u16; 3], extra: &str) -> String {
    format!(
        r#"{{
  "asset": {{"version": "2.0"}},
  "extensionsUsed": ["KHR_lights_punctual"],
  "extensions": {{"KHR_lights_punctual": {{"lights": [
    {{"type": "point", "color": [1, 0.5, 0.25], "intensity": 10, "extras": {{"radius": 0.2}}}},
    {{"type": "directional"}}
  ]}}}},
  "scene": 0,
  "scenes": [{{"nodes": [0, 1, 2, 4]}}],
  "nodes": [
    {{"mesh": 0, "translation": [0, 0, -5], "children": [3]}},
    {{"camera": 0, "translation": [0, 0, 2]}},
    {{"extensions": {{"KHR_lights_punctual": {{"light": 0}}}}, "translation": [0, 3, 0]}},
    {{"mesh": 0, "scale": [2, 2, 2]}},
    {{"extensions": {{"KHR_lights_punctual": {{"light": 1}}}}}}
  ],
  "cameras": [{{"type": "perspective", "perspective": {{"yfov": 0.8, "aspectRatio": 2.0, "znear": 0.1}}}}],
  "meshes": [{{"name": "tri", "primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1, "material": 0}}]}}],
  "materials": [{{"name": "gold", "pbrMetallicRoughness": {{"baseColorFactor": [1, 0.8, 0.3, 1], "metallicFactor": 1, "roughnessFactor": 0.5}}, "doubleSided": true}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]}},
    {{"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}}
  ],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 36}},
    {{"buffer": 0, "byteOffset": 36, "byteLength": 6}}
  ],
  "buffers": [{{"byteLength": 44, "uri": "data:application/octet-stream;base64,{}"}}]{extra}
}}"#,
        buffer(indices)
    )
}

#[test]
fn a_small_gltf_loads_with_its_transforms_camera_light_and_material() {
    let dir = scratch("ok");
    let p = dir.join("scene.gltf");
    std::fs::write(&p, gltf([0, 1, 2], "")).unwrap();
    let d = load_scene(&p).unwrap();
    assert_eq!(d.meshes.len(), 2);
    // Node 0 translates by (0, 0, −5); its child scales by 2 on top of that.
    assert_eq!(d.meshes[0].corners(0)[1], DVec3::new(1.0, 0.0, -5.0));
    assert_eq!(d.meshes[1].corners(0)[2], DVec3::new(0.0, 2.0, -5.0));
    // The camera at (0, 0, 2) looks down −Z; yfov 0.8 with aspect 2 → 512 × 256.
    assert_eq!(d.camera.position, DVec3::new(0.0, 0.0, 2.0));
    assert!((d.camera.forward - DVec3::NEG_Z).length() < 1e-12);
    assert_eq!((d.camera.width, d.camera.height), (512, 256));
    assert!((d.camera.tan_half_y() - 0.4f64.tan()).abs() < 1e-6); // yfov is an f32
                                                                  // The point light: radius from extras, L = colour · I / (π r²).
    assert_eq!(d.lights.len(), 1);
    let l = &d.lights[0];
    assert_eq!(l.center, DVec3::new(0.0, 3.0, 0.0));
    assert!((l.radius - 0.2).abs() < 1e-7);
    let want = 10.0 / (std::f64::consts::PI * 0.04);
    assert!(
        (l.radiance.x - want).abs() < 1e-3 * want
            && (l.radiance.y - 0.5 * want).abs() < 1e-3 * want
    );
    // The directional light shines along its node's −Z, irradiance colour · intensity (1, 1).
    assert_eq!(
        d.punctual,
        vec![scene::PunctualLight::Directional {
            direction: DVec3::NEG_Z,
            irradiance: DVec3::ONE
        }]
    );
    // Metallic, rough 0.5: Beckmann with α = 0.25, two-sided.
    let m = &d.materials[d.meshes[0].material];
    assert_eq!(m.name, "gold");
    assert!(m.two_sided);
    match m.bsdf {
        Bsdf::Beckmann { alpha, specular } => {
            assert!((alpha - 0.25).abs() < 1e-9);
            assert!((specular.y - 0.8).abs() < 1e-6);
        }
        ref b => panic!("expected beckmann, got {b:?}"),
    }
}

#[test]
fn broken_gltf_files_say_what_is_wrong() {
    let dir = scratch("bad");
    let cases: Vec<(&str, String, &[&str])> = vec![
        (
            "syntax.gltf",
            "{ not json".into(),
            &["syntax.gltf", "not a valid glTF"],
        ),
        (
            "range.gltf",
            gltf([0, 1, 7], ""),
            &[
                "range.gltf",
                "mesh 'tri' primitive 0",
                "index 7 out of range",
            ],
        ),
        (
            "missing.gltf",
            gltf([0, 1, 2], "").replace(
                &format!("data:application/octet-stream;base64,{}", buffer([0, 1, 2])),
                "nowhere.bin",
            ),
            &["nowhere.bin"],
        ),
        (
            "short.gltf",
            gltf([0, 1, 2], "").replace(r#""byteLength": 44"#, r#""byteLength": 4400"#),
            &["short.gltf", "buffer 0", "expected at least 4400"],
        ),
    ];
    for (name, text, fragments) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let e = load_scene(&p).unwrap_err().to_string();
        for f in fragments {
            assert!(e.contains(f), "{name}: '{e}' does not say '{f}'");
        }
    }
}

/// `emissiveFactor` × `KHR_materials_emissive_strength` makes a primitive an area light.
#[test]
fn emissive_materials_emit() {
    let dir = scratch("emissive");
    let p = dir.join("scene.gltf");
    let text = gltf([0, 1, 2], "").replace(
        r#""doubleSided": true}"#,
        r#""doubleSided": true, "emissiveFactor": [1, 0.5, 0.25], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4}}}"#,
    );
    std::fs::write(&p, text).unwrap();
    let d = load_scene(&p).unwrap();
    assert_eq!(d.meshes[0].emission, Some(DVec3::new(4.0, 2.0, 1.0)));
    // Without the extension, the factor alone.
    let text = gltf([0, 1, 2], "").replace(
        r#""doubleSided": true}"#,
        r#""doubleSided": true, "emissiveFactor": [1, 0.5, 0.25]}"#,
    );
    std::fs::write(&p, text).unwrap();
    let d = load_scene(&p).unwrap();
    assert_eq!(d.meshes[0].emission, Some(DVec3::new(1.0, 0.5, 0.25)));
}
