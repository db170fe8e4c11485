//! `tetvis check-delaunay`: whether a mesh is the Delaunay tetrahedralization of its points,
//! decided exactly; exit code 1 when it is not.

use std::time::Instant;

use serde_json::{json, Value};
use tetvis::mesh::delaunay::check::{check_delaunay, DelaunayReport, Findings};

use crate::load::{load, InputArgs};
use crate::progress::Stages;
use crate::Failure;

/// Arguments of `tetvis check-delaunay`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    input: InputArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

fn findings<T>(f: &Findings<T>, show: impl Fn(&T) -> Value) -> Value {
    json!({
        "count": f.count,
        "examples": f.examples.iter().map(show).collect::<Vec<_>>(),
    })
}

/// The report as JSON: every count, the examples, the volumes and the verdict.
fn report_json(file: &str, r: &DelaunayReport, seconds: f64) -> Value {
    let cell = |c: &tetvis::mesh::delaunay::check::CellExample| json!({"cell": c.cell, "vertices": c.vertices});
    let dup = |d: &tetvis::mesh::delaunay::check::DuplicatePoint| json!({"point": d.point, "same_as": d.same_as});
    let finite = |x: f64| if x.is_finite() { json!(x) } else { json!(null) };
    let violations: serde_json::Map<String, Value> = r
        .violations()
        .into_iter()
        .map(|(k, n)| (k.to_string(), json!(n)))
        .collect();
    json!({
        "file": file,
        "delaunay": r.is_delaunay(),
        "violations": violations,
        "points": r.num_points,
        "cells": r.num_cells,
        "interior_faces": r.interior_faces,
        "boundary_faces": r.boundary_faces,
        "non_finite_points": findings(&r.non_finite_points, |p| json!(p)),
        "inverted_in_file": r.inverted_in_file,
        "flat_cells": findings(&r.flat_cells, cell),
        "inverted_cells": findings(&r.inverted_cells, cell),
        "asymmetric_faces": findings(&r.asymmetric_faces, |a| {
            json!({"cell": a.cell, "local": a.local, "neighbor": a.neighbor})
        }),
        "non_manifold_faces": findings(&r.non_manifold_faces, |n| {
            json!({"face": n.face, "cells": n.cells})
        }),
        "non_delaunay_faces": findings(&r.non_delaunay_faces, |d| {
            json!({
                "cells": d.cells,
                "face": d.face,
                "opposite": d.opposite,
                "cospherical": d.cospherical,
            })
        }),
        "cospherical_faces_resolved": r.cospherical_faces,
        "open_hull_edges": findings(&r.open_hull_edges, |e| {
            json!({"edge": e.edge, "faces": e.faces, "same_orientation": e.same_orientation})
        }),
        "reflex_hull_edges": findings(&r.reflex_hull_edges, |e| {
            json!({"edge": e.edge, "face": e.face, "far": e.far, "coplanar": e.coplanar})
        }),
        "components": r.components,
        "unused_points": findings(&r.unused_points, |p| json!(p)),
        "coincident_vertices": findings(&r.coincident_vertices, dup),
        "duplicate_points": findings(&r.duplicate_points, dup),
        "euler": {
            "vertices": r.euler.vertices,
            "edges": r.euler.edges,
            "faces": r.euler.faces,
            "cells": r.euler.cells,
            "characteristic": r.euler.characteristic(),
        },
        "volume": finite(r.volume),
        "hull_volume": finite(r.hull_volume),
        "volume_relative_difference": finite(r.volume_relative_difference()),
        "check_seconds": seconds,
    })
}

/// Runs `tetvis check-delaunay`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    let stages = Stages::new(quiet);
    let loaded = load(&args.input, &stages)?;
    let file = args.input.file.display().to_string();
    if loaded.mesh.num_cells() == 0 {
        return Err(Failure::BadInput(anyhow::anyhow!(
            "{file}: no tetrahedra to check"
        )));
    }
    stages.stage("checking the Delaunay property");
    let t0 = Instant::now();
    let report = check_delaunay(&loaded.mesh);
    let seconds = t0.elapsed().as_secs_f64();
    stages.finish();
    let mut out = String::new();
    if args.json {
        outln!(out, "{}", report_json(&file, &report, seconds));
    } else {
        outln!(out, "{file}: {}", report.to_string().trim_end());
    }
    crate::emit(&out);
    if report.is_delaunay() {
        Ok(())
    } else {
        Err(Failure::CheckFailed)
    }
}
