//! The opaque-surface options shared by `tetvis render` and `tetvis flowvol --render`.

use std::path::PathBuf;

use anyhow::Context;
use tetvis::mesh::surface::Surface;
use tetvis::render::OpaqueSurface;

use crate::load::{read_dataset, InputArgs};
use crate::progress::Stages;
use crate::view_args::parse_vec3;

/// Opaque triangles drawn with the volume.
#[derive(clap::Args, Debug, Clone)]
pub struct SurfaceArgs {
    /// Opaque triangles drawn with the volume (.obj .stl .off .ply .vtp .gltf/.glb, or any
    /// mesh file: the boundary of its solid cells): the volume is integrated up to them and
    /// composited over them.
    #[arg(long, value_name = "FILE.obj|.stl|.off|.ply|.vtp|.gltf")]
    pub surface: Option<PathBuf>,
    /// The surface's colour (linear RGB, each channel ≥ 0), shaded by 0.2 + 0.8 |cos| of
    /// the angle between the face and the ray.
    #[arg(long, value_parser = parse_vec3, value_name = "R,G,B", default_value = "0.8,0.8,0.8", requires = "surface")]
    pub surface_color: [f64; 3],
}

impl SurfaceArgs {
    /// Reads `--surface FILE` into the opaque surface drawn in `--surface-color`.
    ///
    /// # Errors
    /// A file that cannot be read, holds no triangles, or a bad colour.
    pub fn load(&self, stages: &Stages) -> anyhow::Result<Option<OpaqueSurface>> {
        let Some(path) = &self.surface else {
            return Ok(None);
        };
        let input = InputArgs {
            file: path.clone(),
            q: None,
        };
        let context = || format!("--surface {}", path.display());
        let (_, data, _) = read_dataset(&input, stages).with_context(context)?;
        let surface = Surface::from_dataset(&data).with_context(context)?;
        drop(data);
        let opaque = OpaqueSurface::new(&surface, self.surface_color).with_context(context)?;
        Ok(Some(opaque))
    }
}
