//! tetvis-render: skeleton; filled in by later issues.
