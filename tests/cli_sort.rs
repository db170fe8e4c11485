//! Tests of `tetvis sort`: orders that `tetvis sort-check` accepts, the report JSON, the mesh
//! written with `--mesh-out`, the lattice method on a grid file, and bad input (exit 2).

use tetvis::mesh::delaunay::{triangulate, Options};
use tetvis::mesh::io::{self, WriteOptions};
use tetvis::mesh::random::samples;
use tetvis::mesh::TetMesh;

use crate::common::{fixture, stderr, stdout, tetvis};

/// A Delaunay mesh of 400 random points with a through-hole carved along z (non-convex).
fn holed_mesh(dir: &std::path::Path) -> String {
    let m = triangulate(&samples::uniform(400, 5), &Options::DEFAULT)
        .expect("points")
        .mesh;
    let cells: Vec<[u32; 4]> = m
        .cells()
        .iter()
        .copied()
        .filter(|c| {
            let p = c.map(|v| m.points()[v as usize]);
            let x = (p[0][0] + p[1][0] + p[2][0] + p[3][0]) / 4.0 - 0.5;
            let y = (p[0][1] + p[1][1] + p[2][1] + p[3][1]) / 4.0 - 0.5;
            x * x + y * y > 0.06
        })
        .collect();
    let mesh = TetMesh::new(m.points().to_vec(), cells).expect("a subset of a valid mesh");
    let path = dir.join("holed.vtu");
    io::write(&mesh, &path, &WriteOptions::DEFAULT).expect("write");
    path.display().to_string()
}

#[test]
fn orders_pass_sort_check_and_the_report_has_its_keys() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = holed_mesh(dir.path());
    let order = dir.path().join("order.txt").display().to_string();
    let report = dir.path().join("report.json").display().to_string();
    for view in [
        vec!["--eye", "0.5,-2,0.8"],
        vec!["--eye=0.5,0.5,0.5"],
        vec!["--direction", "-0.3,1,0.2"],
        vec!["--eye", "0.5,-2,0.8", "--front-to-back"],
    ] {
        let mut args = vec!["sort", "-q", mesh.as_str(), "-o", order.as_str()];
        args.extend(&view);
        args.extend(["--report-json", report.as_str()]);
        let o = tetvis(&args);
        assert_eq!(o.status.code(), Some(0), "{view:?}: {}", stderr(&o));
        assert!(stdout(&o).contains("mpvo (exact)"), "{}", stdout(&o));
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
        for key in [
            "method",
            "exact",
            "cells",
            "constraints",
            "cycles",
            "split_cells",
            "seconds",
        ] {
            assert!(json.get(key).is_some(), "{key} missing in {json}");
        }
        assert_eq!(json["exact"], true);
        let mut check = vec!["sort-check", "-q", mesh.as_str(), order.as_str()];
        check.extend(&view);
        let c = tetvis(&check);
        assert_eq!(
            c.status.code(),
            Some(0),
            "{view:?}: {}{}",
            stdout(&c),
            stderr(&c)
        );
    }
    // Without -o the order goes to the standard output, one index per line.
    let o = tetvis(&["sort", "-q", mesh.as_str(), "--eye", "2,2,2"]);
    assert_eq!(o.status.code(), Some(0));
    let lines: Vec<u32> = stdout(&o)
        .lines()
        .map(|l| l.parse().expect("an index per line"))
        .collect();
    let mut sorted = lines.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..lines.len() as u32).collect::<Vec<_>>());
}

#[test]
fn the_centroid_order_is_reported_inexact_and_mesh_out_is_written() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = holed_mesh(dir.path());
    let order = dir.path().join("o.txt").display().to_string();
    let out = dir.path().join("same.vtu");
    let o = tetvis(&[
        "sort",
        "-q",
        &mesh,
        "--eye",
        "0.5,-2,0.8",
        "--method",
        "centroid",
        "-o",
        &order,
        "--mesh-out",
        out.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("NOT exact"), "{}", stdout(&o));
    // Nothing was split: the mesh written is the input.
    let a = TetMesh::from_dataset(io::read(std::path::Path::new(&mesh)).expect("read"))
        .expect("mesh")
        .0;
    let b = TetMesh::from_dataset(io::read(&out).expect("read"))
        .expect("mesh")
        .0;
    assert_eq!(a.cells(), b.cells());
    assert_eq!(a.points(), b.points());
}

#[test]
fn the_lattice_method_sorts_grid_files_exactly() {
    let dir = tempfile::tempdir().expect("temp dir");
    let order = dir.path().join("o.txt").display().to_string();
    let grid = fixture("legacy/sp_ascii.vtk").display().to_string();
    for eye in ["0.3,5,-2", "1,1,1", "-4,0.5,0.5"] {
        let o = tetvis(&[
            "sort", "-q", &grid, "--eye", eye, "--method", "lattice", "-o", &order,
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        assert!(stdout(&o).contains("lattice (exact)"), "{}", stdout(&o));
        let c = tetvis(&["sort-check", "-q", &grid, &order, "--eye", eye]);
        assert_eq!(
            c.status.code(),
            Some(0),
            "{eye}: {}{}",
            stdout(&c),
            stderr(&c)
        );
    }
    // An unstructured mesh has no lattice.
    let o = tetvis(&[
        "sort",
        "-q",
        fixture("core/two_tets.vtk").to_str().expect("utf-8"),
        "--eye",
        "1,2,3",
        "--method",
        "lattice",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("structured grid"), "{}", stderr(&o));
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = fixture("core/two_tets.vtk").display().to_string();
    let missing = dir.path().join("missing.vtu").display().to_string();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![mesh.as_str()], "required"),
        (vec![mesh.as_str(), "--eye", "1,2"], "three numbers"),
        (vec![mesh.as_str(), "--eye", "1,nan,2"], "not finite"),
        (vec![mesh.as_str(), "--direction", "0,0,0"], "zero vector"),
        (
            vec![mesh.as_str(), "--eye", "1,2,3", "--direction", "1,0,0"],
            "cannot be used with",
        ),
        (vec![mesh.as_str(), "--eye", "1e300,0,0"], "overflow"),
        (
            vec![mesh.as_str(), "--eye", "1,2,3", "--method", "bsp"],
            "invalid value",
        ),
        (vec![missing.as_str(), "--eye", "1,2,3"], "missing.vtu"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["sort", "-q"];
        args.extend(&extra);
        let o = tetvis(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
    // The order file is written atomically: a failed write leaves nothing half-written.
    let o = tetvis(&[
        "sort",
        "-q",
        &mesh,
        "--eye",
        "1,2,3",
        "-o",
        "/nonexistent-dir/o.txt",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
