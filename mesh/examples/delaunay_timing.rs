//! Times `delaunay::triangulate` on a point file (`.bin`: u64 N then N×3 f64 little-endian,
//! as ../shared/peers/delaunay/gen_points.py writes) or on N uniform random points.
//!
//! `cargo run --release -p tetvis-mesh --example delaunay_timing -- [FILE.bin | N] [THREADS]`

use std::time::Instant;

use tetvis_mesh::delaunay::{triangulate, Options};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = std::env::args().nth(1).unwrap_or_else(|| "1000000".into());
    let threads: usize = std::env::args().nth(2).map_or(Ok(1), |s| s.parse())?;
    let points: Vec<[f64; 3]> = if let Ok(n) = arg.parse::<usize>() {
        let mut s = 12345u64;
        let mut next = move || {
            s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = s;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| [next(), next(), next()]).collect()
    } else {
        let bytes = std::fs::read(&arg)?;
        let n = u64::from_le_bytes(bytes[..8].try_into()?) as usize;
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
