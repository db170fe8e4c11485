//! Test helpers: the 40-digit reference fixture, relative errors, Gauss–Legendre rules and
//! the brute-force segment integral used as the oracle for piecewise integration.

use crate::tf::Pwl;

/// The committed reference values (scripts/optics_reference.py).
const REFERENCE: &str = include_str!("../../../fixtures/render/optics_reference.txt");

/// The numeric fields of every fixture row of `kind`.
pub(crate) fn reference_rows(kind: &str) -> Vec<Vec<f64>> {
    REFERENCE
        .lines()
        .filter(|l| l.split_whitespace().next() == Some(kind))
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|v| v.parse::<f64>().expect("fixture numbers parse"))
                .collect()
        })
        .collect()
}

/// |x − r| / |r| (|x − r| when r = 0).
pub(crate) fn rel(x: f64, r: f64) -> f64 {
    if r == 0.0 {
        (x - r).abs()
    } else {
        ((x - r) / r).abs()
    }
}

/// Nodes and weights of the n-point Gauss–Legendre rule on [0, 1] (Newton on P_n).
pub(crate) fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let nf = n as f64;
    (0..n)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let kf = k as f64;
                    let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                    p0 = p1;
                    p1 = p2;
                }
                dp = nf * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-17 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            (0.5 * (1.0 - x), 0.5 * w)
        })
        .collect()
}

/// E and T of the true integral along a segment of length `len` where the opacity scalar
/// goes linearly from so[0] to so[1] and the colour scalar from sc[0] to sc[1]:
/// κ = absorb·opacity(s_o), g = color(s_c)·κ. Composite Gauss–Legendre (`order` points on
/// `sub` equal subintervals of each kink-free interval; the kinks are found here directly,
/// from every control point, not by the code under test), with the optical depth
/// accumulated exactly (κ is linear between nodes of one kink-free interval).
#[allow(clippy::too_many_arguments)]
pub(crate) fn brute_force(
    color: &Pwl<3>,
    opacity: &Pwl<1>,
    absorb: f64,
    so: [f64; 2],
    sc: [f64; 2],
    len: f64,
    order: usize,
    sub: usize,
) -> ([f64; 3], f64) {
    let mut cuts = vec![0.0, 1.0];
    for (xs, s) in [(opacity.xs(), so), (color.xs(), sc)] {
        if s[1] != s[0] {
            for &x in xs {
                let u = (x - s[0]) / (s[1] - s[0]);
                if u > 0.0 && u < 1.0 {
                    cuts.push(u);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let kappa = |u: f64| absorb * opacity.eval(so[0] + u * (so[1] - so[0]))[0].max(0.0);
    let lum = |u: f64| color.eval(sc[0] + u * (sc[1] - sc[0]));
    let rule = gauss_legendre(order);
    let mut depth = 0.0; // optical depth from the front to the start of the subinterval
    let mut e = [0.0; 3];
    for w in cuts.windows(2) {
        let h = (w[1] - w[0]) / sub as f64;
        for j in 0..sub {
            let u0 = w[0] + j as f64 * h;
            // κ is linear on [u0, u0 + h]: its values there come from the ends.
            let (k0, k1) = (kappa(u0), kappa(u0 + h));
            for &(x, wt) in &rule {
                let u = u0 + x * h;
                let ku = k0 + x * (k1 - k0);
                let d = depth + len * h * x * (k0 + 0.5 * x * (k1 - k0));
                let g = lum(u);
                let f = wt * h * len * ku * (-d).exp();
                for c in 0..3 {
                    e[c] += g[c] * f;
                }
            }
            depth += len * h * 0.5 * (k0 + k1);
        }
    }
    (e, (-depth).exp())
}

/// A colour TF with 5 points and an opacity TF with 6 (kinks, a peak, flat parts, zero ends).
pub(crate) fn kinked() -> (Pwl<3>, Pwl<1>) {
    let color = Pwl::new(
        vec![0.0, 0.2, 0.45, 0.7, 1.0],
        vec![
            [0.1, 0.0, 1.0],
            [0.9, 0.3, 0.2],
            [0.2, 1.0, 0.0],
            [1.0, 1.0, 1.0],
            [0.0, 0.5, 0.3],
        ],
    )
    .expect("valid colour TF");
    let opacity = Pwl::new(
        vec![0.1, 0.3, 0.35, 0.6, 0.8, 0.9],
        vec![[0.0], [2.0], [0.5], [0.5], [4.0], [0.0]],
    )
    .expect("valid opacity TF");
    (color, opacity)
}
