//! Golden tests of the `tetvis` command line on the committed fixtures.

use std::path::Path;
use std::process::Command;

use crate::common::{fixture, stderr, stdout, tetvis};

fn info_json(path: &Path) -> serde_json::Value {
    let o = tetvis(&["info", "--json", "-q", &path.to_string_lossy()]);
    assert_eq!(o.status.code(), Some(0), "info failed: {}", stderr(&o));
    match serde_json::from_str(&stdout(&o)) {
        Ok(v) => v,
        Err(e) => panic!("info --json printed no JSON ({e}): {}", stdout(&o)),
    }
}

fn field<'a>(v: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    let fields = v["fields"]
        .as_array()
        .map(Vec::as_slice)
        .unwrap_or_default();
    match fields.iter().find(|f| f["name"] == name) {
        Some(f) => f,
        None => panic!("no field {name} in {v}"),
    }
}

#[test]
fn info_json_reports_the_two_tet_fixture_exactly() {
    let v = info_json(&fixture("core/two_tets.vtk"));
    assert_eq!(v["points"], 5);
    assert_eq!(v["cells"], 2);
    assert_eq!(v["input_cells"]["tetra"], 2);
    assert_eq!(
        v["bounds"],
        serde_json::json!([0.0, 0.0, 0.0, 1.0, 1.0, 1.0])
    );
    assert_eq!(v["boundary_faces"], 6);
    assert_eq!(v["valid"], true);
    assert_eq!(v["reoriented_cells"], 1);
    assert!(v["seconds"].as_f64().is_some_and(|s| s >= 0.0));
    let t = field(&v, "temperature");
    assert_eq!(
        (t["association"].as_str(), t["components"].as_u64()),
        (Some("point"), Some(1))
    );
    assert_eq!(
        (t["min"].as_f64(), t["max"].as_f64()),
        (Some(0.0), Some(4.0))
    );
    let u = field(&v, "velocity");
    assert_eq!(u["components"], 3);
    assert_eq!(u["min"].as_f64(), Some(0.0));
    assert!((u["max"].as_f64().unwrap_or(0.0) - 3f64.sqrt()).abs() < 1e-6);
    let r = field(&v, "region");
    assert_eq!(
        (
            r["association"].as_str(),
            r["min"].as_f64(),
            r["max"].as_f64()
        ),
        (Some("cell"), Some(7.0), Some(8.0))
    );
}

#[test]
fn info_text_names_what_it_found() {
    let o = tetvis(&["info", &fixture("core/two_tets.vtk").to_string_lossy()]);
    assert_eq!(o.status.code(), Some(0));
    let s = stdout(&o);
    for want in [
        "points          5",
        "tetrahedra      2",
        "boundary faces  6",
        "temperature",
        "valid",
    ] {
        assert!(s.contains(want), "missing {want:?} in\n{s}");
    }
}

#[test]
fn bad_input_and_usage_exit_with_2_and_a_clear_message() {
    let dir = tempfile::tempdir().ok();
    let dir = dir
        .as_ref()
        .map_or_else(std::env::temp_dir, |d| d.path().to_path_buf());
    let garbage = dir.join("garbage.vtk");
    std::fs::write(&garbage, "# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1000000000000 double\n")
        .ok();
    let zero = dir.join("zero.vtk");
    #[cfg(unix)]
    let _ = std::os::unix::fs::symlink("/dev/zero", &zero);
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["info".into(), "/no/such/file.vtu".into()],
            "/no/such/file.vtu",
        ),
        (
            vec!["info".into(), "mesh.unknownext".into()],
            "unknown mesh format",
        ),
        (
            vec!["info".into(), garbage.to_string_lossy().into()],
            "garbage.vtk",
        ),
        (vec!["info".into()], "FILE"),
        (
            vec!["info".into(), dir.to_string_lossy().into()],
            "unknown mesh format",
        ),
        (vec!["frobnicate".into()], "frobnicate"),
        (
            vec![
                "convert".into(),
                fixture("core/two_tets.vtk").to_string_lossy().into(),
                "out.png".into(),
            ],
            ".vtu",
        ),
        (
            vec![
                "info".into(),
                "--q".into(),
                "q.bin".into(),
                fixture("core/two_tets.vtk").to_string_lossy().into(),
            ],
            "PLOT3D",
        ),
    ];
    #[cfg(unix)]
    let cases = {
        let mut c = cases;
        c.push((
            vec!["info".into(), zero.to_string_lossy().into()],
            "not a regular file",
        ));
        c
    };
    for (args, msg) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = tetvis(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(msg),
            "{args:?}: message {:?} lacks {msg:?}",
            stderr(&o)
        );
    }
    assert_eq!(tetvis(&["--help"]).status.code(), Some(0));
}

#[test]
fn validate_exits_1_on_a_flat_cell_and_0_on_a_good_mesh() {
    let o = tetvis(&[
        "validate",
        "-q",
        &fixture("core/flat_tet.vtk").to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stdout(&o).contains("1 degenerate cells"), "{}", stdout(&o));
    assert!(
        stdout(&o).contains("cell 1 has zero volume"),
        "{}",
        stdout(&o)
    );
    let o = tetvis(&[
        "validate",
        "-q",
        &fixture("core/two_tets.vtk").to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
}

/// `got` (the `info --json` of a converted file) has `want`'s points, cells, bounds, boundary,
/// validity and fields (association, components, range).
fn assert_same_mesh_and_fields(want: &serde_json::Value, got: &serde_json::Value, name: &str) {
    for key in ["points", "cells", "bounds", "boundary_faces", "valid"] {
        assert_eq!(got[key], want[key], "{name}: {key}");
    }
    for f in want["fields"]
        .as_array()
        .map(Vec::as_slice)
        .unwrap_or_default()
    {
        let g = field(got, f["name"].as_str().unwrap_or_default());
        for key in ["association", "components", "min", "max"] {
            assert_eq!(g[key], f[key], "{name}: field {} {key}", f["name"]);
        }
    }
}

#[test]
fn convert_round_trips_every_output_format_with_all_fields(
) -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let src = fixture("core/two_tets.vtk");
    let want = info_json(&src);
    for (name, ascii) in [
        ("a.vtu", false),
        ("b.vtu", true),
        ("c.msh", false),
        ("d.msh", true),
        ("e.vtk", false),
        ("f.vtk", true),
    ] {
        let out = dir.path().join(name);
        let mut args = vec!["convert", "-q"];
        let (s, o) = (src.to_string_lossy(), out.to_string_lossy());
        args.push(&s);
        args.push(&o);
        if ascii {
            args.push("--ascii");
        }
        let r = tetvis(&args);
        assert_eq!(r.status.code(), Some(0), "{name}: {}", stderr(&r));
        let got = info_json(&out);
        assert_same_mesh_and_fields(&want, &got, name);
        // Written cells are already positive: nothing to re-orient on the way back.
        assert_eq!(got["reoriented_cells"], 0, "{name}");
    }
    Ok(())
}

#[test]
fn a_failed_convert_leaves_the_existing_output_alone() -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let out = dir.path().join("keep.vtu");
    std::fs::write(&out, b"precious")?;
    let bad = dir.path().join("bad.vtk");
    std::fs::write(
        &bad,
        b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 double\n0 0\n",
    )?;
    let r = tetvis(&[
        "convert",
        "-q",
        &bad.to_string_lossy(),
        &out.to_string_lossy(),
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert_eq!(std::fs::read(&out)?, b"precious");
    let r = tetvis(&[
        "convert",
        "-q",
        &fixture("core/two_tets.vtk").to_string_lossy(),
        "/no/such/dir/x.vtu",
    ]);
    assert_eq!(r.status.code(), Some(2));
    assert!(stderr(&r).contains("/no/such/dir/x.vtu"), "{}", stderr(&r));
    assert_eq!(
        std::fs::read_dir(dir.path())?.count(),
        2,
        "temporary files left behind"
    );
    Ok(())
}

#[test]
fn a_closed_stdout_pipe_is_not_a_crash() -> Result<(), Box<dyn std::error::Error>> {
    // `tetvis info x | head -0`: the reader goes away before tetvis prints (tetvis prints
    // once, after reading), so the write fails with a broken pipe. It must not panic.
    let mut child = Command::new(env!("CARGO_BIN_EXE_tetvis"))
        .args([
            "info",
            "-q",
            &fixture("core/two_tets.vtk").to_string_lossy(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()?;
    drop(child.stdout.take());
    let out = child.wait_with_output()?;
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(())
}

#[test]
fn convert_keeps_a_grid_a_grid_in_vti_vtr_and_vtk_and_tetrahedralizes_it_in_vtu(
) -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let src = fixture("vti/image_appended_raw.vti");
    let want = info_json(&src);
    assert_eq!(want["grid"]["kind"], "uniform");
    assert_eq!(want["grid"]["dims"], serde_json::json!([4, 3, 2]));
    assert_eq!(want["cells"], 6 * 3 * 2);
    for (name, ascii, grid) in [
        ("a.vtk", false, true),
        ("b.vtk", true, true),
        ("c.vti", false, true),
        ("d.vti", true, true),
        ("e.vtr", false, true),
        ("f.vtu", false, false),
    ] {
        let out = dir.path().join(name);
        let (s, o) = (src.to_string_lossy(), out.to_string_lossy());
        let mut args = vec!["convert", "-q", &s, &o];
        if ascii {
            args.push("--ascii");
        }
        let r = tetvis(&args);
        assert_eq!(r.status.code(), Some(0), "{name}: {}", stderr(&r));
        let got = info_json(&out);
        if grid {
            let kind = if name.ends_with(".vtr") {
                "rectilinear"
            } else {
                "uniform"
            };
            assert_eq!(got["grid"]["kind"], kind, "{name}");
            assert_eq!(got["grid"]["dims"], want["grid"]["dims"], "{name}");
        } else {
            assert!(got["grid"].is_null(), "{name}: {}", got["grid"]);
            // 6 tetrahedra per hexahedron.
            assert_eq!(got["input_cells"]["tetra"], 6 * 3 * 2, "{name}");
        }
        assert_same_mesh_and_fields(&want, &got, name);
    }
    let legacy = std::fs::read(dir.path().join("b.vtk"))?;
    assert!(
        String::from_utf8_lossy(&legacy).contains("DATASET STRUCTURED_POINTS\nDIMENSIONS 4 3 2\n")
    );
    Ok(())
}

#[test]
fn convert_refuses_what_a_vti_cannot_hold_with_exit_2_and_writes_nothing(
) -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    let cases = [
        (
            "vti/rect_appended_zlib.vtr",
            "r.vti",
            "this grid is rectilinear",
        ),
        ("legacy/sg_ascii.vtk", "s.vti", "this grid is curvilinear"),
        ("legacy/sg_ascii.vtk", "s.vtr", "this grid is curvilinear"),
        (
            "core/two_tets.vtk",
            "t.vti",
            "this input is an unstructured mesh",
        ),
    ];
    for (src, name, msg) in cases {
        let out = dir.path().join(name);
        let r = tetvis(&[
            "convert",
            "-q",
            &fixture(src).to_string_lossy(),
            &out.to_string_lossy(),
        ]);
        assert_eq!(r.status.code(), Some(2), "{src} → {name}: {}", stderr(&r));
        assert!(stderr(&r).contains(msg), "{src} → {name}: {}", stderr(&r));
        assert_eq!(stderr(&r).lines().count(), 1, "{}", stderr(&r));
    }
    assert_eq!(
        std::fs::read_dir(dir.path())?.count(),
        0,
        "something was written"
    );
    Ok(())
}

#[test]
fn curvilinear_grids_convert_to_legacy_structured_grids_with_their_blanking(
) -> Result<(), Box<dyn std::error::Error>> {
    let dir = tempfile::tempdir()?;
    // The PLOT3D grid blanks a point (IBLANK 0): the legacy file keeps it blanked, so the
    // same cells are left out of the tetrahedra.
    for (src, name) in [
        ("legacy/sg_binary.vtk", "sg.vtk"),
        ("misc/tiny_bexyz.bin", "blanked.vtk"),
    ] {
        let src = fixture(src);
        let out = dir.path().join(name);
        let r = tetvis(&[
            "convert",
            "-q",
            &src.to_string_lossy(),
            &out.to_string_lossy(),
        ]);
        assert_eq!(r.status.code(), Some(0), "{}", stderr(&r));
        let (want, got) = (info_json(&src), info_json(&out));
        assert_eq!(got["grid"], want["grid"], "{name}");
        assert_eq!(got["grid"]["kind"], "curvilinear", "{name}");
        assert_same_mesh_and_fields(&want, &got, name);
    }
    Ok(())
}
