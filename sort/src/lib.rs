//! tetvis-sort: skeleton; filled in by later issues.
