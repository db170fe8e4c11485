//! The benchmark meshes: seeded Delaunay meshes of the peers' three shapes, carrying the
//! peers' point field `rho`.
//!
//! The shapes and the field are those of the VTK comparison meshes (made with gmsh there),
//! built here without gmsh:
//! - `ball`: the Delaunay mesh of uniform points inside the unit ball plus a Fibonacci
//!   sphere of radius 1 (convex up to the facets of the sphere);
//! - `torus`: a Delaunay mesh of uniform points in the torus's box, keeping the cells whose
//!   centroid lies in the torus of radii 1 and 0.35 about the z axis (non-convex);
//! - `boxhole`: the same in the box [−1, 1] × [−0.7, 0.7] × [−0.5, 0.5], keeping the cells
//!   whose centroid lies outside the cylinder of radius 0.35 along y through (0.2, ·, 0)
//!   (non-convex, a through-hole).
//!
//! A Delaunay mesh of n uniform points has about 6.5 n cells; the point counts are chosen
//! from that and the kept volume fraction, so the cell counts land near the target.

use std::fmt;
use std::str::FromStr;

use tetvis_mesh::delaunay::{triangulate, Options};

use tetvis_mesh::random::samples;
use tetvis_mesh::{Field, TetMesh};

use crate::RenderError;

/// The point field every benchmark mesh carries.
pub const FIELD: &str = "rho";

/// The centre of the Gaussian bump of [`rho`].
pub const RHO_CENTRE: [f64; 3] = [0.25, 0.15, 0.1];

/// Delaunay cells per point of uniform random points (the interior average).
pub const CELLS_PER_POINT: f64 = 6.5;

/// The largest target cell count accepted (bounds the memory of a run).
pub const MAX_CELLS: usize = 20_000_000;

/// The smallest target cell count accepted.
pub const MIN_CELLS: usize = 100;

/// The peers' field: `exp(−4|x − c|²) + 0.1 · sin 8x · sin 8y · sin 8z`, c = [`RHO_CENTRE`].
#[must_use]
pub fn rho(p: [f64; 3]) -> f64 {
    let r2: f64 = (0..3).map(|k| (p[k] - RHO_CENTRE[k]).powi(2)).sum();
    (-4.0 * r2).exp() + 0.1 * (8.0 * p[0]).sin() * (8.0 * p[1]).sin() * (8.0 * p[2]).sin()
}

/// One of the peers' three shapes.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Shape {
    /// The unit ball (convex).
    Ball,
    /// A torus of radii 1 and 0.35 about the z axis (non-convex).
    Torus,
    /// A box with a cylindrical through-hole (non-convex).
    BoxHole,
}

/// Torus radii (major, minor).
const TORUS: (f64, f64) = (1.0, 0.35);
/// Box of `boxhole`: min and max corners.
const BOX: ([f64; 3], [f64; 3]) = ([-1.0, -0.7, -0.5], [1.0, 0.7, 0.5]);
/// The hole of `boxhole`: centre (x, z) and radius, along y.
const HOLE: (f64, f64, f64) = (0.2, 0.0, 0.35);

impl Shape {
    /// Every shape, in report order.
    pub const ALL: [Shape; 3] = [Shape::Ball, Shape::Torus, Shape::BoxHole];

    /// The name used on the command line and in file names (`ball`, `torus`, `boxhole`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Shape::Ball => "ball",
            Shape::Torus => "torus",
            Shape::BoxHole => "boxhole",
        }
    }

    /// Whether `p` lies in the shape.
    #[must_use]
    pub fn contains(self, p: [f64; 3]) -> bool {
        match self {
            Shape::Ball => p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < 1.0,
            Shape::Torus => {
                let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
                (r - TORUS.0).powi(2) + p[2] * p[2] < TORUS.1 * TORUS.1
            }
            Shape::BoxHole => {
                (0..3).all(|k| p[k] > BOX.0[k] && p[k] < BOX.1[k])
                    && (p[0] - HOLE.0).powi(2) + (p[2] - HOLE.1).powi(2) > HOLE.2 * HOLE.2
            }
        }
    }

    /// The box the points are drawn from (the shape's bounding box).
    #[must_use]
    pub fn sample_box(self) -> ([f64; 3], [f64; 3]) {
        match self {
            Shape::Ball => ([-1.0; 3], [1.0; 3]),
            Shape::Torus => {
                let (a, b) = TORUS;
                ([-(a + b), -(a + b), -b], [a + b, a + b, b])
            }
            Shape::BoxHole => BOX,
        }
    }

    /// The shape's volume over its box's.
    #[must_use]
    pub fn volume_fraction(self) -> f64 {
        let (lo, hi) = self.sample_box();
        let boxv: f64 = (0..3).map(|k| hi[k] - lo[k]).product();
        let pi = std::f64::consts::PI;
        let v = match self {
            Shape::Ball => 4.0 / 3.0 * pi,
            Shape::Torus => 2.0 * pi * pi * TORUS.0 * TORUS.1 * TORUS.1,
            Shape::BoxHole => boxv - pi * HOLE.2 * HOLE.2 * (hi[1] - lo[1]),
        };
        v / boxv
    }
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Shape {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Shape::ALL
            .into_iter()
            .find(|sh| sh.name() == s)
            .ok_or_else(|| format!("unknown shape '{s}' (the shapes are ball, torus, boxhole)"))
    }
}

/// A cell count as written on the command line: a plain count, or with a `k` (thousand) or
/// `m` (million) suffix (`2k`, `100k`, `1m`, `1.5m`), within [`MIN_CELLS`]..=[`MAX_CELLS`].
///
/// # Errors
/// A message for anything else.
pub fn parse_count(s: &str) -> Result<usize, String> {
    let t = s.trim().to_ascii_lowercase();
    let (num, mul) = if let Some(n) = t.strip_suffix('k') {
        (n, 1e3)
    } else if let Some(n) = t.strip_suffix('m') {
        (n, 1e6)
    } else {
        (t.as_str(), 1.0)
    };
    let v: f64 = num
        .parse()
        .map_err(|_| format!("'{s}' is not a cell count (e.g. 2000, 10k, 1m)"))?;
    let n = v * mul;
    if !(n >= MIN_CELLS as f64 && n <= MAX_CELLS as f64) {
        return Err(format!(
            "{s} cells is outside {MIN_CELLS}..={MAX_CELLS} (the mesh sizes are cell counts)"
        ));
    }
    Ok(n.round() as usize)
}

/// Points to draw for about `cells` tetrahedra of `shape`.
#[must_use]
pub fn points_for_cells(shape: Shape, cells: usize) -> usize {
    let target = cells as f64;
    match shape {
        Shape::Ball => {
            // Interior points have about 6.77 cells each (the Poisson–Delaunay mean), the
            // sphere's about 2.9 (measured): a few fixed-point steps on the split.
            let mut n = (target / CELLS_PER_POINT).max(16.0);
            for _ in 0..8 {
                let (inside, on_sphere) = ball_split(n as usize);
                let predicted = 6.77 * inside as f64 + 2.9 * on_sphere as f64;
                n = (n * target / predicted).max(16.0);
            }
            n.ceil() as usize
        }
        _ => ((target / (CELLS_PER_POINT * shape.volume_fraction())).ceil() as usize).max(16),
    }
}

/// The ball's `n` points split into (inside, on the sphere): the sphere's spaced like the
/// interior ones.
fn ball_split(n: usize) -> (usize, usize) {
    let h = (4.0 / 3.0 * std::f64::consts::PI / n.max(1) as f64).cbrt();
    let on_sphere = ((4.0 * std::f64::consts::PI / (h * h)).round() as usize).clamp(4, n / 2);
    (n - on_sphere, on_sphere)
}

/// `n` seeded uniform points in the box `lo..hi`.
fn box_points(n: usize, seed: u64, lo: [f64; 3], hi: [f64; 3]) -> Vec<[f64; 3]> {
    samples::uniform(n, seed)
        .into_iter()
        .map(|p| std::array::from_fn(|k| lo[k] + p[k] * (hi[k] - lo[k])))
        .collect()
}

/// The ball's points: `n` in all, those on the unit sphere spaced like the interior ones.
fn ball_points(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let (inside, on_sphere) = ball_split(n);
    let h = (4.0 / 3.0 * std::f64::consts::PI / n.max(1) as f64).cbrt();
    // Interior points stay half a spacing inside the sphere so none crowd its points.
    let r_max = (1.0 - 0.5 * h).max(0.5);
    let mut pts: Vec<[f64; 3]> = Vec::with_capacity(n);
    let mut s = seed;
    while pts.len() < inside {
        for q in box_points(inside, s, [-1.0; 3], [1.0; 3]) {
            if pts.len() < inside && q[0] * q[0] + q[1] * q[1] + q[2] * q[2] < r_max * r_max {
                pts.push(q);
            }
        }
        s = s.wrapping_add(1);
    }
    pts.extend(samples::fibonacci_sphere(on_sphere));
    pts
}

/// The cells of `mesh` whose centroid `keep` accepts, with the unused points dropped.
fn carve(mesh: &TetMesh, keep: impl Fn([f64; 3]) -> bool) -> Result<TetMesh, RenderError> {
    let pts = mesh.points();
    let kept: Vec<[u32; 4]> = mesh
        .cells()
        .iter()
        .copied()
        .filter(|c| {
            let p = c.map(|v| pts[v as usize]);
            keep(std::array::from_fn(|k| {
                0.25 * (p[0][k] + p[1][k] + p[2][k] + p[3][k])
            }))
        })
        .collect();
    let mut new_id = vec![u32::MAX; pts.len()];
    let mut points = Vec::new();
    let mut cells = Vec::with_capacity(kept.len());
    for c in kept {
        cells.push(c.map(|v| {
            let slot = &mut new_id[v as usize];
            if *slot == u32::MAX {
                *slot = points.len() as u32;
                points.push(pts[v as usize]);
            }
            *slot
        }));
    }
    Ok(TetMesh::new(points, cells)?)
}

/// The benchmark mesh of `shape` with about `cells` tetrahedra and the point field
/// [`FIELD`] = [`rho`]; the same mesh on every machine for one `seed`.
///
/// # Errors
/// [`RenderError::BadOptions`] for a count outside [`MIN_CELLS`]..=[`MAX_CELLS`], and what
/// the Delaunay step reports (it reports nothing for these points).
pub fn generate(shape: Shape, cells: usize, seed: u64) -> Result<TetMesh, RenderError> {
    if !(MIN_CELLS..=MAX_CELLS).contains(&cells) {
        return Err(RenderError::BadOptions(format!(
            "{cells} cells is outside {MIN_CELLS}..={MAX_CELLS}"
        )));
    }
    let n = points_for_cells(shape, cells);
    let delaunay = |pts: &[[f64; 3]]| {
        triangulate(pts, &Options::DEFAULT.with_seed(seed))
            .map(|t| t.mesh)
            .map_err(|e| RenderError::BadOptions(format!("{shape} mesh: {e}")))
    };
    let mut mesh = match shape {
        Shape::Ball => delaunay(&ball_points(n, seed))?,
        Shape::Torus | Shape::BoxHole => {
            let (lo, hi) = shape.sample_box();
            let mut pts = box_points(n, seed, lo, hi);
            for c in 0..8 {
                pts.push(std::array::from_fn(|k| {
                    if (c >> k) & 1 == 1 {
                        hi[k]
                    } else {
                        lo[k]
                    }
                }));
            }
            let full = delaunay(&pts)?;
            carve(&full, |p| shape.contains(p))?
        }
    };
    let values: Vec<f32> = mesh.points().iter().map(|&p| rho(p) as f32).collect();
    mesh.insert_point_field(Field::scalar(FIELD, values)?)?;
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_parse_with_suffixes() {
        assert_eq!(parse_count("10k"), Ok(10_000));
        assert_eq!(parse_count("1M"), Ok(1_000_000));
        assert_eq!(parse_count("1.5k"), Ok(1500));
        assert_eq!(parse_count("2500"), Ok(2500));
        for bad in ["", "k", "-3k", "nan", "inf", "1e9", "10", "ten", "5g"] {
            assert!(parse_count(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn shapes_parse_and_print() {
        for s in Shape::ALL {
            assert_eq!(s.name().parse::<Shape>(), Ok(s));
        }
        assert!("cube".parse::<Shape>().is_err());
    }

    #[test]
    fn the_field_is_the_peers() {
        // exp(0) + 0.1·sin 2·sin 1.2·sin 0.8 at the centre.
        let want = 1.0 + 0.1 * 2f64.sin() * 1.2f64.sin() * 0.8f64.sin();
        assert!((rho(RHO_CENTRE) - want).abs() < 1e-15);
        assert!((rho([0.0; 3]) - (-4.0f64 * 0.095).exp()).abs() < 1e-15);
    }

    #[test]
    fn volume_fractions_match_a_monte_carlo_estimate() {
        for s in Shape::ALL {
            let (lo, hi) = s.sample_box();
            let n = 200_000;
            let inside = box_points(n, 5, lo, hi)
                .into_iter()
                .filter(|&p| s.contains(p))
                .count();
            let mc = inside as f64 / n as f64;
            assert!((mc - s.volume_fraction()).abs() < 0.01, "{s}: {mc}");
        }
    }

    #[test]
    fn generated_meshes_have_about_the_cells_asked_for_and_the_right_convexity() {
        for s in Shape::ALL {
            let mesh = generate(s, 3000, 7).expect("mesh");
            let n = mesh.num_cells() as f64;
            assert!((2000.0..4500.0).contains(&n), "{s}: {n} cells");
            assert!(mesh.validate().is_valid(), "{s}");
            let f = mesh.point_data().get(FIELD).expect("rho");
            assert_eq!(f.values().len(), mesh.num_points());
            // Every point is used (carving dropped the others).
            let mut used = vec![false; mesh.num_points()];
            for c in mesh.cells() {
                for &v in c {
                    used[v as usize] = true;
                }
            }
            assert!(used.iter().all(|&u| u), "{s}: unused points");
            let b = mesh.bounds().expect("bounds");
            let (lo, hi) = s.sample_box();
            for k in 0..3 {
                assert!(b.min[k] >= lo[k] - 1e-12 && b.max[k] <= hi[k] + 1e-12);
                assert!(b.max[k] - b.min[k] > 0.8 * (hi[k] - lo[k]), "{s}: {b:?}");
            }
            assert_eq!(
                tetvis_sort::boundary::is_convex(&mesh),
                s == Shape::Ball,
                "{s}: convexity"
            );
        }
    }

    #[test]
    fn generation_is_deterministic_and_refuses_bad_counts() {
        let a = generate(Shape::Torus, 500, 3).expect("mesh");
        let b = generate(Shape::Torus, 500, 3).expect("mesh");
        assert_eq!(a.cells(), b.cells());
        assert_eq!(a.points(), b.points());
        assert!(generate(Shape::Ball, 5, 3).is_err());
        assert!(generate(Shape::Ball, usize::MAX, 3).is_err());
    }
}
