//! The exact pairwise relation of two tetrahedra for a view (being written).
