//! Integration tests: io_misc.
