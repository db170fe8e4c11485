//! `tetvis convert`: read any format, write .vtu, .msh, .vtk, .vti or .vtr, keeping every
//! field. A grid stays a grid in the formats that hold grids (.vti, .vtr, .vtk); to .vtu and
//! .msh it is written as its tetrahedralization.

use std::path::PathBuf;

use anyhow::Context;
use tetvis::mesh::io::{self, Dataset, Format, WriteOptions};
use tetvis::mesh::{Grid, GridGeometry, TetMesh};

use crate::load::{display_name, read_dataset, InputArgs};
use crate::progress::Stages;
use crate::Failure;

/// Arguments of `tetvis convert`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    input: InputArgs,
    /// The output file; its extension picks the format: .vtu (binary appended, zlib),
    /// .msh (Gmsh 4.1 binary), .vtk (legacy binary), .vti (VTK image data: uniform grids)
    /// or .vtr (VTK rectilinear grid). A grid input stays a grid in .vtk (structured points,
    /// rectilinear or structured grid), .vti and .vtr; .vtu and .msh get its tetrahedra
    /// (6 per hexahedron).
    output: PathBuf,
    /// Write text instead of binary.
    #[arg(long)]
    ascii: bool,
}

fn bad(msg: String) -> Failure {
    Failure::BadInput(anyhow::anyhow!(msg))
}

/// Why `grid` cannot be written as `format`, if it cannot.
fn grid_refusal(grid: &Grid, format: Format) -> Option<String> {
    let kind = match grid.geometry() {
        GridGeometry::Uniform { .. } => return None,
        GridGeometry::Rectilinear { .. } if format == Format::Vtr => return None,
        GridGeometry::Rectilinear { .. } => "rectilinear",
        GridGeometry::Curvilinear { .. } => "curvilinear",
    };
    match format {
        Format::Vti => Some(format!(
            "a .vti holds a uniform grid (one origin and spacing), and this grid is {kind}; \
             write .vtk{} or .vtu (its tetrahedra) instead",
            if kind == "rectilinear" { ", .vtr" } else { "" }
        )),
        Format::Vtr => Some(
            "a .vtr holds a rectilinear grid (one coordinate list per axis), and this grid is \
             curvilinear; write .vtk or .vtu (its tetrahedra) instead"
                .into(),
        ),
        _ => None,
    }
}

/// Runs `tetvis convert`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    let out = args.output.as_path();
    let format = match Format::from_path(out) {
        Some(f @ (Format::Vtu | Format::Msh | Format::VtkLegacy | Format::Vti | Format::Vtr)) => f,
        _ => {
            return Err(bad(format!(
            "{}: tetvis writes .vtu, .msh, .vtk, .vti and .vtr files; pick one of those extensions",
            out.display()
        )))
        }
    };
    let opts = WriteOptions::DEFAULT.with_ascii(args.ascii);
    let input = args.input.file.as_path();
    let stages = Stages::new(quiet);
    let (_, data, _) = read_dataset(&args.input, &stages)?;
    let data = match data {
        Dataset::Grid(g) if matches!(format, Format::VtkLegacy | Format::Vti | Format::Vtr) => {
            if let Some(why) = grid_refusal(&g, format) {
                return Err(bad(format!("{}: {why}", out.display())));
            }
            stages.stage(format!("writing {}", out.display()));
            io::write_grid(&g, out, &opts)?;
            stages.finish();
            if !quiet {
                let [nx, ny, nz] = g.dims();
                errln!(
                    "wrote {} (a {nx}×{ny}×{nz} grid: {} points, {} cells, {} fields)",
                    out.display(),
                    g.num_points(),
                    g.num_cells(),
                    g.point_data.len() + g.cell_data.len()
                );
            }
            return Ok(());
        }
        Dataset::Unstructured(_) if matches!(format, Format::Vti | Format::Vtr) => {
            return Err(bad(format!(
                "{}: a .{} holds a {} grid; this input is an unstructured mesh (write .vtu, .msh or .vtk)",
                input.display(),
                format.name(),
                if format == Format::Vti {
                    "uniform"
                } else {
                    "rectilinear"
                }
            )));
        }
        d => d,
    };
    stages.stage(format!("converting {} to tetrahedra", display_name(input)));
    let (mesh, _) = TetMesh::from_dataset(data)
        .with_context(|| format!("{}: not a valid mesh", input.display()))?;
    if mesh.num_cells() == 0 {
        return Err(bad(format!(
            "{}: has no solid cells, so there are no tetrahedra to write",
            input.display()
        )));
    }
    stages.stage(format!("writing {}", out.display()));
    io::write(&mesh, out, &opts)?;
    stages.finish();
    if !quiet {
        errln!(
            "wrote {} ({} points, {} tetrahedra, {} fields)",
            out.display(),
            mesh.num_points(),
            mesh.num_cells(),
            mesh.point_data().len() + mesh.cell_data().len()
        );
    }
    Ok(())
}
