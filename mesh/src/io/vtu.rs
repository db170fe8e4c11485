//! VTK XML `.vtu` (unstructured grid) and `.vtp` (poly data). Owner: the vtu work.
use std::io::Write;
use std::path::Path;

use crate::error::{ImportError, Location};
use crate::io::{Dataset, WriteOptions};
use crate::tetmesh::TetMesh;

/// Reads a `.vtu` or `.vtp` file's bytes.
///
/// # Errors
/// Not yet implemented.
pub fn read(path: &Path, _bytes: &[u8]) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "vtu reader pending",
    ))
}

/// Writes `mesh` as `.vtu`.
///
/// # Errors
/// Not yet implemented.
pub fn write(_mesh: &TetMesh, _w: &mut dyn Write, _opts: &WriteOptions) -> std::io::Result<()> {
    Err(std::io::Error::other("vtu writer pending"))
}
