//! Shared helpers of the integration tests.
#![allow(dead_code)]

use crashsweep::cpu::{self, Precision};
use crashsweep::io::config::{load_config, LoadedConfig};
use crashsweep::metrics::value;
use crashsweep::model::Outputs;
use std::path::Path;

pub fn paper_config(sets: &[&str]) -> LoadedConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_config(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/paper.toml")
            .as_path(),
        &sets,
    )
    .expect("paper config loads")
}

pub fn run(cfg: &LoadedConfig, case: u32, precision: Precision) -> Outputs {
    cpu::run_scenario(&cfg.resolve(case).expect("case resolves"), precision)
}

/// All six cases, in parallel.
pub fn run_six(cfg: &LoadedConfig, precision: Precision) -> Vec<Outputs> {
    let params: Vec<_> = (1..=6).map(|c| cfg.resolve(c).unwrap()).collect();
    cpu::run_batch(&params, precision)
}

pub fn num(o: &Outputs, name: &str) -> f64 {
    value(o, name)
        .num()
        .unwrap_or_else(|| panic!("{name} is missing"))
}

/// Relative difference with an absolute floor for values near zero.
pub fn rel_diff(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(floor)
}
