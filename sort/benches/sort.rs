//! Sorting benchmarks (criterion) on the 1M-tet peer meshes, with the fixed camera of the
//! VTK comparisons ([`tetvis_sort::peer_camera_eye`]), so that the figures compare with
//! VTK's `vtkCellCenterDepthSort` as the peers' `vtk_sort.py` measures it.
//!
//! `TETVIS_PEERS=~/tetvis-peers cargo bench -p tetvis-sort` (the meshes are
//! `$TETVIS_PEERS/.data/meshes/{ball,torus,boxhole}_1m.vtu`, made by the peers'
//! `make_meshes.py`); without them, a 200k-point Delaunay mesh and a carved copy stand in.
//! The side-by-side run with VTK in one process tree is `scripts/bench_sort_vs_vtk.py`.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use tetvis_mesh::delaunay::{triangulate, Options};
use tetvis_mesh::random::samples;
use tetvis_mesh::TetMesh;
use tetvis_sort::{SortMethod, Sorter, View};

/// The eye of the peers' fixed camera, turned by `deg` about the y axis.
fn eye(b: &tetvis_mesh::Bounds, deg: f64) -> [f64; 3] {
    tetvis_sort::peer_camera_eye(b, deg)
}

fn meshes() -> Vec<(String, TetMesh)> {
    let mut out = Vec::new();
    if let Some(dir) = std::env::var_os("TETVIS_PEERS") {
        for name in ["ball_1m", "torus_1m", "boxhole_1m"] {
            let p = std::path::Path::new(&dir)
                .join(".data/meshes")
                .join(format!("{name}.vtu"));
            let Ok(d) = tetvis_mesh::io::read(&p) else {
                eprintln!("skipping {name}: cannot read {}", p.display());
                continue;
            };
            match TetMesh::from_dataset(d) {
                Ok((m, _)) => out.push((name.to_string(), m)),
                Err(e) => eprintln!("skipping {name}: {e}"),
            }
        }
    }
    if out.is_empty() {
        let pts = samples::uniform(200_000, 1);
        let m = match triangulate(&pts, &Options::DEFAULT) {
            Ok(t) => t.mesh,
            Err(e) => panic!("bench input: {e}"),
        };
        let hole: Vec<[u32; 4]> = m
            .cells()
            .iter()
            .copied()
            .filter(|c| {
                let p = c.map(|v| m.points()[v as usize]);
                let x = (p[0][0] + p[1][0] + p[2][0] + p[3][0]) / 4.0 - 0.5;
                let y = (p[0][1] + p[1][1] + p[2][1] + p[3][1]) / 4.0 - 0.5;
                x * x + y * y > 0.06
            })
            .collect();
        let carved = match TetMesh::new(m.points().to_vec(), hole) {
            Ok(c) => c,
            Err(e) => panic!("bench input: {e}"),
        };
        out.push(("delaunay_200k".into(), m));
        out.push(("delaunay_200k_hole".into(), carved));
    }
    out
}

fn bench(c: &mut Criterion) {
    for (name, mesh) in meshes() {
        let Some(b) = mesh.bounds() else { continue };
        let view = View::Perspective { eye: eye(&b, 0.0) };
        let mut g = c.benchmark_group(format!("sort/{name}"));
        g.sample_size(10);
        let mut s = match Sorter::new(&mesh, SortMethod::Mpvo) {
            Ok(s) => s,
            Err(e) => panic!("{name}: {e}"),
        };
        g.bench_function("mpvo_from_scratch", |bch| {
            bch.iter(|| {
                s.forget_view();
                s.sort(&view)
            })
        });
        let mut flip = false;
        g.bench_function("mpvo_resort_after_1_degree", |bch| {
            bch.iter(|| {
                flip = !flip;
                s.sort(&View::Perspective {
                    eye: eye(&b, if flip { 1.0 } else { 0.0 }),
                })
            })
        });
        g.bench_function("sorter_new", |bch| {
            bch.iter(|| Sorter::new(&mesh, SortMethod::Mpvo))
        });
        if let Ok(mut cs) = Sorter::new(&mesh, SortMethod::Centroid) {
            g.bench_function("centroid", |bch| bch.iter(|| cs.sort(&view)));
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
