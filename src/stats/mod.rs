//! Statistics of sweeps: exact mergeable sums, a quantile sketch with a stated error, the
//! per-group aggregates, binomial intervals, and ISO/TS 18571 curve ratings.

pub mod aggregate;
pub mod agreement;
pub mod bootstrap;
pub mod compact_sum;
pub mod design_failures;
pub mod exact_sum;
pub mod index_flags;
pub mod interval;
pub mod iso18571;
pub mod morris_effects;
pub mod sketch;
pub mod sobol_analysis;
pub mod sobol_indices;

pub use aggregate::{SweepAgg, ALL};
