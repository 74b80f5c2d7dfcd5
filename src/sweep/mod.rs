//! Sweeps: their configs, the inputs' distributions, sampling plans, counter-based random
//! numbers, and running them through the evaluation seam.

pub mod config;
pub mod dist;
pub mod joe_kuo;
pub mod plan;
pub mod rng;
pub mod run;

pub use crate::eval::inputs::ScenarioInputs;

/// The group holding every scenario (sweep statistics) or the one analysis of a design.
pub const ALL_GROUP: &str = "all";

/// MODEL.md section 7's default ranges, uniform, all six cases: the scenarios `verify` draws.
pub fn verify_inputs(seed: u64, n: usize, cases: &[u32]) -> Vec<ScenarioInputs> {
    let u = |i: usize, s: u64| rng::uniform01(seed, i as u64, s);
    (0..n)
        .map(|i| ScenarioInputs {
            case: cases[i % cases.len()],
            impact_speed_kmh: 40.0 + 24.0 * u(i, 1),
            mass_kg: 1000.0 + 500.0 * u(i, 2),
            cg_height_m: 0.45 + 0.15 * u(i, 3),
            belt_total_stiffness_npm: 70_000.0 + 60_000.0 * u(i, 4),
        })
        .collect()
}
