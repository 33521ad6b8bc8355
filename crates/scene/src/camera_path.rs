//! Camera paths: the frames of an animation or a turntable, one pinhole camera per frame, each
//! rendering the same scene (its triangles, BSP tree and lights are prepared once).
//!
//! A path is a TOML or JSON file listing the cameras in order:
//!
//! ```toml
//! [[camera]]
//! position = [0.0, 1.0, 5.0]
//! look_at = [0.0, 0.5, 0.0]
//! up = [0.0, 1.0, 0.0]   # optional: the scene camera's up
//! fov = 40.0             # optional: the scene camera's horizontal field of view, degrees
//! ```
//!
//! or, in JSON, `{"camera": [{"position": [...], "look_at": [...]}, ...]}` (a bare list of
//! cameras is read too). Each frame keeps the scene camera's image size.

use std::path::Path;

use glam::DVec3;
use serde::Deserialize;

use crate::{Camera, SceneError};

/// One camera of a path as written (what it leaves out is the scene camera's).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// The eye.
    pub position: [f64; 3],
    /// The point looked at.
    pub look_at: [f64; 3],
    /// The image's up direction.
    pub up: Option<[f64; 3]>,
    /// The horizontal field of view in degrees.
    pub fov: Option<f64>,
}

impl Entry {
    /// The camera this entry makes with `base`'s image size (and its up and field of view
    /// where the entry leaves them out).
    ///
    /// # Errors
    /// What is wrong with it, for a message.
    pub fn camera(&self, base: &Camera) -> Result<Camera, String> {
        let v = |a: [f64; 3], what: &str| {
            if a.iter().all(|c| c.is_finite()) {
                Ok(DVec3::from_array(a))
            } else {
                Err(format!("{what} {a:?}: expected finite numbers"))
            }
        };
        let fov = self.fov.unwrap_or(base.fov_x_deg);
        if !(fov > 0.0 && fov < 180.0) {
            return Err(format!(
                "fov {fov}: expected a horizontal field of view between 0 and 180 degrees"
            ));
        }
        let up = match self.up {
            Some(u) => v(u, "up")?,
            None => base.up,
        };
        Camera::look_at(
            v(self.position, "position")?,
            v(self.look_at, "look_at")?,
            up,
            fov,
            base.width,
            base.height,
        )
        .ok_or_else(|| {
            "position, look_at and up do not make a frame (look_at equals position, or up is along the view)".into()
        })
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PathFile {
    camera: Vec<Entry>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum JsonPath {
    Table(PathFile),
    List(Vec<Entry>),
}

/// The cameras of the path in `path`, each with `base`'s image size (and its up direction and
/// field of view where an entry leaves them out).
///
/// # Errors
/// As [`load_entries`], and an entry that does not make a camera (non-finite numbers,
/// `look_at` equal to `position`, `up` along the view, a field of view outside (0°, 180°)),
/// naming the entry.
pub fn load(path: &Path, base: &Camera) -> Result<Vec<Camera>, SceneError> {
    load_entries(path)?
        .iter()
        .enumerate()
        .map(|(k, e)| {
            e.camera(base)
                .map_err(|m| SceneError::at_element(path, format!("camera #{}", k + 1), m))
        })
        .collect()
}

/// The entries of the path in `path`, as written.
///
/// # Errors
/// A file that cannot be read or parsed (with its line), or an empty path.
pub fn load_entries(path: &Path) -> Result<Vec<Entry>, SceneError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| SceneError::new(path, crate::Location::None, format!("cannot read: {e}")))?;
    let json = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let entries = if json {
        match serde_json::from_str::<JsonPath>(&text) {
            Ok(JsonPath::Table(t)) => t.camera,
            Ok(JsonPath::List(l)) => l,
            Err(e) => {
                return Err(SceneError::new(
                    path,
                    crate::Location::LineCol(e.line(), e.column()),
                    format!("expected {{\"camera\": [{{\"position\": [x, y, z], \"look_at\": [x, y, z]}}, ...]}}: {e}"),
                ))
            }
        }
    } else {
        match toml::from_str::<PathFile>(&text) {
            Ok(t) => t.camera,
            Err(e) => {
                let line = e.span().map_or(1, |s| {
                    text[..s.start.min(text.len())].lines().count().max(1)
                });
                return Err(SceneError::at_line(
                    path,
                    line,
                    format!(
                        "expected [[camera]] tables with position and look_at: {}",
                        e.message()
                    ),
                ));
            }
        }
    };
    if entries.is_empty() {
        return Err(SceneError::new(
            path,
            crate::Location::None,
            "no camera: expected at least one [[camera]] with position and look_at",
        ));
    }
    Ok(entries)
}

/// The output file of frame `index` for the pattern `pattern`: a printf-style `%d` or `%0Nd`
/// (zero-padded to N digits) is replaced by the index; a pattern without one gets `_NNNN`
/// before its extension.
#[must_use]
pub fn frame_file(pattern: &Path, index: usize) -> std::path::PathBuf {
    let s = pattern.to_string_lossy();
    if let Some(start) = s.find('%') {
        let rest = &s[start + 1..];
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        if rest[digits.len()..].starts_with('d') {
            let width: usize = digits.trim_start_matches('0').parse().unwrap_or(0);
            let pad = if digits.starts_with('0') { width } else { 0 };
            let end = start + 1 + digits.len() + 1;
            return format!("{}{index:0pad$}{}", &s[..start], &s[end..]).into();
        }
    }
    let stem = pattern
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match pattern.extension() {
        Some(ext) => format!("{stem}_{index:04}.{}", ext.to_string_lossy()),
        None => format!("{stem}_{index:04}"),
    };
    pattern.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> Camera {
        Camera::look_at(DVec3::Z * 5.0, DVec3::ZERO, DVec3::Y, 40.0, 64, 48).unwrap()
    }

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("bt_camera_path_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn toml_and_json_paths_give_the_same_cameras() {
        let t = write(
            "p.toml",
            "[[camera]]\nposition = [0, 1, 5]\nlook_at = [0, 0, 0]\n\n[[camera]]\nposition = [5, 1, 0]\nlook_at = [0, 0, 0]\nfov = 30\n",
        );
        let j = write(
            "p.json",
            r#"{"camera": [{"position": [0, 1, 5], "look_at": [0, 0, 0]}, {"position": [5, 1, 0], "look_at": [0, 0, 0], "fov": 30}]}"#,
        );
        let (a, b) = (load(&t, &base()).unwrap(), load(&j, &base()).unwrap());
        assert_eq!(a, b);
        assert_eq!(a.len(), 2);
        assert_eq!((a[0].width, a[0].height, a[0].fov_x_deg), (64, 48, 40.0));
        assert_eq!(a[1].fov_x_deg, 30.0);
        let l = write(
            "l.json",
            r#"[{"position": [0, 1, 5], "look_at": [0, 0, 0]}]"#,
        );
        assert_eq!(load(&l, &base()).unwrap()[0], a[0]);
    }

    #[test]
    fn bad_paths_say_where() {
        let e = load(
            &write(
                "e.toml",
                "[[camera]]\nposition = [0, 0, 0]\nlook_at = [0, 0, 0]\n",
            ),
            &base(),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("camera #1") && e.contains("do not make a frame"),
            "{e}"
        );
        let e = load(
            &write(
                "u.toml",
                "[[camera]]\nposition = [0, 0, 1]\nlookat = [0, 0, 0]\n",
            ),
            &base(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("u.toml:") && e.contains("lookat"), "{e}");
        let e = load(&write("n.json", "{\"camera\": []}"), &base())
            .unwrap_err()
            .to_string();
        assert!(e.contains("no camera"), "{e}");
    }

    #[test]
    fn frame_files_are_numbered() {
        let f = |p: &str, i| frame_file(Path::new(p), i).to_string_lossy().into_owned();
        assert_eq!(f("out/frame_%04d.exr", 7), "out/frame_0007.exr");
        assert_eq!(f("f%d.png", 12), "f12.png");
        assert_eq!(f("shot.exr", 3), "shot_0003.exr");
    }
}
