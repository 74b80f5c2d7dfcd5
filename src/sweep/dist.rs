//! Input distributions, each sampled by its inverse CDF from the plan's uniform number (statrs
//! for the normal, lognormal and triangular quantiles).

use serde::{Deserialize, Serialize};
use statrs::distribution::{ContinuousCDF, LogNormal, Normal, Triangular};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "dist", rename_all = "snake_case", deny_unknown_fields)]
pub enum Dist {
    Fixed {
        value: f64,
    },
    Uniform {
        lo: f64,
        hi: f64,
    },
    Normal {
        mean: f64,
        sd: f64,
        /// Required where the key's valid range is bounded: how draws outside it are handled.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        out_of_range: Option<OutOfRange>,
    },
    TruncatedNormal {
        mean: f64,
        sd: f64,
        lo: f64,
        hi: f64,
    },
    /// ln x ~ Normal(mu, sigma).
    Lognormal {
        mu: f64,
        sigma: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        out_of_range: Option<OutOfRange>,
    },
    Triangular {
        lo: f64,
        mode: f64,
        hi: f64,
    },
    /// `values` with relative `weights` (equal when omitted).
    Discrete {
        values: Vec<f64>,
        weights: Option<Vec<f64>>,
    },
}

/// Most values a discrete distribution may list.
pub const MAX_DISCRETE_VALUES: usize = 10_000;

/// What happens to a draw of an unbounded distribution outside its key's valid range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutOfRange {
    /// The scenario is not integrated: it is flagged `input_rejected` and counted as failed
    /// (never clipped into range, which would pile probability onto the bound).
    Reject,
}

/// Keep u inside (0, 1): the quantile of an unbounded distribution at 0 or 1 is infinite.
fn open_unit(u: f64) -> f64 {
    u.clamp(1e-12, 1.0 - 1e-12)
}

impl Dist {
    /// Check the parameters; the message names the offending field.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |field: &str, msg: String| Err((field.to_string(), msg));
        let finite = |field: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                bad(field, format!("must be finite (got {v})"))
            }
        };
        match self {
            Dist::Fixed { value } => finite("value", *value),
            Dist::Uniform { lo, hi } => {
                finite("lo", *lo)?;
                finite("hi", *hi)?;
                if lo > hi {
                    return bad("lo", format!("lo = {lo} is above hi = {hi}"));
                }
                Ok(())
            }
            Dist::Normal { mean, sd, .. } => {
                finite("mean", *mean)?;
                if !(*sd > 0.0 && sd.is_finite()) {
                    return bad("sd", format!("must be > 0 (got {sd})"));
                }
                Ok(())
            }
            Dist::TruncatedNormal { mean, sd, lo, hi } => {
                Dist::Normal {
                    mean: *mean,
                    sd: *sd,
                    out_of_range: None,
                }
                .validate()?;
                Dist::Uniform { lo: *lo, hi: *hi }.validate()?;
                if lo == hi {
                    return bad("hi", "the truncation interval is empty".into());
                }
                Ok(())
            }
            Dist::Lognormal { mu, sigma, .. } => {
                finite("mu", *mu)?;
                if !(*sigma > 0.0 && sigma.is_finite()) {
                    return bad("sigma", format!("must be > 0 (got {sigma})"));
                }
                Ok(())
            }
            Dist::Triangular { lo, mode, hi } => {
                for (f, v) in [("lo", lo), ("mode", mode), ("hi", hi)] {
                    finite(f, *v)?;
                }
                if !(lo <= mode && mode <= hi && lo < hi) {
                    return bad(
                        "mode",
                        format!("need lo <= mode <= hi and lo < hi (got {lo}, {mode}, {hi})"),
                    );
                }
                Ok(())
            }
            Dist::Discrete { values, weights } => {
                if values.is_empty() {
                    return bad("values", "needs at least one value".into());
                }
                if values.len() > MAX_DISCRETE_VALUES {
                    return bad(
                        "values",
                        format!(
                            "at most {MAX_DISCRETE_VALUES} values (got {})",
                            values.len()
                        ),
                    );
                }
                for v in values {
                    finite("values", *v)?;
                }
                if let Some(w) = weights {
                    if w.len() != values.len() {
                        return bad(
                            "weights",
                            format!("has {} entries, values has {}", w.len(), values.len()),
                        );
                    }
                    if w.iter().any(|x| !(*x >= 0.0 && x.is_finite()))
                        || w.iter().sum::<f64>() <= 0.0
                    {
                        return bad("weights", "must be >= 0 with a positive sum".into());
                    }
                }
                Ok(())
            }
        }
    }

    /// The smallest and largest value a draw can take (infinite for unbounded distributions).
    pub fn support(&self) -> (f64, f64) {
        match self {
            Dist::Fixed { value } => (*value, *value),
            Dist::Uniform { lo, hi }
            | Dist::TruncatedNormal { lo, hi, .. }
            | Dist::Triangular { lo, hi, .. } => (*lo, *hi),
            Dist::Normal { .. } => (f64::NEG_INFINITY, f64::INFINITY),
            Dist::Lognormal { .. } => (0.0, f64::INFINITY),
            Dist::Discrete { values, .. } => values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                }),
        }
    }

    /// The out-of-range rule of an unbounded distribution, `None` when bounded or not given.
    pub fn out_of_range(&self) -> Option<OutOfRange> {
        match self {
            Dist::Normal { out_of_range, .. } | Dist::Lognormal { out_of_range, .. } => {
                *out_of_range
            }
            _ => None,
        }
    }

    /// `normal`, `uniform`, ... as in the config.
    pub fn kind(&self) -> &'static str {
        match self {
            Dist::Fixed { .. } => "fixed",
            Dist::Uniform { .. } => "uniform",
            Dist::Normal { .. } => "normal",
            Dist::TruncatedNormal { .. } => "truncated_normal",
            Dist::Lognormal { .. } => "lognormal",
            Dist::Triangular { .. } => "triangular",
            Dist::Discrete { .. } => "discrete",
        }
    }

    /// The value at cumulative probability u ∈ [0, 1).
    pub fn quantile(&self, u: f64) -> f64 {
        match self {
            Dist::Fixed { value } => *value,
            Dist::Uniform { lo, hi } => lo + (hi - lo) * u,
            Dist::Normal { mean, sd, .. } => Normal::new(*mean, *sd)
                .expect("validated")
                .inverse_cdf(open_unit(u)),
            Dist::TruncatedNormal { mean, sd, lo, hi } => {
                let n = Normal::new(*mean, *sd).expect("validated");
                let (a, b) = (n.cdf(*lo), n.cdf(*hi));
                n.inverse_cdf(open_unit(a + u * (b - a))).clamp(*lo, *hi)
            }
            Dist::Lognormal { mu, sigma, .. } => LogNormal::new(*mu, *sigma)
                .expect("validated")
                .inverse_cdf(open_unit(u)),
            Dist::Triangular { lo, mode, hi } => Triangular::new(*lo, *hi, *mode)
                .expect("validated")
                .inverse_cdf(u),
            Dist::Discrete { values, weights } => {
                let w: Vec<f64> = weights.clone().unwrap_or_else(|| vec![1.0; values.len()]);
                let total: f64 = w.iter().sum();
                let mut acc = 0.0;
                for (v, wi) in values.iter().zip(&w) {
                    acc += wi / total;
                    if u < acc {
                        return *v;
                    }
                }
                *values.last().expect("validated")
            }
        }
    }
}
