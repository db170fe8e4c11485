//! What a sort returns: the [`Order`] and its [`SortReport`].

use tetvis_mesh::TetMesh;

use crate::sorter::SortMethod;
use crate::view::Direction;

/// A visibility order.
#[derive(Clone, Debug)]
pub struct Order {
    /// Cell indices in drawing order (first drawn first). They index the input mesh, or
    /// [`Order::split`]'s mesh when cells were split.
    pub cells: Vec<u32>,
    /// The drawing direction of `cells`.
    pub direction: Direction,
    /// When cells were split: the mesh the order refers to (the input with the split cells
    /// replaced by their pieces, point fields interpolated linearly, cell fields copied from
    /// the parent), and for each of its cells the input cell it came from.
    pub split: Option<SplitMesh>,
}

/// A mesh in which some cells were replaced by pieces.
#[derive(Clone, Debug)]
pub struct SplitMesh {
    /// The mesh the order indexes.
    pub mesh: TetMesh,
    /// For each cell of `mesh`, the input cell it is (a piece of).
    pub parent: Vec<u32>,
}

/// What a sort did, and whether its result can be trusted.
#[derive(Clone, Debug, PartialEq)]
pub struct SortReport {
    /// The method that produced the order.
    pub method: SortMethod,
    /// Whether the order is a correct visibility order by construction: every decision was
    /// exact and every constraint the geometry imposes was honoured.
    pub exact: bool,
    /// Cells in the order.
    pub cells: usize,
    /// Ordering constraints (graph edges) used, the boundary ones included.
    pub constraints: usize,
    /// Of those, constraints between boundary faces of a non-convex mesh.
    pub boundary_constraints: usize,
    /// The sizes of the strongly connected components (visibility cycles) found, before any
    /// resolution, largest first.
    pub cycles: Vec<usize>,
    /// Input cells that were split to resolve cycles.
    pub split_cells: usize,
    /// Cells in the split mesh that replaced them.
    pub pieces: usize,
    /// Why the order is not exact, when it is not (empty otherwise).
    pub caveats: Vec<String>,
    /// Wall-clock seconds of the sort.
    pub seconds: f64,
    /// Where the time went: (phase, seconds), in order.
    pub phases: Vec<(&'static str, f64)>,
    /// When the order was repaired from the previous view's: the cells the repair visited.
    pub repair_visits: Option<usize>,
}

impl SortReport {
    /// An empty report for `method`, exact until something says otherwise.
    #[must_use]
    pub fn new(method: SortMethod) -> Self {
        Self {
            method,
            exact: true,
            cells: 0,
            constraints: 0,
            boundary_constraints: 0,
            cycles: Vec::new(),
            split_cells: 0,
            pieces: 0,
            caveats: Vec::new(),
            seconds: 0.0,
            phases: Vec::new(),
            repair_visits: None,
        }
    }

    /// Marks the order as not exact, saying why.
    pub fn caveat(&mut self, why: impl Into<String>) {
        self.exact = false;
        self.caveats.push(why.into());
    }
}
