//! Integration tests of tetvis-mesh: one binary, one module per topic.

mod common;
mod core;
mod datasets;
mod delaunay;
mod io_legacy;
mod io_misc;
mod io_msh;
mod io_vti;
mod io_vtu;
