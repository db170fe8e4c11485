//! The exact ray caster against independent integrations: the constant-density ball (chord
//! 2√(R² − d²)), a globally linear density on any tetrahedralised box (identical
//! up to round-off for every mesh), and the convergence order of even sampling.
//!
//! The oracle clips each pixel's ray against every cell separately (no adjacency, no
//! boundary lists, no predicates) and adds up the optical depth of a single material, whose
//! image does not depend on the order of the cells: I = (C/τ)(1 − exp(−τ∫ρ)).

use tetvis_mesh::delaunay::{triangulate, Options};

use tetvis_mesh::random::samples;
use tetvis_mesh::{Field, Grid, GridGeometry, TetMesh};
use tetvis_render::mapping::Mapping;
use tetvis_render::optics::Integration;
use tetvis_render::{
    render, Camera, Interp, Projection, RayCastSettings, RenderMethod, RenderOptions, Sampling,
    Scene,
};

const GLOW: [f64; 3] = [0.8, 0.5, 0.2];
const ABSORB: f64 = 1.3;

fn with_field(mut mesh: TetMesh, rho: impl Fn([f64; 3]) -> f64) -> TetMesh {
    let v: Vec<f32> = mesh.points().iter().map(|&p| rho(p) as f32).collect();
    mesh.insert_point_field(Field::scalar("rho", v).expect("field"))
        .expect("length matches");
    mesh
}

fn delaunay_box(n: usize, seed: u64) -> TetMesh {
    let mut pts = samples::uniform(n, seed);
    for c in 0..8 {
        pts.push([
            f64::from(c & 1),
            f64::from((c >> 1) & 1),
            f64::from((c >> 2) & 1),
        ]);
    }
    triangulate(&pts, &Options::DEFAULT).expect("points").mesh
}

fn lattice_box(n: usize, size: f64) -> TetMesh {
    let s = size / n as f64;
    let g = Grid::new(
        [n + 1; 3],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [s; 3],
        },
    )
    .expect("grid");
    g.to_tet_mesh().expect("tets").0
}

/// The cells of a Delaunay mesh of `n` random points in the unit cube whose centroid
/// `keep` accepts.
fn carved(n: usize, seed: u64, keep: impl Fn([f64; 3]) -> bool) -> TetMesh {
    let mesh = delaunay_box(n, seed);
    let cells: Vec<[u32; 4]> = mesh
        .cells()
        .iter()
        .copied()
        .filter(|c| {
            let p = c.map(|v| mesh.points()[v as usize]);
            keep(std::array::from_fn(|k| {
                (p[0][k] + p[1][k] + p[2][k] + p[3][k]) / 4.0
            }))
        })
        .collect();
    TetMesh::new(mesh.points().to_vec(), cells).expect("subset of a valid mesh")
}

fn torus(p: [f64; 3]) -> bool {
    let r = ((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2)).sqrt();
    ((r - 0.3).powi(2) + (p[2] - 0.5).powi(2)).sqrt() < 0.17
}

fn box_with_hole(p: [f64; 3]) -> bool {
    ((p[0] - 0.5).powi(2) + (p[2] - 0.5).powi(2)).sqrt() > 0.25
}

/// A hollow shell: a ball with a concentric spherical cavity.
fn hollow_shell(p: [f64; 3]) -> bool {
    let r = ((p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2) + (p[2] - 0.5).powi(2)).sqrt();
    (0.22..0.48).contains(&r)
}

fn linear_rho(p: [f64; 3]) -> f64 {
    0.3 + p[0] + 2.0 * p[1] + 0.5 * p[2]
}

fn draw(
    mesh: &TetMesh,
    cam: &Camera,
    sampling: Sampling,
    min_t: f64,
) -> (Vec<[f32; 4]>, tetvis_render::RenderStats) {
    let scene = Scene::new(
        mesh,
        Mapping::constant("rho", GLOW, ABSORB).expect("mapping"),
    );
    let opts = RenderOptions {
        method: RenderMethod::RayCast(RayCastSettings {
            sampling,
            integration: Integration::Exact,
            interp: Interp::Linear,
        }),
        min_transmittance: min_t,
    };
    let (img, stats) = render(&scene, cam, &opts).expect("render");
    (img.pixels().to_vec(), stats)
}

/// The ray of pixel (i, j) moved by `shift` (a ray exactly in a face plane would count for
/// the cells on both sides; a generic 1e-9 moves it off, and the integral is continuous in
/// the ray, so this costs ~1e-9): start point and unit direction.
fn oracle_ray(cam: &Camera, i: u32, j: u32, shift: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let (p, q) = cam.ray(i, j);
    let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    (
        [p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]],
        d.map(|x| x / n),
    )
}

/// Every cell the ray (p, dir) meets for t ≥ 0, clipped against each cell's four planes
/// separately (no adjacency, no predicates): (cell, t0, t1).
fn clip_cells(mesh: &TetMesh, p: [f64; 3], dir: [f64; 3]) -> Vec<(usize, f64, f64)> {
    let mut out = Vec::new();
    for (ci, c) in mesh.cells().iter().enumerate() {
        let x = c.map(|v| mesh.points()[v as usize]);
        let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
        for f in tetvis_mesh::FACE_VERTICES {
            let [a, b, cc] = f.map(|k| x[k]);
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [cc[0] - a[0], cc[1] - a[1], cc[2] - a[2]];
            let nrm = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            // Outward normal: inside where nrm·(y − a) ≤ 0.
            let num = -(nrm[0] * (p[0] - a[0]) + nrm[1] * (p[1] - a[1]) + nrm[2] * (p[2] - a[2]));
            let den = nrm[0] * dir[0] + nrm[1] * dir[1] + nrm[2] * dir[2];
            if den == 0.0 {
                if num < 0.0 {
                    t1 = -1.0;
                }
            } else if den > 0.0 {
                t1 = t1.min(num / den);
            } else {
                t0 = t0.max(num / den);
            }
        }
        if t1 > t0 {
            out.push((ci, t0, t1));
        }
    }
    out
}

/// The point field `name` at p + t·dir, interpolated barycentrically in cell `ci`.
fn field_at(mesh: &TetMesh, ci: usize, name: &str, p: [f64; 3], dir: [f64; 3], t: f64) -> f64 {
    let c = mesh.cells()[ci];
    let x = c.map(|v| mesh.points()[v as usize]);
    let f = mesh.point_data().get(name).expect("field");
    let y: [f64; 3] = std::array::from_fn(|k| p[k] + t * dir[k]);
    let vol = tetvis_mesh::tet_volume(x);
    (0..4)
        .map(|k| {
            let mut xx = x;
            xx[k] = y;
            tetvis_mesh::tet_volume(xx) / vol * f.scalar_at(c[k] as usize)
        })
        .sum()
}

/// ∫ρ along the ray of pixel (i, j) for t ≥ 0, cell by cell.
fn oracle_depth(mesh: &TetMesh, cam: &Camera, i: u32, j: u32) -> f64 {
    oracle_depth_shifted(mesh, cam, i, j, [0.7e-9, 0.3e-9, 0.1e-9])
}

/// [`oracle_depth`] with the ray moved by `shift`.
fn oracle_depth_shifted(mesh: &TetMesh, cam: &Camera, i: u32, j: u32, shift: [f64; 3]) -> f64 {
    let (p, dir) = oracle_ray(cam, i, j, shift);
    clip_cells(mesh, p, dir)
        .into_iter()
        .map(|(c, t0, t1)| {
            (t1 - t0)
                * 0.5
                * (field_at(mesh, c, "rho", p, dir, t0) + field_at(mesh, c, "rho", p, dir, t1))
        })
        .sum()
}

fn oracle_pixel(depth: f64) -> [f64; 4] {
    let t = (-ABSORB * depth).exp();
    let e = GLOW.map(|g| g / ABSORB * (1.0 - t));
    [e[0], e[1], e[2], 1.0 - t]
}

fn max_err_vs_oracle(mesh: &TetMesh, cam: &Camera, img: &[[f32; 4]]) -> f64 {
    let mut worst = 0.0f64;
    for j in 0..cam.height() {
        for i in 0..cam.width() {
            let o = oracle_pixel(oracle_depth(mesh, cam, i, j));
            let px = img[(j * cam.width() + i) as usize];
            for k in 0..4 {
                worst = worst.max((f64::from(px[k]) - o[k]).abs());
            }
        }
    }
    worst
}

fn persp(eye: [f64; 3], at: [f64; 3], size: u32) -> Camera {
    Camera::new(
        eye,
        at,
        [0.0, 1.0, 0.0],
        Projection::Perspective { fov_deg: 40.0 },
        size,
        size,
    )
    .expect("camera")
}

#[test]
fn globally_linear_density_gives_one_image_for_every_tetrahedralization() {
    let cam = persp([1.9, 1.6, 2.7], [0.5, 0.5, 0.5], 24);
    let meshes = [
        with_field(lattice_box(3, 1.0), linear_rho),
        with_field(delaunay_box(300, 1), linear_rho),
        with_field(delaunay_box(700, 2), linear_rho),
    ];
    let imgs: Vec<_> = meshes
        .iter()
        .map(|m| draw(m, &cam, Sampling::Faces, 0.0))
        .collect();
    for (m, (img, stats)) in meshes.iter().zip(&imgs) {
        assert_eq!(stats.rays.degenerate_rays, 0);
        let e = max_err_vs_oracle(m, &cam, img);
        assert!(e < 1e-6, "against the cellwise oracle: {e}");
    }
    let mut worst = 0.0f64;
    for (a, b) in imgs[0]
        .0
        .iter()
        .zip(&imgs[1].0)
        .chain(imgs[0].0.iter().zip(&imgs[2].0))
    {
        for k in 0..4 {
            worst = worst.max((a[k] - b[k]).abs().into());
        }
    }
    assert!(worst < 1e-5, "tetrahedralizations differ by {worst}");
    // The box covers part of the image, and every ray that meets it enters once.
    let s = &imgs[0].1.rays;
    assert!(s.rays_hit > 100 && s.entries == s.rays_hit);
}

#[test]
fn constant_density_ball_follows_the_chord() {
    // Points in a ball of radius 0.5 at (0.5, 0.5, 0.5) and many on its sphere.
    let mut pts: Vec<[f64; 3]> = samples::uniform(4000, 5)
        .into_iter()
        .map(|p| p.map(|x| x - 0.5))
        .filter(|p| p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < 0.2)
        .collect();
    pts.extend(
        samples::fibonacci_sphere(1500)
            .into_iter()
            .map(|p| p.map(|x| 0.5 * x)),
    );
    let pts: Vec<[f64; 3]> = pts.into_iter().map(|p| p.map(|x| x + 0.5)).collect();
    let mesh = with_field(
        triangulate(&pts, &Options::DEFAULT).expect("points").mesh,
        |_| 1.0,
    );
    let cam = Camera::new(
        [0.5, 0.5, 3.0],
        [0.5, 0.5, 0.5],
        [0.0, 1.0, 0.0],
        Projection::Orthographic { height: 1.2 },
        24,
        24,
    )
    .expect("camera");
    let (img, _) = draw(&mesh, &cam, Sampling::Faces, 0.0);
    let e = max_err_vs_oracle(&mesh, &cam, &img);
    assert!(e < 1e-6, "{e}");
    // Against the sphere itself: the polytope's chord is shorter by at most the sagitta
    // of its facets, about (mean edge)²/(8R) ≈ 0.004 at each end.
    for j in 0..24 {
        for i in 0..24 {
            let (p, _) = cam.ray(i, j);
            let d2 = (p[0] - 0.5).powi(2) + (p[1] - 0.5).powi(2);
            if d2 > 0.45 * 0.45 {
                continue;
            }
            let chord = 2.0 * (0.25 - d2).sqrt();
            let o = oracle_pixel(chord);
            let px = img[(j * 24 + i) as usize];
            assert!(
                (f64::from(px[3]) - o[3]).abs() < 0.02,
                "{i},{j}: {} vs {}",
                px[3],
                o[3]
            );
        }
    }
}

#[test]
fn rays_re_enter_the_torus_the_box_with_a_hole_and_the_hollow_shell() {
    for (name, keep) in [
        ("torus", torus as fn([f64; 3]) -> bool),
        ("box with hole", box_with_hole),
        ("hollow shell", hollow_shell),
    ] {
        let mesh = with_field(carved(3000, 11, keep), |p| 0.2 + p[0] + p[1] * p[2]);
        for cam in [
            persp([0.5, 2.6, 0.7], [0.5, 0.5, 0.5], 20),
            Camera::new(
                [0.5, 0.55, 3.0],
                [0.5, 0.45, 0.0],
                [0.0, 1.0, 0.0],
                Projection::Orthographic { height: 1.4 },
                20,
                20,
            )
            .expect("camera"),
        ] {
            let (img, stats) = draw(&mesh, &cam, Sampling::Faces, 0.0);
            assert_eq!(stats.rays.degenerate_rays, 0, "{name}");
            assert!(
                stats.rays.entries > stats.rays.rays_hit,
                "{name}: some rays must leave and come back"
            );
            let e = max_err_vs_oracle(&mesh, &cam, &img);
            assert!(e < 1e-6, "{name}: {e}");
        }
    }
}

#[test]
fn rays_along_edges_and_through_vertices_never_leak_or_loop() {
    // A lattice of spacing 1 on [0,4]³; pixel centres on integer coordinates.
    let mesh = with_field(lattice_box(4, 4.0), |p| 1.0 + 0.25 * p[0] + 0.125 * p[1]);
    let axis = Camera::new(
        [2.0, 2.0, 10.0],
        [2.0, 2.0, 0.0],
        [0.0, 1.0, 0.0],
        Projection::Orthographic { height: 9.0 },
        9,
        9,
    )
    .expect("camera");
    // Rays along lattice lines, and along the main diagonal through lattice vertices.
    let diag = Camera::new(
        [8.0, 8.0, 8.0],
        [2.0, 2.0, 2.0],
        [0.0, 1.0, 0.0],
        Projection::Perspective { fov_deg: 50.0 },
        15,
        15,
    )
    .expect("camera");
    for cam in [axis, diag] {
        let (img, stats) = draw(&mesh, &cam, Sampling::Faces, 0.0);
        assert_eq!(stats.rays.degenerate_rays, 0);
        assert!(
            stats.rays.exact_fallbacks > 0,
            "the test must reach the ties"
        );
        // A ray along the box's boundary belongs to the inside or the outside, as the
        // perturbation decides: it must equal the oracle for a ray moved off one way or
        // the other. Every other ray equals both.
        for j in 0..cam.height() {
            for i in 0..cam.width() {
                let px = img[(j * cam.width() + i) as usize];
                let ok = [1.0, -1.0].iter().any(|s| {
                    let o = oracle_pixel(oracle_depth_shifted(
                        &mesh,
                        &cam,
                        i,
                        j,
                        [0.7e-9 * s, 0.3e-9 * s, 0.1e-9 * s],
                    ));
                    (0..4).all(|k| (f64::from(px[k]) - o[k]).abs() < 1e-6)
                });
                assert!(ok, "pixel {i},{j}: {px:?}");
            }
        }
    }
    // Every ray of the axis camera strictly inside the box's footprint hits it; the
    // central one runs along the edge line x = y = 2 through five vertices.
    let (img, _) = draw(&mesh, &axis, Sampling::Faces, 0.0);
    for j in 0..9 {
        for i in 0..9 {
            let (p, _) = axis.ray(i, j);
            let interior = (0.5..3.5).contains(&p[0]) && (0.5..3.5).contains(&p[1]);
            let outside = !((0.0..=4.0).contains(&p[0]) && (0.0..=4.0).contains(&p[1]));
            let hit = img[(j * 9 + i) as usize][3] > 0.0;
            assert!(!interior || hit, "interior ray {i},{j} missed");
            assert!(!outside || !hit, "ray {i},{j} outside hit");
        }
    }
    let (x, y) = (4, 4);
    let depth = 4.0 * (1.0 + 0.25 * 2.0 + 0.125 * 2.0);
    let o = oracle_pixel(depth);
    let px = img[(y * 9 + x) as usize];
    assert!((f64::from(px[3]) - o[3]).abs() < 1e-6);
}

#[test]
fn an_eye_inside_the_mesh_sees_what_lies_in_front() {
    let mesh = with_field(delaunay_box(500, 3), linear_rho);
    let cam = persp([0.45, 0.55, 0.5], [0.9, 0.5, 0.2], 16);
    let (img, stats) = draw(&mesh, &cam, Sampling::Faces, 0.0);
    assert_eq!(stats.rays.degenerate_rays, 0);
    assert_eq!(stats.rays.rays_hit, 256);
    assert!(max_err_vs_oracle(&mesh, &cam, &img) < 1e-6);
}

#[test]
fn even_sampling_converges_at_first_order_or_better() {
    let mesh = with_field(carved(1500, 4, box_with_hole), linear_rho);
    let cam = persp([1.7, 1.9, 2.4], [0.5, 0.5, 0.5], 12);
    let (exact, _) = draw(&mesh, &cam, Sampling::Faces, 0.0);
    let mut errs = Vec::new();
    for k in 0..5 {
        let step = 0.1 / f64::from(1 << k);
        let (img, _) = draw(&mesh, &cam, Sampling::Even { step }, 0.0);
        let mut sum = 0.0;
        for (a, b) in img.iter().zip(&exact) {
            sum += f64::from((a[3] - b[3]).abs());
        }
        errs.push(sum / img.len() as f64);
    }
    assert_first_order(&errs);
}

/// Errors of five halvings of the step fall at first order or better (mean observed order
/// above 0.9, and by more than 8 over the four halvings).
pub(crate) fn assert_first_order(errs: &[f64]) {
    let orders: Vec<f64> = errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    let mean = orders.iter().sum::<f64>() / orders.len() as f64;
    assert!(errs[errs.len() - 1] < errs[0] / 8.0, "{errs:?}");
    assert!(
        mean > 0.9,
        "observed order {mean} ({orders:?}, errors {errs:?})"
    );
}

#[test]
fn images_are_the_same_bits_at_any_thread_count() {
    let mesh = with_field(carved(2000, 8, torus), |p| 0.2 + p[0] * p[1]);
    let cam = persp([0.5, 2.6, 0.7], [0.5, 0.5, 0.5], 33);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("pool")
        .install(|| draw(&mesh, &cam, Sampling::Faces, 1e-4).0);
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .expect("pool")
        .install(|| draw(&mesh, &cam, Sampling::Faces, 1e-4).0);
    let bits = |v: &[[f32; 4]]| {
        v.iter()
            .flat_map(|p| p.map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&one), bits(&three));
}

#[test]
fn early_termination_stays_within_its_bound() {
    let mesh = with_field(delaunay_box(600, 9), |p| 3.0 + 4.0 * p[2]);
    let cam = persp([0.5, 0.5, 3.0], [0.5, 0.5, 0.5], 12);
    let (full, _) = draw(&mesh, &cam, Sampling::Faces, 0.0);
    let eps = 0.05;
    let (cut, stats) = draw(&mesh, &cam, Sampling::Faces, eps);
    assert!(stats.rays.terminated_early > 0);
    let lmax = GLOW.iter().fold(0.0f64, |m, g| m.max(g / ABSORB));
    for (a, b) in full.iter().zip(&cut) {
        for k in 0..3 {
            assert!(f64::from((a[k] - b[k]).abs()) <= eps * lmax + 1e-6);
        }
    }
}

#[test]
fn cells_without_density_are_walked_through_but_not_integrated() {
    // Density zero in the lower half: those cells add nothing, and the image equals the
    // oracle's.
    let mesh = with_field(delaunay_box(600, 12), |p| (p[1] - 0.5).max(0.0) * 2.0);
    let cam = persp([0.5, 0.2, 3.0], [0.5, 0.5, 0.5], 16);
    let (img, stats) = draw(&mesh, &cam, Sampling::Faces, 0.0);
    assert!(stats.rays.segments < stats.rays.steps);
    assert!(max_err_vs_oracle(&mesh, &cam, &img) < 1e-6);
}

/// The cells a ray meets (t ≥ 0), clipped one by one, sorted by depth: (t0, t1, values at
/// both ends of the named point fields).
fn oracle_segments(
    mesh: &TetMesh,
    cam: &Camera,
    i: u32,
    j: u32,
    fields: &[&str],
) -> Vec<(f64, f64, Vec<[f64; 2]>)> {
    let (p, dir) = oracle_ray(cam, i, j, [0.7e-9, 0.3e-9, 0.1e-9]);
    let mut out: Vec<(f64, f64, Vec<[f64; 2]>)> = clip_cells(mesh, p, dir)
        .into_iter()
        .map(|(c, t0, t1)| {
            let v = fields
                .iter()
                .map(|n| {
                    [
                        field_at(mesh, c, n, p, dir, t0),
                        field_at(mesh, c, n, p, dir, t1),
                    ]
                })
                .collect();
            (t0, t1, v)
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

#[test]
fn transfer_functions_with_a_colour_field_match_a_cellwise_front_to_back_oracle() {
    use tetvis_render::optics::{Segment, SegmentIntegrator};
    use tetvis_render::tf::{Material, Pwl};
    let mut mesh = with_field(carved(1200, 21, torus), |p| p[0] + 0.5 * p[2]);
    let col: Vec<f32> = mesh
        .points()
        .iter()
        .map(|p| (p[1] * 2.0 - 0.3) as f32)
        .collect();
    mesh.insert_point_field(Field::scalar("t", col).expect("field"))
        .expect("length");
    let color = Pwl::new(
        vec![0.0, 0.4, 0.7, 1.5],
        vec![
            [0.1, 0.2, 0.9],
            [0.9, 0.9, 0.2],
            [1.0, 0.3, 0.1],
            [0.2, 1.0, 0.4],
        ],
    )
    .expect("tf");
    let opacity = Pwl::new(vec![0.2, 0.5, 0.8, 1.1], vec![[0.0], [1.0], [0.3], [0.9]]).expect("tf");
    let material = Material::Transfer {
        color,
        opacity,
        absorb: 6.0,
    };
    let mut mapping = Mapping::constant("rho", [1.0; 3], 1.0).expect("mapping");
    mapping.material = material.clone();
    mapping.color_field = Some("t".into());
    mapping.rescale = tetvis_render::mapping::Rescale::Fixed;
    let scene = Scene::new(&mesh, mapping);
    let cam = persp([0.5, 2.2, 1.6], [0.5, 0.5, 0.5], 14);
    for integration in [Integration::Exact, Integration::PsiTable] {
        let opts = RenderOptions {
            method: RenderMethod::RayCast(RayCastSettings {
                sampling: Sampling::Faces,
                integration,
                interp: Interp::Linear,
            }),
            min_transmittance: 0.0,
        };
        let (img, stats) = render(&scene, &cam, &opts).expect("render");
        assert_eq!(stats.rays.degenerate_rays, 0);
        let integ = SegmentIntegrator::new(&material, integration, false, [0.0, 1.0], 2.0)
            .expect("integrator");
        let mut worst = 0.0f64;
        for j in 0..14 {
            for i in 0..14 {
                let mut acc = Segment::EMPTY;
                for (t0, t1, v) in oracle_segments(&mesh, &cam, i, j, &["rho", "t"]) {
                    acc = acc.then(integ.segment(v[0], v[1], t1 - t0));
                }
                let px = img.pixels()[(j * 14 + i) as usize];
                for (p, e) in px.iter().zip(acc.emitted) {
                    worst = worst.max((f64::from(*p) - e).abs());
                }
                worst = worst.max((f64::from(px[3]) - (1.0 - acc.transmittance)).abs());
            }
        }
        assert!(worst < 2e-6, "{integration}: {worst}");
    }
}

#[test]
fn cell_densities_integrate_as_constants_per_cell() {
    // A cell field: ρ constant in each cell, so ∫ρ = Σ length·ρ_cell.
    let mut mesh = carved(900, 31, box_with_hole);
    let rho: Vec<f32> = (0..mesh.num_cells())
        .map(|c| 0.2 + (c % 7) as f32 * 0.3)
        .collect();
    mesh.insert_cell_field(Field::scalar("rho", rho.clone()).expect("field"))
        .expect("length");
    let cam = persp([0.5, 0.4, 2.8], [0.5, 0.5, 0.5], 12);
    let (img, stats) = draw(&mesh, &cam, Sampling::Faces, 0.0);
    assert_eq!(stats.rays.degenerate_rays, 0);
    let mut worst = 0.0f64;
    for j in 0..12 {
        for i in 0..12 {
            let (p, dir) = oracle_ray(&cam, i, j, [0.7e-9, 0.3e-9, 0.1e-9]);
            let depth: f64 = clip_cells(&mesh, p, dir)
                .into_iter()
                .map(|(c, t0, t1)| (t1 - t0) * f64::from(rho[c]))
                .sum();
            let o = oracle_pixel(depth);
            let px = img[(j * 12 + i) as usize];
            for k in 0..4 {
                worst = worst.max((f64::from(px[k]) - o[k]).abs());
            }
        }
    }
    assert!(worst < 1e-6, "{worst}");
}
