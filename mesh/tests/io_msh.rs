//! Integration tests: io_msh.
