//! The integration tests, one binary (as ripgrep's `tests/tests.rs`): each module below was a
//! test binary of its own, and every one linked wgpu, naga and plotters at opt-level 3.
//! Run one module with `cargo test --release --test integration MODULE::`.

mod common;

mod accuracy;
mod calibrate;
mod cli;
mod cli_input;
mod cli_reference;
mod cmaes;
mod config_base;
mod config_keys;
mod cpu_features;
mod csv_readers;
mod deploy;
mod device_script;
mod edges;
mod eval;
mod fuzz;
mod gpu;
mod index_flags;
mod iso18571;
mod layers;
mod merge_integrity;
mod occupant;
mod oracles;
mod output_ownership;
mod paper_cases;
mod plot;
mod progress;
mod python_package;
mod resume;
mod sensitivity;
mod sensitivity_refusals;
mod slurm;
mod sobol_indices;
mod speed_solve;
mod sweep;
mod sweep_validation;
mod vehicle_units;
mod verify_rule;
mod wgsl_functions;
mod wgsl_layout;
mod wgsl_vocabulary;
