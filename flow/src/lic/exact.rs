//! `exact`: one streamline per output point, integrated exactly against the texture.
//!
//! Each step of the trace is a cubic Hermite curve (a straight chord for Euler steps) with
//! an arc-length interval (the integrator's parameter, so arc length is that of the
//! solution, not of a polygon). It is split where it crosses the planes midway between
//! output grid points, and each piece
//! contributes T(box)·∫k over its arc-length interval, the integral in closed form
//! ([`super::kernel`]). The backward half runs over s ∈ [−L, 0].

use glam::DVec3;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

use super::kernel::Terms;
use super::options::Normalization;
use super::out::OutGrid;
use crate::field::VectorSource;
use crate::integrate::{Piece, TraceOptions, Walker};

/// What every point's convolution shares.
pub(crate) struct Conv<'a, S: VectorSource> {
    pub source: &'a S,
    pub out: &'a OutGrid,
    pub tex: &'a [f64],
    pub kernel: Terms,
    pub trace: TraceOptions,
    pub norm: Normalization,
}

impl<S: VectorSource> Conv<'_, S> {
    /// The convolution at output point `idx` (at `x`, which `cur`'s cell holds), and the
    /// steps taken.
    pub fn point(&self, idx: usize, x: DVec3, cur: &S::Cursor) -> (f64, usize) {
        let (mut num, mut den, mut steps) = (0.0, 0.0, 0);
        for sign in [1.0, -1.0] {
            let w = Walker {
                source: self.source,
                opts: self.trace,
                sign,
            };
            let mut c = cur.clone();
            let (_, n) = w.run(x, &mut c, &mut |p: &Piece| {
                let ds = p.s1 - p.s0;
                if ds <= 0.0 || p.t1 <= 0.0 {
                    return;
                }
                let per_t = ds / p.t1;
                self.out.split_piece(p, |t0, t1, b| {
                    let (sa, sb) = (p.s0 + t0 * per_t, p.s0 + t1 * per_t);
                    let k = if sign > 0.0 {
                        self.kernel.integral(sa, sb)
                    } else {
                        self.kernel.integral(-sb, -sa)
                    };
                    num += self.tex[b] * k;
                    den += k;
                });
            });
            steps += n;
        }
        let v = match self.norm {
            Normalization::Variable if den > 0.0 => num / den,
            Normalization::Variable => self.tex[idx],
            Normalization::Fixed => num / self.kernel.full(),
        };
        (v, steps)
    }

    /// Every output point, rows in parallel (each row one task with its own cursor, so the
    /// cells found and the values do not depend on the thread count). Returns `lic` and
    /// the steps taken.
    pub fn run(&self, inside: &[bool], progress: &(dyn Fn(f64) + Sync)) -> (Vec<f32>, u64) {
        let nx = self.out.dims[0];
        let mut lic = vec![0f32; self.out.len()];
        let rows = self.out.len() / nx;
        let done = AtomicUsize::new(0);
        let steps = lic
            .par_chunks_mut(nx)
            .enumerate()
            .map(|(row, o)| {
                // (The count only feeds `progress`; it changes no value.)
                let finished = done.fetch_add(1, Ordering::Relaxed) + 1;
                if finished.is_multiple_of(64) {
                    progress(finished as f64 / rows as f64);
                }
                let mut cur = S::Cursor::default();
                let mut steps = 0u64;
                for (i, v) in o.iter_mut().enumerate() {
                    let idx = row * nx + i;
                    if !inside[idx] {
                        continue;
                    }
                    let x = self.out.point(idx);
                    if self.source.sample(x, &mut cur).is_none() {
                        continue;
                    }
                    let (value, n) = self.point(idx, x, &cur);
                    *v = value as f32;
                    steps += n as u64;
                }
                steps
            })
            .sum();
        (lic, steps)
    }
}
