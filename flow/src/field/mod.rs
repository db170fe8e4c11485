//! Vector sources: where a streamline asks for the vector at a point.
//!
//! A [`VectorSource`] answers three questions: the vector at a point (or `None` outside the
//! domain), the distance along a direction to the face of the current cell (the variable-step
//! Euler of Cabral & Leedom, "Imaging vector fields using line integral convolution",
//! SIGGRAPH 1993), and the distance along a direction to the domain's boundary. Each trace
//! carries a [`VectorSource::Cursor`], the source's memory of the last cell (a hint for
//! point location, the cached corner vectors of a grid cell), so tracing allocates nothing.
//!
//! - [`GridField`]: a 3-component point field of a uniform or rectilinear [`Grid`]
//!   (trilinear inside each cell; curvilinear grids are refused).
//! - [`MeshField`]: a 3-component point field of a [`TetMesh`] (barycentric inside each
//!   tetrahedron; point location decided exactly by `orient3d`, walking from the cursor's cell).
//! - [`AffineField`]: v = A·x + c in a box, in closed form (the reference of linear flows).
//!
//! Both reproduce a linear field exactly (to round-off), and both check every value once, up
//! front: a non-finite value is an error naming the point.
//!
//! [`Grid`]: tetvis_mesh::Grid
//! [`TetMesh`]: tetvis_mesh::TetMesh

mod affine;
mod grid;
mod mesh;

pub use affine::AffineField;
pub use grid::{GridCursor, GridField};
pub use mesh::{MeshCursor, MeshField};

use glam::DVec3;
use tetvis_mesh::{Field, FieldSet};

use crate::FlowError;

/// One step to the face of the current cell along a direction.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ExitStep {
    /// The multiple of the direction that reaches the face (≥ 0).
    pub t: f64,
    /// The point reached (on the face).
    pub point: DVec3,
    /// Whether the face is on the domain's boundary (no cell beyond it along the direction).
    pub leaves: bool,
}

/// A vector field that streamlines can be traced through.
pub trait VectorSource: Sync {
    /// Per-trace state (the current cell); `Default` is "no cell yet".
    type Cursor: Clone + Default + Send;

    /// The axis-aligned box of the domain: `[min, max]`.
    fn bounds(&self) -> [DVec3; 2];

    /// The length unit of tolerances: the smallest grid spacing, or on a mesh the bounding
    /// box diagonal / 1000.
    fn scale(&self) -> f64;

    /// The largest vector magnitude over the field's points.
    fn max_magnitude(&self) -> f64;

    /// The vector at `p`, or `None` outside the domain. Moves the cursor to the cell of `p`.
    fn sample(&self, p: DVec3, cursor: &mut Self::Cursor) -> Option<DVec3>;

    /// From `p` (which the cursor's cell contains, after [`VectorSource::sample`]) along `d`,
    /// the step to the face where the straight line leaves the current cell. The cell is
    /// chosen by the direction when `p` lies on a face. `None` for a zero direction or a
    /// cursor without a cell.
    fn exit_step(&self, p: DVec3, d: DVec3, cursor: &mut Self::Cursor) -> Option<ExitStep>;

    /// The largest `t` (up to `limit`) with `p + t·d` in the domain, for a `p` inside it.
    /// The default bisects on [`VectorSource::sample`]; sources with a simpler domain
    /// override it.
    fn boundary_distance(&self, p: DVec3, d: DVec3, limit: f64, cursor: &mut Self::Cursor) -> f64 {
        let mut probe = cursor.clone();
        if self.sample(p + limit * d, &mut probe).is_some() {
            return limit;
        }
        let (mut lo, mut hi) = (0.0, limit);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if self.sample(p + mid * d, &mut probe).is_some() {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}

/// The point field `name` of `fields`, checked to be a vector field of `n` tuples whose
/// values are finite; `point(i)` names a point in the error.
pub(crate) fn vector_field(
    fields: &FieldSet,
    name: &str,
    n: usize,
    point: impl Fn(usize) -> [f64; 3],
) -> Result<Vec<DVec3>, FlowError> {
    let f = find_field(fields, name)?;
    if f.components() != 3 {
        return Err(FlowError::NotVector {
            name: name.to_owned(),
            components: f.components(),
        });
    }
    if f.num_tuples() != n {
        return Err(FlowError::BadOption(format!(
            "field {name:?} has {} tuples for {n} points",
            f.num_tuples()
        )));
    }
    f.values()
        .chunks_exact(3)
        .enumerate()
        .map(|(i, v)| {
            let v = DVec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]));
            if v.is_finite() {
                Ok(v)
            } else {
                Err(FlowError::NonFinite {
                    field: name.to_owned(),
                    index: i,
                    point: point(i),
                })
            }
        })
        .collect()
}

/// The field `name` of `fields`, or an error listing the fields there are.
pub(crate) fn find_field<'a>(fields: &'a FieldSet, name: &str) -> Result<&'a Field, FlowError> {
    fields.get(name).ok_or_else(|| FlowError::MissingField {
        name: name.to_owned(),
        available: if fields.is_empty() {
            "no point fields".to_owned()
        } else {
            fields
                .iter()
                .map(Field::name)
                .collect::<Vec<_>>()
                .join(", ")
        },
    })
}

/// The first non-finite coordinate of `points`, as an error.
pub(crate) fn check_points(points: impl Iterator<Item = [f64; 3]>) -> Result<(), FlowError> {
    for (i, p) in points.enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(FlowError::NonFinite {
                field: "points".to_owned(),
                index: i,
                point: p,
            });
        }
    }
    Ok(())
}

/// The largest norm of `v` (0 for none).
pub(crate) fn max_norm(v: &[DVec3]) -> f64 {
    v.iter().map(|x| x.length()).fold(0.0, f64::max)
}
