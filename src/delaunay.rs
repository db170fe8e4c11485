//! `tetvis delaunay`: the Delaunay tetrahedralization of a point set, or of a surface's
//! vertices and interior fill points.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use serde_json::json;
use tetvis::mesh::delaunay::{self, Options, Triangulation};
use tetvis::mesh::io::{self, Dataset, WriteOptions};
use tetvis::mesh::surface::{carve_tet_mesh, distance_field, fill_points, Surface, WindingNumber};
use tetvis::mesh::{FieldSet, TetMesh};

use crate::load::{display_name, peak_rss_bytes, read_dataset, InputArgs};
use crate::progress::Stages;
use crate::Failure;

/// Arguments of `tetvis delaunay`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Examples:
  tetvis delaunay points.xyz -o points.vtu --stats-json stats.json
  tetvis delaunay bunny.obj -o bunny.vtu --fill 100000 --carve

The cells are the Delaunay tetrahedralization, exactly: ties between co-spherical points are
broken by a symbolic perturbation, so they never depend on --seed or --threads, and the file
written is the same at any thread count. Check it with `tetvis check-delaunay OUT`.")]
pub struct Args {
    /// Points (.xyz/.pts: x y z per line; .off; .ply), or any mesh or surface, whose points
    /// are used.
    #[command(flatten)]
    input: InputArgs,
    /// The output mesh (.vtu, .msh or .vtk); written atomically.
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
    /// Surfaces only: add N points inside the surface (seeded by --seed).
    #[arg(long, value_name = "N", default_value_t = 0)]
    fill: usize,
    /// Surfaces only: remove the cells whose centroid is outside the surface (generalized
    /// winding number below 1/2), giving a non-convex mesh.
    #[arg(long)]
    carve: bool,
    /// Worker threads (0: all cores).
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
    /// Seed of the fill points and of the insertion order (the order never changes the
    /// cells).
    #[arg(long, value_name = "S", default_value_t = 0)]
    seed: u64,
    /// Also write the run's figures as JSON to this file.
    #[arg(long, value_name = "F")]
    stats_json: Option<PathBuf>,
    /// Write text instead of binary where the output format has both.
    #[arg(long)]
    ascii: bool,
}

/// Runs `tetvis delaunay`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    let stages = Stages::new(quiet);
    let t0 = Instant::now();
    if args.threads > 0 {
        // Every parallel step (fill, tetrahedralization, carving, distances, the write)
        // then runs on that many threads. A pool built before this one is kept.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(args.threads)
            .build_global();
    }
    if io::Format::from_path(&args.output).is_none() {
        return Err(anyhow::anyhow!(
            "{}: unknown output format (tetvis writes .vtu, .msh and .vtk)",
            args.output.display()
        )
        .into());
    }
    let (_, data, read_seconds) = read_dataset(&args.input, &stages)?;
    let name = display_name(&args.input.file);
    // A surface to fill and carve, when asked for.
    let mut surface_json = serde_json::Value::Null;
    let surface = if args.fill > 0 || args.carve {
        stages.stage(format!("reading the surface of {name}"));
        let s = Surface::from_dataset(&data).with_context(|| {
            format!(
                "{}: --fill and --carve need a surface",
                args.input.file.display()
            )
        })?;
        let wn = WindingNumber::new(&s);
        Some((s, wn))
    } else {
        None
    };
    let (points, point_data) = match (&surface, data) {
        (Some(_), _) => (Vec::new(), FieldSet::new()),
        (None, Dataset::Unstructured(m)) => (m.points, m.point_data),
        (None, Dataset::Grid(g)) => (g.points(), g.point_data),
    };
    let mut fill_seconds = 0.0;
    let points = match &surface {
        None => points,
        Some((s, wn)) => {
            stages.stage(format!("placing {} points inside the surface", args.fill));
            let t = Instant::now();
            let fill = fill_points(s, wn, args.fill, args.seed).with_context(|| {
                format!("{}: cannot fill the surface", args.input.file.display())
            })?;
            fill_seconds = t.elapsed().as_secs_f64();
            let mut p = s.points().to_vec();
            p.extend_from_slice(&fill);
            p
        }
    };
    let input_points = points.len();
    stages.stage(format!("tetrahedralizing {input_points} points of {name}"));
    let opts = Options::DEFAULT
        .with_seed(args.seed)
        .with_threads(args.threads);
    let t1 = Instant::now();
    let Triangulation {
        mut mesh,
        vertex_of_input,
        duplicates,
        stats,
    } = delaunay::triangulate_owned(points, &opts)
        .with_context(|| args.input.file.display().to_string())?;
    let seconds = t1.elapsed().as_secs_f64();
    let peak_triangulation = peak_rss_bytes();
    let boundary_faces = mesh.adjacency().boundary_faces().len();
    // The file does not hold the adjacency: free it before the write's buffers.
    drop(mesh.take_adjacency());
    // Point fields follow each vertex's first input point.
    if !point_data.is_empty() {
        let first = first_inputs(&vertex_of_input, mesh.num_points());
        let fields: FieldSet = point_data.map(|f| f.gather(&first));
        for f in fields.iter() {
            mesh.insert_point_field(f.clone())?;
        }
    }
    if let Some((s, wn)) = &surface {
        let t = Instant::now();
        let cells_before = mesh.num_cells();
        mesh = if args.carve {
            stages.stage("carving the cells outside the surface");
            carve_tet_mesh(wn, &mesh)?
        } else {
            stages.stage("computing the distance to the surface");
            with_distance(wn, mesh)?
        };
        surface_json = json!({
            "triangles": s.triangles().len(),
            "surface_points": s.points().len(),
            "fill_points": args.fill,
            "fill_seconds": fill_seconds,
            "carved": args.carve,
            "cells_removed": cells_before - mesh.num_cells(),
            "carve_and_distance_seconds": t.elapsed().as_secs_f64(),
        });
    }
    stages.stage(format!("writing {}", display_name(&args.output)));
    let t2 = Instant::now();
    io::write(
        &mesh,
        &args.output,
        &WriteOptions::DEFAULT.with_ascii(args.ascii),
    )?;
    let write_seconds = t2.elapsed().as_secs_f64();
    stages.finish();
    let total_seconds = t0.elapsed().as_secs_f64();
    let peak = peak_rss_bytes();
    let threads = if args.threads == 0 {
        rayon::current_num_threads()
    } else {
        args.threads
    };
    let stats_json = json!({
        "input": args.input.file.display().to_string(),
        "output": args.output.display().to_string(),
        "input_points": input_points,
        "vertices": mesh.num_points(),
        "duplicates": duplicates,
        "cells": mesh.num_cells(),
        "boundary_faces": boundary_faces,
        "threads": threads,
        "seed": args.seed,
        "seconds": seconds,
        "points_per_second": input_points as f64 / seconds.max(1e-12),
        "read_seconds": read_seconds,
        "write_seconds": write_seconds,
        "total_seconds": total_seconds,
        "walk_steps_per_point": stats.walk_steps as f64 / input_points.max(1) as f64,
        "deleted_cells_per_point": stats.deleted as f64 / input_points.max(1) as f64,
        "deferred_insertions": stats.deferred,
        "peak_bytes": peak,
        "surface": surface_json,
        "peak_bytes_before_write": peak_triangulation,
    });
    if let Some(f) = &args.stats_json {
        let text = serde_json::to_string_pretty(&stats_json)?;
        io::write_atomic(f, |w| w.write_all(format!("{text}\n").as_bytes()))?;
    }
    let mut out = String::new();
    outln!(
        out,
        "{}: {} points ({} duplicates merged) -> {} vertices, {} cells in {:.3} s ({:.0} points/s)",
        name,
        input_points,
        duplicates,
        mesh.num_points(),
        mesh.num_cells(),
        seconds,
        input_points as f64 / seconds.max(1e-12)
    );
    if let Some(s) = surface_json.as_object() {
        outln!(
            out,
            "surface: {} triangles, {} vertices, {} fill points; {} cells carved away; point field \"distance\" (signed, negative inside)",
            s["triangles"],
            s["surface_points"],
            s["fill_points"],
            s["cells_removed"]
        );
    }
    outln!(out, "wrote {}", args.output.display());
    crate::emit(&out);
    Ok(())
}

/// `mesh` with the point field `distance`: each vertex's signed distance to the surface
/// (negative inside).
fn with_distance(wn: &WindingNumber, mut mesh: TetMesh) -> anyhow::Result<TetMesh> {
    let d = distance_field(wn, mesh.points())?;
    mesh.insert_point_field(d)?;
    Ok(mesh)
}

/// For each vertex, its first input point (vertices are numbered in that order).
fn first_inputs(vertex_of_input: &[u32], num_vertices: usize) -> Vec<u32> {
    let mut first = vec![u32::MAX; num_vertices];
    for (i, &v) in vertex_of_input.iter().enumerate() {
        let f = &mut first[v as usize];
        if *f == u32::MAX {
            *f = i as u32;
        }
    }
    first
}
