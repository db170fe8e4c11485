//! Fields to optics (being written).
