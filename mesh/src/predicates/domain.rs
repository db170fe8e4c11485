//! The coordinates the exact predicates decide for: 0, or a finite magnitude in
//! [2⁻¹⁴², 2²⁰¹]. This is Shewchuk's range for his adaptive predicates ("Adaptive precision
//! floating-point arithmetic and fast robust geometric predicates", 1997, §4): outside it an
//! intermediate product of the expansions can overflow to infinity or underflow below the
//! smallest normal number, and the sign is no longer certain. [`Domain::EXACT`] is that
//! range and [`check_domain`] tests one coordinate against it; every module that validates
//! input for the predicates uses it, and keeps its own error message.

use rayon::prelude::*;
use thiserror::Error;

/// Why a coordinate is outside a [`Domain`].
#[derive(Clone, Copy, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum DomainError {
    /// The coordinate is NaN or infinite.
    #[error("the coordinate {0} is not finite")]
    NotFinite(f64),
    /// The coordinate is neither 0 nor of a magnitude inside the domain.
    #[error("the coordinate {0:e} is outside 0 or the range of exact predicates")]
    OutOfRange(f64),
}

/// A range of coordinate magnitudes: a coordinate is inside when it is 0, or finite with
/// `min ≤ |x| ≤ max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Domain {
    /// The smallest nonzero magnitude.
    pub min: f64,
    /// The largest magnitude.
    pub max: f64,
}

/// 2^e for a normal exponent, built from its bits (exact, and usable in a `const`).
const fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

impl Domain {
    /// The range of the exact predicates: 0 or magnitudes in [2⁻¹⁴², 2²⁰¹].
    pub const EXACT: Self = Self {
        min: pow2(-142),
        max: pow2(201),
    };

    /// The same range with its top lowered by `bits` octaves (max / 2^bits), for callers that
    /// also feed the predicates points derived from the checked ones.
    #[must_use]
    pub const fn with_headroom(self, bits: u32) -> Self {
        Self {
            min: self.min,
            max: self.max / pow2(bits as i32),
        }
    }

    /// Whether `x` is inside: 0, or finite of magnitude in [min, max].
    #[inline]
    #[must_use]
    pub fn contains(&self, x: f64) -> bool {
        x == 0.0 || (self.min..=self.max).contains(&x.abs())
    }

    /// Checks one coordinate.
    ///
    /// # Errors
    /// [`DomainError::NotFinite`] for NaN or ±∞, [`DomainError::OutOfRange`] for a finite
    /// value outside.
    #[inline]
    pub fn check(&self, x: f64) -> Result<(), DomainError> {
        if !x.is_finite() {
            Err(DomainError::NotFinite(x))
        } else if self.contains(x) {
            Ok(())
        } else {
            Err(DomainError::OutOfRange(x))
        }
    }

    /// Checks every coordinate of `points` (in parallel; the answer does not depend on the
    /// thread count).
    ///
    /// # Errors
    /// The index of the first point with a coordinate outside, and that coordinate's
    /// [`DomainError`] (its first bad coordinate, x then y then z).
    pub fn check_points(&self, points: &[[f64; 3]]) -> Result<(), (usize, DomainError)> {
        let bad = |p: &[f64; 3]| p.iter().any(|&x| !self.contains(x));
        match points.par_iter().with_min_len(4096).position_first(bad) {
            None => Ok(()),
            Some(i) => {
                let e = points[i]
                    .iter()
                    .find_map(|&x| self.check(x).err())
                    .unwrap_or(DomainError::NotFinite(f64::NAN));
                Err((i, e))
            }
        }
    }
}

/// Checks one coordinate against the range of the exact predicates, [`Domain::EXACT`].
///
/// # Errors
/// As [`Domain::check`].
#[inline]
pub fn check_domain(x: f64) -> Result<(), DomainError> {
    Domain::EXACT.check(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exact_domain_is_shewchuks_range() {
        let d = Domain::EXACT;
        assert_eq!(d.min, 2f64.powi(-142));
        assert_eq!(d.max, 2f64.powi(201));
        assert_eq!(d.with_headroom(1).max, 2f64.powi(200));
        assert_eq!(d.with_headroom(1).min, d.min);
        for x in [0.0, -0.0, 1.0, -3.5, d.min, -d.min, d.max, -d.max] {
            assert_eq!(check_domain(x), Ok(()), "{x}");
        }
        let below = f64::from_bits(d.min.to_bits() - 1);
        let above = f64::from_bits(d.max.to_bits() + 1);
        for x in [below, -below, above, -above, f64::MIN_POSITIVE, f64::MAX] {
            assert_eq!(check_domain(x), Err(DomainError::OutOfRange(x)), "{x}");
        }
        assert!(matches!(
            check_domain(f64::NAN),
            Err(DomainError::NotFinite(_))
        ));
        assert_eq!(
            check_domain(f64::NEG_INFINITY),
            Err(DomainError::NotFinite(f64::NEG_INFINITY))
        );
        assert!(!d.with_headroom(1).contains(above / 2.0 * 1.5));
    }

    #[test]
    fn check_points_names_the_first_bad_point_and_coordinate() {
        let d = Domain::EXACT;
        let mut pts = vec![[0.5; 3]; 10_000];
        assert_eq!(d.check_points(&pts), Ok(()));
        pts[9000] = [1.0, f64::INFINITY, 1e300];
        pts[7000] = [1.0, 1e-300, f64::NAN];
        assert_eq!(
            d.check_points(&pts),
            Err((7000, DomainError::OutOfRange(1e-300)))
        );
    }
}
