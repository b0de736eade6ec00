//! Mesh readers and writers: OBJ, PLY, OFF, STL.
//!
//! [`read`] picks the format by extension, then by content. [`write`] picks it by extension.
//!
//! **Architecture invariant:** this is the only module of the crate that touches files.

use crate::{Error, Mesh, Result};
use std::path::Path;

/// Read a mesh file (`.ply`, `.obj`, `.off`, `.stl`), choosing the format by extension and
/// then by content.
///
/// # Errors
/// [`Error::Io`], [`Error::Parse`] (naming the file and the line or element),
/// [`Error::UnknownFormat`], or a validation error.
pub fn read(path: &Path) -> Result<Mesh> {
    Err(Error::UnknownFormat {
        path: path.to_path_buf(),
        message: "mesh readers are being written".into(),
    })
}

/// Write a mesh; the format follows the extension (`.ply` binary, `.obj`).
///
/// # Errors
/// [`Error::Io`] or [`Error::UnknownFormat`].
pub fn write(path: &Path, _mesh: &Mesh) -> Result<()> {
    Err(Error::UnknownFormat {
        path: path.to_path_buf(),
        message: "mesh writers are being written".into(),
    })
}
