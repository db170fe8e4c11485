//! Diagnostic: the MPVO face pass alone, repeated (for instruction counts and timings).
use std::time::Instant;
use tetvis_mesh::TetMesh;
use tetvis_sort::mpvo::Sides;
use tetvis_sort::View;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: face_pass MESH [REPEAT]")?;
    let repeat: usize = std::env::args().nth(2).map_or(Ok(5), |s| s.parse())?;
    let (mesh, _) = TetMesh::from_dataset(tetvis_mesh::io::read(std::path::Path::new(&path))?)?;
    mesh.adjacency();
    let view = View::Perspective {
        eye: [1.3, -2.1, 3.8],
    };
    let mut s = Sides::default();
    for _ in 0..repeat {
        s.clear();
        let t = Instant::now();
        s.update(&mesh, &view);
        println!("face pass {:.4} s", t.elapsed().as_secs_f64());
    }
    Ok(())
}
