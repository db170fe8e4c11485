//! The crate's error type: every problem with the caller's input, named, apart from the
//! internal ones.

use tetvis_mesh::MeshError;

/// What can go wrong in tetvis-flow.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FlowError {
    /// The named field is not a point field of the input.
    #[error("no point field called {name:?} (the input has: {available})")]
    MissingField {
        /// The name asked for.
        name: String,
        /// The point fields the input has, comma-separated.
        available: String,
    },
    /// The vector field does not have 3 components.
    #[error("field {name:?} has {components} components, a vector field needs 3")]
    NotVector {
        /// The field's name.
        name: String,
        /// Its component count.
        components: usize,
    },
    /// The texture field given as input is not a scalar.
    #[error("field {name:?} has {components} components, an input texture needs 1")]
    NotScalar {
        /// The field's name.
        name: String,
        /// Its component count.
        components: usize,
    },
    /// A field value or a point coordinate is NaN or infinite.
    #[error("field {field:?} is not finite at point {index} ({point:?})")]
    NonFinite {
        /// The field (or "points" for a coordinate).
        field: String,
        /// The point's index.
        index: usize,
        /// The point's coordinates.
        point: [f64; 3],
    },
    /// A grid's geometry this crate cannot sample.
    #[error("{0}")]
    UnsupportedGrid(String),
    /// An output grid with fewer than 2 points along an axis, or with too many points.
    #[error("bad output grid {dims:?}: {reason}")]
    BadOutputGrid {
        /// The dimensions asked for.
        dims: [usize; 3],
        /// Why they are refused.
        reason: String,
    },
    /// The LIC half-length is not a positive finite number.
    #[error("the LIC half-length must be positive and finite, not {0}")]
    BadLength(f64),
    /// An option that is out of its range (a step, a tolerance, a budget).
    #[error("{0}")]
    BadOption(String),
    /// `--input FIELD` with an input or output grid that cannot carry it.
    #[error("an input texture field needs a grid input and the default output grid: {0}")]
    InputTexture(String),
    /// A flow-volume seed that cannot be triangulated (too few points, collinear, a
    /// self-intersecting polygon, a disk without radius or normal).
    #[error("{0}")]
    BadSeed(String),
    /// A streamline seed outside the field's domain.
    #[error("the seed {0:?} lies outside the field's domain")]
    SeedOutside([f64; 3]),
    /// An option's text could not be read.
    #[error("bad {what} {text:?}: {reason}")]
    Parse {
        /// What was being read ("integrator", "kernel", ...).
        what: &'static str,
        /// The text.
        text: String,
        /// What is wrong and what is expected.
        reason: String,
    },
    /// An error of the mesh crate (building the output grid or a field).
    #[error(transparent)]
    Mesh(#[from] MeshError),
}

impl FlowError {
    pub(crate) fn parse(what: &'static str, text: &str, reason: impl Into<String>) -> Self {
        Self::Parse {
            what,
            text: text.to_owned(),
            reason: reason.into(),
        }
    }
}
