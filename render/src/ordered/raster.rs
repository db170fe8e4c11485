//! Exact coverage of screen triangles by pixel centres, with the top-left fill rule.
//!
//! Pixel (i, j) is sampled at its centre (i + ½, j + ½) in the screen coordinates of
//! [`Camera::project`](crate::Camera::project) (columns right, rows down). A centre strictly
//! inside a triangle is covered; a centre exactly on an edge is covered only when the edge is
//! *inclusive*: for the triangle oriented positively, the edge a → b with b − a = (dx, dy) is
//! inclusive when dy < 0, or dy = 0 and dx > 0. The same edge seen from the triangle on its
//! other side runs b → a and is then exclusive, so two triangles that share an edge never
//! both cover a centre on it and never both miss one; at a shared vertex the rule gives the
//! centre to exactly one of the triangles around it (the usual top-left argument). Signs of
//! b − a are exact (a correctly rounded difference keeps its sign), and the side of each
//! centre is decided by a floating-point edge function certified by an error bound, else by
//! [`orient2d`]: the coverage is exact for the stored screen coordinates, so the cells of a
//! mesh, whose vertices are projected once and shared, cover every centre of their union's
//! interior exactly once and open no cracks.
//!
//! Rows are found from the triangle's extent; in each row the span's ends are estimated in
//! floating point and then fixed by the exact test, so the work per row is a few edge
//! evaluations whatever the span's length.

use tetvis_mesh::predicates::{gamma, orient2d, Orientation};

/// A pixel rectangle: columns `x0..x1`, rows `y0..y1` (ends exclusive).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) struct Clip {
    pub x0: u32,
    pub y0: u32,
    pub x1: u32,
    pub y1: u32,
}

/// The relative error bound of a float edge function (derivation in [`Edge::covers`]).
const EDGE_ERR: f64 = gamma(16);

/// The relative error bound of a row's float crossings (derivation at its use).
const CROSSING_ERR: f64 = gamma(32);

/// One directed edge of a positively oriented triangle.
#[derive(Copy, Clone, Debug)]
struct Edge {
    a: [f64; 2],
    b: [f64; 2],
    dx: f64,
    dy: f64,
    inclusive: bool,
}

impl Edge {
    fn new(a: [f64; 2], b: [f64; 2]) -> Self {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        Self {
            a,
            b,
            dx,
            dy,
            inclusive: dy < 0.0 || (dy == 0.0 && dx > 0.0),
        }
    }

    /// Whether centre `p` is on the covered side of the edge (exact).
    #[inline]
    fn covers(&self, p: [f64; 2]) -> bool {
        let t1 = self.dx * (p[1] - self.a[1]);
        let t2 = self.dy * (p[0] - self.a[0]);
        let e = t1 - t2;
        // Error bound (γₖ of `predicates::gamma`, u = 2⁻⁵³): each product carries the
        // roundings of its two differences and its own (|tᵢ| ≥ |exact monomial|·(1 − γ₃)),
        // the subtraction one more: |e − exact| ≤ γ₄·Σ|exact monomials|, which with the two
        // roundings of `err` itself γ₅·(|t1| + |t2|) covers. EDGE_ERR = γ₁₆ keeps the margin
        // of the 8ε = 16u used before (γ₁₆ exceeds it by a relative γ₁₆), so the exact test
        // sees the same centres; every centre it does not see is decided by a certain sign.
        let err = EDGE_ERR * (t1.abs() + t2.abs());
        if e > err {
            true
        } else if e < -err {
            false
        } else {
            match orient2d(self.a, self.b, p) {
                Orientation::Positive => true,
                Orientation::Negative => false,
                Orientation::Zero => self.inclusive,
            }
        }
    }

    /// [`Edge::covers`] with a precomputed bound `err` on the float edge function's error
    /// (valid for every point the caller passes).
    #[inline]
    fn covers_within(&self, p: [f64; 2], err: f64) -> bool {
        let e = self.dx * (p[1] - self.a[1]) - self.dy * (p[0] - self.a[0]);
        if e > err {
            true
        } else if e < -err {
            false
        } else {
            self.covers(p)
        }
    }

    /// The column (in screen units) where the edge crosses row line `y`, if it spans it.
    #[inline]
    fn crossing(&self, y: f64) -> Option<f64> {
        let (lo, hi) = if self.a[1] <= self.b[1] {
            (self.a[1], self.b[1])
        } else {
            (self.b[1], self.a[1])
        };
        if self.dy == 0.0 || y < lo || y > hi {
            return None;
        }
        Some(self.a[0] + (y - self.a[1]) * (self.dx / self.dy))
    }
}

/// The orientation-normalised edges of triangle `v`, or `None` when it is degenerate
/// (collinear vertices cover no centre; the triangles around them do).
fn edges(v: [[f64; 2]; 3]) -> Option<[Edge; 3]> {
    let v = match orient2d(v[0], v[1], v[2]) {
        Orientation::Positive => v,
        Orientation::Negative => [v[0], v[2], v[1]],
        Orientation::Zero => return None,
    };
    Some([
        Edge::new(v[0], v[1]),
        Edge::new(v[1], v[2]),
        Edge::new(v[2], v[0]),
    ])
}

/// Bounding boxes of at most this many pixel centres are tested centre by centre.
const SMALL_BOX: i64 = 24;

/// The largest screen coordinate [`spans`] accepts: edge functions of larger ones could
/// overflow. Renderers refuse cells that project this far (a vertex at the eye's depth).
pub(crate) const MAX_COORD: f64 = 1e100;

/// Calls `f(row, first, end)` for every row of `clip` whose pixel centres in columns
/// `first..end` (non-empty) are the ones covered by triangle `v` under the top-left rule.
/// Rows come in increasing order. Nothing is called for a degenerate triangle, or for
/// coordinates that are not finite or exceed [`MAX_COORD`].
pub(crate) fn spans(v: [[f64; 2]; 3], clip: &Clip, mut f: impl FnMut(u32, u32, u32)) {
    if clip.x0 >= clip.x1
        || clip.y0 >= clip.y1
        || v.iter()
            .flatten()
            .any(|c| c.abs().partial_cmp(&MAX_COORD) != Some(std::cmp::Ordering::Less))
    {
        return;
    }
    let Some(e) = edges(v) else {
        return;
    };
    let inside = |i: i64, y: f64| e.iter().all(|ed| ed.covers([i as f64 + 0.5, y]));
    let ymin = v[0][1].min(v[1][1]).min(v[2][1]);
    let ymax = v[0][1].max(v[1][1]).max(v[2][1]);
    let xmin = v[0][0].min(v[1][0]).min(v[2][0]);
    let xmax = v[0][0].max(v[1][0]).max(v[2][0]);
    // Small triangles (most cells of large meshes cover a few pixels): test the centres of
    // the bounding box one by one, which costs less than finding row crossings.
    let (bx0, bx1) = (
        ceil_i(xmin - 0.5).max(i64::from(clip.x0)),
        floor_i(xmax - 0.5).min(i64::from(clip.x1) - 1),
    );
    let (by0, by1) = (
        ceil_i(ymin - 0.5).max(i64::from(clip.y0)),
        floor_i(ymax - 0.5).min(i64::from(clip.y1) - 1),
    );
    // (`x − ½` rounds only where it is not exact; that can only widen the box by a column
    // or row, whose centres the tests below reject.)
    if bx0 > bx1 || by0 > by1 {
        return;
    }
    if (bx1 - bx0 + 1) * (by1 - by0 + 1) <= SMALL_BOX {
        // For centres in the box (within the triangle's extent, widened by one pixel),
        // |p − a| is at most the extent plus one per axis: each edge's error bound, once.
        let (w, h) = (xmax - xmin + 2.0, ymax - ymin + 2.0);
        // As in `Edge::covers`, with |p − a| ≤ (w, h) per axis (w and h rounded at most
        // twice each, inside the margin of EDGE_ERR over γ₅).
        let err = e.map(|ed| EDGE_ERR * (ed.dx.abs() * h + ed.dy.abs() * w));
        let inside = |i: i64, y: f64| {
            let p = [i as f64 + 0.5, y];
            e[0].covers_within(p, err[0])
                && e[1].covers_within(p, err[1])
                && e[2].covers_within(p, err[2])
        };
        for j in by0..=by1 {
            let y = j as f64 + 0.5;
            if y < ymin || y > ymax {
                continue;
            }
            let mut first = None;
            let mut last = 0;
            for i in bx0..=bx1 {
                if inside(i, y) {
                    first.get_or_insert(i);
                    last = i;
                } else if first.is_some() {
                    // Covered centres of a row are contiguous.
                    break;
                }
            }
            if let Some(first) = first {
                f(j as u32, first as u32, last as u32 + 1);
            }
        }
        return;
    }
    let xmax_abs = v[0][0].abs().max(v[1][0].abs()).max(v[2][0].abs());
    let dx_abs = e[0].dx.abs().max(e[1].dx.abs()).max(e[2].dx.abs());
    // A bound on the error of a row's float crossings: x = a + (y − a_y)·(dx/dy) with
    // |(y − a_y)/dy| ≤ 1 carries about 4ε|dx| + ε|x| = γ₈|dx| + γ₂|x| to first order; twice
    // that and more is kept: CROSSING_ERR = γ₃₂ (the 16ε = 32u used before, exceeded by a
    // relative γ₃₂), plus the smallest normal number against underflow.
    let delta = CROSSING_ERR * (xmax_abs + dx_abs) + f64::MIN_POSITIVE;
    // Rows whose centre line j + ½ lies in [ymin, ymax] (checked exactly below).
    let row_lo = clamp_index(floor_i(ymin - 0.5) - 1, clip.y0, clip.y1);
    let row_hi = clamp_index(floor_i(ymax - 0.5) + 2, clip.y0, clip.y1);
    let (col_lo, col_hi) = (i64::from(clip.x0), i64::from(clip.x1) - 1);
    for j in row_lo..row_hi {
        let y = f64::from(j) + 0.5;
        if y < ymin || y > ymax {
            continue;
        }
        // The row line along a horizontal edge: every candidate centre lies on that edge,
        // so the edge's rule decides the whole row (the exact end tests below agree).
        if e.iter()
            .any(|ed| ed.dy == 0.0 && ed.a[1] == y && !ed.inclusive)
        {
            continue;
        }
        // The float crossings of this row line with the triangle's boundary.
        let mut xl = f64::INFINITY;
        let mut xr = f64::NEG_INFINITY;
        for ed in &e {
            if let Some(x) = ed.crossing(y) {
                xl = xl.min(x);
                xr = xr.max(x);
            }
        }
        if xl > xr {
            continue;
        }
        // Centres farther than `delta` inside [xl, xr] are covered, farther outside are
        // not; at most one centre per end is nearer, and the exact test decides it.
        let mut first = ceil_i(xl - 0.5);
        if (first as f64 + 0.5) - xl < delta && !inside(first, y) {
            first += 1;
        } else if xl - (first as f64 - 0.5) < delta && inside(first - 1, y) {
            first -= 1;
        }
        let mut last = floor_i(xr - 0.5);
        if xr - (last as f64 + 0.5) < delta && !inside(last, y) {
            last -= 1;
        } else if (last as f64 + 1.5) - xr < delta && inside(last + 1, y) {
            last += 1;
        }
        let (first, last) = (first.max(col_lo), last.min(col_hi));
        if first <= last {
            f(j, first as u32, last as u32 + 1);
        }
    }
}

/// ⌊x⌋ for screen coordinates (|x| < [`MAX_COORD`]), saturated to ±2^40 (far outside any
/// image), without a libm call.
#[inline]
fn floor_i(x: f64) -> i64 {
    let x = x.clamp(-1.1e12, 1.1e12);
    let t = x as i64;
    if (t as f64) > x {
        t - 1
    } else {
        t
    }
}

/// ⌈x⌉, as [`floor_i`].
#[inline]
fn ceil_i(x: f64) -> i64 {
    -floor_i(-x)
}

/// `x` clamped to `[lo, hi]`.
fn clamp_index(x: i64, lo: u32, hi: u32) -> u32 {
    x.clamp(i64::from(lo), i64::from(hi)) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn covered(v: [[f64; 2]; 3], clip: &Clip) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        spans(v, clip, |j, a, b| out.extend((a..b).map(|i| (i, j))));
        out
    }

    /// Brute force: every centre of the clip against the three exact edge tests.
    fn brute(v: [[f64; 2]; 3], clip: &Clip) -> Vec<(u32, u32)> {
        let Some(e) = edges(v) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for j in clip.y0..clip.y1 {
            for i in clip.x0..clip.x1 {
                let p = [f64::from(i) + 0.5, f64::from(j) + 0.5];
                if e.iter().all(|ed| match orient2d(ed.a, ed.b, p) {
                    Orientation::Positive => true,
                    Orientation::Negative => false,
                    Orientation::Zero => ed.inclusive,
                }) {
                    out.push((i, j));
                }
            }
        }
        out
    }

    const CLIP: Clip = Clip {
        x0: 0,
        y0: 0,
        x1: 24,
        y1: 20,
    };

    #[test]
    fn spans_match_brute_force_on_random_and_grid_aligned_triangles() {
        let mut s = 12345u64;
        let mut rnd = |scale: f64| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * scale - 2.0
        };
        for k in 0..4000 {
            let v: [[f64; 2]; 3] = if k % 4 == 3 {
                // Small triangles (a few pixels), some with vertices on centres.
                let c = [rnd(24.0), rnd(20.0)];
                std::array::from_fn(|_| {
                    let p = [c[0] + rnd(3.0) + 0.5, c[1] + rnd(3.0) + 0.5];
                    if k % 8 == 3 {
                        [p[0].floor() + 0.5, p[1].floor() + 0.5]
                    } else {
                        p
                    }
                })
            } else if k % 3 == 0 {
                // Vertices on half-integers: edges through pixel centres (ties everywhere).
                std::array::from_fn(|_| {
                    [
                        (rnd(28.0) * 2.0).round() / 2.0,
                        (rnd(24.0) * 2.0).round() / 2.0,
                    ]
                })
            } else {
                std::array::from_fn(|_| [rnd(28.0), rnd(24.0)])
            };
            assert_eq!(covered(v, &CLIP), brute(v, &CLIP), "triangle {v:?}");
        }
    }

    /// A fan of triangles around a centre, and a grid of squares split both ways: every
    /// centre of the union is covered exactly once.
    #[test]
    fn shared_edges_and_vertices_are_covered_once() {
        let mut count = vec![0u32; (CLIP.x1 * CLIP.y1) as usize];
        let mut add = |v: [[f64; 2]; 3]| {
            for (i, j) in covered(v, &CLIP) {
                count[(j * CLIP.x1 + i) as usize] += 1;
            }
        };
        // A fan around the pixel centre (6.5, 6.5), with spokes through other centres.
        let c = [6.5, 6.5];
        let ring: Vec<[f64; 2]> = (0..12)
            .map(|k| {
                let a = f64::from(k) * std::f64::consts::PI / 6.0;
                [6.5 + (5.0 * a.cos()).round(), 6.5 + (5.0 * a.sin()).round()]
            })
            .collect();
        for k in 0..ring.len() {
            add([c, ring[k], ring[(k + 1) % ring.len()]]);
        }
        // Squares of side 2.5 on half-integer corners from x = 12, both diagonals used.
        for a in 0..3 {
            for b in 0..5 {
                let (x, y) = (12.5 + 2.5 * f64::from(a), 0.5 + 2.5 * f64::from(b));
                let q = [[x, y], [x + 2.5, y], [x + 2.5, y + 2.5], [x, y + 2.5]];
                if (a + b) % 2 == 0 {
                    add([q[0], q[1], q[2]]);
                    add([q[0], q[2], q[3]]);
                } else {
                    add([q[0], q[1], q[3]]);
                    add([q[1], q[2], q[3]]);
                }
            }
        }
        let once = |i: u32, j: u32| count[(j * CLIP.x1 + i) as usize];
        // Inside the fan's polygon (strictly), and inside the grid block (strictly).
        assert_eq!(once(6, 6), 1, "the fan's centre");
        for j in 1..12 {
            for i in 13..19 {
                assert_eq!(once(i, j), 1, "grid centre ({i}, {j})");
            }
        }
        assert!(count.iter().all(|&c| c <= 1), "a centre covered twice");
    }

    #[test]
    fn degenerate_and_unusable_triangles_cover_nothing() {
        assert!(covered([[1.0, 1.0], [5.0, 5.0], [9.0, 9.0]], &CLIP).is_empty());
        assert!(covered([[1.0, 1.0], [1.0, 1.0], [9.0, 3.0]], &CLIP).is_empty());
        assert!(covered([[f64::NAN, 1.0], [5.0, 5.0], [9.0, 1.0]], &CLIP).is_empty());
        assert!(covered([[f64::INFINITY, 1.0], [5.0, 5.0], [9.0, 1.0]], &CLIP).is_empty());
        // Huge but finite: clipped, no hang; past `MAX_COORD` nothing.
        let big = [[-1e90, -1e90], [1e90, -1e90], [0.0, 1e90]];
        assert_eq!(covered(big, &CLIP), brute(big, &CLIP));
        assert_eq!(covered(big, &CLIP).len(), 24 * 20);
        assert!(covered([[-1e200, -1e200], [1e200, -1e200], [0.0, 1e200]], &CLIP).is_empty());
    }
}
