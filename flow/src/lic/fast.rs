//! `fast`: FastLIC (Stalling & Hege, "Fast and resolution independent line integral
//! convolution", SIGGRAPH 1995).
//!
//! A long streamline is traced through a seed (arc length M + L each way, M = 4L), resampled
//! at equal arc length h = L/n (n = ⌈2L / smallest spacing⌉, so h is at most half a
//! spacing), and the texture T_j is read at each sample (nearest grid point). The
//! convolution at sample m is the discrete window Σ_{|d|≤n} T_{m+d}·k(dh)·τ_d (τ = ½ at
//! |d| = n, the trapezoid rule), computed for every sample from prefix sums: of T_j for the
//! constant part of the kernel and of T_j·e^{iωjh} for each of the ripple's waves
//! ([`super::kernel`]), so each sample costs O(1) whatever L is. Each sample within M of the
//! seed (or any sample, on a side where the streamline really ended) adds its value to the
//! output point whose box holds it; the result is the mean over the hits.
//!
//! Seeding, deterministic at any thread count: the output points are visited in passes, on
//! the lattice of multiples of 8 first, then of 4, 2 and 1 (each finer lattice in the 7
//! classes of parities that the coarser one did not hold), and each pass in batches of 512
//! points in index order. A batch's points hit fewer than `min_hits` times when the batch
//! starts are traced in parallel, and their samples are added in the batch's order.

use glam::DVec3;
use rayon::prelude::*;

use super::kernel::Terms;
use super::options::Normalization;
use super::out::OutGrid;
use crate::field::VectorSource;
use crate::integrate::{Piece, Stop, TraceOptions, Walker};

/// Seeds per parallel batch.
const BATCH: usize = 512;
/// M / L: the length of a streamline that feeds the output, on each side.
pub(crate) const REUSE: f64 = 4.0;

/// What every streamline shares.
pub(crate) struct Fast<'a, S: VectorSource> {
    pub source: &'a S,
    pub out: &'a OutGrid,
    pub tex: &'a [f64],
    pub inside: &'a [bool],
    pub kernel: Terms,
    pub norm: Normalization,
    /// The trace options, with the budget M + L.
    pub trace: TraceOptions,
    /// Samples per half window.
    pub n: usize,
    /// The sample spacing L/n.
    pub h: f64,
    /// Cumulative window weights: `cw[k] = Σ_{d < k − n} w_d`.
    cw: Vec<f64>,
}

/// Per-task buffers, reused across streamlines.
#[derive(Default)]
struct Buf {
    back: Vec<DVec3>,
    fwd: Vec<DVec3>,
    tex: Vec<f64>,
    vox: Vec<u32>,
    p0: Vec<f64>,
    pw: Vec<[f64; 2]>,
}

/// What the passes add up.
pub(crate) struct FastResult {
    pub lic: Vec<f32>,
    pub hits: Vec<u32>,
    pub streamlines: u64,
    pub steps: u64,
}

impl<'a, S: VectorSource> Fast<'a, S> {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        source: &'a S,
        out: &'a OutGrid,
        tex: &'a [f64],
        inside: &'a [bool],
        kernel: Terms,
        norm: Normalization,
        trace: TraceOptions,
        l: f64,
    ) -> Self {
        let n = ((2.0 * l / out.min_spacing()).ceil() as usize).max(1);
        let h = l / n as f64;
        let mut cw = Vec::with_capacity(2 * n + 2);
        cw.push(0.0);
        for d in -(n as i64)..=(n as i64) {
            let tau = if d.unsigned_abs() as usize == n {
                0.5
            } else {
                1.0
            };
            let last = cw[cw.len() - 1];
            cw.push(last + tau * kernel.value(d as f64 * h));
        }
        let trace = trace.with_max_length((REUSE + 1.0) * l);
        Self {
            source,
            out,
            tex,
            inside,
            kernel,
            norm,
            trace,
            n,
            h,
            cw,
        }
    }

    /// One streamline through output point `seed`: its contributions (point, value) go to
    /// `res`. Returns the steps taken.
    fn streamline(&self, seed: usize, buf: &mut Buf, res: &mut Vec<(u32, f64)>) -> usize {
        let x = self.out.point(seed);
        let mut cur = S::Cursor::default();
        if self.source.sample(x, &mut cur).is_none() {
            return 0;
        }
        let h = self.h;
        let mut steps = 0;
        let mut stops = [Stop::Length; 2];
        for (side, sign) in [1.0, -1.0].into_iter().enumerate() {
            let pts = if side == 0 {
                &mut buf.fwd
            } else {
                &mut buf.back
            };
            pts.clear();
            let w = Walker {
                source: self.source,
                opts: self.trace,
                sign,
            };
            let mut next = 1usize;
            let (stop, n) = w.run(x, &mut cur.clone(), &mut |p: &Piece| {
                let ds = p.s1 - p.s0;
                if ds <= 0.0 || p.t1 <= 0.0 {
                    return;
                }
                let per_s = p.t1 / ds;
                loop {
                    let s = next as f64 * h;
                    if s > p.s1 {
                        break;
                    }
                    pts.push(p.at((s - p.s0) * per_s));
                    next += 1;
                }
            });
            stops[side] = stop;
            steps += n;
        }
        // The samples in order, backward end first; the seed at index `base`.
        let base = buf.back.len();
        buf.tex.clear();
        buf.vox.clear();
        let all = buf
            .back
            .iter()
            .rev()
            .chain(std::iter::once(&x))
            .chain(buf.fwd.iter());
        for &p in all {
            let b = self.out.box_of(p);
            buf.vox.push(b as u32);
            buf.tex.push(self.tex[b]);
        }
        let len = buf.tex.len();
        // Prefix sums: of T, and of T·e^{iω(j − base)h} per wave.
        let waves = &self.kernel.waves[..self.kernel.n];
        let nw = waves.len();
        buf.p0.clear();
        buf.p0.push(0.0);
        buf.pw.clear();
        buf.pw.resize((len + 1) * nw, [0.0; 2]);
        for (j, &t) in buf.tex.iter().enumerate() {
            let last = buf.p0[j];
            buf.p0.push(last + t);
            for (q, &(_, w, _)) in waves.iter().enumerate() {
                let (s, c) = (w * (j as f64 - base as f64) * h).sin_cos();
                let prev = buf.pw[j * nw + q];
                buf.pw[(j + 1) * nw + q] = [prev[0] + t * c, prev[1] + t * s];
            }
        }
        let artificial = |s: Stop| matches!(s, Stop::Length | Stop::Steps);
        let n = self.n;
        let first = if artificial(stops[1]) { n.min(base) } else { 0 };
        let last = if artificial(stops[0]) {
            (len - 1).saturating_sub(n).max(base)
        } else {
            len - 1
        };
        let full = self.cw[2 * n + 1];
        for m in first..=last {
            let v = buf.vox[m];
            if !self.inside[v as usize] {
                continue;
            }
            let lo = m.saturating_sub(n);
            let hi = (m + n).min(len - 1);
            let lo_end = m >= n && lo == m - n;
            let hi_end = hi == m + n;
            // The constant part, trapezoid-weighted at the window's ends.
            let mut s0 = buf.p0[hi + 1] - buf.p0[lo];
            if lo_end {
                s0 -= 0.5 * buf.tex[lo];
            }
            if hi_end {
                s0 -= 0.5 * buf.tex[hi];
            }
            let mut num = self.kernel.c0 * s0;
            for (q, &(c, w, phi)) in waves.iter().enumerate() {
                let a = buf.pw[(hi + 1) * nw + q];
                let b = buf.pw[lo * nw + q];
                let mut s = [a[0] - b[0], a[1] - b[1]];
                for (end, j) in [(lo_end, lo), (hi_end, hi)] {
                    if end {
                        let (sn, cs) = (w * (j as f64 - base as f64) * h).sin_cos();
                        s[0] -= 0.5 * buf.tex[j] * cs;
                        s[1] -= 0.5 * buf.tex[j] * sn;
                    }
                }
                let (sn, cs) = (phi - w * (m as f64 - base as f64) * h).sin_cos();
                num += c * (cs * s[0] - sn * s[1]);
            }
            // Window offsets lo − m ..= hi − m, as cw indices.
            let den = self.cw[hi + n + 1 - m] - self.cw[lo + n - m];
            let value = match self.norm {
                Normalization::Variable if den > 0.0 => num / den,
                Normalization::Variable => buf.tex[m],
                Normalization::Fixed => num / full,
            };
            res.push((v, value));
        }
        steps
    }

    /// All passes.
    pub fn run(&self, min_hits: u32) -> FastResult {
        let total = self.out.len();
        let mut sum = vec![0f64; total];
        let mut hits = vec![0u32; total];
        let (mut streamlines, mut steps) = (0u64, 0u64);
        for pass in passes(self.out.dims) {
            for batch in pass.chunks(BATCH) {
                let seeds: Vec<usize> = batch
                    .iter()
                    .copied()
                    .filter(|&i| self.inside[i] && hits[i] < min_hits)
                    .collect();
                let traced: Vec<(Vec<(u32, f64)>, usize)> = seeds
                    .par_iter()
                    .map_init(Buf::default, |buf, &i| {
                        let mut res = Vec::new();
                        let n = self.streamline(i, buf, &mut res);
                        (res, n)
                    })
                    .collect();
                for (res, n) in traced {
                    streamlines += 1;
                    steps += n as u64;
                    for (v, x) in res {
                        sum[v as usize] += x;
                        hits[v as usize] += 1;
                    }
                }
            }
        }
        let lic = sum
            .iter()
            .zip(&hits)
            .enumerate()
            .map(|(i, (&s, &k))| {
                if k > 0 {
                    (s / f64::from(k)) as f32
                } else if self.inside[i] {
                    self.tex[i] as f32
                } else {
                    0.0
                }
            })
            .collect();
        FastResult {
            lic,
            hits,
            streamlines,
            steps,
        }
    }
}

/// The seeding passes: the multiples of 8, then for S = 4, 2, 1 the points whose indices
/// are multiples of S but not all of 2S, one pass per parity class; each in index order.
fn passes(dims: [usize; 3]) -> Vec<Vec<usize>> {
    let [ni, nj, nk] = dims;
    let lattice = |off: [usize; 3], step: usize| {
        let mut v = Vec::new();
        for k in (off[2]..nk).step_by(step) {
            for j in (off[1]..nj).step_by(step) {
                for i in (off[0]..ni).step_by(step) {
                    v.push(i + ni * (j + nj * k));
                }
            }
        }
        v
    };
    let mut out = vec![lattice([0; 3], 8)];
    for s in [4usize, 2, 1] {
        for class in 1..8usize {
            let off = [class & 1, (class >> 1) & 1, (class >> 2) & 1].map(|b| b * s);
            out.push(lattice(off, 2 * s));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::passes;

    #[test]
    fn the_passes_visit_every_point_once() {
        let dims = [13, 9, 17];
        let mut seen = vec![0u8; 13 * 9 * 17];
        for p in passes(dims) {
            for i in p {
                seen[i] += 1;
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
    }
}
