//! PLOT3D whole grid and Q files.
use std::path::Path;

use crate::error::{ImportError, Location};
use crate::io::Dataset;

/// Reads a grid file and its Q file (`q`, or the sibling found by name).
///
/// # Errors
/// Not yet implemented.
pub fn read_files(path: &Path, _q: Option<&Path>) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "plot3d reader pending",
    ))
}

/// Reads a grid file's bytes alone.
///
/// # Errors
/// Not yet implemented.
pub fn read_grid(path: &Path, _bytes: &[u8]) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "plot3d reader pending",
    ))
}
