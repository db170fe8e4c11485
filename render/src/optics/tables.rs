//! The two tables: the Moreland–Angel Ψ table (partial pre-integration) and the full
//! pre-integrated table for one transfer function (Moreland, Angel, *A fast high accuracy
//! volume renderer for unstructured data*, IEEE VolVis 2004; Röttger, Kraus, Ertl,
//! *Hardware-accelerated volume and isosurface rendering based on cell-projection*, IEEE
//! Visualization 2000).
//!
//! **Ψ table** ([`PsiTable`]): Ψ tabulated over (γ_f, γ_b) ∈ [0, 1]², γ = τ/(1 + τ) with
//! τ = κ·D the optical depth of the end's extinction over the whole segment, at n × n nodes
//! (512² by default, f32, 1 MiB), filled with [`super::psi`] (γ = 1 means τ = ∞, Ψ = 0).
//! A lookup is bilinear in γ; Ψ is then clamped to [ζ, 1] (its true range) and the colour is
//! exact through `E = L_f(1 − Ψ) + L_b(Ψ − ζ)` with the exact ζ = exp(−(τ_f + τ_b)/2). The
//! table does not depend on the TF. The only error is the interpolation of Ψ, which is an
//! absolute error: for optically thin pieces (τ ≪ 1e-3) the *relative* error of E is large
//! although E itself is tiny.
//!
//! **Pre-integrated table** ([`PreIntegratedTable`], like VTK's
//! `vtkUnstructuredGridPreIntegration`, for colour and opacity from the same scalar): over the
//! front scalar s_f, the back scalar s_b (n_s nodes each over the scalar range) and a length
//! axis it stores the colour per unit opacity C̄ = E/(1 − T), RGB f32. The opacity needs no
//! table: the mean extinction K̄(s_f, s_b) = ∫₀¹ κ du is exact from the running integral
//! I(s) = ∫κ ds of the piecewise-linear κ (as Röttger and Engel build their tables),
//! K̄ = (I(s_b) − I(s_f))/(s_b − s_f), or the mean of the two end values when no control
//! point lies between them (no 0/0, no cancellation); so T = exp(−D·K̄) is exact.
//!
//! Length axis: the optical depth X = D·K̄ mapped to t = X/(1 + X) ∈ [0, 1), n_t uniform
//! nodes in t (t = 0 holds the thin limit ∫Lκ/∫κ; the last node, X = 10⁶, stands for an opaque
//! segment). This axis needs no maximum length, covers every length, and is finest where the
//! colour changes fastest (X ≲ 1).
//!
//! A lookup: K̄ (two binary searches in the opacity TF), `T = exp(−D·K̄)`, C̄ trilinear,
//! `E = C̃·(1 − T)`. Every entry is an exact piecewise integral ([`super::piecewise`]; no
//! incremental build), built in parallel. Default 128 × 128 × 16 nodes: 3 MiB. Scalars are
//! clamped to the table's range (a NaN scalar counts as the range's low end).

use rayon::prelude::*;

use super::homogeneous::{nonneg, usable_len};
use super::linear::linear;
use super::piecewise::{MeanKappa, TransferTables};
use super::Segment;
use crate::RenderError;

/// The Moreland–Angel Ψ table.
#[derive(Clone, Debug)]
pub struct PsiTable {
    n: usize,
    scale: f64,
    /// Ψ at (γ_f = i/(n−1), γ_b = j/(n−1)), row-major in i.
    data: Vec<f32>,
}

impl PsiTable {
    /// VTK's and the paper's size: 512 × 512.
    pub const DEFAULT_SIZE: usize = 512;

    /// A table of `n × n` nodes (`n` is clamped to [2, 4096]).
    #[must_use]
    pub fn new(n: usize) -> Self {
        let n = n.clamp(2, 4096);
        let last = n - 1;
        let tau = |k: usize| {
            let g = k as f64 / last as f64;
            g / (1.0 - g)
        };
        let mut data = vec![0.0_f32; n * n];
        data.par_chunks_mut(n).enumerate().for_each(|(i, row)| {
            for (j, v) in row.iter_mut().enumerate() {
                if i < last && j < last {
                    let (tf, tb) = (tau(i), tau(j));
                    *v = super::psi::psi(tf, 0.5 * (tb - tf)) as f32;
                }
            }
        });
        Self {
            n,
            scale: last as f64,
            data,
        }
    }

    /// Ψ for end optical depths τ_f = κ_f·D and τ_b = κ_b·D (each ≥ 0; NaN or negative count
    /// as 0), bilinear in γ = τ/(1+τ).
    #[inline]
    #[must_use]
    pub fn psi(&self, tau_f: f64, tau_b: f64) -> f64 {
        let coord = |tau: f64| {
            let t = nonneg(tau);
            let g = if t == f64::INFINITY {
                1.0
            } else {
                t / (1.0 + t)
            };
            let x = g * self.scale;
            let i = (x as usize).min(self.n - 2);
            (i, x - i as f64)
        };
        let (i, wi) = coord(tau_f);
        let (j, wj) = coord(tau_b);
        let at = |i: usize, j: usize| f64::from(self.data[i * self.n + j]);
        let lo = at(i, j) + wj * (at(i, j + 1) - at(i, j));
        let hi = at(i + 1, j) + wj * (at(i + 1, j + 1) - at(i + 1, j));
        lo + wi * (hi - lo)
    }

    /// One linear piece (as [`super::linear`]) with Ψ from the table.
    #[inline]
    #[must_use]
    pub fn linear(
        &self,
        l_f: [f64; 3],
        l_b: [f64; 3],
        kappa_f: f64,
        kappa_b: f64,
        len: f64,
    ) -> Segment {
        let Some(len) = usable_len(len) else {
            return Segment::EMPTY;
        };
        let (tf, tb) = (nonneg(kappa_f) * len, nonneg(kappa_b) * len);
        let depth = 0.5 * (tf + tb);
        let zeta = (-depth).exp();
        let p = self.psi(tf, tb).clamp(zeta, 1.0);
        super::linear::weighted(
            l_f,
            l_b,
            &super::psi::PsiParts {
                psi: p,
                one_minus_psi: 1.0 - p,
                psi_minus_zeta: p - zeta,
                zeta,
            },
        )
    }

    /// Bytes held on the heap.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.data.capacity() * std::mem::size_of::<f32>()
    }
}

/// Stand-in for an infinite optical depth at the last length node.
const OPAQUE_DEPTH: f64 = 1e6;

/// The full pre-integrated table of one transfer function (colour and opacity from the same
/// scalar).
#[derive(Clone, Debug)]
pub struct PreIntegratedTable {
    lo: f64,
    hi: f64,
    inv_h: f64,
    ns: usize,
    nt: usize,
    /// The exact mean extinction K̄(s_f, s_b).
    mean_kappa: MeanKappa,
    /// C̄ at (i, j, m), m the optical-depth node.
    cbar: Vec<[f32; 3]>,
}

impl PreIntegratedTable {
    /// Default scalar nodes per axis.
    pub const DEFAULT_SCALARS: usize = 128;
    /// Default optical-depth nodes.
    pub const DEFAULT_DEPTHS: usize = 16;

    /// Builds the table of `tf` over `range` with `ns` scalar nodes per axis and `nt` depth
    /// nodes (each clamped to [2, 1024]; at most 64 Mi entries). A range with
    /// `range[0] == range[1]` (or narrower than 1e-12 relative) is widened above.
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] when the range is reversed or its width is not finite.
    pub(crate) fn new(
        tf: &TransferTables,
        range: [f64; 2],
        ns: usize,
        nt: usize,
    ) -> Result<Self, RenderError> {
        let [lo, mut hi] = range;
        if !(hi - lo).is_finite() || hi < lo {
            return Err(RenderError::BadOptions(format!(
                "the pre-integrated table needs a finite scalar range, got [{lo}, {hi}]"
            )));
        }
        if (hi - lo) <= lo.abs() * 1e-12 {
            hi = lo + 1.0_f64.max(lo.abs() * 1e-9);
        }
        let ns = ns.clamp(2, 1024);
        let nt = nt.clamp(2, 1024).min((64 << 20) / (ns * ns)).max(2);
        let h = (hi - lo) / (ns - 1) as f64;
        let node = |i: usize| if i + 1 == ns { hi } else { lo + i as f64 * h };
        let mut cbar = vec![[0.0_f32; 3]; ns * ns * nt];
        cbar.par_chunks_mut(ns * nt)
            .enumerate()
            .for_each(|(i, crow)| {
                let sf = node(i);
                for j in 0..ns {
                    let s = [sf, node(j)];
                    let (k, glow) = tf.mean_kappa_and_glow(s, s);
                    let cells = &mut crow[j * nt..(j + 1) * nt];
                    if k <= 0.0 {
                        // Transparent: any colour (weighted by 1 − T = 0); the mean luminance.
                        let (a, b) = (tf.color.eval(s[0]), tf.color.eval(s[1]));
                        cells.fill(std::array::from_fn(|c| (0.5 * (a[c] + b[c])) as f32));
                        continue;
                    }
                    cells[0] = glow.map(|g| (g / k) as f32);
                    for (m, cell) in cells.iter_mut().enumerate().skip(1) {
                        let x = if m + 1 == nt {
                            OPAQUE_DEPTH
                        } else {
                            let t = m as f64 / (nt - 1) as f64;
                            t / (1.0 - t)
                        };
                        let seg = tf.integrate(s, s, x / k, linear);
                        let opacity = -(-x).exp_m1();
                        *cell = seg.emitted.map(|e| (e / opacity) as f32);
                    }
                }
            });
        Ok(Self {
            lo,
            hi,
            inv_h: 1.0 / h,
            ns,
            nt,
            mean_kappa: MeanKappa::new(&tf.kappa),
            cbar,
        })
    }

    /// The segment from the table: opacity (= colour) scalar at the front and back, length.
    #[inline]
    #[must_use]
    pub fn segment(&self, s: [f64; 2], len: f64) -> Segment {
        let Some(len) = usable_len(len) else {
            return Segment::EMPTY;
        };
        let clamp = |v: f64| {
            if v >= self.lo {
                v.min(self.hi)
            } else {
                self.lo
            }
        };
        let s = [clamp(s[0]), clamp(s[1])];
        let coord = |v: f64| {
            let x = (v - self.lo) * self.inv_h;
            let i = (x as usize).min(self.ns - 2);
            (i, x - i as f64)
        };
        let (i, wi) = coord(s[0]);
        let (j, wj) = coord(s[1]);
        let ns = self.ns;
        let x = self.mean_kappa.mean(s) * len;
        let transmittance = (-x).exp();
        let opacity = -(-x).exp_m1();
        let t = if x == f64::INFINITY {
            1.0
        } else {
            x / (1.0 + x)
        };
        let tm = t * (self.nt - 1) as f64;
        let m = (tm as usize).min(self.nt - 2);
        let wm = tm - m as f64;
        let nt = self.nt;
        let mut emitted = [0.0; 3];
        for (di, wi_) in [(0, 1.0 - wi), (1, wi)] {
            for (dj, wj_) in [(0, 1.0 - wj), (1, wj)] {
                let base = ((i + di) * ns + (j + dj)) * nt + m;
                let (c0, c1) = (self.cbar[base], self.cbar[base + 1]);
                let w = wi_ * wj_;
                for c in 0..3 {
                    let v0 = f64::from(c0[c]);
                    emitted[c] += w * (v0 + wm * (f64::from(c1[c]) - v0));
                }
            }
        }
        Segment {
            emitted: emitted.map(|c| c * opacity),
            transmittance,
        }
    }

    /// Bytes held on the heap.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.mean_kappa.heap_bytes() + self.cbar.capacity() * std::mem::size_of::<[f32; 3]>()
    }
}
