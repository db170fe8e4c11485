#![no_main]
//! Fuzzes the Plot3d reader.
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| tetvis_fuzz::exercise(tetvis_mesh::io::Format::Plot3d, data));
