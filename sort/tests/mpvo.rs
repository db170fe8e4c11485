//! MPVO on Delaunay meshes: acyclic from every viewpoint (Edelsbrunner), every shared face
//! honoured, and a re-sort after a camera move equal to a sort from scratch.

use proptest::prelude::*;
use tetvis_mesh::delaunay::{samples, triangulate, Options};
use tetvis_mesh::ids::FACE_VERTICES;
use tetvis_mesh::predicates::Orientation;
use tetvis_mesh::{CellId, TetMesh};
use tetvis_sort::verify::{verify_mesh, VerifyOptions};
use tetvis_sort::{Direction, Method, Sorter, View};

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
        let mut s = Sorter::new(&mesh, Method::Mpvo).expect("manifold");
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
        let mut s = Sorter::new(&mesh, Method::Mpvo).expect("manifold");
        let (order, report) = s.sort(&view).expect("valid view");
        prop_assert!(report.cycles.is_empty());
        faces_honoured(&mesh, &order.cells, &view);
    }
}

#[test]
fn resorting_after_small_moves_equals_sorting_from_scratch() {
    let mesh = delaunay(3000, 7);
    let mut coherent = Sorter::new(&mesh, Method::Mpvo).expect("manifold");
    let mut fresh = Sorter::new(&mesh, Method::Mpvo).expect("manifold");
    let mut partial = 0;
    for step in 0..40 {
        let a = f64::from(step) * 0.01;
        let eye = [0.5 + 2.5 * a.cos(), 0.5 + 2.5 * a.sin(), 0.7];
        let view = View::Perspective { eye };
        let (o1, _) = coherent.sort(&view).expect("view");
        partial += usize::from(coherent.faces_evaluated() < mesh.num_cells());
        fresh.forget_view();
        let (o2, _) = fresh.sort(&view).expect("view");
        assert_eq!(o1.cells, o2.cells, "step {step}");
        faces_honoured(&mesh, &o1.cells, &view);
    }
    assert!(partial > 20, "only {partial} incremental re-sorts");
    for step in 0..20 {
        let a = f64::from(step) * 0.01;
        let view = View::Orthographic {
            direction: [a.cos(), a.sin(), -0.3],
        };
        let (o1, _) = coherent.sort(&view).expect("view");
        fresh.forget_view();
        let (o2, _) = fresh.sort(&view).expect("view");
        assert_eq!(o1.cells, o2.cells, "ortho step {step}");
    }
}

#[test]
fn front_to_back_is_the_reverse() {
    let mesh = delaunay(500, 3);
    let view = View::Perspective {
        eye: [0.2, 0.3, 0.4],
    };
    let mut s = Sorter::new(&mesh, Method::Mpvo).expect("manifold");
    let (b2f, _) = s.sort(&view).expect("view");
    s.options.direction = Direction::FrontToBack;
    let (f2b, _) = s.sort(&view).expect("view");
    let mut r = f2b.cells.clone();
    r.reverse();
    assert_eq!(r, b2f.cells);
}
