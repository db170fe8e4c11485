//! 3D line integral convolution (Cabral & Leedom, SIGGRAPH 1993; in 3D as in Crawfis, Max,
//! Becker & Cabral 1993):
//!
//! F_out(x) = ∫ F_in(p(x, s))·k(s) ds / ∫ k(s) ds, s ∈ [−L, L],
//!
//! along the streamline p(x, ·) through x, parameterized by arc length.
//!
//! - **Output**: a uniform grid spanning the input's bounding box, corners included
//!   (spacing extent/(N − 1) per axis; by default the input grid itself when it is uniform,
//!   otherwise 128 points along the longest side). Point fields `lic`, `inside` (1 where
//!   the grid point is in the domain; `lic` = 0 elsewhere) and, for `fast`, `hits`.
//! - **Texture** F_in: value i belongs to output point i and is constant on its box (the
//!   points nearer to it than to any other grid point). By default seeded white noise,
//!   uniform in [0, 1), value i = the top 53 bits of SplitMix64 value i of the seed over
//!   2⁵³, so it depends on (seed, i) only; [`Weight::Magnitude`] multiplies it by
//!   |v|/max|v| (0 outside the domain); [`LicOptions::input`] takes a point scalar of a
//!   grid input instead.
//! - **Kernels** ([`Kernel`]) integrated in closed form on every piece; **normalization**
//!   ([`Normalization`]): by the area traversed (where none is, the output is the texture
//!   at the point itself) or by the full area (then a point with no area gets 0).
//! - **Methods** ([`Method`]): `exact` (one streamline per point, split at the box
//!   boundaries, see `exact.rs`) and `fast` (FastLIC, see `fast.rs`).
//!
//! The streamlines are traced by the chosen [`Integrator`] with unit
//! speed, each half to arc length L, Runge–Kutta steps at most the smallest output spacing.
//!
//! ```
//! use tetvis_flow::{lic, LicInput, LicOptions, Method};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let grid = tetvis_flow::demo::two_charge_grid(12)?;
//! let mut opts = LicOptions::new("E");
//! opts.method = Method::Fast;
//! opts.length = "3v".parse()?;
//! let (out, stats) = lic(LicInput::Grid(&grid), &opts)?;
//! assert_eq!(out.dims(), [12, 12, 12]);
//! assert!(out.point_data.get("lic").is_some() && stats.streamlines > 0);
//! # Ok(())
//! # }
//! ```

mod exact;
mod fast;
mod kernel;
mod options;
mod out;

pub use options::{Kernel, Length, LicOptions, Method, Normalization, Weight};

use std::time::Instant;

use glam::DVec3;
use rayon::prelude::*;
use tetvis_mesh::random::{unit_f64, SplitMix64};
use tetvis_mesh::{Field, Grid, GridGeometry, TetMesh};

use crate::field::{find_field, GridField, MeshField, VectorSource};
use crate::integrate::{Integrator, Parameter, TraceOptions};
use crate::FlowError;
use kernel::Terms;
use out::OutGrid;

/// The most output points.
pub const MAX_POINTS: usize = 1 << 31;
/// Points along the longest side of the default output grid of a mesh or non-uniform grid.
pub const DEFAULT_POINTS: usize = 128;

/// What LIC reads.
#[derive(Copy, Clone, Debug)]
pub enum LicInput<'a> {
    /// A uniform or rectilinear grid.
    Grid(&'a Grid),
    /// A tetrahedral mesh.
    Mesh(&'a TetMesh),
}

impl<'a> From<&'a Grid> for LicInput<'a> {
    fn from(g: &'a Grid) -> Self {
        Self::Grid(g)
    }
}

impl<'a> From<&'a TetMesh> for LicInput<'a> {
    fn from(m: &'a TetMesh) -> Self {
        Self::Mesh(m)
    }
}

/// What a LIC run did.
#[derive(Clone, Debug, PartialEq)]
pub struct LicStats {
    /// The output grid's points per axis.
    pub grid: [usize; 3],
    /// Exact or fast.
    pub method: Method,
    /// Wall-clock seconds (after the input is checked, to the output grid).
    pub seconds: f64,
    /// Streamlines traced (both halves of one count once).
    pub streamlines: u64,
    /// Integration steps taken.
    pub steps: u64,
    /// Mean hits per output point in the domain (`exact`: 1).
    pub mean_hits: f64,
    /// Output points per second.
    pub points_per_second: f64,
    /// L in world units.
    pub length: f64,
    /// Output points in the domain.
    pub inside: usize,
}

/// Computes the LIC of `opts.vector` of `input`.
///
/// # Errors
/// [`FlowError::MissingField`] / [`FlowError::NotVector`] / [`FlowError::NotScalar`] for the
/// fields, [`FlowError::NonFinite`] naming the first bad point, [`FlowError::BadOutputGrid`]
/// (fewer than 2 points on an axis, more than 2³¹ points, a flat domain),
/// [`FlowError::BadLength`] (L ≤ 0), [`FlowError::InputTexture`] (`input` without a grid
/// input and the default output grid), [`FlowError::UnsupportedGrid`] (curvilinear),
/// [`FlowError::BadOption`] (integrator, step budget, `min_hits` = 0).
pub fn lic(input: LicInput<'_>, opts: &LicOptions) -> Result<(Grid, LicStats), FlowError> {
    lic_with_progress(input, opts, &|_| {})
}

/// As [`lic`], calling `progress` now and then (from any thread, never after it returns)
/// with the fraction of the work done, in [0, 1]: output rows finished for `exact` (from
/// the parallel workers, so two calls may arrive out of order), output points with their
/// hits for `fast` (after each batch, rising). For a viewer's progress bar; it changes no
/// value.
///
/// # Errors
/// As [`lic`].
pub fn lic_with_progress(
    input: LicInput<'_>,
    opts: &LicOptions,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<(Grid, LicStats), FlowError> {
    opts.integrator.validate()?;
    if opts.min_hits == 0 {
        return Err(FlowError::BadOption(
            "the minimum hit count must be at least 1".into(),
        ));
    }
    match input {
        LicInput::Grid(g) => {
            let src = GridField::new(g, &opts.vector)?;
            let uniform = match g.geometry() {
                GridGeometry::Uniform { spacing, .. } if opts.grid.is_none() => {
                    Some(DVec3::from(*spacing))
                }
                _ => None,
            };
            let tex = match &opts.input {
                Some(name) => {
                    if uniform.is_none() {
                        return Err(FlowError::InputTexture(if opts.grid.is_some() {
                            "an output grid was given".into()
                        } else {
                            "the input grid is not uniform".into()
                        }));
                    }
                    Some(scalar_texture(g, name)?)
                }
                None => None,
            };
            let out = output_grid(&src, opts.grid, uniform)?;
            run(&src, &out, opts, tex, progress)
        }
        LicInput::Mesh(m) => {
            if opts.input.is_some() {
                return Err(FlowError::InputTexture("the input is a mesh".into()));
            }
            let src = MeshField::new(m, &opts.vector)?;
            let out = output_grid(&src, opts.grid, None)?;
            run(&src, &out, opts, None, progress)
        }
    }
}

/// The values of the point scalar `name` of `g`, checked finite.
fn scalar_texture(g: &Grid, name: &str) -> Result<Vec<f64>, FlowError> {
    let f = find_field(&g.point_data, name)?;
    if f.components() != 1 {
        return Err(FlowError::NotScalar {
            name: name.to_owned(),
            components: f.components(),
        });
    }
    f.values()
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            if v.is_finite() {
                Ok(f64::from(v))
            } else {
                Err(FlowError::NonFinite {
                    field: name.to_owned(),
                    index: i,
                    point: g.point_at(i),
                })
            }
        })
        .collect()
}

/// The output grid over the source's box.
fn output_grid<S: VectorSource>(
    src: &S,
    dims: Option<[usize; 3]>,
    uniform_spacing: Option<DVec3>,
) -> Result<OutGrid, FlowError> {
    let [lo, hi] = src.bounds();
    let ext = hi - lo;
    let dims = match (dims, uniform_spacing) {
        (Some(d), _) => d,
        (None, Some(h)) => std::array::from_fn(|a| (ext[a] / h[a]).round() as usize + 1),
        (None, None) => {
            let m = ext.max_element();
            std::array::from_fn(|a| {
                if m > 0.0 {
                    (((DEFAULT_POINTS - 1) as f64 * ext[a] / m).round() as usize + 1).max(2)
                } else {
                    2
                }
            })
        }
    };
    if dims.iter().any(|&d| d < 2) {
        return Err(FlowError::BadOutputGrid {
            dims,
            reason: "every axis needs at least 2 points (flat slices are not supported)".into(),
        });
    }
    let count = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
    if count.is_none_or(|c| c > MAX_POINTS) {
        return Err(FlowError::BadOutputGrid {
            dims,
            reason: format!("more than 2^31 = {MAX_POINTS} points"),
        });
    }
    if let Some(a) = (0..3).find(|&a| ext[a].is_nan() || ext[a] <= 0.0) {
        return Err(FlowError::BadOutputGrid {
            dims,
            reason: format!("the domain is flat along axis {a}"),
        });
    }
    Ok(OutGrid::new(dims, lo, hi, uniform_spacing))
}

/// The LIC of `src` on `out`.
fn run<S: VectorSource>(
    src: &S,
    out: &OutGrid,
    opts: &LicOptions,
    input_tex: Option<Vec<f64>>,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<(Grid, LicStats), FlowError> {
    let l = opts.length.resolve(out.min_spacing());
    if !(l > 0.0 && l.is_finite()) {
        return Err(FlowError::BadLength(l));
    }
    let max_step = opts.max_step.unwrap_or(out.min_spacing());
    if max_step.is_nan() || max_step <= 0.0 {
        return Err(FlowError::BadOption(format!(
            "the largest step must be positive, not {max_step}"
        )));
    }
    let unit = match opts.integrator {
        Integrator::Rk4 { step } => step.min(max_step),
        Integrator::Adaptive { .. } => src.scale().min(max_step),
        Integrator::Euler => src.scale(),
    };
    let reach = match opts.method {
        Method::Exact => l,
        Method::Fast => (fast::REUSE + 1.0) * l,
    };
    let max_steps = opts
        .max_steps
        .unwrap_or_else(|| (1000.0 + 20.0 * reach / unit).min(1e9) as usize);
    if max_steps == 0 {
        return Err(FlowError::BadOption(
            "the step budget must be at least 1".into(),
        ));
    }
    let start = Instant::now();
    let n = out.len();
    let (inside, tex) = texture(src, out, opts, input_tex);
    let trace = TraceOptions::DEFAULT
        .with_integrator(opts.integrator)
        .with_parameter(Parameter::ArcLength)
        .with_max_length(l)
        .with_max_steps(max_steps)
        .with_max_step(max_step);
    let terms = Terms::new(opts.kernel, l);
    let n_inside = inside.iter().filter(|&&b| b).count();
    let (lic, hits, streamlines, steps) = match opts.method {
        Method::Exact => {
            let conv = exact::Conv {
                source: src,
                out,
                tex: &tex,
                kernel: terms,
                trace,
                norm: opts.normalization,
            };
            let (lic, steps) = conv.run(&inside, progress);
            (lic, None, n_inside as u64, steps)
        }
        Method::Fast => {
            let f = fast::Fast::new(src, out, &tex, &inside, terms, opts.normalization, trace, l);
            let r = f.run(opts.min_hits, n_inside, progress);
            (r.lic, Some(r.hits), r.streamlines, r.steps)
        }
    };
    let seconds = start.elapsed().as_secs_f64();
    let mean_hits = match &hits {
        Some(h) if n_inside > 0 => {
            h.iter()
                .zip(&inside)
                .filter(|(_, &i)| i)
                .map(|(&h, _)| f64::from(h))
                .sum::<f64>()
                / n_inside as f64
        }
        Some(_) => 0.0,
        None => 1.0,
    };
    let mut grid = Grid::new(
        out.dims,
        GridGeometry::Uniform {
            origin: out.lo.to_array(),
            spacing: out.h.to_array(),
        },
    )?;
    grid.point_data.insert(Field::scalar("lic", lic)?);
    grid.point_data.insert(Field::scalar(
        "inside",
        inside.iter().map(|&b| f32::from(u8::from(b))).collect(),
    )?);
    if let Some(h) = hits {
        grid.point_data.insert(Field::scalar(
            "hits",
            h.iter().map(|&k| k as f32).collect(),
        )?);
    }
    let stats = LicStats {
        grid: out.dims,
        method: opts.method,
        seconds,
        streamlines,
        steps,
        mean_hits,
        points_per_second: if seconds > 0.0 {
            n as f64 / seconds
        } else {
            f64::INFINITY
        },
        length: l,
        inside: n_inside,
    };
    Ok((grid, stats))
}

/// Which output points are in the domain, and the texture.
fn texture<S: VectorSource>(
    src: &S,
    out: &OutGrid,
    opts: &LicOptions,
    input_tex: Option<Vec<f64>>,
) -> (Vec<bool>, Vec<f64>) {
    let n = out.len();
    let nx = out.dims[0];
    let mut inside = vec![false; n];
    let mut tex = input_tex.unwrap_or_else(|| noise(opts.seed, n));
    // |v|/max|v| scales the texture only for `Weight::Magnitude` (0 outside the domain).
    let max = src.max_magnitude();
    let weigh = opts.weight == Weight::Magnitude;
    inside
        .par_chunks_mut(nx)
        .zip(tex.par_chunks_mut(nx))
        .enumerate()
        .for_each(|(row, (ins, t))| {
            let mut cur = S::Cursor::default();
            for i in 0..nx {
                let v = src.sample(out.point(row * nx + i), &mut cur);
                ins[i] = v.is_some();
                if weigh {
                    let m = v.map_or(0.0, |v| v.length());
                    t[i] *= if max > 0.0 { m / max } else { 0.0 };
                }
            }
        });
    (inside, tex)
}

/// The white noise: value i = [`unit_f64`] of SplitMix64 value i of `seed`.
#[must_use]
pub fn noise(seed: u64, n: usize) -> Vec<f64> {
    (0..n)
        .into_par_iter()
        .map(|i| unit_f64(SplitMix64::value_at(seed, i as u64)))
        .collect()
}

/// The root-mean-square difference of the `lic` fields of two LIC outputs over the points
/// inside both; `None` when the grids differ or a field is missing.
#[must_use]
pub fn lic_rmse(a: &Grid, b: &Grid) -> Option<f64> {
    if a.dims() != b.dims() {
        return None;
    }
    let (la, lb) = (a.point_data.get("lic")?, b.point_data.get("lic")?);
    let (ia, ib) = (a.point_data.get("inside")?, b.point_data.get("inside")?);
    let (mut s, mut k) = (0.0, 0usize);
    for i in 0..a.num_points() {
        if ia.values()[i] > 0.0 && ib.values()[i] > 0.0 {
            let d = f64::from(la.values()[i]) - f64::from(lb.values()[i]);
            s += d * d;
            k += 1;
        }
    }
    (k > 0).then(|| (s / k as f64).sqrt())
}
