//! Times `delaunay::triangulate` on a point file (`.bin`: u64 N then N×3 f64 little-endian,
//! as the peers' point generator writes) or on N uniform random points.
//!
//! `cargo run --release -p tetvis-mesh --example delaunay_timing -- [FILE.bin | N] [THREADS]`

use std::time::Instant;

use tetvis_mesh::delaunay::{triangulate, Options};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = std::env::args().nth(1).unwrap_or_else(|| "1000000".into());
    let threads: usize = std::env::args().nth(2).map_or(Ok(1), |s| s.parse())?;
    let points: Vec<[f64; 3]> = if let Ok(n) = arg.parse::<usize>() {
        tetvis_mesh::random::samples::uniform(n, 12345)
    } else {
        let bytes = std::fs::read(&arg)?;
        let head = bytes
            .get(..8)
            .ok_or("not a .bin point file: shorter than 8 bytes")?;
        let n = u64::from_le_bytes(head.try_into()?) as usize;
        if bytes.len() as u64 != 8 + 24 * n as u64 {
            return Err(
                format!("not a .bin point file of {n} points: {} bytes", bytes.len()).into(),
            );
        }
        let f = |i: usize| {
            f64::from_le_bytes(bytes[8 + 8 * i..16 + 8 * i].try_into().unwrap_or([0; 8]))
        };
        (0..n)
            .map(|i| [f(3 * i), f(3 * i + 1), f(3 * i + 2)])
            .collect()
    };
    let t = Instant::now();
    let tri = triangulate(&points, &Options::DEFAULT.with_threads(threads))?;
    let s = t.elapsed().as_secs_f64();
    println!(
        "{} points, {} vertices, {} cells, {:.3} s, {:.0} pts/s, walk {:.2} steps/pt, {} fallbacks, {:.2} deleted/pt",
        points.len(),
        tri.mesh.num_points(),
        tri.mesh.num_cells(),
        s,
        points.len() as f64 / s,
        tri.stats.walk_steps as f64 / points.len() as f64,
        tri.stats.walk_fallbacks,
        tri.stats.deleted as f64 / points.len() as f64
    );
    Ok(())
}
