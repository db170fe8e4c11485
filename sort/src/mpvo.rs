//! Williams' meshed polyhedra visibility ordering (MPVO): the face DAG of a view and its
//! topological sort.
//!
//! Every interior face is shared by two cells; the viewer's side of its plane (exact,
//! [`View::side`]) says which cell is in front. Back to front, the cell behind is drawn
//! first: for cell c and its face i with neighbour n, the viewer strictly outside face i
//! means n is between c and the viewer, so c → n. A viewer on the plane gives no constraint.
//!
//! # Layout (bytes per cell)
//! - `twin` (1): for each face of c, 2 bits: the local index of the same face in the
//!   neighbour, so the neighbour's bit is found without a search. Built once per mesh.
//! - `slots` (4): per face of c, only where c < neighbour (each face once): the viewer's side
//!   and a *safe distance* code (`code`) — how far the eye (or the unit direction) may move
//!   from the reference view before that side can change. A re-sort re-evaluates only the
//!   faces whose safe distance is below the move.
//! - `mask` (1): per cell, bits 0..4 "viewer strictly outside face i" (out-edges), bits 4..8
//!   "strictly inside face i" (in-edges, from the neighbour). Kahn's algorithm runs on a copy
//!   and clears in-bits as predecessors are drawn, so no in-degree array is needed.
//! - the order itself (4), which is also Kahn's queue.
//!
//! The face pass runs in parallel (each task writes only its own cells' slots); the patch and
//! the sort are sequential. Output depends only on the view, never on the thread count or on
//! the views sorted before.

use rayon::prelude::*;
use tetvis_mesh::predicates::{faces_orient3d_bits, faces_orient_direction, gamma, Orientation};
use tetvis_mesh::TetMesh;
use tetvis_mesh::FACE_VERTICES;
use tetvis_mesh::NO_NEIGHBOR;

use crate::{SortError, View};

/// Slot bit: the viewer is strictly outside this face of the lower-numbered cell.
const OUT: u8 = 0x80;
/// Slot bit: the viewer is strictly inside (on the cell's side of) the face plane.
const IN: u8 = 0x40;
/// Slot bits holding the safe-distance code.
const CODE: u8 = 0x3F;
/// Faces per parallel task.
const CHUNK: usize = 2048;

/// The per-mesh part: the face graph in a *spatial* numbering of the cells (along a Hilbert
/// curve through their centroids), so that the topological sort, which sweeps through the
/// mesh, touches memory that is mostly in cache whatever order the file had.
#[derive(Clone, Debug)]
pub struct Faces {
    /// Spatial number → input cell.
    perm: Vec<u32>,
    /// Input cell → spatial number.
    inv: Vec<u32>,
    /// Neighbours in the spatial numbering (`NO_NEIGHBOR` at the boundary), by spatial number.
    nb: Vec<[u32; 4]>,
    /// By spatial number: for each face, 2 bits, the local index of that face in the
    /// neighbour.
    twin: Vec<u8>,
    interior: usize,
}

impl Faces {
    /// Builds the table from the mesh's adjacency (built here if the mesh has none yet).
    ///
    /// # Errors
    /// [`SortError::NonManifold`] when the mesh has non-manifold faces (shared by more than two
    /// cells): MPVO needs every face to separate at most two cells.
    pub fn build(mesh: &TetMesh) -> Result<Self, SortError> {
        let adj = mesh.adjacency();
        if !adj.non_manifold_faces().is_empty() {
            return Err(SortError::NonManifold {
                faces: adj.non_manifold_faces().len(),
            });
        }
        let nb0 = adj.as_slice();
        let n = mesh.num_cells();
        let perm = spatial_order(mesh);
        let mut inv = vec![0u32; n];
        for (k, &c) in perm.iter().enumerate() {
            inv[c as usize] = k as u32;
        }
        let (nb, twin): (Vec<[u32; 4]>, Vec<u8>) = perm
            .par_iter()
            .with_min_len(4096)
            .map(|&c| {
                let c = c as usize;
                let mut row = [NO_NEIGHBOR; 4];
                let mut t = 0u8;
                for i in 0..4 {
                    let x = nb0[4 * c + i];
                    if x == NO_NEIGHBOR {
                        continue;
                    }
                    row[i] = inv[x as usize];
                    let back = &nb0[4 * x as usize..4 * x as usize + 4];
                    let j = back.iter().position(|&y| y as usize == c).unwrap_or(0);
                    t |= (j as u8) << (2 * i);
                }
                (row, t)
            })
            .unzip();
        let interior = (nb0.len() - adj.boundary_faces().len()) / 2;
        Ok(Self {
            perm,
            inv,
            nb,
            twin,
            interior,
        })
    }

    /// Interior (shared) faces: the number of constraints of a generic view.
    #[must_use]
    pub fn interior(&self) -> usize {
        self.interior
    }

    /// Heap bytes held.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.perm.capacity() * 4
            + self.inv.capacity() * 4
            + self.nb.capacity() * 16
            + self.twin.capacity()
    }

    /// The spatial number of input cell `c`.
    #[inline]
    #[must_use]
    pub fn spatial(&self, c: u32) -> u32 {
        self.inv[c as usize]
    }

    /// The neighbours of spatial cell `k`, in the spatial numbering.
    #[inline]
    #[must_use]
    pub fn neighbors(&self, k: u32) -> [u32; 4] {
        self.nb[k as usize]
    }

    /// The input cell of spatial number `k`.
    #[inline]
    #[must_use]
    pub fn input(&self, k: u32) -> u32 {
        self.perm[k as usize]
    }
}

/// The cells sorted along a Hilbert curve through their centroids (ties by index).
fn spatial_order(mesh: &TetMesh) -> Vec<u32> {
    let pts = mesh.points();
    let Some(b) = mesh.bounds() else {
        return Vec::new();
    };
    let scale: [f64; 3] = std::array::from_fn(|k| {
        let w = b.max[k] - b.min[k];
        if w > 0.0 && w.is_finite() {
            f64::from((1u32 << tetvis_mesh::spatial::HILBERT_BITS) - 1) / w
        } else {
            0.0
        }
    });
    let mut keyed: Vec<(u64, u32)> = mesh
        .cells()
        .par_iter()
        .enumerate()
        .map(|(c, cell)| {
            let q: [u32; 3] = std::array::from_fn(|k| {
                let m = cell.iter().map(|&v| pts[v as usize][k]).sum::<f64>() * 0.25;
                ((m - b.min[k]) * scale[k]).clamp(
                    0.0,
                    f64::from((1u32 << tetvis_mesh::spatial::HILBERT_BITS) - 1),
                ) as u32
            });
            (tetvis_mesh::spatial::hilbert_key(q), c as u32)
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, c)| c).collect()
}

/// The sides of every face for the current view, kept between views.
#[derive(Clone, Debug, Default)]
pub struct Sides {
    slots: Vec<u8>,
    mask: Vec<u8>,
    reference: Option<View>,
    /// The binary exponent of code 1 (codes count octaves above it).
    base: i32,
    /// Faces evaluated by the last update.
    pub evaluated: usize,
    /// Faces evaluated since the reference view (a full pass resets it).
    pub since_reference: usize,
    /// Face slots whose side changed in the last incremental update.
    pub changed: usize,
    /// The slots `4c + i` (input numbering) that became "viewer outside" in the last
    /// incremental update: each is a new edge c → neighbour (one per face that changed).
    pub new_out: Vec<u32>,
    /// Whether the last update was a full pass.
    pub full: bool,
}

/// The safe-distance code of a distance d ≥ 0 relative to `base`: the largest k in 0..=63
/// with 2^(base + k − 1) ≤ d (0 when d < 2^base). Decoding k gives a value ≤ d: codes
/// round down, so they never overstate a margin.
#[inline]
fn code(d: f64, base: i32) -> u8 {
    if d.is_nan() || d <= 0.0 {
        return 0;
    }
    // The binary exponent of d: d ≥ 2^e exactly for a normal d (subnormals give −1023,
    // below every base in use).
    let e = ((d.to_bits() >> 52) & 0x7FF) as i32 - 1023;
    (e - base + 1).clamp(0, 63) as u8
}

#[cfg(test)]
/// The smallest distance code k guarantees: 2^(base + k − 1), or 0 for k = 0.
#[inline]
fn decode(k: u8, base: i32) -> f64 {
    if k == 0 {
        0.0
    } else {
        2f64.powi(base + i32::from(k) - 1)
    }
}

/// √3 rounded up: the Euclidean norm of a vector whose components are each at most 1.
const SQRT3_UP: f64 = 1.7321;

/// The error factor of the face determinants for an eye (see [`cell_sides`]).
const EYE_DET: f64 = 6.0 * gamma(8) * (1.0 + gamma(16));
/// The error factor of the face normals for an eye.
const EYE_NORMAL: f64 = 8.0 * SQRT3_UP * gamma(6) * (1.0 + gamma(16));
/// The error factor of the face determinants for a direction.
const DIRECTION_DET: f64 = 24.0 * gamma(8) * (1.0 + gamma(16));
/// The error factor of the face normals for a direction.
const DIRECTION_NORMAL: f64 = 8.0 * SQRT3_UP * gamma(4) * (1.0 + gamma(16));

/// The viewer's side of the four faces of cell `t` (exact), and for each the square of a
/// distance the viewer may move without changing it: to the face plane for an eye, to the plane's great
/// circle (a chord of the unit sphere) for a unit direction. The distances come from the
/// float estimates with their error bounds subtracted; 0 where that leaves nothing.
///
/// The bounds (γₖ as in [`gamma`], u = 2⁻⁵³; each factor carries 1 + γ₁₆ for the
/// roundings of the bound's own evaluation, of the maxima, and of γ itself):
/// - *Eye e.* The determinant is the filter's −pa·(pb × pc) with pₖ = vₖ − e rounded once,
///   6 monomials of three differences each ≤ m (m: the largest |pₖ| component), 8 roundings
///   on each path (the orient3d count of `predicates::filter`): error ≤ 6·γ₈·m³.
///   The normal (pb − pa) × (pc − pa): each component two products of differences of
///   differences (≤ 2m each, two roundings each), the product and the subtraction: k = 6,
///   Σ|monomials| ≤ 8m² per component, so the error vector's norm is ≤ √3·8·γ₆·m².
/// - *Direction v.* The determinant, when the filter certifies it, is det[b − a, c − a, v]
///   within the filter's 6·γ₈·mₓm_ym_z, with b − a and c − a ≤ 2m (m: the largest
///   |vₖ − v₀| component) and |vₖ| ≤ |v|: error ≤ 24·γ₈·m²·|v|. (When the filter cannot tell,
///   the estimate is 0 and so is the margin.) The normal (b − a) × (c − a) from the
///   coordinates: differences (one rounding each), product, subtraction: k = 4,
///   Σ|monomials| ≤ 8m² per component: ≤ √3·8·γ₄·m².
///
/// (Before these were written with γₖ the factors were a flat 10⁻¹⁴: more than needed for
/// an eye, less than 24·γ₈ ≈ 2.1·10⁻¹⁴ for a direction.)
#[inline(always)]
fn cell_sides(view: &View, t: &[[f64; 3]; 4]) -> (u8, u8, [f64; 4]) {
    match view {
        View::Perspective { eye } => {
            // m: the largest |coordinate difference| to the eye (bounds in the docs above).
            let (pos, neg, est, m) = faces_orient3d_bits(t, *eye);
            let (sd, sn) = (EYE_DET * m * m * m, EYE_NORMAL * m * m);
            (pos, neg, est.map(|[det, nn]| margin_sq(det, sd, nn, sn)))
        }
        View::Orthographic { direction: v } => {
            // The viewer is on the side the direction points away from.
            let (s, est) = faces_orient_direction(t, *v);
            let mut pos = 0u8;
            let mut neg = 0u8;
            for (i, o) in s.iter().enumerate() {
                pos |= u8::from(*o == Orientation::Negative) << i;
                neg |= u8::from(*o == Orientation::Positive) << i;
            }
            let vn = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let m = t
                .iter()
                .flat_map(|p| (0..3).map(move |k| (p[k] - t[0][k]).abs()))
                .fold(0.0, f64::max);
            let sd = DIRECTION_DET * m * m * vn;
            let sn = DIRECTION_NORMAL * m * m;
            (
                pos,
                neg,
                est.map(|[det, nn]| margin_sq(det, sd, nn, sn) / (vn * vn)),
            )
        }
    }
}

/// A lower bound of the squared distance (|det| − sd)² / (√nn + sn)², without a square
/// root: (√nn + sn)² ≤ nn·(1 + 10⁻⁶) + sn²·(1 + 10⁶). 0 when |det| ≤ sd.
#[inline(always)]
fn margin_sq(det: f64, sd: f64, nn: f64, sn: f64) -> f64 {
    let a = (det.abs() - sd).max(0.0);
    a * a / (nn * (1.0 + 1e-6) + sn * sn * (1.0 + 1e6)) * (1.0 - 1e-9)
}

/// [`code`] of d from d² (d ≥ 2^⌊e/2⌋ when d² ≥ 2^e).
#[inline]
fn code_sq(d2: f64, base: i32) -> u8 {
    if d2.is_nan() || d2 <= 0.0 {
        return 0;
    }
    let e = ((d2.to_bits() >> 52) & 0x7FF) as i32 - 1023;
    (e.div_euclid(2) - base + 1).clamp(0, 63) as u8
}

/// A distance measure of the move from the reference view to `view`, rounded up, or `None`
/// when the two views are of different kinds (a full pass is needed).
fn move_distance(reference: &View, view: &View) -> Option<f64> {
    let d = match (reference, view) {
        (View::Perspective { eye: a }, View::Perspective { eye: b }) => {
            let d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        }
        (View::Orthographic { direction: a }, View::Orthographic { direction: b }) => {
            let na = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            let nb = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
            let d: [f64; 3] = std::array::from_fn(|k| b[k] / nb - a[k] / na);
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        }
        _ => return None,
    };
    Some(d * (1.0 + 1e-9) + 1e-300)
}

impl Sides {
    /// The per-cell masks of the current view (bits 0..4 out, 4..8 in).
    #[must_use]
    pub fn mask(&self) -> &[u8] {
        &self.mask
    }

    /// The view the masks are for.
    #[must_use]
    pub fn reference(&self) -> Option<&View> {
        self.reference.as_ref()
    }

    /// Heap bytes held.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.slots.capacity() + self.mask.capacity()
    }

    /// Forgets the view: the next update is a full pass.
    pub fn clear(&mut self) {
        self.reference = None;
    }

    /// Brings the sides up to date for `view`: a full pass the first time, after a change of
    /// view kind, or when the faces re-evaluated since the reference view exceed a quarter
    /// of all; otherwise only the faces whose safe distance the move may exceed.
    pub fn update(&mut self, mesh: &TetMesh, view: &View) {
        let n = mesh.num_cells();
        let delta = self.reference.as_ref().and_then(|r| move_distance(r, view));
        match delta {
            Some(delta) if self.mask.len() == n && self.since_reference <= n => {
                let k = code(delta, self.base);
                self.reevaluate(mesh, view, k);
                self.full = false;
            }
            _ => self.full_pass(mesh, view),
        }
    }

    fn full_pass(&mut self, mesh: &TetMesh, view: &View) {
        let n = mesh.num_cells();
        self.new_out.clear();
        let pts = mesh.points();
        let cells = mesh.cells();
        let nb = mesh.adjacency().as_slice();
        // Code 1 is a distance of 2^-56 of the mesh's size; 63 octaves reach 128 times it.
        let size = mesh.bounds().map_or(1.0, |b| {
            (0..3).map(|k| b.max[k] - b.min[k]).fold(0.0, f64::max)
        });
        let size = if size.is_finite() && size > 0.0 {
            size
        } else {
            1.0
        };
        let base = ((size.to_bits() >> 52) & 0x7FF) as i32 - 1023 - 56;
        self.base = base;
        self.slots.resize(4 * n, 0);
        self.mask.resize(n, 0);
        self.slots
            .par_chunks_mut(4 * CHUNK)
            .zip(self.mask.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(k, (slots, mask))| {
                let c0 = k * CHUNK;
                for ((s, m), row) in mask
                    .iter_mut()
                    .enumerate()
                    .zip(nb[4 * c0..].chunks_exact(4))
                {
                    let t = cells[c0 + s].map(|v| pts[v as usize]);
                    let (pos, neg, dist) = cell_sides(view, &t);
                    // Branch-free: the sides are data, and random to a branch predictor.
                    let mut has = 0u8;
                    for (i, &x) in row.iter().enumerate() {
                        has |= u8::from(x != NO_NEIGHBOR) << i;
                    }
                    let (out_bits, in_bits) = (pos & has, neg & has);
                    let out = &mut slots[4 * s..4 * s + 4];
                    for (i, o) in out.iter_mut().enumerate() {
                        let h = (has >> i) & 1;
                        *o = ((out_bits >> i) & 1) << 7
                            | ((in_bits >> i) & 1) << 6
                            | (code_sq(dist[i], base) * h);
                    }
                    *m = out_bits | (in_bits << 4);
                }
            });
        self.reference = Some(*view);
        self.evaluated = 2 * faces_interior(nb);
        self.since_reference = 0;
        self.full = true;
    }

    /// Re-evaluates the face slots whose code is at most `k` (both copies of a face are
    /// evaluated, by the same exact predicate, so they agree). They get code 0: their margin
    /// was measured from another view.
    fn reevaluate(&mut self, mesh: &TetMesh, view: &View, k: u8) {
        let pts = mesh.points();
        let cells = mesh.cells();
        let nb = mesh.adjacency().as_slice();
        // Codes are below 64, so a slot needs a look when (code + (63 − k)) reaches 64: one
        // add and mask over the cell's four slots at once finds the rare cells that need one.
        let bump = u32::from_ne_bytes([63 - k; 4]);
        let (evaluated, changed, list): (usize, usize, Vec<u32>) = self
            .slots
            .par_chunks_mut(4 * CHUNK)
            .zip(self.mask.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(t, (slots, mask))| {
                let (mut evaluated, mut changed) = (0usize, 0usize);
                let mut list = Vec::new();
                for ((s, m), four) in mask.iter_mut().enumerate().zip(slots.chunks_exact_mut(4)) {
                    let word = u32::from_ne_bytes([four[0], four[1], four[2], four[3]]);
                    let codes = word & u32::from_ne_bytes([CODE; 4]);
                    // A byte's bit 6 after the add: its code exceeds k (no look needed).
                    if (codes + bump) & 0x4040_4040 == 0x4040_4040 {
                        continue;
                    }
                    let c = t * CHUNK + s;
                    for (i, slot) in four.iter_mut().enumerate() {
                        if *slot & CODE > k || nb[4 * c + i] == NO_NEIGHBOR {
                            continue;
                        }
                        evaluated += 1;
                        let cell = cells[c];
                        let [a, b, d] = FACE_VERTICES[i].map(|l| pts[cell[l] as usize]);
                        let new = encode(view.side(a, b, d), 0);
                        if new & (OUT | IN) != *slot & (OUT | IN) {
                            changed += 1;
                            if new & OUT != 0 {
                                list.push((4 * c + i) as u32);
                            }
                        }
                        *slot = new;
                        *m = (*m & !(0x11 << i)) | mask_bits(*slot, i);
                    }
                }
                (evaluated, changed, list)
            })
            .reduce(
                || (0, 0, Vec::new()),
                |mut a, b| {
                    a.2.extend(b.2);
                    (a.0 + b.0, a.1 + b.1, a.2)
                },
            );
        self.evaluated = evaluated;
        self.changed = changed;
        self.new_out = list;
        self.since_reference += evaluated;
    }
}

/// Twice the number of interior faces (each is seen from both cells).
fn faces_interior(nb: &[u32]) -> usize {
    nb.iter().filter(|&&x| x != NO_NEIGHBOR).count() / 2
}

/// The mask bits of slot `slot` of face i.
#[inline(always)]
fn mask_bits(slot: u8, i: usize) -> u8 {
    if slot & OUT != 0 {
        1 << i
    } else if slot & IN != 0 {
        16 << i
    } else {
        0
    }
}

#[inline(always)]
fn encode(side: Orientation, code: u8) -> u8 {
    match side {
        Orientation::Positive => OUT | code,
        Orientation::Negative => IN | code,
        Orientation::Zero => 0,
    }
}

/// Extra constraints beyond the shared faces (boundary constraints of non-convex meshes):
/// edges `from → to` (from drawn first, back to front), sorted and deduplicated.
#[derive(Clone, Debug, Default)]
pub struct Extra {
    /// The cells with extra edges in or out, ascending.
    cells: Vec<u32>,
    /// CSR offsets into `to`, one per entry of `cells`, plus one.
    offsets: Vec<u32>,
    /// Targets, as indices into `cells`.
    to: Vec<u32>,
    /// Extra in-degree per entry of `cells`.
    indegree: Vec<u32>,
    /// A bit per mesh cell: whether it is in `cells`.
    member: Vec<u64>,
    /// Reverse CSR: offsets into `from`, one per entry of `cells`, plus one.
    rev_offsets: Vec<u32>,
    /// Sources, as indices into `cells`.
    from: Vec<u32>,
}

impl Extra {
    /// Builds the structure from edges (from, to) over `n` cells.
    #[must_use]
    pub fn new(n: usize, mut edges: Vec<(u32, u32)>) -> Self {
        edges.sort_unstable();
        edges.dedup();
        let mut cells: Vec<u32> = edges.iter().flat_map(|&(a, b)| [a, b]).collect();
        cells.sort_unstable();
        cells.dedup();
        let index = |c: u32| cells.partition_point(|&x| x < c) as u32;
        let mut offsets = vec![0u32; cells.len() + 1];
        let mut indegree = vec![0u32; cells.len()];
        let mut to = Vec::with_capacity(edges.len());
        for &(a, b) in &edges {
            offsets[index(a) as usize + 1] += 1;
            let t = index(b);
            indegree[t as usize] += 1;
            to.push(t);
        }
        for k in 0..cells.len() {
            offsets[k + 1] += offsets[k];
        }
        let mut member = vec![0u64; n.div_ceil(64)];
        for &c in &cells {
            member[c as usize / 64] |= 1 << (c % 64);
        }
        let mut rev_offsets = vec![0u32; cells.len() + 1];
        for &t in &to {
            rev_offsets[t as usize + 1] += 1;
        }
        for k in 0..cells.len() {
            rev_offsets[k + 1] += rev_offsets[k];
        }
        let mut fill = rev_offsets.clone();
        let mut from = vec![0u32; to.len()];
        for k in 0..cells.len() {
            for &t in &to[offsets[k] as usize..offsets[k + 1] as usize] {
                let t = t as usize;
                from[fill[t] as usize] = k as u32;
                fill[t] += 1;
            }
        }
        Self {
            cells,
            offsets,
            to,
            indegree,
            member,
            rev_offsets,
            from,
        }
    }

    /// The number of edges.
    #[must_use]
    pub fn len(&self) -> usize {
        self.to.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.to.is_empty()
    }

    #[inline]
    fn slot(&self, c: u32) -> Option<usize> {
        if self.member.get(c as usize / 64)? & (1 << (c % 64)) == 0 {
            return None;
        }
        Some(self.cells.partition_point(|&x| x < c))
    }

    /// The extra successors of cell `c`.
    pub fn successors(&self, c: u32) -> impl Iterator<Item = u32> + '_ {
        let r = self.slot(c).map_or(0..0, |k| {
            self.offsets[k] as usize..self.offsets[k + 1] as usize
        });
        self.to[r].iter().map(move |&t| self.cells[t as usize])
    }

    /// The extra predecessors of cell `c`.
    pub fn predecessors(&self, c: u32) -> impl Iterator<Item = u32> + '_ {
        let r = self.slot(c).map_or(0..0, |k| {
            self.rev_offsets[k] as usize..self.rev_offsets[k + 1] as usize
        });
        self.from[r].iter().map(move |&f| self.cells[f as usize])
    }

    /// Every edge (from, to).
    pub fn edges(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        (0..self.cells.len()).flat_map(move |k| {
            (self.offsets[k] as usize..self.offsets[k + 1] as usize)
                .map(move |e| (self.cells[k], self.cells[self.to[e] as usize]))
        })
    }

    /// Heap bytes held.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        (self.cells.capacity()
            + self.rev_offsets.capacity()
            + self.from.capacity()
            + self.offsets.capacity()
            + self.to.capacity()
            + self.indegree.capacity())
            * 4
            + self.member.capacity() * 8
    }
}

/// Kahn's algorithm over the face DAG plus the extra edges (given in the spatial numbering).
/// Appends the cells it can order to `order` (cleared first), back to front, as spatial
/// numbers. Cells left out lie on or behind a cycle.
///
pub fn kahn(faces: &Faces, mask: &[u8], extra: &Extra, order: &mut Vec<u32>) {
    /// Bit of a cell's word: it still waits for extra (boundary) predecessors.
    const WAITS: u16 = 0x100;
    /// The bits that keep a cell from being ready.
    const BLOCKED: u16 = 0x1F0;
    let n = faces.perm.len();
    // One word per spatial cell, plus a sentinel that absorbs the branch-free writes of
    // missing out-edges.
    let mut m: Vec<u16> = Vec::with_capacity(n + 1);
    m.par_extend(faces.perm.par_iter().map(|&c| u16::from(mask[c as usize])));
    m.push(0);
    let mut ext_in = extra.indegree.clone();
    for (k, &c) in extra.cells.iter().enumerate() {
        if ext_in[k] > 0 {
            m[c as usize] |= WAITS;
        }
    }
    // The order is its own queue (first in, first out): cells are drawn in the order they
    // become ready, a sweep front by front. That keeps neighbours across a face close in the
    // order, which is what makes repairing it after a small camera move cheap
    // ([`crate::coherent`]).
    order.clear();
    order.resize(n + 1, 0);
    let mut done = 0usize;
    for c in 0..n as u32 {
        order[done] = c;
        done += usize::from(m[c as usize] & BLOCKED == 0);
    }
    let sentinel = n as u32;
    let has_extra = !extra.is_empty();
    let mut head = 0usize;
    // Branch-free inner step: which faces are out-edges, and whether a neighbour became
    // ready, are data a branch predictor cannot learn.
    while head < done {
        let c = order[head];
        head += 1;
        let cu = c as usize;
        // Only in-bits are ever cleared: the low nibble is still the cell's out-edges.
        let out = m[cu] & 0x0F;
        let row = faces.nb[cu];
        let twin = faces.twin[cu];
        for (i, &r) in row.iter().enumerate() {
            let bit = (out >> i) & 1;
            let t = if bit != 0 { r } else { sentinel };
            let j = (twin >> (2 * i)) & 3;
            let tm = &mut m[t as usize];
            *tm &= !(bit << (4 + j));
            order[done] = t;
            done += usize::from(bit != 0 && *tm & BLOCKED == 0);
        }
        if has_extra {
            if let Some(k) = extra.slot(c) {
                for e in extra.offsets[k] as usize..extra.offsets[k + 1] as usize {
                    let t = extra.to[e] as usize;
                    ext_in[t] -= 1;
                    let tc = extra.cells[t] as usize;
                    if ext_in[t] == 0 {
                        m[tc] &= !WAITS;
                        if m[tc] & BLOCKED == 0 {
                            order[done] = tc as u32;
                            done += 1;
                        }
                    }
                }
            }
        }
    }
    order.truncate(done);
}

/// The successors of spatial cell `c` in the current graph (face out-edges and extra edges).
pub fn successors<'a>(
    faces: &'a Faces,
    mask: &'a [u8],
    extra: &'a Extra,
    c: u32,
) -> impl Iterator<Item = u32> + 'a {
    let out = mask[faces.perm[c as usize] as usize] & 0x0F;
    let row = faces.nb[c as usize];
    (0..4)
        .filter(move |i| out & (1 << i) != 0)
        .map(move |i| row[i])
        .chain(extra.successors(c))
}

/// The predecessors of spatial cell `c` in the current graph (face in-edges and extra edges).
pub fn predecessors<'a>(
    faces: &'a Faces,
    mask: &'a [u8],
    extra: &'a Extra,
    c: u32,
) -> impl Iterator<Item = u32> + 'a {
    let bits = mask[faces.perm[c as usize] as usize] >> 4;
    let row = faces.nb[c as usize];
    (0..4)
        .filter(move |i| bits & (1 << i) != 0)
        .map(move |i| row[i])
        .chain(extra.predecessors(c))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn squared_codes_round_down() {
        for &d in &[1e-30, 3e-7, 0.5, 1.0, 1.5, 2.0, 1023.9, 1e12] {
            for base in [-60, -20, 0] {
                let k = code_sq(d * d, base);
                assert!(decode(k, base) <= d, "{d} {base} {k}");
                assert!(k + 1 >= code(d, base), "{d} {base} {k}");
            }
        }
    }

    #[test]
    fn codes_round_down() {
        for &d in &[1e-30, 3e-7, 0.5, 1.0, 1.5, 2.0, 1023.9, 1e12] {
            for base in [-60, -20, 0] {
                let k = code(d, base);
                assert!(decode(k, base) <= d, "{d} {base} {k}");
                if k < 63 {
                    assert!(decode(k + 1, base) > d, "{d} {base} {k}");
                }
            }
        }
        assert_eq!(code(0.0, -10), 0);
        assert_eq!(code(f64::NAN, -10), 0);
    }
}
