//! What a model of the seam is: the inputs it accepts, the output columns it gives, and the
//! evaluation of rows of inputs on a backend, with time histories of chosen rows.

use crate::backend::Runner;
use crate::catalogue::history::History;
use crate::error::InputError;
use crate::gpu::GpuError;
use crate::model::outputs::STATUS_INPUT_REJECTED;
use crate::model::Outputs;

/// One row of inputs: its index (a scenario's or a design run's, naming it in errors), the
/// VDCS case (crash model; unused by the analytic models) and one value per input of the
/// model, in the model's input order.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub index: u64,
    pub case: u32,
    pub values: Vec<f64>,
}

/// One input a model accepts: its name (a first-class input or a dotted config key for the
/// crash model), valid range and unit.
#[derive(Debug, Clone, PartialEq)]
pub struct InputSpec {
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    pub unit: &'static str,
}

/// One output column: its name and unit.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputSpec {
    pub name: String,
    pub unit: String,
}

/// What one row gave.
// Outputs, the large variant, is the usual one: boxing it would allocate once per row.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum RowResult {
    /// The crash model's integrated outputs (their `status` says whether it failed).
    Outputs(Outputs),
    /// An analytic model's output columns.
    Values(Vec<f64>),
    /// The row's inputs were refused (say, a draw outside its key's range): not evaluated.
    Rejected(InputError),
}

impl RowResult {
    /// The crash model's outputs of the row, or why it was refused.
    pub fn outputs(self) -> Result<Outputs, InputError> {
        match self {
            RowResult::Outputs(o) => Ok(o),
            RowResult::Rejected(e) => Err(e),
            RowResult::Values(_) => unreachable!("the crash model integrates"),
        }
    }

    /// 0 for a good row; the status bits of a failed one.
    pub fn status(&self) -> u32 {
        match self {
            RowResult::Outputs(o) => o.status,
            RowResult::Values(_) => 0,
            RowResult::Rejected(_) => STATUS_INPUT_REJECTED,
        }
    }
}

/// Which rows' time histories an evaluation records (indices into its rows), and the memory
/// one backend call may spend on them (`HISTORY_BUDGET_BYTES` unless said otherwise).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Histories {
    pub rows: Vec<usize>,
    pub budget_bytes: usize,
}

impl Histories {
    pub const NONE: Histories = Histories {
        rows: Vec::new(),
        budget_bytes: HISTORY_BUDGET_BYTES,
    };

    /// The histories of these rows, within the default budget.
    pub fn of(rows: impl IntoIterator<Item = usize>) -> Self {
        Histories {
            rows: rows.into_iter().collect(),
            budget_bytes: HISTORY_BUDGET_BYTES,
        }
    }

    /// The same rows within another budget per backend call.
    pub fn within(self, budget_bytes: usize) -> Self {
        Histories {
            budget_bytes,
            ..self
        }
    }
}

/// Device and host memory one backend call may spend on histories: the requested rows are
/// integrated in groups whose histories (at f64, the host's width; the GPU's f32 rows are half)
/// fit in it, so any number of rows can ask for one. 256 MiB holds about 280 paper-length
/// histories (3,001 rows of 40 channels) per call.
pub const HISTORY_BUDGET_BYTES: usize = 256 << 20;

/// The histories an evaluation recorded, as (row, history) in row order.
pub type Recorded = Vec<(usize, History)>;

/// Results of an evaluation: one per row, in row order, and the histories asked for (a refused
/// row has none).
pub struct Evaluation {
    pub results: Vec<RowResult>,
    pub histories: Recorded,
}

impl Evaluation {
    /// The crash model's outputs, one per row; the first refused row refuses them all (for the
    /// jobs whose rows must all run: the paper cases, verify's and the accuracy gate's sets).
    pub fn outputs(self) -> Result<(Vec<Outputs>, Recorded), InputError> {
        let outputs = self
            .results
            .into_iter()
            .map(RowResult::outputs)
            .collect::<Result<Vec<_>, _>>()?;
        Ok((outputs, self.histories))
    }
}

/// What stops an evaluation (a refused row does not: it is a `RowResult::Rejected`).
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error(transparent)]
    Backend(#[from] GpuError),
    #[error("the crash model needs a backend to integrate on")]
    NoBackend,
}

impl From<EvalError> for crate::error::AppError {
    fn from(e: EvalError) -> Self {
        match e {
            EvalError::Backend(g) => g.into(),
            EvalError::NoBackend => crate::error::AppError::Runtime(e.to_string()),
        }
    }
}

/// A model of the seam.
pub trait Model: Sync {
    /// The inputs a row's values are, in order.
    fn inputs(&self) -> Vec<InputSpec>;
    /// The output columns `values` gives, in order.
    fn outputs(&self) -> Vec<OutputSpec>;
    /// Evaluate `rows` (on `backend` where the model integrates), with the histories of
    /// `histories.rows`; `progress(done)` in rows, fractional while a batch runs.
    fn evaluate(
        &self,
        backend: Option<&mut Runner>,
        rows: &[Row],
        histories: &Histories,
        progress: &mut dyn FnMut(f64),
    ) -> Result<Evaluation, EvalError>;
    /// One row's output columns (NaN: no value, as for a refused row).
    fn values(&self, r: &RowResult) -> Vec<f64>;
}
