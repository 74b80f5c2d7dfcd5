//! Morris elementary effects as an analysis: the trajectories (drawn, or the most spread of
//! the candidates), folded trajectory by trajectory into each group's effects
//! (`stats::morris_effects`), finalised into morris.csv.

use super::run::run_values;
use super::state::{
    check_groups, dropping_counts, dropping_totals, DesignMeta, DesignState, DesignStateRef,
    Dropping,
};
use super::{Analysis, Estimates};
use crate::io::sensitivity_files::morris_csv;
use crate::sensitivity::config::{LoadedSensitivity, Settings};
use crate::sensitivity::morris::Trajectory;
use crate::sensitivity::runs::{morris_runs, DesignRun, Evaluated};
use crate::stats::morris_effects::MorrisGroup;
use std::ops::Range;

pub struct MorrisAnalysis<'a> {
    study: &'a LoadedSensitivity,
    /// The whole design's trajectories (a shard runs some of them).
    trajectories: Vec<Trajectory>,
    outputs: usize,
}

impl<'a> MorrisAnalysis<'a> {
    pub fn new(study: &'a LoadedSensitivity, meta: &DesignMeta) -> Self {
        let Settings::Morris {
            trajectories,
            levels,
            optimal_from,
            ..
        } = study.settings
        else {
            unreachable!("a morris design")
        };
        Self {
            study,
            trajectories: crate::sensitivity::morris::design(
                study.seed,
                trajectories,
                study.factors.len(),
                levels,
                optimal_from,
            ),
            outputs: meta.outputs.len(),
        }
    }

    /// Points per trajectory.
    fn per(&self) -> usize {
        self.study.factors.len() + 1
    }
}

impl Analysis for MorrisAnalysis<'_> {
    type Estimates = Vec<MorrisGroup>;

    fn units_per_chunk(&self, chunk_runs: u64) -> u64 {
        (chunk_runs / (self.per() as u64 * self.study.groups.len() as u64)).max(1)
    }

    fn runs(&self, units: Range<u64>) -> Vec<DesignRun> {
        let chunk: Vec<(u64, Trajectory)> = units
            .map(|t| (t, self.trajectories[t as usize].clone()))
            .collect();
        morris_runs(self.study, &chunk)
    }

    fn start(&self, _first: &[Evaluated]) -> Vec<MorrisGroup> {
        self.study
            .groups
            .iter()
            .map(|g| MorrisGroup::new(&g.name, self.study.factors.len(), self.outputs))
            .collect()
    }

    fn fold(
        &self,
        groups: &mut Vec<MorrisGroup>,
        runs: &[DesignRun],
        evals: &[Evaluated],
        folded: &mut dyn FnMut(usize),
    ) {
        let values = run_values(evals);
        let per = self.per();
        let count = runs.len() / (per * groups.len());
        for (g, group) in groups.iter_mut().enumerate() {
            for k in 0..count {
                let at = (g * count + k) * per;
                let t = runs[at].unit;
                group.add_trajectory(
                    t,
                    &values[at..at + per],
                    &self.trajectories[t as usize].steps,
                );
                folded(at + per);
            }
        }
    }
}

impl Estimates for Vec<MorrisGroup> {
    fn as_state(&self) -> DesignStateRef<'_> {
        DesignStateRef::Morris(self)
    }

    fn from_state(state: DesignState) -> Option<Self> {
        match state {
            DesignState::Morris(e) => Some(e),
            _ => None,
        }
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
                units.clone(),
            )?;
        }
        Ok(())
    }

    fn files(&self, meta: &DesignMeta) -> Vec<(&'static str, String)> {
        let stats: Vec<(String, Vec<_>)> = self
            .iter()
            .map(|g| {
                (
                    g.name.clone(),
                    g.results(meta.resamples as usize, meta.confidence_level, meta.seed),
                )
            })
            .collect();
        vec![(
            "morris.csv",
            morris_csv(&stats, &meta.outputs, &meta.parameters, &meta.flags),
        )]
    }

    fn units_and_failed(&self) -> (u64, u64) {
        dropping_totals(self.iter().map(dropping))
    }

    fn group_counts(&self) -> serde_json::Value {
        dropping_counts(self.iter().map(dropping))
    }
}

fn dropping(g: &MorrisGroup) -> Dropping<'_> {
    (&g.name, g.trajectories, &g.dropped)
}
