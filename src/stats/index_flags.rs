//! When a sensitivity index means nothing: the `flag` column of sobol.csv and morris.csv.
//!
//! Two ways an index misleads. An output that varies in a handful of runs (an exceedance flag
//! set in six runs of ten thousand) has a variance made of those runs alone, and its indices
//! come out far outside [0, 1] with empty-looking intervals: `rare_output`. An index whose
//! bootstrap interval is wider than the distinctions it is read for, or that lies outside what
//! an index can be, is noise at this N: `unreliable`. Both are judged from what the design
//! itself holds, with rules a study can change (`[sensitivity.flags]`).

pub use crate::sensitivity::flag_rules::FlagRules;
use serde::{Deserialize, Serialize};

/// How many runs an output varies in, as a mergeable tally over the finite values of the kept
/// design units' runs: the smallest and the largest value and how many runs hold each. A run
/// "varies" when it differs from the more frequent of the two extremes, so an indicator varies
/// in its rarer value's runs, a count clipped at zero in its nonzero runs, and a continuous
/// output in all runs but one. Merged from any split of the runs, it counts the same.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub runs: u64,
    /// (the smallest value, runs holding it); `None` before the first finite value.
    min: Option<(f64, u64)>,
    max: Option<(f64, u64)>,
}

impl Spread {
    pub fn add(&mut self, x: f64) {
        if !x.is_finite() {
            return;
        }
        // −0 and +0 are one value: keep +0 so that the tally's bits do not depend on the order.
        let x = x + 0.0;
        self.runs += 1;
        self.min = Some(extreme(self.min, (x, 1), |a, b| a < b));
        self.max = Some(extreme(self.max, (x, 1), |a, b| a > b));
    }

    pub fn merge(&mut self, o: &Spread) {
        self.runs += o.runs;
        if let Some(m) = o.min {
            self.min = Some(extreme(self.min, m, |a, b| a < b));
        }
        if let Some(m) = o.max {
            self.max = Some(extreme(self.max, m, |a, b| a > b));
        }
    }

    /// The runs whose value differs from the more frequent extreme (0 for a constant output).
    pub fn varying(&self) -> u64 {
        match (self.min, self.max) {
            (Some((lo, n_lo)), Some((hi, n_hi))) if lo != hi => self.runs - n_lo.max(n_hi),
            _ => 0,
        }
    }
}

/// The more extreme of `a` (a tally so far) and `b` by `beyond`, counts added on a tie.
fn extreme(a: Option<(f64, u64)>, b: (f64, u64), beyond: fn(f64, f64) -> bool) -> (f64, u64) {
    match a {
        None => b,
        Some(a) if a.0 == b.0 => (a.0, a.1 + b.1),
        Some(a) if beyond(b.0, a.0) => b,
        Some(a) => a,
    }
}

/// The verdict on one row of sobol.csv or morris.csv.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IndexFlag {
    Ok,
    RareOutput,
    Unreliable,
}

impl IndexFlag {
    pub fn name(self) -> &'static str {
        match self {
            IndexFlag::Ok => "ok",
            IndexFlag::RareOutput => "rare_output",
            IndexFlag::Unreliable => "unreliable",
        }
    }
}

/// The judging, beside the tally it reads (the rules themselves are the config's,
/// `sensitivity::flag_rules`).
impl FlagRules {
    pub fn is_rare(&self, s: &Spread) -> bool {
        let varying = s.varying();
        varying < self.rare_runs || (varying as f64) < self.rare_fraction * s.runs as f64
    }

    /// A Sobol row: S1 and ST with their half-widths.
    pub fn sobol(&self, s: &Spread, indices: &[(f64, f64)]) -> IndexFlag {
        if self.is_rare(s) {
            return IndexFlag::RareOutput;
        }
        let bad = |&(x, half): &(f64, f64)| {
            !(x.is_finite() && half.is_finite())
                || half > self.half_width
                || x < -self.index_margin
                || x > 1.0 + self.index_margin
        };
        if indices.iter().any(bad) {
            IndexFlag::Unreliable
        } else {
            IndexFlag::Ok
        }
    }

    /// A Morris row: μ* and its half-width, against the largest μ* of the output's factors
    /// (Morris effects have the output's unit, so the interval is judged on the effects' scale).
    pub fn morris(&self, s: &Spread, mu_star: f64, half: f64, largest_mu_star: f64) -> IndexFlag {
        if self.is_rare(s) {
            return IndexFlag::RareOutput;
        }
        if !(mu_star.is_finite() && half.is_finite()) || half > self.half_width * largest_mu_star {
            IndexFlag::Unreliable
        } else {
            IndexFlag::Ok
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spread(xs: &[f64]) -> Spread {
        let mut s = Spread::default();
        xs.iter().for_each(|&x| s.add(x));
        s
    }

    #[test]
    fn an_indicator_varies_in_its_rarer_value() {
        let mut xs = vec![0.0; 994];
        xs.extend([1.0; 6]);
        assert_eq!(spread(&xs).varying(), 6);
        xs.iter_mut().for_each(|x| *x = 1.0 - *x);
        assert_eq!(spread(&xs).varying(), 6);
        assert_eq!(spread(&[2.5; 10]).varying(), 0, "a constant");
        assert_eq!(spread(&[1.0, 2.0, 3.0, f64::NAN]).varying(), 2);
        assert_eq!(spread(&[-0.0, 0.0, 1.0]).varying(), 1, "−0 is 0");
    }

    #[test]
    fn any_split_merges_to_the_whole() {
        let xs: Vec<f64> = (0..200).map(|i| ((i * 37) % 11) as f64).collect();
        let whole = spread(&xs);
        for cut in [0, 1, 57, 199, 200] {
            let mut a = spread(&xs[..cut]);
            a.merge(&spread(&xs[cut..]));
            assert_eq!(a, whole, "cut at {cut}");
        }
    }

    #[test]
    fn the_rules_flag_what_the_issue_saw() {
        let r = FlagRules::default();
        let mut xs = vec![0.0; 7162];
        xs.extend([1.0; 6]);
        let rare = spread(&xs);
        assert_eq!(r.sobol(&rare, &[(0.5, 0.01)]), IndexFlag::RareOutput);
        let common: Vec<f64> = (0..1000).map(f64::from).collect();
        let common = spread(&common);
        assert_eq!(r.sobol(&common, &[(0.5, 0.01), (0.6, 0.02)]), IndexFlag::Ok);
        assert_eq!(r.sobol(&common, &[(113.9, 0.01)]), IndexFlag::Unreliable);
        assert_eq!(r.sobol(&common, &[(0.5, 0.11)]), IndexFlag::Unreliable);
        assert_eq!(r.sobol(&common, &[(-0.11, 0.0)]), IndexFlag::Unreliable);
        assert_eq!(r.sobol(&common, &[(f64::NAN, 0.0)]), IndexFlag::Unreliable);
        assert_eq!(r.morris(&common, 3.0, 0.5, 10.0), IndexFlag::Ok);
        assert_eq!(r.morris(&common, 3.0, 1.5, 10.0), IndexFlag::Unreliable);
        // Exactly 1 % of 3,000 varying is not rare; one run fewer is.
        let mut edge = vec![0.0; 2970];
        edge.extend([1.0; 30]);
        assert!(!r.is_rare(&spread(&edge)));
        edge[2970] = 0.0;
        assert!(r.is_rare(&spread(&edge)));
    }
}
