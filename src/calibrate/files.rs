//! The files a calibration writes: candidates.csv (every candidate), fit.csv (each target at
//! the base and at the fit), calibrated.toml (the base plus only the fitted keys), profiles.csv,
//! correlations.csv and identifiability.csv (what the targets pin), curves.csv (each curve
//! target's measured, base and calibrated curve). Numbers as `io::csv` writes them: shortest
//! round-trip decimals, empty cells for no value.

use super::load::LoadedCalibration;
use super::search::{Candidate, CandidateStatus, Searched, Stage};
use super::targets::{Target, TargetValue};
use crate::config::Config;
use crate::error::InputError;
use crate::io::csv::{fmt_f32, fmt_f64, CsvDoc};

/// A target's value as written: a scalar metric or a flag is an f32 output, written as the
/// runs' files write it (summary.csv of `paper` holds the same digits); a difference, a
/// margin, a rating or an RMS is computed in f64.
fn target_cell(t: &Target, v: f64) -> String {
    use super::config::TargetSpec;
    match t.spec {
        TargetSpec::Scalar { .. } | TargetSpec::Boolean { .. } => fmt_f32(v as f32),
        _ => fmt_f64(v),
    }
}

/// candidates.csv: one row per candidate in evaluation order.
pub fn candidates_csv(cal: &LoadedCalibration, s: &Searched) -> String {
    let names = cal.space.names();
    let mut header: Vec<String> = ["index", "stage", "generation", "run", "profiled"]
        .iter()
        .map(|h| h.to_string())
        .collect();
    header.extend(names.iter().map(|n| n.to_string()));
    header.push("objective".into());
    for t in &cal.targets {
        header.push(format!("{}_value", t.name));
        header.push(format!("{}_residual", t.name));
    }
    header.push("status".into());
    let refs: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut doc = CsvDoc::new(&refs);
    for c in &s.candidates {
        let mut row = vec![
            c.index.to_string(),
            c.stage.name().to_string(),
            c.generation.to_string(),
            c.run.map_or(String::new(), |r| r.to_string()),
            c.profiled.map_or(String::new(), |p| names[p].to_string()),
        ];
        row.extend(c.values.iter().map(|v| fmt_f64(*v)));
        row.push(fmt_f64(c.objective));
        for (t, v) in cal.targets.iter().zip(&c.targets) {
            row.push(target_cell(t, v.value));
            row.push(fmt_f64(v.residual));
        }
        row.push(c.status.text());
        doc.row(row);
    }
    doc.finish()
}

/// fit.csv: each target at the base and at the calibrated candidate.
pub fn fit_csv(cal: &LoadedCalibration, base: &Candidate, best: &Candidate) -> String {
    let mut doc = CsvDoc::new(&[
        "target",
        "kind",
        "cases",
        "weight",
        "tolerance",
        "target_value",
        "base_value",
        "calibrated_value",
        "base_residual",
        "calibrated_residual",
        "calibrated_cost",
    ]);
    for (i, t) in cal.targets.iter().enumerate() {
        let cases: Vec<String> = t.spec.cases().iter().map(|c| c.to_string()).collect();
        let (b, c): (&TargetValue, &TargetValue) = (&base.targets[i], &best.targets[i]);
        let tolerance = t.curve.as_ref().map_or(t.tolerance, |c| c.tolerance);
        doc.row([
            t.name.clone(),
            t.spec.kind().to_string(),
            cases.join(" "),
            fmt_f64(t.weight),
            fmt_f64(tolerance),
            fmt_f64(t.aim()),
            target_cell(t, b.value),
            target_cell(t, c.value),
            fmt_f64(b.residual),
            fmt_f64(c.residual),
            fmt_f64(c.cost(t.weight)),
        ]);
    }
    doc.finish()
}

/// The leaves of `new` that differ from `old`, as a table of the same shape (lists and arrays
/// of tables whole: a config's base merges tables key by key and replaces the rest).
fn changed(old: &toml::Table, new: &toml::Table) -> toml::Table {
    let mut out = toml::Table::new();
    for (k, v) in new {
        match (old.get(k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => {
                let sub = changed(a, b);
                if !sub.is_empty() {
                    out.insert(k.clone(), toml::Value::Table(sub));
                }
            }
            (Some(a), b) if a == b => {}
            _ => {
                out.insert(k.clone(), v.clone());
            }
        }
    }
    out
}

/// calibrated.toml: `base = ` the base model config (its absolute path) and only the keys the
/// fit changed, so that `crashsweep paper --config calibrated.toml` on `backend` (the
/// `--backend`/`--precision` the fit ran on, written into its header) runs exactly the fit.
pub fn calibrated_toml(
    cal: &LoadedCalibration,
    fitted: &Config,
    best: &Candidate,
    base_objective: f64,
    backend: &str,
) -> Result<String, InputError> {
    let table = |c: &Config| {
        toml::Table::try_from(c).map_err(|e| InputError::new(&cal.source, "", e.to_string()))
    };
    let diff = changed(&table(&cal.base.config)?, &table(fitted)?);
    let base = std::fs::canonicalize(&cal.base_path).unwrap_or_else(|_| cal.base_path.clone());
    let mut head = toml::Table::new();
    head.insert(
        "base".into(),
        toml::Value::String(base.display().to_string()),
    );
    let body =
        toml::to_string(&diff).map_err(|e| InputError::new(&cal.source, "", e.to_string()))?;
    let mut s = String::new();
    s.push_str(&format!(
        "# Calibrated by `crashsweep calibrate {}`: candidate {} ({}), objective {} (the base's \
         {}).\n# The base model config and only the keys the fit changed; run it on the backend \
         it was fitted on:\n#   crashsweep paper --config calibrated.toml {backend}\n",
        cal.source,
        best.index,
        best.stage.name(),
        fmt_f64(best.objective),
        fmt_f64(base_objective)
    ));
    for (p, v) in cal.space.parameters.iter().zip(&best.values) {
        s.push_str(&format!(
            "# {} = {} (fitted in [{}, {}]{})\n",
            p.name,
            fmt_f64(*v),
            fmt_f64(p.lo),
            fmt_f64(p.hi),
            if p.factor {
                ", a factor on every element"
            } else {
                ""
            }
        ));
    }
    s.push_str(&toml::to_string(&head).expect("a string"));
    s.push('\n');
    s.push_str(&body);
    Ok(s)
}

/// profiles.csv: the objective along each parameter through the optimum.
pub fn profiles_csv(cal: &LoadedCalibration, s: &Searched) -> String {
    let mut doc = CsvDoc::new(&["parameter", "value", "unit", "objective", "status"]);
    for c in s.candidates.iter().filter(|c| c.stage == Stage::Profile) {
        let i = c.profiled.expect("a profile point names its parameter");
        let p = &cal.space.parameters[i];
        doc.row([
            p.name.clone(),
            fmt_f64(c.values[i]),
            fmt_f64(p.unit(c.values[i])),
            fmt_f64(c.objective),
            c.status.text(),
        ]);
    }
    doc.finish()
}

/// correlations.csv: the correlation matrix of CMA-ES's final covariance.
pub fn correlations_csv(cal: &LoadedCalibration, s: &Searched) -> String {
    let names = cal.space.names();
    let mut header = vec!["parameter"];
    header.extend(names.iter().copied());
    let mut doc = CsvDoc::new(&header);
    for (i, n) in names.iter().enumerate() {
        let mut row = vec![n.to_string()];
        row.extend((0..names.len()).map(|j| {
            s.correlations
                .get(i)
                .and_then(|r| r.get(j))
                .map_or(String::new(), |v| fmt_f64(*v))
        }));
        doc.row(row);
    }
    doc.finish()
}

/// What the targets say about one parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Identifiability {
    /// The share of the parameter's (scaled) range where the profiled objective stays within
    /// one (one tolerance on one target) of the optimum's.
    pub width: f64,
    /// The parameter it correlates with most in CMA-ES's final covariance, and how much.
    pub partner: Option<(usize, f64)>,
    pub verdict: &'static str,
}

/// |r| at or above this: the two parameters trade against each other (a ratio, a sum).
pub const TRADED_CORRELATION: f64 = 0.9;

/// Each parameter's identifiability, from its profile and the final covariance.
pub fn identifiability(cal: &LoadedCalibration, s: &Searched) -> Vec<Identifiability> {
    let d = cal.space.dim();
    let best = s.candidates[s.best].objective;
    (0..d)
        .map(|i| {
            let points: Vec<&Candidate> = s
                .candidates
                .iter()
                .filter(|c| c.stage == Stage::Profile && c.profiled == Some(i))
                .collect();
            let within = points
                .iter()
                .filter(|c| c.status == CandidateStatus::Ok && c.objective <= best + 1.0)
                .count();
            let width = if points.len() > 1 {
                (within.saturating_sub(1)) as f64 / (points.len() - 1) as f64
            } else {
                f64::NAN
            };
            let partner = (0..d)
                .filter(|&j| j != i)
                .filter_map(|j| Some((j, *s.correlations.get(i)?.get(j)?)))
                .filter(|(_, r)| r.is_finite())
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
            let traded = partner.is_some_and(|(_, r)| r.abs() >= TRADED_CORRELATION);
            let verdict = if width.is_nan() && !traded {
                "unprofiled"
            } else if width >= 0.9 {
                "free"
            } else if traded {
                "traded"
            } else if width <= 0.25 {
                "pinned"
            } else {
                "weakly pinned"
            };
            Identifiability {
                width,
                partner,
                verdict,
            }
        })
        .collect()
}

/// identifiability.csv: one row per parameter.
pub fn identifiability_csv(cal: &LoadedCalibration, s: &Searched) -> String {
    let mut doc = CsvDoc::new(&[
        "parameter",
        "lo",
        "hi",
        "base_value",
        "calibrated_value",
        "profile_width",
        "cmaes_sd_unit",
        "partner",
        "correlation",
        "verdict",
    ]);
    let names = cal.space.names();
    for (i, (p, id)) in cal
        .space
        .parameters
        .iter()
        .zip(identifiability(cal, s))
        .enumerate()
    {
        doc.row([
            p.name.clone(),
            fmt_f64(p.lo),
            fmt_f64(p.hi),
            fmt_f64(p.base_value),
            fmt_f64(s.candidates[s.best].values[i]),
            fmt_f64(id.width),
            s.std_devs.get(i).map_or(String::new(), |v| fmt_f64(*v)),
            id.partner
                .map_or(String::new(), |(j, _)| names[j].to_string()),
            id.partner.map_or(String::new(), |(_, r)| fmt_f64(r)),
            id.verdict.to_string(),
        ]);
    }
    doc.finish()
}

/// curves.csv: each curve target's measured curve and the model's at the base and at the fit,
/// at 10 kHz over its window.
pub fn curves_csv(
    cal: &LoadedCalibration,
    base: &[Option<Vec<f64>>],
    fit: &[Option<Vec<f64>>],
) -> String {
    let mut doc = CsvDoc::new(&["target", "t_s", "measured", "base", "calibrated"]);
    let curves = cal
        .targets
        .iter()
        .filter_map(|t| Some((t, t.curve.as_ref()?)));
    for ((t, c), (b, f)) in curves.zip(base.iter().zip(fit)) {
        for (k, m) in c.reference.iter().enumerate() {
            let at = |v: &Option<Vec<f64>>| {
                v.as_ref()
                    .and_then(|v| v.get(k))
                    .map_or(String::new(), |x| fmt_f64(*x))
            };
            doc.row([
                t.name.clone(),
                fmt_f64(c.t0_s + k as f64 * crate::io::curve::ISO_DT_S),
                fmt_f64(*m),
                at(b),
                at(f),
            ]);
        }
    }
    doc.finish()
}
