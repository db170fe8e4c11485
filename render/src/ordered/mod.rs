//! Renderers that draw cells one after another in visibility order
//! ([`RenderMethod::ProjectedTetrahedra`](crate::RenderMethod::ProjectedTetrahedra) and
//! [`RenderMethod::ScanConvert`](crate::RenderMethod::ScanConvert)): the shared frame, and
//! the tile sink ([`CellPainter`], [`Tile`], [`Screen`], [`Px`], [`draw_in_order`]).
//!
//! 1. **Sort.** The cells are ordered back to front by `tetvis-sort` ([`CellSort`]: exact
//!    MPVO by default, which splits cells of visibility cycles; the approximate centroid
//!    sort; NNS). When the sort split cells, the split mesh is drawn, its point fields
//!    interpolated by the splitter, and the mapping is resolved on it.
//! 2. **Project.** Every vertex is projected once (`Screen`); cells share their vertices'
//!    screen positions, so coverage decided on them is watertight (`raster`).
//! 3. **Bin.** Cells are appended, in drawing order, to the list of every 32×32 tile their
//!    screen box meets (in parallel over chunks of the order, concatenated in order).
//! 4. **Draw.** Tiles are drawn in parallel: each walks its list in order and lets the
//!    [`CellPainter`] composite each cell's segments over its pixels ("over", premultiplied,
//!    back to front, in f64). A tile's result depends on its list alone, so the image is
//!    the same at any thread count.

pub(crate) mod raster;

use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use tetvis_mesh::TetMesh;
use tetvis_sort::{SortMethod, Sorter, View};

use crate::cache::{Drawn, FrameCache};
use crate::camera::Camera;
use crate::image::Image;
use crate::mapping::{Resolved, Scalar};
use crate::method::{Drawing, FrameInputs, MethodStats, Needs};
use crate::optics::{Integration, Segment, SegmentIntegrator};
use crate::surface::DepthBuffer;
use crate::RenderError;

pub(crate) use raster::Clip;

/// Tile side in pixels.
pub(crate) const TILE: u32 = 32;

/// Which visibility sort orders the cells.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum CellSort {
    /// Williams' MPVO with the exact boundary constraints of non-convex meshes and cycles
    /// resolved by splitting: an exact visibility order (the default).
    #[default]
    Mpvo,
    /// Cells by the depth of their centroid (VTK's default): fast, not a visibility order.
    Centroid,
    /// Newell–Newell–Sancha with splitting: exact, needs no adjacency, slow on large meshes.
    Nns,
}

impl CellSort {
    /// The CLI name (`mpvo`, `centroid`, `nns`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Mpvo => "mpvo",
            Self::Centroid => "centroid",
            Self::Nns => "nns",
        }
    }

    fn method(self) -> SortMethod {
        match self {
            Self::Mpvo => SortMethod::Mpvo,
            Self::Centroid => SortMethod::Centroid,
            Self::Nns => SortMethod::Nns,
        }
    }
}

impl std::str::FromStr for CellSort {
    type Err = RenderError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "mpvo" => Ok(Self::Mpvo),
            "centroid" => Ok(Self::Centroid),
            "nns" => Ok(Self::Nns),
            _ => Err(RenderError::BadOptions(format!(
                "unknown sort {s:?} (expected mpvo, centroid or nns)"
            ))),
        }
    }
}

impl std::fmt::Display for CellSort {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What the sort of a frame did.
#[derive(Clone, Debug, PartialEq)]
pub struct SortStats {
    /// The sort used.
    pub sort: CellSort,
    /// Seconds of the sort (its preparation included).
    pub seconds: f64,
    /// Whether the order is an exact visibility order.
    pub exact: bool,
    /// Why not, when it is not.
    pub caveats: Vec<String>,
    /// Input cells split to resolve visibility cycles, and the pieces that replaced them.
    pub split_cells: usize,
    /// Pieces in the split mesh that replaced the split cells.
    pub pieces: usize,
    /// Cells drawn (of the split mesh when cells were split).
    pub cells_drawn: usize,
    /// Pixel–cell pairs composited.
    pub fragments: u64,
    /// Seconds of projection, binning and drawing.
    pub draw_seconds: f64,
    /// Where the sort's time went: (phase, seconds), the preparation (`prepare`: face
    /// table, convexity) first.
    pub phases: Vec<(&'static str, f64)>,
}

/// The back-to-front accumulator of one pixel: radiance `e` reaching the eye from what was
/// drawn so far, and its transmittance `t`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Px {
    /// Radiance (linear RGB) of what was drawn so far, as it reaches the eye.
    pub e: [f64; 3],
    /// Transmittance of what was drawn so far.
    pub t: f64,
}

impl Px {
    /// Nothing drawn yet: no radiance, transmittance 1.
    pub const CLEAR: Px = Px {
        e: [0.0; 3],
        t: 1.0,
    };
}

/// The pixels of one tile (at most 32×32) while a [`CellPainter`] draws into it.
pub struct Tile<'a> {
    /// The tile's pixel rectangle.
    pub(crate) clip: Clip,
    /// The tile's pixels, row by row (painters' unit tests build tiles from them).
    pub(crate) px: &'a mut [Px],
    /// Pixel–cell pairs composited so far.
    pub(crate) fragments: u64,
}

impl Tile<'_> {
    /// The tile's pixel columns (image coordinates).
    #[must_use]
    pub fn columns(&self) -> std::ops::Range<u32> {
        self.clip.x0..self.clip.x1
    }

    /// The tile's pixel rows (image coordinates, row 0 on top).
    #[must_use]
    pub fn rows(&self) -> std::ops::Range<u32> {
        self.clip.y0..self.clip.y1
    }

    /// What pixel (`i`, `j`) holds so far.
    ///
    /// # Panics
    /// If the pixel is outside the tile.
    #[must_use]
    pub fn get(&self, i: u32, j: u32) -> Px {
        let w = self.clip.x1 - self.clip.x0;
        self.px[((j - self.clip.y0) * w + (i - self.clip.x0)) as usize]
    }

    /// Composites `seg` in front of what pixel (`i`, `j`) (image coordinates, inside
    /// [`Tile::columns`] × [`Tile::rows`]) holds: premultiplied "over", back to front.
    ///
    /// # Panics
    /// If the pixel is outside the tile.
    #[inline]
    pub fn over(&mut self, i: u32, j: u32, seg: Segment) {
        let w = self.clip.x1 - self.clip.x0;
        let k = ((j - self.clip.y0) * w + (i - self.clip.x0)) as usize;
        let p = &mut self.px[k];
        for c in 0..3 {
            p.e[c] = seg.emitted[c] + seg.transmittance * p.e[c];
        }
        p.t *= seg.transmittance;
        self.fragments += 1;
    }
}

/// Every point of the drawn mesh projected once: screen column and row (pixel (i, j) has
/// its centre at (i + ½, j + ½)) and depth along the camera's forward axis. Cells share
/// their vertices' projections, so coverage decided on them is watertight.
pub struct Screen {
    pub(crate) xy: Vec<[f64; 2]>,
    pub(crate) depth: Vec<f64>,
}

impl Screen {
    /// Screen column and row of every point.
    #[must_use]
    pub fn xy(&self) -> &[[f64; 2]] {
        &self.xy
    }

    /// Depth of every point along the camera's forward axis.
    #[must_use]
    pub fn depth(&self) -> &[f64] {
        &self.depth
    }

    /// Projects the points of `mesh` for `camera`.
    ///
    /// # Errors
    /// [`RenderError::EyeInsideMesh`] when a perspective camera has a point of a cell at or
    /// behind the eye's depth (projection would need clipping; the ray caster handles eyes
    /// inside meshes) or a point projects farther than the rasterizer's exact range.
    pub fn new(mesh: &TetMesh, camera: &Camera) -> Result<Self, RenderError> {
        let pts = mesh.points();
        let (xy, depth): (Vec<[f64; 2]>, Vec<f64>) = pts
            .par_iter()
            .map(|&p| {
                let (c, r, d) = camera.project(p);
                ([c, r], d)
            })
            .unzip();
        let near = if camera.is_perspective() {
            // A small positive depth: the projection of closer points is unreliable.
            let scale = mesh.bounds().map_or(1.0, |b| b.diagonal());
            1e-9 * scale
        } else {
            f64::NEG_INFINITY
        };
        let bad = (0..xy.len()).into_par_iter().find_first(|&v| {
            depth[v].partial_cmp(&near) != Some(std::cmp::Ordering::Greater)
                || xy[v].iter().any(|c| {
                    c.abs().partial_cmp(&raster::MAX_COORD) != Some(std::cmp::Ordering::Less)
                })
        });
        if let Some(v) = bad {
            return Err(RenderError::EyeInsideMesh {
                point: v,
                at: pts[v],
            });
        }
        Ok(Self { xy, depth })
    }

    /// The screen box of cell `c` as a tile range `(tx0, ty0, tx1, ty1)` (ends exclusive),
    /// or `None` when it misses the image.
    #[inline]
    fn tiles_of(&self, cell: [u32; 4], ntx: u32, nty: u32, w: u32, h: u32) -> Option<[u32; 4]> {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for v in cell {
            let p = self.xy[v as usize];
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        // Pixels whose centre may be inside: centres in [lo, hi], one pixel of margin.
        let first = |x: f64| (x - 1.5).floor().max(0.0);
        let last = |x: f64, n: u32| (x + 0.5).ceil().min(f64::from(n));
        let (x0, x1) = (first(lo[0]), last(hi[0], w));
        let (y0, y1) = (first(lo[1]), last(hi[1], h));
        if x0 >= x1 || y0 >= y1 {
            return None;
        }
        let t = f64::from(TILE);
        Some([
            (x0 / t) as u32,
            (y0 / t) as u32,
            ((x1 / t).ceil() as u32).min(ntx),
            ((y1 / t).ceil() as u32).min(nty),
        ])
    }
}

/// What the painters of this crate draw from: the drawn mesh (the split mesh when the sort
/// split cells) with its resolved scalars, the segment integrator, the camera and the
/// projected points.
pub(crate) struct CellScene<'a> {
    pub mesh: &'a TetMesh,
    /// The extinction scalar, per point or per cell of `mesh`.
    pub opacity: &'a Scalar<'a>,
    /// The colour scalar.
    pub color: &'a Scalar<'a>,
    pub integ: &'a SegmentIntegrator,
    pub camera: &'a Camera,
    pub screen: &'a Screen,
    /// The cells back to front.
    pub order: &'a [u32],
    /// The opaque surface's depth per pixel, when the scene has one: painters integrate
    /// each pixel only in front of it ([`CellScene::stop`]).
    pub depth: Option<&'a DepthBuffer>,
}

/// The sink of renderers that draw cells in visibility order: composites one cell over the
/// pixels of one tile.
///
/// **Do I need to implement this?** Yes if your method draws cells one after another in
/// a visibility order (projected tetrahedra, scan conversion, splats of cells): implement
/// `paint` for one cell and one tile, and [`draw_in_order`] does the binning into 32×32
/// tiles, the parallelism and the final write. No if your method casts rays (each pixel
/// walks its own cells) or is order-free (its contributions commute, such as additive
/// flow volumes): draw into the image directly.
///
/// **Contract.** [`draw_in_order`] calls `paint` for the cells of each tile in the order
/// given, back to front; `paint` composites the cell *in front of* what the tile holds,
/// with [`Tile::over`], and only at pixels of that tile. Tiles are drawn on different
/// threads at once (hence `Sync`), but each tile sees its cells in the same order on one
/// thread whatever the thread count, so the image is the same bits at any thread count as
/// long as `paint` depends only on its arguments and `self`.
///
/// A painter that lays a constant, half-transparent grey over the pixel centres inside each
/// cell's screen box:
///
/// ```
/// use tetvis_mesh::TetMesh;
/// use tetvis_render::optics::Segment;
/// use tetvis_render::{draw_in_order, Camera, CellPainter, Projection, Screen, Tile};
///
/// struct Boxes<'a> {
///     mesh: &'a TetMesh,
///     screen: &'a Screen,
/// }
///
/// impl CellPainter for Boxes<'_> {
///     fn paint(&self, cell: u32, tile: &mut Tile<'_>) {
///         let xy = |v: u32| self.screen.xy()[v as usize];
///         let vs = self.mesh.cells()[cell as usize];
///         let lo = |k: usize| vs.iter().map(|&v| xy(v)[k]).fold(f64::INFINITY, f64::min);
///         let hi = |k: usize| vs.iter().map(|&v| xy(v)[k]).fold(f64::NEG_INFINITY, f64::max);
///         for j in tile.rows() {
///             for i in tile.columns() {
///                 let (x, y) = (f64::from(i) + 0.5, f64::from(j) + 0.5);
///                 if lo(0) <= x && x <= hi(0) && lo(1) <= y && y <= hi(1) {
///                     tile.over(i, j, Segment { emitted: [0.25; 3], transmittance: 0.5 });
///                 }
///             }
///         }
///     }
/// }
///
/// let mesh = TetMesh::new(
///     vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
///     vec![[0, 1, 2, 3]],
/// )?;
/// let camera = Camera::new(
///     [0.3, 0.3, 5.0], [0.3, 0.3, 0.0], [0.0, 1.0, 0.0],
///     Projection::Orthographic { height: 2.0 }, 16, 16,
/// )?;
/// let screen = Screen::new(&mesh, &camera)?;
/// let mut pixels = vec![[0.0f32; 4]; 16 * 16];
/// let painter = Boxes { mesh: &mesh, screen: &screen };
/// let fragments = draw_in_order(&mesh, &screen, &[0], &camera, &painter, &mut pixels);
/// assert!(fragments > 0);
/// assert!(pixels.iter().any(|p| p[3] == 0.5));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub trait CellPainter: Sync {
    /// Composites cell `cell` (of the drawn mesh) over the pixels of `tile` whose centres
    /// it covers, back to front ([`Tile::over`]); pixels outside the tile are not touched.
    fn paint(&self, cell: u32, tile: &mut Tile<'_>);
}

/// The camera's view for the sort.
pub(crate) fn view_of(camera: &Camera) -> View {
    if camera.is_perspective() {
        View::Perspective { eye: camera.eye() }
    } else {
        let (_, _, f) = camera.basis();
        View::Orthographic { direction: f }
    }
}

/// The order of a frame: cell ids back to front, and the split mesh when cells were split.
pub(crate) struct FrameOrder {
    pub cells: Vec<u32>,
    pub split: Option<TetMesh>,
    pub stats: SortStats,
}

/// Sorts the cells of the drawn mesh for `camera`, reusing the sorter in `cache` when it
/// was made for this mesh and sort.
///
/// # Errors
/// [`RenderError::BadSort`] when the sort cannot order this mesh.
pub(crate) fn sort<'m>(
    drawn: &Drawn<'m>,
    camera: &Camera,
    which: CellSort,
    cache: &mut FrameCache<'m>,
) -> Result<FrameOrder, RenderError> {
    let t = Instant::now();
    let Some(mesh) = drawn.mesh() else {
        return Err(RenderError::Internal(
            "a cell-projection sort was handed a grid, not tetrahedra".into(),
        ));
    };
    let unsupported = |e: tetvis_sort::SortError| RenderError::BadSort {
        sort: which,
        reason: e.to_string(),
    };
    let fresh =
        !matches!(&cache.sorter, Some((w, s)) if *w == which && std::ptr::eq(s.mesh(), mesh));
    if fresh {
        let sorter = match drawn {
            Drawn::Given(m) => Sorter::new(m, which.method()),
            Drawn::Prepared(m) => Sorter::new_shared(Arc::clone(m), which.method()),
            Drawn::Grid(_) => {
                return Err(RenderError::Internal(
                    "a cell-projection sort was handed a grid".into(),
                ))
            }
        };
        cache.sorter = Some((which, sorter.map_err(unsupported)?));
    }
    let Some((_, sorter)) = cache.sorter.as_mut() else {
        return Err(RenderError::Internal(
            "the frame cache has no sorter after making one".into(),
        ));
    };
    // The order from scratch: no repair from the previous frame's.
    sorter.forget_view();
    let prepare = t.elapsed().as_secs_f64();
    let (order, report) = sorter.sort(&view_of(camera)).map_err(unsupported)?;
    let seconds = t.elapsed().as_secs_f64();
    let split = order.split.map(|s| s.mesh);
    let cells_drawn = split.as_ref().map_or(mesh.num_cells(), TetMesh::num_cells);
    Ok(FrameOrder {
        cells: order.cells,
        split,
        stats: SortStats {
            sort: which,
            seconds,
            exact: report.exact,
            caveats: report.caveats,
            split_cells: report.split_cells,
            pieces: report.pieces,
            cells_drawn,
            fragments: 0,
            draw_seconds: 0.0,
            phases: std::iter::once(("prepare", prepare))
                .chain(report.phases.iter().copied())
                .collect(),
        },
    })
}

/// What a cell-projection technique sorting with `sort` needs: the order, and the
/// adjacency for MPVO (the other sorts need none).
pub(crate) fn needs(sort: CellSort) -> Needs {
    Needs {
        adjacency: sort == CellSort::Mpvo,
        drawing: Drawing::InOrder(sort),
        grids: false,
    }
}

impl CellScene<'_> {
    /// The view depth (along the camera's forward axis, as [`Screen::depth`]) of the opaque
    /// surface at pixel (i, j), where the pixel's segments end; ∞ without one.
    #[inline]
    pub(crate) fn stop(&self, i: u32, j: u32) -> f64 {
        self.depth.map_or(f64::INFINITY, |d| d.depth(i, j))
    }

    /// Draws the ordered cells with `painter` into `pixels` ([`draw_in_order`]).
    pub(crate) fn draw<P: CellPainter>(&self, painter: &P, pixels: &mut [[f32; 4]]) -> u64 {
        draw_in_order(
            self.mesh,
            self.screen,
            self.order,
            self.camera,
            painter,
            pixels,
        )
    }
}

/// The frame of a cell-projection technique: resolves the mapping on the drawn mesh (the
/// split mesh when the sort split cells), makes the segment integrator and the screen
/// projection, and lets `paint` draw the ordered cells into the image (once per frame;
/// `paint` calls [`draw_in_order`] with its painter, monomorphised).
///
/// # Errors
/// What the mapping, the integrator, the projection and `paint` report;
/// [`RenderError::Internal`] when the frame prepared no order.
pub(crate) fn draw_cells(
    inputs: &FrameInputs<'_>,
    integration: Integration,
    image: &mut Image,
    paint: impl FnOnce(&CellScene<'_>, &mut [[f32; 4]]) -> Result<u64, RenderError>,
) -> Result<MethodStats, RenderError> {
    let Some(order) = inputs.order else {
        return Err(RenderError::Internal(
            "a cell-projection method was given no order".into(),
        ));
    };
    let t = Instant::now();
    // The mapping on the input mesh first (its errors name the fields the user gave);
    // a split mesh has fields of its own.
    let own = inputs.mesh()?;
    let resolved = inputs.mapping.resolve(own)?;
    let mesh = order.split.as_ref().unwrap_or(own);
    let resolved_split: Option<Resolved<'_>> = match &order.split {
        Some(m) => Some(inputs.mapping.resolve(m)?),
        None => None,
    };
    let resolved = resolved_split.as_ref().unwrap_or(&resolved);
    let integ = resolved.integrator(integration, mesh.bounds().map_or(1.0, |b| b.diagonal()))?;
    let screen = Screen::new(mesh, inputs.camera)?;
    let cells = CellScene {
        mesh,
        opacity: &resolved.opacity,
        color: &resolved.color,
        integ: &integ,
        camera: inputs.camera,
        screen: &screen,
        order: &order.cells,
        depth: inputs.depth,
    };
    let fragments = paint(&cells, image.pixels_mut())?;
    Ok(MethodStats {
        fragments,
        draw_seconds: t.elapsed().as_secs_f64(),
        bytes: integ.heap_bytes() + screen.xy.len() * 24 + order.cells.len() * 8,
        ..MethodStats::default()
    })
}

/// Draws the cells of `order` (back to front) of `mesh`, projected as `screen`, into
/// `pixels` (the image's premultiplied RGBA, row 0 on top, `camera`'s size), painting with
/// `painter`: the cells are binned, in order, to the 32×32 tiles their screen box meets;
/// the tiles are drawn in parallel, each from clear pixels, each walking its list in
/// order. Returns the fragments composited (the calls of [`Tile::over`]).
///
/// # Panics
/// If `pixels` is smaller than the camera's image, or a cell refers to a point `screen`
/// does not have.
pub fn draw_in_order<P: CellPainter>(
    mesh: &TetMesh,
    screen: &Screen,
    order: &[u32],
    camera: &Camera,
    painter: &P,
    pixels: &mut [[f32; 4]],
) -> u64 {
    let (w, h) = (camera.width(), camera.height());
    let ntx = w.div_ceil(TILE);
    let nty = h.div_ceil(TILE);
    let ntiles = (ntx * nty) as usize;
    let cells = mesh.cells();
    // Bin in order: chunks of the order in parallel, each into its own lists, then each
    // tile's lists concatenated in chunk order.
    let chunk = order
        .len()
        .div_ceil(rayon::current_num_threads().max(1) * 4)
        .max(4096);
    let parts: Vec<Vec<Vec<u32>>> = order
        .par_chunks(chunk)
        .map(|part| {
            let mut lists: Vec<Vec<u32>> = vec![Vec::new(); ntiles];
            for &c in part {
                if let Some([tx0, ty0, tx1, ty1]) =
                    screen.tiles_of(cells[c as usize], ntx, nty, w, h)
                {
                    for ty in ty0..ty1 {
                        for tx in tx0..tx1 {
                            lists[(ty * ntx + tx) as usize].push(c);
                        }
                    }
                }
            }
            lists
        })
        .collect();
    let tiles: Vec<(usize, Vec<Px>, u64)> = (0..ntiles)
        .into_par_iter()
        .map(|t| {
            let (tx, ty) = (t as u32 % ntx, t as u32 / ntx);
            let clip = Clip {
                x0: tx * TILE,
                y0: ty * TILE,
                x1: ((tx + 1) * TILE).min(w),
                y1: ((ty + 1) * TILE).min(h),
            };
            let n = ((clip.x1 - clip.x0) * (clip.y1 - clip.y0)) as usize;
            let mut px = vec![Px::CLEAR; n];
            let mut tile = Tile {
                clip,
                px: &mut px,
                fragments: 0,
            };
            for part in &parts {
                for &c in &part[t] {
                    painter.paint(c, &mut tile);
                }
            }
            let fragments = tile.fragments;
            (t, px, fragments)
        })
        .collect();
    let mut fragments = 0;
    for (t, px, f) in tiles {
        fragments += f;
        let (tx, ty) = (t as u32 % ntx, t as u32 / ntx);
        let (x0, y0) = (tx * TILE, ty * TILE);
        let tw = ((tx + 1) * TILE).min(w) - x0;
        for (k, p) in px.iter().enumerate() {
            let (i, j) = (x0 + k as u32 % tw, y0 + k as u32 / tw);
            pixels[(j * w + i) as usize] = [
                p.e[0] as f32,
                p.e[1] as f32,
                p.e[2] as f32,
                (1.0 - p.t) as f32,
            ];
        }
    }
    fragments
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Projection;

    /// Composites, over every pixel of the tile whose centre lies in the cell's screen box,
    /// a segment that records the cell: the result depends on the order of the cells.
    struct BoxPainter<'a> {
        screen: &'a Screen,
        cells: &'a [[u32; 4]],
    }

    fn in_box(screen: &Screen, cell: [u32; 4], p: [f64; 2]) -> bool {
        (0..2).all(|k| {
            let lo = cell
                .iter()
                .map(|&v| screen.xy[v as usize][k])
                .fold(f64::INFINITY, f64::min);
            let hi = cell
                .iter()
                .map(|&v| screen.xy[v as usize][k])
                .fold(f64::NEG_INFINITY, f64::max);
            lo <= p[k] && p[k] <= hi
        })
    }

    fn seg(c: u32) -> Segment {
        Segment {
            emitted: [f64::from(c % 7) * 0.1, f64::from(c % 3) * 0.2, 0.05],
            transmittance: 0.5 + f64::from(c % 5) * 0.1,
        }
    }

    impl CellPainter for BoxPainter<'_> {
        fn paint(&self, cell: u32, tile: &mut Tile<'_>) {
            let clip = tile.clip;
            for j in clip.y0..clip.y1 {
                for i in clip.x0..clip.x1 {
                    let p = [f64::from(i) + 0.5, f64::from(j) + 0.5];
                    if in_box(self.screen, self.cells[cell as usize], p) {
                        tile.over(i, j, seg(cell));
                    }
                }
            }
        }
    }

    /// Every pixel gets the cells whose box covers it composited in the order given, at any
    /// thread count, whatever the tiles: the same bits as a sequential composite.
    #[test]
    fn tiles_composite_their_cells_in_order_at_any_thread_count() {
        let mut s = 99u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut pts = Vec::new();
        let mut cells = Vec::new();
        for c in 0..300u32 {
            let o = [rnd() * 4.0, rnd() * 3.0, rnd()];
            let r = 0.05 + rnd() * 0.6;
            pts.push(o);
            pts.push([o[0] + r, o[1], o[2]]);
            pts.push([o[0], o[1] + r, o[2]]);
            pts.push([o[0], o[1], o[2] + r]);
            cells.push([4 * c, 4 * c + 1, 4 * c + 2, 4 * c + 3]);
        }
        let mesh = TetMesh::new(pts, cells).expect("mesh");
        let camera = Camera::new(
            [2.0, 1.5, 10.0],
            [2.0, 1.5, 0.0],
            [0.0, 1.0, 0.0],
            Projection::Orthographic { height: 3.5 },
            53,
            37,
        )
        .expect("camera");
        let screen = Screen::new(&mesh, &camera).expect("screen");
        // A scrambled order.
        let order: Vec<u32> = (0..300u32).map(|k| (k * 113) % 300).collect();
        let painter = BoxPainter {
            screen: &screen,
            cells: mesh.cells(),
        };
        let (w, h) = (camera.width(), camera.height());
        let mut want = vec![[0.0f32; 4]; (w * h) as usize];
        for j in 0..h {
            for i in 0..w {
                let p = [f64::from(i) + 0.5, f64::from(j) + 0.5];
                let mut px = Px::CLEAR;
                for &c in &order {
                    if in_box(&screen, mesh.cells()[c as usize], p) {
                        let sg = seg(c);
                        for k in 0..3 {
                            px.e[k] = sg.emitted[k] + sg.transmittance * px.e[k];
                        }
                        px.t *= sg.transmittance;
                    }
                }
                want[(j * w + i) as usize] = [
                    px.e[0] as f32,
                    px.e[1] as f32,
                    px.e[2] as f32,
                    (1.0 - px.t) as f32,
                ];
            }
        }
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let mut got = vec![[0.0f32; 4]; (w * h) as usize];
            let frags =
                pool.install(|| draw_in_order(&mesh, &screen, &order, &camera, &painter, &mut got));
            assert!(frags > 0);
            assert!(got == want, "{threads} threads");
        }
    }

    #[test]
    fn perspective_needs_the_mesh_in_front_of_the_eye() {
        let mesh = TetMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
            ],
            vec![[0, 1, 2, 3]],
        )
        .expect("mesh");
        let cam = |eye: [f64; 3]| {
            Camera::new(
                eye,
                [0.2, 0.2, 0.0],
                [0.0, 1.0, 0.0],
                Projection::Perspective { fov_deg: 40.0 },
                8,
                8,
            )
            .expect("camera")
        };
        assert!(Screen::new(&mesh, &cam([0.2, 0.2, 3.0])).is_ok());
        let err = Screen::new(&mesh, &cam([0.2, 0.2, 0.5]))
            .err()
            .expect("refused");
        assert!(err.to_string().contains("behind the eye"), "{err}");
        assert_eq!(
            "centroid".parse::<CellSort>().ok(),
            Some(CellSort::Centroid)
        );
        assert!("bubble".parse::<CellSort>().is_err());
    }
}
