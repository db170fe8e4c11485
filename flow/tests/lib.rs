//! The integration tests of tetvis-flow, one module per topic.

mod common;
mod integrators;
mod sources;
