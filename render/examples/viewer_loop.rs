//! A viewer's loop: an orbiting camera, N frames through one frame cache, each frame's time
//! printed. The first frame pays for the per-mesh work (the spatial renumbering of the mesh,
//! the face adjacency, the sorter's face table); the others only render.
//!
//! ```text
//! cargo run --release -p tetvis-render --example viewer_loop -- [FRAMES [METHOD]]
//! ```
//!
//! METHOD is `raycast` (the default), `pt` or `scan`.

use std::error::Error;
use std::f64::consts::TAU;

use tetvis_render::internals::demo;
use tetvis_render::{
    render_with, Camera, FrameCache, Projection, RenderMethod, RenderOptions, ScanSettings, Scene,
};

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let frames: u32 = args.next().map_or(Ok(12), |n| n.parse())?;
    let method = match args.next().as_deref() {
        None | Some("raycast") => RenderMethod::RAYCAST_EXACT,
        Some("pt") => RenderMethod::ProjectedTetrahedra(tetvis_render::PtSettings {
            exp: tetvis_render::PtExp::Exact,
            integration: tetvis_render::optics::Integration::PsiTable,
            sort: tetvis_render::CellSort::Mpvo,
        }),
        Some("scan") => RenderMethod::ScanConvert(ScanSettings::EXACT),
        Some(m) => return Err(format!("unknown method {m:?} (raycast, pt or scan)").into()),
    };

    let mesh = demo::charges_ball(12_000)?;
    let scene = Scene::new(&mesh, demo::default_mapping(&mesh)?);
    let bounds = mesh.bounds().ok_or("the mesh has no finite points")?;
    let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (bounds.min[k] + bounds.max[k]));
    let radius = 2.0 * bounds.diagonal();
    let options = RenderOptions {
        method,
        ..RenderOptions::default()
    };

    // One cache for the whole sequence: it must outlive every frame of this scene.
    let mut cache = FrameCache::new();
    for k in 0..frames {
        // Orbit around the vertical axis, slightly above the equator.
        let a = TAU * f64::from(k) / f64::from(frames.max(1));
        let eye = [
            centre[0] + radius * a.cos(),
            centre[1] + 0.3 * radius,
            centre[2] + radius * a.sin(),
        ];
        let camera = Camera::new(
            eye,
            centre,
            [0.0, 1.0, 0.0],
            Projection::Perspective { fov_deg: 30.0 },
            256,
            256,
        )?;
        let (_image, stats) = render_with(&scene, &camera, &options, &mut cache)?;
        println!(
            "frame {k:3}: {:.4} s ({}, adjacency {:.4} s)",
            stats.seconds, stats.method, stats.adjacency_seconds
        );
    }
    Ok(())
}
