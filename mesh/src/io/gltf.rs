//! gltf format reader.
use std::path::Path;

use crate::error::{ImportError, Location};
use crate::io::Dataset;

/// Reads a gltf file's bytes.
///
/// # Errors
/// Not yet implemented.
pub fn read(path: &Path, _bytes: &[u8]) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "gltf reader pending",
    ))
}

/// Reads a `.gltf`/`.glb` file and the buffers it refers to.
///
/// # Errors
/// Not yet implemented.
pub fn read_file(path: &Path) -> Result<Dataset, ImportError> {
    Err(ImportError::unsupported(
        path,
        Location::File,
        "gltf reader pending",
    ))
}
