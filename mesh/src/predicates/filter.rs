//! Semi-static floating-point filters in front of `robust`.
//!
//! Each filter evaluates the determinant in plain f64 and bounds its rounding error from the
//! largest absolute coordinate differences along each axis. When |det| exceeds the bound the
//! sign is certain; otherwise the caller falls back to `robust`'s adaptive exact arithmetic.
//! No `mul_add` anywhere: the bounds count one rounding per `*`, `+` and `-` (Rust never
//! contracts into fused multiply-adds on its own).
//!
//! # The error bounds
//! Write u = 2⁻⁵³ and γₖ = k·u / (1 − k·u). A determinant evaluated as a sum of products is
//! the sum of its exact monomials mⱼ (of the *exact* coordinate differences), each carrying a
//! factor (1 + θⱼ) with |θⱼ| ≤ γₖ, where k counts the roundings on the path from the inputs
//! to the result, the rounding of each difference included (Higham, *Accuracy and Stability
//! of Numerical Algorithms*, §3.1). So |computed − exact| ≤ γₖ · Σ|mⱼ|.
//!
//! - **orient3d**, det[u; v; w] with u = b − a, v = c − a, w = d − a: 6 monomials, each one x,
//!   one y and one z coordinate, so Σ|mⱼ| ≤ 6·X·Y·Z with X = max(|uₓ|, |vₓ|, |wₓ|) and so on.
//!   Path: 3 differences, the 2×2 product and its subtraction (2), the product by the third
//!   row (1), the three-term sum (2): k = 8. 6·γ₈ = 5.3291e-15.
//! - **insphere**, rows a − e, b − e, c − e, d − e with their lifted squares: 4 lifts times a
//!   3×3 minor of 6 monomials, each lift ≤ X² + Y² + Z², so Σ|mⱼ| ≤ 24·X·Y·Z·(X² + Y² + Z²).
//!   Path: 5 differences, the square and its three-term sum (3), the minor (5), lift × minor
//!   (1), the four-term sum (2): k = 16. 24·γ₁₆ = 4.2633e-14.
//!
//! The maxima are taken over the *computed* differences, which may be smaller than the exact
//! ones by a factor (1 − u); with the roundings made in computing the bound itself that is a
//! relative change below 20·u. The constants below are rounded up by more than 0.5 %, which
//! covers it. The analysis assumes no overflow or underflow: the inputs must be 0 or have
//! magnitudes in [2⁻¹⁴², 2²⁰¹] (Shewchuk's range for his predicates; `delaunay` checks it).
//!
//! # Exact evaluation on grids
//! When every coordinate is an integer multiple of 2ᵉ (e ≤ 0; integer lattices have e = 0),
//! every difference, product and partial sum is a multiple of 2^(k·e) for its degree k, and
//! is bounded by Σ|mⱼ| divided by the maxima of the axes it lacks, each at least 2ᵉ when not
//! zero. If Σ|mⱼ| < 2^(52 + D·e), with D the degree (3 for orient3d, 5 for insphere), every
//! intermediate value is therefore below 2^(52 + k·e) and exactly representable, so the f64
//! determinant *is* the exact one, zero included, and `robust` is not needed. (When an axis
//! maximum is zero, every monomial has a zero factor and the evaluation gives exactly 0.)
//! [`Exactness`] holds those limits for a point set.
//!
//! # Static bounds
//! [`Exactness::for_points`] also takes the bounding box's extents as the maxima, which bound
//! every difference of two points of the set: the same bounds, computed once, are then valid
//! for every call on that set, and each filter tries that cheap comparison first (most
//! determinants of a triangulation's cells are far above it).

/// The unit roundoff of f64, u = 2⁻⁵³.
const UNIT_ROUNDOFF: f64 = 1.0 / (1u64 << 53) as f64;

/// γₖ = k·u / (1 − k·u), u = 2⁻⁵³: the bound |θ| ≤ γₖ on the relative error θ that k
/// roundings of products, quotients, sums and differences accumulate, (1 + δ₁)···(1 + δₖ)
/// = 1 + θ for |δᵢ| ≤ u and k·u < 1 (Higham, *Accuracy and Stability of Numerical
/// Algorithms*, 2nd ed., Lemma 3.1; the `gamma(n)` of Pharr, Jakob, Humphreys, *Physically
/// Based Rendering*, §6.8). Evaluated in f64 (one rounding: relative error ≤ u), so callers
/// that need an upper bound multiply by a factor such as 1 + γⱼ and say so.
#[must_use]
pub const fn gamma(k: u32) -> f64 {
    let ku = k as f64 * UNIT_ROUNDOFF;
    ku / (1.0 - ku)
}

/// 6·γ₈ rounded up (see the module docs).
const ORIENT3D_BOUND: f64 = 5.4e-15;
/// 24·γ₁₆ rounded up (see the module docs).
const INSPHERE_BOUND: f64 = 4.3e-14;

/// Limits under which the plain f64 determinants are exact for a given point set.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Exactness {
    /// Σ|mⱼ| bound below which orient3d in f64 is exact (0: never).
    pub orient3d_below: f64,
    /// Σ|mⱼ| bound below which insphere in f64 is exact (0: never).
    pub insphere_below: f64,
    /// A static error bound of orient3d for any four points of the set (∞: none), checked
    /// before the semi-static one: the bound with the bounding box's extents as the maxima.
    pub orient3d_static: f64,
    /// The same for insphere.
    pub insphere_static: f64,
}

impl Exactness {
    /// Never exact: always certify through the error bound or `robust`.
    pub const NEVER: Self = Self {
        orient3d_below: 0.0,
        insphere_below: 0.0,
        orient3d_static: f64::INFINITY,
        insphere_static: f64::INFINITY,
    };

    /// The limits for points whose coordinates are all integer multiples of a common power of
    /// two 2ᵉ with e ≥ −40 (for example integer lattices, or lattices of spacing 1/8);
    /// [`Exactness::NEVER`] otherwise. Non-finite coordinates give `NEVER`.
    #[must_use]
    pub fn for_points(points: &[[f64; 3]]) -> Self {
        let (orient3d_static, insphere_static) = static_bounds(points);
        let never = Self {
            orient3d_static,
            insphere_static,
            ..Self::NEVER
        };
        // The largest e ≤ 0 such that every coordinate is a multiple of 2^e.
        let mut e = 0i32;
        for p in points {
            for &x in p {
                if !x.is_finite() {
                    return Self::NEVER;
                }
                while e >= -40 && (x * 2f64.powi(-e)).fract() != 0.0 {
                    e -= 1;
                }
                if e < -40 {
                    return never;
                }
            }
        }
        Self {
            orient3d_below: 2f64.powi(52 + 3 * e),
            insphere_below: 2f64.powi(52 + 5 * e),
            orient3d_static,
            insphere_static,
        }
    }
}

/// The error bounds of [`orient3d`] and [`insphere`] with the bounding box's extents in
/// place of the maxima of the differences: every difference of two of the points is at most
/// the extent (computed with one rounding, covered by the constants' margin), so the bounds
/// hold for any points of the set. Infinite for an empty or non-finite set.
fn static_bounds(points: &[[f64; 3]]) -> (f64, f64) {
    if points.iter().any(|p| p.iter().any(|x| !x.is_finite())) {
        return (f64::INFINITY, f64::INFINITY);
    }
    let Some(b) = crate::Bounds::of(points) else {
        return (f64::INFINITY, f64::INFINITY);
    };
    let [wx, wy, wz] = std::array::from_fn(|k| b.max[k] - b.min[k]);
    if !(wx.is_finite() && wy.is_finite() && wz.is_finite()) {
        return (f64::INFINITY, f64::INFINITY);
    }
    let o = ORIENT3D_BOUND * (wx * wy * wz);
    let s = INSPHERE_BOUND * (wx * wy * wz * (wx * wx + wy * wy + wz * wz));
    (o, s)
}

/// The sign of det[b−a, c−a, d−a] (CGAL's orientation sign), or `None` when the filter
/// cannot tell.
#[inline(always)]
pub fn orient3d(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3], ex: &Exactness) -> Option<f64> {
    let (ux, uy, uz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    let (vx, vy, vz) = (c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    let (wx, wy, wz) = (d[0] - a[0], d[1] - a[1], d[2] - a[2]);
    let det = ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx);
    if det.abs() > ex.orient3d_static {
        return Some(det);
    }
    let mx = ux.abs().max(vx.abs()).max(wx.abs());
    let my = uy.abs().max(vy.abs()).max(wy.abs());
    let mz = uz.abs().max(vz.abs()).max(wz.abs());
    let sum = mx * my * mz * 6.0;
    let bound = ORIENT3D_BOUND / 6.0 * sum;
    if det > bound || det < -bound || sum < ex.orient3d_below {
        Some(det)
    } else {
        None
    }
}

/// The sign of det[b−a, c−a, v] for a direction v, or `None` when the filter cannot tell.
/// Its rounding paths are one difference shorter than [`orient3d`]'s on the v row, so the
/// same bound holds (k = 8 covers k = 7).
#[inline(always)]
pub fn orient_direction(a: [f64; 3], b: [f64; 3], c: [f64; 3], v: [f64; 3]) -> Option<f64> {
    let (ux, uy, uz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    let (wx, wy, wz) = (c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    let [vx, vy, vz] = v;
    let det = ux * (wy * vz - wz * vy) - uy * (wx * vz - wz * vx) + uz * (wx * vy - wy * vx);
    let mx = ux.abs().max(wx.abs()).max(vx.abs());
    let my = uy.abs().max(wy.abs()).max(vy.abs());
    let mz = uz.abs().max(wz.abs()).max(vz.abs());
    let bound = ORIENT3D_BOUND * (mx * my * mz);
    if det > bound || det < -bound {
        Some(det)
    } else {
        None
    }
}

/// The four face determinants of [`super::faces_orient3d`]: for face i (outward order) the
/// value −det[a − e, b − e, c − e] = orient3d(a, b, c, e), from the shared differences
/// pₖ = vₖ − e (one lane per face); the squared norms of the face normals; and
/// one error bound valid for all four (the orient3d bound with the maxima over the four
/// differences, which bound every monomial of every face); and the largest |difference|.
#[inline(always)]
pub fn faces_orient3d(t: &[[f64; 3]; 4], e: [f64; 3]) -> ([f64; 4], [f64; 4], f64, f64) {
    // One lane per face (a, b, c) = FACE_VERTICES[i] = [1,2,3], [0,3,2], [0,1,3], [0,2,1],
    // written as loops over four lanes so that they compile to vector instructions.
    const A: [usize; 4] = [1, 0, 0, 0];
    const B: [usize; 4] = [2, 3, 1, 2];
    const C: [usize; 4] = [3, 2, 3, 1];
    let p: [[f64; 3]; 4] =
        std::array::from_fn(|k| [t[k][0] - e[0], t[k][1] - e[1], t[k][2] - e[2]]);
    let lane = |v: &[usize; 4], k: usize| -> [f64; 4] { std::array::from_fn(|i| p[v[i]][k]) };
    let (ax, ay, az) = (lane(&A, 0), lane(&A, 1), lane(&A, 2));
    let (bx, by, bz) = (lane(&B, 0), lane(&B, 1), lane(&B, 2));
    let (cx, cy, cz) = (lane(&C, 0), lane(&C, 1), lane(&C, 2));
    let mut dets = [0.0; 4];
    let mut norms = [0.0; 4];
    for i in 0..4 {
        // orient3d(a, b, c, e) = −det[a − e, b − e, c − e] = −pa·(pb × pc).
        let kx = by[i] * cz[i] - bz[i] * cy[i];
        let ky = bz[i] * cx[i] - bx[i] * cz[i];
        let kz = bx[i] * cy[i] - by[i] * cx[i];
        dets[i] = -(ax[i] * kx + ay[i] * ky + az[i] * kz);
        // The outward normal (b − a) × (c − a), an estimate for margins.
        let (ux, uy, uz) = (bx[i] - ax[i], by[i] - ay[i], bz[i] - az[i]);
        let (wx, wy, wz) = (cx[i] - ax[i], cy[i] - ay[i], cz[i] - az[i]);
        let nx = uy * wz - uz * wy;
        let ny = uz * wx - ux * wz;
        let nz = ux * wy - uy * wx;
        norms[i] = nx * nx + ny * ny + nz * nz;
    }
    let m: [f64; 3] = std::array::from_fn(|k| {
        p[0][k]
            .abs()
            .max(p[1][k].abs())
            .max(p[2][k].abs())
            .max(p[3][k].abs())
    });
    (
        dets,
        norms,
        ORIENT3D_BOUND * (m[0] * m[1] * m[2]),
        m[0].max(m[1]).max(m[2]),
    )
}

/// [`orient_direction`] plus the squared norm of the face normal (an estimate).
#[inline(always)]
pub fn orient_direction_with_normal(
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
    v: [f64; 3],
) -> (Option<f64>, f64) {
    let (ux, uy, uz) = (b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    let (wx, wy, wz) = (c[0] - a[0], c[1] - a[1], c[2] - a[2]);
    let n = [wy * uz - wz * uy, wz * ux - wx * uz, wx * uy - wy * ux];
    let n = [-n[0], -n[1], -n[2]];
    let nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    (orient_direction(a, b, c, v), nn)
}

/// Shewchuk's insphere determinant of t = (a, b, c, d) and e (positive when e is inside the
/// sphere and `robust::orient3d(a, b, c, d) > 0`, i.e. when (a, b, c, d) is *negatively* oriented in
/// CGAL's sign), or `None` when the filter cannot tell.
#[inline(always)]
pub fn insphere(t: &[[f64; 3]; 4], e: [f64; 3], ex: &Exactness) -> Option<f64> {
    let [a, b, c, d] = *t;
    let (aex, aey, aez) = (a[0] - e[0], a[1] - e[1], a[2] - e[2]);
    let (bex, bey, bez) = (b[0] - e[0], b[1] - e[1], b[2] - e[2]);
    let (cex, cey, cez) = (c[0] - e[0], c[1] - e[1], c[2] - e[2]);
    let (dex, dey, dez) = (d[0] - e[0], d[1] - e[1], d[2] - e[2]);
    let ab = aex * bey - bex * aey;
    let bc = bex * cey - cex * bey;
    let cd = cex * dey - dex * cey;
    let da = dex * aey - aex * dey;
    let ac = aex * cey - cex * aey;
    let bd = bex * dey - dex * bey;
    let abc = aez * bc - bez * ac + cez * ab;
    let bcd = bez * cd - cez * bd + dez * bc;
    let cda = cez * da + dez * ac + aez * cd;
    let dab = dez * ab + aez * bd + bez * da;
    let alift = aex * aex + aey * aey + aez * aez;
    let blift = bex * bex + bey * bey + bez * bez;
    let clift = cex * cex + cey * cey + cez * cez;
    let dlift = dex * dex + dey * dey + dez * dez;
    let det = (dlift * abc - clift * dab) + (blift * cda - alift * bcd);
    if det.abs() > ex.insphere_static {
        return Some(det);
    }
    let mx = aex.abs().max(bex.abs()).max(cex.abs()).max(dex.abs());
    let my = aey.abs().max(bey.abs()).max(cey.abs()).max(dey.abs());
    let mz = aez.abs().max(bez.abs()).max(cez.abs()).max(dez.abs());
    let sum = mx * my * mz * (mx * mx + my * my + mz * mz) * 24.0;
    let bound = INSPHERE_BOUND / 24.0 * sum;
    if det > bound || det < -bound || sum < ex.insphere_below {
        Some(det)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_is_higham_s_bound_and_the_constants_cover_it() {
        assert_eq!(gamma(0), 0.0);
        assert_eq!(gamma(1), 2f64.powi(-53) / (1.0 - 2f64.powi(-53)));
        assert!(gamma(8) > 8.0 * 2f64.powi(-53));
        // The filter constants: 6·γ₈ and 24·γ₁₆ with more than 0.5 % to spare.
        assert!(ORIENT3D_BOUND >= 6.0 * gamma(8) * 1.005);
        assert!(INSPHERE_BOUND >= 24.0 * gamma(16) * 1.005);
    }
}
