//! Load a `.vtu` file and render it to a PNG with the exact ray caster.
//!
//! ```text
//! cargo run --release -p tetvis-render --example render_vtu -- [MESH.vtu [FIELD]]
//! ```
//!
//! With no argument, the embedded demo mesh (a ball with the field of two point charges) is
//! written to a temporary `.vtu` first, so the example runs out of the box. The image goes
//! to `render_vtu.png` in the temporary directory.

use std::error::Error;
use std::path::PathBuf;

use tetvis_mesh::io::{self, WriteOptions};
use tetvis_mesh::TetMesh;
use tetvis_render::internals::demo;
use tetvis_render::mapping::Mapping;
use tetvis_render::{render, Camera, RenderOptions, Scene};

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let path = match args.next() {
        Some(p) => PathBuf::from(p),
        None => {
            // No file given: write the demo mesh (its field is `density`) to one.
            let path = std::env::temp_dir().join("tetvis_demo.vtu");
            io::write(&demo::charges_ball(4000)?, &path, &WriteOptions::DEFAULT)?;
            path
        }
    };
    let field = args.next().unwrap_or_else(|| "density".to_string());

    // Read any supported file and convert its cells to linear tetrahedra.
    let (mesh, _) = TetMesh::from_dataset(io::read(&path)?)?;
    println!("{}: {} cells", path.display(), mesh.num_cells());

    // Frame the mesh's bounding box from the default direction, in perspective.
    let bounds = mesh.bounds().ok_or("the mesh has no finite points")?;

    // One material: the field glows warm white and absorbs in proportion. The coefficient
    // is scaled so that the densest value gives an optical depth of about 4 across the
    // mesh: thin enough to see into, thick enough to see structure.
    let largest = (mesh.point_data().get(&field))
        .or_else(|| mesh.cell_data().get(&field))
        .map_or(1.0, |f| f.range()[1].abs())
        .max(f64::MIN_POSITIVE);
    let absorb = 4.0 / (largest * bounds.diagonal());
    let glow = [1.0, 0.8, 0.6].map(|c| c * absorb);
    let mapping = Mapping::constant(&field, glow, absorb)?;
    let scene = Scene::new(&mesh, mapping);
    let camera = Camera::auto(&bounds, true, 512, 512)?;

    // The default options: the exact ray caster, early termination at 1e-4.
    let (image, stats) = render(&scene, &camera, &RenderOptions::default())?;
    let out = std::env::temp_dir().join("render_vtu.png");
    image.write(&out, [0.0; 3], None)?;
    println!(
        "{} ({}) in {:.3} s -> {}",
        stats.method,
        stats.settings,
        stats.seconds,
        out.display()
    );
    Ok(())
}
