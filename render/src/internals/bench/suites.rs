//! The benchmark's grid and LIC suites: run time against error for the native grid ray
//! caster (the linear interpolant exact, trilinear reconstruction sampled evenly, and the
//! tetrahedralized grid) and for 3D line integral convolution (exact and fast, box and
//! ripple kernels).
//!
//! - **Grids**: the Marschner–Lobb function (Marschner & Lobb 1994, f_M = 6, α = 0.25) on
//!   [−1, 1]³ at n³ points, the grey ramp of the mesh rows, the automatic camera. The
//!   reference is the native walk with the linear interpolant, exact, no early termination;
//!   the trilinear rows are also compared with trilinear sampled at a sixteenth of the
//!   spacing (their own converged reference), so both the reconstruction's difference and
//!   the sampling error show.
//! - **LIC**: the embedded two-charge field on an n³ grid, L = 10 spacings, seeded white
//!   noise; each kernel's `exact` run is the reference of its `fast` run (RMSE of `lic`
//!   over the points in the domain).

use std::time::Instant;

use serde_json::{json, Value};
use tetvis_flow::{demo, lic, Kernel, LicInput, LicOptions, Method};
use tetvis_mesh::{Field, Grid, GridGeometry};

use super::{compare, median, peer_mapping_fields, time_scene, MaterialChoice};
use crate::camera::Camera;
use crate::optics::Integration;
use crate::raycast::{Interp, RayCastSettings, Sampling};
use crate::{RenderError, RenderMethod, RenderOptions, Scene};

/// One timed row of a suite.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteRow {
    /// The setting's name (`linear-exact`, `trilinear-even-2`, `fast-box`).
    pub name: String,
    /// Seconds of the first run.
    pub first_s: f64,
    /// Median seconds of the repeated runs (the first when there were none).
    pub median_s: f64,
    /// Errors, by name (`rmse`, `max_abs`, `rmse_vs_trilinear`), over the reference's
    /// peak where said.
    pub errors: Vec<(&'static str, f64)>,
    /// Counters, by name (`steps`, `points_per_second`, `mean_hits`).
    pub counters: Vec<(&'static str, f64)>,
}

/// One suite's results.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteReport {
    /// `grids` or `lic`.
    pub suite: &'static str,
    /// What was measured, in words.
    pub description: String,
    /// The rows, in order.
    pub rows: Vec<SuiteRow>,
}

impl SuiteReport {
    /// As JSON.
    #[must_use]
    pub fn to_json(&self) -> Value {
        json!({
            "suite": self.suite,
            "description": self.description,
            "rows": self.rows.iter().map(|r| {
                let errors: serde_json::Map<String, Value> =
                    r.errors.iter().map(|(k, v)| ((*k).to_string(), json!(v))).collect();
                let counters: serde_json::Map<String, Value> =
                    r.counters.iter().map(|(k, v)| ((*k).to_string(), json!(v))).collect();
                json!({
                    "name": r.name,
                    "first_s": r.first_s,
                    "median_s": r.median_s,
                    "errors": errors,
                    "counters": counters,
                })
            }).collect::<Vec<_>>(),
        })
    }

    /// As a markdown section (a table with one column per error and counter name).
    #[must_use]
    pub fn to_markdown(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        let _ = writeln!(s, "## {}\n\n{}\n", self.suite, self.description);
        let mut errs: Vec<&str> = Vec::new();
        let mut ctrs: Vec<&str> = Vec::new();
        for r in &self.rows {
            for (k, _) in &r.errors {
                if !errs.contains(k) {
                    errs.push(k);
                }
            }
            for (k, _) in &r.counters {
                if !ctrs.contains(k) {
                    ctrs.push(k);
                }
            }
        }
        let _ = write!(s, "| setting | first s | median s |");
        for k in errs.iter().chain(&ctrs) {
            let _ = write!(s, " {k} |");
        }
        let _ = write!(s, "\n|---|---:|---:|");
        for _ in errs.iter().chain(&ctrs) {
            let _ = write!(s, "---:|");
        }
        s.push('\n');
        for r in &self.rows {
            let _ = write!(s, "| {} | {:.4} | {:.4} |", r.name, r.first_s, r.median_s);
            for k in &errs {
                match r.errors.iter().find(|(n, _)| n == k) {
                    Some((_, v)) => {
                        let _ = write!(s, " {v:.2e} |");
                    }
                    None => s.push_str(" |"),
                }
            }
            for k in &ctrs {
                match r.counters.iter().find(|(n, _)| n == k) {
                    Some((_, v)) if v.abs() >= 1e4 => {
                        let _ = write!(s, " {v:.3e} |");
                    }
                    Some((_, v)) => {
                        let _ = write!(s, " {v:.2} |");
                    }
                    None => s.push_str(" |"),
                }
            }
            s.push('\n');
        }
        s.push('\n');
        s
    }
}

/// The Marschner–Lobb function at x.
#[must_use]
pub fn marschner_lobb(x: [f64; 3]) -> f64 {
    let (alpha, fm) = (0.25, 6.0);
    let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
    let pi = std::f64::consts::PI;
    (1.0 - (pi * x[2] / 2.0).sin() + alpha * (1.0 + (2.0 * pi * fm * (pi * r / 2.0).cos()).cos()))
        / (2.0 * (1.0 + alpha))
}

/// The Marschner–Lobb grid: n³ points on [−1, 1]³ with the point field `ml`.
///
/// # Errors
/// [`RenderError::BadOptions`] for n < 2 or a grid too large.
pub fn marschner_lobb_grid(n: usize) -> Result<Grid, RenderError> {
    if n < 2 {
        return Err(RenderError::BadOptions(format!(
            "a grid needs at least 2 points per axis, not {n}"
        )));
    }
    let h = 2.0 / (n - 1) as f64;
    let mut g = Grid::new(
        [n; 3],
        GridGeometry::Uniform {
            origin: [-1.0; 3],
            spacing: [h; 3],
        },
    )
    .map_err(|e| RenderError::BadOptions(e.to_string()))?;
    // Filled in place, i fastest as the grid numbers its points (no array of points).
    let c = |i: usize| -1.0 + i as f64 * h;
    let mut values = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                values.push(marschner_lobb([c(i), c(j), c(k)]) as f32);
            }
        }
    }
    g.point_data
        .insert(Field::scalar("ml", values).map_err(|e| RenderError::BadOptions(e.to_string()))?);
    Ok(g)
}

/// The grid suite on an n³ Marschner–Lobb grid at `size`² pixels.
///
/// # Errors
/// What the renderer reports for the reference frames.
pub fn run_grids(n: usize, size: u32, repeat: usize) -> Result<SuiteReport, RenderError> {
    let grid = marschner_lobb_grid(n)?;
    let bounds = tetvis_mesh::Bounds {
        min: [-1.0; 3],
        max: [1.0; 3],
    };
    let camera = Camera::auto(&bounds, true, size, size)?;
    let mapping = peer_mapping_fields(&grid.point_data, "ml", MaterialChoice::Transfer)?;
    let h = 2.0 / (n - 1) as f64;
    let ray = |sampling, interp| {
        RenderMethod::RayCast(RayCastSettings {
            sampling,
            integration: Integration::Exact,
            interp,
        })
    };
    let exact = ray(Sampling::Faces, Interp::Linear);
    let opts = |method: RenderMethod, min_t: f64| RenderOptions {
        method,
        min_transmittance: min_t,
    };
    let native = Scene::grid(&grid, mapping.clone());
    let reference = time_scene(&native, &camera, &opts(exact.clone(), 0.0), 0)?.image;
    let tri_ref_method = ray(Sampling::Even { step: h / 16.0 }, Interp::Trilinear);
    let tri_reference = time_scene(&native, &camera, &opts(tri_ref_method, 0.0), 0)?.image;
    let mut rows = Vec::new();
    let mut row = |name: String,
                   scene: &Scene<'_>,
                   method: RenderMethod,
                   trilinear: bool|
     -> Result<(), RenderError> {
        let f = time_scene(scene, &camera, &opts(method, 1e-4), repeat)?;
        let (image, first_s, stats) = (f.image, f.first_s, f.last);
        let median_s = median(&f.times_s).unwrap_or(first_s);
        let e = compare(reference.pixels(), image.pixels(), size)?;
        let peak = reference
            .pixels()
            .iter()
            .flatten()
            .fold(0.0f64, |m, &v| m.max(f64::from(v)));
        let mut errors = vec![
            ("rmse", e.rmse / peak.max(1e-300)),
            ("max_abs", e.max_abs / peak.max(1e-300)),
        ];
        if trilinear {
            let t = compare(tri_reference.pixels(), image.pixels(), size)?;
            errors.push(("rmse_vs_trilinear", t.rmse / peak.max(1e-300)));
        }
        rows.push(SuiteRow {
            name,
            first_s,
            median_s,
            errors,
            counters: vec![
                ("cells", stats.cells as f64),
                ("steps", stats.rays.steps as f64),
                ("mesh_mib", stats.mesh_bytes as f64 / 1048576.0),
                ("frame_mib", stats.frame_bytes as f64 / 1048576.0),
            ],
        });
        Ok(())
    };
    row("linear-exact".into(), &native, exact.clone(), false)?;
    for k in [1u32, 2, 4] {
        row(
            format!("trilinear-even-{k}"),
            &native,
            ray(
                Sampling::Even {
                    step: h / f64::from(k),
                },
                Interp::Trilinear,
            ),
            true,
        )?;
    }
    for k in [1u32, 4] {
        row(
            format!("linear-even-{k}"),
            &native,
            ray(
                Sampling::Even {
                    step: h / f64::from(k),
                },
                Interp::Linear,
            ),
            false,
        )?;
    }
    let (tets, _) = grid
        .to_tet_mesh()
        .map_err(|e| RenderError::BadOptions(e.to_string()))?;
    let tet_scene = Scene::new(&tets, mapping);
    row("tets-exact".into(), &tet_scene, exact, false)?;
    Ok(SuiteReport {
        suite: "grids",
        description: format!(
            "Marschner–Lobb on {n}³ points ({} cells), {size}×{size} pixels, the grey ramp; \
             errors over the reference's peak: against the native linear exact walk (no \
             early termination) and, for trilinear, against trilinear sampled at a sixteenth \
             of the spacing h = {h:.4}; `even-k` samples k times per spacing; `tets-exact` \
             walks the grid's tetrahedralization (6 per cell)",
            (n - 1).pow(3)
        ),
        rows,
    })
}

/// The LIC suite on the two-charge field on an n³ grid, L = 10 spacings.
///
/// # Errors
/// What LIC reports.
pub fn run_lic(n: usize, repeat: usize) -> Result<SuiteReport, RenderError> {
    let flow = |e: tetvis_flow::FlowError| RenderError::BadOptions(e.to_string());
    let grid = demo::two_charge_grid(n).map_err(flow)?;
    let mut rows = Vec::new();
    for kernel in [
        Kernel::Box,
        Kernel::Ripple {
            phase: 0.0,
            freq: Kernel::DEFAULT_FREQ,
        },
    ] {
        let kname = match kernel {
            Kernel::Box => "box",
            Kernel::Ripple { .. } => "ripple",
        };
        let mut reference: Option<Grid> = None;
        for method in [Method::Exact, Method::Fast] {
            let mut opts = LicOptions::new("E");
            opts.kernel = kernel;
            opts.method = method;
            let mut times = Vec::new();
            let mut out = None;
            let mut stats = None;
            for _ in 0..=repeat {
                let t = Instant::now();
                let (g, s) = lic(LicInput::Grid(&grid), &opts).map_err(flow)?;
                times.push(t.elapsed().as_secs_f64());
                out = Some(g);
                stats = Some(s);
            }
            let (Some(out), Some(stats)) = (out, stats) else {
                continue;
            };
            let first_s = times[0];
            let median_s = median(&times[1..]).unwrap_or(first_s);
            let rmse = match &reference {
                Some(r) => tetvis_flow::lic::lic_rmse(r, &out).unwrap_or(f64::NAN),
                None => 0.0,
            };
            let npts = (n * n * n) as f64;
            rows.push(SuiteRow {
                name: format!("{method}-{kname}"),
                first_s,
                median_s,
                errors: vec![("rmse", rmse)],
                counters: vec![
                    ("points_per_second", npts / median_s.max(1e-12)),
                    ("streamlines", stats.streamlines as f64),
                    ("steps", stats.steps as f64),
                    ("mean_hits", stats.mean_hits),
                ],
            });
            if method == Method::Exact {
                reference = Some(out);
            }
        }
    }
    Ok(SuiteReport {
        suite: "lic",
        description: format!(
            "the two-charge field on {n}³ points, L = 10 spacings, white noise (seed 1), \
             adaptive:1e-6; rmse of `lic` against the exact run of the same kernel; speed \
             from the median run"
        ),
        rows,
    })
}
