//! Point location: a walk through the face adjacency from a hint, decided exactly, with a
//! brute-force fallback when the walk leaves a non-convex mesh or runs past its step budget.

use rayon::prelude::*;

use crate::error::MeshError;
use crate::ids::CellId;
use crate::predicates::{orient3d, Orientation};
use crate::tetmesh::TetMesh;

/// Where a point was found.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Located {
    /// A cell containing the point (on its boundary, possibly).
    pub cell: CellId,
    /// Barycentric coordinates of the point in that cell; they sum to 1.
    pub bary: [f64; 4],
    /// Whether the walk found it (false: the fallback did).
    pub by_walk: bool,
}

/// The exact sign of the tetrahedron `pts` with vertex `i` replaced by `p`: `Negative`
/// means `p` is strictly beyond face `i` (the face opposite vertex `i`) of a positively
/// oriented tetrahedron.
#[inline]
#[must_use]
pub fn side(pts: &[[f64; 3]; 4], i: usize, p: [f64; 3]) -> Orientation {
    let mut q = *pts;
    q[i] = p;
    orient3d(q[0], q[1], q[2], q[3])
}

/// Whether the positively oriented tetrahedron `pts` contains `p` (its boundary included),
/// decided exactly.
#[inline]
#[must_use]
pub fn contains(pts: &[[f64; 3]; 4], p: [f64; 3]) -> bool {
    (0..4).all(|i| side(pts, i, p) != Orientation::Negative)
}

/// Barycentric coordinates of `p` in the tetrahedron `t` (a construction, in f64).
#[must_use]
pub fn barycentric(t: &[[f64; 3]; 4], p: [f64; 3]) -> [f64; 4] {
    let vol = |a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]| {
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
        u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
            + u[2] * (v[0] * w[1] - v[1] * w[0])
    };
    let total = vol(t[0], t[1], t[2], t[3]);
    if total == 0.0 || !total.is_finite() {
        return [0.25; 4];
    }
    let mut b = [0.0; 4];
    for (i, bi) in b.iter_mut().enumerate() {
        let mut q = *t;
        q[i] = p;
        *bi = vol(q[0], q[1], q[2], q[3]) / total;
    }
    b
}

/// Finds a cell of `mesh` that contains `p`, walking from `hint` (cell 0 when `None`).
///
/// The walk moves across a face that has `p` strictly beyond it, trying faces in a rotating
/// order so that it cannot cycle forever on a non-Delaunay mesh; past a step budget, or at the
/// boundary of a non-convex mesh, it falls back to testing every cell (in parallel).
///
/// # Errors
/// [`MeshError::Empty`] for a mesh without cells, [`MeshError::Outside`] when no cell
/// contains `p` (or `p` is not finite).
pub fn locate(mesh: &TetMesh, p: [f64; 3], hint: Option<CellId>) -> Result<Located, MeshError> {
    let n = mesh.num_cells();
    if n == 0 {
        return Err(MeshError::Empty);
    }
    if !p.iter().all(|c| c.is_finite()) || !mesh.bounds().is_some_and(|b| b.contains(p)) {
        // Outside the bounding box: no cell can contain p, so skip the walk and the scan.
        return Err(MeshError::Outside(p));
    }
    let adj = mesh.adjacency();
    let mut c = hint.filter(|h| h.index() < n).unwrap_or(CellId(0));
    let budget = 64 + 8 * (n as f64).cbrt() as usize * 8;
    'walk: for step in 0..budget {
        let pts = mesh.cell_points(c);
        for k in 0..4 {
            let i = (k + step) % 4;
            if side(&pts, i, p) == Orientation::Negative {
                match adj.neighbor(c, i) {
                    Some(next) => {
                        c = next;
                        continue 'walk;
                    }
                    None => break 'walk,
                }
            }
        }
        return Ok(Located {
            cell: c,
            bary: barycentric(&pts, p),
            by_walk: true,
        });
    }
    let found = (0..n)
        .into_par_iter()
        .find_first(|&ci| contains(&mesh.cell_points(CellId(ci as u32)), p));
    match found {
        Some(ci) => {
            let cell = CellId(ci as u32);
            Ok(Located {
                cell,
                bary: barycentric(&mesh.cell_points(cell), p),
                by_walk: false,
            })
        }
        None => Err(MeshError::Outside(p)),
    }
}
