//! Fields to optics: which fields give density, colour and opacity, and the transfer
//! functions that map them: one field may give the density, another the colour and another
//! the opacity (Crawfis, Max, Becker, Cabral, *Volume rendering of 3D scalar and vector
//! fields at LLNL*, Supercomputing 1993), with ParaView's presets ([`preset`]).
//!
//! A [`Mapping`] names fields; [`Mapping::resolve`] looks them up in a mesh and returns the
//! per-point or per-cell scalars and the [`Material`] the renderer reads, with the transfer
//! functions rescaled to the data.
//!
//! - **Fields.** A name is looked up among the point fields first, then the cell fields;
//!   `point:NAME` or `cell:NAME` picks one association when no field is literally called
//!   that. A field with more than one component stands for the Euclidean norm of its tuples
//!   (computed once, in f64, stored as f32). NaN or infinite values are an error.
//! - **Rescaling** ([`Rescale::ToDataRange`], the default, as ParaView does on apply): the
//!   colour function's abscissae are mapped affinely from their own range onto the colour
//!   scalar's range, and the opacity function's onto the opacity scalar's. A one-point
//!   function is constant and is left alone. A **constant field** (min = max = v) gets the
//!   range [v, v + max(|v|, 1)·2⁻²⁰], widened upward as ParaView widens a collapsed range,
//!   so v meets the functions' first control point.
//! - **Log scale** (`UseLogScale`): ParaView interpolates in log10 of the scalar. That is
//!   not piecewise linear in the scalar, so each piece is re-made piecewise linear by
//!   bisection within [`colorspace::STAGE_TOLERANCE`] (the colour-space conversion is the
//!   other stage; together within [`colorspace::COLOR_TOLERANCE`]). With [`Rescale::ToDataRange`] the function's abscissae are first
//!   normalised linearly to [0, 1] and placed at 10^(log d₀ + t·(log d₁ − log d₀)); with
//!   [`Rescale::Fixed`] they stay where they are and each piece is linear in log10 of the
//!   scalar between its ends (for HSV, Lab and Diverging presets, where bisection already
//!   put points inside the preset's intervals, this re-times the colour path inside an
//!   interval a little differently from VTK; the colours at the control points are exact).
//!   A range or abscissae that are not all positive cannot be logged: the mapping then
//!   falls back to linear, with a warning.

pub mod colorspace;
pub mod preset;

use std::borrow::Cow;

use tetvis_mesh::{Association, Field, FieldSet, Grid, TetMesh};

pub use colorspace::ColorSpace;
pub use preset::{choose, parse_presets, read_presets, Preset};

use crate::inputs::find_field;
use crate::optics::{Integration, SegmentIntegrator};
use crate::tf::{Material, Pwl};
use crate::RenderError;

/// How a preset's abscissae meet the data: ParaView rescales presets to the data range on
/// apply (default); `Fixed` keeps them as data values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Rescale {
    /// Map the functions' ranges onto the data ranges.
    #[default]
    ToDataRange,
    /// Keep the abscissae as data values.
    Fixed,
}

/// Which fields drive the optics, and how.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    /// The density field: extinction for [`Material::Constant`], and the colour and
    /// opacity scalar of [`Material::Transfer`] when those have no field of their own.
    pub density: String,
    /// The colour field of [`Material::Transfer`] (the density when None).
    pub color_field: Option<String>,
    /// The opacity field of [`Material::Transfer`] (the density when None).
    pub opacity_field: Option<String>,
    /// The optics, with the transfer functions in the preset's (or caller's) abscissae.
    pub material: Material,
    /// How the transfer functions' abscissae meet the data.
    pub rescale: Rescale,
    /// Whether the transfer functions are in log10 of the scalar (see the module docs).
    pub log_scale: bool,
}

fn check_absorb(absorb: f64) -> Result<(), RenderError> {
    if absorb.is_finite() && absorb >= 0.0 {
        Ok(())
    } else {
        Err(RenderError::BadMapping(format!(
            "absorption {absorb} must be finite and ≥ 0"
        )))
    }
}

impl Mapping {
    /// The one-material shorthand (`--glow R,G,B --absorb TAU`).
    ///
    /// # Errors
    /// [`RenderError::BadMapping`] for negative or non-finite values or an empty field name.
    pub fn constant(density: &str, glow: [f64; 3], absorb: f64) -> Result<Self, RenderError> {
        if glow.iter().any(|g| !g.is_finite() || *g < 0.0) {
            return Err(RenderError::BadMapping(format!(
                "glow {glow:?} must be finite and ≥ 0"
            )));
        }
        check_absorb(absorb)?;
        check_name(density)?;
        Ok(Self {
            density: density.to_string(),
            color_field: None,
            opacity_field: None,
            material: Material::Constant { glow, absorb },
            rescale: Rescale::ToDataRange,
            log_scale: false,
        })
    }

    /// From a preset: its colour map ([`Preset::rgb`]) and, if present, its opacity points;
    /// without opacity points a linear ramp 0 → 1 over the colour points' range (constant
    /// 1 for a one-point preset). `absorb` scales opacity to extinction per unit length.
    ///
    /// # Errors
    /// [`RenderError::BadMapping`] for a negative or non-finite `absorb` or an empty field
    /// name.
    pub fn from_preset(
        density: &str,
        preset: &Preset,
        absorb: f64,
        color_field: Option<&str>,
        opacity_field: Option<&str>,
    ) -> Result<Self, RenderError> {
        check_absorb(absorb)?;
        check_name(density)?;
        for n in [color_field, opacity_field].into_iter().flatten() {
            check_name(n)?;
        }
        let color = preset.rgb()?;
        let opacity = match &preset.opacity {
            Some(o) => o.clone(),
            None => {
                let xs = preset.color.xs();
                let (a, b) = (xs[0], xs[xs.len() - 1]);
                if b > a {
                    Pwl::new(vec![a, b], vec![[0.0], [1.0]])?
                } else {
                    Pwl::constant([1.0])
                }
            }
        };
        Ok(Self {
            density: density.to_string(),
            color_field: color_field.map(str::to_string),
            opacity_field: opacity_field.map(str::to_string),
            material: Material::Transfer {
                color,
                opacity,
                absorb,
            },
            rescale: Rescale::ToDataRange,
            log_scale: preset.log_scale,
        })
    }

    /// Looks the fields up in `mesh`, rescales the transfer functions per `rescale` and
    /// `log_scale`, and returns what the renderer reads (see the module docs).
    ///
    /// # Errors
    /// [`RenderError::BadMapping`] naming a missing field (and listing the fields that
    /// exist), a field with NaN or infinite values, a field name given to a constant
    /// material, optical constants out of range, or transfer functions with negative
    /// values.
    pub fn resolve<'m>(&self, mesh: &'m TetMesh) -> Result<Resolved<'m>, RenderError> {
        self.resolve_fields(mesh.point_data(), mesh.cell_data())
    }

    /// [`Mapping::resolve`] on a grid's point and cell fields (the values stay per grid
    /// point and per hexahedron, in the grid's numbering).
    ///
    /// # Errors
    /// As [`Mapping::resolve`].
    pub fn resolve_grid<'m>(&self, grid: &'m Grid) -> Result<Resolved<'m>, RenderError> {
        self.resolve_fields(&grid.point_data, &grid.cell_data)
    }

    /// [`Mapping::resolve`] on any pair of point and cell field sets (the one lookup rule,
    /// `inputs::find_field`, for meshes and grids alike).
    ///
    /// # Errors
    /// As [`Mapping::resolve`].
    pub fn resolve_fields<'m>(
        &self,
        point: &'m FieldSet,
        cell: &'m FieldSet,
    ) -> Result<Resolved<'m>, RenderError> {
        let mesh = (point, cell);
        match &self.material {
            Material::Constant { glow, absorb } => {
                if glow.iter().any(|g| !g.is_finite() || *g < 0.0) {
                    return Err(RenderError::BadMapping(format!(
                        "glow {glow:?} must be finite and ≥ 0"
                    )));
                }
                check_absorb(*absorb)?;
                if self.color_field.is_some() || self.opacity_field.is_some() {
                    return Err(RenderError::BadMapping(
                        "a constant material (glow, absorb) takes no colour or opacity field; \
                         use a transfer function"
                            .into(),
                    ));
                }
                let rho = lookup(mesh, &self.density)?;
                Ok(Resolved {
                    opacity: rho.clone(),
                    color: rho,
                    material: self.material.clone(),
                    same_scalar: true,
                })
            }
            Material::Transfer {
                color,
                opacity,
                absorb,
            } => {
                check_absorb(*absorb)?;
                if color.ys().iter().flatten().any(|&v| v < 0.0) {
                    return Err(RenderError::BadMapping(
                        "the colour transfer function has negative values".into(),
                    ));
                }
                if opacity.ys().iter().any(|v| v[0] < 0.0) {
                    return Err(RenderError::BadMapping(
                        "the opacity transfer function has negative values".into(),
                    ));
                }
                let cname = self.color_field.as_deref().unwrap_or(&self.density);
                let oname = self.opacity_field.as_deref().unwrap_or(&self.density);
                let cs = lookup(mesh, cname)?;
                let (os, same) = if cname == oname {
                    (cs.clone(), true)
                } else {
                    let os = lookup(mesh, oname)?;
                    let same = match (&cs, &os) {
                        (Scalar::Point(a), Scalar::Point(b))
                        | (Scalar::Cell(a), Scalar::Cell(b)) => {
                            a.as_ptr() == b.as_ptr() && a.len() == b.len()
                        }
                        _ => false,
                    };
                    (os, same)
                };
                let color = fit(color, cs.range(), self.rescale, self.log_scale)?;
                let opacity = fit(opacity, os.range(), self.rescale, self.log_scale)?;
                Ok(Resolved {
                    opacity: os,
                    color: cs,
                    material: Material::Transfer {
                        color,
                        opacity,
                        absorb: *absorb,
                    },
                    same_scalar: same,
                })
            }
        }
    }
}

fn check_name(name: &str) -> Result<(), RenderError> {
    if name.is_empty() {
        Err(RenderError::BadMapping("a field name is empty".into()))
    } else {
        Ok(())
    }
}

/// What [`Mapping::resolve`] gives the renderer.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved<'m> {
    /// The extinction scalar: the density for [`Material::Constant`], the opacity field's
    /// values for [`Material::Transfer`].
    pub opacity: Scalar<'m>,
    /// The colour scalar (the density for [`Material::Constant`]).
    pub color: Scalar<'m>,
    /// The material with its transfer functions rescaled to the data.
    pub material: Material,
    /// Whether colour and opacity read the same field.
    pub same_scalar: bool,
}

/// Per-point or per-cell scalar values (borrowed, or owned when computed, e.g. magnitudes).
#[derive(Clone, Debug, PartialEq)]
pub enum Scalar<'m> {
    /// One value per mesh point, linear inside cells.
    Point(Cow<'m, [f32]>),
    /// One value per cell, constant inside it.
    Cell(Cow<'m, [f32]>),
}

impl Resolved<'_> {
    /// The segment integrator of this mapping with `integration`, for data whose bounding
    /// box has the diagonal `diagonal` (the data it was resolved on; the diagonal sizes the
    /// integrator's tables).
    ///
    /// # Errors
    /// What [`SegmentIntegrator::new`] reports.
    pub(crate) fn integrator(
        &self,
        integration: Integration,
        diagonal: f64,
    ) -> Result<SegmentIntegrator, RenderError> {
        SegmentIntegrator::new(
            &self.material,
            integration,
            self.same_scalar,
            self.opacity.range(),
            diagonal,
        )
    }
}

impl Scalar<'_> {
    /// The values and whether they are per cell.
    #[must_use]
    pub fn parts(&self) -> (&[f32], bool) {
        match self {
            Self::Point(v) => (v, false),
            Self::Cell(v) => (v, true),
        }
    }

    /// The values.
    #[must_use]
    pub fn values(&self) -> &[f32] {
        match self {
            Self::Point(v) | Self::Cell(v) => v,
        }
    }

    /// `[min, max]` over the finite values; `[NaN, NaN]` when there is none.
    #[must_use]
    pub fn range(&self) -> [f64; 2] {
        let mut r = [f64::INFINITY, f64::NEG_INFINITY];
        for &v in self.values() {
            if v.is_finite() {
                r[0] = r[0].min(f64::from(v));
                r[1] = r[1].max(f64::from(v));
            }
        }
        if r[0] > r[1] {
            [f64::NAN; 2]
        } else {
            r
        }
    }
}

/// [`RenderError::MissingField`] for `name`, listing the point and cell fields there are.
pub(crate) fn missing_field((point, cell): (&FieldSet, &FieldSet), name: &str) -> RenderError {
    RenderError::MissingField {
        name: name.to_string(),
        available: format!(
            "point fields: {}; cell fields: {}",
            describe(point),
            describe(cell)
        ),
    }
}

fn describe(set: &FieldSet) -> String {
    if set.is_empty() {
        return "none".into();
    }
    set.iter()
        .map(|f| match f.components() {
            1 => f.name().to_string(),
            3 => format!("{} (vector)", f.name()),
            c => format!("{} ({c} components)", f.name()),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The scalar values of a field: borrowed for scalars, norms of the tuples otherwise.
fn values_of<'m>(f: &'m Field, kind: &str) -> Result<Cow<'m, [f32]>, RenderError> {
    let vals: Cow<'m, [f32]> = if f.is_scalar() {
        Cow::Borrowed(f.values())
    } else {
        Cow::Owned(
            f.values()
                .chunks_exact(f.components())
                .map(|t| {
                    let s: f64 = t.iter().map(|&v| f64::from(v) * f64::from(v)).sum();
                    s.sqrt() as f32
                })
                .collect(),
        )
    };
    if let Some(i) = vals.iter().position(|v| !v.is_finite()) {
        return Err(RenderError::BadMapping(format!(
            "{kind} field {:?} has a {} value at {kind} {i}{}",
            f.name(),
            if vals[i].is_nan() {
                "NaN"
            } else {
                "non-finite"
            },
            if f.is_scalar() {
                ""
            } else {
                " (norm of its tuple)"
            }
        )));
    }
    Ok(vals)
}

/// Looks a field up ([`find_field`]: point fields first, then cell fields, then
/// `point:`/`cell:` prefixes) and reads it as a scalar.
fn lookup<'m>(mesh: (&'m FieldSet, &'m FieldSet), name: &str) -> Result<Scalar<'m>, RenderError> {
    match find_field(mesh, name) {
        Some((f, Association::Point)) => Ok(Scalar::Point(values_of(f, "point")?)),
        Some((f, Association::Cell)) => Ok(Scalar::Cell(values_of(f, "cell")?)),
        None => Err(missing_field(mesh, name)),
    }
}

/// A data range with a collapsed one widened upward (module docs).
fn widen([a, b]: [f64; 2]) -> [f64; 2] {
    if b > a {
        [a, b]
    } else {
        [a, a + a.abs().max(1.0) * (-20f64).exp2()]
    }
}

/// The transfer function `pwl` fitted to data of range `data` (module docs).
fn fit<const N: usize>(
    pwl: &Pwl<N>,
    data: [f64; 2],
    rescale: Rescale,
    log_scale: bool,
) -> Result<Pwl<N>, RenderError> {
    let xs = pwl.xs();
    let (u0, u1) = (xs[0], xs[xs.len() - 1]);
    if xs.len() < 2 || data.iter().any(|d| !d.is_finite()) && rescale == Rescale::ToDataRange {
        return Ok(pwl.clone());
    }
    match (rescale, log_scale) {
        (Rescale::Fixed, false) => Ok(pwl.clone()),
        (Rescale::ToDataRange, false) => pwl.rescaled([u0, u1], widen(data)),
        (Rescale::ToDataRange, true) => {
            if data[0] <= 0.0 {
                log::warn!(
                    "log scale needs a positive data range, not [{}, {}]: mapping linearly",
                    data[0],
                    data[1]
                );
                return pwl.rescaled([u0, u1], widen(data));
            }
            let [d0, d1] = widen(data);
            let (l0, l1) = (d0.log10(), d1.log10());
            let placed: Vec<f64> = xs
                .iter()
                .map(|&u| 10f64.powf(l0 + (u - u0) / (u1 - u0) * (l1 - l0)))
                .collect();
            log_linear(&placed, pwl.ys())
        }
        (Rescale::Fixed, true) => {
            if u0 <= 0.0 {
                log::warn!("log scale needs positive control points, not {u0}: mapping linearly");
                return Ok(pwl.clone());
            }
            log_linear(xs, pwl.ys())
        }
    }
}

/// A piecewise-linear function following, within [`colorspace::STAGE_TOLERANCE`], the function that is linear in log10 of the scalar
/// between the points `(xs, ys)` (`xs` positive and increasing).
fn log_linear<const N: usize>(xs: &[f64], ys: &[[f64; N]]) -> Result<Pwl<N>, RenderError> {
    let mut pts = Vec::with_capacity(xs.len() * 8);
    let mut capped = false;
    for k in 0..xs.len() - 1 {
        let (a, b, ya, yb) = (xs[k], xs[k + 1], ys[k], ys[k + 1]);
        pts.push((a, ya));
        if b <= a {
            continue;
        }
        let (la, lb) = (a.ln(), b.ln());
        let f = |x: f64| {
            let w = ((x.ln() - la) / (lb - la)).clamp(0.0, 1.0);
            std::array::from_fn(|c| ya[c] + w * (yb[c] - ya[c]))
        };
        // First split geometrically into pieces of ratio ≤ 2, where the logarithm is
        // smooth enough for the bisection's checks; at most 2100 (the f64 range is 2^2100).
        let n = (b / a).log2().ceil().clamp(1.0, 2100.0) as u32;
        let ratio = (b / a).powf(1.0 / f64::from(n));
        let mut lo = (a, ya);
        for j in 1..=n {
            let hi = if j == n {
                (b, yb)
            } else {
                let x = a * ratio.powi(j as i32);
                (x, f(x))
            };
            if hi.0 <= lo.0 {
                continue;
            }
            capped |= colorspace::refine(lo, hi, &f, colorspace::STAGE_TOLERANCE, &mut pts);
            if j < n {
                pts.push(hi);
            }
            lo = hi;
        }
    }
    pts.push((xs[xs.len() - 1], ys[ys.len() - 1]));
    if capped {
        log::warn!("a log-scale transfer function needed more than 2^14 pieces in an interval");
    }
    // Placement by powf may round two neighbours together: drop the later one.
    pts.dedup_by(|b, a| b.0 <= a.0);
    let (xs, ys) = pts.into_iter().unzip();
    Pwl::new(xs, ys)
}

#[cfg(test)]
mod tests;
