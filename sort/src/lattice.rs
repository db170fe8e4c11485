//! Visibility orders of structured grids and octrees from the viewpoint alone
//! (`Method::Lattice`, REFERENCES §5.8): no face graph, no sort of depths.
//!
//! # The order of an axis-aligned grid, and why it is exact
//! Take one axis with coordinates c₀ ≤ c₁ ≤ … ≤ cₙ (a decreasing axis is negated first: the
//! negation of a float is exact, and negating the eye coordinate with it changes no
//! comparison), cell i spanning [cᵢ, cᵢ₊₁], and the eye coordinate e. Each cell falls in one
//! of three classes, decided by comparing e with the coordinates:
//! - **L** (below the eye): cᵢ₊₁ ≤ e, a prefix 0..p of the cells;
//! - **E** (the eye's slab): cᵢ < e < cᵢ₊₁, at most the one cell p;
//! - **U** (above the eye): every other cell, which has cᵢ ≥ e, a suffix q..n.
//!
//! The axis's back-to-front sequence is L in increasing index, then U in decreasing index,
//! then E: within each class from far to near, and the eye's slab last. Call rₐ(i) the
//! position of cell i in the sequence of axis a. A cell (i, j, k) is drawn at the position
//! of (r_z(k), r_y(j), r_x(i)) in lexicographic order: three nested loops over the
//! sequences, x innermost.
//!
//! **Claim.** If a ray from the eye passes through the interior of cell A and then through
//! the interior of cell B ≠ A, B is drawn first.
//!
//! **Proof.** The interiors are disjoint open boxes, so along the ray every point of A comes
//! before every point of B; take p = e + s·v in A and q = e + t·v in B with 0 ≤ s < t. On
//! axis a the interior of a cell is the open interval (cᵢ, cᵢ₊₁).
//! - vₐ = 0: pₐ = qₐ lies in the open intervals of both cells, so they have the same index
//!   on axis a and rₐ(A) = rₐ(B).
//! - vₐ > 0: e ≤ pₐ < qₐ. A cell of L has all its interior below e, so neither cell is in
//!   L. If both are in U, the cell holding the larger coordinate has the larger index (the
//!   coordinates are sorted), which U visits first: rₐ(B) < rₐ(A). If A is in E, B is in U
//!   (or is A's slab), and E comes last: rₐ(B) ≤ rₐ(A). A in U with B in E is impossible,
//!   because the E cell lies below every U cell. vₐ < 0 is the mirror image, with L.
//!
//! So rₐ(B) ≤ rₐ(A) on every axis; equality on all three would make A and B the same cell
//! (an index is fixed by its class and rank). A vector that is ≤ on every coordinate and
//! smaller on one is smaller lexicographically, so B comes first. ∎
//!
//! The same proof covers an eye outside the grid (its classes are L and U only: the blocks
//! are clamped), an eye exactly on a grid plane (no E cell: either side may go first, and
//! this code puts the lower one first), repeated coordinates (cells with no interior, which
//! nothing can occlude), and orthographic views, whose rays are whole lines: the viewer is at
//! e = −∞ along an axis with vₐ > 0 and at +∞ along one with vₐ < 0 (and vₐ = 0 may take
//! either, here +∞).
//!
//! **Why the comparisons are exact.** A plane x = c is axis-aligned, and the side of it that
//! the eye is on is the sign of eₓ − c, which is the comparison of two floats: no rounding
//! happens. For a uniform grid the coordinates compared are `origin + i·spacing` computed
//! exactly as [`Grid::point`] computes them, so the order is exact for the very points that
//! [`Grid::to_mixed`] and [`Grid::to_tet_mesh`] produce (the rounded values are monotone in i,
//! because rounding is monotone).
//!
//! The blocks of REFERENCES §5.8 are the products of the classes: up to 27 blocks (8 octants
//! around the eye's slab, its faces and edges, and the slab itself). Blocks on opposite sides
//! of the eye on some axis are never crossed by one ray, so any interleaving of them is valid.
//!
//! # Curvilinear grids
//! A curvilinear grid has no axis-aligned planes, and no order from the indices alone is a
//! visibility order in general. [`grid_order`] then uses the logical analogue (the eye placed
//! at its nearest grid point, or the direction compared with the grid's mean axis vectors)
//! and says so: `exact: false` with a caveat. A rectilinear grid whose coordinates along some
//! axis are not monotone (cells overlap) is treated the same way.
//!
//! # Cell numbering
//! Cells are numbered as [`Grid::to_mixed`] numbers them: i fastest, then j, then k, with the
//! cells that have a blanked corner ([`Grid::visible`]) left out and the rest numbered
//! consecutively. With no blanking a cell's id is `i + nx·(j + ny·k)`. A 2D grid orders its
//! quads (one cell across the flat axis); a grid with fewer than two axes of more than one
//! point has no cells, as in `to_mixed`.
//!
//! # Octrees
//! [`octree_order`] applies the 2 × 2 × 2 case of the same rule at every node, with the node's
//! centre planes as the coordinates. The node's outer bounds are not needed: an eye below the
//! centre plane has the upper child far on that axis, whether or not it is inside the node.
//! Leaves in different subtrees of a node lie in different children of it, which the rule
//! orders, and a subtree is drawn contiguously, so the whole order is a visibility order for
//! an octree whose children tile their parent.

use rayon::prelude::*;
use tetvis_mesh::predicates::{orient3d, Domain, Orientation};
use tetvis_mesh::{Grid, GridGeometry, TetMesh};

use crate::{Direction, SortError, View};

/// An order of the cells of a grid, or of the tetrahedra made from one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LatticeOrder {
    /// Cell ids in drawing order (a permutation of the cells).
    pub cells: Vec<u32>,
    /// Whether the order is a proven visibility order for the view (see the module docs).
    pub exact: bool,
    /// Why the order is not exact; `None` when it is.
    pub caveat: Option<String>,
}

/// "No cell": a grid cell that `to_mixed` leaves out.
const NONE: u32 = u32::MAX;

/// The cells [`Grid::to_mixed`] keeps, in its numbering.
struct Kept {
    /// Per grid cell (`i + nx·(j + ny·k)`): its id in `to_mixed`, or [`NONE`]. `None` when
    /// every cell is kept (the identity).
    map: Option<Vec<u32>>,
    /// How many cells are kept.
    count: usize,
}

impl Kept {
    fn of(grid: &Grid) -> Result<Self, SortError> {
        let dims = grid.dims();
        if dims.iter().filter(|&&d| d > 1).count() < 2 {
            // `to_mixed` makes no cells of a grid of lines or of a single point.
            return Ok(Self {
                map: Some(Vec::new()),
                count: 0,
            });
        }
        let n = grid.num_cells();
        let Some(vis) = &grid.visible else {
            return Ok(Self {
                map: None,
                count: n,
            });
        };
        if vis.len() != grid.num_points() {
            return Err(SortError::Unsupported(format!(
                "the grid's visibility has {} entries for {} points",
                vis.len(),
                grid.num_points()
            )));
        }
        let cd = grid.cell_dims();
        let mut map = Vec::with_capacity(n);
        let mut next = 0u32;
        for k in 0..cd[2] {
            for j in 0..cd[1] {
                for i in 0..cd[0] {
                    let seen = corners(grid, [i, j, k]).all(|p| vis[p]);
                    map.push(if seen { next } else { NONE });
                    next += u32::from(seen);
                }
            }
        }
        Ok(Self {
            map: Some(map),
            count: next as usize,
        })
    }
}

/// The point ids of the corners of grid cell `ijk` (8, or 4 in a 2D grid).
fn corners(grid: &Grid, ijk: [usize; 3]) -> impl Iterator<Item = usize> + '_ {
    let dims = grid.dims();
    let step = dims.map(|d| usize::from(d > 1));
    (0..8usize)
        .filter(move |c| (0..3).all(|a| (c >> a) & 1 <= step[a]))
        .map(move |c| {
            grid.point_index(ijk[0] + (c & 1), ijk[1] + ((c >> 1) & 1), ijk[2] + (c >> 2))
        })
}

/// The back-to-front sequence of the cells along one axis with nondecreasing coordinates
/// `c` (one more than the cells), for the viewer at `e` along it (see the module docs).
fn sequence_sorted(c: &[f64], e: f64) -> Vec<u32> {
    let n = c.len() - 1;
    // L: cells with c[i+1] <= e, a prefix because the coordinates are sorted.
    let p = c[1..].partition_point(|&x| x <= e);
    // E: cell p when c[p] < e (and c[p+1] > e, since p is not in L).
    let slab = p < n && c[p] < e;
    let q = p + usize::from(slab);
    let mut s = Vec::with_capacity(n);
    s.extend((0..p).map(|i| i as u32));
    s.extend((q..n).rev().map(|i| i as u32));
    if slab {
        s.push(p as u32);
    }
    s
}

/// The back-to-front sequence along an axis with coordinates `c`, or `None` when they are
/// not monotone.
fn axis_sequence(c: &[f64], e: f64) -> Option<Vec<u32>> {
    if c.len() < 2 {
        return Some(vec![0]);
    }
    if c.windows(2).all(|w| w[0] <= w[1]) {
        Some(sequence_sorted(c, e))
    } else if c.windows(2).all(|w| w[0] >= w[1]) {
        // Negation is exact and reverses every comparison: the same cells, sorted upwards.
        let neg: Vec<f64> = c.iter().map(|x| -x).collect();
        Some(sequence_sorted(&neg, -e))
    } else {
        None
    }
}

/// The viewer's coordinate along axis `a`: the eye's, or ∓∞ for an orthographic view.
fn axis_eye(view: &View, a: usize) -> f64 {
    match view {
        View::Perspective { eye } => eye[a],
        View::Orthographic { direction } => {
            if direction[a] > 0.0 {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            }
        }
    }
}

const AXES: [char; 3] = ['x', 'y', 'z'];

/// The three axis sequences, whether they are exact, and the caveat when not.
fn axis_sequences(grid: &Grid, view: &View) -> ([Vec<u32>; 3], Option<String>) {
    let dims = grid.dims();
    let why = match grid.geometry() {
        GridGeometry::Curvilinear { .. } => "a curvilinear grid".to_string(),
        _ => {
            let seqs: [Option<Vec<u32>>; 3] = std::array::from_fn(|a| {
                let c: Vec<f64> = (0..dims[a])
                    .map(|i| {
                        let mut ijk = [0; 3];
                        ijk[a] = i;
                        grid.point(ijk[0], ijk[1], ijk[2])[a]
                    })
                    .collect();
                axis_sequence(&c, axis_eye(view, a))
            });
            match seqs {
                [Some(x), Some(y), Some(z)] => return ([x, y, z], None),
                _ => {
                    let bad: Vec<String> = (0..3)
                        .filter(|&a| seqs[a].is_none())
                        .map(|a| AXES[a].to_string())
                        .collect();
                    format!(
                        "a rectilinear grid whose {} coordinates are not monotone",
                        bad.join(", ")
                    )
                }
            }
        }
    };
    let (eye, how) = logical_eye(grid, view);
    let seqs = std::array::from_fn(|a| {
        let c: Vec<f64> = (0..dims[a]).map(|i| i as f64).collect();
        axis_sequence(&c, eye[a]).unwrap_or_default()
    });
    (
        seqs,
        Some(format!(
            "{why}: the cells are in the lattice order of their indices ({how}), which is not \
             guaranteed to be a visibility order"
        )),
    )
}

/// The viewer in index space for the logical fallback, and how it was placed.
fn logical_eye(grid: &Grid, view: &View) -> ([f64; 3], &'static str) {
    let dims = grid.dims();
    let [ni, nj, _] = dims;
    match view {
        View::Perspective { eye } => {
            let d2 = |idx: usize| {
                let p = grid.point(idx % ni, (idx / ni) % nj, idx / (ni * nj));
                let d: f64 = (0..3).map(|a| (p[a] - eye[a]) * (p[a] - eye[a])).sum();
                (if d.is_nan() { f64::INFINITY } else { d }, idx)
            };
            // The nearest point, ties to the smallest index: the same at any thread count.
            let (_, idx) = (0..grid.num_points())
                .into_par_iter()
                .with_min_len(1 << 14)
                .map(d2)
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .unwrap_or((0.0, 0));
            let ijk = [idx % ni, (idx / ni) % nj, idx / (ni * nj)];
            (
                ijk.map(|x| x as f64),
                "the eye placed at its nearest grid point",
            )
        }
        View::Orthographic { direction } => {
            let e = std::array::from_fn(|a| {
                let g = mean_axis(grid, a);
                let s: f64 = (0..3).map(|b| g[b] * direction[b]).sum();
                if s > 0.0 {
                    f64::NEG_INFINITY
                } else {
                    f64::INFINITY
                }
            });
            (
                e,
                "the direction compared with the grid's mean axis vectors",
            )
        }
    }
}

/// The sum, over the grid lines along axis `a`, of the line's last point minus its first.
fn mean_axis(grid: &Grid, a: usize) -> [f64; 3] {
    let dims = grid.dims();
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    let mut g = [0.0; 3];
    for u in 0..dims[b] {
        for v in 0..dims[c] {
            let at = |t: usize| {
                let mut ijk = [0; 3];
                ijk[a] = t;
                ijk[b] = u;
                ijk[c] = v;
                grid.point(ijk[0], ijk[1], ijk[2])
            };
            let (p, q) = (at(0), at(dims[a] - 1));
            for x in 0..3 {
                g[x] += q[x] - p[x];
            }
        }
    }
    g
}

/// The kept cells in the lexicographic order of the axis sequences (z outermost).
fn product(seqs: &[Vec<u32>; 3], cd: [usize; 3], kept: &Kept) -> Vec<u32> {
    let (nx, ny) = (cd[0], cd[1]);
    let slab = |&k: &u32| {
        let mut out = Vec::with_capacity(nx * ny);
        for &j in &seqs[1] {
            let base = nx * (j as usize + ny * k as usize);
            match &kept.map {
                None => out.extend(seqs[0].iter().map(|&i| (base + i as usize) as u32)),
                Some(m) => out.extend(
                    seqs[0]
                        .iter()
                        .map(|&i| m[base + i as usize])
                        .filter(|&c| c != NONE),
                ),
            }
        }
        out
    };
    // Slabs in parallel; `collect` keeps the sequence order.
    let slabs: Vec<Vec<u32>> = seqs[2].par_iter().map(slab).collect();
    let mut cells = Vec::with_capacity(kept.count);
    for s in slabs {
        cells.extend(s);
    }
    cells
}

/// The back-to-front order of the hexahedra (or quads) of a grid, in `to_mixed` numbering.
fn hex_order(grid: &Grid, view: &View, kept: &Kept) -> Result<LatticeOrder, SortError> {
    view.validate()?;
    if kept.count == 0 {
        return Ok(LatticeOrder {
            cells: Vec::new(),
            exact: true,
            caveat: None,
        });
    }
    let (seqs, caveat) = axis_sequences(grid, view);
    Ok(LatticeOrder {
        cells: product(&seqs, grid.cell_dims(), kept),
        exact: caveat.is_none(),
        caveat,
    })
}

fn finish(mut o: LatticeOrder, direction: Direction) -> LatticeOrder {
    if direction == Direction::FrontToBack {
        // The reverse of a back-to-front visibility order is a front-to-back one.
        o.cells.reverse();
    }
    o
}

/// Back-to-front (or front-to-back) order of the cells of a structured grid for a view.
///
/// Cells are numbered as [`Grid::to_mixed`] numbers them: `i + nx·(j + ny·k)`
/// (`nx = dims[0] − 1` etc.) when nothing is blanked; cells with a blanked corner are left
/// out and the rest renumbered consecutively, so the ids index the cells of `to_mixed`.
/// Uniform and rectilinear grids (with monotone coordinates) get an exact order;
/// curvilinear grids the logical analogue, with `exact: false` and a caveat. See the module
/// docs for the construction and its proof.
///
/// # Errors
/// [`SortError::BadView`] for an unusable view; [`SortError::Unsupported`] when the grid's
/// visibility does not have one entry per point.
pub fn grid_order(
    grid: &Grid,
    view: &View,
    direction: Direction,
) -> Result<LatticeOrder, SortError> {
    let kept = Kept::of(grid)?;
    Ok(finish(hex_order(grid, view, &kept)?, direction))
}

/// The most tetrahedra one hexahedron is split into by [`Grid::to_tet_mesh`].
const MAX_TETS_PER_HEX: usize = 6;

/// Back-to-front (or front-to-back) order of the tetrahedra that [`Grid::to_tet_mesh`] made
/// from `grid`.
///
/// The hexahedra are ordered by [`grid_order`], and the ≤ 6 tetrahedra inside each one by an
/// exact topological sort of their shared faces: across a shared face the tetrahedron on the
/// viewer's side ([`View::side`]) is drawn later. A hexahedron is convex, so within it that
/// is Williams' MPVO on a convex mesh, which is a visibility order when it is acyclic. The
/// split of a hexahedron is a cone from one corner over fan-triangulated faces (a pulling
/// triangulation, which is regular and so acyclic from every viewpoint, Edelsbrunner 1990
/// \[recalled\]); a cycle is still detected, and if one ever occurs its tetrahedra are drawn in
/// index order and the result is marked `exact: false`.
///
/// Tetrahedra in different hexahedra are ordered correctly too: each lies inside its
/// hexahedron, so a ray through the interior of tetrahedron a and then of tetrahedron b
/// passes through the interiors of their hexahedra in the same order, which are drawn in that
/// (reversed) order, each hexahedron's tetrahedra contiguously.
///
/// # Errors
/// [`SortError::BadView`] for an unusable view; [`SortError::Unsupported`] when `tets` was
/// not made from `grid` by `to_tet_mesh` (other points, no parent cells, a parent that is not
/// a kept cell, more than 6 tetrahedra in a hexahedron, or a tetrahedron with a vertex that
/// is not a corner of its parent).
pub fn grid_tet_order(
    grid: &Grid,
    tets: &TetMesh,
    view: &View,
    direction: Direction,
) -> Result<LatticeOrder, SortError> {
    let kept = Kept::of(grid)?;
    let hexes = hex_order(grid, view, &kept)?;
    same_points(grid, tets)?;
    let n = tets.num_cells();
    if n == 0 {
        return Ok(finish(hexes, direction));
    }
    let parent = tets.parent_cells().ok_or_else(|| {
        SortError::Unsupported(
            "the tetrahedral mesh has no parent cells: it was not made from a grid".into(),
        )
    })?;
    if parent.len() != n {
        return Err(SortError::Unsupported(format!(
            "{} parent ids for {n} tetrahedra",
            parent.len()
        )));
    }
    // The tetrahedra of each kept cell, in increasing id: a counting sort by parent.
    let mut start = vec![0usize; kept.count + 1];
    for (t, &p) in parent.iter().enumerate() {
        let Some(s) = start.get_mut(p as usize + 1) else {
            return Err(SortError::Unsupported(format!(
                "tetrahedron {t} has parent {p}, but the grid has {} cells",
                kept.count
            )));
        };
        *s += 1;
        if *s > MAX_TETS_PER_HEX {
            return Err(SortError::Unsupported(format!(
                "cell {p} has more than {MAX_TETS_PER_HEX} tetrahedra"
            )));
        }
    }
    for h in 0..kept.count {
        start[h + 1] += start[h];
    }
    let mut members = vec![0u32; n];
    let mut at = start.clone();
    for (t, &p) in parent.iter().enumerate() {
        members[at[p as usize]] = t as u32;
        at[p as usize] += 1;
    }
    // The grid cell of each kept cell, for the corner check.
    let grid_cell: Vec<u32> = match &kept.map {
        None => (0..kept.count as u32).collect(),
        Some(m) => (0..m.len() as u32)
            .filter(|&g| m[g as usize] != NONE)
            .collect(),
    };
    let locals: Vec<Result<Local, SortError>> = hexes
        .cells
        .par_iter()
        .with_min_len(1024)
        .map(|&h| {
            let ids = &members[start[h as usize]..start[h as usize + 1]];
            check_corners(grid, tets, grid_cell[h as usize], ids)?;
            Ok(local_order(tets, ids, view))
        })
        .collect();
    let mut cells = Vec::with_capacity(n);
    let mut cyclic = 0usize;
    for l in locals {
        let l = l?;
        cells.extend_from_slice(&l.order[..l.len]);
        cyclic += usize::from(l.cyclic);
    }
    let mut caveat = hexes.caveat;
    let out_of_range = tets
        .points()
        .par_iter()
        .with_min_len(1 << 14)
        .any(|p| p.iter().any(|&x| !Domain::EXACT.contains(x)));
    if out_of_range {
        add_caveat(
            &mut caveat,
            "a point coordinate is outside 0 or [2^-142, 2^201], where the exact predicates of \
             the local sorts could overflow"
                .into(),
        );
    }
    if cyclic > 0 {
        add_caveat(
            &mut caveat,
            format!(
                "the tetrahedra of {cyclic} hexahedra have a cyclic visibility relation from \
                 this view; each such hexahedron's tetrahedra are drawn in index order"
            ),
        );
    }
    Ok(finish(
        LatticeOrder {
            cells,
            exact: hexes.exact && cyclic == 0 && !out_of_range,
            caveat,
        },
        direction,
    ))
}

/// Appends `c` to the caveat.
fn add_caveat(caveat: &mut Option<String>, c: String) {
    *caveat = Some(match caveat.take() {
        Some(h) => format!("{h}; {c}"),
        None => c,
    });
}

/// Checks that the mesh has exactly the grid's points.
fn same_points(grid: &Grid, tets: &TetMesh) -> Result<(), SortError> {
    let [ni, nj, nk] = grid.dims();
    let pts = tets.points();
    let differ = || {
        SortError::Unsupported(
            "the tetrahedral mesh does not have the grid's points: it was not made from this \
             grid"
                .into(),
        )
    };
    if pts.len() != grid.num_points() {
        return Err(differ());
    }
    let mut idx = 0;
    for k in 0..nk {
        for j in 0..nj {
            for i in 0..ni {
                if pts[idx] != grid.point(i, j, k) {
                    return Err(differ());
                }
                idx += 1;
            }
        }
    }
    Ok(())
}

/// Checks that every vertex of the tetrahedra `ids` is a corner of grid cell `g`.
fn check_corners(grid: &Grid, tets: &TetMesh, g: u32, ids: &[u32]) -> Result<(), SortError> {
    let cd = grid.cell_dims();
    let g = g as usize;
    let ijk = [g % cd[0], (g / cd[0]) % cd[1], g / (cd[0] * cd[1])];
    let mut corner = [u32::MAX; 8];
    for (c, p) in corner.iter_mut().zip(corners(grid, ijk)) {
        *c = p as u32;
    }
    for &t in ids {
        let cell = tets.cells()[t as usize];
        if !cell.iter().all(|v| corner.contains(v)) {
            return Err(SortError::Unsupported(format!(
                "tetrahedron {t} {cell:?} has a vertex that is not a corner of its grid cell"
            )));
        }
    }
    Ok(())
}

/// The back-to-front order of the tetrahedra of one hexahedron.
struct Local {
    order: [u32; MAX_TETS_PER_HEX],
    len: usize,
    cyclic: bool,
}

/// Kahn's topological sort of the shared-face relation of the tetrahedra `ids` (at most 6),
/// smallest local index first among the ready ones; on a cycle the rest follow in index
/// order.
fn local_order(tets: &TetMesh, ids: &[u32], view: &View) -> Local {
    let pts = tets.points();
    let cells = tets.cells();
    let m = ids.len().min(MAX_TETS_PER_HEX);
    // behind[x]: the local tetrahedra that must be drawn before x.
    let mut behind = [0u8; MAX_TETS_PER_HEX];
    for a in 0..m {
        let ta = cells[ids[a] as usize];
        for b in a + 1..m {
            let tb = cells[ids[b] as usize];
            let mut shared = [0u32; 3];
            let mut ns = 0;
            for v in ta {
                if tb.contains(&v) {
                    if let Some(s) = shared.get_mut(ns) {
                        *s = v;
                    }
                    ns += 1;
                }
            }
            let (3, Some(&fa), Some(&fb)) = (
                ns,
                ta.iter().find(|v| !tb.contains(v)),
                tb.iter().find(|v| !ta.contains(v)),
            ) else {
                continue;
            };
            let [p, q, r] = [0, 1, 2].map(|i| pts[shared[i] as usize]);
            let s = view.side(p, q, r);
            if s == Orientation::Zero {
                continue;
            }
            // The tetrahedron on the viewer's side of the face is in front. The other one's
            // apex is asked only when this one is flat.
            let oa = orient3d(p, q, r, pts[fa as usize]);
            let a_front = if oa != Orientation::Zero {
                oa == s
            } else {
                match orient3d(p, q, r, pts[fb as usize]) {
                    Orientation::Zero => continue,
                    ob => ob != s,
                }
            };
            if a_front {
                behind[a] |= 1 << b;
            } else {
                behind[b] |= 1 << a;
            }
        }
    }
    let mut out = Local {
        order: [0; MAX_TETS_PER_HEX],
        len: 0,
        cyclic: false,
    };
    let mut placed = 0u8;
    while out.len < m {
        let ready = (0..m).find(|&x| placed & (1 << x) == 0 && behind[x] & !placed == 0);
        let x = match ready {
            Some(x) => x,
            None => {
                out.cyclic = true;
                (0..m).find(|&x| placed & (1 << x) == 0).unwrap_or(0)
            }
        };
        placed |= 1 << x;
        out.order[out.len] = ids[x];
        out.len += 1;
    }
    out
}

/// An axis-aligned octree: a node is a leaf (an index the caller chose), empty, or has 8
/// children in the order x low/high fastest, then y, then z (child `x + 2y + 4z`, where 1 is
/// the side above the centre plane).
///
/// Dropping a tree is iterative, so a tree of any depth can be dropped; because of that
/// `Drop`, a `Node`'s children cannot be moved out by a pattern (match on a reference).
#[derive(Debug)]
pub enum Octree {
    /// A leaf holding the caller's index.
    Leaf(u32),
    /// An empty region: nothing to draw.
    Empty,
    /// An inner node split by the three planes through `center`.
    Node {
        /// The point where the three splitting planes meet.
        center: [f64; 3],
        /// The 8 children, x fastest, then y, then z.
        children: Box<[Octree; 8]>,
    },
}

impl Octree {
    /// An inner node.
    #[must_use]
    pub fn node(center: [f64; 3], children: [Octree; 8]) -> Self {
        Self::Node {
            center,
            children: Box::new(children),
        }
    }

    /// Moves the inner children of this node onto `stack`, leaving `Empty` behind.
    fn take_inner(&mut self, stack: &mut Vec<Octree>) {
        if let Self::Node { children, .. } = self {
            for c in children.iter_mut() {
                if matches!(c, Self::Node { .. }) {
                    stack.push(std::mem::replace(c, Self::Empty));
                }
            }
        }
    }
}

impl Drop for Octree {
    fn drop(&mut self) {
        let mut stack = Vec::new();
        self.take_inner(&mut stack);
        while let Some(mut n) = stack.pop() {
            // `n` keeps only leaves once emptied, so its own drop goes no deeper.
            n.take_inner(&mut stack);
        }
    }
}

/// The back-to-front order of the 8 children of a node with centre `c`.
fn child_order(c: &[f64; 3], view: &View) -> [usize; 8] {
    // Per axis: whether the upper child is the far one, by an exact coordinate comparison
    // (an eye on the plane, or a direction along it, may take either: the lower goes first).
    let far_high: [bool; 3] = std::array::from_fn(|a| match view {
        View::Perspective { eye } => eye[a] < c[a],
        View::Orthographic { direction } => direction[a] > 0.0,
    });
    let seq = |a: usize| if far_high[a] { [1, 0] } else { [0, 1] };
    let mut out = [0; 8];
    let mut n = 0;
    for z in seq(2) {
        for y in seq(1) {
            for x in seq(0) {
                out[n] = x + 2 * y + 4 * z;
                n += 1;
            }
        }
    }
    out
}

/// The leaves of an octree in back-to-front (or front-to-back) order for a view; `Empty`
/// nodes give nothing. At each node the children are ordered by the side of each centre
/// plane the viewer is on (exact coordinate comparisons; for an orthographic view, the signs
/// of the direction), recursively; the traversal uses an explicit stack, so any depth works.
/// The order is a visibility order when each node's children tile it (the centre lies in the
/// node's box): see the module docs.
#[must_use]
pub fn octree_order(root: &Octree, view: &View, direction: Direction) -> Vec<u32> {
    let mut out = Vec::new();
    let mut stack = vec![root];
    while let Some(n) = stack.pop() {
        match n {
            Octree::Leaf(id) => out.push(*id),
            Octree::Empty => {}
            Octree::Node { center, children } => {
                for &c in child_order(center, view).iter().rev() {
                    stack.push(&children[c]);
                }
            }
        }
    }
    if direction == Direction::FrontToBack {
        out.reverse();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use tetvis_mesh::ids::{CellId, FACE_VERTICES};
    use tetvis_mesh::random::samples::uniform;

    /// An axis-aligned box.
    #[derive(Copy, Clone, Debug)]
    struct Aabb {
        min: [f64; 3],
        max: [f64; 3],
    }

    impl Aabb {
        fn of(points: impl Iterator<Item = [f64; 3]>) -> Self {
            let mut b = Self {
                min: [f64::INFINITY; 3],
                max: [f64::NEG_INFINITY; 3],
            };
            for p in points {
                for (a, &x) in p.iter().enumerate() {
                    b.min[a] = b.min[a].min(x);
                    b.max[a] = b.max[a].max(x);
                }
            }
            b
        }

        fn solid(&self) -> bool {
            (0..3).all(|a| self.min[a] < self.max[a])
        }
    }

    /// Exactly whether the viewer is on a's side of every axis-aligned plane separating the
    /// boxes a and b (and there is one). That is necessary for a ray from the viewer to pass
    /// through the interior of a and then that of b: the ray crosses each separating plane
    /// once, from the viewer's side. So an order that draws b before a whenever this holds
    /// is a visibility order. Every decision is a comparison of two coordinates.
    fn may_occlude(a: &Aabb, b: &Aabb, view: &View) -> bool {
        let mut separated = false;
        for ax in 0..3 {
            let a_below = a.max[ax] <= b.min[ax];
            let a_above = b.max[ax] <= a.min[ax];
            if !(a_below || a_above) {
                continue;
            }
            separated = true;
            // The plane nearest a is the strictest: x = a.max (a below) or x = a.min.
            let viewer_on_a_side = match view {
                View::Perspective { eye } => {
                    if a_below {
                        eye[ax] < a.max[ax]
                    } else {
                        eye[ax] > a.min[ax]
                    }
                }
                View::Orthographic { direction } => {
                    if a_below {
                        direction[ax] > 0.0
                    } else {
                        direction[ax] < 0.0
                    }
                }
            };
            if !viewer_on_a_side {
                return false;
            }
        }
        separated
    }

    /// Checks that `order` (back to front) is a permutation of the boxes and draws b before
    /// a whenever a may occlude b; returns how many pairs were constrained.
    fn check_boxes(boxes: &[Aabb], order: &[u32], view: &View) -> usize {
        let mut pos = vec![usize::MAX; boxes.len()];
        for (i, &c) in order.iter().enumerate() {
            assert_eq!(pos[c as usize], usize::MAX, "cell {c} twice");
            pos[c as usize] = i;
        }
        assert!(pos.iter().all(|&p| p != usize::MAX), "not every cell");
        let mut constrained = 0;
        for (a, ba) in boxes.iter().enumerate() {
            for (b, bb) in boxes.iter().enumerate() {
                if a != b && ba.solid() && bb.solid() && may_occlude(ba, bb, view) {
                    constrained += 1;
                    assert!(
                        pos[b] < pos[a],
                        "{view:?}: cell {a} {ba:?} may occlude {b} {bb:?} but is drawn first"
                    );
                }
            }
        }
        constrained
    }

    /// The boxes of the cells of `to_mixed`, in its numbering.
    fn mixed_boxes(grid: &Grid) -> Vec<Aabb> {
        let m = grid.to_mixed().expect("a valid grid");
        (0..m.num_cells())
            .map(|c| Aabb::of(m.cell(c).iter().map(|&p| m.points[p as usize])))
            .collect()
    }

    /// Viewer coordinates along an axis: outside, on every plane, inside every cell.
    fn probe_values(c: &[f64]) -> Vec<f64> {
        let (lo, hi) = c
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        let mut v = vec![lo - 1.5, hi + 0.75];
        v.extend_from_slice(c);
        v.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        v
    }

    fn orthographic_views() -> Vec<View> {
        let mut v = Vec::new();
        for x in -1..=1 {
            for y in -1..=1 {
                for z in -1..=1 {
                    if (x, y, z) != (0, 0, 0) {
                        v.push(View::Orthographic {
                            direction: [f64::from(x), f64::from(y) * 0.3, f64::from(z) * 2.0],
                        });
                    }
                }
            }
        }
        v
    }

    /// Checks `grid_order` on `grid` from eyes on a lattice of probe values and from
    /// orthographic directions; returns the number of constrained pairs.
    fn check_grid(grid: &Grid, coords: [&[f64]; 3]) -> usize {
        let boxes = mixed_boxes(grid);
        let [px, py, pz] = coords.map(probe_values);
        let mut views = orthographic_views();
        for &x in &px {
            for &y in &py {
                for &z in &pz {
                    views.push(View::Perspective { eye: [x, y, z] });
                }
            }
        }
        let mut constrained = 0;
        for v in &views {
            let o = grid_order(grid, v, Direction::BackToFront).expect("a valid view");
            assert!(o.exact && o.caveat.is_none());
            constrained += check_boxes(&boxes, &o.cells, v);
            let mut f = grid_order(grid, v, Direction::FrontToBack).expect("a valid view");
            f.cells.reverse();
            assert_eq!(f.cells, o.cells, "front to back is the reverse");
        }
        constrained
    }

    fn rectilinear(x: &[f64], y: &[f64], z: &[f64]) -> Grid {
        Grid::new(
            [x.len(), y.len(), z.len()],
            GridGeometry::Rectilinear {
                x: x.to_vec(),
                y: y.to_vec(),
                z: z.to_vec(),
            },
        )
        .expect("a valid grid")
    }

    #[test]
    fn uniform_grid_orders_are_visibility_orders() {
        let g = Grid::new(
            [5, 4, 6],
            GridGeometry::Uniform {
                origin: [0.5, -1.0, 2.0],
                spacing: [1.0, 0.5, 2.0],
            },
        )
        .expect("a valid grid");
        let c = |a: usize, n: usize| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let mut ijk = [0; 3];
                    ijk[a] = i;
                    g.point(ijk[0], ijk[1], ijk[2])[a]
                })
                .collect()
        };
        let (x, y, z) = (c(0, 5), c(1, 4), c(2, 6));
        assert!(check_grid(&g, [&x, &y, &z]) > 100_000);
    }

    #[test]
    fn rectilinear_grid_orders_are_visibility_orders() {
        // Uneven, one decreasing axis, and one with a repeated coordinate (a flat layer).
        let x = [0.0, 0.1, 1.5, 1.7, 4.0];
        let y = [3.0, 2.5, -1.0, -7.25];
        let z = [-2.0, -1.0, -1.0, 0.5, 0.625, 9.0];
        let g = rectilinear(&x, &y, &z);
        assert!(check_grid(&g, [&x, &y, &z]) > 100_000);
        // Uniform with negative spacing: decreasing coordinates.
        let g = Grid::new(
            [3, 4, 2],
            GridGeometry::Uniform {
                origin: [1.0, 2.0, 3.0],
                spacing: [-0.5, 1.25, -3.0],
            },
        )
        .expect("a valid grid");
        let x = [1.0, 0.5, 0.0];
        let y = [2.0, 3.25, 4.5, 5.75];
        let z = [3.0, 0.0];
        assert!(check_grid(&g, [&x, &y, &z]) > 1000);
    }

    #[test]
    fn a_wrong_order_fails_the_check() {
        // The checker is not vacuous: the reversed order violates it.
        let x = [0.0, 1.0, 2.0];
        let g = rectilinear(&x, &x, &x);
        let boxes = mixed_boxes(&g);
        let v = View::Perspective {
            eye: [0.5, -3.0, 1.5],
        };
        let mut o = grid_order(&g, &v, Direction::BackToFront)
            .expect("valid")
            .cells;
        o.reverse();
        let bad = std::panic::catch_unwind(|| check_boxes(&boxes, &o, &v));
        assert!(bad.is_err());
        // And the axis comparisons agree with the exact plane predicate.
        let on = |h: f64| ([h, 0.0, 0.0], [h, 1.0, 0.0], [h, 0.0, 1.0]);
        for h in [-3.5, 0.5, 0.0, 1.0] {
            let (a, b, c) = on(h);
            let side = v.side(a, b, c);
            let e = axis_eye(&v, 0);
            assert_eq!(
                side,
                match e.partial_cmp(&h) {
                    Some(std::cmp::Ordering::Greater) => Orientation::Positive,
                    Some(std::cmp::Ordering::Less) => Orientation::Negative,
                    _ => Orientation::Zero,
                }
            );
        }
    }

    /// Asserts that the order is marked inexact with a caveat that mentions `why`.
    fn assert_inexact(o: &LatticeOrder, why: &str) {
        assert!(!o.exact, "{o:?}");
        assert!(
            o.caveat.as_deref().is_some_and(|c| c.contains(why)),
            "{:?}",
            o.caveat
        );
    }

    fn from_eye(g: &Grid, eye: [f64; 3]) -> Result<LatticeOrder, SortError> {
        grid_order(g, &View::Perspective { eye }, Direction::BackToFront)
    }

    #[test]
    fn blanked_cells_are_numbered_as_to_mixed() {
        let x = [0.0, 1.0, 2.5, 3.0, 4.0];
        let y = [0.0, 0.5, 1.0];
        let z = [-1.0, 0.0, 2.0, 3.0];
        let mut g = rectilinear(&x, &y, &z);
        let mut vis = vec![true; g.num_points()];
        vis[g.point_index(2, 1, 1)] = false;
        vis[g.point_index(0, 0, 3)] = false;
        g.visible = Some(vis);
        let m = g.to_mixed().expect("a valid grid");
        assert!(m.num_cells() < g.num_cells());
        let o = from_eye(&g, [1.2, 0.7, 0.5]).expect("valid");
        assert_eq!(o.cells.len(), m.num_cells());
        assert!(check_grid(&g, [&x, &y, &z]) > 1000);
        g.visible = Some(vec![true; 3]);
        assert!(matches!(
            from_eye(&g, [0.0; 3]),
            Err(SortError::Unsupported(_))
        ));
    }

    #[test]
    fn flat_grids_and_bad_views() {
        // A 2D grid orders its quads; a line of points has no cells, as in to_mixed.
        let g = rectilinear(&[0.0, 1.0, 3.0], &[0.5], &[0.0, 1.0, 2.0, 4.0]);
        let o = from_eye(&g, [2.0, 1.0, 1.5]).expect("valid");
        assert_eq!(o.cells.len(), g.to_mixed().expect("valid").num_cells());
        assert_eq!(o.cells.len(), 6);
        let line = rectilinear(&[0.0, 1.0, 3.0], &[0.5], &[0.0]);
        let o = from_eye(&line, [0.0; 3]).expect("valid");
        assert!(o.cells.is_empty() && o.exact);
        let e = grid_order(
            &g,
            &View::Orthographic {
                direction: [0.0; 3],
            },
            Direction::BackToFront,
        );
        assert!(matches!(e, Err(SortError::BadView(_))));
    }

    #[test]
    fn curvilinear_grids_get_the_logical_order_with_a_caveat() {
        let u = Grid::new(
            [4, 3, 5],
            GridGeometry::Uniform {
                origin: [0.0; 3],
                spacing: [1.0, 2.0, 0.5],
            },
        )
        .expect("valid");
        let c =
            Grid::new(u.dims(), GridGeometry::Curvilinear { points: u.points() }).expect("valid");
        let v = View::Orthographic {
            direction: [0.3, -1.0, 0.2],
        };
        let oc = grid_order(&c, &v, Direction::BackToFront).expect("valid");
        let ou = grid_order(&u, &v, Direction::BackToFront).expect("valid");
        assert_inexact(&oc, "curvilinear");
        // Unbent, the logical order of an orthographic view is the exact one.
        assert_eq!(oc.cells, ou.cells);
        let p = View::Perspective {
            eye: [1.4, 2.9, -0.3],
        };
        let mut oc = grid_order(&c, &p, Direction::BackToFront)
            .expect("valid")
            .cells;
        oc.sort_unstable();
        assert_eq!(oc, (0..u.num_cells() as u32).collect::<Vec<_>>());
        // A rectilinear grid with a coordinate out of order falls back the same way.
        let r = rectilinear(&[0.0, 2.0, 1.0], &[0.0, 1.0], &[0.0, 1.0]);
        let o = grid_order(&r, &p, Direction::BackToFront).expect("valid");
        assert_inexact(&o, "x coordinates");
        assert_eq!(o.cells.len(), 2);
    }

    /// Seeded choices in 0..k, from the shared sample generator.
    struct Picks(Vec<f64>, usize);
    impl Picks {
        fn new(seed: u64) -> Self {
            Self(uniform(3000, seed).into_iter().flatten().collect(), 0)
        }
        fn pick(&mut self, k: usize) -> usize {
            self.1 = (self.1 + 1) % self.0.len();
            ((self.0[self.1] * k as f64) as usize).min(k - 1)
        }
    }

    /// A random octree over `b`: returns the tree, and pushes each leaf's box (its index is
    /// the leaf id) and each centre.
    fn random_octree(
        r: &mut Picks,
        b: Aabb,
        depth: u32,
        leaves: &mut Vec<Aabb>,
        centres: &mut Vec<[f64; 3]>,
    ) -> Octree {
        let roll = r.pick(8);
        if depth == 0 || (depth < 3 && roll < 3) {
            if roll == 0 {
                return Octree::Empty;
            }
            leaves.push(b);
            return Octree::Leaf(leaves.len() as u32 - 1);
        }
        // Centres at dyadic fractions, so that eyes can sit exactly on them.
        let fr = [0.25, 0.5, 0.5, 0.625, 0.75];
        let c: [f64; 3] =
            std::array::from_fn(|a| b.min[a] + (b.max[a] - b.min[a]) * fr[r.pick(fr.len())]);
        centres.push(c);
        let children = std::array::from_fn(|i| {
            let mut cb = b;
            for (a, &x) in c.iter().enumerate() {
                if (i >> a) & 1 == 0 {
                    cb.max[a] = x;
                } else {
                    cb.min[a] = x;
                }
            }
            random_octree(r, cb, depth - 1, leaves, centres)
        });
        Octree::node(c, children)
    }

    #[test]
    fn octree_orders_are_visibility_orders() {
        let mut constrained = 0;
        for seed in 0..6 {
            let mut r = Picks::new(seed);
            let (mut leaves, mut centres) = (Vec::new(), Vec::new());
            let root = Aabb {
                min: [0.0, 0.0, -2.0],
                max: [8.0, 4.0, 6.0],
            };
            let t = random_octree(&mut r, root, 3, &mut leaves, &mut centres);
            let mut views = orthographic_views();
            // Eyes on centre planes, inside, and outside.
            let mut probes: Vec<[f64; 3]> = centres.iter().take(6).copied().collect();
            probes.extend([[-1.0, 2.0, 7.0], [3.3, 1.1, 0.7], [9.0, -1.0, -3.0]]);
            for p in &probes {
                for q in &probes {
                    views.push(View::Perspective {
                        eye: [p[0], q[1], p[2]],
                    });
                }
            }
            for v in &views {
                let o = octree_order(&t, v, Direction::BackToFront);
                // Only non-empty leaves appear: check on those boxes, renumbered.
                let mut f = octree_order(&t, v, Direction::FrontToBack);
                f.reverse();
                assert_eq!(f, o);
                constrained += check_boxes(&leaves, &o, v);
            }
        }
        assert!(constrained > 10_000, "{constrained}");
    }

    #[test]
    fn deep_octrees_are_traversed_and_dropped_without_recursion() {
        let depth = 100_000;
        let mut t = Octree::Leaf(0);
        for d in 1..=depth {
            let mut ch: [Octree; 8] = std::array::from_fn(|_| Octree::Empty);
            ch[0] = t;
            ch[7] = Octree::Leaf(d);
            t = Octree::node([1.0 / f64::from(d); 3], ch);
        }
        // The eye is above every centre: the low child is far, drawn first.
        let o = octree_order(
            &t,
            &View::Perspective { eye: [2.0; 3] },
            Direction::BackToFront,
        );
        assert_eq!(o.len(), depth as usize + 1);
        assert_eq!(o[0], 0);
        assert_eq!(o[depth as usize], depth);
        drop(t);
    }

    /// The interval of the line p + t·d inside tetrahedron `tp` (by its four face planes).
    fn clip(tp: [[f64; 3]; 4], p: [f64; 3], d: [f64; 3]) -> Option<(f64, f64)> {
        let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
        let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for f in FACE_VERTICES.iter() {
            let [a, b, c] = f.map(|i| tp[i]);
            // Outward normal for a positive tetrahedron.
            let n = cross(sub(b, a), sub(c, a));
            let num = dot(n, sub(a, p));
            let den = dot(n, d);
            if den.abs() < 1e-300 {
                if num < 0.0 {
                    return None;
                }
            } else if den > 0.0 {
                hi = hi.min(num / den);
            } else {
                lo = lo.max(num / den);
            }
        }
        (hi - lo > 1e-7).then_some((lo, hi))
    }

    /// A float ray test: rays from the viewer through points inside every tetrahedron; along
    /// each, the tetrahedra met (by more than a sliver) must be drawn later the nearer they
    /// are.
    fn check_rays(tets: &TetMesh, order: &[u32], view: &View) -> usize {
        let mut pos = vec![usize::MAX; tets.num_cells()];
        for (i, &c) in order.iter().enumerate() {
            pos[c as usize] = i;
        }
        assert!(pos.iter().all(|&p| p != usize::MAX), "a permutation");
        let weights = [[0.25; 4], [0.1, 0.2, 0.3, 0.4], [0.55, 0.15, 0.2, 0.1]];
        let mut checked = 0;
        for c in 0..tets.num_cells() {
            let tp = tets.cell_points(CellId(c as u32));
            for w in weights {
                let q: [f64; 3] = std::array::from_fn(|a| (0..4).map(|i| w[i] * tp[i][a]).sum());
                let (start, d, t_min) = match view {
                    View::Perspective { eye } => {
                        (*eye, [q[0] - eye[0], q[1] - eye[1], q[2] - eye[2]], 0.0)
                    }
                    View::Orthographic { direction } => (q, *direction, f64::NEG_INFINITY),
                };
                let mut hits: Vec<(f64, f64, usize)> = (0..tets.num_cells())
                    .filter_map(|k| {
                        let (lo, hi) = clip(tets.cell_points(CellId(k as u32)), start, d)?;
                        let lo = lo.max(t_min);
                        (hi - lo > 1e-7).then_some((lo, hi, k))
                    })
                    .collect();
                hits.sort_by(|a, b| a.0.total_cmp(&b.0));
                for win in hits.windows(2) {
                    let (near, far) = (win[0], win[1]);
                    assert!(near.1 <= far.0 + 1e-9, "overlapping tetrahedra");
                    assert!(
                        pos[far.2] < pos[near.2],
                        "{view:?}: tet {} is nearer than {} on a ray but drawn first",
                        near.2,
                        far.2
                    );
                    checked += 1;
                }
            }
        }
        checked
    }

    /// The exact MPVO condition on every shared face: the cell on the viewer's side is later.
    /// For a convex mesh this is a visibility order (Williams 1992).
    fn check_faces(tets: &TetMesh, order: &[u32], view: &View) -> usize {
        let mut pos = vec![0usize; tets.num_cells()];
        for (i, &c) in order.iter().enumerate() {
            pos[c as usize] = i;
        }
        let mut checked = 0;
        for c in 0..tets.num_cells() {
            let cid = CellId(c as u32);
            let tp = tets.cell_points(cid);
            for (i, f) in FACE_VERTICES.iter().enumerate() {
                let Some(n) = tets.neighbor(cid, i) else {
                    continue;
                };
                let [a, b, cc] = f.map(|k| tp[k]);
                match view.side(a, b, cc) {
                    // The outward side of c: the viewer sees n in front.
                    Orientation::Positive => assert!(pos[n.index()] > pos[c], "{view:?}"),
                    Orientation::Negative => assert!(pos[n.index()] < pos[c], "{view:?}"),
                    Orientation::Zero => continue,
                }
                checked += 1;
            }
        }
        checked
    }

    #[test]
    fn the_six_tetrahedra_of_a_cube_are_acyclic_from_every_probed_view() {
        let g = rectilinear(&[0.0, 1.0], &[0.0, 1.0], &[0.0, 1.0]);
        let (tets, _) = g.to_tet_mesh().expect("a valid grid");
        assert_eq!(tets.num_cells(), 6);
        let vals: Vec<f64> = (-6..=10).map(|i| f64::from(i) * 0.25).collect();
        let mut views = Vec::new();
        for &x in &vals {
            for &y in &vals {
                for &z in &vals {
                    views.push(View::Perspective { eye: [x, y, z] });
                }
            }
        }
        for x in -2..=2 {
            for y in -2..=2 {
                for z in -2..=2 {
                    if (x, y, z) != (0, 0, 0) {
                        views.push(View::Orthographic {
                            direction: [x, y, z].map(f64::from),
                        });
                    }
                }
            }
        }
        let mut checked = 0;
        for v in &views {
            let o = grid_tet_order(&g, &tets, v, Direction::BackToFront).expect("valid");
            assert!(o.exact, "{v:?}: {:?}", o.caveat);
            checked += check_faces(&tets, &o.cells, v);
        }
        assert!(checked > 10_000);
    }

    #[test]
    fn grid_tetrahedra_pass_the_ray_and_face_checks() {
        let grids = [
            rectilinear(&[0.0, 0.3, 2.0, 2.5], &[-1.0, 0.0, 1.5], &[4.0, 3.0, 0.5]),
            Grid::new(
                [3, 3, 2],
                GridGeometry::Uniform {
                    origin: [0.0; 3],
                    spacing: [1.0, 0.5, 2.0],
                },
            )
            .expect("valid"),
        ];
        let views = [
            View::Perspective {
                eye: [1.1, 0.4, 1.9],
            },
            View::Perspective {
                eye: [-3.0, 5.0, 2.0],
            },
            View::Perspective {
                eye: [0.3, 0.0, 7.0],
            },
            View::Orthographic {
                direction: [0.2, -1.0, 0.3],
            },
            View::Orthographic {
                direction: [0.0, 0.0, -1.0],
            },
        ];
        let mut rays = 0;
        for g in &grids {
            let (tets, _) = g.to_tet_mesh().expect("valid");
            for v in &views {
                let o = grid_tet_order(g, &tets, v, Direction::BackToFront).expect("valid");
                assert!(o.exact);
                rays += check_rays(&tets, &o.cells, v);
                assert!(check_faces(&tets, &o.cells, v) > 0);
                let mut f = grid_tet_order(g, &tets, v, Direction::FrontToBack).expect("valid");
                f.cells.reverse();
                assert_eq!(f.cells, o.cells);
            }
        }
        assert!(rays > 500, "{rays}");
    }

    #[test]
    fn tetrahedra_of_curvilinear_or_extreme_grids_are_marked_inexact() {
        let v = View::Perspective {
            eye: [0.3, 0.6, 0.45],
        };
        let tiny = rectilinear(&[0.0, 1e-50, 1.0], &[0.0, 1.0], &[0.0, 1.0]);
        let (tt, _) = tiny.to_tet_mesh().expect("valid");
        let o = grid_tet_order(&tiny, &tt, &v, Direction::BackToFront).expect("valid");
        assert_inexact(&o, "2^-142");
        assert_eq!(o.cells.len(), 12);
        let u = rectilinear(&[0.0, 0.5, 1.0], &[0.0, 1.0], &[0.0, 1.0]);
        let c =
            Grid::new(u.dims(), GridGeometry::Curvilinear { points: u.points() }).expect("valid");
        let (ct, _) = c.to_tet_mesh().expect("valid");
        let o = grid_tet_order(&c, &ct, &v, Direction::BackToFront).expect("valid");
        assert_inexact(&o, "curvilinear");
        assert_eq!(o.cells.len(), 12);
    }

    #[test]
    fn tetrahedra_from_another_grid_are_refused() {
        let g = rectilinear(&[0.0, 1.0, 2.0], &[0.0, 1.0], &[0.0, 1.0]);
        let other = rectilinear(&[0.0, 1.0, 3.0], &[0.0, 1.0], &[0.0, 1.0]);
        let (tets, _) = other.to_tet_mesh().expect("valid");
        let v = View::Perspective {
            eye: [0.3, 0.6, 0.45],
        };
        assert!(matches!(
            grid_tet_order(&g, &tets, &v, Direction::BackToFront),
            Err(SortError::Unsupported(_))
        ));
        // Same points, but plain tetrahedra without parents.
        let plain = TetMesh::new(g.points(), vec![[0, 1, 3, 7]]).expect("valid");
        assert!(matches!(
            grid_tet_order(&g, &plain, &v, Direction::BackToFront),
            Err(SortError::Unsupported(_))
        ));
        // Blanked: the tetrahedra of the kept cells only.
        let mut b = g.clone();
        let mut vis = vec![true; b.num_points()];
        vis[b.point_index(2, 0, 0)] = false;
        b.visible = Some(vis);
        let (bt, _) = b.to_tet_mesh().expect("valid");
        let o = grid_tet_order(&b, &bt, &v, Direction::BackToFront).expect("valid");
        assert_eq!(o.cells.len(), 6);
        assert!(check_faces(&bt, &o.cells, &v) > 0);
        // The full grid's tetrahedra do not belong to the blanked grid.
        let (gt, _) = g.to_tet_mesh().expect("valid");
        assert!(grid_tet_order(&b, &gt, &v, Direction::BackToFront).is_err());
    }
}
