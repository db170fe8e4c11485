//! LIC methods against each other, special points, determinism and the input checks.

use glam::DVec3;
use tetvis_flow::lic::{lic_rmse, noise};
use tetvis_flow::{
    lic, FlowError, Integrator, Kernel, Length, LicInput, LicOptions, Method, Normalization, Weight,
};
use tetvis_mesh::{Field, Grid, GridGeometry};

use crate::common::{uniform_grid, values};

fn charges(n: usize) -> Grid {
    tetvis_flow::demo::two_charge_grid(n).expect("grid")
}

#[test]
fn fast_is_close_to_exact_on_a_smooth_field() {
    let g = charges(24);
    for kernel in [
        Kernel::Box,
        Kernel::Ripple {
            phase: 0.5,
            freq: 4.0,
        },
    ] {
        let mut o = LicOptions::new("E");
        o.length = Length::Spacings(4.0);
        o.kernel = kernel;
        let (exact, se) = lic(LicInput::Grid(&g), &o).expect("exact");
        o.method = Method::Fast;
        let (fast, sf) = lic(LicInput::Grid(&g), &o).expect("fast");
        let rmse = lic_rmse(&exact, &fast).expect("comparable");
        let v = values(&exact, "lic");
        let mean = v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64;
        let sd = (v
            .iter()
            .map(|&x| (f64::from(x) - mean).powi(2))
            .sum::<f64>()
            / v.len() as f64)
            .sqrt();
        eprintln!(
            "{kernel}: fast vs exact RMSE {rmse:.4} (exact's sd {sd:.4}); streamlines {} vs {}, \
             mean hits {:.2}",
            sf.streamlines, se.streamlines, sf.mean_hits
        );
        // FastLIC samples the streamline at half a spacing and gives each point the window
        // of the sample nearest to it among those in its box (up to half a spacing off the
        // point): an approximation, but far closer to exact than to unrelated noise
        // (whose RMSE would be √2·sd).
        assert!(rmse < 0.5 * sd, "{kernel}: RMSE {rmse}, sd {sd}");
        assert!(sf.streamlines < se.streamlines / 4);
        assert!(values(&fast, "hits").iter().all(|&h| h >= 1.0));
        assert!(sf.mean_hits >= 1.0);
    }
}

#[test]
fn zero_vectors_give_the_texture_itself() {
    // Everywhere zero: every point is a stagnation point.
    let g = uniform_grid([6, 5, 4], [0.0; 3], [1.0; 3], |_| DVec3::ZERO);
    let tex = noise(3, g.num_points());
    for method in [Method::Exact, Method::Fast] {
        for kernel in [
            Kernel::Box,
            Kernel::Ripple {
                phase: 1.0,
                freq: 4.0,
            },
        ] {
            let mut o = LicOptions::new("v");
            o.seed = 3;
            o.method = method;
            o.kernel = kernel;
            let (out, _) = lic(LicInput::Grid(&g), &o).expect("lic");
            for (got, want) in values(&out, "lic").iter().zip(&tex) {
                assert_eq!(*got, *want as f32, "{method} {kernel}");
            }
        }
    }
    // A source at one grid point: the point itself keeps its texture (exact).
    let c = DVec3::new(2.0, 2.0, 1.0);
    let g = uniform_grid([6, 5, 4], [0.0; 3], [1.0; 3], |p| p - c);
    let (out, _) = lic(LicInput::Grid(&g), &LicOptions::new("v")).expect("lic");
    let i = 2 + 6 * (2 + 5);
    let tex = noise(1, g.num_points());
    assert_eq!(values(&out, "lic")[i], tex[i] as f32);
}

#[test]
fn magnitude_weighting_scales_the_noise_by_the_relative_magnitude() {
    // The zero field is everywhere a stagnation point, so the output is the weighted
    // texture itself; a field of magnitude |x| on x ∈ [0, 4] weights point i by i/4.
    let g = uniform_grid([5, 2, 2], [0.0; 3], [1.0; 3], |p| {
        DVec3::new(0.0, 0.0, p.x) * 1e-300
    });
    let g2 = uniform_grid([5, 2, 2], [0.0; 3], [1.0; 3], |p| DVec3::new(0.0, 0.0, p.x));
    let _ = g;
    let mut o = LicOptions::new("v");
    o.weight = Weight::Magnitude;
    o.length = Length::World(1e-9);
    let (out, _) = lic(LicInput::Grid(&g2), &o).expect("lic");
    let tex = noise(1, 20);
    let v = values(&out, "lic");
    for i in 0..20 {
        let w = (i % 5) as f64 / 4.0;
        // L is tiny: the streamline stays in the point's box.
        assert!(
            (f64::from(v[i]) - tex[i] * w).abs() < 1e-7,
            "{i}: {} vs {}",
            v[i],
            tex[i] * w
        );
    }
}

fn bits(g: &Grid, name: &str) -> Vec<u32> {
    values(g, name).iter().map(|x| x.to_bits()).collect()
}

#[test]
fn the_output_is_the_same_at_any_thread_count() {
    let g = charges(14);
    let (mesh, _) = g.to_tet_mesh().expect("mesh");
    let run = |threads: usize, method: Method, mesh_input: bool| {
        let mut o = LicOptions::new("E");
        o.method = method;
        o.length = Length::Spacings(3.0);
        o.weight = Weight::Magnitude;
        if mesh_input {
            o.grid = Some([11, 12, 13]);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| {
            let input = if mesh_input {
                LicInput::Mesh(&mesh)
            } else {
                LicInput::Grid(&g)
            };
            lic(input, &o).expect("lic")
        })
    };
    for method in [Method::Exact, Method::Fast] {
        for mesh_input in [false, true] {
            let (a, sa) = run(1, method, mesh_input);
            let (b, sb) = run(3, method, mesh_input);
            assert_eq!(
                bits(&a, "lic"),
                bits(&b, "lic"),
                "{method} mesh={mesh_input}"
            );
            assert_eq!(sa.steps, sb.steps);
            assert_eq!(sa.streamlines, sb.streamlines);
            if method == Method::Fast {
                assert_eq!(bits(&a, "hits"), bits(&b, "hits"));
            }
        }
    }
}

#[test]
fn points_outside_a_mesh_are_marked_and_zero() {
    // The cube [0, 2]³ without the cells beyond the plane x + y + z = 3.
    let g = uniform_grid([3, 3, 3], [0.0; 3], [1.0; 3], |p| {
        DVec3::new(1.0, 0.5, 0.25 + 0.1 * p.x)
    });
    let mesh = crate::common::cut_mesh(&g, 3.0);
    let mut o = LicOptions::new("v");
    o.grid = Some([9, 9, 9]);
    let (out, stats) = lic(LicInput::Mesh(&mesh), &o).expect("lic");
    let inside = values(&out, "inside");
    let v = values(&out, "lic");
    let mut n_in = 0;
    for (i, (&ins, &x)) in inside.iter().zip(&v).enumerate() {
        let p = [i % 9, (i / 9) % 9, i / 81].map(|c| c as f64 * 0.25);
        // Kept: the unit cubes whose corner sum is below 3, i.e. the cube [0,1]³ and its
        // three face neighbours' halves ... decided here by locating in the kept cells.
        let found = tetvis_mesh::locate::locate(&mesh, p, None).is_ok();
        assert_eq!(ins == 1.0, found, "{p:?}");
        if ins == 0.0 {
            assert_eq!(x, 0.0);
        } else {
            n_in += 1;
            assert!(x > 0.0);
        }
    }
    assert_eq!(stats.inside, n_in);
    assert!(n_in > 0 && n_in < inside.len());
}

#[test]
fn the_default_output_grid() {
    // A uniform grid: the grid itself.
    let g = charges(9);
    let (out, _) = lic(LicInput::Grid(&g), &LicOptions::new("E")).expect("lic");
    assert_eq!(out.dims(), [9, 9, 9]);
    assert_eq!(out.geometry(), g.geometry());
    // A mesh: 128 along the longest side, proportionally fewer on the others.
    let b = uniform_grid([5, 3, 2], [0.0; 3], [1.0, 0.5, 0.25], |_| DVec3::X);
    let (mesh, _) = b.to_tet_mesh().expect("mesh");
    let mut o = LicOptions::new("v");
    o.length = Length::Spacings(1.0);
    let (out, _) = lic(LicInput::Mesh(&mesh), &o).expect("lic");
    assert_eq!(out.dims(), [128, 33, 9]);
    match out.geometry() {
        GridGeometry::Uniform { origin, spacing } => {
            assert_eq!(*origin, [0.0; 3]);
            assert_eq!(*spacing, [4.0 / 127.0, 1.0 / 32.0, 0.25 / 8.0]);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn bad_input_gets_a_typed_error() {
    let g = charges(5);
    let run = |o: &LicOptions| lic(LicInput::Grid(&g), o);
    assert!(matches!(
        run(&LicOptions::new("B")),
        Err(FlowError::MissingField { .. })
    ));
    assert!(matches!(
        run(&LicOptions::new("density")),
        Err(FlowError::NotVector { components: 1, .. })
    ));
    let mut o = LicOptions::new("E");
    o.grid = Some([1, 4, 4]);
    assert!(matches!(run(&o), Err(FlowError::BadOutputGrid { .. })));
    o.grid = Some([2048, 2048, 1024]);
    assert!(
        matches!(run(&o), Err(FlowError::BadOutputGrid { reason, .. }) if reason.contains("2^31"))
    );
    let mut o = LicOptions::new("E");
    o.length = Length::World(0.0);
    assert!(matches!(run(&o), Err(FlowError::BadLength(_))));
    o.length = Length::Spacings(-2.0);
    assert!(matches!(run(&o), Err(FlowError::BadLength(_))));
    let mut o = LicOptions::new("E");
    o.integrator = Integrator::Rk4 { step: 0.0 };
    assert!(matches!(run(&o), Err(FlowError::BadOption(_))));
    // A non-finite value, named by its point.
    let mut bad = g.clone();
    let mut e = bad.point_data.get("E").expect("E").values().to_vec();
    e[3 * 7 + 2] = f32::INFINITY;
    bad.point_data.insert(Field::new("E", 3, e).expect("field"));
    match lic(LicInput::Grid(&bad), &LicOptions::new("E")) {
        Err(FlowError::NonFinite {
            index: 7, point, ..
        }) => assert_eq!(point, [0.0, -0.5, -1.0]),
        other => panic!("{other:?}"),
    }
    // An input texture: a grid input and the default output grid only; a scalar.
    let mut o = LicOptions::new("E");
    o.input = Some("density".into());
    assert!(run(&o).is_ok());
    o.input = Some("E".into());
    assert!(matches!(
        run(&o),
        Err(FlowError::NotScalar { components: 3, .. })
    ));
    o.input = Some("density".into());
    o.grid = Some([5, 5, 5]);
    assert!(matches!(run(&o), Err(FlowError::InputTexture(_))));
    let (mesh, _) = g.to_tet_mesh().expect("mesh");
    o.grid = None;
    assert!(matches!(
        lic(LicInput::Mesh(&mesh), &o),
        Err(FlowError::InputTexture(_))
    ));
    let rect = Grid::new(
        [2, 2, 2],
        GridGeometry::Rectilinear {
            x: vec![0.0, 1.0],
            y: vec![0.0, 2.0],
            z: vec![0.0, 1.0],
        },
    )
    .expect("grid");
    let mut rect = rect;
    rect.point_data
        .insert(Field::new("E", 3, vec![1.0; 24]).expect("field"));
    rect.point_data
        .insert(Field::scalar("density", vec![1.0; 8]).expect("field"));
    assert!(matches!(
        lic(LicInput::Grid(&rect), &o),
        Err(FlowError::InputTexture(_))
    ));
}

#[test]
fn options_parse_with_messages_for_the_cli() {
    assert_eq!("box".parse::<Kernel>().expect("box"), Kernel::Box);
    assert_eq!(
        "ripple".parse::<Kernel>().expect("ripple"),
        Kernel::Ripple {
            phase: 0.0,
            freq: 4.0
        }
    );
    assert_eq!(
        "ripple:1.5".parse::<Kernel>().expect("ripple"),
        Kernel::Ripple {
            phase: 1.5,
            freq: 4.0
        }
    );
    assert_eq!(
        "ripple:-0.5,2".parse::<Kernel>().expect("ripple"),
        Kernel::Ripple {
            phase: -0.5,
            freq: 2.0
        }
    );
    for bad in ["ripple:x", "ripple:1,0", "ripple:1,-2", "gauss", "box:1"] {
        let e = bad.parse::<Kernel>().expect_err(bad).to_string();
        assert!(e.contains("kernel"), "{e}");
    }
    assert_eq!(
        "10v".parse::<Length>().expect("10v"),
        Length::Spacings(10.0)
    );
    assert_eq!("0.25".parse::<Length>().expect("0.25"), Length::World(0.25));
    assert_eq!(Length::Spacings(10.0).resolve(0.5), 5.0);
    for bad in ["0", "-1v", "v", "abc", "nanv", "inf"] {
        assert!(bad.parse::<Length>().is_err(), "{bad}");
    }
    assert_eq!(
        "fixed".parse::<Normalization>().expect("fixed"),
        Normalization::Fixed
    );
    assert_eq!(
        "variable".parse::<Normalization>().expect("v"),
        Normalization::Variable
    );
    assert_eq!("fast".parse::<Method>().expect("fast"), Method::Fast);
    assert_eq!("exact".parse::<Method>().expect("exact"), Method::Exact);
    assert_eq!("magnitude".parse::<Weight>().expect("m"), Weight::Magnitude);
    assert_eq!("none".parse::<Weight>().expect("n"), Weight::None);
    let e = "slow".parse::<Method>().expect_err("slow").to_string();
    assert!(e.contains("exact or fast"), "{e}");
    for k in [
        Kernel::Box,
        Kernel::Ripple {
            phase: 0.25,
            freq: 3.0,
        },
    ] {
        assert_eq!(k.to_string().parse::<Kernel>().expect("round trip"), k);
    }
    assert_eq!(Method::Fast.to_string(), "fast");
    assert_eq!(Normalization::Fixed.to_string(), "fixed");
    assert_eq!(Length::Spacings(10.0).to_string(), "10v");
}

#[test]
fn progress_rises_to_the_end_and_changes_no_value() {
    let g = charges(16);
    for method in [Method::Exact, Method::Fast] {
        let mut o = LicOptions::new("E");
        o.method = method;
        o.length = Length::Spacings(3.0);
        let seen = std::sync::Mutex::new(Vec::new());
        let (a, _) = tetvis_flow::lic_with_progress(LicInput::Grid(&g), &o, &|f| {
            seen.lock().expect("lock").push(f);
        })
        .expect("lic");
        let (b, _) = lic(LicInput::Grid(&g), &o).expect("lic");
        assert_eq!(bits(&a, "lic"), bits(&b, "lic"), "{method}");
        let mut seen = seen.into_inner().expect("lock");
        assert!(!seen.is_empty(), "{method}: no progress");
        assert!(seen.iter().all(|f| (0.0..=1.0).contains(f)), "{method}");
        // From worker threads the calls may interleave; their largest is the end.
        seen.sort_by(f64::total_cmp);
        assert!(seen[seen.len() - 1] > 0.9, "{method}: {seen:?}");
    }
}
