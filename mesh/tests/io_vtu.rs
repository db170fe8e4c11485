//! Integration tests: io_vtu.
