//! Integration tests of tetvis-sort: one binary, one module per topic.

mod cycles;
mod mpvo;
mod nonconvex;
