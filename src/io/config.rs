//! Model configs (TOML): the serde structs, `--set` overrides, validation, and resolution into
//! the flat `Params` struct the integrators consume.
//!
//! Every field is required (a missing value is an error, never a silent default): the shipped
//! `configs/paper.toml` carries each default with its unit and provenance tag.

use super::error::InputError;
use crate::model::params::*;
use crate::model::risk::*;
use crate::model::suspension::static_loads;
use crate::model::tyre::burckhardt_mu_f64;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub schedule: Schedule,
    pub scenario: Scenario,
    pub options: Options,
    pub cases: Vec<CaseDef>,
    pub vehicle: Vehicle,
    pub suspension: Suspension,
    pub rails: Rails,
    pub bumper: Bumper,
    pub tyre: Tyre,
    pub abs: Abs,
    pub upc: Upc,
    pub occupant: Occupant,
    pub restraints: Restraints,
    pub seat: Seat,
    pub criteria: CriteriaConfig,
    pub risks: Vec<RiskCurve>,
    pub limits: Vec<Limit>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RestraintMode {
    Consistent,
    Paper,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Occupant {
    pub restraint_mode: RestraintMode,
    pub cg_height_nominal_m: f64,
    pub pelvis_mass_kg: f64,
    pub torso_mass_kg: f64,
    pub head_mass_kg: f64,
    pub torso_length_m: f64,
    pub head_length_m: f64,
    pub pelvis_offset_m: f64,
    pub pelvis_angle_deg: f64,
    pub shoulder_belt_contact_m: f64,
    pub dring_offset_m: f64,
    pub dring_angle_deg: f64,
    pub airbag_offset_m: f64,
    pub airbag_angle_deg: f64,
    pub pelvis_inertia_kgm2: f64,
    pub torso_inertia_kgm2: f64,
    pub head_inertia_kgm2: f64,
    pub hip_stiffness_nmprad: f64,
    pub neck_stiffness_nmprad: f64,
    pub joint_zeta: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restraints {
    pub belt_total_stiffness_npm: f64,
    pub belt_shoulder_share: f64,
    pub belt_zeta: f64,
    pub lap_slack_m: f64,
    pub shoulder_slack_m: f64,
    pub airbag_stiffness_npm: f64,
    pub airbag_zeta: f64,
    pub airbag_slack_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seat {
    pub pan_stiffness_npm: f64,
    pub pan_zeta: f64,
    pub back_stiffness_nmprad: f64,
    pub back_zeta: f64,
    pub headrest_stiffness_nmprad: f64,
    pub headrest_zeta: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriteriaConfig {
    pub occupant_window_s: f64,
    pub sample_period_s: f64,
    pub hic_window_s: f64,
    pub clip_window_s: f64,
    pub asi_window_s: f64,
    pub asi_limit_g: f64,
    pub bric_omega_crit_radps: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Criterion {
    Hic15,
    Bric,
    HeadAngAccRadps2,
    ChestClip3msG,
    Asi,
}

impl Criterion {
    /// The name risk.csv gives it (the config's spelling).
    pub fn name(self) -> &'static str {
        CRITERION_NAMES[self.index() as usize]
    }

    pub fn unit(self) -> crate::metrics::Unit {
        use crate::metrics::Unit;
        match self {
            Criterion::Hic15 | Criterion::Bric | Criterion::Asi => Unit::Dimensionless,
            Criterion::HeadAngAccRadps2 => Unit::Radps2,
            Criterion::ChestClip3msG => Unit::G,
        }
    }

    pub fn index(self) -> u32 {
        match self {
            Criterion::Hic15 => CRITERION_HIC15,
            Criterion::Bric => CRITERION_BRIC,
            Criterion::HeadAngAccRadps2 => CRITERION_HEAD_ANG_ACC,
            Criterion::ChestClip3msG => CRITERION_CHEST_CLIP,
            Criterion::Asi => CRITERION_ASI,
        }
    }
}

/// A risk curve: `kind` selects the formula and which coefficients it takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum RiskCurve {
    /// Φ((ln x − mu) / sigma)
    Lognormal {
        name: String,
        criterion: Criterion,
        mu: f64,
        sigma: f64,
    },
    /// 1 / (1 + exp(a − b x))
    Logistic {
        name: String,
        criterion: Criterion,
        a: f64,
        b: f64,
    },
    /// 1 − exp(−(x / scale)^shape)
    Weibull {
        name: String,
        criterion: Criterion,
        scale: f64,
        shape: f64,
    },
    /// 1 if x > limit, else 0
    Threshold {
        name: String,
        criterion: Criterion,
        limit: f64,
    },
}

impl RiskCurve {
    pub fn criterion(&self) -> Criterion {
        match self {
            RiskCurve::Lognormal { criterion, .. }
            | RiskCurve::Logistic { criterion, .. }
            | RiskCurve::Weibull { criterion, .. }
            | RiskCurve::Threshold { criterion, .. } => *criterion,
        }
    }

    pub fn name(&self) -> &str {
        match self {
            RiskCurve::Lognormal { name, .. }
            | RiskCurve::Logistic { name, .. }
            | RiskCurve::Weibull { name, .. }
            | RiskCurve::Threshold { name, .. } => name,
        }
    }
    /// (kind, criterion, a, b) as the model stores them.
    fn slots(&self) -> (u32, Criterion, f64, f64) {
        match *self {
            RiskCurve::Lognormal {
                criterion,
                mu,
                sigma,
                ..
            } => (RISK_LOGNORMAL, criterion, mu, sigma),
            RiskCurve::Logistic {
                criterion, a, b, ..
            } => (RISK_LOGISTIC, criterion, a, b),
            RiskCurve::Weibull {
                criterion,
                scale,
                shape,
                ..
            } => (RISK_WEIBULL, criterion, scale, shape),
            RiskCurve::Threshold {
                criterion, limit, ..
            } => (RISK_THRESHOLD, criterion, limit, 0.0),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Limit {
    pub name: String,
    pub criterion: Criterion,
    pub value: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule {
    pub t0_s: f64,
    pub t_end_s: f64,
    pub dt_precrash_s: f64,
    pub dt_crash_s: f64,
    pub dt_post_s: f64,
    pub fine_hold_s: f64,
    pub controller_period_s: f64,
    pub output_period_s: f64,
    pub v0_solve_iterations: u32,
    pub v0_guess_decel_mps2: f64,
    pub v0_tolerance_mps: f64,
    pub energy_residual_tolerance: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub impact_speed_kmh: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum D1Mode {
    Fix,
    Paper,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AbsModel {
    Slip,
    Ideal,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Options {
    pub d1_mode: D1Mode,
    pub abs_model: AbsModel,
    pub suspension_per_wheel: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseDef {
    pub id: u32,
    pub name: String,
    pub abs: bool,
    pub upc: bool,
    pub eb: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    pub mass_kg: f64,
    pub iyy_kgm2: f64,
    pub l_f_m: f64,
    pub l_r_m: f64,
    pub cg_height_m: f64,
    pub upper_rail_height_m: f64,
    pub lower_rail_height_m: f64,
    pub upper_rail_gap_m: f64,
    pub wheel_reach_m: f64,
    pub gravity_mps2: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suspension {
    pub k_front_npm: f64,
    pub k_rear_npm: f64,
    pub c_front_nspm: f64,
    pub c_rear_nspm: f64,
    pub travel_limit_m: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailCurve {
    pub deflection_m: Vec<f64>,
    pub force_kn: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rails {
    pub unload_stiffness_npm: f64,
    pub rebound_time_s: f64,
    pub force_scale: f64,
    pub upper: RailCurve,
    pub lower: RailCurve,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bumper {
    pub stroke_m: f64,
    pub damping_nspm: f64,
    pub cross_member_mass_kg: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tyre {
    pub radius_m: f64,
    pub wheel_inertia_kgm2: f64,
    pub slip_speed_floor_mps: f64,
    pub burckhardt_c1: f64,
    pub burckhardt_c2: f64,
    pub burckhardt_c3: f64,
    pub low_speed_mps: f64,
    pub slide_speed_mps: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Abs {
    pub target_slip: f64,
    pub actuator_lag_s: f64,
    pub torque_max_front_nm: f64,
    pub torque_max_rear_nm: f64,
    pub kp_nms_per_rad: f64,
    pub ki_nm_per_rad: f64,
    pub ideal_mu: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Upc {
    pub pitch_ref_deg: f64,
    pub pitch_scale_deg: f64,
    pub rate_scale_degps: f64,
    pub force_max_n: f64,
    pub actuator_lag_s: f64,
    pub grid_points: u32,
}

/// A config as read, with the name it is reported under.
#[derive(Debug, Clone)]
pub struct LoadedConfig {
    pub source: String,
    pub config: Config,
}

/// Read a TOML config, apply `key=value` overrides, parse and validate it.
pub fn load_config(path: &Path, sets: &[String]) -> Result<LoadedConfig, InputError> {
    let source = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(&source, "", format!("cannot read config: {e}")))?;
    parse_config(&source, &text, sets)
}

/// `load_config` on text already in memory (`source` names it in errors).
pub fn parse_config(source: &str, text: &str, sets: &[String]) -> Result<LoadedConfig, InputError> {
    let config: Config = if sets.is_empty() {
        toml::from_str(text).map_err(|e| toml_error(source, text, &e))?
    } else {
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| toml_error(source, text, &e))?;
        for set in sets {
            apply_set(&mut table, set)?;
        }
        let merged =
            toml::to_string(&table).map_err(|e| InputError::new(source, "", e.to_string()))?;
        toml::from_str(&merged).map_err(|e| {
            // Line numbers of the re-serialised text mean nothing to the user: key only.
            let at = toml_error(source, &merged, &e);
            let msg = e.message().trim().to_string();
            InputError::new(
                format!("{source} (with --set overrides)"),
                at.key,
                super::excerpt(&msg, 300),
            )
        })?
    };
    validate(source, &config)?;
    Ok(LoadedConfig {
        source: source.to_string(),
        config,
    })
}

pub fn toml_error(source: &str, text: &str, e: &toml::de::Error) -> InputError {
    // serde names a missing field in the message ("missing field `mass_kg`") and the span points
    // at its table; for an unknown field or a bad value the span points at the offending line.
    let msg = e.message().trim().to_string();
    let Some(span) = e.span() else {
        let key = msg.split('`').nth(1).unwrap_or("").to_string();
        return InputError::new(source, key, msg);
    };
    let pos = span.start.min(text.len());
    let line_no = text[..pos].matches('\n').count() + 1;
    let here = key_at(text, pos);
    let key = match msg.strip_prefix("missing field `") {
        Some(rest) => {
            let field = rest.split('`').next().unwrap_or("");
            if here.is_empty() {
                field.to_string()
            } else {
                format!("{here}.{field}")
            }
        }
        None => here,
    };
    InputError::new(source, key, format!("{msg} (line {line_no})"))
}

/// The dotted key at byte `pos`: a table header's path, or `table.key` for a `key = value` line.
fn key_at(text: &str, pos: usize) -> String {
    let line_start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    let header = |l: &str| {
        l.trim()
            .trim_start_matches('[')
            .split(']')
            .next()
            .unwrap_or("")
            .trim()
            .to_string()
    };
    let line = text[line_start..].lines().next().unwrap_or("").trim();
    if line.starts_with('[') {
        return header(line);
    }
    let key = line.split('=').next().unwrap_or("").trim();
    match text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
    {
        Some(h) => format!("{}.{key}", header(h)),
        None => key.to_string(),
    }
}

/// Apply one `section.key=value` override to a parsed TOML table. The key must already exist;
/// the value is TOML (`1300`, `true`, `[0, 0.1]`, `"ideal"`), a bare word is taken as a string.
pub fn apply_set(table: &mut toml::Table, set: &str) -> Result<(), InputError> {
    let Some((key, raw)) = set.split_once('=') else {
        return Err(InputError::new("--set", set, "expected key=value"));
    };
    let key = key.trim();
    let raw = raw.trim();
    if key.is_empty() || raw.is_empty() {
        return Err(InputError::new(
            "--set",
            set,
            "expected key=value with a key and a value",
        ));
    }
    let shown = super::excerpt(raw, 80);
    let value = parse_set_value(raw)
        .ok_or_else(|| InputError::new("--set", key, format!("cannot parse value `{shown}`")))?;
    let parts: Vec<&str> = key.split('.').collect();
    let (last, parents) = parts.split_last().expect("split yields at least one part");
    let mut node = table;
    for part in parents {
        node = match node.get_mut(*part) {
            Some(toml::Value::Table(t)) => t,
            _ => return Err(InputError::new("--set", key, "unknown key")),
        };
    }
    match node.get_mut(*last) {
        Some(toml::Value::Table(_)) => {
            Err(InputError::new("--set", key, "names a table, not a value"))
        }
        Some(slot) => {
            *slot = same_type(slot, value).ok_or_else(|| {
                InputError::new(
                    "--set",
                    key,
                    format!(
                        "`{shown}` is not {} like the config's `{}`",
                        type_name(slot),
                        super::excerpt(&slot.to_string(), 80)
                    ),
                )
            })?;
            Ok(())
        }
        None => Err(InputError::new("--set", key, "unknown key")),
    }
}

/// `new` as a value of the slot's type (an integer where a float is expected becomes a float),
/// or `None` when it cannot be one: caught here, with the `--set` named, rather than by serde
/// at a line of the re-serialised config.
fn same_type(slot: &toml::Value, new: toml::Value) -> Option<toml::Value> {
    use toml::Value::*;
    match (slot, new) {
        (Float(_), Integer(i)) => Some(Float(i as f64)),
        (Float(_), v @ Float(_))
        | (Integer(_), v @ Integer(_))
        | (String(_), v @ String(_))
        | (Boolean(_), v @ Boolean(_)) => Some(v),
        (Array(old), Array(items)) => {
            let numeric = old.iter().all(|x| x.is_float() || x.is_integer());
            if numeric {
                items
                    .into_iter()
                    .map(|x| match x {
                        Integer(i) => Some(Float(i as f64)),
                        v @ Float(_) => Some(v),
                        _ => None,
                    })
                    .collect::<Option<Vec<_>>>()
                    .map(Array)
            } else {
                Some(Array(items))
            }
        }
        _ => None,
    }
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::Float(_) | toml::Value::Integer(_) => "a number",
        toml::Value::String(_) => "a string",
        toml::Value::Boolean(_) => "true or false",
        toml::Value::Array(_) => "a list",
        _ => "a value",
    }
}

fn parse_set_value(raw: &str) -> Option<toml::Value> {
    let doc = format!("v = {raw}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => t.remove("v"),
        Err(_)
            if raw
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-') =>
        {
            Some(toml::Value::String(raw.to_string()))
        }
        Err(_) => None,
    }
}

struct Check<'a> {
    source: &'a str,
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
    for r in super::ranges::KEY_RANGES {
        for v in r.values(c) {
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
    if crate::metrics::metric(name).is_some() {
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
struct CriteriaSamples {
    ticks: u32,
    hic: u32,
    clip: u32,
    asi: u32,
}

fn criteria_samples(k: &Check, c: &Config) -> Result<CriteriaSamples, InputError> {
    let cr = &c.criteria;
    let s = &c.schedule;
    let ticks = k.ticks(
        "criteria.sample_period_s",
        cr.sample_period_s,
        s.dt_crash_s,
        "schedule.dt_crash_s",
    )?;
    let pre = (s.dt_precrash_s / s.dt_crash_s).round() as u32;
    let post = (s.dt_post_s / s.dt_crash_s).round() as u32;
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

/// A body-fixed point given as (distance, angle from vertical) from the CG, after the CG moves
/// by `dh` (up positive): the point stays on the body, so its vertical offset from the CG
/// changes by −dh.
fn shift_point(dist_m: f64, angle_deg: f64, dh_m: f64) -> (f64, f64) {
    let a = angle_deg.to_radians();
    let (horizontal, vertical) = (dist_m * a.sin(), dist_m * a.cos() - dh_m);
    (horizontal.hypot(vertical), horizontal.atan2(vertical))
}

/// The step schedule in ticks of `dt_crash_s`, checked to nest exactly.
struct Ticks {
    pre_step: u32,
    post_step: u32,
    precrash: u32,
    total: u32,
    controller: u32,
    output: u32,
    fine_hold: u32,
}

fn schedule_ticks(k: &Check, s: &Schedule) -> Result<Ticks, InputError> {
    let tick = s.dt_crash_s;
    let unit = "schedule.dt_crash_s";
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
    Ok(Ticks {
        pre_step,
        post_step,
        precrash,
        total,
        controller,
        output,
        fine_hold,
    })
}

fn pad_curve(c: &RailCurve, scale: f64) -> (f32, [f32; CURVE_POINTS], [f32; CURVE_POINTS]) {
    let n = c.deflection_m.len();
    let mut defl = [0f32; CURVE_POINTS];
    let mut slope = [0f32; CURVE_POINTS];
    for (i, d) in defl.iter_mut().enumerate() {
        *d = c.deflection_m[i.min(n - 1)] as f32;
    }
    for (i, s) in slope.iter_mut().enumerate().take(n - 1) {
        let df = (c.force_kn[i + 1] - c.force_kn[i]) * 1e3 * scale;
        *s = (df / (c.deflection_m[i + 1] - c.deflection_m[i])) as f32;
    }
    slope[CURVE_POINTS - 1] = slope[n - 2];
    ((c.force_kn[0] * 1e3 * scale) as f32, defl, slope)
}

impl LoadedConfig {
    pub fn risk_names(&self) -> Vec<String> {
        self.config
            .risks
            .iter()
            .map(|r| r.name().to_string())
            .collect()
    }
    pub fn limit_names(&self) -> Vec<String> {
        self.config.limits.iter().map(|l| l.name.clone()).collect()
    }
    /// The per-scenario output columns of this config.
    pub fn columns(&self) -> Vec<crate::metrics::Column> {
        crate::metrics::columns(&self.risk_names(), &self.limit_names())
    }

    pub fn case(&self, id: u32) -> Result<&CaseDef, InputError> {
        self.config
            .cases
            .iter()
            .find(|c| c.id == id)
            .ok_or_else(|| {
                let ids: Vec<String> = self.config.cases.iter().map(|c| c.id.to_string()).collect();
                InputError::new(
                    &self.source,
                    "--case",
                    format!("unknown case {id} (the config defines {})", ids.join(", ")),
                )
            })
    }

    /// The flat parameter struct of one case.
    pub fn resolve(&self, case_id: u32) -> Result<Params, InputError> {
        let case = self.case(case_id)?;
        let c = &self.config;
        let k = Check {
            source: &self.source,
        };
        let t = schedule_ticks(&k, &c.schedule)?;
        let v = &c.vehicle;
        let wheel_factor = if c.options.suspension_per_wheel {
            2.0
        } else {
            1.0
        };
        let (nf0, nr0) = static_loads(v.mass_kg, v.gravity_mps2, v.l_f_m, v.l_r_m);
        let (u0, udefl, uslope) = pad_curve(&c.rails.upper, c.rails.force_scale);
        let (l0, ldefl, lslope) = pad_curve(&c.rails.lower, c.rails.force_scale);
        let ty = &c.tyre;
        let deg = std::f64::consts::PI / 180.0;
        let cs = criteria_samples(&k, c)?;
        let o = &c.occupant;
        let (m1, m2, m3) = (o.pelvis_mass_kg, o.torso_mass_kg, o.head_mass_kg);
        let m_total = m1 + m2 + m3;
        let (l2, l3) = (o.torso_length_m, o.head_length_m);
        // Inertias about the hinge of what each seat contact and joint holds, upright.
        let i_torso = o.torso_inertia_kgm2
            + m2 * (l2 / 2.0).powi(2)
            + o.head_inertia_kgm2
            + m3 * (l2 + l3 / 2.0).powi(2);
        let i_head = o.head_inertia_kgm2 + m3 * (l3 / 2.0).powi(2);
        let damping = |zeta: f64, k: f64, inertia: f64| (2.0 * zeta * (k * inertia).sqrt()) as f32;
        let dh = v.cg_height_m - o.cg_height_nominal_m;
        let (l1, beta) = shift_point(o.pelvis_offset_m, o.pelvis_angle_deg, dh);
        let (l5, gamma) = shift_point(o.dring_offset_m, o.dring_angle_deg, dh);
        let (l6, eps) = shift_point(o.airbag_offset_m, o.airbag_angle_deg, dh);
        let r = &c.restraints;
        let k_shoulder = r.belt_total_stiffness_npm * r.belt_shoulder_share;
        let k_lap = r.belt_total_stiffness_npm - k_shoulder;
        let se = &c.seat;
        let mut risk_kind = [0u32; RISK_SLOTS];
        let mut risk_criterion = [0u32; RISK_SLOTS];
        let mut risk_a = [0f32; RISK_SLOTS];
        let mut risk_b = [0f32; RISK_SLOTS];
        for (i, risk) in c.risks.iter().enumerate() {
            let (kind, crit, a, b) = risk.slots();
            risk_kind[i] = kind;
            risk_criterion[i] = crit.index();
            risk_a[i] = a as f32;
            risk_b[i] = b as f32;
        }
        let mut limit_criterion = [0u32; RISK_SLOTS];
        let mut limit_value = [0f32; RISK_SLOTS];
        for (i, l) in c.limits.iter().enumerate() {
            limit_criterion[i] = l.criterion.index();
            limit_value[i] = l.value as f32;
        }
        Ok(Params {
            restraint_mode: match o.restraint_mode {
                RestraintMode::Consistent => RESTRAINT_MODE_CONSISTENT,
                RestraintMode::Paper => RESTRAINT_MODE_PAPER,
            },
            occupant_window_end_tick: t.precrash
                + (c.criteria.occupant_window_s / c.schedule.dt_crash_s).round() as u32,
            criteria_ticks: cs.ticks,
            hic_window_samples: cs.hic,
            clip_window_samples: cs.clip,
            asi_window_samples: cs.asi,
            risk_count: c.risks.len() as u32,
            limit_count: c.limits.len() as u32,
            risk_kind,
            risk_criterion,
            limit_criterion,
            occ_m1_kg: m1 as f32,
            occ_m2_kg: m2 as f32,
            occ_m3_kg: m3 as f32,
            occ_l1_m: l1 as f32,
            occ_sin_beta: beta.sin() as f32,
            occ_cos_beta: beta.cos() as f32,
            occ_l2_m: l2 as f32,
            occ_l3_m: l3 as f32,
            occ_l4_m: o.shoulder_belt_contact_m as f32,
            occ_l5_m: l5 as f32,
            occ_sin_gamma: gamma.sin() as f32,
            occ_cos_gamma: gamma.cos() as f32,
            occ_l6_m: l6 as f32,
            occ_sin_eps: eps.sin() as f32,
            occ_cos_eps: eps.cos() as f32,
            occ_i1_kgm2: o.pelvis_inertia_kgm2 as f32,
            occ_i2_kgm2: o.torso_inertia_kgm2 as f32,
            occ_i3_kgm2: o.head_inertia_kgm2 as f32,
            hip_k_nmprad: o.hip_stiffness_nmprad as f32,
            hip_c_nmsprad: damping(o.joint_zeta, o.hip_stiffness_nmprad, i_torso),
            neck_k_nmprad: o.neck_stiffness_nmprad as f32,
            neck_c_nmsprad: damping(o.joint_zeta, o.neck_stiffness_nmprad, i_head),
            lap_k_npm: k_lap as f32,
            lap_c_nspm: damping(r.belt_zeta, k_lap, m_total),
            lap_slack_m: r.lap_slack_m as f32,
            shoulder_k_npm: k_shoulder as f32,
            shoulder_c_nspm: damping(r.belt_zeta, k_shoulder, m_total),
            shoulder_slack_m: r.shoulder_slack_m as f32,
            airbag_k_npm: r.airbag_stiffness_npm as f32,
            airbag_c_nspm: damping(r.airbag_zeta, r.airbag_stiffness_npm, m3),
            airbag_slack_m: r.airbag_slack_m as f32,
            pan_k_npm: se.pan_stiffness_npm as f32,
            pan_c_nspm: damping(se.pan_zeta, se.pan_stiffness_npm, m_total),
            back_k_nmprad: se.back_stiffness_nmprad as f32,
            back_c_nmsprad: damping(se.back_zeta, se.back_stiffness_nmprad, i_torso),
            headrest_k_nmprad: se.headrest_stiffness_nmprad as f32,
            headrest_c_nmsprad: damping(se.headrest_zeta, se.headrest_stiffness_nmprad, i_head),
            criteria_period_s: c.criteria.sample_period_s as f32,
            gravity_unit_mps2: crate::metrics::G0_MPS2 as f32,
            asi_limit_g: c.criteria.asi_limit_g as f32,
            bric_omega_crit_radps: c.criteria.bric_omega_crit_radps as f32,
            risk_a,
            risk_b,
            limit_value,
            case_id: case.id,
            abs_on: case.abs as u32,
            upc_on: case.upc as u32,
            eb_on: case.eb as u32,
            abs_model: match c.options.abs_model {
                AbsModel::Slip => ABS_MODEL_SLIP,
                AbsModel::Ideal => ABS_MODEL_IDEAL,
            },
            d1_mode: match c.options.d1_mode {
                D1Mode::Fix => D1_MODE_FIX,
                D1Mode::Paper => D1_MODE_PAPER,
            },
            v0_iterations: c.schedule.v0_solve_iterations,
            precrash_ticks: t.precrash,
            total_ticks: t.total,
            pre_step_ticks: t.pre_step,
            post_step_ticks: t.post_step,
            fine_hold_ticks: t.fine_hold,
            rebound_ticks: (c.rails.rebound_time_s / c.schedule.dt_crash_s).round() as u32,
            controller_ticks: t.controller,
            output_ticks: t.output,
            upc_grid_points: c.upc.grid_points,
            tick_s: c.schedule.dt_crash_s as f32,
            t0_s: c.schedule.t0_s as f32,
            controller_period_s: c.schedule.controller_period_s as f32,
            impact_speed_mps: (c.scenario.impact_speed_kmh / 3.6) as f32,
            v0_guess_decel_mps2: c.schedule.v0_guess_decel_mps2 as f32,
            v0_tolerance_mps: c.schedule.v0_tolerance_mps as f32,
            energy_residual_tolerance: c.schedule.energy_residual_tolerance as f32,
            gravity_mps2: v.gravity_mps2 as f32,
            mass_kg: v.mass_kg as f32,
            iyy_kgm2: v.iyy_kgm2 as f32,
            l_f_m: v.l_f_m as f32,
            l_r_m: v.l_r_m as f32,
            cg_height_m: v.cg_height_m as f32,
            e1_m: (v.upper_rail_height_m - v.cg_height_m) as f32,
            e2_m: (v.cg_height_m - v.lower_rail_height_m) as f32,
            upper_gap_m: v.upper_rail_gap_m as f32,
            wheel_reach_m: v.wheel_reach_m as f32,
            k_f_npm: (c.suspension.k_front_npm * wheel_factor) as f32,
            k_r_npm: (c.suspension.k_rear_npm * wheel_factor) as f32,
            c_f_nspm: (c.suspension.c_front_nspm * wheel_factor) as f32,
            c_r_nspm: (c.suspension.c_rear_nspm * wheel_factor) as f32,
            static_load_front_n: nf0 as f32,
            static_load_rear_n: nr0 as f32,
            susp_travel_m: c.suspension.travel_limit_m as f32,
            rail_unload_npm: c.rails.unload_stiffness_npm as f32,
            rail_upper_force0_n: u0,
            rail_upper_defl_m: udefl,
            rail_upper_slope_npm: uslope,
            rail_lower_force0_n: l0,
            rail_lower_defl_m: ldefl,
            rail_lower_slope_npm: lslope,
            bumper_stroke_m: c.bumper.stroke_m as f32,
            bumper_damping_nspm: c.bumper.damping_nspm as f32,
            cross_member_mass_kg: c.bumper.cross_member_mass_kg as f32,
            wheel_radius_m: ty.radius_m as f32,
            wheel_inertia_kgm2: ty.wheel_inertia_kgm2 as f32,
            slip_speed_floor_mps: ty.slip_speed_floor_mps as f32,
            burckhardt_c1: ty.burckhardt_c1 as f32,
            burckhardt_c2: ty.burckhardt_c2 as f32,
            burckhardt_c3: ty.burckhardt_c3 as f32,
            low_speed_mps: ty.low_speed_mps as f32,
            slide_speed_mps: ty.slide_speed_mps as f32,
            mu_slide: burckhardt_mu_f64(ty.burckhardt_c1, ty.burckhardt_c2, ty.burckhardt_c3, 1.0)
                as f32,
            mu_abs_ideal: c.abs.ideal_mu as f32,
            abs_target_slip: c.abs.target_slip as f32,
            brake_lag_s: c.abs.actuator_lag_s as f32,
            brake_torque_max_front_nm: c.abs.torque_max_front_nm as f32,
            brake_torque_max_rear_nm: c.abs.torque_max_rear_nm as f32,
            abs_kp_nms: c.abs.kp_nms_per_rad as f32,
            abs_ki_nm: c.abs.ki_nm_per_rad as f32,
            upc_pitch_ref_rad: (c.upc.pitch_ref_deg * deg) as f32,
            upc_pitch_scale_rad: (c.upc.pitch_scale_deg * deg) as f32,
            upc_rate_scale_radps: (c.upc.rate_scale_degps * deg) as f32,
            upc_force_max_n: c.upc.force_max_n as f32,
            upc_lag_s: c.upc.actuator_lag_s as f32,
        })
    }
}
