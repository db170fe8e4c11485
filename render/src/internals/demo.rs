//! The embedded default scene: a tetrahedralized ball carrying the electrostatic field of
//! two point charges, as in the seed paper's Figure 1, with density = field magnitude.
//!
//! Built in code (no file): seeded points inside the unit ball and on its sphere, their
//! Delaunay tetrahedralization, and at every vertex the softened field
//! E(x) = Σ qᵢ (x − cᵢ) / (|x − cᵢ|² + ε²)^{3/2} of +1 at (−0.45, 0, 0) and −1 at
//! (0.45, 0, 0), with ε = 0.12. The point fields are `E` (vector) and `density` (|E|).

use tetvis_mesh::delaunay::{triangulate, Options};

use tetvis_mesh::random::samples;
use tetvis_mesh::{Field, TetMesh};

use crate::mapping::Mapping;
use crate::tf::{Material, Pwl};
use crate::RenderError;

pub use tetvis_flow::demo::{field_at, CHARGES, SOFTENING};

/// The ball mesh with about `points` vertices (a quarter of them on the sphere), with the
/// fields `E` and `density`. The same mesh on every machine.
///
/// # Errors
/// Only if the Delaunay step fails (it does not for these points) or `points` < 16.
pub fn charges_ball(points: usize) -> Result<TetMesh, RenderError> {
    if points < 16 {
        return Err(RenderError::BadOptions(format!(
            "the default scene needs at least 16 points, not {points}"
        )));
    }
    let on_sphere = points / 4;
    let inside = points - on_sphere;
    // Uniform points of the cube [−1, 1]³ kept inside radius 0.97 (so none crowd the
    // sphere's points), until there are enough.
    let mut pts: Vec<[f64; 3]> = Vec::with_capacity(points);
    let mut seed = 1993;
    while pts.len() < inside {
        for p in samples::uniform(inside, seed) {
            let q = p.map(|x| 2.0 * x - 1.0);
            if q[0] * q[0] + q[1] * q[1] + q[2] * q[2] < 0.97 * 0.97 && pts.len() < inside {
                pts.push(q);
            }
        }
        seed += 1;
    }
    pts.extend(samples::fibonacci_sphere(on_sphere));
    let mut mesh = triangulate(&pts, &Options::DEFAULT)
        .map_err(|e| RenderError::BadOptions(format!("default scene: {e}")))?
        .mesh;
    let e: Vec<[f64; 3]> = mesh.points().iter().map(|&p| field_at(p)).collect();
    let flat: Vec<f32> = e.iter().flat_map(|v| v.map(|x| x as f32)).collect();
    let mag: Vec<f32> = e
        .iter()
        .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() as f32)
        .collect();
    mesh.insert_point_field(Field::new("E", 3, flat)?)?;
    mesh.insert_point_field(Field::scalar("density", mag)?)?;
    Ok(mesh)
}

/// The default scene's optics: a glowing "heat" colour map on the density, opacity rising
/// over the lower part of the density range (the field is strong only near the charges).
///
/// # Errors
/// Never for the built-in constants; kept fallible like every mapping.
pub fn default_mapping(mesh: &TetMesh) -> Result<Mapping, RenderError> {
    let r = mesh
        .point_data()
        .get("density")
        .map_or([0.0, 1.0], tetvis_mesh::Field::range);
    let hi = if r[1] > 0.0 { r[1] } else { 1.0 };
    let color = Pwl::new(
        vec![0.0, 0.02 * hi, 0.06 * hi, 0.15 * hi, 0.4 * hi, hi],
        vec![
            [0.1, 0.2, 0.9],
            [0.2, 0.7, 1.0],
            [0.9, 0.9, 1.0],
            [1.0, 0.6, 0.1],
            [1.0, 0.95, 0.5],
            [1.0, 1.0, 1.0],
        ],
    )?;
    let opacity = Pwl::new(
        vec![0.0, 0.03 * hi, 0.15 * hi, hi],
        vec![[0.0], [0.06], [0.7], [1.0]],
    )?;
    let mut m = Mapping::constant("density", [1.0; 3], 1.0)?;
    m.material = Material::Transfer {
        color,
        opacity,
        absorb: 3.0,
    };
    // The control points above are data values already.
    m.rescale = crate::mapping::Rescale::Fixed;
    Ok(m)
}
