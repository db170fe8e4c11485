//! The integration tests of tetvis-flow, one module per topic.
