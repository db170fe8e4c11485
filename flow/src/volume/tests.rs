//! Flow volumes against the closed forms of linear fields (Liouville: V/V₀ = e^{tr(A)·t}).

use std::collections::HashMap;

use glam::DVec3;
use tetvis_mesh::TetMesh;

use super::*;
use crate::field::AffineField;

fn square(x: [f64; 2], y: [f64; 2], z: f64) -> Seed {
    Seed::Polygon(vec![
        [x[0], y[0], z],
        [x[1], y[0], z],
        [x[1], y[1], z],
        [x[0], y[1], z],
    ])
}

fn volumes(mesh: &TetMesh) -> Vec<f64> {
    (0..mesh.num_cells())
        .map(|c| tetvis_mesh::tet_volume(mesh.cell_points(tetvis_mesh::CellId(c as u32))))
        .collect()
}

fn cell_field<'a>(mesh: &'a TetMesh, name: &str) -> &'a [f32] {
    mesh.cell_data().get(name).expect("field").values()
}

/// The largest |ρ − 1| over the cells.
fn off_rho0(mesh: &TetMesh) -> f64 {
    cell_field(mesh, "density")
        .iter()
        .map(|&d| (f64::from(d) - 1.0).abs())
        .fold(0.0, f64::max)
}

/// [`assert_combinatorial`], and the boundary encloses the cells' total volume (no fold:
/// a flow that crosses the seed one way only).
fn assert_conforming(mesh: &TetMesh) {
    let enclosed = assert_combinatorial(mesh);
    let total: f64 = volumes(mesh).iter().sum();
    assert!(
        (enclosed.abs() - total).abs() <= 1e-9 * total,
        "{enclosed} {total}"
    );
}

/// No flat or inverted cell; every face in at most two cells; the boundary a closed
/// surface (every boundary edge in an even number of boundary faces: a hanging node or a
/// crack would leave an edge in one). Returns the boundary's signed volume.
fn assert_combinatorial(mesh: &TetMesh) -> f64 {
    assert!(mesh.degenerate_cells().is_empty(), "flat cells");
    assert_eq!(mesh.num_reoriented(), 0, "the builder orients every cell");
    let mut faces: HashMap<[u32; 3], (u32, [u32; 3])> = HashMap::new();
    for c in mesh.cells() {
        for f in tetvis_mesh::FACE_VERTICES {
            let tri = [c[f[0]], c[f[1]], c[f[2]]];
            let mut k = tri;
            k.sort_unstable();
            faces.entry(k).or_insert((0, tri)).0 += 1;
        }
    }
    assert!(
        faces.values().all(|(n, _)| *n <= 2),
        "a face in three cells"
    );
    let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
    let p = mesh.points();
    let mut enclosed = 0.0;
    for (_, tri) in faces.values().filter(|(n, _)| *n == 1) {
        for (a, b) in [(tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])] {
            *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
        }
        let [a, b, c] = tri.map(|v| DVec3::from(p[v as usize]));
        enclosed += a.dot(b.cross(c)) / 6.0;
    }
    // Two, or four where parts of the volume touch along an edge (a pinch): never odd.
    assert!(
        edges.values().all(|&n| n % 2 == 0),
        "a boundary edge in an odd number of boundary faces: a crack or a hanging node"
    );
    enclosed
}

#[test]
fn a_uniform_field_sweeps_a_straight_prism_of_density_rho0() {
    let f = AffineField::new([[0.0; 3]; 3], [0.0, 0.0, 2.0], 4.0);
    let opts = FlowVolumeOptions::new(square([0.0, 1.0], [0.0, 1.0], 0.0), 1.0);
    let vol = flow_volume(&f, &opts).expect("volume");
    let mesh = vol.mesh().expect("mesh");
    assert_conforming(&mesh);
    let total: f64 = volumes(&mesh).iter().sum();
    assert!((total - 2.0).abs() < 1e-10, "{total}");
    assert!(cell_field(&mesh, "density")
        .iter()
        .all(|&d| (d - 1.0).abs() < 1e-6));
    let s = vol.stats();
    assert_eq!(s.refinements, 0);
    assert_eq!(s.layers, 101);
    assert_eq!(s.cells, 3 * 100 * s.seed_triangles);
    assert!((s.mass - 2.0).abs() < 1e-10, "{}", s.mass);
}

#[test]
fn a_rigid_rotation_keeps_every_cell_volume() {
    // v = ω × x about z: the seed in the plane y = 0 at x > 0 is crossed along +y.
    let f = AffineField::new(
        [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
        [0.0; 3],
        3.0,
    );
    let seed = Seed::Polygon(vec![
        [0.5, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 0.0, 0.5],
        [0.5, 0.0, 0.5],
    ]);
    let vol = flow_volume(&f, &FlowVolumeOptions::new(seed, 2.0)).expect("volume");
    let mesh = vol.mesh().expect("mesh");
    assert_conforming(&mesh);
    let worst = off_rho0(&mesh);
    assert!(worst < 1e-6, "{worst}");
    assert_eq!(vol.stats().refinements, 0, "distances are kept");
}

#[test]
fn a_strain_field_refines_the_front_and_keeps_density() {
    // v = (kx, −ky, 0): volume-preserving, stretching along x.
    let f = AffineField::new(
        [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 0.0]],
        [0.0; 3],
        8.0,
    );
    let seed = Seed::Polygon(vec![
        [0.1, 1.0, 0.0],
        [0.1, 1.0, 0.5],
        [0.6, 1.0, 0.5],
        [0.6, 1.0, 0.0],
    ]);
    let opts = FlowVolumeOptions::new(seed, 1.5);
    let vol = flow_volume(&f, &opts).expect("volume");
    let s = vol.stats().clone();
    let e = 2.0 * 0.5 * std::f64::consts::SQRT_2 / 8.0;
    assert!(s.refinements > 20, "{s:?}");
    assert!(s.max_front_edge <= e, "{} > {e}", s.max_front_edge);
    let mesh = vol.mesh().expect("mesh");
    assert_conforming(&mesh);
    // Every edge between points of one layer is at most E.
    let age = mesh.point_data().get("age").expect("age").values();
    let p = mesh.points();
    for c in mesh.cells() {
        for i in 0..4 {
            for j in i + 1..4 {
                let (a, b) = (c[i] as usize, c[j] as usize);
                if age[a] == age[b] {
                    let d = DVec3::from(p[a]).distance(DVec3::from(p[b]));
                    assert!(d <= e * (1.0 + 1e-12), "{d} > {e}");
                }
            }
        }
    }
    let worst = off_rho0(&mesh);
    assert!(worst < 1e-5, "{worst}");
}

/// v = (kx, ky, 0) through the seed in the plane x = 0.5.
fn spreading(k: f64) -> (AffineField, Seed, f64) {
    let f = AffineField::new(
        [[k, 0.0, 0.0], [0.0, k, 0.0], [0.0, 0.0, 0.0]],
        [0.0; 3],
        8.0,
    );
    let seed = Seed::Polygon(vec![
        [0.5, 0.1, 0.0],
        [0.5, 0.4, 0.0],
        [0.5, 0.4, 0.3],
        [0.5, 0.1, 0.3],
    ]);
    // Flux through the seed: v·n = k·0.5 over the area 0.09.
    (f, seed, k * 0.5 * 0.09)
}

/// The largest |ρ/(ρ₀e^{−2ka}) − 1| over the cells (a: the younger layer's age).
fn density_error(vol: &FlowVolume) -> f64 {
    let mesh = vol.mesh().expect("mesh");
    let age = mesh.point_data().get("age").expect("age").values();
    let rho = cell_field(&mesh, "density");
    mesh.cells()
        .iter()
        .zip(rho)
        .map(|(c, &r)| {
            let a = c
                .iter()
                .map(|&v| f64::from(age[v as usize]))
                .fold(f64::INFINITY, f64::min);
            (f64::from(r) / (-2.0 * 0.5 * a).exp() - 1.0).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_spreading_field_thins_as_e_to_the_minus_2ka_and_conserves_mass() {
    let (f, seed, flux) = spreading(0.5);
    let mut opts = FlowVolumeOptions::new(seed.clone(), 1.0);
    let vol = flow_volume(&f, &opts).expect("volume");
    assert_conforming(&vol.mesh().expect("mesh"));
    // f32 densities: 1e-6.
    let err = density_error(&vol);
    assert!(err < 2e-6, "{err}");
    // Mass → ρ₀·flux·T as Δt → 0, the error O(Δt).
    let mass_err = |dt: f64| {
        let mut o = FlowVolumeOptions::new(seed.clone(), 1.0);
        o.dt = Some(dt);
        let v = flow_volume(&f, &o).expect("volume");
        (v.stats().mass - flux).abs() / flux
    };
    let (e1, e2) = (mass_err(0.02), mass_err(0.01));
    assert!(e1 < 0.02, "{e1}");
    assert!((1.6..2.4).contains(&(e1 / e2)), "{e1} {e2}");
    // The integrator's part: RK4's det error falls at order 4 as Δt halves.
    opts.dt = Some(0.25);
    let big = density_error(&flow_volume(&f, &opts).expect("volume"));
    opts.dt = Some(0.125);
    let small = density_error(&flow_volume(&f, &opts).expect("volume"));
    assert!(big / small > 10.0, "{big} {small}");
    // The adaptive integrator's error is at its tolerance.
    opts.dt = Some(0.25);
    opts.advection = Advection::Adaptive { tol: 1e-10 };
    let adaptive = density_error(&flow_volume(&f, &opts).expect("volume"));
    assert!(adaptive < 1e-6 && adaptive < small, "{adaptive} {small}");
}

#[test]
fn puffs_and_frames_are_cuts_of_the_same_traces() {
    let f = AffineField::new([[0.0; 3]; 3], [0.0, 0.0, 1.0], 4.0);
    let mut opts = FlowVolumeOptions::new(square([0.0, 1.0], [0.0, 1.0], 0.0), 1.0);
    opts.frames = Some(4);
    let vol = flow_volume(&f, &opts).expect("volume");
    assert_eq!(vol.frame_times(), &[0.25, 0.5, 0.75, 1.0]);
    let counts: Vec<usize> = vol
        .frame_times()
        .iter()
        .map(|&t| vol.mesh_at(t).expect("frame").num_cells())
        .collect();
    assert_eq!(counts, [1, 2, 3, 4].map(|k| k * counts[0]));
    let last = vol.mesh_at(1.0).expect("last");
    let whole = vol.mesh().expect("whole");
    assert_eq!(last.points(), whole.points());
    assert_eq!(last.cells(), whole.cells());
    // Puffs: smoke only released in [0.3k, 0.3k + 0.1): every cell's release time in a
    // window, the total volume 4 puffs × 0.1 × unit speed × area 1 (the last one cut at
    // T = 1: released in [0.9, 1.0)).
    opts.frames = None;
    opts.puffs = Some(Puffs {
        period: 0.3,
        duration: 0.1,
    });
    let vol = flow_volume(&f, &opts).expect("volume");
    let mesh = vol.mesh().expect("mesh");
    assert_conforming(&mesh);
    let total: f64 = volumes(&mesh).iter().sum();
    assert!((total - 0.4).abs() < 1e-9, "{total}");
    let age = mesh.point_data().get("age").expect("age").values();
    for c in mesh.cells() {
        let a = c
            .iter()
            .map(|&v| f64::from(age[v as usize]))
            .fold(0.0, f64::max);
        let released = 1.0 - a;
        let r = released.rem_euclid(0.3);
        assert!(r > -1e-6 && r < 0.1 + 1e-6 || r > 0.3 - 1e-6, "{released}");
    }
}

#[test]
fn traces_stop_at_the_boundary_and_the_volume_ends_there() {
    let f = AffineField::new([[0.0; 3]; 3], [0.0, 0.0, 1.0], 1.0);
    let opts = FlowVolumeOptions::new(square([0.0, 0.5], [0.0, 0.5], 0.0), 2.0);
    let vol = flow_volume(&f, &opts).expect("volume");
    let s = vol.stats();
    assert_eq!(s.stopped_boundary, s.seed_points);
    let mesh = vol.mesh().expect("mesh");
    assert_conforming(&mesh);
    let top = mesh.points().iter().map(|p| p[2]).fold(0.0, f64::max);
    assert!(top <= 1.0 && top > 0.97, "{top}");
}

#[test]
fn bad_options_are_refused_with_their_reason() {
    let f = AffineField::new([[0.0; 3]; 3], [0.0, 0.0, 1.0], 1.0);
    let ok = FlowVolumeOptions::new(square([0.0, 0.5], [0.0, 0.5], 0.0), 1.0);
    let fails = |o: &FlowVolumeOptions| flow_volume(&f, o).expect_err("refused").to_string();
    let mut o = ok.clone();
    o.time = 0.0;
    assert!(fails(&o).contains("time T"));
    let mut o = ok.clone();
    o.dt = Some(f64::NAN);
    assert!(fails(&o).contains("Δt"));
    let mut o = ok.clone();
    o.max_edge = Some(0.01);
    assert!(fails(&o).contains("below the seed spacing"));
    let mut o = ok.clone();
    o.seed = square([0.0, 2.0], [0.0, 0.5], 0.0);
    assert!(fails(&o).contains("outside"), "{}", fails(&o));
    let mut o = ok.clone();
    o.seed = Seed::Polygon(vec![[0.0; 3], [0.1, 0.1, 0.1], [0.2, 0.2, 0.2]]);
    assert!(fails(&o).contains("collinear"));
    // Too large before any work: 2·354² triangles × 100 steps × 3.
    let mut o = ok;
    o.seed_spacing = Some(0.002);
    assert!(fails(&o).contains("at least"), "{}", fails(&o));
}

#[test]
fn the_two_charge_ball_volume_is_valid() {
    let seed = Seed::parse_disk("-0.3,0,0,1,0,0,0.15").expect("seed");
    let vol = flow_volume(
        &crate::demo::TwoChargeBall,
        &FlowVolumeOptions::new(seed, 0.05),
    )
    .expect("volume");
    let mesh = vol.mesh().expect("mesh");
    assert_conforming(&mesh);
    assert!(vol.stats().refinements > 0, "{:?}", vol.stats());
}

mod random_linear_fields {
    use proptest::prelude::*;

    use super::*;

    /// The convex polygon of `corners` (in the plane z = 0), sorted by angle.
    fn polygon(corners: &[(f64, f64)]) -> Seed {
        let n = corners.len() as f64;
        let (cx, cy) = corners
            .iter()
            .fold((0.0, 0.0), |s, p| (s.0 + p.0 / n, s.1 + p.1 / n));
        let mut pts: Vec<[f64; 3]> = corners.iter().map(|&(x, y)| [x, y, 0.0]).collect();
        pts.sort_by(|p, q| {
            let ang = |p: &[f64; 3]| (p[1] - cy).atan2(p[0] - cx);
            ang(p).total_cmp(&ang(q))
        });
        Seed::Polygon(pts)
    }

    /// The flow volume of v = A·x + (0, 0, 1) from `seed` over T = 1, Δt = 0.02, checked
    /// combinatorially (and for its enclosed volume when `transversal`), every cell's
    /// density against ρ₀·e^{−tr(A)·a} (Liouville), a the age of its younger layer.
    fn check(a: [f64; 9], seed: Seed, rho0: f64, transversal: bool) -> Result<(), TestCaseError> {
        prop_assume!(seed.validate().is_ok() && seed.size() > 0.1);
        let rows = [[a[0], a[1], a[2]], [a[3], a[4], a[5]], [a[6], a[7], a[8]]];
        let trace = a[0] + a[4] + a[8];
        let f = AffineField::new(rows, [0.0, 0.0, 1.0], 8.0);
        let mut opts = FlowVolumeOptions::new(seed, 1.0);
        opts.dt = Some(0.02);
        opts.density = rho0;
        let vol = match flow_volume(&f, &opts) {
            Ok(v) => v,
            // A near-degenerate seed (a sliver) is refused by name, never a panic.
            Err(FlowError::BadSeed(_)) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(e.to_string())),
        };
        let mesh = vol.mesh().expect("mesh");
        if transversal {
            prop_assert!(mesh.num_cells() > 0);
            assert_conforming(&mesh);
        } else {
            assert_combinatorial(&mesh);
        }
        for r in vol.records_at(1.0) {
            let want = (rho0 * (-trace * r.age).exp()).min(100.0 * rho0);
            prop_assert!(
                (r.density / want - 1.0).abs() < 1e-5,
                "{} {}",
                r.density,
                want
            );
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// Mild fields cross the seed one way (v_z ≥ 1 − 0.75 over it): conforming, no
        /// fold, the Liouville density in every cell.
        #[test]
        fn mild_fields_give_conforming_volumes_of_the_liouville_density(
            a in proptest::array::uniform9(-0.5f64..0.5),
            corners in proptest::collection::vec((-0.5f64..0.5, -0.5f64..0.5), 3..=4),
            rho0 in 0.5f64..2.0,
        ) {
            check(a, polygon(&corners), rho0, true)?;
        }

        /// Strong fields (crossing the seed both ways, stretching, folding the swept sheet,
        /// leaving the box): no crack, no hanging node, no face in three cells, and still
        /// the Liouville density in every cell kept.
        #[test]
        fn strong_fields_keep_the_mesh_conforming(
            a in proptest::array::uniform9(-2.0f64..2.0),
            corners in proptest::collection::vec((-0.5f64..0.5, -0.5f64..0.5), 3..=4),
            rho0 in 0.5f64..2.0,
        ) {
            check(a, polygon(&corners), rho0, false)?;
        }
    }
}
