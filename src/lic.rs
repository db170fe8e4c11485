//! `tetvis lic`: 3D line integral convolution of a vector field onto a uniform grid (`.vti`).

use std::path::PathBuf;

use anyhow::Context;
use serde_json::json;
use tetvis::flow::{
    demo, lic_with_progress, Integrator, Kernel, Length, LicInput, LicOptions, LicStats, Method,
    Normalization, Weight,
};
use tetvis::mesh::io::{self, WriteOptions};
use tetvis::mesh::{Grid, TetMesh};

use crate::load::{display_name, load_drawable, Drawable, InputArgs};
use crate::progress::Stages;
use crate::Failure;

/// Points per axis of the embedded default field's grid.
const DEFAULT_SCENE_POINTS: usize = 128;

/// `NX,NY,NZ`.
fn parse_dims(s: &str) -> Result<[usize; 3], String> {
    let parts: Vec<&str> = s.split(',').collect();
    if parts.len() != 3 {
        return Err(format!("'{s}' is not NX,NY,NZ (e.g. 128,128,128)"));
    }
    let mut d = [0usize; 3];
    for (k, p) in parts.iter().enumerate() {
        d[k] = p
            .trim()
            .parse()
            .map_err(|_| format!("'{p}' is not a point count"))?;
    }
    Ok(d)
}

fn flow_value<T: std::str::FromStr<Err = tetvis::flow::FlowError>>(s: &str) -> Result<T, String> {
    s.parse()
        .map_err(|e: tetvis::flow::FlowError| e.to_string())
}

/// Arguments of `tetvis lic`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
F_out(x) = ∫ F_in(p(x, s)) k(s) ds / ∫ k(s) ds over s ∈ [−L, L] along the streamline through \
x (arc length). The output is a uniform grid of points spanning the input's bounding box \
(default: the input grid itself when it is uniform; otherwise 128 points along the longest \
side), with the point fields lic, inside (0 outside a mesh's domain) and, for --method fast, \
hits. The input texture is seeded white noise on the output grid (piecewise constant on each \
point's box), or a point scalar of a grid input (--input).

With no INPUT: the field E of the embedded two-charge scene (the seed paper's Figure 1) on a \
128³ grid over [−1, 1]³.

Examples:
  tetvis lic -o lic.vti
  tetvis render lic.vti --field lic --tf grey.json -o lic.png
  tetvis lic --weight magnitude --method fast --length 10v -o lic.vti
  tetvis lic ball.vtu --vector velocity --grid 96,96,96 --kernel ripple:0.5 -o ball_lic.vti")]
pub struct Args {
    /// The input (a mesh or a uniform/rectilinear grid, any format `tetvis info` reads); none:
    /// the embedded two-charge field.
    file: Option<PathBuf>,
    /// The vector field (3 components, point data). Default with no INPUT: `E`.
    #[arg(long, value_name = "FIELD")]
    vector: Option<String>,
    /// Output grid points per axis.
    #[arg(long, value_parser = parse_dims, value_name = "NX,NY,NZ")]
    grid: Option<[usize; 3]>,
    /// The kernel's half-length L: in world units, or `Nv` for N spacings of the output
    /// grid (the smallest).
    #[arg(long, value_parser = flow_value::<Length>, default_value = "10v", value_name = "L|Nv", allow_hyphen_values = true)]
    length: Length,
    /// box, or the Hanning ripple ½(1 + cos(πs/L))·½(1 + cos(F·πs/L + PHASE)) for
    /// animation (F = 4 by default).
    #[arg(long, value_parser = flow_value::<Kernel>, default_value = "box", value_name = "box|ripple:PHASE[,F]")]
    kernel: Kernel,
    /// variable: divide by the kernel area traversed (boundaries keep the input's range);
    /// fixed: by the full area (truncated streamlines darken).
    #[arg(long, value_parser = flow_value::<Normalization>, default_value = "variable", value_name = "variable|fixed")]
    normalize: Normalization,
    /// exact: one streamline per output point, integrated exactly over the texture's boxes;
    /// fast: FastLIC (Stalling–Hege), long streamlines shared by every point they pass.
    #[arg(long, value_parser = flow_value::<Method>, default_value = "exact", value_name = "exact|fast")]
    method: Method,
    /// The streamline integrator: euler (variable step to the next cell face), rk4:H (fixed
    /// step H in world units), adaptive:TOL (Dormand–Prince 5(4), local error ≤ TOL × the
    /// smallest spacing).
    #[arg(long, value_parser = flow_value::<Integrator>, default_value = "adaptive:1e-6", value_name = "euler|rk4:H|adaptive:TOL")]
    integrator: Integrator,
    /// The white noise's seed (the same noise on every machine and thread count).
    #[arg(long, default_value_t = 1, value_name = "S")]
    noise_seed: u64,
    /// magnitude: the noise times |v|/max|v| (slow regions fade, as in the seed paper).
    #[arg(long, value_parser = flow_value::<Weight>, default_value = "none", value_name = "none|magnitude")]
    weight: Weight,
    /// Convolve this point scalar of a grid input instead of noise (default output grid
    /// only).
    #[arg(long, value_name = "FIELD")]
    input: Option<String>,
    /// Write the run's statistics as JSON.
    #[arg(long, value_name = "F")]
    stats_json: Option<PathBuf>,
    /// The output grid: .vti (VTK image data) or .vtk (legacy structured points).
    #[arg(short, long, value_name = "OUT.vti", default_value = "lic.vti")]
    output: PathBuf,
}

/// The input as read: a grid, a mesh, or the default field.
enum Source {
    Grid(Grid),
    Mesh(TetMesh),
}

/// Runs `tetvis lic`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    let out = args.output.as_path();
    match io::Format::from_path(out) {
        Some(io::Format::Vti | io::Format::VtkLegacy) => {}
        _ => {
            return Err(Failure::BadInput(anyhow::anyhow!(
                "{}: tetvis lic writes a uniform grid as .vti (VTK image data) or .vtk (legacy \
                 structured points); pick one of those extensions",
                out.display()
            )))
        }
    }
    let stages = Stages::new(quiet);
    let (source, name, vector) = match &args.file {
        None => {
            stages.stage(format!(
                "making the two-charge field on a {DEFAULT_SCENE_POINTS}³ grid"
            ));
            let g = demo::two_charge_grid(DEFAULT_SCENE_POINTS)?;
            let v = args.vector.clone().unwrap_or_else(|| "E".to_string());
            (Source::Grid(g), "the two-charge field".to_string(), v)
        }
        Some(file) => {
            let vector = args
                .vector
                .clone()
                .ok_or_else(|| anyhow::anyhow!("--vector FIELD is required with an input file"))?;
            let input = InputArgs {
                file: file.clone(),
                q: None,
            };
            // Every grid is kept as it is (LIC reads uniform and rectilinear grids and names
            // what it refuses); other data is converted to tetrahedra.
            let source = match load_drawable(&input, &stages, |_| true)?.0 {
                Drawable::Grid(g) => Source::Grid(g),
                Drawable::Tets(mesh) => Source::Mesh(mesh),
            };
            (source, display_name(file), vector)
        }
    };
    let mut opts = LicOptions::new(vector);
    opts.grid = args.grid;
    opts.length = args.length;
    opts.kernel = args.kernel;
    opts.normalization = args.normalize;
    opts.method = args.method;
    opts.integrator = args.integrator;
    opts.seed = args.noise_seed;
    opts.weight = args.weight;
    opts.input.clone_from(&args.input);
    let input = match &source {
        Source::Grid(g) => LicInput::Grid(g),
        Source::Mesh(m) => LicInput::Mesh(m),
    };
    let what = format!("line integral convolution ({})", args.method);
    stages.stage(what.clone());
    let (grid, stats) = lic_with_progress(input, &opts, &|f| stages.percent(&what, f))
        .with_context(|| format!("{name}: cannot compute the LIC"))?;
    drop(source);
    stages.stage(format!("writing {}", out.display()));
    io::write_grid(&grid, out, &WriteOptions::DEFAULT)?;
    stages.finish();
    if let Some(path) = &args.stats_json {
        let j = stats_json(&name, &args.output, &opts, &stats);
        io::write_atomic(path, |w| w.write_all(format!("{j:#}\n").as_bytes()))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if !quiet {
        let [nx, ny, nz] = stats.grid;
        errln!(
            "wrote {} ({nx}×{ny}×{nz} points, L = {:.4}, {} streamlines, {:.2} s, {:.2} M points/s)",
            out.display(),
            stats.length,
            stats.streamlines,
            stats.seconds,
            stats.points_per_second / 1e6
        );
    }
    Ok(())
}

/// The statistics as JSON (the keys the issue promises, and the options used).
fn stats_json(
    name: &str,
    output: &std::path::Path,
    opts: &LicOptions,
    s: &LicStats,
) -> serde_json::Value {
    json!({
        "input": name,
        "output": output.display().to_string(),
        "grid": s.grid,
        "method": s.method.to_string(),
        "seconds": s.seconds,
        "streamlines": s.streamlines,
        "steps": s.steps,
        "mean_hits": s.mean_hits,
        "points_per_second": s.points_per_second,
        "length": s.length,
        "inside": s.inside,
        "kernel": opts.kernel.to_string(),
        "normalize": opts.normalization.to_string(),
        "integrator": opts.integrator.to_string(),
        "noise_seed": opts.seed,
        "weight": opts.weight.to_string(),
        "vector": opts.vector,
        "threads": rayon::current_num_threads(),
    })
}
