//! The output grid: its points, and the box (nearest grid point) of any point.

use glam::DVec3;

use crate::integrate::Piece;

/// Crossings kept on the stack per span of a curved step; a span with more is halved.
const MAX_CUTS: usize = 24;

/// A uniform grid of `dims` points from `lo` to `hi`, corners included.
#[derive(Copy, Clone, Debug)]
pub(crate) struct OutGrid {
    pub dims: [usize; 3],
    pub lo: DVec3,
    pub hi: DVec3,
    pub h: DVec3,
    inv: DVec3,
}

impl OutGrid {
    /// The grid of `dims` points over `[lo, hi]` (spacing = extent/(N − 1)), or with the
    /// given spacing (the input grid itself).
    pub fn new(dims: [usize; 3], lo: DVec3, hi: DVec3, spacing: Option<DVec3>) -> Self {
        let h = spacing.unwrap_or_else(|| {
            DVec3::from(std::array::from_fn::<f64, 3, _>(|a| {
                (hi[a] - lo[a]) / (dims[a] - 1) as f64
            }))
        });
        Self {
            dims,
            lo,
            hi,
            h,
            inv: h.recip(),
        }
    }

    pub fn len(&self) -> usize {
        self.dims.iter().product()
    }

    pub fn min_spacing(&self) -> f64 {
        self.h.min_element()
    }

    /// Coordinate `i` along `axis` (the last one is the box's side itself).
    #[inline]
    pub fn coord(&self, axis: usize, i: usize) -> f64 {
        if i + 1 == self.dims[axis] {
            self.hi[axis]
        } else {
            self.lo[axis] + i as f64 * self.h[axis]
        }
    }

    /// (i, j, k) of point `idx`.
    #[inline]
    pub fn ijk(&self, idx: usize) -> [usize; 3] {
        let [ni, nj, _] = self.dims;
        [idx % ni, (idx / ni) % nj, idx / (ni * nj)]
    }

    #[inline]
    pub fn point(&self, idx: usize) -> DVec3 {
        let [i, j, k] = self.ijk(idx);
        DVec3::new(self.coord(0, i), self.coord(1, j), self.coord(2, k))
    }

    /// The index along `axis` of the nearest grid point to coordinate `x` (clamped).
    #[inline]
    pub fn nearest(&self, axis: usize, x: f64) -> usize {
        let f = ((x - self.lo[axis]) * self.inv[axis]).round();
        if f <= 0.0 {
            0
        } else {
            (f as usize).min(self.dims[axis] - 1)
        }
    }

    /// The grid point whose box holds `p`.
    #[inline]
    pub fn box_of(&self, p: DVec3) -> usize {
        let [ni, nj, _] = self.dims;
        self.nearest(0, p.x) + ni * (self.nearest(1, p.y) + nj * self.nearest(2, p.z))
    }

    /// Splits the chord `a → b` where it crosses the planes between boxes (midway between
    /// grid points) and calls `f(t0, t1, box)` for each piece `[t0, t1] ⊂ [0, 1]` of
    /// positive length, in order. The box of a piece is that of its midpoint, so rounding in
    /// the crossing parameters can shorten or lengthen a piece but never mislabel it.
    #[inline]
    pub fn split(&self, a: DVec3, b: DVec3, mut f: impl FnMut(f64, f64, usize)) {
        let d = b - a;
        // Per axis: the index of the next plane and the parameter where it is crossed.
        let mut next = [f64::INFINITY; 3];
        let mut plane = [0f64; 3];
        for ax in 0..3 {
            if d[ax] != 0.0 {
                let i = self.nearest(ax, a[ax]) as f64;
                plane[ax] = if d[ax] > 0.0 { i + 0.5 } else { i - 0.5 };
                next[ax] = (self.lo[ax] + plane[ax] * self.h[ax] - a[ax]) / d[ax];
            }
        }
        let mut t0 = 0.0;
        loop {
            let (ax, t) = (0..3).fold((0, next[0]), |m, ax| {
                if next[ax] < m.1 {
                    (ax, next[ax])
                } else {
                    m
                }
            });
            let t1 = t.min(1.0);
            if t1 > t0 {
                let m = a + d * (0.5 * (t0 + t1));
                f(t0, t1, self.box_of(m));
                t0 = t1;
            }
            if t >= 1.0 {
                return;
            }
            plane[ax] += if d[ax] > 0.0 { 1.0 } else { -1.0 };
            next[ax] = (self.lo[ax] + plane[ax] * self.h[ax] - a[ax]) / d[ax];
        }
    }

    /// Splits the step `p` over t ∈ [0, t1] where it crosses the box boundaries, calling
    /// `f(t0, t1, box)` for each piece in order: the chord's crossings for a straight
    /// step, the cubic's (each root found by safeguarded Newton on an interval where the
    /// coordinate is monotone) for a curved one.
    pub fn split_piece(&self, p: &Piece, mut f: impl FnMut(f64, f64, usize)) {
        if p.t1 <= 0.0 {
            return;
        }
        if p.straight {
            let t1 = p.t1;
            self.split(p.a, p.end(), |a, b, bx| f(a * t1, b * t1, bx));
        } else {
            let c = p.power();
            self.split_span(p, &c, 0.0, p.t1, &mut f);
        }
    }

    fn split_span(
        &self,
        p: &Piece,
        c: &[DVec3; 4],
        ta: f64,
        tb: f64,
        f: &mut impl FnMut(f64, f64, usize),
    ) {
        let mut cuts = [0f64; MAX_CUTS];
        let mut n = 0;
        for ax in 0..3 {
            let (c0, c1, c2, c3) = (c[0][ax], c[1][ax], c[2][ax], c[3][ax]);
            let x = |t: f64| c0 + (c1 + (c2 + c3 * t) * t) * t;
            let dx = |t: f64| c1 + (2.0 * c2 + 3.0 * c3 * t) * t;
            // The interval split where the coordinate turns (roots of x').
            let mut knots = [ta, tb, tb, tb];
            let mut nk = 1;
            for r in quadratic_roots(3.0 * c3, 2.0 * c2, c1) {
                if r > ta && r < tb {
                    knots[nk] = r;
                    nk += 1;
                }
            }
            knots[..nk].sort_by(f64::total_cmp);
            knots[nk] = tb;
            for w in knots[..=nk].windows(2) {
                let (u0, u1) = (w[0], w[1]);
                let (x0, x1) = (x(u0), x(u1));
                let (lo, hi) = (x0.min(x1), x0.max(x1));
                // Planes lo_a + (k + ½)h strictly inside (lo, hi).
                let g0 = ((lo - self.lo[ax]) * self.inv[ax] - 0.5).floor() + 1.0;
                let g1 = ((hi - self.lo[ax]) * self.inv[ax] - 0.5).ceil() - 1.0;
                let mut k = g0.max(-1.0);
                while k <= g1.min(self.dims[ax] as f64) {
                    let plane = self.lo[ax] + (k + 0.5) * self.h[ax];
                    if plane > lo && plane < hi {
                        if n == MAX_CUTS {
                            let mid = 0.5 * (ta + tb);
                            self.split_span(p, c, ta, mid, f);
                            self.split_span(p, c, mid, tb, f);
                            return;
                        }
                        cuts[n] = monotone_root(&x, &dx, plane, u0, u1);
                        n += 1;
                    }
                    k += 1.0;
                }
            }
        }
        let cuts = &mut cuts[..n];
        cuts.sort_by(f64::total_cmp);
        let mut prev = ta;
        for &t in cuts.iter().chain(std::iter::once(&tb)) {
            if t > prev {
                let m = p.at(0.5 * (prev + t));
                f(prev, t, self.box_of(m));
                prev = t;
            }
        }
    }
}

/// The real roots of a·t² + b·t + c (none, one or two; a linear or constant polynomial
/// when a = 0).
fn quadratic_roots(a: f64, b: f64, c: f64) -> impl Iterator<Item = f64> {
    let mut r = [f64::NAN; 2];
    if a == 0.0 {
        if b != 0.0 {
            r[0] = -c / b;
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            // The stable form: q = −(b + sign(b)√disc)/2, roots q/a and c/q.
            let q = -0.5 * (b + disc.sqrt().copysign(b));
            r[0] = q / a;
            if q != 0.0 {
                r[1] = c / q;
            }
        }
    }
    r.into_iter().filter(|t| t.is_finite())
}

/// The t in [u0, u1] where the monotone x(t) equals `target` (x(u0), x(u1) on either side):
/// Newton steps kept inside the bracket, bisection when one would leave it.
fn monotone_root(
    x: &impl Fn(f64) -> f64,
    dx: &impl Fn(f64) -> f64,
    target: f64,
    u0: f64,
    u1: f64,
) -> f64 {
    let g0 = x(u0) - target;
    let g1 = x(u1) - target;
    let (mut lo, mut hi) = (u0, u1);
    let rising = g1 > g0;
    let mut t = if g1 != g0 {
        u0 + (u1 - u0) * (g0 / (g0 - g1))
    } else {
        0.5 * (u0 + u1)
    };
    for _ in 0..64 {
        let g = x(t) - target;
        if g == 0.0 {
            return t;
        }
        if (g < 0.0) == rising {
            lo = t;
        } else {
            hi = t;
        }
        let d = dx(t);
        let mut next = t - g / d;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (next - t).abs() <= 4.0 * f64::EPSILON * t.abs().max(1e-300) || hi - lo <= f64::EPSILON {
            return next;
        }
        t = next;
    }
    t
}
