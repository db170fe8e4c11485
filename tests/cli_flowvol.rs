//! `tetvis flowvol`: the embedded field, a grid input, frames, rendering with a surface, the
//! statistics, `tetvis render --method additive`, and bad input (exit 2, one line, nothing
//! written).

use std::path::Path;

use serde_json::Value;
use tetvis::mesh::io::{self, WriteOptions};
use tetvis::mesh::{Field, Grid, GridGeometry};

use crate::cli_render::{assert_refused, png_pixels};
use crate::common::{fixture, stderr, tetvis};

const DISK: &str = "-0.3,0,0,1,0,0,0.12";

fn run(args: &[&str]) {
    let o = tetvis(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("stats")).expect("json")
}

/// A uniform 5³ grid on [0, 2]³ with the uniform flow `v` = (0, 0, 1) and the scalar `s`.
fn uniform_flow(dir: &Path) -> String {
    let mut g = Grid::new(
        [5; 3],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [0.5; 3],
        },
    )
    .expect("grid");
    let n = g.num_points();
    let v: Vec<f32> = (0..n).flat_map(|_| [0.0, 0.0, 1.0]).collect();
    g.point_data.insert(Field::new("v", 3, v).expect("v"));
    g.point_data
        .insert(Field::scalar("s", vec![1.0; n]).expect("s"));
    let path = dir.join("uniform.vti");
    io::write_grid(&g, &path, &WriteOptions::DEFAULT).expect("write");
    path.display().to_string()
}

#[test]
fn the_embedded_field_gives_a_valid_mesh_with_its_statistics() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("flow.vtu");
    let stats = dir.path().join("stats.json");
    let (o, s) = (out.to_str().expect("utf-8"), stats.to_str().expect("utf-8"));
    run(&[
        "flowvol",
        "-q",
        "--seed-disk",
        DISK,
        "--time",
        "0.02",
        "--stats-json",
        s,
        "-o",
        o,
    ]);
    let j = json(&stats);
    for key in [
        "traces",
        "refinements",
        "cells",
        "seconds",
        "max_front_edge",
        "min_cell_volume",
    ] {
        assert!(j[key].is_number(), "{key}: {j}");
    }
    assert!(j["stopped"]["boundary"].is_number() && j["stopped"]["stagnation"].is_number());
    assert!(j["min_cell_volume"].as_f64().unwrap_or(0.0) > 0.0);
    let info = tetvis(&["info", o]);
    let text = crate::common::stdout(&info);
    assert!(text.contains("valid"), "{text}");
    assert!(text.contains("density") && text.contains("release") && text.contains("age"));
    assert!(text.contains(&format!("{} tetra", j["cells"])), "{text}");
}

#[test]
fn a_uniform_grid_flow_sweeps_the_closed_form_volume_and_frames_are_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let grid = uniform_flow(dir.path());
    let pattern = dir.path().join("f_%03d.vtu");
    let stats = dir.path().join("stats.json");
    run(&[
        "flowvol",
        "-q",
        &grid,
        "--vector",
        "v",
        "--seed-polygon",
        "0.5,0.5,0.25;1.5,0.5,0.25;1.5,1.5,0.25;0.5,1.5,0.25",
        "--time",
        "1",
        "--frames",
        "4",
        "--stats-json",
        stats.to_str().expect("utf-8"),
        "-o",
        pattern.to_str().expect("utf-8"),
    ]);
    for k in 0..4 {
        assert!(
            dir.path().join(format!("f_{k:03}.vtu")).exists(),
            "frame {k}"
        );
    }
    assert!(!dir.path().join("f_004.vtu").exists());
    // The state at T: area 1 × speed 1 × T 1, density 1 everywhere.
    let last = io::read(&dir.path().join("f_003.vtu")).expect("read");
    let (mesh, _) = tetvis::mesh::TetMesh::from_dataset(last).expect("tets");
    let total: f64 = (0..mesh.num_cells())
        .map(|c| mesh.cell_volume(tetvis::mesh::CellId(c as u32)))
        .sum();
    assert!((total - 1.0).abs() < 1e-6, "{total}");
    let rho = mesh.cell_data().get("density").expect("density").values();
    assert!(rho.iter().all(|&d| (d - 1.0).abs() < 1e-5));
    assert_eq!(json(&stats)["refinements"], 0);
}

/// `flowvol --render` draws the state at T as `tetvis render --method additive` draws the
/// mesh `flowvol` writes: the same camera (framing the state at T), material and surface.
#[test]
fn rendered_frames_with_a_surface_and_additive_render_agree() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cubes = fixture("surfaces/cubes.obj");
    let cubes = cubes.to_str().expect("utf-8");
    let look = [
        "--size",
        "64x48",
        "--glow",
        "4,3.6,3.2",
        "--absorb",
        "4",
        "--surface",
        cubes,
    ];
    let flow = ["flowvol", "-q", "--seed-disk", DISK, "--time", "0.02"];
    let png = dir.path().join("smoke_%02d.png");
    let frames = [
        "--frames",
        "2",
        "--render",
        "-o",
        png.to_str().expect("utf-8"),
    ];
    run(&[&flow[..], &frames, &look].concat());
    assert!(dir.path().join("smoke_00.png").exists());
    let vtu = dir.path().join("flow.vtu");
    let v = vtu.to_str().expect("utf-8");
    run(&[&flow[..], &["-o", v]].concat());
    let img = dir.path().join("a.png");
    let additive = [
        "render", "-q", v, "--field", "density", "--method", "additive",
    ];
    run(&[&additive[..], &look, &["-o", img.to_str().expect("utf-8")]].concat());
    let (w, h, last) = png_pixels(&dir.path().join("smoke_01.png"));
    let (w2, h2, same) = png_pixels(&img);
    assert_eq!((w, h), (w2, h2));
    let worst = last.iter().zip(&same).map(|(a, b)| a.abs_diff(*b)).max();
    assert!(worst <= Some(1), "{worst:?}");
    assert!(
        last.iter().any(|&b| b > 20),
        "the frame shows the smoke or the cubes"
    );
    // Coloured smoke is refused, with the reason.
    let refused = dir.path().join("no.png");
    let tf = fixture("render/presets/lic_smoke.json");
    let r = refused.to_str().expect("utf-8");
    let o = tetvis(
        &[
            &additive[..],
            &["--tf", tf.to_str().expect("utf-8"), "-o", r],
        ]
        .concat(),
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("order"), "{}", stderr(&o));
    assert!(!refused.exists());
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let grid = uniform_flow(dir.path());
    let out = dir.path().join("never.vtu");
    let o = out.to_str().expect("utf-8");
    let base = |extra: &[&'static str]| -> Vec<String> {
        let mut v: Vec<String> = ["flowvol", "-q"].iter().map(|s| (*s).to_string()).collect();
        v.extend(extra.iter().map(|s| (*s).to_string()));
        v.push("-o".into());
        v.push(o.to_string());
        v
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        // A seed point outside the domain names the point.
        (
            base(&["--seed-disk", "0.9,0,0,1,0,0,0.5", "--time", "0.02"]),
            "outside",
        ),
        (
            base(&["--seed-polygon", "0,0,0;0.1,0.1,0.1", "--time", "0.02"]),
            "at least 3",
        ),
        (
            base(&[
                "--seed-polygon",
                "0,0,0;0.1,0.1,0.1;0.2,0.2,0.2",
                "--time",
                "0.02",
            ]),
            "collinear",
        ),
        (base(&["--seed-disk", DISK, "--time", "0"]), "time T"),
        (
            base(&["--seed-disk", DISK, "--time", "0.02", "--dt", "-1"]),
            "Δt",
        ),
        (
            base(&["--seed-disk", DISK, "--time", "0.02", "--max-edge", "0.001"]),
            "seed spacing",
        ),
        (
            base(&["--seed-disk", DISK, "--time", "0.02", "--frames", "3"]),
            "pattern",
        ),
        (
            base(&["--seed-disk", DISK, "--time", "0.02", "--vector", "B"]),
            "E",
        ),
        (base(&["--time", "0.02"]), "seed"),
        (
            base(&[
                "--seed-disk",
                DISK,
                "--time",
                "0.02",
                "--surface",
                "cubes.obj",
            ]),
            "--render",
        ),
    ];
    for (args, needle) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_refused(&args, &out);
        let e = stderr(&tetvis(&args));
        assert!(e.contains(needle), "{args:?}: {e}");
    }
    // A missing surface file is named before anything is built.
    let png = dir.path().join("never.png");
    let p = png.to_str().expect("utf-8");
    let args = [
        "flowvol",
        "-q",
        "--seed-disk",
        DISK,
        "--time",
        "0.02",
        "--render",
        "--surface",
        "nope.obj",
        "-o",
        p,
    ];
    assert_refused(&args, &png);
    assert!(stderr(&tetvis(&args)).contains("nope.obj"));
    // A missing field, and one that is not a 3-vector.
    for (field, needle) in [("nope", "no point field"), ("s", "3")] {
        let args = [
            "flowvol",
            "-q",
            grid.as_str(),
            "--vector",
            field,
            "--seed-disk",
            "1,1,0.5,0,0,1,0.2",
            "--time",
            "0.5",
            "-o",
            o,
        ];
        assert_refused(&args, &out);
        let e = stderr(&tetvis(&args));
        assert!(e.contains(needle), "{e}");
    }
}
