//! MPVO on Delaunay meshes: acyclic from every viewpoint (Edelsbrunner), every shared face
//! honoured, and a re-sort after a camera move equal to a sort from scratch.

use proptest::prelude::*;
use tetvis_mesh::delaunay::{triangulate, Options};
use tetvis_mesh::predicates::Orientation;
use tetvis_mesh::random::samples;
use tetvis_mesh::FACE_VERTICES;
use tetvis_mesh::{CellId, TetMesh};
use tetvis_sort::verify::{verify_mesh, VerifyOptions};
use tetvis_sort::{Direction, SortMethod, Sorter, View};

fn delaunay(n: usize, seed: u64) -> TetMesh {
    triangulate(&samples::uniform(n, seed), &Options::DEFAULT)
        .expect("points in general position")
        .mesh
}

/// Every shared face: the cell on the viewer's side is drawn later.
fn faces_honoured(mesh: &TetMesh, order: &[u32], view: &View) {
    let mut pos = vec![usize::MAX; mesh.num_cells()];
    for (k, &c) in order.iter().enumerate() {
        assert_eq!(pos[c as usize], usize::MAX, "cell {c} twice");
        pos[c as usize] = k;
    }
    assert!(pos.iter().all(|&p| p != usize::MAX), "not a permutation");
    for c in 0..mesh.num_cells() {
        for (i, face) in FACE_VERTICES.iter().enumerate() {
            let Some(n) = mesh.neighbor(CellId(c as u32), i) else {
                continue;
            };
            let cell = mesh.cells()[c];
            let [a, b, d] = face.map(|l| mesh.points()[cell[l] as usize]);
            match view.side(a, b, d) {
                // Viewer outside c's face: n is in front, so drawn later.
                Orientation::Positive => assert!(pos[c] < pos[n.index()], "{c} {n:?} {view:?}"),
                Orientation::Negative => assert!(pos[c] > pos[n.index()], "{c} {n:?} {view:?}"),
                Orientation::Zero => {}
            }
        }
    }
}

fn view_strategy() -> impl Strategy<Value = View> {
    prop_oneof![
        // Outside the unit cube, inside it, and on lattice-ish planes through sample points.
        (-3.0..4.0f64, -3.0..4.0f64, -3.0..4.0f64)
            .prop_map(|(x, y, z)| View::Perspective { eye: [x, y, z] }),
        (0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64)
            .prop_map(|(x, y, z)| View::Perspective { eye: [x, y, z] }),
        (-4i32..5, -4i32..5, -4i32..5).prop_map(|(x, y, z)| View::Perspective {
            eye: [f64::from(x) * 0.5, f64::from(y) * 0.5, f64::from(z) * 0.5]
        }),
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
            .prop_filter("nonzero", |(x, y, z)| x.abs() + y.abs() + z.abs() > 1e-3)
            .prop_map(|(x, y, z)| View::Orthographic {
                direction: [x, y, z]
            }),
        (-2i32..3, -2i32..3, -2i32..3)
            .prop_filter("nonzero", |(x, y, z)| (x.abs() + y.abs() + z.abs()) > 0)
            .prop_map(|(x, y, z)| View::Orthographic {
                direction: [f64::from(x), f64::from(y), f64::from(z)]
            }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn delaunay_meshes_sort_without_cycles(seed in 0u64..1000, n in 5usize..400, view in view_strategy()) {
        let mesh = delaunay(n, seed);
        let mut s = Sorter::new(&mesh, SortMethod::Mpvo).expect("manifold");
        prop_assert!(s.is_convex());
        let (order, report) = s.sort(&view).expect("valid view");
        prop_assert!(report.exact, "{:?}", report.caveats);
        prop_assert!(report.cycles.is_empty());
        faces_honoured(&mesh, &order.cells, &view);
        let v = verify_mesh(&mesh, &order.cells, &view, &VerifyOptions { rays: 200, ..VerifyOptions::default() }).expect("valid");
        prop_assert!(v.ok(), "{:?}", v.violation);
    }

    #[test]
    fn eyes_on_face_planes_give_no_constraint(seed in 0u64..1000) {
        // Eyes at vertices and face centroids of a lattice mesh lie on many face planes.
        let pts = samples::lattice(4, 3, 3);
        let mesh = triangulate(&pts, &Options::DEFAULT).expect("lattice").mesh;
        let v = mesh.points()[(seed as usize) % mesh.num_points()];
        let view = View::Perspective { eye: v };
        let mut s = Sorter::new(&mesh, SortMethod::Mpvo).expect("manifold");
        let (order, report) = s.sort(&view).expect("valid view");
        prop_assert!(report.cycles.is_empty());
        faces_honoured(&mesh, &order.cells, &view);
    }
}

#[test]
fn resorting_after_small_moves_is_exact() {
    // A camera circling the mesh in small steps: every re-sort repairs the previous order
    // (or sorts again when that does not pay) and must be as correct as a fresh sort.
    let mesh = delaunay(3000, 7);
    let mut coherent = Sorter::new(&mesh, SortMethod::Mpvo).expect("manifold");
    let mut fresh = Sorter::new(&mesh, SortMethod::Mpvo).expect("manifold");
    let (mut partial, mut repaired) = (0, 0);
    let opts = VerifyOptions {
        rays: 100,
        ..VerifyOptions::default()
    };
    let mut views: Vec<View> = (0..30)
        .map(|step| {
            let a = f64::from(step) * 0.01;
            View::Perspective {
                eye: [0.5 + 2.5 * a.cos(), 0.5 + 2.5 * a.sin(), 0.7],
            }
        })
        .collect();
    // An eye moving through the mesh, and orthographic turns.
    views.extend((0..15).map(|k| View::Perspective {
        eye: [0.2 + 0.04 * f64::from(k), 0.45, 0.55],
    }));
    views.extend((0..15).map(|k| {
        let a = f64::from(k) * 0.01;
        View::Orthographic {
            direction: [a.cos(), a.sin(), -0.3],
        }
    }));
    for (step, view) in views.iter().enumerate() {
        let (o1, r1) = coherent.sort(view).expect("view");
        partial += usize::from(coherent.faces_evaluated() < mesh.num_cells());
        repaired += usize::from(r1.repair_visits.is_some());
        fresh.forget_view();
        let (o2, r2) = fresh.sort(view).expect("view");
        assert!(r2.repair_visits.is_none());
        assert!(r1.exact && r2.exact);
        faces_honoured(&mesh, &o1.cells, view);
        faces_honoured(&mesh, &o2.cells, view);
        let v = verify_mesh(&mesh, &o1.cells, view, &opts).expect("valid");
        assert!(v.ok(), "step {step}: {:?}", v.violation);
    }
    assert!(partial > 30, "only {partial} incremental updates");
    assert!(repaired > 30, "only {repaired} repaired orders");
}

#[test]
fn front_to_back_is_the_reverse() {
    let mesh = delaunay(500, 3);
    let view = View::Perspective {
        eye: [0.2, 0.3, 0.4],
    };
    let mut s = Sorter::new(&mesh, SortMethod::Mpvo).expect("manifold");
    let (b2f, _) = s.sort(&view).expect("view");
    s.options.direction = Direction::FrontToBack;
    let (f2b, _) = s.sort(&view).expect("view");
    let mut r = f2b.cells.clone();
    r.reverse();
    assert_eq!(r, b2f.cells);
}
