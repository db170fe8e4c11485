//! Flow-volume microbenchmarks (criterion).
//!
//! `cargo bench -p tetvis-flow --bench flowvol`. Groups:
//! - `build`: the flow volume of the embedded two-charge field from a disk of radius 0.12 at
//!   (−0.3, 0, 0), T = 0.05, Δt = T/100, RK4, at seed spacings 0.06 and 0.03 (throughput in
//!   cells);
//! - `cut`: the state at T/2 cut from the built volume into a mesh (`mesh_at`);
//! - `advect`: the strain field v = (x, −y, 0) from a 0.5 × 0.5 square, T = 1.5 (refinement
//!   all along), RK4 and adaptive 1e-6.
//!
//! The 100k-cell figures of the issue come from `tetvis bench --suites flowvol`.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use tetvis_flow::demo::TwoChargeBall;
use tetvis_flow::volume::{flow_volume, Advection, FlowVolumeOptions, Seed};
use tetvis_flow::AffineField;

fn disk(spacing: f64) -> FlowVolumeOptions {
    let seed = Seed::parse_disk("-0.3,0,0,1,0,0,0.12").expect("seed");
    let mut o = FlowVolumeOptions::new(seed, 0.05);
    o.seed_spacing = Some(spacing);
    o
}

fn bench_build(c: &mut Criterion) {
    let mut group = c.benchmark_group("build");
    group.sample_size(10);
    for spacing in [0.06, 0.03] {
        let o = disk(spacing);
        let cells = flow_volume(&TwoChargeBall, &o)
            .expect("volume")
            .stats()
            .cells;
        group.throughput(Throughput::Elements(cells as u64));
        group.bench_function(format!("two-charge/spacing-{spacing}"), |b| {
            b.iter(|| black_box(flow_volume(&TwoChargeBall, &o).expect("volume")))
        });
    }
    group.finish();
}

fn bench_cut(c: &mut Criterion) {
    let vol = flow_volume(&TwoChargeBall, &disk(0.03)).expect("volume");
    c.bench_function("cut/half-time", |b| {
        b.iter(|| black_box(vol.mesh_at(0.025).expect("mesh")))
    });
}

fn bench_advect(c: &mut Criterion) {
    let field = AffineField::new([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0; 3]], [0.0; 3], 8.0);
    let seed = Seed::parse_polygon("0.1,1,0;0.1,1,0.5;0.6,1,0.5;0.6,1,0").expect("seed");
    let mut group = c.benchmark_group("advect");
    group.sample_size(10);
    for (name, advection) in [
        ("rk4", Advection::Rk4 { max_step: None }),
        ("adaptive-1e-6", Advection::Adaptive { tol: 1e-6 }),
    ] {
        let mut o = FlowVolumeOptions::new(seed.clone(), 1.5);
        o.advection = advection;
        group.bench_function(format!("strain/{name}"), |b| {
            b.iter(|| black_box(flow_volume(&field, &o).expect("volume")))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_build, bench_cut, bench_advect);
criterion_main!(benches);
