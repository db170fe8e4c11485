//! The crate's error types: [`MeshError`] for mesh construction and queries, [`ImportError`]
//! for reading and writing files.

use std::fmt;
use std::path::PathBuf;

/// Where in a file a problem was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// A 1-based line number, for text formats.
    Line(u64),
    /// A 0-based byte offset, for binary data.
    Byte(u64),
    /// The whole file, or nowhere in particular.
    File,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Line(l) => write!(f, "line {l}"),
            Self::Byte(b) => write!(f, "byte {b}"),
            Self::File => Ok(()),
        }
    }
}

fn place(path: &std::path::Path, loc: &Location) -> String {
    match loc {
        Location::File => path.display().to_string(),
        l => format!("{}, {l}", path.display()),
    }
}

/// An error while reading or writing a mesh file. Every variant names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The file's contents do not follow its format.
    #[error("{}: {reason}", place(path, at))]
    Malformed {
        /// The file.
        path: PathBuf,
        /// Where the problem was found.
        at: Location,
        /// What is wrong, in words.
        reason: String,
    },
    /// The file is well formed but uses a feature tetvis does not read.
    #[error("{}: unsupported: {what}", place(path, at))]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// Where the feature was found.
        at: Location,
        /// What is not supported.
        what: String,
    },
    /// The format could not be told from the file name or its contents.
    #[error("{}: unknown mesh format (known extensions: {known})", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// The extensions tetvis knows, for the message.
        known: &'static str,
    },
    /// The data read is not a valid mesh (for example a cell refers to a missing point).
    #[error("{}: {source}", path.display())]
    Mesh {
        /// The file.
        path: PathBuf,
        /// What is wrong with the mesh.
        #[source]
        source: MeshError,
    },
}

impl ImportError {
    /// A [`ImportError::Malformed`] error.
    pub fn malformed(path: impl Into<PathBuf>, at: Location, reason: impl Into<String>) -> Self {
        Self::Malformed {
            path: path.into(),
            at,
            reason: reason.into(),
        }
    }

    /// A [`ImportError::Unsupported`] error.
    pub fn unsupported(path: impl Into<PathBuf>, at: Location, what: impl Into<String>) -> Self {
        Self::Unsupported {
            path: path.into(),
            at,
            what: what.into(),
        }
    }

    /// A [`ImportError::Mesh`] error.
    pub fn mesh(path: impl Into<PathBuf>, source: MeshError) -> Self {
        Self::Mesh {
            path: path.into(),
            source,
        }
    }

    /// A [`ImportError::Io`] error.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

/// An error in building or querying a mesh.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// A cell refers to a point index that does not exist.
    #[error("cell {cell} refers to point {point}, but there are only {num_points} points")]
    PointOutOfRange {
        /// The cell (in the input's numbering).
        cell: usize,
        /// The bad point index.
        point: u64,
        /// How many points there are.
        num_points: usize,
    },
    /// The mesh has more points or cells than 32-bit ids can address.
    #[error("too many {what}: {count} (at most {max})")]
    TooLarge {
        /// "points" or "cells".
        what: &'static str,
        /// How many there are.
        count: u64,
        /// The largest supported count.
        max: u64,
    },
    /// A cell has a number of vertices its type does not allow.
    #[error("cell {cell} of type {kind} has {got} vertices, expected {expected}")]
    BadCellSize {
        /// The cell (in the input's numbering).
        cell: usize,
        /// The cell type's name.
        kind: &'static str,
        /// The vertex count found.
        got: usize,
        /// The count the type needs.
        expected: String,
    },
    /// A field's value count does not match the points or cells it is attached to.
    #[error("field '{name}' has {got} values, expected {expected}")]
    FieldSize {
        /// The field's name.
        name: String,
        /// Values found.
        got: usize,
        /// Values expected (tuples × components).
        expected: usize,
    },
    /// A point coordinate is NaN or infinite.
    #[error("point {point} has a non-finite coordinate")]
    NonFinitePoint {
        /// The point.
        point: usize,
    },
    /// A mixed mesh's offsets and connectivity do not agree (offsets out of order, or
    /// entries past the last offset).
    #[error("cells: {0}")]
    BadConnectivity(String),
    /// A structured grid's dimensions do not match its data.
    #[error("grid: {0}")]
    BadGrid(String),
    /// Point location found no cell containing the query point.
    #[error("point ({}, {}, {}) is outside the mesh", .0[0], .0[1], .0[2])]
    Outside([f64; 3]),
    /// The mesh has no cells, so the operation has nothing to work on.
    #[error("the mesh has no cells")]
    Empty,
}
