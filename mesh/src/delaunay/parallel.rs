//! Parallel insertion by regions, with the same result at any thread count.
//!
//! After a sequential start (the first BRIO rounds), each remaining round is inserted in two
//! phases. The first splits the Hilbert curve into a fixed number of regions ([`REGIONS`],
//! never the thread count) and inserts each region's points, in BRIO order, with its own
//! kernel, the regions running in parallel. A region may only read and change tetrahedra
//! all four of whose vertices are its own: an insertion whose walk or cavity reaches any
//! other tetrahedron is deferred, untouched. The second phase splits the points by the
//! median plane z, across the first phase's boundaries, and retries the deferred points.
//! What is left is inserted sequentially before the next round.
//!
//! # Why this is safe and deterministic
//! - Two regions never touch the same tetrahedron: a region's tetrahedra have only its own
//!   vertices. A region's cavity also never borders another region's tetrahedron (they would
//!   share a face, so three vertices, which cannot belong to both), only shared ones (mixed
//!   vertices, or ∞). Shared tetrahedra are never deleted during a phase, so their vertex
//!   words do not change; a region writes only the neighbour words of their faces towards
//!   its own cavity, and never reads neighbour words of shared tetrahedra.
//! - New slots come from each region's own range, sized before the phase.
//! - So what a region does depends only on its own points and on words no other region
//!   writes: each region's result, and so the whole phase's, is the same whatever the
//!   scheduling, with one thread or many. The words are `AtomicU32`s with relaxed ordering
//!   (plain loads and stores on x86-64), which keeps every access safe Rust.

use std::sync::atomic::AtomicU32;

use rayon::prelude::*;

use super::kernel::{Kernel, KernelStats, Outcome, Owner, Plain, Shared, MAX_SLOTS};
use crate::predicates::Exactness;

/// Regions of the first phase (fixed, so that the output does not depend on the thread
/// count); the second phase has two.
pub(crate) const REGIONS: usize = 4;
/// Inputs smaller than this are inserted sequentially.
pub(crate) const MIN_POINTS: usize = 50_000;

/// What one region did in a phase.
struct RegionRun {
    deferred: Vec<u32>,
    duplicates: Vec<(u32, u32)>,
    stats: KernelStats,
    /// The unused parts of the region's slot ranges.
    unused: Vec<std::ops::Range<u32>>,
    free: Vec<u32>,
    last: Option<u32>,
}

/// Inserts `pending` (internal point ids, ascending) in phases; returns the points that are
/// still to insert, sequentially. Duplicates found are added to `dups`.
pub(crate) fn insert_in_phases(
    kernel: &mut Kernel<'_, Plain>,
    pts: &[[f64; 3]],
    ex: Exactness,
    owners: &[u8],
    mut pending: Vec<u32>,
    dups: &mut Vec<(u32, u32)>,
) -> Vec<u32> {
    for phase in 0..2 {
        if pending.is_empty() {
            break;
        }
        let shift = if phase == 0 { 0 } else { 4 };
        let owner = |me: usize| Owner {
            of: owners,
            shift,
            me: me as u8,
        };
        let regions = if phase == 0 { REGIONS } else { 2 };
        // Past the 2^30 slots a neighbour word can number, the phases stop and the sequential
        // insertion reports the limit.
        let bound =
            kernel.num_tets() as u64 + (68 * pending.len() as u64) / 10 + 1024 * regions as u64;
        if bound > u64::from(MAX_SLOTS) {
            break;
        }
        // The pending points by region, each region's in BRIO order, in one array.
        let region_of = |i: u32| owner(0).region(i).unwrap_or(0);
        pending.sort_unstable_by_key(|&i| (region_of(i), i));
        let mut bounds = Vec::with_capacity(regions + 1);
        for r in 0..=regions {
            bounds.push(pending.partition_point(|&i| usize::from(region_of(i)) < r));
        }
        let lists: Vec<&[u32]> = (0..regions)
            .map(|r| &pending[bounds[r]..bounds[r + 1]])
            .collect();
        // Each region's first walk starts from one of its tetrahedra near its first point.
        let starts: Vec<Option<u32>> = lists
            .iter()
            .enumerate()
            .map(|(r, l)| {
                l.first()
                    .and_then(|&i| kernel.seek(pts[i as usize], owner(r)))
            })
            .collect();
        // Slots: about 6.75 new cells per point in the bulk, with a small margin (a region
        // that runs out defers the rest of its points). Free slots are shared out first, in
        // proportion, then spare ranges, then new ones at the end (never written unless used,
        // so never resident).
        let total: usize = lists.iter().map(|l| l.len()).sum::<usize>().max(1);
        let mut free = std::mem::take(&mut kernel.free);
        let mut given: Vec<Vec<u32>> = Vec::with_capacity(regions);
        let all_free = free.len();
        for l in &lists {
            let share = (all_free * l.len() / total).min(free.len());
            given.push(free.split_off(free.len() - share));
        }
        kernel.free = free;
        // Then the spare ranges left by earlier phases, then new slots at the end.
        let mut spare = std::mem::take(&mut kernel.store.spare);
        let mut end = kernel.num_tets() as u32;
        let mut ranges: Vec<Vec<std::ops::Range<u32>>> = Vec::with_capacity(regions);
        for (l, g) in lists.iter().zip(&given) {
            let mut want = (68 * l.len() / 10 + 1024).saturating_sub(g.len()) as u32;
            let mut mine = Vec::new();
            while want > 0 {
                let Some(r) = spare.pop() else { break };
                let take = want.min(r.end - r.start);
                mine.push(r.start..r.start + take);
                if r.start + take < r.end {
                    spare.push(r.start + take..r.end);
                }
                want -= take;
            }
            if want > 0 {
                mine.push(end..end + want);
                end += want;
            }
            // Slots are taken from the back: put the lowest last.
            mine.reverse();
            ranges.push(mine);
        }
        kernel.store.spare = spare;
        let mut plain = std::mem::replace(&mut kernel.store, Plain::with_capacity(0));
        plain.reserve_slots(end as usize);
        let len = end as usize;
        // Same size and alignment: these collect in place, and the compiler drops the loop,
        // so untouched pages stay untouched.
        let verts: Vec<AtomicU32> = plain.verts.into_iter().map(AtomicU32::new).collect();
        let nbrs: Vec<AtomicU32> = plain.nbrs.into_iter().map(AtomicU32::new).collect();
        let mut spare = plain.spare;
        let runs: Vec<RegionRun> = (0..regions)
            .into_par_iter()
            .map(|r| {
                let store = Shared {
                    verts: &verts,
                    nbrs: &nbrs,
                    ranges: ranges[r].clone(),
                };
                let Some(start) = starts[r] else {
                    return RegionRun {
                        deferred: lists[r].to_vec(),
                        duplicates: Vec::new(),
                        stats: KernelStats::default(),
                        unused: ranges[r].clone(),
                        free: given[r].clone(),
                        last: None,
                    };
                };
                let mut k = Kernel::region(pts, ex, store, owner(r), start);
                k.free = given[r].clone();
                let mut deferred = Vec::new();
                let mut duplicates = Vec::new();
                for &i in lists[r] {
                    match k.insert(i) {
                        Outcome::Inserted => {}
                        Outcome::Duplicate(v) => duplicates.push((i, v)),
                        Outcome::Deferred => deferred.push(i),
                    }
                }
                RegionRun {
                    deferred,
                    duplicates,
                    stats: k.stats,
                    unused: std::mem::take(&mut k.store.ranges),
                    free: std::mem::take(&mut k.free),
                    last: Some(k.last),
                }
            })
            .collect();
        let verts: Vec<u32> = verts.into_iter().map(AtomicU32::into_inner).collect();
        let nbrs: Vec<u32> = nbrs.into_iter().map(AtomicU32::into_inner).collect();
        drop(lists);
        pending.clear();
        for run in runs {
            spare.extend(run.unused.into_iter().filter(|r| !r.is_empty()));
            kernel.free.extend_from_slice(&run.free);
            dups.extend_from_slice(&run.duplicates);
            kernel.stats.add(&run.stats);
            pending.extend_from_slice(&run.deferred);
            if let Some(l) = run.last {
                kernel.last = l;
            }
        }
        kernel.store = Plain {
            verts,
            nbrs,
            len,
            spare,
        };
        pending.sort_unstable();
    }
    pending
}
