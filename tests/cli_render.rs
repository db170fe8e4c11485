//! Tests of `tetvis render`: the default scene, a mesh file with a constant material, the
//! stats JSON, the closed-form slab image, and bad input (exit 2, nothing written), for the
//! ray caster and the cell-projection methods (`--method pt|scan`, sorts, contours).

use tetvis::mesh::io::{self, WriteOptions};
use tetvis::mesh::{Field, Grid, GridGeometry};

use crate::common::{fixture, stderr, stdout, tetvis};

/// A 2×2×2 slab [0,2]×[0,2]×[0,1] of a uniform grid's tetrahedra with a constant density
/// `rho` and `f = x + y + z`.
pub(crate) fn slab(dir: &std::path::Path) -> String {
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

/// The arguments that render the slab straight down z (orthographic, glow 0.6,0.3,0.9,
/// absorb 1.5) with `extra` arguments into `out`.
pub(crate) fn slab_args<'a>(mesh: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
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
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["-o", out]);
    args
}

/// Renders the slab as [`slab_args`] says.
fn render_slab(mesh: &str, out: &std::path::Path, extra: &[&str]) {
    let args = slab_args(mesh, out.to_str().expect("utf-8"), extra);
    let o = tetvis(&args);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// `tetvis ARGS` exits 2 with one `error: ` message and leaves no `out`.
pub(crate) fn assert_refused(args: &[&str], out: &std::path::Path) {
    let o = tetvis(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(
        stderr(&o).starts_with("error: "),
        "{args:?}: {}",
        stderr(&o)
    );
    assert!(!out.exists(), "{args:?} left a file");
}

pub(crate) fn png_pixels(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(path).expect("png exists"),
    ));
    let mut r = dec.read_info().expect("png header");
    let mut buf = vec![0; r.output_buffer_size().expect("size")];
    let info = r.next_frame(&mut buf).expect("png data");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn the_default_scene_renders_to_tetvis_png() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tetvis"))
        .current_dir(dir.path())
        .args(["render", "--size", "64x48", "--stats-json", "stats.json"])
        .output()
        .expect("run");
    assert!(out.status.success(), "{}", stderr(&out));
    let (w, h, px) = png_pixels(&dir.path().join("tetvis.png"));
    assert_eq!((w, h), (64, 48));
    assert!(px.iter().any(|&v| v > 0), "the image is not black");
    let stats: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("stats.json")).expect("stats"),
    )
    .expect("json");
    for key in ["method", "cells", "pixels", "seconds", "peak_bytes"] {
        assert!(stats.get(key).is_some(), "{key} missing");
    }
    assert_eq!(stats["method"], "raycast");
    assert_eq!(stats["pixels"], 64 * 48);
    assert_eq!(stats["rays"]["degenerate"], 0);
}

#[test]
fn repeat_renders_the_same_frame_and_reports_every_time_and_the_median() {
    let dir = tempfile::tempdir().expect("temp dir");
    let once = dir.path().join("once.exr");
    let thrice = dir.path().join("thrice.exr");
    let stats = dir.path().join("stats.json");
    let common = ["render", "--size", "24x16", "-o"];
    let mut a = common.to_vec();
    a.push(once.to_str().expect("utf-8"));
    let o = tetvis(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut b = common.to_vec();
    b.extend([thrice.to_str().expect("utf-8"), "--repeat", "3"]);
    let v = run_with_stats(&b, &stats);
    let all = v["all_seconds"].as_array().expect("all_seconds");
    assert_eq!(all.len(), 3);
    assert_eq!(v["repeat"], 3);
    let mut t: Vec<f64> = all.iter().filter_map(serde_json::Value::as_f64).collect();
    t.sort_by(f64::total_cmp);
    assert_eq!(v["median_seconds"].as_f64(), Some(t[1]));
    assert!(v["first_seconds"].as_f64().is_some_and(|s| s > 0.0));
    // The frame kept between repeats draws the same image as a single render.
    let (a, b) = (
        std::fs::read(&once).expect("once"),
        std::fs::read(&thrice).expect("thrice"),
    );
    assert!(a == b, "the repeated frame differs from the single one");
    let o = tetvis(&[
        "render",
        "--repeat",
        "0",
        "-o",
        once.to_str().expect("utf-8"),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn a_constant_slab_matches_the_closed_form() {
    // Orthographic view straight down z through the slab of thickness 1: every covered
    // pixel is (C/τ)(1 − e^{−τρL}) with ρ = 0.5, L = 1.
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let out = dir.path().join("slab.png");
    render_slab(&mesh, &out, &["--size", "8x8"]);
    let (_, _, px) = png_pixels(&out);
    let t = (-1.5f64 * 0.5).exp();
    for (k, &c) in [0.6f64, 0.3, 0.9].iter().enumerate() {
        let expect = (c / 1.5 * (1.0 - t) * 255.0).round() as u8;
        for p in px.chunks(3) {
            assert!(
                (i32::from(p[k]) - i32::from(expect)).abs() <= 1,
                "{p:?} vs {expect}"
            );
        }
    }
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let out = dir.path().join("x.png");
    let o_s = out.to_str().expect("utf-8");
    for args in [
        vec!["render", &mesh, "-o", o_s],
        vec!["render", &mesh, "--field", "nope", "-o", o_s],
        vec![
            "render", &mesh, "--field", "rho", "--size", "0x5", "-o", o_s,
        ],
        vec![
            "render",
            &mesh,
            "--field",
            "rho",
            "--sampling",
            "even:-1",
            "-o",
            o_s,
        ],
        vec![
            "render",
            &mesh,
            "--field",
            "rho",
            "--eye",
            "1,1,1",
            "--look-at",
            "1,1,1",
            "-o",
            o_s,
        ],
        vec![
            "render", &mesh, "--field", "rho", "--fov", "200", "--eye", "5,5,5", "-o", o_s,
        ],
        vec![
            "render",
            &mesh,
            "--field",
            "rho",
            "--min-transmittance",
            "2",
            "-o",
            o_s,
        ],
        vec![
            "render", &mesh, "--field", "rho", "--glow", "1,nan,1", "-o", o_s,
        ],
        vec!["render", "/no/such/file.vtu", "--field", "rho", "-o", o_s],
    ] {
        assert_refused(&args, &out);
    }
}

#[test]
fn exr_holds_radiance_with_the_background_and_one_minus_transmittance() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let out = dir.path().join("slab.exr");
    render_slab(
        &mesh,
        &out,
        &["--size", "4x3", "--background", "0.1,0.2,0.3"],
    );
    let (w, h, px) = tetvis::render::image::Image::read_exr(&out).expect("our EXR reads back");
    assert_eq!((w, h), (4, 3));
    let t = (-1.5f64 * 0.5).exp();
    for p in &px {
        for (k, (c, bg)) in [(0.6, 0.1), (0.3, 0.2), (0.9, 0.3)].iter().enumerate() {
            let i = c / 1.5 * (1.0 - t) + t * bg;
            assert!((f64::from(p[k]) - i).abs() < 1e-6, "{p:?}");
        }
        assert!((f64::from(p[3]) - (1.0 - t)).abs() < 1e-6);
    }
}

#[test]
fn a_paraview_preset_renders_and_stdout_stays_empty() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = slab(dir.path());
    let out = dir.path().join("tf.png");
    let preset = fixture("render/presets/rgb_with_opacity.json");
    let o = tetvis(&[
        "render",
        &mesh,
        "--field",
        "rho",
        "--tf",
        preset.to_str().expect("utf-8"),
        "--size",
        "16x16",
        "-o",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).is_empty());
    let (w, _, _) = png_pixels(&out);
    assert_eq!(w, 16);
    // A preset that is not there, or not a preset, is bad input.
    for bad in ["/no/such.json", mesh.as_str()] {
        let o = tetvis(&[
            "render",
            &mesh,
            "--field",
            "rho",
            "--tf",
            bad,
            "-o",
            out.to_str().expect("utf-8"),
        ]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    }
}

/// Runs `tetvis ARGS --stats-json STATS`, which must succeed, and reads the statistics.
fn run_with_stats(args: &[&str], stats: &std::path::Path) -> serde_json::Value {
    let mut args = args.to_vec();
    args.extend_from_slice(&["--stats-json", stats.to_str().expect("utf-8")]);
    let o = tetvis(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&std::fs::read_to_string(stats).expect("stats")).expect("json")
}

#[test]
fn a_rectilinear_grid_renders_as_it_is_and_through_its_tetrahedra_with_scan() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("grid.png");
    let grid = fixture("legacy/rg_ascii.vtk");
    let stats = dir.path().join("s.json");
    let cells_with = |extra: &[&str]| {
        let mut args = vec![
            "render",
            grid.to_str().expect("utf-8"),
            "--field",
            "pid",
            "--glow",
            "0.05,0.05,0.05",
            "--absorb",
            "0.02",
            "--size",
            "24x24",
            "-o",
            out.to_str().expect("utf-8"),
        ];
        args.extend_from_slice(extra);
        let j = run_with_stats(&args, &stats);
        assert!(j["rays"]["hit"].as_u64().is_some());
        j["cells"].clone()
    };
    // Ray cast as it is: its 6 hexahedra; scan converted: their 36 tetrahedra.
    assert_eq!(cells_with(&[]), 6);
    assert_eq!(cells_with(&["--method", "scan"]), 36);
}

/// A 6×5×4 legacy STRUCTURED_POINTS grid with a non-linear point field `rho` (the six
/// tetrahedra of each cell interpolate it differently from the trilinear interpolant).
fn structured_points(dir: &std::path::Path) -> std::path::PathBuf {
    let (dims, origin, spacing) = ([6usize, 5, 4], [0.1, -0.2, 0.0], [0.2, 0.25, 0.3]);
    let mut text = format!(
        "# vtk DataFile Version 3.0\ngrid\nASCII\nDATASET STRUCTURED_POINTS\n\
         DIMENSIONS {} {} {}\nSPACING {} {} {}\nORIGIN {} {} {}\nPOINT_DATA {}\n\
         SCALARS rho float 1\nLOOKUP_TABLE default\n",
        dims[0],
        dims[1],
        dims[2],
        spacing[0],
        spacing[1],
        spacing[2],
        origin[0],
        origin[1],
        origin[2],
        dims.iter().product::<usize>()
    );
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let p = [
                    origin[0] + i as f64 * spacing[0],
                    origin[1] + j as f64 * spacing[1],
                    origin[2] + k as f64 * spacing[2],
                ];
                let rho = 0.6 + 0.5 * (3.0 * p[0]).sin() * (2.0 * p[1]).cos() + 0.4 * p[2] * p[2];
                text.push_str(&format!("{rho}\n"));
            }
        }
    }
    let path = dir.join("grid.vtk");
    std::fs::write(&path, text).expect("write");
    path
}

#[test]
fn a_structured_points_grid_renders_natively_as_its_tetrahedralization_does() {
    let dir = tempfile::tempdir().expect("temp dir");
    let grid = structured_points(dir.path());
    let vtu = dir.path().join("grid.vtu");
    let o = tetvis(&[
        "convert",
        grid.to_str().expect("utf-8"),
        vtu.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let draw = |input: &std::path::Path, name: &str, extra: &[&str]| {
        let out = dir.path().join(format!("{name}.exr"));
        let stats = dir.path().join(format!("{name}.json"));
        let mut args = vec![
            "render",
            input.to_str().expect("utf-8"),
            "--field",
            "rho",
            "--tf",
        ];
        let tf = fixture("render/presets/rgb_with_opacity.json");
        args.push(tf.to_str().expect("utf-8"));
        args.extend_from_slice(&[
            "--absorb",
            "2.5",
            "--size",
            "20x16",
            "--min-transmittance",
            "0",
            "-o",
            out.to_str().expect("utf-8"),
        ]);
        args.extend_from_slice(extra);
        let j = run_with_stats(&args, &stats);
        let (_, _, px) = tetvis::render::image::Image::read_exr(&out).expect("exr");
        (px, j)
    };
    for extra in [&[][..], &["--ortho", "1.8"][..]] {
        let (native, jn) = draw(&grid, "native", extra);
        let (tets, jt) = draw(&vtu, "tets", extra);
        assert_eq!(jn["cells"], 60);
        assert_eq!(jt["cells"], 360);
        for key in [
            "file",
            "method",
            "settings",
            "seconds",
            "mesh_bytes",
            "frame_bytes",
            "rays",
        ] {
            assert!(jn.get(key).is_some(), "{key}");
        }
        let max = tets
            .iter()
            .flat_map(|p| p.iter())
            .fold(0.0f32, |m, &v| m.max(v.abs()));
        assert!(max > 0.01);
        let worst = native
            .iter()
            .zip(&tets)
            .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
            .fold(0.0f32, f32::max);
        assert!(worst <= 1e-6 * max, "{worst} of {max}");
    }
    // Trilinear, sampled evenly, renders too.
    let (tri, jt) = draw(
        &grid,
        "tri",
        &["--interp", "trilinear", "--sampling", "even:0.01"],
    );
    assert!(jt["settings"]
        .as_str()
        .expect("settings")
        .contains("interp=trilinear"));
    assert!(tri.iter().any(|p| p[3] > 0.01));
}

#[test]
fn trilinear_without_even_sampling_or_on_tetrahedra_exits_2() {
    let dir = tempfile::tempdir().expect("temp dir");
    let grid = structured_points(dir.path());
    let mesh = slab(dir.path());
    let out = dir.path().join("x.png");
    let o = out.to_str().expect("utf-8");
    let g = grid.to_str().expect("utf-8");
    for args in [
        vec![
            "render",
            g,
            "--field",
            "rho",
            "--interp",
            "trilinear",
            "-o",
            o,
        ],
        vec![
            "render",
            g,
            "--field",
            "rho",
            "--interp",
            "trilinear",
            "--sampling",
            "even:0.01",
            "--method",
            "pt",
            "-o",
            o,
        ],
        vec![
            "render",
            mesh.as_str(),
            "--field",
            "rho",
            "--interp",
            "trilinear",
            "--sampling",
            "even:0.01",
            "-o",
            o,
        ],
    ] {
        assert_refused(&args, &out);
    }
    let e = stderr(&tetvis(&[
        "render",
        g,
        "--field",
        "rho",
        "--interp",
        "trilinear",
        "-o",
        o,
    ]));
    assert!(e.contains("even"), "{e}");
}

#[test]
fn meshes_with_unusable_coordinates_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("x.png");
    for (name, p4) in [("nan", "nan 1 1"), ("huge", "1e300 1 1")] {
        let path = dir.path().join(format!("{name}.vtk"));
        std::fs::write(
            &path,
            format!(
                "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 5 double\n\
                 0 0 0\n1 0 0\n0 1 0\n0 0 1\n{p4}\nCELLS 2 10\n4 0 1 2 3\n4 1 2 3 4\n\
                 CELL_TYPES 2\n10\n10\nPOINT_DATA 5\nSCALARS rho double 1\nLOOKUP_TABLE default\n\
                 1 1 1 1 1\n"
            ),
        )
        .expect("write");
        let o = tetvis(&[
            "render",
            path.to_str().expect("utf-8"),
            "--field",
            "rho",
            "--eye",
            "3,3,3",
            "--look-at",
            "0,0,0",
            "--size",
            "8x8",
            "-o",
            out.to_str().expect("utf-8"),
        ]);
        assert_eq!(o.status.code(), Some(2), "{name}: {}", stderr(&o));
        assert!(stderr(&o).contains("point 4"), "{name}: {}", stderr(&o));
        assert!(!out.exists());
    }
}

// --method pt|scan: both methods and every sort on the closed-form slab, the stats JSON's
// sort keys, contour flags, and bad input.

/// [`slab_args`] at 8×8 pixels.
fn cell_args<'a>(mesh: &'a str, out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec!["--size", "8x8"];
    a.extend_from_slice(extra);
    slab_args(mesh, out, &a)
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
            let o = tetvis(&cell_args(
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
fn the_default_scene_renders_with_pt_and_scan_too() {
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
    let o = tetvis(&cell_args(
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
        let mut a: Vec<&str> = cell_args(&mesh, o_s, &extra);
        if extra.contains(&"--eye") {
            // Replace the orthographic slab camera with the perspective one given.
            let k = a.iter().position(|&x| x == "--ortho").expect("ortho");
            a.drain(k..k + 2);
            let k = a.iter().position(|&x| x == "--eye").expect("eye");
            a.drain(k..k + 4);
        }
        assert_refused(&a, &out);
    }
}
