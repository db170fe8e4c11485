//! 3D LIC and streamline microbenchmarks (criterion).
//!
//! `cargo bench -p tetvis-flow --bench lic`. The field: the embedded two-charge field `E`
//! ([`tetvis_flow::demo`]) on a 32³ grid; L = 10 spacings, adaptive 1e-6. Groups:
//! - `lic`: one whole LIC of the 32³ grid, `exact` and `fast`, box and ripple kernels
//!   (throughput in output points);
//! - `trace`: one streamline both ways through a point between the charges (arc length
//!   budget 1), each integrator.
//!
//! The 128³ figures of the issue come from `tetvis bench --suites lic --lic-n 128`.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use tetvis_flow::{
    lic, trace, GridField, Integrator, Kernel, Length, LicInput, LicOptions, Method, TraceOptions,
};

fn bench_lic(c: &mut Criterion) {
    let grid = tetvis_flow::demo::two_charge_grid(32).expect("the demo grid");
    let mut group = c.benchmark_group("lic");
    group.sample_size(10);
    group.throughput(Throughput::Elements(grid.num_points() as u64));
    for method in [Method::Exact, Method::Fast] {
        for kernel in [
            Kernel::Box,
            Kernel::Ripple {
                phase: 0.0,
                freq: 4.0,
            },
        ] {
            let mut o = LicOptions::new("E");
            o.length = Length::Spacings(10.0);
            o.method = method;
            o.kernel = kernel;
            group.bench_function(format!("{method}/{kernel}"), |b| {
                b.iter(|| black_box(lic(LicInput::Grid(&grid), &o).expect("lic")))
            });
        }
    }
    group.finish();
}

fn bench_trace(c: &mut Criterion) {
    let grid = tetvis_flow::demo::two_charge_grid(32).expect("the demo grid");
    let field = GridField::new(&grid, "E").expect("the field");
    let mut group = c.benchmark_group("trace");
    for integrator in [
        Integrator::DEFAULT,
        Integrator::Rk4 { step: 0.01 },
        Integrator::Euler,
    ] {
        let o = TraceOptions::DEFAULT
            .with_integrator(integrator)
            .with_max_length(1.0);
        group.bench_function(integrator.to_string(), |b| {
            b.iter(|| black_box(trace(&field, [0.0, 0.3, 0.1], &o).expect("trace")))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_lic, bench_trace);
criterion_main!(benches);
