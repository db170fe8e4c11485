//! [`RenderError`]: every way a render can fail.

/// Errors of the rendering crate. Each variant's doc says when it occurs.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// A camera that cannot make an image: not finite, eye on the look-at point, up parallel
    /// to the view direction, a field of view outside (0, 180) degrees, a zero image size.
    #[error("bad camera: {0}")]
    BadCamera(String),
    /// A mapping that names a missing field, a vector field where a scalar is needed, or
    /// optical constants that are negative or not finite.
    #[error("bad mapping: {0}")]
    BadMapping(String),
    /// A transfer function or colour-map preset that cannot be used (unreadable, no control
    /// points, control points out of order, values not finite).
    #[error("bad transfer function: {0}")]
    BadTransferFunction(String),
    /// Options that contradict each other or are out of range (a sampling step ≤ 0, a
    /// transmittance threshold outside [0, 1)).
    #[error("bad render options: {0}")]
    BadOptions(String),
    /// An opaque surface that cannot be drawn: no triangles (or only degenerate ones),
    /// coordinates that are not finite or outside the exact ray tests' range, a colour that
    /// is negative or not finite.
    #[error("bad surface: {0}")]
    BadSurface(String),
    /// The mesh cannot be rendered by the chosen method (for example non-manifold faces for
    /// the cell-walking ray caster).
    #[error("cannot render this mesh: {0}")]
    Unsupported(String),
    /// A cell-projection method was asked for a perspective view with a point of the mesh
    /// at or behind the eye's depth (projection would need clipping; the ray caster handles
    /// eyes inside meshes), or a point that projects beyond the rasterizer's exact range.
    #[error(
        "cannot render this mesh: point {point} at {at:?} is at or behind the eye's depth, or \
         projects too far off screen, for a cell-projection method (which needs the whole \
         mesh in front of the eye); use --method raycast, or move the camera back"
    )]
    EyeInsideMesh {
        /// The point's id in the drawn mesh.
        point: usize,
        /// Its coordinates.
        at: [f64; 3],
    },
    /// The visibility sort a cell-projection method asked for cannot order this mesh (MPVO
    /// on non-manifold faces, cycles it could not split within its limit, a bad view).
    #[error("cannot render this mesh: the {sort} sort cannot order this mesh: {reason}")]
    BadSort {
        /// The sort.
        sort: crate::CellSort,
        /// What the sort reported.
        reason: String,
    },
    /// Writing an image failed; nothing was left at the destination.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The destination.
        path: std::path::PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// A field the mapping, a contour or a method's inputs name is not on the mesh (point
    /// fields are looked up first, then cell fields, then `point:`/`cell:` prefixed names).
    #[error("bad mapping: the mesh has no field {name:?}; {available}")]
    MissingField {
        /// The name asked for.
        name: String,
        /// The fields the mesh has, in words (`point fields: rho, v (vector); cell fields:
        /// none`).
        available: String,
    },
    /// A field that has the wrong number of components for its use (a method asked for a
    /// 3-vector and got a scalar, or the reverse).
    #[error("{association} field {name:?} has {components} components; {expected} expected")]
    WrongArity {
        /// The field.
        name: String,
        /// `point` or `cell`.
        association: &'static str,
        /// Its components.
        components: usize,
        /// What the caller needed (`3 (a vector)`, `1 (a scalar)`).
        expected: &'static str,
    },
    /// A state the renderer should never reach: a bug in tetvis, not a problem with the
    /// input. Please report it.
    #[error("internal error (a bug in tetvis-render): {0}")]
    Internal(String),
    /// A mesh-level failure.
    #[error(transparent)]
    Mesh(#[from] tetvis_mesh::MeshError),
}
