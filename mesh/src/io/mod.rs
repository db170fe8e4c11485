//! Mesh file formats: one file per format, each with its own reader (and writer, where tetvis
//! writes the format).
//!
//! Every reader takes the file's bytes and its path (for messages) and returns a [`Dataset`] or
//! an [`ImportError`] that names the file, the line or byte offset, and the reason. No input
//! makes a reader panic, loop or allocate without bound: a count claimed by a header is checked
//! against the bytes that remain before anything is reserved ([`check_count`]).
//!
//! Writers go through [`write_atomic`]: the data goes to a temporary file in the target
//! folder, which is renamed into place only when complete, so a failed write never leaves half
//! a file and never destroys an existing one.
//!
//! # Example
//! ```
//! use tetvis_mesh::io::{self, WriteOptions};
//! use tetvis_mesh::TetMesh;
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/core/two_tets.vtk");
//! let (mesh, conversion) = TetMesh::from_dataset(io::read(path.as_ref())?)?;
//! assert_eq!((mesh.num_cells(), conversion.tets), (2, 2));
//! let t = mesh.point_data().get("temperature").map(|f| f.range());
//! assert_eq!(t, Some([0.0, 4.0]));
//!
//! let dir = tempfile::tempdir()?;
//! let out = dir.path().join("two_tets.vtu");
//! io::write(&mesh, &out, &WriteOptions::DEFAULT)?; // binary appended, zlib
//! let (back, _) = TetMesh::from_dataset(io::read(&out)?)?;
//! assert_eq!(back.cells(), mesh.cells());
//! # Ok(())
//! # }
//! ```

pub mod gltf;
pub mod medit;
pub mod msh;
pub mod obj;
pub mod off;
pub mod plot3d;
pub mod ply;
pub mod stl;
pub mod tetgen;
mod text;
pub mod vti;
pub mod vtk_legacy;
pub mod vtu;
pub mod xyz;

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::cells::{MixedMesh, TetConversion};
use crate::error::{ImportError, Location, MeshError};
use crate::grid::Grid;
use crate::tetmesh::TetMesh;

/// What a file holds.
#[derive(Clone, Debug, PartialEq)]
pub enum Dataset {
    /// Points and cells of any type: volume meshes, surfaces, point sets.
    Unstructured(MixedMesh),
    /// A uniform, rectilinear or curvilinear grid.
    Grid(Grid),
}

// The conversion lives here, beside `Dataset`, so that `tetmesh` does not depend on `io`
// (which depends on `tetmesh` to write meshes).
impl TetMesh {
    /// Converts whatever a file held: a mixed mesh as [`TetMesh::from_mixed`], a grid as
    /// [`crate::Grid::to_tet_mesh`].
    ///
    /// # Errors
    /// As those functions.
    pub fn from_dataset(d: Dataset) -> Result<(Self, TetConversion), MeshError> {
        match d {
            Dataset::Unstructured(m) => Self::from_mixed(m),
            Dataset::Grid(g) => g.to_tet_mesh(),
        }
    }
}

/// The file formats tetvis knows.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Format {
    /// VTK legacy `.vtk`.
    VtkLegacy,
    /// VTK XML unstructured grid `.vtu` (and poly data `.vtp`).
    Vtu,
    /// VTK XML image data `.vti` (uniform grids).
    Vti,
    /// VTK XML rectilinear grid `.vtr`.
    Vtr,
    /// Gmsh `.msh`, 2.2 and 4.1.
    Msh,
    /// TetGen `.node` / `.ele`.
    TetGen,
    /// MEDIT `.mesh`.
    Medit,
    /// Wavefront `.obj`.
    Obj,
    /// glTF `.gltf` / `.glb`.
    Gltf,
    /// Geomview `.off`.
    Off,
    /// Plain point lists `.xyz` / `.pts`.
    Xyz,
    /// Stanford `.ply` (surfaces and point sets).
    Ply,
    /// STL `.stl`, ASCII or binary (triangle soups).
    Stl,
    /// PLOT3D whole grid (and Q) files, `.bin` / `.x` / `.xyz.bin`.
    Plot3d,
}

/// The extensions [`Format::from_path`] knows, for messages.
pub const KNOWN_EXTENSIONS: &str =
    ".vtk .vtu .vtp .vti .vtr .msh .node .ele .mesh .meshb .obj .gltf .glb .off .ply .stl .xyz .pts .bin .x .q";

impl Format {
    /// The format a file name says, from its extension.
    #[must_use]
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "vtk" => Self::VtkLegacy,
            "vtu" | "vtp" => Self::Vtu,
            "vti" => Self::Vti,
            "vtr" => Self::Vtr,
            "msh" => Self::Msh,
            "node" | "ele" => Self::TetGen,
            "mesh" | "meshb" => Self::Medit,
            "obj" => Self::Obj,
            "gltf" | "glb" => Self::Gltf,
            "off" => Self::Off,
            "ply" => Self::Ply,
            "stl" => Self::Stl,
            "xyz" | "pts" => Self::Xyz,
            "bin" | "x" | "q" | "p3d" => Self::Plot3d,
            _ => return None,
        })
    }

    /// A short name (`"vtu"`, `"msh"`, …).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::VtkLegacy => "vtk",
            Self::Vtu => "vtu",
            Self::Vti => "vti",
            Self::Vtr => "vtr",
            Self::Msh => "msh",
            Self::TetGen => "tetgen",
            Self::Medit => "medit",
            Self::Obj => "obj",
            Self::Gltf => "gltf",
            Self::Off => "off",
            Self::Xyz => "xyz",
            Self::Ply => "ply",
            Self::Stl => "stl",
            Self::Plot3d => "plot3d",
        }
    }
}

/// The largest file tetvis reads into memory (64 GiB); larger ones are refused up front.
pub const MAX_FILE_BYTES: u64 = 64 << 30;

/// Reads the whole file, refusing directories, devices, pipes and files above
/// [`MAX_FILE_BYTES`].
///
/// # Errors
/// [`ImportError::Io`] when the file cannot be read.
pub fn read_file_bytes(path: &Path) -> Result<Vec<u8>, ImportError> {
    let meta = std::fs::metadata(path).map_err(|e| ImportError::io(path, e))?;
    if meta.is_dir() {
        return Err(ImportError::malformed(
            path,
            Location::File,
            "is a directory, not a mesh file",
        ));
    }
    if !meta.is_file() {
        // Devices and pipes have no length to check, and /dev/zero never ends.
        return Err(ImportError::unsupported(
            path,
            Location::File,
            "not a regular file (devices and pipes are not read)",
        ));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(ImportError::unsupported(
            path,
            Location::File,
            format!(
                "file of {} bytes is larger than the {MAX_FILE_BYTES}-byte limit",
                meta.len()
            ),
        ));
    }
    std::fs::read(path).map_err(|e| ImportError::io(path, e))
}

/// Reads a mesh file, choosing the reader from the extension.
///
/// TetGen `.node`/`.ele` and PLOT3D grid/Q files come in pairs: the partner is looked up next
/// to the file named (see [`tetgen::read_files`] and [`plot3d::read_files`]).
///
/// # Errors
/// [`ImportError::UnknownFormat`] for an unknown extension, or whatever the reader reports.
pub fn read(path: &Path) -> Result<Dataset, ImportError> {
    let format = Format::from_path(path).ok_or_else(|| ImportError::UnknownFormat {
        path: path.to_path_buf(),
        known: KNOWN_EXTENSIONS,
    })?;
    match format {
        Format::TetGen => tetgen::read_files(path),
        Format::Plot3d => plot3d::read_files(path, None),
        Format::Gltf => gltf::read_file(path),
        f => {
            let bytes = read_file_bytes(path)?;
            read_bytes(f, path, &bytes)
        }
    }
}

/// Reads a mesh from bytes in a given format; `path` is used in messages only.
///
/// For TetGen the bytes are one `.node` file (a point set) or one `.ele` file is an error
/// (it needs its `.node`); for PLOT3D they are a grid file without a Q file.
///
/// # Errors
/// Whatever the reader reports.
pub fn read_bytes(format: Format, path: &Path, bytes: &[u8]) -> Result<Dataset, ImportError> {
    match format {
        Format::VtkLegacy => vtk_legacy::read(path, bytes),
        Format::Vtu => vtu::read(path, bytes),
        Format::Vti | Format::Vtr => vti::read(path, bytes),
        Format::Msh => msh::read(path, bytes),
        Format::TetGen => tetgen::read_node_only(path, bytes),
        Format::Medit => medit::read(path, bytes),
        Format::Obj => obj::read(path, bytes),
        Format::Gltf => gltf::read(path, bytes),
        Format::Off => off::read(path, bytes),
        Format::Xyz => xyz::read(path, bytes),
        Format::Ply => ply::read(path, bytes),
        Format::Stl => stl::read(path, bytes),
        Format::Plot3d => plot3d::read_grid(path, bytes),
    }
}

/// Options for [`write()`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct WriteOptions {
    /// Write text instead of binary where the format has both (`.vtu`, `.vtk`, `.msh`).
    pub ascii: bool,
}

impl WriteOptions {
    /// Binary, compressed where the format allows.
    pub const DEFAULT: Self = Self { ascii: false };

    /// Sets [`WriteOptions::ascii`].
    #[must_use]
    pub const fn with_ascii(mut self, ascii: bool) -> Self {
        self.ascii = ascii;
        self
    }
}

impl Default for WriteOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Writes `mesh` to `path` in the format its extension names (`.vtu`, `.msh`, `.vtk`),
/// atomically.
///
/// # Errors
/// [`ImportError::UnknownFormat`] / [`ImportError::Unsupported`] for formats tetvis does not
/// write, [`ImportError::Io`] when writing fails (the target is then left as it was).
pub fn write(mesh: &TetMesh, path: &Path, opts: &WriteOptions) -> Result<(), ImportError> {
    let format = Format::from_path(path).ok_or_else(|| ImportError::UnknownFormat {
        path: path.to_path_buf(),
        known: ".vtu .msh .vtk",
    })?;
    match format {
        Format::Vtu => write_atomic(path, |w| vtu::write(mesh, w, opts)),
        Format::Msh => write_atomic(path, |w| msh::write(mesh, w, opts)),
        Format::VtkLegacy => write_atomic(path, |w| vtk_legacy::write(mesh, w, opts)),
        Format::Vti | Format::Vtr => Err(ImportError::unsupported(
            path,
            Location::File,
            format!(
                "a .{} holds a structured grid; this is an unstructured mesh (write .vtu, .msh or .vtk)",
                format.name()
            ),
        )),
        f => Err(ImportError::unsupported(
            path,
            Location::File,
            format!(
                "tetvis does not write {} files (it writes .vtu, .msh and .vtk)",
                f.name()
            ),
        )),
    }
}

/// Writes `grid` to `path` in the format its extension names, atomically: `.vti` (image
/// data, uniform grids only), `.vtr` (rectilinear grid: uniform or rectilinear), `.vtk`
/// (legacy `STRUCTURED_POINTS`, `RECTILINEAR_GRID` or `STRUCTURED_GRID`, as the geometry
/// is) keep it a grid; `.vtu` and `.msh` write its tetrahedralization
/// ([`Grid::to_tet_mesh`]).
///
/// # Errors
/// [`ImportError::Unsupported`] for a grid the format cannot hold (a rectilinear or
/// curvilinear grid to `.vti`, a curvilinear one to `.vtr`) and for formats tetvis does not
/// write, [`ImportError::Mesh`] when the fields do not match the grid or the grid does not
/// tetrahedralize, [`ImportError::Io`] when writing fails (the target is then left as it was).
pub fn write_grid(grid: &Grid, path: &Path, opts: &WriteOptions) -> Result<(), ImportError> {
    let format = Format::from_path(path).ok_or_else(|| ImportError::UnknownFormat {
        path: path.to_path_buf(),
        known: ".vti .vtr .vtk .vtu .msh",
    })?;
    let mesh_err = |e| ImportError::mesh(path, e);
    grid.point_data
        .check_len(grid.num_points())
        .map_err(mesh_err)?;
    grid.cell_data
        .check_len(grid.num_cells())
        .map_err(mesh_err)?;
    if grid
        .visible
        .as_ref()
        .is_some_and(|v| v.len() != grid.num_points())
    {
        return Err(mesh_err(MeshError::BadGrid(format!(
            "the visibility has {} entries for {} points",
            grid.visible.as_ref().map_or(0, Vec::len),
            grid.num_points()
        ))));
    }
    let kind = match grid.geometry() {
        crate::GridGeometry::Uniform { .. } => "uniform",
        crate::GridGeometry::Rectilinear { .. } => "rectilinear",
        crate::GridGeometry::Curvilinear { .. } => "curvilinear",
    };
    let refuse = |why: String| Err(ImportError::unsupported(path, Location::File, why));
    match format {
        Format::Vti if kind != "uniform" => refuse(format!(
            "a .vti holds a uniform grid (one origin and spacing), and this grid is {kind}; \
             write .vtk (legacy {}) or .vtu (its tetrahedra) instead",
            if kind == "rectilinear" {
                "RECTILINEAR_GRID"
            } else {
                "STRUCTURED_GRID"
            }
        )),
        Format::Vti => write_atomic(path, |w| vti::write(grid, w, opts)),
        Format::Vtr if kind == "curvilinear" => refuse(
            "a .vtr holds a rectilinear grid (one coordinate list per axis), and this grid is \
             curvilinear; write .vtk (legacy STRUCTURED_GRID) or .vtu (its tetrahedra) instead"
                .into(),
        ),
        Format::Vtr => write_atomic(path, |w| vti::write_rectilinear(grid, w, opts)),
        Format::VtkLegacy => write_atomic(path, |w| vtk_legacy::write_grid(grid, w, opts)),
        Format::Vtu | Format::Msh => {
            let (mesh, _) = grid.to_tet_mesh().map_err(mesh_err)?;
            write(&mesh, path, opts)
        }
        f => refuse(format!(
            "tetvis does not write {} files (it writes grids as .vti, .vtr, .vtk, .vtu and .msh)",
            f.name()
        )),
    }
}

/// Writes through a temporary file in `path`'s folder, renamed onto `path` only once `f`
/// succeeded and the data is flushed; on any failure `path` is untouched.
///
/// # Errors
/// [`ImportError::Io`] naming `path`.
pub fn write_atomic(
    path: &Path,
    f: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), ImportError> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let io = |e| ImportError::io(path, e);
    let tmp = tempfile::Builder::new()
        .prefix(".tetvis-")
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(io)?;
    {
        let mut w = std::io::BufWriter::with_capacity(1 << 20, tmp.as_file());
        f(&mut w).map_err(io)?;
        w.flush().map_err(io)?;
    }
    tmp.as_file().sync_all().map_err(io)?;
    // A temporary file is created private (0600); give the result the permissions of the
    // file it replaces, or the usual 0644 for a new one.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let perms = std::fs::metadata(path)
            .map(|m| m.permissions())
            .unwrap_or_else(|_| std::fs::Permissions::from_mode(0o644));
        tmp.as_file().set_permissions(perms).map_err(io)?;
    }
    tmp.persist(path)
        .map_err(|e| ImportError::io(path, e.error))?;
    Ok(())
}

/// Checks a count read from a header before anything is reserved for it: `count` items of at
/// least `min_bytes_each` bytes must fit in the `remaining` bytes of input. Returns the count
/// as a `usize`.
///
/// # Errors
/// [`ImportError::Malformed`] naming `what` when they cannot fit.
pub fn check_count(
    path: &Path,
    at: Location,
    what: &str,
    count: u64,
    min_bytes_each: u64,
    remaining: usize,
) -> Result<usize, ImportError> {
    let need = count.checked_mul(min_bytes_each.max(1));
    match need {
        Some(n) if n <= remaining as u64 => usize::try_from(count)
            .map_err(|_| ImportError::malformed(path, at, format!("{what}: count {count} is too large"))),
        _ => Err(ImportError::malformed(
            path,
            at,
            format!(
                "{what}: the header claims {count}, which needs at least {} bytes, but only {remaining} remain",
                count.saturating_mul(min_bytes_each.max(1))
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_keeps_old_file_on_failure() -> Result<(), ImportError> {
        let dir = tempfile::tempdir().map_err(|e| ImportError::io("tmp", e))?;
        let p = dir.path().join("a.txt");
        write_atomic(&p, |w| w.write_all(b"old"))?;
        let r = write_atomic(&p, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("boom"))
        });
        assert!(r.is_err());
        assert_eq!(
            std::fs::read(&p).map_err(|e| ImportError::io(&p, e))?,
            b"old"
        );
        let leftovers = std::fs::read_dir(dir.path())
            .map_err(|e| ImportError::io("tmp", e))?
            .count();
        assert_eq!(leftovers, 1, "temporary file left behind");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&p)
                .map_err(|e| ImportError::io(&p, e))?
                .permissions()
                .mode();
            assert_eq!(mode & 0o777, 0o644);
        }
        Ok(())
    }

    #[test]
    fn huge_claimed_counts_are_errors() {
        let e = check_count(
            Path::new("x"),
            Location::Line(3),
            "cells",
            1_000_000_000_000,
            4,
            100,
        );
        assert!(e.is_err());
        assert_eq!(
            check_count(Path::new("x"), Location::Line(3), "cells", 10, 4, 100).ok(),
            Some(10)
        );
    }
}
