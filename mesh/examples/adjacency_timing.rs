//! Times the steps of reading a mesh and building its adjacency:
//! `cargo run --release -p tetvis-mesh --example adjacency_timing -- MESH`.
use std::time::Instant;

use tetvis_mesh::{io, CellId, TetMesh};
use tetvis_mesh::{Adjacency, VertexCells};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: adjacency_timing MESH")?;
    let t = Instant::now();
    let d = io::read(std::path::Path::new(&path))?;
    println!("read        {:.4} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let (m, _) = TetMesh::from_dataset(d)?;
    println!("to TetMesh  {:.4} s", t.elapsed().as_secs_f64());
    for _ in 0..3 {
        let t = Instant::now();
        let vc = VertexCells::build(m.cells(), m.num_points());
        println!("csr         {:.4} s", t.elapsed().as_secs_f64());
        drop(vc);
        let t = Instant::now();
        let a = Adjacency::build(m.cells(), m.num_points());
        println!(
            "adjacency   {:.4} s ({} boundary faces)",
            t.elapsed().as_secs_f64(),
            a.boundary_faces().len()
        );
    }
    // Locality: mean distance in the cell order between neighbours.
    let a = m.adjacency();
    let (mut s, mut n) = (0f64, 0f64);
    for c in 0..m.num_cells() {
        for d in a.neighbors(CellId(c as u32)).into_iter().flatten() {
            s += (d.index() as f64 - c as f64).abs();
            n += 1.0;
        }
    }
    println!("mean |c - neighbour| = {:.0}", s / n);
    Ok(())
}
