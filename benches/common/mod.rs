//! What the benchmarks share.
#![allow(dead_code)] // each benchmark uses some of these

/// A comma-separated list from the environment (CRASHSWEEP_BENCH_SIZES, ..._BACKENDS), or the
/// default.
pub fn env_list(key: &str, default: &str) -> Vec<String> {
    std::env::var(key)
        .unwrap_or_else(|_| default.into())
        .split(',')
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

/// The runner a benchmark's backend name (`cpu`, `gpu`) asks for, or `None` with a SKIP line
/// naming the benchmark when it cannot open.
pub fn open_runner(bench: &str, backend: &str) -> Option<crashsweep::backend::Runner> {
    use crashsweep::backend::{BackendChoice, BackendSpec, Runner};
    let choice = if backend == "gpu" {
        BackendChoice::Gpu
    } else {
        BackendChoice::Cpu
    };
    match Runner::open(&BackendSpec {
        choice,
        adapter: std::env::var("CRASHSWEEP_ADAPTER").ok(),
        ..Default::default()
    }) {
        Ok((r, _)) => {
            eprintln!("{bench} bench backend: {}", r.describe());
            Some(r)
        }
        Err(e) => {
            eprintln!("SKIP {bench} bench {backend}: {e}");
            None
        }
    }
}
