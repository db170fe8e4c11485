//! Integration tests: io_vti. VTK XML image data `.vti` and rectilinear grids `.vtr`:
//! reading what VTK 9.7's writers wrote (every encoding), round trips through the `.vti`,
//! `.vtr` and legacy writers, pieces, and malformed inputs.

use std::path::{Path, PathBuf};

use tetvis_mesh::io::{self, Dataset, Format, WriteOptions};
use tetvis_mesh::{Field, Grid, GridGeometry, ImportError, TetMesh};

type R = Result<(), Box<dyn std::error::Error>>;
type E = Box<dyn std::error::Error>;

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/vti")).join(name)
}

fn grid(d: Dataset) -> Result<Grid, E> {
    match d {
        Dataset::Grid(g) => Ok(g),
        Dataset::Unstructured(_) => Err("expected a grid".into()),
    }
}

fn read_str(s: &str) -> Result<Grid, ImportError> {
    match io::read_bytes(Format::Vti, Path::new("t.vti"), s.as_bytes())? {
        Dataset::Grid(g) => Ok(g),
        Dataset::Unstructured(_) => Err(ImportError::malformed(
            "t.vti",
            tetvis_mesh::Location::File,
            "not a grid",
        )),
    }
}

fn err_of(s: &str) -> String {
    read_str(s).err().map(|e| e.to_string()).unwrap_or_default()
}

/// A grid with a scalar and a vector point field and a scalar cell field whose values
/// include ones that need the exponent form (1e-30, 3e35) and non-terminating decimals.
fn sample(dims: [usize; 3], geometry: GridGeometry) -> Result<Grid, E> {
    let mut g = Grid::new(dims, geometry)?;
    let n = g.num_points();
    let c = g.num_cells();
    #[allow(clippy::cast_precision_loss)]
    let s: Vec<f32> = (0..n).map(|i| i as f32 * 0.1 + 1.0 / 3.0).collect();
    #[allow(clippy::cast_precision_loss)]
    let v: Vec<f32> = (0..3 * n)
        .map(|i| match i % 3 {
            0 => (i as f32 - 7.0) / 3.0,
            1 => 1e-30 * i as f32,
            _ => -3e35,
        })
        .collect();
    #[allow(clippy::cast_precision_loss)]
    let cd: Vec<f32> = (0..c).map(|i| 2.0f32.powi(i as i32 % 20 - 10)).collect();
    g.point_data.insert(Field::scalar("s", s)?);
    g.point_data.insert(Field::new("velocity", 3, v)?);
    g.cell_data.insert(Field::scalar("cell id", cd)?);
    Ok(g)
}

fn uniform(origin: [f64; 3], spacing: [f64; 3]) -> GridGeometry {
    GridGeometry::Uniform { origin, spacing }
}

fn round_trip(g: &Grid, name: &str, ascii: bool) -> Result<Grid, E> {
    let dir = tempfile::tempdir()?;
    let p = dir.path().join(name);
    io::write_grid(g, &p, &WriteOptions::DEFAULT.with_ascii(ascii))?;
    grid(io::read(&p)?)
}

// ---------------------------------------------------------------------------------------------
// Files VTK wrote

/// The image of `fixtures/vti/make_fixtures.py`: WholeExtent 1 4 0 2 2 3, Origin (0.5, −1,
/// 2), Spacing (0.25, 1/3, 2), and its fields in closed form.
fn check_vtk_fields(g: &Grid) -> R {
    assert_eq!(g.dims(), [4, 3, 2]);
    let n = 24;
    let d = g.point_data.get("density").ok_or("no density")?;
    let v = g.point_data.get("velocity").ok_or("no velocity")?;
    let f = g.point_data.get("flag").ok_or("no flag")?;
    let m = g.cell_data.get("material").ok_or("no material")?;
    assert_eq!((d.components(), v.components(), m.components()), (1, 3, 1));
    for i in 0..n {
        #[allow(clippy::cast_precision_loss)]
        let x = i as f32;
        assert_eq!(d.values()[i], x * 0.5 + 1.0f32 / 7.0);
        #[allow(clippy::cast_possible_truncation)]
        let want = [(f64::from(x) * 0.1) as f32, -x, (1.0f64 / 3.0) as f32];
        assert_eq!(v.tuple(i), want);
        assert_eq!(f.values()[i], x * 3.0 - 11.0);
    }
    #[allow(clippy::cast_precision_loss)]
    let mats: Vec<f32> = (0..6).map(|c| c as f32 * 10.0 + 1.0).collect();
    assert_eq!(m.values(), mats);
    Ok(())
}

#[test]
fn vtk_written_images_read_in_every_encoding() -> R {
    let want = uniform([0.5 + 0.25, -1.0, 2.0 + 2.0 * 2.0], [0.25, 1.0 / 3.0, 2.0]);
    let reference = grid(io::read(&fixture("image_ascii.vti"))?)?;
    assert_eq!(reference.geometry(), &want);
    check_vtk_fields(&reference)?;
    for name in [
        "image_appended_raw.vti",
        "image_appended_base64_zlib.vti",
        "image_binary_zlib.vti",
        "image_bigendian_lz4.vti",
        "image_two_same_pieces.vti",
    ] {
        let g = grid(io::read(&fixture(name))?)?;
        assert_eq!(g, reference, "{name}");
    }
    Ok(())
}

#[test]
fn vtk_written_rectilinear_grid_reads() -> R {
    let g = grid(io::read(&fixture("rect_appended_zlib.vtr"))?)?;
    let GridGeometry::Rectilinear { x, y, z } = g.geometry() else {
        return Err("not rectilinear".into());
    };
    assert_eq!(x, &[0.0, 0.1, 0.35, 1.0]);
    assert_eq!(y, &[-1.0, 1.0 / 3.0, 2.0]);
    assert_eq!(z, &[5.0, 7.5]);
    check_vtk_fields(&g)
}

#[test]
fn a_vtk_image_converts_to_six_tets_per_hexahedron() -> R {
    let g = grid(io::read(&fixture("image_appended_raw.vti"))?)?;
    let (mesh, _) = TetMesh::from_dataset(Dataset::Grid(g))?;
    assert_eq!(mesh.num_cells(), 6 * 3 * 2);
    assert_eq!(mesh.num_points(), 24);
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Round trips

#[test]
fn uniform_grids_round_trip_through_vti_bit_exactly() -> R {
    for geometry in [
        uniform([0.0; 3], [1.0; 3]),
        uniform([0.1, -1.0 / 3.0, 1e-300], [0.25, 1.0 / 7.0, 3e10]),
    ] {
        let g = sample([5, 3, 4], geometry)?;
        for ascii in [false, true] {
            assert_eq!(round_trip(&g, "g.vti", ascii)?, g, "ascii {ascii}");
        }
    }
    // A flat image (one point along z) with cell data on its quads.
    let g = sample([4, 3, 1], uniform([1.0, 2.0, 3.0], [0.5, 0.5, 1.0]))?;
    assert_eq!(g.num_cells(), 6);
    for ascii in [false, true] {
        assert_eq!(round_trip(&g, "flat.vti", ascii)?, g);
    }
    Ok(())
}

#[test]
fn vti_to_legacy_vtk_keeps_the_grid() -> R {
    let g = sample(
        [5, 3, 4],
        uniform([0.1, -1.0 / 3.0, 2.5], [0.25, 1.0 / 7.0, 3.0]),
    )?;
    let dir = tempfile::tempdir()?;
    let vti = dir.path().join("g.vti");
    io::write_grid(&g, &vti, &WriteOptions::DEFAULT)?;
    let from_vti = grid(io::read(&vti)?)?;
    for ascii in [false, true] {
        let vtk = dir.path().join("g.vtk");
        io::write_grid(&from_vti, &vtk, &WriteOptions::DEFAULT.with_ascii(ascii))?;
        let text = std::fs::read(&vtk)?;
        assert!(text.windows(25).any(|w| w == b"DATASET STRUCTURED_POINTS"));
        assert_eq!(grid(io::read(&vtk)?)?, g, "ascii {ascii}");
    }
    Ok(())
}

#[test]
fn rectilinear_and_curvilinear_grids_round_trip_through_legacy_vtk() -> R {
    let rect = sample(
        [4, 3, 2],
        GridGeometry::Rectilinear {
            x: vec![0.0, 0.1, 1.0 / 3.0, 2.0],
            y: vec![-5.0, 1e-300, 7.0],
            z: vec![1.0, 1.0 + f64::EPSILON],
        },
    )?;
    let g0 = sample([3, 2, 2], uniform([0.0; 3], [1.0; 3]))?;
    let points: Vec<[f64; 3]> = g0
        .points()
        .iter()
        .map(|p| [p[0] + 0.1 * p[1], p[1] / 3.0, p[2] + p[0] * p[0]])
        .collect();
    let mut curv = sample([3, 2, 2], GridGeometry::Curvilinear { points })?;
    for g in [&rect, &curv] {
        for ascii in [false, true] {
            assert_eq!(&round_trip(g, "g.vtk", ascii)?, g, "ascii {ascii}");
        }
    }
    for ascii in [false, true] {
        assert_eq!(round_trip(&rect, "g.vtr", ascii)?, rect, "ascii {ascii}");
    }
    // Blanked points (PLOT3D IBLANK) travel as VTK's ghost array and come back as the
    // visibility, in every grid format.
    curv.visible = Some((0..12).map(|i| i != 4).collect());
    let mut rect_blanked = rect.clone();
    rect_blanked.visible = Some((0..24).map(|i| i % 5 != 0).collect());
    for ascii in [false, true] {
        assert_eq!(round_trip(&rect_blanked, "b.vtr", ascii)?, rect_blanked);
        assert_eq!(round_trip(&rect_blanked, "b.vtk", ascii)?, rect_blanked);
        assert_eq!(round_trip(&curv, "c.vtk", ascii)?, curv);
    }
    let mut img = sample([3, 2, 2], uniform([0.0; 3], [1.0; 3]))?;
    img.visible = Some((0..12).map(|i| i != 0).collect());
    assert_eq!(round_trip(&img, "i.vti", false)?, img);
    Ok(())
}

#[test]
fn grids_the_format_cannot_hold_are_refused_and_nothing_is_written() -> R {
    let rect = sample(
        [2, 2, 2],
        GridGeometry::Rectilinear {
            x: vec![0.0, 1.0],
            y: vec![0.0, 2.0],
            z: vec![0.0, 3.0],
        },
    )?;
    let dir = tempfile::tempdir()?;
    let p = dir.path().join("r.vti");
    let e = io::write_grid(&rect, &p, &WriteOptions::DEFAULT)
        .err()
        .ok_or("a rectilinear grid was written as .vti")?;
    assert!(matches!(e, ImportError::Unsupported { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("uniform") && msg.contains(".vtk") && msg.contains(".vtu"),
        "{msg}"
    );
    assert!(!p.exists());
    let curv = Grid::new(
        [2, 1, 1],
        GridGeometry::Curvilinear {
            points: vec![[0.0; 3], [1.0, 0.0, 0.0]],
        },
    )?;
    let p = dir.path().join("c.vtr");
    assert!(io::write_grid(&curv, &p, &WriteOptions::DEFAULT).is_err());
    assert!(!p.exists());
    // A field of the wrong length is an error, not a file.
    let mut bad = sample([2, 2, 2], uniform([0.0; 3], [1.0; 3]))?;
    bad.point_data.insert(Field::scalar("short", vec![1.0; 3])?);
    let p = dir.path().join("bad.vti");
    assert!(io::write_grid(&bad, &p, &WriteOptions::DEFAULT).is_err());
    assert!(!p.exists());
    Ok(())
}

#[test]
fn a_grid_to_vtu_writes_its_tetrahedra() -> R {
    let g = sample([4, 3, 2], uniform([0.0; 3], [1.0; 3]))?;
    let dir = tempfile::tempdir()?;
    let p = dir.path().join("g.vtu");
    io::write_grid(&g, &p, &WriteOptions::DEFAULT)?;
    let (mesh, _) = TetMesh::from_dataset(io::read(&p)?)?;
    let (want, _) = g.to_tet_mesh()?;
    assert_eq!(mesh.num_cells(), 6 * 3 * 2);
    assert_eq!(mesh.cells(), want.cells());
    assert_eq!(mesh.points(), want.points());
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Pieces and extents

/// An ascii image data document of `g` (uniform) with the given piece extents (indices from
/// `start`), as VTK lays out pieces.
fn pieces_doc(g: &Grid, start: [i64; 3], pieces: &[[[usize; 2]; 3]]) -> Result<String, E> {
    let GridGeometry::Uniform { origin, spacing } = g.geometry() else {
        return Err("not uniform".into());
    };
    let d = g.dims();
    let cd = g.cell_dims();
    #[allow(clippy::cast_precision_loss)]
    let o: Vec<String> = (0..3)
        .map(|a| format!("{}", origin[a] - start[a] as f64 * spacing[a]))
        .collect();
    let ext = |e: &[[usize; 2]; 3]| {
        (0..3)
            .map(|a| {
                format!(
                    "{} {}",
                    start[a] + e[a][0] as i64,
                    start[a] + e[a][1] as i64
                )
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let whole = ext(&[[0, d[0] - 1], [0, d[1] - 1], [0, d[2] - 1]]);
    let mut s = format!(
        "<VTKFile type=\"ImageData\" version=\"1.0\">\n<ImageData WholeExtent=\"{whole}\" Origin=\"{}\" Spacing=\"{} {} {}\">\n",
        o.join(" "),
        spacing[0],
        spacing[1],
        spacing[2]
    );
    for e in pieces {
        s.push_str(&format!("<Piece Extent=\"{}\">\n<PointData>\n", ext(e)));
        for f in &g.point_data {
            s.push_str(&format!(
                "<DataArray type=\"Float32\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">",
                f.name(),
                f.components()
            ));
            for k in e[2][0]..=e[2][1] {
                for j in e[1][0]..=e[1][1] {
                    for i in e[0][0]..=e[0][1] {
                        for v in f.tuple(g.point_index(i, j, k)) {
                            s.push_str(&format!("{v} "));
                        }
                    }
                }
            }
            s.push_str("</DataArray>\n");
        }
        s.push_str("</PointData>\n<CellData>\n");
        for f in &g.cell_data {
            s.push_str(&format!(
                "<DataArray type=\"Float32\" Name=\"{}\" format=\"ascii\">",
                f.name()
            ));
            let r = |a: usize| {
                if d[a] == 1 {
                    0..1
                } else {
                    e[a][0]..e[a][1]
                }
            };
            for k in r(2) {
                for j in r(1) {
                    for i in r(0) {
                        let c = i + cd[0] * (j + cd[1] * k);
                        s.push_str(&format!("{} ", f.values()[c]));
                    }
                }
            }
            s.push_str("</DataArray>\n");
        }
        s.push_str("</CellData>\n</Piece>\n");
    }
    s.push_str("</ImageData>\n</VTKFile>\n");
    Ok(s)
}

fn scalar_grid(dims: [usize; 3]) -> Result<Grid, E> {
    let mut g = Grid::new(dims, uniform([0.5, -2.0, 8.0], [0.25, 0.5, 2.0]))?;
    #[allow(clippy::cast_precision_loss)]
    let s: Vec<f32> = (0..g.num_points()).map(|i| i as f32 + 0.5).collect();
    #[allow(clippy::cast_precision_loss)]
    let v: Vec<f32> = (0..3 * g.num_points()).map(|i| -(i as f32)).collect();
    #[allow(clippy::cast_precision_loss)]
    let c: Vec<f32> = (0..g.num_cells()).map(|i| i as f32 * 10.0).collect();
    g.point_data.insert(Field::scalar("s", s)?);
    g.point_data.insert(Field::new("v", 3, v)?);
    g.cell_data.insert(Field::scalar("c", c)?);
    Ok(g)
}

#[test]
fn pieces_are_assembled_into_one_grid() -> R {
    let g = scalar_grid([5, 4, 3])?;
    // Four pieces sharing their boundary layers, in a scrambled order, with an empty one.
    let doc = pieces_doc(
        &g,
        [-2, 3, 7],
        &[
            [[2, 4], [0, 3], [0, 2]],
            [[0, 2], [0, 1], [0, 2]],
            [[0, 2], [1, 3], [0, 1]],
            [[0, 2], [1, 3], [1, 2]],
        ],
    )?;
    let doc_with_empty = doc.replacen(
        "<Piece ",
        "<Piece Extent=\"0 -1 0 -1 0 -1\"></Piece>\n<Piece ",
        1,
    );
    assert_eq!(read_str(&doc)?, g);
    assert_eq!(read_str(&doc_with_empty)?, g);
    // A flat image in pieces: the cell data of its one layer.
    let flat = scalar_grid([5, 1, 3])?;
    let doc = pieces_doc(
        &flat,
        [0, 9, 0],
        &[[[0, 3], [0, 0], [0, 2]], [[3, 4], [0, 0], [0, 2]]],
    )?;
    assert_eq!(read_str(&doc)?, flat);
    Ok(())
}

#[test]
fn a_non_zero_extent_start_moves_the_origin() -> R {
    let g = scalar_grid([3, 2, 2])?;
    let doc = pieces_doc(&g, [10, -4, 1], &[[[0, 2], [0, 1], [0, 1]]])?;
    assert!(doc.contains("WholeExtent=\"10 12 -4 -3 1 2\""));
    let back = read_str(&doc)?;
    // The file's origin is origin − start · spacing; the grid's is back at `origin` (these
    // products and sums are exact in binary).
    assert_eq!(back, g);
    Ok(())
}

#[test]
fn pieces_that_overlap_or_leave_a_gap_are_errors() -> R {
    let g = scalar_grid([5, 4, 3])?;
    let overlap = pieces_doc(
        &g,
        [0; 3],
        &[[[0, 3], [0, 3], [0, 2]], [[2, 4], [0, 3], [0, 2]]],
    )?;
    let e = err_of(&overlap);
    assert!(e.contains("overlaps"), "{e}");
    let gap = pieces_doc(
        &g,
        [0; 3],
        &[[[0, 2], [0, 3], [0, 2]], [[2, 4], [0, 2], [0, 2]]],
    )?;
    let e = err_of(&gap);
    assert!(e.contains("tile"), "{e}");
    let outside = pieces_doc(&g, [0; 3], &[[[0, 4], [0, 3], [0, 2]]])?.replace(
        "<Piece Extent=\"0 4 0 3 0 2\"",
        "<Piece Extent=\"0 5 0 3 0 2\"",
    );
    let e = err_of(&outside);
    assert!(e.contains("outside WholeExtent"), "{e}");
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Malformed input: errors, never panics

const SMALL: &str = r#"<VTKFile type="ImageData" version="1.0">
<ImageData WholeExtent="0 1 0 1 0 1" Origin="0 0 0" Spacing="1 1 1">
<Piece Extent="0 1 0 1 0 1">
<PointData><DataArray type="Float32" Name="s" format="ascii">0 1 2 3 4 5 6 7</DataArray></PointData>
<CellData><DataArray type="Int32" Name="c" format="ascii">9</DataArray></CellData>
</Piece></ImageData></VTKFile>"#;

#[test]
fn the_small_image_reads() -> R {
    let g = read_str(SMALL)?;
    assert_eq!(g.dims(), [2, 2, 2]);
    assert_eq!(g.cell_data.get("c").map(Field::values), Some(&[9.0f32][..]));
    Ok(())
}

#[test]
fn malformed_images_give_errors_naming_the_problem() {
    // (what, text replaced in SMALL, its replacement, part of the message)
    let cases = [
        (
            "short extent",
            "WholeExtent=\"0 1 0 1 0 1\"",
            "WholeExtent=\"0 1 0 1 0\"",
            "6 integers",
        ),
        (
            "empty extent",
            "WholeExtent=\"0 1 0 1 0 1\"",
            "WholeExtent=\"0 1 1 0 0 1\"",
            "is empty",
        ),
        (
            "no extent",
            "WholeExtent=\"0 1 0 1 0 1\"",
            "",
            "no WholeExtent",
        ),
        (
            "huge",
            "WholeExtent=\"0 1 0 1 0 1\"",
            "WholeExtent=\"0 2047 0 2047 0 512\"",
            "more than the 2147483648 points",
        ),
        (
            "array too short",
            ">0 1 2 3 4 5 6 7<",
            ">0 1 2 3 4 5 6<",
            "7 values",
        ),
        ("cell array too long", ">9<", ">9 9<", "2 values"),
        (
            "negative spacing",
            "Spacing=\"1 1 1\"",
            "Spacing=\"1 -1 1\"",
            "Spacing along y is -1",
        ),
        (
            "zero spacing",
            "Spacing=\"1 1 1\"",
            "Spacing=\"0 1 1\"",
            "must be positive",
        ),
        (
            "infinite spacing",
            "Spacing=\"1 1 1\"",
            "Spacing=\"1 inf 1\"",
            "not a finite number",
        ),
        (
            "nan origin",
            "Origin=\"0 0 0\"",
            "Origin=\"0 NaN 0\"",
            "not a finite number",
        ),
        (
            "rotated",
            "Origin",
            "Direction=\"0 1 0 1 0 0 0 0 1\" Origin",
            "axis aligned",
        ),
        (
            "short direction",
            "Origin",
            "Direction=\"1 0 0 0 1 0 0 0\" Origin",
            "must have 9 numbers",
        ),
    ];
    for (what, from, to, want) in cases {
        let doc = SMALL.replace(from, to);
        let e = err_of(&doc);
        assert!(e.contains(want), "{what}: {e}");
        assert!(e.starts_with("t.vti, line "), "{what}: {e}");
    }
    // The identity written out is accepted.
    let ok = SMALL.replace(
        "Spacing=\"1 1 1\"",
        "Spacing=\"1 1 1\" Direction=\"1 0 0 -0 1 0 0 0 1.0\"",
    );
    assert!(read_str(&ok).is_ok());
    // An axis of one point may have any finite spacing.
    let flat = SMALL
        .replace("0 1 0 1 0 1", "0 1 0 1 0 0")
        .replace("Spacing=\"1 1 1\"", "Spacing=\"1 1 0\"")
        .replace(">0 1 2 3 4 5 6 7<", ">0 1 2 3<");
    assert!(read_str(&flat).is_ok(), "{}", err_of(&flat));
}

#[test]
fn a_huge_grid_without_data_is_refused() {
    let doc = r#"<VTKFile type="ImageData" version="1.0">
<ImageData WholeExtent="0 1023 0 1023 0 1023" Origin="0 0 0" Spacing="1 1 1">
<Piece Extent="0 1023 0 1023 0 1023"></Piece></ImageData></VTKFile>"#;
    let e = err_of(doc);
    assert!(e.contains("no point or cell data"), "{e}");
}

#[test]
fn truncated_and_corrupted_files_are_errors_not_panics() -> R {
    for name in [
        "image_appended_raw.vti",
        "image_appended_base64_zlib.vti",
        "image_binary_zlib.vti",
        "image_ascii.vti",
        "rect_appended_zlib.vtr",
    ] {
        let bytes = std::fs::read(fixture(name))?;
        // Every cut that loses data fails: the last 30 bytes are the closing tags
        // ("\n  </AppendedData>\n</VTKFile>\n"), which the appended reader never needs.
        for cut in (0..bytes.len().saturating_sub(40)).step_by(7) {
            let r = io::read_bytes(Format::Vti, Path::new(name), &bytes[..cut]);
            assert!(r.is_err(), "{name} cut at {cut} read");
        }
    }
    Ok(())
}

#[test]
fn vti_and_vtr_are_known_formats() {
    assert_eq!(Format::from_path(Path::new("a.VTI")), Some(Format::Vti));
    assert_eq!(Format::from_path(Path::new("a.vtr")), Some(Format::Vtr));
    assert_eq!(Format::Vti.name(), "vti");
    assert!(io::KNOWN_EXTENSIONS.contains(".vti"));
}
