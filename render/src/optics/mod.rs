//! The density-emitter model and every segment integral (REFERENCES §1).
//!
//! A ray segment inside one cell runs from the front (nearer the eye) to the back over a
//! length D. Along it the material glows with g per unit length and absorbs with extinction
//! κ per unit length; the segment's result is the radiance it sends to the front end,
//! `E = ∫₀ᴰ g(s)·exp(−∫₀ˢκ) ds`, and its transmittance `T = exp(−∫₀ᴰκ)` ([`Segment`]).
//! Segments compose front to back with [`Segment::then`]: `E = E₁ + T₁E₂`, `T = T₁T₂`.
//!
//! | integral | formula | module |
//! |---|---|---|
//! | constant g, κ | `E = g·D·φ1(κD)`, `T = e^{−κD}`, φ1(x) = −expm1(−x)/x | [`constant`] |
//! | one material, linear ρ (§1.2) | `E = C·D·ρ̄·φ1(τDρ̄)` = (C/τ)(1 − T), ρ̄ = (ρ_f+ρ_b)/2 | [`one_material`] |
//! | Ψ (§1.3) | `Ψ = ∫₀¹ e^{−(au+bu²)} du`, a = Dκ_f, b = D(κ_b−κ_f)/2 | [`psi`] |
//! | linear L and κ (§1.3) | `E = L_f(1−Ψ) + L_b(Ψ−ζ)`, `T = ζ = e^{−(a+b)}` | [`linear`] |
//! | piecewise-linear TFs (§1.4) | split at every crossed control point, [`linear`] per piece | [`SegmentIntegrator`] |
//! | Ψ table (§1.5) | Ψ bilinear over γ = τ/(1+τ), colour exact | [`PsiTable`] |
//! | pre-integrated (§1.5) | 3D table over (s_f, s_b, optical depth) | [`PreIntegratedTable`] |
//! | Moreland (§1.6) | polynomial fit, no erf | [`moreland()`] |
//!
//! **Branches of Ψ** (§1.3 point 3): b = 0 exactly → φ1(a); |b| ≤ 1e-3·max(1, a) → the series
//! in b with exact moments (the closed forms cancel there when a and |b| are small); b > 0 →
//! erfcx form; b < 0 → Dawson form (each stable where used; the series diverges for large |b|).
//! For optically thin pieces the weights 1 − Ψ and Ψ − ζ come from the series directly, so
//! that they keep full relative precision down to 10⁻¹² optical depth. Details and the
//! reasons in [`psi`](mod@psi).
//!
//! **Errors measured** (the tests assert each bound):
//! - f64 paths ([`phi1`], [`constant`], [`one_material`], [`psi`], [`linear`]) against 40-digit
//!   mpmath values (`fixtures/render/optics_reference.txt`, made by
//!   `scripts/optics_reference.py`; optical depths 1e-12 … 1e4, the (a, b) sweep of
//!   REFERENCES §11.2 case 4 and every row of the §1.3 pitfalls table): relative error
//!   ≤ 1e-12 asserted; the worst seen is MEASURED_F64.
//! - Piecewise integration against composite 20-point Gauss–Legendre quadrature of the true
//!   integral (kinked TFs, reversed scalars, s_f = s_b, breakpoints at an end): ≤ 1e-11.
//! - f32 paths ([`one_material_f32`], [`linear_f32`]): computed in f64, rounded once
//!   (REFERENCES §1.7: Ψ, erfcx and expm1 always in f64; the per-pixel accumulators may be
//!   f32): ≤ 1e-5 asserted, MEASURED_F32 seen.
//! - Approximations against [`Integration::Exact`]: see [`Integration`].
//!
//! **Speed** (ns per [`SegmentIntegrator::segment`] call, release, `benches/optics.rs`):
//! SPEED_TABLE
//!
//! **Bad inputs never panic.** Lengths that are NaN or ≤ 0 give [`Segment::EMPTY`]; negative or
//! NaN extinctions and densities are clamped to 0; NaN scalars evaluate a TF at its first
//! control point (as [`crate::tf::Pwl::eval`]); each function's docs say the rest.

mod homogeneous;
mod linear;
mod moreland;
mod piecewise;
pub mod psi;
mod tables;
#[cfg(test)]
mod testutil;

use std::fmt;
use std::str::FromStr;

pub use homogeneous::{constant, one_material, one_material_f32, phi1};
pub use linear::{linear, linear_f32};
pub use moreland::moreland;
pub use psi::{psi, PsiParts};
pub use tables::{PreIntegratedTable, PsiTable};

use crate::tf::Material;
use crate::RenderError;
use piecewise::TransferTables;

/// One segment's result: radiance emitted towards the front end (already attenuated inside
/// the segment) and the transmittance.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Segment {
    /// Radiance leaving the front end, RGB (premultiplied: already weighted by opacity).
    pub emitted: [f64; 3],
    /// exp(−optical depth) ∈ [0, 1].
    pub transmittance: f64,
}

impl Segment {
    /// Nothing: emitted 0, transmittance 1 (the identity of [`Segment::then`]).
    pub const EMPTY: Segment = Segment {
        emitted: [0.0; 3],
        transmittance: 1.0,
    };

    /// Front-to-back composition: `self` in front of `behind`.
    #[inline]
    #[must_use]
    pub fn then(self, behind: Segment) -> Segment {
        let t = self.transmittance;
        Segment {
            emitted: [
                self.emitted[0] + t * behind.emitted[0],
                self.emitted[1] + t * behind.emitted[1],
                self.emitted[2] + t * behind.emitted[2],
            ],
            transmittance: t * behind.transmittance,
        }
    }

    /// The segment rounded to f32: `(emitted, transmittance)`.
    #[inline]
    #[must_use]
    pub fn to_f32(self) -> ([f32; 3], f32) {
        (self.emitted.map(|v| v as f32), self.transmittance as f32)
    }
}

/// Which integral the renderer uses per segment. For [`Material::Constant`] every choice uses
/// the exact §1.2 formula (it is exact and cheaper than any approximation).
///
/// Errors against [`Integration::Exact`] (max / RMS over the sweeps in the tests):
/// APPROX_TABLE
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Integration {
    /// `exact`: split at every TF control point, §1.3 per piece (erfcx / Dawson / series).
    Exact,
    /// `psi-table`: as `exact`, with Ψ from the 512² Moreland–Angel table (bilinear in
    /// γ = τ/(1+τ)) and the colour exact through §1.3.
    PsiTable,
    /// `preintegrated`: one lookup in a 3D table over (front scalar, back scalar, optical
    /// depth) built for the TF; needs colour and opacity from the same scalar.
    PreIntegrated,
    /// `moreland`: as `exact`, with Moreland's erf-free approximation per piece (§1.6).
    Moreland,
}

impl Integration {
    /// Every choice, in the order of the docs.
    pub const ALL: [Integration; 4] = [
        Integration::Exact,
        Integration::PsiTable,
        Integration::PreIntegrated,
        Integration::Moreland,
    ];

    /// The name used on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Integration::Exact => "exact",
            Integration::PsiTable => "psi-table",
            Integration::PreIntegrated => "preintegrated",
            Integration::Moreland => "moreland",
        }
    }
}

impl fmt::Display for Integration {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Integration {
    type Err = RenderError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Integration::ALL
            .into_iter()
            .find(|i| i.name() == s)
            .ok_or_else(|| {
                RenderError::BadOptions(format!(
                    "unknown integration {s:?}; expected exact, psi-table, preintegrated or moreland"
                ))
            })
    }
}

/// What [`SegmentIntegrator`] evaluates.
#[derive(Clone, Debug)]
enum Model {
    Constant { glow: [f64; 3], absorb: f64 },
    Exact(TransferTables),
    Psi(TransferTables, PsiTable),
    Pre(TransferTables, PreIntegratedTable),
    Moreland(TransferTables, f64),
}

/// Built once per frame from a [`Material`] (tables built here); then called per segment from
/// many threads (it is `Sync`).
#[derive(Clone, Debug)]
pub struct SegmentIntegrator {
    integration: Integration,
    model: Model,
}

impl SegmentIntegrator {
    /// Prepares `material` for `integration`.
    ///
    /// `same_scalar`: colour and opacity come from the same field (needed by
    /// [`Integration::PreIntegrated`]). `scalar_range`: the [min, max] of the opacity scalar over
    /// the mesh (the pre-integrated table's scalar axes; scalars outside are clamped into it).
    /// `max_len`: the longest segment expected; no table needs it in this version (the
    /// pre-integrated length axis is the optical depth, which covers every length), so any
    /// value is accepted.
    ///
    /// # Errors
    /// [`RenderError::BadMapping`] when glow or `absorb` is not finite or `absorb` < 0;
    /// [`RenderError::BadOptions`] for `PreIntegrated` with `same_scalar == false` or a
    /// `scalar_range` that is reversed or not finite.
    pub fn new(
        material: &Material,
        integration: Integration,
        same_scalar: bool,
        scalar_range: [f64; 2],
        max_len: f64,
    ) -> Result<Self, RenderError> {
        let _ = max_len;
        let check_absorb = |absorb: f64| {
            if absorb.is_finite() && absorb >= 0.0 {
                Ok(())
            } else {
                Err(RenderError::BadMapping(format!(
                    "absorb must be finite and ≥ 0, got {absorb}"
                )))
            }
        };
        let model = match material {
            Material::Constant { glow, absorb } => {
                check_absorb(*absorb)?;
                if glow.iter().any(|g| !g.is_finite()) {
                    return Err(RenderError::BadMapping(format!(
                        "glow must be finite, got {glow:?}"
                    )));
                }
                Model::Constant {
                    glow: *glow,
                    absorb: *absorb,
                }
            }
            Material::Transfer {
                color,
                opacity,
                absorb,
            } => {
                check_absorb(*absorb)?;
                let tables = TransferTables::new(color, opacity, *absorb);
                match integration {
                    Integration::Exact => Model::Exact(tables),
                    Integration::PsiTable => {
                        Model::Psi(tables, PsiTable::new(PsiTable::DEFAULT_SIZE))
                    }
                    Integration::PreIntegrated => {
                        if !same_scalar {
                            return Err(RenderError::BadOptions(
                                "pre-integration needs colour and opacity from the same scalar; \
                                 use exact or psi-table"
                                    .into(),
                            ));
                        }
                        let table = PreIntegratedTable::new(
                            &tables,
                            scalar_range,
                            PreIntegratedTable::DEFAULT_SCALARS,
                            PreIntegratedTable::DEFAULT_DEPTHS,
                        )?;
                        Model::Pre(tables, table)
                    }
                    Integration::Moreland => {
                        let unit = if *absorb > 0.0 { 1.0 / absorb } else { 1.0 };
                        Model::Moreland(tables, unit)
                    }
                }
            }
        };
        Ok(Self { integration, model })
    }

    /// The segment integral. `so`: opacity scalar (the density for [`Material::Constant`]) at
    /// front and back; `sc`: colour scalar at front and back (ignored for `Constant`, and for
    /// `PreIntegrated`, where it equals `so`); `len` ≥ 0. No allocation.
    #[inline]
    #[must_use]
    pub fn segment(&self, so: [f64; 2], sc: [f64; 2], len: f64) -> Segment {
        match &self.model {
            Model::Constant { glow, absorb } => one_material(*glow, *absorb, so[0], so[1], len),
            Model::Exact(t) => t.integrate(so, sc, len, linear),
            Model::Psi(t, table) => {
                t.integrate(so, sc, len, |lf, lb, kf, kb, d| table.linear(lf, lb, kf, kb, d))
            }
            Model::Pre(_, table) => table.segment(so, len),
            Model::Moreland(t, unit) => {
                t.integrate(so, sc, len, |lf, lb, kf, kb, d| moreland(lf, lb, kf, kb, d, *unit))
            }
        }
    }

    /// Glow per unit length (RGB) and extinction at one point (for even sampling).
    #[inline]
    #[must_use]
    pub fn point(&self, so: f64, sc: f64) -> ([f64; 3], f64) {
        match &self.model {
            Model::Constant { glow, absorb } => {
                let rho = homogeneous::nonneg(so);
                (glow.map(|g| g * rho), absorb * rho)
            }
            Model::Exact(t) | Model::Psi(t, _) | Model::Pre(t, _) | Model::Moreland(t, _) => {
                t.point(so, sc)
            }
        }
    }

    /// True when the extinction and glow are identically zero for every opacity scalar in
    /// [lo, hi] (the renderer skips such cells' integrals). Bounds in either order; a NaN
    /// bound gives `false`. For `Constant`, densities ≤ 0 count as 0.
    #[must_use]
    pub fn is_empty_over(&self, lo: f64, hi: f64) -> bool {
        match &self.model {
            Model::Constant { glow, absorb } => {
                (*absorb == 0.0 && glow.iter().all(|&g| g == 0.0)) || (lo <= 0.0 && hi <= 0.0)
            }
            Model::Exact(t) | Model::Psi(t, _) | Model::Pre(t, _) | Model::Moreland(t, _) => {
                t.is_empty_over(lo, hi)
            }
        }
    }

    /// The integration chosen.
    #[must_use]
    pub fn integration(&self) -> Integration {
        self.integration
    }

    /// Bytes held on the heap (the TFs and tables).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        match &self.model {
            Model::Constant { .. } => 0,
            Model::Exact(t) | Model::Moreland(t, _) => t.heap_bytes(),
            Model::Psi(t, table) => t.heap_bytes() + table.heap_bytes(),
            Model::Pre(t, table) => t.heap_bytes() + table.heap_bytes(),
        }
    }
}
