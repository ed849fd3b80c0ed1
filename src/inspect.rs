//! Inspecting animated meshes: glTF files with morph targets, OBJ sequences and point caches,
//! whoever wrote them.

use crate::{Error, Result};
use std::fmt;
use std::path::Path;

/// What [`inspect`] finds in a file.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Report {}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("")
    }
}

/// Reads an animated mesh and measures every frame.
pub fn inspect(path: &Path) -> Result<Report> {
    Err(Error::InvalidInput {
        path: path.to_owned(),
        message: "not implemented yet".into(),
    })
}
