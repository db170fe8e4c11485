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
//! **Each cell's chord.** A pixel's ray o + t·D (D = q − p of [`Camera::ray`]) lies inside
//! the half-space of face f, n_f·x ≤ n_f·p_f, for t·(n_f·D) ≤ n_f·(p_f − o): one bound per
//! face, entering where n_f·D < 0 and leaving where n_f·D > 0. Both sides are affine in the
//! pixel's image-plane offsets (one of them constant per cell, as the view is perspective or
//! orthographic), so each cell sets up 4 pairs of affine forms once and each pixel of its
//! projected box evaluates them: t_in = max(0, entries), t_out = min(exits, the opaque
//! surface's depth). A point density is linear in the cell (its gradient from the four
//! vertex values), so its integral over the chord is the chord times the mean of its ends;
//! a cell density is constant.
//!
//! **The same bits in any order.** Each contribution ρ·l is rounded once to a fixed-point
//! integer (2⁻ˢ, s chosen per frame so that a contribution is below 2⁹⁰ and the sum of 2³⁷
//! of them cannot overflow i128) and the integers are summed: integer addition is
//! associative, so shuffled cells, any thread count and any split of the work give the
//! same image bit for bit. The rounding is 2⁻⁹¹ of the largest contribution possible, far
//! below f32 output precision. Work is parallel over bands of 16 rows.
//!
//! Transfer functions and colour fields are refused: coloured smoke's colour depends on the
//! order of its cells (use `raycast`).

use rayon::prelude::*;
use tetvis_mesh::{TetMesh, FACE_VERTICES};

use crate::camera::Camera;
use crate::image::Image;
use crate::mapping::Scalar;
use crate::method::{Drawing, FrameInputs, MethodStats, Needs, Technique};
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
            adjacency: false,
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
        let stop: Option<&[f64]> = None;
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
    // Outward face normals (FACE_VERTICES), unnormalized; N_i is opposite vertex i.
    let mut normal = [[0.0; 3]; 4];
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
        normal[i] = n;
        num[i] = view.minus_origin(n, p[v[0]]);
        den[i] = view.along(n);
    }
    // ρ linear: ∇ρ = −Σ sᵢ Nᵢ / (6V), |N_i| twice the face's area.
    let six_v = dot(sub(p[1], p[0]), cross(sub(p[2], p[0]), sub(p[3], p[0])));
    let constant = values.iter().all(|&v| v == values[0]);
    let (rho0, rho1) = if constant || six_v <= 0.0 {
        (Affine([values[0], 0.0, 0.0]), Affine::default())
    } else {
        let mut g = [0.0; 3];
        for k in 0..3 {
            g[k] = -(0..4).map(|i| values[i] * normal[i][k]).sum::<f64>() / six_v;
        }
        // ρ(o + tD) = ρ(p0) + g·(o − p0) + t·g·D.
        let m = view.minus_origin(g, p[0]);
        (
            Affine([values[0] - m.0[0], -m.0[1], -m.0[2]]),
            view.along(g),
        )
    };
    CellForms {
        num,
        den,
        owns,
        rho0,
        rho1,
    }
}

/// Draws the optical depth of every cell into `pixels` (premultiplied RGBA). `stop`: per
/// pixel, the distance along the ray (unit direction) where an opaque surface ends it.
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
    let (values, per_cell) = density.parts();
    if let Some(i) = values.iter().position(|&v| v < 0.0) {
        return Err(RenderError::BadOptions(format!(
            "the density is negative ({}) at {} {i}: smoke has no negative density",
            values[i],
            if per_cell { "cell" } else { "point" }
        )));
    }
    let (w, h) = (camera.width(), camera.height());
    let Some(bounds) = mesh.bounds() else {
        return Ok((0, 0));
    };
    let (right, up, forward) = camera.basis();
    let view = View {
        eye: camera.eye(),
        right,
        up,
        forward,
        perspective: camera.is_perspective(),
    };
    // The fixed point: the largest contribution is max ρ × the longest chord.
    let max_rho = values.iter().fold(0.0f32, |a, &b| a.max(b));
    let largest = f64::from(max_rho) * bounds.diagonal() * 1.0001;
    let shift = if largest > 0.0 {
        90 - largest.log2().ceil() as i32
    } else {
        0
    };
    let scale = 2f64.powi(shift);
    // Each cell's pixel box (columns and rows, inclusive; empty when off screen).
    let cells = mesh.cells();
    let pts = mesh.points();
    let boxes: Vec<[u32; 4]> = cells
        .par_iter()
        .map(|c| pixel_box(camera, c.map(|v| pts[v as usize])))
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
    let cell_value = |ci: usize| -> [f64; 4] {
        if per_cell {
            [f64::from(values[ci]); 4]
        } else {
            cells[ci].map(|v| f64::from(values[v as usize]))
        }
    };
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
                    &view,
                    cells[ci],
                    cells[ci].map(|v| pts[v as usize]),
                    cell_value(ci),
                );
                for j in b[1].max(y0)..=b[3].min(y0 + rows_here - 1) {
                    for i in b[0]..=b[2] {
                        let (x, y) = camera.pixel_offset(i, j);
                        let len = if view.perspective {
                            (1.0 + x * x + y * y).sqrt()
                        } else {
                            1.0
                        };
                        let k = ((j - y0) * w + i) as usize;
                        let t_max = stop.map_or(f64::INFINITY, |s| s[(j * w + i) as usize] / len);
                        if let Some(v) = chord_integral(&f, x, y, t_max) {
                            acc[k] += (v * len * scale).round() as i128;
                            frags += 1;
                        }
                    }
                }
            }
            for (px, a) in rows.iter_mut().zip(&acc) {
                let depth = *a as f64 / scale;
                *px = shade(depth, glow, absorb);
            }
            frags
        })
        .sum();
    let bytes = boxes.len() * 16 + lists.iter().map(|l| l.len() * 4).sum::<usize>();
    Ok((
        fragments,
        bytes + (BAND * w) as usize * 16 * rayon::current_num_threads(),
    ))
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

#[cfg(test)]
mod tests;
