//! Delaunay tetrahedralization of point sets (Bowyer–Watson, BRIO/Hilbert order, SoS).

pub mod check;
