//! Vector sources: linear fields reproduced exactly, the domain, and the input checks.

use glam::DVec3;
use tetvis_flow::{FlowError, GridField, MeshField, VectorSource};
use tetvis_mesh::random::Uniform;
use tetvis_mesh::{Field, Grid, GridGeometry};

use crate::common::uniform_grid;

/// A linear field whose values at the grids' points are exact in f32 (dyadic, few bits).
fn linear(p: DVec3) -> DVec3 {
    DVec3::new(
        1.0 + 0.5 * p.x - 0.25 * p.y,
        2.0 * p.z - 1.0,
        0.125 * p.x + p.y - 0.5 * p.z,
    )
}

fn check_linear<S: VectorSource>(src: &S, lo: DVec3, hi: DVec3) {
    let mut r = Uniform::new(7);
    let mut cur = S::Cursor::default();
    for _ in 0..2000 {
        let p = lo + (hi - lo) * DVec3::new(r.next_f64(), r.next_f64(), r.next_f64());
        let v = src.sample(p, &mut cur).expect("inside");
        assert!(
            (v - linear(p)).length() < 1e-13,
            "{p}: {v} vs {}",
            linear(p)
        );
    }
}

#[test]
fn a_uniform_grid_reproduces_a_linear_field() {
    let g = uniform_grid([9, 5, 7], [-1.0, 0.0, 0.5], [0.25, 0.5, 0.125], linear);
    let f = GridField::new(&g, "v").expect("field");
    let [lo, hi] = f.bounds();
    assert_eq!(lo, DVec3::new(-1.0, 0.0, 0.5));
    assert_eq!(hi, DVec3::new(1.0, 2.0, 1.25));
    assert_eq!(f.scale(), 0.125);
    check_linear(&f, lo, hi);
}

#[test]
fn a_rectilinear_grid_reproduces_a_linear_field() {
    let x = vec![-1.0, -0.5, 0.0, 0.125, 1.0];
    let y = vec![0.0, 0.25, 1.0, 2.0];
    let z = vec![-2.0, -1.5, -1.25, 0.0, 0.5, 3.0];
    let mut g = Grid::new(
        [5, 4, 6],
        GridGeometry::Rectilinear {
            x: x.clone(),
            y: y.clone(),
            z: z.clone(),
        },
    )
    .expect("grid");
    let vals: Vec<f32> = g
        .points()
        .iter()
        .flat_map(|&p| linear(DVec3::from(p)).to_array().map(|c| c as f32))
        .collect();
    g.point_data
        .insert(Field::new("v", 3, vals).expect("field"));
    let f = GridField::new(&g, "v").expect("field");
    assert_eq!(f.scale(), 0.125);
    check_linear(&f, DVec3::new(-1.0, 0.0, -2.0), DVec3::new(1.0, 2.0, 3.0));
}

#[test]
fn a_tetrahedral_mesh_reproduces_a_linear_field() {
    let g = uniform_grid([5, 4, 3], [-1.0, 0.0, 0.5], [0.5, 0.5, 0.25], linear);
    let (mesh, _) = g.to_tet_mesh().expect("mesh");
    let f = MeshField::new(&mesh, "v").expect("field");
    let diag = (DVec3::new(2.0, 1.5, 0.5)).length();
    assert!((f.scale() - diag / 1000.0).abs() < 1e-15);
    let [lo, hi] = f.bounds();
    check_linear(&f, lo, hi);
}

#[test]
fn points_outside_the_domain_have_no_vector() {
    let g = uniform_grid([3, 3, 3], [0.0; 3], [1.0; 3], linear);
    let f = GridField::new(&g, "v").expect("field");
    let mut c = Default::default();
    assert!(f.sample(DVec3::new(2.0, 2.0, 2.0), &mut c).is_some());
    assert!(f
        .sample(DVec3::new(2.0 + 1e-12, 1.0, 1.0), &mut c)
        .is_none());
    assert!(f.sample(DVec3::new(f64::NAN, 1.0, 1.0), &mut c).is_none());
    // A mesh that fills half of its box: the corner beyond the diagonal plane is outside.
    let mesh = crate::common::cut_mesh(&g, 3.0);
    let f = MeshField::new(&mesh, "v").expect("field");
    let mut c = Default::default();
    assert!(f.sample(DVec3::new(0.2, 0.2, 0.2), &mut c).is_some());
    assert!(f.sample(DVec3::new(1.9, 1.9, 1.9), &mut c).is_none());
    assert!(f.sample(DVec3::new(0.3, 0.2, 0.2), &mut c).is_some());
}

#[test]
fn bad_fields_are_named() {
    let mut g = uniform_grid([3, 3, 3], [0.0; 3], [1.0; 3], linear);
    g.point_data
        .insert(Field::scalar("s", vec![0.0; 27]).expect("field"));
    assert!(matches!(
        GridField::new(&g, "w"),
        Err(FlowError::MissingField { name, available }) if name == "w" && available.contains('v')
    ));
    assert!(matches!(
        GridField::new(&g, "s"),
        Err(FlowError::NotVector { components: 1, .. })
    ));
    let mut vals = g.point_data.get("v").expect("v").values().to_vec();
    vals[3 * 5 + 1] = f32::NAN;
    g.point_data
        .insert(Field::new("v", 3, vals).expect("field"));
    match GridField::new(&g, "v") {
        Err(FlowError::NonFinite { index, point, .. }) => {
            assert_eq!(index, 5);
            assert_eq!(point, [2.0, 1.0, 0.0]);
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    let (mesh, _) = uniform_grid([3, 3, 3], [0.0; 3], [1.0; 3], linear)
        .to_tet_mesh()
        .expect("mesh");
    assert!(matches!(
        MeshField::new(&mesh, "nope"),
        Err(FlowError::MissingField { .. })
    ));
}

#[test]
fn curvilinear_and_flat_grids_are_refused() {
    let pts: Vec<[f64; 3]> = (0..8)
        .map(|i| [f64::from(i & 1), f64::from((i >> 1) & 1), f64::from(i >> 2)])
        .collect();
    let mut g = Grid::new([2, 2, 2], GridGeometry::Curvilinear { points: pts }).expect("grid");
    g.point_data
        .insert(Field::new("v", 3, vec![1.0; 24]).expect("field"));
    assert!(matches!(
        GridField::new(&g, "v"),
        Err(FlowError::UnsupportedGrid(m)) if m.contains("curvilinear")
    ));
    let flat = uniform_grid([4, 4, 1], [0.0; 3], [1.0; 3], linear);
    assert!(matches!(
        GridField::new(&flat, "v"),
        Err(FlowError::UnsupportedGrid(_))
    ));
}
