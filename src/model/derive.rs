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

/// Sliding friction of a locked wheel: the Burckhardt curve at slip 1.
pub fn sliding_mu(c1: f64, c2: f64, c3: f64) -> f64 {
    super::tyre::burckhardt_mu_f64(c1, c2, c3, 1.0)
}
