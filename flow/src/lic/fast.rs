//! `fast`: FastLIC (Stalling & Hege, "Fast and resolution independent line integral
//! convolution", SIGGRAPH 1995), with the window integrals exact.
//!
//! A long streamline is traced through a seed (arc length up to M + L each way, see
//! Length below) and split at the box boundaries exactly as `exact` does, which makes the
//! texture along it a step function T(s) of arc length. Its running integrals
//! I₀(s) = ∫T ds and, for each wave of the ripple, I_ω(s) = ∫T·e^{iωs} ds, are kept at the
//! breakpoints (closed form on every piece). The streamline is sampled every h (at most
//! half the smallest spacing), and the convolution at sample s_m,
//!
//! ∫ T(s)·k(s − s_m) ds = c₀·ΔI₀ + Σ c·Re(e^{i(φ − ωs_m)}·ΔI_ω) over [s_m − L, s_m + L],
//!
//! costs O(1) per sample whatever L is (two pointers move along the breakpoints; one sine
//! and cosine per wave, the window's ends by rotation): the sliding window of Stalling &
//! Hege, continuous instead of sampled, so a sample at the seed gets exactly `exact`'s
//! value. Each sample with its whole window (or any sample, on a side where the
//! streamline really ended) is a hit of the output point whose box holds it; the point
//! takes the value of its nearest hit (ties to the first, in the deterministic order
//! below), so the approximation is that this sample lies up to half a box off the grid
//! point. Stalling & Hege average the hits instead, which mixes the values of neighbouring
//! streamlines into each point.
//!
//! Seeding, deterministic at any thread count: the output points are visited in passes, on
//! the lattice of multiples of 8 first, then of 4, 2 and 1 (each finer lattice in the 7
//! classes of parities that the coarser one did not hold), and each pass in batches of 128
//! points in index order. A batch's points hit fewer than `min_hits` times when the batch
//! starts are traced in parallel, and their samples are added in the batch's order.
//!
//! Length: Stalling & Hege trace a fixed M = 4L beyond the window each way. In 3D, where
//! streamlines converge, most of such a streamline runs over points already hit; here each
//! side instead goes on while it keeps finding points that still lack hits (as they were
//! when its batch started), up to 2L past the last of them (L beyond its window, for more
//! hits, nearer the points) and M = 16L at most, and feeds the output up to L before its
//! end.

use glam::DVec3;
use rayon::prelude::*;

use super::kernel::Terms;
use super::options::Normalization;
use super::out::OutGrid;
use crate::field::VectorSource;
use crate::integrate::{Piece, Stop, TraceOptions, Walker};

/// Seeds per parallel batch.
const BATCH: usize = 128;
/// M / L at most: the longest reach of a streamline that feeds the output, on each side.
pub(crate) const REUSE: f64 = 16.0;
/// How far (in L) a streamline goes on through points that already have their hits before
/// it gives up on that side.
const GRACE: f64 = 1.0;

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
    /// The sample spacing.
    pub h: f64,
    /// The kernel's half-length.
    pub l: f64,
}

/// A sample's contribution: output point, value, squared distance to the point.
type Hit = (u32, f64, f64);

/// Per-task buffers, reused across streamlines.
#[derive(Default)]
struct Buf {
    /// The box of each sample of each side, from the seed outward.
    samples: [Vec<(DVec3, u32)>; 2],
    /// Texture pieces (start, end, value) of each side, from the seed outward, in arc
    /// length from the seed.
    pieces: [Vec<(f64, f64, f64)>; 2],
    /// Breakpoints in increasing s (backward negative), the texture on each piece, and
    /// the running integrals at the breakpoints (I₀, and I_ω per wave).
    bp: Vec<f64>,
    tv: Vec<f64>,
    i0: Vec<f64>,
    iw: Vec<[f64; 2]>,
    /// (sin, cos) of ω·s at the breakpoints, per wave.
    ew: Vec<[f64; 2]>,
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
        let n = ((2.0 * l / out.min_spacing()).ceil()).max(1.0);
        Self {
            source,
            out,
            tex,
            inside,
            kernel,
            norm,
            trace: trace.with_max_length((REUSE + 1.0) * l),
            h: l / n,
            l,
        }
    }

    /// I₀ from the first breakpoint to s (in piece k), and I_ω per wave into `w`.
    #[inline]
    /// `e[q]` is (sin, cos) of ω·s for wave q.
    fn integrals(
        &self,
        buf: &Buf,
        k: usize,
        s: f64,
        e: &[[f64; 2]; 4],
        w: &mut [[f64; 2]; 4],
    ) -> f64 {
        let (a, t) = (buf.bp[k], buf.tv[k]);
        let nw = self.kernel.n;
        for (q, &(_, om, _)) in self.kernel.waves[..nw].iter().enumerate() {
            let [ss, cs] = e[q];
            let [sa, ca] = buf.ew[k * nw + q];
            let base = buf.iw[k * nw + q];
            w[q] = [base[0] + t * (ss - sa) / om, base[1] + t * (ca - cs) / om];
        }
        buf.i0[k] + t * (s - a)
    }

    /// One streamline through output point `seed`: its contributions (point, value) go to
    /// `res`. Each side goes on while it finds points with fewer than `min_hits` hits (as
    /// `hits` was when the batch started): until GRACE·L past the last such point, plus L
    /// for the window, or REUSE·L + L in all. Returns the steps taken.
    fn streamline(
        &self,
        seed: usize,
        hits: &[u32],
        min_hits: u32,
        buf: &mut Buf,
        res: &mut Vec<Hit>,
    ) -> usize {
        let x = self.out.point(seed);
        let mut cur = S::Cursor::default();
        if self.source.sample(x, &mut cur).is_none() {
            return 0;
        }
        let (h, out, tex) = (self.h, self.out, self.tex);
        let mut steps = 0;
        let mut stops = [Stop::Length; 2];
        for (side, sign) in [-1.0, 1.0].into_iter().enumerate() {
            let (pts, pieces) = (&mut buf.samples[side], &mut buf.pieces[side]);
            pts.clear();
            pieces.clear();
            let w = Walker {
                source: self.source,
                opts: self.trace,
                sign,
            };
            let mut next = 1usize;
            let mut fresh = 0.0f64;
            let inside = self.inside;
            let (stop, n) = w.run_while(x, &mut cur.clone(), &mut |p: &Piece| {
                let ds = p.s1 - p.s0;
                if ds.is_nan() || ds <= 0.0 || p.t1 <= 0.0 {
                    return true;
                }
                let per_t = ds / p.t1;
                out.split_piece(p, |t0, t1, b| {
                    pieces.push((p.s0 + t0 * per_t, p.s0 + t1 * per_t, tex[b]));
                });
                let per_s = p.t1 / ds;
                loop {
                    let s = next as f64 * h;
                    if s.is_nan() || s > p.s1 {
                        break;
                    }
                    let q = p.at((s - p.s0) * per_s);
                    let b = out.box_of(q);
                    if hits[b] < min_hits && inside[b] {
                        fresh = s;
                    }
                    pts.push((q, b as u32));
                    next += 1;
                }
                p.s1 <= fresh + (GRACE + 1.0) * self.l
            });
            stops[side] = stop;
            steps += n;
        }
        // A side that stopped short of a real end feeds the output up to L before its end.
        let reach = [0, 1].map(|side| buf.pieces[side].last().map_or(0.0, |p| p.1) - self.l);
        // The step function T(s) over the whole streamline and its running integrals.
        buf.bp.clear();
        buf.tv.clear();
        for &(_, b, t) in buf.pieces[0].iter().rev() {
            buf.bp.push(-b);
            buf.tv.push(t);
        }
        for &(a, _, t) in &buf.pieces[1] {
            buf.bp.push(a);
            buf.tv.push(t);
        }
        buf.bp.push(buf.pieces[1].last().map_or(0.0, |p| p.1));
        let nw = self.kernel.n;
        let waves = self.kernel.waves;
        buf.i0.clear();
        buf.i0.push(0.0);
        buf.iw.clear();
        buf.iw.resize(buf.bp.len() * nw, [0.0; 2]);
        buf.ew.clear();
        for &b in &buf.bp {
            for &(_, om, _) in &waves[..nw] {
                let (sn, cs) = (om * b).sin_cos();
                buf.ew.push([sn, cs]);
            }
        }
        for k in 0..buf.tv.len() {
            let (a, b, t) = (buf.bp[k], buf.bp[k + 1], buf.tv[k]);
            let last = buf.i0[k];
            buf.i0.push(last + t * (b - a));
            for (q, &(_, om, _)) in waves[..nw].iter().enumerate() {
                let [sb, cb] = buf.ew[(k + 1) * nw + q];
                let [sa, ca] = buf.ew[k * nw + q];
                let base = buf.iw[k * nw + q];
                buf.iw[(k + 1) * nw + q] =
                    [base[0] + t * (sb - sa) / om, base[1] + t * (ca - cb) / om];
            }
        }
        // Every sample in increasing s: s = j·h, j from −(backward count) up.
        let nb = buf.samples[0].len() as i64;
        let nf = buf.samples[1].len() as i64;
        let (first, end) = (buf.bp[0], buf.bp[buf.bp.len() - 1]);
        let artificial = |s: Stop| matches!(s, Stop::Length | Stop::Steps);
        let full = self.kernel.full();
        let npieces = buf.tv.len();
        let (mut ka, mut kb) = (0usize, 0usize);
        let mut wa = [[0.0; 2]; 4];
        let mut wb = [[0.0; 2]; 4];
        // Per wave: (sin, cos) of ωL and of φ, for the window's ends and the phase.
        let mut turn = [[0.0; 4]; 4];
        for (q, &(_, om, phi)) in waves[..nw].iter().enumerate() {
            let (sl, cl) = (om * self.l).sin_cos();
            let (sp, cp) = phi.sin_cos();
            turn[q] = [sl, cl, sp, cp];
        }
        let (mut es, mut ea, mut eb) = ([[0.0; 2]; 4], [[0.0; 2]; 4], [[0.0; 2]; 4]);
        for j in -nb..=nf {
            let (pos, vox) = match j {
                0 => (x, seed as u32),
                j if j < 0 => buf.samples[0][(-j - 1) as usize],
                j => buf.samples[1][(j - 1) as usize],
            };
            let s = j as f64 * h;
            let keep = j == 0
                || ((s >= -reach[0] || !artificial(stops[0]))
                    && (s <= reach[1] || !artificial(stops[1])));
            if !keep || !self.inside[vox as usize] {
                continue;
            }
            let a = (s - self.l).max(first);
            let b = (s + self.l).min(end);
            let (num, den) = if npieces == 0 || b <= a {
                (0.0, 0.0)
            } else {
                while ka + 1 < npieces && buf.bp[ka + 1] <= a {
                    ka += 1;
                }
                while kb + 1 < npieces && buf.bp[kb + 1] <= b {
                    kb += 1;
                }
                // e^{iωs} once per wave; the window's ends and the phase by rotation
                // where the window is whole.
                let whole = [a == s - self.l, b == s + self.l];
                for (q, &(_, om, _)) in waves[..nw].iter().enumerate() {
                    let (sn, cs) = (om * s).sin_cos();
                    let [sl, cl, _, _] = turn[q];
                    es[q] = [sn, cs];
                    ea[q] = if whole[0] {
                        [sn * cl - cs * sl, cs * cl + sn * sl]
                    } else {
                        let (x, y) = (om * a).sin_cos();
                        [x, y]
                    };
                    eb[q] = if whole[1] {
                        [sn * cl + cs * sl, cs * cl - sn * sl]
                    } else {
                        let (x, y) = (om * b).sin_cos();
                        [x, y]
                    };
                }
                let ia = self.integrals(buf, ka, a, &ea, &mut wa);
                let ib = self.integrals(buf, kb, b, &eb, &mut wb);
                let mut num = self.kernel.c0 * (ib - ia);
                for (q, &(c, _, _)) in waves[..nw].iter().enumerate() {
                    // sin and cos of φ − ωs.
                    let ([sn, cs], [_, _, sp, cp]) = (es[q], turn[q]);
                    let (sd, cd) = (sp * cs - cp * sn, cp * cs + sp * sn);
                    let d = [wb[q][0] - wa[q][0], wb[q][1] - wa[q][1]];
                    num += c * (cd * d[0] - sd * d[1]);
                }
                let den = if whole[0] && whole[1] {
                    full
                } else {
                    self.kernel.integral(a - s, b - s)
                };
                (num, den)
            };
            let value = match self.norm {
                Normalization::Variable if den > 0.0 => num / den,
                Normalization::Variable => tex[vox as usize],
                Normalization::Fixed => num / full,
            };
            res.push((vox, value, (pos - out.point(vox as usize)).length_squared()));
        }
        steps
    }

    /// All passes; `n_inside`: the output points in the domain, for `progress`.
    pub fn run(
        &self,
        min_hits: u32,
        n_inside: usize,
        progress: &(dyn Fn(f64) + Sync),
    ) -> FastResult {
        let total = self.out.len();
        let mut sum = vec![0f64; total];
        let mut hits = vec![0u32; total];
        let mut near = vec![f64::INFINITY; total];
        let (mut streamlines, mut steps) = (0u64, 0u64);
        // Inside points with their hits, for `progress`.
        let n_inside = n_inside.max(1);
        let mut covered = 0usize;
        for pass in passes(self.out.dims) {
            for batch in pass.chunks(BATCH) {
                let seeds: Vec<usize> = batch
                    .iter()
                    .copied()
                    .filter(|&i| self.inside[i] && hits[i] < min_hits)
                    .collect();
                let traced: Vec<(Vec<Hit>, usize)> = seeds
                    .par_iter()
                    .map_init(Buf::default, |buf, &i| {
                        let mut res = Vec::new();
                        let n = self.streamline(i, &hits, min_hits, buf, &mut res);
                        (res, n)
                    })
                    .collect();
                for (res, n) in traced {
                    streamlines += 1;
                    steps += n as u64;
                    for (v, x, d2) in res {
                        let v = v as usize;
                        if d2 < near[v] {
                            near[v] = d2;
                            sum[v] = x;
                        }
                        hits[v] += 1;
                        if hits[v] == min_hits {
                            covered += 1;
                        }
                    }
                }
                progress(covered as f64 / n_inside as f64);
            }
        }
        let lic = sum
            .iter()
            .zip(&hits)
            .enumerate()
            .map(|(i, (&s, &k))| {
                if k > 0 {
                    s as f32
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
