//! tetvis-render: volume rendering of tetrahedral meshes with exact segment integrals.
//!
//! ```
//! use tetvis_render::{demo, render, Camera, RenderOptions, Scene};
//!
//! // The default scene: a ball with the field of two point charges.
//! let mesh = demo::charges_ball(2000)?;
//! let scene = Scene { mesh: &mesh, mapping: demo::default_mapping(&mesh)?, background: [0.0; 3], contours: vec![] };
//! let bounds = mesh.bounds().expect("the mesh has points");
//! let camera = Camera::auto(&bounds, true, 64, 48)?;
//! // The exact ray caster: face sampling, exact integrals, early termination at 1e-4.
//! let (image, stats) = render(&scene, &camera, &RenderOptions::default())?;
//! assert_eq!(stats.rays.degenerate_rays, 0);
//! assert!(image.pixels().iter().any(|p| p[3] > 0.0));
//! image.write(&std::env::temp_dir().join("charges.png"), [0.0; 3], None)?;
//! # Ok::<(), tetvis_render::RenderError>(())
//! ```
//!
//! | module | holds |
//! |---|---|
//! | [`tf`] | piecewise-linear functions ([`tf::Pwl`]) and the optical [`tf::Material`] |
//! | [`optics`] | the density-emitter model and every segment integral |
//! | [`mapping`] | fields to optics: density, colour and opacity fields; ParaView presets |
//! | [`image`] | f32 premultiplied RGBA images; PNG and OpenEXR output |
//! | [`camera`] | perspective and orthographic cameras, pixel-centre rays, auto framing |
//! | [`raycast`] | the exact cell-walking ray caster (faces or even sampling) |
//! | [`ordered`] | the frame of the cell-projection methods: visibility sort, projection, tiles |
//! | [`project`] | projected tetrahedra (Shirley–Tuchman) with three per-pixel exponentials |
//! | [`scan`] | exact scan conversion (Max–Hanrahan–Crawfis) with contour surfaces |
//! | [`demo`] | the embedded default scene: a ball with the field of two point charges |
//! | [`frame`] | [`render`]: the entry point, [`Scene`], [`RenderOptions`], [`RenderStats`] |
//! | [`bench`](mod@bench) | run time against error for every setting (`tetvis bench`): meshes, reports, plot |

pub mod bench;
pub mod camera;
pub mod demo;
pub mod error;
pub mod frame;
pub mod image;
pub mod inputs;
pub mod mapping;
mod method;
pub mod optics;
pub mod ordered;
pub mod project;
pub mod raycast;
pub mod scan;
pub mod tf;
mod vec3;

pub use camera::{Camera, Projection};
pub use error::RenderError;
pub use frame::{render, render_with, Numbering, RenderOptions, RenderStats, Scene, SceneData};
pub use image::Image;
pub use method::RenderMethod;
pub use ordered::{draw_in_order, CellPainter, CellSort, FrameCache, Px, Screen, SortStats, Tile};
pub use project::{PtExp, PtSettings};
pub use raycast::{RayCastSettings, RayStats, Sampling};
pub use scan::contour::{ContourColor, ContourSet};
pub use scan::ScanSettings;
