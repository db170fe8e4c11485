//! The vector field of a uniform or rectilinear grid, trilinear inside each cell.

use glam::DVec3;
use tetvis_mesh::{Grid, GridGeometry};

use super::{check_points, max_norm, vector_field, ExitStep, VectorSource};
use crate::FlowError;

/// A 3-component point field of a uniform or rectilinear grid, interpolated trilinearly.
///
/// The domain is the closed box of the grid. A uniform grid locates cells by one division
/// per axis, a rectilinear one by binary search; both first try the cursor's cell.
#[derive(Clone, Debug)]
pub struct GridField {
    dims: [usize; 3],
    axes: [Vec<f64>; 3],
    /// Origin and inverse spacing, for a uniform grid.
    uniform: Option<(DVec3, DVec3)>,
    lo: DVec3,
    hi: DVec3,
    vectors: Vec<DVec3>,
    max_magnitude: f64,
    scale: f64,
}

/// A [`GridField`]'s memory of the current cell: its index, its box and its 8 corner vectors.
#[derive(Clone, Debug, Default)]
pub struct GridCursor {
    valid: bool,
    cell: [usize; 3],
    lo: DVec3,
    hi: DVec3,
    inv: DVec3,
    /// Corner `dx + 2·dy + 4·dz`.
    corners: [DVec3; 8],
}

impl GridField {
    /// The point field `name` of `grid`.
    ///
    /// # Errors
    /// [`FlowError::MissingField`], [`FlowError::NotVector`], [`FlowError::NonFinite`] (a
    /// field value or a coordinate), and [`FlowError::UnsupportedGrid`] for a curvilinear
    /// grid, a grid with fewer than 2 points along an axis, or rectilinear coordinates that
    /// do not increase.
    pub fn new(grid: &Grid, name: &str) -> Result<Self, FlowError> {
        let axes = grid_axes(grid)?;
        let vectors = vector_field(&grid.point_data, name, grid.num_points(), |i| {
            grid.point_at(i)
        })?;
        Ok(Self::from_parts(grid, axes, vectors))
    }

    /// A field with the given vectors (one per point, i fastest) on `grid`'s geometry.
    ///
    /// # Errors
    /// As [`GridField::new`]; [`FlowError::BadOption`] when the count is not the grid's.
    pub fn from_vectors(grid: &Grid, vectors: Vec<DVec3>) -> Result<Self, FlowError> {
        let axes = grid_axes(grid)?;
        if vectors.len() != grid.num_points() {
            return Err(FlowError::BadOption(format!(
                "{} vectors for a grid of {} points",
                vectors.len(),
                grid.num_points()
            )));
        }
        if let Some(i) = vectors.iter().position(|v| !v.is_finite()) {
            return Err(FlowError::NonFinite {
                field: "vectors".to_owned(),
                index: i,
                point: grid.point_at(i),
            });
        }
        Ok(Self::from_parts(grid, axes, vectors))
    }

    fn from_parts(grid: &Grid, axes: [Vec<f64>; 3], vectors: Vec<DVec3>) -> Self {
        let uniform = match grid.geometry() {
            GridGeometry::Uniform { origin, spacing } => {
                Some((DVec3::from(*origin), DVec3::from(*spacing).recip()))
            }
            _ => None,
        };
        let lo = DVec3::new(axes[0][0], axes[1][0], axes[2][0]);
        let hi = DVec3::new(
            axes[0][axes[0].len() - 1],
            axes[1][axes[1].len() - 1],
            axes[2][axes[2].len() - 1],
        );
        let scale = axes
            .iter()
            .flat_map(|a| a.windows(2).map(|w| w[1] - w[0]))
            .fold(f64::INFINITY, f64::min);
        Self {
            dims: grid.dims(),
            axes,
            uniform,
            lo,
            hi,
            max_magnitude: max_norm(&vectors),
            vectors,
            scale,
        }
    }

    /// Points along each axis.
    #[must_use]
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// The coordinates of the points along `axis` (0, 1 or 2).
    #[must_use]
    pub fn axis(&self, axis: usize) -> &[f64] {
        &self.axes[axis]
    }

    /// The vector at point `i` (i fastest).
    #[must_use]
    pub fn vector(&self, i: usize) -> DVec3 {
        self.vectors[i]
    }

    /// Whether the grid is uniform.
    #[must_use]
    pub fn is_uniform(&self) -> bool {
        self.uniform.is_some()
    }

    /// The cell index along `axis` whose closed interval holds `x` (clamped to the grid).
    #[inline]
    fn locate_axis(&self, axis: usize, x: f64) -> usize {
        let c = &self.axes[axis];
        let last = c.len() - 2;
        let mut i = match self.uniform {
            Some((o, inv)) => {
                let f = ((x - o[axis]) * inv[axis]).floor();
                if f <= 0.0 {
                    0
                } else {
                    (f as usize).min(last)
                }
            }
            None => c.partition_point(|&v| v <= x).saturating_sub(1).min(last),
        };
        // The division may be one cell off by rounding: the coordinates decide.
        if x < c[i] && i > 0 {
            i -= 1;
        } else if x > c[i + 1] && i < last {
            i += 1;
        }
        i
    }

    #[inline]
    fn load(&self, cell: [usize; 3], cur: &mut GridCursor) {
        let [ni, nj, _] = self.dims;
        let base = cell[0] + ni * (cell[1] + nj * cell[2]);
        let (sj, sk) = (ni, ni * nj);
        cur.corners = [
            self.vectors[base],
            self.vectors[base + 1],
            self.vectors[base + sj],
            self.vectors[base + sj + 1],
            self.vectors[base + sk],
            self.vectors[base + sk + 1],
            self.vectors[base + sk + sj],
            self.vectors[base + sk + sj + 1],
        ];
        cur.lo = DVec3::new(
            self.axes[0][cell[0]],
            self.axes[1][cell[1]],
            self.axes[2][cell[2]],
        );
        cur.hi = DVec3::new(
            self.axes[0][cell[0] + 1],
            self.axes[1][cell[1] + 1],
            self.axes[2][cell[2] + 1],
        );
        cur.inv = (cur.hi - cur.lo).recip();
        cur.cell = cell;
        cur.valid = true;
    }
}

/// The coordinates along each axis of a uniform or rectilinear grid with at least 2 points
/// per axis, checked finite and increasing.
fn grid_axes(grid: &Grid) -> Result<[Vec<f64>; 3], FlowError> {
    let dims = grid.dims();
    if dims.iter().any(|&d| d < 2) {
        return Err(FlowError::UnsupportedGrid(format!(
            "a vector field needs a 3D grid (at least 2 points per axis), not {dims:?}"
        )));
    }
    let axes: [Vec<f64>; 3] = match grid.geometry() {
        GridGeometry::Uniform { origin, spacing } => std::array::from_fn(|a| {
            (0..dims[a])
                .map(|i| origin[a] + i as f64 * spacing[a])
                .collect()
        }),
        GridGeometry::Rectilinear { x, y, z } => [x.clone(), y.clone(), z.clone()],
        GridGeometry::Curvilinear { .. } => {
            return Err(FlowError::UnsupportedGrid(
                "curvilinear grids are not supported for vector fields (convert to a \
                 tetrahedral mesh first)"
                    .to_owned(),
            ))
        }
    };
    check_points((0..3).flat_map(|a| {
        axes[a].iter().map(move |&c| {
            let mut p = [0.0; 3];
            p[a] = c;
            p
        })
    }))?;
    for (a, c) in axes.iter().enumerate() {
        if let Some(i) = c.windows(2).position(|w| w[1] <= w[0]) {
            return Err(FlowError::UnsupportedGrid(format!(
                "the grid's coordinates along axis {a} do not increase at index {} ({} then {})",
                i + 1,
                c[i],
                c[i + 1]
            )));
        }
    }
    Ok(axes)
}

impl VectorSource for GridField {
    type Cursor = GridCursor;

    fn bounds(&self) -> [DVec3; 2] {
        [self.lo, self.hi]
    }

    fn scale(&self) -> f64 {
        self.scale
    }

    fn max_magnitude(&self) -> f64 {
        self.max_magnitude
    }

    #[inline]
    fn sample(&self, p: DVec3, cur: &mut GridCursor) -> Option<DVec3> {
        if !(p.cmpge(self.lo).all() && p.cmple(self.hi).all()) {
            return None;
        }
        if !(cur.valid && p.cmpge(cur.lo).all() && p.cmple(cur.hi).all()) {
            let cell = [
                self.locate_axis(0, p.x),
                self.locate_axis(1, p.y),
                self.locate_axis(2, p.z),
            ];
            self.load(cell, cur);
        }
        let t = ((p - cur.lo) * cur.inv).clamp(DVec3::ZERO, DVec3::ONE);
        let s = DVec3::ONE - t;
        let c = &cur.corners;
        let x00 = c[0] * s.x + c[1] * t.x;
        let x10 = c[2] * s.x + c[3] * t.x;
        let x01 = c[4] * s.x + c[5] * t.x;
        let x11 = c[6] * s.x + c[7] * t.x;
        let y0 = x00 * s.y + x10 * t.y;
        let y1 = x01 * s.y + x11 * t.y;
        Some(y0 * s.z + y1 * t.z)
    }

    fn exit_step(&self, p: DVec3, d: DVec3, cur: &mut GridCursor) -> Option<ExitStep> {
        if !cur.valid || d == DVec3::ZERO || !d.is_finite() {
            return None;
        }
        let mut cell = cur.cell;
        let mut best = (f64::INFINITY, 0usize, false);
        for a in 0..3 {
            let last = self.dims[a] - 2;
            let c = &self.axes[a];
            let mut leaves_now = false;
            if d[a] > 0.0 && p[a] >= c[cell[a] + 1] {
                if cell[a] < last {
                    cell[a] += 1;
                } else {
                    leaves_now = true;
                }
            } else if d[a] < 0.0 && p[a] <= c[cell[a]] {
                if cell[a] > 0 {
                    cell[a] -= 1;
                } else {
                    leaves_now = true;
                }
            }
            let t = if leaves_now {
                0.0
            } else if d[a] > 0.0 {
                ((c[cell[a] + 1] - p[a]) / d[a]).max(0.0)
            } else if d[a] < 0.0 {
                ((c[cell[a]] - p[a]) / d[a]).max(0.0)
            } else {
                f64::INFINITY
            };
            if t < best.0 {
                best = (t, a, leaves_now);
            }
        }
        let (t, a, leaves_now) = best;
        if !t.is_finite() {
            return None;
        }
        if cell != cur.cell {
            self.load(cell, cur);
        }
        let mut q = p + t * d;
        // On the plane it reaches, and inside the cell on the others (rounding).
        q = q.clamp(cur.lo, cur.hi);
        if !leaves_now {
            q[a] = if d[a] > 0.0 { cur.hi[a] } else { cur.lo[a] };
        }
        let leaves = leaves_now
            || (d[a] > 0.0 && cell[a] == self.dims[a] - 2)
            || (d[a] < 0.0 && cell[a] == 0);
        Some(ExitStep {
            t,
            point: q,
            leaves,
        })
    }

    fn boundary_distance(&self, p: DVec3, d: DVec3, limit: f64, _: &mut GridCursor) -> f64 {
        let mut t = limit;
        for a in 0..3 {
            if d[a] > 0.0 {
                t = t.min((self.hi[a] - p[a]) / d[a]);
            } else if d[a] < 0.0 {
                t = t.min((self.lo[a] - p[a]) / d[a]);
            }
        }
        t.max(0.0)
    }
}
