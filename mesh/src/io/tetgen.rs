//! TetGen `.node` / `.ele`.
use std::path::Path;

use crate::error::{ImportError, Location};
use crate::io::Dataset;

/// Reads a `.node`/`.ele` pair given either name.
///
/// # Errors
/// Not yet implemented.
pub fn read_files(path: &Path) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "tetgen reader pending",
    ))
}

/// Reads a `.node` file alone, as a point set.
///
/// # Errors
/// Not yet implemented.
pub fn read_node_only(path: &Path, _bytes: &[u8]) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "tetgen reader pending",
    ))
}
