//! End-to-end sweep throughput (draw, resolve, integrate, aggregate) in scenarios per second on
//! the CPU and the GPU, at N = 10,000 and 100,000 of the default sweep, and the process's peak
//! resident memory after each size (it must stay flat in N: the statistics stream).
//!
//! CRASHSWEEP_BENCH_SIZES and CRASHSWEEP_BENCH_BACKENDS (cpu, gpu) pick the grid.

mod common;
use common::{env_list, open_runner};
use crashsweep::stats::aggregate::aggregate_sweep;
use crashsweep::sweep::config::load_sweep;
use crashsweep::sweep::run::Shard;
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use std::path::Path;
use std::time::{Duration, Instant};

fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("VmHWM:")).map(|l| {
                l.split_whitespace()
                    .nth(1)
                    .unwrap_or("0")
                    .parse::<f64>()
                    .unwrap_or(0.0)
            })
        })
        .unwrap_or(0.0)
        / 1024.0
}

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/sweep_default.toml");
    let sizes: Vec<u64> = env_list("CRASHSWEEP_BENCH_SIZES", "10000,100000")
        .iter()
        .map(|s| s.parse().expect("size"))
        .collect();
    let backends = env_list("CRASHSWEEP_BENCH_BACKENDS", "cpu,gpu");
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1));
    for b in &backends {
        let Some(mut runner) = open_runner("sweep", b.as_str()) else {
            continue;
        };
        for &n in &sizes {
            let mut sweep = load_sweep(&path).unwrap();
            sweep.file.sweep.n = n;
            g.throughput(Throughput::Elements(n));
            g.bench_function(BenchmarkId::new(runner.describe(), n), |bch| {
                bch.iter_custom(|iters| {
                    let t = Instant::now();
                    for _ in 0..iters {
                        let agg =
                            aggregate_sweep(&sweep, &mut runner, Shard::WHOLE).expect("sweep");
                        std::hint::black_box(agg);
                    }
                    t.elapsed()
                })
            });
            eprintln!(
                "sweep bench {b} N = {n}: peak resident memory so far {:.0} MiB",
                peak_rss_mib()
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
