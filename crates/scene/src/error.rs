//! Loader errors that say where and what: the file, the line or element, what was expected.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file an error was found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// The file as a whole (missing, unreadable, of the wrong kind).
    None,
    /// A 1-based line.
    Line(usize),
    /// A 1-based line and column.
    LineCol(usize, usize),
    /// A named element of the scene (`mesh 'floor'`, `light #2`).
    Element(String),
}

/// An error in a scene or one of the files it references.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct SceneError {
    /// The file the error is in.
    pub file: PathBuf,
    /// Where in the file.
    pub location: Location,
    /// What was wrong and what was expected.
    pub message: String,
}

impl SceneError {
    /// An error at `location` in `file`.
    pub fn new(file: impl AsRef<Path>, location: Location, message: impl Into<String>) -> Self {
        Self {
            file: file.as_ref().to_path_buf(),
            location,
            message: message.into(),
        }
    }

    /// An error on a 1-based `line` of `file`.
    pub fn at_line(file: impl AsRef<Path>, line: usize, message: impl Into<String>) -> Self {
        Self::new(file, Location::Line(line), message)
    }

    /// An error about a named element of the scene.
    pub fn at_element(
        file: impl AsRef<Path>,
        element: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::new(file, Location::Element(element.into()), message)
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let file = self.file.display();
        match &self.location {
            Location::None => write!(f, "{file}: {}", self.message),
            Location::Line(l) => write!(f, "{file}:{l}: {}", self.message),
            Location::LineCol(l, c) => write!(f, "{file}:{l}:{c}: {}", self.message),
            Location::Element(e) => write!(f, "{file}: {e}: {}", self.message),
        }
    }
}
