//! tetvis-render: volume rendering of tetrahedral meshes with exact segment integrals.
//!
//! | module | holds |
//! |---|---|
//! | [`tf`] | piecewise-linear functions ([`tf::Pwl`]) and the optical [`tf::Material`] |
//! | [`optics`] | the density-emitter model and every segment integral |
//! | [`mapping`] | fields to optics: density, colour and opacity fields; ParaView presets |
//! | [`image`] | f32 premultiplied RGBA images; PNG and OpenEXR output |
//! | [`camera`] | perspective and orthographic cameras, pixel-centre rays, auto framing |
//! | [`raycast`] | the exact cell-walking ray caster (faces or even sampling) |
//! | [`demo`] | the embedded default scene: a ball with the field of two point charges |
//! | [`frame`] | [`render`]: the entry point, [`Scene`], [`RenderOptions`], [`RenderStats`] |
//! | [`bench`] | run time against error for every setting (`tetvis bench`): meshes, reports, plot |

pub mod bench;
pub mod camera;
pub mod demo;
pub mod error;
pub mod frame;
pub mod image;
pub mod mapping;
pub mod optics;
pub mod raycast;
pub mod tf;

pub use camera::{Camera, Projection};
pub use error::RenderError;
pub use frame::{render, Method, RenderOptions, RenderStats, Scene};
pub use raycast::Sampling;
