//! ply format reader.
use std::path::Path;

use crate::error::{ImportError, Location};
use crate::io::Dataset;

/// Reads a ply file's bytes.
///
/// # Errors
/// Not yet implemented.
pub fn read(path: &Path, _bytes: &[u8]) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "ply reader pending",
    ))
}
