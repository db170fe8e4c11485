#![no_main]
//! Fuzzes the Delaunay tetrahedralization: the bytes are points (small integer coordinates,
//! so that co-planar, co-spherical and repeated points are common, plus a scale); every
//! result must pass the exact verifier, and every error must be a typed one.
use libfuzzer_sys::fuzz_target;
use tetvis_mesh::delaunay::{check::check_delaunay, triangulate, Options};

fuzz_target!(|data: &[u8]| {
    let Some((&scale, rest)) = data.split_first() else { return };
    let s = f64::from(scale) * 0.25 + 0.25;
    let points: Vec<[f64; 3]> = rest
        .chunks_exact(3)
        .take(400)
        .map(|c| [0, 1, 2].map(|k| f64::from(c[k] % 16) * s))
        .collect();
    if let Ok(t) = triangulate(&points, &Options::DEFAULT) {
        let r = check_delaunay(&t.mesh);
        assert!(r.is_delaunay(), "{r}");
        assert_eq!(t.mesh.num_points() + t.duplicates, points.len());
    }
});
