//! Variance-based sensitivity indices from a Saltelli design, as streaming sums: every
//! estimator is a ratio of sums over the design's base rows, kept in exact (order-independent)
//! sums, so memory does not grow with N and shards merge bit for bit.
//!
//! The estimators are SALib 1.x's (`SALib.analyze.sobol`): first order S1 (Saltelli 2010),
//! total order ST (Jansen 1999), second order S2 (Saltelli 2002), each over the variance of
//! the outputs of A and B together (population variance, as `np.var`).
//!
//! The base of the sensitivity job to come (issue 11); bootstrap intervals, failed-row
//! handling and the files are not here yet.

use super::exact_sum::ExactSum;
use serde::{Deserialize, Serialize};

/// The sums of one output over the base rows of a Saltelli design with `d` inputs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SaltelliSums {
    pub d: usize,
    pub rows: u64,
    sum_a: ExactSum,
    sum_a2: ExactSum,
    sum_b: ExactSum,
    sum_b2: ExactSum,
    /// Σ f_B (f_ABj − f_A), per input.
    first: Vec<ExactSum>,
    /// Σ (f_A − f_ABj)², per input.
    total: Vec<ExactSum>,
    /// Σ (f_BAj f_ABk − f_A f_B), per pair j < k, row-major; empty without second order.
    second: Vec<ExactSum>,
}

/// The indices of one output.
#[derive(Debug, Clone, PartialEq)]
pub struct SobolIndices {
    pub s1: Vec<f64>,
    pub st: Vec<f64>,
    /// `s2[j][k]` for j < k (NaN elsewhere); `None` without second order.
    pub s2: Option<Vec<Vec<f64>>>,
}

fn pairs(d: usize) -> usize {
    d * d.saturating_sub(1) / 2
}

/// Index of pair (j, k), j < k, in row-major order.
fn pair_index(d: usize, j: usize, k: usize) -> usize {
    j * d - j * (j + 1) / 2 + (k - j - 1)
}

impl SaltelliSums {
    pub fn new(d: usize, second_order: bool) -> Self {
        Self {
            d,
            rows: 0,
            sum_a: ExactSum::default(),
            sum_a2: ExactSum::default(),
            sum_b: ExactSum::default(),
            sum_b2: ExactSum::default(),
            first: vec![ExactSum::default(); d],
            total: vec![ExactSum::default(); d],
            second: if second_order {
                vec![ExactSum::default(); pairs(d)]
            } else {
                Vec::new()
            },
        }
    }

    /// Whether second-order sums are kept (never for a single input: there is no pair).
    pub fn second_order(&self) -> bool {
        !self.second.is_empty()
    }

    /// One base row: f(A_i), f(B_i), f(AB_j,i) for every j, and f(BA_j,i) with second order.
    pub fn add_row(&mut self, fa: f64, fb: f64, fab: &[f64], fba: Option<&[f64]>) {
        assert_eq!(fab.len(), self.d, "one AB_j output per input");
        self.rows += 1;
        self.sum_a.add(fa);
        self.sum_a2.add(fa * fa);
        self.sum_b.add(fb);
        self.sum_b2.add(fb * fb);
        for (j, &f) in fab.iter().enumerate() {
            self.first[j].add(fb * (f - fa));
            self.total[j].add((fa - f) * (fa - f));
        }
        if let Some(fba) = fba.filter(|_| !self.second.is_empty()) {
            assert_eq!(fba.len(), self.d, "one BA_j output per input");
            for (j, &fba_j) in fba.iter().enumerate() {
                for (k, &fab_k) in fab.iter().enumerate().skip(j + 1) {
                    self.second[pair_index(self.d, j, k)].add(fba_j * fab_k - fa * fb);
                }
            }
        }
    }

    /// Fold in another shard's sums of the same design.
    pub fn merge(&mut self, o: &SaltelliSums) {
        assert_eq!((self.d, self.second.len()), (o.d, o.second.len()));
        self.rows += o.rows;
        for (a, b) in [
            (&mut self.sum_a, &o.sum_a),
            (&mut self.sum_a2, &o.sum_a2),
            (&mut self.sum_b, &o.sum_b),
            (&mut self.sum_b2, &o.sum_b2),
        ] {
            a.merge(b);
        }
        for (a, b) in self
            .first
            .iter_mut()
            .chain(self.total.iter_mut())
            .chain(self.second.iter_mut())
            .zip(o.first.iter().chain(&o.total).chain(&o.second))
        {
            a.merge(b);
        }
    }

    /// The variance of the outputs of A and B together (ddof 0).
    pub fn variance(&self) -> f64 {
        let m = 2.0 * self.rows as f64;
        let mean = (self.sum_a.value() + self.sum_b.value()) / m;
        (self.sum_a2.value() + self.sum_b2.value()) / m - mean * mean
    }

    pub fn indices(&self) -> SobolIndices {
        let n = self.rows as f64;
        let v = self.variance();
        let s1: Vec<f64> = self.first.iter().map(|s| s.value() / n / v).collect();
        let st: Vec<f64> = self.total.iter().map(|s| 0.5 * s.value() / n / v).collect();
        let s2 = (!self.second.is_empty()).then(|| {
            let mut m = vec![vec![f64::NAN; self.d]; self.d];
            for j in 0..self.d {
                for k in j + 1..self.d {
                    let vjk = self.second[pair_index(self.d, j, k)].value() / n / v;
                    m[j][k] = vjk - s1[j] - s1[k];
                }
            }
            m
        });
        SobolIndices { s1, st, s2 }
    }
}
