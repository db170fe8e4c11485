//! [`Sorter`]: per-mesh state, the method, and re-sorting for a new view (being written).

/// The sorting methods.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash)]
pub enum Method {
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

impl Method {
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

/// Per-mesh sorting state (being written).
#[derive(Debug, Default)]
pub struct Sorter {}
