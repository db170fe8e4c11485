//! The integration tests of tetvis-flow, one module per topic.

mod common;
mod integrators;
mod lic_closed_forms;
mod lic_methods;
mod sources;
