//! MPVO with boundary constraints on non-convex meshes (holes, cavities, several
//! components, a torus): every pair of cells that one ray meets, decided exactly by
//! `occlusion` over all pairs, is drawn back to front.

use proptest::prelude::*;
use tetvis_mesh::delaunay::{triangulate, Options};
use tetvis_mesh::random::samples;
use tetvis_mesh::TetMesh;
use tetvis_sort::occlusion::{occlusion, Occlusion};
use tetvis_sort::verify::{verify_mesh, VerifyOptions};
use tetvis_sort::{SortMethod, Sorter, View};

/// The cells of a Delaunay mesh of `n` random points whose centroid `keep` accepts.
fn carved(n: usize, seed: u64, keep: impl Fn([f64; 3]) -> bool) -> TetMesh {
    let mesh = triangulate(&samples::uniform(n, seed), &Options::DEFAULT)
        .expect("points")
        .mesh;
    let cells: Vec<[u32; 4]> = mesh
        .cells()
        .iter()
        .copied()
        .filter(|c| {
            let p = c.map(|v| mesh.points()[v as usize]);
            keep(std::array::from_fn(|k| {
                (p[0][k] + p[1][k] + p[2][k] + p[3][k]) / 4.0
            }))
        })
        .collect();
    TetMesh::new(mesh.points().to_vec(), cells).expect("subset of a valid mesh")
}

fn shape(kind: u8) -> impl Fn([f64; 3]) -> bool {
    move |p: [f64; 3]| {
        let d = |c: [f64; 3]| {
            ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt()
        };
        match kind {
            // A box with a through-hole along z.
            0 => ((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2)).sqrt() > 0.25,
            // A cavity.
            1 => d([0.5, 0.5, 0.5]) > 0.3,
            // A torus around the z axis through the centre.
            2 => {
                let r = ((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2)).sqrt();
                ((r - 0.33).powi(2) + (p[2] - 0.5).powi(2)).sqrt() < 0.15
            }
            // Two blobs and a slab: several components.
            _ => {
                d([0.25, 0.25, 0.3]) < 0.2
                    || d([0.75, 0.7, 0.6]) < 0.22
                    || (p[2] - 0.9).abs() < 0.06
            }
        }
    }
}

/// Brute force over all pairs: the cell in front is drawn later.
fn check_all_pairs(mesh: &TetMesh, order: &[u32], view: &View) -> usize {
    let mut pos = vec![0usize; mesh.num_cells()];
    for (k, &c) in order.iter().enumerate() {
        pos[c as usize] = k;
    }
    let tets: Vec<[[f64; 3]; 4]> = mesh
        .cells()
        .iter()
        .map(|c| c.map(|v| mesh.points()[v as usize]))
        .collect();
    let mut related = 0;
    for a in 0..tets.len() {
        for b in a + 1..tets.len() {
            match occlusion(view, &tets[a], &tets[b]) {
                Occlusion::FirstInFront => {
                    related += 1;
                    assert!(
                        pos[a] > pos[b],
                        "{a} hides {b} but is drawn first ({view:?})"
                    );
                }
                Occlusion::SecondInFront => {
                    related += 1;
                    assert!(
                        pos[b] > pos[a],
                        "{b} hides {a} but is drawn first ({view:?})"
                    );
                }
                Occlusion::Intersecting => panic!("cells {a} and {b} intersect"),
                Occlusion::Disjoint => {}
            }
        }
    }
    related
}

fn views() -> impl Strategy<Value = View> {
    prop_oneof![
        (-2.0..3.0f64, -2.0..3.0f64, -2.0..3.0f64)
            .prop_map(|(x, y, z)| View::Perspective { eye: [x, y, z] }),
        // Inside the hole, the cavity or the torus' ring.
        (0.4..0.6f64, 0.4..0.6f64, -1.0..2.0f64)
            .prop_map(|(x, y, z)| View::Perspective { eye: [x, y, z] }),
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
            .prop_filter("nonzero", |(x, y, z)| x.abs() + y.abs() + z.abs() > 1e-3)
            .prop_map(|(x, y, z)| View::Orthographic {
                direction: [x, y, z]
            }),
        (-1i32..2, -1i32..2, -1i32..2)
            .prop_filter("nonzero", |(x, y, z)| x.abs() + y.abs() + z.abs() > 0)
            .prop_map(|(x, y, z)| View::Orthographic {
                direction: [f64::from(x), f64::from(y), f64::from(z)]
            }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    #[test]
    fn carved_meshes_sort_exactly(kind in 0u8..4, seed in 0u64..500, view in views()) {
        let mesh = carved(130, seed, shape(kind));
        prop_assume!(mesh.num_cells() > 10);
        let mut s = Sorter::new(&mesh, SortMethod::Mpvo).expect("manifold");
        prop_assert!(!s.is_convex());
        let (order, report) = s.sort(&view).expect("view");
        prop_assert!(report.cycles.is_empty(), "{:?}", report);
        prop_assert!(report.exact, "{:?}", report.caveats);
        check_all_pairs(&mesh, &order.cells, &view);
        let v = verify_mesh(&mesh, &order.cells, &view, &VerifyOptions { rays: 200, ..VerifyOptions::default() }).expect("valid");
        prop_assert!(v.ok(), "{:?}", v.violation);
    }
}

#[test]
fn centroid_fails_where_mpvo_is_exact() {
    // A box with a through-hole, seen from several eyes: the centroid order is wrong for at
    // least one of them (cells across the hole are ordered by centroid, not by occlusion),
    // MPVO's order is right for all.
    let mesh = carved(1500, 11, shape(0));
    let mut mpvo = Sorter::new(&mesh, SortMethod::Mpvo).expect("manifold");
    let mut centroid = Sorter::new(&mesh, SortMethod::Centroid).expect("any mesh");
    let mut centroid_failures = 0;
    for eye in [
        [0.5, -2.0, 0.9],
        [2.5, 0.5, 0.5],
        [-1.0, 1.7, -0.4],
        [0.5, 0.5, 3.0],
    ] {
        let view = View::Perspective { eye };
        let (o, r) = mpvo.sort(&view).expect("view");
        assert!(r.exact && r.boundary_constraints > 0, "{r:?}");
        let v = verify_mesh(&mesh, &o.cells, &view, &VerifyOptions::default()).expect("valid");
        assert!(v.ok(), "MPVO from {eye:?}: {:?}", v.violation);
        let (c, rc) = centroid.sort(&view).expect("view");
        assert!(!rc.exact);
        let v = verify_mesh(&mesh, &c.cells, &view, &VerifyOptions::default()).expect("valid");
        centroid_failures += usize::from(!v.ok());
    }
    assert!(centroid_failures > 0, "the centroid order never failed");
}

#[test]
fn two_separate_cells_one_behind_the_other() {
    let mesh = TetMesh::new(
        vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, 3.0],
            [1.0, 0.0, 3.0],
            [0.0, 1.0, 3.0],
            [0.0, 0.0, 4.0],
        ],
        vec![[4, 5, 6, 7], [0, 1, 2, 3]],
    )
    .expect("valid");
    for (eye, first) in [([0.2, 0.2, 10.0], 1u32), ([0.2, 0.2, -10.0], 0)] {
        let mut s = Sorter::new(&mesh, SortMethod::Mpvo).expect("manifold");
        let (order, report) = s.sort(&View::Perspective { eye }).expect("view");
        assert_eq!(order.cells[0], first, "{eye:?}");
        assert_eq!(report.boundary_constraints, 1);
        assert!(report.exact);
    }
}
