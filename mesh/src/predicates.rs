//! Exact geometric predicates. This module is the **only** caller of `robust`.
//!
//! Every predicate returns a sign enum, never a raw float. Conventions (CGAL's):
//! - [`orient3d`]`(a, b, c, d)` is [`Orientation::Positive`] when det[b−a, c−a, d−a] > 0, so the
//!   right-handed tetrahedron (0, e1, e2, e3) is positive. `robust::orient3d` has the opposite
//!   sign, and it is flipped here, once.
//! - [`insphere`]`(a, b, c, d, e)` is [`Sphere::Inside`] when e lies strictly inside the sphere
//!   through a, b, c, d, whatever the orientation of (a, b, c, d); it is [`Sphere::On`] when the
//!   five points are co-spherical or (a, b, c, d) is flat.

use robust::{Coord, Coord3D};

/// The sign of an orientation determinant.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Orientation {
    /// Strictly positive (right-handed tetrahedron, or counter-clockwise triangle).
    Positive,
    /// Exactly zero: the points are coplanar (collinear in 2D).
    Zero,
    /// Strictly negative.
    Negative,
}

impl Orientation {
    fn from_f64(v: f64) -> Self {
        if v > 0.0 {
            Self::Positive
        } else if v < 0.0 {
            Self::Negative
        } else {
            Self::Zero
        }
    }

    /// The opposite sign.
    #[must_use]
    pub const fn reversed(self) -> Self {
        match self {
            Self::Positive => Self::Negative,
            Self::Negative => Self::Positive,
            Self::Zero => Self::Zero,
        }
    }
}

/// Where a point lies against a sphere.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Sphere {
    /// Strictly inside.
    Inside,
    /// On the sphere (or the sphere is degenerate).
    On,
    /// Strictly outside.
    Outside,
}

#[inline]
fn c3(p: [f64; 3]) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// The exact sign of det[b−a, c−a, d−a].
#[inline]
#[must_use]
pub fn orient3d(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> Orientation {
    // robust::orient3d(a,b,c,d) = det[a−d; b−d; c−d] = −det[b−a, c−a, d−a].
    Orientation::from_f64(robust::orient3d(c3(a), c3(b), c3(c), c3(d))).reversed()
}

/// The exact sign of the 2D orientation of (a, b, c): positive when counter-clockwise.
#[inline]
#[must_use]
pub fn orient2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> Orientation {
    let p = |v: [f64; 2]| Coord { x: v[0], y: v[1] };
    Orientation::from_f64(robust::orient2d(p(a), p(b), p(c)))
}

/// Whether e lies inside, on or outside the sphere through a, b, c, d (exact).
#[must_use]
pub fn insphere(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3], e: [f64; 3]) -> Sphere {
    // robust::insphere is positive for "inside" only when robust::orient3d(a,b,c,d) > 0.
    let o = robust::orient3d(c3(a), c3(b), c3(c), c3(d));
    if o == 0.0 {
        return Sphere::On;
    }
    let s = robust::insphere(c3(a), c3(b), c3(c), c3(d), c3(e));
    let s = if o > 0.0 { s } else { -s };
    if s > 0.0 {
        Sphere::Inside
    } else if s < 0.0 {
        Sphere::Outside
    } else {
        Sphere::On
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const O: [f64; 3] = [0.0, 0.0, 0.0];
    const E1: [f64; 3] = [1.0, 0.0, 0.0];
    const E2: [f64; 3] = [0.0, 1.0, 0.0];
    const E3: [f64; 3] = [0.0, 0.0, 1.0];

    #[test]
    fn unit_tet_pins_orientation_convention() {
        assert_eq!(orient3d(O, E1, E2, E3), Orientation::Positive);
        assert_eq!(orient3d(O, E2, E1, E3), Orientation::Negative);
        assert_eq!(orient3d(O, E1, E2, [0.3, 0.3, 0.0]), Orientation::Zero);
        assert_eq!(orient3d(O, E1, E2, [0.0, 0.0, -1.0]), Orientation::Negative);
    }

    #[test]
    fn unit_tet_pins_insphere_convention() {
        for (a, b) in [(E1, E2), (E2, E1)] {
            assert_eq!(insphere(O, a, b, E3, [0.25, 0.25, 0.25]), Sphere::Inside);
            assert_eq!(insphere(O, a, b, E3, [2.0, 2.0, 2.0]), Sphere::Outside);
            assert_eq!(insphere(O, a, b, E3, [1.0, 1.0, 1.0]), Sphere::On);
        }
        assert_eq!(insphere(O, E1, E2, [1.0, 1.0, 0.0], E3), Sphere::On);
    }

    #[test]
    fn orient2d_counter_clockwise_is_positive() {
        assert_eq!(
            orient2d([0.0, 0.0], [1.0, 0.0], [0.0, 1.0]),
            Orientation::Positive
        );
    }

    #[test]
    fn orient3d_is_exact_near_degeneracy() {
        // d is on the plane z = x·2^-60 only in exact arithmetic; the naive determinant
        // rounds to zero, the exact one is positive.
        let t = 2f64.powi(-60);
        let d = [1.0, 1.0, t];
        assert_eq!(orient3d(O, E1, E2, d), Orientation::Positive);
    }
}
