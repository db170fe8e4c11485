//! Opaque geometry mixed with the volume (`Scene::with_surface`), against closed forms.
//!
//! A homogeneous slab (one material, density ρ between the planes z = 0 and z = 1) seen
//! along −z, and a square surface at height z_s facing the camera, for every method:
//! - surface behind the slab: pixel = E(L) + T(L)·surf, L the ray's length in the slab;
//! - surface in front: pixel = surf exactly (the volume is hidden entirely);
//! - surface inside the slab (between cells, and on a layer of cell faces): the volume
//!   integrated only up to the surface, L = (1 − z_s)/|d̂_z|;
//!
//! with E(L) = (C/τ)(1 − e^{−τρL}), T(L) = e^{−τρL}, surf = colour·(0.2 + 0.8·|d̂_z|) and
//! A = 1, orthographic and perspective. Pixels where no triangle is hit are the volume's
//! image bit for bit, and with a surface behind everything each method's image is its own
//! image without the surface composited over the surface colour.
//!
//! **Adding a method**: push its [`Check`] in [`checks`] (its closed form of the slab along
//! a path of length L, its tolerance, the views and the data it draws);
//! [`check_slab_with_surface`] runs every case.

use tetvis_mesh::vector::{norm, sub};
use tetvis_mesh::{Field, Grid, GridGeometry, TetMesh};
use tetvis_render::mapping::{Mapping, Rescale};
use tetvis_render::optics::Integration;
use tetvis_render::tf::{Material, Pwl};
use tetvis_render::{
    render, AdditiveSettings, Camera, CellSort, DepthBuffer, Image, OpaqueSurface, Projection,
    PtExp, PtSettings, RayCastSettings, RenderMethod, RenderOptions, Sampling, ScanSettings, Scene,
};

/// The slab's glow per unit density, extinction per unit density and density.
pub const SLAB_GLOW: [f64; 3] = [0.6, 0.3, 0.9];
/// Extinction per unit length per unit density.
pub const SLAB_ABSORB: f64 = 1.5;
/// The slab's constant density.
pub const SLAB_RHO: f64 = 0.5;
/// The surface's colour.
pub const SURFACE_COLOR: [f64; 3] = [0.9, 0.7, 0.2];

/// The slab [0, 2]² × [0, 1]: a uniform grid of 3 × 3 × 3 points (two layers of cells, the
/// face layer at z = ½ between them) with the constant point field `rho`.
pub fn slab_grid() -> Grid {
    let mut g = Grid::new(
        [3, 3, 3],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [1.0, 1.0, 0.5],
        },
    )
    .expect("grid");
    let rho = vec![SLAB_RHO as f32; g.num_points()];
    g.point_data
        .insert(Field::scalar("rho", rho).expect("field"));
    g
}

/// The one-material mapping of the slab.
pub fn slab_mapping() -> Mapping {
    Mapping::constant("rho", SLAB_GLOW, SLAB_ABSORB).expect("mapping")
}

/// The emission–absorption closed form of the slab along a path of length `l`: the
/// radiance E(l) = (C/τ)(1 − e^{−τρl}) and the transmittance T(l) = e^{−τρl}.
pub fn emission_absorption(l: f64) -> ([f64; 3], f64) {
    let t = (-SLAB_ABSORB * SLAB_RHO * l).exp();
    (SLAB_GLOW.map(|c| c / SLAB_ABSORB * (1.0 - t)), t)
}

/// A square [−1, 3]² at height `z`, facing the camera (two triangles).
pub fn square(z: f64) -> OpaqueSurface {
    let (a, b, c, d) = (
        [-1.0, -1.0, z],
        [3.0, -1.0, z],
        [3.0, 3.0, z],
        [-1.0, 3.0, z],
    );
    OpaqueSurface::from_triangles(&[[a, b, c], [a, c, d]], SURFACE_COLOR).expect("square")
}

/// The slab seen along −z from about (1, 1, 5): orthographic (1.6 high, 12×12) or
/// perspective (20°, 12×10; every ray stays inside the slab's sides). Off the slab's axis,
/// so that no pixel centre projects onto a cell edge (where projected tetrahedra may pick
/// the other side of an edge-on face, a documented measure-zero exception).
pub fn slab_camera(perspective: bool) -> Camera {
    let projection = if perspective {
        Projection::Perspective { fov_deg: 20.0 }
    } else {
        Projection::Orthographic { height: 1.6 }
    };
    let (w, h) = if perspective { (12, 10) } else { (12, 12) };
    let (x, y) = (1.013, 0.971);
    Camera::new([x, y, 5.0], [x, y, 0.0], [0.0, 1.0, 0.0], projection, w, h).expect("camera")
}

/// What a method's check draws.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Data {
    /// The slab's tetrahedra.
    Tets,
    /// The slab as a grid (drawn natively by the methods that can).
    Grid,
}

/// One method's check on the slab.
pub struct Check {
    /// The method, with its settings.
    pub method: RenderMethod,
    /// Its closed form of the slab along a path of length L: (E, T).
    pub volume: fn(f64) -> ([f64; 3], f64),
    /// The largest difference allowed per channel.
    pub tol: f64,
    /// Whether to check the perspective view too (the orthographic one always).
    pub perspective: bool,
    /// The data drawn.
    pub data: Data,
}

fn options(method: &RenderMethod) -> RenderOptions {
    RenderOptions {
        method: method.clone(),
        min_transmittance: 0.0,
    }
}

/// Renders the slab (as `data`) with `method`, through `camera`, with `surface` if given.
pub fn render_slab(
    data: Data,
    method: &RenderMethod,
    camera: &Camera,
    surface: Option<&OpaqueSurface>,
) -> Image {
    let g = slab_grid();
    let tets: TetMesh = g.to_tet_mesh().expect("tets").0;
    let scene = match data {
        Data::Tets => Scene::new(&tets, slab_mapping()),
        Data::Grid => Scene::grid(&g, slab_mapping()),
    };
    let scene = match surface {
        Some(s) => scene.with_surface(s),
        None => scene,
    };
    render(&scene, camera, &options(method)).expect("render").0
}

/// The unit direction of pixel (i, j)'s ray, as the depth buffer makes it.
fn direction(camera: &Camera, i: u32, j: u32) -> [f64; 3] {
    let (p, q) = camera.ray(i, j);
    let d = sub(q, p);
    let n = norm(d);
    d.map(|x| x / n)
}

/// Whether each view of `check` is perspective: orthographic, then perspective when the
/// check asks for it.
fn views(check: &Check) -> &'static [bool] {
    if check.perspective {
        &[false, true]
    } else {
        &[false]
    }
}

/// Every case of the module docs for `check`: the surface behind the slab, in front of
/// it, inside a layer of cells and on the layer of faces between them; orthographic, and
/// perspective when the check asks for it.
pub fn check_slab_with_surface(check: &Check) {
    let name = check.method.name();
    for &perspective in views(check) {
        let cam = slab_camera(perspective);
        for z_s in [-0.5, 2.0, 0.25, 0.5, 0.75] {
            let surface = square(z_s);
            let img = render_slab(check.data, &check.method, &cam, Some(&surface));
            let mut worst = 0.0f64;
            for j in 0..cam.height() {
                for i in 0..cam.width() {
                    let dir = direction(&cam, i, j);
                    let shade = 0.2 + 0.8 * dir[2].abs();
                    let surf = SURFACE_COLOR.map(|c| c * shade);
                    let got = img.get(i, j);
                    let what = format!(
                        "{name} ({}) perspective={perspective} z_s={z_s} pixel ({i}, {j}): {got:?}",
                        check.method.settings()
                    );
                    assert_eq!(got[3], 1.0, "{what}");
                    if z_s >= 1.0 {
                        // In front: the surface alone, exactly.
                        assert_eq!(got[..3], surf.map(|c| c as f32), "{what}");
                        continue;
                    }
                    let l = (1.0 - z_s.max(0.0)) / dir[2].abs();
                    let (e, t) = (check.volume)(l);
                    for k in 0..3 {
                        let want = e[k] + t * surf[k];
                        let err = (f64::from(got[k]) - want).abs();
                        worst = worst.max(err);
                        assert!(
                            err <= check.tol,
                            "{what}: channel {k} {want}, error {err:e}"
                        );
                    }
                }
            }
            eprintln!("{name} perspective={perspective} z_s={z_s}: worst error {worst:.1e}");
        }
    }
}

fn pt(exp: PtExp) -> RenderMethod {
    RenderMethod::ProjectedTetrahedra(PtSettings {
        exp,
        integration: Integration::Exact,
        sort: CellSort::Mpvo,
    })
}

fn scan() -> RenderMethod {
    RenderMethod::ScanConvert(ScanSettings::EXACT)
}

/// Even sampling of ¼⁴ = 1/64: the slab's planes and the surfaces' depths in the
/// orthographic view are multiples of it, so the Riemann sum is the closed form.
fn even() -> RenderMethod {
    RenderMethod::RayCast(RayCastSettings::EXACT.with_sampling(Sampling::Even { step: 1.0 / 64.0 }))
}

/// The methods checked, with their closed forms and tolerances (the exact methods to
/// f32 round-off).
pub fn checks() -> Vec<Check> {
    let exact = |method, data| Check {
        method,
        volume: emission_absorption,
        tol: 1e-6,
        perspective: true,
        data,
    };
    vec![
        exact(RenderMethod::RAYCAST_EXACT, Data::Tets),
        exact(RenderMethod::RAYCAST_EXACT, Data::Grid),
        exact(pt(PtExp::Exact), Data::Tets),
        exact(scan(), Data::Tets),
        exact(RenderMethod::Additive(AdditiveSettings), Data::Tets),
        Check {
            perspective: false,
            ..exact(even(), Data::Tets)
        },
        Check {
            perspective: false,
            ..exact(even(), Data::Grid)
        },
    ]
}

#[test]
fn every_method_stops_at_the_surface_and_lays_the_volume_over_it() {
    for check in checks() {
        check_slab_with_surface(&check);
    }
}

/// PT's interpolated exponential keeps its own error in front of the surface, but a
/// surface in front of the slab hides it exactly, and one behind it shows through the
/// image PT draws without it.
#[test]
fn pt_with_a_linear_exponential_hides_the_volume_and_shows_through_it() {
    let method = pt(PtExp::Linear);
    let cam = slab_camera(false);
    let alone = render_slab(Data::Tets, &method, &cam, None);
    let front = render_slab(Data::Tets, &method, &cam, Some(&square(2.0)));
    let behind = render_slab(Data::Tets, &method, &cam, Some(&square(-0.5)));
    for (k, (f, b)) in front.pixels().iter().zip(behind.pixels()).enumerate() {
        let v = alone.pixels()[k];
        assert_eq!(*f, [0.9, 0.7, 0.2, 1.0].map(|c: f64| c as f32));
        for c in 0..3 {
            let want = f64::from(v[c]) + (1.0 - f64::from(v[3])) * SURFACE_COLOR[c];
            assert!((f64::from(b[c]) - want).abs() <= 1e-7, "{k}: {b:?} {want}");
        }
    }
}

/// Where no triangle is hit, the image is the volume's alone, bit for bit; a surface off
/// the image changes no pixel at all.
#[test]
fn pixels_without_a_surface_are_unchanged() {
    // A square over a quarter of the view, inside the slab.
    let (a, b, c, d) = (
        [0.0, 0.0, 0.4],
        [1.0, 0.0, 0.4],
        [1.0, 1.0, 0.4],
        [0.0, 1.0, 0.4],
    );
    let quarter =
        OpaqueSurface::from_triangles(&[[a, b, c], [a, c, d]], SURFACE_COLOR).expect("square");
    let off = OpaqueSurface::from_triangles(
        &[[[9.0, 9.0, 0.5], [10.0, 9.0, 0.5], [9.0, 10.0, 0.5]]],
        SURFACE_COLOR,
    )
    .expect("off screen");
    for check in checks() {
        for &perspective in views(&check) {
            let cam = slab_camera(perspective);
            let alone = render_slab(check.data, &check.method, &cam, None);
            let with = render_slab(check.data, &check.method, &cam, Some(&quarter));
            let depth = DepthBuffer::new(&quarter, &cam).expect("depth");
            assert!(depth.hits() > 0 && depth.hits() < u64::from(cam.width() * cam.height()));
            let mut same = 0;
            for (k, (x, y)) in alone.pixels().iter().zip(with.pixels()).enumerate() {
                if depth.ts()[k].is_infinite() {
                    assert!(x == y, "{} pixel {k}: {x:?} {y:?}", check.method.name());
                    same += 1;
                } else {
                    assert_eq!(y[3], 1.0);
                }
            }
            assert!(same > 0);
            let untouched = render_slab(check.data, &check.method, &cam, Some(&off));
            assert!(untouched == alone, "{}", check.method.name());
        }
    }
}

/// A linear density and a transfer function (the methods' interpolating paths), a tilted
/// surface cutting cells at every depth: scan conversion and projected tetrahedra give the
/// exact ray caster's image, and the image is the same at any thread count.
#[test]
fn the_exact_methods_agree_on_a_tilted_surface_through_a_linear_field() {
    let mut g = slab_grid();
    let ramp: Vec<f32> = g
        .points()
        .iter()
        .map(|p| (0.2 + 0.3 * p[0] + 0.2 * p[1] + 0.8 * p[2]) as f32)
        .collect();
    g.point_data
        .insert(Field::scalar("ramp", ramp).expect("field"));
    let (tets, _) = g.to_tet_mesh().expect("tets");
    let tilted = OpaqueSurface::from_triangles(
        &[
            [[-1.0, -1.0, 0.1], [3.0, -1.0, 0.9], [3.0, 3.0, 0.7]],
            [[-1.0, -1.0, 0.1], [3.0, 3.0, 0.7], [-1.0, 3.0, -0.1]],
        ],
        SURFACE_COLOR,
    )
    .expect("tilted");
    let constant = Mapping::constant("ramp", SLAB_GLOW, SLAB_ABSORB).expect("mapping");
    let mut transfer = Mapping::constant("ramp", [1.0; 3], 1.0).expect("mapping");
    transfer.material = Material::Transfer {
        color: Pwl::new(
            vec![0.0, 0.7, 1.3, 2.2],
            vec![
                [0.1, 0.2, 0.9],
                [0.9, 0.4, 0.1],
                [0.2, 0.9, 0.3],
                [0.7, 0.7, 0.7],
            ],
        )
        .expect("colour"),
        opacity: Pwl::new(vec![0.0, 0.5, 1.1, 2.2], vec![[0.0], [0.8], [0.3], [0.6]])
            .expect("opacity"),
        absorb: 2.0,
    };
    transfer.rescale = Rescale::Fixed;
    for mapping in [constant, transfer] {
        let scene = Scene::new(&tets, mapping.clone()).with_surface(&tilted);
        let grid_scene = Scene::grid(&g, mapping).with_surface(&tilted);
        for perspective in [false, true] {
            let cam = slab_camera(perspective);
            let draw = |scene: &Scene<'_>, m: &RenderMethod| {
                render(scene, &cam, &options(m)).expect("render").0
            };
            let reference = draw(&scene, &RenderMethod::RAYCAST_EXACT);
            assert!(reference.pixels().iter().all(|p| p[3] == 1.0));
            for (what, img) in [
                ("grid", draw(&grid_scene, &RenderMethod::RAYCAST_EXACT)),
                ("pt", draw(&scene, &pt(PtExp::Exact))),
                ("scan", draw(&scene, &scan())),
            ] {
                let worst = tetvis_render::image::compare(&reference, &img)
                    .expect("same size")
                    .max_abs;
                assert!(worst <= 1e-6, "{what} perspective={perspective}: {worst:e}");
            }
            for m in [RenderMethod::RAYCAST_EXACT, scan()] {
                let run = |threads| {
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .expect("pool")
                        .install(|| draw(&scene, &m))
                };
                assert!(run(1) == run(3), "{}", m.name());
            }
        }
    }
}

#[test]
fn stats_report_the_surface() {
    let g = slab_grid();
    let (tets, _) = g.to_tet_mesh().expect("tets");
    let surface = square(0.25);
    let cam = slab_camera(false);
    let scene = Scene::new(&tets, slab_mapping()).with_surface(&surface);
    let (_, stats) = render(&scene, &cam, &options(&RenderMethod::RAYCAST_EXACT)).expect("render");
    assert_eq!(stats.surface_pixels, 144);
    assert!(stats.surface_seconds >= 0.0);
    let (_, plain) = render(
        &Scene::new(&tets, slab_mapping()),
        &cam,
        &options(&RenderMethod::RAYCAST_EXACT),
    )
    .expect("render");
    assert_eq!(plain.surface_pixels, 0);
    assert!(stats.frame_bytes > plain.frame_bytes);
}
