//! Newell–Newell–Sancha with cell splitting, for sets of cells without adjacency.
//!
//! Stein, Becker and Max ("Sorting and hardware assisted rendering for volume visualization",
//! VolVis 1994) applied Newell, Newell and Sancha's list-priority algorithm to cells; their
//! pairwise comparison was corrected by Williams, Max and Stein (1998). Here the pairwise
//! test is exact, and it is the only question asked of a pair (P, Q): "does P hide part of
//! Q", i.e. does some ray from the viewer meet the interiors of both, P first
//! ([`occlusion`], after a cheaper exact face-plane test).
//!
//! # The algorithm (back to front)
//! 1. Each cell gets a depth range ([`View::depth`] of its vertices; for a perspective view
//!    the near end is the distance to its bounding box), widened by a rounding bound. The
//!    list is ordered by far depth, farthest first.
//! 2. Take the head P. Every cell Q still in the list that P could hide — Q's far depth
//!    beyond P's near depth, and their screen extents overlapping — is tested. If P hides
//!    part of Q, Q must be drawn first: Q moves to the head and is *marked*. When the head
//!    hides no one it is output. Results already known for the head are not asked again.
//! 3. If the head P hides a marked Q, the moved cells form a real cycle Q → … → P → Q (each
//!    hides the next; the relation is exact). A member is split by a face plane of an
//!    *input* cell of the cycle, preferably one with the viewer on the side that makes a
//!    piece lose its edge of the cycle, and of those the one cutting most evenly (see
//!    `split_cycle`). The pieces join the list by depth and the marks are cleared.
//! 4. Cells whose interiors intersect (cells of different meshes) are split by face planes
//!    of each other's input cell, until each piece is outside the other input cell or
//!    inside it. Pieces of two input cells that lie inside both occupy the same space: no
//!    order of them is right, and they are left unordered (counted in
//!    [`NnsResult::unordered_pairs`]).
//!
//! Every plane used is a face plane of an input cell, and the [`Splitter`] knows which
//! planes each new point lies on, so a lineage is cut at most once by each plane and the
//! splitting ends: once no such plane cuts a cycle's members, the cycle cannot exist (the
//! arrangement of planes is acyclic, and so are the pieces of one input cell). A cut must
//! leave every vertex exactly on the plane or off it by more than about 10⁻⁹ of the cell's
//! size (no rounding-size slivers); when no plane qualifies the pair is left unordered and
//! counted. Splits are bounded by [`NnsOptions::max_splits`].
//!
//! # Rounding
//! New points are rounded, so a piece may poke a few ulps across the plane it was cut by.
//! When [`occlusion`] finds a pair intersecting or in front because of such a poke, the
//! pair is decided as the geometry without rounding has it: by a face plane of the input
//! cells, or a plane the vertices were made on, that separates the two by
//! [`Splitter::sides`] (which counts points made on a plane as on it). For cells that were
//! not split this agrees with [`occlusion`] exactly. The order is exact for those pieces
//! without rounding; the split mesh, as stored, may differ from it in regions a few ulps
//! thick.
//!
//! # Finding the pairs
//! Screen extents are boxes: for an orthographic view, of x × v (invariant along the
//! direction v); for a perspective view, of the central projections onto the six faces of
//! a cube around the eye (a cell with a vertex behind a face's plane covers the whole face).
//! Boxes are binned in a grid per face, each bin kept in depth order, so each head looks at
//! the cells of a few bins, and within them only at those its depth window reaches; every
//! prefilter is widened by a rounding bound, so it never drops a pair that [`occlusion`]
//! would order. Typical meshes cost a few dozen pair tests per cell (the time per cell is in
//! the crate's `benches/README.md`); cells that all overlap one another cost like the
//! arrangement of their face planes.
//!
//! The output is deterministic: no hashing order, no threads.

use std::collections::{BTreeSet, HashSet};

use tetvis_mesh::predicates::{check_domain, orient3d, Orientation};
use tetvis_mesh::TetMesh;
use tetvis_mesh::FACE_VERTICES;

use crate::occlusion::{occlusion, Occlusion};
use crate::report::Order;
use crate::split::{Plane, Splitter};
use crate::view::{Direction, View};
use crate::SortError;
use tetvis_mesh::vector::{cross, dot, sub};

/// Options of [`nns`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct NnsOptions {
    /// The drawing direction of the result.
    pub direction: Direction,
    /// The most splits allowed; past it the sort fails with [`SortError::Unresolved`].
    pub max_splits: usize,
}

impl NnsOptions {
    /// The split limit of [`NnsOptions::default`].
    pub const DEFAULT_SPLITS: usize = 10_000;

    /// Back to front, with a split limit of 10 000 plus `cells`.
    #[must_use]
    pub fn for_cells(cells: usize) -> Self {
        Self {
            direction: Direction::BackToFront,
            max_splits: Self::DEFAULT_SPLITS.saturating_add(cells),
        }
    }
}

impl Default for NnsOptions {
    /// Back to front, at most 10 000 splits.
    fn default() -> Self {
        Self::for_cells(0)
    }
}

/// What [`nns`] produced.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NnsResult {
    /// Cell ids in drawing order, in the [`Splitter`]'s numbering (input cells keep their
    /// index; pieces have the ids the splitter gave them). Every live piece of the cells
    /// given appears once.
    pub order: Vec<u32>,
    /// Cells or pieces split.
    pub splits: usize,
    /// Input cells that were split (one or more times).
    pub split_cells: usize,
    /// Pairs tested (by a shared or separating face plane, or by [`occlusion`]).
    pub comparisons: u64,
    /// Pairs left without a correct order: pieces of intersecting cells that occupy the
    /// same space, or pairs no face plane could cut into parts thicker than the rounding.
    /// The order is exact when this is 0.
    pub unordered_pairs: usize,
    /// Those pairs, as splitter ids when they were met (the first is drawn first). Pieces
    /// cut later from one of them inherit the pair, so the output can hold more unordered
    /// pairs of pieces than this lists: every one has an ancestor pair here.
    pub unordered: Vec<[u32; 2]>,
}

/// Where a list entry is.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum State {
    InList,
    Output,
    Dead,
}

/// One cell or piece in the list.
#[derive(Clone, Debug)]
struct Item {
    id: u32,
    x: [[f64; 3]; 4],
    /// Near and far depth, widened by their rounding bound.
    lo: f64,
    /// Sort key of the far depth: ascending keys are descending depths.
    key: u64,
    hi: f64,
    state: State,
    marked: bool,
    /// Covers too many bins: kept in [`Screen::wide`] instead.
    wide: bool,
    /// Its boxes: `Screen::boxes[first..first + count]`.
    first: u32,
    count: u8,
}

const EPS: f64 = f64::EPSILON;
/// Bins a box may cover before its item is kept in the wide list.
const MAX_BINS: usize = 64;
/// Margin around the face square [−1, 1]² of a perspective cube face.
const FACE_MARGIN: f64 = 1e-9;
/// Cycle members examined when choosing a split (the newest ones).
const MAX_CYCLE_MEMBERS: usize = 256;
/// Input cells whose planes are tried on every cycle member.
const MAX_CYCLE_ROOTS: usize = 16;

/// A uniform grid of bins over one screen face.
#[derive(Clone, Debug)]
struct Grid {
    u0: f64,
    v0: f64,
    inv_su: f64,
    inv_sv: f64,
    nu: usize,
    nv: usize,
    base: usize,
}

impl Grid {
    fn cell_range(&self, b: &[f64; 4]) -> (usize, usize, usize, usize) {
        let ix = |x: f64, o: f64, inv: f64, n: usize| {
            // `as` saturates (NaN gives 0).
            (((x - o) * inv).floor().max(0.0) as usize).min(n - 1)
        };
        (
            ix(b[0], self.u0, self.inv_su, self.nu),
            ix(b[1], self.u0, self.inv_su, self.nu),
            ix(b[2], self.v0, self.inv_sv, self.nv),
            ix(b[3], self.v0, self.inv_sv, self.nv),
        )
    }
}

/// Screen boxes of every item and the bins.
#[derive(Debug, Default)]
struct Screen {
    boxes: Vec<(u8, [f64; 4])>,
    grids: Vec<Grid>,
    /// Items per bin, by far depth (farthest first) once built.
    bins: Vec<Vec<u32>>,
    /// Per bin, how many leading entries are known to have left the list.
    bin_start: Vec<u32>,
    wide: Vec<u32>,
}

fn max_abs(p: [f64; 3]) -> f64 {
    p[0].abs().max(p[1].abs()).max(p[2].abs())
}

/// Ascending order of the key is descending order of `d` (total order, −0 = +0).
fn desc_key(d: f64) -> u64 {
    let b = (d + 0.0).to_bits();
    let ord = if b >> 63 == 1 { !b } else { b | (1 << 63) };
    !ord
}

/// The depth range of a cell, widened by a bound on its rounding error.
fn depth_range(view: &View, x: &[[f64; 3]; 4]) -> (f64, f64) {
    let d = x.map(|p| view.depth(p));
    let far = d.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    match view {
        View::Orthographic { direction: v } => {
            let near = d.iter().copied().fold(f64::INFINITY, f64::min);
            let err = x
                .iter()
                .map(|p| (p[0] * v[0]).abs() + (p[1] * v[1]).abs() + (p[2] * v[2]).abs())
                .fold(0.0, f64::max)
                * 4.0
                * EPS;
            (near - err, far + err)
        }
        View::Perspective { eye } => {
            // The squared distance from the eye to the cell's bounding box: a lower bound
            // of the nearest point (the nearest vertex is not).
            let mut near = 0.0;
            for k in 0..3 {
                let lo = x.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min);
                let hi = x.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max);
                let gap = (lo - eye[k]).max(eye[k] - hi).max(0.0);
                near += gap * gap;
            }
            (near * (1.0 - 16.0 * EPS), far * (1.0 + 16.0 * EPS))
        }
    }
}

/// Appends the screen boxes of cell `x` (see the module docs) to `out`.
fn screen_boxes(view: &View, x: &[[f64; 3]; 4], out: &mut Vec<(u8, [f64; 4])>) {
    match view {
        View::Orthographic { direction: v } => {
            let k = (0..3)
                .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
                .unwrap_or(0);
            let (i1, i2) = ((k + 1) % 3, (k + 2) % 3);
            let mut b = [
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ];
            let mut m = 0.0f64;
            for p in x {
                let c = cross(*p, *v);
                b = [
                    b[0].min(c[i1]),
                    b[1].max(c[i1]),
                    b[2].min(c[i2]),
                    b[3].max(c[i2]),
                ];
                m = m.max(max_abs(*p));
            }
            let d = 8.0 * EPS * m * max_abs(*v);
            out.push((0, [b[0] - d, b[1] + d, b[2] - d, b[3] + d]));
        }
        View::Perspective { eye } => {
            // Correctly rounded differences keep the exact sign of each coordinate.
            let d = x.map(|p| sub(p, *eye));
            let lim = 1.0 + FACE_MARGIN;
            for f in 0..6u8 {
                let k = usize::from(f / 2);
                let sg = if f % 2 == 0 { 1.0 } else { -1.0 };
                let (i1, i2) = ((k + 1) % 3, (k + 2) % 3);
                let w = d.map(|q| sg * q[k]);
                let a = d.map(|q| q[i1]);
                let bb = d.map(|q| q[i2]);
                let tol: [f64; 4] =
                    std::array::from_fn(|i| 4.0 * EPS * (w[i].abs() + a[i].abs() + bb[i].abs()));
                // Outside the face's frustum (w ≥ |a|, w ≥ |b|): every vertex violates the
                // same one of its four half-spaces.
                let out_by = |g: &dyn Fn(usize) -> f64| (0..4).all(|i| g(i) < -tol[i]);
                if out_by(&|i| w[i] - a[i])
                    || out_by(&|i| w[i] + a[i])
                    || out_by(&|i| w[i] - bb[i])
                    || out_by(&|i| w[i] + bb[i])
                {
                    continue;
                }
                if w.iter().all(|&wi| wi > 0.0) {
                    let mut b = [
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                        f64::INFINITY,
                        f64::NEG_INFINITY,
                    ];
                    for i in 0..4 {
                        let u = a[i] / w[i];
                        let v = bb[i] / w[i];
                        let (du, dv) = (8.0 * EPS * (u.abs() + 1.0), 8.0 * EPS * (v.abs() + 1.0));
                        b = [
                            b[0].min(u - du),
                            b[1].max(u + du),
                            b[2].min(v - dv),
                            b[3].max(v + dv),
                        ];
                    }
                    let b = [b[0].max(-lim), b[1].min(lim), b[2].max(-lim), b[3].min(lim)];
                    if b[0] <= b[1] && b[2] <= b[3] {
                        out.push((f, b));
                    }
                } else {
                    out.push((f, [-lim, lim, -lim, lim]));
                }
            }
        }
    }
}

/// Whether two box lists share a face on which their boxes overlap.
fn boxes_overlap(a: &[(u8, [f64; 4])], b: &[(u8, [f64; 4])]) -> bool {
    a.iter().any(|(fa, ba)| {
        b.iter().any(|(fb, bb)| {
            fa == fb && ba[0] <= bb[1] && bb[0] <= ba[1] && ba[2] <= bb[3] && bb[2] <= ba[3]
        })
    })
}

/// The outward plane of face `f` of the positive tetrahedron `x` (the cell is on its
/// negative side).
fn face_plane(x: &[[f64; 3]; 4], f: usize) -> Plane {
    FACE_VERTICES[f].map(|i| x[i])
}

/// The rounding-level thickness below which a part of `x` cut off by `h` is not a part.
fn thickness_floor(x: &[[f64; 3]; 4], h: &Plane) -> (f64, f64) {
    let mut diam = 0.0f64;
    for i in 0..4 {
        for j in i + 1..4 {
            let e = sub(x[i], x[j]);
            diam = diam.max(dot(e, e).sqrt());
        }
    }
    let mag = x
        .iter()
        .chain(h.iter())
        .map(|&p| max_abs(p))
        .fold(0.0, f64::max);
    (1e-9 * diam + 64.0 * EPS * mag, diam)
}

/// Float distances of the vertices of `x` to plane `h` (positive on its positive side), or
/// `None` for a degenerate plane.
fn distances(x: &[[f64; 3]; 4], h: &Plane) -> Option<[f64; 4]> {
    let n = cross(sub(h[1], h[0]), sub(h[2], h[0]));
    let nn = dot(n, n).sqrt();
    (nn > 0.0).then(|| x.map(|p| dot(n, sub(p, h[0])) / nn))
}

/// If plane `h` cuts cell-or-piece `id` of `sp` (coordinates `x`) cleanly — vertices on both
/// sides ([`Splitter::sides`]), each exactly on the plane or off it by more than the
/// rounding floor, so that no piece is a sliver of rounding size — how evenly: the thinner
/// part's thickness over the cell's diameter.
fn cut_score(sp: &Splitter, id: u32, x: &[[f64; 3]; 4], h: &Plane) -> Option<f64> {
    let s = sp.sides(id, h);
    if !s.contains(&Orientation::Positive) || !s.contains(&Orientation::Negative) {
        return None;
    }
    let d = distances(x, h)?;
    let (floor, diam) = thickness_floor(x, h);
    let (mut tp, mut tn) = (0.0f64, 0.0f64);
    for (si, di) in s.iter().zip(d) {
        match si {
            Orientation::Positive if di >= floor => tp = tp.max(di),
            Orientation::Negative if -di >= floor => tn = tn.max(-di),
            Orientation::Zero => {}
            _ => return None,
        }
    }
    Some(tp.min(tn) / diam)
}

/// Whether every vertex of cell-or-piece `id` (coordinates `x`) is on the closed `side` of
/// plane `h`: by [`Splitter::sides`], or up to the rounding floor.
fn all_on_side(sp: &Splitter, id: u32, x: &[[f64; 3]; 4], h: &Plane, side: Orientation) -> bool {
    if !sp.sides(id, h).contains(&side.reversed()) {
        return true;
    }
    let (floor, _) = thickness_floor(x, h);
    let sign = if side == Orientation::Positive {
        1.0
    } else {
        -1.0
    };
    distances(x, h).is_some_and(|d| d.iter().all(|&di| sign * di >= -floor))
}

/// Whether cell-or-piece `id` (coordinates `x`) lies on the closed outer side of a face plane
/// of the positive tetrahedron `r`.
fn outside_of(sp: &Splitter, id: u32, x: &[[f64; 3]; 4], r: &[[f64; 3]; 4]) -> bool {
    (0..4).any(|f| all_on_side(sp, id, x, &face_plane(r, f), Orientation::Positive))
}

/// Whether cell-or-piece `id` (coordinates `x`) lies in the closed positive tetrahedron `r`.
fn inside_of(sp: &Splitter, id: u32, x: &[[f64; 3]; 4], r: &[[f64; 3]; 4]) -> bool {
    (0..4).all(|f| all_on_side(sp, id, x, &face_plane(r, f), Orientation::Negative))
}

/// The relation of cells-or-pieces `p` and `q` in the geometry without rounding, for a pair
/// that [`occlusion`] found with `p` in front or the two intersecting: if a face plane of
/// their input cells, or a plane their vertices were made on, separates them by
/// [`Splitter::sides`] (the mark of a piece poking a few ulps across the plane it was cut
/// by), the viewer's side of that plane decides: `Some(false)` when some such plane has the
/// viewer off `p`'s side (rays meet `q`'s side first, so `p` hides nothing of `q`; two
/// planes may disagree, for pieces that only touch in the geometry without rounding, and
/// then this one wins), `Some(true)` when every such plane has the viewer on `p`'s side.
/// `None` when no such plane exists. For input cells it agrees with [`occlusion`] (a
/// separating plane through their own points).
fn ideally_separated(view: &View, sp: &Splitter, p: u32, q: u32) -> Option<bool> {
    let mut planes: Vec<Plane> = Vec::new();
    for r in [sp.parent(p), sp.parent(q)] {
        let x = sp.cell(r);
        planes.extend((0..4).map(|f| face_plane(&x, f)));
    }
    for v in sp.vertices(p).into_iter().chain(sp.vertices(q)) {
        for h in sp.planes_of(v) {
            if !planes.contains(h) {
                planes.push(*h);
            }
        }
    }
    let mut in_front = None;
    for h in &planes {
        let (sp_, sq) = (sp.sides(p, h), sp.sides(q, h));
        let p_neg = !sp_.contains(&Orientation::Positive) && !sq.contains(&Orientation::Negative);
        let p_pos = !sp_.contains(&Orientation::Negative) && !sq.contains(&Orientation::Positive);
        if p_neg == p_pos {
            // Neither, or every vertex on the plane.
            continue;
        }
        let p_side = if p_neg {
            Orientation::Negative
        } else {
            Orientation::Positive
        };
        if view.side(h[0], h[1], h[2]) != p_side {
            // A ray from the viewer meets q's side of the plane first (or, from a viewer on
            // the plane, only one side): p hides no part of q, whatever other planes say.
            return Some(false);
        }
        in_front = Some(true);
    }
    in_front
}

/// A chosen split: the best score so far, the item to cut and the plane.
type Choice = Option<(f64, usize, Plane)>;

fn consider(best: &mut Choice, score: Option<f64>, item: usize, h: Plane) {
    if let Some(s) = score {
        if best.as_ref().is_none_or(|(b, _, _)| s > *b) {
            *best = Some((s, item, h));
        }
    }
}

/// The sort's state.
struct Nns<'s, 'm> {
    sp: &'s mut Splitter<'m>,
    view: View,
    items: Vec<Item>,
    /// Unmarked items in the list, by (far-depth key, slot).
    set: BTreeSet<(u64, u32)>,
    /// Marked items, moved to the front: each was found hidden by the one below it.
    stack: Vec<u32>,
    screen: Screen,
    stamp: Vec<u32>,
    generation: u32,
    /// Per item, the sorted slots it need not be tested against again while it waits: found
    /// not to hide them, or left unordered with them.
    verified: Vec<Vec<u32>>,
    order: Vec<u32>,
    splits: usize,
    split_roots: HashSet<u32>,
    comparisons: u64,
    unordered: Vec<[u32; 2]>,
    max_splits: usize,
    /// Whether the bins are in depth order yet.
    bins_sorted: bool,
}

impl Nns<'_, '_> {
    /// Adds cell-or-piece `id` as a new item: its depth, boxes, and (when `register`) its
    /// place in the list and the bins.
    fn add_item(&mut self, id: u32, register: bool) -> usize {
        let x = self.sp.cell(id);
        let (lo, hi) = depth_range(&self.view, &x);
        let first = self.screen.boxes.len();
        screen_boxes(&self.view, &x, &mut self.screen.boxes);
        let count = (self.screen.boxes.len() - first) as u8;
        let slot = self.items.len();
        self.items.push(Item {
            id,
            x,
            lo,
            hi,
            key: desc_key(hi),
            state: State::InList,
            marked: false,
            wide: false,
            first: first as u32,
            count,
        });
        self.stamp.push(0);
        self.verified.push(Vec::new());
        if register {
            self.register(slot);
        }
        slot
    }

    /// Puts an item in the list and in its bins (or the wide list).
    fn register(&mut self, slot: usize) {
        self.set.insert((self.items[slot].key, slot as u32));
        let it = &self.items[slot];
        let f = it.first as usize;
        let boxes = &self.screen.boxes[f..f + usize::from(it.count)];
        let mut ranges = Vec::with_capacity(boxes.len());
        let mut total = 0usize;
        for (face, b) in boxes {
            let g = &self.screen.grids[usize::from(*face)];
            let r = g.cell_range(b);
            total += (r.1 - r.0 + 1) * (r.3 - r.2 + 1);
            ranges.push((usize::from(*face), r));
        }
        if total > MAX_BINS {
            self.items[slot].wide = true;
            self.screen.wide.push(slot as u32);
            return;
        }
        let key = (self.items[slot].key, slot as u32);
        for (face, (u0, u1, v0, v1)) in ranges {
            let g = &self.screen.grids[face];
            for iv in v0..=v1 {
                for iu in u0..=u1 {
                    let b = g.base + iv * g.nu + iu;
                    let bin = &mut self.screen.bins[b];
                    if self.bins_sorted {
                        // Keep the bin in depth order (pieces made by splits).
                        let items = &self.items;
                        let at = bin.partition_point(|&q| (items[q as usize].key, q) < key);
                        bin.insert(at, slot as u32);
                        let start = &mut self.screen.bin_start[b];
                        *start = (*start).min(at as u32);
                    } else {
                        bin.push(slot as u32);
                    }
                }
            }
        }
    }

    /// Sorts every bin by far depth, farthest first (once, after the first registration).
    fn sort_bins(&mut self) {
        let items = &self.items;
        for bin in &mut self.screen.bins {
            bin.sort_unstable_by_key(|&q| (items[q as usize].key, q));
        }
        self.bins_sorted = true;
    }

    /// Builds one grid per face from the boxes of the items made so far.
    fn build_grids(&mut self) {
        let faces = match self.view {
            View::Orthographic { .. } => 1,
            View::Perspective { .. } => 6,
        };
        let mut base = 0;
        for face in 0..faces {
            let boxes: Vec<&[f64; 4]> = self
                .screen
                .boxes
                .iter()
                .filter(|(f, _)| usize::from(*f) == face)
                .map(|(_, b)| b)
                .collect();
            let mut u = [f64::INFINITY, f64::NEG_INFINITY];
            let mut v = [f64::INFINITY, f64::NEG_INFINITY];
            let mut sizes: Vec<f64> = Vec::with_capacity(boxes.len());
            for b in &boxes {
                u = [u[0].min(b[0]), u[1].max(b[1])];
                v = [v[0].min(b[2]), v[1].max(b[3])];
                sizes.push((b[1] - b[0]).max(b[3] - b[2]));
            }
            let grid = if boxes.is_empty() || !(u[1] - u[0]).is_finite() {
                Grid {
                    u0: 0.0,
                    v0: 0.0,
                    inv_su: 0.0,
                    inv_sv: 0.0,
                    nu: 1,
                    nv: 1,
                    base,
                }
            } else {
                let m = boxes.len();
                let mid = m / 2;
                sizes.select_nth_unstable_by(mid, f64::total_cmp);
                let (wu, wv) = (u[1] - u[0], v[1] - v[0]);
                let mut s = sizes[mid];
                if s.is_nan() || s <= 0.0 {
                    s = wu.max(wv) / (m as f64).sqrt();
                }
                let cap = 4 * m + 64;
                let dims = |s: f64| {
                    let n = |w: f64| {
                        if s > 0.0 {
                            ((w / s).ceil() as usize).clamp(1, 4096)
                        } else {
                            1
                        }
                    };
                    (n(wu), n(wv))
                };
                let (mut nu, mut nv) = dims(s);
                while nu * nv > cap {
                    s *= 1.5;
                    (nu, nv) = dims(s);
                }
                let inv = |w: f64, n: usize| if w > 0.0 { n as f64 / w } else { 0.0 };
                Grid {
                    u0: u[0],
                    v0: v[0],
                    inv_su: inv(wu, nu),
                    inv_sv: inv(wv, nv),
                    nu,
                    nv,
                    base,
                }
            };
            base += grid.nu * grid.nv;
            self.screen.grids.push(grid);
        }
        self.screen.bins = vec![Vec::new(); base];
        self.screen.bin_start = vec![0; base];
    }

    /// The in-list items that head `p` could hide by the prefilters, in list order.
    fn gather(&mut self, p: usize, out: &mut Vec<u32>) {
        out.clear();
        if self.generation == u32::MAX {
            self.stamp.iter_mut().for_each(|s| *s = 0);
            self.generation = 0;
        }
        self.generation += 1;
        let generation = self.generation;
        let Self {
            items,
            screen,
            stamp,
            set,
            stack,
            ..
        } = self;
        let pf = items[p].first as usize;
        let pboxes = &screen.boxes[pf..pf + usize::from(items[p].count)];
        let p_lo = items[p].lo;
        let mut take = |q: u32, stamp: &mut Vec<u32>| {
            let qi = q as usize;
            if qi == p || stamp[qi] == generation {
                return;
            }
            stamp[qi] = generation;
            let it = &items[qi];
            let qf = it.first as usize;
            if it.state == State::InList
                && it.hi > p_lo
                && boxes_overlap(pboxes, &screen.boxes[qf..qf + usize::from(it.count)])
            {
                out.push(q);
            }
        };
        if items[p].wide {
            for &q in stack.iter() {
                take(q, stamp);
            }
            for &(_, q) in set.iter() {
                if items[q as usize].hi <= p_lo {
                    break;
                }
                take(q, stamp);
            }
        } else {
            for (face, b) in pboxes {
                let g = &screen.grids[usize::from(*face)];
                let (u0, u1, v0, v1) = g.cell_range(b);
                for iv in v0..=v1 {
                    for iu in u0..=u1 {
                        let b = g.base + iv * g.nu + iu;
                        let bin = &screen.bins[b];
                        let start = &mut screen.bin_start[b];
                        while bin
                            .get(*start as usize)
                            .is_some_and(|&q| items[q as usize].state != State::InList)
                        {
                            *start += 1;
                        }
                        for &q in &bin[*start as usize..] {
                            // Farthest first: the rest cannot be behind p's near end.
                            if items[q as usize].hi <= p_lo {
                                break;
                            }
                            take(q, stamp);
                        }
                    }
                }
            }
            screen
                .wide
                .retain(|&q| items[q as usize].state == State::InList);
            for &q in &screen.wide {
                take(q, stamp);
            }
        }
        out.sort_unstable_by_key(|&q| (items[q as usize].key, q));
    }

    /// A cheap exact answer to "does `p` hide part of `q`", from the face planes of the two
    /// (points shared by id count as on the plane, without a predicate call): `Some(false)`
    /// when a face plane separates them with the viewer not on `p`'s side; `Some(true)` when
    /// they share a whole face with the viewer strictly on `p`'s side (a ray through the
    /// face meets `p`, then `q`); `None` when [`occlusion`] must decide.
    fn face_test(&self, p: usize, q: usize) -> Option<bool> {
        let (ip, iq) = (self.items[p].id, self.items[q].id);
        let (vp, vq) = (self.sp.vertices(ip), self.sp.vertices(iq));
        let (xp, xq) = (&self.items[p].x, &self.items[q].x);
        for (owner, ov, other, otv, owner_is_p) in [(xp, vp, xq, vq, true), (xq, vq, xp, vp, false)]
        {
            for face in FACE_VERTICES {
                let fv = face.map(|i| ov[i]);
                let h = face.map(|i| owner[i]);
                // The owner is on the negative side of its outward face plane.
                let mut shared = 0;
                let mut separated = true;
                for (x, v) in other.iter().zip(otv) {
                    if fv.contains(&v) {
                        shared += 1;
                    } else if orient3d(h[0], h[1], h[2], *x) == Orientation::Negative {
                        separated = false;
                        break;
                    }
                }
                if !separated {
                    continue;
                }
                let p_side = if owner_is_p {
                    Orientation::Negative
                } else {
                    Orientation::Positive
                };
                let viewer = self.view.side(h[0], h[1], h[2]);
                if viewer != p_side {
                    return Some(false);
                }
                if shared == 3 {
                    return Some(true);
                }
            }
        }
        None
    }

    fn head(&self) -> Option<usize> {
        self.stack
            .last()
            .or_else(|| self.set.first().map(|(_, s)| s))
            .map(|&s| s as usize)
    }

    fn output(&mut self, p: usize) {
        if self.stack.last() == Some(&(p as u32)) {
            self.stack.pop();
        } else {
            self.set.remove(&(self.items[p].key, p as u32));
        }
        self.items[p].state = State::Output;
        self.items[p].marked = false;
        self.verified[p] = Vec::new();
        self.order.push(self.items[p].id);
    }

    fn push(&mut self, q: usize) {
        self.set.remove(&(self.items[q].key, q as u32));
        self.items[q].marked = true;
        self.stack.push(q as u32);
    }

    /// Unmarks the moved items and returns them to their depth places.
    fn reset_stack(&mut self) {
        for s in std::mem::take(&mut self.stack) {
            let it = &mut self.items[s as usize];
            it.marked = false;
            if it.state == State::InList {
                self.set.insert((it.key, s));
            }
        }
    }

    /// Leaves the pair unordered: `p` no longer tests `q` (nor `q` `p`, when `both_ways`).
    fn accept(&mut self, p: usize, q: usize, both_ways: bool) {
        let mut skip = |a: usize, b: usize| {
            let v = &mut self.verified[a];
            if let Err(at) = v.binary_search(&(b as u32)) {
                v.insert(at, b as u32);
            }
        };
        skip(p, q);
        if both_ways {
            skip(q, p);
        }
        self.unordered.push([self.items[p].id, self.items[q].id]);
    }

    /// Cuts item `t` by `plane`, keeping the pieces on its positive side exactly there.
    /// `Ok(false)` when the splitter did not cut it.
    fn split_item(&mut self, t: usize, plane: Plane) -> Result<bool, SortError> {
        if self.splits >= self.max_splits {
            return Err(SortError::Unresolved {
                splits: self.splits,
            });
        }
        let id = self.items[t].id;
        let (neg, pos) = self.sp.split_toward(id, plane, Orientation::Positive)?;
        if self.sp.is_live(id) {
            return Ok(false);
        }
        self.splits += 1;
        self.split_roots.insert(self.sp.parent(id));
        if !self.items[t].marked {
            self.set.remove(&(self.items[t].key, t as u32));
        }
        self.items[t].state = State::Dead;
        self.verified[t] = Vec::new();
        self.reset_stack();
        for pid in neg.into_iter().chain(pos) {
            self.add_item(pid, true);
        }
        Ok(true)
    }

    /// Breaks the cycle closed by head `p` hiding the marked `q`, by the most even cut of the
    /// first non-empty tier of candidate planes:
    /// 0. a face plane of Y's input cell cutting X, with the viewer on that cell's side, or
    ///    of X's input cell cutting Y, with the viewer outside (for an edge X → Y, X hides
    ///    Y): one piece then provably loses the edge;
    /// 1. any face plane of an input cell of the cycle cutting a member.
    ///
    /// Only input cells' planes are used: each cuts a lineage at most once (the splitter
    /// knows which planes its points were made on), so this cannot go on forever. And once
    /// no such plane cuts a member, every member lies in one cell of the arrangement of
    /// those planes, and the cycle cannot exist: the arrangement is acyclic, the pieces of
    /// one input cell are (replacing a cell by a cut of it keeps an order acyclic), and
    /// pieces of two input cells that share an arrangement cell are left unordered. So
    /// `Ok(false)` (no plane) means a cycle made by rounding or by the caps on what is
    /// examined.
    fn split_cycle(&mut self, p: usize, q: usize) -> Result<bool, SortError> {
        let Some(j) = self.stack.iter().rposition(|&s| s as usize == q) else {
            return Ok(false);
        };
        // The cycle q = stack[j] → … → stack[top] = p → q, the newest members first.
        let top = self.stack.len() - 1;
        let from = j.max(top.saturating_sub(MAX_CYCLE_MEMBERS - 1));
        let members: Vec<usize> = (from..=top).rev().map(|i| self.stack[i] as usize).collect();
        let mut edges: Vec<(usize, usize)> = Vec::with_capacity(members.len());
        if from == j {
            edges.push((p, q));
        }
        edges.extend(members.windows(2).map(|w| (w[1], w[0])));
        let root = |s: &Self, m: usize| s.sp.parent(s.items[m].id);
        let mut roots: Vec<u32> = Vec::new();
        for &m in &members {
            let r = root(self, m);
            if roots.len() < MAX_CYCLE_ROOTS && !roots.contains(&r) {
                roots.push(r);
            }
        }
        let mut tiers: [Choice; 2] = [None; 2];
        for &(x, y) in &edges {
            let (cx, cy) = (self.items[x].x, self.items[y].x);
            let rx = self.sp.cell(root(self, x));
            let ry = self.sp.cell(root(self, y));
            {
                let (tier, px, py) = (0, &rx, &ry);
                for f in 0..4 {
                    // A plane of Y with the viewer on Y's side: X's part beyond it cannot
                    // hide Y. A plane of X with the viewer outside: Y's part there is not
                    // hidden by X.
                    let hy = face_plane(py, f);
                    let sx = cut_score(self.sp, self.items[x].id, &cx, &hy);
                    let good = self.view.side(hy[0], hy[1], hy[2]) == Orientation::Negative;
                    consider(&mut tiers[tier + usize::from(!good)], sx, x, hy);
                    let hx = face_plane(px, f);
                    let sy = cut_score(self.sp, self.items[y].id, &cy, &hx);
                    let good = self.view.side(hx[0], hx[1], hx[2]) == Orientation::Positive;
                    consider(&mut tiers[tier + usize::from(!good)], sy, y, hx);
                }
            }
        }
        if tiers[0].is_none() {
            for &m in &members {
                let rm = root(self, m);
                for &r in roots.iter().filter(|&&r| r != rm) {
                    let cr = self.sp.cell(r);
                    for f in 0..4 {
                        let h = face_plane(&cr, f);
                        let score = cut_score(self.sp, self.items[m].id, &self.items[m].x, &h);
                        consider(&mut tiers[1], score, m, h);
                    }
                }
            }
        }
        match tiers.into_iter().flatten().next() {
            Some((_, t, h)) => self.split_item(t, h),
            None => Ok(false),
        }
    }

    /// Whether items `p` and `q` are pieces of two input cells that both lie in the space
    /// common to those cells: no order of them means anything.
    fn co_located(&self, p: usize, q: usize) -> bool {
        let (rp, rq) = (
            self.sp.parent(self.items[p].id),
            self.sp.parent(self.items[q].id),
        );
        rp != rq
            && inside_of(
                self.sp,
                self.items[p].id,
                &self.items[p].x,
                &self.sp.cell(rq),
            )
            && inside_of(
                self.sp,
                self.items[q].id,
                &self.items[q].x,
                &self.sp.cell(rp),
            )
    }

    /// Separates intersecting items `p` and `q` by face planes of each other's input cell.
    fn split_intersecting(&mut self, p: usize, q: usize) -> Result<bool, SortError> {
        let (rp, rq) = (
            self.sp.parent(self.items[p].id),
            self.sp.parent(self.items[q].id),
        );
        if rp == rq {
            return Ok(false);
        }
        let (xp, xq) = (self.sp.cell(rp), self.sp.cell(rq));
        let (cp, cq) = (self.items[p].x, self.items[q].x);
        let (ip, iq) = (self.items[p].id, self.items[q].id);
        if outside_of(self.sp, ip, &cp, &xq) || outside_of(self.sp, iq, &cq, &xp) {
            return Ok(false);
        }
        let mut best: Choice = None;
        for f in 0..4 {
            let h = face_plane(&xq, f);
            consider(&mut best, cut_score(self.sp, ip, &cp, &h), p, h);
        }
        for f in 0..4 {
            let h = face_plane(&xp, f);
            consider(&mut best, cut_score(self.sp, iq, &cq, &h), q, h);
        }
        match best {
            Some((_, t, h)) => self.split_item(t, h),
            None => Ok(false),
        }
    }

    fn run(&mut self) -> Result<(), SortError> {
        let mut cands = Vec::new();
        let mut passed = Vec::new();
        while let Some(p) = self.head() {
            self.gather(p, &mut cands);
            passed.clear();
            let mut block = None;
            for &q in &cands {
                if self.verified[p].binary_search(&q).is_ok() {
                    continue;
                }
                self.comparisons += 1;
                let rel = match self.face_test(p, q as usize) {
                    Some(false) => {
                        passed.push(q);
                        continue;
                    }
                    Some(true) => Occlusion::FirstInFront,
                    None => occlusion(&self.view, &self.items[p].x, &self.items[q as usize].x),
                };
                let rel = match rel {
                    Occlusion::FirstInFront | Occlusion::Intersecting => {
                        let (ip, iq) = (self.items[p].id, self.items[q as usize].id);
                        match ideally_separated(&self.view, self.sp, ip, iq) {
                            Some(true) => Occlusion::FirstInFront,
                            Some(false) => Occlusion::Disjoint,
                            None => rel,
                        }
                    }
                    other => other,
                };
                match rel {
                    Occlusion::FirstInFront => {
                        block = Some((q as usize, false));
                        break;
                    }
                    Occlusion::Intersecting => {
                        block = Some((q as usize, true));
                        break;
                    }
                    Occlusion::Disjoint | Occlusion::SecondInFront => passed.push(q),
                }
            }
            let Some((q, intersecting)) = block else {
                self.output(p);
                continue;
            };
            if !passed.is_empty() {
                let v = &mut self.verified[p];
                v.extend_from_slice(&passed);
                v.sort_unstable();
            }
            if self.co_located(p, q) {
                self.accept(p, q, true);
            } else if intersecting {
                if !self.split_intersecting(p, q)? {
                    self.accept(p, q, true);
                }
            } else if !self.items[q].marked {
                self.push(q);
            } else if !self.split_cycle(p, q)? {
                self.accept(p, q, false);
            }
        }
        Ok(())
    }
}

/// Checks that every coordinate is finite and in the exact predicates' range
/// ([`check_domain`]).
fn check_coordinates(x: &[[f64; 3]; 4], id: u32) -> Result<(), SortError> {
    for p in x {
        for &c in p {
            if check_domain(c).is_err() {
                return Err(SortError::BadMesh {
                    reason: format!(
                        "cell {id} has the coordinate {c}, not finite or outside 0 or \
                         [2^-142, 2^201] where exact predicates hold"
                    ),
                });
            }
        }
    }
    Ok(())
}

/// Orders the cells `ids` (all live in `splitter`) for `view`, splitting cells where cycles
/// or intersections demand it (see the module docs). The pieces are made in `splitter`; the
/// order names them by their splitter ids.
///
/// # Errors
/// [`SortError::BadView`] for an unusable view, [`SortError::BadOrder`] when an id is not
/// live or repeats, [`SortError::BadMesh`] for coordinates outside the predicates' range,
/// [`SortError::Unresolved`] past [`NnsOptions::max_splits`] splits.
pub fn nns(
    splitter: &mut Splitter,
    ids: &[u32],
    view: &View,
    opts: &NnsOptions,
) -> Result<NnsResult, SortError> {
    view.validate()?;
    let mut seen = HashSet::with_capacity(ids.len());
    for &id in ids {
        if !splitter.is_live(id) {
            return Err(SortError::BadOrder {
                reason: format!("cell {id} is not a live cell of the splitter"),
            });
        }
        if !seen.insert(id) {
            return Err(SortError::BadOrder {
                reason: format!("cell {id} is given twice"),
            });
        }
        check_coordinates(&splitter.cell(id), id)?;
    }
    let mut s = Nns {
        sp: splitter,
        view: *view,
        items: Vec::with_capacity(ids.len()),
        set: BTreeSet::new(),
        stack: Vec::new(),
        screen: Screen::default(),
        stamp: Vec::with_capacity(ids.len()),
        generation: 0,
        verified: Vec::with_capacity(ids.len()),
        order: Vec::with_capacity(ids.len()),
        splits: 0,
        split_roots: HashSet::new(),
        comparisons: 0,
        unordered: Vec::new(),
        max_splits: opts.max_splits,
        bins_sorted: false,
    };
    for &id in ids {
        s.add_item(id, false);
    }
    s.build_grids();
    for slot in 0..s.items.len() {
        s.register(slot);
    }
    s.sort_bins();
    s.run()?;
    let mut order = std::mem::take(&mut s.order);
    if opts.direction == Direction::FrontToBack {
        order.reverse();
    }
    Ok(NnsResult {
        order,
        splits: s.splits,
        split_cells: s.split_roots.len(),
        comparisons: s.comparisons,
        unordered_pairs: s.unordered.len(),
        unordered: s.unordered,
    })
}

/// Sorts every cell of `mesh` with [`nns`]. The cells may come from several meshes, overlap
/// in projection or in space, and form non-convex sets with holes; no adjacency is used.
/// [`Order::split`] holds the split mesh when anything was split (its cells numbered as
/// [`Splitter::finish`] says), and is `None` otherwise (the order indexes `mesh`).
///
/// # Errors
/// As [`nns`], and [`SortError::Mesh`] if the split mesh cannot be built.
pub fn nns_mesh(
    mesh: &TetMesh,
    view: &View,
    opts: &NnsOptions,
) -> Result<(Order, NnsResult), SortError> {
    let mut sp = Splitter::new(mesh);
    let ids: Vec<u32> = (0..mesh.num_cells() as u32).collect();
    let res = nns(&mut sp, &ids, view, opts)?;
    let order = if res.splits == 0 {
        Order {
            cells: res.order.clone(),
            direction: opts.direction,
            split: None,
        }
    } else {
        let (split, map) = sp.finish()?;
        Order {
            cells: res.order.iter().map(|&id| map[id as usize]).collect(),
            direction: opts.direction,
            split: Some(split),
        }
    };
    Ok((order, res))
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod timing {
    use super::*;
    use tetvis_mesh::delaunay::{triangulate, Options};
    use tetvis_mesh::random::samples;

    /// Prints timings (run with `--release --ignored --nocapture`); asserts nothing about time.
    #[test]
    #[ignore = "timing run"]
    fn nns_timings() {
        let m = super::tests::sticks();
        let view = View::Perspective {
            eye: [1.0, 0.6, 10.0],
        };
        let t = std::time::Instant::now();
        let (order, res) = nns_mesh(&m, &view, &NnsOptions::default()).expect("nns");
        eprintln!(
            "sticks: {:.6} s, splits {}, comparisons {}, pieces {}",
            t.elapsed().as_secs_f64(),
            res.splits,
            res.comparisons,
            order.cells.len()
        );
        for n in [1_600usize, 16_000] {
            let m = triangulate(&samples::uniform(n, 9), &Options::DEFAULT)
                .expect("triangulate")
                .mesh;
            for view in [
                View::Perspective {
                    eye: [0.5, -2.0, 0.7],
                },
                View::Perspective {
                    eye: [0.4, 0.5, 0.6],
                },
                View::Orthographic {
                    direction: [0.3, 1.0, -0.2],
                },
            ] {
                let t = std::time::Instant::now();
                let (order, res) = nns_mesh(&m, &view, &NnsOptions::default()).expect("nns");
                eprintln!(
                    "{} cells {view:?}: {:.3} s, splits {}, comparisons {}, unordered {}, out {}",
                    m.num_cells(),
                    t.elapsed().as_secs_f64(),
                    res.splits,
                    res.comparisons,
                    res.unordered_pairs,
                    order.cells.len()
                );
            }
        }
    }
}
