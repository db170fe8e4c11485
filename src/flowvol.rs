//! `tetvis flowvol`: the flow volume of a seed polygon or disk (Max, Becker & Crawfis 1993),
//! written as a tetrahedral mesh, one per frame, or rendered as smoke.

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde_json::json;
use tetvis::flow::demo::TwoChargeBall;
use tetvis::flow::volume::{
    flow_volume_with_progress, Advection, FlowStats, FlowVolume, FlowVolumeOptions, Puffs, Seed,
};
use tetvis::flow::{FlowError, GridField, MeshField};
use tetvis::mesh::io::{self, WriteOptions};
use tetvis::mesh::{GridGeometry, TetMesh};
use tetvis::render::mapping::Mapping;
use tetvis::render::{
    render_with, AdditiveSettings, FrameCache, OpaqueSurface, RenderMethod, RenderOptions, Scene,
};

use crate::camera_args::CameraArgs;
use crate::load::{display_name, load_drawable, Drawable, InputArgs};
use crate::progress::Stages;
use crate::surface_args::SurfaceArgs;
use crate::view_args::parse_vec3;
use crate::Failure;

fn flow_value<T: std::str::FromStr<Err = FlowError>>(s: &str) -> Result<T, String> {
    s.parse().map_err(|e: FlowError| e.to_string())
}

/// Arguments of `tetvis flowvol`.
#[derive(clap::Args, Debug)]
#[command(after_help = "\
Every seed point is advected in time steps DT up to T; consecutive layers bound prisms, cut \
into tetrahedra by the global diagonal rule, refined where neighbouring points drift more \
than --max-edge apart (new traces from the seed: no seam, no hanging node). Each cell has \
density = ρ0·V0/V (V0 its volume when its younger layer left the seed), point field age \
and cell field release.

With no FIELD_MESH: the embedded scene's two-charge field E (exact) in the unit ball.

With --frames N, OUT is a pattern such as flow_%04d.vtu: frame k − 1 is the state at \
T·k/N (the same traces cut later). With --render, OUT is an image (.png or .exr) rendered \
additively (one constant material, no sort) with the camera options.

Examples:
  tetvis flowvol --seed-disk -0.3,0,0,1,0,0,0.12 --time 0.05 -o flow.vtu
  tetvis render flow.vtu --field density --method additive --glow 4,3.6,3.2 --absorb 4 -o flow.png
  tetvis flowvol --seed-disk -0.3,0,0,1,0,0,0.12 --time 0.05 --frames 25 --render -o smoke_%04d.png
  tetvis flowvol --seed-disk -0.3,0,0,1,0,0,0.12 --time 0.05 --render --glow 4,3.6,3.2 --absorb 4 \
      --surface fixtures/surfaces/cubes.obj --surface-color 0.9,0.55,0.3 -o aerogel.png
  tetvis flowvol wind.vtu --vector velocity --seed-polygon '0,0,0;1,0,0;1,1,0' --time 4 \\
      --puffs 1,0.3 --stats-json stats.json -o puffs.vtu")]
pub struct Args {
    /// A mesh or grid with a point vector field (any format `tetvis info` reads); none: the
    /// embedded two-charge field.
    file: Option<PathBuf>,
    /// The velocity field (3 components, point data). Default with no FIELD_MESH: `E`.
    #[arg(long, value_name = "FIELD")]
    vector: Option<String>,
    /// The seed polygon (planar or not), its vertices in order.
    #[arg(long, value_name = "x,y,z;x,y,z;...", value_parser = flow_value_polygon, allow_hyphen_values = true,
          required_unless_present = "seed_disk", conflicts_with = "seed_disk")]
    seed_polygon: Option<Seed>,
    /// The seed disk: centre, normal, radius.
    #[arg(long, value_name = "CX,CY,CZ,NX,NY,NZ,R", value_parser = flow_value_disk, allow_hyphen_values = true)]
    seed_disk: Option<Seed>,
    /// Spacing of the seed's sample points (default: the seed's size / 8).
    #[arg(long, value_name = "S")]
    seed_spacing: Option<f64>,
    /// T: how long smoke is released and advected (time units of the field).
    #[arg(long, value_name = "T")]
    time: f64,
    /// The time step (default T/100; the last one shortened to end on T).
    #[arg(long, value_name = "DT", allow_hyphen_values = true)]
    dt: Option<f64>,
    /// rk4 (one step per DT), rk4:H (steps of at most H) or adaptive:TOL (Dormand–Prince,
    /// local error ≤ TOL × the field's length unit).
    #[arg(long, value_parser = flow_value::<Advection>, default_value = "rk4", value_name = "rk4|rk4:H|adaptive:TOL")]
    integrator: Advection,
    /// The longest front edge before a new trace splits it (default 2 × the seed spacing).
    #[arg(long, value_name = "E", allow_hyphen_values = true)]
    max_edge: Option<f64>,
    /// ρ0, the density at release.
    #[arg(
        long,
        value_name = "RHO",
        default_value_t = 1.0,
        allow_hyphen_values = true
    )]
    density: f64,
    /// The density clamp (default 100·ρ0).
    #[arg(long, value_name = "RHO")]
    max_density: Option<f64>,
    /// Release smoke only during [kP, kP + D).
    #[arg(long, value_parser = flow_value::<Puffs>, value_name = "P,D")]
    puffs: Option<Puffs>,
    /// N frames at T·k/N (OUT is then a pattern with %04d).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=100_000))]
    frames: Option<u32>,
    /// Render each state to an image (additive smoke) instead of writing meshes.
    #[arg(long)]
    render: bool,
    #[command(flatten)]
    view: CameraArgs,
    #[command(flatten)]
    surface: SurfaceArgs,
    /// --render: glow per unit length per unit density (linear RGB).
    #[arg(long, value_parser = parse_vec3, value_name = "R,G,B", default_value = "1,1,1", requires = "render")]
    glow: [f64; 3],
    /// --render: extinction per unit length per unit density (default: 4 / the volume's
    /// bounding-box diagonal).
    #[arg(long, value_name = "TAU", requires = "render")]
    absorb: Option<f64>,
    /// --render: radiance behind the smoke (linear RGB).
    #[arg(long, value_parser = parse_vec3, value_name = "R,G,B", default_value = "0,0,0", requires = "render")]
    background: [f64; 3],
    /// --render, PNG only: scale by 2^EV and apply the sRGB curve.
    #[arg(
        long,
        value_name = "EV",
        allow_hyphen_values = true,
        requires = "render"
    )]
    exposure: Option<f64>,
    /// Write the build's statistics as JSON.
    #[arg(long, value_name = "F")]
    stats_json: Option<PathBuf>,
    /// The mesh (.vtu, .vtk, .msh), or with --render the image (.png, .exr); with --frames a
    /// pattern such as flow_%04d.vtu.
    #[arg(short, long, value_name = "OUT", default_value = "flow.vtu")]
    output: PathBuf,
}

fn flow_value_polygon(s: &str) -> Result<Seed, String> {
    Seed::parse_polygon(s).map_err(|e| e.to_string())
}

fn flow_value_disk(s: &str) -> Result<Seed, String> {
    Seed::parse_disk(s).map_err(|e| e.to_string())
}

/// `pattern` with its `%0Nd` (or `%d`) replaced by `k`; None when it has none.
fn frame_path(pattern: &Path, k: usize) -> Option<PathBuf> {
    let text = pattern.to_str()?;
    let start = text.find('%')?;
    let rest = &text[start + 1..];
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    let after = &rest[digits.len()..];
    let tail = after.strip_prefix('d')?;
    let width: usize = if digits.is_empty() {
        0
    } else {
        digits.parse().ok()?
    };
    Some(PathBuf::from(format!(
        "{}{k:0width$}{tail}",
        &text[..start]
    )))
}

/// The vector field to advect through.
enum Field {
    Ball,
    Grid(GridField),
    Mesh(TetMesh),
}

/// Runs `tetvis flowvol`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    Ok(flowvol(args, quiet)?)
}

fn flowvol(args: &Args, quiet: bool) -> anyhow::Result<()> {
    let out = args.output.as_path();
    let format = io::Format::from_path(out);
    if args.render {
        let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("");
        anyhow::ensure!(
            ext.eq_ignore_ascii_case("png") || ext.eq_ignore_ascii_case("exr"),
            "{}: --render writes an image: use .png or .exr",
            out.display()
        );
    } else {
        anyhow::ensure!(
            matches!(
                format,
                Some(io::Format::Vtu | io::Format::VtkLegacy | io::Format::Msh)
            ),
            "{}: tetvis flowvol writes a tetrahedral mesh: use .vtu, .vtk or .msh (or \
             --render and .png)",
            out.display()
        );
    }
    anyhow::ensure!(
        args.render || args.surface.surface.is_none(),
        "--surface draws opaque geometry in the rendered frames: it needs --render"
    );
    let has_pattern = frame_path(out, 0).is_some();
    match args.frames {
        Some(_) => anyhow::ensure!(
            has_pattern,
            "{}: with --frames the output must be a pattern such as flow_%04d.vtu",
            out.display()
        ),
        None => anyhow::ensure!(
            !has_pattern,
            "{}: the output is a pattern; give --frames N",
            out.display()
        ),
    }
    let seed = args
        .seed_polygon
        .clone()
        .or_else(|| args.seed_disk.clone())
        .ok_or_else(|| anyhow::anyhow!("give --seed-polygon or --seed-disk"))?;
    let mut opts = FlowVolumeOptions::new(seed, args.time);
    opts.seed_spacing = args.seed_spacing;
    opts.dt = args.dt;
    opts.advection = args.integrator;
    opts.max_edge = args.max_edge;
    opts.density = args.density;
    opts.max_density = args.max_density;
    opts.puffs = args.puffs;
    opts.frames = args.frames.map(|n| n as usize);
    let stages = Stages::new(quiet);
    // The surface before the volume: a bad one fails fast.
    let surface = args.surface.load(&stages)?;
    let (field, name) = match &args.file {
        None => {
            if let Some(v) = &args.vector {
                anyhow::ensure!(
                    v == "E",
                    "the embedded two-charge field has one vector field, E, not {v:?}"
                );
            }
            (Field::Ball, "the two-charge field".to_string())
        }
        Some(file) => {
            let vector = args
                .vector
                .clone()
                .ok_or_else(|| anyhow::anyhow!("--vector FIELD is required with a FIELD_MESH"))?;
            let input = InputArgs {
                file: file.clone(),
                q: None,
            };
            let keep = |g: &tetvis::mesh::Grid| {
                !matches!(g.geometry(), GridGeometry::Curvilinear { .. }) && g.visible.is_none()
            };
            let field = match load_drawable(&input, &stages, keep)?.0 {
                Drawable::Grid(g) => {
                    Field::Grid(GridField::new(&g, &vector).with_context(|| display_name(file))?)
                }
                Drawable::Tets(m) => Field::Mesh(m),
            };
            (field, display_name(file))
        }
    };
    let what = "building the flow volume";
    stages.stage(what);
    let mut progress = |f: f64| stages.percent(what, f);
    let built = match &field {
        Field::Ball => flow_volume_with_progress(&TwoChargeBall, &opts, &mut progress),
        Field::Grid(g) => flow_volume_with_progress(g, &opts, &mut progress),
        Field::Mesh(m) => {
            let vector = args.vector.as_deref().unwrap_or("E");
            let f = MeshField::new(m, vector).with_context(|| name.clone())?;
            flow_volume_with_progress(&f, &opts, &mut progress)
        }
    };
    let vol = built.with_context(|| format!("{name}: cannot build the flow volume"))?;
    let times: Vec<f64> = vol.frame_times().to_vec();
    let last = vol.mesh().context("the flow volume")?;
    anyhow::ensure!(
        last.num_cells() > 0,
        "{name}: the flow volume is empty (every trace stopped in its first step)"
    );
    if args.render {
        render_frames(args, &vol, &last, &times, surface.as_ref(), &stages)?;
    } else {
        for (k, &t) in times.iter().enumerate() {
            let path = match args.frames {
                Some(_) => frame_path(out, k).unwrap_or_else(|| out.to_path_buf()),
                None => out.to_path_buf(),
            };
            stages.stage(format!("writing {}", path.display()));
            let mesh = if k + 1 == times.len() {
                None
            } else {
                Some(vol.mesh_at(t)?)
            };
            io::write(
                mesh.as_ref().unwrap_or(&last),
                &path,
                &WriteOptions::DEFAULT,
            )
            .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    stages.finish();
    let s = vol.stats();
    if let Some(path) = &args.stats_json {
        let j = stats_json(&name, args, s, &opts);
        io::write_atomic(path, |w| w.write_all(format!("{j:#}\n").as_bytes()))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if !quiet {
        errln!(
            "wrote {} ({} cells at T, {} traces, {} refinements, {} layers, {:.3} s)",
            out.display(),
            s.cells,
            s.traces,
            s.refinements,
            s.layers,
            s.seconds
        );
    }
    Ok(())
}

/// Renders every frame (or the state at T) additively, with one camera framing the state
/// at T.
fn render_frames(
    args: &Args,
    vol: &FlowVolume,
    last: &TetMesh,
    times: &[f64],
    surface: Option<&OpaqueSurface>,
    stages: &Stages,
) -> anyhow::Result<()> {
    let bounds = last
        .bounds()
        .ok_or_else(|| anyhow::anyhow!("the flow volume has no points"))?;
    let cam = args.view.camera(&bounds)?;
    let absorb = args.absorb.unwrap_or_else(|| {
        let d = bounds.diagonal();
        if d > 0.0 {
            4.0 / d
        } else {
            1.0
        }
    });
    let mapping = Mapping::constant("density", args.glow, absorb)?;
    let options = RenderOptions {
        method: RenderMethod::Additive(AdditiveSettings),
        min_transmittance: 0.0,
    };
    let background = args.background.map(|v| v as f32);
    for (k, &t) in times.iter().enumerate() {
        let path = match args.frames {
            Some(_) => frame_path(&args.output, k).unwrap_or_else(|| args.output.clone()),
            None => args.output.clone(),
        };
        stages.stage(format!("rendering {}", path.display()));
        let owned;
        let mesh = if k + 1 == times.len() {
            last
        } else {
            owned = vol.mesh_at(t)?;
            &owned
        };
        let mut scene = Scene::new(mesh, mapping.clone());
        if let Some(s) = surface {
            scene = scene.with_surface(s);
        }
        let (image, _) = render_with(&scene, &cam, &options, &mut FrameCache::new())?;
        image
            .write(&path, background, args.exposure)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

/// The statistics as JSON (the keys the issue promises, and the options used).
fn stats_json(
    name: &str,
    args: &Args,
    s: &FlowStats,
    opts: &FlowVolumeOptions,
) -> serde_json::Value {
    json!({
        "input": name,
        "output": args.output.display().to_string(),
        "traces": s.traces,
        "refinements": s.refinements,
        "cells": s.cells,
        "seconds": s.seconds,
        "max_front_edge": s.max_front_edge,
        "min_cell_volume": s.min_cell_volume,
        "stopped": {"boundary": s.stopped_boundary, "stagnation": s.stopped_stagnation},
        "layers": s.layers,
        "halvings": s.halvings,
        "unsplit_edges": s.unsplit_edges,
        "dropped_triangles": s.dropped_triangles,
        "mass": s.mass,
        "seed": {"points": s.seed_points, "triangles": s.seed_triangles, "area": s.seed_area},
        "time": opts.time,
        "dt": opts.dt.unwrap_or(opts.time / 100.0),
        "integrator": opts.advection.to_string(),
        "frames": opts.frames.unwrap_or(1),
        "threads": rayon::current_num_threads(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_patterns_take_the_frame_number() {
        let p = |s: &str, k| frame_path(Path::new(s), k).map(|p| p.display().to_string());
        assert_eq!(p("flow_%04d.vtu", 7).as_deref(), Some("flow_0007.vtu"));
        assert_eq!(p("a/f%d.png", 12).as_deref(), Some("a/f12.png"));
        assert_eq!(p("flow.vtu", 1), None);
        assert_eq!(p("flow_%04x.vtu", 1), None);
    }
}
