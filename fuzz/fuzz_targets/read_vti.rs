#![no_main]
//! Fuzzes the image data / rectilinear grid reader (`.vti`, `.vtr`).
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| tetvis_fuzz::exercise(tetvis_mesh::io::Format::Vti, data));
