//! tetvis: visibility, sorting and volume rendering for unstructured tetrahedral meshes.
//!
//! A thin facade over the three crates: [`mesh`] (data, formats, predicates), [`sort`]
//! (visibility orders) and [`render`] (optics and renderers).

pub use tetvis_mesh as mesh;
pub use tetvis_render as render;
pub use tetvis_sort as sort;
