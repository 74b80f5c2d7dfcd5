//! The vehicle's right-hand side: paper Eqs. 1–4 and 8 with every force of section 2, plus the
//! powers that feed the energy balance.

use super::params::{Params, ABS_MODEL_IDEAL};
use super::rails::*;
use super::real::*;
use super::state::*;
use super::suspension::suspension_forces;
use super::tyre::*;

// How an axle's tyre force arises.
crate::shared_consts! {
    /// How an axle meets the road.
    pub AXLE_MODES {
        /// Free rolling, or wheels crushed against the barrier: no force.
        AXLE_FREE = 0,
        /// Ideal ABS (μ_abs), or locked at low speed (μ_slide).
        AXLE_SLIDE = 1,
        /// Wheel spin state, Burckhardt slip, ABS torque.
        AXLE_WHEEL = 2,
    }
}

/// One axle's tyre force, wheel and brake rates and the power its tyre and brake dissipate.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AxleOut<T> {
    pub force_n: T,
    pub omega_dot: T,
    pub power_w: T,
    pub slip: T,
}

#[inline]
pub fn axle_regime<T: Real>(p: &Params, d: &Discrete<T>, front: bool) -> u32 {
    let locked = select(d.locked_rear, d.locked_front, front);
    if p.abs_on == 0 || (front && d.front_at_barrier) {
        AXLE_FREE
    } else if locked || p.abs_model == ABS_MODEL_IDEAL {
        AXLE_SLIDE
    } else {
        AXLE_WHEEL
    }
}

/// Tyre force of one axle. `v_contact` is the body's speed at the ground, ẋ − (h + z) θ̇: the
/// point where the tyre force acts, so its power matches the pitch moment in Eq. 3.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn axle_tyre<T: Real>(
    p: &Params,
    regime: u32,
    locked: bool,
    vx: T,
    v_contact: T,
    omega: T,
    torque_nm: T,
    normal_n: T,
) -> AxleOut<T> {
    let mut out = AxleOut {
        force_n: T::zero(),
        omega_dot: T::zero(),
        power_w: T::zero(),
        slip: T::zero(),
    };
    if regime == AXLE_SLIDE {
        let mu = select(to_real::<T>(p.mu_abs_ideal), to_real(p.mu_slide), locked);
        out.force_n = sliding_force(p, mu, normal_n, vx);
        out.power_w = out.force_n * v_contact;
        out.slip = select(T::zero(), T::one(), locked);
    } else if regime == AXLE_WHEEL {
        out.slip = wheel_slip(p, vx, omega);
        out.force_n = burckhardt_mu(p, out.slip) * normal_n;
        let t_eff = effective_brake_torque(p, torque_nm, omega);
        out.omega_dot = wheel_spin_acc(p, out.force_n, t_eff);
        out.power_w =
            out.force_n * (v_contact - omega * to_real::<T>(p.wheel_radius_m)) + t_eff * omega;
    }
    out
}

/// Lower cross member free to move: EB case, after contact, before the cylinders bottom.
#[inline]
pub fn cross_member_free<T: Real>(p: &Params, d: &Discrete<T>) -> bool {
    p.eb_on != 0 && d.crash && !d.bottomed
}

/// Kinetic energy of everything that moves: body (x, z, θ), wheels, lower cross member.
#[inline]
pub fn kinetic_energy<T: Real>(p: &Params, d: &Discrete<T>, y: &State<T>) -> T {
    let half = to_real::<T>(0.5);
    let body = to_real::<T>(p.mass_kg) * (y[VX] * y[VX] + y[VZ] * y[VZ])
        + to_real::<T>(p.iyy_kgm2) * y[OM] * y[OM];
    let wheels = to_real::<T>(p.wheel_inertia_kgm2) * (y[WF] * y[WF] + y[WR] * y[WR]);
    let cl = select(
        T::zero(),
        to_real::<T>(p.cross_member_mass_kg) * y[VCL] * y[VCL],
        cross_member_free(p, d),
    );
    half * (body + wheels + cl)
}

/// The actuators' first-order lags towards the controllers' held outputs: the only terms of the
/// right-hand side a controller sample changes, so the adaptive solver refreshes just these
/// after one (first same as last for the rest).
#[inline]
pub fn actuator_rates<T: Real>(p: &Params, d: &Discrete<T>, y: &State<T>, dy: &mut State<T>) {
    let brake = |cmd: T, torque: T, front: bool| {
        let rate = (cmd - torque) / to_real::<T>(p.brake_lag_s);
        select(T::zero(), rate, axle_regime(p, d, front) == AXLE_WHEEL)
    };
    dy[TBF] = brake(d.abs_front.torque_cmd_nm, y[TBF], true);
    dy[TBR] = brake(d.abs_rear.torque_cmd_nm, y[TBR], false);
    dy[UF] = (d.upc_demand_front_n - y[UF]) / to_real::<T>(p.upc_lag_s);
    dy[UR] = (d.upc_demand_rear_n - y[UR]) / to_real::<T>(p.upc_lag_s);
}

/// dy/dt of the vehicle and the observed quantities at (y, d); pitch = sincos(θ).
pub fn vehicle_rhs<T: Real>(
    p: &Params,
    d: &Discrete<T>,
    y: &State<T>,
    pitch: SinCos<T>,
) -> (State<T>, Aux<T>) {
    let (x, vx, z, vz, om) = (y[X], y[VX], y[Z], y[VZ], y[OM]);
    let mut dy = State::<T>::zeros();
    let mut aux = Aux::<T>::default();

    // Front-end rails: only after contact, and until they are switched off. Before contact x
    // is travel since t0, so deflections mean nothing yet: they are reported 0 and, like the
    // forces while the rails are off, not evaluated (the solve's trials are all pre-crash).
    if d.crash {
        aux.defl_upper_m = upper_rail_deflection(p, x, pitch, upper_rail_gap(p));
        aux.defl_lower_m = lower_rail_deflection(p, x, y[XCL], pitch);
    }
    if d.crash && d.rails_on {
        aux.rail_upper_n = upper_rail_force(p, aux.defl_upper_m, d.max_defl_upper_m);
        aux.rail_lower_n = lower_rail_force(p, aux.defl_lower_m, d.max_defl_lower_m);
    }
    let (fu, fl) = (aux.rail_upper_n, aux.rail_lower_n);
    let d1 = moment_arm_upper(p, pitch);
    let d2 = moment_arm_lower(p, pitch);

    // Extendable bumper: the lower rails push the cross member into the damped cylinders.
    let free_cl = cross_member_free(p, d);
    let vcl = select(T::zero(), y[VCL], free_cl);
    let damper = to_real::<T>(p.bumper_damping_nspm) * vcl;

    // Suspension and tyre loads.
    let (fsf, fsr) = suspension_forces(p, z, vz, pitch, om, y[UF], y[UR]);
    aux.susp_front_n = fsf;
    aux.susp_rear_n = fsr;
    aux.normal_front_n = to_real::<T>(p.static_load_front_n) - fsf;
    aux.normal_rear_n = to_real::<T>(p.static_load_rear_n) - fsr;

    // Tyres, wheels, brakes.
    let arm = to_real::<T>(p.cg_height_m) + z;
    let v_contact = vx - arm * om;
    let front = axle_tyre(
        p,
        axle_regime(p, d, true),
        d.locked_front,
        vx,
        v_contact,
        y[WF],
        y[TBF],
        aux.normal_front_n,
    );
    let rear = axle_tyre(
        p,
        axle_regime(p, d, false),
        d.locked_rear,
        vx,
        v_contact,
        y[WR],
        y[TBR],
        aux.normal_rear_n,
    );
    aux.tyre_front_n = front.force_n;
    aux.tyre_rear_n = rear.force_n;
    aux.slip_front = front.slip;
    aux.slip_rear = rear.slip;
    let fb = front.force_n + rear.force_n;

    // Equations of motion (paper Eqs. 1–4).
    let (lf, lr) = (to_real::<T>(p.l_f_m), to_real::<T>(p.l_r_m));
    let ax = -(fu + fl + fb) / to_real::<T>(p.mass_kg);
    let az = -(fsf + fsr) / to_real::<T>(p.mass_kg);
    let ath = (fsf * lf - fsr * lr - fu * d1 + fl * d2 + fb * arm) / to_real::<T>(p.iyy_kgm2);
    aux.decel_mps2 = -ax;
    aux.pitch_acc_radps2 = ath;
    dy[X] = vx;
    dy[VX] = ax;
    dy[Z] = vz;
    dy[VZ] = az;
    dy[TH] = om;
    dy[OM] = ath;
    dy[XCL] = vcl;
    dy[VCL] = select(
        T::zero(),
        (fl - damper) / to_real::<T>(p.cross_member_mass_kg),
        free_cl,
    );
    dy[WF] = front.omega_dot;
    dy[WR] = rear.omega_dot;
    actuator_rates(p, d, y, &mut dy);

    // Powers absorbed, each the exact counterpart of its force's terms above.
    let vf = vz - lf * om;
    let vr = vz + lr * om;
    dy[E_RAIL_U] = fu * (vx + d1 * om);
    dy[E_RAIL_L] = fl * (vx - vcl - d2 * om);
    dy[E_BUMPER] = damper * vcl;
    dy[E_TYRE_F] = front.power_w;
    dy[E_TYRE_R] = rear.power_w;
    dy[E_SUSP] = fsf * vf + fsr * vr;
    dy[E_ACTIVE] = y[UF] * vf + y[UR] * vr;
    (dy, aux)
}
