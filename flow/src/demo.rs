//! The embedded demo field: the electrostatic field of two point charges, as in the seed
//! paper's Figure 1 (Crawfis, Max, Becker & Cabral 1993).
//!
//! E(x) = Σ qᵢ (x − cᵢ) / (|x − cᵢ|² + ε²)^{3/2}, +1 at (−0.45, 0, 0) and −1 at
//! (0.45, 0, 0), softened by ε = 0.12.

use tetvis_mesh::{Field, Grid, GridGeometry};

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
