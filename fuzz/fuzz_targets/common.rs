//! Shared by the fuzz targets: what every loaded scene must satisfy.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use bt_core::aov::Aov;
use bt_core::integrator::{render, Output};
use bt_core::prepared::PreparedScene;
use bt_core::shading::Quality;
use scene::SceneDesc;

/// A path inside the repository (the fuzz crate lives in `fuzz/`).
pub fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(p)
}

/// A loaded scene either fails validation with a message or renders a tiny image whose
/// pixels are finite and non-negative, with coverage in [0, 1].
pub fn check_scene(result: Result<SceneDesc, scene::SceneError>) {
    let Ok(mut d) = result else { return };
    if d.validate().is_err() || d.triangle_count() > 200 || d.lights.len() > 4 {
        return;
    }
    d.camera.width = 4;
    d.camera.height = 4;
    check_render(&d);
}

/// Renders `d` at low quality and checks the pixel invariants.
pub fn check_render(d: &SceneDesc) {
    let p = PreparedScene::new(d);
    let (films, _) = render(
        &p,
        &d.camera,
        &[Output::Radiance, Output::Aov(Aov::Coverage)],
        &Quality::LOW,
        &|_| {},
    );
    for px in &films[0].pixels {
        assert!(
            px.iter().all(|c| c.is_finite() && *c >= 0.0),
            "radiance pixel {px:?}"
        );
    }
    for px in &films[1].pixels {
        assert!(
            px[0].is_finite() && px[0] >= 0.0 && px[0] <= 1.0 + 1e-6,
            "coverage {px:?}"
        );
    }
}
