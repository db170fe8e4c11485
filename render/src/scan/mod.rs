//! Coherent scan conversion (Max, Hanrahan & Crawfis, "Area and volume coherence for
//! efficient visualization of 3D scalar functions", 1990):
//! [`RenderMethod::ScanConvert`](crate::RenderMethod::ScanConvert), with contour surfaces
//! intermixed.
//!
//! The driver ([`crate::ordered`]) hands each tile its cells back to front; `ScanPainter`
//! composites one cell over the tile's pixels:
//!
//! 1. **Coverage.** The cell's front faces (those whose projected triangle, with the
//!    outward vertex order, turns against the cell's exact orientation) are scan-converted
//!    by the shared exact rasterizer with the top-left rule. The front faces of a
//!    tetrahedron cover its shadow exactly once, and so do its back faces (the signed
//!    coverages of the four faces add up to zero, and the top-left rule gives every centre
//!    on a shared edge or vertex to exactly one triangle), so the group with fewer
//!    triangles is scan-converted: one triangle when three faces are on one side. The
//!    cells of a mesh share their projected vertices, so every pixel centre of the
//!    footprint gets exactly one segment per cell its ray meets, with no crack and no
//!    double coverage. Flat cells (exact orientation zero) are skipped.
//! 2. **Segment.** The ray of pixel (i, j) ([`Camera::ray`](crate::Camera::ray):
//!    p + t(q − p)) is clipped by the cell's four face planes: entry t = the largest t of the
//!    planes it enters through, exit t = the smallest of those it leaves through (exact ray
//!    clipping up to round-off; a plane parallel to the ray does not constrain it). The
//!    classification of a plane for clipping is the sign of the same float quantity its t
//!    is divided by, so a face seen nearly edge-on never clips a ray it runs beside. The
//!    length is (t_exit − t_entry)·|q − p|, clamped at 0; orthographic rays start at
//!    t = 0 on the eye plane.
//! 3. **Area coherence.** Along a span every face plane's t (orthographic: affine in the
//!    pixel position) or 1/t (perspective) changes by a constant per pixel; the linear
//!    fields at t are a(x, y) + t·b(x, y) with a affine and b constant (orthographic) or a
//!    constant and b affine (perspective: **volume coherence**, the field's gradient is
//!    constant in the cell). Each quantity is anchored at the span's first pixel and then
//!    updated by one add per pixel. Field values at the entry and exit are clamped into the
//!    range of the vertices of the face they lie on.
//! 4. **Integral.** [`SegmentIntegrator::segment`](crate::optics::SegmentIntegrator::segment)
//!    of the opacity and colour scalars at the two ends: exact for linear fields
//!    (Williams & Max 1992, Williams, Max & Stein 1998); cell fields are constant in each cell. Where the integrator
//!    has per-vertex optics and the cell's four vertices share a transfer-function piece,
//!    the extinction κ and luminance L are themselves linear in the cell: they are
//!    interpolated like the scalars and integrated by
//!    [`SegmentIntegrator::linear_piece`](crate::optics::SegmentIntegrator::linear_piece)
//!    (the ray caster's fast path; no transfer-function walk per pixel).
//! 5. **Contours** ([`contour`]): each iso-value crossed by the ray inside the cell splits
//!    the segment at the crossing (the field is linear along the ray); the pieces and the
//!    surfaces are composited back to front in depth order, across all contour sets (ties
//!    between sets: the later set behind), and the cell's result is laid over the pixel
//!    once.
//!
//! 6. **Opaque surfaces**: with an opaque surface in the scene, each pixel's exit is the
//!    nearer of the cell's exit and the surface's view depth there (`DepthBuffer::depth`,
//!    which is the ray parameter t above, since q − p has a unit forward component): a cell
//!    behind the surface gives an empty segment, one it cuts ends at it (the fields there
//!    are the same a + t·b, clamped into the cell's range), and the contour surfaces behind
//!    it are not crossed.
//!
//! Nothing is allocated per cell: each cell's planes and fields live on the stack. At most
//! [`MAX_SETS`] contour sets are drawn in one frame.
//!
//! **Measured** (`tests/scan.rs`, 64×48 and smaller images, f32 pixels): against the exact
//! ray caster, a globally linear density on a lattice box, a Delaunay box and a box with a
//! hole, orthographic and perspective: RMSE 0 and max 0 (the f64 results agree far below
//! f32's resolution); a kinked transfer function with a second colour field: RMSE ≤ 5.3e-9,
//! max 6e-8; a single tet from six directions (edge-on face, vertex onto edge and onto
//! vertex, along an edge): 0. Contours against closed forms per pixel (f = x + y + z on a
//! cube, whose isosurfaces are planes): max 1.5e-8 without density, 3e-8 with ρ = z (front
//! part, surface, back part).
//!
//! **Cost.** On a million cells a cell covers about 19 pixels, and the per-cell work (four
//! planes, gradients, the exact rasterizer's rows) dominates; the exact ray caster renders
//! the same frames about twice as fast. Timings are in `render/benches/README.md`.

pub mod contour;

use tetvis_mesh::predicates::{orient2d, orient3d, Orientation};
use tetvis_mesh::TetMesh;
use tetvis_mesh::FACE_VERTICES;

use crate::image::Image;
use crate::mapping::Mapping;
use crate::method::{FrameInputs, MethodStats, Needs, Technique};
use crate::optics::{Integration, Segment};
use crate::ordered::raster::spans;
use crate::ordered::{self, CellPainter, CellScene, CellSort, Tile};
use crate::RenderError;
use contour::{ContourSet, Paint, ResolvedContours};
use tetvis_mesh::vector::{cross, dot, norm, sub};

/// The most contour sets one frame can draw.
pub const MAX_SETS: usize = 8;

/// Quantity slots of the volume: opacity and colour scalars, or κ and three luminances.
const VOL: usize = 4;

/// All quantity slots: the volume's, then one contoured field per set.
const NQ: usize = VOL + MAX_SETS;

/// The settings of scan conversion
/// ([`RenderMethod::ScanConvert`](crate::RenderMethod::ScanConvert)).
#[derive(Clone, Debug, PartialEq)]
pub struct ScanSettings {
    /// The segment integral.
    pub integration: Integration,
    /// The visibility sort.
    pub sort: CellSort,
    /// Contour surfaces drawn inside the volume (at most [`MAX_SETS`]).
    pub contours: Vec<ContourSet>,
}

impl ScanSettings {
    /// Exact integrals on the exact MPVO order, no contours.
    pub const EXACT: ScanSettings = ScanSettings {
        integration: Integration::Exact,
        sort: CellSort::Mpvo,
        contours: Vec::new(),
    };
}

impl Technique for ScanSettings {
    fn name(&self) -> &'static str {
        "scan"
    }

    fn settings(&self) -> String {
        format!(
            "integration={} sort={} contours={}",
            self.integration,
            self.sort,
            self.contours.iter().map(|c| c.values.len()).sum::<usize>()
        )
    }

    fn needs(&self) -> Needs {
        ordered::needs(self.sort)
    }

    fn check(&self, mapping: &Mapping, mesh: &TetMesh) -> Result<(), RenderError> {
        mapping.resolve(mesh)?;
        for set in &self.contours {
            ResolvedContours::new(set, mesh)?;
        }
        Ok(())
    }

    fn draw(
        &self,
        inputs: &FrameInputs<'_>,
        image: &mut Image,
    ) -> Result<MethodStats, RenderError> {
        ordered::draw_cells(inputs, self.integration, image, |cells, pixels| {
            let contours = self
                .contours
                .iter()
                .map(|set| ResolvedContours::new(set, cells.mesh))
                .collect::<Result<Vec<_>, _>>()?;
            let p = ScanPainter::new(cells, &contours)?;
            Ok(cells.draw(&p, pixels))
        })
    }
}

/// Composites cells by exact scan conversion of their front and back faces.
pub(crate) struct ScanPainter<'a> {
    scene: &'a CellScene<'a>,
    contours: &'a [ResolvedContours<'a>],
    persp: bool,
    eye: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    fwd: [f64; 3],
    /// Pixel size on the image plane (world units, or units at distance 1).
    pix: f64,
    /// |q − p| of orthographic rays.
    fwd_len: f64,
    so: (&'a [f32], bool),
    sc: (&'a [f32], bool),
    /// The colour scalar is the opacity scalar.
    same: bool,
    /// Per point: extinction, luminance and transfer-function piece (empty when the
    /// integrator has no such path or a scalar is per cell).
    vopt: Vec<([f64; 4], u32)>,
}

impl<'a> ScanPainter<'a> {
    /// Prepares scan conversion for one frame.
    ///
    /// # Errors
    /// [`RenderError::Unsupported`] for more than [`MAX_SETS`] contour sets;
    /// [`RenderError::BadMapping`] when a scalar's or contour field's length does not match
    /// the drawn mesh.
    pub(crate) fn new(
        scene: &'a CellScene<'a>,
        contours: &'a [ResolvedContours<'a>],
    ) -> Result<Self, RenderError> {
        if contours.len() > MAX_SETS {
            return Err(RenderError::Unsupported(format!(
                "{} contour sets; scan conversion draws at most {MAX_SETS}",
                contours.len()
            )));
        }
        let mesh = scene.mesh;
        let (np, nc) = (mesh.num_points(), mesh.num_cells());
        let so = scene.opacity.parts();
        let sc = scene.color.parts();
        let fits = |(v, cell): (&[f32], bool)| v.len() == if cell { nc } else { np };
        if !fits(so) || !fits(sc) {
            return Err(RenderError::BadMapping(
                "a scalar does not match the drawn mesh".into(),
            ));
        }
        for c in contours {
            let colour_fits = match &c.paint {
                Paint::Constant(_) => true,
                Paint::Field {
                    values, per_cell, ..
                } => fits((values, *per_cell)),
            };
            if c.field.len() != np || !colour_fits {
                return Err(RenderError::BadMapping(
                    "a contour field does not match the drawn mesh".into(),
                ));
            }
        }
        let camera = scene.camera;
        let (right, up, fwd) = camera.basis();
        let pix = camera.pixel_size();
        let same = so.1 == sc.1 && std::ptr::eq(so.0.as_ptr(), sc.0.as_ptr());
        let vopt = if scene.integ.has_vertex_optics() && !so.1 && !sc.1 {
            use rayon::prelude::*;
            (0..np)
                .into_par_iter()
                .map(|v| {
                    let o = scene
                        .integ
                        .vertex_optics(f64::from(so.0[v]), f64::from(sc.0[v]))
                        .unwrap_or_default();
                    ([o.kappa, o.lum[0], o.lum[1], o.lum[2]], o.piece)
                })
                .collect()
        } else {
            Vec::new()
        };
        Ok(Self {
            scene,
            contours,
            persp: camera.is_perspective(),
            eye: camera.eye(),
            right,
            up,
            fwd,
            pix,
            fwd_len: norm(fwd),
            so,
            sc,
            same,
            vopt,
        })
    }

    /// Whether cell `cell` (vertices `verts`) has no extinction and no glow anywhere (its
    /// volume integral is skipped).
    fn is_empty(&self, cell: usize, verts: [u32; 4]) -> bool {
        let (so, per_cell) = self.so;
        let (lo, hi) = if per_cell {
            let v = f64::from(so[cell]);
            (v, v)
        } else {
            let v = verts.map(|i| f64::from(so[i as usize]));
            (
                v[0].min(v[1]).min(v[2]).min(v[3]),
                v[0].max(v[1]).max(v[2]).max(v[3]),
            )
        };
        self.scene.integ.is_empty_over(lo, hi)
    }

    /// The interpolation of one scalar over cell `verts` (or its constant per cell `cell`).
    fn lin(&self, (vals, per_cell): (&[f32], bool), cell: usize, g: &Grad) -> Quantity {
        if per_cell {
            let v = f64::from(vals[cell]);
            return Quantity::constant(v);
        }
        let f = g.verts.map(|v| f64::from(vals[v as usize]));
        self.point_quantity(f, g)
    }

    /// A linear field with vertex values `f`.
    fn point_quantity(&self, f: [f64; 4], g: &Grad) -> Quantity {
        let mut q = Quantity::ranges_of(f);
        let (df1, df2, df3) = (f[1] - f[0], f[2] - f[0], f[3] - f[0]);
        let grad: [f64; 3] =
            std::array::from_fn(|k| (df1 * g.c[0][k] + df2 * g.c[1][k] + df3 * g.c[2][k]) * g.inv);
        let (base, gr, gu, gf) = if grad.iter().all(|v| v.is_finite()) {
            (
                f[0] + dot(grad, sub(self.eye, g.x0)),
                dot(grad, self.right),
                dot(grad, self.up),
                dot(grad, self.fwd),
            )
        } else {
            (0.25 * (f[0] + f[1] + f[2] + f[3]), 0.0, 0.0, 0.0)
        };
        if self.persp {
            q.a = Aff::new(base, 0.0, 0.0);
            q.b = Aff::new(gf, gr, gu);
        } else {
            q.a = Aff::new(base, gr, gu);
            q.b = Aff::new(gf, 0.0, 0.0);
        }
        q
    }
}

/// An affine function of the pixel offsets (x, y) of [`Camera::pixel_offset`](crate::Camera::pixel_offset).
#[derive(Copy, Clone, Debug, Default)]
struct Aff {
    c: f64,
    x: f64,
    y: f64,
}

impl Aff {
    fn new(c: f64, x: f64, y: f64) -> Self {
        Self { c, x, y }
    }
    #[inline]
    fn at(&self, x: f64, y: f64) -> f64 {
        self.c + self.x * x + self.y * y
    }
}

/// A field linear in the cell: its value at ray parameter t is a + t·b; `range[k]` the
/// range of the vertices of face k, `range[4]` of the cell.
#[derive(Copy, Clone, Debug, Default)]
struct Quantity {
    a: Aff,
    b: Aff,
    range: [[f64; 2]; 5],
}

impl Quantity {
    fn constant(v: f64) -> Self {
        Self {
            a: Aff::new(v, 0.0, 0.0),
            b: Aff::default(),
            range: [[v, v]; 5],
        }
    }

    fn ranges_of(f: [f64; 4]) -> Self {
        let mut range = [[f64::INFINITY, f64::NEG_INFINITY]; 5];
        for (k, fv) in FACE_VERTICES.iter().enumerate() {
            for &l in fv {
                range[k] = [range[k][0].min(f[l]), range[k][1].max(f[l])];
            }
        }
        range[4] = [
            f[0].min(f[1]).min(f[2]).min(f[3]),
            f[0].max(f[1]).max(f[2]).max(f[3]),
        ];
        Self {
            a: Aff::default(),
            b: Aff::default(),
            range,
        }
    }
}

/// The gradient operator of one cell: with e_k = x_k − x_0, ∇f = (Σ_k (f_k − f_0) c_k)·inv.
struct Grad {
    verts: [u32; 4],
    x0: [f64; 3],
    c: [[f64; 3]; 3],
    inv: f64,
}

/// How a face plane clips the rays.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
enum Clips {
    /// Rays enter the cell through it.
    Front,
    /// Rays leave through it.
    Back,
    /// Parallel to the rays (or through the eye): it does not clip.
    No,
}

/// One active contour set in a cell: which set, its values that the cell's vertex range
/// holds (`lo..hi`), and the quantity index of its field.
#[derive(Copy, Clone, Debug, Default)]
struct Active {
    set: usize,
    lo: usize,
    hi: usize,
}

/// A cell prepared for drawing.
struct Setup {
    /// Ortho: t of each plane; perspective: 1/t; as affine functions of the pixel offsets.
    plane: [Aff; 4],
    clips: [Clips; 4],
    /// Opacity and colour scalars, or (`optics`) extinction and the three luminances.
    q: [Quantity; VOL],
    /// κ and L are linear in the cell (its vertices share a transfer-function piece).
    optics: bool,
    /// No volume integral.
    empty: bool,
}

/// The contour sets active in a cell (only built when there is one).
struct ConSetup {
    nsets: usize,
    active: [Active; MAX_SETS],
    /// The contoured field of each active set.
    f: [Quantity; MAX_SETS],
    /// Its colour field (when coloured by a field).
    paint: [Quantity; MAX_SETS],
}

/// The values of one set a pixel's segment crosses, walked from the back.
#[derive(Copy, Clone, Debug, Default)]
struct Cursor {
    /// Next value index to take, the end of the run, and the step.
    next: isize,
    end: isize,
    step: isize,
    fe: f64,
    fx: f64,
}

/// One pixel's ray in the cell: entry and exit t and the faces they lie on (4: none).
#[derive(Copy, Clone, Debug)]
struct Ends {
    t: [f64; 2],
    face: [usize; 2],
    len: f64,
    x: f64,
    y: f64,
}

#[inline]
fn clamp(v: f64, r: [f64; 2]) -> f64 {
    v.max(r[0]).min(r[1])
}

impl CellPainter for ScanPainter<'_> {
    fn paint(&self, cell: u32, tile: &mut Tile<'_>) {
        let c = cell as usize;
        let scene = self.scene;
        let verts = scene.mesh.cells()[c];
        let s = verts.map(|v| scene.screen.xy[v as usize]);
        // A pixel centre of the tile inside the screen box? (The box is closed, so this
        // never drops a covered centre.)
        let clip = tile.clip;
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in &s {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let first = |l: f64, a: u32| (l - 0.5).ceil().max(f64::from(a));
        let last = |h: f64, b: u32| (h - 0.5).floor().min(f64::from(b) - 1.0);
        if !(first(lo[0], clip.x0) <= last(hi[0], clip.x1)
            && first(lo[1], clip.y0) <= last(hi[1], clip.y1))
        {
            return;
        }
        // Contour sets whose values the cell's vertex range holds: fmin < value ≤ fmax.
        let mut active = [Active::default(); MAX_SETS];
        let mut nsets = 0;
        for (m, set) in self.contours.iter().enumerate() {
            let f = verts.map(|v| f64::from(set.field[v as usize]));
            let fmin = f[0].min(f[1]).min(f[2]).min(f[3]);
            let fmax = f[0].max(f[1]).max(f[2]).max(f[3]);
            let a = set.values.partition_point(|&v| v <= fmin);
            let b = set.values.partition_point(|&v| v <= fmax);
            if a < b && set.opacity > 0.0 {
                active[nsets] = Active {
                    set: m,
                    lo: a,
                    hi: b,
                };
                nsets += 1;
            }
        }
        let empty = self.is_empty(c, verts);
        if empty && nsets == 0 {
            return;
        }
        let pts = scene.mesh.points();
        let x = verts.map(|v| pts[v as usize]);
        let sigma = orient3d(x[0], x[1], x[2], x[3]);
        if sigma == Orientation::Zero {
            return; // flat: no volume, no surface
        }
        let flip = sigma == Orientation::Negative;
        // Face planes, and the faces' projected orientations.
        let mut plane = [Aff::default(); 4];
        let mut clips = [Clips::No; 4];
        let mut side = [0i8; 4];
        for (k, fv) in FACE_VERTICES.iter().enumerate() {
            side[k] = match orient2d(s[fv[0]], s[fv[1]], s[fv[2]]) {
                Orientation::Zero => 0,
                o if (o == Orientation::Positive) == flip => 1, // front
                _ => -1,
            };
            let a = x[fv[0]];
            let mut n = cross(sub(x[fv[1]], a), sub(x[fv[2]], a));
            if flip {
                n = n.map(|v| -v);
            }
            // Outward n: inside is n·(y − a) ≤ 0. Along y = p + t d: n·(p − a) + t n·d ≤ 0.
            let e = dot(n, sub(self.eye, a));
            let (nr, nu, nf) = (dot(n, self.right), dot(n, self.up), dot(n, self.fwd));
            if self.persp {
                // p = eye, d = f + x r + y u: w = 1/t = −(n·d)/(n·(eye − a)); rays enter
                // when the eye is outside.
                if e != 0.0 && e.is_finite() {
                    plane[k] = Aff::new(-nf / e, -nr / e, -nu / e);
                    clips[k] = if e > 0.0 { Clips::Front } else { Clips::Back };
                }
            } else if nf != 0.0 && nf.is_finite() {
                // p = eye + x r + y u, d = f: t = −n·(p − a)/(n·f).
                plane[k] = Aff::new(-e / nf, -nr / nf, -nu / nf);
                clips[k] = if nf < 0.0 { Clips::Front } else { Clips::Back };
            }
        }
        let e1 = sub(x[1], x[0]);
        let e2 = sub(x[2], x[0]);
        let e3 = sub(x[3], x[0]);
        let c1 = cross(e2, e3);
        let grad = Grad {
            verts,
            x0: x[0],
            c: [c1, cross(e3, e1), cross(e1, e2)],
            inv: 1.0 / dot(e1, c1),
        };
        let mut q = [Quantity::default(); VOL];
        let piece = |v: u32| self.vopt.get(v as usize).map(|o| o.1);
        let optics = !empty
            && piece(verts[0]).is_some()
            && verts.iter().all(|&v| piece(v) == piece(verts[0]));
        if optics {
            for (k, qk) in q.iter_mut().enumerate() {
                let f = verts.map(|v| self.vopt[v as usize].0[k]);
                *qk = self.point_quantity(f, &grad);
            }
        } else {
            q[0] = self.lin(self.so, c, &grad);
            q[1] = if self.same {
                q[0]
            } else {
                self.lin(self.sc, c, &grad)
            };
        }
        let setup = Setup {
            plane,
            clips,
            q,
            optics,
            empty,
        };
        let con = (nsets > 0).then(|| {
            let mut con = ConSetup {
                nsets,
                active,
                f: [Quantity::default(); MAX_SETS],
                paint: [Quantity::default(); MAX_SETS],
            };
            for (m, act) in active.iter().enumerate().take(nsets) {
                let set = &self.contours[act.set];
                let f = verts.map(|v| f64::from(set.field[v as usize]));
                con.f[m] = self.point_quantity(f, &grad);
                if let Paint::Field {
                    values, per_cell, ..
                } = &set.paint
                {
                    con.paint[m] = self.lin((values, *per_cell), c, &grad);
                }
            }
            con
        });
        // The front faces and the back faces each cover the shadow exactly once (the
        // signed coverages of the four faces add up to zero, and the top-left rule splits
        // shared edges and vertices): scan-convert the group with fewer triangles.
        let nfront = side.iter().filter(|&&v| v == 1).count();
        let nback = side.iter().filter(|&&v| v == -1).count();
        let group = if nback < nfront { -1 } else { 1 };
        for (k, fv) in FACE_VERTICES.iter().enumerate() {
            if side[k] != group {
                continue;
            }
            let tri = [s[fv[0]], s[fv[1]], s[fv[2]]];
            spans(tri, &clip, |row, first, end| {
                if self.persp {
                    self.span::<true>(&setup, con.as_ref(), row, first, end, tile);
                } else {
                    self.span::<false>(&setup, con.as_ref(), row, first, end, tile);
                }
            });
        }
    }
}

impl ScanPainter<'_> {
    /// Composites the cell over pixels `first..end` of row `row`. `P`: perspective.
    #[inline]
    fn span<const P: bool>(
        &self,
        st: &Setup,
        con: Option<&ConSetup>,
        row: u32,
        first: u32,
        end: u32,
        tile: &mut Tile<'_>,
    ) {
        let cam = self.scene.camera;
        let pix = self.pix;
        let (mut x, y) = cam.pixel_offset(first, row);
        // Planes.
        let mut pv = [0.0f64; 4];
        let mut dp = [0.0f64; 4];
        for k in 0..4 {
            pv[k] = st.plane[k].at(x, y);
            dp[k] = st.plane[k].x * pix;
        }
        // Quantities at t: a + t·b, where a (orthographic) or b (perspective) runs along
        // the span. Volume scalars first, then the contoured fields.
        let nc = con.map_or(0, |c| c.nsets);
        let mut qa = [0.0f64; NQ];
        let mut qb = [0.0f64; NQ];
        let mut dq = [0.0f64; NQ];
        let quantity = |m: usize| match (m, con) {
            (0..VOL, _) => &st.q[m],
            (_, Some(c)) => &c.f[m - VOL],
            (_, None) => &st.q[0],
        };
        for m in 0..VOL + nc {
            let qm = quantity(m);
            qa[m] = qm.a.at(x, y);
            qb[m] = qm.b.at(x, y);
            dq[m] = if P { qm.b.x * pix } else { qm.a.x * pix };
        }
        let y2 = 1.0 + y * y;
        for i in first..end {
            // Entry: the last plane entered; exit: the first left (and their faces).
            let mut te = f64::NEG_INFINITY;
            let mut tx = f64::INFINITY;
            let (mut ke, mut kx) = (4, 4);
            if P {
                let mut we = f64::INFINITY;
                let mut wx = 0.0f64;
                for (k, (&v, clips)) in pv.iter().zip(&st.clips).enumerate() {
                    match clips {
                        Clips::Front => {
                            if v > 0.0 && v < we {
                                we = v;
                                ke = k;
                            }
                        }
                        Clips::Back => {
                            if v > wx {
                                wx = v;
                                kx = k;
                            }
                        }
                        Clips::No => {}
                    }
                }
                if ke < 4 && kx < 4 {
                    te = 1.0 / we;
                    tx = 1.0 / wx;
                }
            } else {
                for (k, (&v, clips)) in pv.iter().zip(&st.clips).enumerate() {
                    match clips {
                        Clips::Front => {
                            if v > te {
                                te = v;
                                ke = k;
                            }
                        }
                        Clips::Back => {
                            if v < tx {
                                tx = v;
                                kx = k;
                            }
                        }
                        Clips::No => {}
                    }
                }
                // Orthographic rays start on the eye plane.
                if te < 0.0 {
                    te = 0.0;
                    ke = 4;
                }
            }
            // The opaque surface ends the segment: its view depth is the ray parameter here
            // (q − p has a unit forward component); the fields there are clamped into the
            // cell's range.
            let stop = self.scene.stop(i, row);
            if tx > stop {
                tx = stop;
                kx = 4;
            }
            if (ke < 4 || !P) && tx > te && tx.is_finite() && te.is_finite() {
                let dlen = if P { (y2 + x * x).sqrt() } else { self.fwd_len };
                let ends = Ends {
                    t: [te, tx],
                    face: [ke, kx],
                    len: (tx - te) * dlen,
                    x,
                    y,
                };
                if let Some(seg) = self.composite(st, con, &qa, &qb, &ends) {
                    tile.over(i, row, seg);
                }
            }
            for (v, d) in pv.iter_mut().zip(&dp) {
                *v += d;
            }
            let run = if P { &mut qb } else { &mut qa };
            for (v, d) in run.iter_mut().zip(&dq).take(VOL + nc) {
                *v += d;
            }
            x += pix;
        }
    }

    /// The cell's segment of one pixel between `ends`, with the contour surfaces it
    /// crosses; `None` when there is nothing to composite.
    #[inline]
    fn composite(
        &self,
        st: &Setup,
        con: Option<&ConSetup>,
        qa: &[f64; NQ],
        qb: &[f64; NQ],
        ends: &Ends,
    ) -> Option<Segment> {
        let (t, face, len) = (ends.t, ends.face, ends.len);
        let at = |m: usize, range: &[[f64; 2]; 5], end: usize| {
            clamp(qa[m] + t[end] * qb[m], range[face[end]])
        };
        let ends_of = |m: usize| [at(m, &st.q[m].range, 0), at(m, &st.q[m].range, 1)];
        // Volume quantities at the two ends: [so, sc], or [κ, L_r, L_g, L_b].
        let mut v = [[0.0f64; 2]; VOL];
        let nv = if st.optics { VOL } else { 2 };
        for (m, vm) in v.iter_mut().enumerate().take(nv) {
            *vm = ends_of(m);
        }
        if self.same && !st.optics {
            v[1] = v[0];
        }
        let integ = self.scene.integ;
        let piece = |s0: f64, s1: f64| {
            if st.empty {
                return Segment::EMPTY;
            }
            let lerp = |w: [f64; 2], s: f64| w[0] + s * (w[1] - w[0]);
            let l = (s1 - s0) * len;
            if st.optics {
                let lum = |s: f64| [lerp(v[1], s), lerp(v[2], s), lerp(v[3], s)];
                integ.linear_piece(lum(s0), lum(s1), lerp(v[0], s0), lerp(v[0], s1), l)
            } else {
                integ.segment(
                    [lerp(v[0], s0), lerp(v[0], s1)],
                    [lerp(v[1], s0), lerp(v[1], s1)],
                    l,
                )
            }
        };
        let Some(con) = con else {
            return Some(piece(0.0, 1.0));
        };
        // Contour crossings: per set, the values in (min, max] of the ends' values, in
        // depth order (f is linear along the ray, so monotone).
        let mut cur = [Cursor::default(); MAX_SETS];
        let mut any = false;
        for (m, (cm, act)) in cur.iter_mut().zip(&con.active).enumerate().take(con.nsets) {
            let vals = &self.contours[act.set].values[act.lo..act.hi];
            let range = &con.f[m].range;
            let (fe, fx) = (at(VOL + m, range, 0), at(VOL + m, range, 1));
            let (lo, hi) = if fe <= fx { (fe, fx) } else { (fx, fe) };
            // Indices of values v with lo < v ≤ hi.
            let a = vals.partition_point(|&v| v <= lo) as isize;
            let b = vals.partition_point(|&v| v <= hi) as isize;
            // From the back: the values nearest fx first.
            *cm = if fe <= fx {
                Cursor {
                    next: b - 1,
                    end: a - 1,
                    step: -1,
                    fe,
                    fx,
                }
            } else {
                Cursor {
                    next: a,
                    end: b,
                    step: 1,
                    fe,
                    fx,
                }
            };
            any |= a < b;
        }
        if !any && st.empty {
            return None;
        }
        if !any {
            return Some(piece(0.0, 1.0));
        }
        let mut acc = Segment::EMPTY;
        let mut s_back = 1.0f64;
        loop {
            // The back-most remaining hit over all sets (ties: the later set first).
            let mut best: Option<(usize, f64)> = None;
            for (m, cm) in cur.iter().enumerate().take(con.nsets) {
                if cm.next == cm.end {
                    continue;
                }
                let act = con.active[m];
                let v = self.contours[act.set].values[act.lo + cm.next as usize];
                let s = ((v - cm.fe) / (cm.fx - cm.fe)).clamp(0.0, 1.0);
                let s = if s.is_nan() { 0.0 } else { s.min(s_back) };
                if best.is_none_or(|(_, bs)| s >= bs) {
                    best = Some((m, s));
                }
            }
            let Some((m, s)) = best else {
                break;
            };
            cur[m].next += cur[m].step;
            acc = piece(s, s_back).then(acc);
            let set = &self.contours[con.active[m].set];
            let color = match set.paint {
                Paint::Constant(c) => c,
                Paint::Field { .. } => {
                    let p = &con.paint[m];
                    let th = t[0] + s * (t[1] - t[0]);
                    let g = p.a.at(ends.x, ends.y) + th * p.b.at(ends.x, ends.y);
                    set.color_of(clamp(g, p.range[4]))
                }
            };
            let alpha = set.opacity;
            let surf = Segment {
                emitted: color.map(|c| alpha * c),
                transmittance: 1.0 - alpha,
            };
            acc = surf.then(acc);
            s_back = s;
        }
        Some(piece(0.0, s_back).then(acc))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn face_ranges_and_clamping() {
        let q = Quantity::ranges_of([1.0, 4.0, -2.0, 3.0]);
        // Face k is opposite vertex k.
        assert_eq!(q.range[0], [-2.0, 4.0]);
        assert_eq!(q.range[1], [-2.0, 3.0]);
        assert_eq!(q.range[2], [1.0, 4.0]);
        assert_eq!(q.range[3], [-2.0, 4.0]);
        assert_eq!(q.range[4], [-2.0, 4.0]);
        assert_eq!(clamp(f64::NAN, [0.0, 1.0]), 0.0);
        assert_eq!(clamp(7.0, [0.0, 1.0]), 1.0);
        let c = Quantity::constant(2.5);
        assert_eq!(c.a.at(3.0, -4.0) + 9.0 * c.b.at(3.0, -4.0), 2.5);
    }
}
