use super::*;
use tetvis_mesh::delaunay::{triangulate, Options};
use tetvis_mesh::random::samples;
use tetvis_mesh::FACE_VERTICES;

fn persp(e: [f64; 3]) -> View {
    View::Perspective { eye: e }
}
fn ortho(d: [f64; 3]) -> View {
    View::Orthographic { direction: d }
}

fn delaunay(n: usize, seed: u64) -> TetMesh {
    triangulate(&samples::uniform(n, seed), &Options::DEFAULT)
        .expect("uniform points triangulate")
        .mesh
}

/// `after[c]`: the cells that must be drawn after c back to front (they hide it), from the
/// shared faces alone.
fn face_constraints(mesh: &TetMesh, view: &View) -> Vec<Vec<u32>> {
    (0..mesh.num_cells() as u32)
        .map(|c| {
            let p = mesh.cell_points(CellId(c));
            // The outward normal of c's face points to the neighbour: a viewer on its
            // positive side sees the neighbour in front.
            (0..4)
                .filter_map(|i| {
                    let f = FACE_VERTICES[i];
                    let nb = mesh.neighbor(CellId(c), i)?;
                    (view.side(p[f[0]], p[f[1]], p[f[2]]) == Orientation::Positive).then_some(nb.0)
                })
                .collect()
        })
        .collect()
}

/// `after[c]` from every pairwise relation (brute force).
fn all_constraints(mesh: &TetMesh, view: &View) -> Vec<Vec<u32>> {
    let n = mesh.num_cells() as u32;
    let mut after = vec![Vec::new(); n as usize];
    for a in 0..n {
        for b in a + 1..n {
            let (ta, tb) = (mesh.cell_points(CellId(a)), mesh.cell_points(CellId(b)));
            match occlusion(view, &ta, &tb) {
                Occlusion::FirstInFront => after[b as usize].push(a),
                Occlusion::SecondInFront => after[a as usize].push(b),
                _ => {}
            }
        }
    }
    after
}

/// Kahn's topological sort of `after`, the ready cell of smallest `key` first; the cells
/// left in cycles are appended in index order, and the count of those is returned too.
fn kahn(after: &[Vec<u32>], key: impl Fn(u32) -> f64) -> (Vec<u32>, usize) {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let n = after.len();
    let mut indegree = vec![0u32; n];
    after
        .iter()
        .flatten()
        .for_each(|&m| indegree[m as usize] += 1);
    // Keys as ordered integers (total order of f64 bits for the sign-adjusted value).
    let rank = |c: u32| {
        let b = key(c).to_bits() as i64;
        (b ^ (((b >> 63) as u64) >> 1) as i64, c)
    };
    let mut heap: BinaryHeap<_> = (0..n as u32)
        .filter(|&c| indegree[c as usize] == 0)
        .map(|c| Reverse(rank(c)))
        .collect();
    let mut order = Vec::with_capacity(n);
    let mut done = vec![false; n];
    while let Some(Reverse((_, c))) = heap.pop() {
        order.push(c);
        done[c as usize] = true;
        for &m in &after[c as usize] {
            indegree[m as usize] -= 1;
            if indegree[m as usize] == 0 {
                heap.push(Reverse(rank(m)));
            }
        }
    }
    let left = n - order.len();
    order.extend((0..n as u32).filter(|&c| !done[c as usize]));
    (order, left)
}

/// A simple exact back-to-front order from the face constraints (smallest cell first):
/// correct for a convex acyclic mesh such as a Delaunay one.
fn face_order(mesh: &TetMesh, view: &View) -> Vec<u32> {
    let (order, left) = kahn(&face_constraints(mesh, view), f64::from);
    assert_eq!(left, 0, "a Delaunay mesh has no visibility cycle");
    order
}

fn all_pairs() -> VerifyOptions {
    VerifyOptions {
        pairs: OverlapPairs::All,
        rays: 300,
        ..VerifyOptions::default()
    }
}

fn random_views(seed: u64, count: usize) -> Vec<View> {
    let mut u = Uniform::new(seed);
    let mut views = Vec::new();
    for k in 0..count {
        let mut r = |s: f64| s * (u.next_f64() - 0.5);
        views.push(match k % 3 {
            0 => persp([0.5 + r(6.0), 0.5 + r(6.0), 0.5 + r(6.0)]),
            1 => persp([0.5 + r(0.8), 0.5 + r(0.8), 0.5 + r(0.8)]),
            _ => ortho([r(2.0), r(2.0), r(2.0)]),
        });
    }
    views
}

#[test]
fn bad_orders_are_named() {
    let mesh = delaunay(30, 1);
    let n = mesh.num_cells() as u32;
    let v = persp([3.0, 3.0, 3.0]);
    let o = VerifyOptions::default();
    let mut order: Vec<u32> = (0..n).collect();
    order[3] = 1;
    let e = verify_mesh(&mesh, &order, &v, &o);
    assert!(
        matches!(e, Err(SortError::BadOrder { reason: m }) if m.contains("cell 1 appears twice"))
    );
    order[3] = n + 5;
    let e = verify_mesh(&mesh, &order, &v, &o);
    assert!(
        matches!(e, Err(SortError::BadOrder { reason: m }) if m.contains("out") || m.contains("but there are"))
    );
    let e = verify_mesh(&mesh, &order[..order.len() - 1], &v, &o);
    assert!(matches!(e, Err(SortError::BadOrder { .. })));
    let order: Vec<u32> = (1..n).collect();
    let e = verify_mesh(&mesh, &order, &v, &o);
    assert!(matches!(e, Err(SortError::BadOrder { reason: m }) if m.contains("cell 0 is missing")));
    let bad_view = ortho([0.0; 3]);
    let order: Vec<u32> = (0..n).collect();
    assert!(matches!(
        verify_mesh(&mesh, &order, &bad_view, &o),
        Err(SortError::BadView { .. })
    ));
    let e = verify(&[[0.0; 3]; 3], &[[0, 1, 2, 3]], &[0], &v, &o);
    assert!(matches!(e, Err(SortError::Mesh(_))));
}

#[test]
fn delaunay_orders_pass_every_check() {
    let mesh = delaunay(150, 5);
    for (k, view) in random_views(9, 9).into_iter().enumerate() {
        let order = face_order(&mesh, &view);
        let mut options = vec![VerifyOptions::default()];
        if k < 3 {
            options.push(all_pairs());
        }
        for opts in options {
            let r = verify_mesh(&mesh, &order, &view, &opts).expect("valid input");
            assert!(r.ok(), "{view:?}: {:?}", r.violation);
            assert_eq!(r.violations, 0);
            assert_eq!(r.intersecting_pairs, 0);
            assert!(r.adjacent_pairs > 500);
            assert!(r.overlapping_pairs > 0 && r.candidate_pairs >= r.overlapping_pairs);
            assert!(r.ray_cells > r.rays, "{r:?}");
        }
        // The same order reversed is a front-to-back order.
        let reversed: Vec<u32> = order.iter().rev().copied().collect();
        let ftb = VerifyOptions {
            direction: Direction::FrontToBack,
            ..VerifyOptions::default()
        };
        assert!(verify_mesh(&mesh, &reversed, &view, &ftb)
            .expect("valid input")
            .ok());
    }
}

#[test]
fn corrupted_orders_are_caught() {
    let mesh = delaunay(150, 8);
    for (n, view) in random_views(4, 6).into_iter().enumerate() {
        let order = face_order(&mesh, &view);
        // Reversed (and claimed back to front): every constrained pair is wrong.
        let reversed: Vec<u32> = order.iter().rev().copied().collect();
        let r =
            verify_mesh(&mesh, &reversed, &view, &VerifyOptions::default()).expect("valid input");
        let v = r.violation.expect("reversed order is wrong");
        assert_eq!(v.check, Check::Adjacent);
        assert!(!v.intersecting);
        assert_eq!(v.front, v.drawn_first);
        assert!(r.violations > 100);
        // Swapping two consecutive cells that share a constrained face.
        let k = (0..order.len() - 1)
            .find(|&k| {
                let (a, b) = (order[k], order[k + 1]);
                let occ = occlusion(
                    &view,
                    &mesh.cell_points(CellId(a)),
                    &mesh.cell_points(CellId(b)),
                );
                (0..4).any(|i| mesh.neighbor(CellId(a), i) == Some(CellId(b)))
                    && occ != Occlusion::Disjoint
            })
            .expect("some consecutive pair is adjacent");
        let mut swapped = order.clone();
        swapped.swap(k, k + 1);
        let r =
            verify_mesh(&mesh, &swapped, &view, &VerifyOptions::default()).expect("valid input");
        let v = r.violation.expect("swapped order is wrong");
        assert_eq!(v.check, Check::Adjacent);
        assert_eq!((v.drawn_first, v.drawn_later), (order[k + 1], order[k]));
        assert_eq!(v.front, order[k + 1]);
        // The same swap is also wrong on the pair's own terms (check b, all pairs).
        if n < 2 {
            let r = verify_mesh(&mesh, &swapped, &view, &all_pairs()).expect("valid input");
            assert!(r.violations >= 2);
        }
    }
}

#[test]
fn rays_alone_catch_a_reversed_order() {
    let mesh = delaunay(200, 2);
    let view = persp([2.0, -1.5, 0.7]);
    let order = face_order(&mesh, &view);
    let reversed: Vec<u32> = order.iter().rev().copied().collect();
    let live = vec![true; mesh.num_cells()];
    let charts = Charts::build(&view, mesh.points(), mesh.cells(), &live);
    let opts = VerifyOptions {
        rays: 50,
        ..VerifyOptions::default()
    };
    let rays_on = |order: &[u32]| {
        let mut pos = vec![0u32; order.len()];
        order
            .iter()
            .enumerate()
            .for_each(|(k, &c)| pos[c as usize] = k as u32);
        let scene = Scene {
            points: mesh.points(),
            cells: mesh.cells(),
            view: &view,
            ranks: Ranks {
                pos,
                back_to_front: true,
            },
            live: live.clone(),
        };
        scene.check_rays(&charts, &opts)
    };
    let t = rays_on(&reversed);
    assert_eq!(t.pairs, 50);
    assert!(t.violations > 50, "{t:?}");
    let t = rays_on(&order);
    assert_eq!(t.violations, 0);
}

/// The corner tetrahedron of side `s` at `o`: o and o + s·eᵢ.
fn corner(o: [f64; 3], s: f64) -> Vec<[f64; 3]> {
    let mut v = vec![o; 4];
    for (k, p) in v.iter_mut().skip(1).enumerate() {
        p[k] += s;
    }
    v
}

/// Two separate cells one behind the other, the back one with a neighbour: a long thin
/// cell in front has its centroid farther from the eye than the cell it hides.
fn non_convex_case() -> (Vec<[f64; 3]>, Vec<[u32; 4]>, View) {
    let mut points = corner([0.0; 3], 1.0);
    points.push([1.0, 1.0, 1.0]);
    // A wide base at z = 3 over the pair, and a far apex.
    points.extend(corner([-0.5, -0.5, 3.0], 2.0).into_iter().take(3));
    points.push([40.0, 0.2, 3.5]);
    // Cell 0 and its neighbour 1 share face (1, 2, 3); cell 2 floats above them.
    let cells = vec![[0, 1, 2, 3], [1, 2, 3, 4], [5, 6, 7, 8]];
    (points, cells, persp([0.3, 0.3, 10.0]))
}

#[test]
fn a_centroid_order_of_a_non_convex_mesh_is_caught_by_the_overlap_check() {
    let (points, cells, view) = non_convex_case();
    let mut order: Vec<u32> = (0..3).collect();
    let centroid_depth = |c: u32| {
        let t = tet(&points, &cells[c as usize]);
        view.depth(geom::at(&t, [0.25; 4]))
    };
    order.sort_by(|&a, &b| centroid_depth(b).total_cmp(&centroid_depth(a)));
    assert_eq!(order, [2, 0, 1]);
    let r = verify(&points, &cells, &order, &view, &VerifyOptions::default()).expect("valid");
    assert_eq!(r.adjacent_pairs, 1);
    let v = r.violation.expect("the centroid order is wrong");
    assert_eq!(v.check, Check::Overlap);
    assert_eq!((v.drawn_first, v.front), (2, 2));
    assert!(v.drawn_later == 0 || v.drawn_later == 1);
    // The witness is on a ray through both, inside the front cell.
    let front = tet(&points, &cells[2]);
    assert_eq!(
        occlusion(&view, &front, &tet(&points, &cells[v.drawn_later as usize])),
        Occlusion::FirstInFront
    );
    let inside = geom::clip(&front, v.witness, [0.0, 0.0, 1.0], false)
        .is_some_and(|(t0, t1)| t0 < 0.0 && 0.0 < t1);
    assert!(inside, "{v:?}");
    assert!(v.screen.iter().all(|x| x.is_finite()));
    let msg = v.to_string();
    assert!(msg.starts_with(&format!(
        "cell 2 is drawn before cell {}, but 2 hides",
        v.drawn_later
    )));
    // The exact order passes.
    let r = verify(
        &points,
        &cells,
        &[0, 1, 2],
        &view,
        &VerifyOptions::default(),
    )
    .expect("valid");
    assert!(r.ok(), "{:?}", r.violation);
    assert!(r.overlapping_pairs >= 2);
}

#[test]
fn intersecting_cells_are_reported() {
    let mut points = corner([0.0; 3], 1.0);
    points.extend(corner([0.1; 3], 1.0));
    let cells = vec![[0, 1, 2, 3], [4, 5, 6, 7]];
    let view = persp([3.0, 2.0, 1.0]);
    for order in [[0, 1], [1, 0]] {
        let r = verify(&points, &cells, &order, &view, &VerifyOptions::default()).expect("ok");
        let v = r.violation.expect("no order is correct");
        assert!(v.intersecting);
        assert_eq!(v.check, Check::Overlap);
        assert_eq!(r.intersecting_pairs, 1);
        assert!(v.to_string().contains("intersect"));
    }
    // A fold: two cells on the same side of their shared face.
    let mut points = corner([0.0; 3], 1.0);
    points.push([0.2, 0.2, 0.5]);
    let cells = vec![[0, 1, 2, 3], [0, 1, 2, 4]];
    let r = verify(&points, &cells, &[0, 1], &view, &VerifyOptions::default()).expect("ok");
    let v = r.violation.expect("folded cells intersect");
    assert_eq!((v.check, v.intersecting), (Check::Adjacent, true));
}

#[test]
fn the_bins_find_every_overlapping_pair() {
    // A cloud of independent random cells (all open), eyes among them: the candidate
    // search must find every pair the exact relation says overlaps.
    let mut u = Uniform::new(21);
    let mut points = Vec::new();
    let mut cells = Vec::new();
    for c in 0..120u32 {
        let centre = [u.next_f64() * 4.0, u.next_f64() * 4.0, u.next_f64() * 4.0];
        let size = if c % 10 == 0 { 3.0 } else { 0.6 };
        for _ in 0..4 {
            points.push([
                centre[0] + size * (u.next_f64() - 0.5),
                centre[1] + size * (u.next_f64() - 0.5),
                centre[2] + size * (u.next_f64() - 0.5),
            ]);
        }
        cells.push([4 * c, 4 * c + 1, 4 * c + 2, 4 * c + 3]);
    }
    let order: Vec<u32> = (0..cells.len() as u32).collect();
    let views = [
        persp([2.0, 2.0, 2.0]),
        persp([2.1, 0.3, 3.9]),
        persp([-3.0, 2.0, 9.0]),
        persp([2.0, 2.0, 40.0]),
        ortho([0.0, 0.0, 1.0]),
        ortho([0.3, -0.7, 0.2]),
    ];
    for view in views {
        let mut want = (0, 0);
        for a in 0..cells.len() {
            for b in a + 1..cells.len() {
                match occlusion(&view, &tet(&points, &cells[a]), &tet(&points, &cells[b])) {
                    Occlusion::Disjoint => {}
                    Occlusion::Intersecting => {
                        want.0 += 1;
                        want.1 += 1;
                    }
                    _ => want.0 += 1,
                }
            }
        }
        for pairs in [OverlapPairs::Boundary, OverlapPairs::All] {
            let opts = VerifyOptions {
                pairs,
                rays: 0,
                ..VerifyOptions::default()
            };
            let r = verify(&points, &cells, &order, &view, &opts).expect("valid");
            assert_eq!(
                (r.overlapping_pairs, r.intersecting_pairs),
                want,
                "{view:?}"
            );
            assert!(r.candidate_pairs < cells.len() * (cells.len() - 1) / 2);
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let mesh = delaunay(150, 3);
    let view = persp([0.4, 0.6, 0.5]);
    let mut order = face_order(&mesh, &view);
    order.swap(10, 200);
    order.swap(40, 41);
    let run_with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool");
        let mut r = pool
            .install(|| verify_mesh(&mesh, &order, &view, &all_pairs()))
            .expect("valid input");
        r.seconds = 0.0;
        // Debug text: a NaN screen point compares unequal to itself.
        format!("{r:?}")
    };
    let one = run_with(1);
    assert!(one.contains("violation: Some"));
    assert_eq!(one, run_with(3));
    assert_eq!(one, run_with(7));
}

/// Timings on the peers' meshes when they exist (run in release with `--ignored
/// --nocapture`); asserts only that the exact face order of the convex ball passes.
#[test]
#[ignore = "reads large meshes; a timing run"]
fn peer_meshes() {
    let dir = std::path::Path::new("/root/tetvis-peers/.data/meshes");
    let sizes = std::env::var("TETVIS_VERIFY_SIZES").unwrap_or_else(|_| "100k,1m".into());
    for size in sizes.split(',') {
        let names =
            std::env::var("TETVIS_VERIFY_MESHES").unwrap_or_else(|_| "ball,torus,boxhole".into());
        for name in names.split(',') {
            let path = dir.join(format!("{name}_{size}.vtu"));
            let Ok(d) = tetvis_mesh::io::read(&path) else {
                continue;
            };
            let (mesh, _) = TetMesh::from_dataset(d).expect("a tet mesh");
            let t = Instant::now();
            let _ = mesh.adjacency();
            let adj = t.elapsed().as_secs_f64();
            let b = mesh.bounds().expect("points").to_array();
            let c = [
                0.5 * (b[0] + b[3]),
                0.5 * (b[1] + b[4]),
                0.5 * (b[2] + b[5]),
            ];
            let r = (b[3] - b[0]).max(b[4] - b[1]).max(b[5] - b[2]);
            for view in [
                persp([c[0] + 0.9 * r, c[1] + 1.3 * r, c[2] + 1.7 * r]),
                persp([c[0] + 0.01 * r, c[1] - 0.02 * r, c[2] + 0.03 * r]),
                ortho([0.3, -0.5, 1.0]),
            ] {
                let order = kahn(&face_constraints(&mesh, &view), f64::from).0;
                let opts = VerifyOptions {
                    rays: 1000,
                    pairs: if std::env::var_os("TETVIS_VERIFY_ALL").is_some() {
                        OverlapPairs::All
                    } else {
                        OverlapPairs::Boundary
                    },
                    ..VerifyOptions::default()
                };
                let v = verify_mesh(&mesh, &order, &view, &opts).expect("valid input");
                println!(
                    "{name}_{size} {} cells {view:?}: {:.3} s (adjacency {adj:.3} s), adjacent {}, \
                     candidates {}, overlapping {}, ray cells {}, violations {}, intersecting {}, first {:?}",
                    mesh.num_cells(),
                    v.seconds,
                    v.adjacent_pairs,
                    v.candidate_pairs,
                    v.overlapping_pairs,
                    v.ray_cells,
                    v.violations,
                    v.intersecting_pairs,
                    v.violation.as_ref().map(|x| (x.check, x.drawn_first, x.drawn_later)),
                );
            }
        }
    }
}

/// A Delaunay mesh with a spherical cavity and a tunnel carved out: non-convex, cells with
/// disjoint interiors.
fn holed_mesh(n: usize, seed: u64) -> TetMesh {
    let full = delaunay(n, seed);
    let keep: Vec<[u32; 4]> = (0..full.num_cells())
        .filter(|&c| {
            let p = geom::at(&full.cell_points(CellId(c as u32)), [0.25; 4]);
            let d = vector::sub(p, [0.5, 0.5, 0.5]);
            let in_cavity = vector::dot(d, d) < 0.06;
            let in_tunnel = (p[0] - 0.2).abs() < 0.12 && (p[1] - 0.7).abs() < 0.12;
            !in_cavity && !in_tunnel
        })
        .map(|c| full.cells()[c])
        .collect();
    TetMesh::new(full.points().to_vec(), keep).expect("a valid mesh")
}

#[test]
fn boundary_pairs_decide_like_all_pairs_on_a_non_convex_mesh() {
    let mesh = holed_mesh(120, 12);
    let mut outcomes = [0usize; 2];
    for view in random_views(31, 3) {
        let depth = |c: u32| view.depth(geom::at(&mesh.cell_points(CellId(c)), [0.25; 4]));
        let exact = kahn(&all_constraints(&mesh, &view), f64::from);
        // The relation of any subset of a Delaunay mesh is acyclic.
        assert_eq!(exact.1, 0);
        let faces = face_constraints(&mesh, &view);
        let orders = [
            exact.0,
            kahn(&faces, depth).0,
            kahn(&faces, |c| -depth(c)).0,
        ];
        for (k, order) in orders.iter().enumerate() {
            let opts = VerifyOptions {
                rays: 100,
                ..VerifyOptions::default()
            };
            let b = verify_mesh(&mesh, order, &view, &opts).expect("valid input");
            let all = VerifyOptions {
                pairs: OverlapPairs::All,
                ..opts
            };
            let a = verify_mesh(&mesh, order, &view, &all).expect("valid input");
            assert_eq!(
                b.ok(),
                a.ok(),
                "{view:?} {k}: {:?} / {:?}",
                b.violation,
                a.violation
            );
            assert!(a.candidate_pairs >= b.candidate_pairs);
            if k == 0 {
                assert!(a.ok(), "{view:?}: {:?}", a.violation);
            }
            outcomes[usize::from(a.ok())] += 1;
        }
    }
    // Wrong face-only orders occur: the mesh needs the pairs beyond the faces.
    assert!(outcomes[0] > 0, "{outcomes:?}");
}
