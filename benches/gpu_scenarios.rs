//! Scenarios per second of the whole model, CPU f64, CPU f32 and GPU, at N = 1,000, 10,000 and
//! 100,000 random scenarios (MODEL.md section 7's ranges, all six cases), with `iter_custom`
//! timing whole batches. Pipelines and buffers are built once, outside the timing.
//!
//! One sample is one batch of N, so N = 100,000 on a small CPU takes a while: pick the grid
//! with CRASHSWEEP_BENCH_SIZES=1000,10000 and CRASHSWEEP_BENCH_BACKENDS=cpu-f64,cpu-f32,gpu.
//!
//! `gpu-unordered` runs the same engine with the batch laid out as drawn instead of by
//! `gpu::order::lane_order` (`RunOptions::lane_order = false`): name it beside `gpu`
//! (CRASHSWEEP_BENCH_BACKENDS=gpu,gpu-unordered,gpu,gpu-unordered) to see what the ordering
//! gains, the two alternated in one run.

mod common;
use common::{env_list, open_runner};
use crashsweep::config::load_config;
use crashsweep::cpu::{run_batch, Precision};
use crashsweep::model::Params;
use crashsweep::sweep::verify_inputs;
use criterion::{
    criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode, Throughput,
};
use std::path::Path;
use std::time::{Duration, Instant};

fn scenarios(n: usize) -> Vec<Params> {
    let cfg = load_config(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper.toml"),
        &[],
    )
    .unwrap();
    verify_inputs(2024, n, &[1, 2, 3, 4, 5, 6])
        .iter()
        .map(|s| s.resolve(&cfg).unwrap())
        .collect()
}

fn bench(c: &mut Criterion) {
    let sizes: Vec<usize> = env_list("CRASHSWEEP_BENCH_SIZES", "1000,10000,100000")
        .iter()
        .map(|s| s.parse().expect("size"))
        .collect();
    let backends = env_list("CRASHSWEEP_BENCH_BACKENDS", "cpu-f64,cpu-f32,gpu");
    let mut engine = if backends.iter().any(|b| b.starts_with("gpu")) {
        open_runner("gpu", "gpu")
    } else {
        None
    };
    eprintln!("cpu bench: {} rayon threads", rayon::current_num_threads());
    let mut g = c.benchmark_group("scenarios");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(1));
    for &n in &sizes {
        let params = scenarios(n);
        g.throughput(Throughput::Elements(n as u64));
        for b in &backends {
            match b.as_str() {
                "cpu-f64" | "cpu-f32" => {
                    let prec = if b == "cpu-f64" {
                        Precision::F64
                    } else {
                        Precision::F32
                    };
                    g.bench_with_input(BenchmarkId::new(b.as_str(), n), &params, |bch, ps| {
                        bch.iter_custom(|iters| {
                            let t = Instant::now();
                            for _ in 0..iters {
                                std::hint::black_box(run_batch(ps, prec));
                            }
                            t.elapsed()
                        })
                    });
                }
                "gpu" | "gpu-unordered" => {
                    if let Some(e) = engine.as_mut() {
                        let ordered = b == "gpu";
                        e.gpu_options_mut().expect("a gpu runner").lane_order = ordered;
                        let name = if ordered {
                            e.describe()
                        } else {
                            format!("{} unordered", e.describe())
                        };
                        g.bench_with_input(BenchmarkId::new(name, n), &params, |bch, ps| {
                            bch.iter_custom(|iters| {
                                let t = Instant::now();
                                for _ in 0..iters {
                                    std::hint::black_box(
                                        e.run(ps, 0, &mut |_| {}).expect("gpu run").outputs,
                                    );
                                }
                                t.elapsed()
                            })
                        });
                    }
                }
                other => panic!("unknown bench backend {other}"),
            }
        }
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
