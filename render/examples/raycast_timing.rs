//! Times the ray caster on a mesh file with the peers' fixed camera (VTK's vtk_render.py).
//!
//! `cargo run --release -p tetvis-render --example raycast_timing -- MESH.vtu [FIELD] [REPEAT]`
use tetvis_render::mapping::Mapping;
use tetvis_render::{render, Camera, RenderOptions, Scene};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .ok_or("usage: raycast_timing MESH [FIELD] [REPEAT]")?;
    let field = args.get(2).map_or("rho", String::as_str);
    let repeat: usize = args.get(3).map_or(Ok(3), |s| s.parse())?;
    let t = std::time::Instant::now();
    let ds = tetvis_mesh::io::read(std::path::Path::new(path))?;
    let (mesh, _) = tetvis_mesh::TetMesh::from_dataset(ds)?;
    eprintln!(
        "load {:.3}s, {} cells",
        t.elapsed().as_secs_f64(),
        mesh.num_cells()
    );
    let mesh = if std::env::var("TETVIS_NO_REORDER").is_ok() {
        mesh
    } else {
        mesh.into_spatial_order().0
    };
    let b = mesh.bounds().ok_or("empty")?;
    let cam = Camera::auto(&b, true, 512, 512)?;
    // The peers' transfer function (vtk_render.py): grey ramp and opacity ramp 0 → 1 over the
    // field's range, unit distance 0.5 (absorb 2).
    let mut mapping = Mapping::constant(field, [1.0; 3], 2.0)?;
    if std::env::var("TETVIS_CONSTANT").is_err() {
        mapping.material = tetvis_render::tf::Material::Transfer {
            color: tetvis_render::tf::Pwl::new(vec![0.0, 1.0], vec![[0.0; 3], [1.0; 3]])?,
            opacity: tetvis_render::tf::Pwl::new(vec![0.0, 1.0], vec![[0.0], [1.0]])?,
            absorb: 2.0,
        };
    }
    let scene = Scene {
        mesh: &mesh,
        mapping,
        background: [0.0; 3],
    };
    for _ in 0..repeat {
        let (_, s) = render(&scene, &cam, &RenderOptions::default())?;
        eprintln!(
            "{:.4}s (adjacency {:.4}s) {:?}",
            s.seconds, s.adjacency_seconds, s.rays
        );
    }
    Ok(())
}
