//! Build a flow volume and draw its frames as smoke, order-free: what a viewer does when the
//! user drags a seed disk through a flow.
//!
//! ```text
//! cargo run --release -p tetvis-render --example flow_volume -- [FRAMES]
//! ```
//!
//! The embedded two-charge field (exact in its unit ball), a disk of smoke near the positive
//! charge, released in puffs; the volume is built once and each frame is a cut of the same
//! traces at a later time, drawn additively (one material: no sort). The frames go to
//! `flow_volume_NN.png` in the temporary directory; build and frame times are printed.

use std::error::Error;
use std::time::Instant;

use tetvis_flow::demo::TwoChargeBall;
use tetvis_flow::volume::{flow_volume, FlowVolumeOptions, Puffs, Seed};
use tetvis_render::mapping::Mapping;
use tetvis_render::{
    render_with, AdditiveSettings, Camera, FrameCache, RenderMethod, RenderOptions, Scene,
};

fn main() -> Result<(), Box<dyn Error>> {
    let frames: usize = match std::env::args().nth(1) {
        Some(n) => n.parse()?,
        None => 4,
    };
    let seed = Seed::parse_disk("-0.3,0,0,1,0,0,0.12")?;
    let mut opts = FlowVolumeOptions::new(seed, 0.06);
    opts.puffs = Some(Puffs {
        period: 0.015,
        duration: 0.008,
    });
    opts.frames = Some(frames.max(1));
    let t = Instant::now();
    let vol = flow_volume(&TwoChargeBall, &opts)?;
    let s = vol.stats();
    println!(
        "built {} cells ({} traces, {} refinements) in {:.3} s",
        s.cells,
        s.traces,
        s.refinements,
        t.elapsed().as_secs_f64()
    );

    // One camera for every frame: the state at T framed from above and in front.
    let last = vol.mesh()?;
    let bounds = last.bounds().ok_or("the flow volume is empty")?;
    let camera = Camera::auto(&bounds, true, 384, 384)?;
    let mapping = Mapping::constant("density", [5.0, 4.5, 4.0], 5.0)?;
    let options = RenderOptions {
        method: RenderMethod::Additive(AdditiveSettings),
        min_transmittance: 0.0,
    };
    for (k, &time) in vol.frame_times().iter().enumerate() {
        let mesh = vol.mesh_at(time)?;
        let t = Instant::now();
        let (image, _) = render_with(
            &Scene::new(&mesh, mapping.clone()),
            &camera,
            &options,
            &mut FrameCache::new(),
        )?;
        let path = std::env::temp_dir().join(format!("flow_volume_{k:02}.png"));
        image.write(&path, [0.0; 3], None)?;
        println!(
            "t = {time:.4}: {} cells drawn in {:.3} s -> {}",
            mesh.num_cells(),
            t.elapsed().as_secs_f64(),
            path.display()
        );
    }
    Ok(())
}
