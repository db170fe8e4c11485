//! A closed-form affine field v = A·x + c inside a box: the flow of a linear field is
//! known exactly (x(t) = e^{At}x₀ + …, Liouville's V(t)/V₀ = e^{tr(A)·t}), which makes it
//! the reference of the integrators and of flow volumes.

use glam::{DMat3, DVec3};

use super::{ExitStep, VectorSource};

/// v = A·x + c on the box `[lo, hi]`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct AffineField {
    /// A.
    pub a: DMat3,
    /// c.
    pub c: DVec3,
    /// The box's low corner.
    pub lo: DVec3,
    /// The box's high corner.
    pub hi: DVec3,
}

impl AffineField {
    /// A given by rows, on the cube [−half, half]³.
    #[must_use]
    pub fn new(rows: [[f64; 3]; 3], c: [f64; 3], half: f64) -> Self {
        Self {
            a: DMat3::from_cols_array_2d(&rows).transpose(),
            c: DVec3::from(c),
            lo: DVec3::splat(-half),
            hi: DVec3::splat(half),
        }
    }

    /// The distance along `d` from `p` (inside) to the box's boundary.
    fn distance_to_box(&self, p: DVec3, d: DVec3) -> f64 {
        (0..3)
            .filter(|&k| d[k] != 0.0)
            .map(|k| {
                let wall = if d[k] > 0.0 { self.hi[k] } else { self.lo[k] };
                ((wall - p[k]) / d[k]).max(0.0)
            })
            .fold(f64::INFINITY, f64::min)
    }
}

impl VectorSource for AffineField {
    type Cursor = ();

    fn bounds(&self) -> [DVec3; 2] {
        [self.lo, self.hi]
    }

    /// The box diagonal / 1000, as for a mesh.
    fn scale(&self) -> f64 {
        (self.hi - self.lo).length() / 1000.0
    }

    /// The largest |v| at the box's corners (|v| is convex, so that is its maximum).
    fn max_magnitude(&self) -> f64 {
        (0..8)
            .map(|k| {
                let p = DVec3::new(
                    if k & 1 == 0 { self.lo.x } else { self.hi.x },
                    if k & 2 == 0 { self.lo.y } else { self.hi.y },
                    if k & 4 == 0 { self.lo.z } else { self.hi.z },
                );
                (self.a * p + self.c).length()
            })
            .fold(0.0, f64::max)
    }

    fn sample(&self, p: DVec3, _: &mut ()) -> Option<DVec3> {
        (p.cmpge(self.lo).all() && p.cmple(self.hi).all()).then(|| self.a * p + self.c)
    }

    /// No cells: a straight step goes to the box's boundary.
    fn exit_step(&self, p: DVec3, d: DVec3, _: &mut ()) -> Option<ExitStep> {
        if d == DVec3::ZERO {
            return None;
        }
        let t = self.distance_to_box(p, d);
        t.is_finite().then(|| ExitStep {
            t,
            point: p + d * t,
            leaves: true,
        })
    }

    fn boundary_distance(&self, p: DVec3, d: DVec3, limit: f64, _: &mut ()) -> f64 {
        self.distance_to_box(p, d).min(limit)
    }
}
