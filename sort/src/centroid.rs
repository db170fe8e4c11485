//! The centroid-depth sort: VTK's `vtkCellCenterDepthSort`, as an approximate baseline.
//!
//! Each cell gets one depth, [`View::depth`] of its centroid: the squared distance to the eye
//! under perspective (better than VTK, which projects every centroid onto the one direction
//! from the camera to the focal point, and so is wrong for off-axis cells under a wide field
//! of view), or the coordinate along the direction under orthographic viewing. Cells are then
//! sorted by that depth. This is **not** a visibility order in general: it fails beside a
//! large cell (a long thin tetrahedron along the view direction has its centroid far back,
//! behind a small neighbour that it hides), across the gaps of non-convex meshes, and on
//! cycles, where no order exists; VTK's `vtkVisibilitySort` documents that its subclasses
//! "are not required to give an absolutely correct sorting". It exists to be compared
//! against, and as the fast fallback.
//!
//! # Determinism
//! The order is a total order on (depth, cell index): front to back is increasing depth with
//! ties in increasing cell index, and back to front is its exact reverse. Depths are mapped
//! to `u64` keys whose unsigned order is the order of the depths (−0 and +0 are one key, and
//! every NaN is one key above +∞, so a cell with a NaN depth is the farthest), so no
//! comparison is ever undefined. Keys are computed in parallel, each from its own cell only,
//! and sorted by stable LSD radix sorts whose parallel passes write to positions fixed by
//! the counts alone; the result does not depend on the thread count or scheduling.

use rayon::prelude::*;

use crate::{Direction, SortError, View};

/// Cells per parallel task when computing keys and counting digits.
const CHUNK: usize = 1 << 14;

/// Below this many cells the radix passes run on one thread.
const PARALLEL_MIN: usize = 1 << 16;

/// The centroid-depth order of tetrahedra `cells` (point ids into `points`) for `view`.
///
/// Back to front is decreasing centroid depth, ties in decreasing cell index; front to back
/// is the exact reverse. See the module docs for the depth and the tie rule.
///
/// # Errors
/// [`SortError::BadMesh`] when a cell names a point that does not exist,
/// [`SortError::TooLarge`] when there are more than 2³² cells (an order holds `u32` cell
/// ids).
pub fn centroid_order(
    points: &[[f64; 3]],
    cells: &[[u32; 4]],
    view: &View,
    direction: Direction,
) -> Result<Vec<u32>, SortError> {
    if u32::try_from(cells.len().saturating_sub(1)).is_err() {
        return Err(SortError::TooLarge {
            reason: format!("{} cells: an order holds at most 2^32 cells", cells.len()),
        });
    }
    let b = index_bits(cells.len());
    let low = (1u64 << b) - 1;
    // One pass: each cell's key, cut to its upper bits, with the cell index packed below;
    // and the bits in which the words differ (where the OR and the AND of all differ).
    let mut words = vec![0u64; cells.len()];
    let (or, and, missing) = words
        .par_chunks_mut(CHUNK)
        .zip(cells.par_chunks(CHUNK))
        .enumerate()
        .map(|(ci, (out, cs))| {
            let (mut or, mut and, mut missing) = (0u64, u64::MAX, false);
            for (j, (o, c)) in out.iter_mut().zip(cs).enumerate() {
                let i = (ci * CHUNK + j) as u64;
                *o = match cell_depth(points, c, view) {
                    Some(d) => (depth_key(d) & !low) | i,
                    None => {
                        missing = true;
                        i
                    }
                };
                or |= *o;
                and &= *o;
            }
            (or, and, missing)
        })
        .reduce(
            || (0, u64::MAX, false),
            |a, b| (a.0 | b.0, a.1 & b.1, a.2 || b.2),
        );
    if missing {
        let np = points.len();
        if let Some(bad) = cells
            .iter()
            .position(|c| c.iter().any(|&v| v as usize >= np))
        {
            return Err(SortError::BadMesh {
                reason: format!(
                    "cell {bad} names a point out of range ({np} points): {:?}",
                    cells[bad]
                ),
            });
        }
    }
    // Every point exists: the depth is defined for every cell.
    let key = |i: usize| depth_key(cell_depth(points, &cells[i], view).unwrap_or(f64::NAN));
    Ok(sort_packed(
        words,
        b,
        or ^ and,
        key,
        direction == Direction::BackToFront,
    ))
}

/// The depth of the centroid of cell `c`, or `None` when it names a missing point.
#[inline]
fn cell_depth(points: &[[f64; 3]], c: &[u32; 4], view: &View) -> Option<f64> {
    let mut s = [0.0f64; 3];
    for &v in c {
        let p = points.get(v as usize)?;
        for a in 0..3 {
            s[a] += p[a];
        }
    }
    Some(view.depth(s.map(|x| x * 0.25)))
}

/// Maps a depth to a key whose unsigned order is the depth order: −0 and +0 map to one key,
/// and every NaN to one key above +∞.
#[inline]
#[must_use]
pub(crate) fn depth_key(d: f64) -> u64 {
    // Adding +0 turns −0 into +0 and leaves every other value as it is.
    let d = if d.is_nan() { f64::NAN.abs() } else { d + 0.0 };
    let bits = d.to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | (1 << 63)
    }
}

/// Bits enough for every index below `n` (at least 1, at most 32).
fn index_bits(n: usize) -> u32 {
    (u64::BITS - (n.max(2) as u64 - 1).leading_zeros()).min(32)
}

/// The indices sorted by (key, index) increasing (decreasing when `reverse`), from `w`: word
/// i holds the key of index i with its lower `b` bits replaced by i (b bits hold every
/// index), `key(i)` is the whole key, and `differ` has (at least) the bits that are not the
/// same in every word.
///
/// The words are sorted by their upper 64 − b bits with a stable radix sort, which keeps
/// equal upper parts in index order. Each run of equal upper parts (rare: it needs depths
/// that agree to about 52 − b significant bits) is then sorted the same way on (the lower b
/// bits of the key, index), which also fits in a word. Sorting 8-byte words instead of
/// (key, index) pairs halves the memory traffic.
fn sort_packed(
    mut w: Vec<u64>,
    b: u32,
    differ: u64,
    key: impl Fn(usize) -> u64 + Sync,
    reverse: bool,
) -> Vec<u32> {
    let low = (1u64 << b) - 1;
    sort_upper(&mut w, b, Some(differ));
    // Runs of equal upper parts: sort each on the lower bits of the key.
    let mut runs = Vec::new();
    let mut a = 0;
    while a < w.len() {
        let mut e = a + 1;
        while e < w.len() && (w[e] ^ w[a]) & !low == 0 {
            e += 1;
        }
        if e - a > 1 {
            runs.push(a..e);
        }
        a = e;
    }
    let mut rest: &mut [u64] = &mut w;
    let mut at = 0;
    let mut pieces = Vec::with_capacity(runs.len());
    for r in &runs {
        let (_, tail) = rest.split_at_mut(r.start - at);
        let (run, tail) = tail.split_at_mut(r.len());
        pieces.push(run);
        rest = tail;
        at = r.end;
    }
    pieces.par_iter_mut().for_each(|run| {
        for x in run.iter_mut() {
            let i = *x & low;
            *x = ((key(i as usize) & low) << b) | i;
        }
        sort_upper(run, b, None);
    });
    let index = |&x: &u64| (x & low) as u32;
    if reverse {
        w.par_iter().with_min_len(CHUNK).rev().map(index).collect()
    } else {
        w.par_iter().with_min_len(CHUNK).map(index).collect()
    }
}

/// The most bits per radix digit.
const DIGIT: u32 = 11;
/// Buckets per radix digit.
const BUCKETS: usize = 1 << DIGIT;

/// One radix digit: `(word >> shift) & mask`.
#[derive(Copy, Clone)]
struct Digit {
    shift: u32,
    mask: u64,
}

impl Digit {
    #[inline]
    fn of(self, k: u64) -> usize {
        ((k >> self.shift) & self.mask) as usize
    }
}

/// Sorts words by their bits from `lo` up, stably: an LSD radix sort over the bits that are
/// not the same in every word (`differ` when known), cut into the fewest digits of at most
/// 11 bits (short slices use the standard library's stable sort).
fn sort_upper(w: &mut [u64], lo: u32, differ: Option<u64>) {
    if w.len() <= 256 {
        w.sort_by_key(|x| x >> lo);
        return;
    }
    let n = w.len();
    let differ = differ.unwrap_or_else(|| {
        let first = w[0];
        w.par_iter()
            .with_min_len(CHUNK)
            .map(|&x| x ^ first)
            .reduce(|| 0, |a, b| a | b)
    }) & (u64::MAX << lo);
    if differ == 0 {
        return;
    }
    let (bottom, top) = (differ.trailing_zeros(), u64::BITS - differ.leading_zeros());
    let passes = (top - bottom).div_ceil(DIGIT);
    let width = (top - bottom).div_ceil(passes);
    let digits: Vec<Digit> = (0..passes)
        .map(|p| Digit {
            shift: bottom + p * width,
            mask: (1u64 << width) - 1,
        })
        .collect();
    let hist = histograms(w, &digits);
    let mut buf = vec![0u64; n];
    let mut in_buf = false;
    for (&d, h) in digits.iter().zip(&hist) {
        if h.contains(&n) {
            // Every word has the same digit here: the pass would not move anything.
            continue;
        }
        let (src, dst) = if in_buf {
            (&buf[..], &mut w[..])
        } else {
            (&w[..], &mut buf[..])
        };
        if n >= PARALLEL_MIN && rayon::current_num_threads() > 1 {
            scatter_parallel(src, dst, d);
        } else {
            scatter(src, dst, d, h);
        }
        in_buf = !in_buf;
    }
    if in_buf {
        w.copy_from_slice(&buf);
    }
}

/// The count of each value of each digit of the words.
fn histograms(w: &[u64], digits: &[Digit]) -> Vec<Vec<usize>> {
    let count = |c: &[u64]| {
        let mut h = vec![vec![0usize; BUCKETS]; digits.len()];
        for &k in c {
            for (hd, &d) in h.iter_mut().zip(digits) {
                hd[d.of(k)] += 1;
            }
        }
        h
    };
    if w.len() < PARALLEL_MIN {
        return count(w);
    }
    w.par_chunks(CHUNK * 4).map(count).reduce(
        || vec![vec![0usize; BUCKETS]; digits.len()],
        |mut a, b| {
            for (x, y) in a.iter_mut().zip(&b) {
                for (p, q) in x.iter_mut().zip(y) {
                    *p += q;
                }
            }
            a
        },
    )
}

/// One stable counting pass on one thread, with the digit's counts `h`.
fn scatter(src: &[u64], dst: &mut [u64], d: Digit, h: &[usize]) {
    let mut start = vec![0usize; BUCKETS];
    let mut acc = 0;
    for (s, &c) in start.iter_mut().zip(h) {
        *s = acc;
        acc += c;
    }
    for &e in src {
        let b = d.of(e);
        dst[start[b]] = e;
        start[b] += 1;
    }
}

/// One stable counting pass in parallel: the input is cut into one block per thread, and
/// block t writes the elements of bucket b to the range after those of buckets below b and
/// of blocks before t in bucket b. The ranges are disjoint slices of `dst` handed out before
/// any thread starts, so the result is the sequential pass's.
fn scatter_parallel(src: &[u64], dst: &mut [u64], d: Digit) {
    let blocks = rayon::current_num_threads().clamp(1, 64);
    let len = src.len().div_ceil(blocks);
    let parts: Vec<&[u64]> = src.chunks(len).collect();
    let counts: Vec<Vec<usize>> = parts
        .par_iter()
        .map(|p| {
            let mut h = vec![0usize; BUCKETS];
            for &e in *p {
                h[d.of(e)] += 1;
            }
            h
        })
        .collect();
    // Cut dst into bucket-major, block-minor ranges and give each block its ranges.
    let mut outs: Vec<Vec<&mut [u64]>> = (0..parts.len())
        .map(|_| Vec::with_capacity(BUCKETS))
        .collect();
    let mut rest = dst;
    for b in 0..BUCKETS {
        for (t, c) in counts.iter().enumerate() {
            let (head, tail) = rest.split_at_mut(c[b]);
            outs[t].push(head);
            rest = tail;
        }
    }
    parts.par_iter().zip(outs).for_each(|(p, mut out)| {
        let mut at = vec![0usize; BUCKETS];
        for &e in *p {
            let b = d.of(e);
            out[b][at[b]] = e;
            at[b] += 1;
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use tetvis_mesh::random::samples::uniform;

    /// Random points and cells; a few points repeat so that some depths tie.
    fn random_mesh(np: usize, nc: usize, seed: u64) -> (Vec<[f64; 3]>, Vec<[u32; 4]>) {
        let mut pts: Vec<[f64; 3]> = uniform(np, seed)
            .into_iter()
            .map(|[x, y, z]| [x * 4.0 - 2.0, y * 4.0 - 2.0, z - 0.5])
            .collect();
        // Quantised points: many exact ties, and -0.0 coordinates.
        for p in pts.iter_mut().take(np / 3) {
            *p = p.map(|x| (x * 2.0).round() / 2.0);
        }
        pts[0] = [-0.0, -0.0, -0.0];
        let ids: Vec<u32> = uniform(nc.div_ceil(3) * 4, seed + 1)
            .into_iter()
            .flatten()
            .map(|x| ((x * np as f64) as u32).min(np as u32 - 1))
            .collect();
        let cells = ids
            .chunks_exact(4)
            .take(nc)
            .map(|c| [c[0], c[1], c[2], c[3]])
            .collect();
        (pts, cells)
    }

    fn naive(points: &[[f64; 3]], cells: &[[u32; 4]], view: &View, dir: Direction) -> Vec<u32> {
        let depth: Vec<f64> = cells
            .iter()
            .map(|c| cell_depth(points, c, view).expect("valid test cells"))
            .collect();
        let mut idx: Vec<u32> = (0..cells.len() as u32).collect();
        // -0.0 and 0.0 are equal depths: compare with partial_cmp, which has them equal.
        idx.sort_by(|&a, &b| {
            depth[a as usize]
                .partial_cmp(&depth[b as usize])
                .expect("finite test depths")
                .then(a.cmp(&b))
        });
        if dir == Direction::BackToFront {
            idx.reverse();
        }
        idx
    }

    fn views() -> Vec<View> {
        vec![
            View::Perspective {
                eye: [0.3, -5.0, 2.0],
            },
            View::Perspective { eye: [0.0; 3] },
            View::Orthographic {
                direction: [0.0, 0.0, 1.0],
            },
            View::Orthographic {
                direction: [-1.0, 0.5, 0.0],
            },
        ]
    }

    #[test]
    fn matches_a_naive_sort_in_both_directions() {
        for (np, nc) in [(5, 1), (40, 300), (2000, 150_000)] {
            let (p, c) = random_mesh(np, nc, np as u64);
            for v in views() {
                let b2f = centroid_order(&p, &c, &v, Direction::BackToFront).expect("valid");
                assert_eq!(b2f, naive(&p, &c, &v, Direction::BackToFront), "{v:?}");
                let mut f2b = centroid_order(&p, &c, &v, Direction::FrontToBack).expect("valid");
                assert_eq!(f2b, naive(&p, &c, &v, Direction::FrontToBack), "{v:?}");
                f2b.reverse();
                assert_eq!(f2b, b2f, "front to back is the exact reverse");
            }
        }
    }

    #[test]
    fn deterministic_across_thread_counts() {
        let (p, c) = random_mesh(3000, 200_000, 7);
        let v = View::Perspective {
            eye: [0.1, 0.2, 3.0],
        };
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a thread pool")
                .install(|| centroid_order(&p, &c, &v, Direction::BackToFront))
                .expect("valid")
        };
        let one = run(1);
        assert_eq!(one, run(2));
        assert_eq!(one, run(3));
        assert_eq!(one, naive(&p, &c, &v, Direction::BackToFront));
    }

    #[test]
    fn depths_equal_to_six_digits_are_still_sorted_exactly() {
        // Every depth has the same upper 47 key bits: one long run sorted on the lower bits.
        let n = 100_000;
        let p: Vec<[f64; 3]> = uniform(n, 11)
            .into_iter()
            .map(|[x, y, z]| [1.0 + x * 1e-13, y, z])
            .collect();
        let c: Vec<[u32; 4]> = (0..n as u32).map(|i| [i; 4]).collect();
        let v = View::Orthographic {
            direction: [1.0, 0.0, 0.0],
        };
        let o = centroid_order(&p, &c, &v, Direction::BackToFront).expect("valid");
        assert_eq!(o, naive(&p, &c, &v, Direction::BackToFront));
    }

    /// The indices sorted by (key, index), through the packed sort.
    fn sort_indices(keys: &[u64]) -> Vec<u32> {
        let b = index_bits(keys.len());
        let low = (1u64 << b) - 1;
        let words = keys
            .iter()
            .enumerate()
            .map(|(i, &k)| (k & !low) | i as u64)
            .collect();
        sort_packed(words, b, u64::MAX, |i| keys[i], false)
    }

    #[test]
    fn packed_sort_matches_a_comparison_sort_on_hard_keys() {
        // Keys that share upper bits in long runs, differ only in their lowest bits, or tie.
        for (n, mask) in [
            (1usize, u64::MAX),
            (2, 1),
            (300, 0xff),
            (70_000, 0x3_ffff),
            (70_000, 0xffff_0000_0000_0000),
            (70_000, u64::MAX),
            (200_000, 0x1_0000_0003),
        ] {
            let raw = uniform(n.div_ceil(3), n as u64).into_iter().flatten();
            let keys: Vec<u64> = raw
                .take(n)
                .map(|x| ((x * 2f64.powi(53)) as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15) & mask)
                .collect();
            let mut expect: Vec<u32> = (0..n as u32).collect();
            expect.sort_by_key(|&i| (keys[i as usize], i));
            assert_eq!(sort_indices(&keys), expect, "n {n} mask {mask:x}");
        }
    }

    #[test]
    fn keys_order_like_the_depths() {
        let vals = [
            f64::NEG_INFINITY,
            -1e300,
            -1.0,
            -f64::MIN_POSITIVE,
            -0.0,
            0.0,
            5e-324,
            1.0,
            f64::INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        for a in vals {
            for b in vals {
                let expect = match (a.is_nan(), b.is_nan()) {
                    (true, true) => std::cmp::Ordering::Equal,
                    (true, false) => std::cmp::Ordering::Greater,
                    (false, true) => std::cmp::Ordering::Less,
                    _ => a.partial_cmp(&b).expect("not NaN"),
                };
                assert_eq!(depth_key(a).cmp(&depth_key(b)), expect, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn missing_points_are_an_error_and_empty_is_empty() {
        let p = [[0.0; 3]; 3];
        let e = centroid_order(&p, &[[0, 1, 2, 3]], &views()[0], Direction::BackToFront);
        assert!(matches!(e, Err(SortError::BadMesh { reason: m }) if m.contains("cell 0")));
        let e = centroid_order(&p, &[], &views()[0], Direction::BackToFront);
        assert_eq!(e.expect("empty is fine"), Vec::<u32>::new());
    }
}
