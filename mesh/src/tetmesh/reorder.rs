//! [`TetMesh::into_spatial_order`]: points and cells renumbered along a space-filling curve, so
//! that neighbours in space are neighbours in memory (a walk through the mesh then finds
//! its next cell, vertex and field values in cache).

use rayon::prelude::*;

use super::TetMesh;
use crate::field::FieldSet;
use crate::ids::CellId;

/// How a renumbering maps new ids to the old ones.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Renumbering {
    /// `points[new] = old`.
    pub points: Vec<u32>,
    /// `cells[new] = old`.
    pub cells: Vec<u32>,
}

/// Quantises the box to a 1024³ grid and returns the Morton (Z-order) index of a point
/// ([`crate::spatial::morton_key`]):
/// neighbours in space get nearby keys, which is all a memory layout needs.
fn morton(b: &crate::Bounds) -> impl Fn([f64; 3]) -> u64 + Sync + '_ {
    let top = 1023.0;
    let scale: [f64; 3] = std::array::from_fn(|k| {
        let w = b.max[k] - b.min[k];
        if w > 0.0 && w.is_finite() {
            top / w
        } else {
            0.0
        }
    });
    move |p| {
        let q: [u64; 3] =
            std::array::from_fn(|k| ((p[k] - b.min[k]) * scale[k]).clamp(0.0, top) as u64);
        crate::spatial::morton_key(q)
    }
}

/// The indices 0..n sorted by key (ties by index): one u64 per item, key above index.
fn sorted_by_key(keys: impl IndexedParallelIterator<Item = u64>) -> Vec<u32> {
    let mut k: Vec<u64> = keys
        .enumerate()
        .map(|(i, key)| key << 32 | i as u64)
        .collect();
    k.par_sort_unstable();
    k.into_iter().map(|x| x as u32).collect()
}

/// Puts `v[order[n]]` at position n, in place (following the permutation's cycles).
fn permute_in_place<T: Copy>(v: &mut [T], order: &[u32]) {
    let mut done = vec![false; v.len()];
    for start in 0..v.len() {
        if done[start] {
            continue;
        }
        let first = v[start];
        let mut n = start;
        loop {
            done[n] = true;
            let o = order[n] as usize;
            if o == start {
                v[n] = first;
                break;
            }
            v[n] = v[o];
            n = o;
        }
    }
}

fn gather_all(set: &FieldSet, ids: &[u32]) -> FieldSet {
    let mut out = FieldSet::new();
    for f in set.iter() {
        out.insert(f.gather(ids));
    }
    out
}

impl TetMesh {
    /// The same mesh with its points sorted along a space-filling (Morton) curve and its
    /// cells along the curve through their centroids (ties by old id), fields, parent ids and the list of
    /// flat cells carried along. The geometry, the cells' vertex order (hence orientation)
    /// and every field value are unchanged; only the numbering differs, as
    /// [`Renumbering`] records. The adjacency is rebuilt on next use.
    ///
    /// Rendering and sorting walk the face adjacency; meshes as written by mesh generators often
    /// place face neighbours far apart in memory, and this renumbering makes such walks faster (the
    /// figures are in the crate's `benches/README.md`). The old arrays are freed as the new ones
    /// permuted in place, so the peak adds only 8 bytes per cell and per point (the sort keys) and
    /// the fields' new copies.
    #[must_use]
    pub fn into_spatial_order(self) -> (TetMesh, Renumbering) {
        let Some(b) = self.bounds() else {
            let n = self.num_cells() as u32;
            let p = self.num_points() as u32;
            return (
                self,
                Renumbering {
                    points: (0..p).collect(),
                    cells: (0..n).collect(),
                },
            );
        };
        let key = morton(&b);
        let TetMesh {
            mut points,
            mut cells,
            point_data,
            cell_data,
            parent,
            reoriented,
            degenerate,
            ..
        } = self;
        let point_order = sorted_by_key(points.par_iter().map(|&p| key(p)));
        let cell_order = sorted_by_key(cells.as_chunks::<4>().0.par_iter().map(|c| {
            let m: [f64; 3] = std::array::from_fn(|k| {
                c.iter().map(|&v| points[v as usize][k]).sum::<f64>() * 0.25
            });
            key(m)
        }));
        let mut new_id = vec![0u32; points.len()];
        for (n, &o) in point_order.iter().enumerate() {
            new_id[o as usize] = n as u32;
        }
        permute_in_place(&mut points, &point_order);
        cells.par_iter_mut().for_each(|v| *v = new_id[*v as usize]);
        drop(new_id);
        permute_in_place(cells.as_chunks_mut::<4>().0, &cell_order);
        let mut cell_new = vec![0u32; cell_order.len()];
        for (n, &o) in cell_order.iter().enumerate() {
            cell_new[o as usize] = n as u32;
        }
        let mut degenerate: Vec<CellId> = degenerate
            .iter()
            .map(|c| CellId(cell_new[c.index()]))
            .collect();
        degenerate.sort_unstable_by_key(|c| c.0);
        let mesh = TetMesh {
            points,
            cells,
            point_data: gather_all(&point_data, &point_order),
            cell_data: gather_all(&cell_data, &cell_order),
            parent: parent.map(|p| cell_order.iter().map(|&o| p[o as usize]).collect()),
            reoriented,
            degenerate,
            adjacency: std::sync::OnceLock::new(),
            bounds: std::sync::OnceLock::new(),
        };
        (
            mesh,
            Renumbering {
                points: point_order,
                cells: cell_order,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use crate::delaunay::{triangulate, Options};
    use crate::random::samples;
    use crate::Field;

    #[test]
    fn renumbering_keeps_geometry_fields_and_orientation() {
        let mut mesh = triangulate(&samples::uniform(500, 3), &Options::DEFAULT)
            .expect("points")
            .mesh;
        let f: Vec<f32> = mesh
            .points()
            .iter()
            .map(|p| (p[0] + 2.0 * p[1]) as f32)
            .collect();
        mesh.insert_point_field(Field::scalar("f", f).expect("field"))
            .expect("length");
        let g: Vec<f32> = (0..mesh.num_cells()).map(|c| c as f32).collect();
        mesh.insert_cell_field(Field::scalar("id", g).expect("field"))
            .expect("length");
        let before = mesh.clone();
        let (after, r) = mesh.into_spatial_order();
        assert_eq!(after.num_cells(), before.num_cells());
        for (n, &o) in r.points.iter().enumerate() {
            assert_eq!(after.points()[n], before.points()[o as usize]);
            assert_eq!(
                after.point_data().get("f").expect("f").scalar_at(n),
                before
                    .point_data()
                    .get("f")
                    .expect("f")
                    .scalar_at(o as usize)
            );
        }
        for (n, &o) in r.cells.iter().enumerate() {
            let a = after.cells()[n].map(|v| after.points()[v as usize]);
            let b = before.cells()[o as usize].map(|v| before.points()[v as usize]);
            assert_eq!(a, b, "same vertices in the same order");
            assert_eq!(
                after.cell_data().get("id").expect("id").scalar_at(n),
                f64::from(o)
            );
        }
        assert!(after.validate().is_valid());
        // Neighbours are closer in memory than in the Delaunay output's order.
        let spread = |m: &crate::TetMesh| {
            let adj = m.adjacency();
            let mut s = 0u64;
            for c in 0..m.num_cells() {
                for n in adj.neighbors(crate::CellId(c as u32)).into_iter().flatten() {
                    s += (i64::from(n.0) - c as i64).unsigned_abs();
                }
            }
            s
        };
        assert!(spread(&after) < spread(&before));
    }
}
