//! The kernels written as sums of cosines, with their closed-form antiderivatives.
//!
//! The ripple ½(1 + cos as)·½(1 + cos(bs + φ)), a = π/L, b = Fπ/L, expands by the product
//! formula to
//!
//! ¼ + ¼ cos(as) + ¼ cos(bs + φ) + ⅛ cos((a + b)s + φ) + ⅛ cos((b − a)s + φ),
//!
//! so its antiderivative is a sum of sines, exact on every piece, and a window sum of
//! T_j·k((j − m)h) is a sum of running sums of T_j·e^{iωjh} (what `fast` keeps). Terms with
//! ω = 0 (F = 1) are folded into the constant.

use super::options::Kernel;

/// At most four waves (the ripple); the box has none.
#[derive(Copy, Clone, Debug)]
pub(crate) struct Terms {
    /// The half-length.
    pub l: f64,
    /// The constant part.
    pub c0: f64,
    /// (c, ω, φ) of each c·cos(ωs + φ).
    pub waves: [(f64, f64, f64); 4],
    /// How many waves.
    pub n: usize,
}

impl Terms {
    pub fn new(kernel: Kernel, l: f64) -> Self {
        let mut t = Self {
            l,
            c0: 0.0,
            waves: [(0.0, 0.0, 0.0); 4],
            n: 0,
        };
        match kernel {
            Kernel::Box => t.c0 = 1.0,
            Kernel::Ripple { phase, freq } => {
                let a = std::f64::consts::PI / l;
                let b = freq * a;
                t.c0 = 0.25;
                for (c, w, p) in [
                    (0.25, a, 0.0),
                    (0.25, b, phase),
                    (0.125, a + b, phase),
                    (0.125, b - a, phase),
                ] {
                    if w == 0.0 {
                        t.c0 += c * p.cos();
                    } else {
                        t.waves[t.n] = (c, w, p);
                        t.n += 1;
                    }
                }
            }
        }
        t
    }

    /// An antiderivative K(s).
    fn antiderivative(&self, s: f64) -> f64 {
        let mut k = self.c0 * s;
        for &(c, w, p) in &self.waves[..self.n] {
            k += c * (w * s + p).sin() / w;
        }
        k
    }

    /// ∫ₐᵇ k(s) ds, exact but for rounding.
    #[inline]
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        if self.n == 0 {
            self.c0 * (b - a)
        } else {
            self.antiderivative(b) - self.antiderivative(a)
        }
    }

    /// ∫ over [−L, L].
    pub fn full(&self) -> f64 {
        self.integral(-self.l, self.l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// k(s) from the product form.
    fn value(kernel: Kernel, l: f64, s: f64) -> f64 {
        match kernel {
            Kernel::Box => 1.0,
            Kernel::Ripple { phase, freq } => {
                let a = std::f64::consts::PI / l;
                0.25 * (1.0 + (a * s).cos()) * (1.0 + (freq * a * s + phase).cos())
            }
        }
    }

    /// Composite Simpson on [a, b] with `n` (even) intervals.
    fn simpson(kernel: Kernel, l: f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let k = |s| value(kernel, l, s);
        let mut s = k(a) + k(b);
        for i in 1..n {
            s += k(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }

    #[test]
    fn the_closed_form_integral_matches_quadrature_of_the_product_form() {
        for kernel in [
            Kernel::Box,
            Kernel::Ripple {
                phase: 0.7,
                freq: 4.0,
            },
            Kernel::Ripple {
                phase: -2.0,
                freq: 1.0,
            },
            Kernel::Ripple {
                phase: 3.0,
                freq: 2.5,
            },
        ] {
            let t = Terms::new(kernel, 1.7);
            for (a, b) in [(-1.7, 1.7), (-0.3, 0.9), (0.2, 0.2001), (-1.7, -1.0)] {
                let want = simpson(kernel, 1.7, a, b, 4000);
                let got = t.integral(a, b);
                assert!(
                    (got - want).abs() < 1e-11,
                    "{kernel:?} [{a}, {b}]: {got} vs {want}"
                );
            }
        }
    }

    #[test]
    fn the_ripple_area_is_l_over_two_plus_its_phase_term() {
        // ∫ over [−L, L] of the expansion: ¼·2L from the constant, and the wave of
        // frequency b − a = 0 when F = 1 adds ⅛·cos φ·2L; the others integrate to 0 over
        // whole periods when F is an integer ≥ 2.
        let l = 2.0;
        let t = Terms::new(
            Kernel::Ripple {
                phase: 0.4,
                freq: 3.0,
            },
            l,
        );
        assert!((t.full() - 0.5 * l).abs() < 1e-14);
        let t1 = Terms::new(
            Kernel::Ripple {
                phase: 0.4,
                freq: 1.0,
            },
            l,
        );
        assert!((t1.full() - (0.5 * l + 0.25 * l * 0.4f64.cos())).abs() < 1e-14);
    }
}
