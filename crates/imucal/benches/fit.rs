//! Ellipsoid-fit benchmarks: the `linear` scatter accumulation (goal ≥ 1e8 samples/s on one
//! core), and complete fits of 1e6 samples: `radial` and the maximum-likelihood `ml` (goal:
//! `ml` within 3× of `radial`, end to end).
//!
//! Run with `cargo bench -p imucal --bench fit`.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use imucal::fit::ellipsoid::{fit, Field, FitOptions, Method, Model};
use imucal::fit::quadric::Scatter;

/// A deterministic tumble: directions on a Fibonacci sphere through a fixed distortion, with
/// a cheap pseudo-random perturbation (an LCG) standing in for noise.
fn tumble(n: usize) -> Vec<[f64; 3]> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut noise = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.02
    };
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).sqrt();
            let phi = i as f64 * 2.399_963_229_728_653;
            let u = [r * phi.cos(), r * phi.sin(), z];
            [
                16000.0 * (1.02 * u[0] + 0.01 * u[1]) + 300.0 + 160.0 * noise(),
                16000.0 * (0.97 * u[1] + 0.01 * u[0]) - 120.0 + 160.0 * noise(),
                16000.0 * (1.01 * u[2]) + 450.0 + 160.0 * noise(),
            ]
        })
        .collect()
}

fn linear_accumulation(c: &mut Criterion) {
    let n = 10_000_000;
    let x = tumble(n);
    let mut g = c.benchmark_group("linear");
    g.throughput(Throughput::Elements(n as u64));
    g.sample_size(10);
    g.bench_function("scatter_1e7", |b| {
        b.iter(|| {
            let mut s = Scatter::new(x[0]);
            s.extend(black_box(&x));
            black_box(s.count())
        })
    });
    g.finish();
}

fn full_fits(c: &mut Criterion) {
    let n = 1_000_000;
    let x = tumble(n);
    for (name, method) in [("radial", Method::Radial), ("ml", Method::Ml)] {
        let opts = FitOptions {
            model: Model::Full,
            method,
            field: Field::Value(1.0),
            ..FitOptions::default()
        };
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements(n as u64));
        g.sample_size(10);
        g.bench_function("full_fit_1e6", |b| {
            b.iter(|| black_box(fit(black_box(&x), &opts).map(|f| f.offset)))
        });
        g.finish();
    }
}

criterion_group!(benches, linear_accumulation, full_fits);
criterion_main!(benches);
