//! Calibration throughput: candidates per second (one candidate = every case its targets read)
//! of a generation-sized batch through the evaluation seam, targets included, on each backend:
//! the shipped paper calibration (six cases, 52 figure targets) and the pulse example (case 1
//! with two ISO/TS 18571 curve targets: a history recorded and two ratings per candidate).
//!
//! CRASHSWEEP_BENCH_CANDIDATES (per batch, default 64) and CRASHSWEEP_BENCH_BACKENDS (cpu, gpu)
//! pick the grid.

mod common;
use common::{env_list, open_runner};
use crashsweep::calibrate::search::Evaluator;
use crashsweep::calibrate::{load_calibration, LoadedCalibration};
use crashsweep::sweep::plan::Plan;
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use std::path::Path;
use std::time::Duration;

/// `n` candidates spread over the box (the global stage's points).
fn candidates(cal: &LoadedCalibration, n: u64) -> Vec<Vec<f64>> {
    let d = cal.space.dim();
    (0..n)
        .map(|i| {
            let u: Vec<f64> = (0..d).map(|k| Plan::Sobol.unit(7, n, i, k)).collect();
            cal.space.values(&u)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let n: u64 = std::env::var("CRASHSWEEP_BENCH_CANDIDATES")
        .ok()
        .map(|s| s.parse().expect("CRASHSWEEP_BENCH_CANDIDATES: a count"))
        .unwrap_or(64);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let configs = [
        ("paper", "configs/calibrate_paper.toml"),
        ("pulse", "configs/examples/calibrate_pulse.toml"),
    ];
    let mut g = c.benchmark_group("calibration");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1))
        .throughput(Throughput::Elements(n));
    for b in env_list("CRASHSWEEP_BENCH_BACKENDS", "cpu,gpu") {
        let Some(mut runner) = open_runner("calibration", b.as_str()) else {
            continue;
        };
        for (name, path) in configs {
            let cal = load_calibration(&root.join(path)).expect("the shipped config loads");
            let ev = Evaluator::new(&cal).expect("its parameters are known");
            let batch = candidates(&cal, n);
            g.bench_function(BenchmarkId::new(name, &b), |bench| {
                bench.iter(|| {
                    let done = ev
                        .evaluate(&mut runner, 0, &batch, false)
                        .expect("evaluates");
                    assert_eq!(done.len(), batch.len());
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
