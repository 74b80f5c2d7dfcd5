//! Variance-based sensitivity indices from a Saltelli design, as streaming sums: every
//! estimator is a ratio of sums over the design's base rows, kept in exact (order-independent)
//! sums, so memory does not grow with N and shards merge bit for bit.
//!
//! The estimators are SALib 1.x's (`SALib.analyze.sobol`, 1.4 on): first order S1 (Saltelli
//! 2010), total order ST (Jansen 1999), second order S2 (Saltelli 2002), each over the variance
//! of the outputs of A and B together (population variance, as `np.var`), on the outputs
//! centred by the mean of every run of the design (SALib normalises Y by its mean and standard
//! deviation; the scale cancels in every ratio, the centre does not in S1 and S2). The centre
//! is a sum too, so the centred estimators come from the uncentred sums and a correction:
//! Σ (f_B − c)(f_ABj − f_A) = Σ f_B (f_ABj − f_A) − c Σ (f_ABj − f_A), and likewise for S2.
//! One formula (`estimate`) serves the point estimate and every bootstrap resample, whose sums
//! are the same terms weighted (a resample keeps the full design's centre, as SALib's
//! resamples of the normalised Y do).

use super::exact_sum::ExactSum;
use serde::{Deserialize, Serialize};

/// Number of input pairs j < k.
pub fn pairs(d: usize) -> usize {
    d * d.saturating_sub(1) / 2
}

/// Index of pair (j, k), j < k, in row-major order.
pub fn pair_index(d: usize, j: usize, k: usize) -> usize {
    j * d - j * (j + 1) / 2 + (k - j - 1)
}

/// The terms one base row adds, per output: [1, f_A, f_A², f_B, f_B²,
/// f_B (f_ABj − f_A) for each j, (f_A − f_ABj)² for each j,
/// f_BAj f_ABk − f_A f_B for each pair j < k (with second order),
/// f_ABj − f_A for each j, f_BAj − f_B for each j (with second order)]. The last are the
/// centring corrections, kept as differences so that they do not come from subtracting two
/// large rounded sums.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TermLayout {
    pub d: usize,
    pub second_order: bool,
}

impl TermLayout {
    /// Second order needs a pair: with one input it is off.
    pub fn new(d: usize, second_order: bool) -> Self {
        Self {
            d,
            second_order: second_order && d >= 2,
        }
    }

    pub fn len(&self) -> usize {
        self.ab_at() + self.d * if self.second_order { 2 } else { 1 }
    }

    fn pairs(&self) -> usize {
        if self.second_order {
            pairs(self.d)
        } else {
            0
        }
    }

    /// Where the Σ (f_ABj − f_A) terms start (the Σ (f_BAj − f_B) follow them).
    fn ab_at(&self) -> usize {
        5 + 2 * self.d + self.pairs()
    }

    /// Runs per base row.
    pub fn runs(&self) -> usize {
        2 + self.d * if self.second_order { 2 } else { 1 }
    }

    pub fn is_empty(&self) -> bool {
        false
    }

    /// Write one row's terms into `out` (`len()` values).
    pub fn row_terms(&self, fa: f64, fb: f64, fab: &[f64], fba: Option<&[f64]>, out: &mut [f64]) {
        let d = self.d;
        assert_eq!(fab.len(), d, "one AB_j output per input");
        out[..5].copy_from_slice(&[1.0, fa, fa * fa, fb, fb * fb]);
        for (j, &f) in fab.iter().enumerate() {
            out[5 + j] = fb * (f - fa);
            out[5 + d + j] = (fa - f) * (fa - f);
        }
        let ab = self.ab_at();
        for (o, f) in out[ab..ab + d].iter_mut().zip(fab) {
            *o = f - fa;
        }
        if self.second_order {
            let fba = fba.expect("BA_j outputs with second order");
            assert_eq!(fba.len(), d, "one BA_j output per input");
            for (j, &fba_j) in fba.iter().enumerate() {
                for (k, &fab_k) in fab.iter().enumerate().skip(j + 1) {
                    out[5 + 2 * d + pair_index(d, j, k)] = fba_j * fab_k - fa * fb;
                }
            }
            for (o, f) in out[ab + d..ab + 2 * d].iter_mut().zip(fba) {
                *o = f - fb;
            }
        }
    }

    /// What the sums `sums` of outputs less K_o gain when they become sums of the outputs
    /// less K_s, for `delta` = K_o − K_s: Σ (g + Δ) = Σ g + Δ Σ 1, Σ (g + Δ)² = Σ g² +
    /// 2Δ Σ g + Δ² Σ 1, Σ (g_B + Δ)(f_ABj − f_A) gains Δ Σ (f_ABj − f_A), and the second-order
    /// term Δ (Σ (f_BAj − f_B) + Σ (f_ABk − f_A)); the differences do not change.
    pub fn shift_increments(&self, sums: &[f64], delta: f64) -> Vec<f64> {
        let (d, ab) = (self.d, self.ab_at());
        let mut inc = vec![0.0; self.len()];
        inc[1] = delta * sums[0];
        inc[2] = 2.0 * delta * sums[1] + delta * delta * sums[0];
        inc[3] = delta * sums[0];
        inc[4] = 2.0 * delta * sums[3] + delta * delta * sums[0];
        for j in 0..d {
            inc[5 + j] = delta * sums[ab + j];
        }
        if self.second_order {
            for j in 0..d {
                for k in j + 1..d {
                    inc[5 + 2 * d + pair_index(d, j, k)] =
                        delta * (sums[ab + d + j] + sums[ab + k]);
                }
            }
        }
        inc
    }

    /// The mean of every run of the design, from the sums: SALib's centre. Σ f_ABj = Σ f_A +
    /// Σ (f_ABj − f_A), Σ f_BAj = Σ f_B + Σ (f_BAj − f_B).
    pub fn centre(&self, sums: &[f64]) -> f64 {
        let d = self.d as f64;
        let (a_runs, b_runs) = (1.0 + d, 1.0 + if self.second_order { d } else { 0.0 });
        let corrections: f64 = sums[self.ab_at()..self.len()].iter().sum();
        (a_runs * sums[1] + b_runs * sums[3] + corrections) / (sums[0] * self.runs() as f64)
    }

    /// The indices from the sums of the terms (weighted or not), the outputs centred on `c`
    /// (`centre` of the full design's sums).
    pub fn estimate(&self, sums: &[f64], c: f64) -> SobolIndices {
        let d = self.d;
        let n = sums[0];
        let m = 2.0 * n;
        let mean = (sums[1] + sums[3]) / m;
        let v = (sums[2] + sums[4]) / m - mean * mean;
        let ab = self.ab_at();
        let s1: Vec<f64> = (0..d)
            .map(|j| (sums[5 + j] - c * sums[ab + j]) / n / v)
            .collect();
        let st: Vec<f64> = (0..d).map(|j| 0.5 * sums[5 + d + j] / n / v).collect();
        let s2 = self.second_order.then(|| {
            let mut s2 = vec![vec![f64::NAN; d]; d];
            for j in 0..d {
                for k in j + 1..d {
                    let raw = sums[5 + 2 * d + pair_index(d, j, k)];
                    let shift = sums[ab + d + j] + sums[ab + k];
                    let vjk = (raw - c * shift) / n / v;
                    s2[j][k] = vjk - s1[j] - s1[k];
                }
            }
            s2
        });
        SobolIndices {
            variance: v,
            s1,
            st,
            s2,
        }
    }
}

/// The exact sums of one output's terms over the base rows of a Saltelli design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SaltelliSums {
    pub layout: TermLayout,
    pub rows: u64,
    terms: Vec<ExactSum>,
}

/// The indices of one output.
#[derive(Debug, Clone, PartialEq)]
pub struct SobolIndices {
    /// The variance of the outputs of A and B together (ddof 0).
    pub variance: f64,
    pub s1: Vec<f64>,
    pub st: Vec<f64>,
    /// `s2[j][k]` for j < k (NaN elsewhere); `None` without second order.
    pub s2: Option<Vec<Vec<f64>>>,
}

impl SaltelliSums {
    pub fn new(d: usize, second_order: bool) -> Self {
        let layout = TermLayout::new(d, second_order);
        Self {
            layout,
            rows: 0,
            terms: vec![ExactSum::default(); layout.len()],
        }
    }

    /// Whether second-order sums are kept (never for a single input: there is no pair).
    pub fn second_order(&self) -> bool {
        self.layout.second_order
    }

    /// One base row: f(A_i), f(B_i), f(AB_j,i) for every j, and f(BA_j,i) with second order.
    pub fn add_row(&mut self, fa: f64, fb: f64, fab: &[f64], fba: Option<&[f64]>) {
        let mut t = vec![0.0; self.layout.len()];
        let fba = fba.filter(|_| self.layout.second_order);
        self.layout.row_terms(fa, fb, fab, fba, &mut t);
        self.add_terms(&t);
    }

    /// One base row's terms, as `TermLayout::row_terms` writes them.
    pub fn add_terms(&mut self, t: &[f64]) {
        self.rows += 1;
        for (s, x) in self.terms.iter_mut().zip(t) {
            s.add(*x);
        }
    }

    /// Fold in another shard's sums of the same design.
    pub fn merge(&mut self, o: &SaltelliSums) {
        assert_eq!(self.layout, o.layout);
        self.rows += o.rows;
        for (a, b) in self.terms.iter_mut().zip(&o.terms) {
            a.merge(b);
        }
    }

    /// Sums of the outputs less K_o made sums of the outputs less K_s, `delta` = K_o − K_s
    /// (`TermLayout::shift_increments`; each increment rounded once, so not exact).
    pub fn shift_by(&mut self, delta: f64) {
        let inc = self.layout.shift_increments(&self.sums(), delta);
        for (s, x) in self.terms.iter_mut().zip(inc) {
            s.add(x);
        }
    }

    /// The variance of the outputs of A and B together (ddof 0).
    pub fn variance(&self) -> f64 {
        self.indices().variance
    }

    /// The indices, centred on the design's own mean.
    pub fn indices(&self) -> SobolIndices {
        let sums = self.sums();
        self.layout.estimate(&sums, self.layout.centre(&sums))
    }

    /// The sums of the terms, rounded once each.
    pub fn sums(&self) -> Vec<f64> {
        self.terms.iter().map(ExactSum::value).collect()
    }
}
