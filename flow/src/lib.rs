//! Vector fields for tetvis: streamlines through the vector fields of tetrahedral meshes and
//! structured grids, and 3D line integral convolution (Cabral & Leedom 1993; Stalling & Hege
//! 1995), as in Crawfis, Max, Becker & Cabral, "Volume rendering of 3D scalar and vector
//! fields at LLNL" (1993).
//!
//! The types you will meet first:
//! - [`GridField`], [`MeshField`]: a 3-component point field of a grid or a mesh, as a
//!   [`VectorSource`] streamlines can be traced through.
//! - [`trace`] with [`TraceOptions`] ([`Integrator`], [`Parameter`], [`Direction`]) gives a
//!   [`Streamline`] and why it stopped ([`Stop`]).
//! - [`lic()`] with [`LicOptions`] ([`Kernel`], [`Normalization`], [`Method`], [`Weight`],
//!   [`Length`]) gives the LIC volume as a uniform [`Grid`](tetvis_mesh::Grid) and
//!   [`LicStats`].
//! - [`volume::flow_volume`] with [`volume::FlowVolumeOptions`] (a [`volume::Seed`]) gives a
//!   [`volume::FlowVolume`]: the tetrahedralized smoke of a seed polygon, cut at any time.
//! - [`demo`]: the two-charge field of the seed paper's Figure 1.
//!
//! Every option type reads the CLI's text with `FromStr` (`rk4:0.01`, `ripple:1.5,4`,
//! `10v`, ...). Vector maths is [`glam::DVec3`].
#![deny(rustdoc::broken_intra_doc_links)]

pub mod demo;
mod error;
pub mod field;
mod integrate;
pub mod lic;
mod streamline;
pub mod volume;

pub use error::FlowError;
pub use field::{AffineField, ExitStep, GridField, MeshField, VectorSource};
pub use integrate::{Direction, Integrator, Parameter, Stop, TraceOptions};
pub use lic::{
    lic, lic_with_progress, Kernel, Length, LicInput, LicOptions, LicStats, Method, Normalization,
    Weight,
};
pub use streamline::{trace, Streamline};
