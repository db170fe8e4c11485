//! Tests of the surface module against closed forms: the unit cube, an icosphere, fixtures.

use super::*;
use crate::io;
use crate::vector::{add, scale};

type R = Result<(), Box<dyn std::error::Error>>;

/// A tiny deterministic generator for test points (not the fill generator).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn point(&mut self, lo: f64, hi: f64) -> [f64; 3] {
        [0, 1, 2].map(|_| lo + (hi - lo) * self.next())
    }
}

/// The unit cube's corners: the square (0, 0), (1, 0), (1, 1), (0, 1) at z = 0, then at z = 1.
fn cube_points() -> [[f64; 3]; 8] {
    std::array::from_fn(|i| {
        let [x, y] = [[0., 0.], [1., 0.], [1., 1.], [0., 1.]][i % 4];
        [x, y, (i / 4) as f64]
    })
}

/// The unit cube's 12 triangles, oriented outward.
const CUBE_TRIS: [[u32; 3]; 12] = [
    [0, 2, 1],
    [0, 3, 2],
    [4, 5, 6],
    [4, 6, 7],
    [0, 1, 5],
    [0, 5, 4],
    [1, 2, 6],
    [1, 6, 5],
    [2, 3, 7],
    [2, 7, 6],
    [3, 0, 4],
    [3, 4, 7],
];

fn cube() -> Result<Surface, SurfaceError> {
    Surface::new(&cube_points(), &CUBE_TRIS)
}

/// The signed distance to the box [0, 1]³ in closed form.
fn box_sdf(p: [f64; 3]) -> f64 {
    let q = p.map(|c| (c - 0.5).abs() - 0.5);
    let outside = norm(q.map(|c| c.max(0.0)));
    let inside = q[0].max(q[1]).max(q[2]).min(0.0);
    outside + inside
}

/// The icosahedron subdivided `levels` times, points pushed onto the unit sphere.
fn icosphere(levels: usize) -> Result<Surface, SurfaceError> {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut pts: Vec<[f64; 3]> = vec![
        [-1., t, 0.],
        [1., t, 0.],
        [-1., -t, 0.],
        [1., -t, 0.],
        [0., -1., t],
        [0., 1., t],
        [0., -1., -t],
        [0., 1., -t],
        [t, 0., -1.],
        [t, 0., 1.],
        [-t, 0., -1.],
        [-t, 0., 1.],
    ];
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for p in &mut pts {
        *p = scale(*p, 1.0 / norm(*p));
    }
    for _ in 0..levels {
        let mut mid = HashMap::new();
        let mut next = Vec::with_capacity(tris.len() * 4);
        for &[a, b, c] in &tris {
            let mut m = |u: u32, v: u32| {
                *mid.entry((u.min(v), u.max(v))).or_insert_with(|| {
                    let p = scale(add(pts[u as usize], pts[v as usize]), 0.5);
                    pts.push(scale(p, 1.0 / norm(p)));
                    (pts.len() - 1) as u32
                })
            };
            let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    Surface::new(&pts, &tris)
}

fn fixture(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures")).join(rel)
}

fn read_surface(rel: &str) -> Result<Surface, Box<dyn std::error::Error>> {
    Ok(Surface::from_dataset(&io::read(&fixture(rel))?)?)
}

#[test]
fn cube_winding_number_is_one_inside_and_zero_outside() -> R {
    let s = cube()?;
    assert_eq!(s.triangles().len(), 12);
    assert_eq!(s.boundary_edges(), 0);
    assert!((s.signed_volume() - 1.0).abs() < 1e-15);
    let wn = WindingNumber::new(&s);
    let mut g = Lcg(1);
    for _ in 0..2000 {
        let p = g.point(0.001, 0.999);
        assert!((wn.at(p) - 1.0).abs() < 1e-12, "{p:?}: {}", wn.at(p));
        assert!(wn.is_inside(p));
        let q = g.point(-2.0, 3.0);
        if box_sdf(q) > 1e-3 {
            assert!(wn.at(q).abs() < 1e-3, "{q:?}: {}", wn.at(q));
            assert!(wn.at_exact(q).abs() < 1e-12, "{q:?}: {}", wn.at_exact(q));
            assert!(!wn.is_inside(q));
        }
    }
    // At the centre each triangle subtends 1/12 of the sphere.
    assert!((wn.at([0.5; 3]) - 1.0).abs() < 1e-15);
    Ok(())
}

#[test]
fn cube_signed_distance_is_the_box_sdf() -> R {
    let s = cube()?;
    let wn = WindingNumber::new(&s);
    let mut g = Lcg(2);
    let qs: Vec<[f64; 3]> = (0..5000).map(|_| g.point(-1.0, 2.0)).collect();
    let d = wn.signed_distances(&qs);
    for (q, d) in qs.iter().zip(&d) {
        assert!(
            (d - box_sdf(*q)).abs() < 1e-12,
            "{q:?}: {d} vs {}",
            box_sdf(*q)
        );
        assert_eq!(*d, wn.signed_distance(*q));
    }
    // Corners, edges and faces: on the surface the distance is exactly +0.
    for p in cube_points() {
        assert_eq!(wn.signed_distance(p), 0.0);
    }
    assert_eq!(wn.signed_distance([0.5, 0.5, 1.0]), 0.0);
    let c = wn.closest([0.5, 0.5, 3.0]).ok_or("no closest point")?;
    assert_eq!(c.point, [0.5, 0.5, 1.0]);
    assert_eq!(c.distance, 2.0);
    let t = CUBE_TRIS[c.triangle as usize];
    assert!(t.iter().all(|&v| cube_points()[v as usize][2] == 1.0));
    Ok(())
}

#[test]
fn cube_with_a_missing_triangle_still_has_its_inside() -> R {
    let s = Surface::new(&cube_points(), &CUBE_TRIS[1..])?;
    assert_eq!(s.boundary_edges(), 3);
    let wn = WindingNumber::new(&s);
    // The missing triangle subtended 1/12 of the sphere from the centre.
    assert!((wn.at([0.5; 3]) - 11.0 / 12.0).abs() < 1e-14);
    let mut g = Lcg(3);
    for _ in 0..1000 {
        let p = g.point(0.3, 0.7);
        assert!(wn.is_inside(p), "{p:?}: {}", wn.at(p));
        assert!(wn.signed_distance(p) < 0.0);
    }
    Ok(())
}

#[test]
fn inward_cube_is_minus_one_inside_and_orient_outward_fixes_it() -> R {
    let flipped: Vec<[u32; 3]> = CUBE_TRIS.iter().map(|&[a, b, c]| [a, c, b]).collect();
    let mut s = Surface::new(&cube_points(), &flipped)?;
    assert!((s.signed_volume() + 1.0).abs() < 1e-15);
    let wn = WindingNumber::new(&s);
    let mut g = Lcg(4);
    for _ in 0..500 {
        let p = g.point(0.01, 0.99);
        assert!((wn.at(p) + 1.0).abs() < 1e-12);
        assert!(wn.is_inside(p));
        assert!((wn.signed_distance(p) - box_sdf(p)).abs() < 1e-12);
    }
    assert!(s.orient_outward());
    assert!(!s.orient_outward());
    assert!((WindingNumber::new(&s).at([0.3, 0.4, 0.5]) - 1.0).abs() < 1e-12);
    Ok(())
}

/// The smallest distance from the origin to a triangle's plane: the icosphere holds the ball
/// of that radius and lies in the unit ball.
fn inradius(s: &Surface) -> f64 {
    (0..s.triangles().len())
        .map(|t| {
            let [a, b, c] = s.triangle_points(t);
            let n = cross(sub(b, a), sub(c, a));
            dot(n, a).abs() / norm(n)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn icosphere_winding_number_and_distance() -> R {
    let s = icosphere(3)?;
    assert_eq!(s.triangles().len(), 1280);
    assert_eq!(s.points().len(), 642);
    assert_eq!(s.boundary_edges(), 0);
    assert!(s.signed_volume() > 0.0);
    let r_in = inradius(&s);
    let facet = 1.0 - r_in;
    assert!(facet > 0.0 && facet < 0.01, "{facet}");
    let wn = WindingNumber::new(&s);
    let mut g = Lcg(5);
    for _ in 0..3000 {
        let p = g.point(-1.6, 1.6);
        let r = norm(p);
        let w = wn.at(p);
        let exact = wn.at_exact(p);
        if r < r_in - 1e-9 {
            assert!((exact - 1.0).abs() < 1e-12, "{p:?}: {exact}");
            assert!((w - 1.0).abs() < 1e-2, "{p:?}: {w}");
            assert!(wn.is_inside(p));
        } else if r > 1.0 + 1e-9 {
            assert!(exact.abs() < 1e-12, "{p:?}: {exact}");
            assert!(w.abs() < 1e-2, "{p:?}: {w}");
            assert!(!wn.is_inside(p));
        }
        let d = wn.distance(p);
        assert!((d - (r - 1.0).abs()).abs() <= facet + 1e-12, "{p:?}: {d}");
        let sd = wn.signed_distance(p);
        if r < r_in - 1e-9 || r > 1.0 + 1e-9 {
            assert_eq!(sd < 0.0, r < 1.0);
        }
    }
    Ok(())
}

#[test]
fn fast_and_exact_winding_numbers_agree() -> R {
    let s = icosphere(4)?;
    let wn = WindingNumber::new(&s);
    let fine = WindingNumber::with_beta(&s, 3.0)?;
    let exact = WindingNumber::with_beta(&s, f64::INFINITY)?;
    let mut g = Lcg(6);
    let (mut worst, mut worst_fine, mut total) = (0f64, 0f64, 0.0);
    let mut both_paths = [0usize; 2];
    let n = 3000;
    for i in 0..n {
        // Half the points near the surface, half anywhere.
        let p = if i % 2 == 0 {
            let p = g.point(-1.0, 1.0);
            scale(p, (0.98 + 0.04 * g.next()) / norm(p).max(1e-9))
        } else {
            g.point(-3.0, 3.0)
        };
        let (sum, expanded) = wn.sum(p);
        let fast = sum / (4.0 * std::f64::consts::PI);
        let ex = wn.at_exact(p);
        assert_eq!(fast, wn.at(p));
        assert_eq!(exact.at(p), ex, "β = ∞ is the exact sum in the same order");
        worst = worst.max((fast - ex).abs());
        worst_fine = worst_fine.max((fine.at(p) - ex).abs());
        total += (fast - ex).abs();
        if expanded == 0 {
            assert_eq!(fast, ex, "no node expanded: the same sum");
        }
        both_paths[usize::from(expanded == 0)] += 1;
    }
    // β = 2: mean error below 1e-3, worst below 1e-2; β = 3: worst below 1e-3.
    assert!(
        total / f64::from(n) < 1e-3,
        "mean difference {}",
        total / f64::from(n)
    );
    assert!(worst < 1e-2, "worst difference {worst}");
    assert!(worst_fine < 1e-3, "worst difference at β = 3: {worst_fine}");
    assert!(both_paths[0] > 0);
    // Points near a single triangle of a small surface use the exact path only.
    let tiny = cube()?;
    let wt = WindingNumber::new(&tiny);
    for p in [[0.5, 0.5, 1.001], [0.001, 0.2, 0.3], [1.0001, 1.0, 0.5]] {
        let (sum, expanded) = wt.sum(p);
        assert_eq!(expanded, 0);
        assert_eq!(sum / (4.0 * std::f64::consts::PI), wt.at_exact(p));
    }
    Ok(())
}

#[test]
fn batch_queries_do_not_depend_on_the_thread_count() -> R {
    let s = icosphere(3)?;
    let wn = WindingNumber::new(&s);
    let mut g = Lcg(7);
    let qs: Vec<[f64; 3]> = (0..4000).map(|_| g.point(-1.5, 1.5)).collect();
    type Outputs = (Vec<f64>, Vec<f64>, Vec<[f64; 3]>);
    let run = |threads: usize| -> Result<Outputs, String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| e.to_string())?;
        pool.install(|| {
            let fill = fill_points(&s, &wn, 300, 99).map_err(|e| e.to_string())?;
            Ok((wn.at_many(&qs), wn.signed_distances(&qs), fill))
        })
    };
    let one = run(1)?;
    let three = run(3)?;
    assert_eq!(one, three);
    let single: Vec<f64> = qs.iter().map(|&q| wn.at(q)).collect();
    assert_eq!(one.0, single);
    assert_eq!(
        wn.inside_many(&qs),
        single.iter().map(|w| w.abs() >= 0.5).collect::<Vec<_>>()
    );
    Ok(())
}

#[test]
fn fill_points_are_inside_clear_of_the_surface_and_seeded() -> R {
    let s = icosphere(2)?;
    let wn = WindingNumber::new(&s);
    let a = fill_points(&s, &wn, 500, 1)?;
    assert_eq!(a.len(), 500);
    let clearance = fill_clearance(&s, DEFAULT_CLEARANCE);
    assert_eq!(clearance, DEFAULT_CLEARANCE * s.mean_edge_length());
    for &p in &a {
        assert!(wn.at_exact(p) >= 0.5);
        assert!(wn.distance(p) > clearance);
        assert!(norm(p) < 1.0 - clearance);
    }
    assert_eq!(a, fill_points(&s, &wn, 500, 1)?);
    let b = fill_points(&s, &wn, 500, 2)?;
    assert!(a.iter().zip(&b).all(|(x, y)| x != y));
    // A prefix: asking for fewer gives the first ones.
    assert_eq!(&a[..100], &fill_points(&s, &wn, 100, 1)?[..]);
    assert!(fill_points(&s, &wn, 0, 1)?.is_empty());
    // A clearance of zero still keeps points off the surface, and inside.
    let opts = FillOptions {
        clearance: 0.0,
        max_attempts: None,
    };
    for p in fill_points_with(&s, &wn, 200, 3, &opts)? {
        assert!(wn.is_inside(p) && wn.distance(p) > 0.0);
    }
    Ok(())
}

#[test]
fn fill_fails_cleanly_without_an_inside() -> R {
    // An open planar square, tilted so that its box is not flat: |w| < ½ off its plane.
    let sq = Surface::new(
        &[[0., 0., 0.], [1., 0., 0.5], [1., 1., 0.5], [0., 1., 0.]],
        &[[0, 1, 2], [0, 2, 3]],
    )?;
    let wn = WindingNumber::new(&sq);
    match fill_points(&sq, &wn, 1000, 1) {
        Err(SurfaceError::FillFailed {
            found: 0, attempts, ..
        }) => assert!(attempts <= 1 << 17, "{attempts}"),
        other => return Err(format!("{other:?}").into()),
    }
    // A flat square has no volume at all.
    let flat = Surface::new(
        &[[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]],
        &[[0, 1, 2], [0, 2, 3]],
    )?;
    let wf = WindingNumber::new(&flat);
    assert!(matches!(
        fill_points(&flat, &wf, 1, 1),
        Err(SurfaceError::FillFailed { attempts: 0, .. })
    ));
    // A clearance larger than the cube's half width leaves no room.
    let c = cube()?;
    let wc = WindingNumber::new(&c);
    // Its edges are longer than the cube is wide: |V|^⅓ = 1 caps the length.
    assert_eq!(fill_clearance(&c, 0.5), 0.5);
    let big = FillOptions {
        clearance: 0.6,
        max_attempts: Some(10_000),
    };
    assert!(matches!(
        fill_points_with(&c, &wc, 10, 1, &big),
        Err(SurfaceError::FillFailed { found: 0, .. })
    ));
    // Bad options and a mismatched winding number are typed errors.
    let nan = FillOptions {
        clearance: f64::NAN,
        max_attempts: None,
    };
    assert!(matches!(
        fill_points_with(&c, &wc, 10, 1, &nan),
        Err(SurfaceError::BadOption(_))
    ));
    assert!(matches!(
        fill_points(&c, &wn, 10, 1),
        Err(SurfaceError::Mismatch {
            built: 2,
            given: 12
        })
    ));
    Ok(())
}

#[test]
fn bad_inputs_are_typed_errors_or_skipped() -> R {
    assert!(matches!(
        Surface::new(&cube_points(), &[]),
        Err(SurfaceError::NoSurface(_))
    ));
    assert!(matches!(
        Surface::new(&cube_points(), &[[0, 1, 8]]),
        Err(SurfaceError::PointOutOfRange {
            triangle: 0,
            point: 8,
            ..
        })
    ));
    let mut nan = cube_points().to_vec();
    nan[5][1] = f64::NAN;
    assert!(matches!(
        Surface::new(&nan, &CUBE_TRIS),
        Err(SurfaceError::NonFinitePoint { point: 5 })
    ));
    // A NaN point that no triangle uses is dropped with the other unused points.
    nan.push([0.5; 3]);
    nan[5] = [1., 0., 1.];
    nan.push([f64::INFINITY, 0., 0.]);
    let s = Surface::new(&nan, &CUBE_TRIS)?;
    assert_eq!(s.points().len(), 8);
    // Degenerate and repeated triangles are skipped and counted.
    let mut tris = CUBE_TRIS.to_vec();
    tris.extend([[0, 0, 1], [0, 1, 2], [1, 2, 0], [0, 4, 0]]);
    let mut pts = cube_points().to_vec();
    pts.push([0.5, 0., 0.]);
    tris.push([0, 8, 1]); // collinear corners
    let s = Surface::new(&pts, &tris)?;
    assert_eq!(s.triangles().len(), 12 + 1); // (0, 1, 2) is kept once; (1, 2, 0) repeats it
    assert_eq!(
        s.skipped(),
        Skipped {
            degenerate: 3,
            repeated: 1,
            merged_points: 0
        }
    );
    assert_eq!(s.points().len(), 8);
    assert!(matches!(
        Surface::new(&pts, &[[0, 0, 1], [0, 8, 1]]),
        Err(SurfaceError::AllDegenerate { triangles: 2 })
    ));
    // Equal points (−0 = +0) merge, into the first.
    let dup = [
        [0., 0., 0.],
        [1., 0., 0.],
        [0., 1., 0.],
        [-0., 0., 0.],
        [0., 0., 1.],
    ];
    let s = Surface::new(&dup, &[[0, 2, 1], [3, 1, 4]])?;
    assert_eq!(s.points().len(), 4);
    assert_eq!(s.source_points(), &[0, 1, 2, 4]);
    assert_eq!(s.triangles(), &[[0, 2, 1], [0, 1, 3]]);
    assert_eq!(s.skipped().merged_points, 1);
    // Queries at non-finite points.
    let wn = WindingNumber::new(&cube()?);
    let bad = [f64::NAN, 0.5, 0.5];
    assert!(wn.at(bad).is_nan() && wn.at_exact(bad).is_nan());
    assert!(!wn.is_inside(bad));
    assert!(wn.closest(bad).is_none());
    assert!(wn.signed_distance([f64::INFINITY, 0., 0.]).is_nan());
    assert!(matches!(
        WindingNumber::with_beta(&cube()?, f64::NAN),
        Err(SurfaceError::BadOption(_))
    ));
    assert!(matches!(
        WindingNumber::with_beta(&cube()?, -1.0),
        Err(SurfaceError::BadOption(_))
    ));
    Ok(())
}

#[test]
fn a_sliver_triangle_gives_finite_distances() -> R {
    let pts = [
        [0., 0., 0.],
        [1., 0., 0.],
        [2., 1e-300, 0.],
        [0.5, 0.5, 0.5],
    ];
    let s = Surface::new(&pts, &[[0, 1, 2], [0, 1, 3]])?;
    assert_eq!(s.triangles().len(), 2);
    let wn = WindingNumber::new(&s);
    let mut g = Lcg(8);
    for _ in 0..200 {
        let q = g.point(-1.0, 3.0);
        assert!(wn.distance(q).is_finite() && wn.at(q).is_finite());
    }
    Ok(())
}

#[test]
fn carving_keeps_the_cells_inside() -> R {
    let s = cube()?;
    let wn = WindingNumber::new(&s);
    let mut pts = cube_points().to_vec();
    pts.push([2., 2., 2.]);
    let cells = [[0, 1, 3, 4], [6, 7, 5, 8], [0, 1, 2, 99], [1, 2, 3, 6]];
    assert_eq!(
        carve_mask(&wn, &pts, &cells),
        vec![true, false, false, true]
    );
    let mesh = TetMesh::new(pts.clone(), vec![[0, 1, 3, 4], [6, 7, 5, 8], [1, 2, 3, 6]])?;
    let carved = carve_tet_mesh(&wn, &mesh)?;
    assert_eq!(carved.num_cells(), 2);
    assert_eq!(carved.num_points(), 9);
    let d = carved
        .point_data()
        .get("distance")
        .ok_or("no distance field")?;
    assert_eq!(d.scalar_at(0), 0.0);
    assert!((d.scalar_at(8) - 3f64.sqrt()).abs() < 1e-6);
    Ok(())
}

#[test]
fn surfaces_from_the_reader_fixtures() -> R {
    // OBJ: a pentagon (3 triangles), a quad (2) and a triangle, which repeats the quad's
    // second triangle (7 6 1 is 1 7 6 rotated); the line and the point are ignored.
    let obj = read_surface("misc/polygons.obj")?;
    assert_eq!((obj.triangles().len(), obj.points().len()), (5, 7));
    assert_eq!(obj.skipped().repeated, 1);
    assert_eq!(&obj.triangles()[..3], &[[0, 1, 2], [0, 2, 4], [0, 4, 3]]);
    // OFF: a quad; the two degenerate triangles are skipped, the unused vertex dropped.
    let off = read_surface("misc/commented.off")?;
    assert_eq!(off.triangles(), &[[0, 1, 2], [0, 2, 3]]);
    assert_eq!(off.points().len(), 4);
    assert_eq!(off.skipped().degenerate, 2);
    // VTK legacy poly data: triangle, quad, pentagon, and a 5-point strip (3 triangles).
    for f in ["legacy/pd_42_ascii.vtk", "legacy/pd_51_binary.vtk"] {
        let pd = read_surface(f)?;
        assert_eq!(pd.triangles().len(), 1 + 2 + 3 + 3, "{f}");
        // Strip 11..15: (11, 12, 13), (12, 14, 13), (13, 14, 15), in surface numbering.
        let strip: Vec<[u32; 3]> = pd.triangles()[6..]
            .iter()
            .map(|t| t.map(|v| pd.source_points()[v as usize]))
            .collect();
        assert_eq!(strip, vec![[11, 12, 13], [12, 14, 13], [13, 14, 15]]);
    }
    // VTP: polygons (a triangle, a quad, a pentagon) and a strip of 5 points.
    let vtp = read_surface("vtu/poly_ascii.vtp")?;
    assert_eq!(vtp.triangles().len(), 1 + 2 + 3 + 3);
    // STL: the closed unit tetrahedron.
    let stl = read_surface("core/tet.stl")?;
    assert_eq!((stl.triangles().len(), stl.points().len()), (4, 4));
    assert!((stl.signed_volume() - 1.0 / 6.0).abs() < 1e-15);
    assert_eq!(stl.boundary_edges(), 0);
    // PLY: a closed tetrahedron and a quad.
    let ply = read_surface("misc/mesh_ascii.ply")?;
    assert_eq!(ply.triangles().len(), 6);
    // glTF: a quad as two triangles and a 4-point strip over the same four positions
    // (merged); the line strip is ignored.
    let glb = read_surface("misc/scene.glb")?;
    assert_eq!((glb.triangles().len(), glb.points().len()), (4, 4));
    assert_eq!(glb.skipped().merged_points, 4);
    Ok(())
}

#[test]
fn surfaces_of_volume_meshes_and_grids() -> R {
    // Two tetrahedra glued along a face: the 6 outer faces, oriented outward.
    let two = read_surface("core/two_tets.vtk")?;
    assert_eq!(two.triangles().len(), 6);
    assert_eq!(two.boundary_edges(), 0);
    assert!(two.signed_volume() > 0.0);
    let wn = WindingNumber::new(&two);
    let (mesh, _) = TetMesh::from_dataset(io::read(&fixture("core/two_tets.vtk"))?)?;
    for c in 0..mesh.num_cells() {
        let [a, b, cc, d] = mesh.cell_points(crate::CellId(c as u32));
        let centroid = scale(add(add(a, b), add(cc, d)), 0.25);
        assert!((wn.at(centroid) - 1.0).abs() < 1e-12);
    }
    assert_eq!(Surface::from_tet_mesh(&mesh)?.triangles(), two.triangles());
    // A 4×3×2 image: the boundary of its box (origin (1, 2, 3), size 1.5 × 0.5 × 2).
    let grid = read_surface("legacy/sp_ascii.vtk")?;
    assert!((grid.signed_volume() - 1.5).abs() < 1e-12);
    assert_eq!(grid.boundary_edges(), 0);
    let wg = WindingNumber::new(&grid);
    assert!((wg.at([1.75, 2.25, 4.0]) - 1.0).abs() < 1e-12);
    assert!((wg.signed_distance([1.75, 2.25, 4.0]) + 0.25).abs() < 1e-12);
    // Mixed cells with solids: only the solid part's boundary.
    let ug = read_surface("legacy/ug_42_ascii.vtk")?;
    assert!(ug.signed_volume() > 0.0);
    // A point set has no surface, and the message says what there is.
    match Surface::from_dataset(&io::read(&fixture("core/sphere12.xyz"))?) {
        Err(SurfaceError::NoSurface(m)) => assert!(m.contains("12 points"), "{m}"),
        other => return Err(format!("{other:?}").into()),
    }
    Ok(())
}

#[test]
fn own_fixtures_closed_and_holed_cubes() -> R {
    let c = read_surface("surface/cube_quads.off")?;
    assert_eq!((c.triangles().len(), c.boundary_edges()), (12, 0));
    assert!((c.signed_volume() - 1.0).abs() < 1e-15);
    let wn = WindingNumber::new(&c);
    let mut g = Lcg(9);
    for _ in 0..500 {
        let q = g.point(-1.0, 2.0);
        assert!((wn.signed_distance(q) - box_sdf(q)).abs() < 1e-12);
    }
    let h = read_surface("surface/cube_hole.obj")?;
    assert_eq!((h.triangles().len(), h.boundary_edges()), (10, 4));
    let wh = WindingNumber::new(&h);
    // The missing face subtends 1/6 of the sphere from the centre.
    assert!((wh.at([0.5; 3]) - 5.0 / 6.0).abs() < 1e-14);
    let fill = fill_points(&h, &wh, 50, 5)?;
    assert!(fill
        .iter()
        .all(|&p| (0..3).all(|a| p[a] > 0.0 && p[a] < 1.0)));
    Ok(())
}
