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

use tetvis_mesh::predicates::{orient3d, Orientation};
use tetvis_mesh::vector::{cross, dot, normalized};
use tetvis_mesh::TetMesh;
use tetvis_mesh::FACE_VERTICES;

use crate::occlusion::{occlusion, Occlusion};
use crate::View;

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
            if t != tetvis_mesh::NO_NEIGHBOR && !seen[t as usize] {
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

/// Statistics of one pass of [`constraints`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BoundaryStats {
    /// Boundary faces facing the viewer (entries) and facing away (exits).
    pub front_faces: usize,
    /// Faces facing away.
    pub back_faces: usize,
    /// (exit, entry) pairs whose screen boxes overlap.
    pub candidates: usize,
    /// Pairs decided by the exact occlusion test.
    pub exact_tests: usize,
    /// Pairs of cells whose interiors intersect (the mesh overlaps itself).
    pub intersecting: usize,
    /// Edges added on a separating face plane alone, without testing that the two cells
    /// overlap in projection (see [`constraints`]).
    pub unverified: usize,
    /// Candidate pairs whose faces a view plane through an edge separates (no edge needed).
    pub apart: usize,
}

/// Whether a view plane through an edge of triangle `t` weakly separates `t` from `u`: `t`'s
/// third vertex strictly on one side, every vertex of `u` on the other side or on the
/// plane. Exact (`View::side`); a vertex of `u` equal to an end of the edge is on the plane
/// without arithmetic. Then no ray from the viewer passes through both interiors.
fn apart(view: &View, t: &[[f64; 3]; 3], u: &[[f64; 3]; 3]) -> bool {
    (0..3).any(|e| {
        let (p, q, r) = (t[e], t[(e + 1) % 3], t[(e + 2) % 3]);
        let own = view.side(p, q, r);
        own != Orientation::Zero
            && u.iter().all(|&x| {
                x == p || x == q || {
                    let s = view.side(p, q, x);
                    s == Orientation::Zero || s == own.reversed()
                }
            })
    })
}

/// Whether every vertex of `other` lies on the plane of face `local` of `cell` or beyond it
/// (outside the cell), exactly. Shared vertices are on the plane without any arithmetic.
fn beyond(cell: &[[f64; 3]; 4], local: u8, other: &[[f64; 3]; 4]) -> bool {
    let [a, b, c] = FACE_VERTICES[local as usize].map(|l| cell[l]);
    other
        .iter()
        .all(|&p| p == a || p == b || p == c || orient3d(a, b, c, p) != Orientation::Negative)
}

/// A boundary face projected to one screen: its cell, its box on that screen.
#[derive(Copy, Clone, Debug)]
struct Item {
    cell: u32,
    /// The local index of the face in its cell.
    local: u8,
    lo: [f64; 2],
    hi: [f64; 2],
    /// The cell's depth range (float estimate).
    depth: (f64, f64),
}

/// The screens a view projects onto: one plane for an orthographic view, the six faces of a
/// cube around the eye for a perspective one (so that an eye inside the mesh, or cells
/// behind it, are handled). Every projected box is rounded outward, so that the candidate
/// pairs are a superset of the pairs that truly overlap.
enum Screens {
    Plane { u: [f64; 3], w: [f64; 3] },
    Cube { eye: [f64; 3], frame: [[f64; 3]; 3] },
}

/// An orthonormal frame whose third axis is `z`.
fn frame(z: [f64; 3]) -> [[f64; 3]; 3] {
    let z = normalized(z);
    let a = if z[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = normalized(cross(a, z));
    let w = cross(z, u);
    [u, w, z]
}

/// Relative outward rounding of projected boxes: far above the rounding error of the
/// projection (a few ulps), far below any real gap that matters.
const PAD: f64 = 1e-9;

impl Screens {
    fn new(view: &View, centre: [f64; 3]) -> Self {
        match view {
            View::Orthographic { direction } => {
                let [u, w, _] = frame(*direction);
                Self::Plane { u, w }
            }
            View::Perspective { eye } => {
                let d = [centre[0] - eye[0], centre[1] - eye[1], centre[2] - eye[2]];
                let f = if dot(d, d) > 0.0 {
                    frame(d)
                } else {
                    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                };
                Self::Cube {
                    eye: *eye,
                    frame: f,
                }
            }
        }
    }

    fn count(&self) -> usize {
        match self {
            Self::Plane { .. } => 1,
            Self::Cube { .. } => 6,
        }
    }

    /// Calls `emit(screen, lo, hi)` for every screen the triangle may appear on, with a box
    /// (rounded outward) containing its projection there.
    fn project(&self, tri: [[f64; 3]; 3], mut emit: impl FnMut(usize, [f64; 2], [f64; 2])) {
        match self {
            Self::Plane { u, w } => {
                let mut lo = [f64::INFINITY; 2];
                let mut hi = [f64::NEG_INFINITY; 2];
                let mut m = 0.0f64;
                for p in tri {
                    let q = [dot(p, *u), dot(p, *w)];
                    for k in 0..2 {
                        lo[k] = lo[k].min(q[k]);
                        hi[k] = hi[k].max(q[k]);
                        m = m.max(q[k].abs());
                    }
                    m = m.max(p.iter().fold(0.0, |a, x| a.max(x.abs())));
                }
                let pad = PAD * m + f64::MIN_POSITIVE;
                emit(0, [lo[0] - pad, lo[1] - pad], [hi[0] + pad, hi[1] + pad]);
            }
            Self::Cube { eye, frame } => {
                // Directions in the cube's frame.
                let d: [[f64; 3]; 3] = tri.map(|p| {
                    let r = [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]];
                    [dot(r, frame[0]), dot(r, frame[1]), dot(r, frame[2])]
                });
                // Fast path: all three directions well inside one face's pyramid (strictly
                // in front, |x|, |y| < depth): the projection is there and nowhere else.
                for axis in 0..3 {
                    'sign: for sign in [1.0f64, -1.0] {
                        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                        let mut lo = [f64::INFINITY; 2];
                        let mut hi = [f64::NEG_INFINITY; 2];
                        for q in &d {
                            let z = sign * q[axis];
                            if z.is_nan()
                                || z <= 0.0
                                || q[a].abs() >= 0.99 * z
                                || q[b].abs() >= 0.99 * z
                            {
                                continue 'sign;
                            }
                            let (x, y) = (q[a] / z, q[b] / z);
                            lo = [lo[0].min(x), lo[1].min(y)];
                            hi = [hi[0].max(x), hi[1].max(y)];
                        }
                        let lo = lo.map(|v| v - PAD * (1.0 + v.abs()));
                        let hi = hi.map(|v| v + PAD * (1.0 + v.abs()));
                        emit(2 * axis + usize::from(sign < 0.0), lo, hi);
                        return;
                    }
                }
                for axis in 0..3 {
                    for sign in [1.0, -1.0] {
                        let screen = 2 * axis + usize::from(sign < 0.0);
                        let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
                        // Clip the triangle to the half-space sign·d[axis] > 0 (with a margin
                        // that keeps the division finite), then take the box of the central
                        // projection of the clipped polygon: the projection of a convex
                        // polygon in that half-space is the hull of its vertices' images.
                        let depth = |q: &[f64; 3]| sign * q[axis];
                        let size = |q: &[f64; 3]| q[0].abs().max(q[1].abs()).max(q[2].abs());
                        let keep = |q: &[f64; 3]| depth(q) > 1e-7 * size(q);
                        if d.iter().all(|q| !keep(q)) && d.iter().all(|q| depth(q) <= 0.0) {
                            continue;
                        }
                        let mut poly: [[f64; 3]; 4] = [[0.0; 3]; 4];
                        let mut n = 0;
                        for k in 0..3 {
                            let (p, q) = (d[k], d[(k + 1) % 3]);
                            let (dp, dq) = (depth(&p), depth(&q));
                            if dp > 0.0 {
                                poly[n] = p;
                                n += 1;
                            }
                            if (dp > 0.0) != (dq > 0.0) {
                                // The crossing of the plane depth = 0 itself projects to
                                // infinity: it means "the box reaches the screen's edge".
                                let t = dp / (dp - dq);
                                let x: [f64; 3] = std::array::from_fn(|c| p[c] + t * (q[c] - p[c]));
                                poly[n] = x;
                                n += 1;
                            }
                        }
                        let mut lo = [f64::INFINITY; 2];
                        let mut hi = [f64::NEG_INFINITY; 2];
                        for q in &poly[..n] {
                            let z = depth(q);
                            let s = size(q);
                            let (x, y) = if z > 1e-7 * s {
                                (q[a] / z, q[b] / z)
                            } else {
                                // At or near the depth-0 plane: unbounded in the direction of
                                // the point.
                                (q[a].signum() * f64::INFINITY, q[b].signum() * f64::INFINITY)
                            };
                            for (k, v) in [x, y].into_iter().enumerate() {
                                let v = if v.is_nan() { 0.0 } else { v };
                                lo[k] = lo[k].min(v);
                                hi[k] = hi[k].max(v);
                            }
                            if z <= 1e-7 * s {
                                // Unknown along the other axis too: widen fully where zero.
                                for k in 0..2 {
                                    if [q[a], q[b]][k] == 0.0 {
                                        lo[k] = f64::NEG_INFINITY;
                                        hi[k] = f64::INFINITY;
                                    }
                                }
                            }
                        }
                        // Clamp to the face's square (with the pad), skip if outside it.
                        let lim = 1.0 + 1e-6;
                        let lo = lo.map(|v| (v - PAD * (1.0 + v.abs())).max(-lim));
                        let hi = hi.map(|v| (v + PAD * (1.0 + v.abs())).min(lim));
                        if lo[0] <= hi[0] && lo[1] <= hi[1] {
                            emit(screen, lo, hi);
                        }
                    }
                }
            }
        }
    }
}

/// The extra constraints for `view`: edges `(from, to)` between cells of the input mesh
/// (`from` drawn first, back to front), one for every exit face of a cell X and entry face of
/// another cell Y whose projections overlap and where X is in front of Y — then Y → X. Pairs
/// where Y is in front need no edge (see the module docs: the ray went from Y to X inside
/// the mesh, or left and re-entered in between, which other pairs cover).
///
/// Candidates come from a grid over each screen. A pair needs no test when the float depth
/// ranges of the two cells are separated by far more than their rounding error with Y
/// nearer (then Y is in front wherever they overlap, and no edge is needed). Otherwise:
/// - with `exact_overlap`, [`occlusion`] decides it;
/// - without, when the plane of X's exit face or of Y's entry face separates the two cells
///   (exactly), the edge is added without testing that their projections really overlap:
///   it is then right wherever a ray meets both, and where none does it is an extra edge.
///   An extra edge never makes an order wrong, but it can close a cycle that the geometry
///   does not have; the sorter then recomputes with `exact_overlap` before treating any
///   cycle as real. Other pairs go to [`occlusion`].
///
/// [`occlusion`]: crate::occlusion::occlusion
#[must_use]
pub fn constraints(
    mesh: &TetMesh,
    view: &View,
    exact_overlap: bool,
) -> (Vec<(u32, u32)>, BoundaryStats) {
    use rayon::prelude::*;

    let mut stats = BoundaryStats::default();
    let Some(bounds) = mesh.bounds() else {
        return (Vec::new(), stats);
    };
    let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (bounds.min[k] + bounds.max[k]));
    let screens = Screens::new(view, centre);
    let pts = mesh.points();
    let cells = mesh.cells();
    // Depth range of a cell (float, with its rounding margin).
    let range = |c: u32| -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for &v in &cells[c as usize] {
            let d = match view {
                View::Perspective { eye } => {
                    let p = pts[v as usize];
                    let r = [p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]];
                    dot(r, r).sqrt()
                }
                View::Orthographic { direction } => dot(pts[v as usize], normalized(*direction)),
            };
            lo = lo.min(d);
            hi = hi.max(d);
        }
        (lo, hi)
    };
    // Items per screen: (entries, exits).
    let mut items: Vec<(Vec<Item>, Vec<Item>)> =
        (0..screens.count()).map(|_| Default::default()).collect();
    // Classify and project in parallel; collected in face order, so deterministic.
    let projected: Vec<(bool, Vec<(usize, Item)>)> = mesh
        .adjacency()
        .boundary_faces()
        .par_iter()
        .with_min_len(512)
        .filter_map(|f| {
            let cell = cells[f.cell.index()];
            let tri = FACE_VERTICES[f.local as usize].map(|l| pts[cell[l] as usize]);
            let entry = match view.side(tri[0], tri[1], tri[2]) {
                Orientation::Positive => true,
                Orientation::Negative => false,
                Orientation::Zero => return None,
            };
            let c = f.cell.0;
            let depth = range(c);
            let mut out = Vec::new();
            screens.project(tri, |s, lo, hi| {
                out.push((
                    s,
                    Item {
                        cell: c,
                        local: f.local,
                        lo,
                        hi,
                        depth,
                    },
                ));
            });
            Some((entry, out))
        })
        .collect();
    for (entry, out) in projected {
        if entry {
            stats.front_faces += 1;
        } else {
            stats.back_faces += 1;
        }
        for (s, it) in out {
            if entry {
                items[s].0.push(it);
            } else {
                items[s].1.push(it);
            }
        }
    }
    let scale = (0..3)
        .map(|k| bounds.max[k].abs().max(bounds.min[k].abs()))
        .fold(0.0, f64::max)
        + match view {
            View::Perspective { eye } => eye.iter().fold(0.0f64, |a, x| a.max(x.abs())),
            View::Orthographic { .. } => 0.0,
        };
    let margin = 1e-9 * scale;
    let mut edges = Vec::new();
    for (entries, exits) in &items {
        if entries.is_empty() || exits.is_empty() {
            continue;
        }
        // A grid over the boxes' common extent, about one exit per cell of the grid.
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for it in entries.iter().chain(exits) {
            for k in 0..2 {
                lo[k] = lo[k].min(it.lo[k]);
                hi[k] = hi[k].max(it.hi[k]);
            }
        }
        let g = ((exits.len().min(entries.len()) as f64).sqrt().ceil() as usize).clamp(1, 1024);
        let cell_of = |x: f64, k: usize| -> usize {
            let w = hi[k] - lo[k];
            if w <= 0.0 || !w.is_finite() {
                return 0;
            }
            (((x - lo[k]) / w * g as f64) as usize).min(g - 1)
        };
        let bin = |it: &Item| -> (usize, usize, usize, usize) {
            (
                cell_of(it.lo[0], 0),
                cell_of(it.hi[0], 0),
                cell_of(it.lo[1], 1),
                cell_of(it.hi[1], 1),
            )
        };
        let mut bins_in: Vec<Vec<u32>> = vec![Vec::new(); g * g];
        for (k, it) in entries.iter().enumerate() {
            let (x0, x1, y0, y1) = bin(it);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    bins_in[y * g + x].push(k as u32);
                }
            }
        }
        // Farthest entries first in each bin: an exit stops scanning at the first entry that
        // lies entirely nearer than itself (no edge is needed for those).
        for b in &mut bins_in {
            b.sort_by(|&p, &q| {
                entries[q as usize]
                    .depth
                    .1
                    .total_cmp(&entries[p as usize].depth.1)
                    .then(p.cmp(&q))
            });
        }
        // Each exit against the entries in its bins; a pair is taken in the bin holding the
        // low corner of the two boxes' intersection only, so it is tested once per screen.
        let found: Vec<(Vec<(u32, u32)>, BoundaryStats)> = exits
            .par_iter()
            .with_min_len(256)
            .map(|x| {
                let mut out = Vec::new();
                let mut st = BoundaryStats::default();
                let (x0, x1, y0, y1) = bin(x);
                let xr = x.depth;
                let xt = cells[x.cell as usize].map(|v| pts[v as usize]);
                for by in y0..=y1 {
                    for bx in x0..=x1 {
                        for &e in &bins_in[by * g + bx] {
                            let y = &entries[e as usize];
                            if y.depth.1 + margin < xr.0 {
                                break; // This and every later entry: nearer than X.
                            }
                            if y.cell == x.cell
                                || y.lo[0] > x.hi[0]
                                || y.hi[0] < x.lo[0]
                                || y.lo[1] > x.hi[1]
                                || y.hi[1] < x.lo[1]
                            {
                                continue;
                            }
                            let corner = [x.lo[0].max(y.lo[0]), x.lo[1].max(y.lo[1])];
                            if (cell_of(corner[0], 0), cell_of(corner[1], 1)) != (bx, by) {
                                continue;
                            }
                            st.candidates += 1;
                            let yt = cells[y.cell as usize].map(|v| pts[v as usize]);
                            let fx = FACE_VERTICES[x.local as usize].map(|l| xt[l]);
                            let fy = FACE_VERTICES[y.local as usize].map(|l| yt[l]);
                            if apart(view, &fx, &fy) || apart(view, &fy, &fx) {
                                // The two faces do not overlap on screen: no ray leaves
                                // through one and enters through the other.
                                st.apart += 1;
                                continue;
                            }
                            if !exact_overlap
                                && (beyond(&xt, x.local, &yt) || beyond(&yt, y.local, &xt))
                            {
                                // A face plane separates the cells with X on the viewer's
                                // side: wherever a ray meets both, X is in front.
                                st.unverified += 1;
                                out.push((y.cell, x.cell));
                                continue;
                            }
                            st.exact_tests += 1;
                            match occlusion(view, &xt, &yt) {
                                Occlusion::FirstInFront => out.push((y.cell, x.cell)),
                                Occlusion::Intersecting => st.intersecting += 1,
                                _ => {}
                            }
                        }
                    }
                }
                (out, st)
            })
            .collect();
        for (out, st) in found {
            edges.extend(out);
            stats.candidates += st.candidates;
            stats.exact_tests += st.exact_tests;
            stats.intersecting += st.intersecting;
            stats.unverified += st.unverified;
            stats.apart += st.apart;
        }
    }
    edges.sort_unstable();
    edges.dedup();
    (edges, stats)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tetvis_mesh::delaunay::{triangulate, Options};
    use tetvis_mesh::random::samples;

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
