//! `tetvis lic`: the embedded field, grid and mesh inputs, the statistics, and bad input
//! (exit 2, one line, nothing written).

use std::path::{Path, PathBuf};

use crate::common::{stderr, stdout, tetvis};
use serde_json::Value;
use tetvis::mesh::io::{self, Dataset, WriteOptions};
use tetvis::mesh::{Field, Grid, GridGeometry};

/// A 9³ grid on [−1, 1]³ with the rotation `v` = (−y, x, 0), the scalar `s` = x, and `bad`,
/// the rotation with a NaN at point 5.
fn rotation_grid() -> Grid {
    let mut g = Grid::new(
        [9; 3],
        GridGeometry::Uniform {
            origin: [-1.0; 3],
            spacing: [0.25; 3],
        },
    )
    .expect("grid");
    let pts = g.points();
    let v: Vec<f32> = pts
        .iter()
        .flat_map(|p| [-p[1] as f32, p[0] as f32, 0.0])
        .collect();
    let mut bad = v.clone();
    bad[3 * 5 + 1] = f32::NAN;
    let s: Vec<f32> = pts.iter().map(|p| p[0] as f32).collect();
    g.point_data.insert(Field::new("v", 3, v).expect("v"));
    g.point_data.insert(Field::new("bad", 3, bad).expect("bad"));
    g.point_data.insert(Field::scalar("s", s).expect("s"));
    g
}

fn write_inputs(dir: &Path) -> (PathBuf, PathBuf) {
    let g = rotation_grid();
    let vti = dir.join("rot.vti");
    io::write_grid(&g, &vti, &WriteOptions::DEFAULT).expect("write rot.vti");
    let vtu = dir.join("rot.vtu");
    let (mesh, _) = g.to_tet_mesh().expect("tets");
    io::write(&mesh, &vtu, &WriteOptions::DEFAULT).expect("write rot.vtu");
    (vti, vtu)
}

fn read_grid(path: &Path) -> Grid {
    match io::read(path) {
        Ok(Dataset::Grid(g)) => g,
        Ok(_) => panic!("{} is not a grid", path.display()),
        Err(e) => panic!("cannot read {}: {e}", path.display()),
    }
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).expect("stats written");
    serde_json::from_str(&text).expect("stats are JSON")
}

fn run_ok(args: &[&str]) {
    let o = tetvis(args);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    assert_eq!(stdout(&o), "", "{args:?}: nothing on stdout");
}

#[test]
fn lic_of_the_embedded_field_writes_a_grid_with_lic_and_the_promised_stats() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("lic.vti");
    let stats = dir.path().join("stats.json");
    let (o, s) = (out.to_string_lossy(), stats.to_string_lossy());
    run_ok(&[
        "lic",
        "--grid",
        "12,10,8",
        "--method",
        "fast",
        "--weight",
        "magnitude",
        "-o",
        &o,
        "--stats-json",
        &s,
    ]);
    let g = read_grid(&out);
    assert_eq!(g.dims(), [12, 10, 8]);
    let lic = g.point_data.get("lic").expect("lic field");
    let hits = g.point_data.get("hits").expect("fast writes hits");
    assert_eq!(lic.num_tuples(), 960);
    assert!((0..960).all(|i| (0.0..1.0).contains(&lic.scalar_at(i))));
    assert!((0..960).all(|i| hits.scalar_at(i) >= 1.0));
    let v = json(&stats);
    assert_eq!(v["grid"], serde_json::json!([12, 10, 8]));
    assert_eq!(v["method"], "fast");
    for key in ["seconds", "mean_hits", "points_per_second"] {
        assert!(v[key].as_f64().is_some_and(|x| x > 0.0), "{key}: {v}");
    }
    for key in ["streamlines", "steps"] {
        assert!(v[key].as_u64().is_some_and(|x| x > 0), "{key}: {v}");
    }
}

#[test]
fn lic_of_a_grid_and_of_its_tetrahedra_agree_and_input_fields_convolve() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (vti, vtu) = write_inputs(dir.path());
    let a = dir.path().join("a.vti");
    let b = dir.path().join("b.vti");
    let c = dir.path().join("c.vtk");
    let (vti_s, vtu_s) = (vti.to_string_lossy(), vtu.to_string_lossy());
    let (a_s, b_s, c_s) = (
        a.to_string_lossy(),
        b.to_string_lossy(),
        c.to_string_lossy(),
    );
    run_ok(&["lic", &vti_s, "--vector", "v", "--length", "2v", "-o", &a_s]);
    run_ok(&[
        "lic", &vtu_s, "--vector", "v", "--grid", "9,9,9", "--length", "2v", "-o", &b_s,
    ]);
    let (ga, gb) = (read_grid(&a), read_grid(&b));
    assert_eq!(
        ga.dims(),
        [9; 3],
        "the default output grid is the input grid"
    );
    let (la, lb) = (
        ga.point_data.get("lic").expect("lic"),
        gb.point_data.get("lic").expect("lic"),
    );
    // The rotation is linear: the grid's trilinear and the tetrahedra's barycentric
    // interpolants both reproduce it, so the streamlines and the LIC agree (the noise is the
    // same: seeded by index on the same output grid).
    let worst = (0..la.num_tuples())
        .map(|i| (la.scalar_at(i) - lb.scalar_at(i)).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-4, "grid vs tets: {worst}");
    let inside = gb.point_data.get("inside").expect("inside");
    assert!((0..inside.num_tuples()).all(|i| inside.scalar_at(i) == 1.0));
    // The scalar x convolved along circles about z, written as legacy structured points.
    run_ok(&[
        "lic", &vti_s, "--vector", "v", "--input", "s", "--length", "1v", "-o", &c_s,
    ]);
    let gc = read_grid(&c);
    let lc = gc.point_data.get("lic").expect("lic");
    assert!((0..lc.num_tuples()).all(|i| (-1.0..=1.0).contains(&lc.scalar_at(i))));
}

#[test]
fn bad_lic_input_exits_2_with_one_line_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (vti, vtu) = write_inputs(dir.path());
    let (vti_s, vtu_s) = (vti.to_string_lossy(), vtu.to_string_lossy());
    let missing = dir
        .path()
        .join("nothing.vti")
        .to_string_lossy()
        .into_owned();
    let cases: [(&[&str], &str); 13] = [
        (&[&vti_s, "--vector", "nope"], "nope"),
        (&[&vti_s, "--vector", "s"], "s"),
        (&[&vti_s], "--vector"),
        (&[&vti_s, "--vector", "bad"], "5"),
        (&[&vti_s, "--vector", "v", "--grid", "1,8,8"], "2"),
        (
            &[&vti_s, "--vector", "v", "--grid", "2048,2048,1024"],
            "2^31",
        ),
        (&[&vti_s, "--vector", "v", "--length", "0"], "length"),
        (&[&vti_s, "--vector", "v", "--length", "-1v"], "length"),
        (
            &[&vtu_s, "--vector", "v", "--input", "s", "--grid", "9,9,9"],
            "input",
        ),
        (&[&vti_s, "--vector", "v", "--kernel", "gauss"], "gauss"),
        (&[&vti_s, "--vector", "v", "--integrator", "rk4:0"], "rk4"),
        (&[&missing, "--vector", "v"], "nothing.vti"),
        (&["--grid", "8,8,x"], "x"),
    ];
    for (i, (extra, needle)) in cases.iter().enumerate() {
        let out = dir.path().join(format!("out{i}.vti"));
        let out_s = out.to_string_lossy().into_owned();
        let mut args = vec!["lic", "-o", &out_s];
        args.extend_from_slice(extra);
        let o = tetvis(&args);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {e}");
        assert!(e.contains("error"), "{extra:?}: {e}");
        assert!(e.contains(needle), "{extra:?}: '{needle}' not in {e}");
        assert!(!out.exists(), "{extra:?}: {} was written", out.display());
    }
    // An output the grid writer does not know.
    let png = dir.path().join("lic.png");
    let o = tetvis(&["lic", "--grid", "4,4,4", "-o", &png.to_string_lossy()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(".vti"), "{}", stderr(&o));
    assert!(!png.exists());
}
