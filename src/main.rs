//! The tetvis command-line tool.
fn main() {}
