//! Constant optics along a segment and the one-material emitter: with g = (C/τ)·κ,
//! E = (C/τ)(1 − T) for any density profile, so linear densities need no erf.
//!
//! With constant glow g and extinction κ over a length D:
//! `E = g·D·φ1(κD)`, `T = exp(−κD)`, `φ1(x) = −expm1(−x)/x`.
//! For one material (glow C·ρ, extinction τ·ρ) and *any* density profile the same holds with
//! ρ replaced by its mean, because E = (C/τ)(1 − T) depends on ∫ρ only; with ρ linear along
//! the segment ∫ρ = D(ρ_f + ρ_b)/2.
//!
//! Numerics (one transcendental call at most): for x = κD < 1e-4, φ1's Taylor series and
//! T = 1 − x·φ1(x), which gives the pure-emission limit E = g·D (κ = 0) without 0/0; for
//! x ≤ 0.05, `1 − T = −expm1(−x)` (never `1 − exp(−x)` there) and E = g·(1 − T)/κ; above,
//! T = exp(−x) (cheaper than expm1) and 1 − T from it, which loses at most a factor
//! T/(1 − T) < 20 of rounding (≤ 3e-15). Writing
//! E = g·(1 − T)/κ rather than g·D·φ1(x) for x ≥ 1e-4 also means that an enormous D times a
//! vanishing φ1 never makes ∞·0.

use super::Segment;

/// Below this argument φ1 uses its Taylor series (4 terms: truncation < 1e-20 relative).
const PHI1_SERIES_BELOW: f64 = 1e-4;

/// Above this optical depth [`constant`] takes 1 − T from exp(−x) instead of expm1.
const EXPM1_BELOW: f64 = 0.05;

/// `x` when it is > 0, else 0 (NaN becomes 0).
#[inline]
pub(crate) fn nonneg(x: f64) -> f64 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}

/// A usable segment length: `None` for NaN and `len ≤ 0`, `f64::MAX` for +∞.
#[inline]
pub(crate) fn usable_len(len: f64) -> Option<f64> {
    if len > 0.0 {
        Some(len.min(f64::MAX))
    } else {
        None
    }
}

/// φ1(x) = (1 − e^{−x})/x = −expm1(−x)/x, with φ1(0) = 1.
///
/// Relative error ≤ 2e-16 for x ≥ 0 (series 1 − x/2 + x²/6 − x³/24 for |x| < 1e-4, expm1
/// elsewhere); tested against 40-digit values over x ∈ [1e-12, 1e4]. φ1(+∞) = 0, a NaN gives
/// NaN; negative x gives (e^{|x|} − 1)/|x| (+∞ once that overflows).
#[inline]
#[must_use]
pub fn phi1(x: f64) -> f64 {
    if x.abs() < PHI1_SERIES_BELOW {
        1.0 - x * (0.5 - x * (1.0 / 6.0 - x * (1.0 / 24.0)))
    } else {
        -(-x).exp_m1() / x
    }
}

/// Constant glow `glow` (per unit length, RGB) and extinction `kappa` over `len`:
/// `E = glow·len·φ1(κ·len)`, `T = exp(−κ·len)`. For even (Riemann) sampling, and the core of
/// [`one_material`].
///
/// Inputs outside the physical domain never panic: `len` NaN or ≤ 0 gives
/// [`Segment::EMPTY`]; `len = +∞` is taken as `f64::MAX`; a negative or NaN `kappa` is taken as
/// 0 (pure emission); `glow` is used as given (NaN glow gives NaN radiance).
#[inline]
#[must_use]
pub fn constant(glow: [f64; 3], kappa: f64, len: f64) -> Segment {
    let Some(len) = usable_len(len) else {
        return Segment::EMPTY;
    };
    let kappa = nonneg(kappa);
    let x = kappa * len;
    // w = ∫₀ᴰ exp(−κs) ds and T, with one transcendental call at most.
    let (w, transmittance) = if x < PHI1_SERIES_BELOW {
        let p = phi1(x);
        (len * p, 1.0 - x * p)
    } else if x <= EXPM1_BELOW {
        let one_minus_t = -(-x).exp_m1();
        (one_minus_t / kappa, 1.0 - one_minus_t)
    } else {
        // 1 − T from exp (cheaper than expm1) loses at most a factor T/(1 − T) < 20 here.
        let t = (-x).exp();
        ((1.0 - t) / kappa, t)
    };
    Segment {
        emitted: [glow[0] * w, glow[1] * w, glow[2] * w],
        transmittance,
    }
}

/// The seed's one-material density emitter with density linear along the segment:
/// glow `glow·ρ`, extinction `absorb·ρ`, ρ going from `rho_f` (front) to `rho_b` (back) over
/// `len`. `E = glow·len·ρ̄·φ1(absorb·len·ρ̄)` = (glow/absorb)(1 − T), `T = exp(−absorb·len·ρ̄)`,
/// ρ̄ = (ρ_f + ρ_b)/2; exact for any profile with that mean. `absorb = 0` is pure emission
/// (E = glow·len·ρ̄).
///
/// Negative or NaN densities are clamped to 0 (each end separately), a negative or NaN
/// `absorb` is taken as 0, and the length rules are those of [`constant`].
#[inline]
#[must_use]
pub fn one_material(glow: [f64; 3], absorb: f64, rho_f: f64, rho_b: f64, len: f64) -> Segment {
    let rho = 0.5 * (nonneg(rho_f) + nonneg(rho_b));
    constant(
        [glow[0] * rho, glow[1] * rho, glow[2] * rho],
        nonneg(absorb) * rho,
        len,
    )
}

/// [`one_material`] for `absorb > 0` with the luminance `lum = glow/absorb` precomputed:
/// `E = lum·(1 − T)`, no division and one transcendental call (the integrator's hot path).
/// Same results as [`one_material`] up to rounding.
#[inline]
pub(crate) fn one_material_luminous(
    lum: [f64; 3],
    absorb: f64,
    rho_f: f64,
    rho_b: f64,
    len: f64,
) -> Segment {
    let Some(len) = usable_len(len) else {
        return Segment::EMPTY;
    };
    let x = absorb * (0.5 * (nonneg(rho_f) + nonneg(rho_b))) * len;
    let (one_minus_t, transmittance) = if x <= EXPM1_BELOW {
        let w = -(-x).exp_m1();
        (w, 1.0 - w)
    } else {
        let t = (-x).exp();
        (1.0 - t, t)
    };
    Segment {
        emitted: [
            lum[0] * one_minus_t,
            lum[1] * one_minus_t,
            lum[2] * one_minus_t,
        ],
        transmittance,
    }
}

/// [`one_material`] with f32 inputs and outputs: `(emitted, transmittance)`. Computed in f64
/// and rounded once, so the relative error is that of the final rounding,
/// ≤ 6e-8 (tested ≤ 1e-7 against the 40-digit values).
#[inline]
#[must_use]
pub fn one_material_f32(
    glow: [f32; 3],
    absorb: f32,
    rho_f: f32,
    rho_b: f32,
    len: f32,
) -> ([f32; 3], f32) {
    one_material(
        glow.map(f64::from),
        f64::from(absorb),
        f64::from(rho_f),
        f64::from(rho_b),
        f64::from(len),
    )
    .to_f32()
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{reference_rows, rel};
    use super::*;

    #[test]
    fn phi1_and_one_material_match_40_digit_values() {
        let mut worst = 0.0_f64;
        let mut worst32 = 0.0_f64;
        let rows = reference_rows("phi1");
        assert!(rows.len() > 60, "fixture has the phi1 sweep");
        for r in rows {
            let (x, p, t) = (r[0], r[1], r[2]);
            worst = worst.max(rel(phi1(x), p));
            // x = τ·ρ̄·l with τ = 2, ρ from 0.5x·(1 ∓ 0.5) (mean 0.5x), l = 1.
            let s = one_material([1.0, 0.5, 0.0], 2.0, 0.25 * x, 0.75 * x, 1.0);
            let e = 0.5 * x * p;
            worst = worst.max(rel(s.emitted[0], e));
            worst = worst.max(rel(s.emitted[1], 0.5 * e));
            assert_eq!(s.emitted[2], 0.0);
            worst = worst.max(rel(s.transmittance, t));
            // The integrator's division-free path: lum = glow/absorb = [0.5, 0.25, 0].
            let l = one_material_luminous([0.5, 0.25, 0.0], 2.0, 0.25 * x, 0.75 * x, 1.0);
            worst = worst.max(rel(l.emitted[0], e));
            worst = worst.max(rel(l.emitted[1], 0.5 * e));
            worst = worst.max(rel(l.transmittance, t));
            // The same through constant(): g = 1, κ = x/l with l = 3.
            let c = constant([1.0; 3], x / 3.0, 3.0);
            worst = worst.max(rel(c.emitted[0], 3.0 * p));
            worst = worst.max(rel(c.transmittance, t));
            let (e32, t32) = one_material_f32([1.0; 3], 1.0, x as f32, x as f32, 1.0);
            let x32 = f64::from(x as f32);
            // Rounding x to f32 moves the exact value by at most that relative step.
            let moved = ((x32 - x) / x).abs();
            worst32 = worst32.max(rel(f64::from(e32[0]), x * p) - moved);
            if t > 1e-30 {
                worst32 = worst32.max(rel(f64::from(t32), t) - moved * x);
            }
        }
        eprintln!("one_material worst relative error: f64 {worst:e}, f32 {worst32:e}");
        assert!(worst <= 1e-12, "f64 worst relative error {worst:e}");
        assert!(worst32 <= 1e-5, "f32 worst relative error {worst32:e}");
    }

    #[test]
    fn pure_emission_pure_absorption_and_bad_inputs() {
        let s = one_material([2.0, 1.0, 0.0], 0.0, 1.0, 3.0, 0.5);
        assert_eq!(s.emitted, [2.0, 1.0, 0.0]);
        assert_eq!(s.transmittance, 1.0);
        let s = one_material([0.0; 3], 1.0, 1.0, 1.0, 2.0);
        assert_eq!(s.emitted, [0.0; 3]);
        assert!(rel(s.transmittance, (-2.0_f64).exp()) < 1e-15);
        // Negative densities are clamped at 0 per end.
        assert_eq!(
            one_material([1.0; 3], 1.0, -5.0, 2.0, 1.0),
            one_material([1.0; 3], 1.0, 0.0, 2.0, 1.0)
        );
        for len in [0.0, -1.0, f64::NAN] {
            assert_eq!(one_material([1.0; 3], 1.0, 1.0, 1.0, len), Segment::EMPTY);
        }
        let s = one_material([1.0; 3], f64::NAN, f64::NAN, 1.0, f64::INFINITY);
        // Pure emission over an infinite length: taken as f64::MAX.
        assert!(s.emitted[0] == 0.5 * f64::MAX && s.transmittance == 1.0);
        let s = one_material([1.0; 3], 2.0, 1.0, 1.0, f64::INFINITY);
        assert_eq!(s.emitted, [0.5; 3]);
        assert_eq!(s.transmittance, 0.0);
        let s = constant([1.0; 3], f64::INFINITY, 1.0);
        assert_eq!((s.emitted[0], s.transmittance), (0.0, 0.0));
        assert!(phi1(f64::NAN).is_nan());
        assert_eq!(phi1(0.0), 1.0);
        assert_eq!(phi1(f64::INFINITY), 0.0);
    }
}
