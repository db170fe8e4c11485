//! Scan conversion (`Method::ScanConvert`) against the exact ray caster and closed forms
//! (Max, Hanrahan, Crawfis, *Area and volume coherence for efficient visualization of 3D
//! scalar functions*, Computer Graphics 24(5), 1990): a globally linear density, and the
//! contour x + y + z = c coloured by g = x − y, exactly linear on it.

use tetvis_mesh::delaunay::{triangulate, Options};

use tetvis_mesh::random::samples;
use tetvis_mesh::{CellId, Field, Grid, GridGeometry, TetMesh};
use tetvis_render::cool_to_warm;
use tetvis_render::mapping::{Mapping, Rescale};
use tetvis_render::optics::{one_material, Segment};
use tetvis_render::tf::{Material, Pwl};
use tetvis_render::{
    Camera, ContourColor, ContourSet, Image, Projection, RenderError, RenderMethod, RenderOptions,
    RenderStats, ScanSettings, Scene,
};

const GLOW: [f64; 3] = [0.8, 0.5, 0.2];
const ABSORB: f64 = 1.3;

const SCAN: RenderMethod = RenderMethod::ScanConvert(ScanSettings::EXACT);

fn with_point_field(mut mesh: TetMesh, name: &str, f: impl Fn([f64; 3]) -> f64) -> TetMesh {
    let v: Vec<f32> = mesh.points().iter().map(|&p| f(p) as f32).collect();
    mesh.insert_point_field(Field::scalar(name, v).expect("field"))
        .expect("length matches");
    mesh
}

fn with_field(mesh: TetMesh, rho: impl Fn([f64; 3]) -> f64) -> TetMesh {
    with_point_field(mesh, "rho", rho)
}

/// Delaunay tetrahedralisation of `n` random points in the unit cube and its 8 corners.
fn delaunay_box(n: usize, seed: u64) -> TetMesh {
    let pts: Vec<[f64; 3]> = samples::uniform(n, seed)
        .into_iter()
        .chain(samples::lattice(2, 2, 2))
        .collect();
    triangulate(&pts, &Options::DEFAULT)
        .expect("points in general position")
        .mesh
}

fn lattice(n: [usize; 3], spacing: [f64; 3]) -> TetMesh {
    let g = Grid::new(
        [n[0] + 1, n[1] + 1, n[2] + 1],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing,
        },
    )
    .expect("grid");
    g.to_tet_mesh().expect("tets").0
}

fn lattice_box(n: usize) -> TetMesh {
    let s = 1.0 / n as f64;
    lattice([n; 3], [s; 3])
}

/// The cells of a Delaunay mesh of the unit cube whose centroid `keep` accepts.
fn carved(n: usize, seed: u64, keep: impl Fn([f64; 3]) -> bool) -> TetMesh {
    let full = delaunay_box(n, seed);
    let centroid = |x: [[f64; 3]; 4]| -> [f64; 3] {
        std::array::from_fn(|k| 0.25 * x.iter().map(|p| p[k]).sum::<f64>())
    };
    let kept = (0..full.num_cells() as u32)
        .filter(|&c| keep(centroid(full.cell_points(CellId(c)))))
        .map(|c| full.cells()[c as usize])
        .collect();
    TetMesh::new(full.points().to_vec(), kept).expect("a subset of a valid mesh")
}

fn box_with_hole(p: [f64; 3]) -> bool {
    ((p[0] - 0.5).powi(2) + (p[2] - 0.5).powi(2)).sqrt() > 0.25
}

fn linear_rho(p: [f64; 3]) -> f64 {
    0.3 + p[0] + 2.0 * p[1] + 0.5 * p[2]
}

fn persp(eye: [f64; 3], at: [f64; 3], w: u32, h: u32) -> Camera {
    Camera::new(
        eye,
        at,
        [0.0, 1.0, 0.0],
        Projection::Perspective { fov_deg: 40.0 },
        w,
        h,
    )
    .expect("camera")
}

fn ortho(eye: [f64; 3], at: [f64; 3], height: f64, w: u32, h: u32) -> Camera {
    Camera::new(
        eye,
        at,
        [0.0, 1.0, 0.0],
        Projection::Orthographic { height },
        w,
        h,
    )
    .expect("camera")
}

fn constant_mapping() -> Mapping {
    Mapping::constant("rho", GLOW, ABSORB).expect("mapping")
}

/// A scene and the contour sets scan conversion draws in it.
struct Setup<'m> {
    scene: Scene<'m>,
    contours: Vec<ContourSet>,
}

fn scene(mesh: &TetMesh, mapping: Mapping, contours: Vec<ContourSet>) -> Setup<'_> {
    Setup {
        scene: Scene::new(mesh, mapping),
        contours,
    }
}

/// Renders `s`, giving scan conversion the setup's contour sets.
fn render(
    s: &Setup<'_>,
    cam: &Camera,
    opts: &RenderOptions,
) -> Result<(Image, RenderStats), RenderError> {
    let mut opts = opts.clone();
    if let RenderMethod::ScanConvert(settings) = &mut opts.method {
        settings.contours = s.contours.clone();
    }
    tetvis_render::render(&s.scene, cam, &opts)
}

fn draw(scene: &Setup<'_>, cam: &Camera, method: RenderMethod) -> Vec<[f32; 4]> {
    let opts = RenderOptions {
        method,
        min_transmittance: 0.0,
    };
    render(scene, cam, &opts)
        .expect("render")
        .0
        .pixels()
        .to_vec()
}

/// RMSE and max abs difference over all channels, and the largest value of `b`.
fn compare(a: &[[f32; 4]], b: &[[f32; 4]]) -> (f64, f64, f64) {
    let (mut sum, mut worst, mut top) = (0.0f64, 0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        for k in 0..4 {
            let d = f64::from(x[k]) - f64::from(y[k]);
            sum += d * d;
            worst = worst.max(d.abs());
            top = top.max(f64::from(y[k]));
        }
    }
    ((sum / (4 * a.len()) as f64).sqrt(), worst, top)
}

/// Scan conversion against the exact ray caster on `scene`: asserts RMSE ≤ 1e-4 of the
/// largest value and returns (RMSE, max).
fn against_raycast(name: &str, scene: &Setup<'_>, cam: &Camera) -> (f64, f64) {
    let scan = draw(scene, cam, SCAN);
    let ray = draw(scene, cam, RenderMethod::RAYCAST_EXACT);
    let (rmse, max, top) = compare(&scan, &ray);
    eprintln!("{name}: RMSE {rmse:.2e}, max {max:.2e} (max intensity {top:.3})");
    assert!(top > 0.05, "{name}: the image must show something");
    assert!(rmse <= 1e-4 * top, "{name}: RMSE {rmse} (max {max})");
    (rmse, max)
}

#[test]
fn globally_linear_density_matches_the_ray_caster_on_convex_and_non_convex_meshes() {
    let meshes = [
        ("lattice box", with_field(lattice_box(3), linear_rho)),
        ("delaunay box", with_field(delaunay_box(400, 1), linear_rho)),
        (
            "box with a hole",
            with_field(carved(1500, 4, box_with_hole), linear_rho),
        ),
    ];
    let cams = [
        ("persp", persp([1.9, 1.6, 2.7], [0.5, 0.5, 0.5], 64, 48)),
        (
            "ortho",
            ortho([0.5, 0.55, 3.0], [0.45, 0.5, 0.0], 1.6, 64, 48),
        ),
        (
            "ortho oblique",
            ortho([2.3, 1.9, 2.9], [0.5, 0.5, 0.5], 2.0, 64, 48),
        ),
    ];
    for (mname, mesh) in &meshes {
        let s = scene(mesh, constant_mapping(), Vec::new());
        for (cname, cam) in &cams {
            let (_, max) = against_raycast(&format!("{mname}, {cname}"), &s, cam);
            assert!(max < 1e-5, "{mname}, {cname}: max {max}");
        }
    }
}

#[test]
fn a_transfer_function_with_a_colour_field_matches_the_ray_caster() {
    let mesh = with_field(carved(1200, 21, box_with_hole), |p| p[0] + 0.5 * p[2]);
    let mesh = with_point_field(mesh, "t", |p| p[1] * 2.0 - 0.3);
    // Kinked functions, so that segments are split at control points.
    let color = Pwl::new(
        vec![-0.2, 0.3, 0.9, 1.6],
        vec![
            [0.9, 0.1, 0.3],
            [0.2, 0.8, 0.6],
            [0.7, 0.7, 0.1],
            [0.1, 0.4, 1.0],
        ],
    )
    .expect("colour tf");
    let opacity = Pwl::new(vec![0.1, 0.45, 0.9], vec![[0.2], [1.2], [0.1]]).expect("opacity tf");
    let mut mapping = constant_mapping();
    mapping.material = Material::Transfer {
        color,
        opacity,
        absorb: 6.0,
    };
    mapping.color_field = Some("t".into());
    mapping.rescale = Rescale::Fixed;
    let s = scene(&mesh, mapping, Vec::new());
    for (name, cam) in [
        ("tf persp", persp([0.5, 2.2, 1.6], [0.5, 0.5, 0.5], 48, 40)),
        (
            "tf ortho",
            ortho([2.0, 1.2, 2.5], [0.5, 0.5, 0.5], 1.9, 48, 40),
        ),
    ] {
        let (_, max) = against_raycast(name, &s, &cam);
        assert!(max < 1e-5, "{name}: max {max}");
    }
}

#[test]
fn a_single_tet_from_many_directions_including_degenerate_projections() {
    let pts = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    let mesh = TetMesh::new(pts, vec![[0, 1, 2, 3]]).expect("tet");
    let mesh = with_field(mesh, |p| 0.5 + 2.0 * p[0] + p[1] - 0.5 * p[2]);
    let s = scene(&mesh, constant_mapping(), Vec::new());
    let c = [0.25, 0.25, 0.25];
    let from = |d: [f64; 3]| [c[0] + 3.0 * d[0], c[1] + 3.0 * d[1], c[2] + 3.0 * d[2]];
    let dirs = [
        ("generic", [0.3, 0.5, 0.9]),
        ("along z (face z = 0 faces the eye)", [0.0, 0.0, 1.0]),
        // The face x = 0 is seen edge-on.
        ("edge-on face", [0.0, 0.4, 0.9]),
        // Vertex 3 projects onto the edge (1, 2): view along (0,0,1) − (½,½,0).
        ("vertex onto edge", [-0.5, -0.5, 1.0]),
        // Vertex 0 projects onto vertex 3: view along the z axis from below.
        ("vertex onto vertex", [0.0, 0.0, -1.0]),
        ("along an edge", [1.0, -1.0, 0.0]),
    ];
    for (name, d) in dirs {
        let up = if d[0] == 0.0 && d[2] == 0.0 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let up = if d == [0.0, 0.0, -1.0] || d == [0.0, 0.0, 1.0] {
            [0.0, 1.0, 0.0]
        } else {
            up
        };
        for perspective in [false, true] {
            let proj = if perspective {
                Projection::Perspective { fov_deg: 35.0 }
            } else {
                Projection::Orthographic { height: 1.8 }
            };
            let cam = Camera::new(from(d), c, up, proj, 40, 36).expect("camera");
            let (_, max) = against_raycast(&format!("tet {name}, persp {perspective}"), &s, &cam);
            assert!(max < 1e-5, "{name}: {max}");
        }
    }
}

#[test]
fn a_uniform_slab_of_many_tets_has_no_cracks_and_no_double_coverage() {
    // 6 × 6 × 2 lattice cells of a slab 0.5 thick, seen along z: every ray inside the
    // footprint has length 0.5 in the slab, whatever cells it crosses.
    let mesh = with_field(lattice([6, 6, 2], [1.0 / 6.0, 1.0 / 6.0, 0.25]), |_| 1.0);
    let s = scene(&mesh, constant_mapping(), Vec::new());
    for (name, cam) in [
        (
            "ortho",
            ortho([0.5, 0.5, 3.0], [0.5, 0.5, 0.0], 1.2, 61, 53),
        ),
        // Pixel centres on lattice lines: ties everywhere.
        (
            "ortho on lattice",
            ortho([0.5, 0.5, 3.0], [0.5, 0.5, 0.0], 2.0, 24, 24),
        ),
    ] {
        let img = draw(&s, &cam, SCAN);
        let want = 1.0 - (-ABSORB * 0.5f64).exp();
        let mut interior = 0;
        for j in 0..cam.height() {
            for i in 0..cam.width() {
                let (p, _) = cam.ray(i, j);
                let a = f64::from(img[(j * cam.width() + i) as usize][3]);
                let inside =
                    (1e-9..1.0 - 1e-9).contains(&p[0]) && (1e-9..1.0 - 1e-9).contains(&p[1]);
                let outside = !((0.0..=1.0).contains(&p[0]) && (0.0..=1.0).contains(&p[1]));
                if inside {
                    interior += 1;
                    assert!(
                        (a - want).abs() < 1e-6,
                        "{name}: pixel {i},{j}: {a} vs {want}"
                    );
                } else if outside {
                    assert_eq!(a, 0.0, "{name}: pixel {i},{j} outside");
                }
            }
        }
        assert!(interior > 100, "{name}: {interior}");
        let (_, max) = against_raycast(&format!("slab {name}"), &s, &cam);
        assert!(max < 1e-6, "{name}: {max}");
    }
}

/// Where ray (p, q) meets the unit cube (slab method), for t ≥ 0: (t0, t1), or None.
fn cube_clip(p: [f64; 3], d: [f64; 3]) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        if d[k] == 0.0 {
            if !(0.0..=1.0).contains(&p[k]) {
                return None;
            }
            continue;
        }
        let (a, b) = ((0.0 - p[k]) / d[k], (1.0 - p[k]) / d[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
    }
    (t1 > t0).then_some((t0, t1))
}

fn case10_mesh() -> TetMesh {
    let m = with_point_field(lattice_box(4), "f", |p| p[0] + p[1] + p[2]);
    let m = with_point_field(m, "g", |p| p[0] - p[1]);
    let m = with_point_field(m, "rho", |p| p[2]);
    with_point_field(m, "zero", |_| 0.0)
}

fn contour(values: Vec<f64>, opacity: f64) -> ContourSet {
    ContourSet {
        field: "f".into(),
        values,
        opacity,
        color: ContourColor::Field("g".into()),
    }
}

/// One pixel of case 10: (i, j, p, d, t0, t1 of the cube, the hits t of the values inside).
type Case10Pixel = (u32, u32, [f64; 3], [f64; 3], f64, f64, Vec<f64>);

/// Case 10 per pixel, away from the cube's silhouette and the surfaces' rims.
fn case10_pixels(cam: &Camera, values: &[f64]) -> Vec<Case10Pixel> {
    let mut out = Vec::new();
    for j in 0..cam.height() {
        for i in 0..cam.width() {
            let (p, q) = cam.ray(i, j);
            let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
            let Some((t0, t1)) = cube_clip(p, d) else {
                continue;
            };
            // Keep well inside: away from the cube's silhouette and the surface's rim.
            if t1 - t0 < 1e-3 {
                continue;
            }
            let sp = p[0] + p[1] + p[2];
            let sd = d[0] + d[1] + d[2];
            let hits: Vec<f64> = values
                .iter()
                .map(|c| (c - sp) / sd)
                .filter(|&t| t > t0 + 1e-4 && t < t1 - 1e-4)
                .collect();
            let near_rim = values.iter().any(|c| {
                let t = (c - sp) / sd;
                (t - t0).abs() <= 1e-4 || (t - t1).abs() <= 1e-4
            });
            if near_rim {
                continue;
            }
            out.push((i, j, p, d, t0, t1, hits));
        }
    }
    out
}

fn at(p: [f64; 3], d: [f64; 3], t: f64) -> [f64; 3] {
    std::array::from_fn(|k| p[k] + t * d[k])
}

fn surface(a: f64, hit: [f64; 3]) -> Segment {
    let rgb = cool_to_warm((hit[0] - hit[1] + 1.0) / 2.0);
    Segment {
        emitted: rgb.map(|c| a * c),
        transmittance: 1.0 - a,
    }
}

#[test]
fn case_10_contours_without_density_have_the_surface_alpha_and_colour() {
    let mesh = case10_mesh();
    let a = 0.35;
    for values in [vec![1.3], vec![0.9, 1.8]] {
        let mapping = Mapping::constant("zero", GLOW, ABSORB).expect("mapping");
        let s = scene(&mesh, mapping, vec![contour(values.clone(), a)]);
        for cam in [
            persp([2.4, 1.9, 2.8], [0.5, 0.5, 0.5], 48, 40),
            ortho([2.6, 1.9, 2.4], [0.5, 0.5, 0.5], 1.9, 48, 40),
        ] {
            let img = draw(&s, &cam, SCAN);
            let (mut n, mut n2, mut worst) = (0, 0, 0.0f64);
            for (i, j, p, d, _, _, mut hits) in case10_pixels(&cam, &values) {
                hits.sort_by(f64::total_cmp);
                let mut want = Segment::EMPTY;
                for &t in &hits {
                    want = want.then(surface(a, at(p, d, t)));
                }
                let px = img[(j * cam.width() + i) as usize];
                let alpha = 1.0 - (1.0 - a).powi(hits.len() as i32);
                worst = worst.max((f64::from(px[3]) - alpha).abs());
                worst = worst.max((1.0 - want.transmittance - alpha).abs());
                for (p, e) in px.iter().zip(want.emitted) {
                    worst = worst.max((f64::from(*p) - e).abs());
                }
                n += usize::from(!hits.is_empty());
                n2 += usize::from(hits.len() == 2);
            }
            eprintln!(
                "case 10, values {values:?}: {n} pixels on surfaces ({n2} on two), max error \
                 {worst:.2e}"
            );
            assert!(n > 150, "{n}");
            assert!(values.len() == 1 || n2 > 50, "{n2}");
            assert!(worst < 1e-5, "{values:?}: {worst}");
        }
    }
}

#[test]
fn case_10_contours_in_a_density_cloud_match_a_hand_composite() {
    let mesh = case10_mesh();
    let a = 0.4;
    let values = vec![0.8, 1.6];
    // The same optics as a transfer function: luminance GLOW/ABSORB, extinction ABSORB·ρ
    // (κ and L linear in every cell: the vertex-optics path).
    let mut tf = constant_mapping();
    tf.material = Material::Transfer {
        color: Pwl::new(vec![0.0, 1.0], vec![GLOW.map(|g| g / ABSORB); 2]).expect("tf"),
        opacity: Pwl::new(vec![0.0, 1.0], vec![[0.0], [1.0]]).expect("tf"),
        absorb: ABSORB,
    };
    tf.rescale = Rescale::Fixed;
    for (mapping, cam) in [
        (
            constant_mapping(),
            persp([2.4, 1.9, 2.8], [0.5, 0.5, 0.5], 48, 40),
        ),
        (
            constant_mapping(),
            ortho([-1.5, 1.2, 2.9], [0.5, 0.5, 0.5], 1.9, 48, 40),
        ),
        (tf.clone(), persp([2.4, 1.9, 2.8], [0.5, 0.5, 0.5], 48, 40)),
        (tf, ortho([-1.5, 1.2, 2.9], [0.5, 0.5, 0.5], 1.9, 48, 40)),
    ] {
        let s = scene(&mesh, mapping, vec![contour(values.clone(), a)]);
        let img = draw(&s, &cam, SCAN);
        let mut worst = 0.0f64;
        let mut n = 0;
        for (i, j, p, d, t0, t1, mut hits) in case10_pixels(&cam, &values) {
            hits.sort_by(f64::total_cmp);
            let dl = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let mut want = Segment::EMPTY;
            let mut t = t0;
            for &h in &hits {
                let vol = one_material(GLOW, ABSORB, at(p, d, t)[2], at(p, d, h)[2], (h - t) * dl);
                want = want.then(vol).then(surface(a, at(p, d, h)));
                t = h;
            }
            want = want.then(one_material(
                GLOW,
                ABSORB,
                at(p, d, t)[2],
                at(p, d, t1)[2],
                (t1 - t) * dl,
            ));
            let px = img[(j * cam.width() + i) as usize];
            worst = worst.max((f64::from(px[3]) - (1.0 - want.transmittance)).abs());
            for (p, e) in px.iter().zip(want.emitted) {
                worst = worst.max((f64::from(*p) - e).abs());
            }
            n += usize::from(!hits.is_empty());
        }
        eprintln!("case 10 with ρ = z: {n} pixels on surfaces, max error {worst:.2e}");
        assert!(n > 100, "{n}");
        assert!(worst < 1e-5, "{worst}");
    }
}

#[test]
fn a_contour_on_cell_faces_is_drawn_once() {
    // f = z on a lattice with planes z = k/4: the surface f = 0.5 is made of cell faces.
    let mesh = with_point_field(lattice_box(4), "f", |p| p[2]);
    let mesh = with_point_field(mesh, "zero", |_| 0.0);
    let a = 0.3;
    let set = ContourSet {
        field: "f".into(),
        values: vec![0.5, 0.25],
        opacity: a,
        color: ContourColor::Constant([1.0, 0.5, 0.25]),
    };
    let s = scene(
        &mesh,
        Mapping::constant("zero", GLOW, ABSORB).expect("mapping"),
        vec![set],
    );
    for cam in [
        persp([0.6, 0.4, 2.8], [0.5, 0.5, 0.5], 40, 40),
        ortho([0.5, 0.5, 3.0], [0.5, 0.5, 0.0], 1.5, 30, 30),
        ortho([1.5, 1.2, 2.9], [0.5, 0.5, 0.5], 2.0, 40, 40),
    ] {
        let img = draw(&s, &cam, SCAN);
        let want = 1.0 - (1.0 - a) * (1.0 - a);
        let mut n = 0;
        for j in 0..cam.height() {
            for i in 0..cam.width() {
                let (p, q) = cam.ray(i, j);
                let d = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
                // The ray's hits on z = 0.25 and z = 0.5, well inside the square.
                let inside = [0.25, 0.5].iter().all(|z| {
                    let t = (z - p[2]) / d[2];
                    let h = at(p, d, t);
                    (0.01..0.99).contains(&h[0]) && (0.01..0.99).contains(&h[1])
                });
                if !inside {
                    continue;
                }
                n += 1;
                let px = img[(j * cam.width() + i) as usize];
                assert!(
                    (f64::from(px[3]) - want).abs() < 1e-6,
                    "pixel {i},{j}: α {} vs {want}",
                    px[3]
                );
                assert!((f64::from(px[0]) - (a + (1.0 - a) * a)).abs() < 1e-6);
            }
        }
        assert!(n > 200, "{n}");
    }
}

#[test]
fn images_are_the_same_bits_at_any_thread_count() {
    let mesh = case10_mesh();
    let mesh = with_field(mesh, |p| 0.2 + p[0] * p[1]);
    let s = scene(
        &mesh,
        constant_mapping(),
        vec![contour(vec![0.7, 1.4], 0.3)],
    );
    let cam = persp([2.4, 1.9, 2.8], [0.5, 0.5, 0.5], 45, 37);
    let run = |n: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("pool")
            .install(|| draw(&s, &cam, SCAN))
    };
    let bits = |v: &[[f32; 4]]| {
        v.iter()
            .flat_map(|p| p.map(f32::to_bits))
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&run(1)), bits(&run(3)));
}

#[test]
fn bad_contour_specs_are_named_errors() {
    let mut mesh = case10_mesh();
    mesh.insert_cell_field(Field::scalar("k", vec![1.0; mesh.num_cells()]).expect("f"))
        .expect("fits");
    let mut nan = vec![0.0f32; mesh.num_points()];
    nan[3] = f32::NAN;
    mesh.insert_point_field(Field::scalar("nan", nan).expect("f"))
        .expect("fits");
    let cam = persp([2.4, 1.9, 2.8], [0.5, 0.5, 0.5], 8, 8);
    let good = contour(vec![1.0], 0.5);
    let cases: Vec<(ContourSet, &str)> = vec![
        (
            ContourSet {
                field: "pressure".into(),
                ..good.clone()
            },
            "contour field: the mesh has no field \"pressure\"",
        ),
        (
            ContourSet {
                field: "k".into(),
                ..good.clone()
            },
            "cell field",
        ),
        (
            ContourSet {
                field: "nan".into(),
                ..good.clone()
            },
            "NaN value at point 3",
        ),
        (
            ContourSet {
                values: vec![1.0, f64::NAN],
                ..good.clone()
            },
            "not finite",
        ),
        (
            ContourSet {
                opacity: 1.5,
                ..good.clone()
            },
            "not in [0, 1]",
        ),
        (
            ContourSet {
                opacity: f64::NAN,
                ..good.clone()
            },
            "not in [0, 1]",
        ),
        (
            ContourSet {
                color: ContourColor::Field("temperature".into()),
                ..good.clone()
            },
            "contour colour field: the mesh has no field \"temperature\"",
        ),
        (
            ContourSet {
                color: ContourColor::Constant([1.0, f64::INFINITY, 0.0]),
                ..good.clone()
            },
            "colour",
        ),
    ];
    for (set, want) in cases {
        let s = scene(&mesh, constant_mapping(), vec![set]);
        let opts = RenderOptions {
            method: SCAN,
            min_transmittance: 0.0,
        };
        match render(&s, &cam, &opts) {
            Err(RenderError::BadMapping(m)) => assert!(m.contains(want), "{m:?} lacks {want:?}"),
            Err(e) => panic!("{want}: wrong error {e}"),
            Ok(_) => panic!("{want}: accepted"),
        }
    }
    // More sets than the painter draws.
    let many = vec![good.clone(); tetvis_render::MAX_CONTOUR_SETS + 1];
    let s = scene(&mesh, constant_mapping(), many);
    let opts = RenderOptions {
        method: SCAN,
        min_transmittance: 0.0,
    };
    assert!(matches!(
        render(&s, &cam, &opts),
        Err(RenderError::Unsupported(_))
    ));
    // A good spec renders.
    let s = scene(&mesh, constant_mapping(), vec![good]);
    assert!(render(
        &s,
        &cam,
        &RenderOptions {
            method: SCAN,
            min_transmittance: 0.0
        }
    )
    .is_ok());
}

#[test]
fn an_eye_plane_through_the_mesh_and_cell_densities_match_the_ray_caster() {
    // Orthographic rays start on the eye plane, which here cuts the box: only what lies
    // in front of it is drawn, as by the ray caster.
    let mesh = with_field(delaunay_box(300, 7), linear_rho);
    let s = scene(&mesh, constant_mapping(), Vec::new());
    let cam = ortho([0.45, 0.5, 0.6], [0.5, 0.45, -1.0], 1.4, 40, 40);
    let (_, max) = against_raycast("eye plane inside", &s, &cam);
    assert!(max < 1e-5, "{max}");
    // A density per cell: constant in each cell.
    let mut mesh = delaunay_box(300, 8);
    let rho: Vec<f32> = (0..mesh.num_cells())
        .map(|c| 0.2 + (c % 7) as f32 * 0.3)
        .collect();
    mesh.insert_cell_field(Field::scalar("rho", rho).expect("field"))
        .expect("length");
    let s = scene(&mesh, constant_mapping(), Vec::new());
    let cam = persp([0.5, 0.4, 2.8], [0.5, 0.5, 0.5], 40, 40);
    let (_, max) = against_raycast("cell density", &s, &cam);
    assert!(max < 1e-5, "{max}");
}

#[test]
fn flat_cells_and_vector_contour_fields_are_handled() {
    // A tet, and a flat one (four coplanar points) on its face: the flat one adds nothing.
    let pts = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.4, 0.4, 0.0],
    ];
    if let Ok(mesh) = TetMesh::new(pts, vec![[0, 1, 2, 3], [0, 1, 2, 4]]) {
        let mesh = with_field(mesh, |p| 1.0 + p[0]);
        let s = scene(&mesh, constant_mapping(), Vec::new());
        let cam = persp([0.6, 0.7, 2.5], [0.25, 0.25, 0.25], 24, 24);
        let img = draw(&s, &cam, SCAN);
        assert!(img.iter().all(|p| p.iter().all(|v| v.is_finite())));
    }
    // A vector field contributes its norm: the same image as the norm given as a scalar.
    let mut mesh = case10_mesh();
    let vec_vals: Vec<f32> = mesh
        .points()
        .iter()
        .flat_map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
        .collect();
    mesh.insert_point_field(Field::new("v", 3, vec_vals).expect("field"))
        .expect("fits");
    let norms: Vec<f32> = mesh
        .points()
        .iter()
        .map(|p| {
            let (x, y, z) = (
                f64::from(p[0] as f32),
                f64::from(p[1] as f32),
                f64::from(p[2] as f32),
            );
            (x * x + y * y + z * z).sqrt() as f32
        })
        .collect();
    mesh.insert_point_field(Field::scalar("n", norms).expect("field"))
        .expect("fits");
    let cam = persp([2.4, 1.9, 2.8], [0.5, 0.5, 0.5], 32, 32);
    let img = |name: &str| {
        let set = ContourSet {
            field: name.into(),
            values: vec![0.9],
            opacity: 0.5,
            color: ContourColor::Constant([0.2, 0.4, 0.6]),
        };
        draw(&scene(&mesh, constant_mapping(), vec![set]), &cam, SCAN)
    };
    let (a, b) = (img("v"), img("n"));
    assert_eq!(a, b);
    assert!(a.iter().any(|p| p[3] > 0.5));
}
