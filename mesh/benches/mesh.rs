//! Mesh benchmarks (criterion).
fn main() {}
