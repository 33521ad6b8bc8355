//! Reading input files safely: regular files only, with a size limit checked before reading,
//! and an embedded file system for the built-in default scene.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::{Location, SceneError};

/// The largest input file read (2 GiB); larger files fail with a message, not by exhausting
/// memory.
pub const MAX_INPUT_BYTES: u64 = 2 << 30;

/// Where a loader reads the files a scene refers to.
#[derive(Clone, Debug, Default)]
pub enum Source {
    /// The file system.
    #[default]
    Disk,
    /// A fixed set of files held in memory (the built-in scene), by path.
    Embedded(HashMap<PathBuf, &'static str>),
}

impl Source {
    /// Reads `path` as UTF-8 text.
    pub fn read_text(&self, path: &Path) -> Result<String, SceneError> {
        let bytes = self.read_bytes(path)?;
        String::from_utf8(bytes)
            .map_err(|e| SceneError::new(path, Location::None, format!("not UTF-8 text: {e}")))
    }

    /// Reads `path` as bytes; refuses directories, devices and files over [`MAX_INPUT_BYTES`].
    pub fn read_bytes(&self, path: &Path) -> Result<Vec<u8>, SceneError> {
        match self {
            Source::Embedded(files) => files
                .get(path)
                .map(|s| s.as_bytes().to_vec())
                .ok_or_else(|| SceneError::new(path, Location::None, "no such embedded file")),
            Source::Disk => read_disk(path),
        }
    }
}

fn read_disk(path: &Path) -> Result<Vec<u8>, SceneError> {
    let err = |m: String| SceneError::new(path, Location::None, m);
    let meta = std::fs::metadata(path).map_err(|e| err(format!("cannot open: {e}")))?;
    if meta.is_dir() {
        return Err(err("is a directory, expected a file".into()));
    }
    if !meta.is_file() {
        return Err(err(
            "is not a regular file (a device or pipe?), expected a file".into(),
        ));
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(err(format!(
            "is {} bytes, larger than the {} byte limit for input files",
            meta.len(),
            MAX_INPUT_BYTES
        )));
    }
    std::fs::read(path).map_err(|e| err(format!("cannot read: {e}")))
}
