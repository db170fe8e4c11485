//! Integration tests: io_vtu. VTK XML `.vtu`/`.vtp` reading (every encoding, the data sets)
//! and `.vtu` writing (round trips).

use std::path::{Path, PathBuf};

use tetvis_mesh::io::{self, Dataset, Format, WriteOptions};
use tetvis_mesh::{CellType, Field, ImportError, MixedMesh, TetMesh};

type R = Result<(), Box<dyn std::error::Error>>;

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/vtu")).join(name)
}

fn datasets() -> Option<PathBuf> {
    crate::common::datasets_root()
}

fn mixed(d: Dataset) -> Result<MixedMesh, Box<dyn std::error::Error>> {
    match d {
        Dataset::Unstructured(m) => Ok(m),
        Dataset::Grid(_) => Err("expected an unstructured mesh".into()),
    }
}

fn read(p: &Path) -> Result<MixedMesh, Box<dyn std::error::Error>> {
    mixed(io::read(p)?)
}

fn read_bytes(name: &str, bytes: &[u8]) -> Result<MixedMesh, ImportError> {
    match io::read_bytes(Format::Vtu, Path::new(name), bytes)? {
        Dataset::Unstructured(m) => Ok(m),
        Dataset::Grid(_) => Err(ImportError::malformed(
            name,
            tetvis_mesh::Location::File,
            "grid",
        )),
    }
}

fn field<'m>(
    m: &'m MixedMesh,
    point: bool,
    name: &str,
) -> Result<&'m Field, Box<dyn std::error::Error>> {
    let set = if point { &m.point_data } else { &m.cell_data };
    set.get(name)
        .ok_or_else(|| format!("no field {name}").into())
}

/// Tuple `i` of a field, widened to f64 (exact).
fn tuple(
    m: &MixedMesh,
    point: bool,
    name: &str,
    i: usize,
) -> Result<Vec<f64>, Box<dyn std::error::Error>> {
    let f = field(m, point, name)?;
    Ok(f.tuple(i).iter().map(|&v| f64::from(v)).collect())
}

/// f64 values as the f32 the reader stores, widened back (for Float64 arrays in the file).
fn as_f32(v: &[f64]) -> Vec<f64> {
    #[allow(clippy::cast_possible_truncation)]
    v.iter().map(|&x| f64::from(x as f32)).collect()
}

fn counts(m: &MixedMesh) -> Vec<(CellType, usize)> {
    m.type_counts()
}

// ---------------------------------------------------------------------------------------------
// Data sets (values checked by hand against VTK 9.7's XML readers)

#[test]
fn dataset_tetrahedron_raw_appended_uint64() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("vtk-unstructured/Tetrahedron.vtu"))?;
    assert_eq!(m.points.len(), 35);
    assert_eq!(counts(&m), vec![(CellType::Tetra, 96)]);
    assert_eq!(m.cell(0), &[0, 1, 4, 27]);
    assert_eq!(m.cell(95), &[26, 16, 17, 34]);
    assert_eq!(m.points[34], [1.5, 1.5, 1.5]);
    assert_eq!(
        tuple(&m, true, "DistanceToCenter", 0)?,
        vec![1.732_050_776_481_628_4]
    );
    assert_eq!(
        tuple(&m, true, "DistanceToCenter", 34)?,
        vec![0.866_025_388_240_814_2]
    );
    assert_eq!(tuple(&m, true, "Polynomial", 17)?, vec![6.0]);
    Ok(())
}

#[test]
fn dataset_quadratic_tetra() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("vtk-unstructured/QuadraticTetra.vtu"))?;
    assert_eq!(m.points.len(), 189);
    assert_eq!(counts(&m), vec![(CellType::QuadraticTetra, 96)]);
    assert_eq!(m.cell(95), &[26, 16, 17, 174, 188, 111, 187, 181, 178, 177]);
    assert_eq!(
        tuple(&m, true, "DistanceToCenter", 94)?,
        vec![1.118_034_005_165_1]
    );
    assert_eq!(tuple(&m, true, "Polynomial", 188)?, vec![5.0]);
    Ok(())
}

#[test]
fn dataset_tetra_v01_ascii() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("vtk-unstructured/tetra.vtu"))?;
    assert_eq!(m.points.len(), 22);
    assert_eq!(
        m.types,
        vec![
            CellType::QuadraticTetra,
            CellType::QuadraticTriangle,
            CellType::QuadraticTriangle
        ]
    );
    assert_eq!(m.cell(2), &[16, 17, 18, 19, 20, 21]);
    assert_eq!(m.points[21], [1.0, 0.0, -0.75]);
    assert_eq!(tuple(&m, true, "scalars", 0)?, vec![1.0]);
    assert_eq!(tuple(&m, true, "scalars", 21)?, vec![0.0]);
    Ok(())
}

#[test]
fn dataset_kiefer_inline_zlib() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("vtk-unstructured/kiefer_dataset.vtu"))?;
    assert_eq!(m.points.len(), 102_578);
    assert_eq!(counts(&m), vec![(CellType::QuadraticTetra, 56_786)]);
    assert_eq!(
        m.cell(0),
        &[13677, 14397, 16465, 16374, 94107, 97820, 94112, 94111, 97818, 102_576]
    );
    assert_eq!(
        m.cell(56_785),
        &[205, 4562, 8891, 9077, 17885, 43883, 17887, 17888, 43885, 67761]
    );
    assert_eq!(
        m.points[0],
        [
            -1.075_000_047_683_715_8,
            -1.316_500_031_827_710_2e-16,
            0.725_000_023_841_857_9
        ]
    );
    let s = "Equivalent (von-Mises) Stress (psi)";
    assert_eq!(tuple(&m, false, s, 0)?, vec![2.413_100_004_196_167]);
    assert_eq!(tuple(&m, false, s, 28_393)?, vec![1.019_400_000_572_204_6]);
    assert_eq!(tuple(&m, false, s, 56_785)?, vec![4.338_900_089_263_916]);
    assert!(m.point_data.is_empty());
    Ok(())
}

#[test]
fn dataset_can_field_data_and_string_arrays_skipped() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("vtk-unstructured/can.vtu"))?;
    assert_eq!(m.points.len(), 6724);
    assert_eq!(counts(&m), vec![(CellType::Hexahedron, 4800)]);
    assert_eq!(
        m.cell(4799),
        &[5001, 5042, 6723, 6682, 5000, 5041, 6722, 6681]
    );
    let names: Vec<&str> = m.point_data.iter().map(Field::name).collect();
    assert_eq!(
        names,
        ["DISPL", "VEL", "ACCL", "GlobalNodeId", "PedigreeNodeId"]
    );
    let names: Vec<&str> = m.cell_data.iter().map(Field::name).collect();
    assert_eq!(names, ["EQPS"]);
    assert_eq!(
        tuple(&m, true, "DISPL", 0)?,
        as_f32(&[
            -6.593_651_294_708_252,
            -3.559_450_387_954_712,
            -13.429_172_515_869_14
        ])
    );
    assert_eq!(
        tuple(&m, true, "VEL", 3362)?,
        as_f32(&[
            -2_784.692_382_812_5,
            -2_116.869_384_765_625,
            2_256.382_080_078_125
        ])
    );
    assert_eq!(
        tuple(&m, true, "ACCL", 6723)?,
        as_f32(&[-1_578_497.0, -1_595_007.125, 0.0])
    );
    assert_eq!(tuple(&m, true, "GlobalNodeId", 3362)?, vec![3405.0]);
    assert_eq!(
        tuple(&m, false, "EQPS", 2400)?,
        as_f32(&[1.504_291_415_214_538_6])
    );
    assert_eq!(
        m.points[6723],
        [
            -7.050_115_585_327_148,
            -3.303_964_853_286_743,
            -14.999_999_046_325_684
        ]
    );
    Ok(())
}

#[test]
fn dataset_notch_disp_wedge15() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("vtk-unstructured/notch_disp.vtu"))?;
    assert_eq!(m.points.len(), 12_717);
    assert_eq!(
        counts(&m),
        vec![
            (CellType::QuadraticHexahedron, 2188),
            (CellType::QuadraticWedge, 4)
        ]
    );
    assert_eq!(
        m.points[12_716],
        [0.047_021_794_987_879_94, 0.053_823_128_045_719_79, 0.005]
    );
    assert_eq!(
        tuple(&m, true, "Nodal Displacement", 6358)?,
        as_f32(&[
            1.997_966_145_639_861e-6,
            -3.849_869_995_550_203_4e-8,
            1.335_490_198_560_077e-9
        ])
    );
    assert_eq!(m.cell(2191).len(), 20);
    Ok(())
}

#[test]
fn dataset_bunny_polydata() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("vtk-unstructured/Bunny.vtp"))?;
    assert_eq!(m.points.len(), 872);
    assert_eq!(
        counts(&m),
        vec![(CellType::Vertex, 502), (CellType::Triangle, 1000)]
    );
    assert_eq!(m.types[0], CellType::Vertex);
    assert_eq!(m.cell(0), &[0]);
    assert_eq!(m.cell(1501), &[178, 172, 198]);
    assert_eq!(
        tuple(&m, true, "Normals", 436)?,
        vec![
            0.103_489_950_299_263,
            -0.217_819_377_779_960_63,
            -0.970_486_760_139_465_3
        ]
    );
    Ok(())
}

#[test]
fn dataset_fire_appended_base64_zlib_v01() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("mayavi-fire-heart/fire_ug.vtu"))?;
    assert_eq!(m.points.len(), 12_323);
    assert_eq!(counts(&m), vec![(CellType::Hexahedron, 10_462)]);
    assert_eq!(m.cell(0), &[0, 1, 721, 720, 40, 41, 761, 760]);
    assert_eq!(
        m.cell(10_461),
        &[11561, 11562, 12282, 12281, 11601, 11602, 12322, 12321]
    );
    let names: Vec<&str> = m.point_data.iter().map(Field::name).collect();
    assert_eq!(names, ["t", "uvw", "u", "v", "w", "mfrac"]);
    assert_eq!(tuple(&m, true, "t", 6161)?, vec![433.215_148_925_781_25]);
    assert_eq!(
        tuple(&m, true, "uvw", 12_322)?,
        vec![
            2.062_507_629_394_531_2,
            0.302_027_672_529_220_6,
            0.062_207_102_775_573_73
        ]
    );
    assert_eq!(tuple(&m, true, "mfrac", 0)?, vec![2.148_349_267_372_396e-5]);
    assert_eq!(m.points[12_322], [6.0, 2.5, 2.399_999_856_948_852_5]);
    Ok(())
}

#[test]
fn dataset_pyramid() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("mayavi-fire-heart/pyramid_ug.vtu"))?;
    assert_eq!(m.points.len(), 5);
    assert_eq!(m.types, vec![CellType::Pyramid]);
    assert_eq!(m.cell(0), &[0, 1, 2, 3, 4]);
    assert_eq!(tuple(&m, true, "velocity", 2)?, vec![6.0, 6.0, 0.0]);
    assert_eq!(tuple(&m, true, "pressure", 4)?, vec![130.0]);
    Ok(())
}

#[test]
fn dataset_cgal_sphere_surface() -> R {
    let Some(d) = datasets() else { return Ok(()) };
    let m = read(&d.join("cgal-points-meshes/tet_meshes/polyhedron_demo_sphere.vtu"))?;
    assert_eq!(m.points.len(), 162);
    assert_eq!(counts(&m), vec![(CellType::Triangle, 320)]);
    assert_eq!(m.cell(0), &[0, 12, 15]);
    assert_eq!(m.cell(319), &[101, 84, 10]);
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Fixtures: one mesh in every encoding VTK writes

const ENCODINGS: &[&str] = &[
    "mixed_binary.vtu",
    "mixed_binary_zlib.vtu",
    "mixed_binary_zlib_u64.vtu",
    "mixed_appended_raw.vtu",
    "mixed_appended_raw_zlib.vtu",
    "mixed_appended_base64.vtu",
    "mixed_appended_base64_zlib.vtu",
    "mixed_bigendian.vtu",
    "mixed_bigendian_binary.vtu",
    "mixed_int32_ids.vtu",
    "mixed_appended_raw_lz4.vtu",
];

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn ascii_fixture_has_the_mesh_that_was_written() -> R {
    let m = read(&fixture("mixed_ascii.vtu"))?;
    use CellType::*;
    assert_eq!(
        m.types,
        vec![Hexahedron, Pyramid, Tetra, Wedge, Triangle, Quad, Line, Vertex, Polygon]
    );
    assert_eq!(m.points.len(), 12);
    assert_eq!(m.points[11], [0.1 / 3.0, -1.0 / 7.0, 1e-300]);
    assert_eq!(m.points[8], [0.5, 0.5, 1.7]);
    assert_eq!(m.cell(3), &[1, 9, 2, 5, 10, 6]);
    assert_eq!(m.cell(8), &[0, 11, 1, 9, 10]);
    let t = field(&m, true, "temperature")?;
    #[allow(clippy::cast_precision_loss)]
    let want: Vec<f32> = (0..12).map(|i| i as f32 * 0.1 + 1.0 / 3.0).collect();
    assert_eq!(bits(t.values()), bits(&want));
    let v = field(&m, true, "velocity")?;
    assert_eq!(v.components(), 3);
    #[allow(clippy::cast_possible_truncation)]
    let want = [
        (-1.0f64 / 7.0) as f32,
        -(0.1f64 / 3.0) as f32,
        (1e-300f64 * 0.5) as f32,
    ];
    assert_eq!(bits(v.tuple(11)), bits(&want));
    assert_eq!(field(&m, true, "flag")?.values()[11], 57.0);
    assert_eq!(
        field(&m, false, "material")?.values(),
        &[1.0, 2.0, 3.0, 4.0, 5.0, -6.0, 7.0, -8.0, 9.0]
    );
    let s = field(&m, false, "stress & strain")?;
    assert_eq!(s.components(), 6);
    assert_eq!(s.tuple(8), &[9.0, 9.25, 9.5, 9.75, 10.0, 10.25]);
    assert_eq!(field(&m, false, "ids64")?.values()[8], 8_000_024.0);
    assert!(
        m.cell_data.get("label").is_none(),
        "string arrays are skipped"
    );
    assert!(m.point_data.get("TIME").is_none() && m.cell_data.get("TIME").is_none());
    Ok(())
}

#[test]
fn every_encoding_gives_the_same_mesh() -> R {
    let want = read(&fixture("mixed_ascii.vtu"))?;
    for name in ENCODINGS {
        let got = read(&fixture(name)).map_err(|e| format!("{name}: {e}"))?;
        assert_eq!(got.points.len(), want.points.len(), "{name}");
        for (a, b) in got.points.iter().zip(&want.points) {
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{name}");
        }
        assert_eq!(got.types, want.types, "{name}");
        assert_eq!(got.offsets, want.offsets, "{name}");
        assert_eq!(got.connectivity, want.connectivity, "{name}");
        for (g, w) in [
            (&got.point_data, &want.point_data),
            (&got.cell_data, &want.cell_data),
        ] {
            assert_eq!(g.len(), w.len(), "{name}");
            for (a, b) in g.iter().zip(w.iter()) {
                assert_eq!(a.name(), b.name(), "{name}");
                assert_eq!(a.components(), b.components(), "{name}");
                assert_eq!(bits(a.values()), bits(b.values()), "{name}: {}", a.name());
            }
        }
    }
    Ok(())
}

#[test]
fn lzma_is_a_clean_unsupported_error() {
    let p = fixture("mixed_binary_lzma.vtu");
    let e = io::read(&p).map(|_| ()).err();
    assert!(matches!(e, Some(ImportError::Unsupported { .. })), "{e:?}");
    let msg = e.map(|e| e.to_string()).unwrap_or_default();
    assert!(
        msg.contains("mixed_binary_lzma.vtu") && msg.contains("LZMA"),
        "{msg}"
    );
}

#[test]
fn two_pieces_are_concatenated() -> R {
    let one = read(&fixture("mixed_ascii.vtu"))?;
    let two = read(&fixture("mixed_two_pieces.vtu"))?;
    assert_eq!(two.points.len(), 24);
    assert_eq!(two.num_cells(), 18);
    assert_eq!(&two.points[12..], &one.points[..]);
    for i in 0..9 {
        assert_eq!(two.types[i + 9], one.types[i]);
        let shifted: Vec<u32> = one.cell(i).iter().map(|v| v + 12).collect();
        assert_eq!(two.cell(i + 9), &shifted[..]);
        assert_eq!(two.cell(i), one.cell(i));
    }
    let t2 = field(&two, true, "temperature")?;
    let t1 = field(&one, true, "temperature")?;
    assert_eq!(&t2.values()[12..], t1.values());
    let s2 = field(&two, false, "stress & strain")?;
    assert_eq!(
        s2.tuple(17),
        field(&one, false, "stress & strain")?.tuple(8)
    );
    Ok(())
}

#[test]
fn meshio_single_stream_base64() -> R {
    // meshio encodes the header and the data of an uncompressed array as ONE base64 stream.
    let b = read(&fixture("meshio_binary.vtu"))?;
    let z = read(&fixture("meshio_zlib.vtu"))?;
    let a = read(&fixture("meshio_ascii.vtu"))?;
    assert_eq!(b, z);
    assert_eq!(b.points[4], [1.0 / 3.0, 2.0 / 3.0, 1.0 + 1e-9]);
    assert_eq!(
        b.types,
        vec![CellType::Tetra, CellType::Tetra, CellType::Triangle]
    );
    assert_eq!(b.cell(1), &[1, 2, 3, 4]);
    assert_eq!(
        field(&b, true, "rho")?.values(),
        &[0.5, 1.5, 2.5, 3.5, 4.25]
    );
    assert_eq!(field(&b, false, "region")?.values(), &[7.0, 8.0, 9.0]);
    assert_eq!(tuple(&b, true, "v", 1)?, vec![2.0, 0.0, 0.0]);
    // meshio's ascii has 12 significant digits only.
    assert_eq!(a.connectivity, b.connectivity);
    assert!((a.points[4][0] - 1.0 / 3.0).abs() < 1e-11);
    Ok(())
}

#[test]
fn polydata_cells_in_vtk_order() -> R {
    let a = read(&fixture("poly_ascii.vtp"))?;
    let z = read(&fixture("poly_appended_zlib.vtp"))?;
    assert_eq!(a, z);
    use CellType::*;
    assert_eq!(
        a.types,
        vec![
            Vertex,
            PolyVertex,
            Line,
            PolyLine,
            Triangle,
            Quad,
            Polygon,
            TriangleStrip
        ]
    );
    assert_eq!(a.cell(1), &[1, 2]);
    assert_eq!(a.cell(6), &[2, 3, 7, 9, 6]);
    assert_eq!(a.cell(7), &[4, 5, 8, 9, 6]);
    // VTK's cell ids: verts, lines, polys, strips (VTK gives the strip cellid 70).
    assert_eq!(
        field(&a, false, "cellid")?.values(),
        &[0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0]
    );
    assert_eq!(a.points[9], [1.0, 2.0, f64::from(0.9f32)]);
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Writer: round trips

/// A k×k×k block of cubes, each split into 6 tetrahedra, with awkward coordinates.
fn cube_mesh(k: u32) -> Result<TetMesh, Box<dyn std::error::Error>> {
    let n = k + 1;
    let id = |i: u32, j: u32, l: u32| i + n * (j + n * l);
    let mut pts = Vec::new();
    for l in 0..n {
        for j in 0..n {
            for i in 0..n {
                let (x, y, z) = (f64::from(i), f64::from(j), f64::from(l));
                pts.push([
                    x / 3.0 + 1e-17 * y,
                    y * 0.1 - 1e-300,
                    z / 7.0 + 12_345.678_9,
                ]);
            }
        }
    }
    let perms = [
        [0, 1, 2],
        [0, 2, 1],
        [1, 0, 2],
        [1, 2, 0],
        [2, 0, 1],
        [2, 1, 0],
    ];
    let mut cells = Vec::new();
    for l in 0..k {
        for j in 0..k {
            for i in 0..k {
                for p in perms {
                    let mut c = [i, j, l];
                    let mut tet = [id(c[0], c[1], c[2]); 4];
                    for (s, &axis) in p.iter().enumerate() {
                        c[axis] += 1;
                        tet[s + 1] = id(c[0], c[1], c[2]);
                    }
                    cells.push(tet);
                }
            }
        }
    }
    let mut m = TetMesh::new(pts, cells)?;
    let np = m.num_points();
    let nc = m.num_cells();
    #[allow(clippy::cast_precision_loss)]
    let s: Vec<f32> = (0..np).map(|i| (i as f32).sqrt() * -1.1e-3).collect();
    let mut s = s;
    s[0] = -0.0;
    s[1] = f32::MIN_POSITIVE / 8.0; // subnormal
    s[2] = f32::MAX;
    s[3] = 1.0e-38;
    m.insert_point_field(Field::scalar("scalar <&\"'>", s)?)?;
    #[allow(clippy::cast_precision_loss)]
    let v: Vec<f32> = (0..np * 3).map(|i| (i as f32) * 0.37 - 5.0).collect();
    m.insert_point_field(Field::new("velocity", 3, v)?)?;
    #[allow(clippy::cast_precision_loss)]
    let t: Vec<f32> = (0..nc * 6).map(|i| 1.0 / (i as f32 + 0.5)).collect();
    m.insert_cell_field(Field::new("tensor", 6, t)?)?;
    #[allow(clippy::cast_precision_loss)]
    let c: Vec<f32> = (0..nc).map(|i| (i % 7) as f32).collect();
    m.insert_cell_field(Field::scalar("region", c)?)?;
    Ok(m)
}

fn assert_same(mesh: &TetMesh, got: &MixedMesh, what: &str) {
    assert_eq!(got.points.len(), mesh.num_points(), "{what}");
    for (a, b) in got.points.iter().zip(mesh.points()) {
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{what}");
    }
    assert!(got.types.iter().all(|&t| t == CellType::Tetra), "{what}");
    assert_eq!(got.num_cells(), mesh.num_cells(), "{what}");
    assert_eq!(got.connectivity, mesh.cells().as_flattened(), "{what}");
    for (g, w) in [
        (&got.point_data, mesh.point_data()),
        (&got.cell_data, mesh.cell_data()),
    ] {
        assert_eq!(g.len(), w.len(), "{what}");
        for (a, b) in g.iter().zip(w.iter()) {
            assert_eq!(a.name(), b.name(), "{what}");
            assert_eq!(a.components(), b.components(), "{what}");
            assert_eq!(bits(a.values()), bits(b.values()), "{what}: {}", a.name());
        }
    }
}

#[test]
fn round_trip_binary_and_ascii_is_exact() -> R {
    // 12³ cubes × 6 = 10 368 tets: connectivity spans many 32 KiB blocks.
    let mesh = cube_mesh(12)?;
    let dir = tempfile::tempdir()?;
    for (ascii, name) in [(false, "rt_binary.vtu"), (true, "rt_ascii.vtu")] {
        let p = dir.path().join(name);
        io::write(&mesh, &p, &WriteOptions::DEFAULT.with_ascii(ascii))?;
        let got = read(&p)?;
        assert_same(&mesh, &got, name);
        // For checking by hand with VTK's reader.
        if let Some(out) = std::env::var_os("TETVIS_VTU_OUT") {
            std::fs::copy(&p, Path::new(&out).join(name))?;
        }
        let text = std::fs::read(&p)?;
        let head = String::from_utf8_lossy(&text).into_owned();
        assert!(head.contains("header_type=\"UInt64\""), "{name}");
        assert!(head.contains("type=\"Float64\" Name=\"Points\""), "{name}");
        assert!(
            head.contains("type=\"Int64\" Name=\"connectivity\""),
            "{name}"
        );
        assert!(head.contains("type=\"UInt8\" Name=\"types\""), "{name}");
        assert!(
            head.contains("Name=\"scalar &lt;&amp;&quot;&apos;&gt;\""),
            "{name}"
        );
        if ascii {
            assert!(
                head.contains("format=\"ascii\"") && !head.contains("compressor"),
                "{name}"
            );
        } else {
            assert!(
                head.contains("compressor=\"vtkZLibDataCompressor\""),
                "{name}"
            );
            assert!(head.contains("<AppendedData encoding=\"raw\">"), "{name}");
            assert!(head.contains("type=\"Float32\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"appended\""), "{name}");
            // Compressed well below the 570 KB of raw data.
            assert!(text.len() < 400_000, "{}", text.len());
        }
    }
    Ok(())
}

#[test]
fn round_trip_empty_mesh() -> R {
    let mesh = TetMesh::new(Vec::new(), Vec::new())?;
    let dir = tempfile::tempdir()?;
    for ascii in [false, true] {
        let p = dir.path().join("empty.vtu");
        io::write(&mesh, &p, &WriteOptions::DEFAULT.with_ascii(ascii))?;
        let got = read(&p)?;
        assert_eq!(got.points.len(), 0);
        assert_eq!(got.num_cells(), 0);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Malformed input

fn err_of(name: &str, bytes: &[u8]) -> String {
    match read_bytes(name, bytes) {
        Ok(_) => String::from("<no error>"),
        Err(e) => e.to_string(),
    }
}

const ONE_TET: &str = r#"<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0">
<UnstructuredGrid>
<Piece NumberOfPoints="4" NumberOfCells="1">
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>
<Cells>
<DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
<DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">10</DataArray>
</Cells>
</Piece>
</UnstructuredGrid>
</VTKFile>
"#;

#[test]
fn malformed_ascii_documents() -> R {
    assert_eq!(read_bytes("ok.vtu", ONE_TET.as_bytes())?.num_cells(), 1);
    let cases: &[(&str, &str, &str, &[&str])] = &[
        (
            "NumberOfCells=\"1\"",
            "NumberOfCells=\"1000000000000\"",
            "huge.vtu",
            &["line 8", "1000000000000"],
        ),
        (
            "NumberOfPoints=\"4\"",
            "NumberOfPoints=\"1000000000000\"",
            "hugep.vtu",
            &["line 5", "1000000000000"],
        ),
        (">4</", ">5</", "offs.vtu", &["line 8", "last offset is 5"]),
        (
            "0 1 2 3</",
            "0 1 2 7</",
            "range.vtu",
            &["line 7", "point 7"],
        ),
        ("0 1 2 3</", "0 1 2 -3</", "neg.vtu", &["line 7", "\"-3\""]),
        (
            "0 1 2 3</",
            "0 1 2 3.5</",
            "frac.vtu",
            &["line 7", "\"3.5\""],
        ),
        (
            "0 1 0 0 0 1</",
            "0 1 0 0 0 zz</",
            "num.vtu",
            &["line 5", "\"zz\""],
        ),
        (
            ">10</",
            ">99</",
            "type.vtu",
            &["line 9", "cell 0 is VTK cell type 99"],
        ),
        (">10</", ">42</", "poly.vtu", &["line 9", "VTK_POLYHEDRON"]),
        (">10</", ">300</", "big.vtu", &["line 9", "\"300\""]),
        (
            "type=\"Int32\" Name=\"offsets\"",
            "type=\"Bit\" Name=\"offsets\"",
            "bit.vtu",
            &["line 8", "\"Bit\""],
        ),
        (
            "format=\"ascii\">4<",
            "format=\"hex\">4<",
            "fmt.vtu",
            &["line 8", "\"hex\""],
        ),
        (
            "type=\"UnstructuredGrid\"",
            "type=\"ImageData\"",
            "img.vtu",
            &["line 2", "ImageData"],
        ),
        ("</Cells>", "</Cels>", "tag.vtu", &["bad XML"]),
        (
            "<VTKFile",
            "<VTKFail",
            "root.vtu",
            &["root element is <VTKFail>"],
        ),
        (
            "version=\"1.0\"",
            "version=\"1.0\" header_type=\"UInt16\"",
            "hdr.vtu",
            &["line 2", "UInt16"],
        ),
        (
            "version=\"1.0\"",
            "version=\"1.0\" byte_order=\"Middle\"",
            "bo.vtu",
            &["line 2", "Middle"],
        ),
        (
            "format=\"ascii\">4<",
            "format=\"appended\" offset=\"0\">4<",
            "app.vtu",
            &["line 8", "no <AppendedData>"],
        ),
    ];
    for (from, to, name, needles) in cases {
        let text = ONE_TET.replace(from, to);
        assert_ne!(text, ONE_TET, "{name}: pattern {from} not found");
        let e = err_of(name, text.as_bytes());
        assert!(e.contains(name), "{name}: {e}");
        for n in *needles {
            assert!(e.contains(n), "{name}: expected {n:?} in {e}");
        }
    }
    // Two cells, offsets going backwards.
    let text = ONE_TET
        .replace("NumberOfCells=\"1\"", "NumberOfCells=\"2\"")
        .replace(">4</", ">4 3</")
        .replace(">10</", ">10 10</");
    let e = err_of("mono.vtu", text.as_bytes());
    assert!(
        e.contains("mono.vtu, line 8") && e.contains("smaller than the one before"),
        "{e}"
    );
    // Truncated anywhere in the XML.
    for cut in (0..ONE_TET.len() - 12).step_by(7) {
        let e = err_of("cut.vtu", &ONE_TET.as_bytes()[..cut]);
        assert!(e.starts_with("cut.vtu"), "cut at {cut}: {e}");
    }
    Ok(())
}

/// A two-tet mesh in inline binary: `Points` (Float64, 6 values), one zlib block if `zlib`.
fn binary_doc(points_b64: &str, compressor: &str, header: &str) -> String {
    format!(
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="{header}"{compressor}>
<UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
<Points><DataArray type="Float64" NumberOfComponents="3" format="binary">
{points_b64}
</DataArray></Points>
<Cells>
<DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
<DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">10</DataArray>
</Cells></Piece></UnstructuredGrid></VTKFile>"#
    )
}

fn b64(bytes: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn zlib(bytes: &[u8]) -> Result<Vec<u8>, std::io::Error> {
    use std::io::Write as _;
    let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    e.write_all(bytes)?;
    e.finish()
}

fn pts_bytes() -> Vec<u8> {
    [0.0f64, 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect()
}

#[test]
fn malformed_binary_data() -> R {
    let data = pts_bytes();
    let z = zlib(&data)?;
    let header = |nb: u64, bs: u64, last: u64, cs: &[u64]| -> Vec<u8> {
        let mut h: Vec<u8> = [nb, bs, last]
            .iter()
            .flat_map(|v| (*v as u32).to_le_bytes())
            .collect();
        h.extend(cs.iter().flat_map(|v| (*v as u32).to_le_bytes()));
        h
    };
    let comp = " compressor=\"vtkZLibDataCompressor\"";
    let zlen = z.len() as u64;
    let short = zlib(&data[..88])?;
    let long = zlib(&[&data[..], &[7u8; 8]].concat())?;
    let good = binary_doc(
        &(b64(&header(1, 96, 0, &[zlen])) + &b64(&z)),
        comp,
        "UInt32",
    );
    let m = read_bytes("good.vtu", good.as_bytes())?;
    assert_eq!(m.points[3], [0.0, 0.0, 1.0]);
    // Uncompressed, header and data as one stream and as two.
    let mut one = 96u32.to_le_bytes().to_vec();
    one.extend_from_slice(&data);
    for text in [b64(&one), b64(&96u32.to_le_bytes()) + &b64(&data)] {
        assert_eq!(
            read_bytes("u.vtu", binary_doc(&text, "", "UInt32").as_bytes())?.points,
            m.points
        );
    }
    // Compressed, header and blocks as one stream (16-byte header: not a multiple of 3).
    let single = b64(&[header(1, 96, 0, &[zlen]), z.clone()].concat());
    assert_eq!(
        read_bytes("s.vtu", binary_doc(&single, comp, "UInt32").as_bytes())?.points,
        m.points
    );
    // The same with a UInt64 header (32 bytes), separately and as one stream.
    let h64: Vec<u8> = [1u64, 96, 0, zlen]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    for text in [
        b64(&h64) + &b64(&z),
        b64(&[h64.clone(), z.clone()].concat()),
    ] {
        assert_eq!(
            read_bytes("h64.vtu", binary_doc(&text, comp, "UInt64").as_bytes())?.points,
            m.points
        );
    }
    // With line breaks inside the base64.
    let broken: String = b64(&one)
        .chars()
        .enumerate()
        .flat_map(|(i, c)| {
            if i % 10 == 9 {
                vec![c, '\n', ' ']
            } else {
                vec![c]
            }
        })
        .collect();
    assert_eq!(
        read_bytes("nl.vtu", binary_doc(&broken, "", "UInt32").as_bytes())?.points,
        m.points
    );

    let cases: Vec<(String, &str, Vec<&str>)> = vec![
        // Bad base64.
        (
            binary_doc(
                &(b64(&header(1, 96, 0, &[zlen])) + "!!!!" + &b64(&z)),
                comp,
                "UInt32",
            ),
            "b64.vtu",
            vec!["byte ", "invalid base64"],
        ),
        // Corrupt zlib.
        (
            binary_doc(
                &(b64(&header(1, 96, 0, &[zlen]))
                    + &b64(&[0x78, 0x9c, 0xff, 0xff, 0x00, 0x11, 0x22, 0x33, 0x44])),
                comp,
                "UInt32",
            ),
            "zlib.vtu",
            vec!["byte ", "zlib"],
        ),
        // A block inflates to fewer bytes than its header says, or to more.
        (
            binary_doc(
                &(b64(&header(1, 96, 0, &[short.len() as u64])) + &b64(&short)),
                comp,
                "UInt32",
            ),
            "short.vtu",
            vec!["inflates to 88 bytes, its header says 96"],
        ),
        (
            binary_doc(
                &(b64(&header(1, 96, 0, &[long.len() as u64])) + &b64(&long)),
                comp,
                "UInt32",
            ),
            "long.vtu",
            vec!["more than the 96 bytes"],
        ),
        // Absurd block count.
        (
            binary_doc(&b64(&header(1_000_000_000, 96, 0, &[zlen])), comp, "UInt32"),
            "nb.vtu",
            vec!["1000000000"],
        ),
        // Absurd uncompressed size.
        (
            binary_doc(
                &(b64(&header(1, 4_000_000_000, 0, &[zlen])) + &b64(&z)),
                comp,
                "UInt32",
            ),
            "ratio.vtu",
            vec!["more than compression allows"],
        ),
        // Compressed size past the end.
        (
            binary_doc(
                &(b64(&header(1, 96, 0, &[zlen + 100])) + &b64(&z)),
                comp,
                "UInt32",
            ),
            "past.vtu",
            vec!["past the end"],
        ),
        // Uncompressed byte count past the end.
        (
            binary_doc(
                &b64(&[&4000u32.to_le_bytes()[..], &data].concat()),
                "",
                "UInt32",
            ),
            "count.vtu",
            vec!["4000"],
        ),
        // Wrong value count.
        (
            binary_doc(
                &b64(&[&88u32.to_le_bytes()[..], &data[..88]].concat()),
                "",
                "UInt32",
            ),
            "n.vtu",
            vec!["11 values", "4 × 3"],
        ),
        // Not a whole number of values.
        (
            binary_doc(
                &b64(&[&90u32.to_le_bytes()[..], &data[..90]].concat()),
                "",
                "UInt32",
            ),
            "odd.vtu",
            vec!["90 data bytes"],
        ),
        // Empty.
        (
            binary_doc("", comp, "UInt32"),
            "empty.vtu",
            vec!["line 3", "0 values"],
        ),
        (
            binary_doc("AQAAAA==", comp, "UInt32"),
            "hdr.vtu",
            vec!["byte ", "compression header"],
        ),
        // Unknown compressor.
        (
            binary_doc(
                &b64(&one),
                " compressor=\"vtkZstdDataCompressor\"",
                "UInt32",
            ),
            "zstd.vtu",
            vec!["vtkZstdDataCompressor"],
        ),
    ];
    for (doc, name, needles) in cases {
        let e = err_of(name, doc.as_bytes());
        assert!(e.starts_with(name), "{name}: {e}");
        for n in needles {
            assert!(e.contains(n), "{name}: expected {n:?} in {e}");
        }
    }
    Ok(())
}

#[test]
fn truncated_and_corrupted_fixtures_never_panic() -> R {
    for name in [
        "mixed_appended_raw.vtu",
        "mixed_appended_raw_zlib.vtu",
        "mixed_binary_zlib.vtu",
        "mixed_appended_base64_zlib.vtu",
        "mixed_appended_raw_lz4.vtu",
        "poly_appended_zlib.vtp",
    ] {
        let bytes = std::fs::read(fixture(name))?;
        let full = read_bytes(name, &bytes)?;
        let blob = bytes
            .windows(3)
            .position(|w| w == b"  _")
            .unwrap_or(bytes.len());
        for cut in (0..bytes.len()).step_by(13) {
            match read_bytes(name, &bytes[..cut]) {
                Err(e) => assert!(e.to_string().starts_with(name), "{e}"),
                // Only a cut in the closing tags after the data may still read, and completely.
                Ok(m) => {
                    assert!(cut > blob, "{name}: cut at {cut} read");
                    assert_eq!(m, full);
                }
            }
        }
        // Corrupt single bytes everywhere (a cheap fuzz): errors or meshes, never panics.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..600 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            let mut b = bytes.clone();
            let i = (seed % b.len() as u64) as usize;
            b[i] = (seed >> 32) as u8;
            if let Err(e) = read_bytes(name, &b) {
                assert!(e.to_string().starts_with(name), "{e}");
            }
        }
    }
    // A raw appended blob cut in the middle: named with a byte offset.
    let bytes = std::fs::read(fixture("mixed_appended_raw.vtu"))?;
    let blob = bytes
        .windows(17)
        .position(|w| w == b"\n  </AppendedData")
        .unwrap_or(0);
    let e = err_of("cut.vtu", &bytes[..blob.saturating_sub(100)]);
    assert!(
        e.starts_with("cut.vtu, byte ") && e.contains("remain"),
        "{e}"
    );
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Timing (by hand): cargo test --release -p tetvis-mesh --test lib io_vtu -- --ignored --nocapture

#[test]
#[ignore = "timing; needs the 1M-tet mesh made by make_meshes.py"]
fn time_reading_ball_1m() -> R {
    // Where the README's peer setup puts it: ~/tetvis-peers/.data/meshes/.
    let p = std::env::var_os("TETVIS_BENCH_VTU").map_or_else(
        || {
            PathBuf::from(std::env::var_os("HOME").unwrap_or_default())
                .join("tetvis-peers/.data/meshes/ball_1m.vtu")
        },
        PathBuf::from,
    );
    if !p.is_file() {
        println!("note: {} not found; skipping", p.display());
        return Ok(());
    }
    let bytes = std::fs::read(&p)?;
    let mut best = f64::INFINITY;
    let mut m = MixedMesh::new();
    for _ in 0..7 {
        let t = std::time::Instant::now();
        m = read_bytes("ball_1m.vtu", &bytes)?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    println!(
        "vtu read {}: {} points, {} cells: best of 7 {:.1} ms (from memory, {} threads)",
        p.display(),
        m.points.len(),
        m.num_cells(),
        best * 1e3,
        rayon::current_num_threads()
    );
    let t = std::time::Instant::now();
    let _ = read(&p)?;
    println!(
        "vtu read incl. file read: {:.1} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    let (mesh, _) = TetMesh::from_mixed(m)?;
    let dir = tempfile::tempdir()?;
    for ascii in [false, true] {
        let out = std::env::var_os("TETVIS_VTU_OUT").map_or_else(
            || dir.path().join(if ascii { "a.vtu" } else { "b.vtu" }),
            |d| {
                PathBuf::from(d).join(if ascii {
                    "ball_1m_ascii.vtu"
                } else {
                    "ball_1m_binary.vtu"
                })
            },
        );
        let t = std::time::Instant::now();
        io::write(&mesh, &out, &WriteOptions::DEFAULT.with_ascii(ascii))?;
        let dt = t.elapsed().as_secs_f64();
        let size = std::fs::metadata(&out)?.len();
        let t = std::time::Instant::now();
        let back = read(&out)?;
        println!(
            "vtu write ({}): {:.1} ms, {:.1} MB; read back {:.1} ms ({})",
            if ascii { "ascii" } else { "binary zlib" },
            dt * 1e3,
            size as f64 / 1e6,
            t.elapsed().as_secs_f64() * 1e3,
            out.display()
        );
        assert_same(&mesh, &back, "ball");
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Regressions found while fuzzing the readers (fuzz/): in the code the fuzz targets run, then
// confirmed on their builds (with overflow checks, `cargo fuzz build -O -a`). Kept in
// fixtures/vtu/regressions/ so that the mutation test covers them too.

fn regression(name: &str) -> (PathBuf, ImportError) {
    crate::common::regression("vtu", name)
}

/// A huge offset in the second piece overflowed (a panic with overflow checks) when it was
/// shifted by the first piece's connectivity length, before the last offset was compared with
/// the connectivity. The offsets are checked first now.
#[test]
fn regression_second_piece_offset_overflow() {
    let (p, e) = regression("second_piece_offset_overflow.vtu");
    assert!(
        matches!(
            e,
            ImportError::Malformed {
                at: tetvis_mesh::Location::Line(15),
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        format!(
            "{}, line 15: Cells offsets: the last offset is 4294967295, but the connectivity \
             has 1 entries",
            p.display()
        )
    );
}
