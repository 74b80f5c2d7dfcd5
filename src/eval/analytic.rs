//! The analytic test models of the sensitivity literature, on the unit cube, as models of the
//! seam: they check the estimators against known indices. A row's values are the point's
//! coordinates in [0, 1]; the one output is `y`.

use super::model::{
    EvalError, Evaluation, Histories, InputSpec, Model, OutputSpec, Row, RowResult,
};
use crate::backend::Runner;
use rayon::prelude::*;

/// The G-function's coefficients (Saltelli et al. 2010's test case).
pub const G_FUNCTION_A: [f64; 8] = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0, 99.0, 99.0];

/// Ishigami (a = 7, b = 0.1, inputs x1..x3 on [−π, π]) or Sobol's G-function (a =
/// `G_FUNCTION_A`, inputs x1..x8 on [0, 1]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Analytic {
    Ishigami,
    GFunction,
}

impl Analytic {
    /// Its number of inputs.
    pub fn dimensions(self) -> usize {
        match self {
            Analytic::Ishigami => 3,
            Analytic::GFunction => G_FUNCTION_A.len(),
        }
    }

    /// y at the unit-cube point `u`.
    pub fn value(self, u: &[f64]) -> f64 {
        match self {
            Analytic::Ishigami => formulas::ishigami(u),
            Analytic::GFunction => formulas::g_function(u, &G_FUNCTION_A),
        }
    }
}

impl Model for Analytic {
    fn inputs(&self) -> Vec<InputSpec> {
        (1..=self.dimensions())
            .map(|k| InputSpec {
                name: format!("x{k}"),
                lo: 0.0,
                hi: 1.0,
                unit: "-",
            })
            .collect()
    }

    fn outputs(&self) -> Vec<OutputSpec> {
        vec![OutputSpec {
            name: "y".into(),
            unit: "-".into(),
        }]
    }

    fn evaluate(
        &self,
        _backend: Option<&mut Runner>,
        rows: &[Row],
        _histories: &Histories,
        progress: &mut dyn FnMut(f64),
    ) -> Result<Evaluation, EvalError> {
        let results = rows
            .par_iter()
            .map(|r| RowResult::Values(vec![self.value(&r.values)]))
            .collect();
        progress(rows.len() as f64);
        Ok(Evaluation {
            results,
            histories: Vec::new(),
        })
    }

    fn values(&self, r: &RowResult) -> Vec<f64> {
        match r {
            RowResult::Values(v) => v.clone(),
            _ => vec![f64::NAN],
        }
    }
}

/// The formulas and their known indices.
pub mod formulas {

    use std::f64::consts::PI;

    /// Ishigami with a = 7, b = 0.1, each input mapped from [0, 1] to [−π, π].
    pub fn ishigami(u: &[f64]) -> f64 {
        let x: Vec<f64> = u.iter().map(|v| -PI + 2.0 * PI * v).collect();
        x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
    }

    /// Its first-order and total indices.
    pub fn ishigami_indices() -> ([f64; 3], [f64; 3]) {
        let (a, b) = (7.0f64, 0.1f64);
        let v = a * a / 8.0 + b * PI.powi(4) / 5.0 + b * b * PI.powi(8) / 18.0 + 0.5;
        let v1 = 0.5 * (1.0 + b * PI.powi(4) / 5.0).powi(2);
        let v2 = a * a / 8.0;
        let v13 = 8.0 * b * b * PI.powi(8) / 225.0;
        ([v1 / v, v2 / v, 0.0], [(v1 + v13) / v, v2 / v, v13 / v])
    }

    /// Sobol's G-function: Π (|4 u − 2| + a_j) / (1 + a_j).
    pub fn g_function(u: &[f64], a: &[f64]) -> f64 {
        u.iter()
            .zip(a)
            .map(|(u, a)| ((4.0 * u - 2.0).abs() + a) / (1.0 + a))
            .product()
    }

    /// Its first-order and total indices.
    pub fn g_function_indices(a: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let vi: Vec<f64> = a.iter().map(|a| 1.0 / (3.0 * (1.0 + a).powi(2))).collect();
        let prod: f64 = vi.iter().map(|v| 1.0 + v).product();
        let v = prod - 1.0;
        let s1 = vi.iter().map(|x| x / v).collect();
        let st = vi.iter().map(|x| x * prod / (1.0 + x) / v).collect();
        (s1, st)
    }
}
