//! The summary metrics users see: one catalogue (name with unit, how to read it off `Outputs`)
//! behind `summary.csv`, the paper table and, later, the statistics.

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

pub struct Metric {
    pub name: &'static str,
    pub unit: &'static str,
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
    ($name:literal, $unit:literal, $kind:ident, |$o:ident| $e:expr) => {
        Metric {
            name: $name,
            unit: $unit,
            kind: Kind::$kind,
            get: |$o: &Outputs| $e,
        }
    };
}

/// Every per-scenario metric, in `summary.csv` column order.
pub const METRICS: &[Metric] = &[
    metric!("v0_kmh", "km/h", Continuous, |o| Value::Num(
        o.v0_mps as f64 * 3.6
    )),
    metric!("impact_speed_kmh", "km/h", Continuous, |o| Value::Num(
        o.impact_speed_mps as f64 * 3.6
    )),
    metric!("pitch_at_impact_deg", "deg", Continuous, |o| Value::Num(
        o.pitch_at_impact_rad as f64 * DEG
    )),
    metric!("max_deformation_m", "m", Continuous, |o| n(
        o.max_deformation_m
    )),
    metric!("t_max_deformation_s", "s", Continuous, |o| n(
        o.t_max_deformation_s
    )),
    metric!("max_rail_upper_defl_m", "m", Continuous, |o| n(
        o.max_rail_upper_defl_m
    )),
    metric!("max_rail_lower_defl_m", "m", Continuous, |o| n(
        o.max_rail_lower_defl_m
    )),
    metric!("max_bumper_stroke_m", "m", Continuous, |o| n(
        o.max_bumper_stroke_m
    )),
    metric!(
        "peak_rail_upper_force_kn",
        "kN",
        Continuous,
        |o| Value::Num(o.peak_rail_upper_force_n as f64 / 1e3)
    ),
    metric!(
        "peak_rail_lower_force_kn",
        "kN",
        Continuous,
        |o| Value::Num(o.peak_rail_lower_force_n as f64 / 1e3)
    ),
    metric!("peak_decel_g", "g", Continuous, |o| Value::Num(
        o.peak_decel_mps2 as f64 / G0_MPS2
    )),
    metric!("t_peak_decel_s", "s", Continuous, |o| n(o.t_peak_decel_s)),
    metric!("t_zero_velocity_s", "s", Continuous, |o| time(
        o.t_zero_velocity_s
    )),
    metric!("t_rails_off_s", "s", Continuous, |o| time(o.t_rails_off_s)),
    metric!("bumper_bottom_time_s", "s", Continuous, |o| time(
        o.bumper_bottom_time_s
    )),
    metric!("bumper_bottom_speed_mps", "m/s", Continuous, |o| {
        if o.bumper_bottomed != 0 {
            n(o.bumper_bottom_speed_mps)
        } else {
            Value::Missing
        }
    }),
    metric!("t_front_wheels_barrier_s", "s", Continuous, |o| time(
        o.t_front_wheels_barrier_s
    )),
    metric!("front_wheels_reached_barrier", "bool", Flag, |o| flag(
        o.front_wheels_reached_barrier
    )),
    metric!("rear_wheel_lifted", "bool", Flag, |o| flag(
        o.rear_wheel_lifted
    )),
    metric!("max_pitch_deg", "deg", Continuous, |o| Value::Num(
        o.max_pitch_rad as f64 * DEG
    )),
    metric!("t_max_pitch_s", "s", Continuous, |o| n(o.t_max_pitch_s)),
    metric!("min_pitch_deg", "deg", Continuous, |o| Value::Num(
        o.min_pitch_rad as f64 * DEG
    )),
    metric!("peak_pitch_acc_degps2", "deg/s^2", Continuous, |o| {
        Value::Num(o.peak_pitch_acc_radps2 as f64 * DEG)
    }),
    metric!("rebound_speed_mps", "m/s", Continuous, |o| n(
        o.rebound_speed_mps
    )),
    metric!("energy_initial_j", "J", Continuous, |o| n(
        o.energy_initial_j
    )),
    metric!("energy_impact_j", "J", Continuous, |o| n(o.energy_impact_j)),
    metric!("energy_rails_j", "J", Continuous, |o| Value::Num(
        o.energy_rail_upper_j as f64 + o.energy_rail_lower_j as f64
    )),
    metric!("energy_rail_upper_j", "J", Continuous, |o| n(
        o.energy_rail_upper_j
    )),
    metric!("energy_rail_lower_j", "J", Continuous, |o| n(
        o.energy_rail_lower_j
    )),
    metric!("energy_bumper_j", "J", Continuous, |o| n(o.energy_bumper_j)),
    metric!("energy_brakes_j", "J", Continuous, |o| n(o.energy_brakes_j)),
    metric!("energy_suspension_j", "J", Continuous, |o| n(
        o.energy_suspension_j
    )),
    metric!("energy_active_j", "J", Continuous, |o| n(o.energy_active_j)),
    metric!("energy_kinetic_final_j", "J", Continuous, |o| n(
        o.energy_kinetic_final_j
    )),
    metric!("energy_residual_frac", "-", Continuous, |o| n(
        o.energy_residual_frac
    )),
    metric!("v0_error_mps", "m/s", Continuous, |o| n(o.v0_error_mps)),
];

pub fn metric(name: &str) -> Option<&'static Metric> {
    METRICS.iter().find(|m| m.name == name)
}

/// Read one metric of an output by name (panics on an unknown name: a programming error).
pub fn value(o: &Outputs, name: &str) -> Value {
    (metric(name)
        .unwrap_or_else(|| panic!("no metric `{name}`"))
        .get)(o)
}
