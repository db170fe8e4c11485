//! Projected tetrahedra (Shirley & Tuchman, "A polygonal approximation to direct scalar
//! volume rendering", 1990):
//! [`RenderMethod::ProjectedTetrahedra`](crate::RenderMethod::ProjectedTetrahedra).
//!
//! The frame ([`crate::ordered`]) hands the painter (`PtPainter`) the cells back to front, one tile at a
//! time; each cell is composited over the pixel centres it covers.
//!
//! 1. **Classification** (`classify.rs`): the exact signs of the affine dependency of the
//!    four projected vertices give class 1 (a vertex inside the triangle of the others:
//!    3 triangles around that thick vertex), class 2 (two projected edges cross: 4
//!    triangles around the crossing) or a degenerate class (a vertex on an edge, two
//!    vertices on one screen point, a face seen edge-on: 2 or 1 triangles; all four on a
//!    line: nothing). Which surface is in front at the thick point is the exact sign of
//!    the tetrahedron's orientation in screen space (column, row, q), with q the depth
//!    (orthographic) or −1/depth (perspective), in which planes stay planes; a zero
//!    volume draws nothing.
//! 2. **Coverage**: every triangle goes through the exact top-left rasterizer
//!    (`ordered::raster::spans`) with the stored vertex positions only. Class 1 triangles are faces of
//!    the cell. Class 2 rasterizes the two faces around one crossing edge and splits each
//!    row of them at the other edge's line, so the rounded crossing point never decides
//!    coverage: a cell covers exactly the centres of its projection, cells sharing a face
//!    never both cover (nor both miss) a centre on it, and no triangle of one cell overlaps
//!    another.
//! 3. **Interpolation.** Over each PT triangle the front and the back surfaces are one face
//!    plane each; the PT interpolants from the thick point (thickness l, front and back
//!    scalars) to the silhouette vertices (l = 0) are exactly these planes' values, so the
//!    painter evaluates the planes of the two faces, fitted once per cell visit to the face
//!    vertices, incrementally along each span (one add per attribute and pixel). l and the
//!    front and back scalars are kept separate, never α. Orthographic: depth and scalars
//!    are affine on a plane, l = z_b − z_f. Perspective: 1/depth and scalar/depth are
//!    affine on a plane (perspective-correct interpolation, each surface with its own
//!    1/depth), scalar = (scalar/depth)/(1/depth), and l = (z_b − z_f)·|d| with d the
//!    pixel's ray direction of unit forward component. Both are exact up to round-off
//!    (the exactness argument of Kraus, Qiao & Ebert, "Projecting tetrahedra without
//!    rendering artifacts", 2004). Depths are taken relative to the cell's first vertex, so l keeps
//!    precision relative to the cell's size. Orthographic segments in front of the eye
//!    plane are clipped at it, as the ray caster's rays start there.
//! 4. **The segment** of each pixel depends on [`PtExp`]:
//!    - [`PtExp::Exact`]: `integ.segment([so_f, so_b], [sc_f, sc_b], l)`, the frame's
//!      [`Integration`](crate::optics::Integration) (Ψ table by default). With
//!      `Integration::Exact` the image equals the exact ray caster's up to round-off.
//!    - [`PtExp::Table`]: T = table(D) for the optical depth D = l·(κ_f + κ_b)/2, with κ
//!      and glow g at both ends from `integ.point`, E = L̄·(1 − T), L̄ = (g_f + g_b)/(κ_f +
//!      κ_b) (the κ-weighted mean luminance; E = l·(g_f + g_b)/2 when κ = 0). The table
//!      (`table.rs`) holds N values of 1 − e^{−D} on [0, 16], linearly interpolated.
//!    - [`PtExp::Linear`]: the thick point's exact segment (E, T), and (0, 1) at the
//!      silhouette vertices, interpolated linearly in screen space over each PT triangle.
//!
//! **Opaque surfaces.** With an opaque surface in the scene, each pixel's segment ends at the
//! surface's view depth there (`DepthBuffer::depth`; view depth is what the planes
//! interpolate): a cell wholly behind it draws nothing, a cell it cuts ends at it with the
//! scalars there interpolated linearly in depth along the segment (exact: the fields and the
//! depth are both affine along a ray), and the length shrinks in proportion.
//! [`PtExp::Table`] integrates the clipped segment as any other; [`PtExp::Linear`], whose
//! transparency is interpolated over the cell's projection and has no per-pixel depth,
//! integrates the cells the surface cuts exactly per pixel (up to the surface) and keeps its
//! interpolation for the cells wholly in front.
//!
//! **Errors** (measured by this module's tests and `render/tests/pt.rs`, which assert
//! each):
//! - [`PtExp::Exact`] against the closed form of a single tetrahedron (α = 1 − e^{−τ l ρ̄},
//!   with l and ρ̄ interpolated separately; f64, one tet of
//!   every class: class 1 with the thick vertex in front and behind, class 2, a vertex on
//!   an edge, an edge-on face, two vertices on one screen point; orthographic and
//!   perspective; one material and TFs with a colour field): ≤ 6.8e-14 per channel
//!   (asserted ≤ 1e-12).
//! - [`PtExp::Exact`] with `Integration::Exact` against the exact ray caster, f32 images
//!   (each renderer rounds once): single tets of every class, orthographic: identical
//!   bits. Globally linear density on a lattice box, a Delaunay box, a box with a hole and
//!   a carved torus, two orthographic and two perspective views: identical bits for one
//!   material; with TFs and a colour field max 6.0e-8 (one f32 ulp), RMSE ≤ 6.1e-9.
//!   **Bound asserted, orthographic and perspective alike: ≤ 5e-7 per channel and RMSE
//!   ≤ 1e-4·max**; perspective-correct interpolation makes perspective as exact as
//!   orthographic (only round-off, relative ~1e-14 in f64).
//! - No cracks or double coverage: a uniform slab of 12 × 12 × 2 lattice cubes seen along its
//!   normal (every vertical face edge-on, the two layers' vertices projecting onto each
//!   other) and obliquely: every interior pixel has the same bits, within one f32 ulp of
//!   the closed form.
//! - [`PtExp::Table`]: per segment T errs by ≤ h²/8, h = 16/(N − 1), always of one sign
//!   (the chord of a convex function), so it adds up over the cells of a ray. Against
//!   Exact on a 500-point Delaunay box (about 10 cells per ray), max (RMSE): N = 16: 0.17
//!   (5.2e-2); 64: 3.6e-2 (8.2e-3); 256: 4.0e-3 (7.6e-4); 1024: 3.4e-4 (5.8e-5); 4096:
//!   2.5e-5 (3.8e-6), second order in h. With TFs and a colour field the mean-luminance
//!   model (L̄ and κ from the segment's ends only, TF kinks inside ignored) adds a floor
//!   of 1.5e-2 max, 6.3e-4 RMSE.
//! - [`PtExp::Linear`]: exact at the thick point and the silhouette; in between α is
//!   λ·(1 − e^{−x}) instead of 1 − e^{−λx} (x the thick point's optical depth), an error
//!   of up to ≈ x²/8 for thin cells and 0.078 at x = 1. Against Exact on the same box: max
//!   7.8e-2, RMSE 8.9e-3 (one material); 9.8e-2, 1.1e-2 (TFs).
//! - Measure-zero exceptions: on a silhouette line that carries an edge-on face the
//!   thickness jumps, and a centre exactly on it goes to the side the fill rule picks,
//!   which may differ from the ray caster's tie-breaking.
//!
//! **Cost.** Per cell and tile it visits: 4 exact orient2d and one orient3d (filtered),
//! 4 plane fits, 2 or 3 triangles for the rasterizer; per pixel: 6 adds, the segment
//! integral (perspective: 2 divisions and a square root more); no allocation. Cells whose
//! opacity scalar range maps to nothing are skipped (a bit set built once per frame), and
//! so are cells whose screen box holds no pixel centre of the tile. The exact rasterizer is
//! the largest single cost (about a third of the drawing), then the per-pixel loop and the
//! integral; measured timings are in `render/benches/README.md`.

mod classify;
mod table;

use tetvis_mesh::predicates::{orient2d, orient3d, Orientation};

use crate::image::Image;
use crate::method::{FrameInputs, MethodStats, Needs, Technique};
use crate::optics::{Integration, Segment};
use crate::ordered::raster::spans;
use crate::ordered::{self, CellPainter, CellScene, CellSort, Tile};
use crate::raycast::empty_cells;
use crate::RenderError;
use classify::{classify, signs, Class};
use table::ExpTable;

/// How PT turns optical depth into transparency per pixel.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum PtExp {
    /// `exp` per pixel of the interpolated extinction times thickness (perspective-correct).
    #[default]
    Exact,
    /// The seed paper's 1D texture of transparency addressed by optical depth.
    Table {
        /// Entries of the table (≥ 2).
        entries: u32,
    },
    /// Transparency computed at the vertices and interpolated (the seed's artifacts).
    Linear,
}

/// The face opposite each vertex: its other three vertices, in increasing order.
const FACE: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];

/// Per-vertex attributes that are affine over a face in screen space: orthographic
/// (depth − base, so, sc); perspective (1/depth − base, so/depth, sc/depth).
type Attr = [f64; 3];

/// The attributes of one face plane as affine functions of the screen position.
#[derive(Copy, Clone, Debug, Default)]
struct Plane {
    a: [f64; 2],
    f: Attr,
    gx: Attr,
    gy: Attr,
}

impl Plane {
    /// The plane through the face `face` of a cell with projected vertices `p` and
    /// attributes `f` (gradient 0 when the face is seen edge-on in floating point: such a
    /// face covers no centre of positive area, and its triangles are never drawn).
    fn fit(p: &[[f64; 2]; 4], f: &[Attr; 4], face: [usize; 3]) -> Self {
        let [a, b, c] = face;
        let d1 = [p[b][0] - p[a][0], p[b][1] - p[a][1]];
        let d2 = [p[c][0] - p[a][0], p[c][1] - p[a][1]];
        let det = d1[0] * d2[1] - d1[1] * d2[0];
        let inv = if det != 0.0 && det.is_finite() {
            1.0 / det
        } else {
            0.0
        };
        let mut gx = [0.0; 3];
        let mut gy = [0.0; 3];
        for k in 0..3 {
            let (f1, f2) = (f[b][k] - f[a][k], f[c][k] - f[a][k]);
            gx[k] = (f1 * d2[1] - d1[1] * f2) * inv;
            gy[k] = (d1[0] * f2 - f1 * d2[0]) * inv;
        }
        Self {
            a: p[a],
            f: f[a],
            gx,
            gy,
        }
    }

    /// The attributes at screen point (x, y).
    #[inline]
    fn at(&self, x: f64, y: f64) -> Attr {
        let (dx, dy) = (x - self.a[0], y - self.a[1]);
        std::array::from_fn(|k| self.f[k] + self.gx[k] * dx + self.gy[k] * dy)
    }
}

/// The screen-space barycentric weight of the thick point in a PT triangle (for
/// [`PtExp::Linear`]): 0 on the silhouette edge, 1 at the thick point.
#[derive(Copy, Clone, Debug, Default)]
struct Weight {
    a: [f64; 2],
    gx: f64,
    gy: f64,
}

impl Weight {
    /// The weight of `x` in the triangle (x, a, b).
    fn of(a: [f64; 2], b: [f64; 2], x: [f64; 2]) -> Self {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let ax = dx * (x[1] - a[1]) - dy * (x[0] - a[0]);
        if ax != 0.0 && ax.is_finite() {
            Self {
                a,
                gx: -dy / ax,
                gy: dx / ax,
            }
        } else {
            Self::default()
        }
    }

    #[inline]
    fn at(&self, x: f64, y: f64) -> f64 {
        self.gx * (x - self.a[0]) + self.gy * (y - self.a[1])
    }
}

/// A PT triangle (or the part of one face's triangle) over which the front and the back
/// surface are fixed planes.
#[derive(Copy, Clone, Debug, Default)]
struct Piece {
    front: Plane,
    back: Plane,
    weight: Weight,
}

/// Class 2: the line of the other crossing edge, from `k` along `d`; pieces[0] lies where
/// `sigma`·orient(k, k + d, ·) > 0.
#[derive(Copy, Clone, Debug)]
struct Split {
    k: [f64; 2],
    d: [f64; 2],
    sigma: f64,
}

/// What one cell visit needs besides its planes.
#[derive(Copy, Clone, Debug)]
struct Local {
    /// The depth (orthographic) or 1/depth (perspective) the attributes are relative to.
    base: f64,
    /// The opacity and colour scalars when they are per cell (constant in the cell).
    so: Option<f64>,
    sc: Option<f64>,
    /// [`PtExp::Linear`]: the thick point's segment.
    thick: Segment,
    /// When the four vertices lie in one piece of both transfer functions: extinction and
    /// luminance as affine functions of the scalars there (the ray caster's fast path).
    piece: Option<Affine>,
}

/// κ = k[0] + k[1]·s_o and L = l0 + l1·s_c inside one piece of the transfer functions.
#[derive(Copy, Clone, Debug)]
struct Affine {
    k: [f64; 2],
    l0: [f64; 3],
    l1: [f64; 3],
}

impl Affine {
    /// The affine optics of a cell whose vertex scalars are `so`, `sc`, when they lie in one
    /// piece of both transfer functions.
    fn of(integ: &crate::optics::SegmentIntegrator, so: [f64; 4], sc: [f64; 4]) -> Option<Self> {
        let opt: [_; 4] = std::array::from_fn(|k| integ.vertex_optics(so[k], sc[k]));
        let piece = opt[0]?.piece;
        if opt.iter().any(|o| o.is_none_or(|o| o.piece != piece)) {
            return None;
        }
        let ext = |s: [f64; 4]| {
            let (mut lo, mut hi) = (0, 0);
            for k in 1..4 {
                if s[k] < s[lo] {
                    lo = k;
                }
                if s[k] > s[hi] {
                    hi = k;
                }
            }
            (lo, hi)
        };
        let (olo, ohi) = ext(so);
        let (clo, chi) = ext(sc);
        let (a, b) = (opt[olo]?, opt[ohi]?);
        let k1 = if so[ohi] > so[olo] {
            (b.kappa - a.kappa) / (so[ohi] - so[olo])
        } else {
            0.0
        };
        let (c, d) = (opt[clo]?, opt[chi]?);
        let l1: [f64; 3] = std::array::from_fn(|i| {
            if sc[chi] > sc[clo] {
                (d.lum[i] - c.lum[i]) / (sc[chi] - sc[clo])
            } else {
                0.0
            }
        });
        Some(Self {
            k: [a.kappa - k1 * so[olo], k1],
            l0: std::array::from_fn(|i| c.lum[i] - l1[i] * sc[clo]),
            l1,
        })
    }
}

/// One cell as a visit to a tile sees it: projected vertices, their attributes, the
/// per-visit constants and the classification signs.
#[derive(Copy, Clone, Debug)]
struct Visit {
    p: [[f64; 2]; 4],
    f: [Attr; 4],
    local: Local,
    signs: [i8; 4],
}

/// The least integer ≥ `x`, clamped to `[lo, hi]` (NaN gives `lo`; no libm call).
fn ceil_col(x: f64, lo: u32, hi: u32) -> u32 {
    if x.is_nan() || x <= f64::from(lo) {
        lo
    } else if x >= f64::from(hi) {
        hi
    } else {
        let t = x as u32;
        t + u32::from(f64::from(t) < x)
    }
}

/// The least integer > `x`, clamped to `[lo, hi]` (NaN gives `lo`).
fn above_col(x: f64, lo: u32, hi: u32) -> u32 {
    if x.is_nan() || x < f64::from(lo) {
        lo
    } else if x >= f64::from(hi) {
        hi
    } else {
        x as u32 + 1
    }
}

/// Whether `x` > 0 (false for NaN).
#[inline]
fn positive(x: f64) -> bool {
    x > 0.0
}

/// Whether some pixel centre c + ½ (c an integer) lies in [lo, hi] (conservative for
/// huge values).
#[inline]
fn holds_centre(lo: f64, hi: f64) -> bool {
    let v = hi - 0.5;
    let t = (v as i64) as f64;
    let floor = if t > v { t - 1.0 } else { t };
    floor >= lo - 0.5
}

/// The settings of projected tetrahedra
/// ([`RenderMethod::ProjectedTetrahedra`](crate::RenderMethod::ProjectedTetrahedra)).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct PtSettings {
    /// How optical depth becomes transparency per pixel.
    pub exp: PtExp,
    /// The segment integral for colour from a second field (partial pre-integration,
    /// [`Integration::PsiTable`], by default).
    pub integration: Integration,
    /// The visibility sort.
    pub sort: CellSort,
}

impl Technique for PtSettings {
    fn name(&self) -> &'static str {
        "pt"
    }

    fn settings(&self) -> String {
        format!(
            "exp={} integration={} sort={}",
            self.exp, self.integration, self.sort
        )
    }

    fn needs(&self) -> Needs {
        ordered::needs(self.sort)
    }

    fn draw(
        &self,
        inputs: &FrameInputs<'_>,
        image: &mut Image,
    ) -> Result<MethodStats, RenderError> {
        ordered::draw_cells(inputs, self.integration, image, |cells, pixels| {
            let p = PtPainter::new(cells, self.exp)?;
            Ok(cells.draw(&p, pixels))
        })
    }
}

/// Composites cells by projected tetrahedra.
pub(crate) struct PtPainter<'a> {
    scene: &'a CellScene<'a>,
    exp: PtExp,
    table: Option<ExpTable>,
    /// Cells whose opacity scalar range maps to nothing, as a bit set.
    empty: Vec<u64>,
    perspective: bool,
    /// Pixel size on the image plane (perspective: at distance 1).
    pix: f64,
    half_w: f64,
    half_h: f64,
}

impl<'a> PtPainter<'a> {
    /// Prepares PT for one frame: the exponential table of [`PtExp::Table`] and the set of
    /// empty cells.
    ///
    /// # Errors
    /// [`RenderError::BadOptions`] for a table with fewer than 2 or more than 2^24
    /// entries.
    pub(crate) fn new(scene: &'a CellScene<'a>, exp: PtExp) -> Result<Self, RenderError> {
        let table = match exp {
            PtExp::Table { entries } => Some(ExpTable::new(entries)?),
            PtExp::Exact | PtExp::Linear => None,
        };
        let (so, cell) = scene.opacity.parts();
        let empty = empty_cells(scene.mesh, so, cell, scene.integ);
        let h = f64::from(scene.camera.height());
        let (perspective, pix) = (scene.camera.is_perspective(), scene.camera.pixel_size());
        Ok(Self {
            scene,
            exp,
            table,
            empty,
            perspective,
            pix,
            half_w: 0.5 * f64::from(scene.camera.width()),
            half_h: 0.5 * h,
        })
    }

    /// The vertex attributes of cell `c` with vertices `ids` at depths `depth`.
    fn attributes(&self, c: usize, ids: [u32; 4], depth: [f64; 4]) -> (Local, [Attr; 4]) {
        let value = |v: &[f32], i: usize| v.get(i).map_or(f64::NAN, |&x| f64::from(x));
        let (so, so_cell) = self.scene.opacity.parts();
        let (sc, sc_cell) = self.scene.color.parts();
        let per = |v: &[f32], cell: bool, k: usize| {
            if cell {
                0.0
            } else {
                value(v, ids[k] as usize)
            }
        };
        let z0 = depth[0];
        let base = if self.perspective { 1.0 / z0 } else { z0 };
        let f = std::array::from_fn(|k| {
            let (o, s) = (per(so, so_cell, k), per(sc, sc_cell, k));
            if self.perspective {
                let w = 1.0 / depth[k];
                [(z0 - depth[k]) / (depth[k] * z0), o * w, s * w]
            } else {
                [depth[k] - z0, o, s]
            }
        });
        let (so_c, sc_c) = (so_cell.then(|| value(so, c)), sc_cell.then(|| value(sc, c)));
        let piece = if self.scene.integ.has_vertex_optics() {
            let at = |v: &[f32], cell: Option<f64>, k: usize| {
                cell.unwrap_or_else(|| value(v, ids[k] as usize))
            };
            Affine::of(
                self.scene.integ,
                std::array::from_fn(|k| at(so, so_c, k)),
                std::array::from_fn(|k| at(sc, sc_c, k)),
            )
        } else {
            None
        };
        let local = Local {
            base,
            so: so_c,
            sc: sc_c,
            thick: Segment::EMPTY,
            piece,
        };
        (local, f)
    }

    /// The segment's scalars and length from the front and back attributes at screen point
    /// (col, row), ending at view depth `stop` (the opaque surface's; ∞ without one), or
    /// `None` when it is empty. A segment the surface cuts ends there, its scalars at the
    /// end interpolated linearly in depth (the fields are linear along the ray, and so is
    /// the depth).
    #[inline(always)]
    fn sample(
        &self,
        local: &Local,
        fr: &Attr,
        bk: &Attr,
        col: f64,
        row: f64,
        stop: f64,
    ) -> Option<([f64; 2], [f64; 2], f64)> {
        let (mut so, mut sc, mut l);
        if self.perspective {
            let dw = fr[0] - bk[0];
            if !positive(dw) {
                return None;
            }
            // Depths from 1/depth: two divisions per pixel.
            let (zf, zb) = (1.0 / (fr[0] + local.base), 1.0 / (bk[0] + local.base));
            let x = (col - self.half_w) * self.pix;
            let y = (self.half_h - row) * self.pix;
            l = dw * zf * zb * (1.0 + x * x + y * y).sqrt();
            so = [fr[1] * zf, bk[1] * zb];
            sc = [fr[2] * zf, bk[2] * zb];
            if zb > stop {
                if !positive(stop - zf) {
                    return None;
                }
                // zb − zf = dw·zf·zb.
                let u = (stop - zf) / (dw * zf * zb);
                l *= u;
                so[1] = so[0] + u * (so[1] - so[0]);
                sc[1] = sc[0] + u * (sc[1] - sc[0]);
            }
        } else {
            let dz = bk[0] - fr[0];
            if !positive(dz) {
                return None;
            }
            so = [fr[1], bk[1]];
            sc = [fr[2], bk[2]];
            let zf = fr[0] + local.base;
            if zf < 0.0 {
                // The ray starts on the eye plane: clip the segment there.
                let zb = bk[0] + local.base;
                if !positive(zb) {
                    return None;
                }
                let t = -zf / dz;
                so[0] += t * (so[1] - so[0]);
                sc[0] += t * (sc[1] - sc[0]);
                l = zb;
            } else {
                l = dz;
            }
            let zb = bk[0] + local.base;
            if zb > stop {
                // The segment is [zb − l, zb] now (clipped at the eye plane or not).
                let z0 = zb - l;
                if !positive(stop - z0) {
                    return None;
                }
                let u = (stop - z0) / l;
                l = stop - z0;
                so[1] = so[0] + u * (so[1] - so[0]);
                sc[1] = sc[0] + u * (sc[1] - sc[0]);
            }
        }
        if let Some(v) = local.so {
            so = [v, v];
        }
        if let Some(v) = local.sc {
            sc = [v, v];
        }
        Some((so, sc, l))
    }

    /// The segment of scalars `so`, `sc` over length `l` ([`PtExp::Exact`] or
    /// [`PtExp::Table`]).
    #[inline(always)]
    fn segment(&self, local: &Local, so: [f64; 2], sc: [f64; 2], l: f64) -> Segment {
        let integ = self.scene.integ;
        let Some(table) = &self.table else {
            if let Some(a) = &local.piece {
                let kappa = |s: f64| (a.k[0] + a.k[1] * s).max(0.0);
                let lum = |s: f64| std::array::from_fn(|i| a.l0[i] + a.l1[i] * s);
                return integ.linear_piece(lum(sc[0]), lum(sc[1]), kappa(so[0]), kappa(so[1]), l);
            }
            return integ.segment(so, sc, l);
        };
        let (gf, kf) = integ.point(so[0], sc[0]);
        let (gb, kb) = integ.point(so[1], sc[1]);
        let ks = kf + kb;
        let d = 0.5 * l * ks;
        if ks > 0.0 && d.is_finite() {
            let a = table.absorbed(d);
            let r = a / ks;
            Segment {
                emitted: std::array::from_fn(|c| (gf[c] + gb[c]) * r),
                transmittance: 1.0 - a,
            }
        } else {
            Segment {
                emitted: std::array::from_fn(|c| 0.5 * l * (gf[c] + gb[c])),
                transmittance: 1.0,
            }
        }
    }

    /// The exact segment between attributes `p` and `q` (in either order of depth) at
    /// screen point `x`: the thick point's segment of [`PtExp::Linear`].
    fn thick_segment(&self, local: &Local, front: &Attr, back: &Attr, x: [f64; 2]) -> Segment {
        self.sample(local, front, back, x[0], x[1], f64::INFINITY)
            .map_or(Segment::EMPTY, |(so, sc, l)| {
                self.scene.integ.segment(so, sc, l)
            })
    }

    /// Composites `piece` over pixels `first..end` of row `j`.
    #[inline]
    fn run(&self, piece: &Piece, local: &Local, j: u32, first: u32, end: u32, tile: &mut Tile<'_>) {
        if first >= end {
            return;
        }
        let y = f64::from(j) + 0.5;
        let x0 = f64::from(first) + 0.5;
        if self.exp == PtExp::Linear {
            let thick = local.thick;
            let absorbed = 1.0 - thick.transmittance;
            let mut w = piece.weight.at(x0, y);
            let g = piece.weight.gx;
            for i in first..end {
                let u = if w > 0.0 { w.min(1.0) } else { 0.0 };
                let stop = self.scene.stop(i, j);
                if stop < f64::INFINITY && self.cut(piece, local, (i, j), stop, tile) {
                    w += g;
                    continue;
                }
                if u > 0.0 {
                    tile.over(
                        i,
                        j,
                        Segment {
                            emitted: thick.emitted.map(|e| e * u),
                            transmittance: 1.0 - u * absorbed,
                        },
                    );
                }
                w += g;
            }
            return;
        }
        let mut fr = piece.front.at(x0, y);
        let mut bk = piece.back.at(x0, y);
        let (gf, gb) = (piece.front.gx, piece.back.gx);
        for i in first..end {
            let stop = self.scene.stop(i, j);
            if let Some((so, sc, l)) = self.sample(local, &fr, &bk, f64::from(i) + 0.5, y, stop) {
                tile.over(i, j, self.segment(local, so, sc, l));
            }
            for (v, g) in fr.iter_mut().zip(gf) {
                *v += g;
            }
            for (v, g) in bk.iter_mut().zip(gb) {
                *v += g;
            }
        }
    }

    /// [`PtExp::Linear`] at pixel (i, j) with the opaque surface at view depth `stop`: when
    /// the cell reaches behind the surface there, composites its exact segment in front of
    /// it (nothing for a cell wholly behind) and returns `true`; a cell wholly in front
    /// keeps the interpolated transparency (`false`).
    fn cut(
        &self,
        piece: &Piece,
        local: &Local,
        (i, j): (u32, u32),
        stop: f64,
        tile: &mut Tile<'_>,
    ) -> bool {
        let (x, y) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
        let (fr, bk) = (piece.front.at(x, y), piece.back.at(x, y));
        let back = if self.perspective {
            1.0 / (bk[0] + local.base)
        } else {
            bk[0] + local.base
        };
        if !positive(back - stop) {
            return false;
        }
        if let Some((so, sc, l)) = self.sample(local, &fr, &bk, x, y, stop) {
            tile.over(i, j, self.segment(local, so, sc, l));
        }
        true
    }

    /// Rasterizes triangle `tri` with `pieces[0]` only, or split by `split`.
    fn region(
        &self,
        tri: [[f64; 2]; 3],
        pieces: &[Piece; 2],
        split: Option<Split>,
        local: &Local,
        tile: &mut Tile<'_>,
    ) {
        let clip = tile.clip;
        spans(tri, &clip, |j, first, end| {
            let Some(s) = split else {
                self.run(&pieces[0], local, j, first, end, tile);
                return;
            };
            // orient(k, k + d, (x, y)) = e_row − d_y·x; pieces[0] where σ·that > 0.
            let y = f64::from(j) + 0.5;
            let e_row = s.d[0] * (y - s.k[1]) + s.d[1] * s.k[0];
            let sdy = s.sigma * s.d[1];
            let (m, zero_first) = if sdy == 0.0 {
                let all = s.sigma * e_row > 0.0;
                (if all { end } else { first }, true)
            } else {
                // The boundary column: pixels with centre x < xc (σ·d_y > 0) or x > xc.
                let xc = e_row / s.d[1] - 0.5;
                if sdy > 0.0 {
                    (ceil_col(xc, first, end), true)
                } else {
                    (above_col(xc, first, end), false)
                }
            };
            let (a, b) = if zero_first { (0, 1) } else { (1, 0) };
            self.run(&pieces[a], local, j, first, m, tile);
            self.run(&pieces[b], local, j, m, end, tile);
        });
    }

    /// Class 1 with thick vertex `t`, in front when `t_front`.
    fn paint_one(&self, t: usize, t_front: bool, cell: Visit, tile: &mut Tile<'_>) {
        let Visit {
            p,
            f,
            mut local,
            signs: c,
        } = cell;
        let (p, f) = (&p, &f);
        let big = Plane::fit(p, f, FACE[t]);
        let linear = self.exp == PtExp::Linear;
        if linear {
            let far = big.at(p[t][0], p[t][1]);
            let (fr, bk) = if t_front {
                (&f[t], &far)
            } else {
                (&far, &f[t])
            };
            local.thick = self.thick_segment(&local, fr, bk, p[t]);
        }
        for o in FACE[t] {
            if c[o] == 0 {
                // The face opposite o is seen edge-on: its triangle is empty.
                continue;
            }
            let face = FACE[o];
            let mut ab = face.iter().copied().filter(|&v| v != t);
            let (Some(a), Some(b)) = (ab.next(), ab.next()) else {
                continue;
            };
            let around = Plane::fit(p, f, face);
            let (front, back) = if t_front {
                (around, big)
            } else {
                (big, around)
            };
            let weight = if linear {
                Weight::of(p[a], p[b], p[t])
            } else {
                Weight::default()
            };
            let piece = Piece {
                front,
                back,
                weight,
            };
            self.region([p[t], p[a], p[b]], &[piece; 2], None, &local, tile);
        }
    }

    /// Class 2: projected edges `ea` and `eb` cross; `a_front` when `ea` is in front.
    fn paint_two(
        &self,
        [ea, eb]: [[usize; 2]; 2],
        a_front: bool,
        cell: Visit,
        tile: &mut Tile<'_>,
    ) {
        let Visit {
            p, f, mut local, ..
        } = cell;
        let (p, f) = (&p, &f);
        let ([i, j], [k, l]) = (ea, eb);
        let plane: [Plane; 4] = std::array::from_fn(|m| Plane::fit(p, f, FACE[m]));
        let d = [p[l][0] - p[k][0], p[l][1] - p[k][1]];
        let side = |q: [f64; 2]| d[0] * (q[1] - p[k][1]) - d[1] * (q[0] - p[k][0]);
        let sigma = match orient2d(p[k], p[l], p[i]) {
            Orientation::Negative => -1.0,
            _ => 1.0,
        };
        let linear = self.exp == PtExp::Linear;
        // The crossing (only Linear's weights and thick segment use it).
        let x = if linear {
            let (si, sj) = (side(p[i]), side(p[j]));
            let u = si / (si - sj);
            let u = if u > 0.0 { u.min(1.0) } else { 0.0 };
            let x = [
                p[i][0] + u * (p[j][0] - p[i][0]),
                p[i][1] + u * (p[j][1] - p[i][1]),
            ];
            // Edge ea lies on the face opposite l, edge eb on the face opposite j.
            let (va, vb) = (plane[l].at(x[0], x[1]), plane[j].at(x[0], x[1]));
            let (fr, bk) = if a_front { (&va, &vb) } else { (&vb, &va) };
            local.thick = self.thick_segment(&local, fr, bk, x);
            x
        } else {
            [0.0; 2]
        };
        let split = Split { k: p[k], d, sigma };
        // The faces around edge ea: opposite l (i, j, k) and opposite k (i, j, l). On the
        // side of i the other surface is the face (i, k, l) (opposite j), on the side of j
        // the face (j, k, l) (opposite i).
        for (opp, m) in [(l, k), (k, l)] {
            let piece = |other: usize, v: usize| {
                let (front, back) = if a_front {
                    (plane[opp], plane[other])
                } else {
                    (plane[other], plane[opp])
                };
                let weight = if linear {
                    Weight::of(p[v], p[m], x)
                } else {
                    Weight::default()
                };
                Piece {
                    front,
                    back,
                    weight,
                }
            };
            let pieces = [piece(j, i), piece(i, j)];
            self.region([p[i], p[j], p[m]], &pieces, Some(split), &local, tile);
        }
    }
}

impl CellPainter for PtPainter<'_> {
    fn paint(&self, cell: u32, tile: &mut Tile<'_>) {
        let c = cell as usize;
        if self
            .empty
            .get(c / 64)
            .is_some_and(|w| (w >> (c % 64)) & 1 == 1)
        {
            return;
        }
        let Some(&ids) = self.scene.mesh.cells().get(c) else {
            return;
        };
        let screen = self.scene.screen;
        let mut p = [[0.0; 2]; 4];
        let mut depth = [0.0; 4];
        for k in 0..4 {
            let v = ids[k] as usize;
            let (Some(&xy), Some(&z)) = (screen.xy.get(v), screen.depth.get(v)) else {
                return;
            };
            p[k] = xy;
            depth[k] = z;
        }
        // No centre of the tile can be covered when the cell's box misses the centres'.
        let clip = tile.clip;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in &p {
            for a in 0..2 {
                lo[a] = lo[a].min(q[a]);
                hi[a] = hi[a].max(q[a]);
            }
        }
        if hi[0] < f64::from(clip.x0) + 0.5
            || lo[0] > f64::from(clip.x1) - 0.5
            || hi[1] < f64::from(clip.y0) + 0.5
            || lo[1] > f64::from(clip.y1) - 0.5
            || !holds_centre(lo[0], hi[0])
            || !holds_centre(lo[1], hi[1])
        {
            return;
        }
        let s = signs(&p);
        let class = classify(s);
        if class == Class::Flat {
            return;
        }
        // The sign of V = Σ cₖ·qₖ, the 4×4 determinant [col, row, q, 1] (= −orient3d).
        let q = |k: usize| {
            let q = if self.perspective {
                -1.0 / depth[k]
            } else {
                depth[k]
            };
            [p[k][0], p[k][1], q]
        };
        let v: i8 = match orient3d(q(0), q(1), q(2), q(3)) {
            Orientation::Positive => -1,
            Orientation::Negative => 1,
            Orientation::Zero => return,
        };
        let (local, f) = self.attributes(c, ids, depth);
        let visit = Visit {
            p,
            f,
            local,
            signs: s,
        };
        match class {
            // The thick vertex is in front iff sign V ≠ sign c_t (q_big − q_t = −V/c_t).
            Class::One { thick } => self.paint_one(thick, v != s[thick], visit, tile),
            // q_a − q_b = V/(c_i + c_j) at the crossing, c_i + c_j > 0.
            Class::Two { a, b } => self.paint_two([a, b], v < 0, visit, tile),
            Class::Flat => {}
        }
    }
}
impl std::fmt::Display for PtExp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Exact => f.write_str("exact"),
            Self::Table { entries } => write!(f, "table:{entries}"),
            Self::Linear => f.write_str("linear"),
        }
    }
}

impl std::str::FromStr for PtExp {
    type Err = RenderError;

    /// `exact`, `table:N` (N from 2 to 2^24) or `linear`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || {
            RenderError::BadOptions(format!(
                "unknown PT exponential {s:?} (expected exact, table:N with N from 2 to \
                 16777216, or linear)"
            ))
        };
        match s {
            "exact" => Ok(Self::Exact),
            "linear" => Ok(Self::Linear),
            _ => {
                let n: u32 = s
                    .strip_prefix("table:")
                    .and_then(|n| n.parse().ok())
                    .ok_or_else(bad)?;
                if (2..=1 << 24).contains(&n) {
                    Ok(Self::Table { entries: n })
                } else {
                    Err(bad())
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
