//! The resolved, flat parameter set of one scenario, shared by the CPU and the GPU paths.
//!
//! Every value here comes from a config (`config::resolve` resolves TOML into it); nothing physical is
//! a literal in the model code. SI units throughout; integer schedule values are in ticks of
//! `tick_s` (the crash-phase step), so both paths walk exactly the same step sequence.

use crate::flat_struct;

/// Breakpoints per rail loading curve (shorter tables are padded with zero-length segments).
pub const CURVE_POINTS: usize = 8;

crate::shared_consts! {
    /// The options' values in `Params`.
    pub OPTION_VALUES {
        ABS_MODEL_SLIP = 0,
        ABS_MODEL_IDEAL = 1,
        D1_MODE_FIX = 0,
        D1_MODE_PAPER = 1,
        RESTRAINT_MODE_CONSISTENT = 0,
        RESTRAINT_MODE_PAPER = 1,
        METHOD_RK4 = 0,
        METHOD_DP5 = 1,
        PRECRASH_PAIR_DP5 = 0,
        PRECRASH_PAIR_BS3 = 1,
    }
}
/// Error-control groups of the state vector (see `state::STATE_GROUP`).
pub const STATE_GROUPS: usize = 5;
/// Risk-curve and limit slots (see `risk`).
pub const RISK_SLOTS: usize = 4;

flat_struct! {
    /// One scenario, fully resolved. All members are 4 bytes wide, so the layout has no padding
    /// and matches WGSL's storage-buffer layout member for member.
    pub struct Params {
        // --- case and options -------------------------------------------------------------
        pub case_id: u32,
        pub abs_on: u32,
        pub upc_on: u32,
        pub eb_on: u32,
        pub abs_model: u32,
        pub d1_mode: u32,
        pub restraint_mode: u32,
        // --- step schedule (ticks of tick_s) ----------------------------------------------
        pub v0_iterations: u32,
        /// The adaptive solver's cap on pre-crash integrations (trials and final runs).
        pub v0_max_iterations: u32,
        pub precrash_ticks: u32,
        pub total_ticks: u32,
        pub pre_step_ticks: u32,
        pub post_step_ticks: u32,
        pub fine_hold_ticks: u32,
        pub rebound_ticks: u32,
        pub controller_ticks: u32,
        pub output_ticks: u32,
        pub upc_grid_points: u32,
        /// Occupant window [0, occupant_window_s] as the last tick inside it.
        pub occupant_window_end_tick: u32,
        pub criteria_ticks: u32,
        /// The integrator (METHOD_*); the adaptive one's largest and first step, in ticks, and
        /// its cap on attempted steps (accepted and rejected) per scenario.
        pub method: u32,
        /// The adaptive solver's pair before contact (PRECRASH_PAIR_*; Dormand–Prince after).
        pub precrash_pair: u32,
        pub dt_max_ticks: u32,
        pub dt_initial_ticks: u32,
        pub max_attempts: u32,
        pub hic_window_samples: u32,
        pub clip_window_samples: u32,
        pub asi_window_samples: u32,
        pub risk_count: u32,
        pub limit_count: u32,
        pub risk_kind: [u32; RISK_SLOTS],
        pub risk_criterion: [u32; RISK_SLOTS],
        pub limit_criterion: [u32; RISK_SLOTS],
        pub tick_s: f32,
        /// Relative and absolute error tolerances per state group (GROUP_*).
        pub rtol: [f32; STATE_GROUPS],
        pub atol: [f32; STATE_GROUPS],
        pub t0_s: f32,
        pub controller_period_s: f32,
        // --- scenario ---------------------------------------------------------------------
        pub impact_speed_mps: f32,
        pub v0_guess_decel_mps2: f32,
        pub v0_tolerance_mps: f32,
        /// d(contact speed)/d(v0) the speed solve's first step assumes (`schedule::v0_next`).
        pub v0_slope: f32,
        /// |v0_slope − d(contact speed)/d(v0)| the speed solve expects at most: one trial's
        /// error times it bounds what the first step leaves (`schedule::final_run_next`).
        pub v0_slope_deviation: f32,
        /// Top of the speed solve's bracket: an initial speed above the root whatever the
        /// braking (see `derive::v0_upper_mps`); the impact speed is its bottom.
        pub v0_upper_mps: f32,
        pub energy_residual_tolerance: f32,
        pub gravity_mps2: f32,
        // --- body and geometry -------------------------------------------------------------
        pub mass_kg: f32,
        pub iyy_kgm2: f32,
        pub l_f_m: f32,
        pub l_r_m: f32,
        pub cg_height_m: f32,
        pub e1_m: f32,
        pub e2_m: f32,
        pub upper_gap_m: f32,
        pub wheel_reach_m: f32,
        // --- suspension ---------------------------------------------------------------------
        pub k_f_npm: f32,
        pub k_r_npm: f32,
        pub c_f_nspm: f32,
        pub c_r_nspm: f32,
        pub static_load_front_n: f32,
        pub static_load_rear_n: f32,
        pub susp_travel_m: f32,
        // --- rails: F = force0 + sum slope_i * clamp(d - defl_i, 0, defl_i+1 - defl_i),
        //     the last slope extrapolating past the last point --------------------------------
        pub rail_unload_npm: f32,
        pub rail_upper_force0_n: f32,
        pub rail_upper_defl_m: [f32; CURVE_POINTS],
        pub rail_upper_slope_npm: [f32; CURVE_POINTS],
        pub rail_lower_force0_n: f32,
        pub rail_lower_defl_m: [f32; CURVE_POINTS],
        pub rail_lower_slope_npm: [f32; CURVE_POINTS],
        // --- extendable bumper ----------------------------------------------------------------
        pub bumper_stroke_m: f32,
        pub bumper_damping_nspm: f32,
        pub cross_member_mass_kg: f32,
        // --- tyres, wheels, brakes -------------------------------------------------------------
        pub wheel_radius_m: f32,
        pub wheel_inertia_kgm2: f32,
        pub slip_speed_floor_mps: f32,
        pub burckhardt_c1: f32,
        pub burckhardt_c2: f32,
        pub burckhardt_c3: f32,
        pub low_speed_mps: f32,
        pub slide_speed_mps: f32,
        pub mu_slide: f32,
        pub mu_abs_ideal: f32,
        pub abs_target_slip: f32,
        pub brake_lag_s: f32,
        pub brake_torque_max_front_nm: f32,
        pub brake_torque_max_rear_nm: f32,
        pub abs_kp_nms: f32,
        pub abs_ki_nm: f32,
        // --- under-pitch control ----------------------------------------------------------------
        pub upc_pitch_ref_rad: f32,
        pub upc_pitch_scale_rad: f32,
        pub upc_rate_scale_radps: f32,
        pub upc_force_max_n: f32,
        pub upc_lag_s: f32,
        // --- occupant: masses, lengths (l1..l6), point angles (as sin, cos), inertias --------
        pub occ_m1_kg: f32,
        pub occ_m2_kg: f32,
        pub occ_m3_kg: f32,
        pub occ_l1_m: f32,
        pub occ_sin_beta: f32,
        pub occ_cos_beta: f32,
        pub occ_l2_m: f32,
        pub occ_l3_m: f32,
        pub occ_l4_m: f32,
        pub occ_l5_m: f32,
        pub occ_sin_gamma: f32,
        pub occ_cos_gamma: f32,
        pub occ_l6_m: f32,
        pub occ_sin_eps: f32,
        pub occ_cos_eps: f32,
        pub occ_i1_kgm2: f32,
        pub occ_i2_kgm2: f32,
        pub occ_i3_kgm2: f32,
        pub hip_k_nmprad: f32,
        pub hip_c_nmsprad: f32,
        pub neck_k_nmprad: f32,
        pub neck_c_nmsprad: f32,
        // --- restraints and seat ------------------------------------------------------------
        pub lap_k_npm: f32,
        pub lap_c_nspm: f32,
        pub lap_slack_m: f32,
        pub shoulder_k_npm: f32,
        pub shoulder_c_nspm: f32,
        pub shoulder_slack_m: f32,
        pub airbag_k_npm: f32,
        pub airbag_c_nspm: f32,
        pub airbag_slack_m: f32,
        pub pan_k_npm: f32,
        pub pan_c_nspm: f32,
        pub back_k_nmprad: f32,
        pub back_c_nmsprad: f32,
        pub headrest_k_nmprad: f32,
        pub headrest_c_nmsprad: f32,
        // --- criteria and risk curves ---------------------------------------------------------
        pub criteria_period_s: f32,
        /// The unit "g" (standard gravity) in which HIC, the clip and ASI are defined.
        pub gravity_unit_mps2: f32,
        pub asi_limit_g: f32,
        pub bric_omega_crit_radps: f32,
        pub risk_a: [f32; RISK_SLOTS],
        pub risk_b: [f32; RISK_SLOTS],
        pub limit_value: [f32; RISK_SLOTS],
    }
}
