//! The model config's schema: the serde structs of a TOML model config. Every field is
//! required once the config is merged over its `base` (a missing value is an error, never a
//! silent default in code): configs/paper.toml carries each default with its unit and
//! provenance tag, and each numeric key's valid range is declared in `ranges`.

use crate::model::risk::*;
use serde::{Deserialize, Serialize};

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
