//! CPU-vs-GPU consistency: per metric the largest and the 99.9th-percentile relative difference
//! (with an absolute floor near zero), boolean agreement, and exact step counts.

use std::collections::BTreeMap;

use crate::catalogue::history::History;
use crate::catalogue::{self, Column, Kind, PeakTime, Unit, Value};
use crate::model::Outputs;

/// The tolerance on continuous metrics, applied to the 99.9th percentile (the largest
/// difference is reported too: a peak whose time jumps between two near-equal local maxima is a
/// legitimate one-in-thousands outlier).
pub const REL_TOL: f64 = 0.005;
/// Booleans must agree in at least this fraction of scenarios.
pub const FLAG_AGREEMENT: f64 = 0.999;

/// The accuracy gate of an integrator against a converged reference (`verify --accuracy`):
/// the same floors and percentile, a tighter tolerance.
pub const ACCURACY_REL_TOL: f64 = 0.001;

/// Metrics that measure a float type's own error (the energy residual, the speed solve's
/// remainder): each path checks them against its tolerance and the resulting `status` is
/// compared, but their values differ by design (f64 round-off 1e-12, f32 1e-5). The solver's
/// cost counters (steps, rejected steps, right-hand sides) are not compared as metrics either.
pub const PRECISION_DIAGNOSTICS: &[&str] = &[
    "energy_residual_frac",
    "v0_error_mps",
    "steps",
    "steps_rejected",
    "rhs_evals",
];

/// What a comparison holds the compared path to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// On every continuous metric's 99.9th-percentile relative difference.
    pub rel: f64,
    /// Whether step counts are judged (like booleans): the same fixed schedule on both paths.
    /// An adaptive solver's counts differ between float types, and between methods, by design.
    pub steps: bool,
}

impl Tolerance {
    /// `verify`'s: GPU f32 against CPU f64.
    pub const VERIFY: Tolerance = Tolerance {
        rel: REL_TOL,
        steps: true,
    };
}

/// The absolute floor of a metric: differences of values below it are taken relative to it.
pub fn floor_for(name: &str, unit: Unit) -> f64 {
    match (name, unit) {
        ("hic15", _) => 5.0,
        (_, Unit::Kmh) => 0.5,
        (_, Unit::Deg) => 0.1,
        (_, Unit::M) => 0.005,
        (_, Unit::Kn) => 1.0,
        (_, Unit::G) => 0.5,
        (_, Unit::S) => 0.002,
        (_, Unit::Degps2) => 20.0,
        (_, Unit::Radps2) => 20.0,
        (_, Unit::Radps) => 0.1,
        (_, Unit::Mps) => 0.05,
        (_, Unit::J) => 500.0,
        (_, Unit::N) => 20.0,
        (_, Unit::Probability) => 1e-2,
        _ => 0.01,
    }
}

#[derive(Debug, Clone)]
pub struct MetricDiff {
    pub name: String,
    pub floor: f64,
    pub max_rel: f64,
    pub p999_rel: f64,
    pub worst_scenario: usize,
    /// The worst scenario's values on the reference and the compared path.
    pub worst_reference: Option<f64>,
    pub worst_other: Option<f64>,
    /// Scenarios of a time-of-extremum metric whose times differ past the tolerance and were
    /// judged instead by the reference signal's value at the compared path's time.
    pub judged_by_value: usize,
    pub ok: bool,
}

#[derive(Debug, Clone)]
pub struct FlagDiff {
    pub name: String,
    pub agreement: f64,
    pub ok: bool,
}

#[derive(Debug, Clone)]
pub struct Report {
    pub n: usize,
    pub metrics: Vec<MetricDiff>,
    pub flags: Vec<FlagDiff>,
    /// Scenarios whose RK4 step counts differ (a shader loop cut short shows here).
    pub step_mismatches: usize,
    pub status_mismatches: usize,
    /// The first scenario whose step count, and whose status, differ: (index, reference,
    /// compared).
    pub first_step_mismatch: Option<(usize, u32, u32)>,
    pub first_status_mismatch: Option<(usize, u32, u32)>,
    pub tolerance: Tolerance,
}

impl Report {
    /// Every tolerance holds. Step counts and statuses are judged like booleans (99.9 %): a
    /// rails-off or bottoming event one step apart between f32 and f64 changes the count by a
    /// few steps legitimately; a shader loop cut short loses thousands. Tests against the same
    /// float type require them all equal.
    pub fn ok(&self) -> bool {
        let frac = |k: usize| {
            if self.n == 0 {
                0.0
            } else {
                k as f64 / self.n as f64
            }
        };
        (!self.tolerance.steps || frac(self.step_mismatches) <= 1.0 - FLAG_AGREEMENT)
            && frac(self.status_mismatches) <= 1.0 - FLAG_AGREEMENT
            && self.metrics.iter().all(|m| m.ok)
            && self.flags.iter().all(|f| f.ok)
    }

    /// One line per broken tolerance: what it is, what was measured, and the scenario that
    /// broke it worst (`describe(i)` gives scenario i's inputs).
    pub fn failures(&self, describe: &dyn Fn(usize) -> String) -> Vec<String> {
        let mut out = Vec::new();
        let cell = |v: Option<f64>| v.map(|x| format!("{x}")).unwrap_or_else(|| "none".into());
        for m in self.metrics.iter().filter(|m| !m.ok) {
            out.push(format!(
                "{}: 99.9th-percentile relative difference {:.3e} exceeds the tolerance {:.1e} \
                 (differences below {} count relative to it); worst: scenario {} ({}): \
                 reference {}, compared {}",
                m.name,
                m.p999_rel,
                self.tolerance.rel,
                m.floor,
                m.worst_scenario,
                describe(m.worst_scenario),
                cell(m.worst_reference),
                cell(m.worst_other)
            ));
        }
        for f in self.flags.iter().filter(|f| !f.ok) {
            out.push(format!(
                "{}: agrees in {:.3} % of scenarios, the tolerance is {:.1} %",
                f.name,
                100.0 * f.agreement,
                100.0 * FLAG_AGREEMENT
            ));
        }
        let allowed = ((1.0 - FLAG_AGREEMENT) * self.n as f64).floor() as usize;
        let status = crate::catalogue::status_name;
        for (what, k, first, show, judged) in [
            (
                "step counts",
                self.step_mismatches,
                self.first_step_mismatch,
                &(|v: u32| v.to_string()) as &dyn Fn(u32) -> String,
                self.tolerance.steps,
            ),
            (
                "statuses",
                self.status_mismatches,
                self.first_status_mismatch,
                &status,
                true,
            ),
        ] {
            if judged && k > allowed {
                let first = first
                    .map(|(i, a, b)| {
                        format!(
                            "; first: scenario {i} ({}): reference {}, compared {}",
                            describe(i),
                            show(a),
                            show(b)
                        )
                    })
                    .unwrap_or_default();
                out.push(format!(
                    "{what} differ in {k} of {} scenarios; at most {allowed} ({:.1} % of them) \
                     may{first}",
                    self.n,
                    100.0 * (1.0 - FLAG_AGREEMENT)
                ));
            }
        }
        out
    }

    pub fn table(&self) -> String {
        let mut s = format!(
            "{:<30} {:>10} {:>12} {:>12}  {}\n",
            "metric", "floor", "max rel", "p99.9 rel", ""
        );
        for m in &self.metrics {
            let by_value = match m.judged_by_value {
                0 => String::new(),
                k => format!(" ({k} by the value at the compared time)"),
            };
            s.push_str(&format!(
                "{:<30} {:>10.3e} {:>12.3e} {:>12.3e}  {}{by_value}\n",
                m.name,
                m.floor,
                m.max_rel,
                m.p999_rel,
                if m.ok { "ok" } else { "FAIL" }
            ));
        }
        for f in &self.flags {
            s.push_str(&format!(
                "{:<30} agreement {:>8.4}              {}\n",
                f.name,
                f.agreement,
                if f.ok { "ok" } else { "FAIL" }
            ));
        }
        s.push_str(&format!(
            "{} scenarios; step counts differ in {} ({}); status differs in {}\n",
            self.n,
            self.step_mismatches,
            if self.tolerance.steps {
                "gated: fixed steps must match"
            } else {
                "a diagnostic, not gated: each float type places its own adaptive steps"
            },
            self.status_mismatches
        ));
        s
    }
}

fn rel(a: Value, b: Value, floor: f64) -> f64 {
    match (a.num(), b.num()) {
        (Some(x), Some(y)) if x.is_finite() && y.is_finite() => {
            (x - y).abs() / x.abs().max(y.abs()).max(floor)
        }
        (None, None) => 0.0,
        _ => f64::INFINITY,
    }
}

/// The reference path's time histories of some scenarios (by index), for the times of
/// extrema: a signal with two near-equal peaks has its time jump between them with the last
/// bit, and what such a time means is "the signal is at its extremum here". Where the two
/// paths' times differ past the tolerance, the compared time is judged by the reference's
/// signal there: within the tolerance of the reference's extremum (at the extremum metric's
/// floor), it names the extremum as well as the reference's own time does.
pub type ReferenceHistories = BTreeMap<usize, History>;

/// Compare `other` against `reference`, scenario by scenario, at `verify`'s tolerance.
pub fn compare(columns: &[Column], reference: &[Outputs], other: &[Outputs]) -> Report {
    compare_at(columns, reference, other, Tolerance::VERIFY)
}

/// Compare `other` against `reference`, scenario by scenario, at `tolerance`; times of extrema
/// by their values alone.
pub fn compare_at(
    columns: &[Column],
    reference: &[Outputs],
    other: &[Outputs],
    tolerance: Tolerance,
) -> Report {
    compare_with(
        columns,
        reference,
        other,
        tolerance,
        &ReferenceHistories::new(),
    )
}

/// The scenarios whose time of some extremum differs past the tolerance: those whose reference
/// histories `compare_with` needs.
pub fn peak_time_outliers(
    columns: &[Column],
    reference: &[Outputs],
    other: &[Outputs],
    tolerance: Tolerance,
) -> Vec<usize> {
    (0..reference.len())
        .filter(|&i| {
            columns.iter().any(|c| {
                catalogue::peak_time(&c.name).is_some()
                    && rel(
                        c.get(&reference[i]),
                        c.get(&other[i]),
                        floor_for(&c.name, c.unit),
                    ) > tolerance.rel
            })
        })
        .collect()
}

/// The relative difference the reference signal's value at the compared path's time makes
/// against the reference's extremum; None without the history or the values.
fn at_compared_time(
    peak: &PeakTime,
    columns: &[Column],
    reference: &Outputs,
    other: &Outputs,
    history: Option<&History>,
) -> Option<f64> {
    let column = |name: &str| columns.iter().find(|c| c.name == name);
    let (time, value) = (column(peak.time)?, column(peak.value)?);
    let t_other = time.get(other).num()?;
    let extremum = value.get(reference).num()?;
    let there = history?.value_at(peak.channel, t_other)?;
    Some(rel(
        Value::Num(extremum),
        Value::Num(there),
        floor_for(&value.name, value.unit),
    ))
}

/// `compare_at`, with the reference's histories of `peak_time_outliers` to judge the times of
/// extrema by (see `ReferenceHistories`); a scenario without one is judged by its times.
pub fn compare_with(
    columns: &[Column],
    reference: &[Outputs],
    other: &[Outputs],
    tolerance: Tolerance,
    histories: &ReferenceHistories,
) -> Report {
    assert_eq!(reference.len(), other.len());
    let n = reference.len();
    let mut metrics = Vec::new();
    let mut flags = Vec::new();
    for col in columns
        .iter()
        .filter(|c| !PRECISION_DIAGNOSTICS.contains(&c.name.as_str()))
    {
        match col.kind {
            Kind::Continuous => {
                let floor = floor_for(&col.name, col.unit);
                let mut judged_by_value = 0;
                let mut d: Vec<(f64, usize)> = (0..n)
                    .map(|i| {
                        let d = rel(col.get(&reference[i]), col.get(&other[i]), floor);
                        let peak = catalogue::peak_time(&col.name).filter(|_| d > tolerance.rel);
                        let by_value = peak.and_then(|peak| {
                            let h = histories.get(&i);
                            at_compared_time(peak, columns, &reference[i], &other[i], h)
                        });
                        match by_value {
                            Some(v) => {
                                judged_by_value += 1;
                                (v, i)
                            }
                            None => (d, i),
                        }
                    })
                    .collect();
                d.sort_by(|a, b| a.0.total_cmp(&b.0));
                let (max_rel, worst_scenario) = d.last().copied().unwrap_or((0.0, 0));
                let k = ((n as f64 * 0.999).ceil() as usize).clamp(1, n.max(1)) - 1;
                let p999_rel = d.get(k).map(|x| x.0).unwrap_or(0.0);
                metrics.push(MetricDiff {
                    name: col.name.clone(),
                    floor,
                    max_rel,
                    p999_rel,
                    worst_scenario,
                    worst_reference: col.get(&reference[worst_scenario]).num(),
                    worst_other: col.get(&other[worst_scenario]).num(),
                    judged_by_value,
                    ok: p999_rel <= tolerance.rel,
                });
            }
            Kind::Flag => {
                let agree = (0..n)
                    .filter(|&i| col.get(&reference[i]) == col.get(&other[i]))
                    .count();
                let agreement = if n == 0 { 1.0 } else { agree as f64 / n as f64 };
                flags.push(FlagDiff {
                    name: col.name.clone(),
                    agreement,
                    ok: agreement >= FLAG_AGREEMENT,
                });
            }
        }
    }
    let step_mismatches = (0..n)
        .filter(|&i| reference[i].steps != other[i].steps)
        .count();
    let status_mismatches = (0..n)
        .filter(|&i| reference[i].status != other[i].status)
        .count();
    let first = |f: &dyn Fn(&Outputs) -> u32| {
        (0..n)
            .find(|&i| f(&reference[i]) != f(&other[i]))
            .map(|i| (i, f(&reference[i]), f(&other[i])))
    };
    Report {
        n,
        metrics,
        flags,
        step_mismatches,
        status_mismatches,
        first_step_mismatch: first(&|o| o.steps),
        first_status_mismatch: first(&|o| o.status),
        tolerance,
    }
}
