//! VTK legacy `.vtk`.
use std::io::Write;
use std::path::Path;

use crate::error::{ImportError, Location};
use crate::io::{Dataset, WriteOptions};
use crate::tetmesh::TetMesh;

/// Reads a legacy `.vtk` file's bytes.
///
/// # Errors
/// Not yet implemented.
pub fn read(path: &Path, _bytes: &[u8]) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "vtk reader pending",
    ))
}

/// Writes `mesh` as legacy `.vtk`.
///
/// # Errors
/// Not yet implemented.
pub fn write(_mesh: &TetMesh, _w: &mut dyn Write, _opts: &WriteOptions) -> std::io::Result<()> {
    Err(std::io::Error::other("vtk writer pending"))
}
