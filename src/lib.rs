//! tetvis: visibility, sorting and volume rendering for unstructured tetrahedral meshes.
//!
//! A thin facade over the crates: [`mesh`] (data, formats, predicates), [`sort`]
//! (visibility orders), [`render`] (optics and renderers) and [`flow`] (vector fields:
//! streamlines, line integral convolution).

pub use tetvis_flow as flow;
pub use tetvis_mesh as mesh;
pub use tetvis_render as render;
pub use tetvis_sort as sort;
