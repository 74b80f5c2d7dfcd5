//! The evaluation seam: rows of inputs in, outputs out, one pipeline. A model (the crash model,
//! or an analytic test function of the sensitivity literature) declares its inputs (names,
//! valid ranges, units) and its output columns, and evaluates rows of inputs in chunks on a
//! backend, with the time histories of any rows on request within a stated memory budget
//! (`model`). One driver overlaps producing a chunk (drawing and evaluating it) with folding
//! the previous one on its own thread, for every job (`pipeline`). Sweeps, sensitivity
//! designs, `verify`, calibration and the Python package (python/) go through it.
//!
//! The shape is ripgrep's Searcher/Sink split and diffrax's one `diffeqsolve`: the analyses
//! decide which rows, the seam evaluates them, a sink folds what comes back.

pub mod analytic;
pub mod crash;
pub mod inputs;
pub mod model;
pub mod pipeline;

pub use crash::CrashModel;
pub use model::{Evaluation, Histories, InputSpec, Model, OutputSpec, Row, RowResult};
