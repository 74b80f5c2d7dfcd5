//! The integrators side by side: the default sweep's scenarios per second with
//! `schedule.method = "rk4"` (the fixed schedule) and `"dp5"` (adaptive, as shipped: the
//! Bogacki–Shampine pair before contact), and `"dp5-all"` (Dormand–Prince throughout,
//! `schedule.precrash_pair = "dp5"`), on each backend, in one run, and the right-hand sides per
//! scenario each takes (printed, from the same scenarios' outputs).
//!
//! CRASHSWEEP_BENCH_BACKENDS (cpu, gpu), CRASHSWEEP_BENCH_METHODS (rk4, dp5, dp5-all) and
//! CRASHSWEEP_BENCH_N (scenarios per iteration per backend, default "gpu=1000,cpu=200") pick
//! the grid.

mod common;
use common::{env_list, open_runner};
use crashsweep::config::schema::{Method, PrecrashPair};
use crashsweep::stats::aggregate::aggregate_sweep;
use crashsweep::sweep::config::{load_sweep, LoadedSweep};
use crashsweep::sweep::run::Shard;
use crashsweep::sweep::verify_inputs;
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use std::path::Path;
use std::time::{Duration, Instant};

/// Set the integrator (and the adaptive one's pair before contact) in the config and in the
/// table the runs' identity is taken from.
fn with_method(sweep: &mut LoadedSweep, method: Method, pair: PrecrashPair) {
    let s = &mut sweep.base.config.schedule;
    s.method = method;
    s.precrash_pair = pair;
    // The config's own names for them (serde), not a second spelling here.
    let table = sweep
        .base_table
        .get_mut("schedule")
        .and_then(|s| s.as_table_mut())
        .expect("[schedule]");
    table.insert(
        "method".into(),
        toml::Value::try_from(method).expect("method"),
    );
    table.insert(
        "precrash_pair".into(),
        toml::Value::try_from(pair).expect("pair"),
    );
}

fn scenarios_for(backend: &str) -> u64 {
    let spec = std::env::var("CRASHSWEEP_BENCH_N").unwrap_or_else(|_| "gpu=1000,cpu=200".into());
    spec.split(',')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| k.trim() == backend)
        .and_then(|(_, v)| v.trim().parse().ok())
        .unwrap_or(200)
}

fn bench(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/sweep_default.toml");
    let backends = env_list("CRASHSWEEP_BENCH_BACKENDS", "gpu,cpu");
    let methods = env_list("CRASHSWEEP_BENCH_METHODS", "rk4,dp5,dp5-all");
    let mut g = c.benchmark_group("solver");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1));
    for b in &backends {
        let Some(mut runner) = open_runner("solver", b.as_str()) else {
            continue;
        };
        let n = scenarios_for(b);
        for m in &methods {
            let (method, pair) = match m.as_str() {
                "rk4" => (Method::Rk4, PrecrashPair::Bs3),
                "dp5" => (Method::Dp5, PrecrashPair::Bs3),
                "dp5-all" => (Method::Dp5, PrecrashPair::Dp5),
                other => panic!("CRASHSWEEP_BENCH_METHODS: {other}: rk4, dp5 or dp5-all"),
            };
            let mut sweep = load_sweep(&path).unwrap();
            sweep.file.sweep.n = n;
            with_method(&mut sweep, method, pair);
            // Right-hand sides per scenario over 120 scenarios of the default ranges.
            let cases: Vec<u32> = (1..=6).collect();
            let params: Vec<_> = verify_inputs(7, 120, &cases)
                .iter()
                .map(|s| s.resolve(&sweep.base).expect("resolve"))
                .collect();
            let outs = runner.run(&params, 0, &mut |_| {}).expect("run").outputs;
            let mean = |f: &dyn Fn(&crashsweep::model::Outputs) -> u32| {
                outs.iter().map(|o| f(o) as f64).sum::<f64>() / outs.len() as f64
            };
            eprintln!(
                "solver bench {} {m}: per scenario {:.0} accepted steps, {:.1} rejected, {:.0} right-hand sides, {} failed of {}",
                runner.describe(),
                mean(&|o| o.steps),
                mean(&|o| o.steps_rejected),
                mean(&|o| o.rhs_evals),
                outs.iter().filter(|o| o.failed()).count(),
                outs.len()
            );
            g.throughput(Throughput::Elements(n));
            g.bench_function(
                BenchmarkId::new(format!("{} {m}", runner.describe()), n),
                |bch| {
                    bch.iter_custom(|iters| {
                        let t = Instant::now();
                        for _ in 0..iters {
                            let agg =
                                aggregate_sweep(&sweep, &mut runner, Shard::WHOLE).expect("sweep");
                            std::hint::black_box(agg);
                        }
                        t.elapsed()
                    })
                },
            );
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
