//! Sensitivity analyses beside the sweeps: their configs (`config`, checked per method in
//! `checks`), the designs (Saltelli's for Sobol indices, Morris trajectories, full-factorial
//! grids) and their runs through the evaluation seam (`runs`). The estimators are in `stats`,
//! the files in `io`, the job in `jobs`.

pub mod checks;
pub mod config;
pub mod flag_rules;
pub mod grid;
pub mod morris;
pub mod runs;
pub mod saltelli;
