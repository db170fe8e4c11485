//! Every volume mesh in `../shared/datasets` loads, with its exact point, cell and
//! tetrahedron counts. The counts were checked against meshio 5.3.5 and VTK 9.7.1 where they
//! read the file (see the comments); the test prints one line per file.
//!
//! The folder is `../shared/datasets` beside the repository, or `TETVIS_DATASETS`. When it is
//! missing the test says so and passes: the data sets are not ours to commit.

use std::path::PathBuf;

use tetvis_mesh::io::{self, Dataset};
use tetvis_mesh::TetMesh;

fn datasets() -> Option<PathBuf> {
    crate::common::datasets_root()
}

/// (file, points, input cells by VTK type name, tetrahedra after conversion).
type Row = (&'static str, usize, &'static [(&'static str, usize)], usize);

const VOLUMES: &[Row] = &[
    // meshio: 355 points, 602 triangles, 1130 tetra.
    (
        "cgal-points-meshes/tet_meshes/polyhedron_demo_sphere.mesh",
        355,
        &[("triangle", 602), ("tetra", 1130)],
        1130,
    ),
    (
        "cgal-points-meshes/tet_meshes/remesh_sphere.mesh",
        757,
        &[("triangle", 694), ("tetra", 3586)],
        3586,
    ),
    (
        "mayavi-fire-heart/fire_ug.vtu",
        12323,
        &[("hexahedron", 10462)],
        6 * 10462,
    ),
    (
        "mayavi-fire-heart/heart.vtk",
        12288,
        &[("hexahedron", 10571)],
        6 * 10571,
    ),
    ("mayavi-fire-heart/pyramid_ug.vtu", 5, &[("pyramid", 1)], 2),
    // meshio fails on hexbeam (vtktypeint64 FIELD): counts from the header, 40 hexahedra.
    (
        "pyvista-examples/hexbeam.vtk",
        99,
        &[("hexahedron", 40)],
        240,
    ),
    (
        "pyvista-examples/rectilinear.vtk",
        18144,
        &[("hexahedron", 16146)],
        6 * 16146,
    ),
    (
        "pyvista-examples/uniform.vtk",
        1000,
        &[("hexahedron", 729)],
        6 * 729,
    ),
    ("sfepy-meshes/block.mesh", 525, &[("hexahedron", 320)], 1920),
    (
        "sfepy-meshes/bridge3d.vtk",
        881,
        &[("line", 25), ("hexahedron", 576)],
        6 * 576,
    ),
    (
        "sfepy-meshes/cube_medium_tetra.mesh",
        448,
        &[("tetra", 1782)],
        1782,
    ),
    (
        "sfepy-meshes/cube_sphere.mesh",
        1337,
        &[("tetra", 6797)],
        6797,
    ),
    ("sfepy-meshes/cylinder.mesh", 354, &[("tetra", 1348)], 1348),
    ("sfepy-meshes/cylinder.vtk", 354, &[("tetra", 1348)], 1348),
    (
        "sfepy-meshes/cylinder_in_box.msh",
        854,
        &[("tetra", 3436)],
        3436,
    ),
    ("sfepy-meshes/elbow.mesh", 1823, &[("tetra", 8161)], 8161),
    (
        "sfepy-meshes/hsphere8.vtk",
        889,
        &[("hexahedron", 648)],
        6 * 648,
    ),
    ("sfepy-meshes/unit_ball.mesh", 363, &[("tetra", 1110)], 1110),
    (
        "sfepy-meshes/wheelset.vtk",
        5457,
        &[("tetra", 21934)],
        21934,
    ),
    (
        "vtk-plot3d-oxygen-post/post.vtk",
        2288,
        &[("tetra", 8750)],
        8750,
    ),
    (
        "vtk-unstructured/QuadraticTetra.vtu",
        189,
        &[("quadratic_tetra", 96)],
        8 * 96,
    ),
    ("vtk-unstructured/Tetrahedron.vtu", 35, &[("tetra", 96)], 96),
    // meshio fails on can.vtu; VTK: 6724 points, 4800 hexahedra.
    (
        "vtk-unstructured/can.vtu",
        6724,
        &[("hexahedron", 4800)],
        6 * 4800,
    ),
    (
        "vtk-unstructured/hexa.vtk",
        12167,
        &[("hexahedron", 10648)],
        6 * 10648,
    ),
    // meshio fails on ironProt (version 1.0, unsigned_char); VTK: 68³ points, 67³ cells.
    (
        "vtk-unstructured/ironProt.vtk",
        314_432,
        &[("hexahedron", 300_763)],
        6 * 300_763,
    ),
    (
        "vtk-unstructured/kiefer_dataset.vtu",
        102_578,
        &[("quadratic_tetra", 56786)],
        8 * 56786,
    ),
    // meshio fails on wedge15; VTK: 12717 points, 2188 quadratic hexahedra, 4 quadratic wedges.
    (
        "vtk-unstructured/notch_disp.vtu",
        12717,
        &[("quadratic_hexahedron", 2188), ("quadratic_wedge", 4)],
        6 * 2188 + 12,
    ),
    (
        "vtk-unstructured/notch_stress_fixed.vtk",
        3537,
        &[("hexahedron", 2188), ("wedge", 4)],
        6 * 2188 + 12,
    ),
    (
        "vtk-unstructured/tetra.vtu",
        22,
        &[("quadratic_triangle", 2), ("quadratic_tetra", 1)],
        8,
    ),
    ("vtk-unstructured/tetraMesh.vtk", 55, &[("tetra", 160)], 160),
    // meshio fails on uGridEx (triangle strip); VTK: types 1, 3×2, 5×2, 6, 7, 9, 10×2, 12×2.
    (
        "vtk-unstructured/uGridEx.vtk",
        27,
        &[
            ("vertex", 1),
            ("line", 2),
            ("triangle", 2),
            ("triangle_strip", 1),
            ("polygon", 1),
            ("quad", 1),
            ("tetra", 2),
            ("hexahedron", 2),
        ],
        2 + 12,
    ),
    (
        "vtk-vector-fields/carotid.vtk",
        167_580,
        &[("hexahedron", 158_400)],
        6 * 158_400,
    ),
    // meshio fails on kitchen (version 1.0 with a blank line); VTK: 28×24×17 structured grid.
    (
        "vtk-vector-fields/kitchen.vtk",
        11424,
        &[("hexahedron", 9936)],
        6 * 9936,
    ),
    (
        "vtk-vector-fields/office.binary.vtk",
        8400,
        &[("hexahedron", 7220)],
        6 * 7220,
    ),
    // PLOT3D grids, big-endian: 40×32×32, 57×33×25, 38×76×38 (IBLANK has no zeros: the
    // 4 332 points at −1 are overset interface points, not holes, as in VTK).
    (
        "vtk-plot3d-bluntfin/bluntfinxyz.bin",
        40960,
        &[("hexahedron", 39 * 31 * 31)],
        6 * 39 * 31 * 31,
    ),
    (
        "vtk-plot3d-combustor/combxyz.bin",
        47025,
        &[("hexahedron", 56 * 32 * 24)],
        6 * 56 * 32 * 24,
    ),
    (
        "vtk-plot3d-oxygen-post/postxyz.bin",
        109_744,
        &[("hexahedron", 37 * 75 * 37)],
        6 * 37 * 75 * 37,
    ),
];

/// Surfaces and poly data: they load, and give no tetrahedra.
/// (file, points, cells by VTK type name).
type SurfaceRow = (&'static str, usize, &'static [(&'static str, usize)]);

const SURFACES: &[SurfaceRow] = &[
    (
        "cgal-points-meshes/tet_meshes/polyhedron_demo_sphere.vtu",
        162,
        &[("triangle", 320)],
    ),
    ("pyvista-examples/globe.vtk", 540, &[("triangle", 980)]),
    (
        "vtk-unstructured/blow.vtk",
        687,
        &[("triangle", 928), ("quad", 129)],
    ),
];

fn counts(d: &Dataset) -> Vec<(String, usize)> {
    let mut v: Vec<(String, usize)> = match d {
        Dataset::Unstructured(m) => m
            .type_counts()
            .into_iter()
            .map(|(t, n)| (t.name().to_string(), n))
            .collect(),
        Dataset::Grid(g) => vec![(
            if g.is_solid() { "hexahedron" } else { "quad" }.to_string(),
            g.num_cells(),
        )],
    };
    v.sort();
    v
}

fn sorted(want: &[(&str, usize)]) -> Vec<(String, usize)> {
    let mut v: Vec<(String, usize)> = want.iter().map(|(t, n)| ((*t).to_string(), *n)).collect();
    v.sort();
    v
}

#[test]
fn every_volume_mesh_in_the_data_sets_loads_with_exact_counts() {
    let Some(root) = datasets() else {
        println!("../shared/datasets not found (set TETVIS_DATASETS): skipped");
        return;
    };
    let mut failures = Vec::new();
    for &(rel, points, cells, tets) in VOLUMES {
        let path = root.join(rel);
        let data = match io::read(&path) {
            Ok(d) => d,
            Err(e) => {
                failures.push(format!("{rel}: {e}"));
                continue;
            }
        };
        let got_cells = counts(&data);
        match TetMesh::from_dataset(data) {
            Ok((mesh, _)) => {
                println!(
                    "{rel}: {} points, {:?} -> {} tets, {} degenerate",
                    mesh.num_points(),
                    got_cells,
                    mesh.num_cells(),
                    mesh.degenerate_cells().len()
                );
                if mesh.num_points() != points
                    || got_cells != sorted(cells)
                    || mesh.num_cells() != tets
                {
                    failures.push(format!(
                        "{rel}: got {} points, {got_cells:?}, {} tets; want {points}, {:?}, {tets}",
                        mesh.num_points(),
                        mesh.num_cells(),
                        sorted(cells)
                    ));
                }
            }
            Err(e) => failures.push(format!("{rel}: {e}")),
        }
    }
    for &(rel, points, cells) in SURFACES {
        match io::read(&root.join(rel)) {
            Ok(d) => {
                let got = counts(&d);
                if got != sorted(cells) {
                    failures.push(format!("{rel}: {got:?}, want {:?}", sorted(cells)));
                }
                match TetMesh::from_dataset(d) {
                    Ok((m, _)) if m.num_cells() == 0 && m.num_points() == points => {}
                    Ok((m, _)) => failures.push(format!(
                        "{rel}: {} points, {} tets",
                        m.num_points(),
                        m.num_cells()
                    )),
                    Err(e) => failures.push(format!("{rel}: {e}")),
                }
            }
            Err(e) => failures.push(format!("{rel}: {e}")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A PLOT3D Q file given where a grid is expected says so, also when it has trailing bytes
/// (bluntfinq.bin's 484 zero bytes once made it read as a grid with garbage coordinates).
#[test]
fn plot3d_q_files_are_not_taken_for_grids() {
    for rel in [
        "vtk-plot3d-bluntfin/bluntfinq.bin",
        "vtk-plot3d-combustor/combq.bin",
        "vtk-plot3d-oxygen-post/postq.bin",
    ] {
        let Some(path) = crate::common::dataset(rel) else {
            continue;
        };
        match io::read(&path) {
            Err(e) => assert!(e.to_string().contains("Q (solution) file"), "{rel}: {e}"),
            Ok(_) => panic!("{rel} was read as a grid"),
        }
    }
}
