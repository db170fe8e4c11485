#![no_main]
//! Fuzzes the Stl reader.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| tetvis_fuzz::exercise(tetvis_mesh::io::Format::Stl, data));
