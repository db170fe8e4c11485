//! What the `tetvis` command line is built from and the library does not promise to keep:
//! the benchmark harness of `tetvis bench` ([`bench`](mod@bench)) and the embedded default scene of
//! `tetvis render` ([`demo`]). Not stable: these change with the CLI.

pub mod bench;
pub mod demo;
