//! Vector fields for tetvis: streamlines through the vector fields of tetrahedral meshes and
//! structured grids, and 3D line integral convolution (Cabral & Leedom 1993; Stalling & Hege
//! 1995), as in Crawfis, Max, Becker & Cabral, "Volume rendering of 3D scalar and vector
//! fields at LLNL" (1993).
