//! Closed (or nearly closed) triangle surfaces: inside/outside by the generalized winding
//! number, distances, fill points and the carving of a tetrahedralization.
//!
//! This is what `tetvis delaunay SURFACE --fill N --carve` needs:
//! 1. [`Surface::from_dataset`] turns what a file held into triangles;
//! 2. [`WindingNumber::new`] builds a bounding volume hierarchy over them, used for both the
//!    winding number and distances;
//! 3. [`fill_points`] draws N points strictly inside, away from the surface;
//! 4. after the surface points and the fill points are tetrahedralized, [`carve_mask`] keeps
//!    the cells whose centroid is inside, and [`WindingNumber::signed_distances`] gives the
//!    `distance` point field.
//!
//! # Conventions
//! - **Winding number** w(q) = Σ Ω_t(q) / 4π over the triangles t, Ω_t the signed solid
//!   angle of t seen from q, positive when q sees the triangle counter-clockwise, that is
//!   from behind its right-hand normal. So w = 1 inside a closed surface whose normals point
//!   **out**, w = 0 outside, and w = −1 inside a surface whose normals point **in**; a small
//!   hole changes w by about its solid angle only. On the surface itself w is undefined (about
//!   ±½).
//! - **Inside** means |w| ≥ ½ ([`WindingNumber::is_inside`]), so inward-oriented surfaces
//!   work unchanged; [`Surface::orient_outward`] flips one whose enclosed volume is negative
//!   when the sign of w matters to a caller.
//! - **Signed distance** is the Euclidean distance to the nearest triangle, **negative
//!   inside** (|w| ≥ ½) and positive outside (the usual SDF convention); 0 on the surface.
//!
//! # Example
//! ```
//! use tetvis_mesh::surface::{carve_mask, fill_points, Surface, WindingNumber};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/core/tet.stl");
//! let surface = Surface::from_dataset(&tetvis_mesh::io::read(path.as_ref())?)?;
//! assert_eq!(surface.triangles().len(), 4);
//! let wn = WindingNumber::new(&surface);
//! assert!((wn.at([0.1, 0.1, 0.1]) - 1.0).abs() < 1e-12);
//! assert!(wn.signed_distance([0.1, 0.1, 0.1]) < 0.0);
//!
//! let fill = fill_points(&surface, &wn, 10, 7)?;
//! assert!(fill.iter().all(|&p| wn.is_inside(p)));
//!
//! // A tetrahedralization of surface + fill points would come here; one cell for the sketch.
//! let mut points = surface.points().to_vec();
//! points.extend_from_slice(&fill);
//! let keep = carve_mask(&wn, &points, &[[0, 1, 2, 3]]);
//! assert_eq!(keep, vec![true]);
//! let distance = wn.signed_distances(&points);
//! assert!(distance[..4].iter().all(|&d| d == 0.0));
//! # Ok(())
//! # }
//! ```

mod bvh;
mod carve;
mod distance;
mod fill;
mod winding;

#[cfg(test)]
mod tests;

use std::collections::HashMap;

use rayon::prelude::*;

use crate::cells::{CellType, MixedMesh};
use crate::error::MeshError;
use crate::ids::FACE_VERTICES;
use crate::io::Dataset;
use crate::predicates::{collinear, orient3d, Orientation};
use crate::tetmesh::{Bounds, TetMesh};
use crate::topology::Adjacency;
use crate::vector::{cross, dot, norm, sub};

pub use carve::{carve_mask, carve_tet_mesh, distance_field};
pub use distance::Closest;
pub use fill::{
    fill_clearance, fill_points, fill_points_with, FillOptions, DEFAULT_CLEARANCE, MAX_FILL_POINTS,
};
pub use winding::{WindingNumber, DEFAULT_BETA};

/// An error in building a [`Surface`] or in using one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SurfaceError {
    /// The data set holds no surface cells and no solid cells to take the boundary of.
    #[error("no surface: {0}")]
    NoSurface(String),
    /// Every triangle was degenerate (zero area, decided exactly) or a repeat.
    #[error("all {triangles} triangles are degenerate (zero area) or repeated")]
    AllDegenerate {
        /// How many triangles there were.
        triangles: usize,
    },
    /// A triangle names a point that does not exist.
    #[error("triangle {triangle} refers to point {point}, but there are only {num_points} points")]
    PointOutOfRange {
        /// The triangle, in the input's numbering.
        triangle: usize,
        /// The bad point id.
        point: u32,
        /// How many points there are.
        num_points: usize,
    },
    /// A point that a triangle uses has a NaN or infinite coordinate.
    #[error("point {point} has a non-finite coordinate")]
    NonFinitePoint {
        /// The point, in the input's numbering.
        point: usize,
    },
    /// The input mesh is not valid (bad connectivity, too large, …).
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// An option is out of its range.
    #[error("bad option: {0}")]
    BadOption(String),
    /// [`fill_points`] was given a [`WindingNumber`] built from another surface.
    #[error("the winding number was built from another surface ({built} triangles, not {given})")]
    Mismatch {
        /// Triangles of the surface the winding number was built from.
        built: usize,
        /// Triangles of the surface given.
        given: usize,
    },
    /// [`fill_points`] could not find enough points inside within its attempt budget.
    #[error(
        "found only {found} of {wanted} fill points in {attempts} tries: the surface encloses \
         too little volume (is it closed?) or the clearance {clearance} is too large for it"
    )]
    FillFailed {
        /// Points asked for.
        wanted: usize,
        /// Points found before giving up.
        found: usize,
        /// Candidates tried.
        attempts: u64,
        /// The clearance used (a length).
        clearance: f64,
    },
}

/// What [`Surface`] construction dropped on purpose.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Skipped {
    /// Triangles of zero area (collinear corners, decided exactly, or a repeated vertex).
    pub degenerate: usize,
    /// Triangles with the same three vertices in the same cyclic order as an earlier one
    /// (they would count twice in the winding number). Opposite copies cancel and are kept.
    pub repeated: usize,
    /// Points merged into an earlier point with bitwise equal coordinates.
    pub merged_points: usize,
}

/// A triangle surface: points and triangles, every triangle of non-zero area and every point
/// used by some triangle, all coordinates finite.
///
/// Construction ([`Surface::new`], [`Surface::from_dataset`]) keeps only the points that
/// triangles use, in their input order, merges points with bitwise equal coordinates (−0 and
/// +0 are equal) into the first of them, and drops zero-area and repeated triangles
/// ([`Skipped`]); [`Surface::source_points`] maps every point back to the input.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    points: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    source: Vec<u32>,
    skipped: Skipped,
    bounds: Bounds,
    mean_edge: f64,
}

const NONE: u32 = u32::MAX;

impl Surface {
    /// Makes a surface from points and triangles (see the type's docs for the clean-up).
    ///
    /// # Errors
    /// [`SurfaceError::PointOutOfRange`], [`SurfaceError::NonFinitePoint`] (only points that
    /// a triangle uses are checked), [`SurfaceError::NoSurface`] without triangles,
    /// [`SurfaceError::AllDegenerate`] when none is left, [`MeshError::TooLarge`] past
    /// 2³² − 2 points.
    pub fn new(points: &[[f64; 3]], triangles: &[[u32; 3]]) -> Result<Self, SurfaceError> {
        if let Some((t, &p)) = triangles.iter().enumerate().find_map(|(t, tri)| {
            tri.iter()
                .find(|&&p| p as usize >= points.len())
                .map(|p| (t, p))
        }) {
            return Err(SurfaceError::PointOutOfRange {
                triangle: t,
                point: p,
                num_points: points.len(),
            });
        }
        Self::assemble(points, triangles)
    }

    /// The surface a data set holds.
    ///
    /// - A mesh with solid cells (tetrahedra, hexahedra, … of any order): the boundary of the
    ///   solid part, as the faces of its tetrahedral decomposition ([`crate::cells`]) that
    ///   have no neighbour, oriented outward. Surface cells in the same mesh are ignored.
    /// - A mesh without solid cells: its surface cells, as triangles. Triangles are kept;
    ///   quads, pixels and polygons are fanned from their first vertex; triangle strips are
    ///   split into their triangles (every other one reversed, so the strip's orientation is
    ///   kept); quadratic surface cells keep their corners.
    /// - A grid: the boundary of its hexahedra, or the quads of a 2D grid.
    ///
    /// Points, lines and vertices are ignored; then the clean-up of [`Surface::new`] applies.
    ///
    /// # Errors
    /// [`SurfaceError::NoSurface`], naming what the data set holds, when there is no surface
    /// or solid cell; [`SurfaceError::Mesh`] when the mesh is not valid; otherwise as
    /// [`Surface::new`].
    pub fn from_dataset(d: &Dataset) -> Result<Self, SurfaceError> {
        match d {
            Dataset::Unstructured(m) => Self::from_mixed(m),
            Dataset::Grid(g) => Self::from_mixed(&g.to_mixed()?),
        }
    }

    /// The surface of a mixed mesh (see [`Surface::from_dataset`]).
    ///
    /// # Errors
    /// As [`Surface::from_dataset`].
    pub fn from_mixed(m: &MixedMesh) -> Result<Self, SurfaceError> {
        m.check()?;
        if m.types.iter().any(|t| t.dimension() == 3) {
            let (mut tets, _, _) = m.to_tets()?;
            tets.par_iter_mut().with_min_len(4096).for_each(|c| {
                let [a, b, cc, d] = c.map(|v| m.points[v as usize]);
                if orient3d(a, b, cc, d) == Orientation::Negative {
                    c.swap(0, 1);
                }
            });
            let adjacency = Adjacency::build(&tets, m.points.len());
            let tris = boundary_triangles(&tets, &adjacency);
            return Self::assemble(&m.points, &tris);
        }
        let mut tris = Vec::new();
        for (i, &t) in m.types.iter().enumerate() {
            surface_cell_triangles(t, m.cell(i), &mut tris);
        }
        if tris.is_empty() {
            return Err(SurfaceError::NoSurface(describe(m)));
        }
        Self::assemble(&m.points, &tris)
    }

    /// The boundary of a tetrahedral mesh: its faces without a neighbour, oriented outward
    /// (non-manifold faces are left out).
    ///
    /// # Errors
    /// [`SurfaceError::NoSurface`] for a mesh without cells; otherwise as [`Surface::new`].
    pub fn from_tet_mesh(mesh: &TetMesh) -> Result<Self, SurfaceError> {
        if mesh.num_cells() == 0 {
            return Err(SurfaceError::NoSurface(format!(
                "a tetrahedral mesh of {} points and no cells",
                mesh.num_points()
            )));
        }
        let tris = boundary_triangles(mesh.cells(), mesh.adjacency());
        Self::assemble(mesh.points(), &tris)
    }

    /// Cleans up triangles whose ids are known to be in range (see the type's docs).
    fn assemble(points: &[[f64; 3]], raw: &[[u32; 3]]) -> Result<Self, SurfaceError> {
        if raw.is_empty() {
            return Err(SurfaceError::NoSurface("no triangles".into()));
        }
        if points.len() as u64 >= u64::from(NONE - 1) {
            return Err(MeshError::TooLarge {
                what: "points",
                count: points.len() as u64,
                max: u64::from(NONE - 2),
            }
            .into());
        }
        if raw.len() as u64 >= u64::from(NONE) {
            return Err(MeshError::TooLarge {
                what: "triangles",
                count: raw.len() as u64,
                max: u64::from(NONE - 1),
            }
            .into());
        }
        // Merge bitwise-equal points, in ascending input order (the first one represents).
        let mut used = vec![false; points.len()];
        raw.iter().flatten().for_each(|&p| used[p as usize] = true);
        let mut merged = vec![NONE; points.len()];
        let mut reps: Vec<u32> = Vec::new();
        let mut seen: HashMap<[u64; 3], u32> = HashMap::new();
        for (i, p) in points.iter().enumerate() {
            if !used[i] {
                continue;
            }
            if p.iter().any(|c| !c.is_finite()) {
                return Err(SurfaceError::NonFinitePoint { point: i });
            }
            // Adding 0.0 turns −0 into +0, so the two zeros merge.
            let key = p.map(|c| (c + 0.0).to_bits());
            let next = reps.len() as u32;
            let id = *seen.entry(key).or_insert(next);
            if id == next {
                reps.push(i as u32);
            }
            merged[i] = id;
        }
        drop(seen);
        let merged_points = used.iter().filter(|&&u| u).count() - reps.len();
        // Drop degenerate triangles (exact collinearity) and same-orientation repeats.
        let tris: Vec<[u32; 3]> = raw.iter().map(|t| t.map(|p| merged[p as usize])).collect();
        let keep: Vec<bool> = tris
            .par_iter()
            .with_min_len(4096)
            .map(|&[a, b, c]| {
                a != b && b != c && a != c && {
                    let p = |v: u32| points[reps[v as usize] as usize];
                    !collinear(p(a), p(b), p(c))
                }
            })
            .collect();
        let degenerate = keep.iter().filter(|&&k| !k).count();
        let mut keyed: Vec<([u32; 3], u32)> = tris
            .iter()
            .enumerate()
            .filter(|&(i, _)| keep[i])
            .map(|(i, &t)| (rotate_min_first(t), i as u32))
            .collect();
        keyed.par_sort_unstable();
        let mut repeat = vec![false; tris.len()];
        for w in keyed.windows(2) {
            if w[0].0 == w[1].0 {
                repeat[w[1].1 as usize] = true;
            }
        }
        drop(keyed);
        let repeated = repeat.iter().filter(|&&r| r).count();
        let kept: Vec<[u32; 3]> = tris
            .iter()
            .enumerate()
            .filter(|&(i, _)| keep[i] && !repeat[i])
            .map(|(_, &t)| t)
            .collect();
        if kept.is_empty() {
            return Err(SurfaceError::AllDegenerate {
                triangles: raw.len(),
            });
        }
        // Keep only the points that the remaining triangles use, in input order.
        let mut new_id = vec![NONE; reps.len()];
        kept.iter().flatten().for_each(|&v| new_id[v as usize] = 0);
        let mut source = Vec::new();
        for (v, slot) in new_id.iter_mut().enumerate() {
            if *slot == 0 {
                *slot = source.len() as u32;
                source.push(reps[v]);
            }
        }
        let points: Vec<[f64; 3]> = source.iter().map(|&i| points[i as usize]).collect();
        let triangles: Vec<[u32; 3]> = kept.iter().map(|t| t.map(|v| new_id[v as usize])).collect();
        let bounds = match Bounds::of(&points) {
            Some(b) => b,
            None => return Err(SurfaceError::NoSurface("no finite point".into())),
        };
        let mean_edge = mean_edge_length(&points, &triangles);
        Ok(Self {
            points,
            triangles,
            source,
            skipped: Skipped {
                degenerate,
                repeated,
                merged_points,
            },
            bounds,
            mean_edge,
        })
    }

    /// The points (every one used by a triangle).
    #[must_use]
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// The triangles, as point ids.
    #[must_use]
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// For each point, the id of the input point it came from (the first of merged ones).
    #[must_use]
    pub fn source_points(&self) -> &[u32] {
        &self.source
    }

    /// What construction dropped.
    #[must_use]
    pub fn skipped(&self) -> Skipped {
        self.skipped
    }

    /// The bounding box of the points.
    #[must_use]
    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// The corners of triangle `t`.
    ///
    /// # Panics
    /// If `t` is out of range.
    #[must_use]
    pub fn triangle_points(&self, t: usize) -> [[f64; 3]; 3] {
        self.triangles[t].map(|v| self.points[v as usize])
    }

    /// The mean length of the triangles' sides: the sum of the three side lengths of every
    /// triangle, divided by three times the triangle count (an edge shared by two triangles
    /// counts twice, so a closed surface gives its mean edge length).
    #[must_use]
    pub fn mean_edge_length(&self) -> f64 {
        self.mean_edge
    }

    /// The signed volume enclosed, Σ det[a − o, b − o, c − o] / 6 over the triangles (o the
    /// centre of the bounding box): positive for a closed surface oriented outward, negative
    /// for one oriented inward, and only indicative for an open one.
    #[must_use]
    pub fn signed_volume(&self) -> f64 {
        let o = centre(&self.bounds);
        let six: f64 = self
            .triangles
            .par_iter()
            .with_min_len(4096)
            .map(|t| {
                let [a, b, c] = t.map(|v| sub(self.points[v as usize], o));
                dot(a, cross(b, c))
            })
            .collect::<Vec<f64>>()
            .iter()
            .sum();
        six / 6.0
    }

    /// Reverses every triangle when [`Surface::signed_volume`] is negative, so that a closed
    /// surface oriented inward becomes oriented outward (w = +1 inside). All triangles flip
    /// together, so nested shells keep their relative orientation; inconsistently oriented
    /// triangles are not repaired. Returns whether it flipped.
    pub fn orient_outward(&mut self) -> bool {
        let flip = self.signed_volume() < 0.0;
        if flip {
            self.reverse();
        }
        flip
    }

    /// Reverses the orientation of every triangle.
    pub fn reverse(&mut self) {
        self.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }

    /// The number of edges that only one triangle uses: 0 for a closed surface, the length of
    /// the holes' rims otherwise.
    #[must_use]
    pub fn boundary_edges(&self) -> usize {
        let mut edges: Vec<(u32, u32)> = self
            .triangles
            .iter()
            .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        edges.par_sort_unstable();
        let mut n = 0;
        let mut i = 0;
        while i < edges.len() {
            let mut j = i + 1;
            while j < edges.len() && edges[j] == edges[i] {
                j += 1;
            }
            n += usize::from(j - i == 1);
            i = j;
        }
        n
    }
}

/// The outward triangles of the faces without a neighbour.
fn boundary_triangles(cells: &[[u32; 4]], adjacency: &Adjacency) -> Vec<[u32; 3]> {
    adjacency
        .boundary_faces()
        .iter()
        .map(|f| {
            let c = cells[f.cell.index()];
            FACE_VERTICES[f.local as usize].map(|l| c[l])
        })
        .collect()
}

/// Appends the triangles of one surface cell (nothing for other cells).
fn surface_cell_triangles(t: CellType, v: &[u32], out: &mut Vec<[u32; 3]>) {
    use CellType::*;
    let fan = |corners: &[u32], out: &mut Vec<[u32; 3]>| {
        for j in 1..corners.len().saturating_sub(1) {
            out.push([corners[0], corners[j], corners[j + 1]]);
        }
    };
    match t {
        Triangle | QuadraticTriangle | BiquadraticTriangle => fan(&v[..3], out),
        Quad | QuadraticQuad | BiquadraticQuad | QuadraticLinearQuad => fan(&v[..4], out),
        Pixel => fan(&[v[0], v[1], v[3], v[2]], out),
        Polygon => fan(v, out),
        QuadraticPolygon => fan(&v[..v.len() / 2], out),
        TriangleStrip => {
            for i in 0..v.len().saturating_sub(2) {
                out.push(if i % 2 == 0 {
                    [v[i], v[i + 1], v[i + 2]]
                } else {
                    [v[i], v[i + 2], v[i + 1]]
                });
            }
        }
        _ => {}
    }
}

/// "12 points and 3 cells (line ×2, vertex ×1)", for [`SurfaceError::NoSurface`].
fn describe(m: &MixedMesh) -> String {
    let counts: Vec<String> = m
        .type_counts()
        .iter()
        .map(|(t, n)| format!("{t} ×{n}"))
        .collect();
    let cells = if counts.is_empty() {
        "no cells".to_string()
    } else {
        format!("{} cells ({})", m.num_cells(), counts.join(", "))
    };
    format!(
        "the data set has {} points and {cells}; a surface needs triangles, quads, polygons, \
         triangle strips or solid cells",
        m.points.len()
    )
}

/// The cyclic rotation of `t` that starts at its smallest id.
fn rotate_min_first(t: [u32; 3]) -> [u32; 3] {
    let [a, b, c] = t;
    if a <= b && a <= c {
        [a, b, c]
    } else if b <= c {
        [b, c, a]
    } else {
        [c, a, b]
    }
}

fn mean_edge_length(points: &[[f64; 3]], triangles: &[[u32; 3]]) -> f64 {
    let total: f64 = triangles
        .par_iter()
        .with_min_len(4096)
        .map(|t| {
            let [a, b, c] = t.map(|v| points[v as usize]);
            norm(sub(b, a)) + norm(sub(c, b)) + norm(sub(a, c))
        })
        .collect::<Vec<f64>>()
        .iter()
        .sum();
    total / (3.0 * triangles.len() as f64)
}

fn centre(b: &Bounds) -> [f64; 3] {
    [0, 1, 2].map(|a| 0.5 * (b.min[a] + b.max[a]))
}
