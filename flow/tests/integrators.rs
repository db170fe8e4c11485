//! Integrators: orders, local error against the tolerance, straight lines, stops, parsing.

use glam::DVec3;
use tetvis_flow::{
    trace, Direction, FlowError, GridField, Integrator, MeshField, Parameter, Stop, TraceOptions,
    VectorSource,
};
use tetvis_mesh::{Grid, GridGeometry};

use crate::common::{uniform_grid, vectors_of};

fn rotation(p: DVec3) -> DVec3 {
    DVec3::new(-p.y, p.x, 0.0)
}

/// v = (−y, x, 0) in f64 on [−2, 2]² × [−0.5, 0.5] (trilinear is exact for it).
fn rotation_field() -> GridField {
    let g = Grid::new(
        [17, 17, 3],
        GridGeometry::Uniform {
            origin: [-2.0, -2.0, -0.5],
            spacing: [0.25, 0.25, 0.5],
        },
    )
    .expect("grid");
    GridField::from_vectors(&g, vectors_of(&g, rotation)).expect("field")
}

#[test]
fn rk4_converges_at_order_four() {
    let f = rotation_field();
    let t = std::f64::consts::FRAC_PI_2;
    let err = |n: usize| {
        let o = TraceOptions::DEFAULT
            .with_integrator(Integrator::Rk4 { step: t / n as f64 })
            .with_parameter(Parameter::Time)
            .with_direction(Direction::Forward)
            .with_max_steps(n);
        let line = trace(&f, [1.0, 0.0, 0.0], &o).expect("trace");
        assert_eq!(line.forward, Some(Stop::Steps));
        let end = line.points[line.points.len() - 1];
        (end - DVec3::new(t.cos(), t.sin(), 0.0)).length()
    };
    let (e1, e2, e3) = (err(8), err(16), err(32));
    for (a, b) in [(e1, e2), (e2, e3)] {
        let order = (a / b).log2();
        assert!(
            (3.8..4.3).contains(&order),
            "observed order {order} ({a} → {b})"
        );
    }
}

#[test]
fn every_adaptive_step_keeps_its_local_error_below_the_tolerance() {
    // On the unit-speed rotation the exact step from p over arc length Δs turns p by
    // Δs/|p|; the local error of each accepted step is measured against it.
    let f = rotation_field();
    for tol in [1e-4, 1e-6, 1e-8] {
        let o = TraceOptions::DEFAULT
            .with_integrator(Integrator::Adaptive { tol })
            .with_direction(Direction::Forward)
            .with_max_length(2.0 * std::f64::consts::PI);
        let line = trace(&f, [1.0, 0.0, 0.0], &o).expect("trace");
        assert_eq!(line.forward, Some(Stop::Length));
        let mut worst = 0f64;
        for w in 0..line.points.len() - 2 {
            // The last piece is cut at the budget; skip it.
            let (p, q) = (line.points[w], line.points[w + 1]);
            let ds = line.params[w + 1] - line.params[w];
            let a = ds / p.truncate().length();
            let exact = DVec3::new(
                p.x * a.cos() - p.y * a.sin(),
                p.x * a.sin() + p.y * a.cos(),
                p.z,
            );
            worst = worst.max((q - exact).length());
        }
        assert!(worst <= tol * f.scale(), "tol {tol}: local error {worst}");
        assert!(line.steps > 4);
    }
}

#[test]
fn the_adaptive_drift_on_a_closed_orbit_falls_with_the_tolerance_at_its_order() {
    // Drift (the largest radius error) over one revolution of the unit circle. Each step's
    // estimate |y5 − y4| ~ h⁵ is held at tol·scale, so h ~ tol^(1/5); the fifth-order
    // solution's own error per step is ~ h⁶ and there are ~ 1/h steps: drift ~ h⁵ ~ tol¹
    // asymptotically. Observed: 1.2–1.3 per decade over 1e-4 … 1e-7 (the controller's
    // steps are not yet asymptotic at the coarse end), so the test accepts 0.9 … 1.5.
    let f = rotation_field();
    let drift = |tol: f64| {
        let o = TraceOptions::DEFAULT
            .with_integrator(Integrator::Adaptive { tol })
            .with_direction(Direction::Forward)
            .with_max_length(2.0 * std::f64::consts::PI);
        let line = trace(&f, [1.0, 0.0, 0.0], &o).expect("trace");
        // The last point is cut on a chord at the budget: measure the integrator's points.
        line.points[..line.points.len() - 1]
            .iter()
            .map(|p| (p.truncate().length() - 1.0).abs())
            .fold(0.0, f64::max)
    };
    let tols = [1e-4, 1e-5, 1e-6, 1e-7];
    let d: Vec<f64> = tols.iter().map(|&t| drift(t)).collect();
    eprintln!("adaptive drift after one revolution: {tols:?} → {d:?}");
    let slope = (d[0] / d[3]).log10() / 3.0;
    assert!((0.9..1.5).contains(&slope), "observed order {slope}: {d:?}");
    assert!(d.windows(2).all(|w| w[1] < w[0]));
}

#[test]
fn euler_face_steps_reproduce_a_straight_line_on_a_grid() {
    let dir = DVec3::new(0.3, 0.7, -0.2);
    let g = Grid::new(
        [7, 9, 5],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [0.5, 0.25, 0.5],
        },
    )
    .expect("grid");
    let f = GridField::from_vectors(&g, vec![dir; g.num_points()]).expect("field");
    let seed = DVec3::new(0.1, 0.2, 1.9);
    let o = TraceOptions::DEFAULT
        .with_integrator(Integrator::Euler)
        .with_direction(Direction::Both);
    let line = trace(&f, seed.to_array(), &o).expect("trace");
    assert_eq!(line.forward, Some(Stop::Boundary));
    assert_eq!(line.backward, Some(Stop::Boundary));
    let u = dir.normalize();
    let planes = |a: usize, x: f64| {
        let h = [0.5, 0.25, 0.5][a];
        ((x / h).round() * h - x).abs() < 1e-15
    };
    for (p, &s) in line.points.iter().zip(&line.params) {
        let on = seed + u * s;
        assert!((*p - on).length() < 1e-14, "{p} is off the line ({on})");
        if *p != seed {
            assert!((0..3).any(|a| planes(a, p[a])), "{p} is not on a cell face");
        }
    }
    // The ends are on the box.
    let first = line.points[0];
    let last = line.points[line.points.len() - 1];
    let on_box =
        |p: DVec3| (0..3).any(|a| p[a].abs() < 1e-15 || (p[a] - [3.0, 2.0, 2.0][a]).abs() < 1e-15);
    assert!(on_box(first) && on_box(last), "{first} {last}");
}

#[test]
fn euler_on_a_tetrahedral_mesh_crosses_one_tetrahedron_per_step() {
    // Exact in f32, as the mesh stores it.
    let dir = DVec3::new(0.375, 0.75, -0.25);
    let g = uniform_grid([4, 4, 4], [0.0; 3], [1.0; 3], |_| dir);
    let (mesh, _) = g.to_tet_mesh().expect("mesh");
    let f = MeshField::new(&mesh, "v").expect("field");
    let seed = DVec3::new(0.4, 0.3, 2.6);
    let o = TraceOptions::DEFAULT.with_integrator(Integrator::Euler);
    let line = trace(&f, seed.to_array(), &o).expect("trace");
    assert_eq!(line.forward, Some(Stop::Boundary));
    let u = dir.normalize();
    for (p, &s) in line.points.iter().zip(&line.params) {
        assert!(
            (*p - (seed + u * s)).length() < 1e-12,
            "{p} vs {}",
            seed + u * s
        );
    }
    // The forward end is where the line leaves the cube [0, 3]³.
    let t_exit = [
        (3.0 - seed.x) / u.x,
        (3.0 - seed.y) / u.y,
        (0.0 - seed.z) / u.z,
    ]
    .into_iter()
    .fold(f64::INFINITY, f64::min);
    let end = line.params[line.params.len() - 1];
    assert!((end - t_exit).abs() < 1e-12, "{end} vs {t_exit}");
}

#[test]
fn traces_stop_and_say_why() {
    let f = rotation_field();
    // Length budget: the arc length is the budget exactly.
    let o = TraceOptions::DEFAULT.with_max_length(1.0);
    let line = trace(&f, [0.5, 0.0, 0.0], &o).expect("trace");
    assert_eq!(
        (line.forward, line.backward),
        (Some(Stop::Length), Some(Stop::Length))
    );
    assert!((line.params[line.params.len() - 1] - 1.0).abs() < 1e-15);
    assert!((line.params[0] + 1.0).abs() < 1e-15);
    // Step budget.
    let o = TraceOptions::DEFAULT
        .with_max_steps(3)
        .with_direction(Direction::Forward);
    let line = trace(&f, [0.5, 0.0, 0.0], &o).expect("trace");
    assert_eq!(line.forward, Some(Stop::Steps));
    assert_eq!(line.backward, None);
    assert_eq!(line.steps, 3);
    // A zero vector at the axis.
    let line = trace(&f, [0.0, 0.0, 0.2], &TraceOptions::DEFAULT).expect("trace");
    assert_eq!(line.forward, Some(Stop::ZeroVector));
    assert_eq!(line.points.len(), 1);
    // The boundary: a straight field leaves the box, the arc length is the distance to it.
    let g = Grid::new(
        [5, 5, 5],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [0.25; 3],
        },
    )
    .expect("grid");
    let f = GridField::from_vectors(&g, vec![DVec3::new(1.0, 2.0, 2.0); 125]).expect("field");
    for integrator in [
        Integrator::DEFAULT,
        Integrator::Rk4 { step: 0.07 },
        Integrator::Euler,
    ] {
        let o = TraceOptions::DEFAULT
            .with_integrator(integrator)
            .with_direction(Direction::Forward);
        let line = trace(&f, [0.1, 0.1, 0.1], &o).expect("trace");
        assert_eq!(line.forward, Some(Stop::Boundary));
        let want = 0.9 / (2.0 / 3.0);
        let got = line.params[line.params.len() - 1];
        assert!((got - want).abs() < 1e-12, "{integrator}: {got} vs {want}");
    }
    assert!(matches!(
        trace(&f, [2.0, 0.0, 0.0], &TraceOptions::DEFAULT),
        Err(FlowError::SeedOutside(_))
    ));
}

#[test]
fn integrators_parse_and_print() {
    for (s, want) in [
        ("euler", Integrator::Euler),
        ("rk4:0.5", Integrator::Rk4 { step: 0.5 }),
        ("adaptive:1e-8", Integrator::Adaptive { tol: 1e-8 }),
        ("adaptive", Integrator::DEFAULT),
    ] {
        let got: Integrator = s.parse().expect("parses");
        assert_eq!(got, want);
        assert_eq!(
            got.to_string().parse::<Integrator>().expect("round trip"),
            want
        );
    }
    for bad in [
        "rk4",
        "rk4:0",
        "rk4:-1",
        "adaptive:x",
        "adaptive:inf",
        "midpoint",
        "",
    ] {
        let e = bad.parse::<Integrator>().expect_err(bad);
        assert!(e.to_string().contains("integrator"), "{e}");
    }
}

#[test]
fn a_trace_into_a_sink_stops_there_instead_of_zig_zagging() {
    // v = c − p: every streamline runs straight into c, where the direction field turns
    // back on itself. A sink off the grid points, on a grid and on its tetrahedra.
    let c = DVec3::new(1.3, 1.45, 1.6);
    let g = uniform_grid([4, 4, 4], [0.0; 3], [1.0; 3], |p| c - p);
    let (mesh, _) = g.to_tet_mesh().expect("mesh");
    let grid = GridField::new(&g, "v").expect("field");
    let mesh = MeshField::new(&mesh, "v").expect("field");
    let seed = [0.2, 0.4, 2.9];
    for integrator in [
        Integrator::DEFAULT,
        Integrator::Rk4 { step: 0.05 },
        Integrator::Euler,
    ] {
        let o = TraceOptions::DEFAULT
            .with_integrator(integrator)
            .with_direction(Direction::Forward);
        for (what, line) in [
            ("grid", trace(&grid, seed, &o).expect("trace")),
            ("mesh", trace(&mesh, seed, &o).expect("trace")),
        ] {
            let end = line.points[line.points.len() - 1];
            assert_eq!(line.forward, Some(Stop::ZeroVector), "{integrator} {what}");
            // It ends within the step that passed the sink: a whole cell for Euler.
            let h = match integrator {
                Integrator::Rk4 { step } => step,
                Integrator::Euler => 3f64.sqrt(),
                Integrator::Adaptive { .. } => 1e-3,
            };
            assert!((end - c).length() <= h, "{integrator} {what}: {end}");
            assert!(
                line.steps < 1000,
                "{integrator} {what}: {} steps",
                line.steps
            );
        }
    }
}
