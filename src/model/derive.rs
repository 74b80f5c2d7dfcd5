//! Parameter derivations: the physics that turns configured values into the model's parameters
//! (damping from damping ratios, hinge inertias, body points after a CG move, the belt split,
//! rail offsets, the pitch inertia of a re-massed body, sliding friction). Config resolution
//! and every sweep input rule use these, so a derivation exists once. Host-side only: the
//! shaders receive the results in `Params`, so this file has no WGSL twin.

/// Viscous damping for damping ratio `zeta` of a spring `k` on `inertia` (mass or moment):
/// c = 2 ζ √(k I).
pub fn damping_from_zeta(zeta: f64, k: f64, inertia: f64) -> f64 {
    2.0 * zeta * (k * inertia).sqrt()
}

/// Inertias about their hinges, upright, of what the seat back and hip joint hold (torso and
/// head about pivot 1) and of what the head restraint and neck hold (head about pivot 2).
pub fn hinge_inertias(
    torso_mass_kg: f64,
    head_mass_kg: f64,
    torso_length_m: f64,
    head_length_m: f64,
    torso_inertia_kgm2: f64,
    head_inertia_kgm2: f64,
) -> (f64, f64) {
    let (m2, m3, l2, l3) = (torso_mass_kg, head_mass_kg, torso_length_m, head_length_m);
    let i_torso = torso_inertia_kgm2
        + m2 * (l2 / 2.0).powi(2)
        + head_inertia_kgm2
        + m3 * (l2 + l3 / 2.0).powi(2);
    let i_head = head_inertia_kgm2 + m3 * (l3 / 2.0).powi(2);
    (i_torso, i_head)
}

/// A body-fixed point given as (distance, angle from vertical) from the CG, after the CG moves
/// by `dh` (up positive): the point stays on the body, so its vertical offset from the CG
/// changes by −dh. Returns (distance, angle in radians).
pub fn shift_point(dist_m: f64, angle_deg: f64, dh_m: f64) -> (f64, f64) {
    let a = angle_deg.to_radians();
    let (horizontal, vertical) = (dist_m * a.sin(), dist_m * a.cos() - dh_m);
    (horizontal.hypot(vertical), horizontal.atan2(vertical))
}

/// The belts' total stiffness split into (shoulder, lap).
pub fn belt_split(total_npm: f64, shoulder_share: f64) -> (f64, f64) {
    let shoulder = total_npm * shoulder_share;
    (shoulder, total_npm - shoulder)
}

/// The rails' vertical offsets from the CG: (e1 above, e2 below).
pub fn rail_offsets(upper_height_m: f64, lower_height_m: f64, cg_height_m: f64) -> (f64, f64) {
    (upper_height_m - cg_height_m, cg_height_m - lower_height_m)
}

/// The pitch inertia of the body re-massed from `mass_kg` to `new_mass_kg` with the same
/// radius of gyration: I_yy scales with m.
pub fn pitch_inertia_for_mass(iyy_kgm2: f64, mass_kg: f64, new_mass_kg: f64) -> f64 {
    iyy_kgm2 * (new_mass_kg / mass_kg)
}

/// Headroom of the speed solve's bracket over the braking bound (the normal loads' sum swings
/// about m g while the body pitches and heaves).
pub const V0_BRACKET_HEADROOM: f64 = 1.5;

/// The top of the speed solve's bracket: no tyre brakes harder than the largest friction
/// coefficient the model can apply (the Burckhardt curve never exceeds c1; the ideal ABS's
/// and a locked wheel's μ), so from this initial speed the car reaches the barrier faster than
/// `impact_mps` after `precrash_s` of braking, with `V0_BRACKET_HEADROOM`.
pub fn v0_upper_mps(impact_mps: f64, mus: &[f64], gravity_mps2: f64, precrash_s: f64) -> f64 {
    let mu = mus.iter().cloned().fold(0.0, f64::max);
    impact_mps + V0_BRACKET_HEADROOM * mu * gravity_mps2 * precrash_s.max(0.0)
}

/// What `braking_decel_mps2` reads: the body, its axles' geometry, the tyre's μ at the ABS's
/// target slip, the brakes' torque limits per axle, the wheels.
pub struct Braking {
    pub mass_kg: f64,
    pub gravity_mps2: f64,
    pub l_f_m: f64,
    pub l_r_m: f64,
    pub cg_height_m: f64,
    pub mu: f64,
    pub torque_front_nm: f64,
    pub torque_rear_nm: f64,
    pub radius_m: f64,
    pub wheel_inertia_kgm2: f64,
}

/// Iterations of `braking_decel_mps2`'s fixed point: the load transfer moves the deceleration
/// by h μ / L (about a fifth) of its own change, so this settles to rounding.
const BRAKING_DECEL_ITERATIONS: usize = 40;

/// The steady braking deceleration the ABS holds, behind the speed solve's first guess
/// (`schedule.v0_guess = "axle_limits"`): each axle's tyre force at μ(λ*) on its static load
/// plus the load transfer m a h / L, capped by its brake torque, less what spins its wheels
/// down with the car (J a / r), over the rolling radius; their sum over the body mass, as a
/// fixed point in a. On the default sweep's braking scenarios it is 0.14 m/s² above what the
/// integration reaches on average (the ABS cycles below the peak; sd 0.06, at most 0.38),
/// where a fixed 10 m/s² misses by 0.68 (sd): the first trial then misses by 0.2 m/s rather
/// than 1 to 2.
pub fn braking_decel_mps2(b: &Braking) -> f64 {
    let (nf0, nr0) = super::suspension::static_loads(b.mass_kg, b.gravity_mps2, b.l_f_m, b.l_r_m);
    let wheelbase = b.l_f_m + b.l_r_m;
    let mut a = b.mu * b.gravity_mps2;
    for _ in 0..BRAKING_DECEL_ITERATIONS {
        let transfer = b.mass_kg * a * b.cg_height_m / wheelbase;
        let spin_down = b.wheel_inertia_kgm2 * a / b.radius_m;
        let front = (b.mu * (nf0 + transfer)).min((b.torque_front_nm - spin_down) / b.radius_m);
        let rear =
            (b.mu * (nr0 - transfer).max(0.0)).min((b.torque_rear_nm - spin_down) / b.radius_m);
        a = (front.max(0.0) + rear.max(0.0)) / b.mass_kg;
    }
    a
}

/// Sliding friction of a locked wheel: the Burckhardt curve at slip 1.
pub fn sliding_mu(c1: f64, c2: f64, c3: f64) -> f64 {
    super::tyre::burckhardt_mu_f64(c1, c2, c3, 1.0)
}
