//! Integration tests of the mesh core: conforming conversion of mixed cells and grids,
//! adjacency, validation and point location.

use proptest::prelude::*;
use tetvis_mesh::locate::locate;
use tetvis_mesh::{CellId, CellType, Field, Grid, GridGeometry, MixedMesh, TetMesh};

fn tet_volume(m: &TetMesh, c: usize) -> f64 {
    m.cell_volume(CellId(c as u32))
}

/// An n³ block of unit hexahedra whose point ids are permuted by `perm`; where `split[column]`,
/// the hexahedra of column (i, j) are given as two wedges each (cut through the x = y
/// diagonal plane) instead. Whole columns are split so that the wedges' triangles match
/// across the horizontal faces; every quadrilateral face is left to the conversion rule.
fn block(n: usize, perm: &[u32], split: &[bool]) -> MixedMesh {
    let np = (n + 1).pow(3);
    let id = |i: usize, j: usize, k: usize| perm[i + (n + 1) * (j + (n + 1) * k)];
    let mut m = MixedMesh::new();
    m.points = vec![[0.0; 3]; np];
    for k in 0..=n {
        for j in 0..=n {
            for i in 0..=n {
                m.points[id(i, j, k) as usize] = [i as f64, j as f64, k as f64];
            }
        }
    }
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let h = [
                    id(i, j, k),
                    id(i + 1, j, k),
                    id(i + 1, j + 1, k),
                    id(i, j + 1, k),
                    id(i, j, k + 1),
                    id(i + 1, j, k + 1),
                    id(i + 1, j + 1, k + 1),
                    id(i, j + 1, k + 1),
                ];
                if split[i + n * j] {
                    m.push_cell(CellType::Wedge, &[h[0], h[1], h[2], h[4], h[5], h[6]])
                        .ok();
                    m.push_cell(CellType::Wedge, &[h[0], h[2], h[3], h[4], h[6], h[7]])
                        .ok();
                } else {
                    m.push_cell(CellType::Hexahedron, &h).ok();
                }
            }
        }
    }
    m
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Whatever the point numbering, hexahedra and wedges convert to a conforming mesh:
    /// no face is shared by three cells, no face is left unmatched inside, and the volume is
    /// exact.
    #[test]
    fn mixed_blocks_convert_conformingly(
        perm in Just((0u32..64).collect::<Vec<_>>()).prop_shuffle(),
        split in proptest::collection::vec(any::<bool>(), 9),
    ) {
        let m = block(3, &perm, &split);
        let (mesh, conv) = TetMesh::from_mixed(m).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(conv.tets, mesh.num_cells());
        prop_assert!(mesh.degenerate_cells().is_empty());
        // Children are created positive: nothing is counted as re-oriented.
        prop_assert_eq!(mesh.num_reoriented(), 0);
        let report = mesh.validate();
        prop_assert!(report.is_valid(), "{}", report.summary());
        // 6 sides × 9 quads × 2 triangles.
        prop_assert_eq!(mesh.adjacency().boundary_faces().len(), 108);
        let vol: f64 = (0..mesh.num_cells()).map(|c| tet_volume(&mesh, c)).sum();
        prop_assert!((vol - 27.0).abs() < 1e-9);
        for c in 0..mesh.num_cells() {
            prop_assert!(tet_volume(&mesh, c) > 0.0, "cell {} not positive", c);
        }
        // Every child points to its parent cell, whose cell data it carries.
        let parents = mesh.parent_cells().ok_or_else(|| TestCaseError::fail("no parents"))?;
        prop_assert_eq!(parents.len(), mesh.num_cells());
    }
}

#[test]
fn grid_kinds_convert_and_keep_fields() -> Result<(), Box<dyn std::error::Error>> {
    let dims = [4, 3, 2];
    let uniform = Grid::new(
        dims,
        GridGeometry::Uniform {
            origin: [1.0, 2.0, 3.0],
            spacing: [0.5, 1.0, 2.0],
        },
    )?;
    let rect = Grid::new(
        dims,
        GridGeometry::Rectilinear {
            x: vec![1.0, 1.5, 2.0, 2.5],
            y: vec![2.0, 3.0, 4.0],
            z: vec![3.0, 5.0],
        },
    )?;
    let curv = Grid::new(
        dims,
        GridGeometry::Curvilinear {
            points: uniform.points(),
        },
    )?;
    for mut g in [uniform, rect, curv] {
        assert_eq!(g.num_points(), 24);
        assert_eq!(g.num_cells(), 6);
        let f: Vec<f32> = g
            .points()
            .iter()
            .map(|p| (p[0] + p[1] * p[2]) as f32)
            .collect();
        g.point_data.insert(Field::scalar("f", f.clone())?);
        g.cell_data
            .insert(Field::scalar("c", (0..6).map(|c| c as f32).collect())?);
        let (mesh, conv) = g.to_tet_mesh()?;
        assert_eq!(conv.tets, 36);
        assert!(mesh.validate().is_valid());
        let vol: f64 = (0..mesh.num_cells()).map(|c| tet_volume(&mesh, c)).sum();
        assert!((vol - 1.5 * 2.0 * 2.0).abs() < 1e-12);
        assert_eq!(
            mesh.point_data().get("f").map(|f| f.values().to_vec()),
            Some(f)
        );
        let parents = mesh.parent_cells().ok_or("no parents")?;
        let c = mesh.cell_data().get("c").ok_or("no cell field")?;
        for (t, &p) in parents.iter().enumerate() {
            assert_eq!(c.scalar_at(t), f64::from(p));
        }
        assert_eq!(
            mesh.bounds().map(|b| b.to_array()),
            Some([1.0, 2.0, 3.0, 2.5, 4.0, 5.0])
        );
    }
    Ok(())
}

#[test]
fn blanked_points_drop_their_cells() -> Result<(), Box<dyn std::error::Error>> {
    let mut g = Grid::new(
        [3, 3, 3],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [1.0; 3],
        },
    )?;
    let mut vis = vec![true; 27];
    vis[0] = false; // the corner point: only hexahedron 0 uses it
    g.visible = Some(vis);
    let (mesh, _) = g.to_tet_mesh()?;
    assert_eq!(mesh.num_cells(), 7 * 6);
    Ok(())
}

#[test]
fn location_walks_and_falls_back() -> Result<(), Box<dyn std::error::Error>> {
    let g = Grid::new(
        [6, 6, 6],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [0.2; 3],
        },
    )?;
    let (mut mesh, _) = g.to_tet_mesh()?;
    let f: Vec<f32> = mesh
        .points()
        .iter()
        .map(|p| (1.0 + 2.0 * p[0] - p[1] + 0.5 * p[2]) as f32)
        .collect();
    mesh.insert_point_field(Field::scalar("lin", f)?)?;
    let field = mesh.point_data().get("lin").ok_or("missing")?;
    let mut hint = None;
    for q in [
        [0.11, 0.23, 0.37],
        [0.91, 0.05, 0.5],
        [0.5, 0.5, 0.5],
        [0.0, 0.0, 0.0],
        [1.0, 1.0, 1.0],
    ] {
        let hit = locate(&mesh, q, hint)?;
        let verts = mesh.cells()[hit.cell.index()];
        let s: f64 = hit.bary.iter().sum();
        assert!((s - 1.0).abs() < 1e-12);
        assert!(hit.bary.iter().all(|&b| b >= -1e-12));
        let v = tetvis_mesh::field::interpolate(field, verts, hit.bary)[0];
        let exact = 1.0 + 2.0 * q[0] - q[1] + 0.5 * q[2];
        assert!((v - exact).abs() < 1e-6, "{v} vs {exact}");
        hint = Some(hit.cell);
    }
    assert!(locate(&mesh, [1.5, 0.5, 0.5], None).is_err());
    assert!(locate(&mesh, [f64::NAN, 0.5, 0.5], None).is_err());
    Ok(())
}

#[test]
fn location_in_a_non_convex_mesh_uses_the_fallback() -> Result<(), Box<dyn std::error::Error>> {
    // An L-shaped block: the walk from the far arm toward the other arm leaves the mesh.
    let g = Grid::new(
        [4, 4, 2],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [1.0; 3],
        },
    )?;
    let mut vis = vec![true; 32];
    for k in 0..2 {
        for j in 2..4 {
            for i in 2..4 {
                vis[i + 4 * (j + 4 * k)] = false;
            }
        }
    }
    let mut g = g;
    g.visible = Some(vis);
    let (mesh, _) = g.to_tet_mesh()?;
    let start = locate(&mesh, [2.5, 0.5, 0.5], None)?;
    let hit = locate(&mesh, [0.5, 2.5, 0.5], Some(start.cell))?;
    let pts = mesh.cell_points(hit.cell);
    assert!(pts.iter().all(|p| p[1] >= 2.0 && p[0] <= 1.0));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// On a jittered grid (not Delaunay, so the walk can meet cycles), every located cell
    /// really contains the query point, exactly, and the barycentric coordinates rebuild it.
    #[test]
    fn located_cells_contain_their_points(
        jitter in proptest::collection::vec(-0.06f64..0.06, 3 * 216),
        queries in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0), 40),
    ) {
        let g = Grid::new([6, 6, 6], GridGeometry::Uniform { origin: [0.0; 3], spacing: [0.2; 3] })
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let mut pts = g.points();
        for (i, p) in pts.iter_mut().enumerate() {
            // Keep the boundary planar so the block stays the unit cube.
            for a in 0..3 {
                if p[a] > 1e-9 && p[a] < 1.0 - 1e-9 {
                    p[a] += jitter[3 * i + a];
                }
            }
        }
        let g = Grid::new([6, 6, 6], GridGeometry::Curvilinear { points: pts })
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let (mesh, _) = g.to_tet_mesh().map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assume!(mesh.degenerate_cells().is_empty() && mesh.num_reoriented() == 0);
        let mut hint = None;
        for (x, y, z) in queries {
            let q = [x, y, z];
            let hit = locate(&mesh, q, hint).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let t = mesh.cell_points(hit.cell);
            for i in 0..4 {
                let mut r = t;
                r[i] = q;
                prop_assert_ne!(
                    tetvis_mesh::predicates::orient3d(r[0], r[1], r[2], r[3]),
                    tetvis_mesh::predicates::Orientation::Negative
                );
            }
            let back: Vec<f64> = (0..3).map(|a| (0..4).map(|i| hit.bary[i] * t[i][a]).sum()).collect();
            prop_assert!((0..3).all(|a| (back[a] - q[a]).abs() < 1e-12));
            hint = Some(hit.cell);
        }
    }
}
