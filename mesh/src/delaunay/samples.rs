//! Seeded sample point sets for benchmarks, tests and examples: the same points on every
//! machine.

use super::order::SplitMix;

/// `n` uniform points in the unit cube, from SplitMix64 seeded with `seed`: each coordinate
/// is the top 53 bits of the next value over 2⁵³, x then y then z.
#[must_use]
pub fn uniform(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut r = SplitMix(seed);
    let mut next = move || (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
    (0..n).map(|_| [next(), next(), next()]).collect()
}

/// The a × b × c integer lattice, x fastest: every unit cube has eight co-spherical corners.
#[must_use]
pub fn lattice(a: usize, b: usize, c: usize) -> Vec<[f64; 3]> {
    (0..a * b * c)
        .map(|i| [(i % a) as f64, (i / a % b) as f64, (i / (a * b)) as f64])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_fixed() {
        // The CGAL cell count in the integration tests was computed on these points.
        assert_eq!(uniform(20_000, 2026)[0][0], 0.8578542230112182);
        assert_eq!(lattice(3, 4, 5)[59], [2.0, 3.0, 4.0]);
    }
}
