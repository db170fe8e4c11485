//! Grids drawn as they are against their tetrahedralization and closed forms.
//!
//! - The native walk integrates each hexahedron with the interpolant of its six Kuhn
//!   tetrahedra, so its image equals the ray cast of `Grid::to_tet_mesh` to round-off
//!   (≤ 1e-6 of the largest pixel value): uniform and rectilinear (with a decreasing axis)
//!   grids, perspective and orthographic views, one material and transfer functions whose
//!   control points the rays cross, point and cell fields, an eye inside the grid's box,
//!   face and even sampling.
//! - The trilinear interpolant equals the linear one on a linear field, and on the bilinear
//!   ρ = x·y (which trilinear interpolation reproduces exactly) even sampling converges to
//!   the closed form I = (C/τ)(1 − exp(−τ∫xy dt)) at first order, away from the linear
//!   interpolant's image.

use tetvis_mesh::{Field, Grid, GridGeometry};
use tetvis_render::mapping::{Mapping, Rescale};
use tetvis_render::optics::Integration;
use tetvis_render::tf::{Material, Pwl};
use tetvis_render::{
    render, Camera, Interp, Projection, RayCastSettings, RenderError, RenderMethod, RenderOptions,
    RenderStats, Sampling, Scene,
};

const GLOW: [f64; 3] = [0.8, 0.5, 0.2];
const ABSORB: f64 = 1.3;

fn uniform(dims: [usize; 3], origin: [f64; 3], spacing: [f64; 3]) -> Grid {
    Grid::new(dims, GridGeometry::Uniform { origin, spacing }).expect("grid")
}

/// A 6×5×4-point rectilinear grid with uneven spacings and a decreasing z axis.
fn rectilinear() -> Grid {
    Grid::new(
        [6, 5, 4],
        GridGeometry::Rectilinear {
            x: vec![0.0, 0.1, 0.35, 0.5, 0.8, 1.0],
            y: vec![-0.2, 0.0, 0.45, 0.6, 0.9],
            z: vec![1.1, 0.7, 0.3, 0.0],
        },
    )
    .expect("grid")
}

fn with_point_field(mut g: Grid, name: &str, f: impl Fn([f64; 3]) -> f64) -> Grid {
    let v: Vec<f32> = g.points().iter().map(|&p| f(p) as f32).collect();
    g.point_data.insert(Field::scalar(name, v).expect("field"));
    g
}

/// A non-linear field (the six tetrahedra of a cell interpolate it differently from the
/// trilinear interpolant).
fn wavy(p: [f64; 3]) -> f64 {
    0.6 + 0.5 * (3.0 * p[0]).sin() * (2.0 * p[1] + 0.3).cos() + 0.4 * p[2] * p[2]
}

fn camera(eye: [f64; 3], at: [f64; 3], projection: Projection, size: u32) -> Camera {
    Camera::new(eye, at, [0.0, 1.0, 0.0], projection, size, size).expect("camera")
}

fn cameras() -> Vec<Camera> {
    vec![
        camera(
            [1.9, 1.4, 2.6],
            [0.5, 0.4, 0.5],
            Projection::Perspective { fov_deg: 40.0 },
            24,
        ),
        camera(
            [-1.2, 0.9, 2.2],
            [0.5, 0.35, 0.55],
            Projection::Orthographic { height: 1.9 },
            24,
        ),
        // Inside the box: the integral starts at the eye.
        camera(
            [0.42, 0.31, 0.52],
            [1.0, 0.6, 0.1],
            Projection::Perspective { fov_deg: 70.0 },
            20,
        ),
    ]
}

fn transfer() -> Mapping {
    let mut m = Mapping::constant("rho", [1.0; 3], 1.0).expect("mapping");
    m.material = Material::Transfer {
        color: Pwl::new(
            vec![0.2, 0.5, 0.8, 1.1, 1.4],
            vec![
                [0.1, 0.2, 0.9],
                [0.9, 0.9, 0.2],
                [1.0, 0.3, 0.1],
                [0.2, 1.0, 0.4],
                [0.7, 0.7, 0.7],
            ],
        )
        .expect("tf"),
        opacity: Pwl::new(
            vec![0.2, 0.45, 0.7, 0.95, 1.3],
            vec![[0.0], [1.0], [0.2], [0.9], [0.4]],
        )
        .expect("tf"),
        absorb: 3.0,
    };
    m.rescale = Rescale::Fixed;
    m
}

fn options(settings: RayCastSettings, min_transmittance: f64) -> RenderOptions {
    RenderOptions {
        method: RenderMethod::RayCast(settings),
        min_transmittance,
    }
}

fn exact() -> RayCastSettings {
    RayCastSettings::EXACT
}

/// An image's pixels and its frame's statistics.
type Drawn = (Vec<[f32; 4]>, RenderStats);

/// The native image of `g` and the ray cast of its tetrahedra.
fn both(g: &Grid, mapping: &Mapping, cam: &Camera, opts: &RenderOptions) -> (Drawn, Drawn) {
    let (tets, _) = g.to_tet_mesh().expect("tets");
    let (a, sa) = render(&Scene::grid(g, mapping.clone()), cam, opts).expect("native");
    let (b, sb) = render(&Scene::new(&tets, mapping.clone()), cam, opts).expect("tets");
    ((a.pixels().to_vec(), sa), (b.pixels().to_vec(), sb))
}

/// The largest difference of two images over the largest value of the second.
fn relative_difference(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    let max = b
        .iter()
        .flat_map(|p| p.iter())
        .fold(0.0f32, |m, &v| m.max(v.abs()));
    let worst = a
        .iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
        .fold(0.0f32, f32::max);
    f64::from(worst) / f64::from(max.max(f32::MIN_POSITIVE))
}

fn assert_same_as_tets(g: &Grid, mapping: &Mapping, settings: RayCastSettings, what: &str) {
    for (c, cam) in cameras().iter().enumerate() {
        let ((a, sa), (b, sb)) = both(g, mapping, cam, &options(settings, 0.0));
        assert!(b.iter().any(|p| p[3] > 0.01), "{what}, camera {c}: empty");
        let d = relative_difference(&a, &b);
        assert!(d <= 1e-6, "{what}, camera {c}: {d:e}");
        assert_eq!(sa.cells, g.num_cells());
        assert_eq!(sb.cells, 6 * g.num_cells());
        assert_eq!(sa.rays.rays_hit, sb.rays.rays_hit, "{what}, camera {c}");
        assert_eq!(sa.rays.degenerate_rays, 0);
    }
}

#[test]
fn one_material_on_a_uniform_grid_equals_its_tetrahedra() {
    let g = with_point_field(
        uniform([7, 6, 5], [0.0, -0.1, 0.05], [0.17, 0.15, 0.24]),
        "rho",
        wavy,
    );
    let m = Mapping::constant("rho", GLOW, ABSORB).expect("mapping");
    assert_same_as_tets(&g, &m, exact(), "uniform, one material");
}

#[test]
fn one_material_on_a_rectilinear_grid_equals_its_tetrahedra() {
    let g = with_point_field(rectilinear(), "rho", wavy);
    let m = Mapping::constant("rho", GLOW, ABSORB).expect("mapping");
    assert_same_as_tets(&g, &m, exact(), "rectilinear, one material");
}

#[test]
fn transfer_functions_crossed_in_many_pieces_equal_the_tetrahedra() {
    for (g, what) in [
        (
            uniform([7, 6, 5], [0.0, -0.1, 0.05], [0.17, 0.15, 0.24]),
            "uniform",
        ),
        (rectilinear(), "rectilinear"),
    ] {
        let g = with_point_field(g, "rho", wavy);
        // The scalar spans [0.59, 1.51]: rays cross the control points 0.7, 0.95, 1.3 of
        // the opacity and 0.8, 1.1, 1.4 of the colour.
        let r = g.point_data.get("rho").expect("rho").range();
        assert!(r[0] < 0.7 && r[1] > 1.3, "{r:?}");
        for integration in [Integration::Exact, Integration::PsiTable] {
            assert_same_as_tets(
                &g,
                &transfer(),
                exact().with_integration(integration),
                &format!("{what}, transfer function, {integration}"),
            );
        }
    }
}

#[test]
fn a_colour_field_and_cell_fields_equal_the_tetrahedra() {
    let g = with_point_field(rectilinear(), "rho", wavy);
    let mut g = with_point_field(g, "t", |p| 0.3 + p[1] + 0.4 * p[0] * p[2]);
    let cell: Vec<f32> = (0..g.num_cells())
        .map(|c| 0.2 + (c % 7) as f32 * 0.15)
        .collect();
    g.cell_data
        .insert(Field::scalar("c", cell).expect("cell field"));
    let mut m = transfer();
    m.color_field = Some("t".into());
    assert_same_as_tets(&g, &m, exact(), "colour field");
    let m = Mapping::constant("c", GLOW, ABSORB).expect("mapping");
    assert_same_as_tets(&g, &m, exact(), "cell density");
    let mut m = transfer();
    m.color_field = Some("c".into());
    assert_same_as_tets(&g, &m, exact(), "cell colour, point opacity");
}

#[test]
fn even_sampling_of_the_linear_interpolant_equals_the_tetrahedra() {
    let g = with_point_field(rectilinear(), "rho", wavy);
    let even = exact().with_sampling(Sampling::Even { step: 0.013 });
    let m = Mapping::constant("rho", GLOW, ABSORB).expect("mapping");
    assert_same_as_tets(&g, &m, even, "even, one material");
    assert_same_as_tets(&g, &transfer(), even, "even, transfer function");
}

#[test]
fn no_tetrahedra_are_made_and_the_bytes_are_the_grids() {
    let g = with_point_field(
        uniform([9, 8, 7], [0.0; 3], [0.125, 0.125, 0.16]),
        "rho",
        wavy,
    );
    let m = Mapping::constant("rho", GLOW, ABSORB).expect("mapping");
    let cam = &cameras()[0];
    let ((_, sa), (_, sb)) = both(&g, &m, cam, &options(exact(), 0.0));
    // The grid's one field, f32 per point (a uniform grid stores no coordinates).
    assert_eq!(sa.mesh_bytes, g.point_data.heap_bytes());
    assert!(
        sa.mesh_bytes * 10 < sb.mesh_bytes,
        "{} vs {}",
        sa.mesh_bytes,
        sb.mesh_bytes
    );
    // The image, one bit per cell and two coordinate tables per axis.
    let tables = 16 * (9 + 8 + 7);
    assert!(sa.frame_bytes <= 16 * sa.pixels as usize + g.num_cells() / 8 + tables);
    assert!(sa.rays.steps > 0 && sa.rays.steps < sb.rays.steps);
}

#[test]
fn empty_cells_are_stepped_over_and_early_termination_keeps_its_bound() {
    // Density zero in the lower half (a kink on a grid plane): those cells add nothing.
    let g = with_point_field(uniform([9, 9, 9], [0.0; 3], [0.125; 3]), "rho", |p| {
        4.0 * (p[1] - 0.5).max(0.0)
    });
    let m = Mapping::constant("rho", GLOW, ABSORB).expect("mapping");
    let cam = camera(
        [0.5, 0.3, 3.0],
        [0.5, 0.5, 0.5],
        Projection::Perspective { fov_deg: 30.0 },
        16,
    );
    let ((a, sa), (b, _)) = both(&g, &m, &cam, &options(exact(), 0.0));
    assert!(relative_difference(&a, &b) <= 1e-6);
    let full = with_point_field(uniform([9, 9, 9], [0.0; 3], [0.125; 3]), "rho", |p| {
        1.0 + p[1]
    });
    let (_, sf) =
        render(&Scene::grid(&full, m.clone()), &cam, &options(exact(), 0.0)).expect("full");
    assert_eq!(sa.rays.steps, sf.rays.steps);
    assert!(
        sa.rays.segments < sf.rays.segments,
        "{:?} vs {:?}",
        sa.rays,
        sf.rays
    );
    // Opaque: rays stop early, within ε·L_max of the full integral.
    let g = with_point_field(uniform([9, 9, 9], [0.0; 3], [0.125; 3]), "rho", |p| {
        6.0 + 4.0 * p[2]
    });
    let scene = Scene::grid(&g, m.clone());
    let (full, _) = render(&scene, &cam, &options(exact(), 0.0)).expect("full");
    let eps = 0.05;
    let (cut, stats) = render(&scene, &cam, &options(exact(), eps)).expect("cut");
    assert!(stats.rays.terminated_early > 0);
    let lmax = GLOW.iter().fold(0.0f64, |m, g| m.max(g / ABSORB));
    for (x, y) in full.pixels().iter().zip(cut.pixels()) {
        for k in 0..3 {
            assert!(f64::from((x[k] - y[k]).abs()) <= eps * lmax + 1e-6);
        }
    }
}

#[test]
fn images_are_the_same_bits_at_any_thread_count() {
    let g = with_point_field(rectilinear(), "rho", wavy);
    let scene = Scene::grid(&g, transfer());
    let cam = camera(
        [1.9, 1.4, 2.6],
        [0.5, 0.4, 0.5],
        Projection::Perspective { fov_deg: 40.0 },
        37,
    );
    let draw = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool")
            .install(|| render(&scene, &cam, &options(exact(), 1e-4)).expect("render"))
            .0
    };
    let bits = |v: &[[f32; 4]]| {
        v.iter()
            .flat_map(|p| p.map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(draw(1).pixels()), bits(draw(3).pixels()));
}

/// ∫ x·y dt along the ray p + t·d̂ over its part in the box `lo`–`hi` with t ≥ 0 (a
/// quadratic in t, integrated in closed form).
fn xy_depth(p: [f64; 3], q: [f64; 3], lo: [f64; 3], hi: [f64; 3]) -> f64 {
    let d: [f64; 3] = std::array::from_fn(|k| q[k] - p[k]);
    let n = d.iter().map(|x| x * x).sum::<f64>().sqrt();
    let d = d.map(|x| x / n);
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        if d[k] == 0.0 {
            if p[k] < lo[k] || p[k] > hi[k] {
                return 0.0;
            }
            continue;
        }
        let (a, b) = ((lo[k] - p[k]) / d[k], (hi[k] - p[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    if t0 >= t1 {
        return 0.0;
    }
    // (p0 + t d0)(p1 + t d1) = p0 p1 + t (p0 d1 + p1 d0) + t² d0 d1.
    let prim = |t: f64| {
        p[0] * p[1] * t + 0.5 * t * t * (p[0] * d[1] + p[1] * d[0]) + t * t * t / 3.0 * d[0] * d[1]
    };
    prim(t1) - prim(t0)
}

#[test]
fn trilinear_equals_linear_on_a_linear_field_and_converges_on_a_bilinear_one() {
    let (lo, hi) = ([0.2, 0.3, 0.0], [1.4, 1.1, 0.9]);
    let base = || uniform([4, 3, 4], lo, [0.4, 0.4, 0.3]);
    let m = Mapping::constant("rho", GLOW, ABSORB).expect("mapping");
    let cam = camera(
        [2.0, 1.7, 2.4],
        [0.8, 0.7, 0.45],
        Projection::Perspective { fov_deg: 38.0 },
        16,
    );
    // A linear field: both interpolants are the field itself.
    let g = with_point_field(base(), "rho", |p| 0.3 + p[0] - 0.5 * p[1] + 0.8 * p[2]);
    let scene = Scene::grid(&g, m.clone());
    let even = exact().with_sampling(Sampling::Even { step: 0.01 });
    let (lin, _) = render(&scene, &cam, &options(even, 0.0)).expect("linear");
    let (tri, st) = render(
        &scene,
        &cam,
        &options(even.with_interp(Interp::Trilinear), 0.0),
    )
    .expect("tri");
    assert!(st.settings.contains("interp=trilinear"), "{}", st.settings);
    assert!(relative_difference(tri.pixels(), lin.pixels()) <= 1e-6);
    // ρ = x·y: reproduced exactly by the trilinear interpolant; its image is the closed form.
    let g = with_point_field(base(), "rho", |p| p[0] * p[1]);
    let scene = Scene::grid(&g, m);
    let reference: Vec<[f64; 3]> = (0..16)
        .flat_map(|j| (0..16).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (p, q) = cam.ray(i, j);
            let depth = xy_depth(p, q, lo, hi);
            GLOW.map(|g| g / ABSORB * -(-ABSORB * depth).exp_m1())
        })
        .collect();
    let err = |img: &[[f32; 4]]| {
        img.iter()
            .zip(&reference)
            .map(|(a, b)| (0..3).map(|k| (f64::from(a[k]) - b[k]).abs()).sum::<f64>())
            .sum::<f64>()
            / img.len() as f64
    };
    let mut errs = Vec::new();
    for k in 0..5 {
        let step = 0.04 / f64::from(1 << k);
        let settings = exact()
            .with_sampling(Sampling::Even { step })
            .with_interp(Interp::Trilinear);
        let (img, _) = render(&scene, &cam, &options(settings, 0.0)).expect("trilinear");
        errs.push(err(img.pixels()));
    }
    crate::raycast::assert_first_order(&errs);
    // The linear (Kuhn) interpolant is another function: its exact image stays away.
    let (kuhn, _) = render(&scene, &cam, &options(exact(), 0.0)).expect("kuhn");
    assert!(
        err(kuhn.pixels()) > 8.0 * errs[4],
        "{} vs {errs:?}",
        err(kuhn.pixels())
    );
}

#[test]
fn trilinear_needs_even_sampling_and_a_uniform_or_rectilinear_grid() {
    let g = with_point_field(rectilinear(), "rho", wavy);
    let m = Mapping::constant("rho", GLOW, ABSORB).expect("mapping");
    let cam = &cameras()[0];
    let faces = exact().with_interp(Interp::Trilinear);
    match render(&Scene::grid(&g, m.clone()), cam, &options(faces, 0.0)) {
        Err(RenderError::BadOptions(msg)) => assert!(msg.contains("even"), "{msg}"),
        other => panic!("{other:?}"),
    }
    let even = faces.with_sampling(Sampling::Even { step: 0.05 });
    let (tets, _) = g.to_tet_mesh().expect("tets");
    match render(&Scene::new(&tets, m.clone()), cam, &options(even, 0.0)) {
        Err(RenderError::BadOptions(msg)) => assert!(msg.contains("grid"), "{msg}"),
        other => panic!("{other:?}"),
    }
    // A curvilinear grid is drawn through its tetrahedra: no trilinear interpolation.
    let curved = Grid::new(
        [3, 3, 3],
        GridGeometry::Curvilinear {
            points: uniform([3, 3, 3], [0.0; 3], [0.5; 3]).points(),
        },
    )
    .expect("grid");
    let curved = with_point_field(curved, "rho", wavy);
    assert!(matches!(
        render(&Scene::grid(&curved, m.clone()), cam, &options(even, 0.0)),
        Err(RenderError::BadOptions(_))
    ));
    assert!(render(&Scene::grid(&curved, m), cam, &options(exact(), 0.0)).is_ok());
}

#[test]
fn a_missing_field_lists_the_grids_fields() {
    let mut g = with_point_field(rectilinear(), "rho", wavy);
    g.cell_data
        .insert(Field::scalar("id", vec![1.0; g.num_cells()]).expect("cell field"));
    let m = Mapping::constant("pressure", GLOW, ABSORB).expect("mapping");
    match render(&Scene::grid(&g, m), &cameras()[0], &options(exact(), 0.0)) {
        Err(RenderError::MissingField { name, available }) => {
            assert_eq!(name, "pressure");
            assert!(
                available.contains("rho") && available.contains("id"),
                "{available}"
            );
        }
        other => panic!("{other:?}"),
    }
    // A field of the wrong length is a typed error, not a panic.
    let mut bad = rectilinear();
    bad.point_data
        .insert(Field::scalar("rho", vec![1.0; 7]).expect("field"));
    let m = Mapping::constant("rho", GLOW, ABSORB).expect("mapping");
    assert!(render(&Scene::grid(&bad, m), &cameras()[0], &options(exact(), 0.0)).is_err());
}
