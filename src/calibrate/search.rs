//! The search: the base config, a global stage (a scrambled Sobol set over the unit box),
//! IPOP-CMA-ES from the best of those within the box (bounds as pycma handles them), and the
//! objective profiled along each parameter through the optimum. Every batch, a generation's
//! candidates × the cases the targets read, is one call of the evaluation seam; a candidate
//! whose scenario fails or is refused scores `FAILED_OBJECTIVE` and is counted.

use super::load::LoadedCalibration;
use super::targets::TargetValue;
use crate::analysis::bounds::Bound;
use crate::analysis::cmaes::{search, Generation, Ipop};
use crate::backend::Runner;
use crate::catalogue::history::History;
use crate::catalogue::status_name;
use crate::eval::model::EvalError;
use crate::eval::{CrashModel, Histories, Model, Row, RowResult};
use crate::model::Outputs;
use crate::sweep::plan::Plan;
use rayon::prelude::*;

/// The objective of a candidate whose scenario failed or was refused: above any candidate
/// that ran (ten tolerances off on a thousand targets is 1e5), so CMA-ES ranks it last.
pub const FAILED_OBJECTIVE: f64 = 1e9;

/// The global stage's candidates go to the backend this many at a time.
pub const GLOBAL_BATCH: usize = 512;

/// Where a candidate came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The base config's own values.
    Base,
    Global,
    CmaEs,
    Profile,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Base => "base",
            Stage::Global => "global",
            Stage::CmaEs => "cmaes",
            Stage::Profile => "profile",
        }
    }
}

/// Whether a candidate's scenarios ran.
#[derive(Debug, Clone, PartialEq)]
pub enum CandidateStatus {
    Ok,
    /// A case's scenario failed numerically: its case and status word.
    Failed {
        case: u32,
        status: String,
    },
    /// A case's inputs were refused (a table rule such as increasing breakpoints).
    Rejected {
        case: u32,
        reason: String,
    },
}

impl CandidateStatus {
    pub fn text(&self) -> String {
        match self {
            CandidateStatus::Ok => "ok".into(),
            CandidateStatus::Failed { case, status } => format!("failed_case{case}:{status}"),
            CandidateStatus::Rejected { case, .. } => format!("rejected_case{case}"),
        }
    }
}

/// One evaluated candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Its number in evaluation order, from 0 (the base).
    pub index: u64,
    pub stage: Stage,
    /// 0 for the base and the global stage; CMA-ES generations from 1 over every run; the
    /// profiles one past the last.
    pub generation: u64,
    /// The IPOP run (CMA-ES only).
    pub run: Option<u32>,
    /// The profiled parameter (profiles only).
    pub profiled: Option<usize>,
    pub values: Vec<f64>,
    pub objective: f64,
    pub targets: Vec<TargetValue>,
    pub status: CandidateStatus,
}

/// A candidate's outputs per case (in `LoadedCalibration::cases` order) and the histories of
/// the cases curve targets read.
pub struct CaseRuns {
    pub outputs: Vec<Option<Outputs>>,
    pub histories: Vec<Option<History>>,
}

/// Evaluates candidates through the seam.
pub struct Evaluator<'a> {
    pub cal: &'a LoadedCalibration,
    pub model: CrashModel<'a>,
    /// Cases (indices into `cal.cases`) whose histories a curve target reads.
    curve_cases: Vec<usize>,
    /// The base config's columns by name, for the targets' metrics.
    columns: Vec<crate::catalogue::Column>,
}

impl<'a> Evaluator<'a> {
    pub fn new(cal: &'a LoadedCalibration) -> Result<Self, crate::error::InputError> {
        let names = cal.space.names();
        let model = CrashModel::new(&cal.source, &cal.base, Some(&cal.base_table), names)?;
        let curve_cases = cal
            .cases
            .iter()
            .enumerate()
            .filter(|(_, c)| {
                cal.targets
                    .iter()
                    .any(|t| t.curve.is_some() && t.spec.cases() == [**c])
            })
            .map(|(j, _)| j)
            .collect();
        Ok(Evaluator {
            cal,
            model,
            curve_cases,
            columns: cal.base.columns(),
        })
    }

    /// Evaluate candidates (parameter values each) in one backend call; `histories`: keep
    /// every case's history (for the files), not only those the curve targets read.
    pub fn evaluate(
        &self,
        runner: &mut Runner,
        first_index: u64,
        candidates: &[Vec<f64>],
        histories: bool,
    ) -> Result<Vec<(Candidate, CaseRuns)>, EvalError> {
        let cases = &self.cal.cases;
        let nc = cases.len();
        let mut rows = Vec::with_capacity(candidates.len() * nc);
        let mut wanted = Vec::new();
        for (k, values) in candidates.iter().enumerate() {
            for (j, &case) in cases.iter().enumerate() {
                if histories || self.curve_cases.contains(&j) {
                    wanted.push(rows.len());
                }
                rows.push(Row {
                    index: (first_index + k as u64) * nc as u64 + j as u64,
                    case,
                    values: values.clone(),
                });
            }
        }
        let evaluation =
            self.model
                .evaluate(Some(runner), &rows, &Histories::of(wanted), &mut |_| {})?;
        let mut recorded = evaluation.histories.into_iter().peekable();
        let mut results = evaluation.results.into_iter();
        let mut out = Vec::with_capacity(candidates.len());
        for (k, values) in candidates.iter().enumerate() {
            let mut status = CandidateStatus::Ok;
            let mut runs = CaseRuns {
                outputs: Vec::with_capacity(nc),
                histories: Vec::with_capacity(nc),
            };
            for (j, &case) in cases.iter().enumerate() {
                let row = k * nc + j;
                let history = match recorded.peek() {
                    Some((r, _)) if *r == row => recorded.next().map(|(_, h)| h),
                    _ => None,
                };
                runs.histories.push(history);
                match results.next().expect("one result per row") {
                    RowResult::Outputs(o) => {
                        if o.status != 0 && status == CandidateStatus::Ok {
                            status = CandidateStatus::Failed {
                                case,
                                status: status_name(o.status),
                            };
                        }
                        runs.outputs.push(Some(o));
                    }
                    RowResult::Rejected(e) => {
                        if !matches!(status, CandidateStatus::Rejected { .. }) {
                            status = CandidateStatus::Rejected {
                                case,
                                reason: e.to_string(),
                            };
                        }
                        runs.outputs.push(None);
                    }
                    RowResult::Values(_) => unreachable!("the crash model integrates"),
                }
            }
            out.push((values, status, runs));
        }
        // The targets in parallel: a curve's ISO/TS 18571 rating (a time-warped distance over
        // thousands of samples) costs as much as a scenario.
        let targets: Vec<Vec<TargetValue>> = out
            .par_iter()
            .map(|(_, _, runs)| self.targets(runs))
            .collect();
        let mut done = Vec::with_capacity(out.len());
        for (k, ((values, status, runs), targets)) in out.into_iter().zip(targets).enumerate() {
            let objective: f64 = if status == CandidateStatus::Ok {
                self.cal
                    .targets
                    .iter()
                    .zip(&targets)
                    .map(|(t, v)| v.cost(t.weight))
                    .sum()
            } else {
                FAILED_OBJECTIVE
            };
            // Never a NaN into CMA-ES's ranking (a residual is finite by construction).
            let objective = if objective.is_finite() {
                objective
            } else {
                FAILED_OBJECTIVE
            };
            let candidate = Candidate {
                index: first_index + k as u64,
                stage: Stage::Global,
                generation: 0,
                run: None,
                profiled: None,
                values: values.clone(),
                objective,
                targets,
                status,
            };
            done.push((candidate, runs));
        }
        Ok(done)
    }

    /// Every target's value for one candidate's runs.
    pub fn targets(&self, runs: &CaseRuns) -> Vec<TargetValue> {
        let cases = &self.cal.cases;
        let at = |case: u32| cases.iter().position(|c| *c == case);
        let metric = |case: u32, name: &str| -> Option<f64> {
            let o = runs.outputs[at(case)?].as_ref()?;
            let column = self.columns.iter().find(|c| c.name == name)?;
            column.get(o).num()
        };
        let history = |case: u32| -> Option<&History> { runs.histories[at(case)?].as_ref() };
        self.cal
            .targets
            .iter()
            .map(|t| t.evaluate(&metric, &history))
            .collect()
    }
}

/// What the search found.
pub struct Searched {
    /// Every candidate, in evaluation order (the base first).
    pub candidates: Vec<Candidate>,
    /// Index of the best candidate that ran (the base if none did better).
    pub best: usize,
    /// CMA-ES's final correlations and standard deviations (unit coordinates) of the run
    /// that found its best; IPOP runs made.
    pub correlations: Vec<Vec<f64>>,
    pub std_devs: Vec<f64>,
    pub runs: u32,
}

/// How far the search has come, after each batch.
pub struct SearchProgress<'a> {
    pub evaluations: u64,
    pub budget: u64,
    pub stage: Stage,
    pub best: &'a Candidate,
}

/// The candidates so far and the best that ran.
struct Record {
    all: Vec<Candidate>,
    best: usize,
    /// Candidates of the search proper (global stage and CMA-ES: what the budget counts).
    evaluations: u64,
}

impl Record {
    fn push(&mut self, cand: Candidate) {
        self.evaluations += matches!(cand.stage, Stage::Global | Stage::CmaEs) as u64;
        self.all.push(cand);
        let i = self.all.len() - 1;
        let (new, old) = (&self.all[i], &self.all[self.best]);
        if new.status == CandidateStatus::Ok
            && (old.status != CandidateStatus::Ok || new.objective < old.objective)
        {
            self.best = i;
        }
    }

    /// The best candidate's unit coordinates, clamped into the box.
    fn best_unit(&self, space: &super::space::Space) -> Vec<f64> {
        space
            .parameters
            .iter()
            .zip(&self.all[self.best].values)
            .map(|(p, v)| {
                // A base outside a log scale's domain has no coordinate: the box's centre.
                let u = p.unit(*v);
                if u.is_finite() {
                    u.clamp(0.0, 1.0)
                } else {
                    0.5
                }
            })
            .collect()
    }
}

/// Evaluate one batch of unit points, tag and record each candidate, tell `progress`; the
/// objectives in order.
fn batch(
    ev: &Evaluator,
    runner: &mut Runner,
    rec: &mut Record,
    units: &[Vec<f64>],
    tag: &dyn Fn(&mut Candidate, usize),
    progress: &mut dyn FnMut(&SearchProgress),
) -> Result<Vec<f64>, EvalError> {
    let cal = ev.cal;
    let values: Vec<Vec<f64>> = units.iter().map(|u| cal.space.values(u)).collect();
    let done = ev.evaluate(runner, rec.all.len() as u64, &values, false)?;
    let mut objectives = Vec::with_capacity(done.len());
    for (k, (mut cand, _)) in done.into_iter().enumerate() {
        tag(&mut cand, k);
        objectives.push(cand.objective);
        rec.push(cand);
    }
    progress(&SearchProgress {
        evaluations: rec.evaluations,
        budget: cal.file.calibration.budget,
        stage: rec.all[rec.all.len() - 1].stage,
        best: &rec.all[rec.best],
    });
    Ok(objectives)
}

/// Run the whole search (base, global stage, CMA-ES, profiles) on `runner`.
pub fn run_search(
    ev: &Evaluator,
    runner: &mut Runner,
    progress: &mut dyn FnMut(&SearchProgress),
) -> Result<Searched, EvalError> {
    let cal = ev.cal;
    let space = &cal.space;
    let c = &cal.file.calibration;
    let d = space.dim();
    let mut rec = Record {
        all: Vec::new(),
        best: 0,
        evaluations: 0,
    };
    // The base, as given (its unit coordinates may lie outside the box: values are set as is).
    let base = ev.evaluate(runner, 0, &[space.base_values()], false)?;
    let (mut cand, _) = base.into_iter().next().expect("one candidate");
    cand.stage = Stage::Base;
    rec.push(cand);
    // The global stage.
    let n = cal.global;
    let units: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..d)
                .map(|dim| Plan::Sobol.unit(c.seed, n, i, dim))
                .collect()
        })
        .collect();
    for chunk in units.chunks(GLOBAL_BATCH) {
        let tag = |cand: &mut Candidate, _| cand.stage = Stage::Global;
        batch(ev, runner, &mut rec, chunk, &tag, progress)?;
    }
    // CMA-ES from the best so far (the base's point when it is inside the box and best).
    let start = match space.base_unit() {
        Some(u) if rec.best == 0 => u,
        _ => rec.best_unit(space),
    };
    let options = Ipop {
        sigma0: c.sigma0,
        max_evals: c.budget - n,
        target: c.target_objective,
        restarts: c.restarts,
        seed: c.seed,
        population: (c.population > 0).then_some(c.population as usize),
        tol_fun: c.tol_fun,
        tol_x: c.tol_x,
    };
    let bounds = vec![Bound { lo: 0.0, hi: 1.0 }; d];
    let mut generation = 0u64;
    let mut failure: Option<EvalError> = None;
    let found = search(&start, Some(&bounds), options, &mut |xs, g: Generation| {
        if failure.is_some() {
            return vec![FAILED_OBJECTIVE; xs.len()];
        }
        generation += 1;
        let gen = generation;
        let tag = |cand: &mut Candidate, _| {
            cand.stage = Stage::CmaEs;
            cand.generation = gen;
            cand.run = Some(g.run);
        };
        match batch(ev, runner, &mut rec, xs, &tag, progress) {
            Ok(v) => v,
            Err(e) => {
                failure = Some(e);
                vec![FAILED_OBJECTIVE; xs.len()]
            }
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    // Profiles through the best point, one batch: diagnostics, not candidates for the fit.
    let best = rec.best;
    let k = c.profile_points as usize;
    if k > 0 {
        let centre = rec.best_unit(space);
        let mut units = Vec::with_capacity(d * k);
        for i in 0..d {
            for j in 0..k {
                let mut u = centre.clone();
                u[i] = j as f64 / (k - 1) as f64;
                units.push(u);
            }
        }
        let gen = generation + 1;
        let tag = |cand: &mut Candidate, m: usize| {
            cand.stage = Stage::Profile;
            cand.generation = gen;
            cand.profiled = Some(m / k);
        };
        batch(ev, runner, &mut rec, &units, &tag, progress)?;
    }
    Ok(Searched {
        candidates: rec.all,
        best,
        correlations: found.correlations,
        std_devs: found.std_devs,
        runs: found.runs,
    })
}
