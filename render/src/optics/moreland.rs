//! Moreland's cheap approximation of one linear piece (K. Moreland, *Fast high accuracy
//! volume rendering*, PhD dissertation, University of New Mexico, 2004, as in usnistgov/HEV
//! `vol.integration.linear.glsl`): no erf.
//!
//! With per-unit-length opacities α_f = 1 − exp(−κ_f·ℓ₀), α_b = 1 − exp(−κ_b·ℓ₀) and the
//! length s = D/ℓ₀ in those units:
//! ```text
//! α = 1 − (1 − ᾱ − 0.108165·(α_b − α_f)²)^s      ᾱ = (α_f + α_b)/2
//! β = 1 − (1 − 0.27·α_b − 0.73·α_f)^s
//! E = L_b·(α − β) + L_f·β,   T = 1 − α
//! ```
//! tetvis takes the unit ℓ₀ = 1/absorb, ParaView's unit distance, so that α_f and α_b are the
//! per-unit-distance opacities 1 − exp(−opacity) a ParaView TF describes. The approximation
//! is exact for constant extinction and colour (then α = β = 1 − e^{−κD}) and tends to the
//! exact transmittance as the per-unit opacities go to 0; its colour weighting (0.27 / 0.73)
//! is a fit. Powers are evaluated as exp(s·ln_1p(−x)), so small opacities keep their digits.
//! The measured error is in [`super`] (module docs) and asserted by the tests there.

use super::homogeneous::{nonneg, usable_len};
use super::Segment;

/// Moreland's quadratic coefficient.
const QUAD: f64 = 0.108_165;

/// One piece by Moreland's approximation with unit length `unit` (> 0).
#[inline]
#[must_use]
pub fn moreland(
    l_f: [f64; 3],
    l_b: [f64; 3],
    kappa_f: f64,
    kappa_b: f64,
    len: f64,
    unit: f64,
) -> Segment {
    let Some(len) = usable_len(len) else {
        return Segment::EMPTY;
    };
    if unit.is_nan() || unit <= 0.0 {
        return Segment::EMPTY;
    }
    let unit = unit.clamp(f64::MIN_POSITIVE, f64::MAX);
    let af = -(-nonneg(kappa_f) * unit).exp_m1();
    let ab = -(-nonneg(kappa_b) * unit).exp_m1();
    let s = (len / unit).min(f64::MAX);
    let d = ab - af;
    let x = (0.5 * (af + ab) + QUAD * d * d).min(1.0);
    let alpha = -(s * (-x).ln_1p()).exp_m1();
    let y = (0.27 * ab + 0.73 * af).min(1.0);
    let beta = -(s * (-y).ln_1p()).exp_m1();
    let w = alpha - beta;
    Segment {
        emitted: [
            l_b[0] * w + l_f[0] * beta,
            l_b[1] * w + l_f[1] * beta,
            l_b[2] * w + l_f[2] * beta,
        ],
        transmittance: 1.0 - alpha,
    }
}

#[cfg(test)]
mod tests {
    use super::super::linear::linear;
    use super::super::testutil::rel;
    use super::*;

    #[test]
    fn exact_for_constant_optics() {
        let m = moreland([0.5, 1.0, 0.0], [0.5, 1.0, 0.0], 0.7, 0.7, 3.0, 0.5);
        let e = linear([0.5, 1.0, 0.0], [0.5, 1.0, 0.0], 0.7, 0.7, 3.0);
        for c in 0..3 {
            assert!(rel(m.emitted[c], e.emitted[c]) < 1e-14);
        }
        assert!(rel(m.transmittance, e.transmittance) < 1e-14);
        assert_eq!(
            moreland([1.0; 3], [1.0; 3], 1.0, 1.0, f64::NAN, 1.0),
            Segment::EMPTY
        );
        let s = moreland([1.0; 3], [1.0; 3], f64::INFINITY, 1.0, 1.0, 1.0);
        assert!(s.transmittance >= 0.0 && s.transmittance < 1.0 && s.emitted[0].is_finite());
    }
}
