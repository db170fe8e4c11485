//! The one entry point of every renderer: [`render`] a [`Scene`] through a [`Camera`] with
//! [`RenderOptions`], giving an [`Image`] and [`RenderStats`].

use std::time::Instant;

use tetvis_mesh::TetMesh;

use crate::camera::Camera;
use crate::image::Image;
use crate::mapping::{Mapping, Resolved};
use crate::optics::{Integration, SegmentIntegrator};
use crate::ordered::{self, CellScene, CellSort, FrameCache, Screen, SortStats};
use crate::project::{PtExp, PtPainter};
use crate::raycast::{self, RayStats, Sampling};
use crate::scan::contour::{ContourSet, ResolvedContours};
use crate::scan::ScanPainter;
use crate::RenderError;

/// What to draw: a mesh with its fields, how they map to optics, and what lies behind.
pub struct Scene<'m> {
    /// The mesh, with the fields the mapping names.
    pub mesh: &'m TetMesh,
    /// Fields to optics.
    pub mapping: Mapping,
    /// Radiance behind the volume (linear RGB), used when images are written.
    pub background: [f32; 3],
    /// Contour surfaces drawn inside the volume ([`Method::ScanConvert`] only).
    pub contours: Vec<ContourSet>,
}

/// The rendering technique and its settings.
#[derive(Copy, Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Method {
    /// Per-pixel rays walking cell to cell through the adjacency (exact with
    /// [`Sampling::Faces`] and [`Integration::Exact`]).
    RayCast {
        /// Where samples are taken.
        sampling: Sampling,
        /// Which segment integral is used.
        integration: Integration,
    },
    /// Projected tetrahedra (Shirley–Tuchman): each cell, in visibility order, becomes 1
    /// to 4 screen triangles around its thick point, rasterized with the top-left rule.
    ProjectedTetrahedra {
        /// How optical depth becomes transparency per pixel.
        exp: PtExp,
        /// The segment integral for colour from a second field (partial pre-integration,
        /// [`Integration::PsiTable`], by default).
        integration: Integration,
        /// The visibility sort.
        sort: CellSort,
    },
    /// Coherent scan conversion (Max–Hanrahan–Crawfis): each cell's front and back faces,
    /// in visibility order, give every pixel's segment, integrated exactly; contour
    /// surfaces are inserted into the segments.
    ScanConvert {
        /// The segment integral.
        integration: Integration,
        /// The visibility sort.
        sort: CellSort,
    },
}

impl Method {
    /// The exact ray caster: face sampling, exact integrals.
    pub const RAYCAST_EXACT: Method = Method::RayCast {
        sampling: Sampling::Faces,
        integration: Integration::Exact,
    };

    /// A short name for reports (`raycast`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Method::RayCast { .. } => "raycast",
            Method::ProjectedTetrahedra { .. } => "pt",
            Method::ScanConvert { .. } => "scan",
        }
    }
}

/// Options of one frame.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// The technique.
    pub method: Method,
    /// Rays stop once their transmittance falls below this (0 turns early termination
    /// off). The radiance this drops is at most the threshold times the largest luminance
    /// behind (REFERENCES §2.4).
    pub min_transmittance: f64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            method: Method::RAYCAST_EXACT,
            min_transmittance: 1e-4,
        }
    }
}

/// What a frame cost and did.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderStats {
    /// The method's name.
    pub method: &'static str,
    /// Its settings, in words (`sampling=faces integration=exact`).
    pub settings: String,
    /// Cells in the mesh.
    pub cells: usize,
    /// Pixels in the image.
    pub pixels: u64,
    /// Seconds for the whole frame, after the mesh was loaded (adjacency included if it
    /// had to be built).
    pub seconds: f64,
    /// Seconds spent building the face adjacency (0 when the mesh had it already).
    pub adjacency_seconds: f64,
    /// Bytes of the mesh in memory (points, cells, fields, adjacency).
    pub mesh_bytes: usize,
    /// Bytes the frame allocated beyond the mesh (tables, image), an estimate.
    pub frame_bytes: usize,
    /// The early-termination threshold used.
    pub min_transmittance: f64,
    /// Ray-caster counters.
    pub rays: RayStats,
    /// The visibility sort and drawing of cell-projection methods (`None` for the ray
    /// caster).
    pub sort: Option<SortStats>,
}

/// Renders `scene` as seen by `camera`.
///
/// # Errors
/// [`RenderError::BadMapping`] for fields that are missing or unusable,
/// [`RenderError::BadOptions`] for out-of-range options, and what the method reports.
pub fn render(
    scene: &Scene<'_>,
    camera: &Camera,
    options: &RenderOptions,
) -> Result<(Image, RenderStats), RenderError> {
    render_with(scene, camera, options, &mut FrameCache::new())
}

/// [`render`], keeping per-mesh state in `cache` for the next frame of the same mesh (the
/// cell-projection methods' sorter preparation; see [`FrameCache`]). The image is the same
/// as [`render`]'s.
///
/// # Errors
/// As [`render`].
pub fn render_with<'m>(
    scene: &Scene<'m>,
    camera: &Camera,
    options: &RenderOptions,
    cache: &mut FrameCache<'m>,
) -> Result<(Image, RenderStats), RenderError> {
    let start = Instant::now();
    let mesh = scene.mesh;
    let resolved = scene.mapping.resolve(mesh)?;
    let mut image = Image::new(camera.width(), camera.height())?;
    // The ray caster walks the adjacency and MPVO sorts on it; the other sorts need none.
    let needs_adjacency = match options.method {
        Method::RayCast { .. } => true,
        Method::ProjectedTetrahedra { sort, .. } | Method::ScanConvert { sort, .. } => {
            sort == CellSort::Mpvo
        }
    };
    let t_adj = Instant::now();
    if needs_adjacency {
        let _ = mesh.adjacency();
    }
    let adjacency_seconds = t_adj.elapsed().as_secs_f64();
    let diagonal = mesh.bounds().map_or(1.0, |b| b.diagonal());
    let (rays, settings, integ_bytes, sort) = match options.method {
        Method::RayCast {
            sampling,
            integration,
        } => {
            let integ = integrator(&resolved, integration, diagonal)?;
            let rays = raycast::raycast(
                mesh,
                &resolved.opacity,
                &resolved.color,
                &integ,
                camera,
                sampling,
                options.min_transmittance,
                image.pixels_mut(),
            )?;
            let sampling = match sampling {
                Sampling::Faces => "faces".to_string(),
                Sampling::Even { step } => format!("even:{step}"),
            };
            (
                rays,
                format!("sampling={sampling} integration={integration}"),
                integ.heap_bytes(),
                None,
            )
        }
        Method::ProjectedTetrahedra {
            exp,
            integration,
            sort,
        } => {
            let (stats, bytes) = draw_cells(
                scene,
                &resolved,
                camera,
                sort,
                integration,
                &mut image,
                cache,
                Painter::Pt(exp),
            )?;
            (
                RayStats::default(),
                format!("exp={exp} integration={integration} sort={sort}"),
                bytes,
                Some(stats),
            )
        }
        Method::ScanConvert { integration, sort } => {
            let (stats, bytes) = draw_cells(
                scene,
                &resolved,
                camera,
                sort,
                integration,
                &mut image,
                cache,
                Painter::Scan,
            )?;
            (
                RayStats::default(),
                format!(
                    "integration={integration} sort={sort} contours={}",
                    scene.contours.iter().map(|c| c.values.len()).sum::<usize>()
                ),
                bytes,
                Some(stats),
            )
        }
    };
    let pixels = u64::from(camera.width()) * u64::from(camera.height());
    let stats = RenderStats {
        method: options.method.name(),
        settings,
        cells: mesh.num_cells(),
        pixels,
        seconds: start.elapsed().as_secs_f64(),
        adjacency_seconds,
        mesh_bytes: mesh.heap_bytes(),
        frame_bytes: pixels as usize * 16 + integ_bytes + mesh.num_cells() / 8,
        min_transmittance: options.min_transmittance,
        rays,
        sort,
    };
    Ok((image, stats))
}

/// The segment integrator of a resolved mapping, on a mesh whose bounds have `diagonal`.
fn integrator(
    resolved: &Resolved<'_>,
    integration: Integration,
    diagonal: f64,
) -> Result<SegmentIntegrator, RenderError> {
    SegmentIntegrator::new(
        &resolved.material,
        integration,
        resolved.same_scalar,
        resolved.opacity.range(),
        diagonal,
    )
}

/// Which painter a cell-projection frame draws with.
#[derive(Copy, Clone)]
enum Painter {
    Pt(PtExp),
    Scan,
}

/// Sorts, projects and draws the cells of `scene` with the painter `make` builds.
#[allow(clippy::too_many_arguments)]
fn draw_cells<'m>(
    scene: &Scene<'m>,
    resolved: &Resolved<'_>,
    camera: &Camera,
    sort: CellSort,
    integration: Integration,
    image: &mut Image,
    cache: &mut FrameCache<'m>,
    painter: Painter,
) -> Result<(SortStats, usize), RenderError> {
    let order = ordered::sort(scene.mesh, camera, sort, cache)?;
    let t = Instant::now();
    let mesh = order.split.as_ref().unwrap_or(scene.mesh);
    // The mapping was resolved on the input mesh; a split mesh has fields of its own.
    let resolved_split = match &order.split {
        Some(m) => Some(scene.mapping.resolve(m)?),
        None => None,
    };
    let resolved = resolved_split.as_ref().unwrap_or(resolved);
    let diagonal = mesh.bounds().map_or(1.0, |b| b.diagonal());
    let integ = integrator(resolved, integration, diagonal)?;
    let screen = Screen::new(mesh, camera)?;
    let cells = CellScene {
        mesh,
        opacity: &resolved.opacity,
        color: &resolved.color,
        integ: &integ,
        camera,
        screen: &screen,
    };
    let fragments = match painter {
        Painter::Pt(exp) => {
            let p = PtPainter::new(&cells, exp)?;
            ordered::draw(mesh, &screen, &order.cells, camera, &p, image.pixels_mut())
        }
        Painter::Scan => {
            let contours = scene
                .contours
                .iter()
                .map(|set| ResolvedContours::new(set, mesh))
                .collect::<Result<Vec<_>, _>>()?;
            let p = ScanPainter::new(&cells, &contours)?;
            ordered::draw(mesh, &screen, &order.cells, camera, &p, image.pixels_mut())
        }
    };
    let mut stats = order.stats;
    stats.fragments = fragments;
    stats.draw_seconds = t.elapsed().as_secs_f64();
    let bytes = integ.heap_bytes() + screen.xy.len() * 24 + order.cells.len() * 8;
    Ok((stats, bytes))
}
