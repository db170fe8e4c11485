//! Face adjacency of tetrahedra, from the cell-to-vertex table alone (no coordinates).
//!
//! Neighbour `i` of a cell is the cell across the face opposite its vertex `i`, or `None` at
//! the boundary. Built in expected O(n): a vertex-to-cell incidence table (CSR), then, for
//! each vertex v in parallel, the faces whose smallest vertex is v are gathered from the cells
//! around v, sorted by their other two vertices, and matched in pairs. Every face belongs to
//! exactly one smallest vertex, so every neighbour slot is written exactly once: the result
//! does not depend on the thread count. The cells around a vertex are few (about 23 in a
//! typical mesh), so the sort is tiny and the memory traffic is one pass over the cells per
//! vertex instead of one scan per face.

use std::sync::atomic::{AtomicU32, Ordering};

use rayon::prelude::*;

use crate::ids::{CellId, FaceId};

const NONE: u32 = NO_NEIGHBOR;

/// The entry of [`Adjacency::as_slice`] for a face without a neighbour.
pub const NO_NEIGHBOR: u32 = u32::MAX;
const NON_MANIFOLD: u32 = u32::MAX - 1;

/// The vertex-to-cell incidence table: the cells around each vertex, in increasing order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VertexCells {
    offsets: Vec<u32>,
    cells: Vec<u32>,
}

impl VertexCells {
    /// Builds the table for `num_points` points. Vertex ids must be `< num_points`.
    ///
    /// # Panics
    /// If a vertex id is out of range, or there are 2³² or more incidences.
    #[must_use]
    pub fn build(cells: &[[u32; 4]], num_points: usize) -> Self {
        // The cells are cut into a few contiguous runs, counted and filled in parallel; run k
        // writes after runs 0..k in every vertex's list, so the lists come out in increasing
        // cell order, whatever the thread count. The per-run counters cost 4 bytes per point
        // each, so there are never more runs than the incidence table is large.
        let by_size = (cells.len() * 4 / num_points.max(1)).max(1);
        let runs = rayon::current_num_threads().min(by_size).clamp(1, 8);
        let run_len = cells.len().div_ceil(runs).max(1);
        let mut counts: Vec<Vec<u32>> = cells
            .par_chunks(run_len)
            .map(|run| {
                let mut c = vec![0u32; num_points];
                for cell in run {
                    for &v in cell {
                        c[v as usize] += 1;
                    }
                }
                c
            })
            .collect();
        // Offsets, and each run's first slot for every vertex.
        let mut offsets = vec![0u32; num_points + 1];
        for v in 0..num_points {
            let mut at = offsets[v];
            for c in &mut counts {
                let n = c[v];
                c[v] = at;
                at += n;
            }
            offsets[v + 1] = at;
        }
        let inc: Vec<AtomicU32> = (0..cells.len() * 4).map(|_| AtomicU32::new(0)).collect();
        cells
            .par_chunks(run_len)
            .zip(counts.par_iter_mut())
            .enumerate()
            .for_each(|(k, (run, cursor))| {
                let first = k * run_len;
                for (i, cell) in run.iter().enumerate() {
                    for &v in cell {
                        let slot = &mut cursor[v as usize];
                        inc[*slot as usize].store((first + i) as u32, Ordering::Relaxed);
                        *slot += 1;
                    }
                }
            });
        Self {
            offsets,
            // Same size and alignment: collected in place.
            cells: inc.into_iter().map(AtomicU32::into_inner).collect(),
        }
    }

    /// The cells that have vertex `v`.
    ///
    /// # Panics
    /// If `v` is out of range.
    #[must_use]
    pub fn around(&self, v: u32) -> &[u32] {
        &self.cells[self.offsets[v as usize] as usize..self.offsets[v as usize + 1] as usize]
    }

    /// How many cells have vertex `v`.
    ///
    /// # Panics
    /// If `v` is out of range.
    #[must_use]
    pub fn degree(&self, v: u32) -> u32 {
        self.offsets[v as usize + 1] - self.offsets[v as usize]
    }
}

/// One slot of the per-vertex face table: the key (other two vertices), the first two slots
/// seen with it, and how many were seen.
type TableEntry = (u64, u32, u32, u32);
const EMPTY_KEY: u64 = u64::MAX;

/// Pairs up equal faces among `faces` (all with the same smallest vertex) through a small
/// open-addressing table, and stores the neighbours: two faces with one key are neighbours,
/// three or more are non-manifold.
fn match_faces(faces: &[((u32, u32), u32)], table: &mut Vec<TableEntry>, slots: &[AtomicU32]) {
    let size = (faces.len() * 2).next_power_of_two().max(8);
    table.clear();
    table.resize(size, (EMPTY_KEY, 0, 0, 0));
    let mask = size - 1;
    for &((a, b), slot) in faces {
        let key = (u64::from(a) << 32) | u64::from(b);
        // Fibonacci hashing of the key; linear probing.
        let mut h = (key.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 40) as usize & mask;
        loop {
            let e = &mut table[h];
            if e.0 == EMPTY_KEY {
                *e = (key, slot, 0, 1);
                break;
            }
            if e.0 == key {
                e.3 += 1;
                match e.3 {
                    2 => {
                        e.2 = slot;
                        slots[e.1 as usize].store(slot / 4, Ordering::Relaxed);
                        slots[slot as usize].store(e.1 / 4, Ordering::Relaxed);
                    }
                    3 => {
                        for s in [e.1, e.2, slot] {
                            slots[s as usize].store(NON_MANIFOLD, Ordering::Relaxed);
                        }
                    }
                    _ => slots[slot as usize].store(NON_MANIFOLD, Ordering::Relaxed),
                }
                break;
            }
            h = (h + 1) & mask;
        }
    }
}

/// The face adjacency of a tetrahedral mesh.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Adjacency {
    /// `neighbors[4 * c + i]`: the cell across face `i` of cell `c`, or `NONE`.
    neighbors: Vec<u32>,
    boundary: Vec<FaceId>,
    non_manifold: Vec<FaceId>,
}

impl Adjacency {
    /// Builds the adjacency of `cells` over `num_points` points.
    ///
    /// A face shared by more than two cells has no neighbour on any side and is listed in
    /// [`Adjacency::non_manifold_faces`].
    ///
    /// # Panics
    /// If a vertex id is `>= num_points` (a [`crate::TetMesh`] never has one).
    #[must_use]
    pub fn build(cells: &[[u32; 4]], num_points: usize) -> Self {
        let slots: Vec<AtomicU32> = (0..cells.len() * 4).map(|_| AtomicU32::new(NONE)).collect();
        {
            let vc = VertexCells::build(cells, num_points);
            (0..num_points as u32)
                .into_par_iter()
                .with_min_len(512)
                .for_each_init(
                    || (Vec::new(), Vec::new(), Vec::new()),
                    |(around, faces, table), v| {
                        // Gather the cells around v first: a tight loop of independent loads
                        // that the processor overlaps, since cells around a vertex are usually
                        // far apart in memory.
                        around.clear();
                        around.extend(vc.around(v).iter().map(|&c| (c, cells[c as usize])));
                        // (other two vertices, ascending; slot 4c + i) of the faces whose
                        // smallest vertex is v.
                        faces.clear();
                        for &(c, cell) in around.iter() {
                            for i in 0..4 {
                                let f = [cell[(i + 1) % 4], cell[(i + 2) % 4], cell[(i + 3) % 4]];
                                if cell[i] == v || f.iter().any(|&x| x < v) {
                                    continue;
                                }
                                let (a, b) = match (f[0] == v, f[1] == v) {
                                    (true, _) => (f[1], f[2]),
                                    (_, true) => (f[0], f[2]),
                                    _ => (f[0], f[1]),
                                };
                                faces.push(((a.min(b), a.max(b)), c * 4 + i as u32));
                            }
                        }
                        match_faces(faces, table, &slots);
                    },
                );
        }
        // Same size and alignment: this collects in place, without a second buffer.
        let mut neighbors: Vec<u32> = slots.into_iter().map(AtomicU32::into_inner).collect();
        let mut boundary = Vec::new();
        let mut non_manifold = Vec::new();
        for (k, s) in neighbors.iter_mut().enumerate() {
            let face = FaceId {
                cell: CellId((k / 4) as u32),
                local: (k % 4) as u8,
            };
            match *s {
                NONE => boundary.push(face),
                NON_MANIFOLD => {
                    non_manifold.push(face);
                    *s = NONE;
                }
                _ => {}
            }
        }
        Self {
            neighbors,
            boundary,
            non_manifold,
        }
    }

    /// An adjacency already known (the Delaunay kernel's): `neighbors[4c + i]` is the cell
    /// across face i of c, or `u32::MAX` at the boundary. Non-manifold faces cannot occur.
    pub(crate) fn from_neighbors(neighbors: Vec<u32>) -> Self {
        let boundary = neighbors
            .iter()
            .enumerate()
            .filter(|(_, &n)| n == NONE)
            .map(|(k, _)| FaceId {
                cell: CellId((k / 4) as u32),
                local: (k % 4) as u8,
            })
            .collect();
        Self {
            neighbors,
            boundary,
            non_manifold: Vec::new(),
        }
    }

    /// The cell across the face of `cell` opposite its vertex `i`, or `None` at the boundary.
    ///
    /// # Panics
    /// If `cell` is out of range or `i >= 4`.
    #[inline]
    #[must_use]
    pub fn neighbor(&self, cell: CellId, i: usize) -> Option<CellId> {
        match self.neighbors[4 * cell.index() + i] {
            NONE => None,
            n => Some(CellId(n)),
        }
    }

    /// The four neighbours of `cell`.
    ///
    /// # Panics
    /// If `cell` is out of range.
    #[must_use]
    pub fn neighbors(&self, cell: CellId) -> [Option<CellId>; 4] {
        let k = 4 * cell.index();
        let n = [
            self.neighbors[k],
            self.neighbors[k + 1],
            self.neighbors[k + 2],
            self.neighbors[k + 3],
        ];
        n.map(|v| if v == NONE { None } else { Some(CellId(v)) })
    }

    /// The whole table: entry `4c + i` is the cell across face `i` of cell `c`, or
    /// [`NO_NEIGHBOR`] (boundary and non-manifold faces). For loops that visit every face
    /// and cannot afford the `Option` per lookup.
    #[inline]
    #[must_use]
    pub fn as_slice(&self) -> &[u32] {
        &self.neighbors
    }

    /// The faces with no neighbour (not counting non-manifold faces), in cell order.
    #[must_use]
    pub fn boundary_faces(&self) -> &[FaceId] {
        &self.boundary
    }

    /// Faces shared by more than two cells (each side is listed).
    #[must_use]
    pub fn non_manifold_faces(&self) -> &[FaceId] {
        &self.non_manifold
    }

    /// Heap bytes held.
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.neighbors.capacity() * 4
            + (self.boundary.capacity() + self.non_manifold.capacity()) * 8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_tets_share_one_face() {
        // Tets (0,1,2,3) and (1,2,3,4): the shared face is opposite vertex 0 and vertex 4.
        let cells = [[0, 1, 2, 3], [4, 1, 3, 2]];
        let a = Adjacency::build(&cells, 5);
        assert_eq!(a.neighbor(CellId(0), 0), Some(CellId(1)));
        assert_eq!(a.neighbor(CellId(1), 0), Some(CellId(0)));
        assert_eq!(a.neighbor(CellId(0), 1), None);
        assert_eq!(a.boundary_faces().len(), 6);
        assert!(a.non_manifold_faces().is_empty());
    }

    /// A block of 6·n³ tets (the grid conversion's) whose cells are listed in a scrambled
    /// order.
    fn scrambled_block(n: usize) -> (Vec<[u32; 4]>, usize) {
        let geometry = crate::GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [1.0; 3],
        };
        let (mesh, _) = match crate::Grid::new([n + 1; 3], geometry).and_then(|g| g.to_tet_mesh()) {
            Ok(m) => m,
            Err(e) => panic!("test block: {e}"),
        };
        let cells = mesh.cells();
        let m = cells.len();
        let scrambled = (0..m).map(|i| cells[(i * 7919) % m]).collect();
        (scrambled, mesh.num_points())
    }

    #[test]
    fn the_same_at_any_thread_count() -> Result<(), rayon::ThreadPoolBuildError> {
        let (cells, np) = scrambled_block(7); // 2058 tets: 7919 is prime, so a permutation
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map(|p| {
                    p.install(|| (VertexCells::build(&cells, np), Adjacency::build(&cells, np)))
                })
        };
        let (vc1, a1) = run(1)?;
        for t in [2, 3, 8] {
            let (vc, a) = run(t)?;
            assert_eq!(vc, vc1, "{t} threads");
            assert_eq!(a, a1, "{t} threads");
        }
        // The lists are in increasing cell order, and complete.
        for v in 0..np as u32 {
            let around = vc1.around(v);
            assert!(around.windows(2).all(|w| w[0] < w[1]));
            let want: Vec<u32> = (0..cells.len() as u32)
                .filter(|&c| cells[c as usize].contains(&v))
                .collect();
            assert_eq!(around, want.as_slice());
        }
        // 6 sides × 49 quads × 2 triangles on the boundary, every other face matched.
        assert_eq!(a1.boundary_faces().len(), 6 * 49 * 2);
        assert!(a1.non_manifold_faces().is_empty());
        Ok(())
    }

    #[test]
    fn three_cells_on_one_face_are_non_manifold() {
        let cells = [[0, 1, 2, 3], [4, 1, 3, 2], [5, 1, 2, 3]];
        let a = Adjacency::build(&cells, 6);
        assert_eq!(a.non_manifold_faces().len(), 3);
        assert_eq!(a.neighbor(CellId(0), 0), None);
    }
}
