//! Tetrahedral meshes for tetvis: geometry, topology, fields, exact predicates and file formats.
//!
//! The types you will meet first:
//! - [`TetMesh`]: points (f64) and positively oriented tetrahedra, with face adjacency and
//!   named [`Field`]s.
//! - [`MixedMesh`]: cells of any VTK type, as files hold them; [`TetMesh::from_mixed`] turns it
//!   into tetrahedra with a conforming rule.
//! - [`Grid`]: uniform, rectilinear and curvilinear grids, kept as grids.
//! - [`io::read`] / [`io::write`]: every format, chosen by extension, with [`ImportError`]s
//!   that name the file, the position and the reason.
//!
//! # Conventions
//! - Cell vertices 0..3 are positively oriented as CGAL means it: det[b−a, c−a, d−a] > 0, so
//!   the right-handed tetrahedron (0, e1, e2, e3) is positive ([`predicates::orient3d`]).
//! - Neighbour `i` of a cell is across the face opposite its vertex `i`.
//! - Faces are never stored; a face is `(cell, local index)` ([`FaceId`]).
//!
//! # Example
//! ```
//! use tetvis_mesh::{TetMesh, CellId};
//! # fn main() -> Result<(), tetvis_mesh::MeshError> {
//! // Two tetrahedra glued along the triangle (1, 2, 3); the second is given inverted.
//! let points = vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.], [1., 1., 1.]];
//! let mesh = TetMesh::new(points, vec![[0, 1, 2, 3], [4, 1, 2, 3]])?;
//! assert_eq!(mesh.num_reoriented(), 1);
//! assert_eq!(mesh.neighbor(CellId(0), 0), Some(CellId(1)));
//! assert_eq!(mesh.adjacency().boundary_faces().len(), 6);
//! assert!(mesh.validate().is_valid());
//! let hit = tetvis_mesh::locate::locate(&mesh, [0.6, 0.6, 0.6], None)?;
//! assert_eq!(hit.cell, CellId(1));
//! # Ok(())
//! # }
//! ```
#![deny(rustdoc::broken_intra_doc_links)]

pub mod cells;
pub mod delaunay;
mod error;
pub mod field;
mod grid;
mod ids;
pub mod io;
pub mod locate;
pub mod predicates;
pub mod random;
pub mod spatial;
pub mod surface;
mod tetmesh;
mod topology;
pub mod validate;
pub mod vector;

pub use cells::{CellType, MixedMesh, TetConversion, Tetrahedralized, VertexCount};
pub use error::{ImportError, Location, MeshError};
pub use field::{Association, Field, FieldSet};
pub use grid::{Grid, GridGeometry};
pub use ids::{CellId, FaceId, VertexId, FACE_VERTICES};
pub use io::{Dataset, Format};
pub use surface::Surface;
pub use tetmesh::{tet_volume, Bounds, Renumbering, TetMesh};
pub use topology::{Adjacency, VertexCells, NO_NEIGHBOR};
pub use validate::{validate_mesh, validate_parts, Counts, Problem, Report as ValidationReport};
