//! Integration tests: io_legacy (VTK legacy `.vtk` reader and writer).
//!
//! Expected values at given indices were read by hand with VTK 9.7.1's `vtkDataSetReader`
//! (and, where it reads the file, meshio 5.3.5) and are asserted exactly.

use std::path::{Path, PathBuf};

use tetvis_mesh::io::{read_bytes, vtk_legacy, Dataset, Format, WriteOptions};
use tetvis_mesh::CellType;
use tetvis_mesh::{Field, FieldSet, Grid, GridGeometry, ImportError, MixedMesh, TetMesh};

type R = Result<(), Box<dyn std::error::Error>>;

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/legacy")).join(name)
}

fn dataset(rel: &str) -> Option<PathBuf> {
    crate::common::dataset(rel)
}

fn read(path: &Path) -> Result<Dataset, ImportError> {
    tetvis_mesh::io::read(path)
}

fn mixed(d: Dataset) -> Result<MixedMesh, String> {
    match d {
        Dataset::Unstructured(m) => Ok(m),
        Dataset::Grid(_) => Err("expected an unstructured mesh, got a grid".into()),
    }
}

fn grid(d: Dataset) -> Result<Grid, String> {
    match d {
        Dataset::Grid(g) => Ok(g),
        Dataset::Unstructured(_) => Err("expected a grid, got an unstructured mesh".into()),
    }
}

fn field<'a>(s: &'a FieldSet, name: &str) -> Result<&'a Field, String> {
    s.get(name).ok_or_else(|| format!("no field '{name}'"))
}

fn names(s: &FieldSet) -> Vec<(String, usize)> {
    s.iter()
        .map(|f| (f.name().to_owned(), f.components()))
        .collect()
}

fn counts(m: &MixedMesh) -> Vec<(u8, usize)> {
    m.type_counts()
        .into_iter()
        .map(|(t, n)| (t.vtk_code(), n))
        .collect()
}

fn reads_err(bytes: &[u8]) -> String {
    match read_bytes(Format::VtkLegacy, Path::new("bad.vtk"), bytes) {
        Ok(_) => "no error".into(),
        Err(e) => e.to_string(),
    }
}

// ------------------------------------------------------------------------ data sets

#[test]
fn oxygen_post() -> R {
    let Some(p) = dataset("vtk-plot3d-oxygen-post/post.vtk") else {
        return Ok(());
    };
    let m = mixed(read(&p)?)?;
    assert_eq!(m.points.len(), 2288);
    assert_eq!(counts(&m), vec![(10, 8750)]);
    assert_eq!(m.points[1144], [0.5, 0.0, 0.137_904_182_076_454_16]);
    assert_eq!(m.cell(4375), &[1007, 996, 1282, 995]);
    assert_eq!(names(&m.point_data), vec![("Pressure".into(), 1)]);
    let f = field(&m.point_data, "Pressure")?;
    assert_eq!(f.values()[1144], 0.673_705_8);
    assert_eq!(f.values()[2287], 0.793_324_6);
    assert!(m.cell_data.is_empty());
    // Tetrahedral as it stands.
    let (t, conv) = TetMesh::from_mixed(m)?;
    assert_eq!(t.num_cells(), 8750);
    assert_eq!(conv.skipped_lower_dimension, 0);
    Ok(())
}

#[test]
fn vtk_unstructured_set() -> R {
    if let Some(p) = dataset("vtk-unstructured/tetraMesh.vtk") {
        let m = mixed(read(&p)?)?;
        assert_eq!((m.points.len(), counts(&m)), (55, vec![(10, 160)]));
        assert_eq!(m.cell(80), &[42, 38, 35, 4]);
        assert_eq!(
            m.points[27],
            [
                2.972_879_886_627_197_3,
                6.830_039_978_027_344,
                4.212_580_204_010_01
            ]
        );
        let f = field(&m.point_data, "scalars")?;
        assert_eq!(f.values().iter().sum::<f32>(), 168.0);
        assert!(m.cell_data.is_empty(), "CELL_DATA 160 with no arrays");
    }
    if let Some(p) = dataset("vtk-unstructured/notch_stress_fixed.vtk") {
        let m = mixed(read(&p)?)?;
        assert_eq!(m.points.len(), 3537);
        assert_eq!(counts(&m), vec![(12, 2188), (13, 4)]);
        assert_eq!(
            m.cell(1096),
            &[3035, 3039, 2342, 2343, 802, 806, 2351, 2350]
        );
        assert_eq!(
            m.points[1768],
            [0.160_273_617_717_547_64, 0.071_483_520_209_964_97, 0.01]
        );
        assert_eq!(
            names(&m.point_data),
            vec![
                ("Nodal Stress-0".into(), 1),
                ("Nodal Stress".into(), 6),
                ("Nodal Stress-normed".into(), 1)
            ]
        );
        let s = field(&m.point_data, "Nodal Stress")?;
        assert_eq!(
            s.tuple(1768),
            &[
                1_144_569.5,
                -88_641.85,
                -420.376_6,
                -461_507.12,
                -453.190_12,
                173.169_74
            ]
        );
        assert_eq!(
            field(&m.point_data, "Nodal Stress-normed")?.values()[1768],
            1_237_289.8
        );
    }
    if let Some(p) = dataset("vtk-unstructured/hexa.vtk") {
        let m = mixed(read(&p)?)?;
        assert_eq!((m.points.len(), counts(&m)), (12167, vec![(12, 10648)]));
        assert_eq!(
            m.cell(5324),
            &[5819, 5820, 5843, 5842, 6348, 6349, 6372, 6371]
        );
        assert_eq!(field(&m.point_data, "scalars")?.values()[6083], 0.753_065);
        assert_eq!(field(&m.point_data, "scalars")?.values()[12166], 15.814_377);
    }
    if let Some(p) = dataset("vtk-unstructured/uGridEx.vtk") {
        uGridEx_checks(&mixed(read(&p)?)?)?;
    }
    if let Some(p) = dataset("vtk-unstructured/ironProt.vtk") {
        let g = grid(read(&p)?)?;
        assert_eq!(g.dims(), [68, 68, 68]);
        assert_eq!(
            g.geometry(),
            &GridGeometry::Uniform {
                origin: [0.0; 3],
                spacing: [1.0; 3]
            }
        );
        let f = field(&g.point_data, "scalars")?;
        assert_eq!(f.num_tuples(), 314_432);
        assert_eq!(
            f.values().iter().map(|&v| f64::from(v)).sum::<f64>(),
            4_131_089.0
        );
        assert_eq!(f.range(), [0.0, 255.0]);
        assert_eq!(g.num_cells(), 300_763);
    }
    if let Some(p) = dataset("vtk-unstructured/blow.vtk") {
        let m = mixed(read(&p)?)?;
        assert_eq!(
            (m.points.len(), counts(&m)),
            (687, vec![(5, 928), (9, 129)])
        );
        assert_eq!(m.cell(528), &[378, 189, 190]);
        assert_eq!(m.point_data.len(), 20);
        for s in 0..10 {
            assert_eq!(
                field(&m.point_data, &format!("displacement{s}"))?.components(),
                3
            );
            assert_eq!(
                field(&m.point_data, &format!("thickness{s}"))?.components(),
                1
            );
        }
        assert_eq!(
            field(&m.point_data, "displacement9")?.tuple(343),
            &[0.633_594, -1.500_82, 1.101_154]
        );
        assert_eq!(field(&m.point_data, "thickness9")?.values()[686], 1.114_885);
    }
    Ok(())
}

#[allow(non_snake_case)]
fn uGridEx_checks(m: &MixedMesh) -> R {
    assert_eq!(m.points.len(), 27);
    let codes: Vec<u8> = m.types.iter().map(|t| t.vtk_code()).collect();
    assert_eq!(codes, vec![12, 12, 10, 10, 7, 6, 9, 5, 5, 3, 3, 1]);
    assert_eq!(m.cell(5), &[18, 15, 19, 16, 20, 17]);
    assert_eq!(m.cell(6), &[22, 23, 20, 19]);
    assert_eq!(m.cell(11), &[25]);
    assert_eq!(field(&m.point_data, "scalars")?.values()[13], 13.0);
    assert_eq!(field(&m.point_data, "vectors")?.tuple(13), &[0.0, 0.0, 1.0]);
    Ok(())
}

#[test]
fn sfepy_set() -> R {
    if let Some(p) = dataset("sfepy-meshes/wheelset.vtk") {
        let m = mixed(read(&p)?)?;
        assert_eq!((m.points.len(), counts(&m)), (5457, vec![(10, 21934)]));
        assert_eq!(m.cell(10967), &[2058, 2157, 4605, 2217]);
        assert_eq!(
            m.points[2728],
            [0.68, -0.160_814_485_732_569_5, -0.214_906_738_760_570_7]
        );
        assert_eq!(names(&m.point_data), vec![("node_groups".into(), 1)]);
        assert_eq!(names(&m.cell_data), vec![("mat_id".into(), 1)]);
    }
    if let Some(p) = dataset("sfepy-meshes/bridge3d.vtk") {
        let m = mixed(read(&p)?)?;
        assert_eq!(
            (m.points.len(), counts(&m)),
            (881, vec![(3, 25), (12, 576)])
        );
        assert_eq!(m.cell(300), &[78, 79, 104, 103, 487, 491, 591, 587]);
        let mat = field(&m.cell_data, "mat_id")?;
        assert_eq!(mat.values().iter().sum::<f32>(), 626.0);
        assert_eq!(mat.values()[600], 2.0);
    }
    if let Some(p) = dataset("sfepy-meshes/hsphere8.vtk") {
        let m = mixed(read(&p)?)?;
        assert_eq!((m.points.len(), counts(&m)), (889, vec![(12, 648)]));
        assert_eq!(m.cell(324), &[454, 122, 121, 449, 714, 304, 299, 689]);
    }
    if let Some(p) = dataset("sfepy-meshes/cylinder.vtk") {
        let m = mixed(read(&p)?)?;
        assert_eq!((m.points.len(), counts(&m)), (354, vec![(10, 1348)]));
        assert_eq!(m.cell(674), &[308, 146, 243, 238]);
        // float points, kept exactly as their f32 values
        assert_eq!(m.points[177][0], f64::from(0.031_993_74_f32));
        assert_eq!(field(&m.cell_data, "mat_id")?.values()[674], 6.0);
    }
    Ok(())
}

#[test]
fn pyvista_set() -> R {
    if let Some(p) = dataset("pyvista-examples/hexbeam.vtk") {
        hexbeam_checks(&mixed(read(&p)?)?)?;
    }
    if let Some(p) = dataset("pyvista-examples/uniform.vtk") {
        uniform_checks(&grid(read(&p)?)?)?;
    }
    if let Some(p) = dataset("pyvista-examples/rectilinear.vtk") {
        let g = grid(read(&p)?)?;
        assert_eq!(g.dims(), [27, 28, 24]);
        assert_eq!(g.num_cells(), 16146);
        assert_eq!(g.points()[9072], [-350.0, -400.0, -275.0]);
        assert_eq!(g.point(26, 27, 23), [1350.0, 1350.0, 0.0]);
        let f = field(&g.cell_data, "Random Data")?;
        assert_eq!(f.values()[8073], 0.623_464_9);
        assert_eq!(f.values()[16145], 0.614_873_5);
        assert!(g.point_data.is_empty());
    }
    if let Some(p) = dataset("pyvista-examples/globe.vtk") {
        globe_checks(&mixed(read(&p)?)?)?;
    }
    Ok(())
}

fn hexbeam_checks(m: &MixedMesh) -> R {
    assert_eq!((m.points.len(), counts(m)), (99, vec![(12, 40)]));
    assert_eq!(m.cell(20), &[31, 40, 94, 85, 32, 41, 95, 86]);
    assert_eq!(m.points[49], [1.0, 1.0, 2.5]);
    assert_eq!(
        names(&m.point_data),
        vec![("sample_point_scalars".into(), 1), ("VTKorigID".into(), 1)]
    );
    assert_eq!(
        field(&m.point_data, "sample_point_scalars")?.values()[49],
        127.0
    );
    assert_eq!(field(&m.point_data, "VTKorigID")?.values()[98], 98.0);
    assert_eq!(
        field(&m.cell_data, "sample_cell_scalars")?.values()[20],
        21.0
    );
    Ok(())
}

fn uniform_checks(g: &Grid) -> R {
    assert_eq!(g.dims(), [10, 10, 10]);
    assert_eq!(
        g.geometry(),
        &GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [1.0; 3]
        }
    );
    let pf = field(&g.point_data, "Spatial Point Data")?;
    let cf = field(&g.cell_data, "Spatial Cell Data")?;
    assert_eq!((pf.num_tuples(), cf.num_tuples()), (1000, 729));
    assert_eq!(pf.values()[999], 729.0);
    assert_eq!(cf.values()[364], 64.0);
    assert_eq!(pf.values().iter().sum::<f32>(), 91125.0);
    Ok(())
}

fn globe_checks(m: &MixedMesh) -> R {
    assert_eq!((m.points.len(), counts(m)), (540, vec![(5, 980)]));
    assert_eq!(m.cell(490), &[43, 28, 27]);
    assert_eq!(
        m.points[270],
        [
            3.885_407_647_155_778_6e-7,
            3.496_930_175_798_554_5e-8,
            -6_371_000_000.0
        ]
    );
    let t = field(&m.point_data, "Texture Coordinates")?;
    assert_eq!(t.components(), 2);
    assert_eq!(t.tuple(270), &[0.514_285_74, 0.0]);
    Ok(())
}

#[test]
fn vector_field_set() -> R {
    if let Some(p) = dataset("vtk-vector-fields/office.binary.vtk") {
        let g = grid(read(&p)?)?;
        assert_eq!(g.dims(), [21, 20, 20]);
        assert_eq!(
            g.points()[4200],
            [0.009_999_998_845_160_007, 0.009_999_998_845_160_007, 1.25]
        );
        assert_eq!(field(&g.point_data, "scalars")?.values()[4200], -1.906_029);
        assert_eq!(
            field(&g.point_data, "vectors")?.tuple(4200),
            &[0.003_272_028, -0.002_011_026, -0.064_102_74]
        );
    }
    if let Some(p) = dataset("vtk-vector-fields/kitchen.vtk") {
        let g = grid(read(&p)?)?;
        assert_eq!(g.dims(), [28, 24, 17]);
        assert_eq!(g.num_cells(), 9936);
        let mut want = vec![("velocity".to_owned(), 3)];
        for s in [
            "p1", "u1", "v1", "w1", "ke", "ep", "h1", "c1", "c11", "c12", "c13", "c14", "c15",
            "c16", "c17", "hpor", "npor", "epor", "vpor",
        ] {
            want.push((s.into(), 1));
        }
        // VECTORS velocity, 15 float SCALARS and 4 bit SCALARS.
        assert_eq!(names(&g.point_data), want);
        assert_eq!(
            field(&g.point_data, "velocity")?.tuple(5712),
            &[-0.000_386_417_1, -0.003_501_82, 0.011_743_07]
        );
        assert_eq!(field(&g.point_data, "h1")?.values()[5712], 21_141.14);
        assert_eq!(field(&g.point_data, "ke")?.values()[11423], 7.855_706e-5);
        assert_eq!(field(&g.point_data, "hpor")?.range(), [0.0, 1.0]);
        assert_eq!(
            g.points()[5712],
            [
                0.009_999_998_845_160_007,
                f64::from(3.3_f32),
                f64::from(1.4_f32)
            ]
        );
    }
    if let Some(p) = dataset("vtk-vector-fields/carotid.vtk") {
        let g = grid(read(&p)?)?;
        assert_eq!(g.dims(), [76, 49, 45]);
        assert_eq!(
            g.geometry(),
            &GridGeometry::Uniform {
                origin: [100.0, 80.0, 1.0],
                spacing: [1.0; 3]
            }
        );
        assert_eq!(g.points()[83790], [138.0, 104.0, 23.0]);
        assert_eq!(field(&g.point_data, "scalars")?.values()[83790], 162.0);
        assert_eq!(
            field(&g.point_data, "vectors")?.tuple(167_579),
            &[-0.003_054, -0.000_909, -0.008_544]
        );
    }
    if let Some(p) = dataset("mayavi-fire-heart/heart.vtk") {
        let g = grid(read(&p)?)?;
        assert_eq!(g.dims(), [32, 32, 12]);
        assert_eq!(
            g.geometry(),
            &GridGeometry::Uniform {
                origin: [0.0; 3],
                spacing: [1.0, 1.0, 4.0]
            }
        );
        let f = field(&g.point_data, "scalars")?;
        assert_eq!(f.values()[12287], 18.0);
        assert_eq!(
            f.values().iter().map(|&v| f64::from(v)).sum::<f64>(),
            832_283.0
        );
    }
    Ok(())
}

// ------------------------------------------------------------------------ fixtures

/// Coordinates `make_fixtures.py` gives point `i`.
fn fixture_point(i: usize) -> [f64; 3] {
    let f = i as f64;
    [
        0.1 * (i % 3) as f64 + 0.01 * f,
        0.3 * ((i / 3) % 3) as f64 - 0.07 * f,
        0.7 * (i / 9) as f64 + 1.0 / (f + 3.0),
    ]
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-30)
}

#[test]
fn vtk_written_unstructured_grids() -> R {
    let mut seen = Vec::new();
    for name in [
        "ug_42_ascii.vtk",
        "ug_42_binary.vtk",
        "ug_51_ascii.vtk",
        "ug_51_binary.vtk",
    ] {
        let m = mixed(read(&fixture(name))?)?;
        let binary = name.contains("binary");
        use CellType::*;
        assert_eq!(
            m.types,
            vec![
                Tetra,
                Hexahedron,
                Wedge,
                Pyramid,
                Triangle,
                Quad,
                Polygon,
                TriangleStrip,
                Line,
                PolyLine,
                Vertex,
                PolyVertex,
                QuadraticEdge
            ],
            "{name}"
        );
        assert_eq!(m.cell(1), &[0, 1, 4, 3, 9, 10, 13, 12]);
        assert_eq!(m.cell(6), &[14, 15, 16, 17, 18]);
        assert_eq!(m.cell(11), &[0, 5, 19]);
        assert_eq!(m.points.len(), 20);
        for (i, p) in m.points.iter().enumerate() {
            let want = fixture_point(i);
            if binary {
                assert_eq!(*p, want, "{name} point {i}");
            } else {
                // VTK writes doubles with 11 significant digits in ASCII.
                assert!(
                    (0..3).all(|k| close(p[k], want[k], 1e-10)),
                    "{name} point {i}"
                );
            }
        }
        assert_eq!(
            names(&m.point_data),
            vec![
                ("temperature".into(), 1),
                ("velocity".into(), 3),
                ("normals".into(), 3),
                ("uv".into(), 2),
                ("strain".into(), 9),
                ("gid".into(), 1),
                ("long values".into(), 1),
                ("flags".into(), 1),
                ("pair".into(), 2),
                ("big".into(), 1),
                ("named".into(), 3),
            ],
            "{name}: the string array 'labels' is skipped"
        );
        assert_eq!(
            names(&m.cell_data),
            vec![
                ("rgba".into(), 4),
                ("stress".into(), 6),
                ("material".into(), 1)
            ]
        );
        let pd = &m.point_data;
        for i in 0..20usize {
            let fi = i as f64;
            assert_eq!(
                field(pd, "temperature")?.values()[i],
                (0.1 * fi - 0.5) as f32
            );
            assert_eq!(field(pd, "gid")?.values()[i], 1000.0 + i as f32);
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            assert_eq!(
                field(pd, "long values")?.values()[i],
                sign * fi as f32 * 100_000.0
            );
            assert_eq!(
                field(pd, "flags")?.values()[i],
                if i % 3 == 0 { 1.0 } else { 0.0 }
            );
            assert_eq!(
                field(pd, "pair")?.tuple(i),
                &[2.0 * i as f32 - 20.0, 2.0 * i as f32 - 19.0]
            );
            assert_eq!(field(pd, "big")?.values()[i], (1u64 << 40) as f32);
            for k in 0..3 {
                let j = 3 * i + k;
                assert_eq!(
                    field(pd, "velocity")?.tuple(i)[k],
                    (0.25 * j as f64 - 1.1) as f32
                );
                assert_eq!(field(pd, "named")?.tuple(i)[k], j as f32 * 0.5);
                assert_eq!(
                    field(pd, "normals")?.tuple(i)[k],
                    if j % 2 == 0 { 0.5 } else { -0.5 }
                );
            }
            for k in 0..9 {
                let want = ((9 * i + k) as f64 * 1e-3) as f32;
                assert_eq!(
                    field(pd, "strain")?.tuple(i)[k],
                    want,
                    "{name} strain {i} {k}"
                );
            }
        }
        let cd = &m.cell_data;
        for c in 0..13usize {
            assert_eq!(field(cd, "material")?.values()[c], 10.0 + c as f32);
            for k in 0..6 {
                assert_eq!(field(cd, "stress")?.tuple(c)[k], (6 * c + k) as f32 * 0.125);
            }
            for k in 0..4 {
                let byte = ((37 * (4 * c + k)) % 256) as f32;
                let got = field(cd, "rgba")?.tuple(c)[k];
                if binary {
                    assert_eq!(got, byte / 255.0);
                } else {
                    assert!(
                        close(f64::from(got), f64::from(byte / 255.0), 1e-5),
                        "{got}"
                    );
                }
            }
        }
        seen.push(m);
    }
    // 4.2 and 5.1 layouts give the same mesh, in each encoding.
    assert_eq!(seen[0], seen[2]);
    assert_eq!(seen[1], seen[3]);
    Ok(())
}

#[test]
fn vtk_written_grids() -> R {
    let a = grid(read(&fixture("sp_ascii.vtk"))?)?;
    let b = grid(read(&fixture("sp_binary.vtk"))?)?;
    assert_eq!(a, b);
    assert_eq!(a.dims(), [4, 3, 2]);
    assert_eq!(
        a.geometry(),
        &GridGeometry::Uniform {
            origin: [1.0, 2.0, 3.0],
            spacing: [0.5, 0.25, 2.0]
        }
    );
    let want: Vec<f32> = (0..24).map(|i| 0.5 * i as f32).collect();
    assert_eq!(field(&a.point_data, "density")?.values(), want.as_slice());
    assert_eq!(
        field(&a.cell_data, "cell id")?.values(),
        &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    );

    let a = grid(read(&fixture("sg_ascii.vtk"))?)?;
    let b = grid(read(&fixture("sg_binary.vtk"))?)?;
    assert_eq!(b.dims(), [3, 2, 2]);
    let pts = b.points();
    let mut n = 0;
    for k in 0..2 {
        for j in 0..2 {
            for i in 0..3 {
                let (fi, fj, fk) = (i as f64, j as f64, k as f64);
                let want = [
                    fi + 0.1 * fj * fk,
                    fj * 1.5 + 0.01 * fi,
                    fk * 2.0 - 0.3 * fi,
                ]
                .map(|v| f64::from(v as f32));
                assert_eq!(pts[n], want);
                assert!((0..3).all(|c| close(a.points()[n][c], want[c], 1e-6)));
                n += 1;
            }
        }
    }
    let flow: Vec<f32> = (0..36).map(|k| (k as f64 / 3.0) as f32).collect();
    assert_eq!(field(&b.point_data, "flow")?.values(), flow.as_slice());
    assert_eq!(field(&a.cell_data, "signed")?.values(), &[-5.0, 7.0]);
    assert_eq!(field(&b.cell_data, "signed")?.values(), &[-5.0, 7.0]);

    let a = grid(read(&fixture("rg_ascii.vtk"))?)?;
    let b = grid(read(&fixture("rg_binary.vtk"))?)?;
    let GridGeometry::Rectilinear { x, y, z } = b.geometry() else {
        return Err("not rectilinear".into());
    };
    assert_eq!(x, &[-1.0, 0.1, 2.5]);
    assert_eq!(y, &[0.0, 0.3, 0.7, 1.9].map(|v: f64| f64::from(v as f32)));
    assert_eq!(z, &[5.0, 9.0]);
    let want: Vec<f32> = (0..6).map(|i| (1.0 / (i as f64 + 1.0)) as f32).collect();
    assert_eq!(
        field(&b.cell_data, "Random Data")?.values(),
        want.as_slice()
    );
    assert_eq!(field(&a.point_data, "pid")?.values()[23], 69.0);
    assert_eq!(a.dims(), [3, 4, 2]);
    Ok(())
}

#[test]
fn vtk_written_polydata() -> R {
    let mut seen = Vec::new();
    for name in [
        "pd_42_ascii.vtk",
        "pd_42_binary.vtk",
        "pd_51_ascii.vtk",
        "pd_51_binary.vtk",
    ] {
        let m = mixed(read(&fixture(name))?)?;
        use CellType::*;
        // VTK's cell order (vertices, lines, polygons, strips), polygons by size.
        assert_eq!(
            m.types,
            vec![
                Vertex,
                PolyVertex,
                Line,
                PolyLine,
                Triangle,
                Quad,
                Polygon,
                TriangleStrip
            ],
            "{name}"
        );
        assert_eq!(m.cell(1), &[1, 2, 3]);
        assert_eq!(m.cell(6), &[7, 8, 9, 10, 11]);
        assert_eq!(m.cell(7), &[11, 12, 13, 14, 15]);
        let want: Vec<f32> = (0..8).map(|i| i as f32).collect();
        assert_eq!(field(&m.cell_data, "cell index")?.values(), want.as_slice());
        let nrm = field(&m.point_data, "Normals")?;
        assert_eq!(nrm.components(), 3);
        if name.contains("binary") {
            for (k, &v) in nrm.values().iter().enumerate() {
                assert_eq!(v, ((k % 7) as f64 / 7.0) as f32);
            }
            for (i, p) in m.points.iter().enumerate() {
                assert_eq!(*p, fixture_point(i).map(|v| f64::from(v as f32)));
            }
        }
        seen.push(m);
    }
    assert_eq!(seen[0], seen[2]);
    assert_eq!(seen[1], seen[3]);
    Ok(())
}

#[test]
fn cut_downs_of_the_data_sets() -> R {
    // post.vtk: 3.0 BINARY, dataset FIELD before POINTS.
    let m = mixed(read(&fixture("post_cut.vtk"))?)?;
    assert_eq!((m.points.len(), counts(&m)), (36, vec![(10, 40)]));
    assert_eq!(m.cell(20), &[14, 5, 23, 4]);
    assert_eq!(m.points[18], [0.5, 0.0, f64::from(0.009_471_594_f32)]);
    assert_eq!(field(&m.point_data, "Pressure")?.values()[18], 0.831_977_7);
    assert_eq!(field(&m.point_data, "Pressure")?.values()[35], 0.660_429_3);

    // notch_stress_fixed.vtk: 5.1 BINARY, int64 offsets, trailing space after SCALARS.
    let m = mixed(read(&fixture("notch_cut.vtk"))?)?;
    assert_eq!((m.points.len(), counts(&m)), (29, vec![(12, 3), (13, 2)]));
    assert_eq!(m.cell(2), &[19, 20, 22, 18, 6, 7, 8, 5]);
    assert_eq!(
        m.points[14],
        [0.024_610_934_866_640_066, 0.069_003_669_586_811_17, 0.01]
    );
    assert_eq!(
        field(&m.point_data, "Nodal Stress")?.tuple(14),
        &[
            998_823.8,
            455.064_4,
            -5.232_748,
            977.209_84,
            1.194_390_8,
            9.660_548
        ]
    );
    assert_eq!(
        field(&m.point_data, "Nodal Stress-0")?.values()[28],
        2_131_489.5
    );

    // ironProt.vtk: 1.0 BINARY, ASPECT_RATIO, unsigned_char, blank lines.
    let g = grid(read(&fixture("ironprot_cut.vtk"))?)?;
    assert_eq!(g.dims(), [4, 5, 6]);
    assert_eq!(
        g.geometry(),
        &GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [1.0; 3]
        }
    );
    assert_eq!(field(&g.point_data, "scalars")?.values()[60], 255.0);
    assert_eq!(field(&g.point_data, "scalars")?.values()[119], 131.0);

    // kitchen.vtk: 1.0 ASCII, blank line after the title, bit scalars.
    let g = grid(read(&fixture("kitchen_cut.vtk"))?)?;
    assert_eq!(g.dims(), [4, 3, 2]);
    assert_eq!(
        g.points()[12],
        [f64::from(2.8_f32), f64::from(0.9_f32), 0.5]
    );
    assert_eq!(
        field(&g.point_data, "velocity")?.tuple(12),
        &[-0.013_348_87, 0.005_604_918, 0.000_851_250_1]
    );
    assert_eq!(field(&g.point_data, "p1")?.values()[12], 0.031_433_78);
    assert_eq!(field(&g.point_data, "ke")?.values()[12], 9.999_999e-11);
    assert_eq!(field(&g.point_data, "hpor")?.values()[12], 1.0);

    // office.binary.vtk: 1.0 BINARY structured grid.
    let g = grid(read(&fixture("office_cut.vtk"))?)?;
    assert_eq!((g.dims(), g.num_cells()), ([3, 3, 2], 4));
    assert_eq!(g.points()[9], [f64::from(0.1_f32), f64::from(0.4_f32), 1.0]);
    assert_eq!(field(&g.point_data, "scalars")?.values()[9], -2.293_236);
    assert_eq!(
        field(&g.point_data, "vectors")?.tuple(17),
        &[0.003_198_288, 0.017_096_97, 0.005_698_375]
    );

    // blow.vtk: 1.0 ASCII, triangles and quads.
    let m = mixed(read(&fixture("blow_cut.vtk"))?)?;
    assert_eq!((m.points.len(), counts(&m)), (13, vec![(5, 4), (9, 3)]));
    assert_eq!(m.cell(3), &[7, 8, 9]);
    assert_eq!(
        field(&m.point_data, "displacement9")?.tuple(6),
        &[0.0, 0.0, -7.0]
    );
    assert_eq!(field(&m.point_data, "thickness9")?.values()[12], 1.104_767);

    // Verbatim copies of small data set files.
    uGridEx_checks(&mixed(read(&fixture("uGridEx.vtk"))?)?)?;
    hexbeam_checks(&mixed(read(&fixture("hexbeam.vtk"))?)?)?;
    uniform_checks(&grid(read(&fixture("uniform.vtk"))?)?)?;
    globe_checks(&mixed(read(&fixture("globe.vtk"))?)?)?;
    let m = mixed(read(&fixture("tetraMesh.vtk"))?)?;
    assert_eq!((m.points.len(), counts(&m)), (55, vec![(10, 160)]));
    Ok(())
}

// ------------------------------------------------------------------------ round trips

fn awkward_mesh() -> Result<TetMesh, Box<dyn std::error::Error>> {
    let points = vec![
        [0.0, 0.0, 0.0],
        [1.0 / 3.0, 1e-300, -0.0],
        [0.1, std::f64::consts::PI, 2.5e20],
        [-7.125, 0.2, 1.0 + f64::EPSILON],
        [123_456_789.012_345_67, -1e-7, 0.3],
    ];
    let mut m = TetMesh::new(points, vec![[0, 1, 2, 3], [1, 2, 3, 4], [4, 3, 2, 0]])?;
    m.insert_point_field(Field::scalar(
        "temp erature",
        vec![0.1, -2.5e-30, f32::NAN, 3.0e38, -0.0],
    )?)?;
    m.insert_point_field(Field::new(
        "velocity",
        3,
        (0..15).map(|k| k as f32 / 7.0).collect(),
    )?)?;
    m.insert_point_field(Field::new(
        "uv%",
        2,
        (0..10).map(|k| (k as f32).sqrt()).collect(),
    )?)?;
    m.insert_cell_field(Field::scalar("id", vec![1.0, 2.0, f32::INFINITY])?)?;
    m.insert_cell_field(Field::new(
        "tensör 6",
        6,
        (0..18).map(|k| 1.0 / (k as f32 + 1.0)).collect(),
    )?)?;
    Ok(m)
}

fn same_bits(a: &FieldSet, b: &FieldSet) {
    assert_eq!(names(a), names(b));
    for (x, y) in a.iter().zip(b.iter()) {
        let xb: Vec<u32> = x.values().iter().map(|v| v.to_bits()).collect();
        let yb: Vec<u32> = y.values().iter().map(|v| v.to_bits()).collect();
        assert_eq!(xb, yb, "field {}", x.name());
    }
}

fn check_round_trip(t: &TetMesh, ascii: bool) -> R {
    let mut buf = Vec::new();
    vtk_legacy::write(t, &mut buf, &WriteOptions::DEFAULT.with_ascii(ascii))?;
    let head = String::from_utf8_lossy(&buf[..buf.len().min(80)]).into_owned();
    assert!(head.starts_with("# vtk DataFile Version 4.2\n"));
    assert!(head.contains(if ascii { "\nASCII\n" } else { "\nBINARY\n" }));
    let m = mixed(read_bytes(Format::VtkLegacy, Path::new("rt.vtk"), &buf)?)?;
    let pb = |p: &[[f64; 3]]| p.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(pb(&m.points), pb(t.points()));
    assert!(m.types.iter().all(|&c| c == CellType::Tetra));
    let cells: Vec<[u32; 4]> = (0..m.num_cells())
        .map(|i| {
            let c = m.cell(i);
            [c[0], c[1], c[2], c[3]]
        })
        .collect();
    assert_eq!(cells.as_slice(), t.cells());
    same_bits(&m.point_data, t.point_data());
    same_bits(&m.cell_data, t.cell_data());
    Ok(())
}

#[test]
fn round_trip_is_bit_exact() -> R {
    let t = awkward_mesh()?;
    check_round_trip(&t, false)?;
    check_round_trip(&t, true)?;
    // A mesh without fields and an empty one.
    let bare = TetMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        vec![[0, 1, 2, 3]],
    )?;
    check_round_trip(&bare, false)?;
    check_round_trip(&bare, true)?;
    let empty = TetMesh::new(vec![[1.0, 2.0, 3.0]], Vec::new())?;
    check_round_trip(&empty, false)?;
    check_round_trip(&empty, true)?;
    let (cut, _) = TetMesh::from_mixed(mixed(read(&fixture("post_cut.vtk"))?)?)?;
    check_round_trip(&cut, false)?;
    check_round_trip(&cut, true)?;
    if let Some(p) = dataset("vtk-plot3d-oxygen-post/post.vtk") {
        let (post, _) = TetMesh::from_mixed(mixed(read(&p)?)?)?;
        check_round_trip(&post, false)?;
        check_round_trip(&post, true)?;
    }
    Ok(())
}

#[test]
fn writes_through_io_write() -> R {
    let dir = tempfile::tempdir()?;
    let t = awkward_mesh()?;
    for ascii in [false, true] {
        let p = dir.path().join(if ascii { "a.vtk" } else { "b.vtk" });
        tetvis_mesh::io::write(&t, &p, &WriteOptions::DEFAULT.with_ascii(ascii))?;
        let m = mixed(read(&p)?)?;
        assert_eq!(m.num_cells(), 3);
        same_bits(&m.point_data, t.point_data());
    }
    // The binary layout, byte for byte at the start of the cells.
    let bare = TetMesh::new(
        vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        vec![[0, 1, 2, 3]],
    )?;
    let mut buf = Vec::new();
    vtk_legacy::write(&bare, &mut buf, &WriteOptions::DEFAULT)?;
    let needle = b"CELLS 1 5\n\x00\x00\x00\x04\x00\x00\x00\x00\x00\x00\x00\x01\x00\x00\x00\x02\x00\x00\x00\x03\nCELL_TYPES 1\n\x00\x00\x00\x0a\n";
    assert!(buf.windows(needle.len()).any(|w| w == needle));
    let mut buf = Vec::new();
    vtk_legacy::write(&bare, &mut buf, &WriteOptions::DEFAULT.with_ascii(true))?;
    let text = String::from_utf8(buf)?;
    assert!(
        text.contains(
            "POINTS 4 double\n0 0 0\n1 0 0\n0 1 0\n0 0 1\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n"
        ),
        "{text}"
    );
    let t = awkward_mesh()?;
    let mut buf = Vec::new();
    vtk_legacy::write(&t, &mut buf, &WriteOptions::DEFAULT.with_ascii(true))?;
    let text = String::from_utf8(buf)?;
    assert!(text.contains("SCALARS temp%20erature float 1\nLOOKUP_TABLE default\n"));
    assert!(text.contains("VECTORS velocity float\n"));
    assert!(text.contains("FIELD FieldData 1\nuv%25 2 5 float\n"));
    assert!(text.contains("CELL_DATA 3\nSCALARS id float 1\n"));
    assert!(text.contains("tens%C3%B6r%206 6 3 float\n"));
    Ok(())
}

// ------------------------------------------------------------------------ malformed input

const HEAD: &str = "# vtk DataFile Version 4.2\ntest\nASCII\nDATASET UNSTRUCTURED_GRID\n";
const TET: &str =
    "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n10\n";

fn ascii(body: &str) -> String {
    format!("{HEAD}{body}")
}

#[test]
fn valid_minimal_file_reads() -> R {
    let m = mixed(read_bytes(
        Format::VtkLegacy,
        Path::new("ok.vtk"),
        ascii(TET).as_bytes(),
    )?)?;
    assert_eq!(counts(&m), vec![(10, 1)]);
    // Lower-case keywords, blank lines, CRLF line ends.
    let body = format!("ascii\ndataset unstructured_grid\n{}", TET.to_lowercase())
        .replace('\n', "\r\n\r\n");
    let text = format!("# vtk DataFile Version 4.2\r\ntitle\r\n\r\n{body}");
    let m = mixed(read_bytes(
        Format::VtkLegacy,
        Path::new("ok.vtk"),
        text.as_bytes(),
    )?)?;
    assert_eq!(counts(&m), vec![(10, 1)]);
    Ok(())
}

#[test]
fn absurd_counts_are_clean_errors() {
    let e = reads_err(ascii("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1000000000000 5000000000000\n4 0 1 2 3\n").as_bytes());
    assert!(
        e.starts_with("bad.vtk, line 7: CELLS: the header claims 5000000000000"),
        "{e}"
    );
    let e = reads_err(ascii("POINTS 1000000000000 float\n0 0 0\n").as_bytes());
    assert!(
        e.starts_with("bad.vtk, line 5: POINTS: the header claims 3000000000000"),
        "{e}"
    );
    let e = reads_err(ascii("POINTS 99999999999999999999 float\n").as_bytes());
    assert!(
        e.starts_with("bad.vtk, line 5: expected a point count"),
        "{e}"
    );
    let e = reads_err(
        format!(
            "{}POINT_DATA 4\nSCALARS s float 1000000000000\nLOOKUP_TABLE default\n1 2 3 4\n",
            ascii(TET)
        )
        .as_bytes(),
    );
    assert!(
        e.starts_with("bad.vtk, line 12: s: the header claims 4000000000000"),
        "{e}"
    );
    let e =
        reads_err(format!("{}POINT_DATA 4\nLOOKUP_TABLE t 1000000000000\n", ascii(TET)).as_bytes());
    assert!(
        e.starts_with("bad.vtk, line 12: LOOKUP_TABLE: the header claims"),
        "{e}"
    );
    // A FIELD claiming 10^12 arrays in a tiny file ends at the end of the file.
    let e = reads_err(
        format!(
            "{}POINT_DATA 4\nFIELD f 1000000000000\na 1 4 float\n1 2 3 4\n",
            ascii(TET)
        )
        .as_bytes(),
    );
    assert_eq!(
        e,
        "bad.vtk, line 15: unexpected end of file: expected a field array name"
    );
    let e = reads_err(b"# vtk DataFile Version 3.0\nx\nBINARY\nDATASET UNSTRUCTURED_GRID\nCELLS 1000000000000 1000000000000\n\0\0\0\x04");
    assert_eq!(e, "bad.vtk, byte 96: CELLS: binary data truncated: 1000000000000 values need 4000000000000 bytes, only 4 remain");
    let e = reads_err(b"# vtk DataFile Version 1.0\nx\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 100000 100000 100000\n");
    assert!(
        e.starts_with("bad.vtk, line 5: DIMENSIONS [100000, 100000, 100000]: too many points"),
        "{e}"
    );
}

#[test]
fn truncated_binary_blocks_are_clean_errors() -> R {
    let full = std::fs::read(fixture("ug_42_binary.vtk"))?;
    let at = full
        .windows(16)
        .position(|w| w == b"POINTS 20 double")
        .ok_or("no POINTS")?;
    let e = reads_err(&full[..at + 17 + 100]);
    assert_eq!(e, format!("bad.vtk, byte {}: POINTS: binary data truncated: 60 values need 480 bytes, only 100 remain", at + 17));
    // Every prefix and many corruptions give Ok or a clean error, never a panic.
    for name in [
        "ug_42_binary.vtk",
        "ug_51_binary.vtk",
        "pd_51_binary.vtk",
        "sp_binary.vtk",
        "notch_cut.vtk",
        "ug_51_ascii.vtk",
        "pd_42_ascii.vtk",
    ] {
        let full = std::fs::read(fixture(name))?;
        for n in 0..full.len() {
            if let Err(e) = read_bytes(Format::VtkLegacy, Path::new("cut.vtk"), &full[..n]) {
                let s = e.to_string();
                assert!(s.starts_with("cut.vtk"), "{s}");
            }
        }
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..300 {
            let mut b = full.clone();
            for _ in 0..3 {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                let i = (state % b.len() as u64) as usize;
                b[i] = (state >> 32) as u8;
            }
            let _ = read_bytes(Format::VtkLegacy, Path::new("flip.vtk"), &b);
        }
    }
    // A truncated binary string array.
    let e = reads_err(b"# vtk DataFile Version 4.2\nx\nBINARY\nDATASET POLYDATA\nPOINTS 1 float\n\0\0\0\0\0\0\0\0\0\0\0\0\nPOINT_DATA 1\nFIELD f 1\ns 1 1 string\n\xc5ab");
    assert!(
        e.starts_with("bad.vtk, byte 117: s: binary data truncated at string 0 of 1"),
        "{e}"
    );
    Ok(())
}

#[test]
fn bad_numbers_and_keywords_are_clean_errors() {
    let e = reads_err(ascii("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 zero 1\n").as_bytes());
    assert_eq!(
        e,
        "bad.vtk, line 6: POINTS: bad number 'zero' (value 10 of 12)"
    );
    let e = reads_err(
        ascii("POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2.5 3\n").as_bytes(),
    );
    assert_eq!(e, "bad.vtk, line 8: CELLS: bad number '2.5' (value 3 of 5)");
    let e = reads_err(ascii("POINTS 4 quaternion\n").as_bytes());
    assert_eq!(e, "bad.vtk, line 5: unsupported: value type 'quaternion'");
    let e = reads_err(ascii("POLYGONS 1 4\n3 0 1 2\n").as_bytes());
    assert_eq!(
        e,
        "bad.vtk, line 5: unexpected keyword 'POLYGONS' for DATASET UNSTRUCTURED_GRID"
    );
    let e = reads_err(b"# vtk DataFile Version 4.2\nx\nASCII\nDATASET FOO\n");
    assert_eq!(e, "bad.vtk, line 4: unknown dataset type 'FOO'");
    let e = reads_err(b"# vtk DataFile Version 4.2\nx\nASCII\nDATASET HYPER_TREE_GRID\n");
    assert!(
        e.starts_with("bad.vtk, line 4: unsupported: dataset type HYPER_TREE_GRID"),
        "{e}"
    );
    let e = reads_err(b"# vtk DataFile Version 4.2\nx\nTEXT\n");
    assert_eq!(e, "bad.vtk, line 3: expected ASCII or BINARY, found 'TEXT'");
    let e = reads_err(b"solid cube\nfacet normal 0 0 1\n");
    assert!(
        e.starts_with("bad.vtk, line 1: not a VTK legacy file"),
        "{e}"
    );
    assert_eq!(
        reads_err(b""),
        "bad.vtk, line 1: empty file: expected '# vtk DataFile Version x.y'"
    );
    let e = reads_err(b"# vtk DataFile Version 4.2\n");
    assert_eq!(
        e,
        "bad.vtk, line 2: the file ends after its first line: expected a title"
    );
    let e = reads_err(format!("{}SCALARS s float\n", ascii(TET)).as_bytes());
    assert_eq!(
        e,
        "bad.vtk, line 11: SCALARS outside a POINT_DATA or CELL_DATA section"
    );
}

#[test]
fn bad_cells_are_clean_errors() {
    let pts = "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n";
    let cells = |types: &str| {
        ascii(&format!(
            "{pts}CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n{types}\n"
        ))
    };
    assert_eq!(reads_err(cells("99").as_bytes()), "bad.vtk, line 9: unsupported: CELL_TYPES: cell 0 has VTK cell type 99, which tetvis does not read");
    assert_eq!(reads_err(cells("42").as_bytes()), "bad.vtk, line 9: unsupported: CELL_TYPES: cell 0 has VTK cell type 42, which tetvis does not read");
    assert_eq!(
        reads_err(cells("1000").as_bytes()),
        "bad.vtk, line 9: CELL_TYPES: cell 0 has type code 1000, which is not a VTK cell type"
    );
    assert_eq!(
        reads_err(cells("-3").as_bytes()),
        "bad.vtk, line 9: CELL_TYPES: cell 0 has type code -3, which is not a VTK cell type"
    );
    assert_eq!(
        reads_err(cells("12").as_bytes()),
        "bad.vtk, line 9: cell 0 is a hexahedron but has 4 points"
    );
    let e = reads_err(ascii(&format!("{pts}CELLS 1 5\n4 0 1 2 7\nCELL_TYPES 1\n10\n")).as_bytes());
    assert_eq!(
        e,
        "bad.vtk, line 7: cell 0 refers to point 7, but there are 4 points"
    );
    let e = reads_err(ascii(&format!("{pts}CELLS 2 5\n4 0 1 2 3\n")).as_bytes());
    assert_eq!(e, "bad.vtk, line 7: CELLS 2 5: the list ends inside cell 1");
    let e = reads_err(ascii(&format!("{pts}CELLS 1 6\n4 0 1 2 3 3\n")).as_bytes());
    assert_eq!(
        e,
        "bad.vtk, line 7: CELLS 1 6: the 1 cells use 5 numbers, not 6"
    );
    let e = reads_err(ascii(&format!("{pts}CELLS 1 5\n9 0 1 2 3\n")).as_bytes());
    assert_eq!(e, "bad.vtk, line 7: CELLS 1 5: the list ends inside cell 0");
    let e = reads_err(ascii(&format!("{pts}CELLS 1 5\n4 0 -1 2 3\n")).as_bytes());
    assert_eq!(e, "bad.vtk, line 7: CELLS: cell 0 refers to point -1");
    let e = reads_err(ascii(&format!("{pts}CELLS 1 5\n4 0 1 2 3\n")).as_bytes());
    assert_eq!(e, "bad.vtk, line 7: CELLS without CELL_TYPES");
    let e =
        reads_err(ascii(&format!("{pts}CELLS 1 5\n4 0 1 2 3\nCELL_TYPES 2\n10 10\n")).as_bytes());
    assert_eq!(e, "bad.vtk, line 9: CELL_TYPES has 2 cells, CELLS has 1");
    // 5.1 layout.
    let v5 = |offs: &str| {
        ascii(&format!("{pts}CELLS 2 4\nOFFSETS vtktypeint64\n{offs}\nCONNECTIVITY vtktypeint64\n0 1 2 3\nCELL_TYPES 1\n10\n"))
    };
    assert!(read_bytes(Format::VtkLegacy, Path::new("ok.vtk"), v5("0 4").as_bytes()).is_ok());
    assert_eq!(
        reads_err(v5("1 4").as_bytes()),
        "bad.vtk, line 8: OFFSETS must start at 0"
    );
    assert_eq!(
        reads_err(v5("0 3").as_bytes()),
        "bad.vtk, line 8: OFFSETS: the last offset is 3, but CONNECTIVITY has 4 entries"
    );
    assert_eq!(
        reads_err(v5("0 5").as_bytes()),
        "bad.vtk, line 8: OFFSETS: offset 1 is 5, after 0, with 4 connectivity entries"
    );
    let e = reads_err(
        ascii(&format!(
            "{pts}CELLS 2 4\nOFFSETS vtktypeint64\n0 4\nCONNECT vtktypeint64\n"
        ))
        .as_bytes(),
    );
    assert_eq!(
        e,
        "bad.vtk, line 10: expected CONNECTIVITY after OFFSETS, found 'CONNECT'"
    );
    // Poly data cells too small for their block.
    let e = reads_err(b"# vtk DataFile Version 4.2\nx\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 3\n2 0 1\n");
    assert_eq!(e, "bad.vtk, line 7: POLYGONS: cell 0 has 2 points");
}

#[test]
fn mismatched_attribute_counts_are_clean_errors() {
    let e = reads_err(
        format!(
            "{}POINT_DATA 5\nSCALARS s float\nLOOKUP_TABLE default\n1 2 3 4 5\n",
            ascii(TET)
        )
        .as_bytes(),
    );
    assert_eq!(
        e,
        "bad.vtk, line 11: POINT_DATA 5, but the dataset has 4 points"
    );
    let e = reads_err(format!("{}CELL_DATA 2\n", ascii(TET)).as_bytes());
    assert_eq!(
        e,
        "bad.vtk, line 11: CELL_DATA 2, but the dataset has 1 cells"
    );
    let e = reads_err(
        format!(
            "{}POINT_DATA 4\nFIELD FieldData 1\nf 1 3 float\n1 2 3\n",
            ascii(TET)
        )
        .as_bytes(),
    );
    assert_eq!(
        e,
        "bad.vtk, line 13: array 'f' has 3 tuples, but the point data has 4"
    );
    let e = reads_err(
        format!(
            "{}POINT_DATA 4\nSCALARS s float\nLOOKUP_TABLE default\n1 2 3\n",
            ascii(TET)
        )
        .as_bytes(),
    );
    assert_eq!(e, "bad.vtk, line 15: s: the file ends after 3 of 4 values");
    let e = reads_err(
        b"# vtk DataFile Version 2.0\nx\nASCII\nDATASET STRUCTURED_POINTS\nPOINT_DATA 8\n",
    );
    assert_eq!(e, "bad.vtk, line 5: POINT_DATA before DIMENSIONS");
    let e = reads_err(b"# vtk DataFile Version 2.0\nx\nASCII\nDATASET STRUCTURED_GRID\nDIMENSIONS 2 2 2\nPOINTS 7 float\n0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0\n");
    assert_eq!(
        e,
        "bad.vtk, line 6: POINTS has 7 points, DIMENSIONS [2, 2, 2] need 8"
    );
    let e = reads_err(b"# vtk DataFile Version 2.0\nx\nASCII\nDATASET RECTILINEAR_GRID\nDIMENSIONS 2 2 1\nX_COORDINATES 2 float\n0 1\nY_COORDINATES 3 float\n0 1 2\nZ_COORDINATES 1 float\n0\n");
    assert_eq!(
        e,
        "bad.vtk, line 8: Y_COORDINATES has 3 values, DIMENSIONS say 2"
    );
}

#[test]
fn odd_but_valid_attributes_read() -> R {
    let body = format!(
        "{TET}\nCELL_DATA 1\n\nscalars two%20comp Double 2\n1.5 -2\nPOINT_DATA 4\n\
         FIELD FieldData 3\nNULL_ARRAY\nnames 1 4 string\na\n\nc%20d\ne\n\
         counts 2 4 unsigned_long\n0 1 2 3 4 5 6 7\n\
         SCALARS nolut int\n7 8 9 10\nLOOKUP_TABLE mine 2\n0 0 0 1 1 1 1 1\n\
         METADATA\nINFORMATION 0\n\n"
    );
    let m = mixed(read_bytes(
        Format::VtkLegacy,
        Path::new("ok.vtk"),
        ascii(&body).as_bytes(),
    )?)?;
    assert_eq!(names(&m.cell_data), vec![("two comp".into(), 2)]);
    assert_eq!(field(&m.cell_data, "two comp")?.values(), &[1.5, -2.0]);
    assert_eq!(
        names(&m.point_data),
        vec![("counts".into(), 2), ("nolut".into(), 1)]
    );
    assert_eq!(field(&m.point_data, "counts")?.tuple(3), &[6.0, 7.0]);
    assert_eq!(
        field(&m.point_data, "nolut")?.values(),
        &[7.0, 8.0, 9.0, 10.0]
    );
    Ok(())
}

// ------------------------------------------------------------------------ regressions
//
// Inputs that crashed, exhausted memory, hung or read wrongly, found while fuzzing the readers
// (fuzz/): in the code the fuzz targets run, then confirmed on their builds. Kept in
// fixtures/legacy/regressions/ so that the mutation test covers them too.

fn regression(name: &str) -> (PathBuf, ImportError) {
    crate::common::regression("legacy", name)
}

/// A grid without data whose DIMENSIONS ask for 2·10⁹ points: converting it to tetrahedra
/// allocated 48 GB for the points alone. Refused at the DIMENSIONS line.
#[test]
fn regression_structured_points_huge_without_data() {
    let (p, e) = regression("structured_points_huge_without_data.vtk");
    assert!(
        matches!(
            e,
            ImportError::Unsupported {
                at: tetvis_mesh::Location::Line(5),
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        format!(
            "{}, line 5: unsupported: DIMENSIONS [2000, 1000, 1000]: 2000000000 points and no \
             point or cell data (a STRUCTURED_POINTS without data may have at most 1048576 points)",
            p.display()
        )
    );
    // With data the values bound the grid, and a data-less grid of 2^20 points still reads.
    let ok = b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 1024 1024 1\n";
    assert!(read_bytes(Format::VtkLegacy, Path::new("ok.vtk"), ok).is_ok());
}

/// The same through a RECTILINEAR_GRID: 600 coordinates, 8·10⁶ points, no data.
#[test]
fn regression_rectilinear_huge_without_data() {
    let (p, e) = regression("rectilinear_huge_without_data.vtk");
    assert_eq!(
        e.to_string(),
        format!(
            "{}, line 5: unsupported: DIMENSIONS [200, 200, 200]: 8000000 points and no \
             point or cell data (a RECTILINEAR_GRID without data may have at most 1048576 points)",
            p.display()
        )
    );
}

/// A 5.x `CELLS 1 4` with the single offset 0 (no cells) and four connectivity entries read as a mesh of no cells
/// whose connectivity the tetrahedral conversion then took for one tetrahedron.
#[test]
fn regression_connectivity_after_last_offset() {
    let (p, e) = regression("connectivity_after_last_offset.vtk");
    assert_eq!(
        e.to_string(),
        format!(
            "{}, line 8: OFFSETS: the last offset is 0, but CONNECTIVITY has 4 entries",
            p.display()
        )
    );
}

/// The TetGen reader's quadratic field insertion, here: 18 000 one-value `FIELD` arrays
/// (330 kB) took seconds, since every field was added by a scan of those before it. Fields
/// are now collected and made a set at the end, in linear time.
#[test]
fn regression_many_field_arrays_all_read() -> R {
    let k = 18_000;
    let mut s = String::from(
        "# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 float\n0 0 0\n",
    );
    s.push_str(&format!("POINT_DATA 1\nFIELD f {}\n", k + 1));
    for i in 0..k {
        s.push_str(&format!("a{i} 1 1 float\n{i}\n"));
    }
    // A repeated name still replaces the earlier array, in its place.
    s.push_str("a0 1 1 float\n-1\n");
    let m = mixed(read_bytes(
        Format::VtkLegacy,
        Path::new("many.vtk"),
        s.as_bytes(),
    )?)?;
    assert_eq!(m.point_data.len(), k);
    let first = m
        .point_data
        .iter()
        .next()
        .map(|f| (f.name().to_owned(), f.values().to_vec()));
    assert_eq!(first, Some(("a0".to_owned(), vec![-1.0])));
    assert_eq!(field(&m.point_data, "a17999")?.values(), &[17999.0]);
    Ok(())
}
