//! Triangle coverage on snapped screen coordinates, in exact integer arithmetic.
//!
//! Every projected vertex is rounded once to a multiple of 2⁻¹⁴ pixel (shared vertices
//! round alike), and pixel centres are multiples of 2⁻¹⁴ too, so each edge function
//! E_ab(P) = (b − a) × (P − a) is an exact integer: two triangles on an edge see the same
//! values, with opposite signs. A centre is covered when it is strictly inside, or on an
//! inclusive edge (the top-left rule of `ordered::raster`: of the positively oriented
//! triangle, the edge a → b with b − a = (dx, dy) is inclusive when dy < 0, or dy = 0 and
//! dx > 0). The triangles of a mesh's faces then cover every centre of their union exactly
//! once; coordinates must stay below 2¹⁴ pixels (|E| < 2⁵⁹), else the caller uses the
//! floating-point rasterizer. The snapping moves vertices by at most 2⁻¹⁵ pixel.

/// Sub-pixel units per pixel.
const UNIT: f64 = 16384.0;

/// Screen coordinates at or beyond this (pixels) are not snapped.
pub(super) const LIMIT: f64 = 16384.0;

/// The snapped coordinate of `c` (|c| < [`LIMIT`]).
#[inline]
pub(super) fn snap(c: f64) -> i64 {
    (c * UNIT).round() as i64
}

/// Calls `f(row, column)` for every pixel centre in rows `y0..y1` and columns `0..w` that
/// triangle `v` covers. Nothing for a degenerate triangle.
#[inline]
pub(super) fn cover(v: [[i64; 2]; 3], y0: u32, y1: u32, w: u32, mut f: impl FnMut(u32, u32)) {
    let edge = |a: [i64; 2], b: [i64; 2], p: [i64; 2]| {
        (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    };
    let area = edge(v[0], v[1], v[2]);
    if area == 0 {
        return;
    }
    // Positive orientation: v, or v with its last two swapped.
    let p = if area > 0 { v } else { [v[0], v[2], v[1]] };
    // Edge k is opposite vertex k: (p1, p2), (p2, p0), (p0, p1).
    let ends = [(p[1], p[2]), (p[2], p[0]), (p[0], p[1])];
    let bias = ends.map(|(a, b)| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        i64::from(dy < 0 || (dy == 0 && dx > 0))
    });
    let step = ends.map(|(a, b)| -(b[1] - a[1]) * UNIT as i64);
    let half = UNIT as i64 / 2;
    let lo_x = p.iter().map(|q| q[0]).min().unwrap_or(0);
    let hi_x = p.iter().map(|q| q[0]).max().unwrap_or(0);
    let lo_y = p.iter().map(|q| q[1]).min().unwrap_or(0);
    let hi_y = p.iter().map(|q| q[1]).max().unwrap_or(0);
    let u = UNIT as i64;
    // Centres c·UNIT + half within [lo, hi].
    let first = |lo: i64| (lo - half).div_euclid(u) + i64::from((lo - half).rem_euclid(u) != 0);
    let last = |hi: i64| (hi - half).div_euclid(u);
    let (i0, i1) = (first(lo_x).max(0), last(hi_x).min(i64::from(w) - 1));
    let (j0, j1) = (
        first(lo_y).max(i64::from(y0)),
        last(hi_y).min(i64::from(y1) - 1),
    );
    if i0 > i1 || j0 > j1 {
        return;
    }
    // Per row: from the float estimate of the span's first column (fixed by exact tests),
    // the centres are tested exactly until the span ends (covered centres of a row are
    // contiguous).
    let inv = step.map(|s| if s > 0 { 1.0 / s as f64 } else { 0.0 });
    let need = bias.map(|b| 1 - b);
    for j in j0..=j1 {
        let py = j * u + half;
        let px = i0 * u + half;
        let e0 = ends.map(|(a, b)| edge(a, b, [px, py]));
        let at = |d: i64| -> [i64; 3] { std::array::from_fn(|k| e0[k] + d * step[k]) };
        let ok = |e: &[i64; 3]| (e[0] - need[0]) | (e[1] - need[1]) | (e[2] - need[2]) >= 0;
        let mut d = 0i64;
        for k in 0..3 {
            if step[k] > 0 && e0[k] < need[k] {
                // ⌈x⌉ without a libm call (x > 0 and small here).
                let x = ((need[k] - e0[k]) as f64 * inv[k]).min((i1 - i0 + 1) as f64);
                let g = x as i64;
                d = d.max(g + i64::from((g as f64) < x));
            }
        }
        // The estimate may be one column late or early.
        while d > 0 && ok(&at(d - 1)) {
            d -= 1;
        }
        let mut e = at(d);
        let mut i = i0 + d;
        let mut entered = false;
        while i <= i1 {
            if ok(&e) {
                entered = true;
                f(j as u32, i as u32);
            } else if entered {
                break;
            }
            for k in 0..3 {
                e[k] += step[k];
            }
            i += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tetvis_mesh::random::SplitMix64;

    /// A fan of triangles around a point covers each centre of its union exactly once,
    /// vertices on pixel centres and edges through them included.
    #[test]
    fn a_fan_covers_every_centre_once() {
        let mut rng = SplitMix64::new(5);
        for round in 0..50 {
            // The hub on a pixel centre, or near it.
            let centre = if round % 2 == 0 {
                [snap(8.5), snap(8.5)]
            } else {
                let d = |r: u64| (r % 1000) as f64 / 2500.0;
                [snap(8.5 + d(rng.next_u64())), snap(8.5 - d(rng.next_u64()))]
            };
            let n = 3 + (rng.next_u64() % 6) as usize;
            let ring: Vec<[i64; 2]> = (0..n)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / n as f64;
                    let r = if round % 3 == 0 {
                        6.0
                    } else {
                        4.0 + (rng.next_u64() % 300) as f64 / 100.0
                    };
                    [snap(8.5 + r * a.cos()), snap(8.5 + r * a.sin())]
                })
                .collect();
            let mut count = vec![0u32; 18 * 18];
            for k in 0..n {
                // Either orientation.
                let tri = if k % 2 == 0 {
                    [centre, ring[k], ring[(k + 1) % n]]
                } else {
                    [centre, ring[(k + 1) % n], ring[k]]
                };
                cover(tri, 0, 18, 18, |j, i| {
                    count[(j * 18 + i) as usize] += 1;
                });
            }
            assert!(count.iter().all(|&c| c <= 1), "a centre covered twice");
            // Every centre near the hub is covered once (the ring's edges stay at least
            // 4·cos(π/3) = 2 pixels from it).
            for j in 7..=9 {
                for i in 7..=9 {
                    assert_eq!(count[j * 18 + i], 1, "({i}, {j}) in round {round}");
                }
            }
        }
    }
}
