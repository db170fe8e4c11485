//! `tetvis convert`: read any format, write .vtu, .msh or .vtk, keeping every field.

use std::path::PathBuf;

use tetvis::mesh::io::{self, WriteOptions};

use crate::load::{load, InputArgs};
use crate::progress::Stages;
use crate::Failure;

/// Arguments of `tetvis convert`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    input: InputArgs,
    /// The output file; its extension picks the format: .vtu (binary appended, zlib),
    /// .msh (Gmsh 4.1 binary) or .vtk (legacy binary).
    output: PathBuf,
    /// Write text instead of binary.
    #[arg(long)]
    ascii: bool,
}

/// Runs `tetvis convert`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    let out = args.output.as_path();
    match io::Format::from_path(out) {
        Some(io::Format::Vtu | io::Format::Msh | io::Format::VtkLegacy) => {}
        _ => {
            return Err(Failure::BadInput(anyhow::anyhow!(
                "{}: tetvis writes .vtu, .msh and .vtk files; pick one of those extensions",
                out.display()
            )))
        }
    }
    let stages = Stages::new(quiet);
    let loaded = load(&args.input, &stages)?;
    if loaded.mesh.num_cells() == 0 {
        return Err(Failure::BadInput(anyhow::anyhow!(
            "{}: has no solid cells, so there are no tetrahedra to write",
            args.input.file.display()
        )));
    }
    stages.stage(format!("writing {}", out.display()));
    io::write(
        &loaded.mesh,
        out,
        &WriteOptions::DEFAULT.with_ascii(args.ascii),
    )?;
    stages.finish();
    if !quiet {
        errln!(
            "wrote {} ({} points, {} tetrahedra, {} fields)",
            out.display(),
            loaded.mesh.num_points(),
            loaded.mesh.num_cells(),
            loaded.mesh.point_data().len() + loaded.mesh.cell_data().len()
        );
    }
    Ok(())
}
