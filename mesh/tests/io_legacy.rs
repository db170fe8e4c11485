//! Integration tests: io_legacy.
