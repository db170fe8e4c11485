//! [`Sorter`]: per-mesh sorting state, the method, and re-sorting for a new view.
//!
//! ```
//! use tetvis_mesh::delaunay::{triangulate, Options};
//! use tetvis_mesh::random::samples;
//! use tetvis_sort::{SortMethod, Sorter, View};
//!
//! let mesh = triangulate(&samples::uniform(500, 1), &Options::DEFAULT).expect("points").mesh;
//! let mut sorter = Sorter::new(&mesh, SortMethod::Mpvo).expect("manifold mesh");
//! let (order, report) = sorter.sort(&View::Perspective { eye: [2.0, 0.5, 0.3] }).expect("view");
//! assert!(report.exact && report.cycles.is_empty()); // Delaunay meshes are acyclic
//! assert_eq!(order.cells.len(), mesh.num_cells());
//! // A small camera move re-evaluates only the faces whose plane the eye may have crossed.
//! let (again, _) = sorter.sort(&View::Perspective { eye: [2.0, 0.52, 0.3] }).expect("view");
//! assert_eq!(again.cells.len(), mesh.num_cells());
//! ```

use std::sync::Arc;
use std::time::Instant;

use tetvis_mesh::{Grid, TetMesh};

use crate::centroid::centroid_order;
use crate::coherent::Repair;
use crate::lattice::grid_tet_order;
use crate::mpvo::{self, Extra, Faces, Sides};
use crate::nns::{nns, nns_mesh, NnsOptions};
use crate::report::SplitMesh;
use crate::report::{Order, SortReport};
use crate::split::Splitter;
use crate::view::{Direction, View};
use crate::{boundary, scc, SortError};

/// The sorting methods.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum SortMethod {
    /// Williams' MPVO on the face adjacency, with boundary constraints for non-convex meshes
    /// and cycle resolution by splitting.
    Mpvo,
    /// Newell–Newell–Sancha with splitting, for cells without adjacency.
    Nns,
    /// The order of a grid (or octree) from the viewpoint.
    Lattice,
    /// Centroid-depth sort (approximate; VTK's default), as a baseline.
    Centroid,
}

impl SortMethod {
    /// The name used on the command line and in reports.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Mpvo => "mpvo",
            Self::Nns => "nns",
            Self::Lattice => "lattice",
            Self::Centroid => "centroid",
        }
    }
}

/// Options of a [`Sorter`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct SortOptions {
    /// Back to front (the default) or front to back.
    pub direction: Direction,
    /// Whether cycles are resolved by splitting cells (on by default); without it they are
    /// reported, and their cells emitted by centroid depth, with `exact: false`.
    pub resolve_cycles: bool,
}

impl Default for SortOptions {
    fn default() -> Self {
        Self {
            direction: Direction::BackToFront,
            resolve_cycles: true,
        }
    }
}

/// Per-mesh sorting state. Build it once per mesh; [`Sorter::sort`] then orders the cells
/// for any number of views, re-using what the previous view established.
#[derive(Debug)]
pub struct Sorter<'m> {
    mesh: Held<'m>,
    /// The grid the mesh was made from (lattice order only).
    grid: Option<&'m Grid>,
    method: SortMethod,
    /// The options; change them between sorts as needed.
    pub options: SortOptions,
    faces: Option<Faces>,
    sides: Sides,
    repair: Repair,
    convex: bool,
}

/// The mesh a [`Sorter`] sorts: borrowed from the caller, or shared with it (so that a
/// cache can own both the mesh and its sorter).
#[derive(Debug)]
enum Held<'m> {
    Borrowed(&'m TetMesh),
    Shared(Arc<TetMesh>),
}

impl Held<'_> {
    fn get(&self) -> &TetMesh {
        match self {
            Held::Borrowed(m) => m,
            Held::Shared(m) => m,
        }
    }
}

impl Sorter<'static> {
    /// [`Sorter::new`] on a mesh the sorter shares with its caller instead of borrowing:
    /// for a cache that keeps the mesh and its sorter together.
    ///
    /// # Errors
    /// As [`Sorter::new`].
    pub fn new_shared(mesh: Arc<TetMesh>, method: SortMethod) -> Result<Self, SortError> {
        Self::prepare(Held::Shared(mesh), method)
    }
}

impl<'m> Sorter<'m> {
    /// Prepares to sort `mesh` with `method`. For MPVO this builds the face table (and the
    /// mesh's adjacency if it has none) and decides, exactly, whether the mesh is convex.
    ///
    /// # Errors
    /// [`SortError::NonManifold`] for MPVO on a mesh with non-manifold faces;
    /// [`SortError::NeedsGrid`] for the lattice order, which needs a grid.
    pub fn new(mesh: &'m TetMesh, method: SortMethod) -> Result<Self, SortError> {
        Self::prepare(Held::Borrowed(mesh), method)
    }

    fn prepare(held: Held<'m>, method: SortMethod) -> Result<Self, SortError> {
        let mesh = held.get();
        let (faces, convex) = Self::prepare_parts(mesh, method)?;
        Ok(Self {
            mesh: held,
            grid: None,
            method,
            options: SortOptions::default(),
            faces,
            sides: Sides::default(),
            repair: Repair::default(),
            convex,
        })
    }

    /// MPVO's face table and the convexity test (nothing for the other methods).
    fn prepare_parts(
        mesh: &TetMesh,
        method: SortMethod,
    ) -> Result<(Option<Faces>, bool), SortError> {
        Ok(match method {
            SortMethod::Mpvo => {
                // Independent passes over the mesh (the convexity test's search is
                // sequential): side by side.
                let _ = mesh.adjacency();
                let (faces, convex) =
                    rayon::join(|| Faces::build(mesh), || boundary::is_convex(mesh));
                (Some(faces?), convex)
            }
            SortMethod::Lattice => return Err(SortError::NeedsGrid),
            _ => (None, false),
        })
    }

    /// Prepares the lattice order of `tets`, the tetrahedra [`Grid::to_tet_mesh`] made from
    /// `grid`: hexahedra ordered from the viewpoint, the tetrahedra of each ordered exactly
    /// inside it. Exact for uniform and rectilinear grids.
    ///
    /// # Errors
    /// None yet; a mismatch between `grid` and `tets` is reported by [`Sorter::sort`].
    pub fn for_grid(grid: &'m Grid, tets: &'m TetMesh) -> Result<Self, SortError> {
        Ok(Self {
            mesh: Held::Borrowed(tets),
            grid: Some(grid),
            method: SortMethod::Lattice,
            options: SortOptions::default(),
            faces: None,
            sides: Sides::default(),
            repair: Repair::default(),
            convex: false,
        })
    }

    /// The mesh being sorted.
    #[must_use]
    pub fn mesh(&self) -> &TetMesh {
        self.mesh.get()
    }

    /// The sorting method.
    #[must_use]
    pub fn method(&self) -> SortMethod {
        self.method
    }

    /// Whether the mesh is convex (decided exactly when the sorter was built; MPVO methods
    /// only, `false` otherwise).
    #[must_use]
    pub fn is_convex(&self) -> bool {
        self.convex
    }

    /// Forgets the last view, so that the next sort starts from scratch.
    pub fn forget_view(&mut self) {
        self.sides.clear();
        self.repair.clear();
    }

    /// Heap bytes the sorter holds beyond the mesh (the mesh's adjacency is the mesh's).
    #[must_use]
    pub fn heap_bytes(&self) -> usize {
        self.faces.as_ref().map_or(0, Faces::heap_bytes)
            + self.sides.heap_bytes()
            + self.repair.heap_bytes()
    }

    /// Face slots (a face seen from one of its cells) whose side changed in the last sort,
    /// when it was incremental.
    #[must_use]
    pub fn faces_changed(&self) -> usize {
        self.sides.changed
    }

    /// Faces re-evaluated by the last sort (all interior faces after a full pass).
    #[must_use]
    pub fn faces_evaluated(&self) -> usize {
        self.sides.evaluated
    }

    /// Orders the cells for `view`.
    ///
    /// # Errors
    /// [`SortError::BadView`] for an unusable view; [`SortError::Unresolved`] when cycles
    /// could not be resolved within the split limit.
    pub fn sort(&mut self, view: &View) -> Result<(Order, SortReport), SortError> {
        view.validate()?;
        let start = Instant::now();
        let mut report = SortReport::new(self.method);
        let mut split = None;
        let cells = match self.method {
            SortMethod::Mpvo => {
                let (mut cells, s) = self.mpvo(view, &mut report)?;
                split = s;
                if self.options.direction == Direction::FrontToBack {
                    cells.reverse();
                }
                cells
            }
            SortMethod::Centroid => {
                report.caveat(
                    "centroid depth order: approximate, not a visibility order in general \
                     (large cells, non-convex meshes, cycles)",
                );
                let m = self.mesh.get();
                centroid_order(m.points(), m.cells(), view, self.options.direction)?
            }
            SortMethod::Lattice => {
                let Some(grid) = self.grid else {
                    return Err(SortError::Internal("the lattice order needs a grid".into()));
                };
                let o = grid_tet_order(grid, self.mesh.get(), view, self.options.direction)?;
                if let Some(c) = o.caveat {
                    report.caveat(c);
                }
                report.exact &= o.exact;
                o.cells
            }
            SortMethod::Nns => {
                let opts = NnsOptions {
                    direction: self.options.direction,
                    ..NnsOptions::for_cells(self.mesh.get().num_cells())
                };
                let (order, res) = nns_mesh(self.mesh.get(), view, &opts)?;
                report.constraints = res.comparisons as usize;
                report.split_cells = res.split_cells;
                if let Some(s) = &order.split {
                    (report.split_cells, report.pieces) = pieces(s, self.mesh.get().num_cells());
                }
                if res.unordered_pairs > 0 {
                    report.caveat(format!(
                        "{} pairs of cells could not be ordered (overlapping cells, or cuts \
                         thinner than the rounding)",
                        res.unordered_pairs
                    ));
                }
                split = order.split;
                order.cells
            }
        };
        report.cells = cells.len();
        report.seconds = start.elapsed().as_secs_f64();
        Ok((
            Order {
                cells,
                direction: self.options.direction,
                split,
            },
            report,
        ))
    }

    fn mpvo(
        &mut self,
        view: &View,
        report: &mut SortReport,
    ) -> Result<(Vec<u32>, Option<SplitMesh>), SortError> {
        let mesh = self.mesh.get();
        let Some(faces) = self.faces.as_ref() else {
            return Err(SortError::Internal("no face table".into()));
        };
        let t = Instant::now();
        self.sides.update(mesh, view);
        report
            .phases
            .push(("face sides", t.elapsed().as_secs_f64()));
        let t = Instant::now();
        let mut extra = if self.convex {
            Extra::default()
        } else {
            Self::boundary_extra(mesh, faces, view, false, report)
        };
        report
            .phases
            .push(("boundary constraints", t.elapsed().as_secs_f64()));
        let t = Instant::now();
        let mask = self.sides.mask();
        let face_edges: usize = mask.iter().map(|m| (m & 0x0F).count_ones() as usize).sum();
        report.constraints = face_edges + extra.len();
        report.boundary_constraints = extra.len();
        let mut order = Vec::new();
        let mut repaired = false;
        if !self.sides.full {
            // A small move: repair the previous order with the constraints that changed.
            let pending = self
                .sides
                .new_out
                .iter()
                .map(|&f| {
                    let u = faces.spatial(f / 4);
                    (u, faces.neighbors(u)[(f % 4) as usize])
                })
                .chain(extra.edges());
            let res = self
                .repair
                .repair(faces, mask, &extra, pending, mesh.num_cells() / 4);
            if let Ok(work) = res {
                order.extend_from_slice(self.repair.order());
                repaired = true;
                report.phases.push(("repair", t.elapsed().as_secs_f64()));
                report.repair_visits = Some(work);
            }
        }
        if !repaired {
            mpvo::kahn(faces, mask, &extra, &mut order);
            if order.len() < mesh.num_cells() && !self.convex {
                // Edges taken on a separating plane alone may close a cycle the geometry
                // does not have: decide every boundary pair exactly before believing it.
                report.caveats.clear();
                report.exact = true;
                extra = Self::boundary_extra(mesh, faces, view, true, report);
                report.constraints = face_edges + extra.len();
                report.boundary_constraints = extra.len();
                mpvo::kahn(faces, mask, &extra, &mut order);
            }
            if order.len() == mesh.num_cells() {
                self.repair.set(&order);
            } else {
                self.repair.clear();
            }
        }
        report
            .phases
            .push(("topological sort", t.elapsed().as_secs_f64()));
        if order.len() < mesh.num_cells() {
            let t = Instant::now();
            let split = self.finish_cycles(view, &extra, &mut order, report)?;
            report.phases.push(("cycles", t.elapsed().as_secs_f64()));
            return Ok((order, split));
        }
        Ok((order.into_iter().map(|k| faces.input(k)).collect(), None))
    }

    /// The boundary constraints of a non-convex mesh, in the spatial numbering.
    fn boundary_extra(
        mesh: &TetMesh,
        faces: &Faces,
        view: &View,
        exact_overlap: bool,
        report: &mut SortReport,
    ) -> Extra {
        let (edges, stats) = boundary::constraints(mesh, view, exact_overlap);
        if stats.intersecting > 0 {
            report.caveat(format!(
                "{} pairs of boundary cells have intersecting interiors: the mesh overlaps \
                 itself and no order is correct for them",
                stats.intersecting
            ));
        }
        let edges = edges
            .into_iter()
            .map(|(a, b)| (faces.spatial(a), faces.spatial(b)))
            .collect();
        Extra::new(mesh.num_cells(), edges)
    }

    /// Orders what Kahn's algorithm left: the strongly connected components of the rest, in
    /// topological order of their condensation. Components of more than one cell are
    /// visibility cycles: with [`SortOptions::resolve_cycles`] each is ordered by
    /// Newell–Newell–Sancha with splitting, as one block. That is exact: a ray that meets
    /// cells of a cycle, leaves them and comes back would put the cells between on the
    /// cycle too, so only the cells of the cycle need ordering among themselves.
    ///
    /// `order` holds spatial numbers on entry; on return it holds input cells, or the cells
    /// of the returned split mesh.
    fn finish_cycles(
        &self,
        view: &View,
        extra: &Extra,
        order: &mut Vec<u32>,
        report: &mut SortReport,
    ) -> Result<Option<SplitMesh>, SortError> {
        let mesh = self.mesh.get();
        let Some(faces) = self.faces.as_ref() else {
            return Err(SortError::Internal("no face table".into()));
        };
        let mut done = vec![false; mesh.num_cells()];
        for &c in order.iter() {
            done[c as usize] = true;
        }
        let rest: Vec<u32> = (0..mesh.num_cells() as u32)
            .filter(|&c| !done[c as usize])
            .collect();
        drop(done);
        let mask = self.sides.mask();
        let comps = scc::components(&rest, |c| {
            mpvo::successors(faces, mask, extra, c).collect::<Vec<_>>()
        });
        let mut sizes: Vec<usize> = comps.iter().map(Vec::len).filter(|&l| l > 1).collect();
        sizes.sort_unstable_by(|a, b| b.cmp(a));
        report.cycles = sizes;
        // From here on: input cells (which are also the splitter's ids of unsplit cells).
        for c in order.iter_mut() {
            *c = faces.input(*c);
        }
        let mut splitter = self.options.resolve_cycles.then(|| Splitter::new(mesh));
        let mut unordered = 0usize;
        for comp in comps {
            let mut comp: Vec<u32> = comp.into_iter().map(|c| faces.input(c)).collect();
            if comp.len() == 1 {
                order.push(comp[0]);
                continue;
            }
            comp.sort_unstable();
            if let Some(sp) = splitter.as_mut() {
                let opts = NnsOptions::for_cells(comp.len());
                let res = nns(sp, &comp, view, &opts)?;
                unordered += res.unordered_pairs;
                order.extend(res.order);
            } else {
                // Without splitting, draw the cycle's cells by centroid depth, farthest first.
                let depth = |c: u32| {
                    let p = mesh.cell_points(tetvis_mesh::CellId(c));
                    let m: [f64; 3] =
                        std::array::from_fn(|k| (p[0][k] + p[1][k] + p[2][k] + p[3][k]) / 4.0);
                    view.depth(m)
                };
                comp.sort_by(|&a, &b| depth(b).total_cmp(&depth(a)).then(a.cmp(&b)));
                order.extend(comp);
            }
        }
        if report.cycles.is_empty() {
            return Ok(None);
        }
        let Some(sp) = splitter else {
            report.caveat(format!(
                "{} visibility cycles (largest {} cells) were left unresolved",
                report.cycles.len(),
                report.cycles[0]
            ));
            return Ok(None);
        };
        if unordered > 0 {
            report.caveat(format!(
                "{unordered} pairs of pieces in visibility cycles could not be ordered (cells \
                 that overlap, or cuts thinner than the rounding)"
            ));
        }
        if sp.splits() == 0 {
            return Ok(None);
        }
        let (split, map) = sp.finish()?;
        for c in order.iter_mut() {
            *c = map[*c as usize];
        }
        (report.split_cells, report.pieces) = pieces(&split, mesh.num_cells());
        Ok(Some(split))
    }
}

/// The input cells a split mesh replaced, and the pieces that replaced them.
fn pieces(split: &SplitMesh, inputs: usize) -> (usize, usize) {
    let mut count = vec![0u32; inputs];
    for &p in &split.parent {
        if let Some(c) = count.get_mut(p as usize) {
            *c += 1;
        }
    }
    // An input cell that was split has more than one piece (a cut never leaves one piece).
    let split_cells = count.iter().filter(|&&c| c > 1).count();
    let pieces = count.iter().filter(|&&c| c > 1).map(|&c| c as usize).sum();
    (split_cells, pieces)
}
