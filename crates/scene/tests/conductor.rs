//! Conductor presets: Mitsuba `roughconductor` with `material="Au"` / `"Cu"` against Mitsuba
//! 3.6's own `bsdf.eval` (scalar_rgb; `si.wi` towards the viewer, `wo` towards the light, the
//! value including `cos θ` of `wo`), loaded through the XML loader.

use glam::DVec3;
use scene::{load_scene, Bsdf, Rgb};

type Case = ([f64; 3], [f64; 3], [f64; 3]);

/// The BSDF of a rectangle with a `roughconductor` of `material` and `alpha` (a smooth
/// `conductor` for `alpha` 0), and the loader's warnings.
fn bsdf_and_warnings(material: &str, alpha: f64) -> (Bsdf, Vec<String>) {
    let dir = std::env::temp_dir().join(format!(
        "bt-conductor-{}-{material}-{alpha}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("s.xml");
    std::fs::write(
        &p,
        format!(
            r#"<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
  </sensor>
  <shape type="rectangle"><bsdf type="{kind}"><string name="material" value="{material}"/>
    {alpha}</bsdf></shape>
</scene>"#,
            kind = if alpha > 0.0 {
                "roughconductor"
            } else {
                "conductor"
            },
            alpha = if alpha > 0.0 {
                format!("<float name=\"alpha\" value=\"{alpha}\"/>")
            } else {
                String::new()
            },
        ),
    )
    .unwrap();
    let d = load_scene(&p).unwrap();
    (d.materials[d.meshes[0].material].bsdf.clone(), d.warnings)
}

fn bsdf_of(material: &str, alpha: f64) -> Bsdf {
    bsdf_and_warnings(material, alpha).0
}

fn check(bsdf: &Bsdf, cases: &[Case], label: &str) {
    for (k, &(wi, wo, want)) in cases.iter().enumerate() {
        let (view, light) = (DVec3::from_array(wi), DVec3::from_array(wo));
        let got = bsdf.eval_local(DVec3::Z, light, view) * light.z;
        let want = Rgb::from_array(want);
        let rel = ((got - want) / want).abs().max_element();
        assert!(
            rel < 1e-3,
            "{label} case {k}: {got} vs Mitsuba's {want} ({rel:.1e})"
        );
    }
}

#[test]
fn roughconductor_presets_match_mitsuba() {
    let dirs = [
        (
            [0.29998260736465454, 0.0, 0.9539446234703064],
            [-0.29998260736465454, 0.0, 0.9539446234703064],
        ),
        (
            [0.0, 0.6000000238418579, 0.800000011920929],
            [0.09993007779121399, -0.5496154427528381, 0.8294196128845215],
        ),
        (
            [0.800000011920929, 0.0, 0.6000000238418579],
            [-0.7035264372825623, 0.10050378739833832, 0.7035264372825623],
        ),
        (
            [0.9016243815422058, 0.1001804918050766, 0.42075806856155396],
            [-0.8575365543365479, -0.10088665038347244, 0.504433274269104],
        ),
    ];
    let au = [
        [2.0159335136413574, 1.6724729537963867, 0.6764147877693176],
        [2.155580759048462, 1.7878918647766113, 0.7321951389312744],
        [2.459367275238037, 2.0419259071350098, 0.8709842562675476],
        [4.314741611480713, 3.6193292140960693, 1.7146183252334595],
    ];
    let cu = [
        [7.9413161277771, 5.169958591461182, 4.259500503540039],
        [5.959902763366699, 3.880768299102783, 3.2063164710998535],
        [4.110081195831299, 2.684255361557007, 2.2385172843933105],
        [14.305562019348145, 9.525845527648926, 8.145536422729492],
    ];
    let cases = |v: [[f64; 3]; 4]| -> Vec<Case> {
        dirs.iter().zip(v).map(|(&(a, b), c)| (a, b, c)).collect()
    };
    let gold = bsdf_of("Au", 0.2);
    assert!(matches!(gold, Bsdf::RoughConductor { .. }), "{gold:?}");
    check(&gold, &cases(au), "Au, alpha 0.2");
    check(&bsdf_of("Cu", 0.1), &cases(cu), "Cu, alpha 0.1");
    // `none` is Fresnel = 1: the plain Beckmann model.
    assert!(matches!(bsdf_of("none", 0.1), Bsdf::Beckmann { .. }));
    // Fresnel = 1 for eta 0, k 1; gold's normal-incidence reflectance is gold.
    let one = scene::material::fresnel_conductor(0.3, DVec3::ZERO, DVec3::ONE);
    assert!((one - DVec3::ONE).abs().max_element() < 1e-12);
}

/// A smooth `conductor` with a preset is a mirror whose Fresnel term follows the angle of
/// incidence (no warning), with the preset's complex index; with `none`, a plain mirror.
#[test]
fn a_smooth_conductor_keeps_its_fresnel_term() {
    let (gold, warnings) = bsdf_and_warnings("Au", 0.0);
    let Bsdf::Conductor { specular, eta, k } = gold else {
        panic!("{gold:?}")
    };
    assert_eq!(specular, DVec3::ONE);
    assert!(
        (eta - DVec3::new(0.143_036, 0.375_307, 1.442_045))
            .abs()
            .max_element()
            < 1e-6
    );
    assert!(
        (k - DVec3::new(3.982_997, 2.385_556, 1.603_359))
            .abs()
            .max_element()
            < 1e-6
    );
    assert!(
        !warnings.iter().any(|w| w.contains("Fresnel")),
        "{warnings:?}"
    );
    let (_, f) = gold.coat().unwrap();
    assert!(
        f.eval(0.2).z > f.eval(1.0).z,
        "gold's blue rises towards grazing angles"
    );
    assert!(matches!(bsdf_of("none", 0.0), Bsdf::Mirror { .. }));
}

#[test]
fn an_unknown_conductor_preset_is_an_error_naming_the_presets() {
    let dir = std::env::temp_dir().join(format!("bt-conductor-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("s.xml");
    std::fs::write(
        &p,
        r#"<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="45"/>
    <transform name="to_world"><lookat origin="0,0,5" target="0,0,0" up="0,1,0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film>
  </sensor>
  <shape type="rectangle"><bsdf type="conductor"><string name="material" value="Unobtainium"/></bsdf></shape>
</scene>"#,
    )
    .unwrap();
    let e = load_scene(&p).unwrap_err().to_string();
    assert!(
        e.contains("s.xml:6") && e.contains("'Unobtainium'") && e.contains("Au"),
        "{e}"
    );
}
