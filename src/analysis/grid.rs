//! A full-factorial grid as an analysis: every point and case run once, each run a formatted
//! grid.csv row (nothing is estimated; a failed run stays in its row with its status).

use super::state::{DesignMeta, DesignState, DesignStateRef};
use super::{Analysis, Estimates};
use crate::io::sensitivity_files::{grid_csv, grid_row};
use crate::sensitivity::config::LoadedSensitivity;
use crate::sensitivity::runs::{grid_runs, DesignRun, Evaluated};
use std::ops::Range;

pub struct GridAnalysis<'a> {
    study: &'a LoadedSensitivity,
    /// Cases per grid point.
    cases: usize,
    /// The output columns, for their cells' types.
    columns: Vec<crate::catalogue::Column>,
}

impl<'a> GridAnalysis<'a> {
    pub fn new(study: &'a LoadedSensitivity, meta: &DesignMeta) -> Self {
        Self {
            study,
            cases: meta.cases,
            columns: study
                .sweep
                .as_ref()
                .expect("grids run the crash model")
                .base
                .columns(),
        }
    }
}

/// grid.csv's rows, formatted, in index order.
pub type GridRows = Vec<Vec<String>>;

impl Analysis for GridAnalysis<'_> {
    type Estimates = GridRows;

    fn units_per_chunk(&self, chunk_runs: u64) -> u64 {
        chunk_runs
    }

    fn runs(&self, units: Range<u64>) -> Vec<DesignRun> {
        grid_runs(self.study, units)
    }

    fn start(&self, _first: &[Evaluated]) -> GridRows {
        Vec::new()
    }

    fn fold(
        &self,
        rows: &mut GridRows,
        runs: &[DesignRun],
        evals: &[Evaluated],
        folded: &mut dyn FnMut(usize),
    ) {
        for (r, e) in runs.iter().zip(evals) {
            rows.push(grid_row(r, e, self.cases, &self.columns));
        }
        folded(runs.len());
    }
}

/// A row's last cell is its status.
fn failed(row: &[String]) -> bool {
    row.last().is_some_and(|s| s != "ok")
}

impl Estimates for GridRows {
    fn as_state(&self) -> DesignStateRef<'_> {
        DesignStateRef::Grid(self)
    }

    fn from_state(state: DesignState) -> Option<Self> {
        match state {
            DesignState::Grid(e) => Some(e),
            _ => None,
        }
    }

    fn merge(&mut self, other: &Self) {
        self.extend(other.iter().cloned());
    }

    fn check(&self, meta: &DesignMeta, units: Range<u64>) -> Result<(), String> {
        let cells = 2 + meta.parameters.len() + meta.outputs.len() + 1;
        let runs = units.end - units.start;
        if self.len() as u64 != runs || self.iter().any(|r| r.len() != cells) {
            return Err(format!(
                "its grid rows are not the shard's {runs} runs of {cells} cells"
            ));
        }
        Ok(())
    }

    fn files(&self, meta: &DesignMeta) -> Vec<(&'static str, String)> {
        vec![("grid.csv", grid_csv(&meta.parameters, &meta.outputs, self))]
    }

    fn units_and_failed(&self) -> (u64, u64) {
        (
            self.len() as u64,
            self.iter().filter(|r| failed(r)).count() as u64,
        )
    }

    fn group_counts(&self) -> serde_json::Value {
        let failed = self.iter().filter(|r| failed(r)).count();
        let mut m = serde_json::Map::new();
        m.insert(
            crate::stats::ALL.into(),
            serde_json::json!({ "runs": self.len(), "failed": failed }),
        );
        m.into()
    }
}
