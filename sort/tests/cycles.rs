//! Visibility cycles: three interlocking thin tetrahedra (each lies over the next where their
//! projections cross) have no visibility order. MPVO must find the cycle (Tarjan), resolve
//! it by splitting, and give an exact order of the split mesh; NNS must do the same on its
//! own; and a point field must be carried into the split mesh linearly.

use tetvis_mesh::{Field, TetMesh};
use tetvis_sort::verify::{verify_mesh, VerifyOptions};
use tetvis_sort::{SortMethod, Sorter, View};

/// Three sticks along lines at 0°, 120° and 240°, 0.5 from the origin; stick k rises from
/// z = −0.3 where it crosses stick k − 1 to z = +0.3 where it crosses stick k + 1, so each
/// is above the next at their crossing (seen from +z).
fn sticks() -> TetMesh {
    let line = |k: usize| {
        let t = (k as f64) * 2.0 * std::f64::consts::PI / 3.0;
        let u = [t.cos(), t.sin()];
        let n = [-t.sin(), t.cos()];
        ([0.5 * n[0], 0.5 * n[1]], u, n)
    };
    // Parameter s along line k of its crossing with line j.
    let cross = |k: usize, j: usize| {
        let (pk, uk, _) = line(k);
        let (pj, uj, _) = line(j);
        // pk + s uk = pj + r uj  →  s = ((pj − pk) × uj) / (uk × uj).
        let d = [pj[0] - pk[0], pj[1] - pk[1]];
        (d[0] * uj[1] - d[1] * uj[0]) / (uk[0] * uj[1] - uk[1] * uj[0])
    };
    let mut points = Vec::new();
    let mut cells = Vec::new();
    for k in 0..3 {
        let (p, u, n) = line(k);
        let s_lo = cross(k, (k + 2) % 3); // crossing with k − 1: low
        let s_hi = cross(k, (k + 1) % 3); // crossing with k + 1: high
        let z = |s: f64| -0.3 + 0.6 * (s - s_lo) / (s_hi - s_lo);
        let at = |s: f64| [p[0] + s * u[0], p[1] + s * u[1], z(s)];
        let (a, b) = (s_lo - 0.8 * (s_hi - s_lo), s_hi + 0.8 * (s_hi - s_lo));
        let mid = at(0.5 * (a + b));
        let base = points.len() as u32;
        points.push(at(a));
        points.push(at(b));
        points.push([mid[0] + 0.06 * n[0], mid[1] + 0.06 * n[1], mid[2]]);
        points.push([mid[0] - 0.03 * n[0], mid[1] - 0.03 * n[1], mid[2] + 0.06]);
        cells.push([base, base + 1, base + 2, base + 3]);
    }
    let mut mesh = TetMesh::new(points, cells).expect("three valid cells");
    // A linear field, f = x + 2y − 3z, which splitting must reproduce at new points.
    let f: Vec<f32> = mesh
        .points()
        .iter()
        .map(|p| (p[0] + 2.0 * p[1] - 3.0 * p[2]) as f32)
        .collect();
    mesh.insert_point_field(Field::new("f", 1, f).expect("field"))
        .expect("one value per point");
    mesh
}

#[test]
fn three_interlocking_cells_are_a_cycle_that_splitting_resolves() {
    let mesh = sticks();
    let view = View::Perspective {
        eye: [0.05, -0.02, 10.0],
    };
    // The cycle is real: no order of the three input cells passes the verifier.
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    for p in perms {
        let v = verify_mesh(&mesh, &p, &view, &VerifyOptions::default()).expect("valid");
        assert!(!v.ok(), "{p:?} should not be a visibility order");
    }
    for method in [SortMethod::Mpvo, SortMethod::Nns] {
        let mut s = Sorter::new(&mesh, method).expect("sorter");
        let (order, report) = s.sort(&view).expect("view");
        if method == SortMethod::Mpvo {
            assert_eq!(report.cycles, vec![3], "{report:?}");
        }
        assert!(report.exact, "{method:?}: {:?}", report.caveats);
        assert!(
            report.split_cells > 0 && report.pieces > report.split_cells,
            "{report:?}"
        );
        let split = order.split.as_ref().expect("cells were split");
        assert_eq!(split.mesh.num_cells(), order.cells.len());
        let v = verify_mesh(&split.mesh, &order.cells, &view, &VerifyOptions::default())
            .expect("valid");
        assert!(v.ok(), "{method:?}: {:?}", v.violation);
        // Volume is kept, and the linear field is reproduced at every point.
        let vol = |m: &TetMesh| {
            (0..m.num_cells())
                .map(|c| m.cell_volume(tetvis_mesh::CellId(c as u32)))
                .sum::<f64>()
        };
        assert!((vol(&split.mesh) - vol(&mesh)).abs() < 1e-12 * vol(&mesh));
        let f = split.mesh.point_data().get("f").expect("field carried");
        for (k, p) in split.mesh.points().iter().enumerate() {
            let want = p[0] + 2.0 * p[1] - 3.0 * p[2];
            assert!((f64::from(f.values()[k]) - want).abs() < 1e-5, "point {k}");
        }
    }
    // Without splitting, the cycle is reported and the order is not exact.
    let mut s = Sorter::new(&mesh, SortMethod::Mpvo).expect("sorter");
    s.options.resolve_cycles = false;
    let (order, report) = s.sort(&view).expect("view");
    assert!(!report.exact && report.cycles == vec![3] && order.split.is_none());
}
