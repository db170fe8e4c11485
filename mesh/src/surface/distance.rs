//! Distances to the surface through the winding number's hierarchy: the exact closest point
//! on each triangle (Ericson, "Real-Time Collision Detection", §5.1.5: the Voronoi regions of
//! the corners, then of the edges, then the face), nearest box first, boxes no nearer than
//! the best distance so far skipped.

use rayon::prelude::*;

use super::bvh::STACK;
use super::WindingNumber;
use crate::vector::{add, dot, scale, sub};

/// The point of the surface nearest to a query.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Closest {
    /// The nearest point.
    pub point: [f64; 3],
    /// Its distance from the query.
    pub distance: f64,
    /// The triangle it lies on (the first such in the hierarchy's order when several tie).
    pub triangle: u32,
}

impl WindingNumber {
    /// The nearest point of the surface; `None` when `q` is not finite.
    #[must_use]
    pub fn closest(&self, q: [f64; 3]) -> Option<Closest> {
        if !q.iter().all(|c| c.is_finite()) {
            return None;
        }
        let bvh = &self.bvh;
        let mut stack = [(0u32, 0.0f64); STACK];
        stack[0] = (0, bvh.root().box_dist2(q));
        let mut top = 1;
        let mut best = (f64::INFINITY, [0.0; 3], 0usize);
        while top > 0 {
            top -= 1;
            let (i, bd2) = stack[top];
            if bd2 >= best.0 {
                continue;
            }
            let node = &bvh.nodes[i as usize];
            if node.is_leaf() {
                let first = node.index as usize;
                for k in first..first + node.count as usize {
                    let p = closest_on_triangle(q, &bvh.tris[k]);
                    let d = sub(p, q);
                    let d2 = dot(d, d);
                    if d2 < best.0 {
                        best = (d2, p, k);
                    }
                }
            } else {
                let (l, r) = (i + 1, node.index);
                let dl = bvh.nodes[l as usize].box_dist2(q);
                let dr = bvh.nodes[r as usize].box_dist2(q);
                // The nearer child is popped first; ties go left.
                let (near, far) = if dr < dl {
                    ((r, dr), (l, dl))
                } else {
                    ((l, dl), (r, dr))
                };
                stack[top] = far;
                stack[top + 1] = near;
                top += 2;
            }
        }
        Some(Closest {
            point: best.1,
            distance: best.0.sqrt(),
            triangle: bvh.order[best.2],
        })
    }

    /// The distance from `q` to the surface (NaN when `q` is not finite).
    #[must_use]
    pub fn distance(&self, q: [f64; 3]) -> f64 {
        self.closest(q).map_or(f64::NAN, |c| c.distance)
    }

    /// The signed distance: [`WindingNumber::distance`], negative when `q` is inside
    /// ([`WindingNumber::is_inside`]: |w| ≥ ½), positive outside, +0 on the surface; NaN when
    /// `q` is not finite.
    #[must_use]
    pub fn signed_distance(&self, q: [f64; 3]) -> f64 {
        let d = self.distance(q);
        if d > 0.0 && self.is_inside(q) {
            -d
        } else {
            d
        }
    }

    /// [`WindingNumber::distance`] for many points, in parallel (same values, same order).
    #[must_use]
    pub fn distances(&self, qs: &[[f64; 3]]) -> Vec<f64> {
        qs.par_iter()
            .with_min_len(64)
            .map(|&q| self.distance(q))
            .collect()
    }

    /// [`WindingNumber::signed_distance`] for many points, in parallel (same values, same
    /// order).
    #[must_use]
    pub fn signed_distances(&self, qs: &[[f64; 3]]) -> Vec<f64> {
        qs.par_iter()
            .with_min_len(64)
            .map(|&q| self.signed_distance(q))
            .collect()
    }

    /// Whether some triangle is at distance ≤ `r` from `q` (a finite point): a search that
    /// stops at the first one and never opens a box farther than `r`.
    pub(crate) fn within(&self, q: [f64; 3], r: f64) -> bool {
        let bvh = &self.bvh;
        let r2 = r * r;
        let mut stack = [0u32; STACK];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let i = stack[top];
            let node = &bvh.nodes[i as usize];
            if node.box_dist2(q) > r2 {
                continue;
            }
            if node.is_leaf() {
                let first = node.index as usize;
                for t in &bvh.tris[first..first + node.count as usize] {
                    let d = sub(closest_on_triangle(q, t), q);
                    if dot(d, d) <= r2 {
                        return true;
                    }
                }
            } else {
                stack[top] = node.index;
                stack[top + 1] = i + 1;
                top += 2;
            }
        }
        false
    }
}

/// `n / d` clamped to [0, 1], and 0 when `d` is not positive (a degenerate edge or face in
/// floating point).
#[inline]
fn ratio(n: f64, d: f64) -> f64 {
    if d > 0.0 {
        (n / d).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The point of triangle `t` nearest to `p` (Ericson's Voronoi-region method).
pub(crate) fn closest_on_triangle(p: [f64; 3], t: &[[f64; 3]; 3]) -> [f64; 3] {
    let [a, b, c] = *t;
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return add(a, scale(ab, ratio(d1, d1 - d3)));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return add(a, scale(ac, ratio(d2, d2 - d6)));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return add(b, scale(sub(c, b), ratio(d4 - d3, (d4 - d3) + (d5 - d6))));
    }
    let sum = va + vb + vc;
    if sum > 0.0 {
        let inv = 1.0 / sum;
        add(a, add(scale(ab, vb * inv), scale(ac, vc * inv)))
    } else {
        // A sliver so thin that the face region vanished in rounding: the nearest of the
        // three sides.
        let seg = |u: [f64; 3], v: [f64; 3]| {
            let e = sub(v, u);
            add(u, scale(e, ratio(dot(sub(p, u), e), dot(e, e))))
        };
        let mut best = a;
        let mut best_d2 = f64::INFINITY;
        for q in [seg(a, b), seg(b, c), seg(c, a)] {
            let d = sub(q, p);
            if dot(d, d) < best_d2 {
                best_d2 = dot(d, d);
                best = q;
            }
        }
        best
    }
}
