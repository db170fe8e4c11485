//! Helpers shared by the CLI test modules.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// `fixtures/<rel>` in the repository.
pub fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(rel)
}

/// Runs the `tetvis` binary.
pub fn tetvis(args: &[&str]) -> Output {
    match Command::new(env!("CARGO_BIN_EXE_tetvis"))
        .args(args)
        .output()
    {
        Ok(o) => o,
        Err(e) => panic!("cannot run tetvis: {e}"),
    }
}

/// Standard output, as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
