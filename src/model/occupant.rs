//! The occupant (paper Eqs. 11–16): three bodies driven by the vehicle's x(t), θ(t), one-way
//! coupled. Coordinates q = (ξ, θ2, θ3): pelvis travel relative to the body, chest and head
//! angles from vertical (forward lean positive). Lagrange gives M(q) q̈ = f; docs/MODEL.md has
//! the derivation term by term.

use super::params::{Params, RESTRAINT_MODE_PAPER};
use super::real::*;
use nalgebra::{Matrix3, Vector3};

/// The vehicle motion the occupant feels: ẍ, θ, θ̇, θ̈, and sin/cos of θ (the vehicle's, taken
/// once per right-hand side for both).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive<T> {
    pub acc_x: T,
    pub th: T,
    pub om: T,
    pub th_acc: T,
    pub pitch: SinCos<T>,
}

/// Observables of the occupant at one instant (world-frame accelerations, restraint loads).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct OccupantAux<T> {
    pub pelvis_acc_x_mps2: T,
    pub chest_acc_mps2: T,
    pub head_acc_mps2: T,
    pub chest_ang_acc_radps2: T,
    pub head_ang_acc_radps2: T,
    pub lap_belt_n: T,
    pub shoulder_belt_n: T,
    pub airbag_n: T,
    pub seat_pan_n: T,
    pub seat_back_nm: T,
    pub head_restraint_nm: T,
}

/// A restraint deflection δ and its partial derivatives by ξ, θ2, θ3 and the vehicle pitch θ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deflection<T> {
    pub delta: T,
    pub d_xi: T,
    pub d_th2: T,
    pub d_th3: T,
    pub d_th: T,
}

impl<T: Real> Deflection<T> {
    /// δ̇ along the motion.
    #[inline]
    pub fn rate(&self, qd: &Vector3<T>, om: T) -> T {
        self.d_xi * qd[0] + self.d_th2 * qd[1] + self.d_th3 * qd[2] + self.d_th * om
    }
}

/// Angles of the body-fixed points, as (sin, cos).
#[inline]
fn point_angle<T: Real>(s: f32, co: f32) -> SinCos<T> {
    SinCos {
        s: to_real(s),
        c: to_real(co),
    }
}

/// Pelvis carried round the vehicle CG by pitch: p(θ) = l1 (sin β − sin(β − θ)), and dp/dθ.
#[inline]
pub fn pelvis_pitch_travel<T: Real>(p: &Params, pitch: SinCos<T>) -> (T, T) {
    let l1 = to_real::<T>(p.occ_l1_m);
    let beta = point_angle::<T>(p.occ_sin_beta, p.occ_cos_beta);
    let bt = angle_sub(beta, pitch);
    (l1 * (beta.s - bt.s), l1 * bt.c)
}

/// Whether the printed Eq. 15 is selected: its deflections omit the pelvis pitch term.
#[inline]
fn paper_restraints(p: &Params) -> bool {
    p.restraint_mode == RESTRAINT_MODE_PAPER
}

/// δ1 = ξ: lap belt.
#[inline]
pub fn lap_deflection<T: Real>(q: &Vector3<T>) -> Deflection<T> {
    Deflection {
        delta: q[0],
        d_xi: T::one(),
        d_th2: T::zero(),
        d_th3: T::zero(),
        d_th: T::zero(),
    }
}

/// δ2 = ξ + p(θ) + l4 sin θ2 − l5 (sin γ − sin(γ − θ)): shoulder belt contact against the D-ring.
#[inline]
pub fn shoulder_deflection<T: Real>(
    p: &Params,
    pitch: SinCos<T>,
    q: &Vector3<T>,
    t2: SinCos<T>,
) -> Deflection<T> {
    let (pp, dpp) = pelvis_pitch_travel(p, pitch);
    let keep = select(T::one(), T::zero(), paper_restraints(p));
    let (l4, l5) = (to_real::<T>(p.occ_l4_m), to_real::<T>(p.occ_l5_m));
    let gamma = point_angle::<T>(p.occ_sin_gamma, p.occ_cos_gamma);
    let gt = angle_sub(gamma, pitch);
    Deflection {
        delta: q[0] + keep * pp + l4 * t2.s - l5 * (gamma.s - gt.s),
        d_xi: T::one(),
        d_th2: l4 * t2.c,
        d_th3: T::zero(),
        d_th: keep * dpp - l5 * gt.c,
    }
}

/// δ3 = ξ + p(θ) + l2 sin θ2 + (l3/2) sin θ3 − l6 (sin(ε + θ) − sin ε): head against the airbag.
#[inline]
pub fn airbag_deflection<T: Real>(
    p: &Params,
    pitch: SinCos<T>,
    q: &Vector3<T>,
    t2: SinCos<T>,
    t3: SinCos<T>,
) -> Deflection<T> {
    let (pp, dpp) = pelvis_pitch_travel(p, pitch);
    let keep = select(T::one(), T::zero(), paper_restraints(p));
    let (l2, a3) = (
        to_real::<T>(p.occ_l2_m),
        to_real::<T>(p.occ_l3_m) * to_real(0.5),
    );
    let l6 = to_real::<T>(p.occ_l6_m);
    let eps = point_angle::<T>(p.occ_sin_eps, p.occ_cos_eps);
    let et = angle_add(eps, pitch);
    Deflection {
        delta: q[0] + keep * pp + l2 * t2.s + a3 * t3.s - l6 * (et.s - eps.s),
        d_xi: T::one(),
        d_th2: l2 * t2.c,
        d_th3: a3 * t3.c,
        d_th: keep * dpp - l6 * et.c,
    }
}

/// A one-sided contact or restraint: acts only while engaged (pen > 0), dampers included, and
/// only pushes (a belt never pushes, an airbag never pulls, a seat never holds).
#[inline]
pub fn contact_force<T: Real>(k: T, cd: T, pen: T, pen_rate: T) -> T {
    select(
        T::zero(),
        max(k * pen + cd * pen_rate, T::zero()),
        pen > T::zero(),
    )
}

/// Restraint force along its deflection: one-sided, or the paper's two-sided linear spring.
#[inline]
pub fn restraint_force<T: Real>(
    p: &Params,
    k: f32,
    cd: f32,
    slack: f32,
    def: &Deflection<T>,
    rate: T,
) -> T {
    let pen = def.delta - to_real(slack);
    let two_sided = to_real::<T>(k) * pen + to_real::<T>(cd) * rate;
    select(
        contact_force(to_real(k), to_real(cd), pen, rate),
        two_sided,
        paper_restraints(p),
    )
}

/// One-sided contacts of the occupant, in `occupant_rhs`'s order.
pub const CONTACTS: usize = 6;

/// Penetrations of the one-sided contacts (engaged while > 0): lap belt, shoulder belt, airbag,
/// seat pan, seat back, head restraint; the restraints' only with `restraint_mode =
/// "consistent"` (the paper's are two-sided springs), the airbag's only after contact. At
/// engagement a damper's force jumps from 0 to c·ṗen: the adaptive solver lands there.
pub fn contact_penetrations<T: Real>(
    p: &Params,
    th: T,
    q: &Vector3<T>,
    crash: bool,
) -> [T; CONTACTS] {
    let pitch = sincos(th);
    let (t2, t3) = (sincos(q[1]), sincos(q[2]));
    let never = to_real::<T>(-1.0);
    let one_sided = !paper_restraints(p);
    let lap = lap_deflection(q).delta - to_real(p.lap_slack_m);
    let sh = shoulder_deflection(p, pitch, q, t2).delta - to_real(p.shoulder_slack_m);
    let ab = airbag_deflection(p, pitch, q, t2, t3).delta - to_real(p.airbag_slack_m);
    [
        select(never, lap, one_sided),
        select(never, sh, one_sided),
        select(never, ab, one_sided && crash),
        -q[0],
        th - q[1],
        th - q[2],
    ]
}

/// M(q): symmetric positive definite for any angles (it is a kinetic energy's Hessian).
pub fn mass_matrix<T: Real>(p: &Params, t2: SinCos<T>, t3: SinCos<T>) -> Matrix3<T> {
    let (m1, m2, m3) = (
        to_real::<T>(p.occ_m1_kg),
        to_real::<T>(p.occ_m2_kg),
        to_real::<T>(p.occ_m3_kg),
    );
    let (l2, a2, a3) = (
        to_real::<T>(p.occ_l2_m),
        to_real::<T>(p.occ_l2_m) * to_real(0.5),
        to_real::<T>(p.occ_l3_m) * to_real(0.5),
    );
    let b2 = m2 * a2 + m3 * l2;
    let m11 = m1 + m2 + m3;
    let m12 = b2 * t2.c;
    let m13 = m3 * a3 * t3.c;
    let m22 = m2 * a2 * a2 + m3 * l2 * l2 + to_real::<T>(p.occ_i2_kgm2);
    let m23 = m3 * l2 * a3 * angle_sub(t2, t3).c;
    let m33 = m3 * a3 * a3 + to_real::<T>(p.occ_i3_kgm2);
    Matrix3::new(m11, m12, m13, m12, m22, m23, m13, m23, m33)
}

/// q̈ and the observables, given the vehicle's motion. `airbag_on` from contact on.
pub fn occupant_rhs<T: Real>(
    p: &Params,
    dr: &Drive<T>,
    q: &Vector3<T>,
    qd: &Vector3<T>,
    airbag_on: bool,
) -> (Vector3<T>, OccupantAux<T>) {
    let (m2, m3) = (to_real::<T>(p.occ_m2_kg), to_real::<T>(p.occ_m3_kg));
    let mtot = to_real::<T>(p.occ_m1_kg) + m2 + m3;
    let l1 = to_real::<T>(p.occ_l1_m);
    let (l2, a2, a3) = (
        to_real::<T>(p.occ_l2_m),
        to_real::<T>(p.occ_l2_m) * to_real(0.5),
        to_real::<T>(p.occ_l3_m) * to_real(0.5),
    );
    let b2 = m2 * a2 + m3 * l2;
    let pitch = dr.pitch;
    let (t2, t3) = (sincos(q[1]), sincos(q[2]));
    let (s2, c2, s3, c3) = (t2.s, t2.c, t3.s, t3.c);
    let (w2, w3) = (qd[1], qd[2]);
    let g = to_real::<T>(p.gravity_mps2);

    // Acceleration of the pelvis point carried by the body (x and pitch prescribed).
    let bt = angle_sub(point_angle::<T>(p.occ_sin_beta, p.occ_cos_beta), pitch);
    let (sb, cb) = (bt.s, bt.c);
    let a0x = dr.acc_x + l1 * (cb * dr.th_acc + sb * dr.om * dr.om);
    let a0y = l1 * (sb * dr.th_acc - cb * dr.om * dr.om);

    // Generalised forces: gravity, joint springs (and optional dampers).
    let mut f = Vector3::new(T::zero(), g * b2 * s2, g * m3 * a3 * s3);
    let hip = to_real::<T>(p.hip_k_nmprad) * (q[1] - dr.th)
        + to_real::<T>(p.hip_c_nmsprad) * (w2 - dr.om);
    let neck =
        to_real::<T>(p.neck_k_nmprad) * (q[2] - q[1]) + to_real::<T>(p.neck_c_nmsprad) * (w3 - w2);
    f[1] += neck - hip;
    f[2] -= neck;

    // Restraints: belts from t0, the airbag from contact.
    let mut aux = OccupantAux::<T>::default();
    let lap = lap_deflection(q);
    aux.lap_belt_n = restraint_force(
        p,
        p.lap_k_npm,
        p.lap_c_nspm,
        p.lap_slack_m,
        &lap,
        lap.rate(qd, dr.om),
    );
    let sh = shoulder_deflection(p, pitch, q, t2);
    aux.shoulder_belt_n = restraint_force(
        p,
        p.shoulder_k_npm,
        p.shoulder_c_nspm,
        p.shoulder_slack_m,
        &sh,
        sh.rate(qd, dr.om),
    );
    let ab = airbag_deflection(p, pitch, q, t2, t3);
    let ab_force = restraint_force(
        p,
        p.airbag_k_npm,
        p.airbag_c_nspm,
        p.airbag_slack_m,
        &ab,
        ab.rate(qd, dr.om),
    );
    aux.airbag_n = select(T::zero(), ab_force, airbag_on);
    for (force, def) in [
        (aux.lap_belt_n, &lap),
        (aux.shoulder_belt_n, &sh),
        (aux.airbag_n, &ab),
    ] {
        f[0] -= force * def.d_xi;
        f[1] -= force * def.d_th2;
        f[2] -= force * def.d_th3;
    }

    // Seat pan (ξ < 0), seat back (θ2 < θ), head restraint (θ3 < θ): one-sided.
    aux.seat_pan_n = contact_force(to_real(p.pan_k_npm), to_real(p.pan_c_nspm), -q[0], -qd[0]);
    aux.seat_back_nm = contact_force(
        to_real(p.back_k_nmprad),
        to_real(p.back_c_nmsprad),
        dr.th - q[1],
        dr.om - w2,
    );
    aux.head_restraint_nm = contact_force(
        to_real(p.headrest_k_nmprad),
        to_real(p.headrest_c_nmsprad),
        dr.th - q[2],
        dr.om - w3,
    );
    f[0] += aux.seat_pan_n;
    f[1] += aux.seat_back_nm;
    f[2] += aux.head_restraint_nm;

    // Inertial terms of the moving base and the velocity-squared terms of the chain.
    let s23 = angle_sub(t2, t3).s;
    f[0] += -mtot * a0x + b2 * s2 * w2 * w2 + m3 * a3 * s3 * w3 * w3;
    f[1] += -b2 * (c2 * a0x - s2 * a0y) - m3 * l2 * a3 * s23 * w3 * w3;
    f[2] += -m3 * a3 * (c3 * a0x - s3 * a0y) + m3 * l2 * a3 * s23 * w2 * w2;

    let mm = mass_matrix(p, t2, t3);
    let nan = T::zero() / T::zero();
    let qdd = mm
        .cholesky()
        .map(|ch| ch.solve(&f))
        .unwrap_or(Vector3::new(nan, nan, nan));

    // World-frame accelerations of the three CGs.
    let (d1, d2, d3) = (qdd[0], qdd[1], qdd[2]);
    let x1 = d1 + a0x;
    let x2 = x1 + a2 * (c2 * d2 - s2 * w2 * w2);
    let y2 = a0y - a2 * (s2 * d2 + c2 * w2 * w2);
    let x3 = x1 + l2 * (c2 * d2 - s2 * w2 * w2) + a3 * (c3 * d3 - s3 * w3 * w3);
    let y3 = a0y - l2 * (s2 * d2 + c2 * w2 * w2) - a3 * (s3 * d3 + c3 * w3 * w3);
    aux.pelvis_acc_x_mps2 = x1;
    aux.chest_acc_mps2 = sqrt(x2 * x2 + y2 * y2);
    aux.head_acc_mps2 = sqrt(x3 * x3 + y3 * y3);
    aux.chest_ang_acc_radps2 = d2;
    aux.head_ang_acc_radps2 = d3;
    (qdd, aux)
}

/// Kinetic and potential energy of the occupant in the frame translating with the body (for
/// the conservation test): E + V is constant when the body moves at constant speed without
/// pitching and every damper is off.
pub fn occupant_energy<T: Real>(
    p: &Params,
    th: T,
    om: T,
    q: &Vector3<T>,
    qd: &Vector3<T>,
    airbag_on: bool,
) -> (T, T) {
    let (m1, m2, m3) = (
        to_real::<T>(p.occ_m1_kg),
        to_real::<T>(p.occ_m2_kg),
        to_real::<T>(p.occ_m3_kg),
    );
    let l1 = to_real::<T>(p.occ_l1_m);
    let (l2, a2, a3) = (
        to_real::<T>(p.occ_l2_m),
        to_real::<T>(p.occ_l2_m) * to_real(0.5),
        to_real::<T>(p.occ_l3_m) * to_real(0.5),
    );
    let half = to_real::<T>(0.5);
    let pitch = sincos(th);
    let (t2, t3) = (sincos(q[1]), sincos(q[2]));
    let (s2, c2, s3, c3) = (t2.s, t2.c, t3.s, t3.c);
    let beta = point_angle::<T>(p.occ_sin_beta, p.occ_cos_beta);
    let bt = angle_sub(beta, pitch);
    let vx1 = qd[0] + l1 * bt.c * om;
    let vy1 = l1 * bt.s * om;
    let vx2 = vx1 + a2 * c2 * qd[1];
    let vy2 = vy1 - a2 * s2 * qd[1];
    let vx3 = vx1 + l2 * c2 * qd[1] + a3 * c3 * qd[2];
    let vy3 = vy1 - l2 * s2 * qd[1] - a3 * s3 * qd[2];
    let kinetic = half
        * (m1 * (vx1 * vx1 + vy1 * vy1)
            + m2 * (vx2 * vx2 + vy2 * vy2)
            + m3 * (vx3 * vx3 + vy3 * vy3)
            + to_real::<T>(p.occ_i1_kgm2) * om * om
            + to_real::<T>(p.occ_i2_kgm2) * qd[1] * qd[1]
            + to_real::<T>(p.occ_i3_kgm2) * qd[2] * qd[2]);
    let y1 = l1 * (bt.c - beta.c);
    let y2 = y1 + a2 * c2;
    let y3 = y1 + l2 * c2 + a3 * c3;
    let spring = |k: f32, pen: T| {
        select(
            T::zero(),
            half * to_real::<T>(k) * pen * pen,
            pen > T::zero(),
        )
    };
    let restraint = |k: f32, slack: f32, def: Deflection<T>| {
        let pen = def.delta - to_real(slack);
        select(
            spring(k, pen),
            half * to_real::<T>(k) * pen * pen,
            paper_restraints(p),
        )
    };
    let airbag = restraint(
        p.airbag_k_npm,
        p.airbag_slack_m,
        airbag_deflection(p, pitch, q, t2, t3),
    );
    let potential = to_real::<T>(p.gravity_mps2) * (m1 * y1 + m2 * y2 + m3 * y3)
        + half * to_real::<T>(p.hip_k_nmprad) * (q[1] - th) * (q[1] - th)
        + half * to_real::<T>(p.neck_k_nmprad) * (q[2] - q[1]) * (q[2] - q[1])
        + restraint(p.lap_k_npm, p.lap_slack_m, lap_deflection(q))
        + restraint(
            p.shoulder_k_npm,
            p.shoulder_slack_m,
            shoulder_deflection(p, pitch, q, t2),
        )
        + select(T::zero(), airbag, airbag_on)
        + spring(p.pan_k_npm, -q[0])
        + spring(p.back_k_nmprad, th - q[1])
        + spring(p.headrest_k_nmprad, th - q[2]);
    (kinetic, potential)
}
