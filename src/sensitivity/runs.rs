//! The runs of a sensitivity design and their evaluation: each run's unit-cube point mapped
//! through the factors' distributions into inputs, resolved into parameters like a sweep's
//! scenario, and evaluated through the seam (`eval`): integrated in batches on the chosen
//! backend, or, for the analytic test models, evaluated directly. Outputs come back as one f64
//! per output column.

use super::config::{LoadedSensitivity, Settings};
use super::morris::Trajectory;
use super::saltelli::SaltelliRow;
use crate::backend::Runner;
use crate::eval::{Histories, Model, Row, RowResult};
use crate::sweep::run::{RunReport, SweepError};
use rayon::prelude::*;

/// Which matrix of the design a run belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Matrix {
    A,
    B,
    /// A with column j from B.
    AB(usize),
    /// B with column j from A.
    BA(usize),
    /// Point s of a Morris trajectory (0 is its base point).
    Step(usize),
    /// A grid point.
    Point,
}

impl Matrix {
    /// As design.csv writes it (`AB_j` and `BA_j` count from 1, as the papers do).
    pub fn label(&self) -> String {
        match self {
            Matrix::A => "A".into(),
            Matrix::B => "B".into(),
            Matrix::AB(j) => format!("AB_{}", j + 1),
            Matrix::BA(j) => format!("BA_{}", j + 1),
            Matrix::Step(s) => format!("step_{s}"),
            Matrix::Point => "point".into(),
        }
    }
}

/// One run of the design.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignRun {
    /// Base row, trajectory, or grid point × case index.
    pub unit: u64,
    pub matrix: Matrix,
    pub group: usize,
    /// The VDCS case (crash model).
    pub case: u32,
    /// The point in the unit cube (factors in order; grids: empty).
    pub coords: Vec<f64>,
    /// The factors' (grid: the axes') values in their units.
    pub x: Vec<f64>,
}

/// One run's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluated {
    pub status: u32,
    /// One per output column (NaN: no value).
    pub values: Vec<f64>,
}

/// The analysed outputs: every metric, risk and limit indicator of the base config's columns,
/// or the analytic model's `y`.
pub fn output_names(study: &LoadedSensitivity) -> Vec<String> {
    match &study.sweep {
        Some(s) => s.base.columns().into_iter().map(|c| c.name).collect(),
        None => vec!["y".into()],
    }
}

/// The names of the varied inputs, as design.csv and grid.csv head them.
pub fn varied_names(study: &LoadedSensitivity) -> Vec<String> {
    match &study.settings {
        Settings::Grid { axes, .. } => axes.iter().map(|(n, _)| n.clone()).collect(),
        _ => study.factors.iter().map(|f| f.name.clone()).collect(),
    }
}

fn run_from_coords(
    study: &LoadedSensitivity,
    unit: u64,
    matrix: Matrix,
    group: usize,
    coords: Vec<f64>,
) -> DesignRun {
    let x: Vec<f64> = study
        .factors
        .iter()
        .zip(&coords)
        .map(|(f, u)| f.dist.quantile(*u))
        .collect();
    let case = study.groups[group].case.unwrap_or_else(|| {
        match study.factors.iter().position(|f| f.name == "case") {
            Some(k) => x[k] as u32,
            None => fixed_case(study),
        }
    });
    DesignRun {
        unit,
        matrix,
        group,
        case,
        coords,
        x,
    }
}

/// The case of a design whose case input is fixed (an analytic model has none: 0, unused).
fn fixed_case(study: &LoadedSensitivity) -> u32 {
    match study.file.inputs.get("case") {
        Some(crate::sweep::dist::Dist::Fixed { value }) => *value as u32,
        _ => 0,
    }
}

/// Base rows `rows` of a Saltelli design, every group, in SALib's order per row: A,
/// AB_1..AB_D, (BA_1..BA_D,) B.
pub fn sobol_runs(study: &LoadedSensitivity, rows: std::ops::Range<u64>) -> Vec<DesignRun> {
    let Settings::Sobol {
        n, second_order, ..
    } = study.settings
    else {
        unreachable!("a sobol design")
    };
    let d = study.factors.len();
    let saltelli: Vec<SaltelliRow> = rows
        .clone()
        .into_par_iter()
        .map(|i| SaltelliRow::new(crate::sweep::plan::Plan::Sobol, study.seed, n, i, d))
        .collect();
    let mut runs = Vec::new();
    for g in 0..study.groups.len() {
        for (i, row) in rows.clone().zip(&saltelli) {
            runs.push(run_from_coords(study, i, Matrix::A, g, row.a.clone()));
            for j in 0..d {
                runs.push(run_from_coords(study, i, Matrix::AB(j), g, row.ab(j)));
            }
            if second_order {
                for j in 0..d {
                    runs.push(run_from_coords(study, i, Matrix::BA(j), g, row.ba(j)));
                }
            }
            runs.push(run_from_coords(study, i, Matrix::B, g, row.b.clone()));
        }
    }
    runs
}

/// The runs of the given trajectories, every group: each trajectory's D + 1 points in order.
pub fn morris_runs(
    study: &LoadedSensitivity,
    trajectories: &[(u64, Trajectory)],
) -> Vec<DesignRun> {
    let mut runs = Vec::new();
    for g in 0..study.groups.len() {
        for (t, tr) in trajectories {
            for (s, p) in tr.points.iter().enumerate() {
                runs.push(run_from_coords(study, *t, Matrix::Step(s), g, p.clone()));
            }
        }
    }
    runs
}

/// Grid runs `index` (point-major, then case).
pub fn grid_runs(study: &LoadedSensitivity, index: std::ops::Range<u64>) -> Vec<DesignRun> {
    let Settings::Grid { axes, cases } = &study.settings else {
        unreachable!("a grid design")
    };
    let nc = cases.len() as u64;
    index
        .map(|k| DesignRun {
            unit: k,
            matrix: Matrix::Point,
            group: 0,
            case: cases[(k % nc) as usize],
            coords: Vec::new(),
            x: super::grid::point(axes, k / nc),
        })
        .collect()
}

/// The sweep input values of a run, in the sweep file's (name) order: the varied inputs'
/// values, fixed and nominal inputs at theirs.
fn sweep_values(study: &LoadedSensitivity, run: &DesignRun) -> Vec<f64> {
    let sweep = study.sweep.as_ref().expect("crash model");
    let mut varied = run.x.iter();
    sweep
        .file
        .inputs
        .values()
        .map(|d| match d {
            crate::sweep::dist::Dist::Fixed { value } => *value,
            _ => *varied.next().expect("one value per varied input"),
        })
        .collect()
}

/// Evaluate `runs` through the seam (crash runs on `runner`, the analytic models directly),
/// handing progress in runs done. A refused run is counted in `report` and gives NaN values.
pub fn evaluate(
    study: &LoadedSensitivity,
    runner: Option<&mut Runner>,
    runs: &[DesignRun],
    report: &mut RunReport,
    progress: &mut dyn FnMut(f64),
) -> Result<Vec<Evaluated>, SweepError> {
    let crash = study.sweep.as_ref().map(|s| s.model());
    let analytic = study.model.analytic();
    let model: &dyn Model = match (&crash, &analytic) {
        (Some(c), _) => c,
        (None, Some(a)) => a,
        (None, None) => unreachable!("the crash model has a sweep"),
    };
    let rows: Vec<Row> = runs
        .par_iter()
        .map(|r| Row {
            index: r.unit,
            case: r.case,
            values: match crash {
                Some(_) => sweep_values(study, r),
                None => r.coords.clone(),
            },
        })
        .collect();
    let evaluation = model.evaluate(runner, &rows, &Histories::NONE, progress)?;
    let mut out = Vec::with_capacity(runs.len());
    for (r, res) in runs.iter().zip(evaluation.results) {
        let values = model.values(&res);
        if let RowResult::Rejected(e) = &res {
            report.reject(|| {
                format!(
                    "{} {} of unit {}: {e}",
                    study.groups[r.group].name,
                    r.matrix.label(),
                    r.unit
                )
            });
        }
        out.push(Evaluated {
            status: res.status(),
            values,
        });
    }
    Ok(out)
}
