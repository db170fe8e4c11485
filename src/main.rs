//! The tetvis command-line tool: thin subcommands over the tetvis crates.
//!
//! Exit codes: 0 on success, 1 when a check fails, 2 on bad input or usage.

/// `outln!(out, ...)`: a line into the `String` a subcommand prints at its end with [`emit`].
macro_rules! outln {
    ($out:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($out, $($arg)*);
    }};
}

/// `errln!(...)`: a line on standard error, ignoring a closed stream (never a panic).
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr().lock(), $($arg)*);
    }};
}

mod bench;
mod camera_args;
mod check_delaunay;
mod convert;
mod delaunay;
mod flowvol;
mod info;
mod lic;
mod load;
mod progress;
mod render;
mod sort;
mod sort_check;
mod surface_args;
mod validate;
mod view_args;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Visibility, sorting and volume rendering for unstructured tetrahedral meshes.
#[derive(Parser, Debug)]
#[command(name = "tetvis", version, about, long_about = None, propagate_version = true)]
struct Cli {
    /// No progress bars or notes on standard error.
    #[arg(short, long, global = true)]
    quiet: bool,

    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Print a mesh's points, cells, fields, bounds, boundary and validation summary.
    Info(info::Args),
    /// Convert a mesh or grid to another format (.vtu, .msh, .vtk, .vti, .vtr), keeping every field.
    Convert(convert::Args),
    /// Check a mesh and list every problem found; exits 1 when there is one.
    Validate(validate::Args),
    /// Tetrahedralize a point set, or a surface's vertices and interior points (Delaunay).
    Delaunay(delaunay::Args),
    /// Check exactly that a mesh is the Delaunay tetrahedralization of its points; exits 1 when not.
    CheckDelaunay(check_delaunay::Args),
    /// Order the cells back to front (or front to back) for a view, exactly; writes the order.
    Sort(sort::Args),
    /// Check exactly that an order of the cells is a visibility order for a view; exits 1 when not.
    SortCheck(sort_check::Args),
    /// Volume-render a mesh (or, with no file, the embedded default scene) to PNG or EXR.
    Render(Box<render::Args>),
    /// Line integral convolution of a vector field (or, with no file, the embedded two-charge
    /// field) onto a uniform grid, written as .vti.
    Lic(Box<lic::Args>),
    /// The flow volume of a seed polygon or disk (smoke swept by a velocity field), as a
    /// tetrahedral mesh with its density, per frame, or rendered as smoke.
    Flowvol(Box<flowvol::Args>),
    /// Time every ray-casting setting against its error on seeded meshes; JSON, markdown and SVG.
    Bench(bench::Args),
}

/// How a subcommand failed.
#[derive(Debug)]
pub enum Failure {
    /// The input or the usage is bad (exit 2).
    BadInput(anyhow::Error),
    /// A check ran and failed (exit 1); the report has been printed.
    CheckFailed,
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Self::BadInput(e.into())
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return match e.kind() {
                clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion => {
                    ExitCode::SUCCESS
                }
                _ => ExitCode::from(2),
            };
        }
    };
    let result = match &cli.command {
        Command::Info(a) => info::run(a, cli.quiet),
        Command::Convert(a) => convert::run(a, cli.quiet),
        Command::Validate(a) => validate::run(a, cli.quiet),
        Command::Delaunay(a) => delaunay::run(a, cli.quiet),
        Command::CheckDelaunay(a) => check_delaunay::run(a, cli.quiet),
        Command::Sort(a) => sort::run(a, cli.quiet),
        Command::SortCheck(a) => sort_check::run(a, cli.quiet),
        Command::Render(a) => render::run(a, cli.quiet),
        Command::Lic(a) => lic::run(a, cli.quiet),
        Command::Flowvol(a) => flowvol::run(a, cli.quiet),
        Command::Bench(a) => bench::run(a, cli.quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::CheckFailed) => ExitCode::from(1),
        Err(Failure::BadInput(e)) => {
            errln!("error: {}", error_line(&e));
            ExitCode::from(2)
        }
    }
}

/// Prints a subcommand's output. A closed pipe (`tetvis info x.vtu | head -1`) is not an
/// error: the reader has what it wanted.
pub fn emit(text: &str) {
    use std::io::Write as _;
    let mut o = std::io::stdout().lock();
    let _ = o.write_all(text.as_bytes()).and_then(|()| o.flush());
}

/// The error and its causes on one line, leaving out causes already spelled out by the
/// message before them.
fn error_line(e: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if !line.contains(&text) {
            if !line.is_empty() {
                line.push_str(": ");
            }
            line.push_str(&text);
        }
    }
    line
}
