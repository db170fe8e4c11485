//! [`TetMesh`]: points (f64), positively oriented tetrahedra, their face adjacency and fields.

mod reorder;

pub use reorder::Renumbering;

use std::sync::OnceLock;

use rayon::prelude::*;

use crate::cells::{MixedMesh, TetConversion};
use crate::error::MeshError;
use crate::field::FieldSet;
use crate::ids::{CellId, VertexId};
use crate::predicates::{orient3d, Orientation};
use crate::topology::Adjacency;

/// An axis-aligned box.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Bounds {
    /// The smallest x, y, z.
    pub min: [f64; 3],
    /// The largest x, y, z.
    pub max: [f64; 3],
}

impl Bounds {
    /// The box of `points`, ignoring non-finite coordinates; `None` when there is no finite
    /// point.
    #[must_use]
    pub fn of(points: &[[f64; 3]]) -> Option<Self> {
        let mut min = [f64::INFINITY; 3];
        let mut max = [f64::NEG_INFINITY; 3];
        for p in points.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            for a in 0..3 {
                min[a] = min[a].min(p[a]);
                max[a] = max[a].max(p[a]);
            }
        }
        (min[0] <= max[0]).then_some(Self { min, max })
    }

    /// The length of the box's diagonal.
    #[must_use]
    pub fn diagonal(&self) -> f64 {
        (0..3)
            .map(|k| (self.max[k] - self.min[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// Whether `p` lies in the box (boundary included).
    #[must_use]
    pub fn contains(&self, p: [f64; 3]) -> bool {
        (0..3).all(|a| p[a] >= self.min[a] && p[a] <= self.max[a])
    }

    /// `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    #[must_use]
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.min[0],
            self.min[1],
            self.min[2],
            self.max[0],
            self.max[1],
            self.max[2],
        ]
    }
}

/// The signed volume of the tetrahedron (a, b, c, d): det[b−a, c−a, d−a] / 6, in floating
/// point (a measurement, never a decision: use [`crate::predicates::orient3d`] for signs).
#[must_use]
pub fn tet_volume([a, b, c, d]: [[f64; 3]; 4]) -> f64 {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
    (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
        + u[2] * (v[0] * w[1] - v[1] * w[0]))
        / 6.0
}

/// A tetrahedral mesh.
///
/// Every cell is stored positively oriented: det[b−a, c−a, d−a] > 0 for cell (a, b, c, d),
/// decided exactly. Constructors re-orient inverted cells by swapping their first two
/// vertices, and keep zero-volume cells but list them ([`TetMesh::degenerate_cells`]).
/// Neighbour `i` of a cell is across the face opposite its vertex `i`; the adjacency is built
/// on first use ([`TetMesh::adjacency`]).
#[derive(Debug)]
pub struct TetMesh {
    points: Vec<[f64; 3]>,
    /// Four point ids per cell, flat (so a file's connectivity becomes the cells without a
    /// copy); [`TetMesh::cells`] views it as `[u32; 4]`s.
    cells: Vec<u32>,
    point_data: FieldSet,
    cell_data: FieldSet,
    parent: Option<Vec<u32>>,
    reoriented: usize,
    degenerate: Vec<CellId>,
    adjacency: OnceLock<Adjacency>,
    bounds: OnceLock<Option<Bounds>>,
}

impl Clone for TetMesh {
    fn clone(&self) -> Self {
        let adjacency = OnceLock::new();
        if let Some(a) = self.adjacency.get() {
            let _ = adjacency.set(a.clone());
        }
        Self {
            points: self.points.clone(),
            cells: self.cells.clone(),
            point_data: self.point_data.clone(),
            cell_data: self.cell_data.clone(),
            parent: self.parent.clone(),
            reoriented: self.reoriented,
            degenerate: self.degenerate.clone(),
            adjacency,
            bounds: self.bounds.clone(),
        }
    }
}

impl TetMesh {
    /// Makes a mesh from points and cells, re-orienting inverted cells.
    ///
    /// # Errors
    /// [`MeshError::PointOutOfRange`] when a cell names a missing point, and
    /// [`MeshError::TooLarge`] past 2³² − 2 points or cells.
    pub fn new(points: Vec<[f64; 3]>, cells: Vec<[u32; 4]>) -> Result<Self, MeshError> {
        Self::from_flat(points, cells.into_flattened(), false)
    }

    /// [`TetMesh::new`] on cells given as four point ids each, one after the other.
    /// `cells.len()` must be a multiple of 4 (the callers guarantee it); `ids_checked` says
    /// that every id is already known to be in range ([`MixedMesh::check`] ran).
    fn from_flat(
        points: Vec<[f64; 3]>,
        mut flat: Vec<u32>,
        ids_checked: bool,
    ) -> Result<Self, MeshError> {
        let (cells, _) = flat.as_chunks_mut::<4>();
        for (what, n) in [("points", points.len()), ("cells", cells.len())] {
            if n as u64 >= u64::from(u32::MAX - 1) {
                return Err(MeshError::TooLarge {
                    what,
                    count: n as u64,
                    max: u64::from(u32::MAX - 2),
                });
            }
        }
        let np = points.len();
        let bad = if ids_checked {
            None
        } else {
            cells
                .iter()
                .enumerate()
                .find_map(|(ci, c)| c.iter().find(|&&v| v as usize >= np).map(|&p| (ci, p)))
        };
        if let Some((ci, p)) = bad {
            return Err(MeshError::PointOutOfRange {
                cell: ci,
                point: u64::from(p),
                num_points: np,
            });
        }
        let signs: Vec<Orientation> = cells
            .par_iter_mut()
            .with_min_len(4096)
            .map(|c| {
                let [a, b, cc, d] = c.map(|v| points[v as usize]);
                let o = orient3d(a, b, cc, d);
                if o == Orientation::Negative {
                    c.swap(0, 1);
                }
                o
            })
            .collect();
        let reoriented = signs
            .iter()
            .filter(|&&o| o == Orientation::Negative)
            .count();
        let degenerate = signs
            .iter()
            .enumerate()
            .filter(|(_, &o)| o == Orientation::Zero)
            .map(|(i, _)| CellId(i as u32))
            .collect();
        Ok(Self {
            points,
            cells: flat,
            point_data: FieldSet::new(),
            cell_data: FieldSet::new(),
            parent: None,
            reoriented,
            degenerate,
            adjacency: OnceLock::new(),
            bounds: OnceLock::new(),
        })
    }

    /// A mesh whose cells are known to be positively oriented and whose adjacency is known
    /// (the Delaunay kernel's output): nothing is recomputed. `cells` holds four point ids
    /// per cell, `neighbors` four neighbours per cell (`u32::MAX` at the boundary).
    pub(crate) fn from_trusted_parts(
        points: Vec<[f64; 3]>,
        cells: Vec<u32>,
        neighbors: Vec<u32>,
    ) -> Self {
        debug_assert_eq!(cells.len(), neighbors.len());
        let adjacency = OnceLock::new();
        let _ = adjacency.set(Adjacency::from_neighbors(neighbors));
        Self {
            points,
            cells,
            point_data: FieldSet::new(),
            cell_data: FieldSet::new(),
            parent: None,
            reoriented: 0,
            degenerate: Vec::new(),
            adjacency,
            bounds: OnceLock::new(),
        }
    }

    /// Converts a mixed mesh: solid cells become tetrahedra (see [`crate::cells`]), fields
    /// are kept, and each child keeps its parent's id and cell data.
    ///
    /// # Errors
    /// What [`MixedMesh::check`] and [`TetMesh::new`] find.
    pub fn from_mixed(m: MixedMesh) -> Result<(Self, TetConversion), MeshError> {
        let all_tets = m.types.iter().all(|&t| t == crate::cells::CellType::Tetra);
        let (flat, parent, conv, points, point_data, cell_data) = if all_tets {
            // Every cell is a tetrahedron and `check` guarantees the connectivity is exactly
            // 4 ids per cell: it becomes the cells as it is, without a copy.
            m.check()?;
            let conv = TetConversion {
                tets: m.types.len(),
                skipped_lower_dimension: 0,
            };
            let MixedMesh {
                points,
                connectivity,
                point_data,
                cell_data,
                ..
            } = m;
            (connectivity, None, conv, points, point_data, cell_data)
        } else {
            let (t, p, c) = m.to_tets()?;
            let MixedMesh {
                points,
                point_data,
                cell_data,
                ..
            } = m;
            (
                t.into_flattened(),
                Some(p),
                c,
                points,
                point_data,
                cell_data,
            )
        };
        let mut mesh = Self::from_flat(points, flat, true)?;
        mesh.point_data = point_data;
        mesh.cell_data = match &parent {
            Some(p) => cell_data.map(|f| f.gather(p)),
            None => cell_data,
        };
        mesh.parent = parent;
        Ok((mesh, conv))
    }

    /// The number of points.
    #[must_use]
    pub fn num_points(&self) -> usize {
        self.points.len()
    }

    /// The number of tetrahedra.
    #[must_use]
    pub fn num_cells(&self) -> usize {
        self.cells.len() / 4
    }

    /// All points.
    #[must_use]
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// Point `v`.
    ///
    /// # Panics
    /// If `v` is out of range.
    #[must_use]
    pub fn point(&self, v: VertexId) -> [f64; 3] {
        self.points[v.index()]
    }

    /// All cells, as point indices.
    #[must_use]
    pub fn cells(&self) -> &[[u32; 4]] {
        self.cells.as_chunks::<4>().0
    }

    /// The vertices of cell `c`.
    ///
    /// # Panics
    /// If `c` is out of range.
    #[must_use]
    pub fn cell(&self, c: CellId) -> [VertexId; 4] {
        self.cells()[c.index()].map(VertexId)
    }

    /// The corner coordinates of cell `c`.
    ///
    /// # Panics
    /// If `c` is out of range.
    #[must_use]
    pub fn cell_points(&self, c: CellId) -> [[f64; 3]; 4] {
        self.cells()[c.index()].map(|v| self.points[v as usize])
    }

    /// Point fields.
    #[must_use]
    pub fn point_data(&self) -> &FieldSet {
        &self.point_data
    }

    /// Cell fields.
    #[must_use]
    pub fn cell_data(&self) -> &FieldSet {
        &self.cell_data
    }

    /// Adds or replaces a point field.
    ///
    /// # Errors
    /// [`MeshError::FieldSize`] when it does not have one tuple per point.
    pub fn insert_point_field(&mut self, f: crate::Field) -> Result<(), MeshError> {
        let mut s = FieldSet::new();
        s.insert(f);
        s.check_len(self.num_points())?;
        for f in s.iter() {
            self.point_data.insert(f.clone());
        }
        Ok(())
    }

    /// Adds or replaces a cell field.
    ///
    /// # Errors
    /// [`MeshError::FieldSize`] when it does not have one tuple per cell.
    pub fn insert_cell_field(&mut self, f: crate::Field) -> Result<(), MeshError> {
        let mut s = FieldSet::new();
        s.insert(f);
        s.check_len(self.num_cells())?;
        for f in s.iter() {
            self.cell_data.insert(f.clone());
        }
        Ok(())
    }

    /// For each tetrahedron, the index of the input cell it came from; `None` when every
    /// input cell was a tetrahedron (the identity).
    #[must_use]
    pub fn parent_cells(&self) -> Option<&[u32]> {
        self.parent.as_deref()
    }

    /// How many input tetrahedra were inverted and re-oriented on construction (children of
    /// split hexahedra, wedges and other cells are created positive and never counted).
    #[must_use]
    pub fn num_reoriented(&self) -> usize {
        self.reoriented
    }

    /// Cells whose four points are exactly coplanar (zero volume).
    #[must_use]
    pub fn degenerate_cells(&self) -> &[CellId] {
        &self.degenerate
    }

    /// The bounding box of the points (computed once), `None` for a mesh without finite
    /// points.
    #[must_use]
    pub fn bounds(&self) -> Option<Bounds> {
        *self.bounds.get_or_init(|| Bounds::of(&self.points))
    }

    /// The signed volume of cell `c` ([`tet_volume`]; positive for every cell).
    ///
    /// # Panics
    /// If `c` is out of range.
    #[must_use]
    pub fn cell_volume(&self, c: CellId) -> f64 {
        tet_volume(self.cell_points(c))
    }

    /// The face adjacency, built on first call (expected O(n), in parallel).
    pub fn adjacency(&self) -> &Adjacency {
        self.adjacency
            .get_or_init(|| Adjacency::build(self.cells(), self.points.len()))
    }

    /// The neighbour across the face of `c` opposite its vertex `i`.
    ///
    /// # Panics
    /// If `c` is out of range or `i >= 4`.
    pub fn neighbor(&self, c: CellId, i: usize) -> Option<CellId> {
        self.adjacency().neighbor(c, i)
    }

    /// Heap bytes held by the mesh (points, cells, fields, parents, and the adjacency if
    /// built): the "size of the mesh in memory".
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.points.capacity() * 24
            + self.cells.capacity() * 4
            + self.point_data.heap_bytes()
            + self.cell_data.heap_bytes()
            + self.parent.as_ref().map_or(0, |p| p.capacity() * 4)
            + self.degenerate.capacity() * 4
            + self.adjacency.get().map_or(0, Adjacency::heap_bytes)
    }

    /// Takes the adjacency out of the mesh (freeing its memory there, for example before a
    /// large write); the next use builds it again.
    pub fn take_adjacency(&mut self) -> Option<Adjacency> {
        self.adjacency.take()
    }

    /// Checks the mesh and returns every problem found (see [`crate::validate`]).
    pub fn validate(&self) -> crate::validate::Report {
        crate::validate::validate_mesh(self)
    }
}
