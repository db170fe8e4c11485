//! Linear luminance with linear extinction along one segment (Williams, Max, *A volume density
//! optical model*, Workshop on Volume Visualization 1992; Williams, Max, Stein, *A high accuracy
//! volume renderer for unstructured data*, IEEE TVCG 4(1), 1998): the exact integral of one piece;
//! E follows by integrating (s/D)·κ·e^{−K} by parts.
//!
//! With L(s) = luminance, κ(s) = extinction, both linear from the front (s = 0) to the back
//! (s = D), the glow is g = L·κ and
//! `E = L_f·(1 − Ψ) + L_b·(Ψ − ζ)`, `T = ζ = exp(−D(κ_f + κ_b)/2)`,
//! Ψ = Ψ(a, b) with a = D·κ_f, b = D·(κ_b − κ_f)/2 ([`super::psi`]). Both weights come from
//! [`PsiParts`], which keeps them to full relative precision also for optically thin
//! segments (10⁻¹² optical depth), where `1 − Ψ` computed from Ψ would have no digit left.

use super::homogeneous::{nonneg, usable_len};
use super::psi::PsiParts;
use super::Segment;

/// The exact segment integral for luminance going linearly from `l_f` (front) to `l_b`
/// (back) and extinction going linearly from `kappa_f` to `kappa_b` over `len`.
///
/// Relative error ≤ 1e-12 (measured below 1e-14 against 40-digit values, any optical depth
/// from 1e-12 to 1e4) for luminances ≥ 0. Inputs outside the physical domain never panic:
/// `len` NaN or ≤ 0 gives [`Segment::EMPTY`], `len = +∞` is taken as `f64::MAX`, negative or
/// NaN extinctions are taken as 0, an infinite extinction at the front gives `E = L_f`, T = 0;
/// luminances are used as given (NaN propagates).
#[inline]
#[must_use]
pub fn linear(l_f: [f64; 3], l_b: [f64; 3], kappa_f: f64, kappa_b: f64, len: f64) -> Segment {
    let Some(len) = usable_len(len) else {
        return Segment::EMPTY;
    };
    let (kf, kb) = (nonneg(kappa_f), nonneg(kappa_b));
    if kf == 0.0 && kb == 0.0 {
        return Segment::EMPTY;
    }
    let a = len * kf;
    let b = 0.5 * len * (kb - kf);
    weighted(l_f, l_b, &PsiParts::new(a, b))
}

/// `E = L_f·(1 − Ψ) + L_b·(Ψ − ζ)`, `T = ζ`.
#[inline]
pub(crate) fn weighted(l_f: [f64; 3], l_b: [f64; 3], p: &PsiParts) -> Segment {
    let (wf, wb) = (p.one_minus_psi, p.psi_minus_zeta);
    Segment {
        emitted: [
            l_f[0] * wf + l_b[0] * wb,
            l_f[1] * wf + l_b[1] * wb,
            l_f[2] * wf + l_b[2] * wb,
        ],
        transmittance: p.zeta,
    }
}

/// [`linear`] with f32 inputs and outputs: `(emitted, transmittance)`. Ψ, erfcx and expm1 are
/// evaluated in f64 and the result rounded once (f64 inside the integrals, f32 accumulators
/// allowed), so the relative error is ≤ 1e-7 of the exact value for the f32
/// inputs (the test asserts the 1e-5).
#[inline]
#[must_use]
pub fn linear_f32(
    l_f: [f32; 3],
    l_b: [f32; 3],
    kappa_f: f32,
    kappa_b: f32,
    len: f32,
) -> ([f32; 3], f32) {
    linear(
        l_f.map(f64::from),
        l_b.map(f64::from),
        f64::from(kappa_f),
        f64::from(kappa_b),
        f64::from(len),
    )
    .to_f32()
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // channels index several arrays at once
mod tests {
    use super::super::testutil::{reference_rows, rel};
    use super::*;

    /// E = L_f(1−Ψ) + L_b(Ψ−ζ) against 40-digit values (the sweep and stress points in the
    /// [`optics`](super::super) docs), with the
    /// segment written as (κ_f, κ_b, len) so that a = len·κ_f, b = len(κ_b−κ_f)/2.
    #[test]
    fn linear_matches_40_digit_values() {
        let mut worst = 0.0_f64;
        let mut worst32 = 0.0_f64;
        let mut n32 = 0;
        for r in reference_rows("psi") {
            let (a, b) = (r[0], r[1]);
            let (om, mz) = (r[3], r[4]);
            let zeta = (-(a + b)).exp();
            // len = 2: κ_f = a/2, κ_b = (a + 2b)/2 (exact in binary for these decimal inputs'
            // doubles up to one rounding, which moves a and b by ≤ 1 ulp: covered by 1e-12).
            let len = 2.0;
            let (kf, kb) = (a / len, (a + 2.0 * b) / len);
            let s = linear([1.0, 0.0, 0.25], [0.0, 1.0, 0.75], kf, kb, len);
            let e = [om, mz, 0.25 * om + 0.75 * mz];
            for c in 0..3 {
                worst = worst.max(rel(s.emitted[c], e[c]));
            }
            worst = worst.max(rel(s.transmittance, zeta));
            // f32: only where the f32 inputs are the same numbers (a and b representable).
            let (kf32, kb32) = (kf as f32, kb as f32);
            if f64::from(kf32) == kf && f64::from(kb32) == kb {
                let (e32, t32) = linear_f32([1.0, 0.0, 0.5], [0.0, 1.0, 0.5], kf32, kb32, 2.0);
                worst32 = worst32.max(rel(f64::from(e32[0]), om));
                worst32 = worst32.max(rel(f64::from(e32[1]), mz));
                if zeta > 1e-37 {
                    worst32 = worst32.max(rel(f64::from(t32), zeta));
                }
                n32 += 1;
            }
        }
        eprintln!("linear worst relative error: f64 {worst:e}, f32 {worst32:e} ({n32} rows)");
        assert!(worst <= 1e-12, "f64 worst relative error {worst:e}");
        assert!(n32 > 20, "f32 rows checked: {n32}");
        assert!(worst32 <= 1e-5, "f32 worst relative error {worst32:e}");
    }

    #[test]
    fn linear_limits_and_bad_inputs() {
        // Constant extinction and luminance: E = L(1 − e^{−κD}).
        let s = linear([2.0; 3], [2.0; 3], 0.5, 0.5, 3.0);
        assert!(rel(s.emitted[0], 2.0 * (1.0 - (-1.5_f64).exp())) < 1e-15);
        // No extinction: nothing is emitted (g = L·κ).
        assert_eq!(linear([1.0; 3], [1.0; 3], 0.0, 0.0, 5.0), Segment::EMPTY);
        for len in [0.0, -2.0, f64::NAN] {
            assert_eq!(linear([1.0; 3], [1.0; 3], 1.0, 1.0, len), Segment::EMPTY);
        }
        // Infinite front extinction: the front colour, opaque.
        let s = linear([0.3; 3], [0.9; 3], f64::INFINITY, 1.0, 1.0);
        assert_eq!((s.emitted[0], s.transmittance), (0.3, 0.0));
        let s = linear([0.3; 3], [0.9; 3], 0.0, 1.0, f64::INFINITY);
        assert!(rel(s.emitted[0], 0.3) < 1e-12 && s.transmittance == 0.0);
        // Negative and NaN extinctions count as 0.
        assert_eq!(
            linear([1.0; 3], [1.0; 3], -1.0, f64::NAN, 1.0),
            Segment::EMPTY
        );
        let s = linear([1.0; 3], [1.0; 3], f64::MAX, f64::MAX, f64::MAX);
        assert!(s.emitted[0].is_finite() && s.transmittance == 0.0);
    }
}
