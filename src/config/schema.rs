//! The model config's schema: the serde structs of a TOML model config. Every field is
//! required once the config is merged over its `base` (a missing value is an error, never a
//! silent default in code): configs/paper.toml carries each default with its unit and
//! provenance tag, and each numeric key's valid range is declared in `ranges`.

use crate::model::risk::*;
use serde::{Deserialize, Serialize};

/// `Config`'s top-level tables and arrays (its required fields), as a missing one is named
/// (`config::toml_error_in`); the unit test below holds it to the struct.
pub const CONFIG_TABLES: &[&str] = &[
    "schedule",
    "scenario",
    "options",
    "cases",
    "vehicle",
    "suspension",
    "rails",
    "bumper",
    "tyre",
    "abs",
    "upc",
    "occupant",
    "restraints",
    "seat",
    "criteria",
    "risks",
    "limits",
];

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

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Occupant in occupant {
    pub restraint_mode: RestraintMode,
    pub cg_height_nominal_m: f64 [ge 0.2, le 1.5, "m"],
    pub pelvis_mass_kg: f64 [ge 1.0, le 100.0, "kg"],
    pub torso_mass_kg: f64 [ge 1.0, le 150.0, "kg"],
    pub head_mass_kg: f64 [ge 1.0, le 20.0, "kg"],
    pub torso_length_m: f64 [gt 0.0, le 1.5, "m"],
    pub head_length_m: f64 [gt 0.0, le 0.6, "m"],
    pub pelvis_offset_m: f64 [gt 0.0, le 2.0, "m"],
    pub pelvis_angle_deg: f64 [ge -180.0, le 180.0, "deg"],
    pub shoulder_belt_contact_m: f64 [gt 0.0, le 1.5, "m"],
    pub dring_offset_m: f64 [gt 0.0, le 3.0, "m"],
    pub dring_angle_deg: f64 [ge -180.0, le 180.0, "deg"],
    pub airbag_offset_m: f64 [gt 0.0, le 3.0, "m"],
    pub airbag_angle_deg: f64 [ge -180.0, le 180.0, "deg"],
    pub pelvis_inertia_kgm2: f64 [gt 0.0, le 10.0, "kg m^2"],
    pub torso_inertia_kgm2: f64 [gt 0.0, le 20.0, "kg m^2"],
    pub head_inertia_kgm2: f64 [gt 0.0, le 1.0, "kg m^2"],
    pub hip_stiffness_nmprad: f64 [ge 0.0, le 1e5, "N m/rad"],
    pub neck_stiffness_nmprad: f64 [ge 0.0, le 1e5, "N m/rad"],
    pub joint_zeta: f64 [ge 0.0, le 10.0, "-"],
}
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restraints in restraints {
    pub belt_total_stiffness_npm: f64 [ge 0.0, le 1e7, "N/m"],
    pub belt_shoulder_share: f64 [gt 0.0, lt 1.0, "-"],
    pub belt_zeta: f64 [ge 0.0, le 10.0, "-"],
    pub lap_slack_m: f64 [ge 0.0, le 0.5, "m"],
    pub shoulder_slack_m: f64 [ge 0.0, le 0.5, "m"],
    pub airbag_stiffness_npm: f64 [ge 0.0, le 1e7, "N/m"],
    pub airbag_zeta: f64 [ge 0.0, le 10.0, "-"],
    pub airbag_slack_m: f64 [ge 0.0, le 1.0, "m"],
}
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Seat in seat {
    pub pan_stiffness_npm: f64 [ge 0.0, le 1e8, "N/m"],
    pub pan_zeta: f64 [ge 0.0, le 10.0, "-"],
    pub back_stiffness_nmprad: f64 [ge 0.0, le 1e7, "N m/rad"],
    pub back_zeta: f64 [ge 0.0, le 10.0, "-"],
    pub headrest_stiffness_nmprad: f64 [ge 0.0, le 1e7, "N m/rad"],
    pub headrest_zeta: f64 [ge 0.0, le 10.0, "-"],
}
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriteriaConfig in criteria {
    pub occupant_window_s: f64 [gt 0.0, le 5.0, "s"],
    pub sample_period_s: f64 [gt 0.0, le 0.01, "s"],
    pub hic_window_s: f64 [gt 0.0, le 0.1, "s"],
    pub clip_window_s: f64 [gt 0.0, le 0.1, "s"],
    pub asi_window_s: f64 [gt 0.0, le 1.0, "s"],
    pub asi_limit_g: f64 [gt 0.0, le 100.0, "g"],
    pub bric_omega_crit_radps: f64 [gt 0.0, le 1000.0, "rad/s"],
}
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

    pub fn unit(self) -> crate::catalogue::Unit {
        use crate::catalogue::Unit;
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
    pub(super) fn slots(&self) -> (u32, Criterion, f64, f64) {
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

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Schedule in schedule {
    pub t0_s: f64 [ge -10.0, lt 0.0, "s"],
    pub t_end_s: f64 [gt 0.0, le 10.0, "s"],
    pub dt_precrash_s: f64 [gt 0.0, le 1e-2, "s"],
    pub dt_crash_s: f64 [ge 1e-7, le 1e-3, "s"],
    pub dt_post_s: f64 [gt 0.0, le 1e-2, "s"],
    pub fine_hold_s: f64 [ge 0.0, le 1.0, "s"],
    pub controller_period_s: f64 [gt 0.0, le 0.1, "s"],
    pub output_period_s: f64 [gt 0.0, le 0.1, "s"],
    pub v0_solve_iterations: u32 [int ge 1.0, le 20.0, "-"],
    pub v0_max_iterations: u32 [int ge 1.0, le 64.0, "-"],
    pub v0_guess: V0Guess,
    pub v0_guess_decel_mps2: f64 [ge 0.0, le 30.0, "m/s^2"],
    pub v0_tolerance_mps: f64 [gt 0.0, le 1.0, "m/s"],
    pub v0_slope: f64 [ge 0.5, le 2.0, "-"],
    pub v0_slope_deviation: f64 [ge 0.0, le 1.0, "-"],
    pub energy_residual_tolerance: f64 [gt 0.0, le 1.0, "-"],
    pub method: Method,
    pub precrash_pair: PrecrashPair,
    pub rtol_vehicle: f64 [ge 1e-10, le 1e-2, "-"],
    pub atol_vehicle: f64 [gt 0.0, le 1.0, "m, m/s, rad, rad/s"],
    pub rtol_wheels: f64 [ge 1e-10, le 1e-2, "-"],
    pub atol_wheels: f64 [gt 0.0, le 100.0, "rad/s, N m"],
    pub rtol_actuators: f64 [ge 1e-10, le 1e-2, "-"],
    pub atol_actuators: f64 [gt 0.0, le 1e4, "N"],
    pub rtol_energy: f64 [ge 1e-10, le 1e-2, "-"],
    pub atol_energy: f64 [gt 0.0, le 1e4, "J"],
    pub rtol_occupant: f64 [ge 1e-10, le 1e-2, "-"],
    pub atol_occupant: f64 [gt 0.0, le 1.0, "m, m/s, rad, rad/s"],
    pub time_quantum_s: f64 [ge 1e-8, le 1e-4, "s"],
    pub dt_max_s: f64 [gt 0.0, le 0.1, "s"],
    pub dt_initial_s: f64 [gt 0.0, le 0.1, "s"],
    pub max_attempts: u32 [int ge 100.0, le 4e9, "-"],
}
}

impl Schedule {
    /// The tick every schedule time is a whole number of, and the key that sets it: RK4's
    /// crash step (its schedule nests in it), or the adaptive solver's time quantum.
    pub fn tick(&self) -> (f64, &'static str) {
        match self.method {
            Method::Rk4 => (self.dt_crash_s, "schedule.dt_crash_s"),
            Method::Dp5 => (self.time_quantum_s, "schedule.time_quantum_s"),
        }
    }

    /// The integrator this schedule runs, as the model describes it.
    pub fn method_descriptor(&self) -> crate::model::method::Method {
        self.method.descriptor(self.precrash_pair)
    }
}

impl Method {
    /// The model's descriptor of this method with the adaptive one's pair before contact.
    pub fn descriptor(self, precrash_pair: PrecrashPair) -> crate::model::method::Method {
        use crate::model::method::{Method as M, Pair};
        match self {
            Method::Rk4 => M::Rk4,
            Method::Dp5 => M::Adaptive {
                precrash: match precrash_pair {
                    PrecrashPair::Bs3 => Pair::Bs3,
                    PrecrashPair::Dp5 => Pair::Dp5,
                },
            },
        }
    }
}

/// The integrator: `schedule.method`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Classical RK4 on the fixed step schedule (dt_precrash_s, dt_crash_s, dt_post_s): the
    /// regression reference.
    Rk4,
    /// Dormand–Prince 5(4), error-controlled, with exact events.
    Dp5,
}

/// The braking deceleration behind the speed solve's first initial-speed guess:
/// `schedule.v0_guess`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum V0Guess {
    /// What each axle's tyre and brake can give (`derive::braking_decel_mps2`): within
    /// 0.4 m/s² of what the integration reaches on the default sweep, so that one trial
    /// usually leaves the fixed-point step within the tolerance.
    AxleLimits,
    /// `schedule.v0_guess_decel_mps2`.
    Fixed,
}

/// The adaptive solver's embedded pair before contact: `schedule.precrash_pair` (after contact
/// it is always Dormand–Prince 5(4)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PrecrashPair {
    /// Bogacki–Shampine 3(2): three right-hand sides a step. The controllers' 1 kHz samples
    /// hold the braking pre-crash steps to 1 ms whatever the pair, and there it holds the
    /// tolerances at half Dormand–Prince's cost.
    Bs3,
    /// Dormand–Prince 5(4) throughout.
    Dp5,
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario in scenario {
    pub impact_speed_kmh: f64 [gt 0.0, le 200.0, "km/h"],
}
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

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle in vehicle {
    pub mass_kg: f64 [ge 300.0, le 5000.0, "kg"],
    pub iyy_kgm2: f64 [ge 100.0, le 20000.0, "kg m^2"],
    pub l_f_m: f64 [ge 0.3, le 3.0, "m"],
    pub l_r_m: f64 [ge 0.3, le 3.0, "m"],
    pub cg_height_m: f64 [ge 0.2, le 1.5, "m"],
    pub upper_rail_height_m: f64 [ge 0.0, le 1.5, "m"],
    pub lower_rail_height_m: f64 [ge 0.0, le 1.5, "m"],
    pub upper_rail_gap_m: f64 [ge 0.0, le 0.5, "m"],
    pub wheel_reach_m: f64 [gt 0.0, le 2.0, "m"],
    pub gravity_mps2: f64 [ge 9.7, le 9.9, "m/s^2"],
}
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Suspension in suspension {
    pub k_front_npm: f64 [ge 0.0, le 1e6, "N/m"],
    pub k_rear_npm: f64 [ge 0.0, le 1e6, "N/m"],
    pub c_front_nspm: f64 [ge 0.0, le 1e5, "N s/m"],
    pub c_rear_nspm: f64 [ge 0.0, le 1e5, "N s/m"],
    pub travel_limit_m: f64 [gt 0.0, le 0.5, "m"],
}
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RailCurve {
    pub deflection_m: Vec<f64>,
    pub force_kn: Vec<f64>,
}

/// The valid ranges of both rails' breakpoint tables, element by element (forces up to 1 GN:
/// an effectively rigid rail is a legitimate idealisation, the analytic oracles use one).
pub fn rail_curve_ranges() -> Vec<super::ranges::KeyRange> {
    use super::ranges::{End, Get, KeyRange};
    let table = |key, unit, hi, get| KeyRange {
        key,
        unit,
        lo: End::Incl(0.0),
        hi: End::Incl(hi),
        integer: false,
        get: Get::Each(get),
    };
    vec![
        table("rails.upper.deflection_m", "m", 3.0, |c| {
            &c.rails.upper.deflection_m[..]
        }),
        table("rails.upper.force_kn", "kN", 1e6, |c| {
            &c.rails.upper.force_kn[..]
        }),
        table("rails.lower.deflection_m", "m", 3.0, |c| {
            &c.rails.lower.deflection_m[..]
        }),
        table("rails.lower.force_kn", "kN", 1e6, |c| {
            &c.rails.lower.force_kn[..]
        }),
    ]
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rails in rails {
    pub unload_stiffness_npm: f64 [ge 1e4, le 1e9, "N/m"],
    pub rebound_time_s: f64 [ge 0.0, le 0.5, "s"],
    pub force_scale: f64 [gt 0.0, le 10.0, "-"],
    pub upper: RailCurve,
    pub lower: RailCurve,
}
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bumper in bumper {
    pub stroke_m: f64 [gt 0.0, le 1.0, "m"],
    pub damping_nspm: f64 [ge 0.0, le 1e7, "N s/m"],
    pub cross_member_mass_kg: f64 [gt 0.0, le 200.0, "kg"],
}
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tyre in tyre {
    pub radius_m: f64 [ge 0.15, le 0.6, "m"],
    pub wheel_inertia_kgm2: f64 [gt 0.0, le 50.0, "kg m^2"],
    pub slip_speed_floor_mps: f64 [gt 0.0, le 5.0, "m/s"],
    pub burckhardt_c1: f64 [gt 0.0, le 2.0, "-"],
    pub burckhardt_c2: f64 [gt 0.0, le 200.0, "-"],
    pub burckhardt_c3: f64 [ge 0.0, le 2.0, "-"],
    pub low_speed_mps: f64 [ge 0.0, le 10.0, "m/s"],
    pub slide_speed_mps: f64 [gt 0.0, le 2.0, "m/s"],
}
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Abs in abs {
    pub target_slip: f64 [gt 0.0, lt 1.0, "-"],
    pub actuator_lag_s: f64 [gt 0.0, le 1.0, "s"],
    pub torque_max_front_nm: f64 [ge 0.0, le 1e5, "N m"],
    pub torque_max_rear_nm: f64 [ge 0.0, le 1e5, "N m"],
    pub kp_nms_per_rad: f64 [ge 0.0, le 1e5, "N m s/rad"],
    pub ki_nm_per_rad: f64 [ge 0.0, le 1e6, "N m/rad"],
    pub ideal_mu: f64 [ge 0.0, le 2.0, "-"],
}
}

crate::config_section! {
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Upc in upc {
    pub pitch_ref_deg: f64 [ge -30.0, le 30.0, "deg"],
    pub pitch_scale_deg: f64 [gt 0.0, le 45.0, "deg"],
    pub rate_scale_degps: f64 [gt 0.0, le 1000.0, "deg/s"],
    pub force_max_n: f64 [ge 0.0, le 1e5, "N"],
    pub actuator_lag_s: f64 [gt 0.0, le 1.0, "s"],
    // The centroid is summed in closed form, at a cost independent of the grid; the f32 sums
    // are tested against the point-by-point grid sum up to 1,001 points.
    pub grid_points: u32 [int ge 3.0, le 1001.0, "-"],
}
}
