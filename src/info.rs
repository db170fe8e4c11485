//! `tetvis info`: what a mesh file holds.

use std::time::Instant;

use crate::load::FieldSummary;
use serde_json::json;

use crate::load::{load, peak_rss_bytes, InputArgs};
use crate::progress::Stages;
use crate::Failure;

/// Arguments of `tetvis info`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    input: InputArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

fn field_json(f: &FieldSummary) -> serde_json::Value {
    let [min, max] = f.range;
    json!({
        "name": f.name,
        "association": f.association.as_str(),
        "components": f.components,
        "min": if min.is_finite() { json!(min) } else { json!(null) },
        "max": if max.is_finite() { json!(max) } else { json!(null) },
    })
}

fn kind(f: &FieldSummary) -> String {
    match f.components {
        1 => "scalar".into(),
        3 => "vector".into(),
        n => format!("{n} components"),
    }
}

/// Runs `tetvis info`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    let stages = Stages::new(quiet);
    let t0 = Instant::now();
    let loaded = load(&args.input, &stages)?;
    stages.stage("building the face adjacency");
    let mesh = &loaded.mesh;
    let t_adj = Instant::now();
    let boundary = mesh.adjacency().boundary_faces().len();
    let adjacency_seconds = t_adj.elapsed().as_secs_f64();
    let seconds = t0.elapsed().as_secs_f64();
    stages.stage("validating");
    let report = mesh.validate();
    stages.finish();

    let fields = &loaded.fields;
    let mut out = String::new();
    let bounds = mesh.bounds().map(|b| b.to_array());
    if args.json {
        let by_type: serde_json::Map<String, serde_json::Value> = loaded
            .input_cells
            .iter()
            .map(|(t, n)| (t.name().to_string(), json!(n)))
            .collect();
        let v = json!({
            "file": args.input.file.display().to_string(),
            "format": loaded.format.name(),
            "points": mesh.num_points(),
            "cells": mesh.num_cells(),
            "input_cells": by_type,
            "grid": loaded.grid.map(|(d, k)| json!({"dims": d, "kind": k})),
            "skipped_lower_dimension_cells": loaded.conversion.skipped_lower_dimension,
            "fields": fields.iter().map(field_json).collect::<Vec<_>>(),
            "bounds": bounds,
            "boundary_faces": boundary,
            "valid": report.is_valid(),
            "validation": report.summary(),
            "reoriented_cells": mesh.num_reoriented(),
            "degenerate_cells": mesh.degenerate_cells().len(),
            "seconds": seconds,
            "read_seconds": loaded.read_seconds,
            "adjacency_seconds": adjacency_seconds,
            "mesh_bytes": mesh.heap_bytes(),
            "peak_rss_bytes": peak_rss_bytes(),
        });
        outln!(out, "{v}");
        crate::emit(&out);
        return Ok(());
    }
    let file = args.input.file.display();
    outln!(out, "file            {file} ({})", loaded.format.name());
    if let Some((d, k)) = loaded.grid {
        outln!(
            out,
            "grid            {k}, {} x {} x {} points",
            d[0],
            d[1],
            d[2]
        );
    }
    outln!(out, "points          {}", mesh.num_points());
    let cells: Vec<String> = loaded
        .input_cells
        .iter()
        .map(|(t, n)| format!("{n} {t}"))
        .collect();
    outln!(
        out,
        "cells           {}",
        if cells.is_empty() {
            "none".into()
        } else {
            cells.join(", ")
        }
    );
    outln!(out, "tetrahedra      {}", mesh.num_cells());
    if loaded.conversion.skipped_lower_dimension > 0 {
        outln!(
            out,
            "                ({} surface, line or vertex cells give no tetrahedra)",
            loaded.conversion.skipped_lower_dimension
        );
    }
    match bounds {
        Some(b) => outln!(
            out,
            "bounds          x [{}, {}]  y [{}, {}]  z [{}, {}]",
            b[0],
            b[3],
            b[1],
            b[4],
            b[2],
            b[5]
        ),
        None => outln!(out, "bounds          none"),
    }
    outln!(out, "boundary faces  {boundary}");
    if fields.is_empty() {
        outln!(out, "fields          none");
    }
    for (i, f) in fields.iter().enumerate() {
        // The values are f32: print them at f32 precision.
        let [lo, hi] = f.range.map(|x| x as f32);
        let what = if f.components == 1 { "" } else { "|v| " };
        let range = if lo.is_nan() {
            "no finite values".to_string()
        } else {
            format!("{what}[{lo}, {hi}]")
        };
        outln!(
            out,
            "{}{:<5} {:<24} {:<13} {range}",
            if i == 0 {
                "fields          "
            } else {
                "                "
            },
            f.association.as_str(),
            f.name,
            kind(f)
        );
    }
    outln!(
        out,
        "validation      {} ({} cells re-oriented on import)",
        report.summary(),
        mesh.num_reoriented()
    );
    outln!(
        out,
        "time            {seconds:.3} s (read, convert, adjacency)"
    );
    crate::emit(&out);
    Ok(())
}
