//! The built-in default scene: the thesis's Figure 10, a closed room (one red wall) with a
//! smaller box on its floor and one sphere light, the camera inside. It is the public
//! `scenes/box_in_box/` scene, embedded in the binary so that `bundletrace render` needs no
//! file.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::source::Source;
use crate::{SceneDesc, SceneError};

const XML: &str = include_str!("../../../scenes/box_in_box/scene.xml");
const FILES: &[(&str, &str)] = &[
    (
        "meshes/room_grey.obj",
        include_str!("../../../scenes/box_in_box/meshes/room_grey.obj"),
    ),
    (
        "meshes/room_red.obj",
        include_str!("../../../scenes/box_in_box/meshes/room_red.obj"),
    ),
    (
        "meshes/inner_box.obj",
        include_str!("../../../scenes/box_in_box/meshes/inner_box.obj"),
    ),
];

/// The name the default scene carries in messages.
pub const NAME: &str = "<built-in box_in_box>/scene.xml";

/// Loads and validates the built-in default scene.
pub fn load() -> Result<SceneDesc, SceneError> {
    let root = Path::new(NAME);
    let dir = root.parent().unwrap_or(Path::new(""));
    let files: HashMap<PathBuf, &'static str> =
        FILES.iter().map(|(p, t)| (dir.join(p), *t)).collect();
    let mut desc = crate::mitsuba::parse(XML, root, &Source::Embedded(files))?;
    desc.validate()?;
    Ok(desc)
}
