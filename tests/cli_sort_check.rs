//! Tests of `tetvis sort-check`: a correct order (exit 0), wrong ones (exit 1) and bad input
//! (exit 2), on meshes written by the test and on `fixtures/core/two_tets.vtk`.

use std::path::{Path, PathBuf};

use tetvis::mesh::io::{self, WriteOptions};
use tetvis::mesh::TetMesh;

use crate::common::{fixture, stderr, stdout, tetvis};

/// Seen from (0.3, 0.3, 10): cell 0 and its neighbour 1 (sharing the face x + y + z = 1)
/// lie under cell 2, a long thin cell whose far apex puts its centroid the farthest, so the
/// centroid-depth order draws it first although it hides cell 0.
fn non_convex_mesh(dir: &Path) -> PathBuf {
    let unit = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut points = vec![[0.0; 3]];
    points.extend(unit);
    points.push([1.0; 3]);
    // The base of cell 2: the unit corner at height 3, doubled and moved by -1/2.
    points.push([-0.5, -0.5, 3.0]);
    points.extend(
        unit.map(|e| [2.0 * e[0] - 0.5, 2.0 * e[1] - 0.5, 3.0])
            .into_iter()
            .take(2),
    );
    points.push([40.0, 0.2, 3.5]);
    let cells = vec![[0, 1, 2, 3], [1, 2, 3, 4], [5, 6, 7, 8]];
    let mesh = TetMesh::new(points, cells).expect("a valid mesh");
    let path = dir.join("three.vtu");
    io::write(&mesh, &path, &WriteOptions::DEFAULT).expect("write the mesh");
    path
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write a file");
    p.display().to_string()
}

const EYE: &str = "--eye=0.3,0.3,10";

#[test]
fn a_correct_order_passes() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mesh = non_convex_mesh(dir.path());
    let mesh = mesh.to_str().expect("utf-8 path");
    let order = write(dir.path(), "ok.txt", "# back to front\n0\n\n1\n  2  \n");
    let o = tetvis(&["sort-check", mesh, &order, EYE, "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let out = stdout(&o);
    assert!(out.starts_with("ok: "), "{out}");
    assert!(out.contains("back-to-front visibility order"));
    assert!(out.contains("adjacent pairs: 1"), "{out}");
    assert!(out.contains("rays: 1000"), "{out}");
    // Reversed, it is a front-to-back order.
    let reversed = write(dir.path(), "ftb.txt", "2\n1\n0\n");
    let o = tetvis(&[
        "sort-check",
        mesh,
        &reversed,
        EYE,
        "--front-to-back",
        "--rays",
        "50",
        "--all-pairs",
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    // JSON.
    let o = tetvis(&["sort-check", mesh, &order, EYE, "--json", "--seed", "9"]);
    assert_eq!(o.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    assert_eq!(v["ok"], true);
    assert_eq!(v["adjacent_pairs"], 1);
    assert_eq!(v["violations"], 0);
    assert!(v["overlapping_pairs"].as_u64().expect("a count") >= 2);
    assert_eq!(v["violation"], serde_json::Value::Null);
    assert_eq!(v["view"]["kind"], "perspective");
}

#[test]
fn a_wrong_order_fails_with_the_pair() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mesh = non_convex_mesh(dir.path());
    let mesh = mesh.to_str().expect("utf-8 path");
    // The centroid-depth order: the front cell 2 is drawn first.
    let order = write(dir.path(), "centroid.txt", "2\n0\n1\n");
    let o = tetvis(&["sort-check", mesh, &order, EYE]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let out = stdout(&o);
    assert!(
        out.starts_with("violation: cell 2 is drawn before cell 0, but 2 hides 0 (overlap check"),
        "{out}"
    );
    assert!(out.contains("screen ("), "{out}");
    let o = tetvis(&["sort-check", mesh, &order, EYE, "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    assert_eq!(v["ok"], false);
    assert_eq!(v["violation"]["check"], "overlap");
    assert_eq!(v["violation"]["drawn_first"], 2);
    assert_eq!(v["violation"]["front"], 2);
    assert_eq!(v["violation"]["intersecting"], false);
    assert_eq!(v["violation"]["witness"].as_array().map(Vec::len), Some(3));
    // Two cells sharing a face, the wrong way round for an eye on cell 1's side.
    let two = fixture("core/two_tets.vtk");
    let two = two.to_str().expect("utf-8 path");
    let order = write(dir.path(), "two.txt", "1\n0\n");
    let o = tetvis(&["sort-check", two, &order, "--eye", "2,2,2", "--quiet"]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("adjacent check"), "{}", stdout(&o));
    let order = write(dir.path(), "two_ok.txt", "0\n1\n");
    let o = tetvis(&["sort-check", two, &order, "--direction=-1,-1,-1", "--quiet"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
}

#[test]
fn bad_input_exits_2() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let mesh = non_convex_mesh(dir.path());
    let mesh = mesh.to_str().expect("utf-8 path");
    let ok = write(dir.path(), "ok.txt", "0\n1\n2\n");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![ok.clone(), EYE.into(), "--direction=0,0,1".into()],
            "cannot be used with",
        ),
        (vec![ok.clone()], "required"),
        (vec![ok.clone(), "--eye=1,2".into()], "three numbers"),
        (
            vec![ok.clone(), "--eye=1,x,2".into()],
            "'x' in '1,x,2' is not a number",
        ),
        (vec![ok.clone(), "--direction=0,0,0".into()], "zero vector"),
        (
            vec![write(dir.path(), "bad.txt", "0\n1\nfoo\n"), EYE.into()],
            "bad.txt:3: \"foo\" is not a cell index",
        ),
        (
            vec![write(dir.path(), "neg.txt", "0\n-1\n2\n"), EYE.into()],
            "neg.txt:2",
        ),
        (
            vec![write(dir.path(), "short.txt", "0\n1\n"), EYE.into()],
            "cell 2 is missing",
        ),
        (
            vec![write(dir.path(), "twice.txt", "0\n1\n1\n"), EYE.into()],
            "cell 1 appears twice",
        ),
        (
            vec![write(dir.path(), "range.txt", "0\n1\n7\n"), EYE.into()],
            "there are 3 cells",
        ),
        (
            vec![
                dir.path().join("none.txt").display().to_string(),
                EYE.into(),
            ],
            "cannot read the order",
        ),
    ];
    for (extra, want) in cases {
        let mut args = vec!["sort-check".to_string(), mesh.to_string()];
        args.extend(extra);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = tetvis(&refs);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(want), "{args:?}: {}", stderr(&o));
    }
    let missing = dir.path().join("missing.vtu");
    let o = tetvis(&["sort-check", missing.to_str().expect("utf-8"), &ok, EYE]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
