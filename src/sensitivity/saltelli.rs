//! Saltelli's design for variance-based sensitivity: base row i's matrices A and B are the
//! plan's (scrambled Sobol) point i in dimensions 0..D and D..2D; AB_j is A with column j from
//! B, BA_j is B with column j from A. A pure function of (plan, seed, N, i), like every sweep
//! draw, so any shard split runs the same design.

use crate::sweep::plan::Plan;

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
pub use crate::eval::analytic::formulas as analytic;
