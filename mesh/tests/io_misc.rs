//! Integration tests: OBJ, glTF/GLB, OFF, PLY, point lists and PLOT3D, on the fixtures in
//! `fixtures/misc` and on the shared data sets (skipped when those are missing).
use std::path::{Path, PathBuf};

use tetvis_mesh::io::{self, plot3d, Dataset};
use tetvis_mesh::{CellType, Grid, ImportError, MixedMesh};

fn fixture(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/misc")).join(name)
}

/// The shared data sets folder `sub`, or `None` (with a note) when it is missing.
fn datasets(sub: &str) -> Option<PathBuf> {
    crate::common::dataset(sub)
}

fn unstructured(d: Dataset) -> MixedMesh {
    match d {
        Dataset::Unstructured(m) => m,
        Dataset::Grid(_) => panic!("expected an unstructured mesh"),
    }
}

fn grid(d: Dataset) -> Grid {
    match d {
        Dataset::Grid(g) => g,
        Dataset::Unstructured(_) => panic!("expected a grid"),
    }
}

fn read(p: &Path) -> Result<MixedMesh, ImportError> {
    io::read(p).map(unstructured)
}

fn counts(m: &MixedMesh) -> Vec<(CellType, usize)> {
    m.type_counts()
}

// ------------------------------------------------------------------------------------ OBJ

#[test]
fn obj_fixture_polygons_normals_lines() -> Result<(), ImportError> {
    let m = read(&fixture("polygons.obj"))?;
    assert_eq!(m.points.len(), 7);
    assert_eq!(
        m.types,
        vec![
            CellType::Polygon,
            CellType::Quad,
            CellType::Triangle,
            CellType::PolyLine,
            CellType::Vertex
        ]
    );
    assert_eq!(m.cell(0), &[0, 1, 2, 4, 3]);
    assert_eq!(m.cell(1), &[0, 1, 6, 5]);
    assert_eq!(m.cell(2), &[6, 5, 0]);
    assert_eq!(m.cell(3), &[3, 4, 2]);
    assert_eq!(m.cell(4), &[5]);
    assert_eq!(m.points[4], [1.0, 3.0, 0.0]);
    let n = m.point_data.get("normals").expect("normals");
    assert_eq!(n.tuple(4), &[0.0, 0.0, 1.0]);
    assert_eq!(n.tuple(6), &[0.0, -1.0, 0.0]);
    Ok(())
}

#[test]
fn obj_cow_with_separate_normal_indices() -> Result<(), ImportError> {
    let Some(d) = datasets("vtk-unstructured") else {
        return Ok(());
    };
    let path = d.join("cow.obj");
    let m = read(&path)?;
    assert_eq!(m.points.len(), 2903);
    assert_eq!(
        counts(&m),
        vec![
            (CellType::Triangle, 734),
            (CellType::Polygon, 10),
            (CellType::Quad, 2519)
        ]
    );
    assert_eq!(m.points[0], [3.716360, 2.343387, 0.0]);
    assert_eq!(m.points[2902], [4.232341, 1.903079, 0.534362]);
    assert_eq!(m.cell(0), &[250, 251, 210, 252]);
    assert_eq!(m.cell(m.num_cells() - 1), &[966, 961, 970]);
    // cow.obj gives normals per face corner (696 vertices get two different ones): dropped.
    assert!(m.point_data.get("normals").is_none());
    // tobj agrees on the faces (it renumbers vertices per group, so compare arities only).
    let bytes = std::fs::read(&path).map_err(|e| ImportError::io(&path, e))?;
    let (models, _) = tobj::load_obj_buf(
        &mut std::io::Cursor::new(bytes),
        &tobj::LoadOptions::default(),
        |_| Err(tobj::LoadError::OpenFileFailed),
    )
    .expect("tobj reads cow.obj");
    let mut arities: Vec<usize> = Vec::new();
    for model in &models {
        if model.mesh.face_arities.is_empty() {
            arities.extend(std::iter::repeat_n(3, model.mesh.indices.len() / 3));
        } else {
            arities.extend(model.mesh.face_arities.iter().map(|&a| a as usize));
        }
    }
    let ours: Vec<usize> = (0..m.num_cells()).map(|i| m.cell(i).len()).collect();
    assert_eq!(arities, ours);
    Ok(())
}

// ------------------------------------------------------------------------------------ glTF

#[test]
fn gltf_box_node_matrix_is_applied() -> Result<(), ImportError> {
    let Some(d) = datasets("gltf-box") else {
        return Ok(());
    };
    let path = d.join("Box.gltf");
    let m = read(&path)?;
    let bytes = std::fs::read(&path).map_err(|e| ImportError::io(&path, e))?;
    let from_bytes = unstructured(io::gltf::read(&path, &bytes)?);
    assert_eq!(m, from_bytes);
    assert_eq!(m.points.len(), 24);
    assert_eq!(counts(&m), vec![(CellType::Triangle, 12)]);
    assert_eq!(m.cell(0), &[0, 1, 2]);
    assert_eq!(m.cell(1), &[3, 2, 1]);
    // Stored (-0.5, -0.5, 0.5); the root node's matrix rotates −90° about x: (x, z, −y).
    assert_eq!(m.points[0], [-0.5, 0.5, 0.5]);
    assert_eq!(m.points[1], [0.5, 0.5, 0.5]);
    assert_eq!(m.points[2], [-0.5, 0.5, -0.5]);
    let n = m.point_data.get("normals").expect("normals");
    assert_eq!(n.tuple(0), &[0.0, 1.0, 0.0]);
    assert_eq!(m.point_data.len(), 1);
    Ok(())
}

#[test]
fn glb_scene_graph_modes_and_attributes() -> Result<(), ImportError> {
    let m = read(&fixture("scene.glb"))?;
    assert_eq!(m.points.len(), 14);
    assert_eq!(
        m.types,
        vec![
            CellType::Triangle,
            CellType::Triangle,
            CellType::Triangle,
            CellType::Triangle,
            CellType::PolyLine
        ]
    );
    assert_eq!(m.cell(0), &[0, 1, 2]);
    assert_eq!(m.cell(1), &[0, 2, 3]);
    // Triangle strip over points 4..8: (4, 5, 6), then (5, 7, 6).
    assert_eq!(m.cell(2), &[4, 5, 6]);
    assert_eq!(m.cell(3), &[5, 7, 6]);
    assert_eq!(m.cell(4), &[8, 9, 10]);
    // Node 0 translates by (10, 0, 0), its child scales by 2.
    assert_eq!(
        &m.points[..4],
        &[
            [10.0, 0.0, 0.0],
            [12.0, 0.0, 0.0],
            [12.0, 2.0, 0.0],
            [10.0, 2.0, 0.0]
        ]
    );
    assert_eq!(m.points[7], [12.0, 2.0, 0.0]);
    // Node 2 rotates +90° about x: (0, 0, 2) → (0, −2, 0). Points 11..14 are the POINTS copy.
    for (i, want) in [
        (9, [0.0, -1.0, 0.0]),
        (10, [0.0, -2.0, 0.0]),
        (13, [0.0, -2.0, 0.0]),
    ] {
        let p = m.points[i];
        assert!(
            (0..3).all(|k| (p[k] - want[k]).abs() < 1e-6),
            "point {i}: {p:?}"
        );
    }
    let n = m.point_data.get("normals").expect("normals");
    assert_eq!(n.tuple(0), &[0.0, 0.0, 1.0]);
    assert!(n.tuple(4).iter().all(|v| v.is_nan()));
    let c = m.point_data.get("colors").expect("colors");
    assert_eq!(c.components(), 4);
    assert_eq!(c.tuple(0), &[1.0, 0.0, 0.0, 1.0]);
    assert_eq!(c.tuple(3), &[1.0, 1.0, 1.0, 0.0]);
    assert!(c.tuple(13).iter().all(|v| v.is_nan()));
    Ok(())
}

#[test]
fn gltf_external_buffer_needs_the_file() -> Result<(), ImportError> {
    let path = fixture("tri_external.gltf");
    let m = read(&path)?;
    assert_eq!(
        m.points,
        vec![[5.0, 6.0, 7.0], [6.0, 6.0, 7.0], [5.0, 7.0, 7.0]]
    );
    assert_eq!(m.types, vec![CellType::Triangle]);
    let t = m.point_data.get("texcoords").expect("texcoords");
    assert_eq!(t.tuple(1), &[1.0, 0.0]);
    let bytes = std::fs::read(&path).map_err(|e| ImportError::io(&path, e))?;
    let e = io::gltf::read(&path, &bytes).expect_err("external buffer without the file");
    assert!(matches!(e, ImportError::Unsupported { .. }));
    assert!(e.to_string().contains("tri_external.gltf"), "{e}");
    Ok(())
}

// ------------------------------------------------------------------------------------ OFF

#[test]
fn off_fixture_with_comments_and_degenerate_faces() -> Result<(), ImportError> {
    let m = read(&fixture("commented.off"))?;
    assert_eq!(m.points.len(), 5);
    assert_eq!(m.points[4], [0.5, 0.5, 0.15]);
    assert_eq!(
        m.types,
        vec![CellType::Quad, CellType::Triangle, CellType::Triangle]
    );
    assert_eq!(m.cell(1), &[0, 1, 1]);
    assert_eq!(m.cell(2), &[0, 2, 0]);
    Ok(())
}

#[test]
fn off_cgal_meshes() -> Result<(), ImportError> {
    let Some(d) = datasets("cgal-points-meshes/meshes") else {
        return Ok(());
    };
    let expect: &[(&str, usize, usize)] = &[
        ("anchor.off", 519, 1050),
        ("blobby.off", 2027, 4050),
        ("cow.off", 2904, 5804),
        ("cube-shuffled.off", 8, 12),
        ("cube.off", 8, 12),
        ("degtri_sliding.off", 8, 8),
        ("elephant.off", 2775, 5558),
        ("fandisk.off", 6475, 12946),
        ("icosahedron.off", 12, 20),
        ("knot1.off", 3200, 6400),
        ("octahedron.off", 6, 8),
        ("sphere.off", 162, 320),
        ("tet-shuffled.off", 4, 4),
        ("tetrahedron.off", 4, 4),
    ];
    let mut seen = 0;
    for entry in std::fs::read_dir(&d).map_err(|e| ImportError::io(&d, e))? {
        let p = entry.map_err(|e| ImportError::io(&d, e))?.path();
        if p.extension().is_some_and(|e| e == "off") {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            let &(_, nv, nf) = expect
                .iter()
                .find(|e| e.0 == name)
                .unwrap_or_else(|| panic!("unexpected file {name}"));
            let m = read(&p)?;
            assert_eq!((m.points.len(), m.num_cells()), (nv, nf), "{name}");
            assert_eq!(counts(&m), vec![(CellType::Triangle, nf)], "{name}");
            seen += 1;
        }
    }
    assert_eq!(seen, expect.len());
    let cube = read(&d.join("cube.off"))?;
    let shuffled = read(&d.join("cube-shuffled.off"))?;
    assert_eq!(cube.points, shuffled.points);
    assert_eq!(shuffled.cell(11), &[2, 1, 6]);
    let deg = read(&d.join("degtri_sliding.off"))?;
    assert_eq!(deg.points[0], [4.0, -2.0, 0.0]);
    assert_eq!(deg.cell(7), &[4, 5, 7]);
    let ico = read(&d.join("icosahedron.off"))?;
    assert_eq!(ico.points[0], [-0.5257310271, 0.0, -0.8506510258]);
    Ok(())
}

// ------------------------------------------------------------------------------------ PLY

#[test]
fn ply_fixtures_three_encodings_agree() -> Result<(), ImportError> {
    let a = read(&fixture("mesh_ascii.ply"))?;
    let le = read(&fixture("mesh_le.ply"))?;
    let be = read(&fixture("mesh_be.ply"))?;
    assert_eq!(a, le);
    assert_eq!(a, be);
    assert_eq!(a.points.len(), 5);
    assert_eq!(a.points[3], [0.0, 0.0, 1.0]);
    assert_eq!(
        counts(&a),
        vec![(CellType::Triangle, 4), (CellType::Quad, 1)]
    );
    assert_eq!(a.cell(4), &[1, 4, 2, 0]);
    let c = a.point_data.get("colors").expect("colors");
    assert_eq!(c.tuple(3), &[10.0, 20.0, 30.0]);
    let q = a.point_data.get("quality").expect("quality");
    assert_eq!(q.values(), &[0.5, 1.5, 2.5, 3.25, -1.0]);
    let l = a.cell_data.get("label").expect("label");
    assert_eq!(l.values(), &[1.0, 2.0, 3.0, 4.0, 5.0]);
    Ok(())
}

#[test]
fn ply_pyvista_examples() -> Result<(), ImportError> {
    let Some(d) = datasets("pyvista-examples") else {
        return Ok(());
    };
    // (file, points, triangles, last point, last triangle), checked with VTK's vtkPLYReader.
    type Case = (&'static str, usize, usize, [f32; 3], [u32; 3]);
    let expect: &[Case] = &[
        (
            "airplane.ply",
            1335,
            2452,
            [806.665, 681.537, 9.48744],
            [1325, 1334, 1324],
        ),
        (
            "ant.ply",
            486,
            912,
            [-1.159, -1.533, -8.922],
            [482, 479, 476],
        ),
        (
            "nut.ply",
            523,
            1046,
            [83.471_695, -92.02175, -104.37987],
            [217, 507, 374],
        ),
        ("sphere.ply", 422, 840, [0.0, 0.0, 127.0], [420, 421, 391]),
    ];
    for &(name, nv, nt, last, tri) in expect {
        let m = read(&d.join(name))?;
        assert_eq!(m.points.len(), nv, "{name}");
        assert_eq!(counts(&m), vec![(CellType::Triangle, nt)], "{name}");
        let p = m.points[nv - 1];
        assert_eq!(p.map(|x| x as f32), last, "{name}");
        assert_eq!(m.cell(nt - 1), &tri, "{name}");
        assert!(m.point_data.is_empty());
    }
    Ok(())
}

// ------------------------------------------------------------------------------------ point lists

#[test]
fn xyz_cgal_point_sets() -> Result<(), ImportError> {
    let Some(d) = datasets("cgal-points-meshes/points_3") else {
        return Ok(());
    };
    // (file, points, has normals)
    let expect: &[(&str, usize, bool)] = &[
        ("alpha3_bunny_1000.pts", 1000, false),
        ("alpha3_bunny_5000.pts", 5000, false),
        ("alpha3_fin.pts", 1000, false),
        ("blobby.xyz", 3288, true),
        ("cube.xyz", 8, false),
        ("fin90_with_PCA_normals.xyz", 757, true),
        ("half.xyz", 325, false),
        ("interp_points3.pts", 100, false),
        ("kitten.xyz", 5210, true),
        ("oneH.xyz", 100, false),
        ("oneK.xyz", 1000, false),
        ("points.xyz", 50, false),
        ("sphere_1k.xyz", 1050, true),
        ("sphere_20k.xyz", 21000, false),
    ];
    for &(name, n, normals) in expect {
        let m = read(&d.join(name))?;
        assert_eq!(m.points.len(), n, "{name}");
        assert_eq!(m.num_cells(), 0, "{name}");
        assert_eq!(m.point_data.get("normals").is_some(), normals, "{name}");
        assert_eq!(m.point_data.len(), usize::from(normals), "{name}");
    }
    let kitten = read(&d.join("kitten.xyz"))?;
    assert_eq!(kitten.points[0], [-0.0721898, -0.159749, -0.108444]);
    let nk = kitten.point_data.get("normals").expect("normals");
    assert_eq!(nk.tuple(0), &[0.340472, 0.937712, -0.0690972]);
    let interp = read(&d.join("interp_points3.pts"))?;
    assert_eq!(interp.points[0], [50.0, 50.0, 100.0]);
    assert_eq!(
        read(&d.join("alpha3_fin.pts"))?,
        read(&d.join("alpha3_bunny_1000.pts"))?
    );
    let cube = read(&d.join("cube.xyz"))?;
    assert!(cube.points.iter().all(|p| p.iter().all(|c| c.abs() == 1.0)));
    // triangles.xyz: 9 columns, a triangle soup whose first triangle is three equal points.
    let soup = read(&d.join("triangles.xyz"))?;
    assert_eq!(soup.points.len(), 30);
    assert_eq!(counts(&soup), vec![(CellType::Triangle, 10)]);
    assert_eq!(soup.cell(9), &[27, 28, 29]);
    assert_eq!(soup.points[0], soup.points[1]);
    assert_eq!(soup.points[1], soup.points[2]);
    assert_eq!(soup.points[0][0], -0.23387014772742987);
    Ok(())
}

// ------------------------------------------------------------------------------------ PLOT3D

#[test]
fn plot3d_fixtures_both_byte_orders() -> Result<(), ImportError> {
    let be = grid(io::read(&fixture("tiny_bexyz.bin"))?);
    let le = grid(io::read(&fixture("tiny_lexyz.bin"))?);
    // Equal except that NaN != NaN: compare the fields bit for bit.
    assert_eq!(
        (be.dims(), be.geometry(), &be.visible),
        (le.dims(), le.geometry(), &le.visible)
    );
    let bits = |g: &Grid| -> Vec<(String, Vec<u32>)> {
        g.point_data
            .iter()
            .map(|f| {
                (
                    f.name().to_string(),
                    f.values().iter().map(|v| v.to_bits()).collect(),
                )
            })
            .collect()
    };
    assert_eq!(bits(&be), bits(&le));
    assert_eq!(bits(&be).len(), 5);
    let g = be;
    assert_eq!(g.dims(), [3, 4, 2]);
    // x = i + 0.1 j, y = 2 j, z = 3 k + 0.01 i, as float32.
    let p = g.point(2, 3, 1);
    assert_eq!(p, [f64::from(2.3f32), 6.0, f64::from(3.02f32)]);
    let vis = g.visible.as_ref().expect("IBLANK");
    let hidden: Vec<usize> = (0..24).filter(|&i| !vis[i]).collect();
    assert_eq!(
        hidden,
        vec![5],
        "only IBLANK = 0 hides a point; −1 stays visible"
    );
    let ib = g.point_data.get("iblank").expect("iblank");
    assert_eq!(
        (ib.values()[5], ib.values()[7], ib.values()[8]),
        (0.0, -1.0, 1.0)
    );
    // The Q file was found by name (tiny_bexyz.bin → tiny_beq.bin).
    let rho = g.point_data.get("density").expect("density");
    assert_eq!(rho.values()[4], 1.4f32);
    assert_eq!(rho.values()[3], 0.0);
    let m = g.point_data.get("momentum").expect("momentum");
    assert_eq!(m.tuple(4), &[4.0, 8.0, -4.0]);
    let v = g.point_data.get("velocity").expect("velocity");
    assert_eq!(
        v.tuple(4),
        &[
            (4.0f64 / f64::from(1.4f32)) as f32,
            (8.0f64 / f64::from(1.4f32)) as f32,
            (-4.0f64 / f64::from(1.4f32)) as f32
        ]
    );
    assert!(
        v.tuple(3).iter().all(|x| x.is_nan()),
        "zero density gives NaN velocity"
    );
    let e = g.point_data.get("energy").expect("energy");
    assert_eq!(e.values()[23], 33.0);
    // The free-stream values through read_q.
    let mut g2 = plot3d::read_grid_struct(
        Path::new("tiny_lexyz.bin"),
        &std::fs::read(fixture("tiny_lexyz.bin")).map_err(|e| ImportError::io("tiny", e))?,
    )?;
    let qb = std::fs::read(fixture("tiny_leq.bin")).map_err(|e| ImportError::io("tiny", e))?;
    let fs = plot3d::read_q(Path::new("tiny_leq.bin"), &qb, &mut g2)?;
    assert_eq!(
        (fs.mach, fs.alpha, fs.reynolds, fs.time),
        (f64::from(0.8f32), 2.5, 1e6, 0.0)
    );
    // Converting keeps every cell without the blanked point: 2 × 3 × 1 hexahedra, 2 touch
    // point 5 = (2, 1, 0).
    let mixed = g.to_mixed().map_err(|source| ImportError::Mesh {
        path: "tiny".into(),
        source,
    })?;
    assert_eq!(mixed.num_cells(), 4);
    Ok(())
}

#[test]
fn plot3d_nasa_data_sets() -> Result<(), ImportError> {
    let (Some(bf), Some(cb), Some(post)) = (
        datasets("vtk-plot3d-bluntfin"),
        datasets("vtk-plot3d-combustor"),
        datasets("vtk-plot3d-oxygen-post"),
    ) else {
        return Ok(());
    };
    let f = |v: f32| f64::from(v);
    // Values checked with numpy.fromfile(..., '>f4').
    let g = grid(io::read(&bf.join("bluntfinxyz.bin"))?);
    assert_eq!(g.dims(), [40, 32, 32]);
    assert_eq!(
        g.point(5, 3, 7),
        [
            0.02057480812072754,
            0.16775590181350708,
            0.03358503803610802
        ]
    );
    assert_eq!(
        g.point(39, 31, 31),
        [14.362203598022461, 8.327558517456055, 5.7242512702941895]
    );
    assert!(g.visible.is_none());
    let i = 1234;
    assert_eq!(
        g.point_data.get("density").map(|d| d.values()[i]),
        Some(0.52192)
    );
    assert_eq!(
        g.point_data.get("energy").map(|d| d.values()[i]),
        Some(2.308_325_5)
    );
    assert_eq!(
        g.point_data.get("velocity").map(|d| d.tuple(i).to_vec()),
        Some(vec![0.0; 3])
    );
    let qb = std::fs::read(bf.join("bluntfinq.bin")).map_err(|e| ImportError::io(&bf, e))?;
    assert_eq!(qb.len(), 819_712, "484 trailing zero bytes");
    let mut g2 = g.clone();
    let fs = plot3d::read_q(&bf.join("bluntfinq.bin"), &qb, &mut g2)?;
    assert_eq!(
        (fs.mach, fs.alpha, fs.reynolds, fs.time),
        (f(2.95), 0.0, 2.1e6, f(1.3911))
    );

    let g = grid(io::read(&cb.join("combxyz.bin"))?);
    assert_eq!(g.dims(), [57, 33, 25]);
    assert_eq!(
        g.point(5, 3, 7),
        [3.2346372604370117, -3.3051819801330566, 26.153528213500977]
    );
    assert_eq!(
        g.point(56, 32, 24),
        [16.510000228881836, 5.662140846252441, 35.7493782043457]
    );
    assert_eq!(
        g.point_data.get("density").map(|d| d.values()[i]),
        Some(0.223_666_82)
    );
    let qb = std::fs::read(cb.join("combq.bin")).map_err(|e| ImportError::io(&cb, e))?;
    let mut g3 = g.clone();
    let fs = plot3d::read_q(&cb.join("combq.bin"), &qb, &mut g3)?;
    assert_eq!(
        (fs.mach, fs.alpha, fs.reynolds, fs.time),
        (0.0, 0.0, 0.0, 0.0)
    );

    let g = grid(io::read(&post.join("postxyz.bin"))?);
    assert_eq!(g.dims(), [38, 76, 38]);
    assert_eq!(
        g.point(5, 3, 7),
        [
            0.49103525280952454,
            0.12607641518115997,
            0.037806831300258636
        ]
    );
    assert_eq!(g.point(37, 75, 37), [15.0, 0.0, 4.820525169372559]);
    let ib = g.point_data.get("iblank").expect("iblank");
    let ones = ib.values().iter().filter(|&&v| v == 1.0).count();
    let minus = ib.values().iter().filter(|&&v| v == -1.0).count();
    assert_eq!((ones, minus), (105_412, 4_332));
    // IBLANK −1 marks overset interface points, which VTK keeps visible; only 0 blanks.
    let vis = g.visible.as_ref().expect("IBLANK");
    assert!(vis.iter().all(|&v| v));
    assert_eq!(
        g.point_data.get("density").map(|d| d.values()[i]),
        Some(1.0)
    );
    assert_eq!(
        g.point_data.get("energy").map(|d| d.values()[i]),
        Some(2.779_177)
    );
    let qb = std::fs::read(post.join("postq.bin")).map_err(|e| ImportError::io(&post, e))?;
    let mut g4 = g.clone();
    let fs = plot3d::read_q(&post.join("postq.bin"), &qb, &mut g4)?;
    assert_eq!(
        (fs.mach, fs.alpha, fs.reynolds, fs.time),
        (1.0, 1.0, 1000.0, 46.0)
    );

    // A Q file of another grid is refused.
    let e = plot3d::read_files(&bf.join("bluntfinxyz.bin"), Some(&cb.join("combq.bin")))
        .expect_err("dimension mismatch");
    assert!(e.to_string().contains("combq.bin"), "{e}");
    // A Q file opened as a grid says what it is.
    let e = io::read(&post.join("postq.bin")).expect_err("a Q file is not a grid");
    assert!(e.to_string().contains("Q (solution)"), "{e}");
    Ok(())
}

// ------------------------------------------------------------------------------------ malformed input

/// Every prefix of `bytes` (and a few with a flipped byte) read in `format` gives `Ok` or an
/// `Err` naming the file, never a panic.
fn no_panic_on_damage(format: io::Format, name: &str, bytes: &[u8], step: usize) {
    let path = PathBuf::from(format!("damaged-{name}"));
    let check = |b: &[u8], what: &str| {
        if let Err(e) = io::read_bytes(format, &path, b) {
            let s = e.to_string();
            assert!(s.contains("damaged-"), "{what}: {s}");
        }
    };
    for cut in (0..bytes.len()).step_by(step) {
        check(&bytes[..cut], &format!("{name} cut at {cut}"));
    }
    for at in (0..bytes.len()).step_by(step.max(7)) {
        for v in [0u8, 0xff, b'9', b' '] {
            let mut b = bytes.to_vec();
            b[at] = v;
            check(&b, &format!("{name} byte {at} = {v}"));
        }
    }
}

#[test]
fn damaged_fixtures_never_panic() {
    for (format, name) in [
        (io::Format::Ply, "mesh_ascii.ply"),
        (io::Format::Ply, "mesh_le.ply"),
        (io::Format::Ply, "mesh_be.ply"),
        (io::Format::Obj, "polygons.obj"),
        (io::Format::Off, "commented.off"),
        (io::Format::Gltf, "scene.glb"),
        (io::Format::Gltf, "tri_external.gltf"),
        (io::Format::Plot3d, "tiny_bexyz.bin"),
        (io::Format::Plot3d, "tiny_lexyz.bin"),
        (io::Format::Plot3d, "tiny_beq.bin"),
    ] {
        let bytes = std::fs::read(fixture(name)).expect("fixture");
        no_panic_on_damage(format, name, &bytes, 1);
    }
    no_panic_on_damage(io::Format::Xyz, "pts", b"3\n1 2 3\n4 5 6 # c\n7,8,9\n", 1);
}

#[test]
fn truncated_and_absurd_files_are_clean_errors() {
    let err = |format, name: &str, b: &[u8]| -> String {
        io::read_bytes(format, Path::new(name), b)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_else(|| panic!("{name} should fail"))
    };
    let ply = std::fs::read(fixture("mesh_le.ply")).expect("fixture");
    let e = err(io::Format::Ply, "t.ply", &ply[..ply.len() - 5]);
    assert!(e.contains("t.ply, byte"), "{e}");
    let text =
        String::from_utf8_lossy(&ply).replace("element vertex 5", "element vertex 1000000000000");
    let e = err(io::Format::Ply, "t.ply", text.as_bytes());
    assert!(e.contains("t.ply, line 4"), "{e}");
    let off = std::fs::read_to_string(fixture("commented.off")).expect("fixture");
    let e = err(
        io::Format::Off,
        "t.off",
        off.replace("5 3 0", "5 3000000000000 0").as_bytes(),
    );
    assert!(e.contains("t.off, line 8"), "{e}");
    let e = err(
        io::Format::Off,
        "t.off",
        &off.as_bytes()[..off.find("3 0 1 1").unwrap_or(0)],
    );
    assert!(e.contains("t.off, line"), "{e}");
    let e = err(io::Format::Xyz, "t.xyz", b"1000000000000\n1 2 3\n");
    assert!(e.contains("t.xyz, line 1"), "{e}");
    let e = err(io::Format::Obj, "t.obj", b"v 1 2 3\nf 1 2 3\n");
    assert!(e.contains("t.obj, line 2"), "{e}");
    let glb = std::fs::read(fixture("scene.glb")).expect("fixture");
    let e = err(io::Format::Gltf, "t.glb", &glb[..glb.len() - 4]);
    assert!(e.contains("t.glb, byte 8"), "{e}");
    let grid = std::fs::read(fixture("tiny_bexyz.bin")).expect("fixture");
    let e = err(io::Format::Plot3d, "t.bin", &grid[..100]);
    assert!(e.contains("t.bin"), "{e}");
    let mut huge = grid.clone();
    huge[..12].copy_from_slice(&[0x7f, 0xff, 0xff, 0xff, 0x7f, 0xff, 0xff, 0xff, 0, 0, 0, 2]);
    let e = err(io::Format::Plot3d, "t.bin", &huge);
    assert!(e.contains("t.bin, byte 0"), "{e}");
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    const FIXTURES: &[(io::Format, &str)] = &[
        (io::Format::Ply, "mesh_ascii.ply"),
        (io::Format::Ply, "mesh_le.ply"),
        (io::Format::Ply, "mesh_be.ply"),
        (io::Format::Obj, "polygons.obj"),
        (io::Format::Off, "commented.off"),
        (io::Format::Gltf, "scene.glb"),
        (io::Format::Gltf, "tri_external.gltf"),
        (io::Format::Plot3d, "tiny_bexyz.bin"),
        (io::Format::Plot3d, "tiny_leq.bin"),
        (io::Format::Xyz, "commented.off"),
    ];

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: std::env::var("TETVIS_FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256),
            ..ProptestConfig::default()
        })]

        /// Fixtures with a few bytes replaced, inserted or cut read as `Ok` or as an error
        /// naming the file, never a panic.
        #[test]
        fn mutated_fixtures(
            which in 0..FIXTURES.len(),
            edits in proptest::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 1..6),
        ) {
            let (format, name) = FIXTURES[which];
            let mut b = std::fs::read(fixture(name)).expect("fixture");
            for (at, v, kind) in edits {
                if b.is_empty() {
                    break;
                }
                let at = at % b.len();
                match kind {
                    0 => b[at] = v,
                    1 => b.insert(at, v),
                    _ => b.truncate(at),
                }
            }
            if let Err(e) = io::read_bytes(format, Path::new("fuzzed"), &b) {
                prop_assert!(e.to_string().contains("fuzzed"), "{}", e);
            }
        }

        /// Random bytes, too.
        #[test]
        fn random_bytes(which in 0..FIXTURES.len(), b in proptest::collection::vec(any::<u8>(), 0..300)) {
            let (format, _) = FIXTURES[which];
            if let Err(e) = io::read_bytes(format, Path::new("fuzzed"), &b) {
                prop_assert!(e.to_string().contains("fuzzed"), "{}", e);
            }
        }
    }
}

// ------------------------------------------------------------------------------------ regressions
//
// Inputs that exhausted memory or took quadratic time, found while fuzzing the readers (fuzz/):
// in the code the fuzz targets run, then confirmed on their builds. Kept in
// fixtures/misc/regressions/ so that the mutation test covers them too.

fn regression(name: &str) -> (PathBuf, ImportError) {
    crate::common::regression("misc", name)
}

/// A point count checked for 3-column lines, then a first line of many more columns: the
/// reader reserved count × columns values (9.6 GB for a 120 kB file). The count is now checked
/// against the columns too, at the count's line.
#[test]
fn regression_xyz_count_then_wide_row() {
    let (p, e) = regression("count_then_wide_row.xyz");
    assert_eq!(
        e.to_string(),
        format!(
            "{}, line 1: points of 200 numbers: the header claims 59, which needs at least \
             23600 bytes, but only 1 remain",
            p.display()
        )
    );
    // The size that exhausted memory, built here rather than committed.
    let mut big = b"20000\n".to_vec();
    big.extend(std::iter::repeat_n(b"0 ".as_slice(), 60_000).flatten());
    let e = io::read_bytes(io::Format::Xyz, Path::new("big.xyz"), &big)
        .err()
        .map(|e| e.to_string());
    assert_eq!(
        e.as_deref(),
        Some(
            "big.xyz, line 1: points of 60000 numbers: the header claims 19999, which needs at \
             least 2399880000 bytes, but only 1 remain"
        )
    );
}

/// A GLB container of `json` and `bin` (both padded to 4 bytes here).
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    j.resize(j.len().next_multiple_of(4), b' ');
    let mut b = bin.to_vec();
    b.resize(b.len().next_multiple_of(4), 0);
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = b"glTF".to_vec();
    for v in [2, total, j.len()] {
        out.extend((v as u32).to_le_bytes());
    }
    out.extend(b"JSON");
    out.extend(j);
    out.extend((b.len() as u32).to_le_bytes());
    out.extend(b"BIN\0");
    out.extend(b);
    out
}

/// One mesh (3 points, an index list of `k` zeros in `mode`) used by `nodes` root nodes.
fn instanced_glb(k: usize, mode: u32, nodes: usize) -> Vec<u8> {
    let mut bin = Vec::new();
    for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend(v.to_le_bytes());
    }
    bin.extend(std::iter::repeat_n(0u8, k));
    let node_list = vec![r#"{"mesh":0}"#; nodes].join(",");
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"buffers":[{{"byteLength":{}}}],
        "bufferViews":[{{"buffer":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":{k}}}],
        "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
        {{"bufferView":1,"componentType":5121,"count":{k},"type":"SCALAR"}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1,"mode":{mode}}}]}}],
        "nodes":[{node_list}]}}"#,
        bin.len().next_multiple_of(4)
    );
    glb(&json, &bin)
}

/// Many nodes instancing one mesh with a long index list: points were bounded by the file's
/// size, cells were not (a 240 kB file asked for 2·10⁸ triangles, several GB). Indices read
/// and cells made are bounded the same way now.
#[test]
fn regression_gltf_instanced_cells() {
    const MSG: &str = "unsupported: the scene instances its meshes into more cells than tetvis \
                       reads from a file of this size";
    // The committed input: 720 nodes × a strip of 7900 indices, just over the bound.
    let (p, e) = regression("instanced_strip_cells.glb");
    assert_eq!(e.to_string(), format!("{}: {MSG}", p.display()));
    // The size that exhausted memory: 10 000 nodes × 20 000 triangles.
    let big_error = |mode: u32| {
        io::read_bytes(
            io::Format::Gltf,
            Path::new("big.glb"),
            &instanced_glb(60_000, mode, 10_000),
        )
        .err()
        .map(|e| e.to_string())
    };
    assert_eq!(big_error(4), Some(format!("big.glb: {MSG}")));
    // POINTS make no cells, but their index lists are read for every instance all the same.
    assert_eq!(big_error(0), Some(format!("big.glb: {MSG}")));
    // A few instances still read.
    let m = io::read_bytes(
        io::Format::Gltf,
        Path::new("ok.glb"),
        &instanced_glb(300, 4, 3),
    )
    .map(unstructured);
    assert_eq!(m.map(|m| m.num_cells()).ok(), Some(300));
}

/// The same quadratic field insertion as in the TetGen reader: 16 000 vertex properties
/// (340 kB) took seconds. Linear now.
#[test]
fn regression_ply_many_properties_all_read() {
    let k = 16_000;
    let mut h = String::from(
        "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n\
         property float y\nproperty float z\n",
    );
    for i in 0..k {
        h.push_str(&format!("property char a{i}\n"));
    }
    h.push_str("end_header\n");
    let mut b = h.into_bytes();
    b.extend(std::iter::repeat_n(0u8, 12 + k));
    let m = io::read_bytes(io::Format::Ply, Path::new("many.ply"), &b).map(unstructured);
    assert_eq!(m.map(|m| m.point_data.len()).ok(), Some(k));
}
