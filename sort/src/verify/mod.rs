//! Exact checking of a visibility order: [`verify`].
//!
//! An order is correct when, for every two cells whose interiors one ray from the viewer
//! meets, the one the ray meets first is drawn later (back to front) or earlier (front to
//! back). Three checks, the first two exact:
//!
//! - **(a) adjacent**: every two cells sharing a face (same three vertex ids). The viewer's
//!   side of the face plane ([`View::side`]) says which is in front; a viewer on the plane
//!   sees no ray through both. Two neighbours on the *same* side of their face intersect.
//! - **(b) overlap**: pairs of cells that overlap in projection, found through screen-space
//!   bins that give a superset of them (see `grid`), each decided by the exact
//!   [`occlusion`]. By default ([`OverlapPairs::Boundary`]) only pairs of *open* cells are
//!   tested: cells with a face that has no neighbour (a boundary face, a non-manifold face,
//!   or a face shared with a flat cell). That is complete when the cells' interiors are
//!   disjoint: along a generic ray through two cells, consecutive cells either share the
//!   face the ray crosses (checked by (a)) or the ray leaves one through an unshared face
//!   and enters the next through another (both open, checked by (b)), so every pair the ray
//!   meets is ordered by a chain of checked pairs. [`OverlapPairs::All`] tests every pair
//!   (for meshes whose cells may overlap; far slower).
//! - **(c) ray**: sampled rays through random points of random cells (seeded): the cells a
//!   ray crosses are found in floating point (a construction, not a decision) and sorted by
//!   entry distance, and each consecutive pair is decided by [`occlusion`].
//!
//! Each check reports the count of violating pairs, and the first one in a fixed order
//! (smallest positions in the order), so the result does not depend on the thread count.
//!
//! **Screen frame of the witnesses.** Orthographic: screen = (p·u, p·v) for an orthonormal
//! (u, v, w) with w the unit direction. Perspective: w is the unit vector from the eye to the
//! centre of the points' bounding box (+z if they coincide), and screen = (x/z, y/z) where
//! (x, y, z) are the coordinates of p − eye in (u, v, w); NaN when z ≤ 0 (the witness is not
//! in front of the eye along w). u is w × (the coordinate axis least aligned with w),
//! normalised, and v = w × u.

pub(crate) mod geom;
mod grid;
#[cfg(test)]
mod tests;

use std::time::Instant;

use rayon::prelude::*;
use tetvis_mesh::predicates::{orient3d, Orientation};
use tetvis_mesh::random::Uniform;
use tetvis_mesh::vector;
use tetvis_mesh::Adjacency;
use tetvis_mesh::{CellId, TetMesh};

use crate::occlusion::{occlusion, Occlusion};
use crate::view::{Direction, View};
use crate::SortError;

use geom::Tet;
use grid::Charts;

/// Which pairs check (b) tests.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum OverlapPairs {
    /// Pairs of open cells (with a face without a neighbour): complete for meshes whose
    /// cells have disjoint interiors, together with check (a). The default.
    #[default]
    Boundary,
    /// Every pair of cells that overlap in projection.
    All,
}

/// Options of [`verify`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VerifyOptions {
    /// The drawing direction the order claims.
    pub direction: Direction,
    /// Sampled rays for check (c); 0 skips it.
    pub rays: usize,
    /// The seed of the rays.
    pub seed: u64,
    /// The pairs of check (b).
    pub pairs: OverlapPairs,
}

impl Default for VerifyOptions {
    /// Back to front, 1000 rays, seed 1, boundary pairs.
    fn default() -> Self {
        Self {
            direction: Direction::BackToFront,
            rays: 1000,
            seed: 1,
            pairs: OverlapPairs::Boundary,
        }
    }
}

/// The check that found a violation.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Check {
    /// (a): two cells sharing a face.
    Adjacent,
    /// (b): two cells overlapping in projection.
    Overlap,
    /// (c): two consecutive cells along a sampled ray.
    Ray,
}

impl Check {
    /// The name used in messages and JSON.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Adjacent => "adjacent",
            Self::Overlap => "overlap",
            Self::Ray => "ray",
        }
    }
}

/// A pair of cells the order draws wrongly.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// The check that found it.
    pub check: Check,
    /// The cell of the pair that the order draws first.
    pub drawn_first: u32,
    /// The cell of the pair that the order draws later.
    pub drawn_later: u32,
    /// The cell that hides the other (the one that should have been drawn later back to
    /// front, earlier front to back); for an intersecting pair, `drawn_later`.
    pub front: u32,
    /// The interiors intersect: no order of the two is correct (they must be split).
    pub intersecting: bool,
    /// A point on a ray through both cells, inside the one in front (inside both when they
    /// intersect): a floating-point construction, for the message only; the centroid of the
    /// front cell when none was found.
    pub witness: [f64; 3],
    /// The witness in the screen frame of the module docs.
    pub screen: [f64; 2],
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [x, y, z] = self.witness;
        let [u, v] = self.screen;
        let at = format!("at ({x:.6}, {y:.6}, {z:.6}), screen ({u:.6}, {v:.6})");
        if self.intersecting {
            write!(
                f,
                "cells {} and {} intersect: no order of them is correct, they must be split \
                 ({} check, {at})",
                self.drawn_first,
                self.drawn_later,
                self.check.name()
            )
        } else {
            let back = if self.front == self.drawn_first {
                self.drawn_later
            } else {
                self.drawn_first
            };
            write!(
                f,
                "cell {} is drawn before cell {}, but {} hides {} ({} check, {at})",
                self.drawn_first,
                self.drawn_later,
                self.front,
                back,
                self.check.name()
            )
        }
    }
}

/// What [`verify`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Verification {
    /// Pairs of non-flat cells sharing a face (check a).
    pub adjacent_pairs: usize,
    /// Candidate pairs of check (b) whose projections overlap (not [`Occlusion::Disjoint`]).
    pub overlapping_pairs: usize,
    /// Candidate pairs of check (b) (overlapping screen boxes) decided exactly.
    pub candidate_pairs: usize,
    /// Rays cast (check c).
    pub rays: usize,
    /// Cells crossed by the rays, summed over the rays.
    pub ray_cells: usize,
    /// The first violation (of the first check that found one), or `None`: the order is
    /// correct (for checks a and b, exactly; see the module docs for what that covers).
    pub violation: Option<Violation>,
    /// Violations found, over all checks: a pair counts once per check, and once per ray,
    /// that finds it.
    pub violations: usize,
    /// Pairs found with intersecting interiors (adjacent or overlapping).
    pub intersecting_pairs: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
}

impl Verification {
    /// Whether no violation was found.
    #[must_use]
    pub fn ok(&self) -> bool {
        self.violation.is_none()
    }
}

/// Checks that `order` (cell indices, first drawn first) is a visibility order of the
/// tetrahedra `cells` over `points` for `view` (see the module docs). Cells may have either
/// orientation; flat cells have no interior and constrain nothing.
///
/// # Errors
/// [`SortError::BadOrder`] when `order` is not a permutation of the cells (naming the
/// missing, repeated or out-of-range index), [`SortError::BadView`] for a bad view,
/// [`SortError::Mesh`] when a cell names a missing point, [`SortError::BadMesh`] for a point
/// outside the range of the exact predicates (checked for every point, used or not), and
/// [`SortError::TooLarge`] for more than [`MAX_CELLS`] cells.
pub fn verify(
    points: &[[f64; 3]],
    cells: &[[u32; 4]],
    order: &[u32],
    view: &View,
    opts: &VerifyOptions,
) -> Result<Verification, SortError> {
    if let Some((c, &p)) = cells.iter().enumerate().find_map(|(c, cell)| {
        cell.iter()
            .find(|&&p| p as usize >= points.len())
            .map(|p| (c, p))
    }) {
        return Err(tetvis_mesh::MeshError::PointOutOfRange {
            cell: c,
            point: u64::from(p),
            num_points: points.len(),
        }
        .into());
    }
    let start = Instant::now();
    check_inputs(points, cells, order, view)?;
    let adjacency = Adjacency::build(cells, points.len());
    Ok(run(points, cells, &adjacency, order, view, opts, start))
}

/// [`verify`] on a [`TetMesh`], using (and building, on first use) its adjacency.
///
/// # Errors
/// As [`verify`].
pub fn verify_mesh(
    mesh: &TetMesh,
    order: &[u32],
    view: &View,
    opts: &VerifyOptions,
) -> Result<Verification, SortError> {
    let start = Instant::now();
    check_inputs(mesh.points(), mesh.cells(), order, view)?;
    Ok(run(
        mesh.points(),
        mesh.cells(),
        mesh.adjacency(),
        order,
        view,
        opts,
        start,
    ))
}

/// The most cells [`verify`] takes: six chart entries per cell, and eight bin entries per
/// chart entry, stay below 2³¹.
pub const MAX_CELLS: usize = 1 << 28;

fn check_inputs(
    points: &[[f64; 3]],
    cells: &[[u32; 4]],
    order: &[u32],
    view: &View,
) -> Result<(), SortError> {
    if cells.len() > MAX_CELLS {
        return Err(SortError::TooLarge {
            reason: format!(
                "{} cells are more than the verifier's 32-bit bin tables hold ({MAX_CELLS})",
                cells.len()
            ),
        });
    }
    view.validate()?;
    tetvis_mesh::delaunay::validate_points(points).map_err(|e| SortError::BadMesh {
        reason: e.to_string(),
    })?;
    check_permutation(order, cells.len())
}

/// Checks that `order` is a permutation of `0..n`.
fn check_permutation(order: &[u32], n: usize) -> Result<(), SortError> {
    let mut at = vec![u32::MAX; n];
    for (k, &c) in order.iter().enumerate() {
        let Some(slot) = at.get_mut(c as usize) else {
            return Err(SortError::BadOrder {
                reason: format!("entry {k} of the order is cell {c}, but there are {n} cells"),
            });
        };
        if *slot != u32::MAX {
            return Err(SortError::BadOrder {
                reason: format!(
                    "cell {c} appears twice in the order, at entries {} and {k}",
                    *slot
                ),
            });
        }
        *slot = k as u32;
    }
    if let Some(c) = at.iter().position(|&k| k == u32::MAX) {
        return Err(SortError::BadOrder {
            reason: format!(
                "cell {c} is missing from the order ({} entries for {n} cells)",
                order.len()
            ),
        });
    }
    Ok(())
}

/// A violating pair, before its witness is built. Ordered by (key, ...) for the first one.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct Found {
    /// (position of the cell drawn first, position of the one drawn later).
    key: (u32, u32),
    front: u32,
    back: u32,
    intersecting: bool,
}

/// Counts of one check, and its first violation.
#[derive(Clone, Debug, Default)]
struct Tally {
    pairs: usize,
    overlapping: usize,
    intersecting: usize,
    violations: usize,
    first: Option<Found>,
    /// Rays only: the witness of `first`.
    witness: Option<[f64; 3]>,
}

impl Tally {
    fn merge(mut self, o: Self) -> Self {
        self.pairs += o.pairs;
        self.overlapping += o.overlapping;
        self.intersecting += o.intersecting;
        self.violations += o.violations;
        if let Some(f) = o.first {
            if self.first.is_none_or(|g| f < g) {
                self.first = Some(f);
                self.witness = o.witness;
            }
        }
        self
    }

    fn note(&mut self, f: Found, witness: Option<[f64; 3]>) {
        self.violations += 1;
        if f.intersecting {
            self.intersecting += 1;
        }
        if self.first.is_none_or(|g| f < g) {
            self.first = Some(f);
            self.witness = witness;
        }
    }
}

/// The order, as positions: `pos[c]` is where cell c is drawn, `rank[c]` its back-to-front
/// rank (a cell in front must have the larger rank).
struct Ranks {
    pos: Vec<u32>,
    back_to_front: bool,
}

impl Ranks {
    /// The violation, if any, of `front` hiding `back`.
    fn judge(&self, front: u32, back: u32, intersecting: bool) -> Option<Found> {
        let (pf, pb) = (self.pos[front as usize], self.pos[back as usize]);
        let wrong = intersecting || ((pf < pb) == self.back_to_front);
        wrong.then(|| Found {
            key: (pf.min(pb), pf.max(pb)),
            front,
            back,
            intersecting,
        })
    }
}

fn tet(points: &[[f64; 3]], cell: &[u32; 4]) -> Tet {
    cell.map(|v| points[v as usize])
}

/// What every check reads: the cells, the view, the order, and which cells are not flat.
struct Scene<'a> {
    points: &'a [[f64; 3]],
    cells: &'a [[u32; 4]],
    view: &'a View,
    ranks: Ranks,
    live: Vec<bool>,
}

impl Scene<'_> {
    /// The corners of cell `c`.
    fn tet(&self, c: u32) -> Tet {
        tet(self.points, &self.cells[c as usize])
    }

    /// The violation, if any, found by the exact relation of cells a and b.
    fn judge_pair(&self, a: u32, b: u32) -> (Occlusion, Option<Found>) {
        let occ = occlusion(self.view, &self.tet(a), &self.tet(b));
        let found = match occ {
            Occlusion::Disjoint => None,
            Occlusion::FirstInFront => self.ranks.judge(a, b, false),
            Occlusion::SecondInFront => self.ranks.judge(b, a, false),
            Occlusion::Intersecting => self.ranks.judge(a, b, true),
        };
        (occ, found)
    }
}

fn run(
    points: &[[f64; 3]],
    cells: &[[u32; 4]],
    adjacency: &Adjacency,
    order: &[u32],
    view: &View,
    opts: &VerifyOptions,
    start: Instant,
) -> Verification {
    let mut pos = vec![0u32; cells.len()];
    for (k, &c) in order.iter().enumerate() {
        pos[c as usize] = k as u32;
    }
    let live: Vec<bool> = cells
        .par_iter()
        .with_min_len(4096)
        .map(|c| {
            let [a, b, cc, d] = tet(points, c);
            orient3d(a, b, cc, d) != Orientation::Zero
        })
        .collect();
    let scene = Scene {
        points,
        cells,
        view,
        ranks: Ranks {
            pos,
            back_to_front: opts.direction == Direction::BackToFront,
        },
        live,
    };
    let (adjacent, open) = scene.check_adjacent(adjacency);
    let charts = Charts::build(view, points, cells, &scene.live);
    let wanted = match opts.pairs {
        OverlapPairs::Boundary => &open,
        OverlapPairs::All => &scene.live,
    };
    let overlap = scene.check_overlaps(&charts, wanted);
    let rays = scene.check_rays(&charts, opts);
    let violation = [
        (Check::Adjacent, &adjacent),
        (Check::Overlap, &overlap),
        (Check::Ray, &rays),
    ]
    .into_iter()
    .find_map(|(check, t)| t.first.map(|f| (check, f, t.witness)))
    .map(|(check, f, w)| {
        let (a, b) = (scene.tet(f.front), scene.tet(f.back));
        let witness = w.unwrap_or_else(|| witness(view, &a, &b, f.intersecting));
        let pos = &scene.ranks.pos;
        let (first, later) = if pos[f.front as usize] < pos[f.back as usize] {
            (f.front, f.back)
        } else {
            (f.back, f.front)
        };
        Violation {
            check,
            drawn_first: first,
            drawn_later: later,
            front: if f.intersecting { later } else { f.front },
            intersecting: f.intersecting,
            witness,
            screen: screen(view, points, witness),
        }
    });
    Verification {
        adjacent_pairs: adjacent.pairs,
        overlapping_pairs: overlap.overlapping,
        candidate_pairs: overlap.pairs,
        rays: rays.pairs,
        ray_cells: rays.overlapping,
        violation,
        violations: adjacent.violations + overlap.violations + rays.violations,
        intersecting_pairs: adjacent.intersecting + overlap.intersecting,
        seconds: start.elapsed().as_secs_f64(),
    }
}

impl Scene<'_> {
    /// Check (a); also returns which cells are open (live, with a face whose neighbour is
    /// missing or flat).
    fn check_adjacent(&self, adjacency: &Adjacency) -> (Tally, Vec<bool>) {
        let Self {
            points,
            cells,
            view,
            ranks,
            live,
        } = self;
        let per_cell = |c: usize| -> (Tally, bool) {
            let mut t = Tally::default();
            if !live[c] {
                return (t, false);
            }
            let mut open = false;
            let cell = cells[c];
            for i in 0..4 {
                let Some(CellId(nb)) = adjacency.neighbor(CellId(c as u32), i) else {
                    open = true;
                    continue;
                };
                if !live[nb as usize] {
                    open = true;
                    continue;
                }
                if (nb as usize) < c {
                    continue;
                }
                t.pairs += 1;
                let f = [cell[(i + 1) % 4], cell[(i + 2) % 4], cell[(i + 3) % 4]];
                let other = cells[nb as usize];
                let Some(&opp) = other.iter().find(|v| !f.contains(v)) else {
                    continue;
                };
                let [p, q, r] = f.map(|v| points[v as usize]);
                let mine = orient3d(p, q, r, points[cell[i] as usize]);
                let theirs = orient3d(p, q, r, points[opp as usize]);
                let found = if mine == theirs {
                    ranks.judge(c as u32, nb, true)
                } else {
                    let s = view.side(p, q, r);
                    if s == Orientation::Zero {
                        None
                    } else if s == mine {
                        ranks.judge(c as u32, nb, false)
                    } else {
                        ranks.judge(nb, c as u32, false)
                    }
                };
                if let Some(f) = found {
                    t.note(f, None);
                }
            }
            (t, open)
        };
        let results: Vec<(Tally, bool)> = (0..cells.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(per_cell)
            .collect();
        let mut open = Vec::with_capacity(cells.len());
        let mut total = Tally::default();
        for (t, o) in results {
            open.push(o);
            if t.pairs > 0 || t.violations > 0 {
                total = total.merge(t);
            }
        }
        (total, open)
    }

    /// Check (b).
    fn check_overlaps(&self, charts: &Charts, wanted: &[bool]) -> Tally {
        let mut bins = Vec::new();
        for (c, g) in charts.grids.iter().enumerate() {
            bins.extend((0..g.bins()).map(|b| (c, b)));
        }
        bins.par_iter()
            .fold(
                || (Tally::default(), Vec::new()),
                |(mut t, mut scratch), &(chart, bin)| {
                    charts.pairs_in_bin(chart, bin, wanted, &mut scratch, |a, b| {
                        t.pairs += 1;
                        let (occ, found) = self.judge_pair(a, b);
                        if occ == Occlusion::Disjoint {
                            return;
                        }
                        t.overlapping += 1;
                        if let Some(f) = found {
                            t.note(f, None);
                        }
                    });
                    (t, scratch)
                },
            )
            .map(|(t, _)| t)
            .reduce(Tally::default, Tally::merge)
    }

    /// Check (c). In the tally, `pairs` counts rays and `overlapping` the cells they cross.
    fn check_rays(&self, charts: &Charts, opts: &VerifyOptions) -> Tally {
        let live_ids: Vec<u32> = (0..self.cells.len() as u32)
            .filter(|&c| self.live[c as usize])
            .collect();
        if live_ids.is_empty() {
            return Tally::default();
        }
        (0..opts.rays)
            .into_par_iter()
            .map(|r| {
                let mut t = Tally {
                    pairs: 1,
                    ..Tally::default()
                };
                let mut u =
                    Uniform::new(opts.seed ^ (r as u64).wrapping_mul(0xD1B5_4A32_D192_ED03));
                // A random live cell, a random point in it.
                let c = live_ids[u.below(live_ids.len())] as usize;
                let q = geom::point_in(&mut u, &self.tet(c as u32));
                let Some((chart, bin)) = charts.locate(q) else {
                    return t;
                };
                let (o, d, half) = geom::ray_through(self.view, q);
                let mut hits: Vec<(f64, f64, u32)> = charts.grids[chart]
                    .bin(bin)
                    .iter()
                    .filter_map(|&e| {
                        let cell = charts.entries[e as usize].cell;
                        geom::clip(&self.tet(cell), o, d, half).map(|(t0, t1)| (t0, t1, cell))
                    })
                    .collect();
                hits.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.2.cmp(&b.2)));
                t.overlapping = hits.len();
                for w in hits.windows(2) {
                    let (occ, found) = self.judge_pair(w[0].2, w[1].2);
                    // The witness: inside the cell in front (the second when they intersect).
                    let mid = if occ == Occlusion::FirstInFront {
                        w[0]
                    } else {
                        w[1]
                    };
                    if let Some(f) = found {
                        let s = 0.5 * (mid.0 + mid.1);
                        t.note(f, Some([o[0] + s * d[0], o[1] + s * d[1], o[2] + s * d[2]]));
                    }
                }
                t
            })
            .reduce(Tally::default, Tally::merge)
    }
}

/// A point on a ray through both `front` and `back`, inside `front` (inside both when
/// they intersect); `front`'s centroid when the samples find none.
fn witness(view: &View, front: &Tet, back: &Tet, intersecting: bool) -> [f64; 3] {
    // The centroid, a point near each vertex, a point near each edge.
    let mut weights = vec![[0.25; 4]];
    for i in 0..4 {
        let mut w = [0.15; 4];
        w[i] = 0.55;
        weights.push(w);
        for j in i + 1..4 {
            let mut w = [0.1; 4];
            (w[i], w[j]) = (0.4, 0.4);
            weights.push(w);
        }
    }
    let mut u = Uniform::new(0x5eed);
    let fixed = weights
        .iter()
        .flat_map(|w| [geom::at(front, *w), geom::at(back, *w)]);
    let random = (0..400).map(|k| geom::point_in(&mut u, if k % 2 == 0 { front } else { back }));
    for q in fixed.chain(random) {
        let (o, d, half) = geom::ray_through(view, q);
        let (Some(f), Some(b)) = (geom::clip(front, o, d, half), geom::clip(back, o, d, half))
        else {
            continue;
        };
        let s = if intersecting {
            let (lo, hi) = (f.0.max(b.0), f.1.min(b.1));
            if lo >= hi {
                continue;
            }
            0.5 * (lo + hi)
        } else {
            0.5 * (f.0 + f.1)
        };
        return [o[0] + s * d[0], o[1] + s * d[1], o[2] + s * d[2]];
    }
    geom::at(front, [0.25; 4])
}

/// `p` in the screen frame of the module docs.
fn screen(view: &View, points: &[[f64; 3]], p: [f64; 3]) -> [f64; 2] {
    let (w, origin) = match view {
        View::Orthographic { direction } => (vector::normalized(*direction), None),
        View::Perspective { eye } => {
            let centre = tetvis_mesh::Bounds::of(points).map_or(*eye, |b| {
                let a = b.to_array();
                [
                    0.5 * (a[0] + a[3]),
                    0.5 * (a[1] + a[4]),
                    0.5 * (a[2] + a[5]),
                ]
            });
            let axis = vector::sub(centre, *eye);
            let w = if vector::dot(axis, axis) > 0.0 {
                vector::normalized(axis)
            } else {
                [0.0, 0.0, 1.0]
            };
            (w, Some(*eye))
        }
    };
    let a = w.map(f64::abs);
    let least = if a[0] <= a[1] && a[0] <= a[2] {
        [1.0, 0.0, 0.0]
    } else if a[1] <= a[2] {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let u = vector::normalized(vector::cross(w, least));
    let v = vector::cross(w, u);
    match origin {
        None => [vector::dot(p, u), vector::dot(p, v)],
        Some(e) => {
            let r = vector::sub(p, e);
            let z = vector::dot(r, w);
            if z > 0.0 {
                [vector::dot(r, u) / z, vector::dot(r, v) / z]
            } else {
                [f64::NAN; 2]
            }
        }
    }
}
