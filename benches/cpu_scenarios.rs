//! CPU path throughput: full-model scenarios per second (rayon over all cores), f64 and f32,
//! on the paper's six cases. Criterion reports it as elements/s = scenarios/s.

use crashsweep::config::load_config;
use crashsweep::cpu::{run_batch, Precision};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use std::path::Path;
use std::time::Duration;

fn six_cases_repeated(times: usize) -> Vec<crashsweep::model::Params> {
    let cfg = load_config(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper.toml"),
        &[],
    )
    .unwrap();
    let six: Vec<_> = (1..=6).map(|c| cfg.resolve(c).unwrap()).collect();
    six.iter().cycle().take(6 * times).copied().collect()
}

fn cpu_scenarios(c: &mut Criterion) {
    let batch = six_cases_repeated(4);
    let mut g = c.benchmark_group("cpu_full_model_six_cases");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(batch.len() as u64));
    eprintln!(
        "cpu bench: {} scenarios per iteration on {} rayon threads",
        batch.len(),
        rayon::current_num_threads()
    );
    for (name, precision) in [("f64", Precision::F64), ("f32", Precision::F32)] {
        g.bench_with_input(BenchmarkId::from_parameter(name), &precision, |b, &p| {
            b.iter(|| run_batch(&batch, p))
        });
    }
    g.finish();
}

criterion_group!(benches, cpu_scenarios);
criterion_main!(benches);
