//! The generalized winding number (Jacobson, Kavan, Sorkine-Hornung 2013), evaluated
//! hierarchically (Barill, Dickson, Schmidt, Levin, Jacobson 2018, "Fast winding numbers for
//! soups and clouds").
//!
//! w(q) = Σ Ω_t(q) / 4π. The solid angle of a triangle (a, b, c) seen from q is the
//! van Oosterom–Strackee formula in its atan2 form, with A = a − q, B = b − q, C = c − q:
//!
//! Ω = 2·atan2(A·(B×C), |A||B||C| + (A·B)|C| + (B·C)|A| + (C·A)|B|),
//!
//! which is finite everywhere (0 at a corner, ±2π on the triangle's interior).
//!
//! Far from a cluster of triangles their sum is replaced by the Taylor expansion, to second
//! order, of the dipole kernel f(x) = x/|x|³ about the cluster's area-weighted centroid p̃
//! (Barill et al.'s expansion), integrated against n dA over the cluster:
//!
//! Σ_t Ω_t ≈ N·f(r) + Σ ∂ⱼfₖ(r)·Mⱼₖ + ½ Σ ∂ⱼ∂ₗfₖ(r)·Cⱼₗₖ,  r = p̃ − q,
//!
//! with the moments N = ∫ n dA (the area-weighted normal: the dipole term),
//! Mⱼₖ = ∫ δⱼ nₖ dA and Cⱼₗₖ = ∫ δⱼ δₗ nₖ dA, δ = x − p̃, all exact for flat triangles
//! (the second moment of a triangle is (a/12)(Σ uᵢuᵢᵀ + (Σuᵢ)(Σuᵢ)ᵀ), uᵢ its corners − p̃);
//! a parent's moments are its children's, shifted to its own centre exactly. A node is
//! expanded when |q − p̃| > β·R, R the largest distance from p̃ to a corner of its triangles;
//! else its children are visited, and a leaf's triangles are summed exactly.
//!
//! The expansion's error falls like (R/|r|)³. Measured on a 5 120-triangle icosphere
//! (queries in a box three times its size, half of them within 0.02 of the surface), the
//! largest |w − w_exact| is 4.5·10⁻³ at β = 2 ([`DEFAULT_BETA`]; mean 6.7·10⁻⁴), 1.6·10⁻³ at
//! β = 2.5, 7.4·10⁻⁴ at β = 3 and 2·10⁻⁴ at β = 4; β = ∞ sums every triangle exactly. So at
//! β = 2 the inside test |w| ≥ ½ can only be wrong where w is within a few thousandths of ½,
//! that is, on the surface or across a hole.

use rayon::prelude::*;

use super::bvh::{Bvh, STACK};
use super::{Surface, SurfaceError};
use crate::vector::{add, cross, dot, norm, scale, sub};

/// The default accuracy parameter β of [`WindingNumber`] (Barill et al.'s choice).
pub const DEFAULT_BETA: f64 = 2.0;

/// A node's far-field expansion.
#[derive(Copy, Clone, Debug, Default)]
struct Expansion {
    /// The area-weighted centroid p̃.
    center: [f64; 3],
    /// (β·R)²: the node is expanded for queries farther than this (squared) from p̃.
    far2: f64,
    /// The radius R.
    radius: f64,
    /// The total area.
    area: f64,
    /// N = ∫ n dA.
    n: [f64; 3],
    /// M[j][k] = ∫ δ_j n_k dA, δ = x − p̃.
    m: [[f64; 3]; 3],
    /// C[k] = ∫ δ δᵀ n_k dA, a symmetric matrix stored as (00, 11, 22, 01, 02, 12).
    c: [[f64; 6]; 3],
}

/// Symmetric 3×3 index pairs in the order [`Expansion::c`] stores them.
const SYM: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

impl Expansion {
    /// The moments of child `e` about `p` instead of its own centre, added to `self`'s.
    fn add_shifted(&mut self, e: &Expansion, p: [f64; 3]) {
        let s = sub(e.center, p);
        self.n = add(self.n, e.n);
        for (row, (e_row, &sj)) in self.m.iter_mut().zip(e.m.iter().zip(&s)) {
            *row = add(*row, add(*e_row, scale(e.n, sj)));
        }
        // δ' = δ + s: ∫δ'_j δ'_l n_k = C_jlk + s_j M_lk + s_l M_jk + s_j s_l N_k.
        for k in 0..3 {
            for (q, &(j, l)) in SYM.iter().enumerate() {
                self.c[k][q] +=
                    e.c[k][q] + s[j] * e.m[l][k] + s[l] * e.m[j][k] + s[j] * s[l] * e.n[k];
            }
        }
    }
}

/// The winding number of a [`Surface`], with the triangle hierarchy that also answers
/// distance queries ([`WindingNumber::distance`], [`WindingNumber::signed_distance`]).
///
/// Every query is a sequential traversal in a fixed order, so a value does not depend on the
/// thread count, and the batch queries ([`WindingNumber::at_many`]) return exactly the values
/// of the single ones.
#[derive(Clone, Debug)]
pub struct WindingNumber {
    pub(crate) bvh: Bvh,
    exp: Vec<Expansion>,
    beta: f64,
}

impl WindingNumber {
    /// Builds the hierarchy with the default accuracy β = 2.
    #[must_use]
    pub fn new(surface: &Surface) -> Self {
        Self::build(surface, DEFAULT_BETA)
    }

    /// Builds the hierarchy with accuracy `beta`: larger is more accurate and slower,
    /// `f64::INFINITY` evaluates every triangle exactly.
    ///
    /// # Errors
    /// [`SurfaceError::BadOption`] when `beta` is NaN or negative.
    pub fn with_beta(surface: &Surface, beta: f64) -> Result<Self, SurfaceError> {
        if beta.is_nan() || beta < 0.0 {
            return Err(SurfaceError::BadOption(format!(
                "the accuracy beta must be ≥ 0, not {beta}"
            )));
        }
        Ok(Self::build(surface, beta))
    }

    fn build(surface: &Surface, beta: f64) -> Self {
        let corners: Vec<[[f64; 3]; 3]> = (0..surface.triangles().len())
            .map(|t| surface.triangle_points(t))
            .collect();
        let bvh = Bvh::build(&corners);
        let mut exp = vec![Expansion::default(); bvh.nodes.len()];
        // The triangles of a subtree are a range in tree order.
        let mut ranges = vec![(0u32, 0u32); bvh.nodes.len()];
        // Preorder: children come after their parent, so a reverse sweep is bottom-up.
        for i in (0..bvh.nodes.len()).rev() {
            let node = bvh.nodes[i];
            let box_mid = [0, 1, 2].map(|a| 0.5 * (node.min[a] + node.max[a]));
            let mut e = Expansion::default();
            if node.is_leaf() {
                let tris = &bvh.tris[node.index as usize..(node.index + node.count) as usize];
                let mut weighted = [0.0; 3];
                for t in tris {
                    let an = area_normal(t);
                    let a = norm(an);
                    e.area += a;
                    e.n = add(e.n, an);
                    weighted = add(weighted, scale(centroid(t), a));
                }
                e.center = if e.area > 0.0 {
                    scale(weighted, 1.0 / e.area)
                } else {
                    box_mid
                };
                for t in tris {
                    let an = area_normal(t);
                    add_outer(&mut e.m, sub(centroid(t), e.center), an);
                    // ∫_T δδᵀ dA = (a/12)(Σ uᵢuᵢᵀ + (Σuᵢ)(Σuᵢ)ᵀ), uᵢ the corners − p̃, and
                    // n = an/a on the triangle.
                    let u = t.map(|p| sub(p, e.center));
                    let sum = add(add(u[0], u[1]), u[2]);
                    for (q, &(j, l)) in SYM.iter().enumerate() {
                        let second = (u[0][j] * u[0][l]
                            + u[1][j] * u[1][l]
                            + u[2][j] * u[2][l]
                            + sum[j] * sum[l])
                            / 12.0;
                        for (ck, &ank) in e.c.iter_mut().zip(&an) {
                            ck[q] += second * ank;
                        }
                    }
                }
                ranges[i] = (node.index, node.index + node.count);
            } else {
                let (l, r) = (exp[i + 1], exp[node.index as usize]);
                e.area = l.area + r.area;
                e.center = if e.area > 0.0 {
                    scale(
                        add(scale(l.center, l.area), scale(r.center, r.area)),
                        1.0 / e.area,
                    )
                } else {
                    box_mid
                };
                let p = e.center;
                e.add_shifted(&l, p);
                e.add_shifted(&r, p);
                ranges[i] = (ranges[i + 1].0, ranges[node.index as usize].1);
            }
            exp[i] = e;
        }
        // R: the largest distance from p̃ to a corner of the node's triangles (each level
        // scans every triangle once; the maximum does not depend on the order).
        exp.par_iter_mut()
            .zip(&ranges)
            .with_min_len(16)
            .for_each(|(e, &(lo, hi))| {
                for t in &bvh.tris[lo as usize..hi as usize] {
                    for p in t {
                        e.radius = e.radius.max(norm(sub(*p, e.center)));
                    }
                }
                let br = beta * e.radius;
                e.far2 = br * br;
            });
        Self { bvh, exp, beta }
    }

    /// The accuracy parameter β.
    #[must_use]
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// The number of triangles.
    #[must_use]
    pub fn num_triangles(&self) -> usize {
        self.bvh.tris.len()
    }

    /// The winding number at `q` (NaN when `q` is not finite).
    #[must_use]
    pub fn at(&self, q: [f64; 3]) -> f64 {
        self.sum(q).0 / (4.0 * std::f64::consts::PI)
    }

    /// The winding number at `q` by the exact sum over every triangle, in the order the
    /// hierarchical evaluation visits them: bitwise equal to [`WindingNumber::at`] when no
    /// node is far enough from `q` to be expanded.
    #[must_use]
    pub fn at_exact(&self, q: [f64; 3]) -> f64 {
        if !q.iter().all(|c| c.is_finite()) {
            return f64::NAN;
        }
        let mut s = 0.0;
        for t in &self.bvh.tris {
            s += solid_angle(t, q);
        }
        s / (4.0 * std::f64::consts::PI)
    }

    /// Whether `q` is inside: |w(q)| ≥ ½, whatever the surface's orientation. Points on the
    /// surface may go either way; a non-finite `q` is outside.
    #[must_use]
    pub fn is_inside(&self, q: [f64; 3]) -> bool {
        self.at(q).abs() >= 0.5
    }

    /// [`WindingNumber::at`] for many points, in parallel (same values, same order).
    #[must_use]
    pub fn at_many(&self, qs: &[[f64; 3]]) -> Vec<f64> {
        qs.par_iter()
            .with_min_len(64)
            .map(|&q| self.at(q))
            .collect()
    }

    /// [`WindingNumber::is_inside`] for many points, in parallel.
    #[must_use]
    pub fn inside_many(&self, qs: &[[f64; 3]]) -> Vec<bool> {
        qs.par_iter()
            .with_min_len(64)
            .map(|&q| self.is_inside(q))
            .collect()
    }

    /// The sum of solid angles at `q` and how many nodes were expanded.
    pub(crate) fn sum(&self, q: [f64; 3]) -> (f64, usize) {
        if !q.iter().all(|c| c.is_finite()) {
            return (f64::NAN, 0);
        }
        let mut stack = [0u32; STACK];
        let mut top = 1;
        let mut s = 0.0;
        let mut expanded = 0;
        while top > 0 {
            top -= 1;
            let i = stack[top] as usize;
            let e = &self.exp[i];
            let r = sub(e.center, q);
            let d2 = dot(r, r);
            if d2 > e.far2 {
                s += far_field(e, r, d2);
                expanded += 1;
                continue;
            }
            let node = &self.bvh.nodes[i];
            if node.is_leaf() {
                for t in &self.bvh.tris[node.index as usize..(node.index + node.count) as usize] {
                    s += solid_angle(t, q);
                }
            } else {
                // Right first, so the left subtree is summed first: tree order.
                stack[top] = node.index;
                stack[top + 1] = (i + 1) as u32;
                top += 2;
            }
        }
        (s, expanded)
    }
}

/// The signed solid angle of triangle `t` seen from `q` (van Oosterom–Strackee, atan2 form).
#[inline]
pub(crate) fn solid_angle(t: &[[f64; 3]; 3], q: [f64; 3]) -> f64 {
    let (a, b, c) = (sub(t[0], q), sub(t[1], q), sub(t[2], q));
    let (la, lb, lc) = (norm(a), norm(b), norm(c));
    let det = dot(a, cross(b, c));
    let den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb;
    2.0 * det.atan2(den)
}

/// The expansion of a node at r = p̃ − q, d2 = |r|² > 0: the Taylor series of the kernel
/// f(x) = x/|x|³ about r to second order, integrated against n dA:
/// N·f(r) + Σ ∂ⱼfₖ Mⱼₖ + ½ Σ ∂ⱼ∂ₗfₖ Cⱼₗₖ, with ∂ⱼfₖ = δⱼₖ/d³ − 3rⱼrₖ/d⁵ and
/// ∂ⱼ∂ₗfₖ = 15rⱼrₗrₖ/d⁷ − 3(δⱼₖrₗ + δⱼₗrₖ + δₗₖrⱼ)/d⁵.
#[inline]
fn far_field(e: &Expansion, r: [f64; 3], d2: f64) -> f64 {
    let inv2 = 1.0 / d2;
    let inv3 = inv2 / d2.sqrt();
    let m = &e.m;
    let mr = [dot(m[0], r), dot(m[1], r), dot(m[2], r)];
    let trace = m[0][0] + m[1][1] + m[2][2];
    let first = dot(e.n, r) + trace - 3.0 * dot(r, mr) * inv2;
    // Σ rⱼrₗrₖCⱼₗₖ, and the three contractions of C with a Kronecker delta.
    let mut rcr = 0.0;
    let mut contracted = 0.0;
    for k in 0..3 {
        let c = &e.c[k];
        let quad = c[0] * r[0] * r[0]
            + c[1] * r[1] * r[1]
            + c[2] * r[2] * r[2]
            + 2.0 * (c[3] * r[0] * r[1] + c[4] * r[0] * r[2] + c[5] * r[1] * r[2]);
        rcr += quad * r[k];
        // δⱼₗ gives tr(Cₖ)·rₖ; δⱼₖ and δₗₖ (equal, C being symmetric) row k of Cₖ · r.
        let trace_k = c[0] + c[1] + c[2];
        let row_k = match k {
            0 => c[0] * r[0] + c[3] * r[1] + c[4] * r[2],
            1 => c[3] * r[0] + c[1] * r[1] + c[5] * r[2],
            _ => c[4] * r[0] + c[5] * r[1] + c[2] * r[2],
        };
        contracted += trace_k * r[k] + 2.0 * row_k;
    }
    let second = 0.5 * (15.0 * rcr * inv2 - 3.0 * contracted) * inv2;
    (first + second) * inv3
}

/// Half the cross product of the sides: the normal scaled by the area.
#[inline]
fn area_normal(t: &[[f64; 3]; 3]) -> [f64; 3] {
    scale(cross(sub(t[1], t[0]), sub(t[2], t[0])), 0.5)
}

#[inline]
fn centroid(t: &[[f64; 3]; 3]) -> [f64; 3] {
    scale(add(add(t[0], t[1]), t[2]), 1.0 / 3.0)
}

/// m += d ⊗ n.
fn add_outer(m: &mut [[f64; 3]; 3], d: [f64; 3], n: [f64; 3]) {
    for j in 0..3 {
        for k in 0..3 {
            m[j][k] += d[j] * n[k];
        }
    }
}
