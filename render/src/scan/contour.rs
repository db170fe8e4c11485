//! Contour surfaces (isosurfaces of a point field, planar in each tetrahedron; REFERENCES
//! §4.3–4.4) drawn intermixed with the density cloud by [`Method::ScanConvert`](crate::Method::ScanConvert).

use std::marker::PhantomData;

use tetvis_mesh::TetMesh;

use crate::RenderError;

/// Isosurfaces of one field, each composited with its own opacity and coloured by a colour
/// or by another field.
#[derive(Clone, Debug, PartialEq)]
pub struct ContourSet {
    /// The contoured point field (a vector field contributes its norm).
    pub field: String,
    /// The iso-values.
    pub values: Vec<f64>,
    /// The opacity of each surface (α in [0, 1]).
    pub opacity: f64,
    /// The surfaces' colour.
    pub color: ContourColor,
}

/// How contour surfaces are coloured.
#[derive(Clone, Debug, PartialEq)]
pub enum ContourColor {
    /// One linear RGB colour.
    Constant([f64; 3]),
    /// A point field, interpolated exactly at the ray–surface hit and mapped through a colour
    /// map over its range.
    Field(String),
}

/// A [`ContourSet`] checked against a mesh, with its field values.
pub(crate) struct ResolvedContours<'m> {
    _m: PhantomData<&'m ()>,
}

impl<'m> ResolvedContours<'m> {
    /// Resolves `set` on `mesh`.
    pub(crate) fn new(set: &ContourSet, mesh: &'m TetMesh) -> Result<Self, RenderError> {
        let _ = (set, mesh);
        Ok(Self { _m: PhantomData })
    }
}
