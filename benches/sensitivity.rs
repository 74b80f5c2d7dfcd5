//! Sensitivity throughput: runs per second of the default sensitivity config's design
//! (configs/sensitivity_default.toml: Sobol, D = 5, 7 runs per base row) through the batch
//! engine on each backend, estimators included, and the estimators' own cost per run (every
//! output's exact sums and the 1,000-resample Poisson bootstrap), which must be negligible
//! beside integration.
//!
//! CRASHSWEEP_BENCH_ROWS (base rows per iteration, default 128 = 896 runs) and
//! CRASHSWEEP_BENCH_BACKENDS (cpu, gpu) pick the grid.

mod common;
use common::{env_list, estimate, open_runner};
use crashsweep::backend::{BackendSpec, Runner};
use crashsweep::sensitivity::config::load_sensitivity;
use crashsweep::sensitivity::runs::{evaluate, sobol_runs, Evaluated};
use crashsweep::sweep::run::RunReport;
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use std::path::Path;
use std::time::{Duration, Instant};

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/sensitivity_default.toml");
    let study = load_sensitivity(&path).expect("the default sensitivity config loads");
    let rows: u64 = std::env::var("CRASHSWEEP_BENCH_ROWS")
        .ok()
        .map(|s| s.parse().expect("CRASHSWEEP_BENCH_ROWS: base rows"))
        .unwrap_or(128);
    let runs = sobol_runs(&study, 0..rows);
    let n_runs = runs.len() as u64;
    let mut g = c.benchmark_group("sensitivity");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1))
        .throughput(Throughput::Elements(n_runs));
    let mut cached: Option<Vec<Evaluated>> = None;
    for b in env_list("CRASHSWEEP_BENCH_BACKENDS", "cpu,gpu") {
        let Some(mut runner) = open_runner("sensitivity", b.as_str()) else {
            continue;
        };
        g.bench_function(
            BenchmarkId::new(format!("design+estimators {}", runner.describe()), n_runs),
            |bch| {
                bch.iter_custom(|iters| {
                    let t = Instant::now();
                    for _ in 0..iters {
                        let evals = evaluate(
                            &study,
                            Some(&mut runner),
                            &runs,
                            &mut RunReport::default(),
                            &mut |_| {},
                        )
                        .expect("runs");
                        std::hint::black_box(estimate(&study, &evals, rows));
                        cached.get_or_insert(evals);
                    }
                    t.elapsed()
                })
            },
        );
    }
    // The estimators alone, on real outputs of the design (or, with no backend run above,
    // on the outputs of a CPU run made here).
    let evals = cached.unwrap_or_else(|| {
        let (mut runner, _) = Runner::open(&BackendSpec::default()).expect("the CPU path");
        evaluate(
            &study,
            Some(&mut runner),
            &runs,
            &mut RunReport::default(),
            &mut |_| {},
        )
        .expect("runs")
    });
    g.sample_size(20).measurement_time(Duration::from_secs(3));
    g.bench_function(BenchmarkId::new("estimators only", n_runs), |bch| {
        bch.iter(|| std::hint::black_box(estimate(&study, &evals, rows)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
