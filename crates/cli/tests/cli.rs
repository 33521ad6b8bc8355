//! End-to-end tests of the `bundletrace` binary: what a user types, what they get back.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bundletrace"))
}

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bt-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A user error: exit code 2, one message, no panic or backtrace.
fn assert_user_error(o: &Output, fragments: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {e}");
    assert!(
        !e.contains("panicked") && !e.contains("RUST_BACKTRACE"),
        "{e}"
    );
    for f in fragments {
        assert!(e.contains(f), "'{e}' does not say '{f}'");
    }
}

#[test]
fn render_without_a_scene_writes_the_default_scene_as_png() {
    let dir = scratch("default");
    let out = dir.join("render.png");
    let stats = dir.join("stats.json");
    let lit = dir.join("lit.png");
    let o = bin()
        .args(["render", "--width", "64", "-q", "--aov", "lit", "-o"])
        .arg(&lit)
        .arg("-o")
        .arg(&out)
        .arg("--stats")
        .arg(&stats)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 64));
    let first = *img.get_pixel(0, 0);
    assert!(img.pixels().any(|p| *p != first), "all pixels are equal");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["triangles"], 22);
    // The bundle integrator is the default, and the default scene has soft shadows: fully
    // lit, penumbra and umbra bundles all occur.
    assert_eq!(s["integrator"], "bundle");
    let l = &s["light_bundles"];
    assert!(l["area_fully_lit"].as_u64().unwrap() > 0, "{l}");
    assert!(l["area_penumbra"].as_u64().unwrap() > 0, "{l}");
    assert!(l["shading_points"].as_u64().unwrap() >= 64 * 64 / 2, "{l}");
    let lit = image::open(&lit).unwrap().to_rgb8();
    // Gamma-encoded class colours: gold (lit), red (penumbra), dark blue (umbra).
    let count = |f: &dyn Fn(&image::Rgb<u8>) -> bool| lit.pixels().filter(|p| f(p)).count();
    assert!(
        count(&|p| p[0] > 240 && p[1] > 200 && p[2] < 150) > 100,
        "lit pixels"
    );
    assert!(
        count(&|p| p[0] > 200 && p[1] < 130 && p[2] < 130) > 10,
        "penumbra pixels"
    );
    assert!(
        count(&|p| p[0] < 100 && p[1] < 100 && p[2] > 110) > 10,
        "umbra pixels"
    );
}

#[test]
fn reference_integrator_reports_its_samples() {
    let dir = scratch("reference");
    let stats = dir.join("stats.json");
    let o = bin()
        .args([
            "render",
            "--integrator",
            "reference",
            "--spp",
            "4",
            "--width",
            "32",
            "-q",
        ])
        .arg("-o")
        .arg(dir.join("r.png"))
        .arg("--stats")
        .arg(&stats)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["integrator"], "reference");
    assert_eq!(s["spp"], 4);
}

#[test]
fn render_writes_every_requested_format() {
    let dir = scratch("formats");
    let o = bin()
        .arg("render")
        .arg(repo("scenes/cornell/scene.xml"))
        .args(["--spp", "2", "--width", "32", "-q"])
        .arg("-o")
        .arg(dir.join("a.png"))
        .arg("-o")
        .arg(dir.join("a.exr"))
        .arg("-o")
        .arg(dir.join("a.pfm"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["a.png", "a.exr", "a.pfm"] {
        assert!(std::fs::metadata(dir.join(f)).unwrap().len() > 100, "{f}");
    }
    let pfm = std::fs::read(dir.join("a.pfm")).unwrap();
    assert!(pfm.starts_with(b"PF\n32 32\n-1.0\n"));
}

#[test]
fn bad_render_options_are_named() {
    let o = bin()
        .args(["render", "--quality", "best", "-o", "/tmp/never.png"])
        .output()
        .unwrap();
    assert_user_error(&o, &["--quality best", "low, default, high"]);
    let o = bin()
        .args(["render", "--quality", "1,2,3,4", "-o", "/tmp/never.png"])
        .output()
        .unwrap();
    assert_user_error(&o, &["--quality 1,2,3,4", "SIDES 3–4096"]);
    let o = bin()
        .args([
            "render",
            "--integrator",
            "bundle",
            "--aov",
            "shiny",
            "-o",
            "/tmp/never.png",
        ])
        .output()
        .unwrap();
    assert_user_error(
        &o,
        &[
            "--aov shiny",
            "albedo, normal, depth, coverage, bundles, shadow, lit",
        ],
    );
    let o = bin()
        .args([
            "render",
            "--integrator",
            "reference",
            "--aov",
            "depth",
            "-o",
            "/tmp/never.png",
        ])
        .output()
        .unwrap();
    assert_user_error(&o, &["reference renders only the albedo AOV"]);
}

#[test]
fn bundle_aovs_are_written_to_their_outputs() {
    let dir = scratch("aovs");
    let stats = dir.join("s.json");
    let o = bin()
        .arg("render")
        .arg(repo("scenes/cornell/scene.xml"))
        .args([
            "--width", "64", "-q", "--aov", "albedo", "--aov", "bundles", "--aov", "coverage",
        ])
        .arg("-o")
        .arg(dir.join("a.exr"))
        .arg("-o")
        .arg(dir.join("b.png"))
        .arg("-o")
        .arg(dir.join("c.pfm"))
        .arg("--stats")
        .arg(&stats)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let b = image::open(dir.join("b.png")).unwrap().to_rgb8();
    assert_eq!(b.dimensions(), (64, 64));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(s["integrator"], "bundle");
    assert!(s["camera_bundles"]["confined"].as_u64().unwrap() > 30);
    assert!(s["bsp"]["nodes"].as_u64().unwrap() > 0);
    for stage in ["load", "bsp", "render", "output"] {
        assert!(s["time_s"][stage].is_number(), "{stage}");
    }
    assert!(std::fs::metadata(dir.join("a.exr")).unwrap().len() > 100);
    assert!(std::fs::metadata(dir.join("c.pfm")).unwrap().len() > 64 * 64 * 12);
}

#[test]
fn bad_input_is_one_clear_message_with_exit_code_2() {
    let dir = scratch("bad");
    let broken = dir.join("broken.obj");
    std::fs::write(&broken, "v 0 0 0\nf 1 2 3\n").unwrap();
    assert_user_error(
        &bin().arg("render").arg(&broken).output().unwrap(),
        &["broken.obj:2", "out of range"],
    );
    assert_user_error(
        &bin()
            .args(["render", "/nonexistent/scene.xml"])
            .output()
            .unwrap(),
        &["scene.xml", "cannot open"],
    );
    assert_user_error(
        &bin().args(["render", "-o", "out.jpg"]).output().unwrap(),
        &["out.jpg", "expected a file ending in .png"],
    );
    assert_user_error(
        &bin().args(["render", "--spp", "0"]).output().unwrap(),
        &["--spp 0"],
    );
    assert_user_error(
        &bin().args(["render", "--width", "0"]).output().unwrap(),
        &["--width/--height"],
    );
    assert_user_error(
        &bin().args(["render", "--bogus"]).output().unwrap(),
        &["--bogus"],
    );
}

#[test]
fn info_describes_a_scene() {
    let o = bin()
        .arg("info")
        .arg(repo("scenes/cornell/scene.xml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("triangles: 30"), "{s}");
    assert!(s.contains("lights:    1"), "{s}");
}

#[test]
fn compare_gives_known_figures_and_a_difference_image() {
    let dir = scratch("compare");
    let pfm = |name: &str, px: &[[f32; 3]]| {
        let p = dir.join(name);
        let mut bytes = b"PF\n2 1\n-1.0\n".to_vec();
        for v in px.iter().flatten() {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        std::fs::write(&p, bytes).unwrap();
        p
    };
    let a = pfm("a.pfm", &[[0.5, 0.5, 0.5], [1.0, 1.0, 1.0]]);
    let b = pfm("b.pfm", &[[0.5, 0.5, 0.5], [0.0, 0.0, 0.0]]);
    let diff = dir.join("d.png");
    let o = bin()
        .arg("compare")
        .arg(&a)
        .arg(&b)
        .arg("--json")
        .arg("-o")
        .arg(&diff)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // One of two pixels differs by 1 in every channel: RMSE √(1/2), max 1.
    assert!(
        (s["rmse"].as_f64().unwrap() - 0.5f64.sqrt()).abs() < 1e-9,
        "{s}"
    );
    assert_eq!(s["max_abs"], 1.0);
    assert_eq!(s["pixels"], 2);
    let d = image::open(&diff).unwrap().to_rgb8();
    assert_eq!(d.get_pixel(0, 0).0, [0, 0, 0]);
    assert_eq!(d.get_pixel(1, 0).0, [255, 255, 255]);
    // Masking the bright reference pixel (grown by 0) leaves only the equal one.
    let o = bin()
        .arg("compare")
        .arg(&b)
        .arg(&a)
        .args(["--json", "--mask-above", "0.9", "--mask-grow", "0"])
        .output()
        .unwrap();
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["rmse"], 0.0);
    assert_eq!(s["pixels"], 1);
    // Bad input: sizes, formats, files.
    let short = dir.join("short.pfm");
    std::fs::write(&short, b"PF\n4 4\n-1.0\n\0\0").unwrap();
    let c1 = dir.join("c1.pfm");
    std::fs::write(&c1, b"PF\n1 1\n-1.0\n\0\0\0\0\0\0\0\0\0\0\0\0").unwrap();
    assert_user_error(
        &bin().arg("compare").arg(&a).arg(&c1).output().unwrap(),
        &["expected the same size"],
    );
    assert_user_error(
        &bin().arg("compare").arg(&short).arg(&a).output().unwrap(),
        &["short.pfm", "expected 192"],
    );
    assert_user_error(
        &bin()
            .arg("compare")
            .arg(&a)
            .arg(dir.join("none.exr"))
            .output()
            .unwrap(),
        &["none.exr", "OpenEXR"],
    );
    assert_user_error(
        &bin()
            .arg("compare")
            .arg(&a)
            .arg(dir.join("x.jpg"))
            .output()
            .unwrap(),
        &["x.jpg", "expected a file ending"],
    );
}

#[test]
fn a_mirror_scene_with_two_bounces_reports_its_gather_bundles() {
    let dir = scratch("mirror");
    let o = bin()
        .arg("render")
        .arg(repo("scenes/examples/mirror.toml"))
        .args(["--width", "24", "--quality", "low", "-o"])
        .arg(dir.join("m.png"))
        .arg("--stats")
        .arg(dir.join("m.json"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !stderr(&o).contains("warning: max_bounces"),
        "{}",
        stderr(&o)
    );
    let stats: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("m.json")).unwrap()).unwrap();
    let g = &stats["gather_bundles"];
    assert_eq!(stats["max_bounces"], 2, "{stats}");
    // The scene's max_bounces 2: one level of gathers, none deeper.
    let levels = g["gathers_per_level"].as_array().unwrap();
    assert_eq!(levels.len(), 1, "{g}");
    assert!(levels[0].as_u64().unwrap() > 0, "{g}");
    assert!(stats["light_bundles"]["mirror_bundles"].as_u64().unwrap() > 0);
}

#[test]
fn renders_too_large_for_memory_are_refused_before_allocating() {
    let o = bin()
        .args([
            "render",
            "--width",
            "60000",
            "--height",
            "60000",
            "-o",
            "/tmp/never.png",
        ])
        .output()
        .unwrap();
    assert_user_error(
        &o,
        &[
            "needs about",
            "GiB",
            "60000×60000",
            "over the memory limit",
            "--max-memory",
        ],
    );
    let o = bin()
        .args(["render", "--max-memory", "0.000001", "-o", "/tmp/never.png"])
        .output()
        .unwrap();
    assert_user_error(&o, &["over the memory limit of 0.00 GiB"]);
    let o = bin()
        .args(["render", "--max-memory", "-1"])
        .output()
        .unwrap();
    assert_user_error(&o, &["--max-memory -1", "positive"]);
    let o = bin()
        .args(["render", "--time-limit", "-3"])
        .output()
        .unwrap();
    assert_user_error(&o, &["--time-limit", "0 or more"]);
}

#[test]
fn a_time_limit_stops_the_render_and_says_so() {
    let dir = scratch("time");
    let out = dir.join("t.pfm");
    for integrator in ["bundle", "reference"] {
        let o = bin()
            .args([
                "render",
                "--width",
                "32",
                "--time-limit",
                "0",
                "--integrator",
                integrator,
                "-o",
            ])
            .arg(&out)
            .output()
            .unwrap();
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(3), "{integrator}: {e}");
        assert!(
            e.contains("--time-limit 0 s reached") && e.contains("black"),
            "{e}"
        );
        assert!(!e.contains("panicked"), "{e}");
        // The output is written, all black: no tile was started.
        let bytes = std::fs::read(&out).unwrap();
        assert!(bytes.len() > 32 * 32 * 12);
        assert!(bytes[bytes.len() - 32 * 32 * 12..].iter().all(|&b| b == 0));
    }
}

#[test]
fn the_bundle_graph_links_camera_confined_reflected_and_gather_bundles() {
    let dir = scratch("graph");
    let dot = dir.join("tree.dot");
    let o = bin()
        .arg("render")
        .arg(repo("scenes/examples/mirror.toml"))
        .args(["--width", "2", "--height", "2", "--quality", "1,16,2,0,2,1"])
        .arg("-o")
        .arg(dir.join("t.png"))
        .arg("--bundle-graph")
        .arg(&dot)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&dot).unwrap();
    assert!(text.starts_with("digraph bundles {"), "{text}");
    for kind in [
        "camera bundle",
        "confined on triangle",
        "reflected in mirror",
        "gather L0",
    ] {
        assert!(text.contains(kind), "no '{kind}' in the graph");
    }
    // Every edge joins two declared nodes.
    let declared: std::collections::HashSet<&str> = text
        .lines()
        .filter(|l| l.contains("[label="))
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    let edges: Vec<(&str, &str)> = text
        .lines()
        .filter_map(|l| l.trim().trim_end_matches(';').split_once(" -> "))
        .collect();
    assert!(edges.len() > 10, "{} edges", edges.len());
    for (a, b) in edges {
        assert!(declared.contains(a) && declared.contains(b), "{a} -> {b}");
    }
    // The reference tracer has no bundles.
    assert_user_error(
        &bin()
            .arg("render")
            .args(["--integrator", "reference", "--bundle-graph"])
            .arg(&dot)
            .arg("-o")
            .arg(dir.join("r.png"))
            .output()
            .unwrap(),
        &["--bundle-graph", "reference"],
    );
}
