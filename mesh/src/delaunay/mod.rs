//! Delaunay tetrahedralization of point sets: incremental Bowyer–Watson in a biased
//! randomized insertion order, exact predicates with symbolic perturbation.
//!
//! The types you will meet first:
//! - [`triangulate`]: points in, a [`Triangulation`] out: a [`TetMesh`] with its adjacency,
//!   and the map from each input point to its vertex (exact duplicates are merged).
//! - [`Options`]: the seed of the insertion order, and the thread count.
//! - [`DelaunayError`]: what is wrong with an input that has no tetrahedralization.
//! - [`check::check_delaunay`]: the exact verifier.
//!
//! # Uniqueness
//! Ties (co-spherical points) are broken by [`crate::predicates::insphere_sos`], whose
//! perturbation follows the lexicographic order of the points. The result is therefore *the*
//! Delaunay tetrahedralization of the perturbed points: the same set of cells for any seed,
//! thread count or input order, and never a flat or inverted cell.
//!
//! # Example
//! ```
//! use tetvis_mesh::delaunay::{triangulate, Options};
//! # fn main() -> Result<(), tetvis_mesh::delaunay::DelaunayError> {
//! // The corners of a cube (co-spherical) and its centre, and one corner twice.
//! let mut points: Vec<[f64; 3]> = (0..8)
//!     .map(|i| [f64::from(i & 1), f64::from(i >> 1 & 1), f64::from(i >> 2)])
//!     .collect();
//! points.push([0.5, 0.5, 0.5]);
//! points.push([1.0, 1.0, 1.0]);
//! let t = triangulate(&points, &Options::DEFAULT)?;
//! assert_eq!(t.mesh.num_points(), 9);
//! assert_eq!(t.duplicates, 1);
//! assert_eq!(t.vertex_of_input[9], t.vertex_of_input[7]);
//! assert_eq!(t.mesh.num_cells(), 12); // two per face, each with the centre
//! assert_eq!(t.mesh.adjacency().boundary_faces().len(), 12);
//! # Ok(())
//! # }
//! ```

pub mod check;
mod kernel;
pub mod order;
mod parallel;

use rayon::prelude::*;

use crate::predicates::{collinear, orient3d, Domain, DomainError, Exactness, Orientation};
use crate::TetMesh;

pub use kernel::KernelStats;
use kernel::{is_live, Kernel, Outcome};

/// Why a point set has no tetrahedralization, or cannot be handled exactly.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DelaunayError {
    /// Fewer than four distinct points.
    #[error("only {distinct} distinct point(s): a tetrahedralization needs at least 4")]
    TooFewPoints {
        /// Distinct points in the input.
        distinct: usize,
    },
    /// Every point lies on one line.
    #[error("all {distinct} distinct points are collinear: there is no tetrahedralization")]
    Collinear {
        /// Distinct points in the input.
        distinct: usize,
    },
    /// Every point lies in one plane.
    #[error("all {distinct} distinct points are coplanar: there is no tetrahedralization")]
    Coplanar {
        /// Distinct points in the input.
        distinct: usize,
    },
    /// A coordinate is NaN or infinite.
    #[error("point {point} has a non-finite coordinate ({value})")]
    NotFinite {
        /// Index of the point in the input.
        point: usize,
        /// The coordinate.
        value: f64,
    },
    /// A coordinate is so large (or so small, without being 0) that exact predicates could
    /// overflow (or underflow).
    #[error(
        "point {point} has coordinate {value:e}, outside the range of exact predicates \
         (0, or a magnitude from 2^-142 ≈ 1.8e-43 to 2^201 ≈ 3.2e60); rescale the points"
    )]
    OutOfRange {
        /// Index of the point in the input.
        point: usize,
        /// The coordinate.
        value: f64,
    },
    /// More points than vertex ids can number.
    #[error("{count} points: at most 2^31 - 2 are supported")]
    TooMany {
        /// Points in the input.
        count: usize,
    },
    /// The tetrahedralization needs more than 2^30 cell slots (neighbours are numbered
    /// 4·cell + face in 32 bits), or, which exact predicates rule out, a point was found
    /// in no cell.
    #[error("cannot insert point {point}: {cells} cell slots in use (at most 2^30)")]
    Internal {
        /// Index of the point in the input.
        point: usize,
        /// Cell slots in use.
        cells: usize,
    },
}

/// Options of [`triangulate`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct Options {
    /// Seed of the randomized insertion order. It changes the running time a little, never
    /// the cells.
    pub seed: u64,
    /// Worker threads; 0 uses the current rayon pool.
    pub threads: usize,
}

impl Options {
    /// Seed 0, the current rayon pool.
    pub const DEFAULT: Self = Self {
        seed: 0,
        threads: 0,
    };

    /// With another seed.
    #[must_use]
    pub const fn with_seed(self, seed: u64) -> Self {
        Self { seed, ..self }
    }

    /// With a thread count (0: the current rayon pool).
    #[must_use]
    pub const fn with_threads(self, threads: usize) -> Self {
        Self { threads, ..self }
    }
}

impl Default for Options {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A Delaunay tetrahedralization.
#[derive(Debug)]
pub struct Triangulation {
    /// The cells, positively oriented, with their adjacency; the vertices are the distinct
    /// input points in the order of their first occurrence.
    pub mesh: TetMesh,
    /// For each input point, its vertex in [`Triangulation::mesh`].
    pub vertex_of_input: Vec<u32>,
    /// Input points that repeated an earlier one exactly.
    pub duplicates: usize,
    /// Counters of the run.
    pub stats: KernelStats,
}

/// Checks that every coordinate is finite and in the range of exact predicates
/// ([`Domain::EXACT`]).
///
/// # Errors
/// [`DelaunayError::NotFinite`] or [`DelaunayError::OutOfRange`] for the first bad point.
pub fn validate_points(points: &[[f64; 3]]) -> Result<(), DelaunayError> {
    Domain::EXACT
        .check_points(points)
        .map_err(|(point, e)| match e {
            DomainError::OutOfRange(value) => DelaunayError::OutOfRange { point, value },
            DomainError::NotFinite(value) => DelaunayError::NotFinite { point, value },
        })
}

/// The Delaunay tetrahedralization of `points`.
///
/// # Errors
/// A [`DelaunayError`] when the points are too few, collinear or coplanar, or have a
/// coordinate that is not finite or out of range.
pub fn triangulate(points: &[[f64; 3]], opts: &Options) -> Result<Triangulation, DelaunayError> {
    triangulate_owned(points.to_vec(), opts)
}

/// [`triangulate`], reusing the memory of `points` for the mesh's points (no copy is made:
/// the peak memory is about 32 bytes per cell plus 40 per point).
///
/// # Errors
/// As [`triangulate`].
pub fn triangulate_owned(
    points: Vec<[f64; 3]>,
    opts: &Options,
) -> Result<Triangulation, DelaunayError> {
    if opts.threads == 0 {
        return triangulate_here(points, opts);
    }
    match rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
    {
        Ok(pool) => pool.install(|| triangulate_here(points, opts)),
        Err(_) => triangulate_here(points, opts),
    }
}

fn triangulate_here(pts: Vec<[f64; 3]>, opts: &Options) -> Result<Triangulation, DelaunayError> {
    let n = pts.len();
    if n >= (1 << 31) - 1 {
        return Err(DelaunayError::TooMany { count: n });
    }
    validate_points(&pts)?;
    let phased = n >= parallel::MIN_POINTS;
    let (order, owners) = if phased {
        order::brio_order_with_regions(&pts, opts.seed, parallel::REGIONS)
    } else {
        (order::brio_order(&pts, opts.seed), Vec::new())
    };
    // Internal point i is input point order[i]: a parallel gather into a new vector (the
    // peak memory comes later, with the cells), rather than chasing cycles in place.
    let pts: Vec<[f64; 3]> = {
        let input = pts;
        order
            .par_iter()
            .with_min_len(4096)
            .map(|&i| input[i as usize])
            .collect()
    };
    let first = first_tetrahedron(&pts)?;
    let ex = Exactness::for_points(&pts);
    let mut kernel = Kernel::new(&pts, ex, first, 7 * n + 64);
    // (internal point, the vertex it repeats) for every duplicate.
    let mut dups: Vec<(u32, u32)> = Vec::new();
    // A sequential insertion defers only when it cannot go on: out of cell numbers, or (in
    // theory never) a point that no cell contains or sees.
    let sequential = |kernel: &mut Kernel<'_, kernel::Plain>,
                      i: u32,
                      dups: &mut Vec<(u32, u32)>| match kernel.insert(i) {
        Outcome::Inserted => Ok(()),
        Outcome::Duplicate(v) => {
            dups.push((i, v));
            Ok(())
        }
        Outcome::Deferred => Err(DelaunayError::Internal {
            point: order[i as usize] as usize,
            cells: kernel.num_tets(),
        }),
    };
    // The first BRIO rounds sequentially, then the rest by regions.
    let prefix = if phased { n / 64 } else { n };
    for i in (0..prefix as u32).filter(|i| !first.contains(i)) {
        sequential(&mut kernel, i, &mut dups)?;
    }
    if phased {
        // Each BRIO round in phases, its leftovers sequentially, before the next round.
        for (lo, hi) in [(prefix, n / 8), (n / 8, n)] {
            let pending: Vec<u32> = (lo as u32..hi as u32)
                .filter(|i| !first.contains(i))
                .collect();
            let rest =
                parallel::insert_in_phases(&mut kernel, &pts, ex, &owners, pending, &mut dups);
            for i in rest {
                sequential(&mut kernel, i, &mut dups)?;
            }
        }
        drop(owners);
    }
    let stats = kernel.stats;
    let (verts, nbrs) = kernel.store.into_parts();
    Ok(assemble(pts, order, dups, verts, nbrs, stats))
}

/// A bit set with a rank query: the number of set bits before a position, from a count per
/// 64-bit word (1.5 bits of memory per element).
struct BitRank {
    bits: Vec<u64>,
    before: Vec<u32>,
}

impl BitRank {
    /// The set of `n` bits that `fill` sets through the callback it is given.
    fn new(n: usize, fill: impl FnOnce(&mut dyn FnMut(usize))) -> Self {
        let mut bits = vec![0u64; n.div_ceil(64)];
        fill(&mut |k: usize| bits[k / 64] |= 1 << (k % 64));
        let mut before = Vec::with_capacity(bits.len());
        let mut count = 0u32;
        for w in &bits {
            before.push(count);
            count += w.count_ones();
        }
        before.push(count);
        Self { bits, before }
    }

    fn get(&self, k: usize) -> bool {
        self.bits[k / 64] >> (k % 64) & 1 != 0
    }

    /// Set bits before `k`.
    fn rank(&self, k: usize) -> u32 {
        self.before[k / 64] + (self.bits[k / 64] & ((1u64 << (k % 64)) - 1)).count_ones()
    }

    fn count(&self) -> u32 {
        self.before.last().copied().unwrap_or(0)
    }
}

/// How [`permute_in_place`] moves values.
#[derive(Copy, Clone, PartialEq, Eq)]
enum Direction {
    /// new[i] = old[map(i)].
    Gather,
    /// new[map(i)] = old[i].
    Scatter,
}

/// Applies the permutation `map` of `0..v.len()` to `v` by following its cycles, with one
/// bit of extra memory per element.
fn permute_in_place<T: Copy>(v: &mut [T], map: impl Fn(usize) -> usize, dir: Direction) {
    let mut done = vec![0u64; v.len().div_ceil(64)];
    for start in 0..v.len() {
        if done[start / 64] >> (start % 64) & 1 != 0 {
            continue;
        }
        let mut i = start;
        let mut carried = v[start];
        loop {
            done[i / 64] |= 1 << (i % 64);
            let j = map(i);
            if dir == Direction::Gather {
                // Position i takes the value at j; the cycle closes back at start.
                if j == start {
                    v[i] = carried;
                    break;
                }
                v[i] = v[j];
            } else {
                // The value carried from i goes to j.
                let next = v[j];
                v[j] = carried;
                if j == start {
                    break;
                }
                carried = next;
            }
            i = j;
        }
    }
}

/// Four points of `pts` that are not coplanar, searched in order; the error says why there
/// are none.
fn first_tetrahedron(pts: &[[f64; 3]]) -> Result<[u32; 4], DelaunayError> {
    let fail = |pts: &[[f64; 3]], dim: usize| {
        let mut sorted = pts.to_vec();
        sorted.par_sort_unstable_by(crate::predicates::lex_cmp);
        sorted.dedup();
        let distinct = sorted.len();
        if distinct < 4 {
            DelaunayError::TooFewPoints { distinct }
        } else if dim == 1 {
            DelaunayError::Collinear { distinct }
        } else {
            DelaunayError::Coplanar { distinct }
        }
    };
    let Some(&a) = pts.first() else {
        return Err(DelaunayError::TooFewPoints { distinct: 0 });
    };
    let i1 = pts
        .iter()
        .position(|p| *p != a)
        .ok_or_else(|| fail(pts, 1))?;
    let b = pts[i1];
    let i2 = (i1 + 1..pts.len())
        .find(|&j| !collinear(a, b, pts[j]))
        .ok_or_else(|| fail(pts, 1))?;
    let c = pts[i2];
    let i3 = (i2 + 1..pts.len())
        .find(|&j| orient3d(a, b, c, pts[j]) != Orientation::Zero)
        .ok_or_else(|| fail(pts, 2))?;
    Ok([0, i1 as u32, i2 as u32, i3 as u32])
}

/// Turns the kernel's arrays into the output mesh in place: finite cells only, vertices
/// renumbered in the order of first occurrence in the input.
fn assemble(
    mut pts: Vec<[f64; 3]>,
    mut order: Vec<u32>,
    mut dups: Vec<(u32, u32)>,
    mut verts: Vec<u32>,
    mut nbrs: Vec<u32>,
    stats: KernelStats,
) -> Triangulation {
    let n = pts.len();
    let duplicates = dups.len();
    let kept = n - duplicates;
    dups.sort_unstable();
    // The vertex that internal point i is: itself, unless it is a duplicate.
    let rep = |i: usize| -> usize {
        if dups.is_empty() {
            return i;
        }
        match dups.binary_search_by_key(&(i as u32), |d| d.0) {
            Ok(k) => dups[k].1 as usize,
            Err(_) => i,
        }
    };
    // out_id[r]: the output number of vertex r, by the smallest input index of its class of
    // equal points; then duplicates, which are dropped.
    let mut out_id = vec![u32::MAX; n];
    for (i, &input) in order.iter().enumerate() {
        let r = rep(i);
        out_id[r] = out_id[r].min(input);
    }
    {
        // Rank the kept vertices by that smallest input index, through a bit per input
        // point (no second n-sized array).
        let first = BitRank::new(n, |set| {
            (0..n)
                .filter(|&r| rep(r) == r)
                .for_each(|r| set(out_id[r] as usize));
        });
        let mut next = first.count();
        for (r, id) in out_id.iter_mut().enumerate() {
            if rep(r) == r {
                *id = first.rank(*id as usize);
            } else {
                *id = next;
                next += 1;
            }
        }
    }
    // vertex_of_input[order[i]] = out_id[rep(i)], built in the memory of `order`: a scatter
    // along the cycles of `order` that reads each map entry before overwriting it.
    {
        let mut done = vec![0u64; n.div_ceil(64)];
        for start in 0..n {
            if done[start / 64] >> (start % 64) & 1 != 0 {
                continue;
            }
            let mut val = out_id[rep(start)];
            let mut j = order[start] as usize;
            done[start / 64] |= 1 << (start % 64);
            loop {
                // Position j is the next of the cycle: read its map entry and value first.
                let next_j = order[j] as usize;
                let next_val = out_id[rep(j)];
                order[j] = val;
                if j == start {
                    break;
                }
                done[j / 64] |= 1 << (j % 64);
                val = next_val;
                j = next_j;
            }
        }
    }
    let vertex_of_input = order;
    permute_in_place(&mut pts, |r| out_id[r] as usize, Direction::Scatter);
    pts.truncate(kept);
    pts.shrink_to_fit();
    // Live (finite) cells: a cell's new index is the number of live cells before it.
    let num_tets = verts.len() / 4;
    let live = BitRank::new(num_tets, |set| {
        (0..num_tets)
            .filter(|&t| {
                is_live([
                    verts[4 * t],
                    verts[4 * t + 1],
                    verts[4 * t + 2],
                    verts[4 * t + 3],
                ])
            })
            .for_each(set);
    });
    let count = live.count();
    let rank = |t: usize| if live.get(t) { live.rank(t) } else { u32::MAX };
    // Compact in place: a cell's new index is never above its old one.
    for t in 0..num_tets {
        let c = rank(t);
        if c == u32::MAX {
            continue;
        }
        let (src, dst) = (4 * t, 4 * c as usize);
        for i in 0..4 {
            verts[dst + i] = out_id[verts[src + i] as usize];
            nbrs[dst + i] = rank((nbrs[src + i] >> 2) as usize);
        }
    }
    let cells = 4 * count as usize;
    verts.truncate(cells);
    verts.shrink_to_fit();
    nbrs.truncate(cells);
    nbrs.shrink_to_fit();
    Triangulation {
        mesh: TetMesh::from_trusted_parts(pts, verts, nbrs),
        vertex_of_input,
        duplicates,
        stats,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::predicates::{insphere_sos, Sphere};
    use crate::CellId;

    /// Orientation, symmetric adjacency and the local Delaunay property of every face.
    fn assert_delaunay(t: &Triangulation) {
        let m = &t.mesh;
        let adj = m.adjacency();
        for (c, cell) in m.cells().iter().enumerate() {
            let [a, b, cc, d] = cell.map(|v| m.points()[v as usize]);
            assert_eq!(orient3d(a, b, cc, d), Orientation::Positive, "cell {c}");
            for i in 0..4 {
                let Some(n) = adj.neighbor(CellId(c as u32), i) else {
                    continue;
                };
                let other = m.cells()[n.index()];
                let back = (0..4).find(|&j| adj.neighbor(n, j) == Some(CellId(c as u32)));
                let j = back.expect("adjacency is symmetric");
                let e = m.points()[other[j] as usize];
                assert_eq!(
                    insphere_sos(a, b, cc, d, e),
                    Sphere::Outside,
                    "face {c}.{i}"
                );
            }
        }
    }

    fn random_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
        let mut r = crate::random::SplitMix64::new(seed);
        (0..n)
            .map(|_| std::array::from_fn(|_| (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64))
            .collect()
    }

    #[test]
    fn random_points_give_a_delaunay_mesh() {
        for (n, seed) in [(5, 1), (20, 2), (300, 3), (5000, 4)] {
            let pts = random_points(n, seed);
            let t = triangulate(&pts, &Options::DEFAULT).expect("triangulates");
            assert_delaunay(&t);
            assert_eq!(t.mesh.num_points(), n);
            assert_eq!(t.stats.walk_fallbacks, 0);
        }
    }

    #[test]
    fn kernel_stays_consistent() {
        let pts = random_points(300, 9);
        let first = first_tetrahedron(&pts).expect("not flat");
        let mut k = Kernel::new(&pts, Exactness::NEVER, first, 16);
        k.audit().expect("consistent");
        for i in 0..300u32 {
            if !first.contains(&i) {
                k.insert(i);
                if let Err(e) = k.audit() {
                    panic!("after inserting {i}: {e}");
                }
            }
        }
    }

    /// The walk and its safety net (the scan) find the same thing: the vertex p repeats, or
    /// a cell in conflict with p.
    #[test]
    fn the_walk_and_the_scan_agree() {
        let pts = random_points(400, 11);
        let first = first_tetrahedron(&pts).expect("not flat");
        let mut k = Kernel::new(&pts, Exactness::NEVER, first, 16);
        for i in (0..300u32).filter(|i| !first.contains(i)) {
            k.insert(i);
        }
        for (j, &p) in pts.iter().enumerate().skip(250) {
            let walked = k.locate_for_test(p, false);
            let scanned = k.locate_for_test(p, true);
            if j < 300 {
                assert_eq!(walked, scanned, "point {j} is a vertex");
            } else {
                assert!(
                    walked.is_some() && scanned.is_some(),
                    "point {j} in a conflict cell"
                );
            }
        }
    }

    #[test]
    fn duplicates_map_to_first_occurrences() {
        let base = random_points(200, 5);
        let mut r = crate::random::SplitMix64::new(6);
        let pts: Vec<[f64; 3]> = (0..500).map(|_| base[r.below(200)]).collect();
        let t = triangulate(&pts, &Options::DEFAULT).expect("triangulates");
        assert_delaunay(&t);
        let mut seen = 0;
        for (k, p) in pts.iter().enumerate() {
            let v = t.vertex_of_input[k] as usize;
            assert_eq!(t.mesh.points()[v], *p);
            // Vertices are numbered in order of first occurrence.
            if pts[..k].iter().all(|q| q != p) {
                assert_eq!(v, seen);
                seen += 1;
            }
        }
        assert_eq!(seen, t.mesh.num_points());
        assert_eq!(t.duplicates, 500 - seen);
    }

    #[test]
    fn permutations_in_place() {
        let map = [3usize, 0, 4, 1, 2, 5];
        let mut v = [10, 11, 12, 13, 14, 15];
        permute_in_place(&mut v, |i| map[i], Direction::Gather);
        assert_eq!(v, [13, 10, 14, 11, 12, 15]);
        permute_in_place(&mut v, |i| map[i], Direction::Scatter);
        assert_eq!(v, [10, 11, 12, 13, 14, 15]);
    }

    #[test]
    fn lattice_gives_a_delaunay_mesh() {
        let pts: Vec<[f64; 3]> = (0..6 * 6 * 6)
            .map(|i| [f64::from(i % 6), f64::from(i / 6 % 6), f64::from(i / 36)])
            .collect();
        let t = triangulate(&pts, &Options::DEFAULT).expect("triangulates");
        assert_delaunay(&t);
        assert_eq!(t.mesh.num_cells(), 6 * 125);
    }
}
