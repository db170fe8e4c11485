//! Carving: keeping the tetrahedra of a tetrahedralization that lie inside the surface.

use rayon::prelude::*;

use super::{SurfaceError, WindingNumber};
use crate::field::Field;
use crate::tetmesh::TetMesh;

/// For each cell, whether to keep it: its centroid (the mean of its four corners) is inside
/// the surface ([`WindingNumber::is_inside`]). A cell naming a missing point is not kept.
/// In parallel; the result does not depend on the thread count.
#[must_use]
pub fn carve_mask(wn: &WindingNumber, points: &[[f64; 3]], cells: &[[u32; 4]]) -> Vec<bool> {
    cells
        .par_iter()
        .with_min_len(256)
        .map(|c| {
            let mut s = [0.0; 3];
            for &v in c {
                let Some(p) = points.get(v as usize) else {
                    return false;
                };
                for a in 0..3 {
                    s[a] += p[a];
                }
            }
            wn.is_inside(s.map(|x| x * 0.25))
        })
        .collect()
}

/// The cells of `mesh` that [`carve_mask`] keeps, with all points (and point fields), the
/// kept cells' cell fields, and the point field `distance`: the signed distance of every
/// point to the surface ([`WindingNumber::signed_distances`], negative inside), as f32.
///
/// # Errors
/// [`SurfaceError::Mesh`] if the new mesh cannot be made (it always can from a valid mesh).
pub fn carve_tet_mesh(wn: &WindingNumber, mesh: &TetMesh) -> Result<TetMesh, SurfaceError> {
    let keep = carve_mask(wn, mesh.points(), mesh.cells());
    let kept: Vec<u32> = (0..keep.len() as u32)
        .filter(|&c| keep[c as usize])
        .collect();
    let cells = kept.iter().map(|&c| mesh.cells()[c as usize]).collect();
    let mut out = TetMesh::new(mesh.points().to_vec(), cells)?;
    for f in mesh.point_data().iter() {
        out.insert_point_field(f.clone())?;
    }
    for f in mesh.cell_data().iter() {
        out.insert_cell_field(f.gather(&kept))?;
    }
    out.insert_point_field(distance_field(wn, mesh.points())?)?;
    Ok(out)
}

/// The point field `distance`: the signed distance of each point to the surface
/// ([`WindingNumber::signed_distances`], negative inside), as f32.
///
/// # Errors
/// [`SurfaceError::Mesh`] if the field cannot be made (it always can).
pub fn distance_field(wn: &WindingNumber, points: &[[f64; 3]]) -> Result<Field, SurfaceError> {
    let d: Vec<f32> = wn
        .signed_distances(points)
        .iter()
        .map(|&x| x as f32)
        .collect();
    Ok(Field::scalar("distance", d)?)
}
