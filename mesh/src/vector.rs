//! Small f64 3-vector maths on `[f64; 3]`, the type points are stored as, computed through
//! [`glam::DVec3`] (re-exported as [`DVec3`]); the conversions to and from arrays are free.
//!
//! Every function gives bit-for-bit the result of the plain formula written in its doc: the
//! images, sorts and float filters depend on the exact roundings. glam's `DVec3` is scalar
//! code (no SIMD and no fused multiply-add on f64, with its default features; its
//! `fast-math` feature is not enabled), and:
//! - `cross` is (a₁b₂ − a₂b₁, a₂b₀ − a₀b₂, a₀b₁ − a₁b₀), the component order of the
//!   orient3d filter of [`crate::predicates`], so a determinant formed as
//!   `dot(cross(u, v), w)` has the rounding the filter's static bound covers (glam writes
//!   the products with their factors swapped, which IEEE multiplication does not notice);
//! - `dot` sums left to right, (a₀b₀ + a₁b₁) + a₂b₂;
//! - [`normalized`] *divides* each component by the norm. glam's `normalize` multiplies by
//!   the reciprocal of the norm, which rounds twice and can differ in the last bit, so it is
//!   not used.

pub use glam::DVec3;

/// a − b.
#[inline(always)]
#[must_use]
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    (DVec3::from(a) - DVec3::from(b)).to_array()
}

/// a + b.
#[inline(always)]
#[must_use]
pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    (DVec3::from(a) + DVec3::from(b)).to_array()
}

/// s·a.
#[inline(always)]
#[must_use]
pub fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    (DVec3::from(a) * s).to_array()
}

/// (a₀b₀ + a₁b₁) + a₂b₂.
#[inline(always)]
#[must_use]
pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    DVec3::from(a).dot(DVec3::from(b))
}

/// a × b = (a₁b₂ − a₂b₁, a₂b₀ − a₀b₂, a₀b₁ − a₁b₀).
#[inline(always)]
#[must_use]
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    DVec3::from(a).cross(DVec3::from(b)).to_array()
}

/// |a| = √(a·a).
#[inline(always)]
#[must_use]
pub fn norm(a: [f64; 3]) -> f64 {
    DVec3::from(a).length()
}

/// a / |a|, each component divided by the norm (not multiplied by its reciprocal). Not
/// finite for the zero vector.
#[inline(always)]
#[must_use]
pub fn normalized(a: [f64; 3]) -> [f64; 3] {
    let v = DVec3::from(a);
    (v / v.length()).to_array()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Uniform;

    /// The plain formulas the functions must reproduce bit for bit.
    fn plain_cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }

    fn plain_dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    #[test]
    fn every_function_is_the_plain_formula_bit_for_bit() {
        let mut u = Uniform::new(42);
        let mut v = || {
            let e = (u.below(80) as i32) - 40;
            [0; 3].map(|_| (u.next_f64() - 0.5) * 2f64.powi(e))
        };
        for _ in 0..20_000 {
            let (a, b, s) = (v(), v(), v()[0]);
            let bits = |x: [f64; 3]| x.map(f64::to_bits);
            assert_eq!(bits(cross(a, b)), bits(plain_cross(a, b)));
            assert_eq!(dot(a, b).to_bits(), plain_dot(a, b).to_bits());
            assert_eq!(bits(sub(a, b)), bits([0, 1, 2].map(|k| a[k] - b[k])));
            assert_eq!(bits(add(a, b)), bits([0, 1, 2].map(|k| a[k] + b[k])));
            assert_eq!(bits(scale(a, s)), bits(a.map(|x| x * s)));
            let n = plain_dot(a, a).sqrt();
            assert_eq!(norm(a).to_bits(), n.to_bits());
            assert_eq!(bits(normalized(a)), bits(a.map(|x| x / n)));
        }
    }
}
