//! `check_delaunay`: an exact verifier of Delaunay tetrahedralizations.
