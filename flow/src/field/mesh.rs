//! The vector field of a tetrahedral mesh, barycentric inside each tetrahedron.

use glam::{DMat3, DVec3};
use tetvis_mesh::locate::{contains, side};
use tetvis_mesh::predicates::Orientation;
use tetvis_mesh::{CellId, TetMesh};

use super::{check_points, max_norm, vector_field, ExitStep, VectorSource};
use crate::FlowError;

/// Steps of the walk before the bins are asked.
const WALK_STEPS: usize = 32;

/// A 3-component point field of a tetrahedral mesh, interpolated linearly in each cell.
///
/// Whether a cell contains a point is decided exactly (`orient3d` with the point in place of
/// each vertex). Location walks across faces from the cursor's cell; when the walk reaches
/// the boundary (a non-convex mesh) or runs past its budget, a uniform grid of bins of cell
/// bounding boxes answers, so a point outside the domain costs one bin, not a scan.
#[derive(Debug)]
pub struct MeshField<'a> {
    mesh: &'a TetMesh,
    vectors: Vec<DVec3>,
    lo: DVec3,
    hi: DVec3,
    scale: f64,
    max_magnitude: f64,
    bins: Bins,
}

/// A [`MeshField`]'s memory of the current cell: its vertices, vectors and the inverse of
/// its edge matrix (for barycentric coordinates and their rate along a direction).
#[derive(Clone, Debug, Default)]
pub struct MeshCursor {
    cell: Option<u32>,
    pts: [[f64; 3]; 4],
    vec: [DVec3; 4],
    inv: DMat3,
}

impl<'a> MeshField<'a> {
    /// The point field `name` of `mesh`.
    ///
    /// # Errors
    /// [`FlowError::MissingField`], [`FlowError::NotVector`], [`FlowError::NonFinite`] (a
    /// value or a coordinate), [`FlowError::BadOption`] for a mesh without cells.
    pub fn new(mesh: &'a TetMesh, name: &str) -> Result<Self, FlowError> {
        let vectors = vector_field(mesh.point_data(), name, mesh.num_points(), |i| {
            mesh.points()[i]
        })?;
        Self::from_checked(mesh, vectors)
    }

    /// A field with the given vectors, one per point of `mesh`.
    ///
    /// # Errors
    /// As [`MeshField::new`].
    pub fn from_vectors(mesh: &'a TetMesh, vectors: Vec<DVec3>) -> Result<Self, FlowError> {
        if vectors.len() != mesh.num_points() {
            return Err(FlowError::BadOption(format!(
                "{} vectors for a mesh of {} points",
                vectors.len(),
                mesh.num_points()
            )));
        }
        if let Some(i) = vectors.iter().position(|v| !v.is_finite()) {
            return Err(FlowError::NonFinite {
                field: "vectors".to_owned(),
                index: i,
                point: mesh.points()[i],
            });
        }
        Self::from_checked(mesh, vectors)
    }

    /// A field with finite vectors, one per point of `mesh` (checked by the caller); the
    /// mesh is checked here.
    fn from_checked(mesh: &'a TetMesh, vectors: Vec<DVec3>) -> Result<Self, FlowError> {
        check_points(mesh.points().iter().copied())?;
        if mesh.num_cells() == 0 {
            return Err(FlowError::BadOption("the mesh has no cells".to_owned()));
        }
        let b = mesh
            .bounds()
            .ok_or_else(|| FlowError::BadOption("the mesh has no points".to_owned()))?;
        let (lo, hi) = (DVec3::from(b.min), DVec3::from(b.max));
        mesh.adjacency();
        Ok(Self {
            bins: Bins::new(mesh, lo, hi),
            mesh,
            max_magnitude: max_norm(&vectors),
            vectors,
            lo,
            hi,
            scale: b.diagonal() / 1000.0,
        })
    }

    /// The mesh.
    #[must_use]
    pub fn mesh(&self) -> &TetMesh {
        self.mesh
    }

    fn load(&self, c: u32, cur: &mut MeshCursor) {
        let ids = self.mesh.cells()[c as usize];
        let pts = ids.map(|v| self.mesh.points()[v as usize]);
        let a = DVec3::from(pts[0]);
        let m = DMat3::from_cols(
            DVec3::from(pts[1]) - a,
            DVec3::from(pts[2]) - a,
            DVec3::from(pts[3]) - a,
        );
        let det = m.determinant();
        cur.inv = if det != 0.0 && det.is_finite() {
            m.inverse()
        } else {
            DMat3::ZERO
        };
        cur.pts = pts;
        cur.vec = ids.map(|v| self.vectors[v as usize]);
        cur.cell = Some(c);
    }

    /// Barycentric coordinates of `p` in the cursor's cell.
    #[inline]
    fn bary(cur: &MeshCursor, p: DVec3) -> [f64; 4] {
        if cur.inv == DMat3::ZERO {
            return [0.25; 4];
        }
        let l = cur.inv * (p - DVec3::from(cur.pts[0]));
        [1.0 - l.x - l.y - l.z, l.x, l.y, l.z]
    }

    /// Finds a cell containing `p` (walk from the cursor, then the bins).
    fn locate(&self, p: [f64; 3], cur: &mut MeshCursor) -> bool {
        if let Some(mut c) = cur.cell {
            'walk: for step in 0..WALK_STEPS {
                let pts = self.mesh.cells()[c as usize].map(|v| self.mesh.points()[v as usize]);
                for k in 0..4 {
                    let i = (k + step) % 4;
                    if side(&pts, i, p) == Orientation::Negative {
                        match self.mesh.neighbor(CellId(c), i) {
                            Some(n) => {
                                c = n.0;
                                continue 'walk;
                            }
                            None => break 'walk,
                        }
                    }
                }
                self.load(c, cur);
                return true;
            }
        }
        let found = self.bins.cells(p).iter().copied().find(|&c| {
            let pts = self.mesh.cells()[c as usize].map(|v| self.mesh.points()[v as usize]);
            contains(&pts, p)
        });
        match found {
            Some(c) => {
                self.load(c, cur);
                true
            }
            None => false,
        }
    }
}

impl VectorSource for MeshField<'_> {
    type Cursor = MeshCursor;

    fn bounds(&self) -> [DVec3; 2] {
        [self.lo, self.hi]
    }

    fn scale(&self) -> f64 {
        self.scale
    }

    fn max_magnitude(&self) -> f64 {
        self.max_magnitude
    }

    fn sample(&self, p: DVec3, cur: &mut MeshCursor) -> Option<DVec3> {
        if !(p.cmpge(self.lo).all() && p.cmple(self.hi).all()) {
            return None;
        }
        let q = p.to_array();
        let in_cell = cur.cell.is_some() && contains(&cur.pts, q);
        if !in_cell && !self.locate(q, cur) {
            return None;
        }
        let b = Self::bary(cur, p);
        Some(cur.vec[0] * b[0] + cur.vec[1] * b[1] + cur.vec[2] * b[2] + cur.vec[3] * b[3])
    }

    fn exit_step(&self, p: DVec3, d: DVec3, cur: &mut MeshCursor) -> Option<ExitStep> {
        if d == DVec3::ZERO || !d.is_finite() {
            return None;
        }
        // A point on a face or an edge may leave its cell at once: move on through such
        // faces (a few times at most) before taking a step of positive length.
        for _ in 0..8 {
            let c = cur.cell?;
            let l = Self::bary(cur, p);
            let r = cur.inv * d;
            let dl = [-(r.x + r.y + r.z), r.x, r.y, r.z];
            let mut best = (f64::INFINITY, 0usize);
            for i in 0..4 {
                if dl[i] < 0.0 {
                    let t = l[i].max(0.0) / -dl[i];
                    if t < best.0 {
                        best = (t, i);
                    }
                }
            }
            let (t, i) = best;
            if !t.is_finite() {
                return None;
            }
            let next = self.mesh.neighbor(CellId(c), i);
            if let Some(n) = next {
                self.load(n.0, cur);
            }
            if t > 0.0 || next.is_none() {
                return Some(ExitStep {
                    t,
                    point: p + t * d,
                    leaves: next.is_none(),
                });
            }
        }
        Some(ExitStep {
            t: 0.0,
            point: p,
            leaves: false,
        })
    }
}

/// Cells binned by their bounding boxes on a uniform grid over the mesh's box (compressed
/// rows: the cells of bin `b` are `ids[start[b]..start[b + 1]]`, in increasing order).
#[derive(Debug)]
struct Bins {
    n: [usize; 3],
    lo: DVec3,
    scale: DVec3,
    start: Vec<u32>,
    ids: Vec<u32>,
}

impl Bins {
    fn new(mesh: &TetMesh, lo: DVec3, hi: DVec3) -> Self {
        let per_axis = ((mesh.num_cells() as f64 / 2.0).cbrt().ceil() as usize).clamp(1, 128);
        let n = [per_axis; 3];
        let ext = (hi - lo).max(DVec3::splat(f64::MIN_POSITIVE));
        let scale = DVec3::splat(per_axis as f64) / ext;
        let mut bins = Self {
            n,
            lo,
            scale,
            start: Vec::new(),
            ids: Vec::new(),
        };
        let ranges: Vec<([usize; 3], [usize; 3])> = mesh
            .cells()
            .iter()
            .map(|c| {
                let pts = c.map(|v| DVec3::from(mesh.points()[v as usize]));
                let (mn, mx) = pts
                    .iter()
                    .fold((pts[0], pts[0]), |(a, b), &p| (a.min(p), b.max(p)));
                (bins.bin(mn), bins.bin(mx))
            })
            .collect();
        let total = n[0] * n[1] * n[2];
        let mut count = vec![0u32; total + 1];
        let each = |r: &([usize; 3], [usize; 3]), f: &mut dyn FnMut(usize)| {
            for k in r.0[2]..=r.1[2] {
                for j in r.0[1]..=r.1[1] {
                    for i in r.0[0]..=r.1[0] {
                        f(i + n[0] * (j + n[1] * k));
                    }
                }
            }
        };
        for r in &ranges {
            each(r, &mut |b| count[b + 1] += 1);
        }
        for b in 0..total {
            count[b + 1] += count[b];
        }
        let mut fill = count.clone();
        let mut ids = vec![0u32; count[total] as usize];
        for (c, r) in ranges.iter().enumerate() {
            each(r, &mut |b| {
                ids[fill[b] as usize] = c as u32;
                fill[b] += 1;
            });
        }
        bins.start = count;
        bins.ids = ids;
        bins
    }

    /// The bin of `p` (clamped to the grid of bins); monotone in each coordinate.
    fn bin(&self, p: DVec3) -> [usize; 3] {
        let f = (p - self.lo) * self.scale;
        std::array::from_fn(|a| {
            if f[a] <= 0.0 {
                0
            } else {
                (f[a] as usize).min(self.n[a] - 1)
            }
        })
    }

    fn cells(&self, p: [f64; 3]) -> &[u32] {
        let [i, j, k] = self.bin(DVec3::from(p));
        let b = i + self.n[0] * (j + self.n[1] * k);
        &self.ids[self.start[b] as usize..self.start[b + 1] as usize]
    }
}
