//! The density-emitter model (Sabella, *A rendering algorithm for visualizing 3D scalar
//! fields*, SIGGRAPH 1988; Max, *Optical models for direct volume rendering*, IEEE TVCG 1(2),
//! 1995) and every segment integral.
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
//! | one material, linear ρ | `E = C·D·ρ̄·φ1(τDρ̄)` = (C/τ)(1 − T), ρ̄ = (ρ_f+ρ_b)/2 | [`one_material`] |
//! | Ψ (Williams–Max–Stein 1998) | `Ψ = ∫₀¹ e^{−(au+bu²)} du`, a = Dκ_f, b = D(κ_b−κ_f)/2 | [`psi()`] |
//! | linear L and κ (ibid.) | `E = L_f(1−Ψ) + L_b(Ψ−ζ)`, `T = ζ = e^{−(a+b)}` | [`linear`] |
//! | piecewise-linear TFs | split at every crossed control point, [`linear`] per piece | [`SegmentIntegrator`] |
//! | Ψ table (Moreland–Angel 2004) | Ψ bilinear over γ = τ/(1+τ), colour exact | [`PsiTable`] |
//! | pre-integrated (Röttger–Kraus–Ertl 2000) | 3D table over (s_f, s_b, optical depth) | [`PreIntegratedTable`] |
//! | Moreland (2004) | polynomial fit, no erf | [`moreland()`] |
//!
//! **Branches of Ψ**: b = 0 exactly → φ1(a); |b| ≤ 1e-3·max(1, a) → the series
//! in b with exact moments (the closed forms cancel there when a and |b| are small); b > 0 →
//! erfcx form; b < 0 → Dawson form (each stable where used; the series diverges for large |b|).
//! For optically thin pieces the weights 1 − Ψ and Ψ − ζ come from the series directly, so
//! that they keep full relative precision down to 10⁻¹² optical depth. Details and the
//! reasons in [`psi`](mod@psi).
//!
//! **Errors measured** (the tests assert each bound):
//! - f64 paths ([`phi1`], [`constant`], [`one_material`], [`psi()`], [`linear`]) against 40-digit
//!   mpmath values (`fixtures/render/optics_reference.txt`, made by
//!   `scripts/optics_reference.py`; optical depths 1e-12 … 1e4, the (a, b) sweep
//!   a ∈ [1e-6, 100], b ∈ ±[1e-14, 100] and b = 0, and the stress points (1, 1e-12),
//!   (30, 1), (3, 50), (5, −2), (1e-6, 1e-14), where the naive forms overflow, cancel or
//!   diverge): relative error
//!   ≤ 1e-12 asserted. Worst seen: Ψ 2.1e-14 (at a = 1e-12, b = 1.1e-3, just above the
//!   series threshold, where the erfcx bracket cancels), 1 − Ψ 6.9e-15, Ψ − ζ 4.2e-15,
//!   [`linear`]'s E and T 1.4e-14, φ1 / [`one_material`] / [`constant`] 4.1e-14 (the
//!   conditioning of e^{−x} at x = 100 for a rounded x).
//! - Piecewise integration against composite 20-point Gauss–Legendre quadrature of the true
//!   integral (kinked TFs, reversed scalars, s_f = s_b, breakpoints at an end): ≤ 1e-11.
//! - f32 paths ([`one_material_f32`], [`linear_f32`]): computed in f64, rounded once
//!   (Ψ, erfcx and expm1 always in f64; the per-pixel accumulators may be f32): ≤ 1e-5
//!   asserted, 5.8e-8 seen.
//! - Approximations against [`Integration::Exact`]: see [`Integration`].
//!
//! **Speed**: the cost of each case per [`SegmentIntegrator::segment`] call, and the
//! conditions of the measurement, are in the crate's `benches/README.md` (`benches/optics.rs`).
//! The exact path costs one Ψ per piece: two erfcx (or Dawson) evaluations, one when the
//! back term is below 1e-17 of the front one; on thin pieces the b-series instead (no
//! special function). The walk allocates nothing and does two binary searches per TF.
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
/// the exact one-material formula (it is exact and cheaper than any approximation).
///
/// Errors against [`Integration::Exact`] over the sweep of the `approximations_against_exact`
/// test, which asserts these bounds: a TF with 6 opacity points (κ up to 6 per unit length)
/// and 5 colour points (luminance ≤ 1) on [0, 1], front and back scalars on a 21 × 21 grid,
/// 11 lengths log-spaced from 1e-3 to 1 (optical depth ≤ 6) or to 100 (≤ 600). ΔE is the
/// absolute error of the emitted radiance per channel and Δα that of α = 1 − T, over all 4851
/// segments; "rel" is the relative error over the segments with exact α ≥ 0.01.
///
/// | integration | lengths | ΔE max / RMS | Δα max / RMS | rel E max / RMS | rel α max | memory |
/// |---|---|---|---|---|---|---|
/// | psi-table | ≤ 1 | 7.6e-7 / 1.2e-7 | 2e-16 / 3e-17 | 8.6e-5 / 7.1e-6 | 1e-14 | 1 MiB |
/// | psi-table | ≤ 100 | 1.3e-3 / 1.7e-5 | 2e-16 / 2e-17 | 3.8e-3 / 4.7e-5 | 3e-15 | |
/// | preintegrated | ≤ 1 | 7.7e-3 / 1.8e-4 | 1e-15 / 1e-16 | 2.6e-2 / 1.3e-3 | 2e-14 | 3 MiB |
/// | preintegrated | ≤ 100 | 0.14 / 1.1e-2 | 1e-15 / 8e-17 | 8.2 / 0.11 | 2e-14 | |
/// | moreland | ≤ 1 | 0.22 / 2.6e-2 | 0.28 / 3.0e-2 | 1.0 / 0.21 | 0.55 | 0 |
/// | moreland | ≤ 100 | 0.22 / 3.2e-2 | 0.28 / 2.4e-2 | 1.0 / 0.18 | 0.55 | |
///
/// Reading: the Ψ table's transmittance is exact (ζ is computed) and its colour error is the
/// bilinear interpolation of Ψ, largest in the last γ cell (τ from 510 to ∞, where Ψ ~ τ^{−1/2}).
/// The pre-integrated table's transmittance is exact too (K̄ from the running integral); its
/// colour C̄ is interpolated between scalar nodes 1/127 of the range apart, which is poor for
/// long, opaque segments whose colour is that of the first absorbing point, when that point
/// moves across a TF kink between nodes (rel E up to 8 at length 100, on a channel the exact
/// result has nearly dark). Moreland's fit gives all the colour to the front
/// luminance when the opacity is constant (C = C_f·α) and its α is poor for per-unit
/// opacities near 1 (here up to 1 − e^{−4}). On a CPU it is not even faster than the exact
/// path (six exp/log calls per piece against one Ψ); it is kept as the GPU-era baseline.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Integration {
    /// `exact`: split at every TF control point, [`linear`] per piece (erfcx / Dawson /
    /// series).
    Exact,
    /// `psi-table`: as `exact`, with Ψ from the 512² Moreland–Angel table (bilinear in
    /// γ = τ/(1+τ)) and the colour exact through [`linear`].
    PsiTable,
    /// `preintegrated`: the colour from one lookup in a 3D table over (front scalar, back
    /// scalar, optical depth) built for the TF, the transmittance exact from the running
    /// integral of κ; needs colour and opacity from the same scalar.
    PreIntegrated,
    /// `moreland`: as `exact`, with Moreland's erf-free approximation per piece
    /// ([`moreland()`]).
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

/// The optics at a vertex ([`SegmentIntegrator::vertex_optics`]).
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct VertexOptics {
    /// Extinction per unit length.
    pub kappa: f64,
    /// Luminance (RGB).
    pub lum: [f64; 3],
    /// The pair of transfer-function intervals the vertex's scalars lie in.
    pub piece: u32,
}

/// What [`SegmentIntegrator`] evaluates.
#[derive(Clone, Debug)]
enum Model {
    Constant {
        glow: [f64; 3],
        absorb: f64,
        /// glow/absorb when absorb > 0 (the division-free path), else `None`.
        lum: Option<[f64; 3]>,
    },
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
                    lum: (*absorb > 0.0).then(|| glow.map(|g| g / absorb)),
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
            Model::Constant {
                lum: Some(lum),
                absorb,
                ..
            } => homogeneous::one_material_luminous(*lum, *absorb, so[0], so[1], len),
            Model::Constant { glow, absorb, .. } => one_material(*glow, *absorb, so[0], so[1], len),
            Model::Exact(t) => t.integrate(so, sc, len, linear),
            Model::Psi(t, table) => t.integrate(so, sc, len, |lf, lb, kf, kb, d| {
                table.linear(lf, lb, kf, kb, d)
            }),
            Model::Pre(_, table) => table.segment(so, len),
            Model::Moreland(t, unit) => t.integrate(so, sc, len, |lf, lb, kf, kb, d| {
                moreland(lf, lb, kf, kb, d, *unit)
            }),
        }
    }

    /// The optics at one vertex, for renderers that interpolate optics instead of scalars
    /// inside a cell: extinction κ, luminance L and `piece`, which names the intervals of the
    /// opacity and colour functions that hold the vertex's scalars. Where all vertices of a
    /// cell share a piece, κ and L are linear over the cell (the functions are linear on
    /// each interval), so their barycentric blends are exact and [`Self::linear_piece`]
    /// integrates a segment with no function evaluation at all. `None` for models without
    /// that path (`Constant`, which is cheaper still, and `PreIntegrated`).
    #[inline]
    #[must_use]
    pub fn vertex_optics(&self, so: f64, sc: f64) -> Option<VertexOptics> {
        let t = match &self.model {
            Model::Exact(t) | Model::Psi(t, _) | Model::Moreland(t, _) => t,
            Model::Constant { .. } | Model::Pre(..) => return None,
        };
        let jo = t.kappa.xs.partition_point(|&x| x <= so);
        let jc = t.color.xs.partition_point(|&x| x <= sc);
        Some(VertexOptics {
            kappa: t.kappa.value_in(jo, so)[0],
            lum: t.color.value_in(jc, sc),
            piece: (jo * (t.color.xs.len() + 1) + jc) as u32,
        })
    }

    /// Whether [`Self::vertex_optics`] gives values.
    #[must_use]
    pub fn has_vertex_optics(&self) -> bool {
        matches!(
            self.model,
            Model::Exact(_) | Model::Psi(..) | Model::Moreland(..)
        )
    }

    /// The integral of one piece along which κ and L are linear, from (`l_f`, `kappa_f`) at
    /// the front to (`l_b`, `kappa_b`) at the back, with this integrator's rule (exact,
    /// Ψ table or Moreland's approximation; [`linear`] for the others).
    #[inline]
    #[must_use]
    pub fn linear_piece(
        &self,
        l_f: [f64; 3],
        l_b: [f64; 3],
        kappa_f: f64,
        kappa_b: f64,
        len: f64,
    ) -> Segment {
        match &self.model {
            Model::Psi(_, table) => table.linear(l_f, l_b, kappa_f, kappa_b, len),
            Model::Moreland(_, unit) => moreland(l_f, l_b, kappa_f, kappa_b, len, *unit),
            _ => linear(l_f, l_b, kappa_f, kappa_b, len),
        }
    }

    /// Glow per unit length (RGB) and extinction at one point (for even sampling).
    #[inline]
    #[must_use]
    pub fn point(&self, so: f64, sc: f64) -> ([f64; 3], f64) {
        match &self.model {
            Model::Constant { glow, absorb, .. } => {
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
            Model::Constant { glow, absorb, .. } => {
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

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // channels index several arrays at once
mod tests {
    use super::testutil::rel;
    use super::*;

    fn transfer(absorb: f64) -> Material {
        let (color, opacity) = testutil::kinked();
        Material::Transfer {
            color,
            opacity,
            absorb,
        }
    }

    /// Max and RMS of a list of errors.
    fn stats(v: &[f64]) -> (f64, f64) {
        let max = v.iter().fold(0.0_f64, |m, &x| m.max(x));
        let rms = (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
        (max, rms)
    }

    /// Errors of one integrator against `exact` over the sweep: s_f, s_b on a 21 × 21 grid over
    /// [0, 1] (the TF's range), 11 lengths log-spaced from 1e-3 to `max_len` (4851 segments).
    /// Returns (max, RMS) of: the absolute error of E (luminances ≤ 1) and of α = 1 − T over
    /// every segment, and the relative error of E (per channel) and of α over the segments
    /// with exact α ≥ 0.01.
    fn sweep(
        approx: &SegmentIntegrator,
        exact: &SegmentIntegrator,
        max_len: f64,
    ) -> [(f64, f64); 4] {
        let (mut ea, mut aa, mut er, mut ar) = (vec![], vec![], vec![], vec![]);
        for i in 0..=20 {
            for j in 0..=20 {
                for k in 0..=10 {
                    let s = [i as f64 / 20.0, j as f64 / 20.0];
                    let len = 1e-3 * (max_len / 1e-3).powf(k as f64 / 10.0);
                    let x = exact.segment(s, s, len);
                    let y = approx.segment(s, s, len);
                    let alpha = 1.0 - x.transmittance;
                    aa.push((y.transmittance - x.transmittance).abs());
                    for c in 0..3 {
                        ea.push((y.emitted[c] - x.emitted[c]).abs());
                        if alpha >= 0.01 && x.emitted[c] > 0.0 {
                            er.push(rel(y.emitted[c], x.emitted[c]));
                        }
                    }
                    if alpha >= 0.01 {
                        ar.push(rel(1.0 - y.transmittance, alpha));
                    }
                }
            }
        }
        [stats(&ea), stats(&aa), stats(&er), stats(&ar)]
    }

    /// The sweep of [`sweep`] with the TF of [`transfer`] (absorb 1.5: κ ≤ 6 per unit length),
    /// lengths to 1 (optical depth ≤ 6: cells) and to 100 (≤ 600: long segments). The bounds
    /// asserted are those stated in the docs of [`Integration`].
    #[test]
    fn approximations_against_exact() {
        let m = transfer(1.5);
        let exact = SegmentIntegrator::new(&m, Integration::Exact, true, [0.0, 1.0], 1.0)
            .expect("exact integrator");
        for (integration, bounds) in [
            (
                Integration::PsiTable,
                [[1e-6, 1e-15, 1e-4, 1e-13], [2e-3, 1e-15, 5e-3, 1e-13]],
            ),
            (
                Integration::PreIntegrated,
                [[1e-2, 1e-14, 3e-2, 1e-13], [0.2, 1e-14, 10.0, 1e-13]],
            ),
            (
                Integration::Moreland,
                [[0.25, 0.3, 1.01, 0.6], [0.25, 0.3, 1.01, 0.6]],
            ),
        ] {
            let approx = SegmentIntegrator::new(&m, integration, true, [0.0, 1.0], 1.0)
                .expect("approximate integrator");
            for (r, max_len) in [1.0, 100.0].into_iter().enumerate() {
                let e = sweep(&approx, &exact, max_len);
                eprintln!(
                    "{integration} (len ≤ {max_len}): |ΔE| max {:.2e} rms {:.2e}; |Δα| max {:.2e} \
                     rms {:.2e}; rel E max {:.2e} rms {:.2e}; rel α max {:.2e} rms {:.2e}; \
                     {} bytes",
                    e[0].0,
                    e[0].1,
                    e[1].0,
                    e[1].1,
                    e[2].0,
                    e[2].1,
                    e[3].0,
                    e[3].1,
                    approx.heap_bytes()
                );
                for q in 0..4 {
                    assert!(
                        e[q].0 <= bounds[r][q],
                        "{integration} len ≤ {max_len}: measure {q}: {:?}",
                        e[q]
                    );
                }
            }
        }
    }

    #[test]
    fn integration_names_round_trip() {
        for i in Integration::ALL {
            assert_eq!(
                i.to_string()
                    .parse::<Integration>()
                    .expect("own name parses"),
                i
            );
        }
        assert!("Exact".parse::<Integration>().is_err());
        assert!("".parse::<Integration>().is_err());
    }

    #[test]
    fn integrator_is_sync_and_send() {
        fn check<T: Sync + Send>() {}
        check::<SegmentIntegrator>();
    }

    #[test]
    fn constant_material_wiring() {
        let m = Material::Constant {
            glow: [1.0, 2.0, 0.5],
            absorb: 0.7,
        };
        for i in Integration::ALL {
            let s = SegmentIntegrator::new(&m, i, false, [f64::NAN; 2], f64::NAN)
                .expect("constant accepts any integration");
            assert_eq!(s.integration(), i);
            for (rho, len) in [([0.5, 1.5], 2.0), ([1e-9, 0.0], 1e-6), ([3.0, 40.0], 9.0)] {
                let x = s.segment(rho, [9.0, 9.0], len);
                let y = one_material([1.0, 2.0, 0.5], 0.7, rho[0], rho[1], len);
                for c in 0..3 {
                    assert!(rel(x.emitted[c], y.emitted[c]) < 1e-14);
                }
                assert!(rel(x.transmittance, y.transmittance) < 1e-14);
            }
            assert_eq!(s.point(2.0, 0.0), ([2.0, 4.0, 1.0], 1.4));
            assert_eq!(s.point(-1.0, 0.0), ([0.0; 3], 0.0));
            assert!(s.is_empty_over(-3.0, 0.0));
            assert!(!s.is_empty_over(-3.0, 0.1));
            assert_eq!(s.heap_bytes(), 0);
        }
        let dark = Material::Constant {
            glow: [0.0; 3],
            absorb: 0.0,
        };
        let s = SegmentIntegrator::new(&dark, Integration::Exact, true, [0.0, 1.0], 1.0)
            .expect("valid");
        assert!(s.is_empty_over(0.0, 10.0));
        for bad in [
            Material::Constant {
                glow: [f64::NAN, 0.0, 0.0],
                absorb: 1.0,
            },
            Material::Constant {
                glow: [1.0; 3],
                absorb: -1.0,
            },
            Material::Constant {
                glow: [1.0; 3],
                absorb: f64::INFINITY,
            },
        ] {
            assert!(matches!(
                SegmentIntegrator::new(&bad, Integration::Exact, true, [0.0, 1.0], 1.0),
                Err(RenderError::BadMapping(_))
            ));
        }
    }

    #[test]
    fn transfer_wiring_and_errors() {
        let m = transfer(1.5);
        let exact = SegmentIntegrator::new(&m, Integration::Exact, false, [0.0, 1.0], 1.0)
            .expect("exact works with two fields");
        let (c, o) = match &m {
            Material::Transfer { color, opacity, .. } => (color.clone(), opacity.clone()),
            Material::Constant { .. } => unreachable!("transfer() makes a Transfer"),
        };
        let (e, t) = testutil::brute_force(&c, &o, 1.5, [0.9, 0.05], [0.2, 0.8], 0.8, 20, 64);
        let s = exact.segment([0.9, 0.05], [0.2, 0.8], 0.8);
        for ch in 0..3 {
            assert!(rel(s.emitted[ch], e[ch]) < 1e-11);
        }
        assert!(rel(s.transmittance, t) < 1e-12);
        let (g, k) = exact.point(0.3, 0.2);
        assert_eq!((g, k), ([0.9 * 3.0, 0.3 * 3.0, 0.2 * 3.0], 3.0));
        assert!(exact.is_empty_over(0.0, 0.1) && !exact.is_empty_over(0.0, 0.2));
        assert!(matches!(
            SegmentIntegrator::new(&m, Integration::PreIntegrated, false, [0.0, 1.0], 1.0),
            Err(RenderError::BadOptions(_))
        ));
        for range in [[1.0, 0.0], [0.0, f64::NAN], [f64::NEG_INFINITY, 0.0]] {
            assert!(matches!(
                SegmentIntegrator::new(&m, Integration::PreIntegrated, true, range, 1.0),
                Err(RenderError::BadOptions(_))
            ));
        }
        // A one-value range is widened, not refused.
        let flat = SegmentIntegrator::new(&m, Integration::PreIntegrated, true, [0.5, 0.5], 1.0)
            .expect("degenerate range");
        assert!(flat.segment([0.5, 0.5], [0.5, 0.5], 1.0).transmittance < 1.0);
        for i in Integration::ALL {
            let s = SegmentIntegrator::new(&m, i, true, [0.0, 1.0], 1.0).expect("valid");
            assert!(s.heap_bytes() <= 4 << 20, "{i}: {} bytes", s.heap_bytes());
            for (so, len) in [
                ([f64::NAN, 0.5], 1.0),
                ([0.2, 0.7], f64::NAN),
                ([0.2, 0.7], -1.0),
            ] {
                let r = s.segment(so, so, len);
                assert!(r.transmittance.is_finite() && r.emitted.iter().all(|v| v.is_finite()));
            }
            assert_eq!(s.segment([0.2, 0.7], [0.2, 0.7], 0.0), Segment::EMPTY);
        }
        let bad = Material::Transfer {
            color: c,
            opacity: o,
            absorb: f64::NAN,
        };
        assert!(SegmentIntegrator::new(&bad, Integration::Exact, true, [0.0, 1.0], 1.0).is_err());
    }

    /// At table nodes (scalars and optical depth) the pre-integrated table reproduces the
    /// exact integral up to its f32 storage: this pins the axes' orientation (front / back).
    #[test]
    fn preintegrated_is_exact_at_nodes() {
        let m = transfer(1.5);
        let Material::Transfer {
            color,
            opacity,
            absorb,
        } = &m
        else {
            unreachable!("transfer() makes a Transfer")
        };
        let tf = TransferTables::new(color, opacity, *absorb);
        let table = PreIntegratedTable::new(&tf, [0.0, 1.0], 11, 5).expect("valid range");
        for (i, j) in [(2, 8), (8, 2), (3, 3), (0, 10), (7, 4)] {
            let s = [i as f64 / 10.0, j as f64 / 10.0];
            let (k, _) = tf.mean_kappa_and_glow(s, s);
            for m in 1..4 {
                let t = m as f64 / 4.0;
                let len = t / (1.0 - t) / k;
                let x = tf.integrate(s, s, len, linear);
                let y = table.segment(s, len);
                assert!(
                    rel(y.transmittance, x.transmittance) < 1e-6,
                    "T at {s:?}, {len}"
                );
                for c in 0..3 {
                    assert!(
                        (y.emitted[c] - x.emitted[c]).abs() < 1e-6,
                        "E at {s:?}, {len}: {:?} vs {:?}",
                        y.emitted,
                        x.emitted
                    );
                }
            }
        }
    }
}
