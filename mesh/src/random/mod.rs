//! Seeded random streams: the same numbers on every machine and at any thread count.
//!
//! - [`SplitMix64`]: the generator of Steele, Lea and Flood ("Fast splittable pseudorandom
//!   number generators", OOPSLA 2014): the state advances by the golden-ratio increment
//!   [`SplitMix64::GAMMA`] and each output is the state passed through a 64-bit mixer.
//!   [`SplitMix64::value_at`] gives value `i` of a stream directly, for parallel loops.
//! - [`Uniform`]: the uniform doubles in [0, 1) of one SplitMix64 stream, each the top 53 bits
//!   of the next value over 2⁵³ ([`unit_f64`]).
//! - [`samples`]: seeded sample point sets (uniform points, lattices, a Fibonacci sphere) for
//!   benchmarks, tests and examples.
//!
//! Tests and benchmarks depend on the exact values: changing any formula here changes them.

pub mod samples;

/// The SplitMix64 generator (Steele, Lea, Flood 2014).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// The state increment: 2⁶⁴ divided by the golden ratio, made odd.
    pub const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

    /// The stream seeded with `seed` (its first value is `value_at(seed, 0)`).
    #[must_use]
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The output mixer (Stafford's "Mix13" variant of the MurmurHash3 finaliser).
    #[inline]
    const fn mix(mut z: u64) -> u64 {
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// The next value.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(Self::GAMMA);
        Self::mix(self.state)
    }

    /// Value `i` (from 0) of the stream of `seed`, without stepping through the ones before.
    #[inline]
    #[must_use]
    pub const fn value_at(seed: u64, i: u64) -> u64 {
        Self::mix(seed.wrapping_add(i.wrapping_add(1).wrapping_mul(Self::GAMMA)))
    }

    /// A uniform integer in `0..n` (`n > 0`), by multiply-shift of the next value (Lemire's
    /// multiply-shift, without the rejection step: bias below n / 2⁶⁴).
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// The top 53 bits of `x` as a number in [0, 1) (exact: a 53-bit integer over 2⁵³).
#[inline]
#[must_use]
pub fn unit_f64(x: u64) -> f64 {
    (x >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The uniform doubles in [0, 1) of the SplitMix64 stream of a seed ([`unit_f64`] of each
/// value).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Uniform(SplitMix64);

impl Uniform {
    /// The stream of `seed`.
    #[must_use]
    pub const fn new(seed: u64) -> Self {
        Self(SplitMix64::new(seed))
    }

    /// The next number, in [0, 1).
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        unit_f64(self.0.next_u64())
    }

    /// A uniform integer in `0..n` (`n > 0`) from the next number: ⌊x·n⌋, at most n − 1.
    /// (Not the same numbers as [`SplitMix64::below`].)
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        ((self.next_f64() * n as f64) as usize).min(n - 1)
    }

    /// The next `n` points of the unit cube, three numbers each, x then y then z.
    pub fn points(&mut self, n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|_| [self.next_f64(), self.next_f64(), self.next_f64()])
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_matches_the_reference_stream() {
        // The first outputs of SplitMix64 seeded with 1234567 (the reference implementation's
        // test values).
        let want = [
            6_457_827_717_110_365_317u64,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        let mut r = SplitMix64::new(1_234_567);
        for (i, &w) in want.iter().enumerate() {
            assert_eq!(SplitMix64::value_at(1_234_567, i as u64), w);
            assert_eq!(r.next_u64(), w);
        }
    }

    #[test]
    fn unit_values_are_in_the_half_open_interval() {
        assert_eq!(unit_f64(0), 0.0);
        assert!(unit_f64(u64::MAX) < 1.0);
        assert!(unit_f64(u64::MAX) > 1.0 - 1e-15);
        // The same number as dividing by 2⁵³ (both exact).
        let x = 0xDEAD_BEEF_0123_4567u64;
        assert_eq!(unit_f64(x), (x >> 11) as f64 / (1u64 << 53) as f64);
    }

    #[test]
    fn uniform_is_the_splitmix_stream() {
        let mut u = Uniform::new(5);
        let mut s = SplitMix64::new(5);
        for _ in 0..100 {
            let x = u.next_f64();
            assert_eq!(x, unit_f64(s.next_u64()));
            assert!((0.0..1.0).contains(&x));
        }
        assert!((0..1000).all(|_| u.below(7) < 7));
    }
}
