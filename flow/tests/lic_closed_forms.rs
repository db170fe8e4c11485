//! LIC against closed forms: constant input, the straight-segment oracle, the moving
//! average of white noise, circles of a rigid rotation, mesh against grid.

use glam::DVec3;
use tetvis_flow::lic::noise;
use tetvis_flow::{
    lic, GridField, Integrator, Kernel, Length, LicInput, LicOptions, Method, Normalization,
};
use tetvis_mesh::{Field, Grid};

use crate::common::{uniform_grid, values};

const RIPPLE: Kernel = Kernel::Ripple {
    phase: 0.9,
    freq: 4.0,
};

/// The two-charge grid with a constant scalar `c` to convolve.
fn charges_with_constant(n: usize, c: f32) -> Grid {
    let mut g = tetvis_flow::demo::two_charge_grid(n).expect("grid");
    g.point_data
        .insert(Field::scalar("c", vec![c; n * n * n]).expect("field"));
    g
}

#[test]
fn a_constant_input_gives_a_constant_output() {
    let c = 0.7f32;
    let n = 10;
    let g = charges_with_constant(n, c);
    let h = 2.0 / (n - 1) as f64;
    let l = 3.0 * h;
    for method in [Method::Exact, Method::Fast] {
        for kernel in [Kernel::Box, RIPPLE] {
            for norm in [Normalization::Variable, Normalization::Fixed] {
                let mut o = LicOptions::new("E");
                o.input = Some("c".into());
                o.length = Length::World(l);
                o.kernel = kernel;
                o.normalization = norm;
                o.method = method;
                let (out, _) = lic(LicInput::Grid(&g), &o).expect("lic");
                let v = values(&out, "lic");
                let tag = format!("{method} {kernel} {norm}");
                let c = f64::from(c);
                let mut darker = 0;
                for (i, &x) in v.iter().enumerate() {
                    let x = f64::from(x);
                    match norm {
                        Normalization::Variable => {
                            assert!((x - c).abs() <= 1e-7 * c, "{tag}: {x} at {i}");
                        }
                        Normalization::Fixed => {
                            assert!(x <= c * (1.0 + 1e-7), "{tag}: {x} > {c} at {i}");
                            if x < c * (1.0 - 1e-6) {
                                darker += 1;
                                // Truncated: a streamline (of arc length < L from the sample)
                                // met the boundary, so the point is near it.
                                let p = g.point(i % n, (i / n) % n, i / (n * n));
                                let d = p
                                    .iter()
                                    .map(|x| 1.0 - x.abs())
                                    .fold(f64::INFINITY, f64::min);
                                assert!(
                                    d <= l + h,
                                    "{tag}: darker at {p:?}, {d} from the boundary"
                                );
                            }
                        }
                    }
                }
                if norm == Normalization::Fixed {
                    assert!(
                        darker > 0 && darker < v.len(),
                        "{tag}: {darker} darker points"
                    );
                }
            }
        }
    }
}

/// The exact average of the texture (piecewise constant on the boxes of `g`'s points) along
/// the straight segment x + s·u, s ∈ [−l, l], clipped to the box, with kernel weights
/// `kint(a, b)` = ∫ₐᵇ k: all plane crossings found directly and sorted.
fn segment_average(
    g: &Grid,
    tex: &[f64],
    x: DVec3,
    u: DVec3,
    l: f64,
    kint: &dyn Fn(f64, f64) -> f64,
) -> f64 {
    let dims = g.dims();
    let lo = DVec3::from(g.point(0, 0, 0));
    let hi = DVec3::from(g.point(dims[0] - 1, dims[1] - 1, dims[2] - 1));
    let h = (hi - lo)
        / DVec3::new(
            dims[0] as f64 - 1.0,
            dims[1] as f64 - 1.0,
            dims[2] as f64 - 1.0,
        );
    let (mut s0, mut s1) = (-l, l);
    for a in 0..3 {
        if u[a] != 0.0 {
            let (ta, tb) = ((lo[a] - x[a]) / u[a], (hi[a] - x[a]) / u[a]);
            s0 = s0.max(ta.min(tb));
            s1 = s1.min(ta.max(tb));
        }
    }
    let mut cuts = vec![s0, s1];
    for a in 0..3 {
        if u[a] != 0.0 {
            for i in 0..dims[a] - 1 {
                let t = (lo[a] + (i as f64 + 0.5) * h[a] - x[a]) / u[a];
                if t > s0 && t < s1 {
                    cuts.push(t);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let (mut num, mut den) = (0.0, 0.0);
    for w in cuts.windows(2) {
        let m = x + u * (0.5 * (w[0] + w[1]));
        let ijk: [usize; 3] = std::array::from_fn(|a| {
            (((m[a] - lo[a]) / h[a]).round().max(0.0) as usize).min(dims[a] - 1)
        });
        let k = kint(w[0], w[1]);
        num += tex[ijk[0] + dims[0] * (ijk[1] + dims[1] * ijk[2])] * k;
        den += k;
    }
    if den > 0.0 {
        num / den
    } else {
        // No area (a corner the line leaves both ways at once): the texture at x.
        let ijk: [usize; 3] = std::array::from_fn(|a| ((x[a] - lo[a]) / h[a]).round() as usize);
        tex[ijk[0] + dims[0] * (ijk[1] + dims[1] * ijk[2])]
    }
}

#[test]
fn exact_lic_of_a_uniform_oblique_field_is_the_exact_segment_average() {
    let dir = DVec3::new(3.0, 4.0, 12.0);
    let u = dir / 13.0;
    let g = uniform_grid([9, 8, 7], [-0.4, 0.1, 0.0], [0.1, 0.13, 0.07], |_| dir);
    let tex = noise(5, g.num_points());
    let l = 0.37;
    let pi = std::f64::consts::PI;
    // The ripple's antiderivative, from ½(1 + cos as)·½(1 + cos(bs + φ)) expanded.
    let (phase, freq) = (0.9, 4.0);
    let (a, b) = (pi / l, freq * pi / l);
    let ripple_k = |s: f64| {
        0.25 * s
            + 0.25 * (a * s).sin() / a
            + 0.25 * (b * s + phase).sin() / b
            + 0.125 * ((a + b) * s + phase).sin() / (a + b)
            + 0.125 * ((b - a) * s + phase).sin() / (b - a)
    };
    for integrator in [
        Integrator::DEFAULT,
        Integrator::Euler,
        Integrator::Rk4 { step: 0.03 },
    ] {
        for kernel in [Kernel::Box, RIPPLE] {
            let mut o = LicOptions::new("v");
            o.length = Length::World(l);
            o.seed = 5;
            o.kernel = kernel;
            o.integrator = integrator;
            let (out, _) = lic(LicInput::Grid(&g), &o).expect("lic");
            let v = values(&out, "lic");
            let [ni, nj, _] = g.dims();
            for (i, &got) in v.iter().enumerate() {
                let x = DVec3::from(g.point(i % ni, (i / ni) % nj, i / (ni * nj)));
                let want = match kernel {
                    Kernel::Box => segment_average(&g, &tex, x, u, l, &|s0, s1| s1 - s0),
                    _ => segment_average(&g, &tex, x, u, l, &|s0, s1| ripple_k(s1) - ripple_k(s0)),
                };
                // The output is stored as f32: its rounding, plus f64 round-off.
                let err = (f64::from(got) - want).abs();
                assert!(
                    err <= 6e-8 * want.abs() + 1e-12,
                    "{integrator} {kernel} at {x}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn white_noise_along_x_is_the_moving_average_and_its_variance_falls_as_the_formula_says() {
    // v = (1, 0, 0), box kernel, L = n spacings: the segment [x_i − n, x_i + n] covers half
    // of the boxes of i ± n and all of those between, so, away from the ends,
    // F_out(i) = (½T[i−n] + Σ_{|d|<n} T[i+d] + ½T[i+n]) / 2n, whose variance for i.i.d.
    // T of variance σ² = 1/12 is σ²·(2n − ½)/(4n²).
    let (nx, ny, nz) = (400, 4, 4);
    let g = uniform_grid([nx, ny, nz], [0.0; 3], [1.0; 3], |_| DVec3::X);
    let tex = noise(11, g.num_points());
    let mut previous = f64::INFINITY;
    for n in [1usize, 2, 4, 8] {
        let mut o = LicOptions::new("v");
        o.length = Length::Spacings(n as f64);
        o.seed = 11;
        let (out, _) = lic(LicInput::Grid(&g), &o).expect("lic");
        let v = values(&out, "lic");
        let mut sample = Vec::new();
        for row in 0..ny * nz {
            for i in n..nx - n {
                let t = |d: isize| tex[row * nx + (i as isize + d) as usize];
                let ni = n as isize;
                let inner: f64 = (1 - ni..ni).map(t).sum();
                let want = (0.5 * t(-ni) + inner + 0.5 * t(ni)) / (2.0 * n as f64);
                let got = f64::from(v[row * nx + i]);
                assert!(
                    (got - want).abs() <= 6e-8 * want + 1e-12,
                    "n = {n}: {got} vs {want}"
                );
                sample.push(got);
            }
        }
        let mean = sample.iter().sum::<f64>() / sample.len() as f64;
        let var =
            sample.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (sample.len() - 1) as f64;
        let nf = n as f64;
        let want = (2.0 * nf - 0.5) / (4.0 * nf * nf) / 12.0;
        // ~6000 values, correlated over 2n + 1: the sample variance's relative standard
        // error is about √(2(2n + 1)/6000) ≤ 0.1 for n ≤ 8; allow 4 of those.
        let se = (2.0 * (2.0 * nf + 1.0) / sample.len() as f64).sqrt();
        assert!(
            (var / want - 1.0).abs() < 4.0 * se,
            "n = {n}: variance {var}, formula {want}"
        );
        assert!(var < previous);
        previous = var;
    }
}

/// The LIC of the rigid rotation v = (−y, x, 0) at the 12 grid points on the circle of
/// radius 5 spacings ((±5, 0), (0, ±5), (±3, ±4), (±4, ±3)), with L = half the
/// circumference (so every streamline covers that circle exactly once), for a largest step
/// of `max_step` spacings; and the spread of the whole z = 0 slice.
fn circle_spread(max_step: f64, tol: f64) -> (f64, f64) {
    let h = 0.1;
    let g = Grid::new(
        [25, 25, 3],
        tetvis_mesh::GridGeometry::Uniform {
            origin: [-1.2, -1.2, -0.1],
            spacing: [h; 3],
        },
    )
    .expect("grid");
    let mut g = g;
    let vals: Vec<f32> = g
        .points()
        .iter()
        .flat_map(|p| [-p[1] as f32, p[0] as f32, 0.0])
        .collect();
    g.point_data
        .insert(Field::new("v", 3, vals).expect("field"));
    let r = 5.0 * h;
    let mut o = LicOptions::new("v");
    o.length = Length::World(std::f64::consts::PI * r);
    o.integrator = Integrator::Adaptive { tol };
    o.max_step = Some(max_step * h);
    let (out, _) = lic(LicInput::Grid(&g), &o).expect("lic");
    let v = values(&out, "lic");
    let at = |i: i64, j: i64| f64::from(v[(i + 12) as usize + 25 * ((j + 12) as usize + 25)]);
    let mut circle = Vec::new();
    for (a, b) in [(5, 0), (3, 4), (4, 3)] {
        for (sa, sb) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
            circle.push(at(sa * a, sb * b));
            if a == 5 {
                circle.push(at(sb * b, sa * a));
            }
        }
    }
    circle.sort_by(f64::total_cmp);
    circle.dedup();
    let slice: Vec<f64> = (-8..=8)
        .flat_map(|i| (-8..=8).map(move |j| (i, j)))
        .map(|(i, j)| at(i, j))
        .collect();
    let spread = |x: &[f64]| {
        x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - x.iter().copied().fold(f64::INFINITY, f64::min)
    };
    (spread(&circle), spread(&slice))
}

#[test]
fn a_rigid_rotation_gives_a_constant_output_along_circles() {
    // The steps are cubic Hermite curves through the Runge–Kutta points (position error
    // O(h⁴)), so the spread along the circle falls fast with the largest step h, down to
    // the f32 rounding of the output (6e-8 of a value ~0.5). Measured: 1.9e-6 at h = 1
    // spacing, 6e-8 at ½, 0 at ¼, against 0.52 across the slice. (Chords instead of the
    // cubic gave 1.9e-3: a chord cuts inside the circle by h²/8r.)
    let mut previous = f64::INFINITY;
    for (ms, bound) in [(1.0, 2e-5), (0.5, 1e-6), (0.25, 1e-6)] {
        let (along, across) = circle_spread(ms, 1e-6);
        assert!(across > 0.3, "the slice is not noise: {across}");
        assert!(
            along <= bound * across,
            "step {ms}: {along} along, {across} across"
        );
        assert!(along <= previous, "step {ms}: {along} after {previous}");
        previous = along;
    }
    let (along, across) = circle_spread(0.25, 1e-9);
    assert!(along <= 1e-6 * across);
}

#[test]
fn the_same_linear_field_on_a_mesh_and_on_a_grid_gives_the_same_exact_lic() {
    // Values exact in f32, so both sources interpolate the same linear field.
    let f = |p: DVec3| DVec3::new(1.0 - 0.5 * p.y, 0.5 + 0.5 * p.x, 0.25 + 0.25 * p.z);
    let g = uniform_grid([9, 9, 9], [-1.0; 3], [0.25; 3], f);
    let (mesh, _) = g.to_tet_mesh().expect("mesh");
    // Measured largest differences: 1.0e-5, 1.9e-6, 1.2e-7 (box) for tol = 1e-6, 1e-8,
    // 1e-10, and 2.2e-6 (ripple, 1e-8): the two differ by their integrators' errors only
    // (the grid's tolerance unit is its spacing, the mesh's its diagonal / 1000).
    let mut previous = f32::INFINITY;
    for (kernel, tol, bound) in [
        (Kernel::Box, 1e-6, 5e-5),
        (Kernel::Box, 1e-8, 1e-5),
        (Kernel::Box, 1e-10, 1e-6),
        (RIPPLE, 1e-8, 1e-5),
    ] {
        let mut o = LicOptions::new("v");
        o.integrator = Integrator::Adaptive { tol };
        o.grid = Some([9, 9, 9]);
        o.length = Length::Spacings(3.0);
        o.kernel = kernel;
        let (a, _) = lic(LicInput::Grid(&g), &o).expect("grid lic");
        let (b, _) = lic(LicInput::Mesh(&mesh), &o).expect("mesh lic");
        assert_eq!(values(&a, "inside"), values(&b, "inside"));
        assert!(values(&b, "inside").iter().all(|&x| x == 1.0));
        let (va, vb) = (values(&a, "lic"), values(&b, "lic"));
        let worst = va
            .iter()
            .zip(&vb)
            .map(|(x, y)| (x - y).abs())
            .fold(0f32, f32::max);
        assert!(worst < bound, "{kernel} tol {tol}: {worst}");
        if kernel == Kernel::Box {
            assert!(worst < previous, "tol {tol}: {worst} after {previous}");
            previous = worst;
        }
    }
}

#[test]
fn grid_fields_built_from_vectors_match_the_stored_field() {
    let f = |p: DVec3| DVec3::new(1.0 - 0.5 * p.y, 0.5 + 0.5 * p.x, 0.25);
    let g = uniform_grid([5, 5, 5], [-1.0; 3], [0.5; 3], f);
    let a = GridField::new(&g, "v").expect("field");
    let b = GridField::from_vectors(&g, crate::common::vectors_of(&g, f)).expect("field");
    for i in 0..g.num_points() {
        assert_eq!(a.vector(i), b.vector(i));
    }
}
