//! The Delaunay tetrahedralization on every kind of input: each result passes the exact
//! verifier, its volume is its hull's, every input point is a vertex or a duplicate of one,
//! and, where the tetrahedralization is unique, its cells are those of independent
//! implementations (the brute-force definition, and CGAL's counts).

use proptest::prelude::*;
use tetvis_mesh::delaunay::check::{brute_force, check_delaunay};
use tetvis_mesh::delaunay::{triangulate, DelaunayError, Options, Triangulation};

use crate::common::dataset;

// A seeded generator of uniform doubles in [0, 1) (SplitMix64; the CGAL counts below were
// computed on the same sequence).
use tetvis_mesh::random::Uniform as Rng;

/// Triangulates and checks everything the issue asks of a result; returns it.
fn verified(points: &[[f64; 3]], opts: &Options) -> Triangulation {
    let t = match triangulate(points, opts) {
        Ok(t) => t,
        Err(e) => panic!("{} points: {e}", points.len()),
    };
    let r = check_delaunay(&t.mesh);
    assert!(r.is_delaunay(), "{r}");
    // The volumes are float statistics (the exact checks above are the proof): allow the
    // rounding of one determinant of the bounding box's size per cell, which dominates for
    // needle-shaped hulls, or 1e-9 relative.
    let b = t.mesh.bounds().expect("points").to_array();
    let l = (0..3).map(|k| b[k + 3] - b[k]).fold(0.0, f64::max);
    let tol = (1e-9 * r.hull_volume.abs())
        .max(64.0 * f64::EPSILON * l.powi(3) * t.mesh.num_cells() as f64);
    assert!(
        (r.volume - r.hull_volume).abs() <= tol,
        "cells {} hull {}",
        r.volume,
        r.hull_volume
    );
    assert_eq!(t.vertex_of_input.len(), points.len());
    for (k, p) in points.iter().enumerate() {
        assert_eq!(
            t.mesh.points()[t.vertex_of_input[k] as usize],
            *p,
            "point {k}"
        );
    }
    assert_eq!(t.mesh.num_points() + t.duplicates, points.len());
    t
}

/// The cells as sorted vertex quadruples, in the input numbering, sorted.
fn cell_set(t: &Triangulation) -> Vec<[u32; 4]> {
    // Map each vertex back to its first input index, as brute_force numbers them.
    let mut first = vec![u32::MAX; t.mesh.num_points()];
    for (k, &v) in t.vertex_of_input.iter().enumerate() {
        if first[v as usize] == u32::MAX {
            first[v as usize] = k as u32;
        }
    }
    let mut cells: Vec<[u32; 4]> = t
        .mesh
        .cells()
        .iter()
        .map(|c| {
            let mut q = c.map(|v| first[v as usize]);
            q.sort_unstable();
            q
        })
        .collect();
    cells.sort_unstable();
    cells
}

fn sorted_cells(mut cells: Vec<[u32; 4]>) -> Vec<[u32; 4]> {
    for c in &mut cells {
        c.sort_unstable();
    }
    cells.sort_unstable();
    cells
}

fn lattice(a: usize, b: usize, c: usize, spacing: f64, offset: f64) -> Vec<[f64; 3]> {
    let mut p = Vec::new();
    for k in 0..c {
        for j in 0..b {
            for i in 0..a {
                p.push([
                    offset + spacing * i as f64,
                    offset + spacing * j as f64,
                    offset + spacing * k as f64,
                ]);
            }
        }
    }
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Uniform random points: the result is the brute-force Delaunay tetrahedralization.
    #[test]
    fn random_points_match_the_definition(seed in any::<u64>(), n in 5usize..24) {
        let pts = Rng::new(seed).points(n);
        let t = verified(&pts, &Options::DEFAULT.with_seed(seed));
        prop_assert_eq!(cell_set(&t), sorted_cells(brute_force(&pts)));
    }

    /// Clustered points: a few tight clusters (spread 1e-7) far apart.
    #[test]
    fn clustered_points(seed in any::<u64>(), clusters in 1usize..5, n in 20usize..300) {
        let mut r = Rng::new(seed);
        let centres: Vec<[f64; 3]> = r.points(clusters);
        let pts: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let c = centres[i % clusters];
                [c[0] + 1e-7 * r.next_f64(), c[1] + 1e-7 * r.next_f64(), c[2] + 1e-7 * r.next_f64()]
            })
            .collect();
        verified(&pts, &Options::DEFAULT);
    }

    /// Integer lattices, shuffled, at several spacings and offsets: every cube has eight
    /// co-spherical corners; the hull volume is known exactly.
    #[test]
    fn lattices(
        a in 2usize..6, b in 2usize..6, c in 2usize..6,
        spacing in prop::sample::select(vec![1.0, 0.5, 3.0, 0.125]),
        offset in prop::sample::select(vec![0.0, -7.0, 1e6]),
        perm_seed in any::<u64>(),
    ) {
        let mut pts = lattice(a, b, c, spacing, offset);
        let mut r = Rng::new(perm_seed);
        for i in (1..pts.len()).rev() {
            pts.swap(i, (r.next_f64() * (i + 1) as f64) as usize);
        }
        let t = verified(&pts, &Options::DEFAULT);
        let r = check_delaunay(&t.mesh);
        let exact = (a - 1) as f64 * (b - 1) as f64 * (c - 1) as f64 * spacing.powi(3);
        prop_assert!((r.hull_volume - exact).abs() <= 1e-9 * exact, "{} vs {}", r.hull_volume, exact);
    }

    /// Points exactly on one sphere (integer solutions of x² + y² + z² = r²), and points
    /// nearly on the unit sphere.
    #[test]
    fn points_on_a_sphere(r2 in prop::sample::select(vec![9i64, 50, 81, 101, 169]), seed in any::<u64>(), n in 10usize..200) {
        let m = (r2 as f64).sqrt() as i64;
        let mut exact = Vec::new();
        for x in -m..=m {
            for y in -m..=m {
                for z in -m..=m {
                    if x * x + y * y + z * z == r2 {
                        exact.push([x as f64, y as f64, z as f64]);
                    }
                }
            }
        }
        verified(&exact, &Options::DEFAULT.with_seed(seed));
        let mut r = Rng::new(seed);
        let near: Vec<[f64; 3]> = (0..n)
            .map(|_| {
                let (t, u) = (r.next_f64() * std::f64::consts::TAU, 2.0 * r.next_f64() - 1.0);
                let s = (1.0 - u * u).sqrt();
                [s * t.cos(), s * t.sin(), u]
            })
            .collect();
        verified(&near, &Options::DEFAULT);
    }

    /// Exact duplicates, anywhere in the input, are merged and mapped.
    #[test]
    fn duplicates_are_merged(seed in any::<u64>(), n in 5usize..100, copies in 1usize..200) {
        let mut r = Rng::new(seed);
        let mut pts = r.points(n);
        for _ in 0..copies {
            let k = (r.next_f64() * n as f64) as usize;
            let at = (r.next_f64() * pts.len() as f64) as usize;
            pts.insert(at, pts[k]);
        }
        let t = verified(&pts, &Options::DEFAULT);
        prop_assert_eq!(t.duplicates, copies);
    }

    /// Coplanar points plus one point off the plane: a cone over a planar triangulation.
    #[test]
    fn coplanar_points_plus_one(seed in any::<u64>(), n in 3usize..200, grid in any::<bool>()) {
        let mut r = Rng::new(seed);
        let mut pts: Vec<[f64; 3]> = if grid {
            lattice(n.min(12), 4, 1, 1.0, 0.0)
        } else {
            (0..n).map(|_| [r.next_f64(), r.next_f64(), 0.0]).collect()
        };
        pts.push([0.3, 0.4, if grid { 2.0 } else { 1e-9 }]);
        let t = verified(&pts, &Options::DEFAULT);
        // Every cell has the apex: the base is one plane.
        let apex = t.vertex_of_input[pts.len() - 1];
        prop_assert!(t.mesh.cells().iter().all(|c| c.contains(&apex)));
    }

    /// Huge offsets with a small spread, and tiny scales.
    #[test]
    fn extreme_scales(seed in any::<u64>(), n in 5usize..150) {
        let mut r = Rng::new(seed);
        let base = r.points(n);
        let huge: Vec<[f64; 3]> = base.iter().map(|p| p.map(|x| 1e9 + 1e-3 * x)).collect();
        verified(&huge, &Options::DEFAULT);
        let tiny: Vec<[f64; 3]> = base.iter().map(|p| p.map(|x| 1e-12 * x)).collect();
        verified(&tiny, &Options::DEFAULT);
        // Rounded to a coarse grid at an offset: many exact co-planar and co-spherical ties.
        let snapped: Vec<[f64; 3]> = base.iter().map(|p| p.map(|x| 1e9 + (x * 4.0).floor())).collect();
        if triangulate(&snapped, &Options::DEFAULT).is_ok() {
            verified(&snapped, &Options::DEFAULT);
        }
    }
}

/// On uniform random points the tetrahedralization is unique: CGAL 6.0.1
/// (`Delaunay_triangulation_3`, Epick) gives 133 333 cells on these 20 000 points.
#[test]
fn uniform_points_match_cgal() {
    let pts = Rng::new(2026).points(20_000);
    assert_eq!(pts[0][0], 0.8578542230112182);
    let t = verified(&pts, &Options::DEFAULT);
    assert_eq!(t.mesh.num_cells(), 133_333);
    // The seed changes the insertion order, not the cells.
    let u = triangulate(&pts, &Options::DEFAULT.with_seed(99)).expect("triangulates");
    assert_eq!(cell_set(&t), cell_set(&u));
}

/// CGAL's point sets: the cell counts of CGAL 6.0.1 on the same files.
#[test]
fn cgal_point_sets_match_cgal() {
    let cases = [
        ("sphere_1k.xyz", 1050, 3401),
        ("sphere_20k.xyz", 21000, 136_301),
        ("oneK.xyz", 1000, 6342),
        ("oneH.xyz", 100, 493),
        ("kitten.xyz", 5210, 31929),
        ("blobby.xyz", 3288, 21426),
        ("half.xyz", 325, 820),
        ("points.xyz", 50, 132),
        ("cube.xyz", 8, 6),
        ("interp_points3.pts", 100, 393),
        ("alpha3_bunny_5000.pts", 5000, 33111),
        ("fin90_with_PCA_normals.xyz", 757, 4566),
    ];
    for (name, points, cells) in cases {
        let Some(path) = dataset(&format!("cgal-points-meshes/points_3/{name}")) else {
            return;
        };
        let data = tetvis_mesh::io::read(&path).expect("reads");
        let tetvis_mesh::Dataset::Unstructured(m) = data else {
            panic!("{name}: not a point set")
        };
        assert_eq!(m.points.len(), points, "{name}");
        let t = verified(&m.points, &Options::DEFAULT);
        assert_eq!(t.mesh.num_cells(), cells, "{name}");
    }
}

/// Inputs with no tetrahedralization get the typed error that says why.
#[test]
fn degenerate_inputs_get_typed_errors() {
    let e = |pts: &[[f64; 3]]| triangulate(pts, &Options::DEFAULT).err();
    assert_eq!(e(&[]), Some(DelaunayError::TooFewPoints { distinct: 0 }));
    let three = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    assert_eq!(e(&three), Some(DelaunayError::TooFewPoints { distinct: 3 }));
    let mut repeated = vec![[1.0, 2.0, 3.0]; 50];
    repeated.extend_from_slice(&three[..2]);
    assert_eq!(
        e(&repeated),
        Some(DelaunayError::TooFewPoints { distinct: 3 })
    );
    let line: Vec<[f64; 3]> = (0..20)
        .map(|i| [f64::from(i), 2.0 * f64::from(i), -f64::from(i)])
        .collect();
    assert_eq!(e(&line), Some(DelaunayError::Collinear { distinct: 20 }));
    let plane: Vec<[f64; 3]> = (0..30)
        .map(|i| [f64::from(i % 6), f64::from(i / 6), 5.0])
        .collect();
    assert_eq!(e(&plane), Some(DelaunayError::Coplanar { distinct: 30 }));
    let mut bad = Rng::new(1).points(10);
    bad[7][1] = f64::NAN;
    assert!(matches!(
        e(&bad),
        Some(DelaunayError::NotFinite { point: 7, .. })
    ));
    bad[7][1] = f64::INFINITY;
    assert!(matches!(
        e(&bad),
        Some(DelaunayError::NotFinite { point: 7, .. })
    ));
    bad[7][1] = 1e300;
    assert!(matches!(
        e(&bad),
        Some(DelaunayError::OutOfRange { point: 7, .. })
    ));
    bad[7][1] = 1e-300;
    assert!(matches!(
        e(&bad),
        Some(DelaunayError::OutOfRange { point: 7, .. })
    ));
}

/// Inputs that make walks long or cavities huge still end: points on two skew lines (a
/// quadratic number of cells), a sorted spiral, all but one point on a sphere around it.
#[test]
fn adversarial_inputs_terminate() {
    let n = 120;
    let mut skew = Vec::new();
    for i in 0..n {
        let t = i as f64 / n as f64;
        skew.push([t, 0.0, 0.0]);
        skew.push([0.5, t * t, 1.0]);
    }
    let t = verified(&skew, &Options::DEFAULT);
    assert!(t.mesh.num_cells() >= (n - 1) * (n - 1));
    let spiral: Vec<[f64; 3]> = (0..2000)
        .map(|i| {
            let a = f64::from(i) * 0.1;
            [
                a.cos() * (1.0 + a),
                a.sin() * (1.0 + a),
                f64::from(i) * 1e-3,
            ]
        })
        .collect();
    verified(&spiral, &Options::DEFAULT);
    let mut r = Rng::new(3);
    let mut ball: Vec<[f64; 3]> = (0..500)
        .map(|_| {
            let (t, u) = (
                r.next_f64() * std::f64::consts::TAU,
                2.0 * r.next_f64() - 1.0,
            );
            let s = (1.0 - u * u).sqrt();
            [s * t.cos(), s * t.sin(), u]
        })
        .collect();
    ball.push([0.0, 0.0, 0.0]);
    verified(&ball, &Options::DEFAULT);
}

/// The thread count never changes the result (the input is large enough for the parallel
/// phases), and that result is Delaunay.
#[test]
fn same_cells_at_any_thread_count() {
    let pts = Rng::new(77).points(60_000);
    let one = verified(&pts, &Options::DEFAULT.with_threads(1));
    assert!(one.stats.deferred > 0, "the phases ran");
    for threads in [2, 3] {
        let many =
            triangulate(&pts, &Options::DEFAULT.with_threads(threads)).expect("triangulates");
        assert_eq!(one.mesh.points(), many.mesh.points());
        assert_eq!(one.mesh.cells(), many.mesh.cells(), "{threads} threads");
        assert_eq!(one.vertex_of_input, many.vertex_of_input);
    }
}

/// The peers' point sets (uniform random points in the unit cube from numpy's `default_rng(12345)`,
/// and the 50³ lattice with and without duplicates, as `.bin`: u64 N then N×3 f64): the cell counts
/// that CGAL 6.0.1 (`Delaunay_triangulation_3`), TetGen 1.5 and geogram 1.9.9 give for them (the
/// table below), and an exact check. Heavy: `cargo test --release -- --ignored`, with
/// `TETVIS_PEERS` pointing at a copy of the peers folder where `gen_points.py` ran (default
/// `~/tetvis-peers`).
#[test]
#[ignore = "needs the peers' generated point sets; 1M points"]
fn peer_point_sets_match_the_exact_codes() {
    let root = std::env::var_os("TETVIS_PEERS")
        .map(std::path::PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME").map(|h| std::path::Path::new(&h).join("tetvis-peers"))
        });
    let Some(dir) = root.map(|r| r.join(".data/points")) else {
        return;
    };
    for (name, vertices, cells) in [
        ("uniform_100k", 100_000, 672_270),
        ("grid50", 125_000, 705_894),
        ("grid50_dup", 125_000, 705_894),
        ("uniform_1m", 1_000_000, 6_748_390),
    ] {
        let Ok(bytes) = std::fs::read(dir.join(format!("{name}.bin"))) else {
            println!("note: {} not found; skipped", dir.join(name).display());
            continue;
        };
        let f = |i: usize| {
            let b: [u8; 8] = bytes[8 + 8 * i..16 + 8 * i].try_into().expect("8 bytes");
            f64::from_le_bytes(b)
        };
        let n = u64::from_le_bytes(bytes[..8].try_into().expect("header")) as usize;
        let pts: Vec<[f64; 3]> = (0..n)
            .map(|i| [f(3 * i), f(3 * i + 1), f(3 * i + 2)])
            .collect();
        let t = verified(&pts, &Options::DEFAULT);
        assert_eq!(t.mesh.num_points(), vertices, "{name}");
        assert_eq!(t.mesh.num_cells(), cells, "{name}");
        println!(
            "{name}: {} cells, as CGAL, TetGen and geogram",
            t.mesh.num_cells()
        );
    }
}
