//! The one entry point of every renderer: [`render`] a [`Scene`] through a [`Camera`] with
//! [`RenderOptions`], giving an [`Image`] and [`RenderStats`].

use std::time::Instant;

use tetvis_mesh::{Grid, GridGeometry, TetMesh};

use crate::cache::{Drawn, FrameCache};
use crate::camera::Camera;
use crate::image::Image;
use crate::mapping::Mapping;
use crate::method::{technique, FrameInputs, RenderMethod};
use crate::ordered::{self, SortStats};
use crate::raycast::RayStats;
use crate::surface::{DepthBuffer, OpaqueSurface};
use crate::RenderError;

#[cfg(doc)]
use crate::scan::ScanSettings;

/// What to draw: a dataset with its fields, how the fields map to optics, and opaque
/// geometry mixed with the volume.
///
/// What lies behind the volume is the image writer's business
/// ([`Image::write`](crate::image::Image::write) takes the background), and contour
/// surfaces are settings of the method that draws them ([`ScanSettings`]).
#[derive(Clone, Debug)]
pub struct Scene<'m> {
    /// The dataset, with the fields the mapping names.
    pub data: SceneData<'m>,
    /// Fields to optics.
    pub mapping: Mapping,
    /// Whether the frame cache renumbers the mesh along a space-filling curve first
    /// ([`Numbering::Spatial`], the default).
    pub numbering: Numbering,
    /// Opaque triangles drawn with the volume ([`Scene::with_surface`]): every method stops
    /// each pixel's ray at them and the volume is laid over their shaded colour.
    pub surface: Option<&'m OpaqueSurface>,
}

impl<'m> Scene<'m> {
    /// A tetrahedral mesh, renumbered spatially by the frame cache.
    #[must_use]
    pub fn new(mesh: &'m TetMesh, mapping: Mapping) -> Self {
        Self {
            data: SceneData::Tets(mesh),
            mapping,
            numbering: Numbering::Spatial,
            surface: None,
        }
    }

    /// A structured grid. The ray caster draws a solid uniform or rectilinear grid as it is
    /// (its cells walked, each hexahedron integrated exactly with the interpolant of its
    /// tetrahedra); for the other methods and grids, the frame cache makes its tetrahedra
    /// ([`Grid::to_tet_mesh`]) once.
    #[must_use]
    pub fn grid(grid: &'m Grid, mapping: Mapping) -> Self {
        Self {
            data: SceneData::Grid(grid),
            mapping,
            numbering: Numbering::Spatial,
            surface: None,
        }
    }

    /// The same scene with `numbering`.
    #[must_use]
    pub fn with_numbering(mut self, numbering: Numbering) -> Self {
        self.numbering = numbering;
        self
    }

    /// The same scene with opaque `surface` mixed in: each pixel's volume is integrated up
    /// to the nearest triangle only and composited over its shaded colour (the rule of
    /// [`OpaqueSurface`]); pixels where no triangle is hit are unchanged.
    #[must_use]
    pub fn with_surface(mut self, surface: &'m OpaqueSurface) -> Self {
        self.surface = Some(surface);
        self
    }
}

/// The data a scene draws. More kinds (points, surfaces) will join.
#[derive(Copy, Clone, Debug)]
#[non_exhaustive]
pub enum SceneData<'m> {
    /// Linear tetrahedra.
    Tets(&'m TetMesh),
    /// A structured grid (uniform, rectilinear or curvilinear).
    Grid(&'m Grid),
}

/// How the frame cache numbers the mesh it draws.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Numbering {
    /// Renumber points and cells along a space-filling curve
    /// ([`TetMesh::into_spatial_order`]) once per cache: cell walks and sorts find their
    /// neighbours in memory, about 1.3× faster on large meshes. A borrowed mesh is copied
    /// (the copy lives in the cache); the mesh made from a grid is renumbered in place.
    #[default]
    Spatial,
    /// Draw the mesh as numbered: for a mesh already in spatial order (a caller that owns
    /// its mesh hands it over as `mesh.into_spatial_order().0`, in place, as `tetvis
    /// render` and `tetvis bench` do), or when cell ids must stay those of the input.
    AsGiven,
}

/// Options of one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// The technique.
    pub method: RenderMethod,
    /// Rays stop once their transmittance falls below this (0 turns early termination
    /// off). The radiance this drops is at most the threshold times the largest luminance
    /// behind: what lies behind reaches the eye attenuated by the transmittance at the stop.
    pub min_transmittance: f64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            method: RenderMethod::RAYCAST_EXACT,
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
    /// Cells drawn: tetrahedra, or the hexahedra of a grid drawn as it is.
    pub cells: usize,
    /// Pixels in the image.
    pub pixels: u64,
    /// Seconds for the whole frame, after the mesh was loaded (adjacency included if it
    /// had to be built).
    pub seconds: f64,
    /// Seconds spent building the face adjacency (0 when the mesh had it already).
    pub adjacency_seconds: f64,
    /// Seconds spent on the opaque surface's depth buffer (0 without a surface).
    pub surface_seconds: f64,
    /// Pixels where the opaque surface is hit (0 without a surface).
    pub surface_pixels: u64,
    /// Bytes of the drawn data in memory: a mesh's points, cells, fields and adjacency, or a
    /// grid's coordinates and fields.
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
    /// Counters of the method's own, by name (none for the methods of this release).
    pub counters: Vec<(&'static str, f64)>,
}

/// Renders `scene` as seen by `camera`.
///
/// A fresh [`FrameCache`] is used: a mesh in [`Numbering::Spatial`] is copied into spatial
/// order first (use [`render_with`] and one cache for frame sequences).
///
/// # Errors
/// [`RenderError::BadMapping`] and [`RenderError::MissingField`] for fields that are
/// missing or unusable, [`RenderError::BadOptions`] for out-of-range options, and what the
/// method reports.
pub fn render(
    scene: &Scene<'_>,
    camera: &Camera,
    options: &RenderOptions,
) -> Result<(Image, RenderStats), RenderError> {
    render_with(scene, camera, options, &mut FrameCache::new())
}

/// [`render`], keeping per-mesh state in `cache` for the next frame of the same scene data
/// (the spatially ordered copy of the mesh, the tetrahedra of a grid, the cell-projection
/// methods' sorter preparation; see [`FrameCache`]). The image is the same as
/// [`render`]'s.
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
    let method = technique(&options.method);
    let needs = method.needs();
    let drawn = cache.prepare(scene.data, scene.numbering, needs.grids)?;
    let mut image = Image::new(camera.width(), camera.height())?;
    let t_adj = Instant::now();
    if let (true, Some(mesh)) = (needs.adjacency, drawn.mesh()) {
        let _ = mesh.adjacency();
    }
    let adjacency_seconds = t_adj.elapsed().as_secs_f64();
    let order = match needs.order() {
        Some(sort) => Some(ordered::sort(&drawn, camera, sort, cache)?),
        None => None,
    };
    let t_surface = Instant::now();
    let depth = match scene.surface {
        Some(surface) => Some(DepthBuffer::new(surface, camera)?),
        None => None,
    };
    let surface_seconds = t_surface.elapsed().as_secs_f64();
    let inputs = FrameInputs {
        data: drawn.data(),
        mapping: &scene.mapping,
        camera,
        min_transmittance: options.min_transmittance,
        order: order.as_ref(),
        depth: depth.as_ref(),
    };
    let drew = match method.draw(&inputs, &mut image) {
        Ok(drew) => drew,
        Err(e) => {
            // The draw resolved its inputs on the renumbered copy: an error in them is
            // reported again from the caller's own mesh, so it names the caller's ids.
            if let (SceneData::Tets(own), Drawn::Prepared(_)) = (scene.data, &drawn) {
                method.check(&scene.mapping, own)?;
            }
            return Err(e);
        }
    };
    // The volume over the surface, where it is hit (the methods stopped there).
    let t_composite = Instant::now();
    if let Some(d) = &depth {
        d.composite_under(&mut image)?;
    }
    let surface_seconds = surface_seconds + t_composite.elapsed().as_secs_f64();
    let sort = order.map(|o| {
        let mut stats = o.stats;
        stats.fragments = drew.fragments;
        stats.draw_seconds = drew.draw_seconds;
        stats
    });
    let pixels = u64::from(camera.width()) * u64::from(camera.height());
    // A grid drawn as it is: its hexahedra, and its coordinates and fields.
    let (cells, mesh_bytes) = match (&drawn, drawn.mesh()) {
        (_, Some(mesh)) => (mesh.num_cells(), mesh.heap_bytes()),
        (Drawn::Grid(g), None) => (g.num_cells(), grid_bytes(g)),
        _ => (0, 0),
    };
    let stats = RenderStats {
        method: method.name(),
        settings: method.settings(),
        cells,
        pixels,
        seconds: start.elapsed().as_secs_f64(),
        adjacency_seconds,
        surface_seconds,
        surface_pixels: depth.as_ref().map_or(0, DepthBuffer::hits),
        mesh_bytes,
        frame_bytes: pixels as usize * 16
            + drew.bytes
            + cells / 8
            + depth.as_ref().map_or(0, DepthBuffer::heap_bytes),
        min_transmittance: options.min_transmittance,
        rays: drew.rays,
        sort,
        counters: drew.counters,
    };
    Ok((image, stats))
}

/// The bytes a grid holds: its coordinates (rectilinear and curvilinear), fields and mask.
fn grid_bytes(g: &Grid) -> usize {
    let coords = match g.geometry() {
        GridGeometry::Uniform { .. } => 0,
        GridGeometry::Rectilinear { x, y, z } => 8 * (x.capacity() + y.capacity() + z.capacity()),
        GridGeometry::Curvilinear { points } => 24 * points.capacity(),
    };
    coords
        + g.point_data.heap_bytes()
        + g.cell_data.heap_bytes()
        + g.visible.as_ref().map_or(0, Vec::capacity)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scan::ScanSettings;
    use crate::Projection;
    use tetvis_mesh::Field;

    /// A 5×4×3-point uniform grid with a linear point field `rho`.
    fn grid() -> Grid {
        let mut g = Grid::new(
            [5, 4, 3],
            GridGeometry::Uniform {
                origin: [0.0; 3],
                spacing: [0.25, 0.3, 0.5],
            },
        )
        .expect("grid");
        let rho: Vec<f32> = g
            .points()
            .iter()
            .map(|p| (0.2 + p[0] + 0.5 * p[1] + 0.25 * p[2]) as f32)
            .collect();
        g.point_data
            .insert(Field::scalar("rho", rho).expect("field"));
        g
    }

    fn camera() -> Camera {
        Camera::new(
            [2.5, 1.8, 3.0],
            [0.5, 0.45, 0.5],
            [0.0, 1.0, 0.0],
            Projection::Perspective { fov_deg: 35.0 },
            40,
            32,
        )
        .expect("camera")
    }

    fn methods() -> [RenderMethod; 2] {
        [
            RenderMethod::RAYCAST_EXACT,
            RenderMethod::ScanConvert(ScanSettings::EXACT),
        ]
    }

    /// A grid scene draws the tetrahedra the cache makes from it with the methods that draw
    /// tetrahedra (the same bits as the caller converting the grid by hand), and the ray
    /// caster draws it as it is with the same interpolant (the same image to round-off, and
    /// no tetrahedra in memory).
    #[test]
    fn a_grid_renders_as_its_tetrahedra_converted_by_hand() {
        let g = grid();
        let (tets, _) = g.to_tet_mesh().expect("tets");
        let mapping = Mapping::constant("rho", [0.9, 0.6, 0.3], 1.5).expect("mapping");
        let cam = camera();
        for method in methods() {
            let options = RenderOptions {
                method,
                min_transmittance: 0.0,
            };
            let native = Scene::grid(&g, mapping.clone());
            let by_hand = Scene::new(&tets, mapping.clone());
            let (a, sa) = render(&native, &cam, &options).expect("grid");
            let (b, sb) = render(&by_hand, &cam, &options).expect("tets");
            assert!(a.pixels().iter().any(|p| p[3] > 0.0));
            if sa.method == "raycast" {
                let worst = crate::image::compare(&a, &b).expect("same size").max_abs;
                assert!(worst <= 1e-6, "{worst}");
                assert_eq!(sa.cells, g.num_cells());
                assert!(sa.mesh_bytes < sb.mesh_bytes);
            } else {
                assert!(a.pixels() == b.pixels(), "{}", sa.method);
                assert_eq!(sa.cells, sb.cells);
            }
        }
    }

    /// The cache's spatial copy and the mesh drawn as given make the same image where the
    /// exact methods decide nothing by numbering (no ray through a vertex here), and a
    /// cache kept across frames changes no pixel.
    #[test]
    fn the_spatial_copy_and_the_cache_change_no_pixel() {
        let g = grid();
        let (tets, _) = g.to_tet_mesh().expect("tets");
        let mapping = Mapping::constant("rho", [0.9, 0.6, 0.3], 1.5).expect("mapping");
        let cam = camera();
        let mut cache = FrameCache::new();
        let scene = Scene::new(&tets, mapping.clone());
        for method in methods() {
            let options = RenderOptions {
                method,
                min_transmittance: 0.0,
            };
            let (fresh, _) = render(&scene, &cam, &options).expect("fresh");
            for _ in 0..2 {
                let (again, _) = render_with(&scene, &cam, &options, &mut cache).expect("cached");
                assert!(again.pixels() == fresh.pixels());
            }
            let as_given = Scene::new(&tets, mapping.clone()).with_numbering(Numbering::AsGiven);
            let (given, _) = render(&as_given, &cam, &options).expect("as given");
            let worst = given
                .pixels()
                .iter()
                .zip(fresh.pixels())
                .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
                .fold(0.0f32, f32::max);
            assert!(worst <= 1e-6, "{worst}");
        }
    }
}
