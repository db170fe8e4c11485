//! Order-free rendering of one material
//! ([`RenderMethod::Additive`](crate::RenderMethod::Additive)): optical depths add.
//!
//! With one constant material (glow C and extinction τ per unit density, `--glow`,
//! `--absorb`) the source term C/τ is the same everywhere, so a pixel's colour depends on
//! the cells only through its optical depth X = τ·Σᵢ ∫ ρ along the ray's chord through
//! cell i (Max, Becker & Crawfis, "Flow volumes for interactive vector field
//! visualization", 1993: constant-colour smoke needs no sort):
//!
//! I = I_bg·e^{−X} + (C/τ)(1 − e^{−X})   (premultiplied: colour (C/τ)(1 − e^{−X}), alpha
//! 1 − e^{−X}; with τ = 0, colour C·Σ∫ρ and alpha 0).
//!
//! Overlapping and self-intersecting cells are therefore drawn exactly: each cell adds its
//! own chord, whatever lies around it.
//!
//! **Faces, not cells** (the divergence form). A cell's ∫ρ along a ray is F(t_out) − F(t_in),
//! F its density integrated along the ray and t_in, t_out where the ray crosses its front
//! and back faces. So each face adds, at the depth t where the pixel's ray crosses it, F(t)
//! of the cell the ray leaves and −F(t) of the cell it enters: every face is rasterized once
//! (a shared face once for both its cells), t is interpolated over its projection
//! (perspective-correct: 1/t is affine on the screen), and F is the cell's own: ρ·t for a
//! constant density (so a face between two cells of the same density adds nothing and is
//! skipped), and for a point density (linear in the cell, its gradient from
//! the four vertex values) r·u + b·u²/2 with u = t − z_min, t clamped to the cell's depth
//! range, so that only cell-sized numbers are subtracted. The projections of a cell's front
//! faces, and those of its back faces, each cover every pixel centre of its shadow exactly
//! once when the coverage is exact: centres are tested with integer edge functions on
//! screen coordinates snapped to 2⁻¹⁴ pixel (every vertex once; exact, so shared edges
//! and vertices are covered once, by the top-left rule), or, for vertices projected beyond
//! 2¹⁴ pixels, with `ordered::raster`'s exact floating-point test. An opaque surface's depth
//! and the ray's start (depth 0) clamp t, so what lies beyond or behind adds nothing.
//!
//! **When a perspective eye has vertices behind it** (inside or among the cells), each
//! cell's chord is computed per pixel instead: the ray o + t·D (D = q − p of
//! [`Camera::ray`]) lies inside the half-space of face f for t·(n_f·D) ≤ n_f·(p_f − o),
//! entering where n_f·D < 0 and leaving where n_f·D > 0; both sides are affine in the
//! pixel's image-plane offsets, and each face's plane is computed once canonically (from
//! its vertices in id order), so a ray in a shared face counts for exactly one cell.
//!
//! **The same bits in any order.** Each contribution is truncated once to a fixed-point
//! integer (2⁻ˢ, s chosen per frame so that the largest possible contribution is below
//! 2⁶²) and the integers are summed in i128: integer addition is associative, so shuffled
//! cells, any thread count and any split of the work give the same image bit for bit (a
//! face's contribution reads only the face's and its cells' own data, and −x truncates to
//! exactly the negation of x). The truncation is 2⁻⁶² of the largest contribution, far
//! below f32 output precision. Work is parallel over bands of 16 rows.
//!
//! Transfer functions and colour fields are refused: coloured smoke's colour depends on the
//! order of its cells (use `raycast`).

use rayon::prelude::*;
use tetvis_mesh::predicates::{orient2d, Orientation};
use tetvis_mesh::{TetMesh, FACE_VERTICES, NO_NEIGHBOR};

use crate::camera::Camera;
use crate::image::Image;
use crate::mapping::Scalar;
use crate::method::{Drawing, FrameInputs, MethodStats, Needs, Technique};
use crate::ordered::raster::{self, Clip, MAX_COORD};
use crate::tf::Material;
use crate::RenderError;
use tetvis_mesh::vector::{cross, dot, sub};

/// The settings of [`RenderMethod::Additive`](crate::RenderMethod::Additive) (none yet: the
/// accumulation is exact fixed point).
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq)]
pub struct AdditiveSettings;

impl Technique for AdditiveSettings {
    fn name(&self) -> &'static str {
        "additive"
    }

    fn settings(&self) -> String {
        "accumulation=fixed-point".into()
    }

    fn needs(&self) -> Needs {
        Needs {
            adjacency: true,
            drawing: Drawing::OrderFree,
            grids: false,
        }
    }

    fn draw(
        &self,
        inputs: &FrameInputs<'_>,
        image: &mut Image,
    ) -> Result<MethodStats, RenderError> {
        let mesh = inputs.mesh()?;
        let m = inputs.mapping;
        let Material::Constant { glow, absorb } = m.material else {
            return Err(refused("a transfer function"));
        };
        if m.color_field.is_some() || m.opacity_field.is_some() {
            return Err(refused("a colour or opacity field"));
        }
        let resolved = m.resolve(mesh)?;
        // The surface's view depth is the ray parameter in units of D.
        let stop = inputs.depth.map(crate::surface::DepthBuffer::depths);
        let (fragments, bytes) = additive(
            mesh,
            &resolved.opacity,
            glow,
            absorb,
            inputs.camera,
            stop,
            image.pixels_mut(),
        )?;
        Ok(MethodStats {
            fragments,
            bytes,
            counters: vec![("fragments", fragments as f64)],
            ..MethodStats::default()
        })
    }
}

fn refused(what: &str) -> RenderError {
    RenderError::BadOptions(format!(
        "--method additive draws one constant material (--glow, --absorb) and needs no \
         sort because its colour depends only on the optical depth; with {what} the \
         colour of smoke depends on the order of its cells: use --method raycast"
    ))
}

/// Rows per band of work.
const BAND: u32 = 16;

/// An affine form a + b·x + c·y of the image-plane offsets.
#[derive(Copy, Clone, Default)]
struct Affine([f64; 3]);

impl Affine {
    #[inline(always)]
    fn at(&self, x: f64, y: f64) -> f64 {
        self.0[0] + self.0[1] * x + self.0[2] * y
    }
}

/// One cell's set-up: per face the bound's numerator and denominator, and the density
/// along the ray (value at t = 0 and slope in t). `owns[k]`: the cell's outward normal of
/// face k is the face's canonical one (so of the two cells on a face exactly one owns it).
struct CellForms {
    num: [Affine; 4],
    den: [Affine; 4],
    owns: [bool; 4],
    rho0: Affine,
    rho1: Affine,
}

/// The camera's view frame.
struct View {
    eye: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    forward: [f64; 3],
    perspective: bool,
}

impl View {
    /// g·(x − o) as an affine form, where o is the ray's start (perspective: the eye;
    /// orthographic: eye + x·right + y·up).
    fn minus_origin(&self, g: [f64; 3], x: [f64; 3]) -> Affine {
        let c = dot(g, sub(x, self.eye));
        if self.perspective {
            Affine([c, 0.0, 0.0])
        } else {
            Affine([c, -dot(g, self.right), -dot(g, self.up)])
        }
    }
    /// g·D as an affine form (perspective: D = forward + x·right + y·up; orthographic:
    /// D = forward).
    fn along(&self, g: [f64; 3]) -> Affine {
        let c = dot(g, self.forward);
        if self.perspective {
            Affine([c, dot(g, self.right), dot(g, self.up)])
        } else {
            Affine([c, 0.0, 0.0])
        }
    }
}

/// The density along a pixel's ray through a cell as ρ(t) = ρ0 + t·ρ1 (t in units of D),
/// both affine in the image-plane offsets; `values` the four vertex densities.
fn density_forms(view: &View, p: [[f64; 3]; 4], values: [f64; 4]) -> (Affine, Affine) {
    if values.iter().all(|&v| v == values[0]) {
        return (Affine([values[0], 0.0, 0.0]), Affine::default());
    }
    // ρ linear: ∇ρ = −Σ sᵢ Nᵢ / (6V), Nᵢ the outward normal (twice the area) of the face
    // opposite vertex i.
    let six_v = dot(sub(p[1], p[0]), cross(sub(p[2], p[0]), sub(p[3], p[0])));
    if six_v <= 0.0 {
        return (Affine([values[0], 0.0, 0.0]), Affine::default());
    }
    let mut g = [0.0; 3];
    for (i, f) in FACE_VERTICES.iter().enumerate() {
        let n = cross(sub(p[f[1]], p[f[0]]), sub(p[f[2]], p[f[0]]));
        for k in 0..3 {
            g[k] -= values[i] * n[k] / six_v;
        }
    }
    // ρ(o + tD) = ρ(p0) + g·(o − p0) + t·g·D.
    let m = view.minus_origin(g, p[0]);
    (
        Affine([values[0] - m.0[0], -m.0[1], -m.0[2]]),
        view.along(g),
    )
}

/// The cell's forms; `ids` its vertex ids, `values` the four vertex densities (all equal
/// for a cell field).
///
/// Each face's plane is computed in one canonical way, from its vertices in increasing id
/// order, and negated (exactly) in the cell that sees it the other way round: the two
/// cells on a face then get exactly opposite forms, so a ray leaves one where it enters the
/// other to the bit, and a ray lying in the face's plane (denominator and numerator both
/// 0) is inside exactly one of them, the one that owns the canonical normal.
fn forms(view: &View, ids: [u32; 4], p: [[f64; 3]; 4], values: [f64; 4]) -> CellForms {
    let mut num = [Affine::default(); 4];
    let mut den = [Affine::default(); 4];
    let mut owns = [true; 4];
    for (i, f) in FACE_VERTICES.iter().enumerate() {
        let mut v = [f[0], f[1], f[2]];
        // Sort by id, counting swaps: an odd count reverses the orientation.
        let mut odd = false;
        for (x, y) in [(0, 1), (1, 2), (0, 1)] {
            if ids[v[x]] > ids[v[y]] {
                v.swap(x, y);
                odd = !odd;
            }
        }
        let mut n = cross(sub(p[v[1]], p[v[0]]), sub(p[v[2]], p[v[0]]));
        if odd {
            n = n.map(|c| -c);
        }
        owns[i] = !odd;
        num[i] = view.minus_origin(n, p[v[0]]);
        den[i] = view.along(n);
    }
    let (rho0, rho1) = density_forms(view, p, values);
    CellForms {
        num,
        den,
        owns,
        rho0,
        rho1,
    }
}

/// Draws the optical depth of every cell into `pixels` (premultiplied RGBA). `stop`: per
/// pixel, the view depth where an opaque surface ends the ray (the ray parameter in units
/// of D: the distance along the unit direction divided by |D|).
/// Returns the pixel–cell pairs integrated and the bytes allocated.
///
/// # Errors
/// [`RenderError::BadOptions`] for a density below zero.
pub(crate) fn additive(
    mesh: &TetMesh,
    density: &Scalar<'_>,
    glow: [f64; 3],
    absorb: f64,
    camera: &Camera,
    stop: Option<&[f64]>,
    pixels: &mut [[f32; 4]],
) -> Result<(u64, usize), RenderError> {
    additive_with(mesh, density, glow, absorb, camera, stop, pixels, true)
}

/// [`additive`]; `snapping`: the face path may cover pixels on snapped coordinates (false:
/// always the floating-point rasterizer, for tests).
#[allow(clippy::too_many_arguments)]
fn additive_with(
    mesh: &TetMesh,
    density: &Scalar<'_>,
    glow: [f64; 3],
    absorb: f64,
    camera: &Camera,
    stop: Option<&[f64]>,
    pixels: &mut [[f32; 4]],
    snapping: bool,
) -> Result<(u64, usize), RenderError> {
    let (values, per_cell) = density.parts();
    if let Some(i) = values.iter().position(|&v| v < 0.0) {
        return Err(RenderError::BadOptions(format!(
            "the density is negative ({}) at {} {i}: smoke has no negative density",
            values[i],
            if per_cell { "cell" } else { "point" }
        )));
    }
    let Some(bounds) = mesh.bounds() else {
        return Ok((0, 0));
    };
    let (right, up, forward) = camera.basis();
    let set = Setup {
        view: View {
            eye: camera.eye(),
            right,
            up,
            forward,
            perspective: camera.is_perspective(),
        },
        camera,
        stop,
        values,
        per_cell,
        glow,
        absorb,
    };
    let proj: Vec<(f64, f64, f64)> = mesh
        .points()
        .par_iter()
        .map(|&p| camera.project(p))
        .collect();
    let drawable = proj.iter().all(|&(c, r, d)| {
        (d > 0.0 || !set.view.perspective) && c.abs() < MAX_COORD && r.abs() < MAX_COORD
    });
    Ok(if drawable {
        by_faces(mesh, &proj, &set, pixels, snapping)
    } else {
        by_cells(mesh, &bounds, &set, pixels)
    })
}

/// What both paths read.
struct Setup<'a> {
    view: View,
    camera: &'a Camera,
    stop: Option<&'a [f64]>,
    values: &'a [f32],
    per_cell: bool,
    glow: [f64; 3],
    absorb: f64,
}

impl Setup<'_> {
    /// The four vertex densities of cell `ci` (all equal for a cell field).
    fn cell_value(&self, cells: &[[u32; 4]], ci: usize) -> [f64; 4] {
        if self.per_cell {
            [f64::from(self.values[ci]); 4]
        } else {
            cells[ci].map(|v| f64::from(self.values[v as usize]))
        }
    }

    /// Pixel (i, j)'s image-plane offsets, the length of its ray direction D, and where its
    /// opaque surface stops it (in units of D).
    #[inline]
    fn ray(&self, i: u32, j: u32) -> (f64, f64, f64, f64) {
        let (x, y) = self.camera.pixel_offset(i, j);
        let len = if self.view.perspective {
            (1.0 + x * x + y * y).sqrt()
        } else {
            1.0
        };
        let w = self.camera.width();
        let t_max = self.stop.map_or(f64::INFINITY, |s| s[(j * w + i) as usize]);
        (x, y, len, t_max)
    }

    /// Shades one band's optical depths, held in fixed point with `scale`.
    fn finish(&self, rows: &mut [[f32; 4]], acc: &[i128], scale: f64) {
        for (px, a) in rows.iter_mut().zip(acc) {
            *px = shade(*a as f64 / scale, self.glow, self.absorb);
        }
    }
}

/// 2^s for contributions of magnitude at most `largest`: each one, scaled and truncated
/// toward zero, fits an i64 (below 2⁶²), and 2⁶⁴ of them fit the i128 sum.
fn fixed_point(largest: f64) -> f64 {
    if !(largest > 0.0 && largest.is_finite()) {
        return 1.0;
    }
    let room = 62.0 - largest.log2().ceil();
    2f64.powi(room.clamp(-1000.0, 1000.0) as i32)
}

/// A contribution in fixed point: scaled, truncated toward zero (so −x gives exactly the
/// negation of x), widened for the sum.
#[inline(always)]
fn fixed(v: f64) -> i128 {
    i128::from(v as i64)
}

/// The image-plane offsets of the pixel columns and rows, and per pixel the length of the
/// ray direction D and where an opaque surface stops the ray (in units of D).
struct Rays<'a> {
    x: Vec<f64>,
    y: Vec<f64>,
    /// |D| per pixel, row-major.
    len: Vec<f64>,
    stop: Option<&'a [f64]>,
}

impl<'a> Rays<'a> {
    fn new(set: &Setup<'a>) -> Self {
        let cam = set.camera;
        let (w, h) = (cam.width(), cam.height());
        let x: Vec<f64> = (0..w).map(|i| cam.pixel_offset(i, 0).0).collect();
        let y: Vec<f64> = (0..h).map(|j| cam.pixel_offset(0, j).1).collect();
        let len = if set.view.perspective {
            y.par_iter()
                .flat_map_iter(|&b| x.iter().map(move |&a| (1.0 + a * a + b * b).sqrt()))
                .collect()
        } else {
            vec![1.0; (w * h) as usize]
        };
        Self {
            x,
            y,
            len,
            stop: set.stop,
        }
    }

    /// Where the surface stops the ray of the band pixel `k` (band from row `y0`), in
    /// units of D.
    #[inline(always)]
    fn t_max(&self, y0: u32, k: usize) -> f64 {
        match self.stop {
            None => f64::INFINITY,
            Some(s) => s[y0 as usize * self.x.len() + k],
        }
    }
}

/// Per cell, for the face path: its depth range along the view, and the density integral
/// F(t) = r·u + b·u²/2 from its nearest depth (u = t − zmin, t clamped to the range).
#[derive(Copy, Clone, Default)]
struct CellDepth {
    zmin: f64,
    zmax: f64,
    r: Affine,
    b: Affine,
    /// The density is constant (`r` is, and `b` is zero).
    flat: bool,
}

impl CellDepth {
    /// F(t): ρ·t for a constant density (any offset cancels between a cell's entry and
    /// exit), else measured from the cell's nearest depth so that only cell-sized numbers
    /// are subtracted.
    #[inline(always)]
    fn integral(&self, t: f64, x: f64, y: f64) -> f64 {
        if self.flat {
            return self.r.0[0] * t;
        }
        let u = t.clamp(self.zmin, self.zmax) - self.zmin;
        u * (self.r.at(x, y) + 0.5 * u * self.b.at(x, y))
    }
}

/// A face to rasterize: its vertices in increasing id order, its two cells (`b` =
/// `NO_NEIGHBOR` on the boundary), and whether the ray leaves `a` through it.
#[derive(Copy, Clone)]
struct Face {
    v: [u32; 3],
    a: u32,
    b: u32,
    leaves_a: bool,
}

/// The divergence form: a cell's ∫ρ along a ray is F(t_out) − F(t_in), and t_out, t_in are
/// where the ray crosses its faces, so each face adds F(t) of the cell the ray leaves and
/// subtracts F(t) of the cell it enters, at the depth t interpolated over the face's
/// projection. Each face is rasterized once with the exact top-left rule (shared faces once
/// for both cells), and the projections of one cell's front faces and of its back faces
/// each cover every pixel centre of its shadow exactly once: the sum is exact per pixel,
/// whatever the overlaps. Needs every vertex in front of a perspective eye.
fn by_faces(
    mesh: &TetMesh,
    proj: &[(f64, f64, f64)],
    set: &Setup<'_>,
    pixels: &mut [[f32; 4]],
    snapping: bool,
) -> (u64, usize) {
    let cam = set.camera;
    let (w, h) = (cam.width(), cam.height());
    let cells = mesh.cells();
    let pts = mesh.points();
    let offset = |c: f64, r: f64| -> (f64, f64) {
        let px = cam.pixel_size();
        ((c - 0.5 * f64::from(w)) * px, (0.5 * f64::from(h) - r) * px)
    };
    let info: Vec<(CellDepth, f64)> = (0..cells.len())
        .into_par_iter()
        .map(|ci| {
            let c = cells[ci];
            let z = c.map(|v| proj[v as usize].2);
            let zmin = z.iter().copied().fold(f64::INFINITY, f64::min);
            let zmax = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let (rho0, rho1) = density_forms(
                &set.view,
                c.map(|v| pts[v as usize]),
                set.cell_value(cells, ci),
            );
            let r = Affine(std::array::from_fn(|k| rho0.0[k] + rho1.0[k] * zmin));
            let flat = rho1.0 == [0.0; 3] && r.0[1] == 0.0 && r.0[2] == 0.0;
            let d = CellDepth {
                zmin,
                zmax,
                r,
                b: rho1,
                flat,
            };
            // |F| over the cell's screen box: the forms are affine, largest at its corners.
            let (mut lo, mut hi) = (
                (f64::INFINITY, f64::INFINITY),
                (f64::NEG_INFINITY, f64::NEG_INFINITY),
            );
            for v in c {
                let (col, row, _) = proj[v as usize];
                let (x, y) = offset(col, row);
                lo = (lo.0.min(x), lo.1.min(y));
                hi = (hi.0.max(x), hi.1.max(y));
            }
            // A constant density's F is ρ·t, t at most the cell's farthest depth.
            let u = if flat { zmax.max(0.0) } else { zmax - zmin };
            let mut bound: f64 = 0.0;
            for (x, y) in [(lo.0, lo.1), (lo.0, hi.1), (hi.0, lo.1), (hi.0, hi.1)] {
                let len = if set.view.perspective {
                    (1.0 + x * x + y * y).sqrt()
                } else {
                    1.0
                };
                bound = bound.max(len * u * (d.r.at(x, y).abs() + 0.5 * u * d.b.at(x, y).abs()));
            }
            (d, bound)
        })
        .collect();
    let largest = info.iter().map(|i| i.1).fold(0.0, f64::max) * 2.0001;
    let info: Vec<CellDepth> = info.into_iter().map(|i| i.0).collect();
    // The screen orientation of a face whose outward normal points at the viewer.
    let front = {
        let (r, u, f) = cam.basis();
        let p0: [f64; 3] = std::array::from_fn(|k| cam.eye()[k] + 2.0 * f[k]);
        let p1: [f64; 3] = std::array::from_fn(|k| p0[k] + r[k]);
        let p2: [f64; 3] = std::array::from_fn(|k| p0[k] + u[k]);
        let s = |p: [f64; 3]| {
            let (c, r, _) = cam.project(p);
            [c, r]
        };
        let o = orient2d(s(p0), s(p1), s(p2));
        // (p1 − p0) × (p2 − p0) = r × u: towards the eye when it is against f.
        if dot(cross(r, u), f) < 0.0 {
            o
        } else {
            match o {
                Orientation::Positive => Orientation::Negative,
                Orientation::Negative => Orientation::Positive,
                Orientation::Zero => Orientation::Zero,
            }
        }
    };
    let adj = mesh.adjacency().as_slice();
    let screen = |v: u32| [proj[v as usize].0, proj[v as usize].1];
    let faces: Vec<Face> = (0..cells.len())
        .into_par_iter()
        .flat_map_iter(|ci| {
            (0..4).filter_map(move |i| {
                let nb = adj[4 * ci + i];
                if nb != NO_NEIGHBOR && (nb as usize) < ci {
                    return None;
                }
                let f = FACE_VERTICES[i].map(|k| cells[ci][k]);
                let o = orient2d(screen(f[0]), screen(f[1]), screen(f[2]));
                if o == Orientation::Zero {
                    return None;
                }
                let mut v = f;
                v.sort_unstable();
                Some(Face {
                    v,
                    a: ci as u32,
                    b: nb,
                    leaves_a: o != front,
                })
            })
        })
        .collect();
    let scale = fixed_point(largest);
    let bands = h.div_ceil(BAND);
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); bands as usize];
    for (fi, f) in faces.iter().enumerate() {
        let rows = f.v.map(|v| proj[v as usize].1);
        let lo = rows.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = rows.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (r0, r1) = (
            (lo - 0.5).ceil().max(0.0),
            (hi - 0.5).floor().min(f64::from(h) - 1.0),
        );
        if r0 <= r1 {
            for band in r0 as u32 / BAND..=r1 as u32 / BAND {
                lists[band as usize].push(fi as u32);
            }
        }
    }
    let perspective = set.view.perspective;
    let rays = Rays::new(set);
    // Exact integer coverage on snapped coordinates when every vertex projects within
    // 2¹⁴ pixels; else the floating-point rasterizer (exact for the stored coordinates).
    let snapped: Option<Vec<[i64; 2]>> = (snapping
        && proj
            .iter()
            .all(|&(c, r, _)| c.abs() < snap::LIMIT && r.abs() < snap::LIMIT))
    .then(|| {
        proj.iter()
            .map(|&(c, r, _)| [snap::snap(c), snap::snap(r)])
            .collect()
    });
    let fragments = pixels
        .par_chunks_mut((BAND * w) as usize)
        .zip(lists.par_iter())
        .enumerate()
        .map(|(band, (rows, list))| {
            let y0 = band as u32 * BAND;
            let rows_here = (rows.len() / w as usize) as u32;
            let clip = Clip {
                x0: 0,
                y0,
                x1: w,
                y1: y0 + rows_here,
            };
            let mut acc = vec![0i128; rows.len()];
            let mut frags = 0u64;
            for &fi in list {
                let f = faces[fi as usize];
                let s = f.v.map(screen);
                let z = f.v.map(|v| proj[v as usize].2);
                let area = (s[1][0] - s[0][0]) * (s[2][1] - s[0][1])
                    - (s[1][1] - s[0][1]) * (s[2][0] - s[0][0]);
                let inv = 1.0 / area;
                // w1 = ((p − s0) × (s2 − s0)) / area, w2 = ((s1 − s0) × (p − s0)) / area,
                // as affine forms of the centre p.
                let (e1x, e1y) = ((s[2][1] - s[0][1]) * inv, -(s[2][0] - s[0][0]) * inv);
                let (e2x, e2y) = (-(s[1][1] - s[0][1]) * inv, (s[1][0] - s[0][0]) * inv);
                // The depth (orthographic) or its reciprocal (perspective) is affine over the
                // projected face: q(p) = q0 + (p − s0)·(gx, gy) with the weights above.
                let q = if perspective { z.map(|d| 1.0 / d) } else { z };
                let (gx, gy) = (
                    e1x * (q[1] - q[0]) + e2x * (q[2] - q[0]),
                    e1y * (q[1] - q[0]) + e2y * (q[2] - q[0]),
                );
                let ca = &info[f.a as usize];
                let cb = (f.b != NO_NEIGHBOR).then(|| &info[f.b as usize]);
                let sign = if f.leaves_a { scale } else { -scale };
                let flat = ca.flat && cb.is_none_or(|c| c.flat);
                let coef = ca.r.0[0] - cb.map_or(0.0, |c| c.r.0[0]);
                if flat && coef == 0.0 {
                    // The same constant density on both sides adds nothing.
                    continue;
                }
                let mut body = |i: u32, j: u32| {
                    let px = f64::from(i) + 0.5 - s[0][0];
                    let py = f64::from(j) + 0.5 - s[0][1];
                    let qp = q[0] + px * gx + py * gy;
                    let t = if perspective { 1.0 / qp } else { qp };
                    let k = ((j - y0) * w + i) as usize;
                    let t = t.clamp(0.0, rays.t_max(y0, k));
                    let v = if flat {
                        // Constant densities: F = ρ·t on each side.
                        coef * t
                    } else {
                        let (x, y) = (rays.x[i as usize], rays.y[j as usize]);
                        let mut v = ca.integral(t, x, y);
                        if let Some(cb) = cb {
                            v -= cb.integral(t, x, y);
                        }
                        v
                    };
                    acc[k] += fixed(sign * v * rays.len[(y0 * w) as usize + k]);
                    frags += 1;
                };
                match &snapped {
                    Some(sv) => {
                        let sq = f.v.map(|v| sv[v as usize]);
                        // The integer test decides coverage; the depth comes from the
                        // stored coordinates (the snapped ones are off by 2⁻¹⁵ pixel).
                        snap::cover(sq, y0, y0 + rows_here, w, |j, i| body(i, j));
                    }
                    None => raster::spans(s, &clip, |j, first, end| {
                        for i in first..end {
                            body(i, j);
                        }
                    }),
                }
            }
            set.finish(rows, &acc, scale);
            frags
        })
        .sum();
    let bytes = proj.len() * 24
        + info.len() * std::mem::size_of::<CellDepth>()
        + faces.len() * std::mem::size_of::<Face>()
        + lists.iter().map(|l| l.len() * 4).sum::<usize>();
    (
        fragments,
        bytes + (BAND * w) as usize * 16 * rayon::current_num_threads(),
    )
}

/// The cell path: each cell's box of pixels, its chord from its four face planes. Used when
/// vertices lie behind a perspective eye (rays start at the eye, inside the mesh).
fn by_cells(
    mesh: &TetMesh,
    bounds: &tetvis_mesh::Bounds,
    set: &Setup<'_>,
    pixels: &mut [[f32; 4]],
) -> (u64, usize) {
    let cam = set.camera;
    let (w, h) = (cam.width(), cam.height());
    let cells = mesh.cells();
    let pts = mesh.points();
    // A contribution is at most max ρ × the longest chord.
    let max_rho = set.values.iter().fold(0.0f32, |a, &b| a.max(b));
    let scale = fixed_point(f64::from(max_rho) * bounds.diagonal() * 1.0001);
    // Each cell's pixel box (columns and rows, inclusive; empty when off screen).
    let boxes: Vec<[u32; 4]> = cells
        .par_iter()
        .map(|c| pixel_box(cam, c.map(|v| pts[v as usize])))
        .collect();
    let bands = h.div_ceil(BAND);
    let mut lists: Vec<Vec<u32>> = vec![Vec::new(); bands as usize];
    for (ci, b) in boxes.iter().enumerate() {
        if b[0] <= b[2] && b[1] <= b[3] {
            for band in b[1] / BAND..=b[3] / BAND {
                lists[band as usize].push(ci as u32);
            }
        }
    }
    let fragments: u64 = pixels
        .par_chunks_mut((BAND * w) as usize)
        .zip(lists.par_iter())
        .enumerate()
        .map(|(band, (rows, list))| {
            let y0 = band as u32 * BAND;
            let rows_here = (rows.len() / w as usize) as u32;
            let mut acc = vec![0i128; rows.len()];
            let mut frags = 0u64;
            for &ci in list {
                let ci = ci as usize;
                let b = boxes[ci];
                let f = forms(
                    &set.view,
                    cells[ci],
                    cells[ci].map(|v| pts[v as usize]),
                    set.cell_value(cells, ci),
                );
                for j in b[1].max(y0)..=b[3].min(y0 + rows_here - 1) {
                    for i in b[0]..=b[2] {
                        let (x, y, len, t_max) = set.ray(i, j);
                        if let Some(v) = chord_integral(&f, x, y, t_max) {
                            let k = ((j - y0) * w + i) as usize;
                            acc[k] += fixed(v * len * scale);
                            frags += 1;
                        }
                    }
                }
            }
            set.finish(rows, &acc, scale);
            frags
        })
        .sum();
    let bytes = boxes.len() * 16 + lists.iter().map(|l| l.len() * 4).sum::<usize>();
    (
        fragments,
        bytes + (BAND * w) as usize * 16 * rayon::current_num_threads(),
    )
}

/// ∫ρ over the chord of the ray at image-plane offsets (x, y), in units of |D|, the chord
/// clipped to [0, t_max]; None when the ray misses the cell.
#[inline(always)]
fn chord_integral(f: &CellForms, x: f64, y: f64, t_max: f64) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, t_max);
    for k in 0..4 {
        let num = f.num[k].at(x, y);
        let den = f.den[k].at(x, y);
        if den > 0.0 {
            t1 = t1.min(num / den);
        } else if den < 0.0 {
            t0 = t0.max(num / den);
        } else if num < 0.0 || (num == 0.0 && !f.owns[k]) {
            return None;
        }
    }
    if t1 <= t0 {
        return None;
    }
    let r0 = f.rho0.at(x, y);
    let r1 = f.rho1.at(x, y);
    let mean = r0 + r1 * 0.5 * (t0 + t1);
    Some((t1 - t0) * mean.max(0.0))
}

/// The premultiplied pixel of optical depth Σ∫ρ.
fn shade(depth: f64, glow: [f64; 3], absorb: f64) -> [f32; 4] {
    if absorb > 0.0 {
        let x = absorb * depth;
        let a = -(-x).exp_m1();
        let c = glow.map(|g| (g / absorb * a) as f32);
        [c[0], c[1], c[2], a as f32]
    } else {
        let c = glow.map(|g| (g * depth) as f32);
        [c[0], c[1], c[2], 0.0]
    }
}

/// The pixels whose centres the cell's projection may cover: [col0, row0, col1, row1]
/// inclusive, clamped to the image (col0 > col1 when off screen). A cell reaching behind a
/// perspective eye covers the whole image (its rays start at the eye).
fn pixel_box(camera: &Camera, p: [[f64; 3]; 4]) -> [u32; 4] {
    let (w, h) = (camera.width(), camera.height());
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let mut in_front = 0;
    for q in p {
        let (c, r, d) = camera.project(q);
        if d > 0.0 || !camera.is_perspective() {
            in_front += 1;
        }
        lo = [lo[0].min(c), lo[1].min(r)];
        hi = [hi[0].max(c), hi[1].max(r)];
    }
    if in_front == 0 {
        return [1, 1, 0, 0];
    }
    if in_front < 4
        || !(lo[0].is_finite() && lo[1].is_finite() && hi[0].is_finite() && hi[1].is_finite())
    {
        return [0, 0, w - 1, h - 1];
    }
    // Pixel (i, j) has its centre at (i + ½, j + ½); one pixel of margin for round-off.
    let first = |v: f64| (v - 1.5).ceil().max(0.0);
    let last = |v: f64, n: u32| (v + 0.5).floor().min(f64::from(n) - 1.0);
    let (c0, r0) = (first(lo[0]), first(lo[1]));
    let (c1, r1) = (last(hi[0], w), last(hi[1], h));
    if c0 > c1 || r0 > r1 {
        return [1, 1, 0, 0];
    }
    [c0 as u32, r0 as u32, c1 as u32, r1 as u32]
}

mod snap;
#[cfg(test)]
mod tests;
