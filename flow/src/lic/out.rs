//! The output grid: its points, and the box (nearest grid point) of any point.

use glam::DVec3;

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
}
