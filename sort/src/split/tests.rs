use super::*;
use tetvis_mesh::delaunay::{triangulate, Options};
use tetvis_mesh::random::samples;
use tetvis_mesh::tet_volume;

type Tet = [[f64; 3]; 4];

use tetvis_mesh::random::Uniform as Rng;

fn pt(r: &mut Rng) -> [f64; 3] {
    [r.next_f64(), r.next_f64(), r.next_f64()]
}

fn one_tet(t: Tet) -> TetMesh {
    TetMesh::new(t.to_vec(), vec![[0, 1, 2, 3]]).expect("a tetrahedron")
}

/// Barycentric coordinates of x in t (floating point).
fn bary(t: &Tet, x: [f64; 3]) -> [f64; 4] {
    let v = tet_volume(*t);
    let mut b = [0.0; 4];
    for i in 0..4 {
        let mut u = *t;
        u[i] = x;
        b[i] = tet_volume(u) / v;
    }
    b
}

/// Checks the pieces of `parent` (the ids `neg` and `pos` of splitter `s`): positive,
/// on their closed side (original vertices exactly, `keep` side exactly), inside the
/// closed parent (exactly), same total volume, and covering sample points exactly once.
fn check_pieces(s: &Splitter, parent: &Tet, plane: &Plane, neg: &[u32], pos: &[u32], keep: i8) {
    let [a, b, c] = *plane;
    let mut vol = 0.0;
    for (side, ids) in [(-1i8, neg), (1, pos)] {
        for &id in ids {
            let t = s.cell(id);
            assert_eq!(orient3d(t[0], t[1], t[2], t[3]), Orientation::Positive);
            vol += tet_volume(t);
            for (k, &p) in t.iter().enumerate() {
                let sp = sign(orient3d(a, b, c, p));
                let original = (s.vertices(id)[k] as usize) < s.mesh().num_points();
                if original || side == keep {
                    assert!(
                        sp == 0 || sp == side,
                        "vertex {p:?} on side {sp}, not {side}"
                    );
                }
                for f in FACE_VERTICES {
                    assert_ne!(
                        orient3d(parent[f[0]], parent[f[1]], parent[f[2]], p),
                        Orientation::Positive,
                        "vertex {p:?} outside the parent"
                    );
                }
            }
        }
    }
    let pv = tet_volume(*parent);
    assert!((vol - pv).abs() <= 1e-12 * pv, "volume {vol} vs {pv}");
    // Random points of the parent away from its boundary lie in exactly one piece,
    // unless they are near a piece boundary.
    let mut rng = Rng::new(7);
    let all: Vec<u32> = neg.iter().chain(pos).copied().collect();
    for _ in 0..400 {
        let mut w = [
            rng.next_f64(),
            rng.next_f64(),
            rng.next_f64(),
            rng.next_f64(),
        ];
        let sum: f64 = w.iter().sum();
        w.iter_mut().for_each(|x| *x /= sum);
        if w.iter().any(|&x| x < 1e-3) {
            continue;
        }
        let mut x = [0.0; 3];
        for (i, p) in parent.iter().enumerate() {
            for k in 0..3 {
                x[k] += w[i] * p[k];
            }
        }
        let (mut inside, mut near) = (0, false);
        for &id in &all {
            let b = bary(&s.cell(id), x);
            let m = b.iter().copied().fold(f64::INFINITY, f64::min);
            if m > 1e-9 {
                inside += 1;
            } else if m > -1e-9 {
                near = true;
            }
        }
        assert!(
            inside == 1 || (inside == 0 && near),
            "{x:?} in {inside} pieces"
        );
    }
}

fn corner() -> Tet {
    [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ]
}

/// The plane z = h with normal +z (its positive side is above).
fn horizontal(h: f64) -> Plane {
    [[0.0, 0.0, h], [1.0, 0.0, h], [0.0, 1.0, h]]
}

#[test]
fn every_kind_of_cut() {
    let t = corner();
    // (plane, pieces below, pieces above)
    let cases: Vec<(Plane, usize, usize)> = vec![
        (horizontal(0.3), 3, 1),  // 3 | 1: prism below, tet above
        (horizontal(-0.1), 0, 1), // untouched, above
        (horizontal(0.0), 0, 1),  // a face on the plane
        (horizontal(1.0), 1, 0),  // a vertex on the plane
        // x + y = 0.7: 2 | 2 (vertices 0 and 3 below).
        ([[0.7, 0.0, 0.0], [0.0, 0.7, 0.0], [0.7, 0.0, 1.0]], 3, 3),
        // x = y: contains the edge 0–3, splits edge 1–2: 1 | 1.
        ([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 0.0]], 1, 1),
        // x + y = 1 − ... through vertex 3 and crossing edges 0-1, 0-2: pyramid.
        ([[0.5, 0.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 1.0]], 1, 2),
    ];
    for (plane, nb, na) in cases {
        for keep in [
            Orientation::Zero,
            Orientation::Negative,
            Orientation::Positive,
        ] {
            let m = one_tet(t);
            let mut s = Splitter::new(&m);
            let (neg, pos) = s.split_toward(0, plane, keep).expect("split");
            // The orientation of the plane decides which side is which.
            let (below, above) = if orient3d(plane[0], plane[1], plane[2], [0.0, 0.0, 9.0])
                == Orientation::Positive
            {
                (&neg, &pos)
            } else {
                (&pos, &neg)
            };
            let total = below.len() + above.len();
            assert!(
                (below.len(), above.len()) == (nb, na) || (below.len(), above.len()) == (na, nb),
                "{plane:?}: {} below, {} above",
                below.len(),
                above.len()
            );
            assert_eq!(s.is_live(0), total == 1);
            check_pieces(&s, &t, &plane, &neg, &pos, sign(keep));
        }
    }
}

#[test]
fn random_cuts_of_random_tets() {
    let mut rng = Rng::new(11);
    for _ in 0..300 {
        let t: Tet = [pt(&mut rng), pt(&mut rng), pt(&mut rng), pt(&mut rng)];
        if orient3d(t[0], t[1], t[2], t[3]) == Orientation::Zero {
            continue;
        }
        let m = one_tet(t);
        let t = m.cell_points(tetvis_mesh::CellId(0));
        let plane: Plane = [pt(&mut rng), pt(&mut rng), pt(&mut rng)];
        let keep = [
            Orientation::Zero,
            Orientation::Negative,
            Orientation::Positive,
        ][(rng.next_f64() * 3.0) as usize % 3];
        let mut s = Splitter::new(&m);
        let (neg, pos) = s.split_toward(0, plane, keep).expect("split");
        check_pieces(&s, &t, &plane, &neg, &pos, sign(keep));
        // Cut the pieces again, and check against the original parent.
        let plane2: Plane = [pt(&mut rng), pt(&mut rng), pt(&mut rng)];
        let (mut neg2, mut pos2) = (Vec::new(), Vec::new());
        for id in neg.iter().chain(&pos) {
            let (a, b) = s.split(*id, plane2).expect("split");
            neg2.extend(a);
            pos2.extend(b);
        }
        check_pieces(&s, &t, &plane2, &neg2, &pos2, 0);
        assert!(neg2
            .iter()
            .chain(&pos2)
            .all(|&id| s.is_live(id) && s.parent(id) == 0));
    }
}

#[test]
fn a_plane_never_cuts_its_own_points_again() {
    let mut rng = Rng::new(3);
    for _ in 0..100 {
        let t: Tet = [pt(&mut rng), pt(&mut rng), pt(&mut rng), pt(&mut rng)];
        if orient3d(t[0], t[1], t[2], t[3]) == Orientation::Zero {
            continue;
        }
        let m = one_tet(t);
        let mut s = Splitter::new(&m);
        let plane: Plane = [pt(&mut rng), pt(&mut rng), pt(&mut rng)];
        let (neg, pos) = s
            .split_toward(0, plane, Orientation::Positive)
            .expect("split");
        // The same plane, given by its points in another order, finds every piece on one
        // closed side, and leaves it whole.
        let again = [plane[1], plane[2], plane[0]];
        for (side, ids) in [(Orientation::Negative, &neg), (Orientation::Positive, &pos)] {
            for &id in ids {
                let sides = s.sides(id, &again);
                assert!(sides.iter().all(|&o| o == side || o == Orientation::Zero));
                let (a, b) = s.split(id, again).expect("split");
                assert!(s.is_live(id));
                assert_eq!(a.len() + b.len(), 1);
            }
        }
        // Its new points lie on it.
        for id in neg.iter().chain(&pos) {
            for v in s.vertices(*id) {
                if v as usize >= m.num_points() {
                    assert_eq!(s.side(v, &plane), Orientation::Zero);
                    assert!(s.planes_of(v).any(|h| plane_key(h) == plane_key(&plane)));
                }
            }
        }
    }
}

#[test]
fn dead_ids_are_errors() {
    let m = one_tet(corner());
    let mut s = Splitter::new(&m);
    let (a, b) = s.split(0, horizontal(0.5)).expect("split");
    assert_eq!((a.len(), b.len()), (3, 1));
    assert!(matches!(
        s.split(0, horizontal(0.2)),
        Err(SortError::BadOrder { .. })
    ));
    assert!(matches!(
        s.split(99, horizontal(0.2)),
        Err(SortError::BadOrder { .. })
    ));
    assert_eq!(s.splits(), 1);
    assert_eq!(s.cell(0), corner());
}

/// A Delaunay mesh with the point field f = g·x + c and a cell field = the cell index.
fn linear_mesh(n: usize, seed: u64) -> (TetMesh, [f64; 3], f64) {
    let pts = samples::uniform(n, seed);
    let mut m = triangulate(&pts, &Options::DEFAULT)
        .expect("triangulate")
        .mesh;
    let g = [0.7, -1.3, 2.1];
    let c = 0.25;
    let f: Vec<f32> = m.points().iter().map(|p| (dot(g, *p) + c) as f32).collect();
    m.insert_point_field(Field::scalar("f", f).expect("field"))
        .expect("insert");
    let v: Vec<f32> = m
        .points()
        .iter()
        .flat_map(|p| [p[0] as f32, p[1] as f32, p[2] as f32])
        .collect();
    m.insert_point_field(Field::new("x", 3, v).expect("field"))
        .expect("insert");
    let id: Vec<f32> = (0..m.num_cells()).map(|i| i as f32).collect();
    m.insert_cell_field(Field::scalar("id", id).expect("field"))
        .expect("insert");
    (m, g, c)
}

#[test]
fn fields_are_carried_and_pieces_never_overlap() {
    let (m, g, c) = linear_mesh(50, 3);
    let mut s = Splitter::new(&m);
    // Cut every cell by one plane, then every live piece by a second one.
    let p1: Plane = [[0.5, 0.0, 0.0], [0.4, 1.0, 0.1], [0.6, 0.2, 1.0]];
    let p2: Plane = [[0.0, 0.3, 0.0], [1.0, 0.6, 0.0], [0.0, 0.5, 1.0]];
    for plane in [p1, p2] {
        for id in 0..s.num_ids() as u32 {
            if s.is_live(id) {
                s.split(id, plane).expect("split");
            }
        }
    }
    assert!(s.splits() > 20);
    let live: Vec<u32> = (0..s.num_ids() as u32).filter(|&i| s.is_live(i)).collect();
    let (sm, map) = s.finish().expect("finish");
    let out = &sm.mesh;
    assert_eq!(out.num_cells(), live.len());
    assert_eq!(map.iter().filter(|&&i| i != u32::MAX).count(), live.len());
    // Live ids in order get 0, 1, 2, ...
    for (k, &id) in live.iter().enumerate() {
        assert_eq!(map[id as usize], k as u32);
    }
    assert_eq!(out.num_reoriented(), 0);
    assert!(out.degenerate_cells().is_empty());
    let report = out.validate();
    assert!(report.is_valid(), "{}", report.summary());
    // The volume is the input's, and no two cells overlap (exactly): pieces stay in
    // their cells, and cells of different parents never share a point that lies
    // outside one of them.
    let vol = |mm: &TetMesh| {
        (0..mm.num_cells())
            .map(|i| mm.cell_volume(tetvis_mesh::CellId(i as u32)))
            .sum::<f64>()
    };
    assert!((vol(out) - vol(&m)).abs() < 1e-12 * vol(&m));
    let view = crate::View::Orthographic {
        direction: [0.3, -0.2, 1.0],
    };
    let cells: Vec<Tet> = (0..out.num_cells())
        .map(|i| out.cell_points(tetvis_mesh::CellId(i as u32)))
        .collect();
    for i in 0..cells.len() {
        for j in i + 1..cells.len() {
            assert_ne!(
                crate::occlusion::occlusion(&view, &cells[i], &cells[j]),
                crate::occlusion::Occlusion::Intersecting,
                "cells {i} and {j} overlap"
            );
        }
    }
    // The linear field is reproduced at every point, new ones included.
    let f = out.point_data().get("f").expect("f");
    let xf = out.point_data().get("x").expect("x");
    assert!(out.num_points() > m.num_points());
    for (i, p) in out.points().iter().enumerate() {
        let want = dot(g, *p) + c;
        assert!(
            (f.scalar_at(i) - want).abs() < 1e-6,
            "{i}: {} vs {want}",
            f.scalar_at(i)
        );
        let xv = xf.vector_at(i);
        for k in 0..3 {
            assert!((xv[k] - p[k]).abs() < 1e-6);
        }
    }
    // Cell fields follow the parent.
    let id = out.cell_data().get("id").expect("id");
    for (k, &p) in sm.parent.iter().enumerate() {
        assert_eq!(id.scalar_at(k), f64::from(p as f32));
    }
}

#[test]
fn no_split_gives_the_input() {
    let (m, _, _) = linear_mesh(30, 5);
    let s = Splitter::new(&m);
    let (sm, map) = s.finish().expect("finish");
    assert_eq!(sm.mesh.cells(), m.cells());
    assert_eq!(sm.mesh.points(), m.points());
    assert_eq!(map, (0..m.num_cells() as u32).collect::<Vec<_>>());
}

#[test]
fn prisms_are_split_consistently() {
    // Every labelling of one prism gives three positive tetrahedra filling it.
    // A frustum of a tetrahedron (planar quadrilaterals), as cuts make.
    let apex = [0.2, 0.3, 2.0];
    let bottom = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let top = bottom.map(|b| lerp(b, apex, 0.4));
    let pts = [bottom[0], bottom[1], bottom[2], top[0], top[1], top[2]];
    let mut ids = [0u32, 1, 2, 3, 4, 5];
    for rot in 0..720 {
        // A permutation of the ids (the labels stay with the geometry).
        let mut k = rot;
        let mut pool: Vec<u32> = (0..6).collect();
        for slot in &mut ids {
            let n = pool.len();
            *slot = pool.remove(k % n);
            k /= n;
        }
        let at = |id: u32| pts[ids.iter().position(|&x| x == id).unwrap_or(0)];
        let tets = prism_tets(ids);
        let mut vol = 0.0;
        for t in tets {
            let c = t.map(at);
            assert_eq!(orient3d(c[0], c[1], c[2], c[3]), Orientation::Positive);
            vol += tet_volume(c);
        }
        // Prism volume by a fixed decomposition.
        let want = tet_volume([pts[0], pts[1], pts[2], pts[5]])
            + tet_volume([pts[0], pts[1], pts[5], pts[4]])
            + tet_volume([pts[0], pts[4], pts[5], pts[3]]);
        assert!((vol - want).abs() < 1e-12);
    }
}
