//! The ray caster on solid uniform and rectilinear grids, walked as they are: no tetrahedra
//! are made.
//!
//! # The walk
//! Each pixel's ray x(t) = p + t·d̂ (p and q the camera's two stored points, d̂ the unit
//! direction of q − p, t the distance from p, as the walk of tetrahedra measures it) is
//! clipped to the grid's box (slabs; t ≥ 0, so the integral starts at the ray start when
//! the camera is inside the box), and the cells it crosses are visited in order by a 3D DDA
//! (Amanatides & Woo, "A fast voxel traversal algorithm for ray tracing", Eurographics
//! 1987): per axis the depth at which the ray crosses the next coordinate plane, and the
//! axis with the smallest one is stepped. The planes are the grid's own coordinates
//! (`origin + i·spacing` as [`Grid::point`] computes them, or the rectilinear arrays), read
//! from a table, never accumulated; a uniform grid finds the first cell by one division,
//! a rectilinear one by a binary search.
//!
//! # The interpolant: the tetrahedra of `Grid::to_tet_mesh`, implicit
//! [`Grid::to_tet_mesh`] fans every quadrilateral face from its vertex of smallest global id
//! and cones every hexahedron from its smallest vertex ([`tetvis_mesh::cells`]). With the
//! points numbered i fastest, the smallest vertex of cell (i, j, k) is its corner
//! (i, j, k), and the smallest vertex of each of the three faces opposite it is the one
//! nearest that corner, so the three fan diagonals all end at (i+1, j+1, k+1): the six
//! tetrahedra are the Kuhn (Freudenthal) simplices around that diagonal, one per order of
//! the local coordinates u = (u₀, u₁, u₂) ∈ [0, 1]³ (per axis affine in x, also on a
//! rectilinear or decreasing axis, so barycentric coordinates carry over). In the simplex
//! u_a ≥ u_b ≥ u_c the barycentric interpolant is
//!
//! ```text
//! f(u) = f₀₀₀ + u_a·(f[e_a] − f₀₀₀) + u_b·(f[e_a + e_b] − f[e_a]) + u_c·(f₁₁₁ − f[e_a + e_b])
//! ```
//!
//! Summed over the corners' Möbius coefficients m_S = Σ_{T ⊆ S} (−1)^{|S∖T|} f_T (S a set
//! of axes, f_S the corner one step along those axes) this is the Lovász extension
//! (Lovász, "Submodular functions and convexity", 1983) f(u) = Σ_S m_S·min_{a ∈ S} u_a,
//! evaluated with three minima and no branch; the trilinear interpolant is the same sum
//! with products Π_{a ∈ S} u_a instead of minima.
//!
//! The ray's local coordinates are affine in t inside a cell, so its segment there is cut
//! into at most four linear pieces by the planes u_a = u_b it crosses (each pair changes
//! order at most once: at most three breakpoints); the fields are evaluated at the
//! breakpoints with the formula (continuous, so a tie gives the same value either way), and
//! each piece is integrated with the frame's [`SegmentIntegrator::segment`]. Those pieces
//! are exactly the segments the walk of the tetrahedralized grid integrates, with the same
//! values at their ends, so the image is the tetrahedralized grid's to round-off. Cell
//! fields are constant per hexahedron (its tetrahedra inherit the value).
//!
//! One material (glow C·ρ, extinction τ·ρ): E = (C/τ)(1 − T) depends only on ∫ρ, so the
//! pieces of the whole ray add their ∫ρ (the trapezoid of the clamped end densities, as
//! each segment integral takes them) and the ray is integrated once, at its end; the result
//! is the composite of the pieces' integrals up to rounding. Early termination is then
//! τ∫ρ > −ln(threshold), tested after each cell.
//!
//! # Even sampling and the trilinear interpolant
//! `even:H` takes samples at depths (k + ½)·H as the walk of tetrahedra does, of the
//! linear interpolant above ([`Interp::Linear`]) or of the trilinear one
//! ([`Interp::Trilinear`], f = Σ f_c·Π(u or 1 − u) over the eight corners), each standing
//! for a step H with the glow and extinction at the sample.
//!
//! # Opaque surfaces
//! With an opaque surface in the scene, each ray is clipped to [0, t) with t the surface's
//! depth at its pixel (as measured here, along the unit direction from p) before the walk:
//! the last cell's piece ends there (the interpolant evaluated at the clipped end), and
//! even sampling takes no sample at or beyond it.
//!
//! # Empty space and early termination
//! A per-frame bit per cell (computed in parallel) marks the cells whose opacity scalar
//! range (over the eight corners, which bounds both interpolants) maps to zero extinction
//! and glow ([`SegmentIntegrator::is_empty_over`]); the walk steps over them without
//! reading their corners. Rays stop once the transmittance falls below the threshold.
//! Memory: the grid and its fields, one bit per cell, and O(image).

use rayon::prelude::*;
use tetvis_mesh::{Grid, GridGeometry};

use super::{check_options, check_step, Accum, Interp, RayCastSettings, RayStats, Sampling, TILE};
use crate::image::Image;
use crate::method::{FrameInputs, MethodStats};
use crate::optics::{self, SegmentIntegrator};
use crate::tf::Material;
use crate::RenderError;
use tetvis_mesh::vector::{norm, sub};

/// One axis of the grid: its plane coordinates and the inverse widths of its cells.
struct Axis {
    /// The coordinate of plane i, for i in 0..n (as [`Grid::point`] gives it).
    c: Vec<f64>,
    /// 1 / (c[i + 1] − c[i]), for the n − 1 cells.
    inv_w: Vec<f64>,
    /// A uniform axis: (origin, 1 / spacing), for locating the first cell by a division.
    uniform: Option<(f64, f64)>,
    /// The coordinates increase with the index.
    increasing: bool,
    lo: f64,
    hi: f64,
}

impl Axis {
    fn new(c: Vec<f64>, uniform: Option<(f64, f64)>) -> Self {
        let inv_w = c.windows(2).map(|w| 1.0 / (w[1] - w[0])).collect();
        let (first, last) = (c[0], c[c.len() - 1]);
        Self {
            inv_w,
            uniform,
            increasing: last > first,
            lo: first.min(last),
            hi: first.max(last),
            c,
        }
    }

    /// The cell (0..n − 1) whose slab holds x (clamped to the grid).
    #[inline]
    fn locate(&self, x: f64) -> usize {
        let cells = self.inv_w.len();
        let i = match self.uniform {
            Some((o, inv_h)) => {
                let r = ((x - o) * inv_h).floor();
                if r > 0.0 {
                    r as usize
                } else {
                    0
                }
            }
            None if self.increasing => self.c.partition_point(|&v| v <= x).saturating_sub(1),
            None => self.c.partition_point(|&v| v >= x).saturating_sub(1),
        };
        i.min(cells - 1)
    }
}

/// Per-frame, read-only state shared by all rows.
struct Frame<'a> {
    axes: [Axis; 3],
    /// Point strides along j and k.
    sj: usize,
    sk: usize,
    /// Cells along i, and along i and j together.
    ci: usize,
    cij: usize,
    so: &'a [f32],
    sc: &'a [f32],
    so_cell: bool,
    sc_cell: bool,
    /// Colour and opacity read the same point values (one set of corners).
    same: bool,
    /// One material: the pieces add their ∫ρ and the ray is integrated once.
    one_material: bool,
    /// Point fields and an integrator with vertex optics: a cell whose scalar ranges lie
    /// in one interval of the transfer functions integrates its pieces with κ and L
    /// linear in the scalars, with no function evaluation.
    one_piece: bool,
    /// One material: the ∫ρ past which the transmittance is below the threshold (∞ when
    /// nothing absorbs or the threshold is 0).
    stop_depth: f64,
    integ: &'a SegmentIntegrator,
    /// Bit c set: cell c has zero extinction and glow.
    empty: Vec<u64>,
    sampling: Sampling,
    interp: Interp,
    min_t: f64,
}

/// Draws `grid` (accepted by [`crate::method::draws_natively`]) into `image`.
pub(super) fn draw(
    settings: &RayCastSettings,
    grid: &Grid,
    inputs: &FrameInputs<'_>,
    image: &mut Image,
) -> Result<MethodStats, RenderError> {
    check_options(settings.sampling, inputs.min_transmittance)?;
    grid.point_data.check_len(grid.num_points())?;
    grid.cell_data.check_len(grid.num_cells())?;
    let resolved = inputs.mapping.resolve_grid(grid)?;
    let dims = grid.dims();
    let axes: [Axis; 3] = match grid.geometry() {
        GridGeometry::Uniform { origin, spacing } => std::array::from_fn(|a| {
            // The same coordinates as `Grid::point` (and so as the tetrahedra's points).
            let c = (0..dims[a])
                .map(|i| origin[a] + i as f64 * spacing[a])
                .collect();
            Axis::new(c, Some((origin[a], 1.0 / spacing[a])))
        }),
        GridGeometry::Rectilinear { x, y, z } => {
            [x.clone(), y.clone(), z.clone()].map(|c| Axis::new(c, None))
        }
        GridGeometry::Curvilinear { .. } => {
            return Err(RenderError::Internal(
                "the grid ray caster was handed a curvilinear grid".into(),
            ))
        }
    };
    let diagonal = norm(std::array::from_fn(|a| axes[a].hi - axes[a].lo));
    check_step(settings.sampling, diagonal)?;
    let integ = resolved.integrator(settings.integration, diagonal)?;
    let (so, so_cell) = resolved.opacity.parts();
    let (sc, sc_cell) = resolved.color.parts();
    let cells = [dims[0] - 1, dims[1] - 1, dims[2] - 1];
    let mut frame = Frame {
        sj: dims[0],
        sk: dims[0] * dims[1],
        ci: cells[0],
        cij: cells[0] * cells[1],
        so,
        sc,
        so_cell,
        sc_cell,
        same: resolved.same_scalar && so_cell == sc_cell,
        one_material: matches!(resolved.material, Material::Constant { .. }),
        one_piece: integ.has_vertex_optics() && !so_cell && !sc_cell,
        stop_depth: match resolved.material {
            Material::Constant { absorb, .. } if absorb > 0.0 && inputs.min_transmittance > 0.0 => {
                -inputs.min_transmittance.ln() / absorb
            }
            _ => f64::INFINITY,
        },
        integ: &integ,
        empty: Vec::new(),
        sampling: settings.sampling,
        interp: settings.interp,
        min_t: inputs.min_transmittance,
        axes,
    };
    frame.empty = empty_cells(&frame, cells[0] * cells[1] * cells[2]);
    let camera = inputs.camera;
    let w = camera.width();
    let tiles_x = w.div_ceil(TILE);
    let pixels = image.pixels_mut();
    // One task per row of tiles, writing straight into its rows of the image; inside, tile
    // by tile (neighbouring rays cross neighbouring cells).
    let row_stats: Vec<RayStats> = pixels
        .par_chunks_mut((TILE * w) as usize)
        .enumerate()
        .map(|(ty, rows)| {
            let mut s = RayStats::default();
            let y0 = ty as u32 * TILE;
            let th = (rows.len() / w as usize) as u32;
            for tx in 0..tiles_x {
                let x0 = tx * TILE;
                for j in 0..th {
                    for i in x0..(x0 + TILE).min(w) {
                        let (p, q) = camera.ray(i, y0 + j);
                        let stop = inputs.depth.map_or(f64::INFINITY, |d| d.t(i, y0 + j));
                        let acc = trace(&frame, p, q, stop, &mut s);
                        rows[(j * w + i) as usize] = [
                            acc.e[0] as f32,
                            acc.e[1] as f32,
                            acc.e[2] as f32,
                            (1.0 - acc.t) as f32,
                        ];
                    }
                }
            }
            s
        })
        .collect();
    let mut rays = RayStats::default();
    for s in &row_stats {
        rays.add(s);
    }
    let axis_bytes: usize = frame
        .axes
        .iter()
        .map(|a| 8 * (a.c.len() + a.inv_w.len()))
        .sum();
    Ok(MethodStats {
        rays,
        // (The frame counts the bit per cell.)
        bytes: integ.heap_bytes() + axis_bytes,
        ..MethodStats::default()
    })
}

/// The cells whose opacity scalar range over their corners maps to nothing, as a bit set.
fn empty_cells(frame: &Frame<'_>, n: usize) -> Vec<u64> {
    (0..n.div_ceil(64))
        .into_par_iter()
        .map(|wi| {
            let mut word = 0u64;
            for b in 0..64 {
                let c = wi * 64 + b;
                if c >= n {
                    break;
                }
                let (lo, hi) = if frame.so_cell {
                    let v = f64::from(frame.so[c]);
                    (v, v)
                } else {
                    let (i, j, k) = (
                        c % frame.ci,
                        (c / frame.ci) % (frame.cij / frame.ci),
                        c / frame.cij,
                    );
                    let f = corners(
                        frame.so,
                        i + frame.sj * j + frame.sk * k,
                        frame.sj,
                        frame.sk,
                    );
                    let lo = f.iter().fold(f64::INFINITY, |m, &v| m.min(v));
                    let hi = f.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
                    (lo, hi)
                };
                if frame.integ.is_empty_over(lo, hi) {
                    word |= 1 << b;
                }
            }
            word
        })
        .collect()
}

/// The eight corner values of the cell whose corner (i, j, k) is point `base`, indexed by
/// the bits (i, j, k) of the corner.
#[inline(always)]
fn corners(v: &[f32], base: usize, sj: usize, sk: usize) -> [f64; 8] {
    let g = |o: usize| f64::from(v[base + o]);
    [
        g(0),
        g(1),
        g(sj),
        g(sj + 1),
        g(sk),
        g(sk + 1),
        g(sk + sj),
        g(sk + sj + 1),
    ]
}

/// The Möbius coefficients of a cell's corner values (f indexed by the bits (i, j, k) of
/// the corner): m_S = Σ_{T ⊆ S} (−1)^{|S∖T|} f_T, so that f_S = Σ_{T ⊆ S} m_T. Both
/// interpolants are sums over them (module docs). Exact for f32 corner values (sums of at
/// most eight of them, in f64).
#[inline(always)]
fn mobius(f: [f64; 8]) -> [f64; 8] {
    [
        f[0],
        f[1] - f[0],
        f[2] - f[0],
        f[3] - f[1] - f[2] + f[0],
        f[4] - f[0],
        f[5] - f[1] - f[4] + f[0],
        f[6] - f[2] - f[4] + f[0],
        f[7] - f[3] - f[5] - f[6] + f[1] + f[2] + f[4] - f[0],
    ]
}

/// The interpolant of the cell's six Kuhn tetrahedra at local coordinates u, from the
/// Möbius coefficients m: Σ_S m_S·min_{a ∈ S} u_a (the Lovász extension of the corner
/// values; on the simplex u_a ≥ u_b ≥ u_c it is the barycentric blend of the module docs).
/// No branch and no table.
#[inline(always)]
fn kuhn(u: [f64; 3], m: &[f64; 8]) -> f64 {
    let m01 = u[0].min(u[1]);
    m[0] + m[1] * u[0]
        + m[2] * u[1]
        + m[4] * u[2]
        + m[3] * m01
        + m[5] * u[0].min(u[2])
        + m[6] * u[1].min(u[2])
        + m[7] * m01.min(u[2])
}

/// The trilinear interpolant of the cell at local coordinates u, from the Möbius
/// coefficients m: Σ_S m_S·Π_{a ∈ S} u_a.
#[inline(always)]
fn trilinear(u: [f64; 3], m: &[f64; 8]) -> f64 {
    let u01 = u[0] * u[1];
    m[0] + m[1] * u[0]
        + m[2] * u[1]
        + m[4] * u[2]
        + m[3] * u01
        + m[5] * u[0] * u[2]
        + m[6] * u[1] * u[2]
        + m[7] * u01 * u[2]
}

/// Both scalars of a cell: the Möbius coefficients of a point field's corners, or the
/// cell's value.
struct CellValues {
    so: [f64; 8],
    sc: [f64; 8],
    so_c: f64,
    sc_c: f64,
}

impl CellValues {
    #[inline(always)]
    fn load(frame: &Frame<'_>, cell: usize, base: usize) -> Self {
        let (sj, sk) = (frame.sj, frame.sk);
        let (so, so_c) = if frame.so_cell {
            ([0.0; 8], f64::from(frame.so[cell]))
        } else {
            (mobius(corners(frame.so, base, sj, sk)), 0.0)
        };
        let (sc, sc_c) = if frame.same {
            (so, so_c)
        } else if frame.sc_cell {
            ([0.0; 8], f64::from(frame.sc[cell]))
        } else {
            (mobius(corners(frame.sc, base, sj, sk)), 0.0)
        };
        Self { so, sc, so_c, sc_c }
    }

    /// The opacity and colour scalars at local coordinates u.
    #[inline(always)]
    fn at(&self, frame: &Frame<'_>, u: [f64; 3], trilin: bool) -> (f64, f64) {
        let eval = |f: &[f64; 8]| if trilin { trilinear(u, f) } else { kuhn(u, f) };
        let so = if frame.so_cell {
            self.so_c
        } else {
            eval(&self.so)
        };
        let sc = if frame.same {
            so
        } else if frame.sc_cell {
            self.sc_c
        } else {
            eval(&self.sc)
        };
        (so, sc)
    }
}

/// A cell whose opacity and colour scalars (over its eight corners, which bound both
/// interpolants) each lie in one interval of their transfer functions: there κ is linear
/// in the opacity scalar and L in the colour scalar, so both follow from their values at
/// the ranges' ends ([`SegmentIntegrator::vertex_optics`]), and each piece is integrated by
/// [`SegmentIntegrator::linear_piece`], as the walk of tetrahedra does for a tetrahedron
/// whose four vertices share an interval.
struct OnePiece {
    so_lo: f64,
    dk: f64,
    k_lo: f64,
    sc_lo: f64,
    dl: [f64; 3],
    l_lo: [f64; 3],
}

impl OnePiece {
    /// The cell with corner point `base`, or `None` when its scalars span more than one
    /// interval (or are not finite).
    #[inline(always)]
    fn of(frame: &Frame<'_>, base: usize) -> Option<Self> {
        let range = |v: &[f32]| {
            let f = corners(v, base, frame.sj, frame.sk);
            let lo = f.iter().fold(f64::INFINITY, |m, &x| m.min(x));
            let hi = f.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x));
            (lo, hi)
        };
        let (o_lo, o_hi) = range(frame.so);
        let (c_lo, c_hi) = if frame.same {
            (o_lo, o_hi)
        } else {
            range(frame.sc)
        };
        if !(o_lo.is_finite() && o_hi.is_finite() && c_lo.is_finite() && c_hi.is_finite()) {
            return None;
        }
        let a = frame.integ.vertex_optics(o_lo, c_lo)?;
        let b = frame.integ.vertex_optics(o_hi, c_hi)?;
        if a.piece != b.piece {
            return None;
        }
        let inv = |lo: f64, hi: f64| if hi > lo { 1.0 / (hi - lo) } else { 0.0 };
        let (io, ic) = (inv(o_lo, o_hi), inv(c_lo, c_hi));
        Some(Self {
            so_lo: o_lo,
            dk: (b.kappa - a.kappa) * io,
            k_lo: a.kappa,
            sc_lo: c_lo,
            dl: std::array::from_fn(|i| (b.lum[i] - a.lum[i]) * ic),
            l_lo: a.lum,
        })
    }

    /// κ and L at opacity and colour scalars (so, sc) of the cell.
    #[inline(always)]
    fn at(&self, (so, sc): (f64, f64)) -> (f64, [f64; 3]) {
        let k = self.k_lo + (so - self.so_lo) * self.dk;
        let x = sc - self.sc_lo;
        (
            k.max(0.0),
            std::array::from_fn(|i| self.l_lo[i] + x * self.dl[i]),
        )
    }
}

/// The ray state per axis: cell index, step (+1, −1 or 0), the depth of the next plane.
struct Dda {
    idx: [usize; 3],
    step: [i8; 3],
    t_next: [f64; 3],
}

/// One pixel's ray through the grid, front to back, up to depth `stop` (the opaque
/// surface's, ∞ without one).
fn trace(frame: &Frame<'_>, p: [f64; 3], q: [f64; 3], stop: f64, stats: &mut RayStats) -> Accum {
    let acc = Accum::new();
    let d = sub(q, p);
    let n = norm(d);
    let dir = d.map(|x| x / n);
    let inv = dir.map(|x| 1.0 / x);
    // Clip to the box (slabs), in front of the ray start and of the opaque surface.
    let (mut t_in, mut t_out) = (0.0f64, stop);
    for a in 0..3 {
        let ax = &frame.axes[a];
        if dir[a] == 0.0 {
            if !(ax.lo <= p[a] && p[a] <= ax.hi) {
                return acc;
            }
            continue;
        }
        let (t0, t1) = ((ax.lo - p[a]) * inv[a], (ax.hi - p[a]) * inv[a]);
        t_in = t_in.max(t0.min(t1));
        t_out = t_out.min(t0.max(t1));
    }
    // NaN-safe: a ray that meets no interior point of the box (or NaN depths) is a miss.
    if t_in.partial_cmp(&t_out) != Some(std::cmp::Ordering::Less) {
        return acc;
    }
    stats.rays_hit += 1;
    stats.entries += 1;
    let mut ray = RayAccum { acc, depth: 0.0 };
    let x: [f64; 3] = std::array::from_fn(|a| p[a] + t_in * dir[a]);
    let mut dda = Dda {
        idx: [0; 3],
        step: [0; 3],
        t_next: [f64::INFINITY; 3],
    };
    for a in 0..3 {
        let ax = &frame.axes[a];
        dda.idx[a] = ax.locate(x[a]);
        if dir[a] != 0.0 {
            dda.step[a] = if (dir[a] > 0.0) == ax.increasing {
                1
            } else {
                -1
            };
            dda.t_next[a] = next_plane(ax, dda.idx[a], dda.step[a], p[a], inv[a]);
        }
    }
    let mut t = t_in;
    let mut steps = 0u64;
    let mut segments = 0u64;
    loop {
        let m = if dda.t_next[0] <= dda.t_next[1] {
            if dda.t_next[0] <= dda.t_next[2] {
                0
            } else {
                2
            }
        } else if dda.t_next[1] <= dda.t_next[2] {
            1
        } else {
            2
        };
        let t_next = dda.t_next[m];
        // (A NaN depth ends the walk.)
        let last = t_next >= t_out || t_next.is_nan();
        let t1 = if last { t_out } else { t_next };
        steps += 1;
        if t1 > t {
            let [i, j, k] = dda.idx;
            let cell = i + frame.ci * j + frame.cij * k;
            if frame.empty[cell / 64] >> (cell % 64) & 1 == 0 {
                segments += integrate_cell(frame, &mut ray, &dda, cell, p, dir, [t, t1]);
                if ray.acc.done {
                    break;
                }
            }
            t = t1;
        }
        if last {
            break;
        }
        // Step across the plane (never outside the grid: the box exit comes first, and the
        // index range guards rounding).
        let ax = &frame.axes[m];
        let i = dda.idx[m];
        let ni = if dda.step[m] > 0 {
            if i + 1 >= ax.inv_w.len() {
                break;
            }
            i + 1
        } else {
            if i == 0 {
                break;
            }
            i - 1
        };
        dda.idx[m] = ni;
        dda.t_next[m] = next_plane(ax, ni, dda.step[m], p[m], inv[m]);
    }
    stats.steps += steps;
    stats.segments += segments;
    let mut acc = ray.acc;
    if frame.one_material && ray.depth > 0.0 {
        // The whole ray's one-material integral: (C/τ)(1 − exp(−τ∫ρ)).
        let depth = ray.depth;
        acc.add(
            frame.integ.segment([depth, depth], [depth, depth], 1.0),
            frame.min_t,
        );
    }
    if acc.done && acc.t < frame.min_t {
        stats.terminated_early += 1;
    }
    acc
}

/// A ray's accumulation: front to back, or (one material) its ∫ρ so far.
struct RayAccum {
    acc: Accum,
    depth: f64,
}

/// The depth at which the ray leaves cell `i` of axis `ax` going `step`.
#[inline(always)]
fn next_plane(ax: &Axis, i: usize, step: i8, p: f64, inv: f64) -> f64 {
    let plane = if step > 0 { ax.c[i + 1] } else { ax.c[i] };
    (plane - p) * inv
}

/// The local coordinates in the current cell of the ray point at depth t, clamped to [0, 1].
#[inline(always)]
fn local(frame: &Frame<'_>, dda: &Dda, p: [f64; 3], dir: [f64; 3], t: f64) -> [f64; 3] {
    std::array::from_fn(|a| {
        let ax = &frame.axes[a];
        let i = dda.idx[a];
        ((p[a] + t * dir[a] - ax.c[i]) * ax.inv_w[i]).clamp(0.0, 1.0)
    })
}

/// Integrates the ray over [t0, t1] in `cell`; returns the segments integrated (the linear
/// pieces, or 1 for a cell that holds samples).
#[inline(always)]
fn integrate_cell(
    frame: &Frame<'_>,
    ray: &mut RayAccum,
    dda: &Dda,
    cell: usize,
    p: [f64; 3],
    dir: [f64; 3],
    [t0, t1]: [f64; 2],
) -> u64 {
    let len = t1 - t0;
    match frame.sampling {
        Sampling::Faces => {
            let [i, j, k] = dda.idx;
            let base = i + frame.sj * j + frame.sk * k;
            let v = CellValues::load(frame, cell, base);
            let u0 = local(frame, dda, p, dir, t0);
            let u1 = local(frame, dda, p, dir, t1);
            // The breakpoints: where the ray crosses a plane u_a = u_b of the Kuhn split
            // (only point fields change between the pieces). A pair that does not cross
            // gives 1, and the three are sorted by min and max.
            let mut s = [0.0, 1.0, 1.0, 1.0, 1.0];
            let mut pieces = 1;
            if !(frame.so_cell && (frame.same || frame.sc_cell)) {
                // (The quotient is taken whether or not it is used, so that the choice is a
                // select, not a branch: crossings are data-dependent and unpredictable.)
                let cross = |a: usize, b: usize| {
                    let g0 = u0[a] - u0[b];
                    let g1 = u1[a] - u1[b];
                    let r = g0 / (g0 - g1);
                    if g0 * g1 < 0.0 {
                        r
                    } else {
                        1.0
                    }
                };
                let (x, y, z) = (cross(0, 1), cross(1, 2), cross(0, 2));
                // Plain compares (all three are finite, in (0, 1]).
                let mn = |a: f64, b: f64| if a < b { a } else { b };
                let mx = |a: f64, b: f64| if a > b { a } else { b };
                s[1] = mn(mn(x, y), z);
                s[2] = mx(mn(x, y), mn(mx(x, y), z));
                s[3] = mx(mx(x, y), z);
                // The crossings (< 1) come first; the piece after the last ends at the exit.
                pieces = 1 + usize::from(x < 1.0) + usize::from(y < 1.0) + usize::from(z < 1.0);
                s[pieces] = 1.0;
            }
            // Only the pieces of positive length are evaluated (the interpolant at the
            // breakpoints and the exit).
            let n = pieces;
            let at = |x: f64| {
                let u = std::array::from_fn(|a| u0[a] + x * (u1[a] - u0[a]));
                v.at(frame, u, false)
            };
            let mut front = at(0.0);
            if frame.one_material {
                // E = (C/τ)(1 − T) depends only on ∫ρ: add the pieces' trapezoids (of the
                // clamped end densities, as each segment integral takes them) to the ray's.
                let mut depth = 0.0;
                for w in 1..=n {
                    let back = at(s[w]);
                    let l = (s[w] - s[w - 1]) * len;
                    depth += l * 0.5 * (nonneg(front.0) + nonneg(back.0));
                    front = back;
                }
                ray.depth += depth;
                if ray.depth > frame.stop_depth {
                    ray.acc.done = true;
                }
                return pieces as u64;
            }
            let acc = &mut ray.acc;
            let linear = if frame.one_piece {
                OnePiece::of(frame, base)
            } else {
                None
            };
            for w in 1..=n {
                let back = at(s[w]);
                let l = (s[w] - s[w - 1]) * len;
                if l > 0.0 {
                    let seg = match &linear {
                        Some(lp) => {
                            let ((kf, lf), (kb, lb)) = (lp.at(front), lp.at(back));
                            frame.integ.linear_piece(lf, lb, kf, kb, l)
                        }
                        None => frame.integ.segment([front.0, back.0], [front.1, back.1], l),
                    };
                    acc.add(seg, frame.min_t);
                    if acc.done {
                        break;
                    }
                }
                front = back;
            }
            pieces as u64
        }
        Sampling::Even { step } => {
            let acc = &mut ray.acc;
            // Samples at (k + ½)·step in [t0, t1); `next_sample` never goes back, so a
            // sample on a face is taken once.
            let first = ((t0 / step) - 0.5).ceil().max(0.0) as u64;
            let mut kk = first.max(acc.next_sample);
            if (kk as f64 + 0.5) * step >= t1 {
                return 0;
            }
            let [i, j, k] = dda.idx;
            let base = i + frame.sj * j + frame.sk * k;
            let v = CellValues::load(frame, cell, base);
            let trilin = frame.interp == Interp::Trilinear;
            let u0 = local(frame, dda, p, dir, t0);
            let u1 = local(frame, dda, p, dir, t1);
            loop {
                let tk = (kk as f64 + 0.5) * step;
                if tk >= t1 {
                    break;
                }
                let x = if len > 0.0 { (tk - t0) / len } else { 0.0 };
                let u = std::array::from_fn(|a| u0[a] + x * (u1[a] - u0[a]));
                let (so, sc) = v.at(frame, u, trilin);
                let (g, kappa) = frame.integ.point(so, sc);
                acc.add(optics::constant(g, kappa, step), frame.min_t);
                kk += 1;
                if acc.done {
                    break;
                }
            }
            acc.next_sample = kk;
            1
        }
    }
}

/// `x` when it is > 0, else 0 (NaN becomes 0): the segment integrals' density clamp.
#[inline(always)]
fn nonneg(x: f64) -> f64 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Möbius forms against the formulas they stand for: the barycentric blend of the
    /// Kuhn simplex that holds u (its order found by sorting) and the nested lerps of
    /// trilinear interpolation, at seeded points and corner values.
    #[test]
    fn the_mobius_forms_are_the_kuhn_blend_and_trilinear_interpolation() {
        let mut rng = tetvis_mesh::random::SplitMix64::new(13);
        let mut uniform = || rng.next_u64() as f64 / u64::MAX as f64;
        for _ in 0..2000 {
            let f: [f64; 8] = std::array::from_fn(|_| 4.0 * uniform() - 2.0);
            let u: [f64; 3] = std::array::from_fn(|_| uniform());
            let m = mobius(f);
            let mut axes = [0usize, 1, 2];
            axes.sort_by(|&x, &y| u[y].total_cmp(&u[x]));
            let [a, b, c] = axes;
            let (ea, eab) = (1 << a, (1 << a) | (1 << b));
            let blend =
                f[0] + u[a] * (f[ea] - f[0]) + u[b] * (f[eab] - f[ea]) + u[c] * (f[7] - f[eab]);
            assert!((kuhn(u, &m) - blend).abs() < 1e-13, "{u:?} {f:?}");
            let lerp = |x: f64, y: f64, t: f64| x + t * (y - x);
            let tri = lerp(
                lerp(lerp(f[0], f[1], u[0]), lerp(f[2], f[3], u[0]), u[1]),
                lerp(lerp(f[4], f[5], u[0]), lerp(f[6], f[7], u[0]), u[1]),
                u[2],
            );
            assert!((trilinear(u, &m) - tri).abs() < 1e-13);
        }
        // At the corners both give the corner values.
        for k in 0..8 {
            let f: [f64; 8] = std::array::from_fn(|i| i as f64 * 0.5 - 1.0);
            let u = [k & 1, (k >> 1) & 1, (k >> 2) & 1].map(|b| b as f64);
            assert_eq!(kuhn(u, &mobius(f)), f[k]);
            assert_eq!(trilinear(u, &mobius(f)), f[k]);
        }
    }
}
