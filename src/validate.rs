//! `tetvis validate`: every problem in a mesh, with exit code 1 when there is one.

use crate::load::{load, InputArgs};
use crate::progress::Stages;
use crate::Failure;

/// Arguments of `tetvis validate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    input: InputArgs,
    /// List at most this many problems (the counts always cover all of them).
    #[arg(long, default_value_t = 20)]
    max_listed: usize,
}

/// Runs `tetvis validate`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    let stages = Stages::new(quiet);
    let loaded = load(&args.input, &stages)?;
    stages.stage("validating");
    let report = loaded.mesh.validate();
    stages.finish();
    let file = args.input.file.display();
    let mut out = String::new();
    if report.is_valid() {
        outln!(
            out,
            "{file}: valid ({} tetrahedra)",
            loaded.mesh.num_cells()
        );
        crate::emit(&out);
        return Ok(());
    }
    outln!(out, "{file}: {}", report.summary());
    for p in report.problems.iter().take(args.max_listed) {
        outln!(out, "  {p}");
    }
    if report.problems.len() > args.max_listed {
        outln!(
            out,
            "  ... and {} more",
            report.problems.len() - args.max_listed
        );
    }
    crate::emit(&out);
    Err(Failure::CheckFailed)
}
