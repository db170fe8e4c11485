//! Helpers shared by the integration-test modules.

use std::path::PathBuf;

/// The shared data sets: `TETVIS_DATASETS`, or `../shared/datasets` beside the repository.
/// `None`, with a note, when the folder is missing (the data sets are not ours to commit).
pub fn datasets_root() -> Option<PathBuf> {
    let p = std::env::var_os("TETVIS_DATASETS").map_or_else(
        || {
            PathBuf::from(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/../../shared/datasets"
            ))
        },
        PathBuf::from,
    );
    if p.is_dir() {
        Some(p)
    } else {
        println!(
            "note: data sets not found at {} (set TETVIS_DATASETS); skipped",
            p.display()
        );
        None
    }
}

/// `rel` inside the data sets, when it exists; `None` with a note otherwise.
pub fn dataset(rel: &str) -> Option<PathBuf> {
    let p = datasets_root()?.join(rel);
    if p.exists() {
        Some(p)
    } else {
        println!("note: {} is missing; skipped", p.display());
        None
    }
}

/// Reads `fixtures/<area>/regressions/<name>`, a frozen fuzzing finding, which must fail;
/// returns its path and the error.
///
/// # Panics
/// When the file reads: the regression is back.
pub fn regression(area: &str, name: &str) -> (PathBuf, tetvis_mesh::ImportError) {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures"))
        .join(area)
        .join("regressions")
        .join(name);
    match tetvis_mesh::io::read(&p) {
        Ok(_) => panic!("{name} should not read"),
        Err(e) => (p, e),
    }
}
