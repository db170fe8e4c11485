//! Ψ(a, b) = ∫₀¹ exp(−(a u + b u²)) du and the two differences the colour needs (Williams, Max,
//! Stein, *A high accuracy volume renderer for unstructured data*, IEEE TVCG 4(1), 1998).
//!
//! Branches of [`psi`] (a rule checked against 40-digit quadrature on the whole (a, b) sweep
//! and the stress points listed in the [`optics`](super) docs):
//! - b = 0 exactly: Ψ = φ1(a).
//! - |b| ≤ 1e-3·max(1, a): the series Ψ = Σ_k (−b)^k/k!·M_{2k}(a) with
//!   M_n(a) = ∫₀¹ uⁿ e^{−au} du. There the closed forms cancel (they lose about
//!   log10(1/√|b|) digits when a and |b| are both small), while the series' term ratio is about
//!   2|b|(2k+1)/a² and converges in a few terms. The moments come from the upward recurrence
//!   M_n = (n·M_{n−1} − e^{−a})/a when a > n (stable there), otherwise from the
//!   incomplete-gamma series M_N = e^{−a}·Σ_j a^j/((N+1)…(N+1+j)) (positive terms) followed by
//!   the downward recurrence M_{n−1} = (a·M_n + e^{−a})/n (positive terms, so relative errors
//!   do not grow); both taken two steps at a time, as only even moments are needed. The
//!   number of terms is chosen from a bound on the next term, ≤ 20.
//! - b > 0: `Ψ = √π/(2√b)·[erfcx(z0) − e^{−(a+b)}·erfcx(z1)]`, z0 = a/(2√b), z1 = z0 + √b.
//!   Never the erf difference (it overflows for a²/4b > 709 and cancels for large z0).
//! - b < 0: `Ψ = [F(w0) − e^{−(a+b)}·F(w1)]/√β`, β = −b, w0 = a/(2√β), w1 = w0 − √β, with
//!   Dawson's F; the exponential factor is ≤ 1 on the physical domain, so this is stable.
//!   The series is never used for large |b| (it diverges at (3, 50) and is 4e-4 wrong at (5, −2)).
//!
//! In both closed forms the second term is skipped when it is below 1e-17 of the first (the
//! erfcx call is saved when a + b > 39), and e^{−(a+b)} underflowing to 0 is harmless:
//! erfcx of large arguments is its continued fraction, ≈ 1/(√π·z).
//!
//! [`PsiParts`] adds 1 − Ψ and Ψ − ζ, ζ = e^{−(a+b)}. For an optically thin segment both
//! are small and `1 − Ψ` from Ψ would lose all digits (10⁻¹² optical depth loses 12; even
//! at |b| = 0.05 the closed forms leave only 3e-13), so there 1 − Ψ comes from a series and
//! Ψ − ζ = (1 − ζ) − (1 − Ψ) with 1 − ζ = −expm1(−(a+b)) (at most a factor 3 cancels:
//! b ≥ −a/2):
//! - s = max(a, a + 2b) ≤ 1 (the common case in fine meshes): the expansion about the
//!   segment's midpoint, Ψ = e^{−m}·J with m = a/2 + b/4 and
//!   J = ∫_{−½}^{½} e^{−(a+b)v − bv²} dv, whose series has only even powers of (a+b)/2 and
//!   so needs about half the terms of the series about u = 0; 1 − Ψ = (1 − e^{−m}) −
//!   e^{−m}(J − 1), with 1 − e^{−m} and 1 − ζ from `expm1` (lower latency than a series
//!   here, where the walk is latency-bound). Degrees by tier of s at `thin_parts`;
//!   straight-line Horner code, no division;
//! - otherwise, when still |b| ≤ 0.1 and s ≤ 1 fails only through rounding: the b-series
//!   written for 1 − Ψ, with 1 − M_0 = 1 − φ1(a) from its own series.
//!
//! Measured against 40-digit values (`fixtures/render/optics_reference.txt`, 550 (a, b) pairs:
//! a ∈ {0, 1e-12 … 1e4}, b ∈ {0, ±1e-14 … ±1e4}, both extinctions ≥ 0, and every stress point
//! of the pitfalls table): worst relative error of Ψ, 1 − Ψ and Ψ − ζ below 1e-14 (the test
//! asserts 1e-12); erfcx and Dawson are those of the `errorfunctions` 0.2 crate (a port of the
//! Faddeeva package), pinned by that test.
//!
//! Domain: a ≥ 0 and a + 2b ≥ 0 (the extinctions at both ends are ≥ 0). Outside it the
//! closed forms are still evaluated (no panic; the value may be inaccurate or infinite). A NaN
//! gives NaN; a = +∞ or b = +∞ gives Ψ = 0.

use errorfunctions::RealErrorFunctions;

use super::homogeneous::phi1;

/// √π / 2.
const SQRT_PI_2: f64 = 0.886_226_925_452_758;
/// Largest number of b-series terms (moments up to M_40).
const KMAX: usize = 20;
/// Series target: the first neglected term is below this fraction of the result.
const SERIES_EPS: f64 = 1e-17;
/// 1/n for n < 512 (index 0 unused): the series avoid divisions.
static RECIP: [f64; 512] = {
    let mut r = [0.0; 512];
    let mut i = 1;
    while i < 512 {
        r[i] = 1.0 / i as f64;
        i += 1;
    }
    r
};
/// 1/(j+1)! for j = 1..=11: the Taylor coefficients of (1 − φ1(a))/a up to a¹⁰.
const Q0_COEFFS: [f64; 11] = [
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
];
/// max F(x) = F(0.9241…) (Dawson's function).
const DAWSON_MAX: f64 = 0.541_044_248_977_480_5;

/// Ψ(a, b) = ∫₀¹ exp(−(a u + b u²)) du: the mean transmittance along a segment whose extinction is
/// linear, with a = D·κ_f and b = D·(κ_b − κ_f)/2 (Williams, Max, Stein 1998). See the module
/// documentation for the branches, the domain and the error (≤ 1e-14 measured).
#[inline]
#[must_use]
pub fn psi(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        return f64::NAN;
    }
    if a == f64::INFINITY || b == f64::INFINITY {
        return 0.0;
    }
    psi_finite(a, b, (-(a + b)).exp())
}

/// Ψ for finite a, b, given e = exp(−(a+b)).
#[inline]
fn psi_finite(a: f64, b: f64, e: f64) -> f64 {
    if b == 0.0 {
        return if a > 1.0 { (1.0 - e) / a } else { phi1(a) };
    }
    if b.abs() <= 1e-3 * a.max(1.0) {
        return series_psi(a, b);
    }
    if b > 0.0 {
        erfcx_form(a, b, e)
    } else {
        dawson_form(a, b, e)
    }
}

/// Ψ, 1 − Ψ, Ψ − ζ and ζ = exp(−(a+b)) for one segment, each to full relative precision.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PsiParts {
    /// Ψ(a, b).
    pub psi: f64,
    /// 1 − Ψ: the weight of the front luminance.
    pub one_minus_psi: f64,
    /// Ψ − ζ: the weight of the back luminance.
    pub psi_minus_zeta: f64,
    /// ζ = exp(−(a+b)): the transmittance.
    pub zeta: f64,
}

impl PsiParts {
    /// The parts for (a, b); same domain as [`psi`]. a = +∞ or b = +∞ gives Ψ = 0, ζ = 0.
    #[inline]
    #[must_use]
    pub fn new(a: f64, b: f64) -> Self {
        if a == f64::INFINITY || b == f64::INFINITY {
            return Self {
                psi: 0.0,
                one_minus_psi: 1.0,
                psi_minus_zeta: 0.0,
                zeta: 0.0,
            };
        }
        let depth = a + b;
        if let Some((one_minus_psi, one_minus_zeta)) = thin_parts(a, b) {
            return Self {
                psi: 1.0 - one_minus_psi,
                one_minus_psi,
                psi_minus_zeta: (one_minus_zeta - one_minus_psi).max(0.0),
                zeta: 1.0 - one_minus_zeta,
            };
        }
        if a.max(a + 2.0 * b) <= 1.0 && b.abs() <= 0.1 {
            let one_minus_psi = series_one_minus_psi(a, b);
            let one_minus_zeta = -(-depth).exp_m1();
            return Self {
                psi: 1.0 - one_minus_psi,
                one_minus_psi,
                psi_minus_zeta: (one_minus_zeta - one_minus_psi).max(0.0),
                zeta: 1.0 - one_minus_zeta,
            };
        }
        let zeta = (-depth).exp();
        let p = if a.is_nan() || b.is_nan() {
            f64::NAN
        } else {
            psi_finite(a, b, zeta)
        };
        Self {
            psi: p,
            one_minus_psi: 1.0 - p,
            psi_minus_zeta: (p - zeta).max(0.0),
            zeta,
        }
    }
}

/// (1 − Ψ, 1 − ζ) for a thin piece, s = max(a, a + 2b) ≤ 1 (a ≥ 0, a + 2b ≥ 0), or `None`
/// above, by the midpoint expansion ([`mid_parts`]) truncated by tier. The degrees were
/// chosen from a sweep of 200 000 random pieces per tier against composite Gauss–Legendre
/// of 1 − e^{−g} with expm1 (`midpoint_degrees_hold_their_tiers` asserts them on 20 000):
/// worst relative error of 1 − Ψ 2e-14 at s ≤ 0.02 (D = 5), 2e-15 at s ≤ 0.05 (D = 6), 2e-15 at s ≤ 0.1 (D = 7),
/// 4e-15 at s ≤ 0.25 (D = 8), 1e-15 at s ≤ 1 (D = 14).
#[inline]
fn thin_parts(a: f64, b: f64) -> Option<(f64, f64)> {
    let s = a.max(a + 2.0 * b);
    if s <= 0.02 {
        Some(mid_parts::<5>(a, b))
    } else if s <= 0.05 {
        Some(mid_parts::<6>(a, b))
    } else if s <= 0.1 {
        Some(mid_parts::<7>(a, b))
    } else if s <= 0.25 {
        Some(mid_parts::<8>(a, b))
    } else if s <= 1.0 {
        Some(mid_parts::<14>(a, b))
    } else {
        None
    }
}

/// Largest "degree" 2p + k of the midpoint series.
const MID_DEGREE: usize = 24;

/// m[k][p] = 1/((2p)!·k!·(2p+2k+1)) for 2p + k ≤ [`MID_DEGREE`], with m[0][0] = 0: the
/// coefficients of J − 1 = Σ_{(p,k)≠(0,0)} X^p Y^k m[k][p], X = c²/4, Y = −b/4, where
/// J = ∫_{−½}^{½} exp(−c v − b v²) dv (odd powers of v integrate to zero).
static MID: [[f64; MID_DEGREE / 2 + 1]; MID_DEGREE + 1] = {
    let mut m = [[0.0; MID_DEGREE / 2 + 1]; MID_DEGREE + 1];
    let mut fact = [1.0f64; MID_DEGREE + 1];
    let mut i = 1;
    while i <= MID_DEGREE {
        fact[i] = fact[i - 1] * i as f64;
        i += 1;
    }
    let mut k = 0;
    while k <= MID_DEGREE {
        let mut p = 0;
        while 2 * p + k <= MID_DEGREE {
            if p + k > 0 {
                m[k][p] = 1.0 / (fact[2 * p] * fact[k] * (2 * p + 2 * k + 1) as f64);
            }
            p += 1;
        }
        k += 1;
    }
    m
};

/// J − 1 by the midpoint series, terms with 2p + k ≤ D (Horner in X inside, in Y outside;
/// Estrin's scheme in Y was tried and was not faster).
#[inline(always)]
fn mid_series<const D: usize>(x: f64, y: f64) -> f64 {
    let mut outer = 0.0;
    let mut k = D;
    loop {
        let row = &MID[k];
        let mut inner = 0.0;
        let mut p = (D - k) / 2;
        loop {
            inner = inner * x + row[p];
            if p == 0 {
                break;
            }
            p -= 1;
        }
        outer = outer * y + inner;
        if k == 0 {
            break;
        }
        k -= 1;
    }
    outer
}

/// (1 − Ψ, 1 − ζ) for a thin piece by the expansion about the segment's midpoint:
/// with u = ½ + v, au + bu² = m + cv + bv² (m = a/2 + b/4, c = a + b), so
/// Ψ = e^{−m}·J and 1 − Ψ = (1 − e^{−m}) − e^{−m}(J − 1). J has only even powers of c,
/// so its series in (c/2)² and b/4 needs about half the terms of the series about u = 0;
/// 1 − e^{−m} and 1 − ζ = 1 − e^{−c} come from `expm1`. `D`: the degree of J.
#[inline(always)]
fn mid_parts<const D: usize>(a: f64, b: f64) -> (f64, f64) {
    let m = 0.5 * a + 0.25 * b;
    let c = a + b;
    let em = -(-m).exp_m1();
    let j1 = mid_series::<D>(0.25 * c * c, -0.25 * b);
    (em - (1.0 - em) * j1, -(-c).exp_m1())
}

/// The closed form for b > 0 (erfcx).
#[inline]
fn erfcx_form(a: f64, b: f64, e: f64) -> f64 {
    let sb = b.sqrt();
    let z0 = a / (2.0 * sb);
    let first = z0.erfcx();
    // erfcx decreases, z1 ≥ z0, so the second term is at most e·first.
    let second = if e < SERIES_EPS {
        0.0
    } else {
        e * (z0 + sb).erfcx()
    };
    SQRT_PI_2 / sb * (first - second)
}

/// The closed form for b < 0 (Dawson).
#[inline]
fn dawson_form(a: f64, b: f64, e: f64) -> f64 {
    let sb = (-b).sqrt();
    let w0 = a / (2.0 * sb);
    let first = w0.dawson();
    let second = if e * DAWSON_MAX < SERIES_EPS * first.abs() {
        0.0
    } else {
        e * (w0 - sb).dawson()
    };
    (first - second) / sb
}

/// How many terms k = 1..=K of Σ (−b)^k/k!·M_{2k}(a) bring the next one below
/// `SERIES_EPS·reference`, from M_{2k} ≤ min(1/(2k+1), (2k)!/a^{2k+1}).
fn series_terms(a: f64, b: f64, reference: f64) -> usize {
    let bb = b.abs();
    let inv_a2 = 1.0 / (a * a); // +∞ for a = 0
    let target = SERIES_EPS * reference;
    let mut t = 1.0; // |b|^k / k!
    let mut r = 1.0 / a; // (2k)! / a^(2k+1); +∞ for a = 0
    for k in 1..=KMAX {
        t *= bb * RECIP[k];
        r *= ((2 * k - 1) * (2 * k)) as f64 * inv_a2;
        if t * r.min(RECIP[2 * k + 1]) <= target {
            return k.saturating_sub(1).max(1);
        }
    }
    KMAX
}

/// Σ_{k=1}^{K} (−b)^k/k!·M_{2k}(a), a ≥ 0, K ≤ KMAX.
///
/// Only even moments are needed, so the recurrences take two steps at a time (one dependent
/// multiply-add per term instead of two):
/// upward (a > 2K) `M_n = [n(n−1)·M_{n−2} − e^{−a}(n + a)]/a²` from M_0 = φ1(a);
/// downward (a ≤ 2K) `M_{n−2} = [a²·M_n + e^{−a}(n + a)]/(n(n−1))` from the series value of
/// M_{2K}, with the sum taken by Horner in (−b)/k alongside.
fn series_tail(a: f64, b: f64, k_terms: usize) -> f64 {
    let ea = (-a).exp();
    let nb = -b;
    let n_max = 2 * k_terms;
    if a > n_max as f64 {
        let inv_a2 = 1.0 / (a * a);
        let mut m = phi1(a);
        let mut c = 1.0;
        let mut sum = 0.0;
        for (i, &recip_k) in RECIP[1..=k_terms].iter().enumerate() {
            let n = (2 * i + 2) as f64;
            m = (n * (n - 1.0) * m - ea * (n + a)) * inv_a2;
            c *= nb * recip_k;
            sum += c * m;
        }
        return sum;
    }
    // M_N = e^{−a}·Σ_j a^j/((N+1)…(N+1+j)); a ≤ N ≤ 40, so the terms fall below 1e-17 of
    // the sum well before N + 1 + j reaches 511.
    let mut term = RECIP[n_max + 1];
    let mut sum = term;
    for j in 1..(RECIP.len() - n_max - 1) {
        term *= a * RECIP[n_max + 1 + j];
        sum += term;
        if term <= SERIES_EPS * sum {
            break;
        }
    }
    let a2 = a * a;
    let mut m = ea * sum;
    let mut h = m;
    for k in (1..k_terms).rev() {
        // From M_{2k+2} to M_{2k}.
        let n = 2 * k + 2;
        m = (a2 * m + ea * (a + n as f64)) * (RECIP[n] * RECIP[n - 1]);
        h = m + nb * RECIP[k + 1] * h;
    }
    nb * h
}

/// Ψ by the b-series (|b| small against max(1, a)).
fn series_psi(a: f64, b: f64) -> f64 {
    let m0 = phi1(a);
    let k = series_terms(a, b, 0.5 * m0);
    m0 + series_tail(a, b, k)
}

/// 1 − Ψ by the b-series, for a ≤ 1 and |b| ≤ 0.1.
fn series_one_minus_psi(a: f64, b: f64) -> f64 {
    // 1 − M_0 = 1 − φ1(a) = a/2 − a²/6 + a³/24 − …: Horner to a¹¹ (truncation < 1e-17
    // relative) for a ≤ 0.1; above, 1 − φ1(a) directly loses at most a factor 20 (≤ 3e-15).
    let q0 = if a <= 0.1 {
        let mut h = 0.0;
        for &c in Q0_COEFFS.iter().rev() {
            h = c - a * h;
        }
        a * h
    } else {
        1.0 - phi1(a)
    };
    if b == 0.0 {
        return q0;
    }
    // 1 − Ψ ≥ (a/2 + b/3)/2 on this branch (1 − e^{−K} ≥ K/2 for K ≤ 1).
    let reference = 0.5 * (0.5 * a + b / 3.0);
    let k = series_terms(a, b, reference.max(f64::MIN_POSITIVE));
    q0 - series_tail(a, b, k)
}

#[cfg(test)]
mod tests {
    use super::super::testutil::{reference_rows, rel};
    use super::*;

    #[test]
    fn psi_and_parts_match_40_digit_values() {
        let rows = reference_rows("psi");
        assert!(rows.len() > 500, "fixture has the (a, b) sweep");
        let mut worst = [0.0_f64; 3];
        let mut at = [(0.0, 0.0); 3];
        for r in rows {
            let (a, b) = (r[0], r[1]);
            let p = PsiParts::new(a, b);
            let errs = [
                rel(psi(a, b), r[2]).max(rel(p.psi, r[2])),
                rel(p.one_minus_psi, r[3]),
                rel(p.psi_minus_zeta, r[4]),
            ];
            for i in 0..3 {
                if errs[i] > worst[i] {
                    worst[i] = errs[i];
                    at[i] = (a, b);
                }
            }
            assert!(rel(p.zeta, (-(a + b)).exp()) < 1e-15);
        }
        eprintln!("psi worst relative errors (Ψ, 1−Ψ, Ψ−ζ): {worst:?} at {at:?}");
        for i in 0..3 {
            assert!(
                worst[i] <= 1e-12,
                "part {i}: worst relative error {:e} at {:?}",
                worst[i],
                at[i]
            );
        }
    }

    #[test]
    fn psi_edge_inputs_never_panic() {
        assert_eq!(psi(0.0, 0.0), 1.0);
        assert!(psi(f64::NAN, 1.0).is_nan());
        assert!(psi(1.0, f64::NAN).is_nan());
        assert_eq!(psi(f64::INFINITY, 1.0), 0.0);
        assert_eq!(psi(1.0, f64::INFINITY), 0.0);
        assert_eq!(psi(f64::INFINITY, 0.0), 0.0);
        for (a, b) in [(1e300, 1e300), (0.0, 1e300), (1e300, -4e299), (800.0, 1.0)] {
            let v = psi(a, b);
            assert!(v.is_finite() && v >= 0.0, "psi({a}, {b}) = {v}");
            let p = PsiParts::new(a, b);
            assert!(p.one_minus_psi.is_finite() && p.psi_minus_zeta >= 0.0);
        }
        // Outside the domain: evaluated, no panic.
        let _ = psi(-1.0, 0.2);
        let _ = psi(1.0, -3.0);
        let _ = psi(1.0, f64::NEG_INFINITY);
        let _ = PsiParts::new(-1.0, -1.0);
    }
    #[test]
    fn thin_parts_agree_with_the_b_series_and_quadrature() {
        // Random thin pieces across the three degree tiers and their boundaries.
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0.0f64;
        for i in 0..20_000 {
            let s = match i % 4 {
                0 => 10f64.powf(-14.0 * next()),
                1 => {
                    [0.02, 0.05, 0.1, 0.25][(next() * 4.0) as usize % 4]
                        * (1.0 + 1e-9 * (next() - 0.5))
                }
                2 => 0.3 * next(),
                _ => next(),
            };
            // κ_f, κ_b ≥ 0 with max(a, a + 2b) = s.
            let (kf, kb) = if next() < 0.5 {
                (s, s * next())
            } else {
                (s * next(), s)
            };
            let (a, b) = (kf, 0.5 * (kb - kf));
            let Some((t, z)) = thin_parts(a, b) else {
                panic!("({a}, {b}) is thin");
            };
            let rz = -(-(a + b)).exp_m1();
            worst = worst.max(((z - rz) / rz).abs());
            let r = if a.max(a + 2.0 * b) <= 1.0 && b.abs() <= 0.1 {
                series_one_minus_psi(a, b)
            } else {
                // 40-point Gauss–Legendre of 1 − e^{−g}, with expm1: ample for g ≤ 1.
                gauss_one_minus_psi(a, b)
            };
            worst = worst.max(((t - r) / r).abs());
        }
        assert!(worst < 1e-13, "worst relative difference {worst:e}");
    }

    /// ∫₀¹ −expm1(−(au + bu²)) du by composite 8-point Gauss–Legendre on 8 panels.
    fn gauss_one_minus_psi(a: f64, b: f64) -> f64 {
        const X: [f64; 4] = [
            0.183_434_642_495_649_8,
            0.525_532_409_916_329,
            0.796_666_477_413_626_7,
            0.960_289_856_497_536_3,
        ];
        const W: [f64; 4] = [
            0.362_683_783_378_362,
            0.313_706_645_877_887_3,
            0.222_381_034_453_374_5,
            0.101_228_536_290_376_3,
        ];
        let mut sum = 0.0;
        for p in 0..8 {
            let (lo, h) = (p as f64 / 8.0, 1.0 / 8.0);
            for (x, w) in X.iter().zip(&W) {
                for u in [lo + h * (1.0 - x) / 2.0, lo + h * (1.0 + x) / 2.0] {
                    sum += w * h / 2.0 * -(-(a * u + b * u * u)).exp_m1();
                }
            }
        }
        sum
    }
    #[test]
    fn midpoint_degrees_hold_their_tiers() {
        // Each tier's degree against composite Gauss–Legendre, over pieces up to the top of
        // the tier (where the truncation is largest) and down to tiny depths.
        let mut seed = 11u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        macro_rules! tier {
            ($smax:expr, $d:literal) => {{
                let mut worst = 0.0f64;
                for _ in 0..20_000 {
                    let s = $smax * (1.0 - 0.9 * next()).max(1e-12_f64.max(next().powi(8)));
                    let (kf, kb) = if next() < 0.5 {
                        (s, s * next())
                    } else {
                        (s * next(), s)
                    };
                    let (a, b) = (kf, 0.5 * (kb - kf));
                    let r = gauss_one_minus_psi(a, b);
                    worst = worst.max(((mid_parts::<$d>(a, b).0 - r) / r).abs());
                }
                assert!(worst < 1e-13, "s ≤ {}, D = {}: {worst:e}", $smax, $d);
            }};
        }
        tier!(0.02, 5);
        tier!(0.05, 6);
        tier!(0.1, 7);
        tier!(0.25, 8);
        tier!(1.0, 14);
    }
}
