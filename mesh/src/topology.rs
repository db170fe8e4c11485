//! Face adjacency of tetrahedra, from the cell-to-vertex table alone (no coordinates).
//!
//! Neighbour `i` of a cell is the cell across the face opposite its vertex `i`, or `None` at
//! the boundary. Built in expected O(n): a vertex-to-cell incidence table (CSR), then, for
//! each face, a scan of the cells around its least-shared vertex. Each cell fills in its own
//! four neighbours, so the build runs in parallel with no shared writes and gives the same
//! result at any thread count.

use rayon::prelude::*;

use crate::ids::{CellId, FaceId};

const NONE: u32 = u32::MAX;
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
        let mut offsets = vec![0u32; num_points + 1];
        for c in cells {
            for &v in c {
                offsets[v as usize + 1] += 1;
            }
        }
        for i in 0..num_points {
            offsets[i + 1] += offsets[i];
        }
        let mut fill: Vec<u32> = offsets[..num_points].to_vec();
        let mut inc = vec![0u32; cells.len() * 4];
        for (ci, c) in cells.iter().enumerate() {
            for &v in c {
                let slot = &mut fill[v as usize];
                inc[*slot as usize] = ci as u32;
                *slot += 1;
            }
        }
        Self {
            offsets,
            cells: inc,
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

/// The face adjacency of a tetrahedral mesh.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Adjacency {
    neighbors: Vec<[u32; 4]>,
    boundary: Vec<FaceId>,
    non_manifold: Vec<FaceId>,
}

#[inline]
fn has(c: &[u32; 4], v: u32) -> bool {
    (c[0] == v) | (c[1] == v) | (c[2] == v) | (c[3] == v)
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
        let vc = VertexCells::build(cells, num_points);
        let mut neighbors = vec![[NONE; 4]; cells.len()];
        neighbors
            .par_iter_mut()
            .with_min_len(4096)
            .enumerate()
            .for_each(|(ci, out)| {
                let c = cells[ci];
                for (i, slot) in out.iter_mut().enumerate() {
                    let f = [c[(i + 1) % 4], c[(i + 2) % 4], c[(i + 3) % 4]];
                    // Scan around the least-shared vertex of the face.
                    let (mut a, mut b, mut e) = (f[0], f[1], f[2]);
                    if vc.degree(b) < vc.degree(a) {
                        std::mem::swap(&mut a, &mut b);
                    }
                    if vc.degree(e) < vc.degree(a) {
                        std::mem::swap(&mut a, &mut e);
                    }
                    let mut found = NONE;
                    for &d in vc.around(a) {
                        if d as usize == ci {
                            continue;
                        }
                        let dc = &cells[d as usize];
                        if has(dc, b) && has(dc, e) {
                            found = if found == NONE { d } else { NON_MANIFOLD };
                        }
                    }
                    *slot = found;
                }
            });
        let mut boundary = Vec::new();
        let mut non_manifold = Vec::new();
        for (ci, n) in neighbors.iter_mut().enumerate() {
            for (i, s) in n.iter_mut().enumerate() {
                let face = FaceId {
                    cell: CellId(ci as u32),
                    local: i as u8,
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
        }
        Self {
            neighbors,
            boundary,
            non_manifold,
        }
    }

    /// The cell across the face of `cell` opposite its vertex `i`, or `None` at the boundary.
    ///
    /// # Panics
    /// If `cell` is out of range or `i >= 4`.
    #[inline]
    #[must_use]
    pub fn neighbor(&self, cell: CellId, i: usize) -> Option<CellId> {
        match self.neighbors[cell.index()][i] {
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
        let n = self.neighbors[cell.index()];
        n.map(|v| if v == NONE { None } else { Some(CellId(v)) })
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
        self.neighbors.capacity() * 16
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

    #[test]
    fn three_cells_on_one_face_are_non_manifold() {
        let cells = [[0, 1, 2, 3], [4, 1, 3, 2], [5, 1, 2, 3]];
        let a = Adjacency::build(&cells, 6);
        assert_eq!(a.non_manifold_faces().len(), 3);
        assert_eq!(a.neighbor(CellId(0), 0), None);
    }
}
