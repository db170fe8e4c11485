//! Mesh checks that return every problem found, not just the first.
//!
//! [`validate_parts`] checks raw points and cells before a mesh is built from them;
//! [`validate_mesh`] (also [`crate::TetMesh::validate`]) checks a built mesh, adjacency
//! included.

use rayon::prelude::*;

use crate::ids::{CellId, FaceId};
use crate::predicates::{orient3d, Orientation};
use crate::tetmesh::TetMesh;

/// One problem found in a mesh.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Problem {
    /// A point has a NaN or infinite coordinate.
    NonFinitePoint(usize),
    /// A cell refers to a point that does not exist.
    PointOutOfRange {
        /// The cell.
        cell: usize,
        /// The missing point.
        point: u32,
    },
    /// A cell has zero volume (its points are exactly coplanar, or repeated).
    DegenerateCell(CellId),
    /// A cell is negatively oriented (only raw parts can be; a `TetMesh` re-orients).
    Inverted(CellId),
    /// A face is shared by more than two cells (each side is listed once).
    NonManifoldFace(FaceId),
    /// The adjacency is not symmetric: `a` sees `b` across a face but not the other way.
    AsymmetricAdjacency {
        /// The cell that sees a neighbour.
        a: CellId,
        /// The neighbour that does not see it back.
        b: CellId,
    },
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NonFinitePoint(p) => write!(f, "point {p} has a non-finite coordinate"),
            Self::PointOutOfRange { cell, point } => {
                write!(f, "cell {cell} refers to missing point {point}")
            }
            Self::DegenerateCell(c) => write!(f, "cell {} has zero volume", c.0),
            Self::Inverted(c) => write!(f, "cell {} is negatively oriented", c.0),
            Self::NonManifoldFace(face) => {
                write!(
                    f,
                    "face {} of cell {} is shared by more than two cells",
                    face.local, face.cell.0
                )
            }
            Self::AsymmetricAdjacency { a, b } => {
                write!(
                    f,
                    "cell {} sees cell {} as a neighbour, but not back",
                    a.0, b.0
                )
            }
        }
    }
}

/// What a validation found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// Every problem, grouped by kind in the order the checks run.
    pub problems: Vec<Problem>,
}

impl Report {
    /// Whether nothing was found.
    #[must_use]
    pub fn is_valid(&self) -> bool {
        self.problems.is_empty()
    }

    /// Counts per kind: non-finite points, out-of-range ids, degenerate cells, inverted cells,
    /// non-manifold faces, asymmetric adjacencies.
    #[must_use]
    pub fn counts(&self) -> Counts {
        let mut c = Counts::default();
        for p in &self.problems {
            match p {
                Problem::NonFinitePoint(_) => c.non_finite_points += 1,
                Problem::PointOutOfRange { .. } => c.out_of_range_ids += 1,
                Problem::DegenerateCell(_) => c.degenerate_cells += 1,
                Problem::Inverted(_) => c.inverted_cells += 1,
                Problem::NonManifoldFace(_) => c.non_manifold_faces += 1,
                Problem::AsymmetricAdjacency { .. } => c.asymmetric_adjacencies += 1,
            }
        }
        c
    }

    /// A one-line summary: `"valid"` or the counts of each kind found.
    #[must_use]
    pub fn summary(&self) -> String {
        if self.is_valid() {
            return "valid".into();
        }
        let c = self.counts();
        let parts: Vec<String> = [
            (c.non_finite_points, "non-finite points"),
            (c.out_of_range_ids, "out-of-range point ids"),
            (c.degenerate_cells, "degenerate cells"),
            (c.inverted_cells, "inverted cells"),
            (c.non_manifold_faces, "non-manifold faces"),
            (c.asymmetric_adjacencies, "asymmetric adjacencies"),
        ]
        .iter()
        .filter(|(n, _)| *n > 0)
        .map(|(n, s)| format!("{n} {s}"))
        .collect();
        parts.join(", ")
    }
}

/// Problem counts per kind.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
#[allow(missing_docs)]
pub struct Counts {
    pub non_finite_points: usize,
    pub out_of_range_ids: usize,
    pub degenerate_cells: usize,
    pub inverted_cells: usize,
    pub non_manifold_faces: usize,
    pub asymmetric_adjacencies: usize,
}

fn non_finite(points: &[[f64; 3]], out: &mut Vec<Problem>) {
    out.extend(
        points
            .iter()
            .enumerate()
            .filter(|(_, p)| !p.iter().all(|c| c.is_finite()))
            .map(|(i, _)| Problem::NonFinitePoint(i)),
    );
}

/// Checks raw points and cells: non-finite points, out-of-range ids, zero-volume and
/// inverted cells. Adjacency problems need a mesh: see [`validate_mesh`].
#[must_use]
pub fn validate_parts(points: &[[f64; 3]], cells: &[[u32; 4]]) -> Report {
    let mut problems = Vec::new();
    non_finite(points, &mut problems);
    let np = points.len();
    let mut bad_ids = vec![false; cells.len()];
    for (ci, c) in cells.iter().enumerate() {
        for &v in c {
            if v as usize >= np {
                problems.push(Problem::PointOutOfRange { cell: ci, point: v });
                bad_ids[ci] = true;
            }
        }
    }
    let signs: Vec<Option<Orientation>> = cells
        .par_iter()
        .zip(bad_ids.par_iter())
        .map(|(c, &bad)| (!bad).then(|| orient3d_cell(points, *c)))
        .collect();
    for (i, s) in signs.iter().enumerate() {
        match s {
            Some(Orientation::Zero) => problems.push(Problem::DegenerateCell(CellId(i as u32))),
            Some(Orientation::Negative) => problems.push(Problem::Inverted(CellId(i as u32))),
            _ => {}
        }
    }
    Report { problems }
}

fn orient3d_cell(points: &[[f64; 3]], c: [u32; 4]) -> Orientation {
    let [a, b, cc, d] = c.map(|v| points[v as usize]);
    orient3d(a, b, cc, d)
}

/// Checks a mesh: non-finite points, degenerate cells, faces shared by more than two cells
/// and adjacency symmetry. Builds the adjacency if it is not built yet.
#[must_use]
pub fn validate_mesh(mesh: &TetMesh) -> Report {
    let mut problems = Vec::new();
    non_finite(mesh.points(), &mut problems);
    problems.extend(
        mesh.degenerate_cells()
            .iter()
            .map(|&c| Problem::DegenerateCell(c)),
    );
    let adj = mesh.adjacency();
    problems.extend(
        adj.non_manifold_faces()
            .iter()
            .map(|&f| Problem::NonManifoldFace(f)),
    );
    let asym: Vec<Problem> = (0..mesh.num_cells())
        .into_par_iter()
        .with_min_len(4096)
        .flat_map_iter(|ci| {
            let a = CellId(ci as u32);
            adj.neighbors(a)
                .into_iter()
                .flatten()
                .filter(move |&b| !adj.neighbors(b).contains(&Some(a)))
                .map(move |b| Problem::AsymmetricAdjacency { a, b })
                .collect::<Vec<_>>()
        })
        .collect();
    problems.extend(asym);
    Report { problems }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_every_kind_of_problem() {
        let pts = vec![
            [0., 0., 0.],
            [1., 0., 0.],
            [0., 1., 0.],
            [0., 0., 1.],
            [f64::NAN, 0., 0.],
            [1., 1., 0.],
        ];
        let cells = vec![[0, 1, 2, 3], [1, 0, 2, 3], [0, 1, 2, 5], [0, 1, 2, 9]];
        let r = validate_parts(&pts, &cells);
        let c = r.counts();
        assert_eq!(c.non_finite_points, 1);
        assert_eq!(c.out_of_range_ids, 1);
        assert_eq!(c.degenerate_cells, 1);
        assert_eq!(c.inverted_cells, 1);
        assert!(!r.is_valid());
        assert!(r.summary().contains("1 degenerate cells"));
    }
}
