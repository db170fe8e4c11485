//! Mesh benchmarks (criterion): one entry point, one module per topic, fixed inputs.
//!
//! `cargo bench -p tetvis-mesh`. The side-by-side comparison with VTK's reader on the 1M-tet
//! peer mesh is `scripts/bench_read_vs_vtk.py` (see the README).

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use tetvis_mesh::{Grid, GridGeometry, TetMesh};

/// A 6-tets-per-hexahedron mesh of an n³ block (6·n³ tetrahedra).
fn block(n: usize) -> TetMesh {
    let g = Grid::new(
        [n + 1; 3],
        GridGeometry::Uniform {
            origin: [0.0; 3],
            spacing: [1.0; 3],
        },
    );
    match g.and_then(|g| g.to_tet_mesh()) {
        Ok((m, _)) => m,
        Err(e) => panic!("bench input: {e}"),
    }
}

mod adjacency {
    use super::*;
    use tetvis_mesh::Adjacency;

    pub fn bench(c: &mut Criterion) {
        let m = block(40); // 384 000 tets
        let mut g = c.benchmark_group("adjacency");
        g.sample_size(10);
        g.bench_function("build_384k_tets", |b| {
            b.iter(|| Adjacency::build(m.cells(), m.num_points()))
        });
        g.finish();
    }
}

mod orient {
    use super::*;

    pub fn bench(c: &mut Criterion) {
        let m = block(40);
        let (pts, cells) = (m.points().to_vec(), m.cells().to_vec());
        let mut g = c.benchmark_group("orient");
        g.sample_size(10);
        g.bench_function("new_384k_tets", |b| {
            b.iter(|| TetMesh::new(pts.clone(), cells.clone()).map(|m| m.num_reoriented()))
        });
        g.finish();
    }
}

mod delaunay {
    use criterion::{BenchmarkId, Criterion};
    use tetvis_mesh::delaunay::{triangulate, Options};
    use tetvis_mesh::random::samples::{lattice, uniform};

    pub fn bench(c: &mut Criterion) {
        let mut g = c.benchmark_group("delaunay");
        g.sample_size(10);
        for (name, pts) in [
            ("uniform_100k", uniform(100_000, 12345)),
            ("lattice_30", lattice(30, 30, 30)),
        ] {
            for threads in [1, 2] {
                let opts = Options::DEFAULT.with_threads(threads);
                g.bench_with_input(BenchmarkId::new(name, threads), &pts, |b, p| {
                    b.iter(|| triangulate(p, &opts).map(|t| t.mesh.num_cells()))
                });
            }
        }
        g.finish();
    }
}

criterion_group!(benches, adjacency::bench, orient::bench, delaunay::bench);
criterion_main!(benches);
