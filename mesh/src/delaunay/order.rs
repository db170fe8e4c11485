//! Insertion order: a biased randomized insertion order (BRIO) whose rounds are each sorted
//! along a 3D Hilbert curve.
//!
//! The points are shuffled with a seeded generator; then, as in CGAL's multiscale sort and
//! geogram's `compute_BRIO_order` (ratio 1/8, threshold 64), the last 7/8 of the range is
//! sorted along the curve and the first 1/8 is ordered the same way, recursively. Insertion
//! goes front to back, so each round starts from a coarse triangulation of a random sample,
//! and consecutive points are close, which keeps the walks short. The order depends only on
//! the points and the seed, never on the thread count.

use rayon::prelude::*;

/// Bits per axis of the Hilbert keys (3 × 21 = 63 bits).
const BITS: u32 = 21;
/// Ranges at most this long are sorted whole.
const THRESHOLD: usize = 64;

/// A small, fast, seeded generator (SplitMix64).
#[derive(Clone, Debug)]
pub(crate) struct SplitMix(pub(crate) u64);

impl SplitMix {
    #[inline]
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform integer in `0..n` (`n > 0`), by multiply-shift.
    #[inline]
    pub(crate) fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }
}

/// The Hilbert index of a point with integer coordinates below 2^BITS (Skilling's
/// transpose algorithm, "Programming the Hilbert curve", 2004).
#[must_use]
pub fn hilbert_key(mut x: [u32; 3]) -> u64 {
    // Inverse undo of excess work.
    let m = 1u32 << (BITS - 1);
    let mut q = m;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    // Gray encode.
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    q = m;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    // Interleave the transposed bits, most significant first: bit b of x[k] goes to bit
    // 3b + 2 − k.
    spread(x[0]) << 2 | spread(x[1]) << 1 | spread(x[2])
}

/// The low 21 bits of `v`, moved to bits 0, 3, 6, … (magic-number bit spreading).
fn spread(v: u32) -> u64 {
    let mut x = u64::from(v) & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    (x | x << 2) & 0x1249_2492_4924_9249
}

/// Hilbert keys of all points, quantized in their bounding box.
fn keys(points: &[[f64; 3]]) -> Vec<u64> {
    let (lo, hi) = crate::Bounds::of(points).map_or(([0.0; 3], [0.0; 3]), |b| (b.min, b.max));
    let cells = f64::from(1u32 << BITS);
    let scale: [f64; 3] = std::array::from_fn(|k| {
        let w = hi[k] - lo[k];
        if w > 0.0 && w.is_finite() {
            cells / w
        } else {
            0.0
        }
    });
    let max = (1u32 << BITS) - 1;
    points
        .par_iter()
        .with_min_len(4096)
        .map(|p| {
            // A float is only an ordering hint here, never a decision.
            let q = std::array::from_fn(|k| (((p[k] - lo[k]) * scale[k]) as u32).min(max));
            hilbert_key(q)
        })
        .collect()
}

/// The BRIO order of `points` for `seed`: a permutation of `0..points.len()`.
#[must_use]
pub fn brio_order(points: &[[f64; 3]], seed: u64) -> Vec<u32> {
    let keys = keys(points);
    order_by(&keys, seed)
}

/// [`brio_order`], and for each point of that order two region numbers packed in a byte.
///
/// The low four bits split the Hilbert curve into `regions` (≤ 15) runs of about equal
/// numbers of points: each is compact in space (for four regions of uniform points, the four
/// columns x ≶ ½, y ≶ ½). The high four bits split the points at the median z, a plane
/// across those columns, so that the points near the first split's boundaries are, but for
/// those near where the boundaries cross it, well inside a region of the second.
#[must_use]
pub fn brio_order_with_regions(
    points: &[[f64; 3]],
    seed: u64,
    regions: usize,
) -> (Vec<u32>, Vec<u8>) {
    let keys = keys(points);
    let order = order_by(&keys, seed);
    let regions = regions.clamp(1, 15);
    // The last round is sorted along the curve and holds 7/8 of the points: its keys at
    // fractions j/regions are the splits.
    let n = order.len();
    let start = if n <= THRESHOLD { 0 } else { n / 8 };
    let round = &order[start..];
    let splits: Vec<u64> = (1..regions)
        .map(|j| {
            let i = (round.len() * j / regions).min(round.len().saturating_sub(1));
            round.get(i).map_or(u64::MAX, |&p| keys[p as usize])
        })
        .collect();
    let mut z: Vec<f64> = points.iter().map(|p| p[2]).collect();
    let zmid = if z.is_empty() {
        0.0
    } else {
        let m = z.len() / 2;
        *z.select_nth_unstable_by(m, f64::total_cmp).1
    };
    drop(z);
    let owners = order
        .par_iter()
        .with_min_len(4096)
        .map(|&p| {
            let a = splits.partition_point(|&s| s <= keys[p as usize]) as u8;
            let b = u8::from(points[p as usize][2] >= zmid);
            a | (b << 4)
        })
        .collect();
    (order, owners)
}

fn order_by(keys: &[u64], seed: u64) -> Vec<u32> {
    let n = keys.len();
    let mut order: Vec<u32> = (0..n as u32).collect();
    let mut rng = SplitMix(seed ^ 0x5DEE_CE66_D1CE_4E5B);
    for i in (1..n).rev() {
        order.swap(i, rng.below(i + 1));
    }
    let mut end = n;
    loop {
        let start = if end <= THRESHOLD { 0 } else { end / 8 };
        let round = &mut order[start..end];
        if round.len() > 1 << 14 {
            round.par_sort_unstable_by_key(|&i| (keys[i as usize], i));
        } else {
            round.sort_unstable_by_key(|&i| (keys[i as usize], i));
        }
        if start == 0 {
            break;
        }
        end = start;
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hilbert_keys_walk_a_continuous_curve() {
        // On a 2^k grid, consecutive keys are face-adjacent cells: that is the curve.
        let n = 8u32;
        let mut cells: Vec<(u64, [u32; 3])> = Vec::new();
        for x in 0..n {
            for y in 0..n {
                for z in 0..n {
                    // Scale to the top bits so that the key uses the full resolution.
                    let s = 1 << (BITS - 3);
                    cells.push((hilbert_key([x * s, y * s, z * s]), [x, y, z]));
                }
            }
        }
        cells.sort_unstable();
        for w in cells.windows(2) {
            let d: u32 = (0..3).map(|k| w[0].1[k].abs_diff(w[1].1[k])).sum();
            assert_eq!(d, 1, "{:?} -> {:?}", w[0].1, w[1].1);
        }
        let mut keys: Vec<u64> = cells.iter().map(|c| c.0).collect();
        keys.dedup();
        assert_eq!(keys.len(), 512);
    }

    #[test]
    fn spread_puts_bit_b_at_3b() {
        for b in 0..BITS {
            assert_eq!(spread(1 << b), 1u64 << (3 * b));
        }
        assert_eq!(spread((1 << BITS) - 1), 0x1249_2492_4924_9249);
    }

    #[test]
    fn brio_is_a_seeded_permutation() {
        let mut rng = SplitMix(1);
        let pts: Vec<[f64; 3]> = (0..5000)
            .map(|_| std::array::from_fn(|_| rng.next_u64() as f64 / u64::MAX as f64))
            .collect();
        let a = brio_order(&pts, 7);
        let mut s = a.clone();
        s.sort_unstable();
        assert!(s.iter().enumerate().all(|(i, &v)| v as usize == i));
        assert_eq!(a, brio_order(&pts, 7));
        assert_ne!(a, brio_order(&pts, 8));
    }
}
