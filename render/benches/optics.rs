//! Segment-integral microbenchmarks (criterion): ns per `SegmentIntegrator::segment` call
//! for every integration, and per call of the raw `psi` and `linear`.
//!
//! `cargo bench -p tetvis-render --bench optics`. Each iteration integrates the same 1024
//! segments, shaped like segments inside the cells of a 1M-tet mesh in a unit box: front
//! scalar uniform in [0, 1], back scalar within ±0.05 of it (clamped to [0, 1]), length
//! uniform in [0.001, 0.05]; absorb 20 (optical depths ≲ 4 per cell). Criterion reports the
//! time per 1024 calls; divide by 1024 for ns per call.

// criterion's macros generate undocumented public functions.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use tetvis_render::optics::{linear, psi, Integration, PsiParts, SegmentIntegrator};
use tetvis_render::tf::{Material, Pwl};

/// Deterministic uniform numbers in [0, 1) (xorshift64*).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn segments() -> Vec<([f64; 2], f64)> {
    let mut r = Rng(0x9e37_79b9_7f4a_7c15);
    (0..1024)
        .map(|_| {
            let sf = r.next();
            let sb = (sf + 0.1 * (r.next() - 0.5)).clamp(0.0, 1.0);
            ([sf, sb], 0.001 + 0.049 * r.next())
        })
        .collect()
}

/// A TF with `n` control points on [0, 1]: a zig-zag opacity and a rainbow-ish colour.
fn transfer(n: usize) -> Material {
    let xs: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let opacity: Vec<[f64; 1]> = (0..n)
        .map(|i| [if i % 2 == 0 { 0.2 } else { 1.0 }])
        .collect();
    let color: Vec<[f64; 3]> = xs
        .iter()
        .map(|&x| [x, 1.0 - x, (6.0 * x).sin().abs()])
        .collect();
    Material::Transfer {
        color: Pwl::new(xs.clone(), color).expect("valid colour TF"),
        opacity: Pwl::new(xs, opacity).expect("valid opacity TF"),
        absorb: 20.0,
    }
}

fn bench(c: &mut Criterion) {
    let segs = segments();
    let mut g = c.benchmark_group("optics");
    g.throughput(Throughput::Elements(segs.len() as u64));
    g.sample_size(20)
        .warm_up_time(std::time::Duration::from_millis(300))
        .measurement_time(std::time::Duration::from_secs(1));
    let constant = Material::Constant {
        glow: [1.0, 0.5, 0.25],
        absorb: 20.0,
    };
    let mut cases = vec![("constant".to_string(), constant, Integration::Exact)];
    for n in [2, 8] {
        cases.push((
            format!("transfer{n}/exact"),
            transfer(n),
            Integration::Exact,
        ));
    }
    for i in [
        Integration::PsiTable,
        Integration::PreIntegrated,
        Integration::Moreland,
    ] {
        cases.push((format!("transfer8/{i}"), transfer(8), i));
    }
    for (name, m, i) in &cases {
        let s = SegmentIntegrator::new(m, *i, true, [0.0, 1.0], 2.0).expect("integrator");
        g.bench_function(name.as_str(), |b| {
            b.iter(|| {
                let mut acc = 0.0;
                for &(so, len) in &segs {
                    let r = s.segment(black_box(so), black_box(so), black_box(len));
                    acc += r.emitted[0] + r.transmittance;
                }
                acc
            })
        });
    }
    g.bench_function("psi", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &(so, len) in &segs {
                acc += psi(
                    black_box(20.0 * len),
                    black_box(20.0 * len * (so[1] - so[0])),
                );
            }
            acc
        })
    });
    g.bench_function("linear", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &(so, len) in &segs {
                let r = linear(
                    [1.0; 3],
                    [0.5; 3],
                    black_box(20.0 * so[0]),
                    black_box(20.0 * so[1]),
                    black_box(len),
                );
                acc += r.emitted[0];
            }
            acc
        })
    });
    // Thin pieces (a ∈ [0, 1], |b| ∈ [0.01, 0.1]): Ψ by erfcx/Dawson, and the weights by the
    // b-series that linear() uses there.
    let thin: Vec<(f64, f64)> = segs
        .iter()
        .map(|&(so, len)| (so[0], (0.01 + 1.8 * len) * (so[1] - so[0]).signum()))
        .map(|(a, b)| (a, b.max(-0.5 * a)))
        .collect();
    g.bench_function("psi_thin_closed_form", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &(x, y) in &thin {
                acc += psi(black_box(x), black_box(y));
            }
            acc
        })
    });
    g.bench_function("parts_thin_series", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for &(x, y) in &thin {
                acc += PsiParts::new(black_box(x), black_box(y)).one_minus_psi;
            }
            acc
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
