// Mirror of src/model/outputs.rs: the per-scenario summary, updated while integrating.

const STATUS_NAN: u32 = 1u;
const STATUS_V0_NOT_CONVERGED: u32 = 2u;
const STATUS_ENERGY_RESIDUAL: u32 = 4u;

struct Outputs {
    status: u32,
    // RK4 steps integrated, all pre-crash solve iterations included: the GPU's count must
    // equal the CPU's, which proves no shader loop was cut short.
    steps: u32,
    front_wheels_reached_barrier: u32,
    rear_wheel_lifted: u32,
    bumper_bottomed: u32,
    rails_switched_off: u32,
    v0_mps: f32,
    impact_speed_mps: f32,
    v0_error_mps: f32,
    // Body travel from t0 to contact (pre-crash history rows are shifted by it).
    precrash_travel_m: f32,
    pitch_at_impact_rad: f32,
    max_deformation_m: f32,
    t_max_deformation_s: f32,
    max_rail_upper_defl_m: f32,
    max_rail_lower_defl_m: f32,
    max_bumper_stroke_m: f32,
    peak_rail_upper_force_n: f32,
    peak_rail_lower_force_n: f32,
    peak_decel_mps2: f32,
    t_peak_decel_s: f32,
    t_zero_velocity_s: f32,
    t_rails_off_s: f32,
    bumper_bottom_time_s: f32,
    // Body speed when the cylinders bottom.
    bumper_bottom_speed_mps: f32,
    t_front_wheels_barrier_s: f32,
    max_pitch_rad: f32,
    t_max_pitch_s: f32,
    min_pitch_rad: f32,
    peak_pitch_acc_radps2: f32,
    rebound_speed_mps: f32,
    energy_initial_j: f32,
    energy_impact_j: f32,
    energy_rail_upper_j: f32,
    energy_rail_lower_j: f32,
    energy_bumper_j: f32,
    energy_brakes_j: f32,
    energy_suspension_j: f32,
    energy_active_j: f32,
    energy_kinetic_final_j: f32,
    energy_residual_j: f32,
    energy_residual_frac: f32,
    // --- occupant, over the occupant window --------------------------------------------------
    max_pelvis_disp_m: f32,
    peak_pelvis_decel_mps2: f32,
    max_chest_angle_rad: f32,
    peak_chest_acc_radps2: f32,
    min_chest_acc_radps2: f32,
    max_head_angle_rad: f32,
    peak_head_acc_radps2: f32,
    peak_head_rel_acc_radps2: f32,
    peak_head_omega_radps: f32,
    peak_head_accel_mps2: f32,
    peak_chest_accel_mps2: f32,
    peak_lap_belt_n: f32,
    peak_shoulder_belt_n: f32,
    peak_airbag_n: f32,
    // --- occupant, over the whole run ------------------------------------------------------
    min_pelvis_disp_m: f32,
    max_abs_body_angle_rad: f32,
    // --- criteria, risks, limits -----------------------------------------------------------
    hic15: f32,
    bric: f32,
    chest_clip3ms_g: f32,
    asi: f32,
    risk: array<f32, 4>,
    exceeds: array<u32, 4>,
}
