//! Allan deviation kernels on 10⁶ and 10⁷ rate samples: octave and log:100 overlapping ADEV
//! (the compute part of `bench/allan_vs_allantools.py`, without reading the file; the 10⁷ group
//! is that script's size).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use imucal::allan::{analyse, Options, TauGrid};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

fn rate(n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut walk = 0.0;
    (0..n)
        .map(|_| {
            let w: f64 = StandardNormal.sample(&mut rng);
            let v: f64 = StandardNormal.sample(&mut rng);
            walk += 1e-3 * v;
            w + walk
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    for (group, n) in [("oadev_1e6", 1_000_000), ("oadev_1e7", 10_000_000)] {
        let y = rate(n);
        let mut g = c.benchmark_group(group);
        g.sample_size(10);
        for (name, grid) in [("octave", TauGrid::Octave), ("log100", TauGrid::Log(100))] {
            let mut opts = Options::new(0.01);
            opts.grid = grid;
            g.bench_function(name, |b| {
                b.iter_batched(
                    || vec![y.clone()],
                    |cols| analyse(cols, &opts, &|| {}).map(|r| r.tau.len()),
                    BatchSize::LargeInput,
                )
            });
        }
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
