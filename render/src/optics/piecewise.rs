//! Piecewise-linear transfer functions: split a segment at every control point that a
//! scalar crosses and integrate each piece exactly (as Williams, Max, Stein 1998 do, and
//! VTK's `vtkUnstructuredGridPartialPreIntegration`).
//!
//! The opacity scalar s_o and the colour scalar s_c are both linear along the segment
//! (they may be different fields). A control point c_k of the opacity TF is crossed at
//! u_k = (c_k − s_o,f)/(s_o,b − s_o,f) when it lies strictly between the two ends, and
//! likewise for the colour TF in s_c. Between consecutive crossings (of either TF) both
//! κ = absorb·opacity(s_o) and L = color(s_c) are linear in u, so [`super::linear`] is exact
//! on each piece; the pieces are composed front to back. This is exact for piecewise-linear
//! TFs (Williams, Max & Stein 1998).
//!
//! Implementation: two binary searches per TF find the first and last crossed control
//! points; the crossings of the two TFs are then merged on the fly, walking each TF forwards
//! (s_b > s_f) or backwards (s_b < s_f); no buffer, so any number of control points is
//! handled without allocation. The TF's own value is used at its own crossings, and the
//! other TF is evaluated on the interval the walk is in (so the values stay on one linear
//! piece despite rounding of u). s_f = s_b (or a non-finite difference) means no crossing.
//! Zero-length pieces (two crossings at the same u) are skipped, and the walk stops once the
//! transmittance is 0.
//!
//! Opacity values are clamped to ≥ 0 at the control points when the table is built
//! (`Material::Transfer` requires ≥ 0; with clamped points the interpolant is ≥ 0 too).

use super::Segment;
use crate::tf::Pwl;

/// One transfer function, flattened for the walk: abscissae and values.
#[derive(Clone, Debug)]
pub(crate) struct Table<const N: usize> {
    pub xs: Vec<f64>,
    pub ys: Vec<[f64; N]>,
    /// slope[j] = (ys[j] − ys[j−1]) / (xs[j] − xs[j−1]) (slope[0] unused).
    slope: Vec<[f64; N]>,
}

impl<const N: usize> Table<N> {
    /// The table of `f` with every value mapped by `map`.
    pub fn from_pwl(f: &Pwl<N>, map: impl Fn([f64; N]) -> [f64; N]) -> Self {
        let xs = f.xs().to_vec();
        let ys: Vec<[f64; N]> = f.ys().iter().map(|&y| map(y)).collect();
        let slope = (0..xs.len())
            .map(|j| {
                if j == 0 {
                    [0.0; N]
                } else {
                    let inv = 1.0 / (xs[j] - xs[j - 1]);
                    std::array::from_fn(|c| (ys[j][c] - ys[j - 1][c]) * inv)
                }
            })
            .collect();
        Self { xs, ys, slope }
    }

    /// The value at `s` on interval `j` (between xs[j−1] and xs[j]; 0 and n are the
    /// constant ends).
    #[inline]
    pub fn value_in(&self, j: usize, s: f64) -> [f64; N] {
        let n = self.xs.len();
        if j == 0 {
            return self.ys[0];
        }
        if j >= n {
            return self.ys[n - 1];
        }
        let d = s - self.xs[j - 1];
        let (y0, k) = (self.ys[j - 1], self.slope[j]);
        std::array::from_fn(|c| y0[c] + d * k[c])
    }

    /// The value at `s` (a NaN gives the first value, as [`Pwl::eval`]).
    #[inline]
    pub fn eval(&self, s: f64) -> [f64; N] {
        self.value_in(self.xs.partition_point(|&x| x <= s), s)
    }

    /// Bytes held on the heap.
    pub fn heap_bytes(&self) -> usize {
        self.xs.capacity() * std::mem::size_of::<f64>()
            + (self.ys.capacity() + self.slope.capacity()) * std::mem::size_of::<[f64; N]>()
    }
}

/// ∫₀¹ κ du along a segment whose scalar is linear, exactly, from the running integral
/// I(s) = ∫_{x_0}^{s} κ of a piecewise-linear κ (constant beyond its ends).
#[derive(Clone, Debug)]
pub(crate) struct MeanKappa {
    kappa: Table<1>,
    /// I at the control points.
    cum: Vec<f64>,
}

impl MeanKappa {
    pub fn new(kappa: &Table<1>) -> Self {
        let mut cum = Vec::with_capacity(kappa.xs.len());
        let mut acc = 0.0;
        for k in 0..kappa.xs.len() {
            if k > 0 {
                acc +=
                    0.5 * (kappa.xs[k] - kappa.xs[k - 1]) * (kappa.ys[k][0] + kappa.ys[k - 1][0]);
            }
            cum.push(acc);
        }
        Self {
            kappa: kappa.clone(),
            cum,
        }
    }

    /// I(s) with s on interval j.
    #[inline]
    fn running(&self, j: usize, s: f64) -> f64 {
        let xs = &self.kappa.xs;
        let n = xs.len();
        if j == 0 {
            return (s - xs[0]) * self.kappa.ys[0][0];
        }
        let (x0, k0) = (xs[j - 1], self.kappa.ys[j - 1][0]);
        let d = s - x0;
        if j >= n {
            return self.cum[n - 1] + d * k0;
        }
        self.cum[j - 1] + 0.5 * d * (k0 + self.kappa.value_in(j, s)[0])
    }

    /// The mean extinction along a segment whose scalar goes linearly from s[0] to s[1]
    /// (finite). Within one TF interval it is the mean of the end values (no cancellation);
    /// across control points, (I(s_b) − I(s_f))/(s_b − s_f).
    #[inline]
    pub fn mean(&self, s: [f64; 2]) -> f64 {
        let xs = &self.kappa.xs;
        let (jf, jb) = (
            xs.partition_point(|&x| x <= s[0]),
            xs.partition_point(|&x| x <= s[1]),
        );
        if jf == jb {
            return 0.5 * (self.kappa.value_in(jf, s[0])[0] + self.kappa.value_in(jb, s[1])[0]);
        }
        ((self.running(jb, s[1]) - self.running(jf, s[0])) / (s[1] - s[0])).max(0.0)
    }

    pub fn heap_bytes(&self) -> usize {
        self.kappa.heap_bytes() + self.cum.capacity() * std::mem::size_of::<f64>()
    }
}

/// The crossings of one TF by a scalar going from `s0` to `s1`, in walking order.
struct Walk {
    s0: f64,
    ds: f64,
    /// 1/ds (only computed when something is crossed).
    inv_ds: f64,
    /// The interval the walk is in (see [`Table::value_in`]).
    interval: usize,
    /// The interval of the back end.
    end_interval: usize,
    remaining: usize,
    ascending: bool,
}

impl Walk {
    #[inline]
    fn new(xs: &[f64], s0: f64, s1: f64) -> Self {
        let ds = s1 - s0;
        if ds > 0.0 && ds.is_finite() {
            let lo = xs.partition_point(|&x| x <= s0);
            let hi = xs.partition_point(|&x| x < s1);
            Self {
                s0,
                ds,
                inv_ds: if hi > lo { 1.0 / ds } else { 0.0 },
                interval: lo,
                end_interval: hi,
                remaining: hi.saturating_sub(lo),
                ascending: true,
            }
        } else if ds < 0.0 && ds.is_finite() {
            let hi = xs.partition_point(|&x| x < s0);
            let lo = xs.partition_point(|&x| x <= s1);
            Self {
                s0,
                ds,
                inv_ds: if hi > lo { 1.0 / ds } else { 0.0 },
                interval: hi,
                end_interval: lo,
                remaining: hi.saturating_sub(lo),
                ascending: false,
            }
        } else {
            Self {
                s0,
                ds,
                inv_ds: 0.0,
                interval: xs.partition_point(|&x| x <= s0),
                end_interval: xs.partition_point(|&x| x <= s1),
                remaining: 0,
                ascending: true,
            }
        }
    }

    /// The index of the next crossed control point.
    #[inline]
    fn next_index(&self) -> usize {
        if self.ascending {
            self.interval
        } else {
            self.interval - 1
        }
    }

    /// The parameter of the next crossing (+∞ when there is none).
    #[inline]
    fn next_u(&self, xs: &[f64]) -> f64 {
        if self.remaining == 0 {
            f64::INFINITY
        } else {
            // Multiplying by a positive (negative) constant keeps the order: u is monotone.
            (xs[self.next_index()] - self.s0) * self.inv_ds
        }
    }

    #[inline]
    fn advance(&mut self) {
        self.remaining -= 1;
        if self.ascending {
            self.interval += 1;
        } else {
            self.interval -= 1;
        }
    }
}

/// A transfer-function material prepared for segment integrals: κ = absorb·opacity at the
/// opacity control points, luminance at the colour control points.
#[derive(Clone, Debug)]
pub(crate) struct TransferTables {
    pub kappa: Table<1>,
    pub color: Table<3>,
}

impl TransferTables {
    pub fn new(color: &Pwl<3>, opacity: &Pwl<1>, absorb: f64) -> Self {
        Self {
            kappa: Table::from_pwl(opacity, |[o]| [absorb * o.max(0.0)]),
            color: Table::from_pwl(color, |c| c),
        }
    }

    /// Walks the segment's pieces front to back, calling `piece(L_f, L_b, κ_f, κ_b, du)` for
    /// each (du = the piece's fraction of the segment, > 0) until it returns `false`.
    #[inline]
    pub fn for_each_piece(
        &self,
        so: [f64; 2],
        sc: [f64; 2],
        mut piece: impl FnMut([f64; 3], [f64; 3], f64, f64, f64) -> bool,
    ) {
        let (kx, cx) = (&self.kappa.xs, &self.color.xs);
        let mut wo = Walk::new(kx, so[0], so[1]);
        let mut wc = Walk::new(cx, sc[0], sc[1]);
        let mut u0 = 0.0;
        let mut k0 = self.kappa.value_in(wo.interval, so[0])[0];
        let mut l0 = self.color.value_in(wc.interval, sc[0]);
        loop {
            let (uo, uc) = (wo.next_u(kx), wc.next_u(cx));
            let u1 = uo.min(uc);
            if u1.partial_cmp(&1.0) != Some(std::cmp::Ordering::Less) {
                break;
            }
            let k1 = if uo <= uc {
                let k = self.kappa.ys[wo.next_index()][0];
                wo.advance();
                k
            } else {
                self.kappa.value_in(wo.interval, so[0] + u1 * wo.ds)[0]
            };
            let l1 = if uc <= uo {
                let l = self.color.ys[wc.next_index()];
                wc.advance();
                l
            } else {
                self.color.value_in(wc.interval, sc[0] + u1 * wc.ds)
            };
            if u1 > u0 && !piece(l0, l1, k0, k1, u1 - u0) {
                return;
            }
            (u0, k0, l0) = (u1.max(u0), k1, l1);
        }
        let k1 = self.kappa.value_in(wo.end_interval, so[1])[0];
        let l1 = self.color.value_in(wc.end_interval, sc[1]);
        piece(l0, l1, k0, k1, 1.0 - u0);
    }

    /// The segment integral with `integral(L_f, L_b, κ_f, κ_b, len)` on each piece, composed
    /// front to back.
    #[inline]
    pub fn integrate(
        &self,
        so: [f64; 2],
        sc: [f64; 2],
        len: f64,
        integral: impl Fn([f64; 3], [f64; 3], f64, f64, f64) -> Segment,
    ) -> Segment {
        let mut acc = Segment::EMPTY;
        if len.is_nan() || len <= 0.0 {
            return acc;
        }
        let len = len.min(f64::MAX);
        self.for_each_piece(so, sc, |lf, lb, kf, kb, du| {
            acc = acc.then(integral(lf, lb, kf, kb, du * len));
            acc.transmittance > 0.0
        });
        acc
    }

    /// ∫₀¹ κ du along a segment whose opacity scalar goes from so[0] to so[1] (the colour is
    /// not needed: the colour scalar is taken constant), and ∫₀¹ L·κ du with the colour scalar
    /// `sc`.
    pub fn mean_kappa_and_glow(&self, so: [f64; 2], sc: [f64; 2]) -> (f64, [f64; 3]) {
        let mut k = 0.0;
        let mut g = [0.0; 3];
        self.for_each_piece(so, sc, |lf, lb, kf, kb, du| {
            k += 0.5 * du * (kf + kb);
            for c in 0..3 {
                // ∫₀¹ (L_f(1−v) + L_b v)(κ_f(1−v) + κ_b v) dv
                g[c] += du * ((lf[c] * kf + lb[c] * kb) / 3.0 + (lf[c] * kb + lb[c] * kf) / 6.0);
            }
            true
        });
        (k, g)
    }

    /// Glow per unit length and extinction at one point.
    #[inline]
    pub fn point(&self, so: f64, sc: f64) -> ([f64; 3], f64) {
        let k = self.kappa.eval(so)[0];
        let l = self.color.eval(sc);
        ([l[0] * k, l[1] * k, l[2] * k], k)
    }

    /// True when κ = 0 for every opacity scalar in [lo, hi].
    pub fn is_empty_over(&self, lo: f64, hi: f64) -> bool {
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        if lo.is_nan() || hi.is_nan() {
            return false;
        }
        let xs = &self.kappa.xs;
        let (i, j) = (
            xs.partition_point(|&x| x < lo),
            xs.partition_point(|&x| x <= hi),
        );
        self.kappa.eval(lo)[0] == 0.0
            && self.kappa.eval(hi)[0] == 0.0
            && self.kappa.ys[i..j.max(i)].iter().all(|y| y[0] == 0.0)
    }

    pub fn heap_bytes(&self) -> usize {
        self.kappa.heap_bytes() + self.color.heap_bytes()
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)] // channels index several arrays at once
mod tests {
    use super::super::linear::linear;
    use super::super::testutil::{brute_force, kinked, rel};
    use super::*;

    fn check(t: &TransferTables, c: &Pwl<3>, o: &Pwl<1>, so: [f64; 2], sc: [f64; 2], len: f64) {
        let s = t.integrate(so, sc, len, linear);
        let (e, tr) = brute_force(c, o, 1.5, so, sc, len, 20, 64);
        for ch in 0..3 {
            let err = (s.emitted[ch] - e[ch]).abs() / e[ch].abs().max(1e-300);
            assert!(
                err < 1e-11 || (s.emitted[ch] - e[ch]).abs() < 1e-15,
                "so {so:?} sc {sc:?} len {len}: channel {ch} {} vs {} ({err:e})",
                s.emitted[ch],
                e[ch]
            );
        }
        assert!(
            rel(s.transmittance, tr) < 1e-12,
            "T {} vs {tr}",
            s.transmittance
        );
    }

    #[test]
    fn piecewise_is_exact_against_quadrature() {
        let (c, o) = kinked();
        let t = TransferTables::new(&c, &o, 1.5);
        let cases: &[([f64; 2], [f64; 2], f64)] = &[
            // Same scalar, across every kink, both directions.
            ([-0.1, 1.2], [-0.1, 1.2], 0.7),
            ([1.2, -0.1], [1.2, -0.1], 0.7),
            // Two fields, reversed against each other.
            ([0.05, 0.95], [0.9, 0.1], 2.0),
            ([0.85, 0.12], [0.0, 1.0], 0.3),
            // s_f = s_b in one or both.
            ([0.5, 0.5], [0.1, 0.9], 1.0),
            ([0.32, 0.32], [0.6, 0.6], 4.0),
            // Breakpoints exactly at an end (0.3 and 0.8 are control points; 0.45 and 0.7 too).
            ([0.3, 0.8], [0.45, 0.7], 1.0),
            ([0.8, 0.3], [0.7, 0.45], 1.0),
            // Thick and thin.
            ([0.2, 0.85], [0.3, 0.5], 40.0),
            ([0.2, 0.85], [0.3, 0.5], 1e-7),
            // Outside the TF range (constant ends).
            ([-5.0, -1.0], [2.0, 3.0], 1.0),
            ([1.5, 0.85], [-3.0, 0.25], 1.0),
        ];
        for &(so, sc, len) in cases {
            check(&t, &c, &o, so, sc, len);
        }
    }

    #[test]
    fn walk_handles_nan_and_infinite_scalars() {
        let (c, o) = kinked();
        let t = TransferTables::new(&c, &o, 1.0);
        for so in [
            [f64::NAN, 0.5],
            [0.5, f64::NAN],
            [f64::NEG_INFINITY, 0.5],
            [0.2, f64::INFINITY],
        ] {
            let s = t.integrate(so, [0.3, f64::NAN], 1.0, linear);
            assert!(s.transmittance.is_finite() && s.emitted.iter().all(|v| v.is_finite()));
        }
        // NaN scalars take the first control point's value, as Pwl::eval.
        assert_eq!(t.point(f64::NAN, f64::NAN), ([0.0; 3], 0.0));
    }

    #[test]
    fn running_integral_matches_the_walk() {
        let (c, o) = kinked();
        let t = TransferTables::new(&c, &o, 1.5);
        let m = MeanKappa::new(&t.kappa);
        for s in [
            [0.0, 1.0],
            [1.0, 0.0],
            [0.32, 0.33],
            [0.3, 0.35],
            [0.5, 0.5],
            [0.3, 0.3],
            [-2.0, 0.95],
            [1.4, 0.05],
            [0.85, 0.85 + 1e-12],
        ] {
            let (walk, _) = t.mean_kappa_and_glow(s, s);
            let run = m.mean(s);
            assert!(
                (run - walk).abs() <= 1e-13 * walk.abs().max(1e-3),
                "{s:?}: {run} vs {walk}"
            );
        }
    }

    #[test]
    fn empty_ranges() {
        let (c, o) = kinked();
        let t = TransferTables::new(&c, &o, 1.0);
        assert!(t.is_empty_over(-3.0, 0.1));
        assert!(t.is_empty_over(0.95, 0.9));
        assert!(!t.is_empty_over(0.05, 0.11));
        assert!(!t.is_empty_over(0.0, 2.0));
        assert!(!t.is_empty_over(f64::NAN, 0.0));
        let zero = TransferTables::new(&c, &o, 0.0);
        assert!(zero.is_empty_over(-1.0, 2.0));
    }
}
