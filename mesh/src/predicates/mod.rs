//! Exact geometric predicates. This module is the **only** caller of `robust`.
//!
//! Every predicate returns a sign enum, never a raw float. Conventions (CGAL's):
//! - [`orient3d`]`(a, b, c, d)` is [`Orientation::Positive`] when det[b−a, c−a, d−a] > 0, so the
//!   right-handed tetrahedron (0, e1, e2, e3) is positive. `robust::orient3d` has the opposite
//!   sign, and it is flipped here, once.
//! - [`insphere`]`(a, b, c, d, e)` is [`Sphere::Inside`] when e lies strictly inside the sphere
//!   through a, b, c, d, whatever the orientation of (a, b, c, d); it is [`Sphere::On`] when the
//!   five points are co-spherical or (a, b, c, d) is flat.
//! - [`insphere_sos`] never answers [`Sphere::On`]: ties are broken by a symbolic perturbation
//!   (below), so that a Delaunay tetrahedralization is unique.
//!
//! Each predicate first runs a semi-static floating-point filter with a proven error bound
//! ([`filter`]); only when the filter cannot decide does it call `robust`'s adaptive exact
//! arithmetic. Results are exact for coordinates that are 0 or of magnitude in
//! [2⁻¹⁴², 2²⁰¹] (outside that range intermediate values could overflow or underflow):
//! [`Domain::EXACT`], checked by [`check_domain`].
//!
//! # Symbolic perturbation
//! [`insphere_sos`] decides as if each point pᵢ were lifted to |pᵢ|² + εᵢ instead of |pᵢ|²,
//! with infinitesimals ordered by the **lexicographic order of the points** (x, then y, then
//! z): the greater point gets the far larger perturbation, as in CGAL (Devillers & Teillaud,
//! "Perturbations and vertex removal in a 3D Delaunay triangulation", 2003). The 5×5 lifted
//! determinant is linear in each εᵢ, and the coefficient of εᵢ is an orientation of the other
//! four points, so a zero determinant is resolved by walking the points from the greatest:
//! - if it is e, the query point, e is outside (its lift rose);
//! - if it is the vertex of index k, e is inside when the tetrahedron with vertex k replaced
//!   by e keeps its orientation, outside when it flips, and the walk goes on when it is flat.
//!
//! The walk stops at e at the latest, since (a, b, c, d) is not flat. Because the order
//! depends only on coordinates, any two programs, or the same program at any thread count or
//! vertex numbering, decide every tie the same way.

mod domain;
mod expansion;
pub mod filter;
mod sos;

pub use domain::{check_domain, Domain, DomainError};

pub use sos::orient3d_sos;

pub use filter::{gamma, Exactness};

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
    orient3d_with(a, b, c, d, &Exactness::NEVER)
}

/// [`orient3d`], with the exact-evaluation limits of the point set the points come from.
#[inline(always)]
#[must_use]
pub fn orient3d_with(
    a: [f64; 3],
    b: [f64; 3],
    c: [f64; 3],
    d: [f64; 3],
    ex: &Exactness,
) -> Orientation {
    match filter::orient3d(a, b, c, d, ex) {
        Some(v) => Orientation::from_f64(v),
        None => orient3d_exact(a, b, c, d),
    }
}

#[cold]
#[inline(never)]
fn orient3d_exact(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]) -> Orientation {
    // robust::orient3d(a,b,c,d) = det[a−d; b−d; c−d] = −det[b−a, c−a, d−a].
    Orientation::from_f64(robust::orient3d(c3(a), c3(b), c3(c), c3(d))).reversed()
}

/// The exact sign of det[b−a, c−a, v]: which side of the plane through a, b and c the
/// *direction* v points to, with the sign convention of [`orient3d`] (it is the sign of
/// `orient3d(a, b, c, a + t·v)` for every t > 0, without forming a + t·v, which would round).
///
/// An orthographic viewer looking along v sits at a − t·v for t → ∞, so it sees the side of
/// the plane where [`orient3d`] has the sign **opposite** to this one. A zero means v is
/// parallel to the plane (or a, b, c are collinear).
#[inline]
#[must_use]
pub fn orient_direction(a: [f64; 3], b: [f64; 3], c: [f64; 3], v: [f64; 3]) -> Orientation {
    match filter::orient_direction(a, b, c, v) {
        Some(x) => Orientation::from_f64(x),
        None => orient_direction_exact(a, b, c, v),
    }
}

#[cold]
#[inline(never)]
fn orient_direction_exact(a: [f64; 3], b: [f64; 3], c: [f64; 3], v: [f64; 3]) -> Orientation {
    use expansion::Expansion as E;
    let u: [E; 3] = std::array::from_fn(|k| E::diff(b[k], a[k]));
    let w: [E; 3] = std::array::from_fn(|k| E::diff(c[k], a[k]));
    // det[u; w; v] expanded along u.
    let minor = |i: usize, j: usize| w[i].scale(v[j]).add(&w[j].scale(v[i]).neg());
    let det = u[0]
        .mul(&minor(1, 2))
        .add(&u[1].mul(&minor(2, 0)))
        .add(&u[2].mul(&minor(0, 1)));
    match det.sign() {
        1 => Orientation::Positive,
        -1 => Orientation::Negative,
        _ => Orientation::Zero,
    }
}

/// For each face i of the tetrahedron `t` (the face opposite vertex i, its vertices in the
/// outward order of [`crate::ids::FACE_VERTICES`]), the exact [`orient3d`] of that face with
/// the point e; for a positively oriented `t` the sign is positive where e is strictly
/// outside face i. Equal to four [`orient3d`] calls, but the differences v − e and their
/// cross products are shared, so the filter costs about one orientation's worth of work.
///
/// Also returns, for each face, the float estimates (det, |n|²) with det = n·(e − a) and
/// n the face's outward normal, which callers may use for *margins* (never for signs), and
/// the largest |coordinate of vᵢ − e| (which bounds every term of those estimates).
#[inline]
#[must_use]
pub fn faces_orient3d(t: &[[f64; 3]; 4], e: [f64; 3]) -> ([Orientation; 4], [[f64; 2]; 4], f64) {
    let (dets, norms, bound, m) = filter::faces_orient3d(t, e);
    let est = [
        [dets[0], norms[0]],
        [dets[1], norms[1]],
        [dets[2], norms[2]],
        [dets[3], norms[3]],
    ];
    if dets.iter().all(|d| d.abs() > bound) {
        return (dets.map(Orientation::from_f64), est, m);
    }
    (faces_orient3d_exact(t, e, &dets, bound), est, m)
}

#[cold]
#[inline(never)]
fn faces_orient3d_exact(
    t: &[[f64; 3]; 4],
    e: [f64; 3],
    dets: &[f64; 4],
    bound: f64,
) -> [Orientation; 4] {
    std::array::from_fn(|i| {
        if dets[i].abs() > bound {
            Orientation::from_f64(dets[i])
        } else {
            let [a, b, c] = crate::ids::FACE_VERTICES[i].map(|l| t[l]);
            orient3d(a, b, c, e)
        }
    })
}

/// [`faces_orient3d`] with the signs packed as bit masks: bit i of the first mask is set
/// when face i's orientation is positive, of the second when it is negative (neither: zero).
/// Branch-free on the common path, for loops over millions of cells.
#[inline]
#[must_use]
pub fn faces_orient3d_bits(t: &[[f64; 3]; 4], e: [f64; 3]) -> (u8, u8, [[f64; 2]; 4], f64) {
    let (dets, norms, bound, m) = filter::faces_orient3d(t, e);
    let est = [
        [dets[0], norms[0]],
        [dets[1], norms[1]],
        [dets[2], norms[2]],
        [dets[3], norms[3]],
    ];
    let certain = (dets[0].abs() > bound)
        & (dets[1].abs() > bound)
        & (dets[2].abs() > bound)
        & (dets[3].abs() > bound);
    if certain {
        let mut pos = 0u8;
        let mut neg = 0u8;
        for (i, d) in dets.iter().enumerate() {
            pos |= u8::from(*d > 0.0) << i;
            neg |= u8::from(*d < 0.0) << i;
        }
        return (pos, neg, est, m);
    }
    let s = faces_orient3d_exact(t, e, &dets, bound);
    let mut pos = 0u8;
    let mut neg = 0u8;
    for (i, o) in s.iter().enumerate() {
        pos |= u8::from(*o == Orientation::Positive) << i;
        neg |= u8::from(*o == Orientation::Negative) << i;
    }
    (pos, neg, est, m)
}

/// [`faces_orient3d`] for a direction: for each face i of `t`, [`orient_direction`] of that
/// face (outward order) with v, and the float estimates (n·v, |n|²).
#[inline]
#[must_use]
pub fn faces_orient_direction(t: &[[f64; 3]; 4], v: [f64; 3]) -> ([Orientation; 4], [[f64; 2]; 4]) {
    let mut out = [Orientation::Zero; 4];
    let mut est = [[0.0; 2]; 4];
    for i in 0..4 {
        let [a, b, c] = crate::ids::FACE_VERTICES[i].map(|l| t[l]);
        let (s, det, nn) = match filter::orient_direction_with_normal(a, b, c, v) {
            (Some(d), nn) => (Orientation::from_f64(d), d, nn),
            (None, nn) => (orient_direction_exact(a, b, c, v), 0.0, nn),
        };
        out[i] = s;
        est[i] = [det, nn];
    }
    (out, est)
}

/// The exact sign of the 2D orientation of (a, b, c): positive when counter-clockwise.
#[inline]
#[must_use]
pub fn orient2d(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> Orientation {
    let p = |v: [f64; 2]| Coord { x: v[0], y: v[1] };
    Orientation::from_f64(robust::orient2d(p(a), p(b), p(c)))
}

/// Whether a, b and c lie on one line (exact): all three coordinate-plane projections are
/// collinear.
#[must_use]
pub fn collinear(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> bool {
    let proj = |p: [f64; 3], i: usize, j: usize| [p[i], p[j]];
    [(0, 1), (1, 2), (2, 0)]
        .iter()
        .all(|&(i, j)| orient2d(proj(a, i, j), proj(b, i, j), proj(c, i, j)) == Orientation::Zero)
}

/// Whether e lies inside, on or outside the sphere through a, b, c, d (exact).
#[must_use]
pub fn insphere(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3], e: [f64; 3]) -> Sphere {
    let o = orient3d(a, b, c, d);
    if o == Orientation::Zero {
        return Sphere::On;
    }
    let s = insphere_det_sign(&[a, b, c, d], e, &Exactness::NEVER);
    // Shewchuk's sign means "inside" for robust-positive, i.e. CGAL-negative, order.
    let s = if o == Orientation::Negative {
        s
    } else {
        s.reversed()
    };
    match s {
        Orientation::Positive => Sphere::Inside,
        Orientation::Negative => Sphere::Outside,
        Orientation::Zero => Sphere::On,
    }
}

/// The sign of Shewchuk's insphere determinant, filtered, then exact.
#[inline(always)]
fn insphere_det_sign(t: &[[f64; 3]; 4], e: [f64; 3], ex: &Exactness) -> Orientation {
    match filter::insphere(t, e, ex) {
        Some(v) => Orientation::from_f64(v),
        None => insphere_exact(t, e),
    }
}

#[cold]
#[inline(never)]
fn insphere_exact(t: &[[f64; 3]; 4], e: [f64; 3]) -> Orientation {
    let [a, b, c, d] = t.map(c3);
    Orientation::from_f64(robust::insphere(a, b, c, d, c3(e)))
}

/// Whether e is inside or outside the sphere through a, b, c, d, with ties broken by the
/// symbolic perturbation of the module docs; never [`Sphere::On`].
///
/// (a, b, c, d) may have either orientation but must not be flat, and e must differ from all
/// four; a flat tetrahedron gives [`Sphere::On`], and a repeated point gives whatever the
/// perturbation makes of it (callers merge duplicates first).
#[must_use]
pub fn insphere_sos(a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3], e: [f64; 3]) -> Sphere {
    match orient3d(a, b, c, d) {
        Orientation::Zero => Sphere::On,
        Orientation::Positive => insphere_positive_sos(&[a, b, c, d], e, &Exactness::NEVER),
        Orientation::Negative => insphere_positive_sos(&[b, a, c, d], e, &Exactness::NEVER),
    }
}

/// [`insphere_sos`] for a tetrahedron `t` known to be positively oriented (not checked),
/// with the exact-evaluation limits of its point set: the Delaunay kernel's test.
#[inline(always)]
#[must_use]
pub fn insphere_positive_sos(t: &[[f64; 3]; 4], e: [f64; 3], ex: &Exactness) -> Sphere {
    match insphere_det_sign(t, e, ex) {
        // CGAL-positive is robust-negative: Shewchuk's determinant is negative inside.
        Orientation::Negative => Sphere::Inside,
        Orientation::Positive => Sphere::Outside,
        Orientation::Zero => insphere_tie(*t, e, ex),
    }
}

/// Lexicographic order of points (x, then y, then z), the perturbation order. Coordinates
/// compare as numbers (−0 equals +0, as for duplicate detection); NaN compares equal to
/// everything, so callers reject it first.
#[inline]
#[must_use]
pub fn lex_cmp(p: &[f64; 3], q: &[f64; 3]) -> std::cmp::Ordering {
    use std::cmp::Ordering;
    for k in 0..3 {
        if p[k] < q[k] {
            return Ordering::Less;
        }
        if p[k] > q[k] {
            return Ordering::Greater;
        }
    }
    Ordering::Equal
}

#[cold]
#[inline(never)]
fn insphere_tie(t: [[f64; 3]; 4], e: [f64; 3], ex: &Exactness) -> Sphere {
    // Indices 0..4 are the vertices, 4 is e; visit them greatest point first. Usually the
    // first or second decides, so select the maximum each time instead of sorting.
    let all = [t[0], t[1], t[2], t[3], e];
    let mut left = [true; 5];
    for _ in 0..5 {
        let mut k = usize::MAX;
        for i in 0..5 {
            if left[i] && (k == usize::MAX || lex_cmp(&all[i], &all[k]).is_gt()) {
                k = i;
            }
        }
        if k == 4 {
            return Sphere::Outside;
        }
        left[k] = false;
        let mut r = t;
        r[k] = e;
        match orient3d_with(r[0], r[1], r[2], r[3], ex) {
            Orientation::Positive => return Sphere::Inside,
            Orientation::Negative => return Sphere::Outside,
            Orientation::Zero => {}
        }
    }
    Sphere::Outside
}

#[cfg(test)]
mod tests;
