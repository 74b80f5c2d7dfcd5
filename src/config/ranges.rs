//! The valid range of every numeric model key, declared once: config validation, the sweep's
//! up-front check of each input's support, the error messages and docs/CONFIG_KEYS.md all come
//! from this table.
//!
//! The ranges are plausibility limits for a passenger car in a frontal barrier crash, wide
//! enough for any sensitivity study of such a car, narrow enough that a typo (1e6 km/h, 1e-9 kg,
//! a stiffness in the wrong unit) is refused instead of integrated into "ok" nonsense.
//! Structural rules (breakpoints increasing, steps nesting, windows fitting the ring buffers,
//! unique names) stay in `config::validate`.

use super::schema::Config;

/// One end of a range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum End {
    Incl(f64),
    Excl(f64),
}

/// How a key is read off a parsed config.
#[derive(Clone, Copy)]
pub enum Get {
    One(fn(&Config) -> f64),
    /// Every element of a list (breakpoint tables).
    Each(fn(&Config) -> &[f64]),
}

#[derive(Clone, Copy)]
pub struct KeyRange {
    pub key: &'static str,
    pub unit: &'static str,
    pub lo: End,
    pub hi: End,
    /// Whole numbers only (the config field is an integer).
    pub integer: bool,
    pub get: Get,
}

impl KeyRange {
    pub fn contains(&self, v: f64) -> bool {
        let above = match self.lo {
            End::Incl(lo) => v >= lo,
            End::Excl(lo) => v > lo,
        };
        let below = match self.hi {
            End::Incl(hi) => v <= hi,
            End::Excl(hi) => v < hi,
        };
        above && below && v.is_finite()
    }

    /// Whether every value of [lo, hi] is valid (the support of a bounded distribution).
    pub fn contains_interval(&self, lo: f64, hi: f64) -> bool {
        self.contains(lo) && self.contains(hi)
    }

    /// `[300, 5000] kg`, `(0, 200] km/h`.
    pub fn describe(&self) -> String {
        let (l, lo) = match self.lo {
            End::Incl(v) => ('[', v),
            End::Excl(v) => ('(', v),
        };
        let (h, hi) = match self.hi {
            End::Incl(v) => (']', v),
            End::Excl(v) => (')', v),
        };
        let unit = if self.unit == "-" {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!("{l}{}, {}{h}{unit}", short_value(lo), short_value(hi))
    }

    /// The values of this key in a config.
    pub fn values(&self, c: &Config) -> Vec<f64> {
        match self.get {
            Get::One(f) => vec![f(c)],
            Get::Each(f) => f(c).to_vec(),
        }
    }
}

/// A value as messages and docs show it (`1e-7`, `1e300`: no runs of zeros).
pub fn short_value(v: f64) -> String {
    if v == 0.0 || (1e-4..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

macro_rules! end {
    (ge $v:expr) => {
        End::Incl($v)
    };
    (gt $v:expr) => {
        End::Excl($v)
    };
    (le $v:expr) => {
        End::Incl($v)
    };
    (lt $v:expr) => {
        End::Excl($v)
    };
}

macro_rules! key {
    (@make $key:literal, $unit:literal, $lo:ident $l:expr, $hi:ident $h:expr, $int:expr, $get:expr) => {
        KeyRange {
            key: $key,
            unit: $unit,
            lo: end!($lo $l),
            hi: end!($hi $h),
            integer: $int,
            get: $get,
        }
    };
    ($key:literal, $unit:literal, $lo:ident $l:expr, $hi:ident $h:expr, |$c:ident| $e:expr) => {
        key!(@make $key, $unit, $lo $l, $hi $h, false, Get::One(|$c: &Config| $e as f64))
    };
    ($key:literal, $unit:literal, $lo:ident $l:expr, $hi:ident $h:expr, int |$c:ident| $e:expr) => {
        key!(@make $key, $unit, $lo $l, $hi $h, true, Get::One(|$c: &Config| $e as f64))
    };
    ($key:literal, $unit:literal, $lo:ident $l:expr, $hi:ident $h:expr, each |$c:ident| $e:expr) => {
        key!(@make $key, $unit, $lo $l, $hi $h, false, Get::Each(|$c: &Config| &$e[..]))
    };
}

/// Every numeric key of a model config (risk-curve coefficients and limit values excepted: they
/// are checked for being finite, their sensible ranges depend on the curve).
pub const KEY_RANGES: &[KeyRange] = &[
    key!("schedule.t0_s", "s", ge -10.0, lt 0.0, |c| c.schedule.t0_s),
    key!("schedule.t_end_s", "s", gt 0.0, le 10.0, |c| c.schedule.t_end_s),
    key!("schedule.dt_precrash_s", "s", gt 0.0, le 1e-2, |c| c.schedule.dt_precrash_s),
    key!("schedule.dt_crash_s", "s", ge 1e-7, le 1e-3, |c| c.schedule.dt_crash_s),
    key!("schedule.dt_post_s", "s", gt 0.0, le 1e-2, |c| c.schedule.dt_post_s),
    key!("schedule.fine_hold_s", "s", ge 0.0, le 1.0, |c| c.schedule.fine_hold_s),
    key!("schedule.controller_period_s", "s", gt 0.0, le 0.1, |c| c.schedule.controller_period_s),
    key!("schedule.output_period_s", "s", gt 0.0, le 0.1, |c| c.schedule.output_period_s),
    key!("schedule.v0_solve_iterations", "-", ge 1.0, le 20.0, int |c| c.schedule.v0_solve_iterations),
    key!("schedule.v0_guess_decel_mps2", "m/s^2", ge 0.0, le 30.0, |c| c.schedule.v0_guess_decel_mps2),
    key!("schedule.v0_tolerance_mps", "m/s", gt 0.0, le 1.0, |c| c.schedule.v0_tolerance_mps),
    key!("schedule.energy_residual_tolerance", "-", gt 0.0, le 1.0, |c| c.schedule.energy_residual_tolerance),
    key!("scenario.impact_speed_kmh", "km/h", gt 0.0, le 200.0, |c| c.scenario.impact_speed_kmh),
    key!("vehicle.mass_kg", "kg", ge 300.0, le 5000.0, |c| c.vehicle.mass_kg),
    key!("vehicle.iyy_kgm2", "kg m^2", ge 100.0, le 20000.0, |c| c.vehicle.iyy_kgm2),
    key!("vehicle.l_f_m", "m", ge 0.3, le 3.0, |c| c.vehicle.l_f_m),
    key!("vehicle.l_r_m", "m", ge 0.3, le 3.0, |c| c.vehicle.l_r_m),
    key!("vehicle.cg_height_m", "m", ge 0.2, le 1.5, |c| c.vehicle.cg_height_m),
    key!("vehicle.upper_rail_height_m", "m", ge 0.0, le 1.5, |c| c.vehicle.upper_rail_height_m),
    key!("vehicle.lower_rail_height_m", "m", ge 0.0, le 1.5, |c| c.vehicle.lower_rail_height_m),
    key!("vehicle.upper_rail_gap_m", "m", ge 0.0, le 0.5, |c| c.vehicle.upper_rail_gap_m),
    key!("vehicle.wheel_reach_m", "m", gt 0.0, le 2.0, |c| c.vehicle.wheel_reach_m),
    key!("vehicle.gravity_mps2", "m/s^2", ge 9.7, le 9.9, |c| c.vehicle.gravity_mps2),
    key!("suspension.k_front_npm", "N/m", ge 0.0, le 1e6, |c| c.suspension.k_front_npm),
    key!("suspension.k_rear_npm", "N/m", ge 0.0, le 1e6, |c| c.suspension.k_rear_npm),
    key!("suspension.c_front_nspm", "N s/m", ge 0.0, le 1e5, |c| c.suspension.c_front_nspm),
    key!("suspension.c_rear_nspm", "N s/m", ge 0.0, le 1e5, |c| c.suspension.c_rear_nspm),
    key!("suspension.travel_limit_m", "m", gt 0.0, le 0.5, |c| c.suspension.travel_limit_m),
    key!("rails.unload_stiffness_npm", "N/m", ge 1e4, le 1e9, |c| c.rails.unload_stiffness_npm),
    key!("rails.rebound_time_s", "s", ge 0.0, le 0.5, |c| c.rails.rebound_time_s),
    key!("rails.force_scale", "-", gt 0.0, le 10.0, |c| c.rails.force_scale),
    key!("rails.upper.deflection_m", "m", ge 0.0, le 3.0, each |c| c.rails.upper.deflection_m),
    // Up to 1 GN: an effectively rigid rail is a legitimate idealisation (analytic oracles).
    key!("rails.upper.force_kn", "kN", ge 0.0, le 1e6, each |c| c.rails.upper.force_kn),
    key!("rails.lower.deflection_m", "m", ge 0.0, le 3.0, each |c| c.rails.lower.deflection_m),
    key!("rails.lower.force_kn", "kN", ge 0.0, le 1e6, each |c| c.rails.lower.force_kn),
    key!("bumper.stroke_m", "m", gt 0.0, le 1.0, |c| c.bumper.stroke_m),
    key!("bumper.damping_nspm", "N s/m", ge 0.0, le 1e7, |c| c.bumper.damping_nspm),
    key!("bumper.cross_member_mass_kg", "kg", gt 0.0, le 200.0, |c| c.bumper.cross_member_mass_kg),
    key!("tyre.radius_m", "m", ge 0.15, le 0.6, |c| c.tyre.radius_m),
    key!("tyre.wheel_inertia_kgm2", "kg m^2", gt 0.0, le 50.0, |c| c.tyre.wheel_inertia_kgm2),
    key!("tyre.slip_speed_floor_mps", "m/s", gt 0.0, le 5.0, |c| c.tyre.slip_speed_floor_mps),
    key!("tyre.burckhardt_c1", "-", gt 0.0, le 2.0, |c| c.tyre.burckhardt_c1),
    key!("tyre.burckhardt_c2", "-", gt 0.0, le 200.0, |c| c.tyre.burckhardt_c2),
    key!("tyre.burckhardt_c3", "-", ge 0.0, le 2.0, |c| c.tyre.burckhardt_c3),
    key!("tyre.low_speed_mps", "m/s", ge 0.0, le 10.0, |c| c.tyre.low_speed_mps),
    key!("tyre.slide_speed_mps", "m/s", gt 0.0, le 2.0, |c| c.tyre.slide_speed_mps),
    key!("abs.target_slip", "-", gt 0.0, lt 1.0, |c| c.abs.target_slip),
    key!("abs.actuator_lag_s", "s", gt 0.0, le 1.0, |c| c.abs.actuator_lag_s),
    key!("abs.torque_max_front_nm", "N m", ge 0.0, le 1e5, |c| c.abs.torque_max_front_nm),
    key!("abs.torque_max_rear_nm", "N m", ge 0.0, le 1e5, |c| c.abs.torque_max_rear_nm),
    key!("abs.kp_nms_per_rad", "N m s/rad", ge 0.0, le 1e5, |c| c.abs.kp_nms_per_rad),
    key!("abs.ki_nm_per_rad", "N m/rad", ge 0.0, le 1e6, |c| c.abs.ki_nm_per_rad),
    key!("abs.ideal_mu", "-", ge 0.0, le 2.0, |c| c.abs.ideal_mu),
    key!("upc.pitch_ref_deg", "deg", ge -30.0, le 30.0, |c| c.upc.pitch_ref_deg),
    key!("upc.pitch_scale_deg", "deg", gt 0.0, le 45.0, |c| c.upc.pitch_scale_deg),
    key!("upc.rate_scale_degps", "deg/s", gt 0.0, le 1000.0, |c| c.upc.rate_scale_degps),
    key!("upc.force_max_n", "N", ge 0.0, le 1e5, |c| c.upc.force_max_n),
    key!("upc.actuator_lag_s", "s", gt 0.0, le 1.0, |c| c.upc.actuator_lag_s),
    // The fuzzy grid loop runs once per controller sample: lavapipe ends shader loops after
    // 65,535 iterations per dispatch, which 1,001 points keep clear of at 250 steps a dispatch.
    key!("upc.grid_points", "-", ge 3.0, le 1001.0, int |c| c.upc.grid_points),
    key!("occupant.cg_height_nominal_m", "m", ge 0.2, le 1.5, |c| c.occupant.cg_height_nominal_m),
    key!("occupant.pelvis_mass_kg", "kg", ge 1.0, le 100.0, |c| c.occupant.pelvis_mass_kg),
    key!("occupant.torso_mass_kg", "kg", ge 1.0, le 150.0, |c| c.occupant.torso_mass_kg),
    key!("occupant.head_mass_kg", "kg", ge 1.0, le 20.0, |c| c.occupant.head_mass_kg),
    key!("occupant.torso_length_m", "m", gt 0.0, le 1.5, |c| c.occupant.torso_length_m),
    key!("occupant.head_length_m", "m", gt 0.0, le 0.6, |c| c.occupant.head_length_m),
    key!("occupant.pelvis_offset_m", "m", gt 0.0, le 2.0, |c| c.occupant.pelvis_offset_m),
    key!("occupant.pelvis_angle_deg", "deg", ge -180.0, le 180.0, |c| c.occupant.pelvis_angle_deg),
    key!("occupant.shoulder_belt_contact_m", "m", gt 0.0, le 1.5, |c| c.occupant.shoulder_belt_contact_m),
    key!("occupant.dring_offset_m", "m", gt 0.0, le 3.0, |c| c.occupant.dring_offset_m),
    key!("occupant.dring_angle_deg", "deg", ge -180.0, le 180.0, |c| c.occupant.dring_angle_deg),
    key!("occupant.airbag_offset_m", "m", gt 0.0, le 3.0, |c| c.occupant.airbag_offset_m),
    key!("occupant.airbag_angle_deg", "deg", ge -180.0, le 180.0, |c| c.occupant.airbag_angle_deg),
    key!("occupant.pelvis_inertia_kgm2", "kg m^2", gt 0.0, le 10.0, |c| c.occupant.pelvis_inertia_kgm2),
    key!("occupant.torso_inertia_kgm2", "kg m^2", gt 0.0, le 20.0, |c| c.occupant.torso_inertia_kgm2),
    key!("occupant.head_inertia_kgm2", "kg m^2", gt 0.0, le 1.0, |c| c.occupant.head_inertia_kgm2),
    key!("occupant.hip_stiffness_nmprad", "N m/rad", ge 0.0, le 1e5, |c| c.occupant.hip_stiffness_nmprad),
    key!("occupant.neck_stiffness_nmprad", "N m/rad", ge 0.0, le 1e5, |c| c.occupant.neck_stiffness_nmprad),
    key!("occupant.joint_zeta", "-", ge 0.0, le 10.0, |c| c.occupant.joint_zeta),
    key!("restraints.belt_total_stiffness_npm", "N/m", ge 0.0, le 1e7, |c| c.restraints.belt_total_stiffness_npm),
    key!("restraints.belt_shoulder_share", "-", gt 0.0, lt 1.0, |c| c.restraints.belt_shoulder_share),
    key!("restraints.belt_zeta", "-", ge 0.0, le 10.0, |c| c.restraints.belt_zeta),
    key!("restraints.lap_slack_m", "m", ge 0.0, le 0.5, |c| c.restraints.lap_slack_m),
    key!("restraints.shoulder_slack_m", "m", ge 0.0, le 0.5, |c| c.restraints.shoulder_slack_m),
    key!("restraints.airbag_stiffness_npm", "N/m", ge 0.0, le 1e7, |c| c.restraints.airbag_stiffness_npm),
    key!("restraints.airbag_zeta", "-", ge 0.0, le 10.0, |c| c.restraints.airbag_zeta),
    key!("restraints.airbag_slack_m", "m", ge 0.0, le 1.0, |c| c.restraints.airbag_slack_m),
    key!("seat.pan_stiffness_npm", "N/m", ge 0.0, le 1e8, |c| c.seat.pan_stiffness_npm),
    key!("seat.pan_zeta", "-", ge 0.0, le 10.0, |c| c.seat.pan_zeta),
    key!("seat.back_stiffness_nmprad", "N m/rad", ge 0.0, le 1e7, |c| c.seat.back_stiffness_nmprad),
    key!("seat.back_zeta", "-", ge 0.0, le 10.0, |c| c.seat.back_zeta),
    key!("seat.headrest_stiffness_nmprad", "N m/rad", ge 0.0, le 1e7, |c| c.seat.headrest_stiffness_nmprad),
    key!("seat.headrest_zeta", "-", ge 0.0, le 10.0, |c| c.seat.headrest_zeta),
    key!("criteria.occupant_window_s", "s", gt 0.0, le 5.0, |c| c.criteria.occupant_window_s),
    key!("criteria.sample_period_s", "s", gt 0.0, le 0.01, |c| c.criteria.sample_period_s),
    key!("criteria.hic_window_s", "s", gt 0.0, le 0.1, |c| c.criteria.hic_window_s),
    key!("criteria.clip_window_s", "s", gt 0.0, le 0.1, |c| c.criteria.clip_window_s),
    key!("criteria.asi_window_s", "s", gt 0.0, le 1.0, |c| c.criteria.asi_window_s),
    key!("criteria.asi_limit_g", "g", gt 0.0, le 100.0, |c| c.criteria.asi_limit_g),
    key!("criteria.bric_omega_crit_radps", "rad/s", gt 0.0, le 1000.0, |c| c.criteria.bric_omega_crit_radps),
];

/// The range of a dotted key, if it has one.
pub fn range_of(key: &str) -> Option<&'static KeyRange> {
    KEY_RANGES.iter().find(|r| r.key == key)
}

/// The table as Markdown (docs/CONFIG_KEYS.md; a test proves the file current).
pub fn markdown() -> String {
    let mut s = String::from(
        "# Valid ranges of the model config keys\n\n\
         Generated from `src/io/ranges.rs` (`CRASHSWEEP_BLESS=1 cargo test --test config_keys` \
         rewrites it). A config value, a `--set` override or a sweep input's support outside \
         its key's range is refused with exit code 2 before anything runs. `[a, b]` includes \
         both ends, `(a, b]` excludes a. Values, units and provenance of the defaults: \
         `configs/paper.toml`.\n\n| key | valid range | whole numbers |\n|---|---|---|\n",
    );
    for r in KEY_RANGES {
        s.push_str(&format!(
            "| `{}` | {} | {} |\n",
            r.key,
            r.describe(),
            if r.integer { "yes" } else { "" }
        ));
    }
    s
}
