//! The exact cell-walking ray caster ([`RenderMethod::RayCast`](crate::RenderMethod::RayCast)):
//! Garrity's cell-to-cell walk ("Raytracing irregular volume data", 1990) with exact
//! entry and exit tests.
//!
//! # The walk
//! A ray is the line through two exactly stored points p and q ([`Camera::ray`]). Where it
//! passes an edge (a, b) is told by the sign of `orient3d(p, q, a, b)` (the Plücker side
//! product), decided exactly: a float evaluation certified by a static error bound for the
//! frame, else [`predicates::orient3d_sos`], which breaks ties by a symbolic perturbation of
//! all points (p and q ranked first, mesh vertices by id). All signs of one ray therefore
//! belong to *one* perturbed point set, in which the line meets no vertex and no edge. An
//! edge shared by two cells gives both the same predicate, so the walk is **watertight**: a
//! ray aimed exactly at a vertex or along an edge goes through exactly one cell at a time,
//! never skips one and never loops.
//!
//! Inside a cell the walk knows the face it came in through as a triple (a, b, c) ordered so
//! that the three edge signs are positive, and the vertex v opposite it. In projection along
//! the ray the entry point lies in triangle abc, and every point of a tetrahedron's shadow
//! is covered by exactly two of its faces, so exactly one of vbc, vca, vab holds it: the
//! signs of (v, a), (v, b), (v, c) pick it (Marmitt & Slusallek's scheme). The three float
//! products of the exit face's edges are its barycentric weights, which give the exit point
//! (computed from the fixed ray, never accumulated) and the fields there.
//!
//! # Entering and re-entering
//! Rays enter through boundary faces (Bunyk, Kaufman & Silva 1997): each frame bins the
//! boundary faces that can face the camera into screen tiles, and each pixel tests its
//! candidates with the same exact edge signs (all positive in the inward order = the line
//! enters there). A walk from an entry ends at the next boundary crossing along the line,
//! which is an exit, so walking from every entry in order of depth visits every cell the ray
//! meets exactly once, however often it leaves and comes back (torus, box with a hole,
//! hollow shell). No depth comparison decides topology: entries are sorted by their float
//! depth only for compositing, and two entries at nearly the same depth are separated by a
//! walk of nearly zero length.
//!
//! When the eye (or, for orthographic views, the start plane) is inside the mesh's box, the
//! line's entries behind the start are walked too and the integral starts at depth 0.
//!
//! # Integration
//! - `faces`: each cell's segment is integrated exactly from the fields at its entry and
//!   exit (`optics`), since linear fields are linear along the segment.
//! - `even:H`: samples at depths (k + ½)·H, each standing for a step of length H with the
//!   glow and extinction at the sample (exact for piecewise-constant fields; O(H) overall).
//!
//! With an opaque surface in the scene, each ray stops at the surface's depth at its pixel
//! (`DepthBuffer::t`, measured as the walk measures depth): the cell that holds it is
//! integrated up to it (the far end's fields interpolated along the segment; no even
//! sample at or beyond it), and the entries and cells behind it are not walked.
//!
//! Front-to-back compositing stops once the transmittance falls below the threshold. Cells
//! whose opacity scalar maps to zero extinction everywhere on them are walked through but
//! not integrated. Work is parallel over 16×16 tiles; every pixel is computed by one thread
//! in a fixed order, so images are the same bits at any thread count.

use rayon::prelude::*;
use tetvis_mesh::predicates::{self, filter::Exactness, Domain, Orientation};
use tetvis_mesh::TetMesh;
use tetvis_mesh::FACE_VERTICES;
use tetvis_mesh::NO_NEIGHBOR;

use crate::camera::Camera;
use crate::image::Image;
use crate::mapping::Scalar;
use crate::method::{Drawing, DrawnData, FrameInputs, MethodStats, Needs, Technique};
use crate::optics::{self, Integration, Segment, SegmentIntegrator};
use crate::surface::DepthBuffer;
use crate::RenderError;
use tetvis_mesh::vector::{cross, dot, norm, sub};

mod grid;

/// Where the ray caster takes its samples.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Sampling {
    /// On cell faces only, with the exact integral over each cell (the default).
    Faces,
    /// Evenly spaced samples `step` apart along the ray (Riemann sum).
    Even {
        /// Distance between samples, > 0.
        step: f64,
    },
}

/// Counters of one ray-cast frame.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RayStats {
    /// Pixels whose ray meets the mesh.
    pub rays_hit: u64,
    /// Boundary entries walked from.
    pub entries: u64,
    /// Cells visited (steps of the walk; hexahedra for a grid walked as it is).
    pub steps: u64,
    /// Segments integrated (cells with non-zero extinction, in front of the start; for a
    /// grid walked as it is, the linear pieces of its hexahedra, one per implicit
    /// tetrahedron crossed, or with even sampling the cells that hold a sample).
    pub segments: u64,
    /// Rays stopped early because the transmittance fell below the threshold.
    pub terminated_early: u64,
    /// Rays that met an inconsistent cell (only possible with flat or inverted cells) and
    /// were stopped there.
    pub degenerate_rays: u64,
    /// Edge signs the float filter could not certify (decided exactly).
    pub exact_fallbacks: u64,
    /// Boundary faces that could face the camera (0 for a grid walked as it is: rays are
    /// clipped to its box).
    pub candidate_faces: u64,
}

impl RayStats {
    fn add(&mut self, o: &RayStats) {
        self.rays_hit += o.rays_hit;
        self.entries += o.entries;
        self.steps += o.steps;
        self.segments += o.segments;
        self.terminated_early += o.terminated_early;
        self.degenerate_rays += o.degenerate_rays;
        self.exact_fallbacks += o.exact_fallbacks;
        self.candidate_faces += o.candidate_faces;
    }
}

/// How the scalars are reconstructed between the points of a grid.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
pub enum Interp {
    /// Linear in each of the tetrahedra of [`tetvis_mesh::Grid::to_tet_mesh`] (the Kuhn
    /// split of each hexahedron), exactly as the tetrahedralized grid: the only
    /// interpolant of tetrahedral meshes, and the default.
    #[default]
    Linear,
    /// Trilinear in each hexahedron of a uniform or rectilinear grid (what ParaView and VTK's
    /// volume mappers reconstruct), sampled with [`Sampling::Even`].
    Trilinear,
}

impl Interp {
    /// Its name (`linear`, `trilinear`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Interp::Linear => "linear",
            Interp::Trilinear => "trilinear",
        }
    }
}

/// The ray caster's settings ([`RenderMethod::RayCast`](crate::RenderMethod::RayCast)).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RayCastSettings {
    /// Where samples are taken.
    pub sampling: Sampling,
    /// Which segment integral is used.
    pub integration: Integration,
    /// How grid scalars are reconstructed ([`Interp::Trilinear`] needs a uniform or
    /// rectilinear grid and [`Sampling::Even`]).
    pub interp: Interp,
}

impl RayCastSettings {
    /// Face sampling, exact integrals, the linear interpolant: the exact ray caster.
    pub const EXACT: RayCastSettings = RayCastSettings {
        sampling: Sampling::Faces,
        integration: Integration::Exact,
        interp: Interp::Linear,
    };

    /// The same settings with `sampling`.
    #[must_use]
    pub const fn with_sampling(mut self, sampling: Sampling) -> Self {
        self.sampling = sampling;
        self
    }

    /// The same settings with `integration`.
    #[must_use]
    pub const fn with_integration(mut self, integration: Integration) -> Self {
        self.integration = integration;
        self
    }

    /// The same settings with `interp`.
    #[must_use]
    pub const fn with_interp(mut self, interp: Interp) -> Self {
        self.interp = interp;
        self
    }
}

impl Technique for RayCastSettings {
    fn name(&self) -> &'static str {
        "raycast"
    }

    fn settings(&self) -> String {
        let sampling = match self.sampling {
            Sampling::Faces => "faces".to_string(),
            Sampling::Even { step } => format!("even:{step}"),
        };
        match self.interp {
            Interp::Linear => format!("sampling={sampling} integration={}", self.integration),
            Interp::Trilinear => format!(
                "sampling={sampling} integration={} interp=trilinear",
                self.integration
            ),
        }
    }

    fn needs(&self) -> Needs {
        // The walk of tetrahedra goes through the face adjacency (built only when tetrahedra
        // are drawn); uniform and rectilinear grids are walked as they are; no order.
        Needs {
            adjacency: true,
            drawing: Drawing::Rays,
            grids: true,
        }
    }

    fn draw(
        &self,
        inputs: &FrameInputs<'_>,
        image: &mut Image,
    ) -> Result<MethodStats, RenderError> {
        if self.interp == Interp::Trilinear && self.sampling == Sampling::Faces {
            return Err(RenderError::BadOptions(
                "trilinear interpolation is sampled: it needs even sampling (even:STEP); \
                 the exact face integrals are those of the linear interpolant"
                    .into(),
            ));
        }
        let mesh = match inputs.data {
            DrawnData::Tets(mesh) => mesh,
            DrawnData::Grid(grid) => return grid::draw(self, grid, inputs, image),
        };
        if self.interp == Interp::Trilinear {
            return Err(RenderError::BadOptions(
                "trilinear interpolation needs a uniform or rectilinear grid (without IBLANK \
                 blanking); tetrahedra are linear in each cell: use linear interpolation"
                    .into(),
            ));
        }
        let resolved = inputs.mapping.resolve(mesh)?;
        let integ = resolved.integrator(
            self.integration,
            mesh.bounds().map_or(1.0, |b| b.diagonal()),
        )?;
        let rays = raycast(
            mesh,
            &resolved.opacity,
            &resolved.color,
            &integ,
            inputs.camera,
            self.sampling,
            inputs.min_transmittance,
            inputs.depth,
            image.pixels_mut(),
        )?;
        Ok(MethodStats {
            rays,
            bytes: integ.heap_bytes(),
            ..MethodStats::default()
        })
    }
}

const TILE: u32 = 16;

/// Per-frame, read-only state shared by all tiles.
struct Frame<'a> {
    points: &'a [[f64; 3]],
    cells: &'a [[u32; 4]],
    adj: &'a [u32],
    so: &'a [f32],
    sc: &'a [f32],
    so_cell: bool,
    sc_cell: bool,
    integ: &'a SegmentIntegrator,
    /// Interpolate κ and L (not only scalars) and integrate one-piece cells directly.
    fast: bool,
    /// The colour scalar is the opacity scalar (one field read, not two).
    same_scalar: bool,
    /// On the fast path: each vertex's extinction and luminance (f32, like the fields they
    /// come from) and its transfer-function piece.
    vopt: Vec<([f32; 4], u32)>,
    /// Bit c set: cell c has zero extinction and glow (skip its integral).
    empty: Vec<u64>,
    bound: f64,
    camera: &'a Camera,
    /// Parts of the mesh may lie behind the ray starts.
    clip: bool,
    min_t: f64,
    sampling: Sampling,
    max_steps: u64,
    /// The opaque surface's depth per pixel, where rays stop.
    depth: Option<&'a DepthBuffer>,
}

/// A boundary face that can face the camera: its cell and its vertices in inward order.
#[derive(Copy, Clone)]
struct Candidate {
    cell: u32,
    tri: [u32; 3],
    /// Pixel box, inclusive.
    box_: [u32; 4],
}

/// Where a ray enters the mesh.
#[derive(Copy, Clone)]
struct Entry {
    t: f64,
    cell: u32,
    tri: [u32; 3],
    dets: [f64; 3],
}

/// Renders `mesh` with the resolved scalars into RGBA pixels (premultiplied, row-major).
#[allow(clippy::too_many_arguments)]
fn raycast(
    mesh: &TetMesh,
    opacity: &Scalar<'_>,
    color: &Scalar<'_>,
    integ: &SegmentIntegrator,
    camera: &Camera,
    sampling: Sampling,
    min_transmittance: f64,
    depth: Option<&DepthBuffer>,
    pixels: &mut [[f32; 4]],
) -> Result<RayStats, RenderError> {
    check_options(sampling, min_transmittance)?;
    let (w, h) = (camera.width(), camera.height());
    check_points(mesh.points())?;
    let adjacency = mesh.adjacency();
    if !adjacency.non_manifold_faces().is_empty() {
        log::warn!(
            "{} non-manifold faces: rays treat them as boundary",
            adjacency.non_manifold_faces().len()
        );
    }
    let (so, so_cell) = opacity.parts();
    let (sc, sc_cell) = color.parts();
    let Some(bounds) = mesh.bounds() else {
        return Ok(RayStats::default());
    };
    let empty = empty_cells(mesh, so, so_cell, integ);
    let fast =
        integ.has_vertex_optics() && !so_cell && !sc_cell && matches!(sampling, Sampling::Faces);
    let vopt: Vec<([f32; 4], u32)> = if fast {
        so.par_iter()
            .zip(sc.par_iter())
            .map(|(&o, &c)| {
                let v = integ
                    .vertex_optics(f64::from(o), f64::from(c))
                    .unwrap_or_default();
                let f = |x: f64| x as f32;
                ([f(v.kappa), f(v.lum[0]), f(v.lum[1]), f(v.lum[2])], v.piece)
            })
            .collect()
    } else {
        Vec::new()
    };
    let (bound, clip) = frame_bound(camera, &bounds);
    if !bound.is_finite() {
        return Err(RenderError::BadCamera(
            "the camera is too far from the mesh for the exact ray tests (coordinates overflow)"
                .into(),
        ));
    }
    check_step(sampling, bounds.diagonal())?;
    let frame = Frame {
        points: mesh.points(),
        cells: mesh.cells(),
        adj: adjacency.as_slice(),
        so,
        sc,
        so_cell,
        sc_cell,
        integ,
        fast,
        same_scalar: !so_cell
            && !sc_cell
            && std::ptr::eq(so.as_ptr(), sc.as_ptr())
            && so.len() == sc.len(),
        vopt,
        empty,
        bound,
        camera,
        clip,
        min_t: min_transmittance,
        sampling,
        max_steps: mesh.num_cells() as u64 + 8,
        depth,
    };
    let candidates = candidates(&frame, mesh);
    let tiles_x = w.div_ceil(TILE);
    let tiles_y = h.div_ceil(TILE);
    let bins = bin(&candidates, tiles_x, tiles_y);
    // One task per row of tiles, writing straight into its rows of the image.
    let row_stats: Vec<RayStats> = pixels
        .par_chunks_mut((TILE * w) as usize)
        .enumerate()
        .map(|(ty, rows)| {
            let ty = ty as u32;
            let mut s = RayStats::default();
            for tx in 0..tiles_x {
                let t = (ty * tiles_x + tx) as usize;
                let faces = &bins.1[bins.0[t] as usize..bins.0[t + 1] as usize];
                let (x0, y0) = (tx * TILE, ty * TILE);
                let (px, st) = render_tile(&frame, &candidates, faces, x0, y0);
                s.add(&st);
                let tw = TILE.min(w - x0);
                for (k, p) in px.iter().enumerate() {
                    let (i, j) = (x0 + k as u32 % tw, k as u32 / tw);
                    rows[(j * w + i) as usize] = *p;
                }
            }
            s
        })
        .collect();
    let mut stats = RayStats {
        candidate_faces: candidates.len() as u64,
        ..RayStats::default()
    };
    for s in &row_stats {
        stats.add(s);
    }
    Ok(stats)
}

/// Refuses a sampling step that is not positive and finite, and a transmittance threshold
/// outside [0, 1).
fn check_options(sampling: Sampling, min_transmittance: f64) -> Result<(), RenderError> {
    if let Sampling::Even { step } = sampling {
        if !(step > 0.0 && step.is_finite()) {
            return Err(RenderError::BadOptions(format!(
                "the sampling step must be positive and finite, not {step}"
            )));
        }
    }
    if !(0.0..1.0).contains(&min_transmittance) {
        return Err(RenderError::BadOptions(format!(
            "the transmittance threshold must be in [0, 1), not {min_transmittance}"
        )));
    }
    Ok(())
}

/// Refuses a sampling step below 1e-5 of the data's diagonal (at most 100 000 samples per
/// ray).
fn check_step(sampling: Sampling, diagonal: f64) -> Result<(), RenderError> {
    if let Sampling::Even { step } = sampling {
        if step < diagonal * 1e-5 {
            return Err(RenderError::BadOptions(format!(
                "the sampling step {step} is below 1e-5 of the mesh's diagonal ({diagonal}): \
                 at most 100 000 samples per ray"
            )));
        }
    }
    Ok(())
}

/// Octaves the ray caster keeps below the top of the predicates' range: the walk's
/// predicates also take the ray's two points, which the camera places from the mesh's
/// bounding box and which can be larger than every mesh coordinate, so the mesh is held one
/// octave lower (2²⁰⁰, the range the ray caster has always accepted).
const RAY_HEADROOM_BITS: u32 = 1;

/// The coordinates the ray caster accepts: [`Domain::EXACT`] less [`RAY_HEADROOM_BITS`].
pub(crate) const RAY_DOMAIN: Domain = Domain::EXACT.with_headroom(RAY_HEADROOM_BITS);

/// Refuses points the exact predicates cannot decide for: non-finite coordinates, or
/// magnitudes outside [2⁻¹⁴², 2²⁰⁰] (other than 0), where their evaluation could
/// overflow or underflow ([`RAY_DOMAIN`]).
fn check_points(points: &[[f64; 3]]) -> Result<(), RenderError> {
    match RAY_DOMAIN.check_points(points) {
        Ok(()) => Ok(()),
        Err((i, _)) => Err(RenderError::Unsupported(format!(
            "point {i} is {:?}: coordinates must be finite, and 0 or of magnitude in [2^-142, 2^200], for the exact ray tests",
            points[i]
        ))),
    }
}

/// The cells whose opacity scalar range maps to nothing, as a bit set.
pub(crate) fn empty_cells(
    mesh: &TetMesh,
    so: &[f32],
    cell: bool,
    integ: &SegmentIntegrator,
) -> Vec<u64> {
    let cells = mesh.cells();
    let words: Vec<u64> = (0..cells.len().div_ceil(64))
        .into_par_iter()
        .map(|wi| {
            let mut word = 0u64;
            for b in 0..64 {
                let c = wi * 64 + b;
                if c >= cells.len() {
                    break;
                }
                let (lo, hi) = if cell {
                    let v = f64::from(so[c]);
                    (v, v)
                } else {
                    let v = cells[c].map(|i| f64::from(so[i as usize]));
                    (
                        v[0].min(v[1]).min(v[2]).min(v[3]),
                        v[0].max(v[1]).max(v[2]).max(v[3]),
                    )
                };
                if integ.is_empty_over(lo, hi) {
                    word |= 1 << b;
                }
            }
            word
        })
        .collect();
    words
}

/// The static orient3d error bound over every point a predicate of this frame can see
/// (mesh, eye, the rays' second points), and whether the mesh's box reaches behind the
/// ray starts.
pub(crate) fn frame_bound(camera: &Camera, b: &tetvis_mesh::Bounds) -> (f64, bool) {
    let (r, u, f) = camera.basis();
    let (x0, y0) = camera.pixel_offset(0, 0);
    let (x1, y1) = camera.pixel_offset(camera.width() - 1, camera.height() - 1);
    let e = camera.eye();
    let mut lo = b.min;
    let mut hi = b.max;
    let mut grow = |p: [f64; 3]| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    };
    grow(e);
    for (x, y) in [(x0, y0), (x0, y1), (x1, y0), (x1, y1)] {
        let p: [f64; 3] = std::array::from_fn(|k| e[k] + x * r[k] + y * u[k]);
        let q: [f64; 3] = std::array::from_fn(|k| p[k] + f[k]);
        let pq: [f64; 3] = std::array::from_fn(|k| e[k] + f[k] + x * r[k] + y * u[k]);
        grow(p);
        grow(q);
        grow(pq);
    }
    // Widen by a relative margin: pixel points are rounded, and may stray past the corners.
    for k in 0..3 {
        let m = 1e-6 * (hi[k] - lo[k]).abs().max(lo[k].abs()).max(hi[k].abs());
        lo[k] -= m;
        hi[k] += m;
    }
    let bound = Exactness::for_points(&[lo, hi]).orient3d_static;
    // Depth of the box corners along the view direction, from the eye (plane).
    let mut min_depth = f64::INFINITY;
    for c in 0..8 {
        let p = [
            if c & 1 == 0 { b.min[0] } else { b.max[0] },
            if c & 2 == 0 { b.min[1] } else { b.max[1] },
            if c & 4 == 0 { b.min[2] } else { b.max[2] },
        ];
        let d = (p[0] - e[0]) * f[0] + (p[1] - e[1]) * f[1] + (p[2] - e[2]) * f[2];
        min_depth = min_depth.min(d);
    }
    let scale = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let clip = min_depth.partial_cmp(&(1e-9 * scale)) != Some(std::cmp::Ordering::Greater);
    (bound, clip)
}

/// d·(v×w), the rounding order of the orient3d filter (so its static bound applies).
#[inline(always)]
pub(crate) fn det(d: [f64; 3], v: [f64; 3], w: [f64; 3]) -> f64 {
    d[0] * (v[1] * w[2] - v[2] * w[1])
        + d[1] * (v[2] * w[0] - v[0] * w[2])
        + d[2] * (v[0] * w[1] - v[1] * w[0])
}

/// Ranks of the symbolic perturbation: the ray's two points first, then vertices by id.
#[inline(always)]
fn rank(v: u32) -> u64 {
    u64::from(v) + 2
}

/// The ray of one pixel with what every edge test needs.
struct Ray {
    p: [f64; 3],
    q: [f64; 3],
    d: [f64; 3],
    /// Unit direction.
    dir: [f64; 3],
    /// The depth of the opaque surface (∞ without one): the ray is integrated in front of
    /// it only.
    stop: f64,
}

impl Ray {
    fn new(p: [f64; 3], q: [f64; 3]) -> Self {
        let d = sub(q, p);
        let n = norm(d);
        Self {
            p,
            q,
            d,
            dir: d.map(|x| x / n),
            stop: f64::INFINITY,
        }
    }

    /// The certified value of orient3d(p, q, a, b) for vertices a, b with translated
    /// coordinates va, vb: the float value when the bound certifies it, else a value of
    /// the exact (perturbed) sign.
    #[inline(always)]
    fn side(
        &self,
        frame: &Frame<'_>,
        a: u32,
        va: [f64; 3],
        b: u32,
        vb: [f64; 3],
        fallbacks: &mut u64,
    ) -> f64 {
        self.certify(frame, a, b, det(self.d, va, vb), fallbacks)
    }

    /// [`Ray::side`] for a float value `x` of orient3d(p, q, a, b) already computed (in any
    /// order of the three difference vectors).
    #[inline(always)]
    fn certify(&self, frame: &Frame<'_>, a: u32, b: u32, x: f64, fallbacks: &mut u64) -> f64 {
        if x.abs() > frame.bound {
            return x;
        }
        *fallbacks += 1;
        self.side_exact(frame, a, b, x)
    }

    #[cold]
    #[inline(never)]
    fn side_exact(&self, frame: &Frame<'_>, a: u32, b: u32, x: f64) -> f64 {
        let (pa, pb) = (frame.points[a as usize], frame.points[b as usize]);
        side_exact([self.p, self.q, pa, pb], [a, b], x)
    }
}

/// A value of the exact sign of orient3d(p, q, a, b) for `pts` = [p, q, a, b], the ray's two
/// points and two vertices with ids `ids` (ranked by [`rank`], after p and q, for the
/// symbolic perturbation): the float value `x` when its sign is that one, else ±the
/// smallest normal number. Never zero. (The ray caster's fallback when the static bound
/// does not certify `x`; also the opaque surface's edge tests.)
#[cold]
#[inline(never)]
pub(crate) fn side_exact(pts: [[f64; 3]; 4], ids: [u32; 2], x: f64) -> f64 {
    let s = predicates::orient3d_sos(pts, [0, 1, rank(ids[0]), rank(ids[1])]);
    let positive = s == Orientation::Positive;
    if (x > 0.0) == positive && x != 0.0 {
        x
    } else if positive {
        f64::MIN_POSITIVE
    } else {
        -f64::MIN_POSITIVE
    }
}

/// Boundary faces (and sides of non-manifold faces) that some ray can enter, with their
/// pixel boxes. A face is dropped only when no ray of the frame can enter it: for a
/// perspective view with the mesh in front of the eye, when the eye is strictly inside its
/// plane (exact); for orthographic views, when it clearly faces away from the view
/// direction.
fn candidates(frame: &Frame<'_>, mesh: &TetMesh) -> Vec<Candidate> {
    let adjacency = mesh.adjacency();
    let cam = frame.camera;
    let (_, _, fwd) = cam.basis();
    let eye = cam.eye();
    let faces: Vec<_> = adjacency
        .boundary_faces()
        .iter()
        .chain(adjacency.non_manifold_faces())
        .copied()
        .collect();
    faces
        .par_iter()
        .filter_map(|f| {
            let cell = frame.cells[f.cell.index()];
            let fv = FACE_VERTICES[f.local as usize];
            // Outward order reversed: inward.
            let tri = [cell[fv[0]], cell[fv[2]], cell[fv[1]]];
            let [a, b, c] = tri.map(|v| frame.points[v as usize]);
            if !frame.clip {
                if cam.is_perspective() {
                    // Inward triple: the cell is on the positive side; the eye must not be.
                    if predicates::orient3d(a, b, c, eye) == Orientation::Positive {
                        return None;
                    }
                } else {
                    let n = cross(sub(b, a), sub(c, a));
                    if dot(n, fwd) < -1e-9 * norm(n) {
                        return None;
                    }
                }
            }
            let box_ = cam.triangle_pixels([a, b, c])?;
            Some(Candidate {
                cell: f.cell.0,
                tri,
                box_,
            })
        })
        .collect()
}

/// The candidates overlapping each tile: CSR offsets and candidate indices.
fn bin(cands: &[Candidate], tx: u32, ty: u32) -> (Vec<u32>, Vec<u32>) {
    let n = (tx * ty) as usize;
    let mut count = vec![0u32; n + 1];
    let tiles = |c: &Candidate| {
        let [c0, r0, c1, r1] = c.box_;
        (c0 / TILE, r0 / TILE, c1 / TILE, r1 / TILE)
    };
    for c in cands {
        let (a, b, x, y) = tiles(c);
        for j in b..=y {
            for i in a..=x {
                count[(j * tx + i) as usize + 1] += 1;
            }
        }
    }
    for k in 0..n {
        count[k + 1] += count[k];
    }
    let mut next = count.clone();
    let mut out = vec![0u32; count[n] as usize];
    for (ci, c) in cands.iter().enumerate() {
        let (a, b, x, y) = tiles(c);
        for j in b..=y {
            for i in a..=x {
                let t = (j * tx + i) as usize;
                out[next[t] as usize] = ci as u32;
                next[t] += 1;
            }
        }
    }
    (count, out)
}

fn render_tile(
    frame: &Frame<'_>,
    cands: &[Candidate],
    faces: &[u32],
    x0: u32,
    y0: u32,
) -> (Vec<[f32; 4]>, RayStats) {
    let cam = frame.camera;
    let tw = TILE.min(cam.width() - x0);
    let th = TILE.min(cam.height() - y0);
    let mut stats = RayStats::default();
    // Entries of every pixel of the tile: (pixel, entry).
    let mut hits: Vec<(u32, Entry)> = Vec::new();
    let rays: Vec<Ray> = (0..tw * th)
        .map(|k| {
            let (i, j) = (x0 + k % tw, y0 + k / tw);
            let (p, q) = cam.ray(i, j);
            let mut ray = Ray::new(p, q);
            if let Some(d) = frame.depth {
                ray.stop = d.t(i, j);
            }
            ray
        })
        .collect();
    for &fi in faces {
        let c = &cands[fi as usize];
        let [bc0, br0, bc1, br1] = c.box_;
        let (i0, i1) = (bc0.max(x0), bc1.min(x0 + tw - 1));
        let (j0, j1) = (br0.max(y0), br1.min(y0 + th - 1));
        if i0 > i1 || j0 > j1 {
            continue;
        }
        let [a, b, cc] = c.tri;
        let [pa, pb, pc] = c.tri.map(|v| frame.points[v as usize]);
        for j in j0..=j1 {
            for i in i0..=i1 {
                let k = (j - y0) * tw + (i - x0);
                let ray = &rays[k as usize];
                let (va, vb, vc) = (sub(pa, ray.p), sub(pb, ray.p), sub(pc, ray.p));
                let f = &mut stats.exact_fallbacks;
                let s_ab = ray.side(frame, a, va, b, vb, f);
                if s_ab < 0.0 {
                    continue;
                }
                let s_bc = ray.side(frame, b, vb, cc, vc, f);
                if s_bc < 0.0 {
                    continue;
                }
                let s_ca = ray.side(frame, cc, vc, a, va, f);
                if s_ca < 0.0 {
                    continue;
                }
                let wsum = s_ab + s_bc + s_ca;
                let x: [f64; 3] =
                    std::array::from_fn(|m| (s_bc * va[m] + s_ca * vb[m] + s_ab * vc[m]) / wsum);
                let t = x[0] * ray.dir[0] + x[1] * ray.dir[1] + x[2] * ray.dir[2];
                hits.push((
                    k,
                    Entry {
                        t,
                        cell: c.cell,
                        tri: c.tri,
                        dets: [s_ab, s_bc, s_ca],
                    },
                ));
            }
        }
    }
    hits.sort_by(|x, y| x.0.cmp(&y.0).then(x.1.t.total_cmp(&y.1.t)));
    let mut out = vec![[0.0f32; 4]; (tw * th) as usize];
    // The pixels' runs of entries.
    let mut runs: Vec<(u32, usize, usize)> = Vec::new();
    let mut s = 0;
    while s < hits.len() {
        let k = hits[s].0;
        let mut e = s;
        while e < hits.len() && hits[e].0 == k {
            e += 1;
        }
        runs.push((k, s, e));
        s = e;
    }
    stats.rays_hit += runs.len() as u64;
    for &(k, s, e) in &runs {
        let ray = &rays[k as usize];
        let acc = if frame.fast {
            trace::<true>(frame, ray, &hits[s..e], &mut stats)
        } else {
            trace::<false>(frame, ray, &hits[s..e], &mut stats)
        };
        if acc.done && acc.t < frame.min_t {
            stats.terminated_early += 1;
        }
        let a = 1.0 - acc.t;
        out[k as usize] = [acc.e[0] as f32, acc.e[1] as f32, acc.e[2] as f32, a as f32];
    }
    (out, stats)
}

/// Front-to-back accumulation of one ray.
pub(super) struct Accum {
    e: [f64; 3],
    t: f64,
    done: bool,
    /// Even sampling: the index of the next sample.
    next_sample: u64,
}

impl Accum {
    fn new() -> Self {
        Self {
            e: [0.0; 3],
            t: 1.0,
            done: false,
            next_sample: 0,
        }
    }

    #[inline(always)]
    fn add(&mut self, s: Segment, min_t: f64) {
        for k in 0..3 {
            self.e[k] += self.t * s.emitted[k];
        }
        self.t *= s.transmittance;
        if self.t < min_t {
            self.done = true;
        }
    }
}

/// What is interpolated along a ray: the opacity and colour scalars and, on the fast path
/// of transfer functions, the extinction and luminance themselves.
#[derive(Copy, Clone, Default)]
struct P {
    so: f64,
    sc: f64,
    k: f64,
    l: [f64; 3],
}

impl P {
    #[inline(always)]
    fn lerp(&self, o: &P, u: f64) -> P {
        P {
            so: self.so + u * (o.so - self.so),
            sc: self.sc + u * (o.sc - self.sc),
            k: self.k + u * (o.k - self.k),
            l: std::array::from_fn(|c| self.l[c] + u * (o.l[c] - self.l[c])),
        }
    }
}

/// A vertex of the current entry face: id, coordinates relative to the ray start, depth
/// along the ray, field values, and the transfer-function piece its scalars lie in (0 off
/// the fast path).
#[derive(Copy, Clone)]
struct V {
    id: u32,
    piece: u32,
    x: [f64; 3],
    t: f64,
    f: P,
}

#[inline(always)]
fn vertex<const FAST: bool>(frame: &Frame<'_>, ray: &Ray, id: u32) -> V {
    let i = id as usize;
    let so = if frame.so_cell {
        0.0
    } else {
        f64::from(frame.so[i])
    };
    let sc = if frame.same_scalar {
        so
    } else if !FAST && frame.sc_cell {
        0.0
    } else {
        f64::from(frame.sc[i])
    };
    let (k, l, piece) = if FAST {
        let ([k, r, g, b], piece) = frame.vopt[i];
        (
            f64::from(k),
            [f64::from(r), f64::from(g), f64::from(b)],
            piece,
        )
    } else {
        (0.0, [0.0; 3], 0)
    };
    let x = sub(frame.points[i], ray.p);
    V {
        id,
        piece,
        x,
        t: dot(x, ray.dir),
        f: P { so, sc, k, l },
    }
}

/// Barycentric weights w normalised (a zero sum, only for a degenerate face, gives the
/// centroid).
#[inline(always)]
fn normalise(w: [f64; 3]) -> [f64; 3] {
    let s = w[0] + w[1] + w[2];
    if s > 0.0 {
        let inv = 1.0 / s;
        [w[0] * inv, w[1] * inv, w[2] * inv]
    } else {
        [1.0 / 3.0; 3]
    }
}

/// The depth of the point with normalised weights w on the triple x.
#[inline(always)]
fn depth(w: &[f64; 3], x: &[V; 3]) -> f64 {
    w[0] * x[0].t + w[1] * x[1].t + w[2] * x[2].t
}

/// The scalars at the point with normalised weights w on the triple x (into `f`).
#[inline(always)]
fn blend_scalars(w: &[f64; 3], x: &[V; 3], f: &mut P) {
    f.so = w[0] * x[0].f.so + w[1] * x[1].f.so + w[2] * x[2].f.so;
    f.sc = w[0] * x[0].f.sc + w[1] * x[1].f.sc + w[2] * x[2].f.sc;
}

/// Extinction and luminance at the point with normalised weights w on the triple x.
#[inline(always)]
fn blend_optics(w: &[f64; 3], x: &[V; 3], f: &mut P) {
    f.k = w[0] * x[0].f.k + w[1] * x[1].f.k + w[2] * x[2].f.k;
    f.l = std::array::from_fn(|c| w[0] * x[0].f.l[c] + w[1] * x[1].f.l[c] + w[2] * x[2].f.l[c]);
}

/// The exit face for the sign pattern of (v, x0), (v, x1), (v, x2) (bit i set when
/// positive): 0, 1, 2 = the face opposite x0, x1, x2; 3 = no face (impossible for a
/// consistent cell). The face opposite x_e is crossed when (v, x_{e+1}) is positive and
/// (v, x_{e+2}) negative.
const EXIT: [u8; 8] = [3, 2, 0, 0, 1, 2, 1, 3];
const NEXT: [usize; 5] = [0, 1, 2, 0, 1];

/// One walk in progress: from a boundary entry until the ray leaves the mesh (or is done).
///
/// State: the entry face as a triple x (edge signs positive in the order x0 → x1 → x2)
/// and `tt[i]`, the edge value of the edge *not* containing x_i, which is also the
/// barycentric weight of x_i at the point where the ray crosses the face. A walk is
/// advanced one cell at a time ([`Walk::step`]) so that a thread can interleave several
/// rays and overlap their memory latencies; each ray's arithmetic is the same in any
/// interleaving, so the image does not depend on it.
struct Walk {
    x: [V; 3],
    tt: [f64; 3],
    t_in: f64,
    f_in: P,
    /// Whether `f_in` holds the scalars (so, sc) and the optics (κ, L) at the entry point:
    /// each is blended only when a cell needs it (cells within one transfer-function piece
    /// need only the optics, the others only the scalars).
    scalars_in: bool,
    optics_in: bool,
    cell: u32,
    /// The current cell's vertices and neighbours, and its vertex opposite the entry face,
    /// loaded one step ahead (before the previous cell's integral, so that the loads and
    /// the integral overlap).
    cv: [u32; 4],
    nb: [u32; 4],
    v: V,
    steps: u64,
    segments: u64,
}

impl Walk {
    fn new<const FAST: bool>(frame: &Frame<'_>, ray: &Ray, entry: &Entry) -> Self {
        let x = entry.tri.map(|id| vertex::<FAST>(frame, ray, id));
        let [s01, s12, s20] = entry.dets;
        let tt = [s12, s20, s01];
        let w = normalise(tt);
        let mut f_in = P::default();
        blend_scalars(&w, &x, &mut f_in);
        if FAST {
            blend_optics(&w, &x, &mut f_in);
        }
        let mut walk = Self {
            t_in: depth(&w, &x),
            v: x[0],
            x,
            tt,
            f_in,
            scalars_in: true,
            optics_in: FAST,
            cell: entry.cell,
            cv: [0; 4],
            nb: [0; 4],
            steps: 0,
            segments: 0,
        };
        walk.load::<FAST>(frame, ray, entry.cell);
        walk
    }

    /// Loads cell `c` (vertices, neighbours, and the vertex not on the current triple).
    #[inline(always)]
    fn load<const FAST: bool>(&mut self, frame: &Frame<'_>, ray: &Ray, c: u32) {
        let cv = frame.cells[c as usize];
        let i = 4 * c as usize;
        self.nb = [
            frame.adj[i],
            frame.adj[i + 1],
            frame.adj[i + 2],
            frame.adj[i + 3],
        ];
        let vid = cv[0]
            .wrapping_add(cv[1])
            .wrapping_add(cv[2])
            .wrapping_add(cv[3])
            .wrapping_sub(self.x[0].id)
            .wrapping_sub(self.x[1].id)
            .wrapping_sub(self.x[2].id);
        self.cv = cv;
        self.cell = c;
        self.v = vertex::<FAST>(frame, ray, vid);
    }

    /// Crosses one cell; `false` once the walk is over (the ray left the mesh, is done, or
    /// met an inconsistent cell).
    #[inline(always)]
    fn step<const FAST: bool>(
        &mut self,
        frame: &Frame<'_>,
        ray: &Ray,
        acc: &mut Accum,
        stats: &mut RayStats,
    ) -> bool {
        self.steps += 1;
        if self.steps > frame.max_steps {
            stats.degenerate_rays += 1;
            return false;
        }
        let cell = self.cell;
        let cv = self.cv;
        let v = self.v;
        let vid = v.id;
        // orient3d(p, q, v, x_i) = d·(v × x_i) = x_i·(d × v): one cross product for the
        // three edges. The static bound covers this order of evaluation too (it is the
        // same determinant of the same three difference vectors, rows permuted).
        let dv = cross(ray.d, v.x);
        let f = &mut stats.exact_fallbacks;
        let x = &self.x;
        let sv = [
            ray.certify(frame, vid, x[0].id, dot(dv, x[0].x), f),
            ray.certify(frame, vid, x[1].id, dot(dv, x[1].x), f),
            ray.certify(frame, vid, x[2].id, dot(dv, x[2].x), f),
        ];
        let code = usize::from(sv[0] > 0.0)
            | usize::from(sv[1] > 0.0) << 1
            | usize::from(sv[2] > 0.0) << 2;
        let e = EXIT[code] as usize;
        if e == 3 {
            stats.degenerate_rays += 1;
            return false;
        }
        let (e1, e2) = (NEXT[e + 1], NEXT[e + 2]);
        let opp = x[e].id;
        // One transfer-function piece over the whole cell: κ and L blend exactly.
        let one_piece =
            FAST && x[0].piece == v.piece && x[1].piece == v.piece && x[2].piece == v.piece;
        // Values at the entry that this cell needs and the previous one did not make.
        if one_piece && !self.optics_in {
            blend_optics(&normalise(self.tt), &self.x, &mut self.f_in);
        }
        if !one_piece && !self.scalars_in {
            blend_scalars(&normalise(self.tt), &self.x, &mut self.f_in);
        }
        // The exit face is the triple with x_e replaced by v: read cyclically from e it is
        // (v, x_e1, x_e2), whose edge values are (v,x_e1) = sv[e1], (x_e1,x_e2) = tt[e]
        // (unchanged) and (x_e2,v) = −sv[e2].
        self.x[e] = v;
        self.tt[e1] = -sv[e2];
        self.tt[e2] = sv[e1];
        let w = normalise(self.tt);
        let t_out = depth(&w, &self.x);
        let mut f_out = P::default();
        if one_piece {
            blend_optics(&w, &self.x, &mut f_out);
        } else {
            blend_scalars(&w, &self.x, &mut f_out);
        }
        if !FAST && frame.so_cell {
            self.f_in.so = f64::from(frame.so[cell as usize]);
            f_out.so = self.f_in.so;
        }
        if !FAST && frame.sc_cell {
            self.f_in.sc = f64::from(frame.sc[cell as usize]);
            f_out.sc = self.f_in.sc;
        }
        // The neighbour across the exit face (the local index of the opposite vertex),
        // loaded now, before this cell's integral.
        let k = usize::from(cv[1] == opp)
            + 2 * usize::from(cv[2] == opp)
            + 3 * usize::from(cv[3] == opp);
        let n = self.nb[k];
        let more = n != NO_NEIGHBOR;
        if more {
            self.load::<FAST>(frame, ray, n);
        }
        let empty = frame.empty[(cell / 64) as usize] >> (cell % 64) & 1 == 1;
        if !empty && t_out > 0.0 {
            integrate(
                frame,
                acc,
                [self.t_in, t_out, ray.stop],
                &self.f_in,
                &f_out,
                one_piece,
            );
            self.segments += 1;
            if acc.done {
                return false;
            }
        }
        if t_out >= ray.stop {
            // The opaque surface is in this cell: nothing behind it is seen.
            acc.done = true;
            return false;
        }
        self.t_in = t_out;
        self.f_in = f_out;
        self.scalars_in = !one_piece;
        self.optics_in = one_piece;
        more
    }
}

/// One pixel's ray: the walks from its entries (sorted by depth), front to back.
/// `FAST`: the frame interpolates κ and L ([`Frame::fast`]), known at compile time so the
/// walk's inner loop carries no test of it.
fn trace<const FAST: bool>(
    frame: &Frame<'_>,
    ray: &Ray,
    entries: &[(u32, Entry)],
    stats: &mut RayStats,
) -> Accum {
    let mut acc = Accum::new();
    for (_, entry) in entries {
        if entry.t >= ray.stop {
            // Behind the opaque surface (entries come in order of depth).
            break;
        }
        stats.entries += 1;
        let mut w = Walk::new::<FAST>(frame, ray, entry);
        while w.step::<FAST>(frame, ray, &mut acc, stats) {}
        stats.steps += w.steps;
        stats.segments += w.segments;
        if acc.done {
            break;
        }
    }
    acc
}

/// Integrates the part of one cell's segment `[t[0], t[1]]` in front of the ray start and
/// of the opaque surface at depth `t[2]` (∞ without one). `one_piece`: the cell lies in one
/// piece of the transfer functions, so the blended κ and L are exact.
#[inline(always)]
fn integrate(frame: &Frame<'_>, acc: &mut Accum, t: [f64; 3], f0: &P, f1: &P, one_piece: bool) {
    let (mut t0, mut t1, stop) = (t[0], t[1], t[2]);
    let (clipped, clipped_back);
    let (mut f0, mut f1) = (f0, f1);
    if t1 > stop {
        // Only when the surface is in this cell: end there, with the fields linear along
        // the segment (a segment wholly behind it is never integrated: the walk stops).
        if t0 >= stop {
            return;
        }
        clipped_back = f0.lerp(f1, (stop - t0) / (t1 - t0));
        f1 = &clipped_back;
        t1 = stop;
    }
    if t0 < 0.0 {
        // Only when the mesh reaches behind the start: begin at depth 0.
        clipped = f0.lerp(f1, -t0 / (t1 - t0));
        f0 = &clipped;
        t0 = 0.0;
    }
    let len = (t1 - t0).max(0.0);
    match frame.sampling {
        Sampling::Faces => {
            let s = if one_piece {
                frame.integ.linear_piece(f0.l, f1.l, f0.k, f1.k, len)
            } else {
                frame.integ.segment([f0.so, f1.so], [f0.sc, f1.sc], len)
            };
            acc.add(s, frame.min_t);
        }
        Sampling::Even { step } => {
            // Samples at (k + ½)·step in [t0, t1); `next_sample` never goes back, so a
            // sample on a face is taken once.
            let first = ((t0 / step) - 0.5).ceil().max(0.0) as u64;
            let mut k = first.max(acc.next_sample);
            loop {
                let tk = (k as f64 + 0.5) * step;
                if tk >= t1 {
                    break;
                }
                let u = if len > 0.0 { (tk - t0) / len } else { 0.0 };
                let (g, kappa) = frame
                    .integ
                    .point(f0.so + u * (f1.so - f0.so), f0.sc + u * (f1.sc - f0.sc));
                acc.add(optics::constant(g, kappa, step), frame.min_t);
                k += 1;
                if acc.done {
                    break;
                }
            }
            acc.next_sample = k;
        }
    }
}
