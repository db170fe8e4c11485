//! Native grid ray casting against the ray cast of the same grid's tetrahedra.
//!
//! ```text
//! cargo run --release -p tetvis-render --example grid_vs_tets -- [both|native|tets] [N] [SIZE] [FRAMES]
//! ```
//!
//! The grid: N³ points (default 128) on [−1, 1]³ with the Marschner–Lobb test signal
//! (Marschner & Lobb, "An evaluation of reconstruction filters for volume rendering", IEEE
//! Visualization 1994; f_M = 6, α = 0.25), values in [0, 1]. The mapping: a grey ramp
//! transfer function (opacity 0 up to 0.3, then linear to 1 at 1; grey luminance rising
//! from 0.2 to 1 over the same range). The camera: [`Camera::auto`] in perspective,
//! SIZE² pixels (default 512), the exact ray caster with its default early termination.
//!
//! - `native`: draws the grid as it is, FRAMES times (default 3), and prints the median
//!   frame time. Run it under `/usr/bin/time -v` for the peak memory of the native path
//!   alone: the process holds the grid's one f32 field and the image and no other
//!   O(points) array.
//! - `tets`: makes [`Grid::to_tet_mesh`], orders it spatially (as `tetvis render` does),
//!   and draws it FRAMES times (the first frame builds the face adjacency).
//! - `both` (the default): both of the above in one process, and the largest image
//!   difference relative to the image's largest value.

use std::error::Error;
use std::time::Instant;

use tetvis_mesh::Bounds;
use tetvis_render::internals::bench::suites::marschner_lobb_grid;
use tetvis_render::mapping::{Mapping, Rescale};
use tetvis_render::tf::{Material, Pwl};
use tetvis_render::{render, Camera, Image, Numbering, RenderOptions, RenderStats, Scene};

fn mapping() -> Result<Mapping, Box<dyn Error>> {
    let mut m = Mapping::constant("ml", [1.0; 3], 1.0)?;
    m.material = Material::Transfer {
        color: Pwl::new(vec![0.3, 1.0], vec![[0.2; 3], [1.0; 3]])?,
        opacity: Pwl::new(vec![0.0, 0.3, 1.0], vec![[0.0], [0.0], [1.0]])?,
        absorb: 4.0,
    };
    m.rescale = Rescale::Fixed;
    Ok(m)
}

/// Draws `scene` `frames` times; the last image, the first frame's stats and the median
/// frame time.
fn frames(
    scene: &Scene<'_>,
    camera: &Camera,
    frames: usize,
) -> Result<(Image, RenderStats, f64), Box<dyn Error>> {
    let options = RenderOptions::default();
    let mut times = Vec::new();
    let mut first = None;
    let mut image = None;
    for _ in 0..frames.max(1) {
        let t = Instant::now();
        let (img, stats) = render(scene, camera, &options)?;
        times.push(t.elapsed().as_secs_f64());
        first.get_or_insert(stats);
        image = Some(img);
    }
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let stats = first.ok_or("no frame")?;
    println!(
        "  frames (s): {}; median {median:.3}",
        times
            .iter()
            .map(|t| format!("{t:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    println!(
        "  first frame: {} cells, adjacency {:.3} s, {} steps, {} segments, {} rays hit, {} stopped early",
        stats.cells,
        stats.adjacency_seconds,
        stats.rays.steps,
        stats.rays.segments,
        stats.rays.rays_hit,
        stats.rays.terminated_early
    );
    Ok((image.ok_or("no frame")?, stats, median))
}

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let mode = args.next().unwrap_or_else(|| "both".into());
    let n: usize = args.next().map_or(Ok(128), |s| s.parse())?;
    let size: u32 = args.next().map_or(Ok(512), |s| s.parse())?;
    let count: usize = args.next().map_or(Ok(3), |s| s.parse())?;
    if !matches!(mode.as_str(), "both" | "native" | "tets") || n < 2 {
        return Err("usage: grid_vs_tets [both|native|tets] [N ≥ 2] [SIZE] [FRAMES]".into());
    }
    let t = Instant::now();
    let g = marschner_lobb_grid(n)?;
    let bounds = Bounds {
        min: [-1.0; 3],
        max: [1.0; 3],
    };
    let camera = Camera::auto(&bounds, true, size, size)?;
    let m = mapping()?;
    println!(
        "{n}³ Marschner–Lobb grid ({} cells, field {} bytes) in {:.3} s; {size}² pixels",
        g.num_cells(),
        g.point_data.heap_bytes(),
        t.elapsed().as_secs_f64()
    );
    let mut native = None;
    if mode != "tets" {
        println!("native:");
        let (img, _, secs) = frames(&Scene::grid(&g, m.clone()), &camera, count)?;
        native = Some((img, secs));
    }
    if mode != "native" {
        let t = Instant::now();
        let (tets, _) = g.to_tet_mesh()?;
        let (tets, _) = tets.into_spatial_order();
        println!(
            "tets: to_tet_mesh + spatial order {:.3} s, {} tetrahedra",
            t.elapsed().as_secs_f64(),
            tets.num_cells()
        );
        let scene = Scene::new(&tets, m).with_numbering(Numbering::AsGiven);
        let (img, stats, secs) = frames(&scene, &camera, count)?;
        if let Some((a, native_secs)) = &native {
            let max = img
                .pixels()
                .iter()
                .flat_map(|p| p.iter())
                .fold(0.0f32, |m, &v| m.max(v.abs()));
            let worst = a
                .pixels()
                .iter()
                .zip(img.pixels())
                .flat_map(|(x, y)| x.iter().zip(y).map(|(p, q)| (p - q).abs()))
                .fold(0.0f32, f32::max);
            println!(
                "native {native_secs:.3} s, tets {secs:.3} s median ({:.3} s first frame with \
                 adjacency): {:.2}× ({:.2}× against the first frame); max difference {:.3e} of \
                 the image maximum {max}",
                stats.seconds,
                secs / native_secs,
                stats.seconds / native_secs,
                f64::from(worst) / f64::from(max.max(f32::MIN_POSITIVE))
            );
        }
    }
    Ok(())
}
