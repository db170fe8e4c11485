//! Helpers shared by the test modules.

use glam::DVec3;
use tetvis_mesh::{Field, Grid, GridGeometry, TetMesh};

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

/// The tetrahedra of `g` whose centroids lie below the plane x + y + z = `below`, with its
/// point field `v`: a mesh that fills part of its box.
pub fn cut_mesh(g: &Grid, below: f64) -> TetMesh {
    let (full, _) = g.to_tet_mesh().expect("mesh");
    let keep: Vec<[u32; 4]> = full
        .cells()
        .iter()
        .copied()
        .filter(|c| {
            c.iter()
                .map(|&v| full.points()[v as usize].iter().sum::<f64>())
                .sum::<f64>()
                < 4.0 * below
        })
        .collect();
    let mut mesh = TetMesh::new(full.points().to_vec(), keep).expect("mesh");
    mesh.insert_point_field(full.point_data().get("v").expect("v").clone())
        .expect("field");
    mesh
}
