//! Times `Sorter` on a mesh file with the fixed camera of the VTK comparisons
//! (direction (0.35, −0.55, 1) from the bounding box's centre, 30° view angle, bounding
//! sphere fitted), as `vtk_sort.py` does for VTK. Prints one JSON line.
//!
//! `cargo run --release -p tetvis-sort --example sort_timing -- MESH.vtu [REPEAT]`
//!
//! With `TETVIS_SORT_TIMING=1` it also prints, on standard error, how far apart neighbouring
//! cells are in the file's numbering and the boundary pass timed alone.

use std::time::Instant;

use tetvis_mesh::TetMesh;
use tetvis_sort::{SortMethod, Sorter, View};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The eye of the peers' fixed camera, turned by `deg` about the y axis.
fn eye(b: &tetvis_mesh::Bounds, deg: f64) -> [f64; 3] {
    tetvis_sort::peer_camera_eye(b, deg)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: sort_timing MESH [REPEAT]")?;
    let repeat: usize = std::env::args().nth(2).map_or(Ok(5), |s| s.parse())?;
    let (mesh, _) = TetMesh::from_dataset(tetvis_mesh::io::read(std::path::Path::new(&path))?)?;
    let b = mesh.bounds().ok_or("empty mesh")?;
    if std::env::var_os("TETVIS_SORT_TIMING").is_some() {
        locality(&mesh);
    }
    let t = Instant::now();
    mesh.adjacency();
    let adjacency_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let mut s = Sorter::new(&mesh, SortMethod::Mpvo)?;
    let build_s = t.elapsed().as_secs_f64();
    let view = View::Perspective { eye: eye(&b, 0.0) };
    if std::env::var_os("TETVIS_SORT_TIMING").is_some() {
        boundary_probe(&mesh, &view);
    }
    let t = Instant::now();
    let (_, first) = s.sort(&view)?;
    let first_s = t.elapsed().as_secs_f64();
    let mut fresh = Vec::new();
    let mut resort = Vec::new();
    let mut evaluated = 0;
    for i in 0..repeat {
        s.forget_view();
        let t = Instant::now();
        let (_, r) = s.sort(&view)?;
        fresh.push(t.elapsed().as_secs_f64());
        if std::env::var_os("TETVIS_SORT_TIMING").is_some() {
            eprintln!("fresh: {:?}", r.phases);
        }
        // A 1-degree camera move from the view just sorted.
        let moved = View::Perspective {
            eye: eye(&b, if i % 2 == 0 { 1.0 } else { -1.0 }),
        };
        let t = Instant::now();
        let (_, r) = s.sort(&moved)?;
        resort.push(t.elapsed().as_secs_f64());
        if std::env::var_os("TETVIS_SORT_TIMING").is_some() {
            eprintln!(
                "resort: {:?}, {} face slots changed side",
                r.phases,
                s.faces_changed()
            );
        }
        evaluated = s.faces_evaluated();
    }
    let mut cs = Sorter::new(&mesh, SortMethod::Centroid)?;
    let mut centroid = Vec::new();
    for _ in 0..repeat {
        let t = Instant::now();
        cs.sort(&view)?;
        centroid.push(t.elapsed().as_secs_f64());
    }
    println!(
        "{{\"mesh\": \"{}\", \"cells\": {}, \"convex\": {}, \"exact\": {}, \"cycles\": {}, \
         \"adjacency_s\": {:.4}, \"sorter_new_s\": {:.4}, \"first_sort_s\": {:.4}, \
         \"fresh_sort_median_s\": {:.4}, \"resort_1deg_median_s\": {:.4}, \
         \"resort_faces_evaluated\": {}, \"sorter_bytes_per_cell\": {:.1}, \"constraints\": {}, \
         \"boundary_constraints\": {}, \"centroid_median_s\": {:.4}}}",
        std::path::Path::new(&path)
            .file_name()
            .map_or(path.clone(), |f| f.to_string_lossy().into()),
        mesh.num_cells(),
        s.is_convex(),
        first.exact,
        first.cycles.len(),
        adjacency_s,
        build_s,
        first_s,
        median(fresh),
        median(resort),
        evaluated,
        s.heap_bytes() as f64 / mesh.num_cells() as f64,
        first.constraints,
        first.boundary_constraints,
        median(centroid),
    );
    Ok(())
}

fn locality(mesh: &TetMesh) {
    let nb = mesh.adjacency().as_slice();
    let mut hist = [0usize; 8];
    for (k, &t) in nb.iter().enumerate() {
        if t == u32::MAX {
            continue;
        }
        let d = (t as i64 - (k / 4) as i64).unsigned_abs();
        let b = match d {
            0..=15 => 0,
            16..=255 => 1,
            256..=4095 => 2,
            4096..=65535 => 3,
            _ => 4,
        };
        hist[b] += 1;
    }
    eprintln!("neighbour distance histogram (<16, <256, <4k, <64k, more): {hist:?}");
}

fn boundary_probe(mesh: &TetMesh, view: &View) {
    let t = Instant::now();
    let (edges, stats) = tetvis_sort::boundary::constraints(mesh, view, false);
    eprintln!(
        "boundary: {:.4} s, {} edges, {:?}",
        t.elapsed().as_secs_f64(),
        edges.len(),
        stats
    );
}
