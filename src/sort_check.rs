//! `tetvis sort-check`: whether an order of a mesh's cells is a visibility order for a view,
//! decided exactly ([`tetvis::sort::verify`]); exit code 1 when it is not.

use std::path::{Path, PathBuf};

use anyhow::Context;
use serde_json::{json, Value};
use tetvis::sort::verify::{verify_mesh, OverlapPairs, Verification, VerifyOptions};
use tetvis::sort::{Direction, View};

use crate::load::{load, InputArgs};
use crate::progress::Stages;
use crate::Failure;

/// Arguments of `tetvis sort-check`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("viewer").required(true).args(["eye", "direction"])))]
pub struct Args {
    #[command(flatten)]
    input: InputArgs,
    /// The order: one cell index per line (the tetrahedra as tetvis loads the mesh), the
    /// first drawn first; blank lines and lines starting with `#` are ignored.
    order: PathBuf,
    /// A perspective viewer at X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    eye: Option<[f64; 3]>,
    /// An orthographic viewer looking along X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    direction: Option<[f64; 3]>,
    /// The order is front to back (nearest first) instead of back to front.
    #[arg(long)]
    front_to_back: bool,
    /// Sampled rays for the ray check (0 skips it).
    #[arg(long, value_name = "N", default_value_t = 1000)]
    rays: usize,
    /// The seed of the sampled rays.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Test every pair of cells overlapping in projection, not only pairs of cells with an
    /// unshared face (needed only when cells may overlap; much slower).
    #[arg(long)]
    all_pairs: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// Parses `X,Y,Z` into three finite numbers.
fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected three numbers X,Y,Z, got {s:?}"));
    }
    let mut v = [0.0; 3];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{p:?} is not a finite number"))?;
    }
    Ok(v)
}

/// Reads an order file: one cell index per line; blank lines and `#` comments ignored.
fn read_order(path: &Path) -> anyhow::Result<Vec<u32>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the order {}", path.display()))?;
    let mut order = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let c = t.parse::<u32>().map_err(|_| {
            anyhow::anyhow!("{}:{}: {t:?} is not a cell index", path.display(), k + 1)
        })?;
        order.push(c);
    }
    Ok(order)
}

fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn report_json(args: &Args, view: &View, r: &Verification) -> Value {
    let (kind, at) = match view {
        View::Perspective { eye } => ("perspective", eye),
        View::Orthographic { direction } => ("orthographic", direction),
    };
    let violation = r.violation.as_ref().map_or(Value::Null, |v| {
        json!({
            "check": v.check.name(),
            "drawn_first": v.drawn_first,
            "drawn_later": v.drawn_later,
            "front": v.front,
            "intersecting": v.intersecting,
            "witness": v.witness.map(finite),
            "screen": v.screen.map(finite),
            "message": v.to_string(),
        })
    });
    json!({
        "file": args.input.file.display().to_string(),
        "order": args.order.display().to_string(),
        "ok": r.ok(),
        "view": {
            "kind": kind,
            if kind == "perspective" { "eye" } else { "direction" }: at,
        },
        "direction": direction_name(args),
        "all_pairs": args.all_pairs,
        "adjacent_pairs": r.adjacent_pairs,
        "overlapping_pairs": r.overlapping_pairs,
        "candidate_pairs": r.candidate_pairs,
        "rays": r.rays,
        "ray_cells": r.ray_cells,
        "violations": r.violations,
        "intersecting_pairs": r.intersecting_pairs,
        "violation": violation,
        "seconds": r.seconds,
    })
}

fn direction_name(args: &Args) -> &'static str {
    if args.front_to_back {
        "front-to-back"
    } else {
        "back-to-front"
    }
}

/// Runs `tetvis sort-check`.
pub fn run(args: &Args, quiet: bool) -> Result<(), Failure> {
    let view = match (args.eye, args.direction) {
        (Some(eye), None) => View::Perspective { eye },
        (None, Some(direction)) => View::Orthographic { direction },
        _ => {
            return Err(Failure::BadInput(anyhow::anyhow!(
                "give exactly one of --eye and --direction"
            )))
        }
    };
    view.validate()?;
    let stages = Stages::new(quiet);
    let loaded = load(&args.input, &stages)?;
    stages.stage("reading the order");
    let order = read_order(&args.order)?;
    stages.stage("checking the order");
    let opts = VerifyOptions {
        direction: if args.front_to_back {
            Direction::FrontToBack
        } else {
            Direction::BackToFront
        },
        rays: args.rays,
        seed: args.seed,
        pairs: if args.all_pairs {
            OverlapPairs::All
        } else {
            OverlapPairs::Boundary
        },
    };
    let r = verify_mesh(&loaded.mesh, &order, &view, &opts).with_context(|| {
        format!(
            "{} against {}",
            args.order.display(),
            args.input.file.display()
        )
    })?;
    stages.finish();
    let mut out = String::new();
    if args.json {
        outln!(out, "{}", report_json(args, &view, &r));
    } else {
        match &r.violation {
            None => outln!(
                out,
                "ok: {} is a {} visibility order of {} ({} cells)",
                args.order.display(),
                direction_name(args),
                args.input.file.display(),
                order.len()
            ),
            Some(v) => outln!(out, "violation: {v}"),
        }
        if r.violations > 0 {
            outln!(
                out,
                "  violations found: {} (intersecting pairs: {})",
                r.violations,
                r.intersecting_pairs
            );
        }
        outln!(out, "  adjacent pairs: {}", r.adjacent_pairs);
        outln!(
            out,
            "  overlapping pairs: {} (of {} candidates{})",
            r.overlapping_pairs,
            r.candidate_pairs,
            if args.all_pairs {
                ", all pairs"
            } else {
                ", cells with an unshared face"
            }
        );
        outln!(out, "  rays: {} ({} cells crossed)", r.rays, r.ray_cells);
        outln!(out, "  seconds: {:.3}", r.seconds);
    }
    crate::emit(&out);
    if r.ok() {
        Ok(())
    } else {
        Err(Failure::CheckFailed)
    }
}
