use super::*;

const O: [f64; 3] = [0.0, 0.0, 0.0];
const E1: [f64; 3] = [1.0, 0.0, 0.0];
const E2: [f64; 3] = [0.0, 1.0, 0.0];
const E3: [f64; 3] = [0.0, 0.0, 1.0];

#[test]
fn orient_direction_matches_orient3d_and_exact_integers() {
    assert_eq!(orient_direction(O, E1, E2, E3), Orientation::Positive);
    assert_eq!(
        orient_direction(O, E1, E2, [1.0, 5.0, 0.0]),
        Orientation::Zero
    );
    assert_eq!(orient_direction(O, E2, E1, E3), Orientation::Negative);
    // Points on a 2^-10 grid, directions on a 2^-40 grid: scaled to integers the
    // determinant fits an i128, so it is the exact reference. Directions are taken in the
    // plane (exact zero) and then nudged by one unit of 2^-40.
    let mut rng = crate::random::SplitMix64::new(17);
    let mut int = |bits: u32| (rng.next_u64() % (1 << bits)) as i64 - (1 << (bits - 1));
    let mut zeros = 0;
    for _ in 0..3000 {
        let p: [[i64; 3]; 3] = std::array::from_fn(|_| std::array::from_fn(|_| int(15)));
        let u: [i64; 3] = std::array::from_fn(|k| p[1][k] - p[0][k]);
        let w: [i64; 3] = std::array::from_fn(|k| p[2][k] - p[0][k]);
        let (s, t) = (int(4), int(4));
        let nudge = [int(2), int(2), int(2)];
        // v scaled by 2^40: (s·u + t·w)·2^30 + nudge.
        let v: [i64; 3] = std::array::from_fn(|k| (s * u[k] + t * w[k]) * (1 << 30) + nudge[k]);
        let det = |v: [i64; 3]| -> i128 {
            let [u, w, v] = [u, w, v].map(|r| r.map(i128::from));
            u[0] * (w[1] * v[2] - w[2] * v[1]) - u[1] * (w[0] * v[2] - w[2] * v[0])
                + u[2] * (w[0] * v[1] - w[1] * v[0])
        };
        let expect = match det(v).signum() {
            1 => Orientation::Positive,
            -1 => Orientation::Negative,
            _ => Orientation::Zero,
        };
        zeros += usize::from(expect == Orientation::Zero);
        let f = |p: [i64; 3], scale: f64| p.map(|x| x as f64 * scale);
        let got = orient_direction(
            f(p[0], 2f64.powi(-10)),
            f(p[1], 2f64.powi(-10)),
            f(p[2], 2f64.powi(-10)),
            f(v, 2f64.powi(-40)),
        );
        assert_eq!(got, expect, "{p:?} {v:?}");
    }
    assert!(zeros > 20, "only {zeros} exact zeros exercised");
}

#[test]
fn face_batches_match_single_predicates() {
    let mut rng = crate::random::SplitMix64::new(5);
    let mut f = |grid: bool| {
        let x = rng.next_u64() as f64 / u64::MAX as f64 * 4.0 - 2.0;
        if grid {
            (x * 2.0).round() / 2.0
        } else {
            x
        }
    };
    for k in 0..4000 {
        let grid = k % 2 == 0;
        let t: [[f64; 3]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| f(grid)));
        let e: [f64; 3] = std::array::from_fn(|_| f(grid));
        let (s, est, _) = faces_orient3d(&t, e);
        let (pos, neg, _, _) = faces_orient3d_bits(&t, e);
        for (i, o) in s.iter().enumerate() {
            assert_eq!(pos >> i & 1 == 1, *o == Orientation::Positive);
            assert_eq!(neg >> i & 1 == 1, *o == Orientation::Negative);
        }
        let (sd, estd) = faces_orient_direction(&t, e);
        for i in 0..4 {
            let [a, b, c] = crate::ids::FACE_VERTICES[i].map(|l| t[l]);
            assert_eq!(s[i], orient3d(a, b, c, e), "{t:?} {e:?} face {i}");
            assert_eq!(sd[i], orient_direction(a, b, c, e), "{t:?} {e:?} face {i}");
            // The estimates: det has the sign, |n|² is the squared cross product.
            let u: [f64; 3] = std::array::from_fn(|k| b[k] - a[k]);
            let w: [f64; 3] = std::array::from_fn(|k| c[k] - a[k]);
            let n = [
                u[1] * w[2] - u[2] * w[1],
                u[2] * w[0] - u[0] * w[2],
                u[0] * w[1] - u[1] * w[0],
            ];
            let nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
            for (est, sign) in [(est[i], s[i]), (estd[i], sd[i])] {
                assert!((est[1] - nn).abs() <= 1e-9 * (1.0 + nn), "{est:?} {nn}");
                if est[0] != 0.0 && sign != Orientation::Zero {
                    assert_eq!(est[0] > 0.0, sign == Orientation::Positive);
                }
            }
        }
    }
}

#[test]
fn unit_tet_pins_orientation_convention() {
    assert_eq!(orient3d(O, E1, E2, E3), Orientation::Positive);
    assert_eq!(orient3d(O, E2, E1, E3), Orientation::Negative);
    assert_eq!(orient3d(O, E1, E2, [0.3, 0.3, 0.0]), Orientation::Zero);
    assert_eq!(orient3d(O, E1, E2, [0.0, 0.0, -1.0]), Orientation::Negative);
}

#[test]
fn unit_tet_pins_insphere_convention() {
    for (a, b) in [(E1, E2), (E2, E1)] {
        assert_eq!(insphere(O, a, b, E3, [0.25, 0.25, 0.25]), Sphere::Inside);
        assert_eq!(insphere(O, a, b, E3, [2.0, 2.0, 2.0]), Sphere::Outside);
        assert_eq!(insphere(O, a, b, E3, [1.0, 1.0, 1.0]), Sphere::On);
    }
    assert_eq!(insphere(O, E1, E2, [1.0, 1.0, 0.0], E3), Sphere::On);
}

#[test]
fn orient2d_counter_clockwise_is_positive() {
    assert_eq!(
        orient2d([0.0, 0.0], [1.0, 0.0], [0.0, 1.0]),
        Orientation::Positive
    );
}

#[test]
fn orient3d_is_exact_near_degeneracy() {
    // d is on the plane z = x·2^-60 only in exact arithmetic; the naive determinant
    // rounds to zero, the exact one is positive.
    let t = 2f64.powi(-60);
    let d = [1.0, 1.0, t];
    assert_eq!(orient3d(O, E1, E2, d), Orientation::Positive);
}

/// The 5×5 lifted determinant |x y z (M·|p|² + B^rank) 1| in exact integers: the
/// perturbation spelled out, with B and M large enough that each term dominates the next.
fn perturbed_det(pts: [[i64; 3]; 5]) -> i128 {
    const M: i128 = 1_000_000_000_000_000_000_000; // 1e21
    const B: i128 = 10_000;
    let mut rank = [0u32; 5];
    for i in 0..5 {
        rank[i] = (0..5).filter(|&j| pts[j] < pts[i]).count() as u32;
    }
    let rows: Vec<[i128; 5]> = (0..5)
        .map(|i| {
            let [x, y, z] = pts[i].map(i128::from);
            [x, y, z, M * (x * x + y * y + z * z) + B.pow(rank[i]), 1]
        })
        .collect();
    // Leibniz expansion over the 120 permutations.
    let mut det = 0i128;
    let mut perm = [0usize, 1, 2, 3, 4];
    permutations(&mut perm, 0, &mut |p: &[usize; 5]| {
        let inversions = (0..5)
            .flat_map(|i| (i + 1..5).map(move |j| (i, j)))
            .filter(|&(i, j)| p[i] > p[j])
            .count();
        let prod: i128 = (0..5).map(|i| rows[i][p[i]]).product();
        det += if inversions % 2 == 0 { prod } else { -prod };
    });
    det
}

fn permutations(p: &mut [usize; 5], k: usize, f: &mut impl FnMut(&[usize; 5])) {
    if k == 5 {
        f(p);
        return;
    }
    for i in k..5 {
        p.swap(k, i);
        permutations(p, k + 1, f);
        p.swap(k, i);
    }
}

#[test]
fn insphere_sos_is_the_lift_perturbation() {
    let f = |p: [i64; 3]| p.map(|v| v as f64);
    // Calibrate the sign of the lifted determinant on a generic case.
    let gen = [[0, 0, 0], [4, 0, 0], [0, 4, 0], [0, 0, 4], [1, 1, 1]];
    let o = orient3d(f(gen[0]), f(gen[1]), f(gen[2]), f(gen[3]));
    assert_eq!(o, Orientation::Positive);
    let inside_sign = perturbed_det(gen).signum();
    let mut state = 12345u64;
    let mut next = |n: u64| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 33) % n) as i64
    };
    let (mut ties, mut checked) = (0, 0);
    while checked < 4000 {
        let pts: [[i64; 3]; 5] = std::array::from_fn(|_| [next(3), next(3), next(3)]);
        let distinct = (0..5).all(|i| (i + 1..5).all(|j| pts[i] != pts[j]));
        let [a, b, c, d, e] = pts.map(f);
        let o = orient3d(a, b, c, d);
        if !distinct || o == Orientation::Zero {
            continue;
        }
        checked += 1;
        if insphere(a, b, c, d, e) == Sphere::On {
            ties += 1;
        }
        let expect = if perturbed_det(pts).signum() * o_sign(o) == inside_sign {
            Sphere::Inside
        } else {
            Sphere::Outside
        };
        assert_eq!(insphere_sos(a, b, c, d, e), expect, "{pts:?}");
    }
    assert!(ties > 500, "only {ties} co-spherical cases");
}

fn o_sign(o: Orientation) -> i128 {
    match o {
        Orientation::Positive => 1,
        Orientation::Negative => -1,
        Orientation::Zero => 0,
    }
}

#[test]
fn filters_agree_with_robust_near_degeneracy() {
    // Points on a plane or sphere, nudged by a few ulps: the filter either decides
    // correctly or defers.
    let mut state = 7u64;
    let mut rnd = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..20000 {
        let mut p: [[f64; 3]; 5] = std::array::from_fn(|_| {
            let (t, u) = (rnd() * 6.3, rnd() * 3.1);
            [1e3 + u.sin() * t.cos(), 2e3 + u.sin() * t.sin(), u.cos()]
        });
        p[3][2] = p[0][2] + (p[1][2] - p[0][2]) * rnd();
        // Alternately the semi-static filter alone, and with the static bounds of the set.
        let ex = if rnd() < 0.5 {
            Exactness::NEVER
        } else {
            Exactness::for_points(&p)
        };
        let robust_o =
            Orientation::from_f64(robust::orient3d(c3(p[0]), c3(p[1]), c3(p[2]), c3(p[3])))
                .reversed();
        if let Some(v) = filter::orient3d(p[0], p[1], p[2], p[3], &ex) {
            assert_eq!(Orientation::from_f64(v), robust_o);
        }
        let robust_s = robust::insphere(c3(p[0]), c3(p[1]), c3(p[2]), c3(p[3]), c3(p[4]));
        if let Some(v) = filter::insphere(&[p[0], p[1], p[2], p[3]], p[4], &ex) {
            assert_eq!(Orientation::from_f64(v), Orientation::from_f64(robust_s));
        }
    }
}

#[test]
fn exactness_on_lattices_gives_exact_zeros() {
    let pts: Vec<[f64; 3]> = (0..27)
        .map(|i| {
            [
                f64::from(i % 3),
                f64::from(i / 3 % 3),
                f64::from(i / 9) + 1e6,
            ]
        })
        .collect();
    let ex = Exactness::for_points(&pts);
    assert!(ex.insphere_below > 0.0);
    // Cube corners: co-spherical, decided without robust.
    let [a, b, c, d, e] = [pts[0], pts[2], pts[6], pts[18], pts[26]];
    assert_eq!(filter::insphere(&[a, b, c, d], e, &ex), Some(0.0));
    assert_eq!(filter::orient3d(a, b, c, pts[8], &ex), Some(0.0));
    let random = Exactness::for_points(&[[0.1, 0.0, 0.0], [1.0, 2.0, 3.0]]);
    assert_eq!((random.orient3d_below, random.insphere_below), (0.0, 0.0));
    assert_eq!(random.orient3d_static, 5.4e-15 * (0.9 * 2.0 * 3.0));
    assert_eq!(
        Exactness::for_points(&[[0.5, 0.25, 8.0]]).orient3d_below,
        2f64.powi(46)
    );
}
