//! tetvis-sort: exact visibility orders of the cells of a tetrahedral mesh, or of a grid,
//! for a [`View`].
//!
//! An order is a sequence of cells such that whenever a ray from the viewer passes through
//! the interiors of two cells, the one it meets first is drawn later (back to front), or
//! earlier (front to back). Every decision of the form "which side of this face plane is the
//! viewer on" goes through the exact predicates of `tetvis_mesh::predicates`
//! ([`View::side`]), so an order reported as exact is exact for the input coordinates.
//!
//! | module | holds |
//! |---|---|
//! | [`view`] | [`View`] (perspective eye or orthographic direction) and [`Direction`] |
//! | [`occlusion`] | the exact pairwise relation of two tetrahedra for a view |
//! | [`mpvo`] | Williams' face DAG and its topological sort (Kahn), with cycle detection |
//! | [`coherent`] | re-sorting after a camera move by repairing the previous order |
//! | [`scc`] | strongly connected components (Tarjan) of the cells Kahn could not order |
//! | [`boundary`] | the extra constraints between boundary faces of non-convex meshes |
//! | [`split`] | cutting cells with planes, re-tetrahedralising, carrying fields |
//! | [`nns`] | Newell–Newell–Sancha with cell splitting, for cells without adjacency |
//! | [`lattice`] | orders of grids from the viewpoint, and of octrees |
//! | [`centroid`] | the approximate centroid-depth sort (VTK's default), as a baseline |
//! | [`sorter`] | [`Sorter`]: per-mesh state, method choice, re-sorting for a new view |
//! | [`verify`] | exact checking of any order ([`verify::verify`]) |
//! | [`report`] | [`Order`] and [`SortReport`] |

pub mod boundary;
pub mod centroid;
pub mod coherent;
pub mod lattice;
pub mod mpvo;
pub mod nns;
pub mod occlusion;
pub mod report;
pub mod scc;
pub mod sorter;
pub mod split;
pub mod verify;
pub mod view;

pub use report::{Order, SortReport};
pub use sorter::{SortMethod, Sorter};
pub use view::{Direction, View};

/// Errors of the sorting crate. Each variant's doc says when it occurs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SortError {
    /// The view is unusable (not finite, zero direction, out of the predicates' range).
    #[error("bad view: {0}")]
    BadView(String),
    /// The mesh cannot be sorted by the chosen method (for example non-manifold faces for
    /// MPVO, or a mesh that is not a grid for the lattice order).
    #[error("cannot sort this mesh: {0}")]
    Unsupported(String),
    /// An order given for checking is not a permutation of the cells, or names a cell that
    /// does not exist.
    #[error("bad order: {0}")]
    BadOrder(String),
    /// Resolving cycles by splitting did not finish within the split limit.
    #[error("cycles could not be resolved: {0}")]
    Unresolved(String),
    /// A mesh-level failure (building the split mesh, fields).
    #[error(transparent)]
    Mesh(#[from] tetvis_mesh::MeshError),
}
