//! The additive image against an independent per-pixel integral, closed forms, and the
//! same bits for shuffled cells.

use tetvis_mesh::random::{samples, SplitMix64};
use tetvis_mesh::{Field, Grid, GridGeometry, TetMesh};

use crate::mapping::Mapping;
use crate::{render, Camera, Numbering, Projection, RenderMethod, RenderOptions, Scene};

use super::AdditiveSettings;

const ADDITIVE: RenderMethod = RenderMethod::Additive(AdditiveSettings);

fn options() -> RenderOptions {
    RenderOptions {
        method: ADDITIVE,
        min_transmittance: 0.0,
    }
}

/// 60 random tetrahedra in the unit cube, overlapping one another, with a point density
/// `rho` and a cell density `c`.
fn overlapping() -> TetMesh {
    let pts = samples::uniform(240, 7);
    let cells: Vec<[u32; 4]> = (0..60u32)
        .map(|c| [4 * c, 4 * c + 1, 4 * c + 2, 4 * c + 3])
        .collect();
    let mut mesh = TetMesh::new(pts, cells).expect("mesh");
    let rho: Vec<f32> = mesh
        .points()
        .iter()
        .map(|p| (0.5 + p[0] + 2.0 * p[1] * p[2]) as f32)
        .collect();
    mesh.insert_point_field(Field::scalar("rho", rho).expect("field"))
        .expect("insert");
    let c: Vec<f32> = (0..60).map(|i| 0.2 + 0.05 * i as f32).collect();
    mesh.insert_cell_field(Field::scalar("c", c).expect("field"))
        .expect("insert");
    mesh
}

/// Perspective and orthographic views from outside (the face path), and a perspective
/// eye inside the cube (vertices behind it: the cell path).
fn cameras() -> [Camera; 3] {
    [
        Camera::new(
            [2.2, 1.4, 2.9],
            [0.5, 0.5, 0.5],
            [0.0, 1.0, 0.0],
            Projection::Perspective { fov_deg: 35.0 },
            48,
            40,
        )
        .expect("camera"),
        Camera::new(
            [0.4, 0.6, 3.0],
            [0.5, 0.5, 0.5],
            [0.0, 1.0, 0.0],
            Projection::Orthographic { height: 1.6 },
            48,
            40,
        )
        .expect("camera"),
        Camera::new(
            [0.5, 0.45, 0.5],
            [0.9, 0.6, 0.2],
            [0.0, 1.0, 0.0],
            Projection::Perspective { fov_deg: 60.0 },
            48,
            40,
        )
        .expect("camera"),
    ]
}

/// Σ over all cells of ∫ρ along each pixel's ray, by barycentric clipping in f64.
fn reference(mesh: &TetMesh, field: &str, cam: &Camera) -> Vec<f64> {
    let point = mesh.point_data().get(field);
    let cell = mesh.cell_data().get(field);
    let mut out = Vec::new();
    for j in 0..cam.height() {
        for i in 0..cam.width() {
            let (p, q) = cam.ray(i, j);
            let d: [f64; 3] = std::array::from_fn(|k| q[k] - p[k]);
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let d = d.map(|x| x / n);
            let mut sum = 0.0;
            for (ci, c) in mesh.cells().iter().enumerate() {
                let v = c.map(|k| mesh.points()[k as usize]);
                let vol = |x: [[f64; 3]; 4]| tetvis_mesh::tet_volume(x);
                let total = vol(v);
                // λ_i at the ray's start and one unit on.
                let lam = |x: [f64; 3]| -> [f64; 4] {
                    std::array::from_fn(|k| {
                        let mut w = v;
                        w[k] = x;
                        vol(w) / total
                    })
                };
                let l0 = lam(p);
                let l1 = lam(std::array::from_fn(|k| p[k] + d[k]));
                let (mut s0, mut s1) = (0.0f64, f64::INFINITY);
                let mut empty = false;
                for k in 0..4 {
                    let slope = l1[k] - l0[k];
                    if slope > 0.0 {
                        s0 = s0.max(-l0[k] / slope);
                    } else if slope < 0.0 {
                        s1 = s1.min(-l0[k] / slope);
                    } else if l0[k] < 0.0 {
                        empty = true;
                    }
                }
                if empty || s1 <= s0 {
                    continue;
                }
                let rho_at = |s: f64| -> f64 {
                    match (point, cell) {
                        (Some(f), _) => (0..4)
                            .map(|k| {
                                (l0[k] + s * (l1[k] - l0[k])) * f64::from(f.values()[c[k] as usize])
                            })
                            .sum(),
                        (None, Some(f)) => f64::from(f.values()[ci]),
                        _ => 0.0,
                    }
                };
                sum += (s1 - s0) * 0.5 * (rho_at(s0) + rho_at(s1));
            }
            out.push(sum);
        }
    }
    out
}

#[test]
fn the_image_is_the_per_pixel_integral_over_all_cells_overlaps_included() {
    let mesh = overlapping();
    let (glow, tau) = ([1.0, 0.7, 0.4], 1.3);
    for field in ["rho", "c"] {
        let mapping = Mapping::constant(field, glow, tau).expect("mapping");
        let scene = Scene::new(&mesh, mapping).with_numbering(Numbering::AsGiven);
        for cam in cameras() {
            let (img, stats) = render(&scene, &cam, &options()).expect("render");
            assert_eq!(stats.method, "additive");
            assert!(stats.sort.is_none());
            let depth = reference(&mesh, field, &cam);
            let mut hit = 0;
            for (px, x) in img.pixels().iter().zip(&depth) {
                let a = 1.0 - (-tau * x).exp();
                let want = [glow[0] / tau * a, glow[1] / tau * a, glow[2] / tau * a, a];
                for k in 0..4 {
                    assert!(
                        (f64::from(px[k]) - want[k]).abs() <= 1e-6,
                        "{px:?} {want:?}"
                    );
                }
                hit += usize::from(*x > 0.0);
            }
            assert!(hit > 200, "{hit}");
        }
    }
}

#[test]
fn shuffled_cells_give_the_same_bits() {
    let mesh = overlapping();
    let mut order: Vec<usize> = (0..mesh.num_cells()).collect();
    let mut rng = SplitMix64::new(3);
    for i in (1..order.len()).rev() {
        order.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
    let cells: Vec<[u32; 4]> = order.iter().map(|&c| mesh.cells()[c]).collect();
    let mut shuffled = TetMesh::new(mesh.points().to_vec(), cells).expect("mesh");
    shuffled
        .insert_point_field(mesh.point_data().get("rho").expect("rho").clone())
        .expect("insert");
    let mapping = Mapping::constant("rho", [0.9, 0.8, 0.5], 2.0).expect("mapping");
    for cam in cameras() {
        let a = render(
            &Scene::new(&mesh, mapping.clone()).with_numbering(Numbering::AsGiven),
            &cam,
            &options(),
        )
        .expect("a")
        .0;
        let b = render(
            &Scene::new(&shuffled, mapping.clone()).with_numbering(Numbering::AsGiven),
            &cam,
            &options(),
        )
        .expect("b")
        .0;
        let c = render(&Scene::new(&shuffled, mapping.clone()), &cam, &options())
            .expect("c")
            .0;
        assert!(a.pixels() == b.pixels());
        assert!(a.pixels() == c.pixels());
    }
}

#[test]
fn a_homogeneous_slab_is_the_closed_form() {
    // [0, 1] × [0, 1] × [0.2, 0.7], density 1.5, seen along −z: X = τ·1.5·0.5. The rays of
    // pixels with i + j = 7 lie in the diagonal faces of the Kuhn tetrahedra: each face's
    // owner alone counts them.
    let mut g = Grid::new(
        [3, 3, 2],
        GridGeometry::Uniform {
            origin: [0.0, 0.0, 0.2],
            spacing: [0.5, 0.5, 0.5],
        },
    )
    .expect("grid");
    g.point_data
        .insert(Field::scalar("rho", vec![1.5; 18]).expect("field"));
    let (mesh, _) = g.to_tet_mesh().expect("tets");
    let cam = Camera::new(
        [0.5, 0.5, 3.0],
        [0.5, 0.5, 0.0],
        [0.0, 1.0, 0.0],
        Projection::Orthographic { height: 0.5 },
        8,
        8,
    )
    .expect("camera");
    let (glow, tau) = ([1.0, 0.5, 0.25], 2.0);
    let mapping = Mapping::constant("rho", glow, tau).expect("mapping");
    let (img, _) = render(&Scene::new(&mesh, mapping), &cam, &options()).expect("render");
    let a = 1.0 - (-tau * 1.5 * 0.5f64).exp();
    for px in img.pixels() {
        assert!((f64::from(px[3]) - a).abs() < 1e-6, "{px:?}");
        assert!((f64::from(px[0]) - a / tau).abs() < 1e-6, "{px:?}");
    }
}

#[test]
fn coloured_smoke_is_refused_with_the_reason() {
    let mut mesh = overlapping();
    let rho = mesh.point_data().get("rho").expect("rho").values().to_vec();
    mesh.insert_point_field(Field::scalar("density", rho).expect("field"))
        .expect("insert");
    // The default scene's transfer function.
    let mapping = crate::internals::demo::default_mapping(&mesh).expect("mapping");
    let err = render(&Scene::new(&mesh, mapping), &cameras()[0], &options())
        .expect_err("refused")
        .to_string();
    assert!(err.contains("order") && err.contains("raycast"), "{err}");
}

/// Shared faces (rasterized once for both cells) and a linear point density: the image is
/// the per-pixel integral still.
#[test]
fn a_conforming_mesh_with_a_linear_density_is_the_per_pixel_integral() {
    let mut g = Grid::new(
        [4, 4, 4],
        GridGeometry::Uniform {
            origin: [0.1, 0.05, 0.0],
            spacing: [0.3, 0.3, 0.3],
        },
    )
    .expect("grid");
    let rho: Vec<f32> = g
        .points()
        .iter()
        .map(|p| (0.3 + p[0] * p[0] + 0.5 * p[1] + p[2] * p[1]) as f32)
        .collect();
    g.point_data
        .insert(Field::scalar("rho", rho).expect("field"));
    let (mesh, _) = g.to_tet_mesh().expect("tets");
    let (glow, tau) = ([0.8, 0.9, 1.0], 1.7);
    let mapping = Mapping::constant("rho", glow, tau).expect("mapping");
    for cam in cameras() {
        let (img, _) =
            render(&Scene::new(&mesh, mapping.clone()), &cam, &options()).expect("render");
        let depth = reference(&mesh, "rho", &cam);
        for (px, x) in img.pixels().iter().zip(&depth) {
            let a = 1.0 - (-tau * x).exp();
            assert!((f64::from(px[3]) - a).abs() <= 1e-6, "{px:?} {a}");
            assert!((f64::from(px[2]) - a / tau).abs() <= 1e-6, "{px:?} {a}");
        }
    }
}

/// The floating-point rasterizer (for vertices projected past 2¹⁴ pixels) gives the image
/// of the snapped one.
#[test]
fn both_rasterizers_give_the_image() {
    let mesh = overlapping();
    let mapping = Mapping::constant("rho", [1.0, 0.8, 0.6], 1.1).expect("mapping");
    let resolved = mapping.resolve(&mesh).expect("resolved");
    for cam in &cameras()[..2] {
        let n = (cam.width() * cam.height()) as usize;
        let (mut a, mut b) = (vec![[0.0f32; 4]; n], vec![[0.0f32; 4]; n]);
        for (px, snapping) in [(&mut a, true), (&mut b, false)] {
            super::additive_with(
                &mesh,
                &resolved.opacity,
                [1.0, 0.8, 0.6],
                1.1,
                cam,
                None,
                px,
                snapping,
            )
            .expect("draw");
        }
        let worst = a
            .iter()
            .zip(&b)
            .flat_map(|(x, y)| (0..4).map(move |k| (x[k] - y[k]).abs()))
            .fold(0.0f32, f32::max);
        assert!(worst <= 1e-6, "{worst}");
        assert!(a.iter().any(|p| p[3] > 0.1));
    }
}

/// A flow volume of the two-charge field (its cell density): the additive image is the
/// per-pixel integral over its cells, and its cells shuffled give the same bits.
#[test]
fn a_flow_volume_is_the_per_pixel_integral_in_any_order() {
    use tetvis_flow::volume::{flow_volume, FlowVolumeOptions, Seed};
    let seed = Seed::parse_disk("-0.3,0,0,1,0,0,0.1").expect("seed");
    let mut opts = FlowVolumeOptions::new(seed, 0.01);
    opts.dt = Some(0.0005);
    opts.seed_spacing = Some(0.05);
    let vol = flow_volume(&tetvis_flow::demo::TwoChargeBall, &opts).expect("volume");
    let mesh = vol.mesh().expect("mesh");
    assert!(mesh.num_cells() > 500);
    let (glow, tau) = ([3.0, 2.5, 2.0], 3.0);
    let mapping = Mapping::constant("density", glow, tau).expect("mapping");
    let bounds = mesh.bounds().expect("bounds");
    let cam = Camera::auto(&bounds, true, 40, 32).expect("camera");
    let (img, _) = render(&Scene::new(&mesh, mapping.clone()), &cam, &options()).expect("render");
    let depth = reference(&mesh, "density", &cam);
    for (px, x) in img.pixels().iter().zip(&depth) {
        let a = 1.0 - (-tau * x).exp();
        assert!((f64::from(px[3]) - a).abs() <= 1e-6, "{px:?} {a}");
    }
    let mut cells = mesh.cells().to_vec();
    cells.reverse();
    let third = cells.len() / 3;
    cells.rotate_left(third);
    let mut density: Vec<f32> = mesh
        .cell_data()
        .get("density")
        .expect("density")
        .values()
        .to_vec();
    density.reverse();
    density.rotate_left(third);
    let mut shuffled = TetMesh::new(mesh.points().to_vec(), cells).expect("mesh");
    shuffled
        .insert_cell_field(Field::scalar("density", density).expect("field"))
        .expect("insert");
    let scene = Scene::new(&shuffled, mapping).with_numbering(Numbering::AsGiven);
    let (again, _) = render(&scene, &cam, &options()).expect("render");
    assert!(again.pixels() == img.pixels());
}
