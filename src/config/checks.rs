//! Validation of a parsed model config: every key within its declared range (`ranges`), then
//! the rules that tie keys together (cases, breakpoint tables, names, the step schedule
//! nesting, windows fitting the ring buffers). Each error names its key.

use super::schema::*;
use crate::error::InputError;
use crate::model::params::*;

pub(super) struct Check<'a> {
    pub(super) source: &'a str,
}

impl Check<'_> {
    fn err(&self, key: &str, msg: String) -> InputError {
        InputError::new(self.source, key, msg)
    }
    fn finite(&self, key: &str, v: f64) -> Result<(), InputError> {
        if v.is_finite() {
            Ok(())
        } else {
            Err(self.err(key, format!("must be a finite number (got {v})")))
        }
    }
    fn positive(&self, key: &str, v: f64) -> Result<(), InputError> {
        self.finite(key, v)?;
        if v > 0.0 {
            Ok(())
        } else {
            Err(self.err(key, format!("must be > 0 (got {v})")))
        }
    }
    /// `v` as a whole number of `unit`-long ticks.
    fn ticks(&self, key: &str, v: f64, unit: f64, unit_key: &str) -> Result<u32, InputError> {
        let n = (v / unit).round();
        if n < 1.0 || (n * unit - v).abs() > 1e-6 * v.abs().max(unit) || n > u32::MAX as f64 / 2.0 {
            return Err(self.err(
                key,
                format!("must be a whole multiple of `{unit_key}` = {unit} (got {v})"),
            ));
        }
        Ok(n as u32)
    }
    fn curve(&self, key: &str, c: &RailCurve) -> Result<(), InputError> {
        let n = c.deflection_m.len();
        if !(2..=CURVE_POINTS).contains(&n) {
            return Err(self.err(
                &format!("{key}.deflection_m"),
                format!("needs 2 to {CURVE_POINTS} breakpoints (got {n})"),
            ));
        }
        if c.force_kn.len() != n {
            return Err(self.err(
                &format!("{key}.force_kn"),
                format!("has {} values but deflection_m has {n}", c.force_kn.len()),
            ));
        }
        if c.deflection_m[0] != 0.0 {
            return Err(self.err(
                &format!("{key}.deflection_m"),
                format!("must start at 0 (contact), got {}", c.deflection_m[0]),
            ));
        }
        for i in 0..n {
            if i > 0 && c.deflection_m[i] <= c.deflection_m[i - 1] {
                return Err(self.err(
                    &format!("{key}.deflection_m"),
                    format!(
                        "must be strictly increasing: point {} ({}) is not above point {} ({})",
                        i,
                        c.deflection_m[i],
                        i - 1,
                        c.deflection_m[i - 1]
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Every key within its declared range (`ranges::KEY_RANGES`), whole numbers where it must.
fn check_ranges(k: &Check, c: &Config) -> Result<(), InputError> {
    use super::ranges::Get;
    for r in super::ranges::KEY_RANGES.iter() {
        // No allocation: this runs for every scenario a sweep resolves.
        let one;
        let values: &[f64] = match r.get {
            Get::One(f) => {
                one = [f(c)];
                &one
            }
            Get::Each(f) => f(c),
        };
        for &v in values {
            if !r.contains(v) {
                return Err(k.err(
                    r.key,
                    format!(
                        "{} is outside the valid range {} (docs/CONFIG_KEYS.md)",
                        super::ranges::short_value(v),
                        r.describe()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Every value-level check, each naming its key: the declared ranges, then the rules that tie
/// keys together.
pub fn validate(source: &str, c: &Config) -> Result<(), InputError> {
    validate_with(source, c, true)
}

/// `validate` for one scenario of a sweep, whose base config passed `validate`: every check a
/// drawn input can break. The risk curves' and limits' names and parameters live in arrays of
/// tables, which no sweep input reaches (inputs are scalar keys of tables), so they are not
/// checked again for every scenario.
pub fn validate_scenario(source: &str, c: &Config) -> Result<(), InputError> {
    validate_with(source, c, false)
}

fn validate_with(source: &str, c: &Config, columns: bool) -> Result<(), InputError> {
    let k = Check { source };
    check_ranges(&k, c)?;
    if c.cases.is_empty() {
        return Err(k.err("cases", "at least one [[cases]] entry is needed".into()));
    }
    for (i, case) in c.cases.iter().enumerate() {
        if case.id == 0 || c.cases[..i].iter().any(|o| o.id == case.id) {
            return Err(k.err(
                "cases.id",
                format!(
                    "case ids must be unique and >= 1 (entry {} has id {})",
                    i + 1,
                    case.id
                ),
            ));
        }
        if case.upc && !case.abs {
            return Err(k.err(
                "cases.upc",
                format!(
                    "case {}: UPC needs ABS braking (the paper's UPC cases are ABS + UPC)",
                    case.id
                ),
            ));
        }
    }
    k.curve("rails.upper", &c.rails.upper)?;
    k.curve("rails.lower", &c.rails.lower)?;
    validate_occupant(&k, c)?;
    if columns {
        validate_columns(&k, c)?;
    }
    schedule_ticks(&k, &c.schedule)?;
    criteria_samples(&k, c)?;
    Ok(())
}

fn validate_occupant(k: &Check, c: &Config) -> Result<(), InputError> {
    let o = &c.occupant;
    if o.shoulder_belt_contact_m > o.torso_length_m {
        return Err(k.err(
            "occupant.shoulder_belt_contact_m",
            format!(
                "must lie on the torso (<= torso_length_m = {})",
                o.torso_length_m
            ),
        ));
    }
    Ok(())
}

/// The risk curves and limits: the output columns they name, and their parameters.
fn validate_columns(k: &Check, c: &Config) -> Result<(), InputError> {
    if c.risks.len() > RISK_SLOTS {
        return Err(k.err(
            "risks",
            format!("at most {RISK_SLOTS} risk curves (got {})", c.risks.len()),
        ));
    }
    for (i, risk) in c.risks.iter().enumerate() {
        let key = |f: &str| format!("risks[{i}].{f}");
        if risk.name().is_empty() || c.risks[..i].iter().any(|o| o.name() == risk.name()) {
            return Err(k.err(
                &key("name"),
                format!(
                    "risk names must be unique and non-empty (`{}`)",
                    risk.name()
                ),
            ));
        }
        column_name_free(k, &key("name"), risk.name(), std::iter::empty())?;
        match *risk {
            RiskCurve::Lognormal { mu, sigma, .. } => {
                k.finite(&key("mu"), mu)?;
                k.positive(&key("sigma"), sigma)?;
            }
            RiskCurve::Logistic { a, b, .. } => {
                k.finite(&key("a"), a)?;
                k.finite(&key("b"), b)?;
            }
            RiskCurve::Weibull { scale, shape, .. } => {
                k.positive(&key("scale"), scale)?;
                k.positive(&key("shape"), shape)?;
            }
            RiskCurve::Threshold { limit, .. } => k.finite(&key("limit"), limit)?,
        }
    }
    if c.limits.len() > RISK_SLOTS {
        return Err(k.err(
            "limits",
            format!("at most {RISK_SLOTS} limits (got {})", c.limits.len()),
        ));
    }
    for (i, l) in c.limits.iter().enumerate() {
        if l.name.is_empty() || c.limits[..i].iter().any(|o| o.name == l.name) {
            return Err(k.err(
                &format!("limits[{i}].name"),
                format!("limit names must be unique and non-empty (`{}`)", l.name),
            ));
        }
        column_name_free(
            k,
            &format!("limits[{i}].name"),
            &l.name,
            c.risks.iter().map(|r| r.name()),
        )?;
        k.finite(&format!("limits[{i}].value"), l.value)?;
    }
    Ok(())
}

/// A risk or limit names a column of summary.csv and scenarios.csv: it may not be a metric's
/// name, nor another risk's (`others`).
fn column_name_free<'a>(
    k: &Check,
    key: &str,
    name: &str,
    mut others: impl Iterator<Item = &'a str>,
) -> Result<(), InputError> {
    if crate::catalogue::metric(name).is_some() {
        return Err(k.err(
            key,
            format!("`{name}` is the name of a summary metric; give the column its own name"),
        ));
    }
    if others.any(|o| o == name) {
        return Err(k.err(
            key,
            format!("`{name}` is also a risk curve's name; give the column its own name"),
        ));
    }
    Ok(())
}

/// Criteria sample grid and window lengths in samples, checked against the ring buffers.
pub(super) struct CriteriaSamples {
    pub(super) ticks: u32,
    pub(super) hic: u32,
    pub(super) clip: u32,
    pub(super) asi: u32,
}

pub(super) fn criteria_samples(k: &Check, c: &Config) -> Result<CriteriaSamples, InputError> {
    let cr = &c.criteria;
    let s = &c.schedule;
    let (tick, tick_key) = s.tick();
    let ticks = k.ticks(
        "criteria.sample_period_s",
        cr.sample_period_s,
        tick,
        tick_key,
    )?;
    let pre = (s.dt_precrash_s / tick).round() as u32;
    let post = (s.dt_post_s / tick).round() as u32;
    if ticks % pre != 0 || ticks % post != 0 {
        return Err(k.err(
            "criteria.sample_period_s",
            "must be a whole multiple of dt_precrash_s and dt_post_s".into(),
        ));
    }
    let window = |key: &str, v: f64, ring: usize| -> Result<u32, InputError> {
        let n = k.ticks(key, v, cr.sample_period_s, "criteria.sample_period_s")?;
        if n as usize >= ring {
            return Err(k.err(
                key,
                format!(
                    "spans {n} samples; at most {} fit the ring buffer (raise sample_period_s)",
                    ring - 1
                ),
            ));
        }
        Ok(n)
    };
    Ok(CriteriaSamples {
        ticks,
        hic: window(
            "criteria.hic_window_s",
            cr.hic_window_s,
            crate::model::criteria::HIC_RING,
        )?,
        clip: window(
            "criteria.clip_window_s",
            cr.clip_window_s,
            crate::model::criteria::CLIP_RING,
        )?,
        asi: window(
            "criteria.asi_window_s",
            cr.asi_window_s,
            crate::model::criteria::ASI_RING,
        )?,
    })
}

/// The step schedule in ticks (`Schedule::tick`), checked to nest exactly.
pub(super) struct Ticks {
    pub(super) pre_step: u32,
    pub(super) post_step: u32,
    pub(super) precrash: u32,
    pub(super) total: u32,
    pub(super) controller: u32,
    pub(super) output: u32,
    pub(super) fine_hold: u32,
    pub(super) dt_max: u32,
    pub(super) dt_initial: u32,
}

pub(super) fn schedule_ticks(k: &Check, s: &Schedule) -> Result<Ticks, InputError> {
    let (tick, unit) = s.tick();
    let pre_step = k.ticks("schedule.dt_precrash_s", s.dt_precrash_s, tick, unit)?;
    let post_step = k.ticks("schedule.dt_post_s", s.dt_post_s, tick, unit)?;
    let precrash = k.ticks(
        "schedule.t0_s",
        -s.t0_s,
        s.dt_precrash_s,
        "schedule.dt_precrash_s",
    )? * pre_step;
    let total = precrash
        + k.ticks(
            "schedule.t_end_s",
            s.t_end_s,
            s.dt_post_s,
            "schedule.dt_post_s",
        )? * post_step;
    let controller = k.ticks(
        "schedule.controller_period_s",
        s.controller_period_s,
        tick,
        unit,
    )?;
    let output = k.ticks("schedule.output_period_s", s.output_period_s, tick, unit)?;
    for (key, n) in [
        ("schedule.controller_period_s", controller),
        ("schedule.output_period_s", output),
    ] {
        if n % pre_step != 0 || n % post_step != 0 {
            return Err(k.err(key, "must be a whole multiple of dt_precrash_s and dt_post_s, so samples fall on step boundaries".into()));
        }
    }
    let fine_hold = (s.fine_hold_s / tick).round() as u32;
    // The adaptive solver's steps are whole ticks too (events then fall on exact ticks): its
    // largest and first step round down to ticks, at least one.
    let dt_max = ((s.dt_max_s / tick + 1e-9).floor() as u32).max(1);
    let dt_initial = ((s.dt_initial_s / tick + 1e-9).floor() as u32).clamp(1, dt_max);
    Ok(Ticks {
        dt_max,
        dt_initial,
        pre_step,
        post_step,
        precrash,
        total,
        controller,
        output,
        fine_hold,
    })
}
