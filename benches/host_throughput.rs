//! Host-side throughput, no integration (issue 12, point 7; issue 27, point 3): how many
//! scenarios per second the host can plan (draw), resolve into `Params`, aggregate and write
//! (scenarios.csv into a sink), and how many runs per second a sensitivity job can plan and
//! fold into its estimators (every output's exact sums and the 1,000-resample Poisson
//! bootstrap), so that it never holds a fast GPU back. The outputs are the six paper cases'
//! real outputs (one CPU run each, before timing), handed out by case (a sensitivity run's
//! values scaled by 1 + 1 % noise, so that no difference between a row's runs is zero).
//!
//! Stages are timed separately and together, on the default sweep at N = 100,000
//! (CRASHSWEEP_BENCH_SIZES overrides) and the default sensitivity study at its N = 1,024 base
//! rows, 7,168 runs (CRASHSWEEP_BENCH_SENSITIVITY_ROWS overrides).

mod common;
use common::{env_list, estimate};
use crashsweep::cpu::{run_batch, Precision};
use crashsweep::eval::{Model, RowResult};
use crashsweep::io::sweep_files::ScenarioCsv;
use crashsweep::model::{Outputs, Params};
use crashsweep::sensitivity::config::{load_sensitivity, LoadedSensitivity};
use crashsweep::sensitivity::runs::{sobol_runs, DesignRun, Evaluated};
use crashsweep::stats::aggregate::chunk_aggregate;
use crashsweep::stats::SweepAgg;
use crashsweep::sweep::config::{load_sweep, LoadedSweep};
use crashsweep::sweep::rng::uniform01;
use crashsweep::sweep::run::{draw, resolve_chunk, Draw, CHUNK};
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use rayon::prelude::*;
use std::path::Path;
use std::time::Duration;

fn draws(sweep: &LoadedSweep, n: u64) -> Vec<Draw> {
    (0..n).into_par_iter().map(|i| draw(sweep, i)).collect()
}

/// As the sweep resolves: chunk by chunk.
fn resolved(sweep: &LoadedSweep, d: &[Draw]) -> Vec<Params> {
    d.chunks(CHUNK as usize)
        .flat_map(|c| resolve_chunk(sweep, c))
        .map(|r| r.expect("the default sweep resolves"))
        .collect()
}

/// Each draw's outputs: its case's.
fn outputs_of(d: &[Draw], outs: &[Outputs; 6]) -> Vec<Outputs> {
    d.iter().map(|d| outs[(d.case - 1) as usize]).collect()
}

/// As the sweep job aggregates: chunk by chunk, each chunk in parallel.
fn aggregate(sweep: &LoadedSweep, d: &[Draw], o: &[Outputs]) -> SweepAgg {
    let cols = sweep.base.columns();
    let mut agg = SweepAgg::new(&cols);
    for (d, o) in d.chunks(CHUNK as usize).zip(o.chunks(CHUNK as usize)) {
        agg.merge(&chunk_aggregate(&cols, d, o));
    }
    agg
}

/// As the sweep job writes scenarios.csv: chunk by chunk, rows formatted in parallel.
fn write(sweep: &LoadedSweep, d: &[Draw], o: &[Outputs]) {
    let names: Vec<String> = sweep.file.inputs.keys().cloned().collect();
    let mut csv = ScenarioCsv::new(std::io::sink(), &names, &sweep.base.columns()).unwrap();
    for (d, o) in d.chunks(CHUNK as usize).zip(o.chunks(CHUNK as usize)) {
        csv.rows(d, o).unwrap();
    }
}

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/sweep_default.toml");
    let mut sweep = load_sweep(&path).unwrap();
    let params: Vec<Params> = (1..=6).map(|k| sweep.base.resolve(k).unwrap()).collect();
    let outs: [Outputs; 6] = run_batch(&params, Precision::F64).try_into().unwrap();
    let mut g = c.benchmark_group("host");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(3));
    for n in env_list("CRASHSWEEP_BENCH_SIZES", "100000") {
        let n: u64 = n.parse().expect("size");
        sweep.file.sweep.n = n;
        g.throughput(Throughput::Elements(n));
        let d = draws(&sweep, n);
        let o = outputs_of(&d, &outs);
        g.bench_function(BenchmarkId::new("plan", n), |b| b.iter(|| draws(&sweep, n)));
        g.bench_function(BenchmarkId::new("resolve", n), |b| {
            b.iter(|| resolved(&sweep, &d))
        });
        g.bench_function(BenchmarkId::new("aggregate", n), |b| {
            b.iter(|| aggregate(&sweep, &d, &o))
        });
        g.bench_function(BenchmarkId::new("write scenarios.csv", n), |b| {
            b.iter(|| write(&sweep, &d, &o))
        });
        g.bench_function(BenchmarkId::new("plan, resolve, aggregate", n), |b| {
            b.iter(|| {
                let d = draws(&sweep, n);
                std::hint::black_box(resolved(&sweep, &d));
                let o = outputs_of(&d, &outs);
                std::hint::black_box(aggregate(&sweep, &d, &o));
            })
        });
        g.bench_function(BenchmarkId::new("all stages", n), |b| {
            b.iter(|| {
                let d = draws(&sweep, n);
                std::hint::black_box(resolved(&sweep, &d));
                let o = outputs_of(&d, &outs);
                std::hint::black_box(aggregate(&sweep, &d, &o));
                write(&sweep, &d, &o);
            })
        });
    }
    g.finish();
}

/// Each run's values: its case's outputs, each scaled by its own 1 + 1 % noise.
fn run_values(
    study: &LoadedSensitivity,
    runs: &[DesignRun],
    outs: &[Outputs; 6],
) -> Vec<Evaluated> {
    let sweep = study.sweep.as_ref().expect("the crash model");
    let model = sweep.model();
    let by_case: Vec<Vec<f64>> = outs
        .iter()
        .map(|o| model.values(&RowResult::Outputs(*o)))
        .collect();
    runs.par_iter()
        .enumerate()
        .map(|(i, r)| Evaluated {
            status: 0,
            values: by_case[(r.case - 1) as usize]
                .iter()
                .enumerate()
                .map(|(k, v)| v * (1.0 + 0.01 * uniform01(7, i as u64, k as u64)))
                .collect(),
        })
        .collect()
}

fn bench_sensitivity(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/sensitivity_default.toml");
    let study = load_sensitivity(&path).expect("the default sensitivity config loads");
    let base = &study.sweep.as_ref().expect("the crash model").base;
    let params: Vec<Params> = (1..=6).map(|k| base.resolve(k).unwrap()).collect();
    let outs: [Outputs; 6] = run_batch(&params, Precision::F64).try_into().unwrap();
    let mut g = c.benchmark_group("host sensitivity");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(100))
        .measurement_time(Duration::from_secs(3));
    for rows in env_list("CRASHSWEEP_BENCH_SENSITIVITY_ROWS", "1024") {
        let rows: u64 = rows.parse().expect("base rows");
        let runs = sobol_runs(&study, 0..rows);
        let n = runs.len() as u64;
        g.throughput(Throughput::Elements(n));
        let evals = run_values(&study, &runs, &outs);
        g.bench_function(BenchmarkId::new("plan", n), |b| {
            b.iter(|| sobol_runs(&study, 0..rows))
        });
        g.bench_function(BenchmarkId::new("estimators", n), |b| {
            b.iter(|| estimate(&study, &evals, rows))
        });
    }
    g.finish();
}

criterion_group!(benches, bench, bench_sensitivity);
criterion_main!(benches);
