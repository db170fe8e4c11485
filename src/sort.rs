//! `tetvis sort`: a visibility order of a mesh's cells for a view, with its report.

use std::path::PathBuf;

use anyhow::Context;
use serde_json::json;
use tetvis::mesh::io;
use tetvis::sort::{Order, SortMethod, SortReport, Sorter};

use crate::load::{load_keeping_grid, InputArgs};
use crate::progress::Stages;
use crate::view_args::ViewArgs;
use crate::Failure;

/// The methods, as named on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Exact: MPVO on the shared faces, boundary constraints for non-convex meshes, cycles
    /// resolved by splitting cells.
    Mpvo,
    /// Exact: Newell–Newell–Sancha with splitting; needs no adjacency (overlapping or
    /// disconnected cells, several meshes).
    Nns,
    /// Approximate: cell centroids by depth (VTK's default sort), as a baseline.
    Centroid,
    /// Exact for uniform and rectilinear grids: the order follows from the eye's position.
    Lattice,
}

impl From<MethodArg> for SortMethod {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Mpvo => Self::Mpvo,
            MethodArg::Nns => Self::Nns,
            MethodArg::Centroid => Self::Centroid,
            MethodArg::Lattice => Self::Lattice,
        }
    }
}

/// Arguments of `tetvis sort`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    input: InputArgs,
    #[command(flatten)]
    view: ViewArgs,
    /// The sorting method.
    #[arg(long, value_enum, default_value_t = MethodArg::Mpvo)]
    method: MethodArg,
    /// Write the order here, one cell index per line, the first drawn first (default: the
    /// standard output).
    #[arg(short, long, value_name = "ORDER")]
    output: Option<PathBuf>,
    /// Write the mesh the order refers to (.vtu, .msh or .vtk): the input with split cells
    /// replaced by their pieces, or the input unchanged when nothing was split.
    #[arg(long, value_name = "SPLIT.vtu")]
    mesh_out: Option<PathBuf>,
    /// Write the sort report as JSON.
    #[arg(long, value_name = "F")]
    report_json: Option<PathBuf>,
    /// Report cycles without splitting cells (the order is then not exact).
    #[arg(long)]
    no_split: bool,
}

/// The report as JSON (the keys `tetvis sort --report-json` promises, and more).
pub fn report_json(file: &str, view: &ViewArgs, report: &SortReport) -> serde_json::Value {
    json!({
        "file": file,
        "view": view.json(),
        "front_to_back": view.front_to_back,
        "method": report.method.name(),
        "exact": report.exact,
        "cells": report.cells,
        "constraints": report.constraints,
        "boundary_constraints": report.boundary_constraints,
        "cycles": report.cycles,
        "split_cells": report.split_cells,
        "pieces": report.pieces,
        "caveats": report.caveats,
        "seconds": report.seconds,
    })
}

fn order_text(order: &Order) -> String {
    let mut s = String::with_capacity(order.cells.len() * 8);
    for c in &order.cells {
        s.push_str(&c.to_string());
        s.push('\n');
    }
    s
}

/// Runs `tetvis sort`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    let stages = Stages::new(quiet);
    let loaded = load_keeping_grid(&args.input, &stages)?;
    let file = args.input.file.display().to_string();
    let view = args.view.view();
    view.validate()
        .with_context(|| format!("{file}: cannot sort"))?;
    stages.stage(format!(
        "sorting {} cells ({})",
        loaded.mesh.num_cells(),
        SortMethod::from(args.method).name()
    ));
    let sorter = match (&loaded.source_grid, args.method) {
        (Some(grid), MethodArg::Lattice) => Sorter::for_grid(grid, &loaded.mesh),
        (None, MethodArg::Lattice) => {
            return Err(anyhow::anyhow!(
                "cannot sort this mesh: the lattice method needs a structured grid file (VTK \
                 STRUCTURED_POINTS, RECTILINEAR_GRID or STRUCTURED_GRID, or PLOT3D); use mpvo \
                 for unstructured meshes"
            )
            .context(format!("{file}: cannot sort"))
            .into())
        }
        (_, m) => Sorter::new(&loaded.mesh, m.into()),
    };
    let mut sorter = sorter.with_context(|| format!("{file}: cannot sort"))?;
    sorter.options.direction = args.view.direction();
    sorter.options.resolve_cycles = !args.no_split;
    let (order, report) = sorter
        .sort(&view)
        .with_context(|| format!("{file}: cannot sort"))?;
    stages.finish();
    if let Some(path) = &args.mesh_out {
        let mesh = order.split.as_ref().map_or(&loaded.mesh, |s| &s.mesh);
        io::write(mesh, path, &io::WriteOptions::DEFAULT)?;
    }
    let json = report_json(&file, &args.view, &report);
    if let Some(path) = &args.report_json {
        io::write_atomic(path, |w| w.write_all(format!("{json:#}\n").as_bytes()))?;
    }
    let summary = format!(
        "{file}: {} cells, {} ({}), {} constraints ({} boundary), {} cycles, {} cells split into {} pieces, {:.3} s",
        report.cells,
        report.method.name(),
        if report.exact { "exact" } else { "NOT exact" },
        report.constraints,
        report.boundary_constraints,
        report.cycles.len(),
        report.split_cells,
        report.pieces,
        report.seconds,
    );
    match &args.output {
        Some(path) => {
            io::write_atomic(path, |w| w.write_all(order_text(&order).as_bytes()))?;
            let mut out = String::new();
            outln!(out, "{summary}");
            for c in &report.caveats {
                outln!(out, "  caveat: {c}");
            }
            crate::emit(&out);
        }
        None => {
            crate::emit(&order_text(&order));
            if !quiet {
                eprintln!("{summary}");
                for c in &report.caveats {
                    eprintln!("  caveat: {c}");
                }
            }
        }
    }
    Ok(())
}
