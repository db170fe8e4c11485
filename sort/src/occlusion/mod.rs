//! The exact pairwise relation of two tetrahedra for a view: which one hides the other.
//!
//! # Method
//! Let A and B be non-flat tetrahedra (the eight vertices p₀…p₇, A's first). Two facts about
//! convex polytopes reduce every question to signs of [`orient3d`] and [`View::side`] on the
//! input points, with no constructed point:
//!
//! 1. **Some ray meets both interiors** ⟺ no *view plane* weakly separates A and B. A view
//!    plane is a plane through the eye (perspective) or parallel to the direction
//!    (orthographic). The weakly separating view planes form a pointed polyhedral cone
//!    (A is not flat), so if there is one there is an extreme one, and that passes through
//!    two vertices x, y of A ∪ B (with x, y and the eye not collinear, or x − y not parallel
//!    to the direction). The side of a point z of the view plane through x and y is the sign
//!    of `view.side(x, y, z)` (for an eye e: orient3d(x, y, z, e) = −orient3d(e, x, y, z)).
//!    So the 28 pairs of vertices are the only candidates. For perspective this is the
//!    statement about **half-lines**: the open cones of directions from the eye towards
//!    int A and int B are disjoint exactly when a plane through the eye separates them, so
//!    A and B in opposite directions from the eye are [`Occlusion::Disjoint`].
//! 2. **The interiors are disjoint** ⟺ some plane weakly separates A and B. By the same
//!    extreme-ray argument (in the 4-dimensional cone of planes), there is then one through
//!    three non-collinear vertices of A ∪ B: a face plane of A or B, or a plane through an
//!    edge of one and a vertex of the other. Those are all 56 triples of the eight
//!    vertices, and the sides are signs of [`orient3d`] on input points. (This replaces the
//!    usual edge–edge axes, whose planes through an edge parallel to another edge would need
//!    a new five-point predicate.)
//!
//! If some ray meets both interiors and a plane H weakly separates them, every such ray
//! crosses H once, from the viewer's side to the other: the cell on the viewer's side of H
//! is in front, for every ray (the viewer cannot lie on H, or no ray would meet both). If
//! no plane separates them the interiors intersect: [`Occlusion::Intersecting`]. Cells
//! with disjoint interiors can never be ordered inconsistently by two rays, so
//! `Intersecting` happens exactly when the interiors intersect.
//!
//! A query costs at most 56 view-plane signs and 70 orientations (each sign is computed
//! once and cached), usually far fewer: the search stops at the first separating plane.

use tetvis_mesh::predicates::{orient3d, Orientation};

use crate::view::View;

/// How two tetrahedra relate for a view.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Occlusion {
    /// No ray from the viewer passes through the interiors of both (also when either is
    /// flat).
    Disjoint,
    /// Some ray meets the interiors of both, and it meets the first one first (so the first
    /// must be drawn after the second, back to front).
    FirstInFront,
    /// Some ray meets both, the second first.
    SecondInFront,
    /// The interiors intersect, or rays disagree (no order of the two is correct): such
    /// cells must be split.
    Intersecting,
}

impl Occlusion {
    /// The relation with the two cells swapped.
    #[must_use]
    pub const fn swapped(self) -> Self {
        match self {
            Self::FirstInFront => Self::SecondInFront,
            Self::SecondInFront => Self::FirstInFront,
            other => other,
        }
    }
}

/// Index of the sorted triple i < j < k < 8 among the 56 triples.
const RANK3: [u8; 512] = {
    let mut t = [u8::MAX; 512];
    let mut n = 0u8;
    let mut i = 0;
    while i < 8 {
        let mut j = i + 1;
        while j < 8 {
            let mut k = j + 1;
            while k < 8 {
                t[(i << 6) | (j << 3) | k] = n;
                n += 1;
                k += 1;
            }
            j += 1;
        }
        i += 1;
    }
    t
};

/// Index of the sorted quadruple i < j < k < l < 8 among the 70 quadruples.
const RANK4: [u8; 4096] = {
    let mut t = [u8::MAX; 4096];
    let mut n = 0u8;
    let mut i = 0;
    while i < 8 {
        let mut j = i + 1;
        while j < 8 {
            let mut k = j + 1;
            while k < 8 {
                let mut l = k + 1;
                while l < 8 {
                    t[(i << 9) | (j << 6) | (k << 3) | l] = n;
                    n += 1;
                    l += 1;
                }
                k += 1;
            }
            j += 1;
        }
        i += 1;
    }
    t
};

/// Sorts `v` in place and says whether an odd number of swaps was needed.
fn sort_parity<const N: usize>(v: &mut [usize; N]) -> bool {
    let mut odd = false;
    for i in 1..N {
        let mut j = i;
        while j > 0 && v[j - 1] > v[j] {
            v.swap(j - 1, j);
            odd = !odd;
            j -= 1;
        }
    }
    odd
}

const UNKNOWN: i8 = 2;

fn to_i8(o: Orientation) -> i8 {
    match o {
        Orientation::Positive => 1,
        Orientation::Negative => -1,
        Orientation::Zero => 0,
    }
}

/// The eight vertices and the signs computed so far (each determinant is evaluated once,
/// then its antisymmetry gives every permutation).
struct Signs<'v> {
    p: [[f64; 3]; 8],
    /// For each vertex, the first vertex with the same coordinates (a shared vertex of the
    /// two cells is one point: its repeated determinants are zero without evaluation).
    canon: [usize; 8],
    view: &'v View,
    side: [i8; 56],
    orient: [i8; 70],
}

impl Signs<'_> {
    /// `view.side(p[i], p[j], p[k])` as −1, 0 or 1.
    fn side(&mut self, i: usize, j: usize, k: usize) -> i8 {
        let [i, j, k] = [i, j, k].map(|x| self.canon[x]);
        if i == j || j == k || i == k {
            return 0;
        }
        let mut s = [i, j, k];
        let odd = sort_parity(&mut s);
        let r = RANK3[(s[0] << 6) | (s[1] << 3) | s[2]] as usize;
        if self.side[r] == UNKNOWN {
            self.side[r] = to_i8(self.view.side(self.p[s[0]], self.p[s[1]], self.p[s[2]]));
        }
        if odd {
            -self.side[r]
        } else {
            self.side[r]
        }
    }

    /// `orient3d(p[i], p[j], p[k], p[l])` as −1, 0 or 1.
    fn orient(&mut self, i: usize, j: usize, k: usize, l: usize) -> i8 {
        let [i, j, k, l] = [i, j, k, l].map(|x| self.canon[x]);
        if i == j || i == k || i == l || j == k || j == l || k == l {
            return 0;
        }
        let mut s = [i, j, k, l];
        let odd = sort_parity(&mut s);
        let r = RANK4[(s[0] << 9) | (s[1] << 6) | (s[2] << 3) | s[3]] as usize;
        if self.orient[r] == UNKNOWN {
            let [a, b, c, d] = s.map(|x| self.p[x]);
            self.orient[r] = to_i8(orient3d(a, b, c, d));
        }
        if odd {
            -self.orient[r]
        } else {
            self.orient[r]
        }
    }
}

/// Whether the sign function `sign` over the eight vertices (A = 0..4, B = 4..8) weakly
/// separates A from B, and if so the side A is on (−1 or 1). A plane with every sign zero
/// (a degenerate one) separates nothing.
fn separates(mut sign: impl FnMut(usize) -> i8) -> Option<i8> {
    // Bit 0: a vertex of A is positive, 1: A negative, 2: B positive, 3: B negative.
    let mut seen = 0u8;
    for m in 0..8 {
        let s = sign(m);
        let bit = match (m < 4, s) {
            (_, 0) => 0,
            (true, 1) => 1,
            (true, _) => 2,
            (false, 1) => 4,
            (false, _) => 8,
        };
        seen |= bit;
        // A on the negative side needs no A positive and no B negative; the mirror needs
        // no A negative and no B positive.
        if seen & 0b1001 != 0 && seen & 0b0110 != 0 {
            return None;
        }
    }
    if seen == 0 {
        None
    } else if seen & 0b1001 == 0 {
        Some(-1)
    } else {
        Some(1)
    }
}

/// Candidate pairs for view planes: edges of A, edges of B, then one vertex of each.
const PAIRS: [(usize, usize); 28] = {
    let mut t = [(0usize, 0usize); 28];
    let mut n = 0;
    let mut half = 0;
    while half < 2 {
        let o = half * 4;
        let mut i = 0;
        while i < 4 {
            let mut j = i + 1;
            while j < 4 {
                t[n] = (o + i, o + j);
                n += 1;
                j += 1;
            }
            i += 1;
        }
        half += 1;
    }
    let mut i = 0;
    while i < 4 {
        let mut j = 4;
        while j < 8 {
            t[n] = (i, j);
            n += 1;
            j += 1;
        }
        i += 1;
    }
    t
};

/// Candidate planes: the faces of A and B, then edge + vertex triples.
const TRIPLES: [(usize, usize, usize); 56] = {
    let mut t = [(0usize, 0usize, 0usize); 56];
    let mut n = 0;
    // Pass 0: triples inside A or inside B; pass 1: the mixed ones.
    let mut pass = 0;
    while pass < 2 {
        let mut i = 0;
        while i < 8 {
            let mut j = i + 1;
            while j < 8 {
                let mut k = j + 1;
                while k < 8 {
                    let in_a = (i < 4) as usize + (j < 4) as usize + (k < 4) as usize;
                    let pure = in_a == 0 || in_a == 3;
                    if pure == (pass == 0) {
                        t[n] = (i, j, k);
                        n += 1;
                    }
                    k += 1;
                }
                j += 1;
            }
            i += 1;
        }
        pass += 1;
    }
    t
};

/// The exact relation of tetrahedra `a` and `b` for `view` (see the module docs). The
/// vertex order of either cell does not matter; a flat cell has no interior and gives
/// [`Occlusion::Disjoint`]. The view should pass [`View::validate`] and the coordinates be
/// in the predicates' exact range.
#[must_use]
pub fn occlusion(view: &View, a: &[[f64; 3]; 4], b: &[[f64; 3]; 4]) -> Occlusion {
    if orient3d(a[0], a[1], a[2], a[3]) == Orientation::Zero
        || orient3d(b[0], b[1], b[2], b[3]) == Orientation::Zero
    {
        return Occlusion::Disjoint;
    }
    let p = [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]];
    let canon = std::array::from_fn(|m| (0..m).find(|&j| p[j] == p[m]).unwrap_or(m));
    let mut s = Signs {
        p,
        canon,
        view,
        side: [UNKNOWN; 56],
        orient: [UNKNOWN; 70],
    };
    // 1. A view plane separating them: no ray meets both interiors.
    for &(i, j) in &PAIRS {
        if s.canon[i] == s.canon[j] {
            continue;
        }
        if separates(|m| s.side(i, j, m)).is_some() {
            return Occlusion::Disjoint;
        }
    }
    // 2. A plane separating them: the viewer's side of it decides.
    for &(i, j, k) in &TRIPLES {
        let c = [i, j, k].map(|x| s.canon[x]);
        if c[0] == c[1] || c[1] == c[2] || c[0] == c[2] {
            continue;
        }
        if let Some(a_side) = separates(|m| s.orient(i, j, k, m)) {
            let viewer = to_i8(view.side(s.p[i], s.p[j], s.p[k]));
            return if viewer == a_side {
                Occlusion::FirstInFront
            } else if viewer == -a_side {
                Occlusion::SecondInFront
            } else {
                // Unreachable: a viewer on a separating plane sees no ray through both.
                Occlusion::Disjoint
            };
        }
    }
    Occlusion::Intersecting
}

#[cfg(test)]
mod tests;
