//! The boundary of a mesh: whether it is convex, and, when it is not, the constraints MPVO
//! misses between cells that see each other across a gap.
//!
//! MPVO orders cells that share a face. A generic ray meets a sequence of cells in which two
//! consecutive cells either share a face, or the ray leaves the mesh through a boundary face
//! of the first (the viewer strictly on the cell's side of that face: a *back* face) and
//! re-enters through a boundary face of the second (the viewer strictly outside it: a
//! *front* face). So the face DAG plus one constraint for every back face and front face of
//! different cells whose projections overlap — decided by the exact [`occlusion`] of the two
//! cells — constrains every pair of cells a ray meets, and a topological order of that graph
//! is a visibility order of any mesh whose cells have disjoint interiors, convex or not,
//! connected or not, whenever the graph is acyclic. That is the XMPVO idea (Silva, Mitchell,
//! Williams 1998) with exact decisions; the candidate pairs come from a screen-space grid.
//!
//! [`occlusion`]: crate::occlusion::occlusion

use tetvis_mesh::ids::FACE_VERTICES;
use tetvis_mesh::predicates::{orient3d, Orientation};
use tetvis_mesh::TetMesh;

/// Whether the mesh is convex, exactly: its cells are face-connected, every boundary edge
/// joins exactly two boundary faces, and no boundary edge is reflex (the fourth vertex of one
/// face is never strictly outside the plane of the other). A connected set whose boundary is
/// locally convex everywhere is convex (Tietze–Nakajima), so MPVO alone is exact on it.
#[must_use]
pub fn is_convex(mesh: &TetMesh) -> bool {
    let n = mesh.num_cells();
    if n == 0 {
        return true;
    }
    let adj = mesh.adjacency();
    if !adj.non_manifold_faces().is_empty() {
        return false;
    }
    // Face-connected?
    let nb = adj.as_slice();
    let mut seen = vec![false; n];
    let mut stack = vec![0u32];
    seen[0] = true;
    let mut count = 1usize;
    while let Some(c) = stack.pop() {
        for &t in &nb[4 * c as usize..4 * c as usize + 4] {
            if t != tetvis_mesh::topology::NO_NEIGHBOR && !seen[t as usize] {
                seen[t as usize] = true;
                count += 1;
                stack.push(t);
            }
        }
    }
    if count != n {
        return false;
    }
    let faces: Vec<[u32; 3]> = adj
        .boundary_faces()
        .iter()
        .map(|f| {
            let cell = mesh.cells()[f.cell.index()];
            FACE_VERTICES[f.local as usize].map(|l| cell[l])
        })
        .collect();
    // (edge, face) for every boundary edge, grouped by edge.
    let mut edges: Vec<((u32, u32), u32)> = Vec::with_capacity(3 * faces.len());
    for (k, f) in faces.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (f[e], f[(e + 1) % 3]);
            edges.push(((a.min(b), a.max(b)), k as u32));
        }
    }
    edges.sort_unstable();
    let pts = mesh.points();
    let p = |v: u32| pts[v as usize];
    let mut i = 0;
    while i < edges.len() {
        let mut j = i;
        while j < edges.len() && edges[j].0 == edges[i].0 {
            j += 1;
        }
        if j - i != 2 {
            return false;
        }
        let (f, g) = (faces[edges[i].1 as usize], faces[edges[i + 1].1 as usize]);
        let (a, b) = edges[i].0;
        let Some(&w) = g.iter().find(|&&v| v != a && v != b) else {
            return false;
        };
        if orient3d(p(f[0]), p(f[1]), p(f[2]), p(w)) == Orientation::Positive {
            return false;
        }
        i = j;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use tetvis_mesh::delaunay::{samples, triangulate, Options};

    #[test]
    fn delaunay_is_convex_and_a_carved_pair_is_not() {
        let pts = samples::uniform(300, 4);
        let t = triangulate(&pts, &Options::DEFAULT).expect("triangulates");
        assert!(is_convex(&t.mesh));
        // Two separate tetrahedra.
        let two = TetMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [5.0, 0.0, 0.0],
                [6.0, 0.0, 0.0],
                [5.0, 1.0, 0.0],
                [5.0, 0.0, 1.0],
            ],
            vec![[0, 1, 2, 3], [4, 5, 6, 7]],
        )
        .expect("valid");
        assert!(!is_convex(&two));
        // An L of two tetrahedra sharing a face is convex only if the union is: a bipyramid
        // over a triangle whose apexes lie on both sides is convex.
        let bi = TetMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.2, 0.2, 1.0],
                [0.2, 0.2, -1.0],
            ],
            vec![[0, 1, 2, 3], [0, 2, 1, 4]],
        )
        .expect("valid");
        assert!(is_convex(&bi));
        // Push one apex sideways so the union has a reflex edge.
        let bent = TetMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.2, 0.2, 1.0],
                [3.0, 3.0, -0.1],
            ],
            vec![[0, 1, 2, 3], [0, 2, 1, 4]],
        )
        .expect("valid");
        assert!(!is_convex(&bent));
    }
}
