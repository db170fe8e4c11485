//! VTK legacy `.vtk`: a reader for versions 1.0 to 5.1, ASCII and BINARY, and a writer of
//! version 4.2 tetrahedral unstructured grids.
//!
//! # Reading
//! - Datasets: `UNSTRUCTURED_GRID` (4.x count-prefixed `CELLS` and 5.x `OFFSETS` /
//!   `CONNECTIVITY`, told apart by the keyword after `CELLS`) and `POLYDATA` (`VERTICES`,
//!   `LINES`, `POLYGONS`, `TRIANGLE_STRIPS`, either layout) become a
//!   [`MixedMesh`](crate::MixedMesh); `STRUCTURED_POINTS` (`SPACING` or the old
//!   `ASPECT_RATIO`), `STRUCTURED_GRID` and `RECTILINEAR_GRID` become a [`Grid`].
//!   Poly data cells come in VTK's cell order (vertices, lines, polygons, strips), whatever
//!   the order of the blocks in the file; polygons of 3 and 4 points are triangles and quads.
//! - Attributes after `POINT_DATA n` / `CELL_DATA n` (n must be the point / cell count):
//!   `SCALARS` (1 to any components, with or without `LOOKUP_TABLE`), `COLOR_SCALARS`
//!   (kept as values in [0, 1]: ASCII floats as written, binary bytes / 255), `VECTORS`,
//!   `NORMALS`, `TEXTURE_COORDINATES`, `TENSORS` (9), `TENSORS6` (6), `GLOBAL_IDS`,
//!   `PEDIGREE_IDS`, `EDGE_FLAGS`, `RATIONAL_WEIGHTS`, `HIGHER_ORDER_DEGREES`, and `FIELD`
//!   arrays. Every numeric type is read (integers become f32 fields); string arrays and
//!   `NULL_ARRAY`s are skipped, as are `LOOKUP_TABLE` blocks, `METADATA` blocks and
//!   dataset-level `FIELD` data.
//! - Keywords in any case, blank lines anywhere, `%XX` escapes in names. Binary data is
//!   big-endian and starts after the line end of its keyword line. `vtkIdType` is 4 bytes,
//!   `long` 8, as VTK writes them.
//! - Errors name the line in ASCII files and the byte offset in binary ones.
//! - A `STRUCTURED_POINTS` or `RECTILINEAR_GRID` without any point or cell data may have at
//!   most 2^20 points: nothing in such a file backs a larger point count (a few bytes could
//!   otherwise ask for billions of points and tetrahedra).
//! - A grid's `vtkGhostType` point scalars that hide points (bit 2, VTK's `HIDDENPOINT`)
//!   become its visibility, as VTK blanks points, instead of a field.
//!
//! # Writing
//! Version 4.2 `UNSTRUCTURED_GRID`, BINARY unless [`WriteOptions::ascii`]: `POINTS` as
//! double, `CELLS n 5n` and `CELL_TYPES` of 10, then `POINT_DATA` / `CELL_DATA` with a
//! `SCALARS … float 1` per scalar field, `VECTORS … float` per 3-component field and one
//! `FIELD` with the others. Text numbers are the shortest that read back exactly.
//!
//! [`write_grid`] writes a [`Grid`] as version 4.2 `STRUCTURED_POINTS`
//! (`DIMENSIONS`, `ORIGIN`, `SPACING`), `RECTILINEAR_GRID` (`X_`/`Y_`/`Z_COORDINATES` as
//! double) or `STRUCTURED_GRID` (`POINTS` as double), with the same encodings and fields;
//! hidden points (PLOT3D IBLANK) become VTK's blanking, an `unsigned_char` point scalar
//! `vtkGhostType` that is 2 where a point is hidden.
use std::io::Write;
use std::path::Path;

use crate::error::ImportError;
use crate::grid::Grid;
use crate::io::{Dataset, WriteOptions};
use crate::tetmesh::TetMesh;

mod cursor;
mod reader;
mod writer;

/// Reads a legacy `.vtk` file's bytes; `path` is used in messages.
///
/// # Errors
/// [`ImportError::Malformed`] (with the line, or the byte offset in binary files) when the
/// file does not follow the format, [`ImportError::Unsupported`] for dataset types, cell types
/// and value types tetvis does not read, [`ImportError::Mesh`] when the cells or fields do not
/// make a valid mesh.
pub fn read(path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    reader::read(path, bytes)
}

/// Writes `mesh` as a legacy 4.2 `.vtk` unstructured grid of tetrahedra.
///
/// # Errors
/// Whatever `w` reports, and [`std::io::ErrorKind::InvalidInput`] for meshes with 2³¹ points
/// or more (legacy cell lists are 32-bit).
pub fn write(mesh: &TetMesh, w: &mut dyn Write, opts: &WriteOptions) -> std::io::Result<()> {
    writer::write(mesh, w, opts)
}

/// Writes `grid` as a legacy 4.2 `.vtk` structured points, rectilinear or structured grid
/// (as its geometry is).
///
/// # Errors
/// Whatever `w` reports, and [`std::io::ErrorKind::InvalidInput`] for grids of 2³¹ points
/// or more.
pub fn write_grid(grid: &Grid, w: &mut dyn Write, opts: &WriteOptions) -> std::io::Result<()> {
    writer::write_grid(grid, w, opts)
}
