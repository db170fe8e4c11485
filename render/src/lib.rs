//! tetvis-render: volume rendering of tetrahedral meshes with exact segment integrals.
//!
//! | module | holds |
//! |---|---|
//! | [`tf`] | piecewise-linear functions ([`tf::Pwl`]) and the optical [`tf::Material`] |
//! | [`optics`] | the density-emitter model and every segment integral |
//! | [`mapping`] | fields to optics: density, colour and opacity fields; ParaView presets |
//! | [`image`] | f32 premultiplied RGBA images; PNG and OpenEXR output |

pub mod error;
pub mod image;
pub mod mapping;
pub mod optics;
pub mod tf;

pub use error::RenderError;
