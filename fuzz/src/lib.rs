//! What every fuzz target does with its input: read it in one format, convert whatever comes
//! back to tetrahedra and validate it. Any panic, hang or runaway allocation is a finding.

use std::path::Path;

use tetvis_mesh::io::{self, Format};
use tetvis_mesh::TetMesh;

/// Reads `data` as `format` and exercises the result.
pub fn exercise(format: Format, data: &[u8]) {
    let path = Path::new("fuzz-input");
    if let Ok(d) = io::read_bytes(format, path, data) {
        if let Ok((mesh, _)) = TetMesh::from_dataset(d) {
            let _ = mesh.validate();
        }
    }
}
