//! Tests of `tetvis render --method pt|scan`: the closed-form slab through both cell-projection
//! methods and every sort, the stats JSON's sort keys, contour flags, and bad input (exit 2,
//! nothing written).

use tetvis::mesh::io::{self, WriteOptions};
use tetvis::mesh::{Field, Grid, GridGeometry};

mod common;

use common::{fixture, stderr, stdout, tetvis};

/// A slab [0,2]×[0,2]×[0,1] of a uniform grid's tetrahedra with constant `rho` and `f = x + y
/// + z`.
fn slab(dir: &std::path::Path) -> String {
    let g = Grid::new(
        [3, 3, 2],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [1.0; 3],
        },
    )
    .expect("grid");
    let (mut mesh, _) = g.to_tet_mesh().expect("tets");
    let rho = vec![0.5f32; mesh.num_points()];
    let f: Vec<f32> = mesh
        .points()
        .iter()
        .map(|p| (p[0] + p[1] + p[2]) as f32)
        .collect();
    mesh.insert_point_field(Field::scalar("rho", rho).expect("field"))
        .expect("length");
    mesh.insert_point_field(Field::scalar("f", f).expect("field"))
        .expect("length");
    let path = dir.join("slab.vtu");
    io::write(&mesh, &path, &WriteOptions::DEFAULT).expect("write");
    path.display().to_string()
}

/// The slab seen straight down z, orthographic, glow 0.6,0.3,0.9, absorb 1.5, as EXR.
fn args<'a>(mesh: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "render",
        mesh,
        "--field",
        "rho",
        "--glow",
        "0.6,0.3,0.9",
        "--absorb",
        "1.5",
        "--eye",
        "1,1,5",
        "--look-at",
        "1,1,0",
        "--ortho",
        "1.6",
        "--size",
        "8x8",
    ];
    a.extend_from_slice(extra);
    a.extend_from_slice(&["-o", out]);
    a
}

#[test]
fn both_methods_and_every_sort_give_the_closed_form_slab() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let t = (-1.5f64 * 0.5).exp();
    for method in ["pt", "scan"] {
        for sort in ["mpvo", "centroid", "nns"] {
            let out = dir.path().join(format!("{method}-{sort}.exr"));
            let stats = dir.path().join(format!("{method}-{sort}.json"));
            let o = tetvis(&args(
                &mesh,
                out.to_str().expect("utf-8"),
                &[
                    "--method",
                    method,
                    "--sort",
                    sort,
                    "--stats-json",
                    stats.to_str().expect("utf-8"),
                ],
            ));
            assert!(o.status.success(), "{method} {sort}: {}", stderr(&o));
            let (_, _, px) = tetvis::render::image::Image::read_exr(&out).expect("exr");
            for p in &px {
                for (k, &c) in [0.6f64, 0.3, 0.9].iter().enumerate() {
                    let want = c / 1.5 * (1.0 - t);
                    assert!(
                        (f64::from(p[k]) - want).abs() <= 1e-5,
                        "{method} {sort}: {p:?} vs {want}"
                    );
                }
                assert!((f64::from(p[3]) - (1.0 - t)).abs() <= 1e-5);
            }
            let j: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats"))
                    .expect("json");
            assert!(j["sort_seconds"].as_f64().is_some_and(|s| s >= 0.0));
            assert_eq!(j["sort_exact"].as_bool(), Some(sort != "centroid"), "{j}");
            assert!(j["seconds"].as_f64() >= j["sort_seconds"].as_f64());
            assert_eq!(j["sort"]["method"], sort);
            assert!(j["sort"]["fragments"].as_u64().is_some_and(|f| f >= 64));
        }
    }
}

#[test]
fn the_default_scene_renders_with_pt_and_scan() {
    let dir = tempfile::tempdir().expect("temp dir");
    for method in ["pt", "scan"] {
        let out = dir.path().join(format!("{method}.png"));
        let o = tetvis(&[
            "-q",
            "render",
            "--method",
            method,
            "--size",
            "48x32",
            "-o",
            out.to_str().expect("utf-8"),
        ]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        assert!(out.exists());
        assert!(stdout(&o).is_empty(), "{method}: stdout {}", stdout(&o));
    }
}

#[test]
fn a_paraview_preset_renders_with_pt_table_and_linear() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let preset = fixture("render/presets/cool_to_warm.json");
    for exp in ["exact", "table:256", "linear"] {
        let out = dir.path().join(format!("pt-{exp}.png").replace(':', "-"));
        let o = tetvis(&[
            "render",
            &mesh,
            "--field",
            "rho",
            "--tf",
            preset.to_str().expect("utf-8"),
            "--method",
            "pt",
            "--pt-exp",
            exp,
            "--size",
            "16x16",
            "-o",
            out.to_str().expect("utf-8"),
        ]);
        assert!(o.status.success(), "{exp}: {}", stderr(&o));
        assert!(out.exists());
    }
}

#[test]
fn contours_render_with_scan() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let out = dir.path().join("c.exr");
    let o = tetvis(&args(
        &mesh,
        out.to_str().expect("utf-8"),
        &[
            "--method",
            "scan",
            "--contour",
            "f=2.5,3",
            "--contour-opacity",
            "0.25",
            "--contour-color",
            "rho",
        ],
    ));
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn bad_cell_projection_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let out = dir.path().join("x.png");
    let o_s = out.to_str().expect("utf-8");
    for extra in [
        vec!["--method", "pt", "--pt-exp", "cubic"],
        vec!["--method", "pt", "--pt-exp", "table:1"],
        vec!["--method", "pt", "--pt-exp", "table:x"],
        vec!["--method", "pt", "--sort", "bubble"],
        vec!["--method", "raycast", "--contour", "f=1"],
        vec!["--method", "scan", "--contour", "f"],
        vec!["--method", "scan", "--contour", "f=1,nan"],
        vec!["--method", "scan", "--contour", "=1"],
        vec!["--method", "scan", "--contour", "nope=1"],
        vec![
            "--method",
            "scan",
            "--contour",
            "f=1",
            "--contour-opacity",
            "1.5",
        ],
        vec![
            "--method",
            "scan",
            "--contour",
            "f=1",
            "--contour-color",
            "nope",
        ],
        vec!["--method", "scan", "--contour-opacity", "0.5"],
        // The eye inside the slab: cell projection needs every cell in front of the eye.
        vec!["--method", "pt", "--eye", "1,1,0.5", "--look-at", "1,1,0"],
    ] {
        let mut a: Vec<&str> = args(&mesh, o_s, &extra);
        if extra.contains(&"--eye") {
            // Replace the orthographic slab camera with the perspective one given.
            let k = a.iter().position(|&x| x == "--ortho").expect("ortho");
            a.drain(k..k + 2);
            let k = a.iter().position(|&x| x == "--eye").expect("eye");
            a.drain(k..k + 4);
        }
        let o = tetvis(&a);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(
            stderr(&o).starts_with("error: "),
            "{extra:?}: {}",
            stderr(&o)
        );
        assert!(!out.exists(), "{extra:?} left a file");
    }
}
