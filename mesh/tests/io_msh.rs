//! Integration tests: Gmsh `.msh` (reader and writer), TetGen `.node`/`.ele` and MEDIT `.mesh`.
//!
//! Expected values were checked by hand with gmsh 4.15.2 (`gmsh.open`, `getNodes`,
//! `getElements`, `view.getModelData`) and meshio 5.3.5 where it reads the file.
use std::error::Error;
use std::path::{Path, PathBuf};

use tetvis_mesh::io::{self, medit, msh, tetgen, Dataset, WriteOptions};
use tetvis_mesh::{CellType, Field, FieldSet, ImportError, MixedMesh, TetMesh};

type R = Result<(), Box<dyn Error>>;

fn fixture(rel: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/")).join(rel)
}

fn dataset(rel: &str) -> Option<PathBuf> {
    crate::common::dataset(rel)
}

fn mixed(d: Dataset) -> Result<MixedMesh, Box<dyn Error>> {
    match d {
        Dataset::Unstructured(m) => Ok(m),
        Dataset::Grid(_) => Err("expected an unstructured mesh".into()),
    }
}

fn read(p: &Path) -> Result<MixedMesh, Box<dyn Error>> {
    mixed(io::read(p)?)
}

fn field<'a>(fs: &'a FieldSet, name: &str) -> Result<&'a Field, Box<dyn Error>> {
    fs.get(name)
        .ok_or_else(|| format!("no field '{name}'").into())
}

/// Bitwise equality of two field sets (NaN equals NaN).
fn same_fields(a: &FieldSet, b: &FieldSet) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(f, g)| {
            f.name() == g.name()
                && f.components() == g.components()
                && f.values().len() == g.values().len()
                && f.values()
                    .iter()
                    .zip(g.values())
                    .all(|(x, y)| x.to_bits() == y.to_bits())
        })
}

fn same_mesh(a: &MixedMesh, b: &MixedMesh) -> bool {
    a.points == b.points
        && a.types == b.types
        && a.offsets == b.offsets
        && a.connectivity == b.connectivity
        && same_fields(&a.point_data, &b.point_data)
        && same_fields(&a.cell_data, &b.cell_data)
}

/// The mesh with its points sorted (by coordinates rounded to 1e-9) and its cells sorted (by
/// type, then point ids), fields following: gmsh writes elements in a different order in each
/// encoding.
fn canonical(m: &MixedMesh) -> MixedMesh {
    let key = |i: usize| m.points[i].map(|x| (x * 1e9).round() as i64);
    let mut order: Vec<usize> = (0..m.points.len()).collect();
    order.sort_by_key(|&i| key(i));
    let mut rank = vec![0u32; order.len()];
    for (r, &i) in order.iter().enumerate() {
        rank[i] = r as u32;
    }
    let cells: Vec<Vec<u32>> = (0..m.num_cells())
        .map(|c| m.cell(c).iter().map(|&v| rank[v as usize]).collect())
        .collect();
    let mut corder: Vec<usize> = (0..m.num_cells()).collect();
    corder.sort_by(|&a, &b| (m.types[a], &cells[a]).cmp(&(m.types[b], &cells[b])));
    let mut out = MixedMesh::new();
    out.points = order.iter().map(|&i| m.points[i]).collect();
    for &c in &corder {
        let _ = out.push_cell(m.types[c], &cells[c]);
    }
    let ids: Vec<u32> = order.iter().map(|&i| i as u32).collect();
    out.point_data = m.point_data.map(|f| f.gather(&ids));
    let cids: Vec<u32> = corder.iter().map(|&i| i as u32).collect();
    out.cell_data = m.cell_data.map(|f| f.gather(&cids));
    out
}

/// Whether `a` and `b` hold the same points, cells and fields in any order: exactly when
/// `tol` is 0, else with coordinates within `tol` and field values within one f32 epsilon
/// (relative): gmsh's ASCII files have 16 significant digits, not the 17 doubles need.
fn same_content(a: &MixedMesh, b: &MixedMesh, tol: f64) -> Result<(), String> {
    let (a, b) = (canonical(a), canonical(b));
    if (a.types != b.types) || (a.offsets != b.offsets) || (a.connectivity != b.connectivity) {
        return Err("cells differ".into());
    }
    if a.points.len() != b.points.len() {
        return Err("point counts differ".into());
    }
    for (i, (p, q)) in a.points.iter().zip(&b.points).enumerate() {
        if (0..3).any(|d| (p[d] - q[d]).abs() > tol) {
            return Err(format!("point {i}: {p:?} / {q:?}"));
        }
    }
    for (fa, fb, what) in [
        (&a.point_data, &b.point_data, "point"),
        (&a.cell_data, &b.cell_data, "cell"),
    ] {
        let na: Vec<&str> = fa.iter().map(Field::name).collect();
        let nb: Vec<&str> = fb.iter().map(Field::name).collect();
        if na != nb {
            return Err(format!("{what} fields {na:?} / {nb:?}"));
        }
        for (f, g) in fa.iter().zip(fb) {
            if f.components() != g.components() || f.values().len() != g.values().len() {
                return Err(format!("{what} field {} has another shape", f.name()));
            }
            for (k, (&x, &y)) in f.values().iter().zip(g.values()).enumerate() {
                let ok = if tol == 0.0 {
                    x.to_bits() == y.to_bits()
                } else {
                    (x.is_nan() && y.is_nan()) || (x - y).abs() <= f32::EPSILON * x.abs().max(1.0)
                };
                if !ok {
                    return Err(format!("{what} field {} value {k}: {x} / {y}", f.name()));
                }
            }
        }
    }
    Ok(())
}

/// The encodings of one mesh agree: the binary ones exactly, the ASCII ones to their digits.
fn encodings_agree(stem: &str, encs: &[&str]) -> Result<MixedMesh, Box<dyn Error>> {
    let mut meshes = Vec::new();
    for enc in encs {
        let mut m = read(&fixture(&format!("msh/{stem}_{enc}.msh")))?;
        // 2.2 always carries two tags; where the physical one is 0 everywhere, 4.1 has none.
        if m.cell_data
            .get("gmsh:physical")
            .is_some_and(|f| f.range() == [0.0, 0.0])
        {
            let mut fs = FieldSet::new();
            for f in m.cell_data.iter().filter(|f| f.name() != "gmsh:physical") {
                fs.insert(f.clone());
            }
            m.cell_data = fs;
        }
        meshes.push((enc, m));
    }
    let bins: Vec<&(&&str, MixedMesh)> = meshes.iter().filter(|(e, _)| e.ends_with('b')).collect();
    for w in bins.windows(2) {
        same_content(&w[0].1, &w[1].1, 0.0)
            .map_err(|e| format!("{stem}_{} / {stem}_{}: {e}", w[0].0, w[1].0))?;
    }
    for (e, m) in &meshes {
        same_content(&meshes[0].1, m, 1e-15)
            .map_err(|err| format!("{stem}_{} / {stem}_{e}: {err}", meshes[0].0))?;
    }
    Ok(meshes.swap_remove(0).1)
}

fn values_of_type(m: &MixedMesh, f: &Field, t: CellType) -> Vec<f32> {
    (0..m.num_cells())
        .filter(|&i| m.types[i] == t)
        .map(|i| f.values()[i])
        .collect()
}

fn err_text<T>(r: Result<T, ImportError>) -> String {
    match r {
        Ok(_) => String::from("<no error>"),
        Err(e) => e.to_string(),
    }
}

// ---------------------------------------------------------------------------------------------
// Gmsh
// ---------------------------------------------------------------------------------------------

#[test]
fn box_in_four_encodings() -> R {
    let m = encodings_agree("box", &["22a", "22b", "41a", "41b"])?;
    assert_eq!(m.points.len(), 32);
    assert_eq!(
        m.type_counts(),
        vec![(CellType::Triangle, 24), (CellType::Tetra, 60)]
    );
    // Tags: physical 11 ("ends") on the triangles, 7 ("solid") on the tetrahedra.
    let phys = field(&m.cell_data, "gmsh:physical")?;
    assert!(values_of_type(&m, phys, CellType::Triangle)
        .iter()
        .all(|&v| v == 11.0));
    assert!(values_of_type(&m, phys, CellType::Tetra)
        .iter()
        .all(|&v| v == 7.0));
    let geom = field(&m.cell_data, "gmsh:geometrical")?;
    assert!(values_of_type(&m, geom, CellType::Tetra)
        .iter()
        .all(|&v| v == 1.0));
    let mut tri_geom = values_of_type(&m, geom, CellType::Triangle);
    tri_geom.dedup();
    assert_eq!(tri_geom, vec![1.0, 2.0]);
    // Views, exact functions of the coordinates.
    let t0 = field(&m.point_data, "temperature")?;
    let t1 = field(&m.point_data, "temperature_1")?;
    let vel = field(&m.point_data, "velocity")?;
    assert_eq!(vel.components(), 3);
    for (i, p) in m.points.iter().enumerate() {
        assert_eq!(t0.values()[i], (p[0] + 2.0 * p[1]) as f32, "point {i}");
        assert_eq!(t1.values()[i], (10.0 + p[2]) as f32, "point {i}");
        assert_eq!(vel.tuple(i), &[p[1] as f32, -p[0] as f32, 0.5]);
    }
    // The element view covers the tetrahedra only; its values are 0.25 k, k = 0..59.
    let id = field(&m.cell_data, "cell id")?;
    assert!(values_of_type(&m, id, CellType::Triangle)
        .iter()
        .all(|v| v.is_nan()));
    let mut v = values_of_type(&m, id, CellType::Tetra);
    v.sort_by(f32::total_cmp);
    let want: Vec<f32> = (0..60).map(|k| k as f32 * 0.25).collect();
    assert_eq!(v, want);
    // Checked with gmsh: the first node in the file is (0, 0, 0.6), the first element the
    // triangle with nodes 9, 1, 22 (0-based 8, 0, 21 in the file's order).
    assert_eq!(m.points[0], [0.0, 0.0, 0.6]);
    assert_eq!(m.cell(0), &[8, 0, 21]);
    Ok(())
}

/// The node of `cell` at local index `k` and the mean of its local nodes `of`.
fn check_means(m: &MixedMesh, cell: usize, rules: &[(usize, &[usize])]) {
    let c = m.cell(cell);
    for &(k, of) in rules {
        let mut mean = [0.0; 3];
        for &j in of {
            for (mv, pv) in mean.iter_mut().zip(m.points[c[j] as usize]) {
                *mv += pv / of.len() as f64;
            }
        }
        let p = m.points[c[k] as usize];
        let err = (0..3).map(|d| (p[d] - mean[d]).abs()).fold(0.0, f64::max);
        assert!(
            err < 1e-9,
            "{} (cell {cell}): node {k} at {p:?}, expected the mean of {of:?} = {mean:?}",
            m.types[cell]
        );
    }
}

/// Whether a solid cell is positively oriented in VTK's sense, judged on the tetrahedron of
/// its corners that VTK's convention makes positive (lower-dimensional cells pass).
fn positive(m: &MixedMesh, cell: usize) -> bool {
    use CellType::*;
    let c = m.cell(cell);
    let corners: [usize; 4] = match m.types[cell] {
        Tetra | QuadraticTetra => [0, 1, 2, 3],
        Hexahedron | QuadraticHexahedron | TriquadraticHexahedron => [0, 1, 3, 4],
        Wedge | QuadraticWedge | BiquadraticQuadraticWedge => [0, 1, 2, 3],
        Pyramid | QuadraticPyramid => [0, 1, 3, 4],
        _ => return true,
    };
    let [a, b, cc, d] = corners.map(|k| m.points[c[k] as usize]);
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [cc[0] - a[0], cc[1] - a[1], cc[2] - a[2]];
    let w = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
    let det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
        + u[2] * (v[0] * w[1] - v[1] * w[0]);
    det > 0.0
}

const TET10_EDGES: &[(usize, &[usize])] = &[
    (4, &[0, 1]),
    (5, &[1, 2]),
    (6, &[0, 2]),
    (7, &[0, 3]),
    (8, &[1, 3]),
    (9, &[2, 3]),
];

#[test]
fn second_order_box() -> R {
    let m = encodings_agree("box_order2", &["22a", "22b", "41a", "41b"])?;
    assert_eq!(m.points.len(), 105);
    assert_eq!(
        m.type_counts(),
        vec![
            (CellType::QuadraticTriangle, 8),
            (CellType::QuadraticTetra, 42)
        ]
    );
    // The box has flat faces, so every edge node is an edge midpoint, in VTK's order.
    for i in 0..m.num_cells() {
        match m.types[i] {
            CellType::QuadraticTetra => check_means(&m, i, TET10_EDGES),
            _ => check_means(&m, i, &[(3, &[0, 1]), (4, &[1, 2]), (5, &[0, 2])]),
        }
    }
    for i in 0..m.num_cells() {
        assert!(positive(&m, i), "cell {i} is inverted");
    }
    // And it converts to 8 linear tetrahedra per tet10.
    let (t, conv) = TetMesh::from_mixed(m)?;
    assert_eq!(conv.tets, 42 * 8);
    assert!(t.degenerate_cells().is_empty());
    Ok(())
}

#[test]
fn reference_elements_in_vtk_order() -> R {
    encodings_agree("reference", &["41a", "22b"])?;
    let m = read(&fixture("msh/reference_41a.msh"))?;
    use CellType::*;
    // Gmsh writes the 4.1 file by dimension, then by its internal type order.
    let want = [
        Vertex,
        Line,
        QuadraticEdge,
        CubicLine,
        Triangle,
        Quad,
        QuadraticTriangle,
        BiquadraticQuad,
        QuadraticQuad,
        Tetra,
        Hexahedron,
        Wedge,
        Pyramid,
        QuadraticTetra,
        TriquadraticHexahedron,
        BiquadraticQuadraticWedge,
        QuadraticPyramid,
        QuadraticHexahedron,
        QuadraticWedge,
        QuadraticPyramid,
    ];
    assert_eq!(m.types, want);
    let hex20: &[(usize, &[usize])] = &[
        (8, &[0, 1]),
        (9, &[1, 2]),
        (10, &[2, 3]),
        (11, &[3, 0]),
        (12, &[4, 5]),
        (13, &[5, 6]),
        (14, &[6, 7]),
        (15, &[7, 4]),
        (16, &[0, 4]),
        (17, &[1, 5]),
        (18, &[2, 6]),
        (19, &[3, 7]),
    ];
    let hex27: &[(usize, &[usize])] = &[
        (20, &[0, 3, 7, 4]),
        (21, &[1, 2, 6, 5]),
        (22, &[0, 1, 5, 4]),
        (23, &[3, 2, 6, 7]),
        (24, &[0, 1, 2, 3]),
        (25, &[4, 5, 6, 7]),
        (26, &[0, 1, 2, 3, 4, 5, 6, 7]),
    ];
    let wedge15: &[(usize, &[usize])] = &[
        (6, &[0, 1]),
        (7, &[1, 2]),
        (8, &[2, 0]),
        (9, &[3, 4]),
        (10, &[4, 5]),
        (11, &[5, 3]),
        (12, &[0, 3]),
        (13, &[1, 4]),
        (14, &[2, 5]),
    ];
    let wedge18: &[(usize, &[usize])] = &[
        (15, &[0, 1, 4, 3]),
        (16, &[1, 2, 5, 4]),
        (17, &[2, 0, 3, 5]),
    ];
    let pyramid13: &[(usize, &[usize])] = &[
        (5, &[0, 1]),
        (6, &[1, 2]),
        (7, &[2, 3]),
        (8, &[3, 0]),
        (9, &[0, 4]),
        (10, &[1, 4]),
        (11, &[2, 4]),
        (12, &[3, 4]),
    ];
    let quad8: &[(usize, &[usize])] = &[(4, &[0, 1]), (5, &[1, 2]), (6, &[2, 3]), (7, &[3, 0])];
    for i in 0..m.num_cells() {
        match m.types[i] {
            QuadraticEdge => check_means(&m, i, &[(2, &[0, 1])]),
            CubicLine => check_means(&m, i, &[(2, &[0, 0, 1]), (3, &[0, 1, 1])]),
            QuadraticTriangle => check_means(&m, i, &[(3, &[0, 1]), (4, &[1, 2]), (5, &[2, 0])]),
            QuadraticQuad => check_means(&m, i, quad8),
            BiquadraticQuad => {
                check_means(&m, i, quad8);
                check_means(&m, i, &[(8, &[0, 1, 2, 3])]);
            }
            QuadraticTetra => check_means(&m, i, TET10_EDGES),
            QuadraticHexahedron => check_means(&m, i, hex20),
            TriquadraticHexahedron => {
                check_means(&m, i, hex20);
                check_means(&m, i, hex27);
            }
            QuadraticWedge => check_means(&m, i, wedge15),
            BiquadraticQuadraticWedge => {
                check_means(&m, i, wedge15);
                check_means(&m, i, wedge18);
            }
            QuadraticPyramid => check_means(&m, i, pyramid13),
            _ => {}
        }
    }
    // Every solid is positively oriented as VTK means it (gmsh's reference elements are).
    for i in 0..m.num_cells() {
        assert!(positive(&m, i), "{} is inverted", m.types[i]);
    }
    let (t, conv) = TetMesh::from_mixed(m)?;
    assert_eq!(conv.skipped_lower_dimension, 9);
    assert!(t.degenerate_cells().is_empty());
    Ok(())
}

#[test]
fn partitioned_mesh() -> R {
    let a = encodings_agree("box_partitioned", &["41a", "41b"])?;
    assert_eq!(a.points.len(), 50);
    assert_eq!(
        a.type_counts(),
        vec![(CellType::Triangle, 24), (CellType::Tetra, 107)]
    );
    // Physical tags come from the partitioned entities.
    let phys = field(&a.cell_data, "gmsh:physical")?;
    assert!(values_of_type(&a, phys, CellType::Tetra)
        .iter()
        .all(|&v| v == 7.0));
    assert!(values_of_type(&a, phys, CellType::Triangle)
        .iter()
        .all(|&v| v == 11.0));
    // The elementary tags are the partitioned entities' own (gmsh numbers them above the
    // model's).
    let geom = field(&a.cell_data, "gmsh:geometrical")?;
    let mut g = values_of_type(&a, geom, CellType::Tetra);
    g.sort_by(f32::total_cmp);
    g.dedup();
    assert_eq!(g.len(), 2);
    Ok(())
}

#[test]
fn sfepy_cylinder_in_box() -> R {
    let Some(p) = dataset("sfepy-meshes/cylinder_in_box.msh") else {
        return Ok(());
    };
    let m = read(&p)?;
    assert_eq!(m.points.len(), 854);
    assert_eq!(m.type_counts(), vec![(CellType::Tetra, 3436)]);
    let phys = field(&m.cell_data, "gmsh:physical")?;
    let ones = phys.values().iter().filter(|&&v| v == 1.0).count();
    let twos = phys.values().iter().filter(|&&v| v == 2.0).count();
    assert_eq!((ones, twos), (920, 2516));
    let geom = field(&m.cell_data, "gmsh:geometrical")?;
    assert_eq!(geom.range(), [444.0, 555.0]);
    assert_eq!(m.points[0], [2.2, 2.0, -0.5]);
    // The first tetrahedron is "1 277 687 690 708" in the file.
    assert_eq!(m.cell(0), &[276, 686, 689, 707]);
    Ok(())
}

fn round_trip(mesh: &TetMesh, ascii: bool) -> R {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join(if ascii { "rt_a.msh" } else { "rt_b.msh" });
    io::write(mesh, &path, &WriteOptions::DEFAULT.with_ascii(ascii))?;
    let back = read(&path)?;
    // The file is what the options asked for.
    let head = std::fs::read(&path)?;
    let want: &[u8] = if ascii {
        b"$MeshFormat\n4.1 0 8\n"
    } else {
        b"$MeshFormat\n4.1 1 8\n"
    };
    assert!(head.starts_with(want));
    assert!(back.types.iter().all(|&t| t == CellType::Tetra));
    let (back, _) = TetMesh::from_mixed(back)?;
    assert_eq!(back.points(), mesh.points());
    assert_eq!(back.cells(), mesh.cells());
    for (f, g) in back.point_data().iter().zip(mesh.point_data()) {
        let bad = f
            .values()
            .iter()
            .zip(g.values())
            .position(|(x, y)| x.to_bits() != y.to_bits());
        assert!(
            bad.is_none() && f.name() == g.name(),
            "point field {} / {}: value {bad:?}",
            f.name(),
            g.name()
        );
    }
    assert!(same_fields(back.point_data(), mesh.point_data()));
    // Cell fields: the mesh's, plus gmsh:geometrical from the entity unless the mesh has one.
    for f in mesh.cell_data() {
        let g = field(back.cell_data(), f.name())?;
        let mut one = FieldSet::new();
        one.insert(f.clone());
        let mut other = FieldSet::new();
        other.insert(g.clone());
        assert!(same_fields(&one, &other), "cell field {}", f.name());
    }
    if mesh.cell_data().get("gmsh:geometrical").is_none() {
        let g = field(back.cell_data(), "gmsh:geometrical")?;
        assert!(g.values().iter().all(|&v| v == 1.0));
        assert_eq!(back.cell_data().len(), mesh.cell_data().len() + 1);
    } else {
        assert_eq!(back.cell_data().len(), mesh.cell_data().len());
    }
    Ok(())
}

#[test]
fn write_and_read_back() -> R {
    let m = read(&fixture("msh/box_41b.msh"))?;
    let (mut mesh, _) = TetMesh::from_mixed(m)?;
    assert_eq!(mesh.num_cells(), 60);
    // Values that text must carry exactly: NaN, infinities, extremes, subnormals, -0.
    let n = mesh.num_points();
    let specials = [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::MAX,
        f32::MIN_POSITIVE,
        1e-45,
        -0.0,
        0.1,
        1.0 / 3.0,
        16_777_217.0,
        -2.5e-7,
        123_456.79,
    ];
    let vals: Vec<f32> = (0..n * 2).map(|i| specials[i % specials.len()]).collect();
    mesh.insert_point_field(Field::new("special", 2, vals)?)?;
    // A point set of 9 components (a tensor).
    let tensor: Vec<f32> = (0..n * 9).map(|i| i as f32 * 0.5 - 7.0).collect();
    mesh.insert_point_field(Field::new("tensor", 9, tensor)?)?;
    round_trip(&mesh, false)?;
    round_trip(&mesh, true)?;
    // Quotes and line breaks in a name are replaced, so the file stays readable.
    let mut quoted = TetMesh::new(vec![[0.0; 3]; 4], vec![[0, 1, 2, 3]])?;
    quoted.insert_cell_field(Field::scalar("a \"b\"\nc", vec![1.0])?)?;
    let dir = tempfile::tempdir()?;
    let p = dir.path().join("q.msh");
    io::write(&quoted, &p, &WriteOptions::DEFAULT)?;
    let back = read(&p)?;
    assert_eq!(field(&back.cell_data, "a 'b' c")?.values(), &[1.0]);
    Ok(())
}

#[test]
fn write_edge_cases() -> R {
    // No cells, and no points either.
    let dir = tempfile::tempdir()?;
    for ascii in [false, true] {
        let empty = TetMesh::new(vec![], vec![])?;
        let p = dir.path().join("e.msh");
        io::write(&empty, &p, &WriteOptions::DEFAULT.with_ascii(ascii))?;
        let back = read(&p)?;
        assert_eq!((back.points.len(), back.num_cells()), (0, 0));
    }
    // An inverted tetrahedron is written as TetMesh stores it (re-oriented).
    let pts = vec![[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [0., 0., 1.]];
    let t = TetMesh::new(pts, vec![[1, 0, 2, 3]])?;
    let p = dir.path().join("one.msh");
    io::write(&t, &p, &WriteOptions::DEFAULT)?;
    let back = read(&p)?;
    assert_eq!(back.cell(0), &t.cells()[0]);
    // The ASCII layout, line by line (the entity's bounding box is min x, y, z then max).
    let p = dir.path().join("one_a.msh");
    io::write(&t, &p, &WriteOptions::DEFAULT.with_ascii(true))?;
    let text = std::fs::read_to_string(&p)?;
    let c = t.cells()[0].map(|v| v + 1);
    let want = format!(
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Entities\n0 0 0 1\n1 0 0 0 1 1 1 0 0\n$EndEntities\n\
         $Nodes\n1 4 1 4\n3 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n$EndNodes\n\
         $Elements\n1 1 1 1\n3 1 4 1\n1 {} {} {} {}\n$EndElements\n",
        c[0], c[1], c[2], c[3]
    );
    assert_eq!(text, want);
    Ok(())
}

/// Replaces 8 bytes at `at` with `v` (little-endian).
fn patch_u64(b: &mut [u8], at: usize, v: u64) {
    b[at..at + 8].copy_from_slice(&v.to_le_bytes());
}

fn find(b: &[u8], s: &[u8]) -> usize {
    b.windows(s.len())
        .position(|w| w == s)
        .unwrap_or(usize::MAX)
}

#[test]
fn malformed_binary_41() -> R {
    let path = fixture("msh/box_41b.msh");
    let good = std::fs::read(&path)?;
    let p = Path::new("bad.msh");
    let nodes = find(&good, b"$Nodes\n") + 7;
    let elems = find(&good, b"$Elements\n") + 10;
    // 10^12 nodes, elements, node blocks.
    for (at, what) in [
        (nodes + 8, "nodes"),
        (elems + 8, "elements"),
        (nodes, "node blocks"),
    ] {
        let mut b = good.clone();
        patch_u64(&mut b, at, 1_000_000_000_000);
        let e = err_text(msh::read(p, &b));
        assert!(
            e.starts_with("bad.msh, byte ") && e.contains("1000000000000") && e.contains(what),
            "{e}"
        );
    }
    // The first element block: dim, entity, type (i32 each), count (u64); then tags.
    let block = elems + 32;
    let mut b = good.clone();
    b[block + 8..block + 12].copy_from_slice(&99i32.to_le_bytes());
    let e = err_text(msh::read(p, &b));
    assert!(
        e.contains(&format!("byte {}", block + 8)) && e.contains("element type 99"),
        "{e}"
    );
    // A dangling node tag in the first element.
    let mut b = good.clone();
    patch_u64(&mut b, block + 20 + 8, 424_242);
    let e = err_text(msh::read(p, &b));
    assert!(
        e.contains(&format!("byte {}", block + 20)) && e.contains("node tag 424242"),
        "{e}"
    );
    // Truncated anywhere: an error naming the file, or (at a section boundary) a valid mesh.
    for k in (0..good.len()).step_by(7) {
        match msh::read(p, &good[..k]) {
            Ok(_) => {
                let text = String::from_utf8_lossy(&good[..k]);
                let last = text.trim_end().rsplit('\n').next().unwrap_or("");
                assert!(
                    last.starts_with("$End"),
                    "a prefix of {k} bytes read without error"
                );
            }
            Err(e) => assert!(e.to_string().starts_with("bad.msh"), "{e}"),
        }
    }
    let e = err_text(msh::read(p, &good[..nodes + 100]));
    assert!(e.contains("claims 32") || e.contains("end of file"), "{e}");
    // A bad endianness marker.
    let mut b = good.clone();
    let one = find(&b, b"4.1 1 8\n") + 8;
    b[one..one + 4].copy_from_slice(&[2, 0, 0, 0]);
    assert!(err_text(msh::read(p, &b)).contains("endianness"));
    Ok(())
}

#[test]
fn malformed_binary_22() -> R {
    let good = std::fs::read(fixture("msh/box_22b.msh"))?;
    let p = Path::new("bad22.msh");
    for k in 0..good.len() {
        if let Err(e) = msh::read(p, &good[..k]) {
            assert!(e.to_string().starts_with("bad22.msh"), "{e}");
        }
    }
    // Element blocks are (type, count, ntags); a count above the total is an error.
    let at = find(&good, b"$Elements\n") + 10;
    let at = at + find(&good[at..], b"\n") + 1;
    let mut b = good.clone();
    b[at + 4..at + 8].copy_from_slice(&i32::MAX.to_le_bytes());
    let e = err_text(msh::read(p, &b));
    assert!(
        e.contains(&format!("byte {at}")) && e.contains("2147483647"),
        "{e}"
    );
    Ok(())
}

#[test]
fn malformed_text() -> R {
    let good = std::fs::read_to_string(fixture("msh/box_41a.msh"))?;
    let p = Path::new("bad.msh");
    let e = |s: &str| err_text(msh::read(p, s.as_bytes()));
    let line_of = |needle: &str| good[..good.find(needle).unwrap_or(0)].matches('\n').count() + 1;
    // A bad number in the nodes.
    let nodes_at = good.find("$Nodes\n").unwrap_or(0);
    let coord = good[nodes_at..]
        .find("\n0 0 0.6\n")
        .map(|k| nodes_at + k + 1)
        .unwrap_or(0);
    let mut s = good.clone();
    s.replace_range(coord..coord + 1, "0x");
    let m = e(&s);
    assert!(
        m.contains(&format!("bad.msh, line {}", line_of("\n0 0 0.6\n") + 1)) && m.contains("'0x'"),
        "{m}"
    );
    // Absurd counts.
    let m = e(&good.replacen("$Elements\n3 84 ", "$Elements\n3 1000000000000 ", 1));
    assert!(m.contains("1000000000000") && m.contains("elements"), "{m}");
    // A missing $End.
    let m = e(&good.replacen("$EndElements", "$EndElement", 1));
    assert!(m.contains("expected $EndElements"), "{m}");
    let cut = good.find("$EndElements").unwrap_or(0);
    let m = e(&good[..cut]);
    assert!(
        m.contains("missing $EndElements") || m.contains("end of file"),
        "{m}"
    );
    // An unknown element type.
    let m = e(&good.replacen("\n2 1 2 ", "\n2 1 77 ", 1));
    assert!(m.contains("unsupported: gmsh element type 77"), "{m}");
    // Other versions and non-msh files.
    let m = e(&good.replacen("4.1 0 8", "4 0 8", 1));
    assert!(m.contains("unsupported") && m.contains("4.0"), "{m}");
    let m = e(&good.replacen("4.1 0 8", "3 0 8", 1));
    assert!(m.contains("unsupported") && m.contains("version 3"), "{m}");
    assert!(e("hello world").contains("bad.msh, line 1: not a Gmsh .msh file"));
    assert!(e("").contains("end of file"));
    // A view with an absurd component count, and one before $Nodes.
    let v2 = std::fs::read_to_string(fixture("msh/box_22a.msh"))?;
    let m = err_text(msh::read(
        p,
        v2.replacen("\n4\n0\n1\n32\n", "\n4\n0\n100000\n32\n", 1)
            .as_bytes(),
    ));
    assert!(
        m.contains("component count 100000") || m.contains("claims"),
        "{m}"
    );
    let data = &v2[v2.find("$NodeData").unwrap_or(0)..];
    let head = &v2[..v2.find("$Nodes").unwrap_or(0)];
    let m = err_text(msh::read(p, format!("{head}{data}").as_bytes()));
    assert!(m.contains("$NodeData before $Nodes"), "{m}");
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// MEDIT
// ---------------------------------------------------------------------------------------------

#[test]
fn medit_fixtures() -> R {
    let m = read(&fixture("medit/mixed.mesh"))?;
    assert_eq!(m.points.len(), 12);
    use CellType::*;
    assert_eq!(
        m.types,
        vec![Line, Triangle, Triangle, Quad, Hexahedron, Pyramid, Wedge, Tetra, Tetra]
    );
    assert_eq!(m.cell(4), &[0, 1, 2, 3, 4, 5, 6, 7]);
    assert_eq!(m.cell(6), &[1, 9, 10, 5, 11, 6]);
    assert_eq!(m.cell(8), &[0, 1, 3, 4]);
    assert_eq!(m.points[8], [0.5, 0.5, 2.0]);
    assert_eq!(
        field(&m.cell_data, "medit:ref")?.values(),
        &[10.0, 20.0, 21.0, 30.0, 40.0, 50.0, 60.0, 70.0, 71.0]
    );
    assert_eq!(
        field(&m.point_data, "medit:ref")?.values(),
        &[1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0, 3.0, 4.0, 4.0, 5.0]
    );
    let (t, conv) = TetMesh::from_mixed(m)?;
    // 2 tets + 6 (hex) + 2 (pyramid) + 3 (wedge); the line, triangles and quad give none.
    assert_eq!(conv.tets, 13);
    assert_eq!(conv.skipped_lower_dimension, 4);
    assert!(t.degenerate_cells().is_empty());
    let v1 = read(&fixture("medit/tet_v1.mesh"))?;
    assert_eq!(v1.type_counts(), vec![(Tetra, 2)]);
    assert_eq!(v1.cell(1), &[1, 2, 3, 4]);
    assert_eq!(field(&v1.cell_data, "medit:ref")?.values(), &[1.0, 2.0]);
    Ok(())
}

#[test]
fn medit_data_sets() -> R {
    use CellType::*;
    type Case = (&'static str, usize, &'static [(CellType, usize)]);
    let cases: &[Case] = &[
        ("sfepy-meshes/elbow.mesh", 1823, &[(Tetra, 8161)]),
        ("sfepy-meshes/cube_sphere.mesh", 1337, &[(Tetra, 6797)]),
        ("sfepy-meshes/cylinder.mesh", 354, &[(Tetra, 1348)]),
        ("sfepy-meshes/cube_medium_tetra.mesh", 448, &[(Tetra, 1782)]),
        ("sfepy-meshes/unit_ball.mesh", 363, &[(Tetra, 1110)]),
        ("sfepy-meshes/block.mesh", 525, &[(Hexahedron, 320)]),
        (
            "cgal-points-meshes/tet_meshes/remesh_sphere.mesh",
            757,
            &[(Triangle, 694), (Tetra, 3586)],
        ),
        (
            "cgal-points-meshes/tet_meshes/polyhedron_demo_sphere.mesh",
            355,
            &[(Triangle, 602), (Tetra, 1130)],
        ),
    ];
    for &(rel, np, counts) in cases {
        let Some(p) = dataset(rel) else { continue };
        let m = read(&p)?;
        assert_eq!(m.points.len(), np, "{rel}");
        assert_eq!(m.type_counts(), counts, "{rel}");
        assert!(m.point_data.get("medit:ref").is_some() && m.cell_data.get("medit:ref").is_some());
    }
    // Values checked with meshio: unit_ball's second vertex is (-1, 0, 0) with ref 2, its
    // first tetrahedron "350 64 224 65 1"; cube_medium_tetra's refs are 1 and 2.
    if let Some(p) = dataset("sfepy-meshes/unit_ball.mesh") {
        let m = read(&p)?;
        assert_eq!(m.points[1], [-1.0, 0.0, 0.0]);
        assert_eq!(field(&m.point_data, "medit:ref")?.values()[1], 2.0);
        assert_eq!(m.cell(0), &[349, 63, 223, 64]);
    }
    if let Some(p) = dataset("sfepy-meshes/cube_medium_tetra.mesh") {
        let m = read(&p)?;
        assert_eq!(field(&m.cell_data, "medit:ref")?.range(), [1.0, 2.0]);
    }
    Ok(())
}

#[test]
fn medit_malformed() {
    let p = Path::new("bad.mesh");
    let good = b"MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 0 0 0\n";
    assert!(medit::read(p, good).is_ok());
    let e = err_text(medit::read(
        p,
        b"MeshVersionFormatted 2\nDimension 3\nVertices\n1000000000000\n0 0 0 0\n",
    ));
    assert!(
        e.contains("bad.mesh, line 4") && e.contains("1000000000000"),
        "{e}"
    );
    let e = err_text(medit::read(p, b"MeshVersionFormatted 2\nDimension 4\n"));
    assert!(e.contains("line 2") && e.contains("Dimension 4"), "{e}");
    let e = err_text(medit::read(Path::new("x.meshb"), b"MeshVersionFormatted 2"));
    assert!(e.contains("unsupported") && e.contains(".meshb"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// TetGen
// ---------------------------------------------------------------------------------------------

#[test]
fn tetgen_pair() -> R {
    // Either name reads both files.
    let a = read(&fixture("tetgen/box.node"))?;
    let b = read(&fixture("tetgen/box.ele"))?;
    assert!(same_mesh(&a, &b));
    assert_eq!(a.points.len(), 32);
    assert_eq!(a.type_counts(), vec![(CellType::Tetra, 60)]);
    // As meshio reads it: first tetrahedron (0-based) [26, 25, 23, 24].
    assert_eq!(a.cell(0), &[26, 25, 23, 24]);
    let a0 = field(&a.point_data, "attribute_0")?;
    let a1 = field(&a.point_data, "attribute_1")?;
    let mk = field(&a.point_data, "marker")?;
    for (i, p) in a.points.iter().enumerate() {
        assert_eq!(a0.values()[i], (p[0] + p[1]) as f32);
        assert_eq!(a1.values()[i], (10.0 * p[2]) as f32);
        assert_eq!(mk.values()[i], if p[0] == 0.0 { 1.0 } else { 0.0 });
    }
    let region = field(&a.cell_data, "region")?;
    for i in 0..a.num_cells() {
        let cx: f64 = a
            .cell(i)
            .iter()
            .map(|&v| a.points[v as usize][0])
            .sum::<f64>()
            / 4.0;
        assert_eq!(region.values()[i], if cx < 0.5 { 1.0 } else { 2.0 });
    }
    Ok(())
}

#[test]
fn tetgen_tet10_and_points() -> R {
    let m = read(&fixture("tetgen/box10.ele"))?;
    assert_eq!(m.points.len(), 105);
    assert_eq!(m.type_counts(), vec![(CellType::QuadraticTetra, 42)]);
    for i in 0..m.num_cells() {
        check_means(&m, i, TET10_EDGES);
    }
    // 0-based: the first line is "0  71 60 49 50  59 85 82 83 86 84" in TetGen's edge order.
    assert_eq!(m.cell(0), &[71, 60, 49, 50, 82, 83, 84, 85, 86, 59]);
    // A .node without an .ele is a point set, through read() and read_bytes() alike.
    let c = read(&fixture("tetgen/cloud.node"))?;
    assert_eq!((c.points.len(), c.num_cells()), (12, 0));
    assert!(c.points.iter().all(|p| p[2] == 0.0));
    let bytes = std::fs::read(fixture("tetgen/cloud.node"))?;
    let d = mixed(io::read_bytes(
        io::Format::TetGen,
        Path::new("cloud.node"),
        &bytes,
    )?)?;
    assert!(same_mesh(&c, &d));
    assert_eq!(
        field(&c.point_data, "marker")?.values()[..4],
        [0.0, 1.0, 2.0, 0.0]
    );
    Ok(())
}

#[test]
fn tetgen_missing_partner_and_errors() -> R {
    let dir = tempfile::tempdir()?;
    let ele = dir.path().join("lonely.ele");
    std::fs::write(&ele, "1 4 0\n1 1 2 3 4\n")?;
    let e = err_text(tetgen::read_files(&ele));
    assert!(e.contains("lonely.node"), "{e}");
    let node = dir.path().join("lonely.node");
    std::fs::write(&node, "3 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n")?;
    let e = err_text(tetgen::read_files(&ele));
    assert!(e.contains("lonely.ele, line 2") && e.contains("'4'"), "{e}");
    std::fs::write(&node, "4 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n")?;
    std::fs::write(&ele, "1000000000000 4 0\n1 1 2 3 4\n")?;
    let e = err_text(tetgen::read_files(&node));
    assert!(
        e.contains("lonely.ele, line 1") && e.contains("1000000000000"),
        "{e}"
    );
    std::fs::write(&ele, "1 4 0\n1 1 2 3 4\n")?;
    let m = mixed(tetgen::read_files(&node)?)?;
    assert_eq!(m.cell(0), &[0, 1, 2, 3]);
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Mutated inputs: never a panic, every error names the file.
// ---------------------------------------------------------------------------------------------

/// xorshift64*: a small deterministic generator for mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// `rounds` random mutations of `good`: byte flips, interesting bytes and numbers written in
/// place, deletions, duplications.
fn mutations(good: &[u8], rounds: usize, seed: u64) -> Vec<Vec<u8>> {
    let mut rng = Rng(seed);
    let mut out = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let mut b = good.to_vec();
        for _ in 0..1 + rng.below(4) {
            let at = rng.below(b.len());
            match rng.below(6) {
                0 => b[at] ^= 1 << rng.below(8),
                1 => b[at] = [0, 0xff, b'$', b'\n', b' ', b'-', b'9', b'"'][rng.below(8)],
                2 => {
                    let v: [u8; 8] = match rng.below(4) {
                        0 => u64::MAX.to_le_bytes(),
                        1 => (1u64 << 40).to_le_bytes(),
                        2 => (-1i64).to_le_bytes(),
                        _ => 0x7fff_ffffu64.to_le_bytes(),
                    };
                    let end = (at + 8).min(b.len());
                    b[at..end].copy_from_slice(&v[..end - at]);
                }
                3 => {
                    let s: &[u8] =
                        [&b"1000000000000"[..], b"-1", b"nan", b"99", b"$End"][rng.below(5)];
                    b.splice(at..(at + 1).min(b.len()), s.iter().copied());
                }
                4 => {
                    let end = (at + 1 + rng.below(64)).min(b.len());
                    b.drain(at..end);
                }
                _ => {
                    let end = (at + 1 + rng.below(64)).min(b.len());
                    let piece = b[at..end].to_vec();
                    b.splice(at..at, piece);
                }
            }
            if b.is_empty() {
                break;
            }
        }
        out.push(b);
    }
    out
}

/// Set `TETVIS_MUTATIONS` for a longer run (default 300 mutations per file).
#[test]
fn mutated_files_never_panic() -> R {
    let rounds = std::env::var("TETVIS_MUTATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let cases: &[(&str, &str)] = &[
        ("msh/box_41b.msh", "m.msh"),
        ("msh/box_41a.msh", "m.msh"),
        ("msh/box_22b.msh", "m.msh"),
        ("msh/box_22a.msh", "m.msh"),
        ("msh/box_partitioned_41b.msh", "m.msh"),
        ("msh/reference_22b.msh", "m.msh"),
        ("medit/mixed.mesh", "m.mesh"),
        ("tetgen/box.node", "m.node"),
    ];
    for (k, &(rel, name)) in cases.iter().enumerate() {
        let good = std::fs::read(fixture(rel))?;
        let p = Path::new(name);
        for b in mutations(&good, rounds, 0x9e37_79b9_7f4a_7c15 ^ k as u64) {
            let r = match name {
                "m.msh" => msh::read(p, &b),
                "m.mesh" => medit::read(p, &b),
                _ => tetgen::read_node_only(p, &b),
            };
            if let Err(e) = r {
                assert!(e.to_string().starts_with(name), "{e}");
            }
        }
    }
    let ele = std::fs::read(fixture("tetgen/box.ele"))?;
    for b in mutations(&ele, rounds, 7) {
        if let Err(e) = tetgen::read_ele(Path::new("m.ele"), &b, 32, 1) {
            assert!(e.to_string().starts_with("m.ele"), "{e}");
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Regressions found while fuzzing the readers (fuzz/): in the code the fuzz targets run, then
// confirmed on their builds. Kept in fixtures/<format>/regressions/ so that the mutation test
// covers them too.
// ---------------------------------------------------------------------------------------------

/// A `.node` header may claim one point attribute per 2 bytes of file, and each becomes a
/// field: adding them one by one was quadratic (120 000 attributes, a 240 kB file, took
/// minutes). They are added in linear time now.
#[test]
fn regression_tetgen_many_point_attributes() -> R {
    let m = read(&fixture("tetgen/regressions/many_point_attributes.node"))?;
    assert_eq!(m.points, vec![[0.0; 3]]);
    assert_eq!(m.point_data.len(), 4000);
    assert_eq!(field(&m.point_data, "attribute_3999")?.values(), &[9.0]);
    // The size that hung, built here rather than committed: no points, 120 000 attributes.
    let mut big = b"0 3 120000 0\n".to_vec();
    big.resize(big.len() + 240_001, b' ');
    let m = mixed(tetgen::read_node_only(Path::new("big.node"), &big)?)?;
    assert_eq!(m.point_data.len(), 120_000);
    // The same for `.ele` attributes (cell fields).
    let mut ele = b"0 4 120000\n".to_vec();
    ele.resize(ele.len() + 240_001, b' ');
    let m = mixed(tetgen::read_ele(Path::new("big.ele"), &ele, 4, 1)?)?;
    assert_eq!(m.cell_data.len(), 120_000);
    Ok(())
}
