//! The embedded demo field: the electrostatic field of two point charges, as in the seed
//! paper's Figure 1 (Crawfis, Max, Becker & Cabral 1993).
//!
//! E(x) = Σ qᵢ (x − cᵢ) / (|x − cᵢ|² + ε²)^{3/2}, +1 at (−0.45, 0, 0) and −1 at
//! (0.45, 0, 0), softened by ε = 0.12.

use glam::DVec3;
use tetvis_mesh::{Field, Grid, GridGeometry};

use crate::field::{ExitStep, VectorSource};
use crate::FlowError;

/// The charges: (position, charge).
pub const CHARGES: [([f64; 3], f64); 2] = [([-0.45, 0.0, 0.0], 1.0), ([0.45, 0.0, 0.0], -1.0)];
/// The softening length of the field.
pub const SOFTENING: f64 = 0.12;

/// The softened field of [`CHARGES`] at x.
#[must_use]
pub fn field_at(x: [f64; 3]) -> [f64; 3] {
    let mut e = [0.0; 3];
    for (c, q) in CHARGES {
        let d = [x[0] - c[0], x[1] - c[1], x[2] - c[2]];
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + SOFTENING * SOFTENING;
        let s = q / (r2 * r2.sqrt());
        for k in 0..3 {
            e[k] += s * d[k];
        }
    }
    e
}

/// The field on the uniform grid of n³ points over [−1, 1]³, with point fields `E` (the
/// vector, stored as f32) and `density` (|E|).
///
/// # Errors
/// [`FlowError::BadOutputGrid`] for n < 2 or more than 2³¹ points.
pub fn two_charge_grid(n: usize) -> Result<Grid, FlowError> {
    let dims = [n; 3];
    if n < 2 || n.checked_pow(3).is_none_or(|c| c > crate::lic::MAX_POINTS) {
        return Err(FlowError::BadOutputGrid {
            dims,
            reason: "the demo grid needs 2 to 1290 points per axis".into(),
        });
    }
    let h = 2.0 / (n - 1) as f64;
    let mut g = Grid::new(
        dims,
        GridGeometry::Uniform {
            origin: [-1.0; 3],
            spacing: [h; 3],
        },
    )?;
    let mut e = Vec::with_capacity(3 * n * n * n);
    let mut mag = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let v = field_at(g.point(i, j, k));
                e.extend(v.map(|x| x as f32));
                mag.push((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() as f32);
            }
        }
    }
    g.point_data.insert(Field::new("E", 3, e)?);
    g.point_data.insert(Field::scalar("density", mag)?);
    Ok(g)
}

/// The two-charge field in closed form ([`field_at`]) inside the unit ball, as a
/// [`VectorSource`]: the embedded scene's field, exact at every point (no mesh between).
/// Straight (Euler) steps go to the next plane of a virtual lattice of spacing 2/128 or to
/// the sphere, whichever is nearer.
#[derive(Copy, Clone, Debug, Default)]
pub struct TwoChargeBall;

/// The virtual lattice's spacing (the default LIC grid's).
const BALL_CELL: f64 = 2.0 / 128.0;

impl TwoChargeBall {
    /// Where the line p + t·d (|p| ≤ 1) meets the unit sphere, t ≥ 0.
    fn to_sphere(p: DVec3, d: DVec3) -> f64 {
        let (a, b, c) = (d.length_squared(), p.dot(d), p.length_squared() - 1.0);
        if a == 0.0 {
            return 0.0;
        }
        let disc = (b * b - a * c).max(0.0);
        ((-b + disc.sqrt()) / a).max(0.0)
    }
}

impl VectorSource for TwoChargeBall {
    type Cursor = ();

    fn bounds(&self) -> [DVec3; 2] {
        [DVec3::splat(-1.0), DVec3::splat(1.0)]
    }

    /// The ball's box diagonal / 1000, as for a mesh.
    fn scale(&self) -> f64 {
        2.0 * 3f64.sqrt() / 1000.0
    }

    /// An upper bound: one charge's softened peak 2/(3√3·ε²) plus the other's field there.
    fn max_magnitude(&self) -> f64 {
        2.0 / (3.0 * 3f64.sqrt() * SOFTENING * SOFTENING) + 1.0 / (0.9 - SOFTENING).powi(2)
    }

    fn sample(&self, p: DVec3, _: &mut ()) -> Option<DVec3> {
        (p.length_squared() <= 1.0).then(|| DVec3::from(field_at(p.to_array())))
    }

    fn exit_step(&self, p: DVec3, d: DVec3, _: &mut ()) -> Option<ExitStep> {
        if d == DVec3::ZERO || p.length_squared() > 1.0 {
            return None;
        }
        let sphere = Self::to_sphere(p, d);
        let mut t = sphere;
        for k in 0..3 {
            if d[k] != 0.0 {
                let cell = (p[k] / BALL_CELL).floor();
                let plane = if d[k] > 0.0 { cell + 1.0 } else { cell } * BALL_CELL;
                let s = (plane - p[k]) / d[k];
                if s > 0.0 {
                    t = t.min(s);
                }
            }
        }
        Some(ExitStep {
            t,
            point: p + d * t,
            leaves: t >= sphere,
        })
    }

    fn boundary_distance(&self, p: DVec3, d: DVec3, limit: f64, _: &mut ()) -> f64 {
        Self::to_sphere(p, d).min(limit)
    }
}
