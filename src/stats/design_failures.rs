//! Counting the design units (a Saltelli base row, a Morris trajectory) dropped because one of
//! their runs failed: the estimators need every run of a unit, so a unit with a failed run is
//! left out as a whole, counted by reason, never averaged in.

use crate::model::outputs::*;
use serde::{Deserialize, Serialize};

/// One run's status word and its output values (NaN where an output has no value).
#[derive(Debug, Clone, Copy)]
pub struct RunValues<'a> {
    pub status: u32,
    pub values: &'a [f64],
}

impl RunValues<'_> {
    pub fn failed(&self) -> bool {
        self.status != 0
    }
}

/// Units dropped, and the reasons their failed runs gave (a unit may count under several).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DesignFailures {
    pub units: u64,
    pub non_finite: u64,
    pub v0_not_converged: u64,
    pub energy_residual: u64,
    pub input_rejected: u64,
    #[serde(default)]
    pub step_cap: u64,
}

impl DesignFailures {
    /// Count the unit if any run failed; true when it did.
    pub fn check(&mut self, runs: &[RunValues]) -> bool {
        let status = runs.iter().fold(0, |s, r| s | r.status);
        if status == 0 {
            return false;
        }
        self.units += 1;
        self.non_finite += (status & STATUS_NAN != 0) as u64;
        self.v0_not_converged += (status & STATUS_V0_NOT_CONVERGED != 0) as u64;
        self.energy_residual += (status & STATUS_ENERGY_RESIDUAL != 0) as u64;
        self.input_rejected += (status & STATUS_INPUT_REJECTED != 0) as u64;
        self.step_cap += (status & STATUS_STEP_CAP != 0) as u64;
        true
    }

    pub fn merge(&mut self, o: &DesignFailures) {
        self.units += o.units;
        self.non_finite += o.non_finite;
        self.v0_not_converged += o.v0_not_converged;
        self.energy_residual += o.energy_residual;
        self.input_rejected += o.input_rejected;
        self.step_cap += o.step_cap;
    }
}
