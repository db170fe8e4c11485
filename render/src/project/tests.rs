//! Unit tests of projected tetrahedra: the painter against closed forms, per class.

use super::*;
use crate::camera::Camera;
use crate::mapping::Mapping;
use crate::optics::{Integration, SegmentIntegrator};
use crate::ordered::raster::Clip;
use crate::ordered::{Px, Screen};
use tetvis_mesh::{Field, TetMesh};

const GLOW: [f64; 3] = [0.8, 0.5, 0.2];
const ABSORB: f64 = 1.3;
const W: u32 = 32;
const H: u32 = 32;

fn ortho() -> Camera {
    // Pixel size 1/8: dyadic world coordinates project exactly.
    Camera::new(
        [0.0, 0.0, 10.0],
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        crate::Projection::Orthographic { height: 4.0 },
        W,
        H,
    )
    .expect("camera")
}

fn persp() -> Camera {
    Camera::new(
        [0.7, -0.4, 5.0],
        [0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        crate::Projection::Perspective { fov_deg: 45.0 },
        W,
        H,
    )
    .expect("camera")
}

fn tet(x: [[f64; 3]; 4], rho: [f64; 4]) -> TetMesh {
    let mut m = TetMesh::new(x.to_vec(), vec![[0, 1, 2, 3]]).expect("tet");
    let f = |v: [f64; 4]| v.iter().map(|&r| r as f32).collect::<Vec<f32>>();
    m.insert_point_field(Field::scalar("rho", f(rho)).expect("field"))
        .expect("length");
    m.insert_point_field(Field::scalar("t", f([0.9, 0.1, 0.6, 0.35])).expect("field"))
        .expect("length");
    m
}

fn constant() -> Mapping {
    Mapping::constant("rho", GLOW, ABSORB).expect("mapping")
}

/// A transfer function on ρ for opacity and on `t` for colour, kinks included.
fn transfer() -> Mapping {
    use crate::tf::{Material, Pwl};
    let xs = |n: u32, w: f64| (0..n).map(|k| w * f64::from(k)).collect::<Vec<f64>>();
    let mut m = constant();
    m.material = Material::Transfer {
        color: Pwl::new(
            xs(4, 0.33),
            (0..4u32)
                .map(|k| [0.1 + 0.25 * f64::from(k), 0.9 - 0.2 * f64::from(k), 0.5])
                .collect(),
        )
        .expect("tf"),
        opacity: Pwl::new(xs(5, 0.6), vec![[0.1], [1.0], [0.3], [0.9], [0.2]]).expect("tf"),
        absorb: 2.0,
    };
    m.color_field = Some("t".into());
    m.rescale = crate::mapping::Rescale::Fixed;
    m
}

/// The painter's f64 pixels for the cells of `mesh` in `order`.
fn paint(
    mesh: &TetMesh,
    mapping: &Mapping,
    cam: &Camera,
    exp: PtExp,
    order: &[u32],
) -> (Vec<Px>, SegmentIntegrator) {
    let r = mapping.resolve(mesh).expect("mapping");
    let integ = SegmentIntegrator::new(
        &r.material,
        Integration::Exact,
        r.same_scalar,
        r.opacity.range(),
        1.0,
    )
    .expect("integrator");
    let screen = Screen::new(mesh, cam).expect("screen");
    let scene = CellScene {
        mesh,
        opacity: &r.opacity,
        color: &r.color,
        integ: &integ,
        camera: cam,
        screen: &screen,
        order,
        depth: None,
    };
    let painter = PtPainter::new(&scene, exp).expect("painter");
    let mut px = vec![
        Px {
            e: [0.0; 3],
            t: 1.0
        };
        (cam.width() * cam.height()) as usize
    ];
    let mut tile = Tile {
        clip: Clip {
            x0: 0,
            y0: 0,
            x1: cam.width(),
            y1: cam.height(),
        },
        px: &mut px,
        fragments: 0,
    };
    for &c in order {
        painter.paint(c, &mut tile);
    }
    (px, integ)
}

/// Every cell the ray of pixel (i, j) meets, found from the barycentric coordinates of
/// the ray's points (affine in the ray parameter, all ≥ 0 inside), integrated with
/// `integ` and composited front to back: the closed form of a single tetrahedron (α = 1 − e^{−τ l ρ̄})
/// (case 3 for many cells).
fn oracle(mesh: &TetMesh, cam: &Camera, integ: &SegmentIntegrator, i: u32, j: u32) -> Segment {
    let (p, q) = cam.ray(i, j);
    let speed = (0..3).map(|k| (q[k] - p[k]).powi(2)).sum::<f64>().sqrt();
    let field = |n: &str| mesh.point_data().get(n).expect("field");
    let (rho, t) = (field("rho"), field("t"));
    let mut segs = Vec::new();
    for c in mesh.cells() {
        let x = c.map(|v| mesh.points()[v as usize]);
        let vol = tetvis_mesh::tet_volume(x);
        let bary = |y: [f64; 3]| -> [f64; 4] {
            std::array::from_fn(|k| {
                let mut xx = x;
                xx[k] = y;
                tetvis_mesh::tet_volume(xx) / vol
            })
        };
        // λ(s) = λ(p) + s·(λ(q) − λ(p)), for s ≥ 0.
        let (l0, l1) = (bary(p), bary(q));
        let (mut s0, mut s1) = (0.0f64, f64::INFINITY);
        for k in 0..4 {
            let d = l1[k] - l0[k];
            if d > 0.0 {
                s0 = s0.max(-l0[k] / d);
            } else if d < 0.0 {
                s1 = s1.min(-l0[k] / d);
            } else if l0[k] < 0.0 {
                s1 = -1.0;
            }
        }
        if s1 <= s0 {
            continue;
        }
        let at = |f: &Field, s: f64| -> f64 {
            (0..4)
                .map(|k| (l0[k] + s * (l1[k] - l0[k])) * f.scalar_at(c[k] as usize))
                .sum()
        };
        let seg = integ.segment(
            [at(rho, s0), at(rho, s1)],
            [at(t, s0), at(t, s1)],
            (s1 - s0) * speed,
        );
        segs.push((s0, seg));
    }
    segs.sort_by(|a, b| a.0.total_cmp(&b.0));
    segs.into_iter()
        .fold(Segment::EMPTY, |acc, (_, s)| acc.then(s))
}

/// Max |ΔE|, |ΔT| of `px` against the oracle, and the pixels covered.
fn error(mesh: &TetMesh, cam: &Camera, px: &[Px], integ: &SegmentIntegrator) -> (f64, usize) {
    let mut worst = 0.0f64;
    let mut hit = 0;
    for j in 0..cam.height() {
        for i in 0..cam.width() {
            let o = oracle(mesh, cam, integ, i, j);
            let p = px[(j * cam.width() + i) as usize];
            worst = worst.max((p.t - o.transmittance).abs());
            for c in 0..3 {
                worst = worst.max((p.e[c] - o.emitted[c]).abs());
            }
            hit += usize::from(p.t < 1.0);
        }
    }
    (worst, hit)
}

fn s(x: [f64; 3]) -> [f64; 3] {
    x
}

/// Tetrahedra of every class, on dyadic coordinates (pixel size 1/8), so that the
/// degeneracies are exact on screen.
fn cases() -> Vec<(&'static str, [[f64; 3]; 4], Class)> {
    let v1 = [-1.25, -1.125, 0.0];
    let v2 = [1.375, -0.875, 0.25];
    let v3 = [0.0625, 1.375, -0.5];
    vec![
        // One vertex inside, in front of and behind the big face.
        (
            "class 1, thick in front",
            [[0.125, 0.25, 0.75], v1, v2, v3],
            Class::One { thick: 0 },
        ),
        (
            "class 1, thick behind",
            [[0.125, 0.25, -0.875], v1, v2, v3],
            Class::One { thick: 0 },
        ),
        (
            "class 2",
            [
                s([-1.25, -1.0, 0.5]),
                [1.125, 1.25, 0.625],
                [1.3125, -1.125, -0.5],
                [-1.0, 1.25, -0.375],
            ],
            Class::Two {
                a: [0, 1],
                b: [2, 3],
            },
        ),
        // Vertex 0 projects onto the midpoint of edge (1, 2): face (0, 1, 2) edge-on.
        (
            "vertex on an edge, in front",
            [[0.0625, -1.0, 0.875], v1, v2, v3],
            Class::One { thick: 0 },
        ),
        (
            "vertex on an edge, behind",
            [[0.0625, -1.0, -0.75], v1, v2, v3],
            Class::One { thick: 0 },
        ),
        // Vertex 0 on edge (1, 3) at 3/4 of the way to 3, seen past vertex 2.
        (
            "edge-on face (0, 1, 3)",
            [[-0.265625, 0.75, 0.5], v1, v2, v3],
            Class::One { thick: 0 },
        ),
        // Vertices 0 and 1 on one screen point.
        (
            "two vertices on one point",
            [[0.25, 0.125, 0.875], [0.25, 0.125, -0.625], v2, v3],
            Class::One { thick: 0 },
        ),
    ]
}

#[test]
fn the_volume_sign_is_the_negated_orient3d() {
    let p = [
        [0.3, 0.1, 2.0],
        [5.0, 0.7, 1.0],
        [1.1, 4.2, 0.5],
        [2.0, 2.0, 3.5],
    ];
    let xy = p.map(|q| [q[0], q[1]]);
    let o = |a: usize, b: usize, c: usize| {
        (xy[b][0] - xy[a][0]) * (xy[c][1] - xy[a][1])
            - (xy[b][1] - xy[a][1]) * (xy[c][0] - xy[a][0])
    };
    let c = [o(1, 2, 3), -o(0, 2, 3), o(0, 1, 3), -o(0, 1, 2)];
    let v: f64 = (0..4).map(|k| c[k] * p[k][2]).sum();
    assert!(v.abs() > 1.0);
    let expect = if v > 0.0 {
        Orientation::Negative
    } else {
        Orientation::Positive
    };
    assert_eq!(orient3d(p[0], p[1], p[2], p[3]), expect);
    assert!(c.iter().sum::<f64>().abs() < 1e-12);
}

#[test]
fn one_tet_of_every_class_equals_the_closed_form() {
    let rho = [0.3, 1.7, 0.9, 2.4];
    for (name, x, class) in cases() {
        let m = tet(x, rho);
        let cam = ortho();
        let screen = Screen::new(&m, &cam).expect("screen");
        let p: [[f64; 2]; 4] = std::array::from_fn(|k| screen.xy[k]);
        let got = classify(signs(&p));
        let same = match (got, class) {
            (Class::Two { a, b }, Class::Two { a: a2, b: b2 }) => {
                (a == a2 && b == b2) || (a == b2 && b == a2)
            }
            (g, c) => g == c,
        };
        assert!(same || name.starts_with("two"), "{name}: {got:?}");
        for mapping in [constant(), transfer()] {
            for cam in [ortho(), persp()] {
                let (px, integ) = paint(&m, &mapping, &cam, PtExp::Exact, &[0]);
                let (e, hit) = error(&m, &cam, &px, &integ);
                eprintln!("{name}: max error {e:.1e} over {hit} pixels");
                assert!(hit > 20, "{name}: {hit} pixels");
                assert!(e < 1e-12, "{name}: {e}");
            }
        }
    }
}

#[test]
fn flat_and_edge_on_cells_draw_nothing_and_never_panic() {
    let cam = ortho();
    // Four coplanar points in a plane containing the view direction; and four points
    // of one plane seen face on (zero volume).
    for x in [
        [
            [-1.0, -1.0, 0.25],
            [1.0, 1.0, 0.0],
            [0.5, 0.5, 1.0],
            [-0.25, -0.25, -1.0],
        ],
        [
            [-1.0, -1.0, 0.25],
            [1.0, -1.0, 0.25],
            [0.0, 1.0, 0.25],
            [0.0, 0.0, 0.25],
        ],
        [[0.5, 0.5, 0.0]; 4],
    ] {
        let mesh = TetMesh::new(x.to_vec(), vec![[0, 1, 2, 3]]);
        let Ok(mut m) = mesh else {
            continue;
        };
        m.insert_point_field(Field::scalar("rho", vec![1.0; 4]).expect("field"))
            .expect("length");
        m.insert_point_field(Field::scalar("t", vec![0.5; 4]).expect("field"))
            .expect("length");
        let (px, _) = paint(&m, &constant(), &cam, PtExp::Exact, &[0]);
        assert!(px.iter().all(|p| p.t == 1.0 && p.e == [0.0; 3]));
    }
}
