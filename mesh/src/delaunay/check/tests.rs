use super::*;

/// A small deterministic generator (an LCG; the high bits).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn random_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut r = Rng(seed);
    (0..n).map(|_| [r.next(), r.next(), r.next()]).collect()
}

fn lattice(k: u32) -> Vec<[f64; 3]> {
    (0..k.pow(3))
        .map(|i| [i % k, i / k % k, i / k / k].map(f64::from))
        .collect()
}

/// The corner tetrahedron (0, e1, e2, e3), then `more` points.
fn unit_tet_and(more: &[[f64; 3]]) -> Vec<[f64; 3]> {
    let mut p = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ];
    p.extend_from_slice(more);
    p
}

fn cube_corners() -> Vec<[f64; 3]> {
    lattice(2)
}

/// Points on the unit sphere (a Fibonacci spiral about z), all co-spherical.
fn sphere_points(n: usize) -> Vec<[f64; 3]> {
    // The samples' spiral is about y: swap y and z.
    crate::random::samples::fibonacci_sphere(n)
        .into_iter()
        .map(|[x, y, z]| [x, z, y])
        .collect()
}

fn mesh(points: Vec<[f64; 3]>, cells: Vec<[u32; 4]>) -> TetMesh {
    match TetMesh::new(points, cells) {
        Ok(m) => m,
        Err(e) => panic!("bad test mesh: {e}"),
    }
}

/// The cells, each positively oriented.
fn positive(points: &[[f64; 3]], cells: Vec<[u32; 4]>) -> Vec<[u32; 4]> {
    mesh(points.to_vec(), cells).cells().to_vec()
}

fn sorted(mut cells: Vec<[u32; 4]>) -> Vec<[u32; 4]> {
    cells.sort_unstable();
    cells
}

fn check_points_set(points: Vec<[f64; 3]>) -> DelaunayReport {
    let cells = brute_force(&points);
    assert!(!cells.is_empty());
    check_delaunay(&mesh(points, cells))
}

fn assert_delaunay(r: &DelaunayReport) {
    assert!(r.is_delaunay(), "{r}");
    assert_eq!(r.euler.characteristic(), 1);
    assert_eq!(r.components, 1);
    assert!(r.volume > 0.0);
    assert!(r.volume_relative_difference() < 1e-12, "{r}");
}

#[test]
fn cube_corners_are_delaunay_with_ties_resolved() {
    let r = check_points_set(cube_corners());
    assert_delaunay(&r);
    assert!((r.volume - 1.0).abs() < 1e-15);
    assert_eq!(r.hull_volume, 1.0);
    // Every interior face of a triangulated cube has all 8 corners on one sphere.
    assert_eq!(r.cospherical_faces, r.interior_faces);
    assert!(r.interior_faces > 0);
    // 6 square sides, two triangles each.
    assert_eq!(r.boundary_faces, 12);
}

#[test]
fn lattice_3x3x3_is_delaunay() {
    let r = check_points_set(lattice(3));
    assert_delaunay(&r);
    assert_eq!(r.hull_volume, 8.0);
    assert!((r.volume - 8.0).abs() < 1e-13);
    assert_eq!(r.euler.vertices, 27);
    assert_eq!(r.boundary_faces, 6 * 4 * 2);
    assert!(r.cospherical_faces > 0);
}

#[test]
fn random_points_are_delaunay() {
    for seed in 1..4 {
        let r = check_points_set(random_points(30, seed));
        assert_delaunay(&r);
        assert_eq!(r.cospherical_faces, 0);
        assert_eq!(r.euler.vertices, 30);
    }
}

#[test]
fn points_on_a_sphere_are_delaunay() {
    let r = check_points_set(sphere_points(24));
    assert_delaunay(&r);
    assert_eq!(r.euler.vertices, 24);
    // Every point is on the hull: no interior vertex.
    assert_eq!(r.euler.vertices, r.boundary_faces / 2 + 2);
}

#[test]
fn report_is_the_same_at_any_thread_count() {
    let points = random_points(35, 9);
    let cells = brute_force(&points);
    let run = |threads: usize| {
        let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(p) => p,
            Err(e) => panic!("{e}"),
        };
        pool.install(|| {
            let m = mesh(points.clone(), cells.clone());
            (brute_force(&points), check_delaunay(&m))
        })
    };
    let one = run(1);
    for t in [2, 3, 8] {
        assert_eq!(run(t), one);
    }
}

/// 5 points in convex position: a triangle (a, b, c) pierced by the segment de.
fn five_points() -> Vec<[f64; 3]> {
    vec![
        [0.0, 0.0, 0.0],
        [2.0, 0.1, 0.0],
        [0.2, 1.9, 0.1],
        [0.5, 0.6, 1.0],
        [0.6, 0.5, -1.1],
    ]
}

#[test]
fn the_other_flip_configuration_is_not_delaunay() {
    let points = five_points();
    let good = brute_force(&points);
    let two = vec![[0, 1, 2, 3], [0, 1, 2, 4]];
    let three = vec![[3, 4, 0, 1], [3, 4, 1, 2], [3, 4, 2, 0]];
    let bad = positive(
        &points,
        match good.len() {
            2 => three,
            3 => two,
            n => panic!("{n} cells for 5 points in convex position"),
        },
    );
    assert_delaunay(&check_delaunay(&mesh(points.clone(), good)));
    let r = check_delaunay(&mesh(points, bad));
    assert!(!r.is_delaunay());
    assert!(r.non_delaunay_faces.count > 0, "{r}");
    assert!(!r.non_delaunay_faces.examples[0].cospherical);
    // Only that: the other configuration tiles the same hull.
    assert_eq!(
        r.violations(),
        vec![("non-Delaunay faces", r.non_delaunay_faces.count)]
    );
    assert!(r.volume_relative_difference() < 1e-12);
    assert!(r.to_string().contains("✗ locally Delaunay"));
}

#[test]
fn the_wrong_tie_break_on_a_cube_is_a_violation() {
    // Any triangulation of the cube has only co-spherical faces; all but the SoS one
    // break a tie the wrong way. The 5-cell one (a central tet) is never the SoS one here,
    // or the 6-cell one is not: at least one of them fails, flagged co-spherical.
    let points = cube_corners();
    let five = vec![
        [0, 3, 5, 6],
        [0, 1, 3, 5],
        [0, 2, 6, 3],
        [0, 4, 5, 6],
        [3, 5, 6, 7],
    ];
    let six = vec![
        [0, 1, 3, 7],
        [0, 1, 5, 7],
        [0, 2, 3, 7],
        [0, 2, 6, 7],
        [0, 4, 5, 7],
        [0, 4, 6, 7],
    ];
    let good = brute_force(&points);
    for cells in [five, six] {
        let cells = positive(&points, cells);
        let r = check_delaunay(&mesh(points.clone(), cells.clone()));
        if sorted(cells) == good {
            assert_delaunay(&r);
            continue;
        }
        // Not the perturbation's choice: some face breaks its tie the wrong way.
        assert!(r.non_delaunay_faces.count > 0, "{r}");
        assert!(r.non_delaunay_faces.examples.iter().all(|f| f.cospherical));
        assert_eq!(
            r.violations(),
            vec![("non-Delaunay faces", r.non_delaunay_faces.count)]
        );
        assert!(r.to_string().contains("(co-spherical, perturbed inside)"));
    }
}

#[test]
fn an_inverted_cell_in_the_file_is_a_violation() {
    let points = random_points(20, 4);
    let mut cells = brute_force(&points);
    cells[3].swap(2, 3);
    let r = check_delaunay(&mesh(points, cells));
    assert_eq!(r.inverted_in_file, 1);
    assert_eq!(r.violations(), vec![("cells inverted in the file", 1)]);
    assert!(r.to_string().contains("1 inverted in the file"));
}

#[test]
fn a_flat_cell_is_a_violation() {
    let points = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ];
    let r = check_delaunay(&mesh(points, vec![[0, 1, 2, 3]]));
    assert_eq!(r.flat_cells.count, 1);
    assert_eq!(r.flat_cells.examples[0].vertices, [0, 1, 2, 3]);
    assert!(!r.is_delaunay());
}

/// A cell all of whose neighbours exist.
fn interior_cell(m: &TetMesh) -> Option<usize> {
    (0..m.num_cells()).find(|&c| (0..4).all(|i| m.neighbor(CellId(c as u32), i).is_some()))
}

#[test]
fn a_missing_interior_cell_leaves_a_cavity() {
    let points = random_points(40, 5);
    let cells = brute_force(&points);
    let full = mesh(points.clone(), cells.clone());
    let Some(hole) = interior_cell(&full) else {
        panic!("no interior cell")
    };
    let mut cells = cells;
    cells.remove(hole);
    let r = check_delaunay(&mesh(points, cells));
    assert!(!r.is_delaunay());
    // A ball with a cavity: χ = 2, and the cavity's walls are reflex.
    assert_eq!(r.euler.characteristic(), 2);
    assert!(r.reflex_hull_edges.count > 0);
    assert_eq!(r.open_hull_edges.count, 0);
    assert_eq!(r.non_delaunay_faces.count, 0);
    // The divergence theorem sees the cavity too.
    assert!(r.volume_relative_difference() < 1e-12);
}

#[test]
fn a_missing_cell_at_the_hull_opens_or_dents_it() {
    // Remove a cell with exactly one boundary face whose opposite vertex is interior:
    // a dent, so the hull is closed but not convex.
    let points = random_points(40, 6);
    let cells = brute_force(&points);
    let full = mesh(points.clone(), cells.clone());
    let boundary_vertex: Vec<bool> = {
        let mut b = vec![false; points.len()];
        for f in full.adjacency().boundary_faces() {
            let c = cells[f.cell.index()];
            for k in FACE_VERTICES[usize::from(f.local)] {
                b[c[k] as usize] = true;
            }
        }
        b
    };
    let dent = (0..cells.len()).find(|&c| {
        let open: Vec<usize> = (0..4)
            .filter(|&i| full.neighbor(CellId(c as u32), i).is_none())
            .collect();
        open.len() == 1 && !boundary_vertex[cells[c][open[0]] as usize]
    });
    let Some(dent) = dent else {
        panic!("no cap cell")
    };
    let mut cells = cells;
    cells.remove(dent);
    let r = check_delaunay(&mesh(points, cells));
    assert!(r.reflex_hull_edges.count > 0, "{r}");
    assert_eq!(r.open_hull_edges.count, 0);
    assert_eq!(r.unused_points.count, 0);
    assert_eq!(r.euler.characteristic(), 1);
    assert_eq!(r.components, 1);
    assert_eq!(
        r.violations(),
        vec![("reflex hull edges", r.reflex_hull_edges.count)]
    );
}

#[test]
fn tets_sharing_only_an_edge_or_overlapping_leave_the_hull_open() {
    let points = unit_tet_and(&[[1.0, -1.0, -1.0], [0.0, -1.0, -1.0], [0.5, 0.5, 0.0]]);
    // Edge (0 1) is in four boundary faces.
    let r = check_delaunay(&mesh(points.clone(), vec![[0, 1, 2, 3], [0, 1, 4, 5]]));
    assert!(r.open_hull_edges.examples.contains(&OpenEdge {
        edge: [0, 1],
        faces: 4,
        same_orientation: false
    }));
    assert_eq!(r.components, 2);
    // A flat cell on face (0 1 2) of a good one: the two faces on each of its edges run
    // the same way.
    let r = check_delaunay(&mesh(points, vec![[0, 1, 2, 3], [0, 1, 2, 6]]));
    assert_eq!(r.flat_cells.count, 1);
    assert!(r
        .open_hull_edges
        .examples
        .iter()
        .any(|e| e.same_orientation));
    assert!(r.to_string().contains("running the same way"));
}

#[test]
fn two_separate_tets_are_two_components() {
    let points = unit_tet_and(
        &unit_tet_and(&[])
            .iter()
            .map(|p| [p[0] + 5.0, p[1], p[2]])
            .collect::<Vec<_>>(),
    );
    let r = check_delaunay(&mesh(points, vec![[0, 1, 2, 3], [4, 5, 6, 7]]));
    assert_eq!(r.components, 2);
    assert_eq!(r.euler.characteristic(), 2);
    assert!(r.violations().contains(&("extra components", 1)));
}

#[test]
fn an_unused_point_is_a_violation_and_a_duplicate_is_not() {
    let mut points = random_points(25, 7);
    let cells = brute_force(&points);
    assert_delaunay(&check_delaunay(&mesh(points.clone(), cells.clone())));
    // An exact duplicate of vertex 3.
    points.push(points[3]);
    let r = check_delaunay(&mesh(points.clone(), cells.clone()));
    assert_delaunay(&r);
    assert_eq!(r.duplicate_points.count, 1);
    assert_eq!(
        r.duplicate_points.examples[0],
        DuplicatePoint {
            point: 25,
            same_as: 3
        }
    );
    assert!(r.to_string().contains("1 exact duplicates"));
    // A new point inside the hull that no cell uses.
    points.push([0.5, 0.5, 0.5]);
    let r = check_delaunay(&mesh(points, cells));
    assert_eq!(r.unused_points.examples, vec![26]);
    assert_eq!(r.violations(), vec![("unused points", 1)]);
}

#[test]
fn coincident_vertices_are_a_violation() {
    let points = unit_tet_and(&[[1.0, -0.0, 0.0], [1.0, 1.0, 1.0]]);
    // Two tets glued along (1 2 3) except that one names 4 (1's coordinates, with a
    // negative zero) instead.
    let r = check_delaunay(&mesh(points, vec![[0, 1, 2, 3], [5, 4, 3, 2]]));
    assert_eq!(
        r.coincident_vertices.examples,
        vec![DuplicatePoint {
            point: 4,
            same_as: 1
        }]
    );
    assert!(!r.is_delaunay());
}

#[test]
fn brute_force_ignores_duplicates_and_non_finite_points() {
    let mut points = random_points(12, 8);
    let base = brute_force(&points);
    points.push(points[5]);
    points.push([f64::NAN, 0.0, 0.0]);
    assert_eq!(brute_force(&points), base);
    assert!(brute_force(&points[..3]).is_empty());
    assert!(brute_force(&[]).is_empty());
}

#[test]
fn non_manifold_and_asymmetric_adjacency_are_found() {
    // Three tets on the face (0 1 2).
    let points = unit_tet_and(&[[0.2, 0.2, -1.0], [0.3, 0.3, 2.0]]);
    let m = mesh(points, vec![[0, 1, 2, 3], [0, 1, 2, 4], [0, 1, 2, 5]]);
    let r = check_delaunay(&m);
    assert_eq!(
        r.non_manifold_faces.examples,
        vec![NonManifoldFace {
            face: [0, 1, 2],
            cells: 3
        }]
    );
    assert!(!r.is_delaunay());

    // A corrupted neighbour table: one side forgets its neighbour.
    let points = random_points(15, 10);
    let cells = brute_force(&points);
    let m = mesh(points, cells);
    let mut table: Vec<Option<u32>> = (0..m.num_cells() * 4)
        .map(|k| m.neighbor(CellId((k / 4) as u32), k % 4).map(|c| c.0))
        .collect();
    let Some(k) = table.iter().position(Option::is_some) else {
        panic!("no interior face")
    };
    let victim = table[k];
    table[k] = None;
    let neighbor = |c: usize, i: usize| table[4 * c + i];
    let adj = m.adjacency();
    let topo = Topology {
        neighbor: &neighbor,
        boundary: adj.boundary_faces(),
        non_manifold: adj.non_manifold_faces(),
    };
    let r = check_parts(m.points(), m.cells(), 0, &topo);
    assert_eq!(r.asymmetric_faces.count, 1);
    let a = r.asymmetric_faces.examples[0];
    assert_eq!(Some(a.cell), victim);
    assert_eq!(
        table[4 * a.cell as usize + usize::from(a.local)],
        Some((k / 4) as u32)
    );
}

#[test]
fn non_finite_points_are_violations_not_panics() {
    let mut points = random_points(12, 11);
    let cells = brute_force(&points);
    points[0] = [f64::NAN, 0.5, 0.5];
    points[1] = [f64::INFINITY, 0.5, f64::NEG_INFINITY];
    let r = check_delaunay(&mesh(points, cells));
    assert_eq!(r.non_finite_points.examples, vec![0, 1]);
    assert!(!r.is_delaunay());
    assert!(r.to_string().contains("2 non-finite"));
}

#[test]
fn an_empty_mesh_is_not_delaunay() {
    let r = check_delaunay(&mesh(vec![[0.0; 3]], vec![]));
    assert_eq!(r.components, 0);
    assert!(r.violations().contains(&("no cells", 1)));
    assert!(!r.is_delaunay());
}

#[test]
fn a_fold_on_a_flat_hull_side_is_reflex() {
    let (a, b, c, w) = (
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.5, 0.5, 0.0],
    );
    assert_eq!(across_edge(a, b, c, w), Some(false));
    assert_eq!(across_edge(a, b, c, [0.5, -0.5, 0.0]), Some(true));
    assert_eq!(across_edge(a, b, [2.0, 0.0, 0.0], w), None);
}
