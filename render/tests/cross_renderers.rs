//! The three renderers that are exact for linear fields agree (issue 6): the face-sampled ray
//! caster, projected tetrahedra (exact exponential, orthographic) and scan conversion, on the
//! same mesh, mapping and camera, to an RMSE of at most 1e-4 of the maximum intensity, on
//! convex and non-convex meshes, orthographic and perspective; PT under perspective within
//! the bound its module documents.

use tetvis_render::internals::bench::meshes::{generate, Shape};
use tetvis_render::internals::bench::{
    add_constant_field, peer_mapping, MaterialChoice, CONSTANT_FIELD,
};
use tetvis_render::optics::Integration;
use tetvis_render::{
    render, Camera, CellSort, PtExp, PtSettings, RenderMethod, RenderOptions, ScanSettings, Scene,
};

/// RMSE over all four channels of every pixel, over the largest channel value of `a`.
fn rel_rmse(a: &[[f32; 4]], b: &[[f32; 4]]) -> f64 {
    let max = a
        .iter()
        .flatten()
        .map(|&v| f64::from(v).abs())
        .fold(0.0, f64::max);
    let ss: f64 = a
        .iter()
        .zip(b)
        .flat_map(|(p, q)| {
            p.iter()
                .zip(q)
                .map(|(x, y)| (f64::from(*x) - f64::from(*y)).powi(2))
        })
        .sum();
    (ss / (4 * a.len()) as f64).sqrt() / max.max(f64::MIN_POSITIVE)
}

fn frame(scene: &Scene<'_>, cam: &Camera, method: RenderMethod) -> Vec<[f32; 4]> {
    let (img, _) = render(
        scene,
        cam,
        &RenderOptions {
            method,
            min_transmittance: 0.0,
        },
    )
    .expect("render");
    img.pixels().to_vec()
}

#[test]
fn raycast_pt_and_scan_agree_on_convex_and_non_convex_meshes() {
    let scan = RenderMethod::ScanConvert(ScanSettings {
        integration: Integration::Exact,
        sort: CellSort::Mpvo,
        contours: Vec::new(),
    });
    let pt = RenderMethod::ProjectedTetrahedra(PtSettings {
        exp: PtExp::Exact,
        integration: Integration::Exact,
        sort: CellSort::Mpvo,
    });
    let mut worst = [0.0f64; 3];
    for shape in Shape::ALL {
        let mut mesh = generate(shape, 2500, 7).expect("mesh");
        add_constant_field(&mut mesh, "rho").expect("field");
        let bounds = mesh.bounds().expect("bounds");
        for material in [MaterialChoice::Transfer, MaterialChoice::Constant] {
            let field = match material {
                MaterialChoice::Transfer => "rho",
                MaterialChoice::Constant => CONSTANT_FIELD,
            };
            let scene = Scene::new(
                &mesh,
                peer_mapping(&mesh, field, material).expect("mapping"),
            );
            for perspective in [false, true] {
                let cam = Camera::auto(&bounds, perspective, 80, 60).expect("camera");
                let reference = frame(&scene, &cam, RenderMethod::RAYCAST_EXACT);
                let s = rel_rmse(&reference, &frame(&scene, &cam, scan.clone()));
                let p = rel_rmse(&reference, &frame(&scene, &cam, pt.clone()));
                let what = format!("{} {material:?} perspective={perspective}", shape.name());
                assert!(s <= 1e-4, "scan against the ray caster, {what}: {s:e}");
                if perspective {
                    // The bound `project`'s docs state for perspective views.
                    assert!(
                        p <= 1e-4,
                        "PT (perspective) against the ray caster, {what}: {p:e}"
                    );
                    worst[2] = worst[2].max(p);
                } else {
                    assert!(p <= 1e-4, "PT against the ray caster, {what}: {p:e}");
                    worst[1] = worst[1].max(p);
                }
                worst[0] = worst[0].max(s);
            }
        }
    }
    eprintln!(
        "worst RMSE / max against the ray caster: scan {:.2e}, PT orthographic {:.2e}, PT perspective {:.2e}",
        worst[0], worst[1], worst[2]
    );
}

/// A frame cache kept across frames (and moved to another mesh) changes no pixel.
#[test]
fn a_frame_cache_gives_the_images_of_fresh_frames() {
    let a = generate(Shape::Torus, 1500, 3).expect("mesh");
    let b = generate(Shape::Ball, 1500, 4).expect("mesh");
    let mut cache = tetvis_render::FrameCache::new();
    for mesh in [&a, &a, &b, &a] {
        let scene = Scene::new(
            mesh,
            peer_mapping(mesh, "rho", MaterialChoice::Transfer).expect("mapping"),
        );
        let cam = Camera::auto(&mesh.bounds().expect("bounds"), true, 40, 30).expect("camera");
        for method in [
            RenderMethod::ScanConvert(ScanSettings {
                integration: Integration::Exact,
                sort: CellSort::Mpvo,
                contours: Vec::new(),
            }),
            RenderMethod::ProjectedTetrahedra(PtSettings {
                exp: PtExp::Exact,
                integration: Integration::PsiTable,
                sort: CellSort::Centroid,
            }),
        ] {
            let options = RenderOptions {
                method,
                min_transmittance: 0.0,
            };
            let (fresh, _) = render(&scene, &cam, &options).expect("render");
            let (cached, _) =
                tetvis_render::render_with(&scene, &cam, &options, &mut cache).expect("render");
            assert!(fresh.pixels() == cached.pixels(), "{:?}", options.method);
        }
    }
}

/// Cells that interpenetrate (two overlapping tetrahedra and a third crossing both): the NNS
/// sort splits them, and the frame draws the split mesh with its interpolated field. Pure
/// emission does not depend on the order, so the image must equal the one drawn, unsplit,
/// in the centroid order, for both cell-projection methods.
#[test]
fn split_meshes_are_drawn_with_their_pieces() {
    use tetvis_mesh::{Field, TetMesh};
    let pts = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.3, 0.2, 0.25],
        [1.3, 0.35, 0.1],
        [0.2, 1.4, 0.3],
        [0.25, 0.3, 1.2],
        [-0.2, 0.4, 0.4],
        [1.1, 0.5, 0.6],
        [0.4, -0.3, 0.5],
        [0.5, 0.45, -0.4],
    ];
    let mut mesh =
        TetMesh::new(pts, vec![[0, 1, 2, 3], [4, 5, 6, 7], [8, 9, 10, 11]]).expect("mesh");
    let rho: Vec<f32> = mesh
        .points()
        .iter()
        .map(|p| (0.5 + p[0] + 0.5 * p[1] - 0.25 * p[2]) as f32)
        .collect();
    mesh.insert_point_field(Field::scalar("rho", rho).expect("field"))
        .expect("length");
    let scene = Scene::new(
        &mesh,
        tetvis_render::mapping::Mapping::constant("rho", [0.7, 0.4, 0.2], 0.0).expect("mapping"),
    );
    let cam = Camera::auto(&mesh.bounds().expect("bounds"), true, 48, 40).expect("camera");
    for (name, method) in [
        (
            "scan",
            RenderMethod::ScanConvert(ScanSettings {
                integration: Integration::Exact,
                sort: CellSort::Nns,
                contours: Vec::new(),
            }),
        ),
        (
            "pt",
            RenderMethod::ProjectedTetrahedra(PtSettings {
                exp: PtExp::Exact,
                integration: Integration::Exact,
                sort: CellSort::Nns,
            }),
        ),
    ] {
        let (split, stats) = render(
            &scene,
            &cam,
            &RenderOptions {
                method: method.clone(),
                min_transmittance: 0.0,
            },
        )
        .expect("render");
        let so = stats.sort.expect("sort stats");
        assert!(so.split_cells >= 2 && so.cells_drawn > 3, "{name}: {so:?}");
        let unsplit = match method {
            RenderMethod::ScanConvert(ScanSettings { integration, .. }) => {
                RenderMethod::ScanConvert(ScanSettings {
                    integration,
                    sort: CellSort::Centroid,
                    contours: Vec::new(),
                })
            }
            _ => RenderMethod::ProjectedTetrahedra(PtSettings {
                exp: PtExp::Exact,
                integration: Integration::Exact,
                sort: CellSort::Centroid,
            }),
        };
        let want = frame(&scene, &cam, unsplit);
        let r = rel_rmse(&want, split.pixels());
        let max = want
            .iter()
            .zip(split.pixels())
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0f32, f32::max);
        assert!(
            r <= 1e-5 && max <= 1e-4,
            "{name}: RMSE/max {r:e}, max {max:e}"
        );
    }
}
