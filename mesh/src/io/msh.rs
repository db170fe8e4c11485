//! Gmsh `.msh` 2.2 and 4.1.
use std::io::Write;
use std::path::Path;

use crate::error::{ImportError, Location};
use crate::io::{Dataset, WriteOptions};
use crate::tetmesh::TetMesh;

/// Reads a `.msh` file's bytes.
///
/// # Errors
/// Not yet implemented.
pub fn read(path: &Path, _bytes: &[u8]) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "msh reader pending",
    ))
}

/// Writes `mesh` as `.msh` 4.1.
///
/// # Errors
/// Not yet implemented.
pub fn write(_mesh: &TetMesh, _w: &mut dyn Write, _opts: &WriteOptions) -> std::io::Result<()> {
    Err(std::io::Error::other("msh writer pending"))
}
