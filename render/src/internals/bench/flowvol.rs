//! The benchmark's flow-volume suite: building a flow volume, drawing it order-free against
//! sorting it, and the integrator's step against the volume's error.
//!
//! - **Build and draw**: the embedded two-charge field, a seed disk of radius 0.12 at
//!   (−0.3, 0, 0) facing +x, T = 0.05, Δt = T/100, RK4, seed spacing 0.025 (about 100k
//!   cells). Rows `build` (the flow volume), `raycast` (the exact ray caster, no early
//!   termination: the reference image), `additive` (order-free) and `pt-mpvo` (projected
//!   tetrahedra after the exact MPVO sort, `tetvis render --method pt`'s defaults), the same one material (glow 4, 3.6, 3.2,
//!   absorb 4 per unit density), the automatic camera; errors are the image's largest
//!   difference from the reference.
//! - **Integrator**: v = (x, y, 0) through a 0.3 × 0.3 square at x = 0.5, T = 1, where
//!   every cell's density is e^{−2a} (a its younger layer's age) and the mass ρ₀·flux·T =
//!   0.045 in the limit Δt → 0; rows `rk4-dtN` (N steps) and `adaptive-1e-9`, errors the
//!   largest relative density error and the mass's relative error.

use std::time::Instant;

use tetvis_flow::demo::TwoChargeBall;
use tetvis_flow::volume::{flow_volume, Advection, FlowVolumeOptions, Seed};
use tetvis_flow::AffineField;

use super::suites::{SuiteReport, SuiteRow};
use super::{compare, median, time_scene};
use crate::camera::Camera;
use crate::mapping::Mapping;
use crate::ordered::CellSort;
use crate::project::{PtExp, PtSettings};
use crate::{AdditiveSettings, RenderError, RenderMethod, RenderOptions, Scene};

fn flow(e: tetvis_flow::FlowError) -> RenderError {
    RenderError::BadOptions(e.to_string())
}

/// The suite's flow volume of the two-charge field.
///
/// # Errors
/// What building it reports (nothing for these options).
pub fn two_charge_options() -> Result<FlowVolumeOptions, RenderError> {
    let seed = Seed::parse_disk("-0.3,0,0,1,0,0,0.12").map_err(flow)?;
    let mut opts = FlowVolumeOptions::new(seed, 0.05);
    opts.seed_spacing = Some(0.025);
    Ok(opts)
}

/// Runs the suite at `size`² pixels, each timing the median of `repeat` runs after a first.
///
/// # Errors
/// What building or rendering reports.
pub fn run_flowvol(size: u32, repeat: usize) -> Result<SuiteReport, RenderError> {
    let opts = two_charge_options()?;
    let mut times = Vec::new();
    let mut vol = None;
    for _ in 0..=repeat {
        let t = Instant::now();
        vol = Some(flow_volume(&TwoChargeBall, &opts).map_err(flow)?);
        times.push(t.elapsed().as_secs_f64());
    }
    let vol = vol.ok_or_else(|| RenderError::Internal("no flow volume".into()))?;
    let s = vol.stats().clone();
    let mut rows = vec![SuiteRow {
        name: "build".into(),
        first_s: times[0],
        median_s: median(&times[1..]).unwrap_or(times[0]),
        errors: Vec::new(),
        counters: vec![
            ("cells", s.cells as f64),
            ("traces", s.traces as f64),
            ("refinements", s.refinements as f64),
            ("layers", s.layers as f64),
        ],
    }];
    let mesh = vol.mesh().map_err(flow)?.into_spatial_order().0;
    let bounds = mesh
        .bounds()
        .ok_or_else(|| RenderError::Internal("an empty flow volume".into()))?;
    let camera = Camera::auto(&bounds, true, size, size)?;
    let mapping = Mapping::constant("density", [4.0, 3.6, 3.2], 4.0)?;
    let scene = Scene::new(&mesh, mapping).with_numbering(crate::Numbering::AsGiven);
    let methods = [
        ("raycast", RenderMethod::RAYCAST_EXACT),
        ("additive", RenderMethod::Additive(AdditiveSettings)),
        (
            "pt-mpvo",
            RenderMethod::ProjectedTetrahedra(PtSettings {
                exp: PtExp::Exact,
                integration: crate::optics::Integration::PsiTable,
                sort: CellSort::Mpvo,
            }),
        ),
    ];
    let mut reference: Option<Vec<[f32; 4]>> = None;
    let mut additive_s = f64::NAN;
    for (name, method) in methods {
        let options = RenderOptions {
            method,
            min_transmittance: 0.0,
        };
        let f = time_scene(&scene, &camera, &options, repeat)?;
        let median_s = median(&f.times_s).unwrap_or(f.first_s);
        let max_abs = match &reference {
            Some(r) => compare(r, f.image.pixels(), size)?.max_abs,
            None => 0.0,
        };
        let mut counters: Vec<(&'static str, f64)> = f.last.counters.clone();
        if let Some(sort) = &f.last.sort {
            counters.push(("sort_s", sort.seconds));
            counters.push(("fragments", sort.fragments as f64));
        }
        if name == "additive" {
            additive_s = median_s;
        }
        if name == "pt-mpvo" {
            counters.push(("vs_additive", median_s / additive_s));
        }
        rows.push(SuiteRow {
            name: name.into(),
            first_s: f.first_s,
            median_s,
            errors: vec![("max_abs", max_abs)],
            counters,
        });
        if reference.is_none() {
            reference = Some(f.image.pixels().to_vec());
        }
    }
    rows.extend(integrator_rows()?);
    Ok(SuiteReport {
        suite: "flowvol",
        description: format!(
            "the two-charge field from a disk (r 0.12, T 0.05, Δt T/100, rk4), {} cells, \
             {size}² pixels, max_abs against the exact ray caster; then v = (x, y, 0), T = 1, \
             the density's largest relative error against e^(−2a) and the mass's against \
             ρ0·flux·T",
            s.cells
        ),
        rows,
    })
}

/// The integrator's step against the closed form of v = (x, y, 0).
fn integrator_rows() -> Result<Vec<SuiteRow>, RenderError> {
    let field = AffineField::new([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0; 3]], [0.0; 3], 8.0);
    let seed = Seed::parse_polygon("0.5,0.1,0;0.5,0.4,0;0.5,0.4,0.3;0.5,0.1,0.3").map_err(flow)?;
    // Flux through the seed: v·n = 0.5 over the area 0.09.
    let mass = 0.5 * 0.09;
    let mut rows = Vec::new();
    let cases = [
        (4, Advection::Rk4 { max_step: None }),
        (8, Advection::Rk4 { max_step: None }),
        (16, Advection::Rk4 { max_step: None }),
        (100, Advection::Rk4 { max_step: None }),
        (400, Advection::Rk4 { max_step: None }),
        (4, Advection::Adaptive { tol: 1e-9 }),
    ];
    for (steps, advection) in cases {
        let mut opts = FlowVolumeOptions::new(seed.clone(), 1.0);
        opts.dt = Some(1.0 / f64::from(steps));
        opts.advection = advection;
        let t = Instant::now();
        let vol = flow_volume(&field, &opts).map_err(flow)?;
        let secs = t.elapsed().as_secs_f64();
        let records = vol.records_at(1.0);
        let density = records
            .iter()
            .map(|r| (r.density / (-2.0 * r.age).exp() - 1.0).abs())
            .fold(0.0, f64::max);
        let total: f64 = records.iter().map(|r| r.density * r.volume).sum();
        let name = match advection {
            Advection::Rk4 { .. } => format!("rk4-dt{steps}"),
            Advection::Adaptive { tol } => format!("adaptive-{tol:e}-dt{steps}"),
        };
        rows.push(SuiteRow {
            name,
            first_s: secs,
            median_s: secs,
            errors: vec![
                ("density_rel", density),
                ("mass_rel", (total - mass).abs() / mass),
            ],
            counters: vec![("cells", records.len() as f64)],
        });
    }
    Ok(rows)
}
