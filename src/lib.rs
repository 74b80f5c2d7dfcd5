//! crashsweep: full-frontal vehicle-to-barrier crash scenarios (vehicle dynamics/crash model with
//! VDCS and an extendable bumper), integrated in parallel, turned into injury-risk statistics.
//!
//! Layers, top-down: `model` (physics, no I/O) ← `cpu` (integrate batches) ← `io` (config, CSV)
//! ← the `crashsweep` binary.

pub mod backend;
pub mod config;
pub mod cpu;
pub mod error;
pub mod gpu;
pub mod io;
pub mod metrics;
pub mod model;
pub mod stats;
pub mod sweep;
