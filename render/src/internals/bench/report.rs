//! `bench.json` (every row, with the machine) and `bench.md` (one table per mesh).

use std::fmt::Write as _;
use std::time::{SystemTime, UNIX_EPOCH};

use serde_json::{json, Value};

use super::{ImageError, MeshReport, Outcome, Report};

/// Where and when a run was made.
#[derive(Clone, Debug, PartialEq)]
pub struct Machine {
    /// Worker threads of the renderer (rayon).
    pub threads: usize,
    /// Logical CPUs the process may use.
    pub cpus: usize,
    /// The CPU model, when known.
    pub cpu: Option<String>,
    /// `std::env::consts::OS`.
    pub os: &'static str,
    /// `std::env::consts::ARCH`.
    pub arch: &'static str,
    /// UTC date and time of the run (`2026-12-13T13:14:05Z`).
    pub date: String,
    /// The tetvis version.
    pub version: &'static str,
}

impl Machine {
    /// This machine, now; `cpu` is left to the caller.
    #[must_use]
    pub fn here() -> Self {
        Self {
            threads: rayon::current_num_threads(),
            cpus: std::thread::available_parallelism().map_or(1, std::num::NonZero::get),
            cpu: None,
            os: std::env::consts::OS,
            arch: std::env::consts::ARCH,
            date: utc_timestamp(SystemTime::now()),
            version: env!("CARGO_PKG_VERSION"),
        }
    }
}

/// `t` as an ISO 8601 UTC timestamp to the second (times before 1970 give the epoch).
#[must_use]
pub fn utc_timestamp(t: SystemTime) -> String {
    let secs = t.duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    // Civil date from days since 1970-01-01 (proleptic Gregorian; eras of 400 years).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// A finite number, or JSON null.
fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn error_json(e: &ImageError) -> Value {
    json!({
        "rmse": num(e.rmse),
        "rmse_alpha": num(e.rmse_alpha),
        "max_abs": num(e.max_abs),
        "psnr_db": e.psnr.map_or(Value::Null, num),
        "worst_pixel": e.worst_pixel.map(|(x, y)| [x, y]),
    })
}

/// Peak memory over the mesh's bytes.
fn memory_per_mesh(peak: Option<u64>, mesh_bytes: usize) -> Option<f64> {
    peak.filter(|_| mesh_bytes > 0)
        .map(|p| p as f64 / mesh_bytes as f64)
}

fn mesh_json(m: &MeshReport) -> Value {
    let rows: Vec<Value> = m
        .rows
        .iter()
        .map(|r| {
            let mut v = json!({
                "setting": r.setting.name(),
                "family": r.setting.family().name(),
            });
            match &r.outcome {
                Outcome::Skipped { reason } => {
                    v["skipped"] = json!(reason);
                }
                Outcome::Done(d) => {
                    let steps_per_s = d.rays.steps as f64 / d.median_s;
                    v["first_s"] = num(d.first_s);
                    v["median_s"] = num(d.median_s);
                    v["times_s"] = json!(d.times_s);
                    v["adjacency_s"] = num(d.adjacency_s);
                    v["renderer_settings"] = json!(d.settings);
                    v["min_transmittance"] = num(d.min_transmittance);
                    v["error"] = error_json(&d.error);
                    v["pixels"] = json!(d.pixels);
                    v["rays"] = json!({
                        "hit": d.rays.rays_hit,
                        "entries": d.rays.entries,
                        "steps": d.rays.steps,
                        "segments": d.rays.segments,
                        "terminated_early": d.rays.terminated_early,
                        "degenerate": d.rays.degenerate_rays,
                        "exact_fallbacks": d.rays.exact_fallbacks,
                        "candidate_faces": d.rays.candidate_faces,
                    });
                    v["steps_per_s"] = num(steps_per_s);
                    if let Some(so) = &d.sort {
                        v["sort"] = json!({
                            "method": so.sort.name(),
                            "seconds": num(so.seconds),
                            "exact": so.exact,
                            "split_cells": so.split_cells,
                            "fragments": so.fragments,
                            "draw_seconds": num(so.draw_seconds),
                        });
                    }
                    v["mesh_bytes"] = json!(d.mesh_bytes);
                    v["frame_bytes"] = json!(d.frame_bytes);
                    v["peak_rss_bytes"] = json!(d.peak_rss_bytes);
                    v["memory_per_mesh"] = json!(memory_per_mesh(d.peak_rss_bytes, d.mesh_bytes));
                    v["repeats_identical"] = json!(d.repeats_identical);
                }
            }
            v
        })
        .collect();
    json!({
        "mesh": m.info.name,
        "shape": m.info.shape.map(super::Shape::name),
        "label": m.info.label,
        "source": m.info.source,
        "prepare_s": num(m.info.prepare_s),
        "cells": m.info.cells,
        "points": m.info.points,
        "diagonal": num(m.diagonal),
        "material": m.material.name(),
        "note": m.note,
        "rows": rows,
    })
}

/// The whole run as JSON (`bench.json`).
#[must_use]
pub fn to_json(report: &Report, machine: &Machine) -> Value {
    json!({
        "tetvis_version": machine.version,
        "date": machine.date,
        "machine": {
            "threads": machine.threads,
            "cpus": machine.cpus,
            "cpu": machine.cpu,
            "os": machine.os,
            "arch": machine.arch,
        },
        "image_size": [report.size, report.size],
        "repeat": report.repeat,
        "camera": "auto (the VTK peer's fixed camera), perspective, 30 degrees",
        "error_against": "reference = faces, exact, min_transmittance 0; premultiplied RGBA",
        "meshes": report.meshes.iter().map(mesh_json).collect::<Vec<_>>(),
    })
}

/// Bytes as MiB with one decimal.
fn mib(b: f64) -> String {
    format!("{:.1}", b / (1024.0 * 1024.0))
}

/// A short scientific number (`1.2e-5`), or `0`.
fn sci(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.1e}")
    }
}

/// Seconds with four significant-ish decimals.
fn secs(x: f64) -> String {
    if x >= 10.0 {
        format!("{x:.1}")
    } else if x >= 0.1 {
        format!("{x:.3}")
    } else {
        format!("{x:.4}")
    }
}

/// The whole run as markdown (`bench.md`): one table per mesh.
#[must_use]
pub fn to_markdown(report: &Report, machine: &Machine) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# tetvis bench\n");
    let _ = writeln!(
        s,
        "{} · tetvis {} · {} threads ({} CPUs{}) · {}×{} pixels · median of {} frames after a \
         cold first frame · error against the reference (faces, exact, no early termination) \
         over premultiplied RGBA\n",
        machine.date,
        machine.version,
        machine.threads,
        machine.cpus,
        machine
            .cpu
            .as_deref()
            .map_or(String::new(), |c| format!(", {c}")),
        report.size,
        report.size,
        report.repeat,
    );
    for m in &report.meshes {
        let mesh_bytes = m.rows.iter().find_map(|r| match &r.outcome {
            Outcome::Done(d) => Some(d.mesh_bytes),
            Outcome::Skipped { .. } => None,
        });
        let _ = writeln!(
            s,
            "## {}\n\n{} cells, {} points, {} MiB with adjacency; {} ({:.2} s); material {}\n",
            m.info.name,
            m.info.cells,
            m.info.points,
            mesh_bytes.map_or("?".into(), |b| mib(b as f64)),
            m.info.source,
            m.info.prepare_s,
            m.material.name(),
        );
        if let Some(n) = &m.note {
            let _ = writeln!(s, "Note: {n}\n");
        }
        let _ = writeln!(
            s,
            "| setting | first s | median s | Msteps/s | steps/ray | RMSE | max error | PSNR dB | peak RSS MiB | memory/mesh |"
        );
        let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &m.rows {
            match &r.outcome {
                Outcome::Skipped { reason } => {
                    let _ = writeln!(
                        s,
                        "| {} | skipped: {} | | | | | | | | |",
                        r.setting.name(),
                        reason.replace('|', "\\|")
                    );
                }
                Outcome::Done(d) => {
                    let steps_per_ray = d.rays.steps as f64 / d.rays.rays_hit.max(1) as f64;
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {:.2} | {:.1} | {} | {} | {} | {} | {} |",
                        r.setting.name(),
                        secs(d.first_s),
                        secs(d.median_s),
                        d.rays.steps as f64 / d.median_s / 1e6,
                        steps_per_ray,
                        sci(d.error.rmse),
                        sci(d.error.max_abs),
                        d.error.psnr.map_or("∞".into(), |p| format!("{p:.1}")),
                        d.peak_rss_bytes.map_or("?".into(), |b| mib(b as f64)),
                        memory_per_mesh(d.peak_rss_bytes, d.mesh_bytes)
                            .map_or("?".into(), |x| format!("{x:.1}")),
                    );
                }
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn timestamps_are_civil_utc() {
        let at = |s: u64| utc_timestamp(UNIX_EPOCH + Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        // date -u -d @951782400 → 2000-02-29 00:00:00 (a leap day of a century year).
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(at(1_798_000_000), "2026-12-23T04:26:40Z");
        assert_eq!(at(4_102_444_799), "2099-12-31T23:59:59Z");
    }

    #[test]
    fn numbers_print_compactly() {
        assert_eq!(sci(0.0), "0");
        assert_eq!(sci(1.5e-5), "1.5e-5");
        assert_eq!(secs(12.345), "12.3");
        assert_eq!(secs(0.5), "0.500");
        assert_eq!(num(f64::NAN), Value::Null);
    }
}
