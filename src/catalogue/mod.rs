//! The summary metrics users see: one catalogue (name with unit, how to read it off `Outputs`)
//! behind `summary.csv`, the paper table and, later, the statistics.

pub mod history;

use crate::model::outputs::*;
use crate::model::Outputs;

const DEG: f64 = 180.0 / std::f64::consts::PI;
/// Standard gravity: the unit "g".
pub const G0_MPS2: f64 = 9.80665;

/// One cell's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Num(f64),
    Flag(bool),
    /// The event never happened (e.g. no bumper to bottom): an empty CSV cell.
    Missing,
}

impl Value {
    pub fn num(&self) -> Option<f64> {
        match self {
            Value::Num(v) => Some(*v),
            Value::Flag(b) => Some(*b as u8 as f64),
            Value::Missing => None,
        }
    }
}

/// How a metric is aggregated in sweeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Continuous,
    Flag,
}

/// The unit of a column, as its CSV files write it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    Dimensionless,
    /// A whole number of things (solver steps, right-hand sides): written without a fraction.
    Count,
    Bool,
    Probability,
    S,
    M,
    Mps,
    Kmh,
    G,
    Deg,
    Degps2,
    Radps,
    Radps2,
    N,
    Kn,
    J,
}

impl Unit {
    pub fn as_str(self) -> &'static str {
        match self {
            Unit::Dimensionless => "-",
            Unit::Count => "count",
            Unit::Bool => "bool",
            Unit::Probability => "probability",
            Unit::S => "s",
            Unit::M => "m",
            Unit::Mps => "m/s",
            Unit::Kmh => "km/h",
            Unit::G => "g",
            Unit::Deg => "deg",
            Unit::Degps2 => "deg/s^2",
            Unit::Radps => "rad/s",
            Unit::Radps2 => "rad/s^2",
            Unit::N => "N",
            Unit::Kn => "kN",
            Unit::J => "J",
        }
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

pub struct Metric {
    pub name: &'static str,
    pub unit: Unit,
    pub kind: Kind,
    pub get: fn(&Outputs) -> Value,
}

fn n(v: f32) -> Value {
    Value::Num(v as f64)
}
fn time(v: f32) -> Value {
    if v.is_finite() {
        Value::Num(v as f64)
    } else {
        Value::Missing
    }
}
fn flag(v: u32) -> Value {
    Value::Flag(v != 0)
}

macro_rules! metric {
    ($name:literal, $unit:ident, $kind:ident, |$o:ident| $e:expr) => {
        Metric {
            name: $name,
            unit: Unit::$unit,
            kind: Kind::$kind,
            get: |$o: &Outputs| $e,
        }
    };
}

/// A metric that is the time of another's extremum: where a signal has two near-equal peaks the
/// time jumps between them with the last bit, so two paths are compared at it by the value
/// their signal has there (`stats::agreement`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PeakTime {
    /// The time metric.
    pub time: &'static str,
    /// The extremum's metric, in the unit of `channel`.
    pub value: &'static str,
    /// The history channel (`history::HISTORY_COLUMNS`) of the signal.
    pub channel: &'static str,
}

/// The times of extrema among `METRICS`.
pub const PEAK_TIMES: &[PeakTime] = &[
    PeakTime {
        time: "t_max_deformation_s",
        value: "max_deformation_m",
        channel: "x_m",
    },
    PeakTime {
        time: "t_peak_decel_s",
        value: "peak_decel_g",
        channel: "decel_g",
    },
    PeakTime {
        time: "t_max_pitch_s",
        value: "max_pitch_deg",
        channel: "pitch_deg",
    },
];

/// The extremum whose time `name` is, if it is one.
pub fn peak_time(name: &str) -> Option<&'static PeakTime> {
    PEAK_TIMES.iter().find(|p| p.time == name)
}

/// Every per-scenario metric, in `summary.csv` column order.
pub const METRICS: &[Metric] = &[
    metric!("v0_kmh", Kmh, Continuous, |o| Value::Num(
        o.v0_mps as f64 * 3.6
    )),
    metric!("impact_speed_kmh", Kmh, Continuous, |o| Value::Num(
        o.impact_speed_mps as f64 * 3.6
    )),
    metric!("pitch_at_impact_deg", Deg, Continuous, |o| Value::Num(
        o.pitch_at_impact_rad as f64 * DEG
    )),
    metric!("max_deformation_m", M, Continuous, |o| n(
        o.max_deformation_m
    )),
    metric!("t_max_deformation_s", S, Continuous, |o| n(
        o.t_max_deformation_s
    )),
    metric!("max_rail_upper_defl_m", M, Continuous, |o| n(
        o.max_rail_upper_defl_m
    )),
    metric!("max_rail_lower_defl_m", M, Continuous, |o| n(
        o.max_rail_lower_defl_m
    )),
    metric!("max_bumper_stroke_m", M, Continuous, |o| n(
        o.max_bumper_stroke_m
    )),
    metric!("peak_rail_upper_force_kn", Kn, Continuous, |o| Value::Num(
        o.peak_rail_upper_force_n as f64 / 1e3
    )),
    metric!("peak_rail_lower_force_kn", Kn, Continuous, |o| Value::Num(
        o.peak_rail_lower_force_n as f64 / 1e3
    )),
    metric!("peak_decel_g", G, Continuous, |o| Value::Num(
        o.peak_decel_mps2 as f64 / G0_MPS2
    )),
    metric!("t_peak_decel_s", S, Continuous, |o| n(o.t_peak_decel_s)),
    metric!("t_zero_velocity_s", S, Continuous, |o| time(
        o.t_zero_velocity_s
    )),
    metric!("t_rails_off_s", S, Continuous, |o| time(o.t_rails_off_s)),
    metric!("bumper_bottom_time_s", S, Continuous, |o| time(
        o.bumper_bottom_time_s
    )),
    metric!("bumper_bottom_speed_mps", Mps, Continuous, |o| {
        if o.bumper_bottomed != 0 {
            n(o.bumper_bottom_speed_mps)
        } else {
            Value::Missing
        }
    }),
    metric!("t_front_wheels_barrier_s", S, Continuous, |o| time(
        o.t_front_wheels_barrier_s
    )),
    metric!("front_wheels_reached_barrier", Bool, Flag, |o| flag(
        o.front_wheels_reached_barrier
    )),
    metric!("rear_wheel_lifted", Bool, Flag, |o| flag(
        o.rear_wheel_lifted
    )),
    metric!("max_pitch_deg", Deg, Continuous, |o| Value::Num(
        o.max_pitch_rad as f64 * DEG
    )),
    metric!("t_max_pitch_s", S, Continuous, |o| n(o.t_max_pitch_s)),
    metric!("min_pitch_deg", Deg, Continuous, |o| Value::Num(
        o.min_pitch_rad as f64 * DEG
    )),
    metric!("peak_pitch_acc_degps2", Degps2, Continuous, |o| {
        Value::Num(o.peak_pitch_acc_radps2 as f64 * DEG)
    }),
    metric!("rebound_speed_mps", Mps, Continuous, |o| n(
        o.rebound_speed_mps
    )),
    metric!("energy_initial_j", J, Continuous, |o| n(o.energy_initial_j)),
    metric!("energy_impact_j", J, Continuous, |o| n(o.energy_impact_j)),
    metric!("energy_rails_j", J, Continuous, |o| Value::Num(
        o.energy_rail_upper_j as f64 + o.energy_rail_lower_j as f64
    )),
    metric!("energy_rail_upper_j", J, Continuous, |o| n(
        o.energy_rail_upper_j
    )),
    metric!("energy_rail_lower_j", J, Continuous, |o| n(
        o.energy_rail_lower_j
    )),
    metric!("energy_bumper_j", J, Continuous, |o| n(o.energy_bumper_j)),
    metric!("energy_brakes_j", J, Continuous, |o| n(o.energy_brakes_j)),
    metric!("energy_suspension_j", J, Continuous, |o| n(
        o.energy_suspension_j
    )),
    metric!("energy_active_j", J, Continuous, |o| n(o.energy_active_j)),
    metric!("energy_kinetic_final_j", J, Continuous, |o| n(
        o.energy_kinetic_final_j
    )),
    metric!("energy_residual_frac", Dimensionless, Continuous, |o| n(
        o.energy_residual_frac
    )),
    metric!("v0_error_mps", Mps, Continuous, |o| n(o.v0_error_mps)),
    metric!("steps", Count, Continuous, |o| Value::Num(o.steps as f64)),
    metric!("steps_rejected", Count, Continuous, |o| Value::Num(
        o.steps_rejected as f64
    )),
    metric!("rhs_evals", Count, Continuous, |o| Value::Num(
        o.rhs_evals as f64
    )),
    metric!("max_pelvis_disp_m", M, Continuous, |o| n(
        o.max_pelvis_disp_m
    )),
    metric!("peak_pelvis_decel_g", G, Continuous, |o| Value::Num(
        o.peak_pelvis_decel_mps2 as f64 / G0_MPS2
    )),
    metric!("max_chest_angle_deg", Deg, Continuous, |o| Value::Num(
        o.max_chest_angle_rad as f64 * DEG
    )),
    metric!("peak_chest_acc_degps2", Degps2, Continuous, |o| {
        Value::Num(o.peak_chest_acc_radps2 as f64 * DEG)
    }),
    metric!("min_chest_acc_degps2", Degps2, Continuous, |o| {
        Value::Num(o.min_chest_acc_radps2 as f64 * DEG)
    }),
    metric!("max_head_angle_deg", Deg, Continuous, |o| Value::Num(
        o.max_head_angle_rad as f64 * DEG
    )),
    metric!("peak_head_acc_radps2", Radps2, Continuous, |o| n(
        o.peak_head_acc_radps2
    )),
    metric!("peak_head_rel_acc_radps2", Radps2, Continuous, |o| n(
        o.peak_head_rel_acc_radps2
    )),
    metric!("peak_head_omega_radps", Radps, Continuous, |o| n(
        o.peak_head_omega_radps
    )),
    metric!("peak_head_accel_g", G, Continuous, |o| Value::Num(
        o.peak_head_accel_mps2 as f64 / G0_MPS2
    )),
    metric!("peak_chest_accel_g", G, Continuous, |o| Value::Num(
        o.peak_chest_accel_mps2 as f64 / G0_MPS2
    )),
    metric!("peak_lap_belt_n", N, Continuous, |o| n(o.peak_lap_belt_n)),
    metric!("peak_shoulder_belt_n", N, Continuous, |o| n(
        o.peak_shoulder_belt_n
    )),
    metric!("peak_airbag_n", N, Continuous, |o| n(o.peak_airbag_n)),
    metric!("min_pelvis_disp_m", M, Continuous, |o| n(
        o.min_pelvis_disp_m
    )),
    metric!("max_abs_body_angle_deg", Deg, Continuous, |o| Value::Num(
        o.max_abs_body_angle_rad as f64 * DEG
    )),
    metric!("hic15", Dimensionless, Continuous, |o| n(o.hic15)),
    metric!("bric", Dimensionless, Continuous, |o| n(o.bric)),
    metric!("chest_clip3ms_g", G, Continuous, |o| n(o.chest_clip3ms_g)),
    metric!("asi", Dimensionless, Continuous, |o| n(o.asi)),
];

/// Where a column's value comes from: a fixed metric, or a configured risk / limit slot.
#[derive(Clone, Copy)]
pub enum Source {
    Fixed(&'static Metric),
    Risk(usize),
    Limit(usize),
}

/// One output column: the fixed metrics, then one per configured risk and limit, by its name.
#[derive(Clone)]
pub struct Column {
    pub name: String,
    pub unit: Unit,
    pub kind: Kind,
    pub source: Source,
}

impl Column {
    /// The value as written and aggregated: an f32 (see `as_f32`).
    pub fn get(&self, o: &Outputs) -> Value {
        match self.source {
            Source::Fixed(m) => as_f32((m.get)(o)),
            Source::Risk(i) => Value::Num(o.risk[i] as f64),
            Source::Limit(i) => Value::Flag(o.exceeds[i] != 0),
        }
    }
}

/// Every per-scenario column for a config's risk and limit names.
pub fn columns(risk_names: &[String], limit_names: &[String]) -> Vec<Column> {
    let mut cols: Vec<Column> = METRICS
        .iter()
        .map(|m| Column {
            name: m.name.to_string(),
            unit: m.unit,
            kind: m.kind,
            source: Source::Fixed(m),
        })
        .collect();
    for (i, name) in risk_names.iter().enumerate() {
        cols.push(Column {
            name: name.clone(),
            unit: Unit::Probability,
            kind: Kind::Continuous,
            source: Source::Risk(i),
        });
    }
    for (i, name) in limit_names.iter().enumerate() {
        cols.push(Column {
            name: name.clone(),
            unit: Unit::Bool,
            kind: Kind::Flag,
            source: Source::Limit(i),
        });
    }
    cols
}

pub fn metric(name: &str) -> Option<&'static Metric> {
    METRICS.iter().find(|m| m.name == name)
}

/// Read one fixed metric of an output by name; `None` for a name that is not one.
pub fn value(o: &Outputs, name: &str) -> Option<Value> {
    metric(name).map(|m| as_f32((m.get)(o)))
}

/// Every per-scenario output is an f32 on every path; a unit conversion (km/h, deg, g) is
/// rounded back to f32, so the value scenarios.csv holds (shortest f32 decimal) is exactly the
/// one the statistics aggregate, and nothing claims digits the outputs do not carry.
fn as_f32(v: Value) -> Value {
    match v {
        Value::Num(x) => Value::Num(x as f32 as f64),
        other => other,
    }
}

/// `ok`, or the failure reasons joined by `+` (never `nan`: pandas and DuckDB read that word
/// as a missing value).
pub fn status_text(o: &Outputs) -> String {
    status_name(o.status)
}

/// `status_text` of a bare status word.
pub fn status_name(status: u32) -> String {
    let mut parts = Vec::new();
    if status & STATUS_NAN != 0 {
        parts.push("non_finite");
    }
    if status & STATUS_V0_NOT_CONVERGED != 0 {
        parts.push("v0_not_converged");
    }
    if status & STATUS_ENERGY_RESIDUAL != 0 {
        parts.push("energy_residual");
    }
    if status & STATUS_STEP_CAP != 0 {
        parts.push("step_cap");
    }
    if status & STATUS_INPUT_REJECTED != 0 {
        parts.push("input_rejected");
    }
    if parts.is_empty() {
        "ok".into()
    } else {
        parts.join("+")
    }
}
