//! Saltelli's design for variance-based sensitivity: base row i's matrices A and B are the
//! plan's (scrambled Sobol) point i in dimensions 0..D and D..2D; AB_j is A with column j from
//! B, BA_j is B with column j from A. A pure function of (plan, seed, N, i), like every sweep
//! draw, so any shard split runs the same design.

use super::plan::Plan;

/// The unit-cube rows of base row `i` of an `n`-row design over `d` inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct SaltelliRow {
    pub a: Vec<f64>,
    pub b: Vec<f64>,
}

impl SaltelliRow {
    pub fn new(plan: Plan, seed: u64, n: u64, i: u64, d: usize) -> Self {
        Self {
            a: (0..d).map(|k| plan.unit(seed, n, i, k)).collect(),
            b: (0..d).map(|k| plan.unit(seed, n, i, d + k)).collect(),
        }
    }

    /// A with column `j` taken from B.
    pub fn ab(&self, j: usize) -> Vec<f64> {
        let mut r = self.a.clone();
        r[j] = self.b[j];
        r
    }

    /// B with column `j` taken from A.
    pub fn ba(&self, j: usize) -> Vec<f64> {
        let mut r = self.b.clone();
        r[j] = self.a[j];
        r
    }
}

/// Analytic test functions of the sensitivity literature, on the unit cube, for checking the
/// estimators (they will be selectable as the analysed model).
pub mod analytic {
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
