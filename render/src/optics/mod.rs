//! Segment integrals (being written).
