//! Fill points: random points strictly inside a surface, kept away from it.
//!
//! # The rule
//! Candidate k (k = 0, 1, 2, …) is the point min + u ⊙ (max − min) of the surface's bounding
//! box, u = (u₀, u₁, u₂) the values 3k, 3k + 1, 3k + 2 of the SplitMix64 stream of the seed,
//! each as its top 53 bits / 2⁵³ ∈ [0, 1). It is **accepted** when
//! - its distance to the surface is **greater than** the clearance length
//!   c · min(h, |V|^⅓) ([`fill_clearance`]), h the surface's mean edge length
//!   ([`Surface::mean_edge_length`]), V its enclosed volume ([`Surface::signed_volume`]) and
//!   c [`DEFAULT_CLEARANCE`] = ¼ unless set ([`FillOptions`]), so that no fill point comes
//!   close enough to a surface triangle to make a sliver with it (|V|^⅓ caps the length on
//!   coarse surfaces, whose edges are as long as the solid is wide: a unit cube of 12
//!   triangles has h ≈ 1.14); and
//! - it is inside: |w| ≥ ½ ([`WindingNumber::is_inside`]).
//!
//! The first n accepted candidates, in candidate order, are the result. Candidates are
//! tested in parallel in fixed batches, so the result depends only on the surface, n, the
//! seed and the options, never on the thread count.
//!
//! Sampling stops with [`SurfaceError::FillFailed`] after `max_attempts` candidates
//! (default 64·n + 2²⁰), or as soon as, after at least 2¹⁶ of them, the acceptance rate so
//! far could not reach n within that budget (an open surface, or one too thin for the
//! clearance, has next to no inside).

use rayon::prelude::*;

use super::{Surface, SurfaceError, WindingNumber};
use crate::random::{unit_f64, SplitMix64};

/// The default clearance factor c: fill points stay farther than a quarter of the mean edge
/// length from the surface (see [`fill_clearance`]).
pub const DEFAULT_CLEARANCE: f64 = 0.25;

/// The most fill points one call makes (2³¹: with the surface points they must fit 32-bit
/// point ids).
pub const MAX_FILL_POINTS: usize = 1 << 31;

/// Candidates tested per parallel batch (fixed, so the result does not depend on threads).
const BATCH: u64 = 1 << 13;

/// Candidates tried before the acceptance rate is used to give up early.
const EARLY: u64 = 1 << 16;

/// Options of [`fill_points_with`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FillOptions {
    /// The factor c of the clearance length c · min(h, |V|^⅓) ([`fill_clearance`]; finite,
    /// ≥ 0). A point at exactly that distance from the surface is refused.
    pub clearance: f64,
    /// The most candidates to try; `None` for 64·n + 2²⁰.
    pub max_attempts: Option<u64>,
}

impl Default for FillOptions {
    fn default() -> Self {
        Self {
            clearance: DEFAULT_CLEARANCE,
            max_attempts: None,
        }
    }
}

/// `n` points strictly inside `surface`, by the rule in the module docs, with the default
/// options. `wn` must be the winding number of `surface`.
///
/// # Errors
/// [`SurfaceError::FillFailed`] when the surface encloses too little volume;
/// [`SurfaceError::Mismatch`] when `wn` was built from another surface.
pub fn fill_points(
    surface: &Surface,
    wn: &WindingNumber,
    n: usize,
    seed: u64,
) -> Result<Vec<[f64; 3]>, SurfaceError> {
    fill_points_with(surface, wn, n, seed, &FillOptions::default())
}

/// [`fill_points`] with options.
///
/// # Errors
/// As [`fill_points`], and [`SurfaceError::BadOption`] for a negative or non-finite
/// clearance or more than [`MAX_FILL_POINTS`] points.
pub fn fill_points_with(
    surface: &Surface,
    wn: &WindingNumber,
    n: usize,
    seed: u64,
    options: &FillOptions,
) -> Result<Vec<[f64; 3]>, SurfaceError> {
    if !(options.clearance.is_finite() && options.clearance >= 0.0) {
        return Err(SurfaceError::BadOption(format!(
            "the fill clearance must be finite and ≥ 0, not {}",
            options.clearance
        )));
    }
    if n > MAX_FILL_POINTS {
        return Err(SurfaceError::BadOption(format!(
            "{n} fill points asked for, at most {MAX_FILL_POINTS}"
        )));
    }
    if wn.num_triangles() != surface.triangles().len() {
        return Err(SurfaceError::Mismatch {
            built: wn.num_triangles(),
            given: surface.triangles().len(),
        });
    }
    let mut out = Vec::new();
    if n == 0 {
        return Ok(out);
    }
    let clearance = fill_clearance(surface, options.clearance);
    let budget = options
        .max_attempts
        .unwrap_or_else(|| (n as u64).saturating_mul(64).saturating_add(1 << 20));
    let b = surface.bounds();
    let (min, ext) = (b.min, [0, 1, 2].map(|a| b.max[a] - b.min[a]));
    let fail = |found: usize, attempts: u64| SurfaceError::FillFailed {
        wanted: n,
        found,
        attempts,
        clearance,
    };
    if ext.iter().any(|&e| !(e > 0.0 && e.is_finite())) {
        // A flat surface encloses nothing.
        return Err(fail(0, 0));
    }
    out.reserve(n.min(1 << 20));
    let mut attempts = 0u64;
    while out.len() < n {
        if attempts >= budget {
            return Err(fail(out.len(), attempts));
        }
        let batch = BATCH.min(budget - attempts);
        // `batch` ≤ 2¹³ fits a u32; candidate numbers stay u64.
        let found: Vec<Option<[f64; 3]>> = (0..batch as u32)
            .into_par_iter()
            .with_min_len(256)
            .map(|j| {
                let k = attempts + u64::from(j);
                let u = [0, 1, 2].map(|j| unit_f64(SplitMix64::value_at(seed, 3 * k + j)));
                let q = [0, 1, 2].map(|a| min[a] + u[a] * ext[a]);
                (!wn.within(q, clearance) && wn.is_inside(q)).then_some(q)
            })
            .collect();
        attempts += batch;
        out.extend(found.into_iter().flatten().take(n - out.len()));
        let short = (out.len() as u128) * u128::from(budget) < (n as u128) * u128::from(attempts);
        if out.len() < n && attempts >= EARLY && short {
            return Err(fail(out.len(), attempts));
        }
    }
    Ok(out)
}

/// The clearance length for factor `c`: c · min(h, |V|^⅓), h the mean edge length and V the
/// enclosed volume. Fill points are farther than this from the surface.
#[must_use]
pub fn fill_clearance(surface: &Surface, c: f64) -> f64 {
    c * surface
        .mean_edge_length()
        .min(surface.signed_volume().abs().cbrt())
}
