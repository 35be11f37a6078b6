//! Native benchmarks of the core: the paper's experiment at 10 Hz, 100 Hz and 1 kHz, and its
//! parts (sensor generation, filter + smoother, figure building). Run with `cargo bench`.
#![allow(clippy::unwrap_used, missing_docs)]

use altfuse::params::Params;
use altfuse::plot::figures::{build, SIMULATION_FIGURES};
use altfuse::simulation::{generate, run_filter, simulate};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::hint::black_box;

fn params(dt: f64) -> Params {
    let mut p = Params::default();
    p.scenario.dt = dt;
    p
}

fn bench_runs(c: &mut Criterion) {
    let mut g = c.benchmark_group("paper_run");
    g.sample_size(20);
    for (name, dt) in [("10Hz", 0.1), ("100Hz", 0.01), ("1kHz", 0.001)] {
        let p = params(dt);
        g.throughput(Throughput::Elements(p.samples() as u64));
        g.bench_with_input(BenchmarkId::new("simulate", name), &p, |b, p| {
            b.iter(|| simulate(black_box(p)).unwrap())
        });
        g.bench_with_input(BenchmarkId::new("generate", name), &p, |b, p| {
            b.iter(|| generate(black_box(p)).unwrap())
        });
        let samples = generate(&p).unwrap();
        g.bench_with_input(BenchmarkId::new("filter_smooth", name), &samples, |b, s| {
            b.iter(|| run_filter(black_box(&p), black_box(s)).unwrap())
        });
        let run = simulate(&p).unwrap();
        g.bench_with_input(BenchmarkId::new("build_figures", name), &run, |b, run| {
            b.iter(|| {
                SIMULATION_FIGURES
                    .iter()
                    .map(|k| build(*k, black_box(run), 900))
                    .collect::<Vec<_>>()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench_runs);
criterion_main!(benches);
