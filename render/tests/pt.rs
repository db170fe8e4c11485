//! Projected tetrahedra against the exact ray caster: under orthographic projection with a
//! linear density, ρ_f, ρ_b and the thickness are linear over each PT triangle, so
//! interpolating ρ̄ and the thickness separately and forming exp(−τρ̄l) per pixel is exact
//! (on a globally linear density and on single tetrahedra, degenerate classes included).
//!
//! Both renderers compute in f64 and round each pixel once to f32, so "equal up to
//! round-off" is measured as a difference of at most an ulp or two of f32 (≈ 1.2e-7 for
//! values below 1).

use tetvis_mesh::delaunay::{triangulate, Options};

use tetvis_mesh::random::samples;
use tetvis_mesh::{Field, Grid, GridGeometry, TetMesh};
use tetvis_render::mapping::{Mapping, Rescale};
use tetvis_render::optics::Integration;
use tetvis_render::tf::{Material, Pwl};
use tetvis_render::{
    render, Camera, CellSort, Projection, PtExp, PtSettings, RenderMethod, RenderOptions,
    RenderStats, Scene,
};

const GLOW: [f64; 3] = [0.8, 0.5, 0.2];
const ABSORB: f64 = 1.3;

/// Adds point fields `rho` (the density) and `t` (a colour scalar) from functions.
fn fields(mut mesh: TetMesh, rho: impl Fn([f64; 3]) -> f64) -> TetMesh {
    let make = |f: &dyn Fn([f64; 3]) -> f64| -> Vec<f32> {
        mesh.points().iter().map(|&p| f(p) as f32).collect()
    };
    let (r, t) = (make(&rho), make(&|p| 0.8 * p[1] - 0.3 * p[0] + 0.4));
    mesh.insert_point_field(Field::scalar("rho", r).expect("field"))
        .expect("length");
    mesh.insert_point_field(Field::scalar("t", t).expect("field"))
        .expect("length");
    mesh
}

fn linear(p: [f64; 3]) -> f64 {
    0.3 + p[0] + 2.0 * p[1] + 0.5 * p[2]
}

fn unit_cube_delaunay(n: usize, seed: u64) -> TetMesh {
    let mut pts = samples::uniform(n, seed);
    pts.extend((0..8).map(|c| [c & 1, (c >> 1) & 1, (c >> 2) & 1].map(f64::from)));
    triangulate(&pts, &Options::DEFAULT).expect("points").mesh
}

fn grid(n: [usize; 3], spacing: [f64; 3]) -> TetMesh {
    let g = Grid::new(
        n.map(|k| k + 1),
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing,
        },
    )
    .expect("grid");
    g.to_tet_mesh().expect("tets").0
}

/// The cells of `mesh` whose centroid `keep` accepts (a non-convex mesh from a convex one).
fn keep_cells(mesh: &TetMesh, keep: impl Fn([f64; 3]) -> bool) -> TetMesh {
    let pts = mesh.points();
    let cells = mesh
        .cells()
        .iter()
        .copied()
        .filter(|c| {
            keep(std::array::from_fn(|k| {
                c.iter().map(|&v| pts[v as usize][k]).sum::<f64>() / 4.0
            }))
        })
        .collect();
    TetMesh::new(pts.to_vec(), cells).expect("a subset of a valid mesh")
}

fn constant() -> Mapping {
    Mapping::constant("rho", GLOW, ABSORB).expect("mapping")
}

/// Opacity from a kinked TF of ρ, colour from a kinked TF of `t`.
fn transfer() -> Mapping {
    let mut m = constant();
    m.material = Material::Transfer {
        color: Pwl::new(
            vec![0.0, 0.35, 0.7, 1.2],
            vec![
                [0.1, 0.2, 0.9],
                [0.9, 0.9, 0.2],
                [1.0, 0.3, 0.1],
                [0.2, 1.0, 0.4],
            ],
        )
        .expect("tf"),
        opacity: Pwl::new(vec![0.0, 1.2, 2.0, 3.5], vec![[0.05], [1.0], [0.3], [0.9]]).expect("tf"),
        absorb: 3.0,
    };
    m.color_field = Some("t".into());
    m.rescale = Rescale::Fixed;
    m
}

fn camera(eye: [f64; 3], at: [f64; 3], projection: Projection, size: u32) -> Camera {
    Camera::new(eye, at, [0.0, 1.0, 0.0], projection, size, size).expect("camera")
}

fn ortho(eye: [f64; 3], at: [f64; 3], height: f64, size: u32) -> Camera {
    camera(eye, at, Projection::Orthographic { height }, size)
}

fn persp(eye: [f64; 3], at: [f64; 3], size: u32) -> Camera {
    camera(eye, at, Projection::Perspective { fov_deg: 40.0 }, size)
}

fn draw(
    mesh: &TetMesh,
    mapping: &Mapping,
    cam: &Camera,
    method: RenderMethod,
) -> (Vec<[f32; 4]>, RenderStats) {
    let scene = Scene::new(mesh, mapping.clone());
    let opts = RenderOptions {
        method,
        min_transmittance: 0.0,
    };
    let (img, stats) = render(&scene, cam, &opts).expect("render");
    (img.pixels().to_vec(), stats)
}

fn pt(exp: PtExp) -> RenderMethod {
    RenderMethod::ProjectedTetrahedra(PtSettings {
        exp,
        integration: Integration::Exact,
        sort: CellSort::Mpvo,
    })
}

/// (max abs, RMSE, max abs of the reference) over all channels.
fn diff(a: &[[f32; 4]], b: &[[f32; 4]]) -> (f64, f64, f64) {
    let (mut worst, mut sum, mut top) = (0.0f64, 0.0, 0.0f64);
    for (p, q) in a.iter().zip(b) {
        for k in 0..4 {
            let d = f64::from(p[k]) - f64::from(q[k]);
            worst = worst.max(d.abs());
            sum += d * d;
            top = top.max(f64::from(q[k]).abs());
        }
    }
    (worst, (sum / (4 * a.len()) as f64).sqrt(), top)
}

/// PT (exact) against the ray caster: (max, RMSE, reference max).
fn against_raycast(mesh: &TetMesh, mapping: &Mapping, cam: &Camera) -> (f64, f64, f64) {
    let (a, stats) = draw(mesh, mapping, cam, pt(PtExp::Exact));
    let (b, _) = draw(mesh, mapping, cam, RenderMethod::RAYCAST_EXACT);
    let sort = stats.sort.expect("pt sorts");
    assert!(sort.exact, "{:?}", sort.caveats);
    assert!(
        b.iter().filter(|p| p[3] > 0.0).count() > 20,
        "the mesh is in view"
    );
    diff(&a, &b)
}

#[test]
fn single_tets_of_every_class_match_the_ray_caster() {
    // A base triangle and a fourth vertex placed, on a 1/16 grid (pixel size 1/8, so every
    // screen position is exact), inside it, across an edge, on an edge and on a vertex.
    // Edge (0, 1) carries the edge-on faces; no pixel centre lies on its line (on such a
    // line the image is discontinuous, and the fill rule and the ray caster's tie-breaking
    // may give the centre to different sides).
    let base = [
        [-1.25, -1.0, 0.0],
        [1.5, -0.6875, 0.5],
        [0.125, 1.375, -0.25],
    ];
    let places: [(&str, [f64; 2]); 5] = [
        ("inside (class 1)", [0.0625, -0.125]),
        ("across an edge (class 2)", [1.25, 0.875]),
        ("on an edge (face edge-on)", [0.125, -0.84375]),
        ("on a vertex's screen point", [1.5, -0.6875]),
        ("beyond a vertex, collinear with an edge", [2.875, -0.53125]),
    ];
    let cam = ortho([0.0, 0.0, 10.0], [0.0, 0.0, 0.0], 6.0, 48);
    for (name, xy) in places {
        for z in [1.0, -1.125] {
            let mut pts = base.to_vec();
            pts.push([xy[0], xy[1], z]);
            let mesh = fields(TetMesh::new(pts, vec![[0, 1, 2, 3]]).expect("tet"), |p| {
                0.4 + 0.3 * p[0] - 0.2 * p[1] + 0.6 * p[2] + 0.5
            });
            for mapping in [constant(), transfer()] {
                let (worst, rmse, _) = against_raycast(&mesh, &mapping, &cam);
                eprintln!("{name}, z = {z}: max {worst:.1e}, RMSE {rmse:.1e}");
                assert!(worst <= 2.4e-7, "{name}, z = {z}: {worst}");
            }
        }
    }
}

fn torus(p: [f64; 3]) -> bool {
    let r = ((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2)).sqrt();
    ((r - 0.3).powi(2) + (p[2] - 0.5).powi(2)).sqrt() < 0.17
}

fn holed(p: [f64; 3]) -> bool {
    ((p[0] - 0.5).powi(2) + (p[2] - 0.5).powi(2)).sqrt() > 0.25
}

#[test]
fn linear_fields_on_convex_and_non_convex_meshes_match_the_ray_caster() {
    let meshes = [
        ("lattice box", grid([3, 3, 3], [1.0 / 3.0; 3])),
        ("delaunay box", unit_cube_delaunay(400, 1)),
        (
            "box with a hole",
            keep_cells(&unit_cube_delaunay(1500, 2), holed),
        ),
        ("torus", keep_cells(&unit_cube_delaunay(1500, 3), torus)),
    ];
    let cams = [
        ortho([1.9, 1.6, 2.7], [0.5, 0.5, 0.5], 1.9, 40),
        ortho([0.5, 2.6, 0.7], [0.5, 0.5, 0.5], 1.7, 40),
        persp([1.9, 1.6, 2.7], [0.5, 0.5, 0.5], 40),
        persp([0.5, 2.6, 0.7], [0.5, 0.5, 0.5], 40),
    ];
    for (name, mesh) in meshes {
        let mesh = fields(mesh, linear);
        for (c, cam) in cams.iter().enumerate() {
            for (m, mapping) in [("constant", constant()), ("tf + colour", transfer())] {
                let (worst, rmse, top) = against_raycast(&mesh, &mapping, cam);
                let view = if cam.is_perspective() {
                    "persp"
                } else {
                    "ortho"
                };
                eprintln!("{name}, camera {c} ({view}), {m}: max {worst:.1e}, RMSE {rmse:.1e}, max value {top:.2}");
                assert!(rmse <= 1e-4 * top, "{name} {c} {m}: RMSE {rmse}");
                // Round-off: an ulp or two of f32 per pixel (the module's stated bound).
                assert!(worst <= 5e-7, "{name} {c} {m}: {worst}");
            }
        }
    }
}

#[test]
fn a_uniform_slab_of_many_tets_has_no_cracks_and_no_double_coverage() {
    // A 12 × 12 × 2 lattice slab: seen along its normal, every vertical face is edge-on
    // and the vertices of the two layers project onto one another.
    let th = 0.25;
    let slab = fields(
        grid([12, 12, 2], [1.0 / 12.0, 1.0 / 12.0, th / 2.0]),
        |_| 1.5,
    );
    for dir in [[0.0f64, 0.0, 1.0], [0.3, -0.2, 1.0]] {
        let n = (dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]).sqrt();
        let eye = [0.5 + 3.0 * dir[0], 0.5 + 3.0 * dir[1], 3.0 * dir[2]];
        let cam = ortho(eye, [0.5, 0.5, 0.0], 1.4, 48);
        let (img, _) = draw(&slab, &constant(), &cam, pt(PtExp::Exact));
        let expect = 1.0 - (-ABSORB * 1.5 * th * n / dir[2]).exp();
        let mut seen = 0;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for j in 0..48 {
            for i in 0..48 {
                // Where the ray crosses the top and bottom planes, both well inside.
                let (p, q) = cam.ray(i, j);
                let d: [f64; 3] = std::array::from_fn(|k| q[k] - p[k]);
                let inside = [0.0, th].iter().all(|&z| {
                    let t = (z - p[2]) / d[2];
                    (0..2).all(|k| (0.02..0.98).contains(&(p[k] + t * d[k])))
                });
                if inside {
                    let a = f64::from(img[(j * 48 + i) as usize][3]);
                    lo = lo.min(a);
                    hi = hi.max(a);
                    seen += 1;
                }
            }
        }
        eprintln!(
            "slab along {dir:?}: {seen} interior pixels, α in [{lo}, {hi}], expected {expect}"
        );
        assert!(seen > 500);
        assert!(hi - lo <= 1.2e-7, "{lo} .. {hi}");
        assert!((hi - expect).abs() <= 1.2e-7 && (lo - expect).abs() <= 1.2e-7);
    }
}

#[test]
fn table_and_linear_exponentials_err_as_documented() {
    let mesh = fields(unit_cube_delaunay(500, 7), linear);
    let cam = ortho([1.9, 1.6, 2.7], [0.5, 0.5, 0.5], 1.9, 40);
    for (m, mapping) in [("constant", constant()), ("tf + colour", transfer())] {
        let (exact, _) = draw(&mesh, &mapping, &cam, pt(PtExp::Exact));
        let mut last = f64::INFINITY;
        for n in [16u32, 64, 256, 1024, 4096] {
            let (img, _) = draw(&mesh, &mapping, &cam, pt(PtExp::Table { entries: n }));
            let (worst, rmse, top) = diff(&img, &exact);
            eprintln!("table:{n}, {m}: max {worst:.1e}, RMSE {rmse:.1e} (max value {top:.2})");
            let h = 16.0 / f64::from(n - 1);
            if m == "constant" {
                // Exact but for the table: each cell's T within h²/8, of one sign (the
                // chord of a convex function), so it adds up over the ~10 cells of a ray;
                // second order in h.
                assert!(worst <= 16.0 * h * h / 8.0 + 3e-7, "table:{n}: {worst}");
                if n >= 256 {
                    assert!(worst < last / 6.0, "table:{n}: {worst} after {last}");
                }
            } else {
                // Mean luminance and end-point κ: the table's error plus the model's.
                assert!(worst < 0.25, "table:{n}, {m}: {worst}");
                if n >= 1024 {
                    // The model's floor (1.5e-2 max, 6.3e-4 RMSE measured).
                    assert!(
                        worst < 0.03 && rmse < 2e-3,
                        "table:{n}, {m}: {worst} {rmse}"
                    );
                }
            }
            last = worst;
        }
        let (img, _) = draw(&mesh, &mapping, &cam, pt(PtExp::Linear));
        let (worst, rmse, top) = diff(&img, &exact);
        eprintln!("linear, {m}: max {worst:.1e}, RMSE {rmse:.1e} (max value {top:.2})");
        assert!(worst > 1e-4, "linear must show its artifacts: {worst}");
        assert!(
            worst < 0.15 * top && rmse < 0.03 * top,
            "{m}: {worst} {rmse}"
        );
    }
}

#[test]
fn images_are_the_same_bits_at_any_thread_count() {
    let mesh = fields(keep_cells(&unit_cube_delaunay(2000, 8), torus), |p| {
        0.2 + p[0] * p[1]
    });
    let cam = persp([0.5, 2.6, 0.7], [0.5, 0.5, 0.5], 37);
    for exp in [PtExp::Exact, PtExp::Table { entries: 512 }, PtExp::Linear] {
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| draw(&mesh, &transfer(), &cam, pt(exp)).0)
        };
        let bits = |v: Vec<[f32; 4]>| {
            v.into_iter()
                .flat_map(|p| p.map(f32::to_bits))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(run(1)), bits(run(3)), "{exp}");
    }
}

/// Renders `mesh` at 512² with each method (after one warm-up frame) and prints the times.
fn time_frames(mesh: &TetMesh, methods: &[RenderMethod]) {
    let cam = Camera::auto(&mesh.bounds().expect("points"), true, 512, 512).expect("camera");
    for (name, mapping) in [("constant", constant()), ("tf + colour", transfer())] {
        for method in methods {
            let _ = draw(mesh, &mapping, &cam, method.clone());
            let (_, stats) = draw(mesh, &mapping, &cam, method.clone());
            let s = stats.sort.expect("sorted");
            eprintln!(
                "{} cells, {name}, {}: frame {:.3} s (sort {:.3} s, draw {:.3} s), {} fragments, {:.1} M fragments/s of drawing",
                stats.cells,
                stats.settings,
                stats.seconds,
                s.seconds,
                s.draw_seconds,
                s.fragments,
                s.fragments as f64 / s.draw_seconds / 1e6
            );
        }
    }
}

/// `cargo test --release -p tetvis-render --test pt -- --ignored --nocapture`
#[test]
#[ignore = "timing, release only"]
fn timing_100k_cells_at_512() {
    let mesh = fields(unit_cube_delaunay(16_000, 5), linear);
    time_frames(
        &mesh,
        &[
            pt(PtExp::Exact),
            RenderMethod::ProjectedTetrahedra(PtSettings {
                exp: PtExp::Exact,
                integration: Integration::PsiTable,
                sort: CellSort::Mpvo,
            }),
            pt(PtExp::Table { entries: 1024 }),
            pt(PtExp::Linear),
        ],
    );
}

/// As [`timing_100k_cells_at_512`], with 1M cells and the frame's default integration.
#[test]
#[ignore = "timing, release only"]
fn timing_1m_cells_at_512() {
    let mesh = fields(unit_cube_delaunay(160_000, 6), linear);
    time_frames(
        &mesh,
        &[RenderMethod::ProjectedTetrahedra(PtSettings {
            exp: PtExp::Exact,
            integration: Integration::PsiTable,
            sort: CellSort::Mpvo,
        })],
    );
}
