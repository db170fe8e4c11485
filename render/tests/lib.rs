//! Integration tests of tetvis-render: one binary, one module per topic.

mod cross_renderers;
mod grid;
mod pt;
mod raycast;
mod scan;
mod surface;
