use super::*;
use crate::verify::geom::{self, Tet};
use proptest::prelude::*;
use tetvis_mesh::random::Uniform;
use tetvis_mesh::vector;

fn persp(e: [f64; 3]) -> View {
    View::Perspective { eye: e }
}
fn ortho(d: [f64; 3]) -> View {
    View::Orthographic { direction: d }
}

/// The unit corner tetrahedron scaled by `s` and moved to `o`.
fn corner(o: [f64; 3], s: f64) -> Tet {
    [
        o,
        [o[0] + s, o[1], o[2]],
        [o[0], o[1] + s, o[2]],
        [o[0], o[1], o[2] + s],
    ]
}

/// Checks `occlusion(a, b)` against `want`, for every vertex order of either cell
/// tried (all 24 of `a`, a few of `b`) and for the swapped pair.
fn check(view: &View, a: &Tet, b: &Tet, want: Occlusion) {
    let perms = permutations();
    for pa in &perms {
        let a2 = pa.map(|i| a[i]);
        for pb in perms.iter().step_by(5) {
            let b2 = pb.map(|i| b[i]);
            assert_eq!(occlusion(view, &a2, &b2), want, "{view:?} {a2:?} {b2:?}");
            assert_eq!(occlusion(view, &b2, &a2), want.swapped());
        }
    }
}

fn permutations() -> Vec<[usize; 4]> {
    let mut v = Vec::new();
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..4 {
                for l in 0..4 {
                    let p = [i, j, k, l];
                    let mut seen = [false; 4];
                    p.iter().for_each(|&x| seen[x] = true);
                    if seen.iter().all(|&x| x) {
                        v.push(p);
                    }
                }
            }
        }
    }
    v
}

#[test]
fn tables_are_complete() {
    assert_eq!(RANK3.iter().filter(|&&r| r != u8::MAX).count(), 56);
    assert_eq!(RANK4.iter().filter(|&&r| r != u8::MAX).count(), 70);
    let mut t = TRIPLES.to_vec();
    t.sort_unstable();
    t.dedup();
    assert_eq!(t.len(), 56);
    let mut p = PAIRS.to_vec();
    p.sort_unstable();
    p.dedup();
    assert_eq!(p.len(), 28);
}

/// Runs [`check`] on each (view, a, b, expected) row.
fn check_all(rows: &[(View, Tet, Tet, Occlusion)]) {
    for (view, a, b, want) in rows {
        check(view, a, b, *want);
    }
}

use Occlusion::{Disjoint, FirstInFront, Intersecting, SecondInFront};

#[test]
fn stacked_tets() {
    let low = corner([0.0, 0.0, 0.0], 1.0);
    let high = corner([0.0, 0.0, 2.0], 1.0);
    check_all(&[
        (persp([0.2, 0.2, 10.0]), low, high, SecondInFront),
        (persp([0.2, 0.2, -10.0]), low, high, FirstInFront),
        (ortho([0.0, 0.0, -1.0]), low, high, SecondInFront),
        (ortho([0.01, 0.0, 1.0]), low, high, FirstInFront),
        // Seen from the side they do not overlap.
        (ortho([1.0, 0.0, 0.0]), low, high, Disjoint),
        (persp([10.0, 0.2, 1.5]), low, high, Disjoint),
    ]);
}

#[test]
fn side_by_side_tets_are_disjoint() {
    let a = corner([0.0, 0.0, 0.0], 1.0);
    let b = corner([3.0, 0.0, 0.0], 1.0);
    check_all(&[
        (persp([0.5, 0.5, 10.0]), a, b, Disjoint),
        (ortho([0.0, 0.3, -1.0]), a, b, Disjoint),
        // Looking along x they line up.
        (ortho([1.0, 0.0, 0.0]), a, b, FirstInFront),
        (ortho([-1.0, 0.0, 0.0]), a, b, SecondInFront),
        (persp([-5.0, 0.1, 0.1]), a, b, FirstInFront),
    ]);
}

#[test]
fn nested_projections() {
    // A small tet far behind a big one, its projection inside the big one's.
    let big = corner([-1.0, -1.0, 0.0], 4.0);
    let small = corner([0.0, 0.0, -5.0], 0.3);
    check_all(&[
        (persp([0.1, 0.1, 20.0]), big, small, FirstInFront),
        (ortho([0.0, 0.0, -1.0]), small, big, SecondInFront),
        // From below, the small one is in front.
        (persp([0.1, 0.1, -20.0]), small, big, FirstInFront),
    ]);
}

#[test]
fn interpenetrating_and_identical_tets_intersect() {
    let a = corner([0.0, 0.0, 0.0], 1.0);
    let b = corner([0.1, 0.1, 0.1], 1.0);
    // One strictly inside the other.
    let inner = corner([0.1, 0.1, 0.1], 0.2);
    // Edges crossing through each other (no vertex inside the other cell).
    let x = [
        [-1.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.5],
        [0.0, -1.0, 0.5],
    ];
    let y = [
        [0.0, -1.0, 0.2],
        [0.0, 1.0, 0.2],
        [1.0, 0.0, -0.3],
        [-1.0, 0.0, -0.3],
    ];
    let mut rows = vec![
        (persp([3.0, -1.0, 2.0]), a, inner, Intersecting),
        (persp([0.0, 0.0, 9.0]), x, y, Intersecting),
    ];
    for v in [
        persp([5.0, 5.0, 5.0]),
        persp([0.2, 0.2, 0.2]),
        ortho([1.0, 2.0, 3.0]),
    ] {
        rows.push((v, a, b, Intersecting));
        rows.push((v, a, a, Intersecting));
    }
    check_all(&rows);
}

#[test]
fn touching_tets_are_ordered_not_intersecting() {
    // Two cells sharing the face x + y + z = 1 of the corner tet; c shares only an edge
    // with a, d only a vertex.
    let a = corner([0.0, 0.0, 0.0], 1.0);
    let b = [a[1], a[2], a[3], [1.0, 1.0, 1.0]];
    let c = [a[0], a[1], [0.5, -1.0, 0.0], [0.5, -0.5, -1.0]];
    let d = corner([1.0, 0.0, 0.0], 1.0);
    check_all(&[
        (persp([-1.0, -1.0, -1.0]), a, b, FirstInFront),
        (persp([3.0, 2.0, 2.0]), a, b, SecondInFront),
        (persp([0.5, 0.2, 0.2]), a, b, FirstInFront),
        // The eye on the shared face plane: no ray meets both.
        (persp([2.0, -1.0, 0.0]), a, b, Disjoint),
        (ortho([1.0, -1.0, 0.0]), a, b, Disjoint),
        (persp([0.5, -0.2, 5.0]), a, c, Disjoint),
        (ortho([1.0, 0.0, 0.0]), a, d, FirstInFront),
    ]);
}

#[test]
fn eye_inside_a_cell() {
    let a = corner([0.0, 0.0, 0.0], 1.0);
    let eye = persp([0.2, 0.2, 0.2]);
    // Any other cell is hit by a ray that starts inside a.
    check_all(&[
        (eye, a, corner([3.0, 0.0, 0.0], 1.0), FirstInFront),
        (eye, a, corner([-5.0, -5.0, -5.0], 0.5), FirstInFront),
        (eye, a, corner([0.0, 0.0, 7.0], 0.1), FirstInFront),
    ]);
}

#[test]
fn eye_on_a_face_plane() {
    // a lies above z = 0 with a face on it; the eye is on that plane, outside a, then
    // on a's face, inside it.
    let a = corner([0.0, 0.0, 0.0], 1.0);
    let below = corner([0.0, 0.0, -2.0], 1.0);
    let (outside, on_face) = (persp([3.0, 3.0, 0.0]), persp([0.2, 0.2, 0.0]));
    check_all(&[
        (outside, a, below, Disjoint),
        (outside, a, corner([-2.0, -2.0, 0.1], 0.5), FirstInFront),
        (on_face, a, corner([0.0, 0.0, 3.0], 1.0), FirstInFront),
        (on_face, a, below, Disjoint),
    ]);
}

#[test]
fn cells_behind_the_eye_do_not_count() {
    // On one line through the eye, but in opposite directions: half-lines meet one.
    // Orthographic lines are whole lines.
    let a = corner([0.0, 0.0, 1.0], 1.0);
    let b = corner([0.0, 0.0, -2.0], 1.0);
    check_all(&[
        (persp([0.1, 0.1, 0.0]), a, b, Disjoint),
        (persp([0.1, 0.1, 3.0]), a, b, FirstInFront),
        (ortho([0.0, 0.0, 1.0]), a, b, SecondInFront),
    ]);
}

#[test]
fn flat_cells_are_disjoint() {
    let a = corner([0.0, 0.0, 0.0], 1.0);
    let flat = [
        [0.0, 0.0, 0.5],
        [1.0, 0.0, 0.5],
        [0.0, 1.0, 0.5],
        [0.3, 0.3, 0.5],
    ];
    check(&persp([0.1, 0.1, 5.0]), &a, &flat, Disjoint);
}

/// A float reference: rays through sample points of both cells, intersected with both
/// (slab clipping); says what the rays saw beyond a margin.
fn reference(view: &View, a: &Tet, b: &Tet, samples: usize, seed: u64) -> Seen {
    let mut u = Uniform::new(seed);
    let mut seen = Seen::default();
    for k in 0..samples {
        let p = geom::point_in(&mut u, if k % 2 == 0 { a } else { b });
        let (o, d, half) = geom::ray_through(view, p);
        let (Some(ia), Some(ib)) = (geom::clip(a, o, d, half), geom::clip(b, o, d, half)) else {
            continue;
        };
        let scale = vector::dot(d, d).sqrt();
        let m = 1e-9 * (1.0 + ia.1.abs() + ib.1.abs()) / scale.max(1e-300);
        if ia.1 - ia.0 < m || ib.1 - ib.0 < m {
            continue;
        }
        if ia.1 < ib.0 - m {
            seen.a_first = true;
        } else if ib.1 < ia.0 - m {
            seen.b_first = true;
        } else if ia.0.max(ib.0) < ia.1.min(ib.1) - m {
            seen.overlap = true;
        }
    }
    seen
}

#[derive(Default, Debug)]
struct Seen {
    a_first: bool,
    b_first: bool,
    overlap: bool,
}

impl Seen {
    /// Whether the exact relation `got` explains every ray seen.
    fn explained_by(&self, got: Occlusion) -> bool {
        match got {
            Disjoint => !self.a_first && !self.b_first && !self.overlap,
            FirstInFront => !self.b_first && !self.overlap,
            SecondInFront => !self.a_first && !self.overlap,
            Intersecting => true,
        }
    }

    /// Whether the rays saw what `got` says (some ray through both, in its order).
    fn saw(&self, got: Occlusion) -> bool {
        match got {
            Disjoint => true,
            FirstInFront => self.a_first,
            SecondInFront => self.b_first,
            Intersecting => self.overlap,
        }
    }
}

/// A tetrahedron of random corners in the cube of side `size` around `c`.
fn random_tet(u: &mut Uniform, c: [f64; 3], size: f64) -> Tet {
    std::array::from_fn(|_| std::array::from_fn(|k| c[k] + size * (u.next_f64() - 0.5)))
}

#[test]
fn random_pairs_agree_with_sampled_rays() {
    let mut u = Uniform::new(7);
    let mut counts = std::collections::HashMap::new();
    let mut unseen = 0;
    let n = 1500;
    for k in 0..n {
        let a = random_tet(&mut u, [0.0; 3], 1.0);
        let centre = random_tet(&mut u, [0.0; 3], 2.0)[0];
        let b = random_tet(&mut u, centre, 1.0);
        let p = random_tet(&mut u, [0.0; 3], 1.0)[0];
        let view = match k % 3 {
            0 => persp(p.map(|x| 6.0 * x)),
            // Eyes near the cells, often inside one.
            1 => persp(p),
            _ => ortho(p),
        };
        let got = occlusion(&view, &a, &b);
        *counts.entry(got).or_insert(0) += 1;
        let seen = reference(&view, &a, &b, 4000, k);
        assert!(
            seen.explained_by(got),
            "{view:?} {a:?} {b:?}: {got:?} {seen:?}"
        );
        if !seen.saw(got) {
            unseen += 1;
        }
    }
    // Every relation occurs, and the sampled rays found almost all the exact ones.
    assert_eq!(counts.len(), 4, "{counts:?}");
    assert!(unseen * 50 < n, "{unseen} of {n} not seen by the rays");
}

#[test]
fn face_neighbours_agree_with_the_shared_face_plane() {
    // Cross-check against the MPVO rule: across a shared face, the cell on the viewer's
    // side of the face plane is in front; a viewer on the plane sees no ray through both.
    use tetvis_mesh::delaunay::{triangulate, Options};
    use tetvis_mesh::random::samples;
    use tetvis_mesh::CellId;
    use tetvis_mesh::FACE_VERTICES;
    let mesh = triangulate(&samples::uniform(150, 3), &Options::DEFAULT)
        .expect("points are valid")
        .mesh;
    let mut u = Uniform::new(11);
    let mut checked = 0;
    for k in 0..6 {
        let p = random_tet(&mut u, [0.0; 3], 3.0)[0];
        let view = if k % 2 == 0 { persp(p) } else { ortho(p) };
        for c in 0..mesh.num_cells() {
            let pa = mesh.cell_points(CellId(c as u32));
            for (i, f) in FACE_VERTICES.iter().enumerate() {
                let Some(n) = mesh.neighbor(CellId(c as u32), i) else {
                    continue;
                };
                let pb = mesh.cell_points(n);
                let want = match view.side(pa[f[0]], pa[f[1]], pa[f[2]]) {
                    Orientation::Positive => Occlusion::SecondInFront,
                    Orientation::Negative => Occlusion::FirstInFront,
                    Orientation::Zero => Occlusion::Disjoint,
                };
                assert_eq!(occlusion(&view, &pa, &pb), want);
                checked += 1;
            }
        }
    }
    assert!(checked > 1000);
}

fn coord() -> impl Strategy<Value = f64> {
    // Small integers: many coplanar and collinear configurations.
    (-3i32..=3).prop_map(f64::from)
}
fn point() -> impl Strategy<Value = [f64; 3]> {
    [coord(), coord(), coord()]
}
fn tet() -> impl Strategy<Value = Tet> {
    [point(), point(), point(), point()]
}
fn view() -> impl Strategy<Value = View> {
    prop_oneof![
        point().prop_map(persp),
        point()
            .prop_filter("nonzero", |d| d.iter().any(|&x| x != 0.0))
            .prop_map(ortho),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// On degenerate-rich integer inputs: the relation is symmetric, ignores vertex
    /// order, and explains every ray the reference sees.
    #[test]
    fn symmetric_order_free_and_consistent(v in view(), a in tet(), b in tet(),
                                           pa in 0usize..24, pb in 0usize..24) {
        let perms = permutations();
        let got = occlusion(&v, &a, &b);
        prop_assert_eq!(occlusion(&v, &b, &a), got.swapped());
        let a2 = perms[pa].map(|i| a[i]);
        let b2 = perms[pb].map(|i| b[i]);
        prop_assert_eq!(occlusion(&v, &a2, &b2), got);
        let flat = |t: &Tet| orient3d(t[0], t[1], t[2], t[3]) == Orientation::Zero;
        if flat(&a) || flat(&b) {
            // The reference's clipping is meaningless for a flat cell.
            prop_assert_eq!(got, Occlusion::Disjoint);
            return Ok(());
        }
        let seen = reference(&v, &a, &b, 300, 1);
        prop_assert!(seen.explained_by(got), "{:?}", seen);
    }
}
