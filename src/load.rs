//! Loading a mesh file for a subcommand: read, convert to tetrahedra, time each step.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use tetvis::mesh::io::{self, Dataset};
use tetvis::mesh::TetConversion;
use tetvis::mesh::{Association, CellType, FieldSet, Grid, TetMesh};

use crate::progress::Stages;

/// What was loaded, and how.
pub struct Loaded {
    /// The format read.
    pub format: io::Format,
    /// The input cells by type (for grids: hexahedra or quads).
    pub input_cells: Vec<(CellType, usize)>,
    /// Grid dimensions and kind, when the file held a grid.
    pub grid: Option<([usize; 3], &'static str)>,
    /// The tetrahedral mesh.
    pub mesh: TetMesh,
    /// What the conversion did.
    pub conversion: TetConversion,
    /// The fields of the file (before conversion: cell fields cover every input cell, also
    /// those that give no tetrahedra).
    pub fields: Vec<FieldSummary>,
    /// Seconds spent reading the file and converting it.
    pub read_seconds: f64,
    /// The grid itself, when the file held one and the caller asked to keep it
    /// ([`load_keeping_grid`]).
    pub source_grid: Option<tetvis::mesh::Grid>,
}

/// A field's name, association, component count and range.
pub struct FieldSummary {
    /// The name.
    pub name: String,
    /// Point or cell.
    pub association: Association,
    /// Values per tuple.
    pub components: usize,
    /// The range of the value (scalars) or of the norm (otherwise).
    pub range: [f64; 2],
}

fn summaries(point: &FieldSet, cell: &FieldSet) -> Vec<FieldSummary> {
    let one = |f: &tetvis::mesh::Field, association| FieldSummary {
        name: f.name().to_string(),
        association,
        components: f.components(),
        range: f.range(),
    };
    point
        .iter()
        .map(|f| one(f, Association::Point))
        .chain(cell.iter().map(|f| one(f, Association::Cell)))
        .collect()
}

/// Options shared by the subcommands that read a mesh.
#[derive(clap::Args, Debug, Clone)]
pub struct InputArgs {
    /// The mesh file (.vtk .vtu .vtp .vti .vtr .msh .node/.ele .mesh .obj .gltf/.glb .off .ply
    /// .stl .xyz/.pts, PLOT3D .bin/.x/.q).
    pub file: PathBuf,
    /// PLOT3D only: the Q (solution) file; by default the grid file's name with `xyz`
    /// replaced by `q` is used when it exists.
    #[arg(long, value_name = "FILE")]
    pub q: Option<PathBuf>,
}

/// Reads the input file as it is (no conversion); returns its format and the seconds taken.
pub fn read_dataset(
    args: &InputArgs,
    stages: &Stages,
) -> anyhow::Result<(io::Format, Dataset, f64)> {
    let path = args.file.as_path();
    let format =
        io::Format::from_path(path).ok_or_else(|| tetvis::mesh::ImportError::UnknownFormat {
            path: path.to_path_buf(),
            known: io::KNOWN_EXTENSIONS,
        })?;
    if args.q.is_some() && format != io::Format::Plot3d {
        anyhow::bail!(
            "--q is for PLOT3D grids only, and {} is not one",
            path.display()
        );
    }
    stages.stage(format!("reading {}", display_name(path)));
    let t0 = Instant::now();
    let data = match (&args.q, format) {
        (Some(q), io::Format::Plot3d) => io::plot3d::read_files(path, Some(q.as_path()))?,
        _ => io::read(path)?,
    };
    Ok((format, data, t0.elapsed().as_secs_f64()))
}

/// Reads and converts the input.
pub fn load(args: &InputArgs, stages: &Stages) -> anyhow::Result<Loaded> {
    load_inner(args, stages, false)
}

/// [`load`], keeping a copy of the grid when the file holds one (for the lattice order).
pub fn load_keeping_grid(args: &InputArgs, stages: &Stages) -> anyhow::Result<Loaded> {
    load_inner(args, stages, true)
}

/// What a renderer draws: tetrahedra, or a grid kept as it is.
pub enum Drawable {
    /// The input converted to tetrahedra.
    Tets(TetMesh),
    /// A grid drawn as it is (never tetrahedralized).
    Grid(Grid),
}

/// Reads the input and converts it to tetrahedra, unless it holds a grid that `keep`
/// accepts: that grid is returned as it is, and no tetrahedra are ever made of it. Also
/// returns the fields of the file.
pub fn load_drawable(
    args: &InputArgs,
    stages: &Stages,
    keep: impl FnOnce(&Grid) -> bool,
) -> anyhow::Result<(Drawable, Vec<FieldSummary>)> {
    let (_, data, _) = read_dataset(args, stages)?;
    let fields = fields_of(&data);
    let drawable = match data {
        Dataset::Grid(g) if keep(&g) => Drawable::Grid(g),
        data => Drawable::Tets(convert(args.file.as_path(), data, stages)?.0),
    };
    Ok((drawable, fields))
}

fn fields_of(data: &Dataset) -> Vec<FieldSummary> {
    match data {
        Dataset::Unstructured(m) => summaries(&m.point_data, &m.cell_data),
        Dataset::Grid(g) => summaries(&g.point_data, &g.cell_data),
    }
}

/// Converts what was read to tetrahedra.
fn convert(
    path: &Path,
    data: Dataset,
    stages: &Stages,
) -> anyhow::Result<(TetMesh, TetConversion)> {
    stages.stage(format!("converting {} to tetrahedra", display_name(path)));
    TetMesh::from_dataset(data).with_context(|| format!("{}: not a valid mesh", path.display()))
}

fn load_inner(args: &InputArgs, stages: &Stages, keep_grid: bool) -> anyhow::Result<Loaded> {
    let path = args.file.as_path();
    let t0 = Instant::now();
    let (format, data, _) = read_dataset(args, stages)?;
    let fields = fields_of(&data);
    let (input_cells, grid) = match &data {
        Dataset::Unstructured(m) => (m.type_counts(), None),
        Dataset::Grid(g) => {
            let kind = match g.geometry() {
                tetvis::mesh::GridGeometry::Uniform { .. } => "uniform",
                tetvis::mesh::GridGeometry::Rectilinear { .. } => "rectilinear",
                tetvis::mesh::GridGeometry::Curvilinear { .. } => "curvilinear",
            };
            let t = if g.is_solid() {
                CellType::Hexahedron
            } else {
                CellType::Quad
            };
            let n = g.num_cells();
            (
                if n > 0 { vec![(t, n)] } else { vec![] },
                Some((g.dims(), kind)),
            )
        }
    };
    let source_grid = match &data {
        Dataset::Grid(g) if keep_grid => Some(g.clone()),
        _ => None,
    };
    let (mesh, conversion) = convert(path, data, stages)?;
    let read_seconds = t0.elapsed().as_secs_f64();
    Ok(Loaded {
        format,
        input_cells,
        grid,
        mesh,
        conversion,
        fields,
        read_seconds,
        source_grid,
    })
}

/// The file name of a path, for messages.
pub fn display_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The peak resident memory of this process, in bytes (Linux; `None` elsewhere).
pub fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
