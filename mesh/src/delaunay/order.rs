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

use crate::random::SplitMix64;
use crate::spatial::{hilbert_key, HILBERT_BITS as BITS};

/// Ranges at most this long are sorted whole.
const THRESHOLD: usize = 64;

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
    let mut rng = SplitMix64::new(seed ^ 0x5DEE_CE66_D1CE_4E5B);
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
    fn brio_is_a_seeded_permutation() {
        let mut rng = SplitMix64::new(1);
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
