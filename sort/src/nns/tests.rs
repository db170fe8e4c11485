use super::*;
use proptest::prelude::*;
use tetvis_mesh::delaunay::{triangulate, Options};
use tetvis_mesh::random::samples;
use tetvis_mesh::tet_volume;

type Tet = [[f64; 3]; 4];

use tetvis_mesh::random::Uniform as Rng;

/// The cells an order refers to, with their input cell.
fn ordered_cells(mesh: &TetMesh, order: &Order) -> (Vec<Tet>, Vec<u32>) {
    let (m, parent): (&TetMesh, Vec<u32>) = match &order.split {
        Some(s) => (&s.mesh, s.parent.clone()),
        None => (mesh, (0..mesh.num_cells() as u32).collect()),
    };
    let mut seen = vec![false; m.num_cells()];
    let mut cells = Vec::new();
    let mut par = Vec::new();
    for &c in &order.cells {
        assert!(!seen[c as usize], "cell {c} twice");
        seen[c as usize] = true;
        cells.push(m.cell_points(tetvis_mesh::CellId(c)));
        par.push(parent[c as usize]);
    }
    assert!(seen.iter().all(|&s| s), "the order misses cells");
    (cells, par)
}

/// Exact check of a back-to-front order: no cell is in front of a later one. Returns the
/// intersecting pairs.
fn exact_check(view: &View, cells: &[Tet]) -> Vec<(usize, usize)> {
    let mut inter = Vec::new();
    for i in 0..cells.len() {
        for j in i + 1..cells.len() {
            match occlusion(view, &cells[i], &cells[j]) {
                Occlusion::FirstInFront => {
                    panic!("{i} is drawn before {j} but hides part of it")
                }
                Occlusion::Intersecting => inter.push((i, j)),
                _ => {}
            }
        }
    }
    inter
}

/// Brute-force float ray test: rays through random interior points of every cell; along
/// each, cells met one after the other must be drawn farthest first. Returns the number
/// of ordered pairs seen on rays.
fn ray_check(view: &View, cells: &[Tet], per_cell: usize) -> usize {
    let mut rng = Rng::new(99);
    let mut seen = 0;
    for c in cells {
        for _ in 0..per_cell {
            let mut w = [
                rng.next_f64(),
                rng.next_f64(),
                rng.next_f64(),
                rng.next_f64(),
            ];
            let sum: f64 = w.iter().sum();
            w.iter_mut().for_each(|x| *x /= sum);
            let mut pt = [0.0; 3];
            for (i, p) in c.iter().enumerate() {
                for k in 0..3 {
                    pt[k] += w[i] * p[k];
                }
            }
            let (o, r, t_min) = match view {
                View::Perspective { eye } => (*eye, sub(pt, *eye), 0.0),
                View::Orthographic { direction } => (pt, *direction, f64::NEG_INFINITY),
            };
            let mut hits = Vec::new();
            for (idx, t) in cells.iter().enumerate() {
                let (mut t0, mut t1) = (t_min, f64::INFINITY);
                for f in 0..4 {
                    let h = face_plane(t, f);
                    let n = cross(sub(h[1], h[0]), sub(h[2], h[0]));
                    let num = dot(n, sub(o, h[0]));
                    let den = dot(n, r);
                    if den == 0.0 {
                        if num > 0.0 {
                            t1 = f64::NEG_INFINITY;
                        }
                    } else if den > 0.0 {
                        t1 = t1.min(-num / den);
                    } else {
                        t0 = t0.max(-num / den);
                    }
                }
                if t1 - t0 > 1e-7 {
                    hits.push((idx, t0, t1));
                }
            }
            for a in &hits {
                for b in &hits {
                    // a entirely nearer than b: a must be drawn after b.
                    if a.2 <= b.1 + 1e-9 && a.0 != b.0 {
                        assert!(
                            a.0 > b.0,
                            "ray through {pt:?}: cell {} (near) is drawn before {} (far)",
                            a.0,
                            b.0
                        );
                        seen += 1;
                    }
                }
            }
        }
    }
    seen
}

/// Three long thin tetrahedra, the sides of a triangle extended past its corners, each
/// rising along its length: seen from above, each lies over the next.
pub(super) fn sticks() -> TetMesh {
    let c = [[0.0, 0.0], [2.0, 0.0], [1.0, 3f64.sqrt()]];
    let (ext, w) = (0.5, 0.08);
    let mut pts = Vec::new();
    let mut cells = Vec::new();
    for k in 0..3 {
        let (a, b) = (c[k], c[(k + 1) % 3]);
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let d = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
        let perp = [-d[1], d[0]];
        let s = [a[0] - ext * d[0], a[1] - ext * d[1]];
        let e = [b[0] + ext * d[0], b[1] + ext * d[1]];
        let base = pts.len() as u32;
        pts.push([s[0] + w * perp[0], s[1] + w * perp[1], 0.0]);
        pts.push([s[0] - w * perp[0], s[1] - w * perp[1], 0.0]);
        pts.push([e[0], e[1], 1.0 - w]);
        pts.push([e[0], e[1], 1.0 + w]);
        cells.push([base, base + 1, base + 2, base + 3]);
    }
    TetMesh::new(pts, cells).expect("sticks")
}

fn cells_of(m: &TetMesh) -> Vec<Tet> {
    (0..m.num_cells())
        .map(|i| m.cell_points(tetvis_mesh::CellId(i as u32)))
        .collect()
}

#[test]
fn the_three_sticks_are_cut_and_ordered() {
    let m = sticks();
    let views = [
        View::Orthographic {
            direction: [0.0, 0.0, -1.0],
        },
        View::Orthographic {
            direction: [0.05, -0.03, -1.0],
        },
        View::Perspective {
            eye: [1.0, 0.6, 10.0],
        },
        View::Perspective {
            eye: [0.7, 0.4, 4.0],
        },
    ];
    let c = cells_of(&m);
    for view in views {
        // A real cycle: 0 over 1, 1 over 2, 2 over 0.
        for k in 0..3 {
            assert_eq!(
                occlusion(&view, &c[k], &c[(k + 1) % 3]),
                Occlusion::FirstInFront,
                "{view:?} {k}"
            );
        }
        let (order, res) = nns_mesh(&m, &view, &NnsOptions::default()).expect("nns");
        assert!(res.splits >= 1, "{view:?}: {res:?}");
        assert_eq!(res.unordered_pairs, 0);
        let split = order.split.as_ref().expect("a split mesh");
        assert_eq!(res.order.len(), split.mesh.num_cells());
        let (cells, _) = ordered_cells(&m, &order);
        assert!(exact_check(&view, &cells).is_empty());
        assert!(ray_check(&view, &cells, 200) > 0);
        // The crate's verifier agrees (every pair, and sampled rays).
        let opts = crate::verify::VerifyOptions {
            pairs: crate::verify::OverlapPairs::All,
            ..Default::default()
        };
        let v =
            crate::verify::verify_mesh(&split.mesh, &order.cells, &view, &opts).expect("verify");
        assert!(v.ok(), "{:?}", v.violation);
        // The pieces fill the sticks.
        let vol: f64 = cells.iter().map(|t| tet_volume(*t)).sum();
        let want: f64 = c.iter().map(|t| tet_volume(*t)).sum();
        assert!((vol - want).abs() < 1e-12 * want);
    }
}

#[test]
fn the_split_limit_is_an_error() {
    let m = sticks();
    let view = View::Orthographic {
        direction: [0.0, 0.0, -1.0],
    };
    let opts = NnsOptions {
        max_splits: 0,
        ..NnsOptions::default()
    };
    assert!(matches!(
        nns_mesh(&m, &view, &opts),
        Err(SortError::Unresolved { .. })
    ));
}

#[test]
fn bad_input_is_named() {
    let m = sticks();
    let view = View::Perspective {
        eye: [0.0, 0.0, 5.0],
    };
    let mut sp = Splitter::new(&m);
    let o = NnsOptions::default();
    assert!(matches!(
        nns(&mut sp, &[0, 1, 0], &view, &o),
        Err(SortError::BadOrder { .. })
    ));
    assert!(matches!(
        nns(&mut sp, &[7], &view, &o),
        Err(SortError::BadOrder { .. })
    ));
    let bad = View::Orthographic {
        direction: [0.0; 3],
    };
    assert!(matches!(
        nns(&mut sp, &[0], &bad, &o),
        Err(SortError::BadView { .. })
    ));
    let r = nns(&mut sp, &[], &view, &o).expect("empty");
    assert!(r.order.is_empty());
}

fn delaunay(n: usize, seed: u64) -> TetMesh {
    triangulate(&samples::uniform(n, seed), &Options::DEFAULT)
        .expect("triangulate")
        .mesh
}

#[test]
fn delaunay_meshes_need_no_split() {
    let m = delaunay(60, 4);
    let mut rng = Rng::new(5);
    for k in 0..8 {
        let p = [rng.next_f64(), rng.next_f64(), rng.next_f64()];
        let view = match k % 4 {
            0 => View::Orthographic {
                direction: [p[0] - 0.5, p[1] - 0.5, p[2] - 0.5],
            },
            1 => View::Perspective { eye: p },
            _ => View::Perspective {
                eye: [4.0 * p[0] - 1.5, 4.0 * p[1] - 1.5, 4.0 * p[2] - 1.5],
            },
        };
        let (order, res) = nns_mesh(&m, &view, &NnsOptions::default()).expect("nns");
        assert_eq!(res.splits, 0, "{view:?}");
        assert_eq!(res.unordered_pairs, 0);
        assert!(order.split.is_none());
        let (cells, _) = ordered_cells(&m, &order);
        assert!(exact_check(&view, &cells).is_empty());
        if k < 2 {
            ray_check(&view, &cells, 3);
        }
        let v = crate::verify::verify_mesh(&m, &order.cells, &view, &Default::default())
            .expect("verify");
        assert!(v.ok(), "{:?}", v.violation);
        // Front to back is the reverse.
        let opts = NnsOptions {
            direction: Direction::FrontToBack,
            ..NnsOptions::default()
        };
        let (rev, _) = nns_mesh(&m, &view, &opts).expect("nns");
        let mut back = rev.cells.clone();
        back.reverse();
        assert_eq!(back, order.cells);
        assert_eq!(rev.direction, Direction::FrontToBack);
    }
}

#[test]
fn non_convex_meshes_with_holes_need_no_split() {
    // A Delaunay mesh with a hole in the middle and a notch: a subset of an acyclic
    // complex is acyclic, but the gaps make face-adjacency orders wrong.
    let full = delaunay(120, 8);
    let keep: Vec<[u32; 4]> = full
        .cells()
        .iter()
        .filter(|c| {
            let x = c.map(|v| full.points()[v as usize]);
            let g: [f64; 3] = std::array::from_fn(|k| x.iter().map(|p| p[k]).sum::<f64>() / 4.0);
            let r2 = (g[0] - 0.5).powi(2) + (g[1] - 0.5).powi(2) + (g[2] - 0.5).powi(2);
            r2 > 0.06 && !(g[0] > 0.65 && g[1] > 0.65)
        })
        .copied()
        .collect();
    let m = TetMesh::new(full.points().to_vec(), keep).expect("mesh");
    for view in [
        View::Perspective {
            eye: [0.5, 0.5, 0.5],
        },
        View::Perspective {
            eye: [1.6, 1.5, 0.4],
        },
        View::Orthographic {
            direction: [-1.0, -1.0, 0.1],
        },
    ] {
        let (order, res) = nns_mesh(&m, &view, &NnsOptions::default()).expect("nns");
        assert_eq!((res.splits, res.unordered_pairs), (0, 0), "{view:?}");
        let v = crate::verify::verify_mesh(&m, &order.cells, &view, &Default::default())
            .expect("verify");
        assert!(v.ok(), "{view:?}: {:?}", v.violation);
        let (cells, _) = ordered_cells(&m, &order);
        assert!(exact_check(&view, &cells).is_empty());
    }
}

/// The pieces (input cell, tetrahedron) have the volume of their input cells, up to the
/// rounding of the cut vertices: each is within half an ulp of its exact point, which
/// moves a piece's volume by at most about `ulp · area` per face, so the bound is
/// absolute in the cell's size (`2 · pieces · ε · |x|max · diam²`), not relative to its
/// volume; a sliver of volume 1e-6 in a unit box misses by a few 1e-12 of its volume.
fn assert_fills(m: &TetMesh, pieces: &[(u32, Tet)]) {
    let mut vol = vec![0.0; m.num_cells()];
    let mut count = vec![0usize; m.num_cells()];
    for (p, t) in pieces {
        vol[*p as usize] += tet_volume(*t);
        count[*p as usize] += 1;
    }
    for (i, v) in vol.iter().enumerate() {
        let id = tetvis_mesh::CellId(i as u32);
        let want = m.cell_volume(id);
        let x = m.cell_points(id);
        let big = x.iter().flatten().fold(0.0f64, |a, c| a.max(c.abs()));
        let diam2 = (0..4)
            .flat_map(|a| (0..4).map(move |b| (a, b)))
            .map(|(a, b)| (0..3).map(|k| (x[a][k] - x[b][k]).powi(2)).sum::<f64>())
            .fold(0.0f64, f64::max);
        let tol = 1e-12 * want + 2.0 * f64::EPSILON * count[i] as f64 * big * diam2;
        assert!(
            (v - want).abs() <= tol,
            "cell {i}: {v} vs {want} (tolerance {tol})"
        );
    }
}

/// `a` and every cell-or-piece it was cut from.
fn lineage(sp: &Splitter, a: u32) -> Vec<u32> {
    std::iter::successors(Some(a), |&x| sp.cut_from(x)).collect()
}

/// Checks an NNS result on overlapping cells: a permutation of the pieces; an exact
/// back-to-front order except for pairs cut from a pair the sort reported unordered;
/// reported pairs that are pieces of two input cells, each inside the other input cell
/// (the space the two share, which no order can draw right); pieces that fill their
/// input cells.
fn check_overlapping(m: &TetMesh, view: &View) -> NnsResult {
    let mut sp = Splitter::new(m);
    let ids: Vec<u32> = (0..m.num_cells() as u32).collect();
    let res = nns(&mut sp, &ids, view, &NnsOptions::default()).expect("nns");
    let live: Vec<u32> = (0..sp.num_ids() as u32)
        .filter(|&i| sp.is_live(i))
        .collect();
    let mut sorted = res.order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, live, "the order is not a permutation of the pieces");
    assert_eq!(res.unordered.len(), res.unordered_pairs);
    let reported: HashSet<[u32; 2]> = res.unordered.iter().copied().collect();
    for &[x, y] in &res.unordered {
        let (rx, ry) = (sp.parent(x), sp.parent(y));
        assert_ne!(
            rx, ry,
            "pieces {x} and {y} of one cell are reported unordered"
        );
        assert!(
            inside_of(&sp, x, &sp.cell(x), &sp.cell(ry))
                && inside_of(&sp, y, &sp.cell(y), &sp.cell(rx)),
            "{x} ({rx}) and {y} ({ry}) are reported unordered and not in the common space"
        );
    }
    for (i, &a) in res.order.iter().enumerate() {
        for &b in &res.order[i + 1..] {
            let (xa, xb) = (sp.cell(a), sp.cell(b));
            let rel = occlusion(view, &xa, &xb);
            if !matches!(rel, Occlusion::FirstInFront | Occlusion::Intersecting) {
                continue;
            }
            // A poke of a few ulps across the plane a vertex was made on is no order
            // constraint.
            if ideally_separated(view, &sp, a, b) == Some(false) {
                continue;
            }
            let (la, lb) = (lineage(&sp, a), lineage(&sp, b));
            let reported = la.iter().any(|&x| {
                lb.iter()
                    .any(|&y| reported.contains(&[x, y]) || reported.contains(&[y, x]))
            });
            assert!(
                reported,
                "{a} and {b} are {rel:?}, drawn in that order, unreported"
            );
        }
    }
    let pieces: Vec<(u32, Tet)> = res
        .order
        .iter()
        .map(|&id| (sp.parent(id), sp.cell(id)))
        .collect();
    assert_fills(m, &pieces);
    res
}

#[test]
fn interpenetrating_tets_are_split_until_separable() {
    let pts = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.3, 0.2, 0.25],
        [1.3, 0.35, 0.1],
        [0.2, 1.4, 0.3],
        [0.25, 0.3, 1.2],
    ];
    let m = TetMesh::new(pts, vec![[0, 1, 2, 3], [4, 5, 6, 7]]).expect("mesh");
    let c = cells_of(&m);
    for view in [
        View::Perspective {
            eye: [2.0, 3.0, 4.0],
        },
        View::Orthographic {
            direction: [-0.2, 0.1, -1.0],
        },
    ] {
        assert_eq!(occlusion(&view, &c[0], &c[1]), Occlusion::Intersecting);
        let res = check_overlapping(&m, &view);
        assert!(res.splits >= 2, "{res:?}");
        assert!(res.order.len() > 2);
    }
}

#[test]
fn results_are_deterministic() {
    let m = sticks();
    let view = View::Perspective {
        eye: [1.0, 0.6, 10.0],
    };
    let (a, ra) = nns_mesh(&m, &view, &NnsOptions::default()).expect("nns");
    let (b, rb) = nns_mesh(&m, &view, &NnsOptions::default()).expect("nns");
    assert_eq!(ra, rb);
    assert_eq!(a.cells, b.cells);
    let (sa, sb) = (a.split.expect("split"), b.split.expect("split"));
    assert_eq!(sa.mesh.points(), sb.mesh.points());
    assert_eq!(sa.mesh.cells(), sb.mesh.cells());
    assert_eq!(sa.parent, sb.parent);
}

fn arb_view() -> impl Strategy<Value = View> {
    prop_oneof![
        prop::array::uniform3(-1.0f64..1.0)
            .prop_filter("nonzero", |d| d.iter().any(|&x| x.abs() > 1e-3))
            .prop_map(|direction| View::Orthographic { direction }),
        prop::array::uniform3(-2.0f64..3.0).prop_map(|eye| View::Perspective { eye }),
    ]
}

/// Tetrahedra of size about 0.5 in the unit cube: they often overlap.
fn arb_small_tet() -> impl Strategy<Value = Tet> {
    (
        prop::array::uniform3(0.2f64..0.8),
        prop::array::uniform4(prop::array::uniform3(-0.3f64..0.3)),
    )
        .prop_map(|(c, d)| d.map(|v| [c[0] + v[0], c[1] + v[1], c[2] + v[2]]))
}

/// A long thin tetrahedron: an edge across each end of a segment, the two edges
/// perpendicular to each other and to the segment.
fn stick(c: [f64; 3], theta: f64, tilt: f64, len: f64, w: f64) -> Tet {
    let d = [
        theta.cos() * tilt.cos(),
        theta.sin() * tilt.cos(),
        tilt.sin(),
    ];
    let p1 = [-theta.sin(), theta.cos(), 0.0];
    let p2 = cross(d, p1);
    let at = |s: f64, p: [f64; 3], k: f64| {
        [
            c[0] + s * d[0] + k * p[0],
            c[1] + s * d[1] + k * p[1],
            c[2] + s * d[2] + k * p[2],
        ]
    };
    [
        at(-len / 2.0, p1, w),
        at(-len / 2.0, p1, -w),
        at(len / 2.0, p2, w),
        at(len / 2.0, p2, -w),
    ]
}

fn arb_stick() -> impl Strategy<Value = Tet> {
    (
        prop::array::uniform3(0.0f64..1.0),
        0.0f64..std::f64::consts::TAU,
        -0.6f64..0.6,
        0.6f64..1.2,
        0.01f64..0.08,
    )
        .prop_map(|(c, theta, tilt, len, w)| stick(c, theta, tilt, len, w))
}

/// A mesh of the given cells, dropping flat ones and (with `disjoint`) those whose
/// interior meets an earlier one's.
fn soup(tets: &[Tet], disjoint: bool) -> TetMesh {
    let probe = View::Orthographic {
        direction: [0.0, 0.0, -1.0],
    };
    let mut kept: Vec<Tet> = Vec::new();
    for t in tets {
        if orient3d(t[0], t[1], t[2], t[3]) == Orientation::Zero {
            continue;
        }
        if disjoint
            && kept
                .iter()
                .any(|k| occlusion(&probe, k, t) == Occlusion::Intersecting)
        {
            continue;
        }
        kept.push(*t);
    }
    let pts: Vec<[f64; 3]> = kept.iter().flatten().copied().collect();
    let cells = (0..kept.len() as u32)
        .map(|i| [4 * i, 4 * i + 1, 4 * i + 2, 4 * i + 3])
        .collect();
    TetMesh::new(pts, cells).expect("mesh")
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn random_sticks_are_ordered_exactly(
        tets in prop::collection::vec(arb_stick(), 2..10),
        view in arb_view(),
    ) {
        let m = soup(&tets, true);
        let (order, res) = nns_mesh(&m, &view, &NnsOptions::default()).expect("nns");
        prop_assert_eq!(res.unordered_pairs, 0);
        let (cells, parent) = ordered_cells(&m, &order);
        prop_assert!(exact_check(&view, &cells).is_empty());
        let sorted = order.split.as_ref().map_or(&m, |s| &s.mesh);
        let opts = crate::verify::VerifyOptions {
            pairs: crate::verify::OverlapPairs::All,
            rays: 200,
            ..Default::default()
        };
        let v = crate::verify::verify_mesh(sorted, &order.cells, &view, &opts)
            .expect("verify");
        prop_assert!(v.ok(), "{:?}", v.violation);
        let pieces: Vec<(u32, Tet)> = parent.iter().copied().zip(cells).collect();
        assert_fills(&m, &pieces);
    }

}

/// Cases the random test below once failed on (shrunk): a sliver whose pieces miss its
/// volume by a few 1e-12 of it; pieces that two face planes separate, each plane with a
/// different one in front (they only touch without rounding, and the stored pieces
/// overlap by a poke); pieces of unordered co-located pairs cut further.
#[test]
fn former_failures_of_random_intersecting_tets() {
    let cases: [(Vec<Tet>, View); 3] = [
        (
            vec![
                [
                    [0.8495473836959636, -0.08431879550630278, 0.5494337320343762],
                    [0.8082566603085493, 0.1154886596419592, 0.6696290412917867],
                    [
                        0.4107232808139724,
                        -0.02538440419083235,
                        0.32250853797386303,
                    ],
                    [0.3683548324126155, 0.48726212624781623, 0.6697164736650947],
                ],
                [
                    [
                        0.26639487127989536,
                        0.07171981776896769,
                        0.35645056267594727,
                    ],
                    [0.5535590030929154, 0.2, 0.2],
                    [
                        0.5535590030929154,
                        -0.07785267041831812,
                        0.39370514162794845,
                    ],
                    [0.5535590030929154, 0.2, -0.0709542456878628],
                ],
            ],
            View::Orthographic {
                direction: [0.0, 0.0, -0.7437238308711513],
            },
        ),
        (
            vec![
                [
                    [0.5930225574015513, 0.22451635561475758, 0.757252792895042],
                    [0.5006149432253486, -0.07386474500018347, 0.5281781460803527],
                    [0.40651315529598686, 0.22451635561475758, 0.8457687861211107],
                    [0.7977775549508987, 0.4944563647143791, 0.7105544458660232],
                ],
                [
                    [0.6710314544350334, 0.17087608501067478, 0.6417596281616701],
                    [0.7731094430918362, 0.36957536234796834, 0.6161550180599347],
                    [0.6044389222127879, 0.2919343389233903, 0.7720521118427803],
                    [0.6258225331698322, 0.6066953648909476, 0.5362202874421679],
                ],
                [
                    [0.6206893209067513, 0.27638581978327087, 0.41775075122861466],
                    [0.6748651137821413, 0.21506397510313746, 0.8047786569148232],
                    [0.6748651137821413, 0.4459314111720998, 0.543542323918336],
                    [0.6748651137821413, 0.5988927700413921, 0.7929672384872146],
                ],
            ],
            View::Orthographic {
                direction: [-0.7107075823162297, 0.0, 0.0],
            },
        ),
        (
            vec![
                [
                    [0.5006149432253486, 0.22451635561475758, 0.757252792895042],
                    [0.5006149432253486, -0.07386474500018347, 0.5281781460803527],
                    [0.5006149432253486, 0.22451635561475758, 0.8457687861211107],
                    [0.7977775549508987, 0.4944563647143791, 0.7105544458660232],
                ],
                [
                    [0.48461777572450937, 0.37674433582628847, 0.6417596281616701],
                    [0.7731094430918362, 0.37674433582628847, 0.6417596281616701],
                    [0.6044389222127879, 0.2919343389233903, 0.7720521118427803],
                    [0.48461777572450937, 0.37674433582628847, 0.5362202874421679],
                ],
                [
                    [0.6748651137821413, 0.4459314111720998, 0.543542323918336],
                    [0.6748651137821413, 0.21506397510313746, 0.8047786569148232],
                    [0.6748651137821413, 0.4459314111720998, 0.690989993108635],
                    [0.901262223973964, 0.4459314111720998, 0.543542323918336],
                ],
            ],
            View::Orthographic {
                direction: [0.0, 0.0, -0.3467174282080528],
            },
        ),
    ];
    for (tets, view) in &cases {
        check_overlapping(&soup(tets, false), view);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn random_intersecting_tets_are_separated(
        tets in prop::collection::vec(arb_small_tet(), 2..4),
        view in arb_view(),
    ) {
        let m = soup(&tets, false);
        check_overlapping(&m, &view);
    }
}
