//! `check_delaunay`: an exact verifier of Delaunay tetrahedralizations.
//!
//! [`check_delaunay`] decides, with the exact predicates of [`crate::predicates`] only, whether
//! a mesh is *the* Delaunay tetrahedralization of its points under the symbolic perturbation
//! the triangulator uses ([`predicates::insphere_sos`]):
//!
//! 1. **Orientation**: every cell is positively oriented (`orient3d` Positive). A [`TetMesh`]
//!    re-orients inverted cells when it is built and keeps flat ones, so the report counts
//!    flat cells, cells still negative, and the cells that were inverted in the file
//!    ([`TetMesh::num_reoriented`]); all three are violations.
//! 2. **Adjacency**: symmetric (the neighbour of a neighbour across the same three vertices
//!    is the cell itself) and manifold (no face shared by three or more cells).
//! 3. **Local Delaunay**: for every interior face shared by t₁ and t₂, the vertex of t₂
//!    opposite the face is not inside the circumsphere of t₁ by `insphere_sos`, and vice
//!    versa. Faces whose five points are exactly co-spherical (plain `insphere` is On) and
//!    that the perturbation resolves the right way are counted, not flagged: on lattices
//!    most faces are.
//! 4. **Hull**: the boundary faces form a closed, consistently oriented surface (every
//!    boundary edge in exactly two boundary faces, once in each direction) that is locally
//!    convex at every edge: the far vertex of the other face is not strictly outside this
//!    face's plane, and when it is on the plane it lies across the edge (not folded back).
//! 5. **Connected**: the cells form one component through their faces. With 4, a closed,
//!    connected, locally convex surface bounds a convex body: the hull.
//! 6. **Points**: every point is a vertex of some cell. A point that exactly repeats the
//!    coordinates of a vertex is a duplicate (counted, not a violation, since a Delaunay
//!    tetrahedralization merges it); two *vertices* at the same coordinates are a violation.
//!    Non-finite points are violations.
//! 7. **Euler characteristic**: V − E + F − T = 1, that of a ball (V counts the vertices used
//!    by cells).
//!
//! Locally Delaunay faces, positive cells and a convex hull make a tetrahedralization
//! Delaunay (Delaunay's lemma) when the cells tile the hull; the report also gives the sum of
//! the cell volumes and the hull volume (divergence theorem over the boundary faces), whose
//! agreement confirms the tiling (floating-point statistics, never a decision).
//!
//! The checks run in parallel over fixed chunks of cells and are merged in cell order: the
//! report, examples and volumes included, is the same at any thread count.
//!
//! [`brute_force`] computes the Delaunay tetrahedralization by its definition, for small
//! point sets: an oracle for tests.

use std::fmt;

use rayon::prelude::*;

use crate::ids::{CellId, FaceId, FACE_VERTICES};
use crate::predicates::{
    self, insphere_positive_sos, orient2d, orient3d_with, Exactness, Orientation, Sphere,
};
use crate::tetmesh::TetMesh;
use crate::topology::VertexCells;

/// At most this many examples are kept for each kind of finding.
pub const MAX_EXAMPLES: usize = 10;

/// Cells per parallel work item. Fixed, so that the merge order (and the rounding of the
/// volume sum) does not depend on the thread count.
const CHUNK: usize = 4096;

/// How many findings of one kind there are, and the first [`MAX_EXAMPLES`] of them (in cell,
/// edge or point order).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Findings<T> {
    /// How many there are.
    pub count: usize,
    /// The first few.
    pub examples: Vec<T>,
}

impl<T> Default for Findings<T> {
    fn default() -> Self {
        Self {
            count: 0,
            examples: Vec::new(),
        }
    }
}

impl<T> Findings<T> {
    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    fn push(&mut self, x: T) {
        self.count += 1;
        if self.examples.len() < MAX_EXAMPLES {
            self.examples.push(x);
        }
    }

    /// Appends `other`, found after `self`.
    fn append(&mut self, other: Self) {
        self.count += other.count;
        let room = MAX_EXAMPLES.saturating_sub(self.examples.len());
        self.examples.extend(other.examples.into_iter().take(room));
    }
}

/// A cell and its vertices.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct CellExample {
    /// The cell.
    pub cell: u32,
    /// Its vertices, as stored in the mesh.
    pub vertices: [u32; 4],
}

/// A face whose neighbour does not see the cell back across the same three vertices.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct AsymmetricFace {
    /// The cell.
    pub cell: u32,
    /// The face: the local index of the vertex opposite it.
    pub local: u8,
    /// The neighbour named across that face.
    pub neighbor: u32,
}

/// A face shared by more than two cells.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct NonManifoldFace {
    /// Its vertices, ascending.
    pub face: [u32; 3],
    /// How many cells share it.
    pub cells: usize,
}

/// An interior face that is not locally Delaunay.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct NonDelaunayFace {
    /// The two cells sharing the face (the smaller id first).
    pub cells: [u32; 2],
    /// The face's vertices, ascending.
    pub face: [u32; 3],
    /// The vertex of each cell opposite the face: `opposite[1]` is inside the circumsphere
    /// of `cells[0]`, and `opposite[0]` inside that of `cells[1]`.
    pub opposite: [u32; 2],
    /// The five points are exactly co-spherical: the face is a tie that the perturbation
    /// resolves the other way (the other diagonal configuration is the Delaunay one).
    pub cospherical: bool,
}

/// A hull edge that is not in exactly two boundary faces of opposite orientation.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct OpenEdge {
    /// The edge's vertices, ascending.
    pub edge: [u32; 2],
    /// How many boundary faces contain it.
    pub faces: usize,
    /// It is in two boundary faces that run along it the same way (their cells lie on one
    /// side, overlapping).
    pub same_orientation: bool,
}

/// A hull edge where the hull is not convex.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct ReflexEdge {
    /// The edge's vertices, ascending.
    pub edge: [u32; 2],
    /// One boundary face on the edge, with its outward orientation.
    pub face: [u32; 3],
    /// The vertex of the other boundary face on the edge that is not on the edge: it lies
    /// strictly outside `face`'s plane, or on it but folded back over `face`.
    pub far: u32,
    /// `far` is on the plane of `face` (a fold), not strictly outside it.
    pub coplanar: bool,
}

/// A point with the same coordinates as another.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct DuplicatePoint {
    /// The point.
    pub point: u32,
    /// The point it repeats: the lowest-numbered vertex at those coordinates (or the
    /// lowest-numbered point when none is a vertex).
    pub same_as: u32,
}

/// The counts of the Euler characteristic V − E + F − T.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct Euler {
    /// Points used by at least one cell.
    pub vertices: usize,
    /// Distinct edges of the cells.
    pub edges: usize,
    /// Distinct faces of the cells.
    pub faces: usize,
    /// Cells.
    pub cells: usize,
}

impl Euler {
    /// V − E + F − T: 1 for a tetrahedralized ball.
    #[must_use]
    pub fn characteristic(&self) -> i64 {
        let i = |n: usize| i64::try_from(n).unwrap_or(i64::MAX);
        i(self.vertices) - i(self.edges) + i(self.faces) - i(self.cells)
    }
}

/// What [`check_delaunay`] found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DelaunayReport {
    /// Points in the mesh.
    pub num_points: usize,
    /// Cells in the mesh.
    pub num_cells: usize,
    /// Points with a NaN or infinite coordinate (violation).
    pub non_finite_points: Findings<u32>,
    /// Cells that were negatively oriented in the input and re-oriented when the mesh was
    /// built ([`TetMesh::num_reoriented`]; violation, without examples: the mesh does not
    /// keep which).
    pub inverted_in_file: usize,
    /// Cells whose four points are coplanar (violation).
    pub flat_cells: Findings<CellExample>,
    /// Cells that are negatively oriented in the mesh (violation; never in a [`TetMesh`]).
    pub inverted_cells: Findings<CellExample>,
    /// Faces whose adjacency is not symmetric (violation).
    pub asymmetric_faces: Findings<AsymmetricFace>,
    /// Faces shared by more than two cells (violation).
    pub non_manifold_faces: Findings<NonManifoldFace>,
    /// Faces shared by two cells.
    pub interior_faces: usize,
    /// Interior faces that are not locally Delaunay by `insphere_sos` (violation).
    pub non_delaunay_faces: Findings<NonDelaunayFace>,
    /// Interior faces whose five points are exactly co-spherical, resolved (correctly) by the
    /// symbolic perturbation.
    pub cospherical_faces: usize,
    /// Faces on the boundary (no neighbour).
    pub boundary_faces: usize,
    /// Boundary edges not in exactly two boundary faces of opposite orientation (violation).
    pub open_hull_edges: Findings<OpenEdge>,
    /// Boundary edges where the hull is not convex (violation).
    pub reflex_hull_edges: Findings<ReflexEdge>,
    /// Connected components of cells through shared faces (anything but 1 is a violation).
    pub components: usize,
    /// Points that are no cell's vertex, not counting duplicates (violation).
    pub unused_points: Findings<u32>,
    /// Vertices at the same coordinates as a lower-numbered vertex (violation).
    pub coincident_vertices: Findings<DuplicatePoint>,
    /// Unused points at the same coordinates as a vertex or another point (not a violation).
    pub duplicate_points: Findings<DuplicatePoint>,
    /// The Euler characteristic's counts (anything but 1 is a violation).
    pub euler: Euler,
    /// The sum of the cells' signed volumes.
    pub volume: f64,
    /// The volume enclosed by the boundary faces (divergence theorem).
    pub hull_volume: f64,
}

impl DelaunayReport {
    /// Every kind of violation found, with its count, in the order of the checks; empty for a
    /// Delaunay tetrahedralization.
    #[must_use]
    pub fn violations(&self) -> Vec<(&'static str, usize)> {
        let chi = self.euler.characteristic();
        let components = match self.components {
            0 => 1,
            n => n - 1,
        };
        [
            ("non-finite points", self.non_finite_points.count),
            ("cells inverted in the file", self.inverted_in_file),
            ("flat cells", self.flat_cells.count),
            ("inverted cells", self.inverted_cells.count),
            ("asymmetric adjacencies", self.asymmetric_faces.count),
            ("non-manifold faces", self.non_manifold_faces.count),
            ("non-Delaunay faces", self.non_delaunay_faces.count),
            ("open hull edges", self.open_hull_edges.count),
            ("reflex hull edges", self.reflex_hull_edges.count),
            (
                if self.components == 0 {
                    "no cells"
                } else {
                    "extra components"
                },
                if self.components == 1 { 0 } else { components },
            ),
            ("unused points", self.unused_points.count),
            ("coincident vertices", self.coincident_vertices.count),
            (
                "Euler characteristic not 1",
                usize::from(chi != 1 && self.components != 0),
            ),
        ]
        .into_iter()
        .filter(|&(_, n)| n > 0)
        .collect()
    }

    /// Whether the mesh is the Delaunay tetrahedralization of its points: no violation.
    #[must_use]
    pub fn is_delaunay(&self) -> bool {
        self.violations().is_empty()
    }

    /// |Σ cell volumes − hull volume| / |hull volume| (0 when both are 0; infinite when only
    /// the hull volume is).
    #[must_use]
    pub fn volume_relative_difference(&self) -> f64 {
        let d = (self.volume - self.hull_volume).abs();
        if d == 0.0 {
            0.0
        } else {
            d / self.hull_volume.abs()
        }
    }
}

fn mark(ok: bool) -> char {
    if ok {
        '✓'
    } else {
        '✗'
    }
}

fn ids<const N: usize>(v: [u32; N]) -> String {
    v.map(|x| x.to_string()).join(" ")
}

/// Writes the examples of a finding, indented, and "…" when there are more.
fn examples<T>(
    f: &mut fmt::Formatter<'_>,
    findings: &Findings<T>,
    show: impl Fn(&T) -> String,
) -> fmt::Result {
    for e in &findings.examples {
        writeln!(f, "      {}", show(e))?;
    }
    if findings.count > findings.examples.len() {
        writeln!(
            f,
            "      ... and {} more",
            findings.count - findings.examples.len()
        )?;
    }
    Ok(())
}

impl fmt::Display for DelaunayReport {
    /// A multi-line summary: one line per check with ✓ or ✗, counts and a few examples, then
    /// the volumes and the verdict.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} points, {} cells, {} interior and {} boundary faces",
            self.num_points, self.num_cells, self.interior_faces, self.boundary_faces
        )?;
        let nf = &self.non_finite_points;
        if !nf.is_empty() {
            writeln!(f, "  ✗ points finite     {} non-finite", nf.count)?;
            examples(f, nf, |p| format!("point {p}"))?;
        }
        let orient_ok = self.inverted_in_file == 0
            && self.flat_cells.is_empty()
            && self.inverted_cells.is_empty();
        if orient_ok {
            writeln!(f, "  ✓ orientation       every cell positive")?;
        } else {
            writeln!(
                f,
                "  ✗ orientation       {} flat, {} inverted, {} inverted in the file (re-oriented on load)",
                self.flat_cells.count, self.inverted_cells.count, self.inverted_in_file
            )?;
            let cell = |what: &'static str| {
                move |c: &CellExample| format!("cell {} ({}) {what}", c.cell, ids(c.vertices))
            };
            examples(f, &self.flat_cells, cell("is flat"))?;
            examples(f, &self.inverted_cells, cell("is inverted"))?;
        }
        let (asym, nm) = (&self.asymmetric_faces, &self.non_manifold_faces);
        writeln!(
            f,
            "  {} adjacency         {} asymmetric, {} non-manifold faces",
            mark(asym.is_empty() && nm.is_empty()),
            asym.count,
            nm.count
        )?;
        examples(f, asym, |a| {
            format!(
                "cell {} sees cell {} across face {}, but not back",
                a.cell, a.neighbor, a.local
            )
        })?;
        examples(f, nm, |n| {
            format!("face ({}) is shared by {} cells", ids(n.face), n.cells)
        })?;
        let nd = &self.non_delaunay_faces;
        writeln!(
            f,
            "  {} locally Delaunay  {} of {} interior faces violate; {} co-spherical faces resolved by the perturbation",
            mark(nd.is_empty()),
            nd.count,
            self.interior_faces,
            self.cospherical_faces
        )?;
        examples(f, nd, |d| {
            format!(
                "face ({}) of cells {} and {}: vertex {} is inside the sphere of cell {}{}",
                ids(d.face),
                d.cells[0],
                d.cells[1],
                d.opposite[1],
                d.cells[0],
                if d.cospherical {
                    " (co-spherical, perturbed inside)"
                } else {
                    ""
                }
            )
        })?;
        let (open, reflex) = (&self.open_hull_edges, &self.reflex_hull_edges);
        writeln!(
            f,
            "  {} hull closed       {} open or non-manifold edges",
            mark(open.is_empty()),
            open.count
        )?;
        examples(f, open, |e| {
            format!(
                "edge ({}) is in {} boundary face{}{}",
                ids(e.edge),
                e.faces,
                if e.faces == 1 { "" } else { "s" },
                if e.same_orientation {
                    " running the same way"
                } else {
                    ""
                }
            )
        })?;
        writeln!(
            f,
            "  {} hull convex       {} reflex edges",
            mark(reflex.is_empty()),
            reflex.count
        )?;
        examples(f, reflex, |r| {
            format!(
                "edge ({}): vertex {} is {} boundary face ({})",
                ids(r.edge),
                r.far,
                if r.coplanar {
                    "folded back onto"
                } else {
                    "outside"
                },
                ids(r.face)
            )
        })?;
        writeln!(
            f,
            "  {} connected         {} component{}",
            mark(self.components == 1),
            self.components,
            if self.components == 1 { "" } else { "s" }
        )?;
        let (unused, coincident) = (&self.unused_points, &self.coincident_vertices);
        writeln!(
            f,
            "  {} points used       {} unused, {} coincident vertices, {} exact duplicates (allowed)",
            mark(unused.is_empty() && coincident.is_empty()),
            unused.count,
            coincident.count,
            self.duplicate_points.count
        )?;
        examples(f, unused, |p| format!("point {p} is no cell's vertex"))?;
        examples(f, coincident, |d| {
            format!(
                "vertex {} is at the coordinates of vertex {}",
                d.point, d.same_as
            )
        })?;
        let e = &self.euler;
        writeln!(
            f,
            "  {} Euler             V - E + F - T = {} - {} + {} - {} = {}",
            mark(e.characteristic() == 1),
            e.vertices,
            e.edges,
            e.faces,
            e.cells,
            e.characteristic()
        )?;
        writeln!(
            f,
            "    volume            cells {}, hull {}, relative difference {:.3e}",
            self.volume,
            self.hull_volume,
            self.volume_relative_difference()
        )?;
        let v = self.violations();
        if v.is_empty() {
            writeln!(f, "Delaunay: yes")
        } else {
            let list: Vec<String> = v.iter().map(|(s, n)| format!("{n} {s}")).collect();
            writeln!(f, "Delaunay: no ({})", list.join(", "))
        }
    }
}

/// The topology the checks read: neighbours, boundary and non-manifold faces. A mesh's own
/// adjacency in [`check_delaunay`]; a hand-made one in the tests.
struct Topology<'a, N> {
    /// The cell across face `i` of cell `c`.
    neighbor: N,
    boundary: &'a [FaceId],
    non_manifold: &'a [FaceId],
}

/// The neighbour function of a [`Topology`]: the cell across face `i` of cell `c`.
trait Neighbors: Fn(usize, usize) -> Option<u32> + Sync {}
impl<F: Fn(usize, usize) -> Option<u32> + Sync> Neighbors for F {}

/// The vertices of face `i` of `cell`, ascending.
fn face_key(cell: [u32; 4], i: usize) -> [u32; 3] {
    let mut f = FACE_VERTICES[i].map(|k| cell[k]);
    f.sort_unstable();
    f
}

/// Neumaier's compensated sum, in order.
fn compensated_sum(values: impl IntoIterator<Item = f64>) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for x in values {
        let t = s + x;
        c += if s.abs() >= x.abs() {
            (s - t) + x
        } else {
            (x - t) + s
        };
        s = t;
    }
    s + c
}

/// What one chunk of cells found about its faces.
#[derive(Default)]
struct FacePartial {
    volume: f64,
    interior: usize,
    cospherical: usize,
    asymmetric: Findings<AsymmetricFace>,
    non_delaunay: Findings<NonDelaunayFace>,
}

/// The local index `j` of the face of `n` that names `c` back across the same vertices as
/// face `i` of `c`.
fn back_face<N: Neighbors>(
    cells: &[[u32; 4]],
    topo: &Topology<'_, N>,
    c: usize,
    i: usize,
    n: usize,
) -> Option<usize> {
    if n >= cells.len() || n == c {
        return None;
    }
    let key = face_key(cells[c], i);
    let other = cells[n];
    // The face of n with the same vertices is opposite a vertex of n that is not on it.
    let j = (0..4).find(|&j| !key.contains(&other[j]) && face_key(other, j) == key)?;
    ((topo.neighbor)(n, j) == Some(c as u32)).then_some(j)
}

/// Whether `e` is inside the sphere of the positive tetrahedron `t` by the perturbed test.
fn inside_sos(t: &[[f64; 3]; 4], e: [f64; 3], ex: &Exactness) -> bool {
    insphere_positive_sos(t, e, ex) == Sphere::Inside
}

fn scan_faces<N: Neighbors>(
    points: &[[f64; 3]],
    cells: &[[u32; 4]],
    signs: &[Orientation],
    topo: &Topology<'_, N>,
    ex: &Exactness,
    range: std::ops::Range<usize>,
) -> FacePartial {
    let mut out = FacePartial::default();
    let mut volumes = Vec::with_capacity(range.len());
    let pts = |c: [u32; 4]| c.map(|v| points[v as usize]);
    for c in range {
        let cell = cells[c];
        let t1 = pts(cell);
        volumes.push(crate::tet_volume(t1));
        for i in 0..4 {
            let Some(n) = (topo.neighbor)(c, i) else {
                continue;
            };
            let n = n as usize;
            let Some(j) = back_face(cells, topo, c, i, n) else {
                out.interior += 1;
                out.asymmetric.push(AsymmetricFace {
                    cell: c as u32,
                    local: i as u8,
                    neighbor: n as u32,
                });
                continue;
            };
            if n < c {
                continue;
            }
            out.interior += 1;
            if signs[c] != Orientation::Positive || signs[n] != Orientation::Positive {
                continue; // a flat cell has no sphere; it is a violation of its own
            }
            let other = cells[n];
            let (v1, v2) = (cell[i], other[j]);
            let t2 = pts(other);
            let (e1, e2) = (points[v1 as usize], points[v2 as usize]);
            let cospherical = predicates::insphere(t1[0], t1[1], t1[2], t1[3], e2) == Sphere::On;
            let bad = v1 == v2 || inside_sos(&t1, e2, ex) || inside_sos(&t2, e1, ex);
            if bad {
                out.non_delaunay.push(NonDelaunayFace {
                    cells: [c as u32, n as u32],
                    face: face_key(cell, i),
                    opposite: [v1, v2],
                    cospherical,
                });
            } else if cospherical {
                out.cospherical += 1;
            }
        }
    }
    out.volume = compensated_sum(volumes);
    out
}

/// The distinct faces among the sides of non-manifold faces, with how many cells share each.
fn non_manifold(cells: &[[u32; 4]], sides: &[FaceId]) -> Findings<NonManifoldFace> {
    let mut keys: Vec<[u32; 3]> = sides
        .iter()
        .map(|f| face_key(cells[f.cell.index()], usize::from(f.local)))
        .collect();
    keys.sort_unstable();
    let mut out = Findings::default();
    for run in keys.chunk_by(|a, b| a == b) {
        out.push(NonManifoldFace {
            face: run[0],
            cells: run.len(),
        });
    }
    out
}

/// Whether `c` and `w`, both on the plane of the non-degenerate triangle (a, b, c), lie
/// strictly on opposite sides of the line ab (exact: in a coordinate projection where the
/// triangle is not degenerate). `None` when the triangle is degenerate in every projection.
fn across_edge(a: [f64; 3], b: [f64; 3], c: [f64; 3], w: [f64; 3]) -> Option<bool> {
    let proj = |p: [f64; 3], i: usize, j: usize| [p[i], p[j]];
    [(0, 1), (1, 2), (2, 0)].iter().find_map(|&(i, j)| {
        let (pa, pb) = (proj(a, i, j), proj(b, i, j));
        match orient2d(pa, pb, proj(c, i, j)) {
            Orientation::Zero => None,
            s => Some(orient2d(pa, pb, proj(w, i, j)) == s.reversed()),
        }
    })
}

/// The hull checks: closed, consistently oriented, locally convex; and its volume.
struct Hull {
    open: Findings<OpenEdge>,
    reflex: Findings<ReflexEdge>,
    volume: f64,
}

fn check_hull(
    points: &[[f64; 3]],
    cells: &[[u32; 4]],
    boundary: &[FaceId],
    ex: &Exactness,
) -> Hull {
    // Outward faces (FACE_VERTICES order of a positive cell).
    let tris: Vec<[u32; 3]> = boundary
        .iter()
        .map(|f| FACE_VERTICES[usize::from(f.local)].map(|k| cells[f.cell.index()][k]))
        .collect();
    let p = |v: u32| points[v as usize];
    let origin = tris.first().map_or([0.0; 3], |t| p(t[0]));
    let volume = compensated_sum(tris.iter().map(|t| {
        let [a, b, c] = t.map(|v| {
            let q = p(v);
            [q[0] - origin[0], q[1] - origin[1], q[2] - origin[2]]
        });
        (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]))
            / 6.0
    }));
    // Directed edges: (undirected key, face, edge index within the face).
    let mut edges: Vec<(u64, u32, u8)> = tris
        .iter()
        .enumerate()
        .flat_map(|(k, t)| {
            (0..3u8).map(move |e| {
                let (a, b) = (t[usize::from(e)], t[(usize::from(e) + 1) % 3]);
                let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
                (key, k as u32, e)
            })
        })
        .collect();
    edges.par_sort_unstable();
    let mut open = Findings::default();
    let mut reflex = Findings::default();
    let directed = |&(_, k, e): &(u64, u32, u8)| {
        let t = tris[k as usize];
        let e = usize::from(e);
        (t[e], t[(e + 1) % 3], t[(e + 2) % 3])
    };
    for run in edges.chunk_by(|x, y| x.0 == y.0) {
        let key = run[0].0;
        let edge = [(key >> 32) as u32, key as u32];
        let pair = match run {
            [f, g] => {
                let (fa, fb, fc) = directed(f);
                let (ga, gb, gw) = directed(g);
                Some((fa == gb && fb == ga, (fa, fb, fc, gw, f.1)))
            }
            _ => None,
        };
        let Some((true, (a, b, c, w, k))) = pair else {
            open.push(OpenEdge {
                edge,
                faces: run.len(),
                same_orientation: pair.is_some(),
            });
            continue;
        };
        let face = tris[k as usize];
        let outside = match orient3d_with(p(a), p(b), p(c), p(w), ex) {
            Orientation::Positive => Some(false),
            Orientation::Negative => None,
            Orientation::Zero => match across_edge(p(a), p(b), p(c), p(w)) {
                Some(false) => Some(true),
                _ => None,
            },
        };
        if let Some(coplanar) = outside {
            reflex.push(ReflexEdge {
                edge,
                face,
                far: w,
                coplanar,
            });
        }
    }
    Hull {
        open,
        reflex,
        volume,
    }
}

/// Connected components of cells through their neighbours.
fn components<N: Neighbors>(num_cells: usize, topo: &Topology<'_, N>) -> usize {
    let mut seen = vec![false; num_cells];
    let mut stack = Vec::new();
    let mut count = 0;
    for start in 0..num_cells {
        if seen[start] {
            continue;
        }
        count += 1;
        seen[start] = true;
        stack.push(start);
        while let Some(c) = stack.pop() {
            for i in 0..4 {
                if let Some(n) = (topo.neighbor)(c, i) {
                    let n = n as usize;
                    if n < num_cells && !seen[n] {
                        seen[n] = true;
                        stack.push(n);
                    }
                }
            }
        }
    }
    count
}

/// The point checks: unused points, coincident vertices, duplicates; and the vertex count.
struct PointUse {
    unused: Findings<u32>,
    coincident: Findings<DuplicatePoint>,
    duplicates: Findings<DuplicatePoint>,
    vertices: usize,
}

fn check_points(points: &[[f64; 3]], cells: &[[u32; 4]]) -> PointUse {
    let mut used = vec![false; points.len()];
    for c in cells {
        for &v in c {
            used[v as usize] = true;
        }
    }
    let finite = |p: &[f64; 3]| p.iter().all(|x| x.is_finite());
    // Points sorted by coordinates (−0 and +0 alike), then by id: equal runs are duplicates.
    let key = |i: u32| points[i as usize].map(|x| x + 0.0);
    let mut order: Vec<u32> = (0..points.len() as u32)
        .filter(|&i| finite(&points[i as usize]))
        .collect();
    order.par_sort_unstable_by(|&i, &j| predicates::lex_cmp(&key(i), &key(j)).then(i.cmp(&j)));
    let mut unused = Vec::new();
    let mut coincident = Vec::new();
    let mut duplicates = Vec::new();
    for run in order.chunk_by(|&i, &j| key(i) == key(j)) {
        let first_used = run.iter().copied().find(|&i| used[i as usize]);
        let rep = first_used.unwrap_or(run[0]);
        if first_used.is_none() {
            unused.push(rep);
        }
        for &i in run.iter().filter(|&&i| i != rep) {
            let d = DuplicatePoint {
                point: i,
                same_as: rep,
            };
            if used[i as usize] {
                coincident.push(d);
            } else {
                duplicates.push(d);
            }
        }
    }
    unused.sort_unstable();
    coincident.sort_unstable_by_key(|d| d.point);
    duplicates.sort_unstable_by_key(|d| d.point);
    let collect = |v: Vec<DuplicatePoint>| {
        let mut f = Findings::default();
        v.into_iter().for_each(|d| f.push(d));
        f
    };
    let mut unused_f = Findings::default();
    unused.into_iter().for_each(|p| unused_f.push(p));
    PointUse {
        unused: unused_f,
        coincident: collect(coincident),
        duplicates: collect(duplicates),
        vertices: used.iter().filter(|&&u| u).count(),
    }
}

/// Distinct edges of the cells: for each vertex, the distinct higher-numbered vertices of
/// the cells around it (a small sort per vertex instead of one big sort of every edge).
fn count_edges(cells: &[[u32; 4]], num_points: usize) -> usize {
    let around = VertexCells::build(cells, num_points);
    (0..num_points as u32)
        .into_par_iter()
        .with_min_len(512)
        .map_init(Vec::new, |higher: &mut Vec<u32>, v| {
            higher.clear();
            for &c in around.around(v) {
                higher.extend(cells[c as usize].iter().filter(|&&w| w > v));
            }
            higher.sort_unstable();
            higher.dedup();
            higher.len()
        })
        .sum()
}

fn check_parts<N: Neighbors>(
    points: &[[f64; 3]],
    cells: &[[u32; 4]],
    inverted_in_file: usize,
    topo: &Topology<'_, N>,
) -> DelaunayReport {
    let ex = Exactness::for_points(points);
    let mut report = DelaunayReport {
        num_points: points.len(),
        num_cells: cells.len(),
        inverted_in_file,
        boundary_faces: topo.boundary.len(),
        ..DelaunayReport::default()
    };
    for (i, p) in points.iter().enumerate() {
        if !p.iter().all(|x| x.is_finite()) {
            report.non_finite_points.push(i as u32);
        }
    }
    let signs: Vec<Orientation> = cells
        .par_iter()
        .with_min_len(CHUNK)
        .map(|c| {
            let [a, b, cc, d] = c.map(|v| points[v as usize]);
            orient3d_with(a, b, cc, d, &ex)
        })
        .collect();
    for (i, (&s, &c)) in signs.iter().zip(cells).enumerate() {
        let e = CellExample {
            cell: i as u32,
            vertices: c,
        };
        match s {
            Orientation::Zero => report.flat_cells.push(e),
            Orientation::Negative => report.inverted_cells.push(e),
            Orientation::Positive => {}
        }
    }
    let chunks = cells.len().div_ceil(CHUNK);
    let partials: Vec<FacePartial> = (0..chunks)
        .into_par_iter()
        .map(|k| {
            let range = k * CHUNK..((k + 1) * CHUNK).min(cells.len());
            scan_faces(points, cells, &signs, topo, &ex, range)
        })
        .collect();
    let mut volumes = Vec::with_capacity(partials.len());
    for p in partials {
        volumes.push(p.volume);
        report.interior_faces += p.interior;
        report.cospherical_faces += p.cospherical;
        report.asymmetric_faces.append(p.asymmetric);
        report.non_delaunay_faces.append(p.non_delaunay);
    }
    report.volume = compensated_sum(volumes);
    report.non_manifold_faces = non_manifold(cells, topo.non_manifold);
    let hull = check_hull(points, cells, topo.boundary, &ex);
    report.open_hull_edges = hull.open;
    report.reflex_hull_edges = hull.reflex;
    report.hull_volume = hull.volume;
    report.components = components(cells.len(), topo);
    let used = check_points(points, cells);
    report.unused_points = used.unused;
    report.coincident_vertices = used.coincident;
    report.duplicate_points = used.duplicates;
    report.euler = Euler {
        vertices: used.vertices,
        edges: count_edges(cells, points.len()),
        faces: report.interior_faces + report.boundary_faces + report.non_manifold_faces.count,
        cells: cells.len(),
    };
    report
}

/// Checks, exactly, that `mesh` is the Delaunay tetrahedralization of its points under the
/// lexicographic symbolic perturbation (see the [module docs](self) for every check).
///
/// Builds the mesh's adjacency if it is not built yet. O(n log n) time, in parallel; the
/// report is the same at any thread count.
///
/// # Example
/// ```
/// use tetvis_mesh::delaunay::check::{brute_force, check_delaunay};
/// use tetvis_mesh::TetMesh;
/// # fn main() -> Result<(), tetvis_mesh::MeshError> {
/// // The 8 corners of a cube: co-spherical, a tie in every test.
/// let points: Vec<[f64; 3]> =
///     (0..8).map(|i| [f64::from(i & 1), f64::from(i >> 1 & 1), f64::from(i >> 2)]).collect();
/// let cells = brute_force(&points);
/// let report = check_delaunay(&TetMesh::new(points, cells)?);
/// assert!(report.is_delaunay(), "{report}");
/// assert!(report.cospherical_faces > 0);
/// assert!((report.volume - 1.0).abs() < 1e-12);
/// # Ok(())
/// # }
/// ```
#[must_use]
pub fn check_delaunay(mesh: &TetMesh) -> DelaunayReport {
    let adj = mesh.adjacency();
    let neighbor = |c: usize, i: usize| adj.neighbor(CellId(c as u32), i).map(|n| n.0);
    let topo = Topology {
        neighbor,
        boundary: adj.boundary_faces(),
        non_manifold: adj.non_manifold_faces(),
    };
    check_parts(mesh.points(), mesh.cells(), mesh.num_reoriented(), &topo)
}

/// The Delaunay tetrahedralization of `points` by its definition: every 4-subset
/// i < j < k < l that is not flat and whose circumsphere contains no other point by
/// [`predicates::insphere_sos`].
///
/// With the lexicographic perturbation this is *the* unique Delaunay tetrahedralization of the
/// points, the one a correct SoS triangulator must return, when the points are not all
/// coplanar. A point that repeats an earlier point's coordinates is ignored (as a
/// triangulator merges it), and so are non-finite points. Cells come positively oriented
/// (the first two vertices swapped when needed) and sorted.
///
/// O(n⁵) time: for small inputs only (n ≤ ~40 takes well under a second in a release build).
#[must_use]
pub fn brute_force(points: &[[f64; 3]]) -> Vec<[u32; 4]> {
    let keep: Vec<u32> = (0..points.len())
        .filter(|&i| {
            let p = points[i];
            p.iter().all(|x| x.is_finite())
                && points[..i]
                    .iter()
                    .all(|q| q.map(|x| x + 0.0) != p.map(|x| x + 0.0))
        })
        .map(|i| i as u32)
        .collect();
    let m = keep.len();
    let p = |i: usize| points[keep[i] as usize];
    let mut out: Vec<[u32; 4]> = (0..m)
        .into_par_iter()
        .flat_map_iter(|a| {
            let mut found = Vec::new();
            for b in a + 1..m {
                for c in b + 1..m {
                    for d in c + 1..m {
                        let t = [p(a), p(b), p(c), p(d)];
                        let o = predicates::orient3d(t[0], t[1], t[2], t[3]);
                        if o == Orientation::Zero {
                            continue;
                        }
                        let empty = (0..m)
                            .filter(|&e| e != a && e != b && e != c && e != d)
                            .all(|e| {
                                predicates::insphere_sos(t[0], t[1], t[2], t[3], p(e))
                                    != Sphere::Inside
                            });
                        if empty {
                            let [a, b, c, d] = [a, b, c, d].map(|i| keep[i]);
                            found.push(if o == Orientation::Positive {
                                [a, b, c, d]
                            } else {
                                [b, a, c, d]
                            });
                        }
                    }
                }
            }
            found
        })
        .collect();
    out.sort_unstable();
    out
}

#[cfg(test)]
mod tests;
