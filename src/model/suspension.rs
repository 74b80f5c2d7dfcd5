//! Suspension (paper Eqs. 9–10) as axle spring/damper units with an active force, and wheel
//! lift-off: a massless wheel cannot pull the body down by more than its static load.

use super::params::Params;
use super::real::*;

/// Static tyre loads (N_f0, N_r0) = m g (l_r, l_f) / L. They sum to m g.
pub fn static_loads(mass_kg: f64, gravity_mps2: f64, l_f_m: f64, l_r_m: f64) -> (f64, f64) {
    let wb = l_f_m + l_r_m;
    (
        mass_kg * gravity_mps2 * l_r_m / wb,
        mass_kg * gravity_mps2 * l_f_m / wb,
    )
}

/// Front suspension extension z − l_f sinθ (positive: body above its static height).
#[inline]
pub fn front_travel<T: Real>(p: &Params, z: T, a: SinCos<T>) -> T {
    z - to_real::<T>(p.l_f_m) * a.s
}

/// Rear suspension extension z + l_r sinθ.
#[inline]
pub fn rear_travel<T: Real>(p: &Params, z: T, a: SinCos<T>) -> T {
    z + to_real::<T>(p.l_r_m) * a.s
}

/// Spring/damper/actuator force of one axle, positive in tension, capped at the static load
/// (the wheel lifts off instead of pulling).
#[inline]
pub fn axle_force<T: Real>(k: T, cd: T, travel: T, travel_rate: T, u: T, static_load: T) -> T {
    min(k * travel + cd * travel_rate - u, static_load)
}

/// (F_Sf, F_Sr) of paper Eqs. 9–10 with lift-off.
#[inline]
pub fn suspension_forces<T: Real>(
    p: &Params,
    z: T,
    vz: T,
    a: SinCos<T>,
    om: T,
    uf: T,
    ur: T,
) -> (T, T) {
    let cth = a.c;
    let ff = axle_force(
        to_real(p.k_f_npm),
        to_real(p.c_f_nspm),
        front_travel(p, z, a),
        vz - to_real::<T>(p.l_f_m) * om * cth,
        uf,
        to_real(p.static_load_front_n),
    );
    let fr = axle_force(
        to_real(p.k_r_npm),
        to_real(p.c_r_nspm),
        rear_travel(p, z, a),
        vz + to_real::<T>(p.l_r_m) * om * cth,
        ur,
        to_real(p.static_load_rear_n),
    );
    (ff, fr)
}

/// How far each axle is from lifting off: its static load minus the spring/damper/actuator
/// force `axle_force` caps (> 0 on the ground, ≤ 0 lifted). The force has a kink where it
/// crosses 0: the adaptive solver lands there.
#[inline]
pub fn lift_margins<T: Real>(p: &Params, z: T, vz: T, a: SinCos<T>, om: T, uf: T, ur: T) -> (T, T) {
    let cth = a.c;
    let front = to_real::<T>(p.k_f_npm) * front_travel(p, z, a)
        + to_real::<T>(p.c_f_nspm) * (vz - to_real::<T>(p.l_f_m) * om * cth)
        - uf;
    let rear = to_real::<T>(p.k_r_npm) * rear_travel(p, z, a)
        + to_real::<T>(p.c_r_nspm) * (vz + to_real::<T>(p.l_r_m) * om * cth)
        - ur;
    (
        to_real::<T>(p.static_load_front_n) - front,
        to_real::<T>(p.static_load_rear_n) - rear,
    )
}
