//! Resolution of a checked model config into the flat `Params` one scenario runs with: the
//! values in SI, the schedule in ticks, the derived parameters (`model::derive`).

use super::checks::{criteria_samples, schedule_ticks, Check};
use super::schema::*;
use super::LoadedConfig;
use crate::error::InputError;
use crate::model::derive::*;
use crate::model::params::*;
use crate::model::suspension::static_loads;
use crate::model::tyre::burckhardt_mu_f64;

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
    pub fn columns(&self) -> Vec<crate::catalogue::Column> {
        crate::catalogue::columns(&self.risk_names(), &self.limit_names())
    }

    pub fn case(&self, id: u32) -> Result<&CaseDef, InputError> {
        find_case(&self.source, &self.config, id)
    }

    /// The flat parameter struct of one case.
    pub fn resolve(&self, case_id: u32) -> Result<Params, InputError> {
        resolve_config(&self.source, &self.config, case_id)
    }
}

fn find_case<'c>(source: &str, config: &'c Config, id: u32) -> Result<&'c CaseDef, InputError> {
    config.cases.iter().find(|c| c.id == id).ok_or_else(|| {
        let ids: Vec<String> = config.cases.iter().map(|c| c.id.to_string()).collect();
        InputError::new(
            source,
            "--case",
            format!("unknown case {id} (the config defines {})", ids.join(", ")),
        )
    })
}

/// `LoadedConfig::resolve` of a config that is not a `LoadedConfig` (a sweep's scenario,
/// resolved in place without copying it into one); errors name `source`.
pub fn resolve_config(source: &str, c: &Config, case_id: u32) -> Result<Params, InputError> {
    let case = find_case(source, c, case_id)?;
    let k = Check { source };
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
    let (i_torso, i_head) =
        hinge_inertias(m2, m3, l2, l3, o.torso_inertia_kgm2, o.head_inertia_kgm2);
    let damping = |zeta: f64, k: f64, inertia: f64| damping_from_zeta(zeta, k, inertia) as f32;
    let dh = v.cg_height_m - o.cg_height_nominal_m;
    let (l1, beta) = shift_point(o.pelvis_offset_m, o.pelvis_angle_deg, dh);
    let (l5, gamma) = shift_point(o.dring_offset_m, o.dring_angle_deg, dh);
    let (l6, eps) = shift_point(o.airbag_offset_m, o.airbag_angle_deg, dh);
    let r = &c.restraints;
    let (k_shoulder, k_lap) = belt_split(r.belt_total_stiffness_npm, r.belt_shoulder_share);
    let (e1, e2) = rail_offsets(v.upper_rail_height_m, v.lower_rail_height_m, v.cg_height_m);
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
            + (c.criteria.occupant_window_s / c.schedule.tick().0).round() as u32,
        criteria_ticks: cs.ticks,
        method: match c.schedule.method {
            Method::Rk4 => METHOD_RK4,
            Method::Dp5 => METHOD_DP5,
        },
        precrash_pair: match c.schedule.precrash_pair {
            PrecrashPair::Bs3 => PRECRASH_PAIR_BS3,
            PrecrashPair::Dp5 => PRECRASH_PAIR_DP5,
        },
        dt_max_ticks: t.dt_max,
        dt_initial_ticks: t.dt_initial,
        max_attempts: c.schedule.max_attempts,
        rtol: {
            let s = &c.schedule;
            [
                s.rtol_vehicle,
                s.rtol_wheels,
                s.rtol_actuators,
                s.rtol_energy,
                s.rtol_occupant,
            ]
            .map(|v| v as f32)
        },
        atol: {
            let s = &c.schedule;
            [
                s.atol_vehicle,
                s.atol_wheels,
                s.atol_actuators,
                s.atol_energy,
                s.atol_occupant,
            ]
            .map(|v| v as f32)
        },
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
        gravity_unit_mps2: crate::catalogue::G0_MPS2 as f32,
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
        v0_max_iterations: c.schedule.v0_max_iterations,
        precrash_ticks: t.precrash,
        total_ticks: t.total,
        pre_step_ticks: t.pre_step,
        post_step_ticks: t.post_step,
        fine_hold_ticks: t.fine_hold,
        rebound_ticks: (c.rails.rebound_time_s / c.schedule.tick().0).round() as u32,
        controller_ticks: t.controller,
        output_ticks: t.output,
        upc_grid_points: c.upc.grid_points,
        tick_s: c.schedule.tick().0 as f32,
        t0_s: c.schedule.t0_s as f32,
        controller_period_s: c.schedule.controller_period_s as f32,
        impact_speed_mps: (c.scenario.impact_speed_kmh / 3.6) as f32,
        v0_guess_decel_mps2: match c.schedule.v0_guess {
            V0Guess::Fixed => c.schedule.v0_guess_decel_mps2,
            V0Guess::AxleLimits => match c.options.abs_model {
                AbsModel::Ideal => c.abs.ideal_mu * v.gravity_mps2,
                AbsModel::Slip => braking_decel_mps2(&Braking {
                    mass_kg: v.mass_kg,
                    gravity_mps2: v.gravity_mps2,
                    l_f_m: v.l_f_m,
                    l_r_m: v.l_r_m,
                    cg_height_m: v.cg_height_m,
                    mu: burckhardt_mu_f64(
                        ty.burckhardt_c1,
                        ty.burckhardt_c2,
                        ty.burckhardt_c3,
                        c.abs.target_slip,
                    ),
                    torque_front_nm: c.abs.torque_max_front_nm,
                    torque_rear_nm: c.abs.torque_max_rear_nm,
                    radius_m: ty.radius_m,
                    wheel_inertia_kgm2: ty.wheel_inertia_kgm2,
                }),
            },
        } as f32,
        v0_tolerance_mps: c.schedule.v0_tolerance_mps as f32,
        v0_slope: c.schedule.v0_slope as f32,
        v0_slope_deviation: c.schedule.v0_slope_deviation as f32,
        v0_upper_mps: v0_upper_mps(
            c.scenario.impact_speed_kmh / 3.6,
            &[
                ty.burckhardt_c1,
                c.abs.ideal_mu,
                sliding_mu(ty.burckhardt_c1, ty.burckhardt_c2, ty.burckhardt_c3),
            ],
            v.gravity_mps2,
            -c.schedule.t0_s,
        ) as f32,
        energy_residual_tolerance: c.schedule.energy_residual_tolerance as f32,
        gravity_mps2: v.gravity_mps2 as f32,
        mass_kg: v.mass_kg as f32,
        iyy_kgm2: v.iyy_kgm2 as f32,
        l_f_m: v.l_f_m as f32,
        l_r_m: v.l_r_m as f32,
        cg_height_m: v.cg_height_m as f32,
        e1_m: e1 as f32,
        e2_m: e2 as f32,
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
        mu_slide: sliding_mu(ty.burckhardt_c1, ty.burckhardt_c2, ty.burckhardt_c3) as f32,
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
