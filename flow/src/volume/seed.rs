//! The smoke generator: a seed polygon or disk, triangulated into sample points.
//!
//! - A **polygon** (planar or not) is ear-clipped in the plane of its Newell normal, then
//!   every ear is cut into m² similar triangles, m = ⌈longest ear edge / spacing⌉, the same
//!   m for all ears so that shared edges carry the same points.
//! - A **disk** is cut into m = ⌈R / spacing⌉ rings, ring k holding 6k points, and each
//!   ring strip is triangulated by angle.
//!
//! Every triangle is counter-clockwise about the seed's normal (the polygon's Newell
//! normal, or the disk's normal), so the prisms the flow sweeps from them all have the same
//! orientation where the flow crosses the seed along that normal.

use std::collections::HashMap;

use glam::DVec3;
use tetvis_mesh::predicates::{self, Orientation};

use crate::FlowError;

/// Where smoke is released.
#[derive(Clone, Debug, PartialEq)]
pub enum Seed {
    /// A polygon, its vertices in order (planar or not; at least 3, not all collinear).
    Polygon(Vec<[f64; 3]>),
    /// A disk.
    Disk {
        /// Its centre.
        center: [f64; 3],
        /// Its normal (any length but zero).
        normal: [f64; 3],
        /// Its radius, > 0.
        radius: f64,
    },
}

/// The seed, triangulated.
#[derive(Clone, Debug)]
pub(crate) struct SeedMesh {
    pub points: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    pub area: f64,
}

fn numbers(what: &'static str, text: &str, part: &str) -> Result<Vec<f64>, FlowError> {
    part.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    FlowError::parse(what, text, format!("{v:?} is not a finite number"))
                })
        })
        .collect()
}

impl Seed {
    /// `x,y,z;x,y,z;...`.
    ///
    /// # Errors
    /// [`FlowError::Parse`] for text that is not a list of points.
    pub fn parse_polygon(text: &str) -> Result<Self, FlowError> {
        let mut pts = Vec::new();
        for part in text.split(';').filter(|p| !p.trim().is_empty()) {
            let v = numbers("seed polygon", text, part)?;
            let [x, y, z] = v[..] else {
                return Err(FlowError::parse(
                    "seed polygon",
                    text,
                    format!("{part:?} is not a point x,y,z"),
                ));
            };
            pts.push([x, y, z]);
        }
        Ok(Self::Polygon(pts))
    }

    /// `CX,CY,CZ,NX,NY,NZ,R`.
    ///
    /// # Errors
    /// [`FlowError::Parse`] for text that is not seven numbers.
    pub fn parse_disk(text: &str) -> Result<Self, FlowError> {
        let v = numbers("seed disk", text, text)?;
        let [cx, cy, cz, nx, ny, nz, r] = v[..] else {
            return Err(FlowError::parse(
                "seed disk",
                text,
                "expected CX,CY,CZ,NX,NY,NZ,R (centre, normal, radius)",
            ));
        };
        Ok(Self::Disk {
            center: [cx, cy, cz],
            normal: [nx, ny, nz],
            radius: r,
        })
    }

    /// The seed's size: the largest distance between two polygon vertices, or the disk's
    /// diameter.
    #[must_use]
    pub fn size(&self) -> f64 {
        match self {
            Self::Polygon(p) => {
                let mut d: f64 = 0.0;
                for (i, a) in p.iter().enumerate() {
                    for b in &p[i + 1..] {
                        d = d.max(DVec3::from(*a).distance(DVec3::from(*b)));
                    }
                }
                d
            }
            Self::Disk { radius, .. } => 2.0 * radius,
        }
    }

    /// Checks the seed: a polygon of at least 3 finite points, not all collinear; a disk
    /// of positive radius and non-zero normal.
    ///
    /// # Errors
    /// [`FlowError::BadSeed`] naming the problem.
    pub fn validate(&self) -> Result<(), FlowError> {
        match self {
            Self::Polygon(p) => {
                if p.len() < 3 {
                    return Err(FlowError::BadSeed(format!(
                        "a seed polygon needs at least 3 points, not {}",
                        p.len()
                    )));
                }
                if let Some(q) = p.iter().find(|q| !q.iter().all(|c| c.is_finite())) {
                    return Err(FlowError::BadSeed(format!(
                        "the seed point {q:?} is not finite"
                    )));
                }
                let a = p[0];
                let Some(b) = p.iter().find(|q| **q != a) else {
                    return Err(FlowError::BadSeed(
                        "the seed polygon's points are all the same point".into(),
                    ));
                };
                if p.iter().all(|&c| predicates::collinear(a, *b, c)) {
                    return Err(FlowError::BadSeed(
                        "the seed polygon is degenerate: its points are collinear".into(),
                    ));
                }
                Ok(())
            }
            Self::Disk {
                center,
                normal,
                radius,
            } => {
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(FlowError::BadSeed(format!(
                        "the seed disk's radius must be positive, not {radius}"
                    )));
                }
                let n = DVec3::from(*normal);
                if !(n.is_finite() && n.length() > 0.0 && DVec3::from(*center).is_finite()) {
                    return Err(FlowError::BadSeed(
                        "the seed disk needs a finite centre and a non-zero normal".into(),
                    ));
                }
                Ok(())
            }
        }
    }

    /// The seed's normal: the polygon's Newell normal or the disk's normal, unit length.
    #[must_use]
    pub fn normal(&self) -> DVec3 {
        match self {
            Self::Polygon(p) => newell(p).normalize_or_zero(),
            Self::Disk { normal, .. } => DVec3::from(*normal).normalize_or_zero(),
        }
    }

    /// Triangulates the seed with points about `spacing` apart.
    pub(crate) fn triangulate(&self, spacing: f64) -> Result<SeedMesh, FlowError> {
        self.validate()?;
        if !(spacing.is_finite() && spacing > 0.0) {
            return Err(FlowError::BadOption(format!(
                "the seed spacing must be positive and finite, not {spacing}"
            )));
        }
        let (points, triangles) = match self {
            Self::Polygon(p) => polygon(p, spacing)?,
            Self::Disk {
                center,
                normal,
                radius,
            } => disk(DVec3::from(*center), DVec3::from(*normal), *radius, spacing)?,
        };
        let area = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| points[v as usize]);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum();
        Ok(SeedMesh {
            points,
            triangles,
            area,
        })
    }
}

/// The Newell normal (twice the vector area) of a closed polygon.
fn newell(p: &[[f64; 3]]) -> DVec3 {
    let c = p.iter().fold(DVec3::ZERO, |s, q| s + DVec3::from(*q)) / p.len() as f64;
    (0..p.len())
        .map(|i| (DVec3::from(p[i]) - c).cross(DVec3::from(p[(i + 1) % p.len()]) - c))
        .sum()
}

/// The most points a seed may have.
const MAX_SEED_POINTS: usize = 1_000_000;

fn too_many(n: f64) -> Result<(), FlowError> {
    if n > MAX_SEED_POINTS as f64 {
        return Err(FlowError::BadOption(format!(
            "the seed spacing gives about {n:.0} seed points (at most {MAX_SEED_POINTS}): \
             choose a larger --seed-spacing"
        )));
    }
    Ok(())
}

/// Ear clipping in the Newell plane, then each ear cut into m² triangles.
fn polygon(p: &[[f64; 3]], spacing: f64) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), FlowError> {
    let n = newell(p).normalize_or_zero();
    let u = n.any_orthonormal_vector();
    let w = n.cross(u);
    let flat: Vec<[f64; 2]> = p
        .iter()
        .map(|q| {
            let q = DVec3::from(*q);
            [q.dot(u), q.dot(w)]
        })
        .collect();
    // Ear clipping: the polygon is counter-clockwise about n in (u, w).
    let mut idx: Vec<usize> = (0..p.len()).collect();
    let mut ears: Vec<[usize; 3]> = Vec::new();
    while idx.len() > 3 {
        let m = idx.len();
        let found = (0..m).find(|&i| {
            let (a, b, c) = (idx[(i + m - 1) % m], idx[i], idx[(i + 1) % m]);
            if predicates::orient2d(flat[a], flat[b], flat[c]) != Orientation::Positive {
                return false;
            }
            idx.iter().all(|&q| {
                q == a
                    || q == b
                    || q == c
                    || predicates::orient2d(flat[a], flat[b], flat[q]) == Orientation::Negative
                    || predicates::orient2d(flat[b], flat[c], flat[q]) == Orientation::Negative
                    || predicates::orient2d(flat[c], flat[a], flat[q]) == Orientation::Negative
            })
        });
        let Some(i) = found else {
            return Err(FlowError::BadSeed(
                "the seed polygon intersects itself (no ear to clip in its plane)".into(),
            ));
        };
        ears.push([idx[(i + m - 1) % m], idx[i], idx[(i + 1) % m]]);
        idx.remove(i);
    }
    if predicates::orient2d(flat[idx[0]], flat[idx[1]], flat[idx[2]]) == Orientation::Positive {
        ears.push([idx[0], idx[1], idx[2]]);
    }
    let v = |i: usize| DVec3::from(p[i]);
    let longest = ears
        .iter()
        .flat_map(|&[a, b, c]| [(a, b), (b, c), (c, a)])
        .map(|(a, b)| v(a).distance(v(b)))
        .fold(0.0, f64::max);
    let m = (longest / spacing).ceil().max(1.0);
    too_many(m * m * ears.len() as f64)?;
    let m = m as usize;
    let mut points: Vec<DVec3> = Vec::new();
    let mut ids: HashMap<[u64; 3], u32> = HashMap::new();
    let mut id = |x: DVec3, points: &mut Vec<DVec3>| {
        *ids.entry(x.to_array().map(f64::to_bits))
            .or_insert_with(|| {
                points.push(x);
                (points.len() - 1) as u32
            })
    };
    let mut triangles = Vec::new();
    for &[ia, ib, ic] in &ears {
        let (a, b, c) = (v(ia), v(ib), v(ic));
        // A point on an edge is made from the edge's ends in the order of their indices,
        // so both ears that share the edge make the same bits.
        let on_edge = |i0: usize, i1: usize, n: usize| {
            if i0 < i1 {
                v(i0) + (v(i1) - v(i0)) * (n as f64 / m as f64)
            } else {
                v(i1) + (v(i0) - v(i1)) * ((m - n) as f64 / m as f64)
            }
        };
        let at = |i: usize, j: usize| {
            let k = m - i - j;
            if j == 0 {
                on_edge(ia, ib, i)
            } else if i == 0 {
                on_edge(ia, ic, j)
            } else if k == 0 {
                on_edge(ib, ic, j)
            } else {
                a + (b - a) * (i as f64 / m as f64) + (c - a) * (j as f64 / m as f64)
            }
        };
        let mut grid = vec![0u32; (m + 1) * (m + 1)];
        for i in 0..=m {
            for j in 0..=m - i {
                grid[i * (m + 1) + j] = id(at(i, j), &mut points);
            }
        }
        let g = |i: usize, j: usize| grid[i * (m + 1) + j];
        for i in 0..m {
            for j in 0..m - i {
                triangles.push([g(i, j), g(i + 1, j), g(i, j + 1)]);
                if i + j + 1 < m {
                    triangles.push([g(i + 1, j), g(i + 1, j + 1), g(i, j + 1)]);
                }
            }
        }
    }
    Ok((points, triangles))
}

/// Rings of 6k points, strips triangulated by angle.
fn disk(
    center: DVec3,
    normal: DVec3,
    radius: f64,
    spacing: f64,
) -> Result<(Vec<DVec3>, Vec<[u32; 3]>), FlowError> {
    let n = normal.normalize();
    let u = n.any_orthonormal_vector();
    let w = n.cross(u);
    let m = (radius / spacing).ceil().max(1.0);
    too_many(3.0 * m * m)?;
    let m = m as usize;
    let mut points = vec![center];
    let mut triangles = Vec::new();
    let mut inner: Vec<u32> = vec![0];
    for k in 1..=m {
        let r = radius * k as f64 / m as f64;
        let count = 6 * k;
        let first = points.len() as u32;
        for i in 0..count {
            let a = std::f64::consts::TAU * i as f64 / count as f64;
            points.push(center + (u * a.cos() + w * a.sin()) * r);
        }
        let outer: Vec<u32> = (0..count as u32).map(|i| first + i).collect();
        // Merge the two rings by angle fraction: i/n_in against j/n_out.
        let (ni, no) = (inner.len(), outer.len());
        let (mut i, mut j) = (0, 0);
        while i < ni || j < no {
            let next_in = (i + 1) as f64 / ni as f64;
            let next_out = (j + 1) as f64 / no as f64;
            if j < no && (i >= ni || next_out <= next_in || ni == 1) {
                triangles.push([inner[i % ni], outer[j], outer[(j + 1) % no]]);
                j += 1;
            } else {
                triangles.push([inner[i % ni], outer[j % no], inner[(i + 1) % ni]]);
                i += 1;
            }
            if ni == 1 && j == no {
                break;
            }
        }
        inner = outer;
    }
    Ok((points, triangles))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(mesh: &SeedMesh, normal: DVec3) {
        // Counter-clockwise about the normal, and every interior edge in two triangles.
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|v| mesh.points[v as usize]);
            assert!((b - a).cross(c - a).dot(normal) > 0.0, "{t:?}");
            for (x, y) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                assert!(
                    !edges.contains_key(&(x, y)),
                    "edge used twice in one direction"
                );
                edges.insert((x, y), 1);
            }
        }
        let boundary = edges
            .keys()
            .filter(|(x, y)| !edges.contains_key(&(*y, *x)))
            .count();
        assert!(boundary > 0);
    }

    #[test]
    fn a_square_is_cut_into_similar_triangles_of_its_area() {
        let s = Seed::parse_polygon("0,0,0;1,0,0;1,1,0;0,1,0").expect("seed");
        let m = s.triangulate(0.25).expect("mesh");
        assert!((m.area - 1.0).abs() < 1e-12, "{}", m.area);
        // Ears of edge √2 → m = 6: 2 ears × 36.
        assert_eq!(m.triangles.len(), 72);
        assert_eq!(m.points.len(), 49);
        check(&m, DVec3::Z);
    }

    #[test]
    fn a_non_convex_polygon_is_ear_clipped() {
        let s = Seed::parse_polygon("0,0,0;2,0,0;2,2,0;1,0.5,0;0,2,0").expect("seed");
        let m = s.triangulate(10.0).expect("mesh");
        assert_eq!(m.triangles.len(), 3);
        let area = 4.0 - 0.5 * 2.0 * 1.5;
        assert!((m.area - area).abs() < 1e-12, "{}", m.area);
        check(&m, DVec3::Z);
    }

    #[test]
    fn a_disk_has_rings_of_6k_points() {
        let s = Seed::parse_disk("0,0,1,0,0,2,1").expect("seed");
        let m = s.triangulate(0.25).expect("mesh");
        assert_eq!(m.points.len(), 1 + 6 + 12 + 18 + 24);
        assert_eq!(m.triangles.len(), 6 * 16);
        check(&m, DVec3::Z);
        // The inscribed 24-gon's area.
        let a = 0.5 * 24.0 * (std::f64::consts::TAU / 24.0).sin();
        assert!((m.area - a).abs() < 1e-12, "{} {a}", m.area);
    }

    #[test]
    fn degenerate_seeds_are_refused() {
        for text in [
            "0,0,0;1,1,1",
            "0,0,0;1,1,1;2,2,2;3,3,3",
            "0,0,0;0,0,0;0,0,0",
        ] {
            let s = Seed::parse_polygon(text).expect("parses");
            assert!(matches!(s.validate(), Err(FlowError::BadSeed(_))), "{text}");
        }
        assert!(Seed::parse_polygon("0,0;1,1,1;2,2,2").is_err());
        assert!(Seed::parse_disk("0,0,0,0,0,0,1")
            .expect("parses")
            .validate()
            .is_err());
        assert!(Seed::parse_disk("0,0,0,0,0,1,0")
            .expect("parses")
            .validate()
            .is_err());
        assert!(Seed::parse_disk("0,0,0,0,0,1").is_err());
    }
}
