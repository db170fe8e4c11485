//! [`orient3d_sos`]: the orientation of four points under Simulation of Simplicity
//! (Edelsbrunner & Mücke, "Simulation of simplicity", ACM TOG 9(1), 1990).
//!
//! Each point carries a *rank* (a global, caller-chosen integer; distinct points of one
//! configuration must have distinct ranks). Coordinate k of the point of local rank ℓ
//! (ℓ = 0 for the smallest rank among the four) is perturbed by ε^(2^(3ℓ+k)). The
//! orientation is the sign of det M, M having rows [1, x, y, z]; perturbing row i by unit
//! vectors makes det(M + P) a polynomial in ε whose coefficient for a set S of perturbed
//! entries (one per row and per column at most) is det M with the rows of S replaced by the
//! unit vectors, that is ± a minor of M. The exponent of a set is the sum of its entries'
//! powers of two, so distinct sets have distinct exponents and the term with the smallest
//! exponent decides: walk the 72 non-empty sets in that order and return the sign of the first
//! non-zero coefficient. The last set perturbs three coordinates of three rows and leaves
//! the 1×1 minor `[1]`, so the walk always ends with a sign: the answer is never zero.
//!
//! Because every coefficient is a determinant of the input coordinates evaluated exactly
//! (`orient2d`, a comparison, or a constant), the answer is exact, and every call with the
//! same points and ranks decides the same way: all orientations computed with one rank
//! assignment belong to one perturbed point set, so they are mutually consistent (a ray
//! never passes exactly through a vertex or along an edge of the perturbed set).

use super::{orient2d, orient3d, Orientation};

/// The sign of `orient3d(p[0], p[1], p[2], p[3])` with ties broken by the symbolic
/// perturbation of the module docs. Never [`Orientation::Zero`] unless two ranks are equal.
/// Swapping two points (with their ranks) flips the sign, as for [`orient3d`].
#[inline]
#[must_use]
pub fn orient3d_sos(p: [[f64; 3]; 4], rank: [u64; 4]) -> Orientation {
    match orient3d(p[0], p[1], p[2], p[3]) {
        Orientation::Zero => orient3d_tie(p, rank),
        s => s,
    }
}

/// One perturbed set: up to three (row, coordinate) pairs, rows in rank order.
#[derive(Copy, Clone)]
struct Term {
    len: u8,
    entries: [(u8, u8); 3],
}

/// Every non-empty partial matching of rows 0..4 with coordinates 0..3, smallest exponent
/// first.
fn terms() -> &'static [Term] {
    static TERMS: std::sync::OnceLock<Vec<(u32, Term)>> = std::sync::OnceLock::new();
    let v = TERMS.get_or_init(|| {
        let mut out = Vec::with_capacity(73);
        // Each row picks a coordinate or none (4 choices); keep the injective picks.
        for code in 0u32..256 {
            let picks: [u32; 4] = std::array::from_fn(|r| (code >> (2 * r)) & 3);
            let mut used = 0u32;
            let mut ok = true;
            let mut t = Term {
                len: 0,
                entries: [(0, 0); 3],
            };
            let mut key = 0u32;
            for (r, &k) in picks.iter().enumerate() {
                if k == 3 {
                    continue;
                }
                if used & (1 << k) != 0 {
                    ok = false;
                    break;
                }
                used |= 1 << k;
                t.entries[t.len as usize] = (r as u8, k as u8);
                t.len += 1;
                key += 1 << (3 * r as u32 + k);
            }
            if ok && t.len > 0 {
                out.push((key, t));
            }
        }
        out.sort_by_key(|&(k, _)| k);
        out
    });
    // A Vec<(u32, Term)> cannot be viewed as &[Term]; keep a second table of terms only.
    static ONLY: std::sync::OnceLock<Vec<Term>> = std::sync::OnceLock::new();
    ONLY.get_or_init(|| v.iter().map(|&(_, t)| t).collect())
}

#[cold]
#[inline(never)]
fn orient3d_tie(p: [[f64; 3]; 4], rank: [u64; 4]) -> Orientation {
    // Rows in increasing rank, with the parity of the sorting permutation.
    let mut idx = [0usize, 1, 2, 3];
    let mut odd = false;
    for i in 1..4 {
        let mut j = i;
        while j > 0 && rank[idx[j - 1]] > rank[idx[j]] {
            idx.swap(j - 1, j);
            odd = !odd;
            j -= 1;
        }
    }
    if (1..4).any(|i| rank[idx[i - 1]] == rank[idx[i]]) {
        return Orientation::Zero;
    }
    let q = idx.map(|i| p[i]);
    for t in terms() {
        let s = coefficient_sign(&q, t);
        if s != 0 {
            let positive = (s > 0) != odd;
            return if positive {
                Orientation::Positive
            } else {
                Orientation::Negative
            };
        }
    }
    Orientation::Zero
}

/// The sign of det M with the rows of `t` replaced by unit vectors (M's columns: 1, x, y, z).
fn coefficient_sign(q: &[[f64; 3]; 4], t: &Term) -> i32 {
    let n = t.len as usize;
    let mut row_used = [false; 4];
    let mut col_used = [false; 3];
    for &(r, k) in &t.entries[..n] {
        row_used[r as usize] = true;
        col_used[k as usize] = true;
    }
    let rows: Vec<usize> = (0..4).filter(|&r| !row_used[r]).collect();
    let cols: Vec<usize> = (0..3).filter(|&k| !col_used[k]).collect();
    // The sign of the permutation matrix: perturbed rows map to their coordinate's column
    // (1 + k), the others to the remaining columns (0 first, then the free coordinates) in
    // increasing order.
    let mut target = [0usize; 4];
    for &(r, k) in &t.entries[..n] {
        target[r as usize] = 1 + k as usize;
    }
    let free: Vec<usize> = std::iter::once(0)
        .chain(cols.iter().map(|k| 1 + k))
        .collect();
    for (r, c) in rows.iter().zip(&free) {
        target[*r] = *c;
    }
    let mut inversions = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            if target[i] > target[j] {
                inversions += 1;
            }
        }
    }
    let perm = if inversions % 2 == 0 { 1 } else { -1 };
    let minor = match rows.len() {
        3 => {
            let pick = |r: usize| [q[r][cols[0]], q[r][cols[1]]];
            match orient2d(pick(rows[0]), pick(rows[1]), pick(rows[2])) {
                Orientation::Positive => 1,
                Orientation::Negative => -1,
                Orientation::Zero => 0,
            }
        }
        2 => {
            let (u0, u1) = (q[rows[0]][cols[0]], q[rows[1]][cols[0]]);
            match u1.partial_cmp(&u0) {
                Some(std::cmp::Ordering::Greater) => 1,
                Some(std::cmp::Ordering::Less) => -1,
                _ => 0,
            }
        }
        _ => 1,
    };
    perm * minor
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sign(o: Orientation) -> i32 {
        match o {
            Orientation::Positive => 1,
            Orientation::Negative => -1,
            Orientation::Zero => 0,
        }
    }

    #[test]
    fn there_are_72_terms_in_increasing_exponent() {
        assert_eq!(terms().len(), 72);
        // The first term perturbs x of the lowest-ranked row alone.
        assert_eq!(terms()[0].len, 1);
        assert_eq!(terms()[0].entries[0], (0, 0));
    }

    #[test]
    fn agrees_with_orient3d_off_degeneracy() {
        let o = [0.0, 0.0, 0.0];
        let p = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(
            orient3d_sos([o, p[0], p[1], p[2]], [3, 1, 2, 0]),
            Orientation::Positive
        );
        assert_eq!(
            orient3d_sos([o, p[1], p[0], p[2]], [3, 1, 2, 0]),
            Orientation::Negative
        );
    }

    /// Points on a tiny lattice: many coplanar, collinear and coincident quadruples.
    fn lattice_points(seed: u64, n: usize) -> Vec<[f64; 3]> {
        let mut s = seed;
        (0..n)
            .map(|_| {
                std::array::from_fn(|_| {
                    s = s
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((s >> 33) % 3) as f64
                })
            })
            .collect()
    }

    #[test]
    fn never_zero_and_antisymmetric_on_degenerate_points() {
        let pts = lattice_points(7, 12);
        for a in 0..pts.len() {
            for b in 0..pts.len() {
                for c in 0..pts.len() {
                    for d in [0, 5, 11] {
                        if [a, b, c].contains(&d) || a == b || b == c || a == c {
                            continue;
                        }
                        let r = [a as u64, b as u64, c as u64, d as u64];
                        let s = orient3d_sos([pts[a], pts[b], pts[c], pts[d]], r);
                        assert_ne!(s, Orientation::Zero);
                        let t = orient3d_sos(
                            [pts[b], pts[a], pts[c], pts[d]],
                            [r[1], r[0], r[2], r[3]],
                        );
                        assert_eq!(s, t.reversed());
                        let u = orient3d_sos(
                            [pts[b], pts[c], pts[a], pts[d]],
                            [r[1], r[2], r[0], r[3]],
                        );
                        assert_eq!(s, u, "an even permutation keeps the sign");
                        let exact = orient3d(pts[a], pts[b], pts[c], pts[d]);
                        if exact != Orientation::Zero {
                            assert_eq!(s, exact);
                        }
                    }
                }
            }
        }
    }

    /// For five points, the alternating sum of the five 4×4 minors of [1, x, y, z] is zero
    /// (a 5×5 determinant with two equal columns), for the perturbed points too; so the five
    /// signs (−1)^i·χ_i cannot all agree. A necessary condition for the signs to come from
    /// one perturbed point set.
    #[test]
    fn five_point_signs_are_realizable() {
        let pts = lattice_points(3, 9);
        let mut checked = 0;
        for a in 0..9 {
            for b in a + 1..9 {
                for c in b + 1..9 {
                    for d in c + 1..9 {
                        for e in d + 1..9 {
                            let ids = [a, b, c, d, e];
                            let s: Vec<i32> = (0..5)
                                .map(|i| {
                                    let rest: Vec<usize> =
                                        ids.iter().copied().filter(|&x| x != ids[i]).collect();
                                    let p =
                                        [pts[rest[0]], pts[rest[1]], pts[rest[2]], pts[rest[3]]];
                                    let r = [rest[0], rest[1], rest[2], rest[3]].map(|x| x as u64);
                                    let v = sign(orient3d_sos(p, r));
                                    if i % 2 == 0 {
                                        v
                                    } else {
                                        -v
                                    }
                                })
                                .collect();
                            assert!(
                                !(s.iter().all(|&x| x > 0) || s.iter().all(|&x| x < 0)),
                                "{ids:?}: {s:?}"
                            );
                            checked += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(checked, 126);
    }
}
