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

/// Fold `rows` base rows of evaluated runs into a fresh group of the study's Sobol design, in
/// row order, then finish it (the bootstrap's last block flushed): what the sensitivity job
/// does with every chunk of runs.
pub fn estimate(
    study: &crashsweep::sensitivity::config::LoadedSensitivity,
    evals: &[crashsweep::sensitivity::runs::Evaluated],
    rows: u64,
) -> crashsweep::stats::sobol_analysis::SobolGroup {
    use crashsweep::sensitivity::config::Settings;
    use crashsweep::stats::design_failures::RunValues;
    use crashsweep::stats::sobol_analysis::{shift_of, SobolGroup};
    use crashsweep::stats::sobol_indices::TermLayout;
    let Settings::Sobol {
        second_order,
        resamples,
        ..
    } = study.settings
    else {
        panic!("the default config is a Sobol design")
    };
    let per = study.runs_per_unit() as usize;
    let row = |i: usize| -> Vec<RunValues> {
        evals[i * per..(i + 1) * per]
            .iter()
            .map(|e| RunValues {
                status: e.status,
                values: &e.values,
            })
            .collect()
    };
    let outputs = crashsweep::sensitivity::runs::output_names(study).len();
    let mut g = SobolGroup::new(
        "all",
        TermLayout::new(study.factors.len(), second_order),
        study.seed,
        resamples as usize,
        shift_of(&row(0), outputs),
    );
    for i in 0..rows as usize {
        g.add_row(i as u64, &row(i));
    }
    g.finish();
    g
}
