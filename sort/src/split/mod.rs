//! Cutting tetrahedra by planes, re-tetrahedralising the pieces, and carrying fields over.
//!
//! A [`Splitter`] sits on an input [`TetMesh`] and replaces chosen cells by pieces, one plane
//! at a time. Every *decision* (which side of the plane a vertex is on, whether a piece is
//! positively oriented, whether a new point lies in its cell) is an exact
//! [`orient3d`] sign; the new points themselves are floating-point constructions.
//!
//! # Ids
//! Input cells keep their index as id. Each piece gets the next id (`num_cells`,
//! `num_cells + 1`, …) in creation order. A split cell or piece is *dead*; its id stays
//! valid for [`Splitter::cell`] and [`Splitter::parent`].
//!
//! # How a plane cuts a tetrahedron
//! With the exact signs of the four vertices (− 0 +):
//! - all on one closed side: the cell is returned unchanged on that side;
//! - 1 | 3: a tetrahedron and a prism (3 tetrahedra);
//! - 2 | 2: two prisms (3 tetrahedra each);
//! - 1 | 2 with one vertex on the plane: a tetrahedron and a pyramid (2 tetrahedra);
//! - 1 | 1 with two vertices on the plane (the plane contains an edge): two tetrahedra.
//!
//! Quadrilaterals (prism and pyramid faces) are cut by the diagonal through their vertex of
//! smallest global point id, on both sides of every face, so the pieces of one cut are
//! conforming with each other. With the smallest-id rule a prism never gets the one diagonal
//! pattern that cannot be tetrahedralised without an extra point (Dompierre et al., "How to
//! subdivide pyramids, prisms and hexahedra into tetrahedra", 1999). Every piece is
//! positively oriented, by construction and by an exact check.
//!
//! New points are kept per (edge end points, plane, kept side). A point made for one cell is
//! reused for another cell cut by the same plane only when it lies (exactly) in that cell
//! too: then the two cells' pieces are conforming. Usually it does not (a rounded point is a
//! hair off the edge), and each cell gets its own copy, inside itself: pieces never overlap
//! a neighbour, at the price of a crack a few ulps wide between the two copies. An exact
//! visibility order needs the first; a renderer does not see the second.
//!
//! # New points
//! The point on edge (p, q) is p + t (q − p), with t = f(p) / (f(p) − f(q)) from the two
//! signed distances f (computed from the edge end with the smaller point id, so the same
//! edge always gives the same point) and clamped into (0, 1). A rounded point may lie a
//! hair off the edge, outside the cell; it is then moved, by the smallest of a doubling
//! sequence of steps towards the inside, to a point that lies exactly (by [`orient3d`]) in
//! the closed cell being cut and, for [`Splitter::split_toward`], on the closed side asked
//! for. So pieces never overlap the cells around their parent, and the pieces on the
//! `keep` side lie exactly in the closed half-space: the plane separates them from whatever
//! is on the other side. Point fields are interpolated with the same t along the edge
//! (the linear interpolant of the parent cell; the move is a few ulps).
//!
//! # Sides without rounding
//! Each new point remembers the planes it lies on without rounding: the plane that made it,
//! the planes both ends of its edge lie on, and the face planes of its input cell that
//! contain the edge (planes are recognised by their three points, in any order). Every side
//! test of a split ([`Splitter::side`]) counts such a point as on the plane, whatever its
//! rounded coordinates say, so a plane never cuts again through the rounding error of a
//! point it made, and a piece is classified as the exact geometry has it.
//!
//! When a piece would come out flat or inverted once its vertices are rounded (the plane
//! passes within rounding distance of a vertex), the cell is not split: it is returned whole
//! on the side holding most of it and stays live ([`Splitter::is_live`] tells). Callers that
//! need a real cut test the plane first (the NNS sort wants every vertex off the plane by
//! about 10⁻⁹ of the cell's diameter, or exactly on it).

use std::collections::HashMap;

use tetvis_mesh::predicates::{orient3d, Orientation};
use tetvis_mesh::FACE_VERTICES;
use tetvis_mesh::{Field, TetMesh};

use crate::report::SplitMesh;
use crate::SortError;
use tetvis_mesh::vector::{cross, dot, sub};

/// A plane through three points, oriented: the side of x is `orient3d(a, b, c, x)`.
pub type Plane = [[f64; 3]; 3];

/// A point made by a cut: on the edge `ends` at parameter `t` from `ends[0]`, and (without
/// rounding) on the planes `on` (sorted plane ids).
#[derive(Clone, Debug)]
struct NewPoint {
    pos: [f64; 3],
    ends: [u32; 2],
    t: f64,
    on: Vec<u32>,
}

/// A piece: its four point ids (positively oriented), the input cell it came from and the
/// cell-or-piece it was cut from.
#[derive(Clone, Copy, Debug)]
struct Piece {
    verts: [u32; 4],
    parent: u32,
    cut_from: u32,
}

/// The key of a new point: edge end ids (smaller first), plane id, kept side.
type PointKey = (u32, u32, u32, i8);

/// Builds a mesh in which chosen cells are replaced by pieces. See the module docs.
#[derive(Debug)]
pub struct Splitter<'m> {
    mesh: &'m TetMesh,
    new_points: Vec<NewPoint>,
    pieces: Vec<Piece>,
    dead: Vec<bool>,
    /// New points by edge and plane (several when one did not lie in a later cell).
    dedupe: HashMap<PointKey, Vec<u32>>,
    /// Plane ids by the plane's three points in a fixed order (either orientation).
    plane_ids: HashMap<[u64; 9], u32>,
    /// The planes by id, as first given.
    planes: Vec<Plane>,
    splits: usize,
}

/// How a crossing plane divides the (re-labelled) vertices; see [`canonical`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Cut {
    /// v0 alone on its side, v1 v2 v3 on the other.
    OneThree,
    /// v0 v1 on one side, v2 v3 on the other.
    TwoTwo,
    /// v0 and v1 on opposite sides, v2 v3 on the plane.
    Edge,
    /// v0 alone on its side, v1 v2 on the other, v3 on the plane.
    Pyramid,
}

const fn sign(o: Orientation) -> i8 {
    match o {
        Orientation::Positive => 1,
        Orientation::Negative => -1,
        Orientation::Zero => 0,
    }
}

/// `a + s (b − a)`.
fn lerp(a: [f64; 3], b: [f64; 3], s: f64) -> [f64; 3] {
    [
        a[0] + s * (b[0] - a[0]),
        a[1] + s * (b[1] - a[1]),
        a[2] + s * (b[2] - a[2]),
    ]
}

/// A key of the plane through three points that does not depend on their order: the bit
/// patterns of the points (−0 read as +0), sorted.
fn plane_key(plane: &Plane) -> [u64; 9] {
    let mut pts = plane.map(|p| p.map(|c| (c + 0.0).to_bits()));
    pts.sort_unstable();
    let mut k = [0u64; 9];
    for (i, p) in pts.iter().enumerate() {
        k[3 * i..3 * i + 3].copy_from_slice(p);
    }
    k
}

/// Whether the permutation `p` of 0..4 is odd.
fn is_odd(p: [usize; 4]) -> bool {
    let mut inv = 0;
    for i in 0..4 {
        for j in i + 1..4 {
            if p[i] > p[j] {
                inv += 1;
            }
        }
    }
    inv % 2 == 1
}

/// Re-labels the vertices of a crossed cell (signs `s`, with both −1 and +1 present) into
/// the canonical form of its [`Cut`], by an even permutation (so the cell stays positive).
fn canonical(s: [i8; 4]) -> Option<([usize; 4], Cut)> {
    let mut by = [[0usize; 4]; 3];
    let mut n = [0usize; 3];
    for (i, &si) in s.iter().enumerate() {
        let c = (si + 1) as usize;
        by[c][n[c]] = i;
        n[c] += 1;
    }
    let (neg, zero, pos) = (by[0], by[1], by[2]);
    let (mut perm, cut, fix) = match (n[0], n[2], n[1]) {
        (1, 3, 0) => ([neg[0], pos[0], pos[1], pos[2]], Cut::OneThree, (2, 3)),
        (3, 1, 0) => ([pos[0], neg[0], neg[1], neg[2]], Cut::OneThree, (2, 3)),
        (2, 2, 0) => ([neg[0], neg[1], pos[0], pos[1]], Cut::TwoTwo, (2, 3)),
        (1, 1, 2) => ([neg[0], pos[0], zero[0], zero[1]], Cut::Edge, (2, 3)),
        (1, 2, 1) => ([neg[0], pos[0], pos[1], zero[0]], Cut::Pyramid, (1, 2)),
        (2, 1, 1) => ([pos[0], neg[0], neg[1], zero[0]], Cut::Pyramid, (1, 2)),
        _ => return None,
    };
    if is_odd(perm) {
        perm.swap(fix.0, fix.1);
    }
    Some((perm, cut))
}

/// The three tetrahedra of the prism with bottom (p0, p1, p2) and top (p3, p4, p5) (lateral
/// edges p_i–p_{i+3}), labelled so that (p0, p1, p2, p3) is positive; every quadrilateral is
/// cut by the diagonal through its smallest id. All three are positive.
fn prism_tets(p: [u32; 6]) -> [[u32; 4]; 3] {
    let argmin = |p: &[u32; 6]| (0..6).min_by_key(|&i| p[i]).unwrap_or(0);
    // The mirror labelling (top reversed as bottom) is positive too.
    let p = if argmin(&p) >= 3 {
        [p[3], p[5], p[4], p[0], p[2], p[1]]
    } else {
        p
    };
    let m = argmin(&p) % 3;
    let r = |i: usize| (i + m) % 3;
    let l = [
        p[r(0)],
        p[r(1)],
        p[r(2)],
        p[3 + r(0)],
        p[3 + r(1)],
        p[3 + r(2)],
    ];
    // l0 is the smallest: the quads l0 l1 l4 l3 and l2 l0 l3 l5 take diagonals l0–l4 and
    // l0–l5; the quad l1 l2 l5 l4 takes the one through its own smallest vertex.
    if l[1].min(l[5]) < l[2].min(l[4]) {
        [
            [l[0], l[1], l[2], l[5]],
            [l[0], l[1], l[5], l[4]],
            [l[0], l[4], l[5], l[3]],
        ]
    } else {
        [
            [l[0], l[1], l[2], l[4]],
            [l[0], l[4], l[2], l[5]],
            [l[0], l[4], l[5], l[3]],
        ]
    }
}

/// The two tetrahedra of the pyramid with base (q0, q1, q2, q3) (in cyclic order, with
/// (q0, q1, q2, apex) positive), cut by the diagonal through the base's smallest id.
fn pyramid_tets(q: [u32; 4], apex: u32) -> [[u32; 4]; 2] {
    if q[0].min(q[2]) < q[1].min(q[3]) {
        [[q[0], q[1], q[2], apex], [q[0], q[2], q[3], apex]]
    } else {
        [[q[0], q[1], q[3], apex], [q[1], q[2], q[3], apex]]
    }
}

/// The signed quantity det[b − a, c − a, x − a] in floating point (a measurement: its sign
/// is never used for a decision).
fn plane_value(plane: &Plane, x: [f64; 3]) -> f64 {
    let [a, b, c] = *plane;
    dot(cross(sub(b, a), sub(c, a)), sub(x, a))
}

impl<'m> Splitter<'m> {
    /// A splitter over `mesh`, with every input cell live.
    #[must_use]
    pub fn new(mesh: &'m TetMesh) -> Self {
        Self {
            mesh,
            new_points: Vec::new(),
            pieces: Vec::new(),
            dead: vec![false; mesh.num_cells()],
            dedupe: HashMap::new(),
            plane_ids: HashMap::new(),
            planes: Vec::new(),
            splits: 0,
        }
    }

    /// The input mesh.
    #[must_use]
    #[cfg_attr(
        not(test),
        expect(
            dead_code,
            reason = "part of the splitter's interface; only the tests call it"
        )
    )]
    pub fn mesh(&self) -> &'m TetMesh {
        self.mesh
    }

    /// How many ids have been issued (input cells plus pieces, live or dead).
    #[must_use]
    pub fn num_ids(&self) -> usize {
        self.dead.len()
    }

    /// How many points exist: the input points, then the new ones.
    #[must_use]
    pub fn num_points(&self) -> usize {
        self.mesh.num_points() + self.new_points.len()
    }

    /// How many cells or pieces have been split.
    #[must_use]
    pub fn splits(&self) -> usize {
        self.splits
    }

    /// Point `v` (input points first, then new points).
    ///
    /// # Panics
    /// If `v >= num_points()`.
    #[must_use]
    pub fn point(&self, v: u32) -> [f64; 3] {
        let n = self.mesh.num_points();
        let v = v as usize;
        if v < n {
            self.mesh.points()[v]
        } else {
            self.new_points[v - n].pos
        }
    }

    /// The four point ids of cell-or-piece `id` (positively oriented).
    ///
    /// # Panics
    /// If `id >= num_ids()`.
    #[must_use]
    pub fn vertices(&self, id: u32) -> [u32; 4] {
        let n = self.mesh.num_cells();
        let i = id as usize;
        if i < n {
            self.mesh.cells()[i]
        } else {
            self.pieces[i - n].verts
        }
    }

    /// The vertex coordinates of cell-or-piece `id`, live or dead.
    ///
    /// # Panics
    /// If `id >= num_ids()`.
    #[must_use]
    pub fn cell(&self, id: u32) -> [[f64; 3]; 4] {
        self.vertices(id).map(|v| self.point(v))
    }

    /// Whether `id` names a cell or piece that has not been split (false for ids never
    /// issued).
    #[must_use]
    pub fn is_live(&self, id: u32) -> bool {
        self.dead.get(id as usize).is_some_and(|d| !d)
    }

    /// The input cell that `id` is (a piece of).
    ///
    /// # Panics
    /// If `id >= num_ids()`.
    #[must_use]
    pub fn parent(&self, id: u32) -> u32 {
        let n = self.mesh.num_cells();
        let i = id as usize;
        if i < n {
            id
        } else {
            self.pieces[i - n].parent
        }
    }

    /// The cell-or-piece that piece `id` was cut from; `None` for input cells.
    ///
    /// # Panics
    /// If `id >= num_ids()`.
    #[must_use]
    #[cfg_attr(
        not(test),
        expect(dead_code, reason = "a piece's lineage; only the tests call it")
    )]
    pub fn cut_from(&self, id: u32) -> Option<u32> {
        let n = self.mesh.num_cells();
        let i = id as usize;
        (i >= n).then(|| self.pieces[i - n].cut_from)
    }

    fn intern(&mut self, plane: &Plane) -> u32 {
        let key = plane_key(plane);
        if let Some(&id) = self.plane_ids.get(&key) {
            return id;
        }
        let id = self.planes.len() as u32;
        self.planes.push(*plane);
        self.plane_ids.insert(key, id);
        id
    }

    fn side_with(&self, v: u32, plane: &Plane, pid: Option<u32>) -> Orientation {
        let n = self.mesh.num_points();
        if let (Some(id), Some(np)) = (pid, (v as usize).checked_sub(n)) {
            if self.new_points[np].on.binary_search(&id).is_ok() {
                return Orientation::Zero;
            }
        }
        orient3d(plane[0], plane[1], plane[2], self.point(v))
    }

    /// The side of the plane that point `v` is on in the geometry without rounding:
    /// [`Orientation::Zero`] for a new point made on this plane (by a cut with it, or on an
    /// edge lying in it — planes are recognised by their three points, in any order), the
    /// exact [`orient3d`] sign of the stored point otherwise. Every split decides sides this
    /// way, so a plane that made a point never cuts a piece again through that point's
    /// rounding error.
    ///
    /// # Panics
    /// If `v >= num_points()`.
    #[must_use]
    #[cfg_attr(
        not(test),
        expect(
            dead_code,
            reason = "part of the splitter's interface; only the tests call it"
        )
    )]
    pub fn side(&self, v: u32, plane: &Plane) -> Orientation {
        self.side_with(v, plane, self.plane_ids.get(&plane_key(plane)).copied())
    }

    /// [`Splitter::side`] of the four vertices of cell-or-piece `id`.
    ///
    /// # Panics
    /// If `id >= num_ids()`.
    #[must_use]
    pub fn sides(&self, id: u32, plane: &Plane) -> [Orientation; 4] {
        let pid = self.plane_ids.get(&plane_key(plane)).copied();
        self.vertices(id).map(|v| self.side_with(v, plane, pid))
    }

    /// The planes point `v` lies on without rounding (empty for input points).
    ///
    /// # Panics
    /// If `v >= num_points()`.
    pub fn planes_of(&self, v: u32) -> impl Iterator<Item = &Plane> + '_ {
        let n = self.mesh.num_points();
        let on: &[u32] = match (v as usize).checked_sub(n) {
            Some(k) => &self.new_points[k].on,
            None => &[],
        };
        on.iter().map(|&id| &self.planes[id as usize])
    }

    /// Cuts cell-or-piece `id` by the plane through a, b, c (exact side tests of its
    /// vertices with [`orient3d`]). Returns the ids of the pieces on the negative side and on
    /// the positive side; a cell the plane does not cross (all vertices on one closed side)
    /// is returned unchanged on its side (a flat cell, on the negative side). New points are
    /// placed in the closed cell, on either side of the plane.
    ///
    /// # Errors
    /// [`SortError::BadOrder`] when `id` is not live, [`SortError::TooLarge`] past 2³² − 2
    /// ids or points.
    #[cfg_attr(
        not(test),
        expect(
            dead_code,
            reason = "NNS keeps chosen sides (split_toward); only the tests call it"
        )
    )]
    pub fn split(&mut self, id: u32, plane: Plane) -> Result<(Vec<u32>, Vec<u32>), SortError> {
        self.split_toward(id, plane, Orientation::Zero)
    }

    /// [`Splitter::split`], with the new points placed on the closed `keep` side of the plane
    /// (checked exactly), so that every piece on that side lies in the closed half-space —
    /// up to the few ulps of a vertex that an earlier cut made on this same plane
    /// ([`Splitter::side`] counts it on the plane). [`Orientation::Zero`] asks for no side.
    ///
    /// # Errors
    /// As [`Splitter::split`].
    pub fn split_toward(
        &mut self,
        id: u32,
        plane: Plane,
        keep: Orientation,
    ) -> Result<(Vec<u32>, Vec<u32>), SortError> {
        if !self.is_live(id) {
            return Err(SortError::BadOrder {
                reason: format!(
                    "cell {id} is not a live cell or piece (of {} ids)",
                    self.num_ids()
                ),
            });
        }
        let verts = self.vertices(id);
        let x = self.cell(id);
        if orient3d(x[0], x[1], x[2], x[3]) != Orientation::Positive {
            return Ok((vec![id], Vec::new()));
        }
        let pid = self.intern(&plane);
        let s = verts.map(|v| sign(self.side_with(v, &plane, Some(pid))));
        let Some((perm, cut)) = canonical(s) else {
            // Not crossed: every vertex on one closed side.
            return Ok(if s.iter().any(|&v| v > 0) {
                (Vec::new(), vec![id])
            } else {
                (vec![id], Vec::new())
            });
        };
        if self.num_ids() + 6 >= u32::MAX as usize || self.num_points() + 4 >= u32::MAX as usize {
            return Err(SortError::TooLarge {
                reason: "splitting would pass 2^32 - 2 cells or points".into(),
            });
        }
        let v = perm.map(|i| verts[i]);
        let sv = perm.map(|i| s[i]);
        let edges: &[(usize, usize)] = match cut {
            Cut::OneThree => &[(0, 1), (0, 2), (0, 3)],
            Cut::TwoTwo => &[(0, 2), (0, 3), (1, 2), (1, 3)],
            Cut::Edge => &[(0, 1)],
            Cut::Pyramid => &[(0, 1), (0, 2)],
        };
        let root = self.parent(id);
        let q = self.cut_points(&x, &s, v, edges, (&plane, pid), sign(keep), root);
        // Pieces with their side, in the canonical labelling (positive by construction).
        let mut pieces: Vec<([u32; 4], i8)> = Vec::with_capacity(6);
        match cut {
            Cut::OneThree => {
                pieces.push(([v[0], q[0], q[1], q[2]], sv[0]));
                for t in prism_tets([q[0], q[1], q[2], v[1], v[2], v[3]]) {
                    pieces.push((t, sv[1]));
                }
            }
            Cut::TwoTwo => {
                // q = [q02, q03, q12, q13].
                for t in prism_tets([v[0], q[0], q[1], v[1], q[2], q[3]]) {
                    pieces.push((t, sv[0]));
                }
                for t in prism_tets([v[2], q[0], q[2], v[3], q[1], q[3]]) {
                    pieces.push((t, sv[2]));
                }
            }
            Cut::Edge => {
                pieces.push(([v[0], q[0], v[2], v[3]], sv[0]));
                pieces.push(([q[0], v[1], v[2], v[3]], sv[1]));
            }
            Cut::Pyramid => {
                pieces.push(([v[0], q[0], q[1], v[3]], sv[0]));
                for t in pyramid_tets([q[0], v[1], v[2], q[1]], v[3]) {
                    pieces.push((t, sv[1]));
                }
            }
        }
        // A piece that rounding made flat or inverted (the plane passes within rounding
        // distance of a vertex): no split; the cell stays whole on the side holding most of
        // it.
        let flat = pieces.iter().any(|(t, _)| {
            let [p0, p1, p2, p3] = t.map(|i| self.point(i));
            orient3d(p0, p1, p2, p3) != Orientation::Positive
        });
        if flat {
            let vol = |side: i8| {
                pieces
                    .iter()
                    .filter(|&&(_, s)| s == side)
                    .map(|(t, _)| tetvis_mesh::tet_volume(t.map(|i| self.point(i))))
                    .sum::<f64>()
            };
            return Ok(if vol(1) > vol(-1) {
                (Vec::new(), vec![id])
            } else {
                (vec![id], Vec::new())
            });
        }
        let parent = self.parent(id);
        self.dead[id as usize] = true;
        self.splits += 1;
        let (mut neg, mut pos) = (Vec::new(), Vec::new());
        for (t, side) in pieces {
            let pid = self.dead.len() as u32;
            self.pieces.push(Piece {
                verts: t,
                parent,
                cut_from: id,
            });
            self.dead.push(false);
            if side < 0 {
                neg.push(pid);
            } else {
                pos.push(pid);
            }
        }
        Ok((neg, pos))
    }

    /// The point ids on `edges` (pairs of canonical slots of `v`) cut by `plane`, made or
    /// found. `x` and `s` are the cell's coordinates and signs in its stored order.
    #[allow(clippy::too_many_arguments)]
    fn cut_points(
        &mut self,
        x: &[[f64; 3]; 4],
        s: &[i8; 4],
        v: [u32; 4],
        edges: &[(usize, usize)],
        (plane, pid): (&Plane, u32),
        keep: i8,
        root: u32,
    ) -> [u32; 4] {
        // Where a point of this cut may lie: in the closed cell, on the closed kept side.
        let ok = |p: [f64; 3]| {
            FACE_VERTICES
                .iter()
                .all(|f| orient3d(x[f[0]], x[f[1]], x[f[2]], p) != Orientation::Positive)
                && (keep == 0 || {
                    let sp = sign(orient3d(plane[0], plane[1], plane[2], p));
                    sp == 0 || sp == keep
                })
        };
        // The input cell's face planes: a point on an edge lying in one lies in it.
        let rx = self.cell(root);
        let root_faces: [(Plane, u32); 4] = std::array::from_fn(|f| {
            let h = FACE_VERTICES[f].map(|i| rx[i]);
            (h, self.intern(&h))
        });
        let mut out = [0u32; 4];
        // (slot in `out`, key, raw point) of the points still to make.
        let mut fresh: Vec<(usize, PointKey, NewPoint)> = Vec::new();
        let mut raw = [[0.0f64; 3]; 4];
        for (k, &(i, j)) in edges.iter().enumerate() {
            let (lo, hi) = (v[i].min(v[j]), v[i].max(v[j]));
            let key = (lo, hi, pid, keep);
            // A point made for another cell is shared only if it lies in this one too:
            // then the pieces are conforming and still never overlap a neighbour.
            let found = self.dedupe.get(&key).and_then(|ids| {
                ids.iter()
                    .copied()
                    .find(|&id| ok(self.new_points[id as usize - self.mesh.num_points()].pos))
            });
            if let Some(id) = found {
                out[k] = id;
                raw[k] = self.point(id);
                continue;
            }
            let (p, q) = (self.point(lo), self.point(hi));
            let (fp, fq) = (plane_value(plane, p), plane_value(plane, q));
            let mut t = fp / (fp - fq);
            if t.is_nan() || t <= 0.0 {
                t = f64::EPSILON;
            } else if t >= 1.0 {
                t = 1.0 - f64::EPSILON;
            }
            let pos = if t <= 0.5 {
                lerp(p, q, t)
            } else {
                lerp(q, p, 1.0 - t)
            };
            raw[k] = pos;
            // The planes the point lies on: this one, those both ends lie on.
            let mut on = vec![pid];
            let n = self.mesh.num_points();
            if let (Some(a), Some(b)) = ((lo as usize).checked_sub(n), (hi as usize).checked_sub(n))
            {
                let (oa, ob) = (&self.new_points[a].on, &self.new_points[b].on);
                on.extend(oa.iter().filter(|id| ob.binary_search(id).is_ok()));
            }
            for (h, fid) in &root_faces {
                if self.side_with(lo, h, Some(*fid)) == Orientation::Zero
                    && self.side_with(hi, h, Some(*fid)) == Orientation::Zero
                {
                    on.push(*fid);
                }
            }
            on.sort_unstable();
            on.dedup();
            fresh.push((
                k,
                key,
                NewPoint {
                    pos,
                    ends: [lo, hi],
                    t,
                    on,
                },
            ));
        }
        if fresh.is_empty() {
            return out;
        }
        // A point strictly inside the part to be kept (or the cell): the average of the
        // part's vertices.
        let mut g = [0.0f64; 3];
        let mut count = 0.0;
        let mut add = |p: [f64; 3]| {
            g = [g[0] + p[0], g[1] + p[1], g[2] + p[2]];
            count += 1.0;
        };
        for (xi, &si) in x.iter().zip(s) {
            if keep == 0 || si == keep || si == 0 {
                add(*xi);
            }
        }
        if keep != 0 {
            raw[..edges.len()].iter().for_each(|&p| add(p));
        }
        let g = g.map(|c| c / count);
        for (k, key, mut np) in fresh {
            if !ok(np.pos) {
                // Steps 2^-52, 2^-50, …, 1 towards g: the first that lands inside.
                let mut step = f64::EPSILON;
                while step <= 1.0 {
                    let cand = lerp(np.pos, g, step);
                    if ok(cand) {
                        np.pos = cand;
                        break;
                    }
                    step *= 4.0;
                }
            }
            let id = (self.mesh.num_points() + self.new_points.len()) as u32;
            self.new_points.push(np);
            self.dedupe.entry(key).or_default().push(id);
            out[k] = id;
        }
        out
    }

    /// The split mesh and, for every id, its cell index there (`u32::MAX` for dead ids).
    ///
    /// Numbering: the live input cells in input order, then the live pieces in id
    /// (creation) order. Points: the input points, then the new points that some live piece
    /// uses, in creation order. Point fields are interpolated along the cut edges with the
    /// edge parameter of each new point (recursively for points on edges of pieces), cell
    /// fields are copied from the input cell; [`SplitMesh::parent`] names it.
    ///
    /// # Errors
    /// [`SortError::Mesh`] if the mesh or a field cannot be built (it should not happen).
    pub fn finish(self) -> Result<(SplitMesh, Vec<u32>), SortError> {
        let n_in = self.mesh.num_points();
        let mut map = vec![u32::MAX; self.dead.len()];
        let mut cells = Vec::new();
        let mut parent = Vec::new();
        let mut used = vec![false; self.new_points.len()];
        for (id, slot) in map.iter_mut().enumerate() {
            if self.dead[id] {
                continue;
            }
            let verts = self.vertices(id as u32);
            for &p in &verts {
                if p as usize >= n_in {
                    used[p as usize - n_in] = true;
                }
            }
            *slot = cells.len() as u32;
            cells.push(verts);
            parent.push(self.parent(id as u32));
        }
        // Point renumbering: input points keep theirs, used new points follow.
        let mut renum = vec![u32::MAX; self.new_points.len()];
        let mut points = self.mesh.points().to_vec();
        for (k, np) in self.new_points.iter().enumerate() {
            if used[k] {
                renum[k] = points.len() as u32;
                points.push(np.pos);
            }
        }
        let at = |p: u32| {
            if (p as usize) < n_in {
                p
            } else {
                renum[p as usize - n_in]
            }
        };
        let cells: Vec<[u32; 4]> = cells.iter().map(|c| c.map(at)).collect();
        let mut mesh = TetMesh::new(points, cells)?;
        for f in self.mesh.point_data() {
            let c = f.components();
            // Values of every new point in f64 (ends are always older points).
            let mut extra = vec![0.0f64; self.new_points.len() * c];
            let mut values: Vec<f32> = f.values().to_vec();
            for (k, np) in self.new_points.iter().enumerate() {
                for comp in 0..c {
                    let end = |e: u32| {
                        let e = e as usize;
                        if e < n_in {
                            f64::from(f.values()[e * c + comp])
                        } else {
                            extra[(e - n_in) * c + comp]
                        }
                    };
                    let val = (1.0 - np.t) * end(np.ends[0]) + np.t * end(np.ends[1]);
                    extra[k * c + comp] = val;
                }
                if used[k] {
                    values.extend(extra[k * c..(k + 1) * c].iter().map(|&v| v as f32));
                }
            }
            mesh.insert_point_field(Field::new(f.name(), c, values)?)?;
        }
        for f in self.mesh.cell_data() {
            mesh.insert_cell_field(f.gather(&parent))?;
        }
        Ok((SplitMesh { mesh, parent }, map))
    }
}

#[cfg(test)]
mod tests;
