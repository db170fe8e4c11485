//! Helpers shared by the test modules.

use glam::DVec3;
use tetvis_mesh::{Field, Grid, GridGeometry};

/// A uniform grid with the point field `v` = f(point), stored as f32.
pub fn uniform_grid(
    dims: [usize; 3],
    origin: [f64; 3],
    spacing: [f64; 3],
    f: impl Fn(DVec3) -> DVec3,
) -> Grid {
    let mut g = Grid::new(dims, GridGeometry::Uniform { origin, spacing }).expect("grid");
    let vals: Vec<f32> = g
        .points()
        .iter()
        .flat_map(|&p| f(DVec3::from(p)).to_array().map(|x| x as f32))
        .collect();
    g.point_data
        .insert(Field::new("v", 3, vals).expect("field"));
    g
}

/// The vectors f(point) in f64, for `GridField::from_vectors`.
pub fn vectors_of(g: &Grid, f: impl Fn(DVec3) -> DVec3) -> Vec<DVec3> {
    g.points().iter().map(|&p| f(DVec3::from(p))).collect()
}

/// The values of point field `name` of `g`.
pub fn values(g: &Grid, name: &str) -> Vec<f32> {
    g.point_data.get(name).expect("field").values().to_vec()
}
