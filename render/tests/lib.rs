//! Integration tests of tetvis-render: one binary, one module per topic.

mod cross_renderers;
mod pt;
mod raycast;
mod scan;
