//! Tests of `tetvis render --surface`: the closed-form slab with a square in front of it,
//! inside it and behind it for every method, the stats JSON, and bad surfaces (exit 2,
//! nothing written).

use crate::cli_render::{assert_refused, slab, slab_args};
use crate::common::{stderr, tetvis};

/// An OBJ square [−1, 3]² at height `z` (two triangles) in `dir`.
fn square(dir: &std::path::Path, z: f64) -> String {
    let path = dir.join(format!("square_{z}.obj"));
    let text = format!("v -1 -1 {z}\nv 3 -1 {z}\nv 3 3 {z}\nv -1 3 {z}\nf 1 2 3\nf 1 3 4\n");
    std::fs::write(&path, text).expect("write obj");
    path.display().to_string()
}

/// The slab [0, 2]² × [0, 1] (glow 0.6,0.3,0.9, absorb 1.5, ρ = 0.5) seen straight down z
/// with a face-on square at height z_s in colour 0.9,0.7,0.2 over a red background (which
/// must not show): every pixel is E(L) + T(L)·colour with L = 1 − clamp(z_s, 0, 1), A = 1.
#[test]
fn a_surface_in_front_inside_and_behind_the_slab_gives_the_closed_form() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let colour = [0.9f64, 0.7, 0.2];
    for z_s in [2.0, 0.25, -0.5] {
        let surface = square(dir.path(), z_s);
        let l = 1.0 - z_s.clamp(0.0, 1.0);
        let t = (-1.5 * 0.5 * l).exp();
        for method in ["raycast", "pt", "scan"] {
            let out = dir.path().join(format!("{method}_{z_s}.exr"));
            let stats = dir.path().join(format!("{method}_{z_s}.json"));
            let extra = [
                "--size",
                "8x8",
                "--method",
                method,
                "--integration",
                "exact",
                "--surface",
                &surface,
                "--surface-color",
                "0.9,0.7,0.2",
                "--background",
                "1,0,0",
                "--stats-json",
                stats.to_str().expect("utf-8"),
            ];
            let o = tetvis(&slab_args(&mesh, out.to_str().expect("utf-8"), &extra));
            assert!(o.status.success(), "{method} {z_s}: {}", stderr(&o));
            let (_, _, px) = tetvis::render::image::Image::read_exr(&out).expect("exr");
            for p in &px {
                for (k, &c) in [0.6f64, 0.3, 0.9].iter().enumerate() {
                    let want = c / 1.5 * (1.0 - t) + t * colour[k];
                    assert!(
                        (f64::from(p[k]) - want).abs() <= 1e-6,
                        "{method} z_s={z_s}: {p:?} vs {want}"
                    );
                }
                assert_eq!(p[3], 1.0);
            }
            let j: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats"))
                    .expect("json");
            assert_eq!(j["surface_pixels"], 64, "{j}");
            assert!(j["surface_seconds"].as_f64().is_some_and(|s| s >= 0.0));
        }
    }
}

/// Without `--surface` nothing changes: the stats say so.
#[test]
fn no_surface_reports_no_surface_pixels() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let out = dir.path().join("plain.png");
    let stats = dir.path().join("plain.json");
    let extra = [
        "--size",
        "4x4",
        "--stats-json",
        stats.to_str().expect("utf-8"),
    ];
    let o = tetvis(&slab_args(&mesh, out.to_str().expect("utf-8"), &extra));
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).expect("stats")).expect("json");
    assert_eq!(j["surface_pixels"], 0);
}

/// A missing file, a file without triangles, a bad colour, or a colour without a surface:
/// one `error:` line, exit 2, no image.
#[test]
fn bad_surfaces_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let good = square(dir.path(), 0.5);
    let points = dir.path().join("points.xyz");
    std::fs::write(&points, "0 0 0\n1 0 0\n0 1 0\n").expect("write xyz");
    let points = points.display().to_string();
    let flat = dir.path().join("flat.obj");
    std::fs::write(&flat, "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").expect("write obj");
    let flat = flat.display().to_string();
    let out = dir.path().join("x.png");
    let o_s = out.to_str().expect("utf-8");
    for extra in [
        vec!["--surface", "/no/such/surface.stl"],
        vec!["--surface", &points],
        vec!["--surface", &flat],
        vec!["--surface", &good, "--surface-color", "1,-0.5,0"],
        vec!["--surface", &good, "--surface-color", "1,nan,0"],
        vec!["--surface", &good, "--surface-color", "1,1"],
        vec!["--surface-color", "1,1,1"],
    ] {
        assert_refused(&slab_args(&mesh, o_s, &extra), &out);
    }
}
