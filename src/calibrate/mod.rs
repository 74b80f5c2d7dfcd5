//! Calibration: fit a model config's inputs to figures and measured curves by massively
//! parallel search. A config names the base model config, the parameters (any numeric key,
//! a list's scale factor or one breakpoint, with bounds in its valid range) and the targets
//! (scalars, differences, orderings, flags, curves rated by ISO/TS 18571 or L2); the search is
//! a global Sobol stage, then IPOP-CMA-ES within the box, every generation's candidates × cases
//! one batch through the evaluation seam; the files say what was fitted, how well, and which
//! parameters the targets pin (profiles, the covariance's correlations).
//!
//! One idea a file: `config` (the TOML schema), `load` (every check before a run), `space`
//! (unit coordinates), `targets` (residuals), `search` (the stages), `files` (the outputs).

pub mod config;
pub mod files;
pub mod load;
pub mod search;
pub mod space;
pub mod targets;

pub use load::{load_calibration, LoadedCalibration};
