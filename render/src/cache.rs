//! [`FrameCache`]: what frames keep from one to the next of the same scene data — the mesh
//! drawn (a spatially ordered copy, or a grid's tetrahedra) and the sorter's per-mesh
//! preparation.
//!
//! A grid is tetrahedralized only for methods that draw tetrahedra: when the method draws
//! grids itself ([`Needs::grids`](crate::method::Needs)) and the grid is uniform or
//! rectilinear ([`draws_natively`]), the grid is drawn as it is and the cache holds nothing
//! for it (no tetrahedra are ever made, so the frame's memory is the grid's and the
//! image's).

use std::marker::PhantomData;
use std::sync::Arc;

use tetvis_mesh::{Grid, TetMesh};
use tetvis_sort::Sorter;

use crate::frame::{Numbering, SceneData};
use crate::method::{draws_natively, DrawnData};
use crate::ordered::CellSort;
use crate::RenderError;

/// What a frame draws: the scene's own mesh, the cache's prepared copy (spatially
/// ordered, or made from a grid), or the scene's grid as it is.
pub(crate) enum Drawn<'m> {
    Given(&'m TetMesh),
    Prepared(Arc<TetMesh>),
    Grid(&'m Grid),
}

impl Drawn<'_> {
    /// The tetrahedra drawn (`None` for a grid drawn as it is).
    pub(crate) fn mesh(&self) -> Option<&TetMesh> {
        match self {
            Drawn::Given(m) => Some(m),
            Drawn::Prepared(m) => Some(m),
            Drawn::Grid(_) => None,
        }
    }

    /// The data as the technique sees it.
    pub(crate) fn data(&self) -> DrawnData<'_> {
        match self {
            Drawn::Given(m) => DrawnData::Tets(m),
            Drawn::Prepared(m) => DrawnData::Tets(m),
            Drawn::Grid(g) => DrawnData::Grid(g),
        }
    }
}

/// What a frame cache was prepared for: the address of the scene's data and its numbering.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
struct Source {
    addr: usize,
    grid: bool,
    numbering: Numbering,
}

/// What frames keep from one to the next of the same scene data: the mesh drawn (a
/// spatially ordered copy of the scene's mesh under [`Numbering::Spatial`], the
/// tetrahedra of a grid) and the sorter's per-mesh preparation (MPVO's face table and the
/// exact convexity test), so that only the first frame pays for them. The order itself is
/// recomputed from scratch every frame, as VTK's projected tetrahedra re-sort every frame.
///
/// Pass the same cache to [`render_with`](crate::render_with) for every frame of one
/// scene; a cache used with other data, numbering or sort is rebuilt.
#[derive(Debug, Default)]
pub struct FrameCache<'m> {
    source: Option<Source>,
    prepared: Option<Arc<TetMesh>>,
    /// The sorter of the drawn mesh, with the sort it was made for (the shared sort step
    /// in `ordered` makes and reuses it).
    pub(crate) sorter: Option<(CellSort, Sorter<'m>)>,
    /// The scene data outlives the cache, so its address identifies it.
    data: PhantomData<&'m TetMesh>,
}

impl<'m> FrameCache<'m> {
    /// An empty cache.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// What to draw for `data` numbered as `numbering`, made once per cache. `grids`: the
    /// method draws uniform and rectilinear grids itself, so such a grid is handed over as
    /// it is (and never tetrahedralized).
    pub(crate) fn prepare(
        &mut self,
        data: SceneData<'m>,
        numbering: Numbering,
        grids: bool,
    ) -> Result<Drawn<'m>, RenderError> {
        if let SceneData::Grid(g) = data {
            if grids && draws_natively(g) {
                // Nothing to keep: a method that draws tetrahedra later makes them then.
                return Ok(Drawn::Grid(g));
            }
        }
        let source = match data {
            SceneData::Tets(m) => Source {
                addr: std::ptr::from_ref(m).addr(),
                grid: false,
                numbering,
            },
            SceneData::Grid(g) => Source {
                addr: std::ptr::from_ref(g).addr(),
                grid: true,
                numbering,
            },
        };
        if self.source != Some(source) {
            self.sorter = None;
            self.prepared = None;
            self.source = None;
            let prepared = match (data, numbering) {
                (SceneData::Tets(_), Numbering::AsGiven) => None,
                (SceneData::Tets(m), Numbering::Spatial) => Some(m.clone().into_spatial_order().0),
                (SceneData::Grid(g), numbering) => {
                    let (tets, _) = g.to_tet_mesh()?;
                    Some(match numbering {
                        Numbering::AsGiven => tets,
                        Numbering::Spatial => tets.into_spatial_order().0,
                    })
                }
            };
            self.prepared = prepared.map(Arc::new);
            self.source = Some(source);
        }
        Ok(match (&self.prepared, data) {
            (Some(m), _) => Drawn::Prepared(Arc::clone(m)),
            (None, SceneData::Tets(m)) => Drawn::Given(m),
            (None, SceneData::Grid(_)) => {
                return Err(RenderError::Internal(
                    "a grid scene without its tetrahedra in the frame cache".into(),
                ))
            }
        })
    }
}
