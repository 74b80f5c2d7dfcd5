//! Targets: what a candidate is fitted to, each checked at load and turned into a residual in
//! tolerances (signed where the target is a value, a shortfall where it is a constraint), so
//! that the objective, Σ weight · residual², weighs a figure in g against an angle in degrees
//! and a curve's ISO/TS 18571 rating as the config's tolerances say.

use super::config::{CurveRating, TargetSpec, ISO_DEFAULT_TOLERANCE};
use crate::catalogue::history::{History, HISTORY_COLUMNS};
use crate::catalogue::Kind;
use crate::config::LoadedConfig;
use crate::error::InputError;
use crate::io::curve::{Curve, ISO_DT_S};
use crate::stats::iso18571::{Iso18571, MIN_SAMPLES};
use std::path::{Path, PathBuf};

/// The residual of a target whose metric has no value (an event that did not happen, such as
/// a bumper that never bottoms): ten tolerances, worse than any near miss, finite so that
/// CMA-ES still ranks such candidates by their other targets.
pub const MISSING_RESIDUAL: f64 = 10.0;

/// A curve target's measured side, resampled once at load.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveTarget {
    pub file: PathBuf,
    /// Index of the channel in the history's columns.
    pub channel: usize,
    pub t0_s: f64,
    pub t1_s: f64,
    /// The measured curve at ISO_DT_S over the window.
    pub reference: Vec<f64>,
    pub rating: CurveRating,
    pub tolerance: f64,
}

impl CurveTarget {
    /// A history's channel over the window, at ISO_DT_S (linear between its samples).
    pub fn model_curve(&self, h: &History) -> Option<Vec<f64>> {
        let curve = Curve {
            source: "the model's history".into(),
            t_s: h.rows.iter().map(|r| r[0]).collect(),
            value: h.rows.iter().map(|r| r[self.channel]).collect(),
        };
        let v = curve.resample(self.t0_s, self.t1_s, ISO_DT_S).ok()?;
        (v.len() == self.reference.len()).then_some(v)
    }

    /// The rating (ISO/TS 18571's R) or the RMS difference of the model's curve.
    pub fn compare(&self, model: &[f64]) -> Option<f64> {
        match self.rating {
            CurveRating::Iso18571 => Iso18571::default()
                .rate(&self.reference, model, ISO_DT_S)
                .ok()
                .map(|r| r.overall)
                .filter(|r| r.is_finite()),
            CurveRating::L2 => {
                let n = self.reference.len() as f64;
                let ss: f64 = self
                    .reference
                    .iter()
                    .zip(model)
                    .map(|(a, b)| (a - b).powi(2))
                    .sum();
                Some((ss / n).sqrt()).filter(|v| v.is_finite())
            }
        }
    }
}

/// One checked target.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    pub name: String,
    pub spec: TargetSpec,
    pub weight: f64,
    /// One tolerance in the metric's unit (scalar, difference, ordering; 1 for boolean).
    pub tolerance: f64,
    pub curve: Option<CurveTarget>,
}

/// What a target gave for one candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetValue {
    /// The model's figure: the metric, the difference, below − above, the flag (0 or 1), the
    /// curve's rating or RMS difference; NaN where it has none.
    pub value: f64,
    /// In tolerances: signed for scalar and difference, ≥ 0 for the rest.
    pub residual: f64,
}

impl TargetValue {
    pub fn cost(&self, weight: f64) -> f64 {
        weight * self.residual * self.residual
    }
}

impl Target {
    /// The value the target aims at (ordering: the margin below; curve: a rating of 1, an RMS
    /// of 0).
    pub fn aim(&self) -> f64 {
        match &self.spec {
            TargetSpec::Scalar { value, .. } | TargetSpec::Difference { value, .. } => *value,
            TargetSpec::Ordering { margin, .. } => 0.0 - *margin,
            TargetSpec::Boolean { value, .. } => *value as u8 as f64,
            TargetSpec::Curve { rating, .. } => match rating {
                CurveRating::Iso18571 => 1.0,
                CurveRating::L2 => 0.0,
            },
        }
    }

    /// The target's value and residual, from a case's metric (`metric(case, name)`, None where
    /// it has no value) and a case's history.
    pub fn evaluate<'h>(
        &self,
        metric: &dyn Fn(u32, &str) -> Option<f64>,
        history: &dyn Fn(u32) -> Option<&'h History>,
    ) -> TargetValue {
        let missing = TargetValue {
            value: f64::NAN,
            residual: MISSING_RESIDUAL,
        };
        let signed = |v: f64, aim: f64| TargetValue {
            value: v,
            residual: (v - aim) / self.tolerance,
        };
        match &self.spec {
            TargetSpec::Scalar {
                metric: m, case, ..
            } => metric(*case, m).map_or(missing, |v| signed(v, self.aim())),
            TargetSpec::Difference {
                metric: m,
                case,
                minus_case,
                ..
            } => match (metric(*case, m), metric(*minus_case, m)) {
                (Some(a), Some(b)) => signed(a - b, self.aim()),
                _ => missing,
            },
            TargetSpec::Ordering {
                metric: m,
                below,
                above,
                margin,
                ..
            } => match (metric(*below, m), metric(*above, m)) {
                (Some(a), Some(b)) => TargetValue {
                    value: a - b,
                    residual: (a - b + margin).max(0.0) / self.tolerance,
                },
                _ => missing,
            },
            TargetSpec::Boolean {
                metric: m,
                case,
                value,
                ..
            } => metric(*case, m).map_or(missing, |v| TargetValue {
                value: v,
                residual: ((v != 0.0) != *value) as u8 as f64,
            }),
            TargetSpec::Curve { case, .. } => {
                let c = self.curve.as_ref().expect("a curve target has its curve");
                let Some(model) = history(*case).and_then(|h| c.model_curve(h)) else {
                    return missing;
                };
                match (c.compare(&model), c.rating) {
                    (Some(r), CurveRating::Iso18571) => TargetValue {
                        value: r,
                        residual: (1.0 - r) / c.tolerance,
                    },
                    (Some(rms), CurveRating::L2) => TargetValue {
                        value: rms,
                        residual: rms / c.tolerance,
                    },
                    (None, _) => missing,
                }
            }
        }
    }
}

/// What checking a target needs: the config's name and directory, the base model config.
pub struct TargetCheck<'a> {
    pub source: &'a str,
    pub dir: &'a Path,
    pub base: &'a LoadedConfig,
}

impl TargetCheck<'_> {
    /// Check `targets[i]` and load what it needs.
    pub fn target(&self, i: usize, spec: &TargetSpec) -> Result<Target, InputError> {
        let at = |k: &str| format!("targets[{i}].{k}");
        let err = |k: &str, msg: String| InputError::new(self.source, at(k), msg);
        let ids: Vec<u32> = self.base.config.cases.iter().map(|c| c.id).collect();
        let case_field = match spec {
            TargetSpec::Ordering { .. } => ["below", "above"],
            TargetSpec::Difference { .. } => ["case", "minus_case"],
            _ => ["case", "case"],
        };
        for (c, field) in spec.cases().into_iter().zip(case_field) {
            if !ids.contains(&c) {
                return Err(err(
                    field,
                    format!(
                        "case {c} is not one of {}'s cases {ids:?}",
                        self.base.source
                    ),
                ));
            }
        }
        if let [a, b] = spec.cases()[..] {
            if a == b && !matches!(spec, TargetSpec::Scalar { .. }) {
                return Err(err(case_field[1], format!("compares case {a} with itself")));
            }
        }
        let weight = spec.weight().unwrap_or(1.0);
        if !(weight.is_finite() && weight > 0.0) {
            return Err(err(
                "weight",
                format!("must be a positive number (got {weight})"),
            ));
        }
        let name = match spec.given_name() {
            Some(n) => {
                let ok = !n.is_empty()
                    && n.len() <= 64
                    && n.chars()
                        .all(|c| c.is_ascii_alphanumeric() || "_.-".contains(c));
                if !ok {
                    return Err(err(
                        "name",
                        format!(
                            "`{}`: a name is 1 to 64 letters, digits, `_`, `.` or `-` (it \
                             heads CSV columns)",
                            crate::error::excerpt(n, 40)
                        ),
                    ));
                }
                n.to_string()
            }
            None => spec.default_name(),
        };
        let mut target = Target {
            name,
            spec: spec.clone(),
            weight,
            tolerance: 1.0,
            curve: None,
        };
        match spec {
            TargetSpec::Scalar {
                metric,
                value,
                rel_tol,
                abs_tol,
                ..
            }
            | TargetSpec::Difference {
                metric,
                value,
                rel_tol,
                abs_tol,
                ..
            } => {
                self.metric(i, metric, Kind::Continuous)?;
                if !value.is_finite() {
                    return Err(err(
                        "value",
                        format!("must be a finite number (got {value})"),
                    ));
                }
                target.tolerance = match (rel_tol, abs_tol) {
                    (Some(r), None) if r.is_finite() && *r > 0.0 && *value != 0.0 => {
                        r * value.abs()
                    }
                    (Some(_), None) if *value == 0.0 => {
                        return Err(err(
                            "rel_tol",
                            "a relative tolerance of a value of 0 is 0: give abs_tol".into(),
                        ))
                    }
                    (None, Some(a)) if a.is_finite() && *a > 0.0 => *a,
                    (Some(t), None) | (None, Some(t)) => {
                        let which = if rel_tol.is_some() {
                            "rel_tol"
                        } else {
                            "abs_tol"
                        };
                        return Err(err(which, format!("must be a positive number (got {t})")));
                    }
                    _ => {
                        return Err(err(
                            "rel_tol",
                            "give exactly one of rel_tol (a share of |value|) and abs_tol (in \
                             the metric's unit)"
                                .into(),
                        ))
                    }
                };
            }
            TargetSpec::Ordering {
                metric,
                margin,
                abs_tol,
                ..
            } => {
                self.metric(i, metric, Kind::Continuous)?;
                if !margin.is_finite() || *margin < 0.0 {
                    return Err(err("margin", format!("must be 0 or more (got {margin})")));
                }
                if !(abs_tol.is_finite() && *abs_tol > 0.0) {
                    return Err(err(
                        "abs_tol",
                        format!("must be a positive number (got {abs_tol})"),
                    ));
                }
                target.tolerance = *abs_tol;
            }
            TargetSpec::Boolean { metric, .. } => self.metric(i, metric, Kind::Flag)?,
            TargetSpec::Curve {
                file,
                channel,
                window_s,
                rating,
                tolerance,
                ..
            } => target.curve = Some(self.curve(i, file, channel, *window_s, *rating, *tolerance)?),
        }
        Ok(target)
    }

    /// The metric is a column of the base config, of the kind the target compares.
    fn metric(&self, i: usize, name: &str, kind: Kind) -> Result<(), InputError> {
        let key = format!("targets[{i}].metric");
        match super::load::column_kind(self.base, name) {
            Some(k) if k == kind => Ok(()),
            Some(Kind::Flag) => Err(InputError::new(
                self.source,
                key,
                format!("`{name}` is a flag: compare it with kind = \"boolean\""),
            )),
            Some(Kind::Continuous) => Err(InputError::new(
                self.source,
                key,
                format!("`{name}` is not a flag: a boolean target needs one"),
            )),
            None => Err(InputError::new(
                self.source,
                key,
                format!(
                    "unknown metric `{}`: not an output of {} (the columns of summary.csv)",
                    crate::error::excerpt(name, 60),
                    self.base.source
                ),
            )),
        }
    }

    fn curve(
        &self,
        i: usize,
        file: &str,
        channel: &str,
        window_s: [f64; 2],
        rating: CurveRating,
        tolerance: Option<f64>,
    ) -> Result<CurveTarget, InputError> {
        let err =
            |k: &str, msg: String| InputError::new(self.source, format!("targets[{i}].{k}"), msg);
        let Some(index) = HISTORY_COLUMNS
            .iter()
            .position(|(n, _)| *n == channel && *n != "t_s")
        else {
            let names: Vec<&str> = HISTORY_COLUMNS[1..].iter().map(|(n, _)| *n).collect();
            return Err(err(
                "channel",
                format!(
                    "unknown history channel `{}`: one of {}",
                    crate::error::excerpt(channel, 60),
                    names.join(", ")
                ),
            ));
        };
        let [t0, t1] = window_s;
        let s = &self.base.config.schedule;
        // The history's last sample is at t_end_s only to rounding: one sample's margin.
        let last = s.t_end_s - s.output_period_s;
        if !(t0.is_finite() && t1.is_finite() && t0 < t1) || t0 < s.t0_s || t1 > last {
            return Err(err(
                "window_s",
                format!(
                    "[{t0}, {t1}] must be increasing and inside the model's histories, {} s to \
                     {last} s from contact (the run's end less one output period)",
                    s.t0_s
                ),
            ));
        }
        let samples = ((t1 - t0) / ISO_DT_S + 1e-9).floor() as usize + 1;
        if samples < MIN_SAMPLES {
            return Err(err(
                "window_s",
                format!("holds {samples} samples at 10 kHz: at least {MIN_SAMPLES} are rated"),
            ));
        }
        let tolerance = match (rating, tolerance) {
            (CurveRating::Iso18571, None) => ISO_DEFAULT_TOLERANCE,
            (CurveRating::L2, None) => {
                return Err(err(
                    "tolerance",
                    "an l2 target needs the RMS difference that counts one tolerance, in the \
                     channel's unit"
                        .into(),
                ))
            }
            (_, Some(t)) if t.is_finite() && t > 0.0 => t,
            (_, Some(t)) => {
                return Err(err(
                    "tolerance",
                    format!("must be a positive number (got {t})"),
                ))
            }
        };
        if file.trim().is_empty() {
            return Err(err("file", "is empty: name the curve's CSV file".into()));
        }
        // The curve file's own errors (its line) under the config's key that names it.
        let path = self.dir.join(file);
        let curve = Curve::read(&path).map_err(|e| err("file", e.to_string()))?;
        let reference = curve
            .resample(t0, t1, ISO_DT_S)
            .map_err(|e| err("window_s", e.to_string()))?;
        if rating == CurveRating::Iso18571 && reference.iter().all(|v| *v == 0.0) {
            return Err(err(
                "file",
                format!(
                    "{} is zero over the window: ISO/TS 18571's corridor has no width",
                    path.display()
                ),
            ));
        }
        Ok(CurveTarget {
            file: path,
            channel: index,
            t0_s: t0,
            t1_s: t1,
            reference,
            rating,
            tolerance,
        })
    }
}
