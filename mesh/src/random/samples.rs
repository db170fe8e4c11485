//! Seeded sample point sets for benchmarks, tests and examples: the same points on every
//! machine.

use super::Uniform;

/// `n` uniform points in the unit cube, from SplitMix64 seeded with `seed`: each coordinate
/// is the top 53 bits of the next value over 2⁵³, x then y then z ([`Uniform::points`]).
#[must_use]
pub fn uniform(n: usize, seed: u64) -> Vec<[f64; 3]> {
    Uniform::new(seed).points(n)
}

/// The a × b × c integer lattice, x fastest: every unit cube has eight co-spherical corners.
#[must_use]
pub fn lattice(a: usize, b: usize, c: usize) -> Vec<[f64; 3]> {
    (0..a * b * c)
        .map(|i| [(i % a) as f64, (i / a % b) as f64, (i / (a * b)) as f64])
        .collect()
}

/// `n` points spread evenly over the unit sphere: a Fibonacci spiral in y (point k at
/// height 1 − (2k + 1)/n, turned by the golden angle each step).
#[must_use]
pub fn fibonacci_sphere(n: usize) -> Vec<[f64; 3]> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|k| {
            let y = 1.0 - 2.0 * (k as f64 + 0.5) / n as f64;
            let r = (1.0 - y * y).sqrt();
            let th = golden * k as f64;
            [r * th.cos(), y, r * th.sin()]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uniform_stream_is_one_generator() {
        // (Was the sort verifier's test of its block-reading stream.)
        let mut u = Uniform::new(5);
        let flat: Vec<f64> = uniform(3 * 64, 5).into_iter().flatten().collect();
        let ours: Vec<f64> = (0..flat.len()).map(|_| u.next_f64()).collect();
        assert_eq!(ours, flat);
        assert!(ours.iter().all(|x| (0.0..1.0).contains(x)));
    }

    #[test]
    fn samples_are_fixed() {
        // The CGAL cell count in the integration tests was computed on these points.
        assert_eq!(uniform(20_000, 2026)[0][0], 0.8578542230112182);
        assert_eq!(lattice(3, 4, 5)[59], [2.0, 3.0, 4.0]);
    }

    #[test]
    fn fibonacci_points_are_on_the_sphere_and_balanced() {
        let p = fibonacci_sphere(500);
        assert_eq!(p.len(), 500);
        let mut c = [0.0; 3];
        for q in &p {
            assert!((q[0] * q[0] + q[1] * q[1] + q[2] * q[2] - 1.0).abs() < 1e-12);
            for k in 0..3 {
                c[k] += q[k] / 500.0;
            }
        }
        assert!(c.iter().all(|v| v.abs() < 0.01), "{c:?}");
        assert!(fibonacci_sphere(0).is_empty());
    }
}
