//! The per-scenario summary, shared by the CPU and the GPU paths.
//!
//! The integrator updates it while it runs (peaks, first times, flags), so no time history is
//! needed to produce it. SI units; conversion to degrees, g and km/h happens only in `io`.

use super::params::RISK_SLOTS;
use crate::flat_struct;

// `status` bits: a scenario with any of them set is counted as failed, never aggregated.
crate::shared_consts! {
    /// The status bits an integrator sets.
    pub STATUS_BITS {
        STATUS_NAN = 1,
        STATUS_V0_NOT_CONVERGED = 2,
        STATUS_ENERGY_RESIDUAL = 4,
        /// The adaptive solver reached `max_attempts` steps: the scenario was cut short.
        STATUS_STEP_CAP = 16,
    }
}
/// Set by the host, never by an integrator: the scenario's drawn inputs were refused (outside a
/// key's valid range under `out_of_range = "reject"`), so it was not integrated.
pub const STATUS_INPUT_REJECTED: u32 = 8;

/// Marker for "never happened" times (bumper never bottomed, ...): written as an empty CSV cell.
pub const NEVER_S: f32 = f32::INFINITY;

flat_struct! {
    pub struct Outputs {
        pub status: u32,
        /// Steps accepted, all pre-crash solve iterations included. With RK4 the GPU's count
        /// must equal the CPU's, which proves no shader loop was cut short.
        pub steps: u32,
        /// Adaptive steps rejected (error above tolerance, or re-taken to land on an event).
        pub steps_rejected: u32,
        /// Right-hand-side evaluations, vehicle-only ones of the speed solve included.
        pub rhs_evals: u32,
        pub front_wheels_reached_barrier: u32,
        pub rear_wheel_lifted: u32,
        pub bumper_bottomed: u32,
        pub rails_switched_off: u32,
        pub v0_mps: f32,
        pub impact_speed_mps: f32,
        pub v0_error_mps: f32,
        /// Body travel from t0 to contact (pre-crash history rows are shifted by it).
        pub precrash_travel_m: f32,
        pub pitch_at_impact_rad: f32,
        pub max_deformation_m: f32,
        pub t_max_deformation_s: f32,
        pub max_rail_upper_defl_m: f32,
        pub max_rail_lower_defl_m: f32,
        pub max_bumper_stroke_m: f32,
        pub peak_rail_upper_force_n: f32,
        pub peak_rail_lower_force_n: f32,
        pub peak_decel_mps2: f32,
        pub t_peak_decel_s: f32,
        pub t_zero_velocity_s: f32,
        pub t_rails_off_s: f32,
        pub bumper_bottom_time_s: f32,
        /// Body speed when the cylinders bottom.
        pub bumper_bottom_speed_mps: f32,
        pub t_front_wheels_barrier_s: f32,
        pub max_pitch_rad: f32,
        pub t_max_pitch_s: f32,
        pub min_pitch_rad: f32,
        pub peak_pitch_acc_radps2: f32,
        pub rebound_speed_mps: f32,
        pub energy_initial_j: f32,
        pub energy_impact_j: f32,
        pub energy_rail_upper_j: f32,
        pub energy_rail_lower_j: f32,
        pub energy_bumper_j: f32,
        pub energy_brakes_j: f32,
        pub energy_suspension_j: f32,
        pub energy_active_j: f32,
        pub energy_kinetic_final_j: f32,
        pub energy_residual_j: f32,
        pub energy_residual_frac: f32,
        // --- occupant, over the occupant window --------------------------------------------------
        pub max_pelvis_disp_m: f32,
        pub peak_pelvis_decel_mps2: f32,
        pub max_chest_angle_rad: f32,
        pub peak_chest_acc_radps2: f32,
        pub min_chest_acc_radps2: f32,
        pub max_head_angle_rad: f32,
        pub peak_head_acc_radps2: f32,
        pub peak_head_rel_acc_radps2: f32,
        pub peak_head_omega_radps: f32,
        pub peak_head_accel_mps2: f32,
        pub peak_chest_accel_mps2: f32,
        pub peak_lap_belt_n: f32,
        pub peak_shoulder_belt_n: f32,
        pub peak_airbag_n: f32,
        // --- occupant, over the whole run ------------------------------------------------------
        pub min_pelvis_disp_m: f32,
        pub max_abs_body_angle_rad: f32,
        // --- criteria, risks, limits -----------------------------------------------------------
        pub hic15: f32,
        pub bric: f32,
        pub chest_clip3ms_g: f32,
        pub asi: f32,
        pub risk: [f32; RISK_SLOTS],
        pub exceeds: [u32; RISK_SLOTS],
    }
}

impl Outputs {
    pub fn failed(&self) -> bool {
        self.status != 0
    }

    /// A scenario that was never integrated: only its status means anything.
    pub fn rejected() -> Self {
        Self {
            status: STATUS_INPUT_REJECTED,
            ..bytemuck::Zeroable::zeroed()
        }
    }
}
