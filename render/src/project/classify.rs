//! Shirley–Tuchman classification of a projected tetrahedron (Shirley & Tuchman, "A
//! polygonal approximation to direct scalar volume rendering", 1990), from the
//! exact signs of the affine dependency of its four projected vertices.
//!
//! Four points p₀…p₃ of the plane satisfy Σ cₖ·(pₖ, 1) = 0 with cₖ = (−1)ᵏ·orient2d(the
//! other three, in increasing order) (the cofactors of the 4×4 determinant with a repeated
//! column). The sign pattern of (c₀, c₁, c₂, c₃) is the class:
//! - one sign alone against one or more of the other (zeros aside): that vertex is a convex
//!   combination of the others with positive weights −cₖ/c_t, so it projects inside (or on
//!   an edge of, or onto another vertex of) the triangle of the others: **class 1**, thick
//!   vertex t. A zero cₖ means the face opposite k is seen edge-on, and the sub-triangle
//!   that is that face's projection is empty: 3, 2 or 1 triangles remain.
//! - two and two: c_i·p_i + c_j·p_j = −(c_k·p_k + c_l·p_l) with c_i + c_j > 0, so the
//!   projected edges (i, j) and (k, l) cross: **class 2**, 4 triangles.
//! - all zero: the four points are collinear (the tetrahedron is seen edge-on as a
//!   segment): nothing is covered.
//!
//! The signs are exact ([`orient2d`]), so the class is that of the stored screen positions.

use tetvis_mesh::predicates::{orient2d, Orientation};

/// The class of a projected tetrahedron.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum Class {
    /// All four projected points on one line: covers no pixel centre.
    Flat,
    /// Vertex `thick` projects into the closed triangle of the other three.
    One {
        /// The interior (thick) vertex.
        thick: usize,
    },
    /// The projected edges `a` and `b` cross in their interiors (`a`: the vertices with
    /// c > 0).
    Two {
        /// One crossing edge.
        a: [usize; 2],
        /// The other.
        b: [usize; 2],
    },
}

fn sign(o: Orientation) -> i8 {
    match o {
        Orientation::Positive => 1,
        Orientation::Negative => -1,
        Orientation::Zero => 0,
    }
}

/// The exact signs of c₀…c₃ for the projected vertices `p`.
#[inline]
pub(crate) fn signs(p: &[[f64; 2]; 4]) -> [i8; 4] {
    [
        sign(orient2d(p[1], p[2], p[3])),
        -sign(orient2d(p[0], p[2], p[3])),
        sign(orient2d(p[0], p[1], p[3])),
        -sign(orient2d(p[0], p[1], p[2])),
    ]
}

/// The class of the sign pattern `c`.
#[inline]
pub(crate) fn classify(c: [i8; 4]) -> Class {
    let mut pos = [0usize; 4];
    let mut neg = [0usize; 4];
    let (mut np, mut nn) = (0, 0);
    for (k, &s) in c.iter().enumerate() {
        if s > 0 {
            pos[np] = k;
            np += 1;
        } else if s < 0 {
            neg[nn] = k;
            nn += 1;
        }
    }
    if np == 1 && nn >= 1 {
        Class::One { thick: pos[0] }
    } else if nn == 1 && np >= 1 {
        Class::One { thick: neg[0] }
    } else if np == 2 && nn == 2 {
        Class::Two {
            a: [pos[0], pos[1]],
            b: [neg[0], neg[1]],
        }
    } else {
        // All zero; the other patterns cannot occur (Σ cₖ = 0).
        Class::Flat
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn class(p: [[f64; 2]; 4]) -> Class {
        classify(signs(&p))
    }

    #[test]
    fn every_class_and_degeneracy() {
        let tri = [[0.0, 0.0], [8.0, 0.0], [0.0, 8.0]];
        // Class 1: vertex 3 inside, and each vertex in turn.
        for t in 0..4 {
            let mut p = [[0.0; 2]; 4];
            let mut o = tri.iter();
            for (k, q) in p.iter_mut().enumerate() {
                *q = if k == t {
                    [2.0, 2.0]
                } else {
                    *o.next().expect("three")
                };
            }
            assert_eq!(class(p), Class::One { thick: t }, "{p:?}");
        }
        // Class 2: edges (0, 1) and (2, 3) cross.
        let c = class([[0.0, 0.0], [4.0, 4.0], [4.0, 0.0], [0.0, 4.0]]);
        assert!(
            matches!(c, Class::Two { a, b } if (a == [0, 1] && b == [2, 3]) || (a == [2, 3] && b == [0, 1])),
            "{c:?}"
        );
        // A vertex on an edge of the others: class 1 with that vertex thick.
        assert_eq!(
            class([[0.0, 0.0], [8.0, 0.0], [0.0, 8.0], [4.0, 0.0]]),
            Class::One { thick: 3 }
        );
        // A vertex at the crossing of the other two... is on the segment of two others:
        // (2, 2) lies on the segment from (0, 0) to (4, 4).
        assert_eq!(
            class([[0.0, 0.0], [4.0, 4.0], [2.0, 2.0], [4.0, 0.0]]),
            Class::One { thick: 2 }
        );
        // Two vertices on one screen point: one of them is thick, the other its partner.
        let c = class([[1.0, 1.0], [5.0, 1.0], [1.0, 1.0], [1.0, 6.0]]);
        assert!(
            c == Class::One { thick: 0 } || c == Class::One { thick: 2 },
            "{c:?}"
        );
        // All collinear, and all on one point: nothing.
        assert_eq!(
            class([[0.0, 0.0], [1.0, 1.0], [3.0, 3.0], [2.0, 2.0]]),
            Class::Flat
        );
        assert_eq!(class([[1.0, 2.0]; 4]), Class::Flat);
    }
}
