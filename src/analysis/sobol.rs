//! Sobol indices as an analysis: Saltelli's design (base rows, SALib's run order), folded row
//! by row into each group's exact sums and bootstrap (`stats::sobol_analysis`), finalised into
//! sobol.csv, sobol2.csv (second order) and convergence.csv.

use super::run::run_values;
use super::state::{
    check_groups, dropping_counts, dropping_totals, DesignMeta, DesignState, DesignStateRef,
    Dropping,
};
use super::{Analysis, Estimates};
use crate::io::sensitivity_files::{convergence_csv, sobol2_csv, sobol_csv};
use crate::sensitivity::config::{LoadedSensitivity, Settings};
use crate::sensitivity::runs::{sobol_runs, DesignRun, Evaluated};
use crate::stats::sobol_analysis::{shift_of, SobolGroup};
use crate::stats::sobol_indices::TermLayout;
use std::ops::Range;

pub struct SobolAnalysis<'a> {
    study: &'a LoadedSensitivity,
    layout: TermLayout,
    outputs: usize,
    resamples: usize,
    /// Runs per base row per group.
    per_row: usize,
}

impl<'a> SobolAnalysis<'a> {
    pub fn new(study: &'a LoadedSensitivity, meta: &DesignMeta) -> Self {
        let Settings::Sobol {
            second_order,
            resamples,
            ..
        } = study.settings
        else {
            unreachable!("a sobol design")
        };
        Self {
            study,
            layout: TermLayout::new(study.factors.len(), second_order),
            outputs: meta.outputs.len(),
            resamples: resamples as usize,
            per_row: study.runs_per_unit() as usize,
        }
    }
}

impl Analysis for SobolAnalysis<'_> {
    type Estimates = Vec<SobolGroup>;

    fn units_per_chunk(&self, chunk_runs: u64) -> u64 {
        (chunk_runs / (self.per_row as u64 * self.study.groups.len() as u64)).max(1)
    }

    fn runs(&self, units: Range<u64>) -> Vec<DesignRun> {
        sobol_runs(self.study, units)
    }

    fn start_units(&self) -> Range<u64> {
        0..1
    }

    fn start(&self, first: &[Evaluated]) -> Vec<SobolGroup> {
        assert_eq!(first.len(), self.per_row * self.study.groups.len());
        let values = run_values(first);
        self.study
            .groups
            .iter()
            .zip(values.chunks(self.per_row))
            .map(|(g, row)| {
                SobolGroup::new(
                    &g.name,
                    self.layout,
                    self.study.seed,
                    self.resamples,
                    shift_of(row, self.outputs),
                )
            })
            .collect()
    }

    fn fold(
        &self,
        groups: &mut Vec<SobolGroup>,
        runs: &[DesignRun],
        evals: &[Evaluated],
        folded: &mut dyn FnMut(usize),
    ) {
        let values = run_values(evals);
        let per_row = self.per_row;
        let rows = runs.len() / (per_row * groups.len());
        let start = runs[0].unit;
        for (g, group) in groups.iter_mut().enumerate() {
            for k in 0..rows {
                let at = (g * rows + k) * per_row;
                group.add_row(start + k as u64, &values[at..at + per_row]);
                folded(at + per_row);
            }
        }
    }
}

impl Estimates for Vec<SobolGroup> {
    fn as_state(&self) -> DesignStateRef<'_> {
        DesignStateRef::Sobol(self)
    }

    fn from_state(state: DesignState) -> Option<Self> {
        match state {
            DesignState::Sobol(e) => Some(e),
            _ => None,
        }
    }

    fn finalise(&mut self) {
        self.iter_mut().for_each(SobolGroup::finish);
    }

    fn merge(&mut self, other: &Self) {
        self.iter_mut().zip(other).for_each(|(a, b)| a.merge(b));
    }

    fn check(&self, meta: &DesignMeta, units: Range<u64>) -> Result<(), String> {
        check_groups(meta, self.len())?;
        for (g, name) in self.iter().zip(&meta.groups) {
            g.check(
                name,
                meta.parameters.len(),
                meta.outputs.len(),
                units.end - units.start,
                meta.seed,
                meta.resamples as usize,
            )?;
        }
        Ok(())
    }

    fn files(&self, meta: &DesignMeta) -> Vec<(&'static str, String)> {
        let (outputs, params) = (&meta.outputs, &meta.parameters);
        let results: Vec<(String, Vec<_>)> = self
            .iter()
            .map(|g| (g.name.clone(), g.results(meta.confidence_level)))
            .collect();
        let mut files = vec![(
            "sobol.csv",
            sobol_csv(&results, outputs, params, &meta.flags),
        )];
        if self.first().is_some_and(|g| g.layout.second_order) {
            files.push(("sobol2.csv", sobol2_csv(&results, outputs, params)));
        }
        let convergence: Vec<(String, Vec<_>)> = self
            .iter()
            .map(|g| (g.name.clone(), g.convergence(meta.units)))
            .collect();
        files.push((
            "convergence.csv",
            convergence_csv(&convergence, outputs, params),
        ));
        files
    }

    fn units_and_failed(&self) -> (u64, u64) {
        dropping_totals(self.iter().map(dropping))
    }

    fn group_counts(&self) -> serde_json::Value {
        dropping_counts(self.iter().map(dropping))
    }
}

fn dropping(g: &SobolGroup) -> Dropping<'_> {
    (&g.name, g.rows, &g.dropped)
}
