// Mirror of src/model/occupant.rs: the 3-body occupant, q = (xi, th2, th3). occupant_energy is
// the Rust side's test oracle and has no mirror.

struct Drive {
    acc_x: f32,
    th: f32,
    om: f32,
    th_acc: f32,
    pitch: vec2<f32>,
}

struct OccupantAux {
    pelvis_acc_x_mps2: f32,
    chest_acc_mps2: f32,
    head_acc_mps2: f32,
    chest_ang_acc_radps2: f32,
    head_ang_acc_radps2: f32,
    lap_belt_n: f32,
    shoulder_belt_n: f32,
    airbag_n: f32,
    seat_pan_n: f32,
    seat_back_nm: f32,
    head_restraint_nm: f32,
}

struct Deflection {
    delta: f32,
    d_xi: f32,
    d_th2: f32,
    d_th3: f32,
    d_th: f32,
}

fn deflection_rate(def: Deflection, qd: vec3<f32>, om: f32) -> f32 {
    return def.d_xi * qd.x + def.d_th2 * qd.y + def.d_th3 * qd.z + def.d_th * om;
}

fn point_angle(s: f32, co: f32) -> vec2<f32> {
    return vec2<f32>(s, co);
}

// (p(th), dp/dth)
fn pelvis_pitch_travel(pitch: vec2<f32>) -> vec2<f32> {
    let l1 = p.occ_l1_m;
    let beta = point_angle(p.occ_sin_beta, p.occ_cos_beta);
    let bt = angle_sub(beta, pitch);
    return vec2<f32>(l1 * (beta.x - bt.x), l1 * bt.y);
}

fn paper_restraints() -> bool {
    return p.restraint_mode == RESTRAINT_MODE_PAPER;
}

fn lap_deflection(q: vec3<f32>) -> Deflection {
    return Deflection(q.x, 1.0, 0.0, 0.0, 0.0);
}

fn shoulder_deflection(pitch: vec2<f32>, q: vec3<f32>, t2: vec2<f32>) -> Deflection {
    let pp = pelvis_pitch_travel(pitch);
    let keep = select(1.0, 0.0, paper_restraints());
    let l4 = p.occ_l4_m;
    let l5 = p.occ_l5_m;
    let gamma = point_angle(p.occ_sin_gamma, p.occ_cos_gamma);
    let gt = angle_sub(gamma, pitch);
    return Deflection(
        q.x + keep * pp.x + l4 * t2.x - l5 * (gamma.x - gt.x),
        1.0,
        l4 * t2.y,
        0.0,
        keep * pp.y - l5 * gt.y,
    );
}

fn airbag_deflection(pitch: vec2<f32>, q: vec3<f32>, t2: vec2<f32>, t3: vec2<f32>) -> Deflection {
    let pp = pelvis_pitch_travel(pitch);
    let keep = select(1.0, 0.0, paper_restraints());
    let l2 = p.occ_l2_m;
    let a3 = p.occ_l3_m * 0.5;
    let l6 = p.occ_l6_m;
    let eps = point_angle(p.occ_sin_eps, p.occ_cos_eps);
    let et = angle_add(eps, pitch);
    return Deflection(
        q.x + keep * pp.x + l2 * t2.x + a3 * t3.x - l6 * (et.x - eps.x),
        1.0,
        l2 * t2.y,
        a3 * t3.y,
        keep * pp.y - l6 * et.y,
    );
}

fn contact_force(k: f32, cd: f32, pen: f32, pen_rate: f32) -> f32 {
    return select(0.0, max(k * pen + cd * pen_rate, 0.0), pen > 0.0);
}

fn restraint_force(k: f32, cd: f32, slack: f32, def: Deflection, rate: f32) -> f32 {
    let pen = def.delta - slack;
    let two_sided = k * pen + cd * rate;
    return select(contact_force(k, cd, pen, rate), two_sided, paper_restraints());
}

// Penetrations of the one-sided contacts (CONTACTS: lap, shoulder, airbag, seat pan, seat
// back, head restraint); the adaptive solver lands on their engagement.
fn contact_penetrations(th: f32, q: vec3<f32>, crash: bool) -> array<f32, CONTACTS> {
    let pitch = sincos(th);
    let t2 = sincos(q.y);
    let t3 = sincos(q.z);
    let one_sided = !paper_restraints();
    let lap = lap_deflection(q).delta - p.lap_slack_m;
    let sh = shoulder_deflection(pitch, q, t2).delta - p.shoulder_slack_m;
    let ab = airbag_deflection(pitch, q, t2, t3).delta - p.airbag_slack_m;
    return array<f32, CONTACTS>(
        select(-1.0, lap, one_sided),
        select(-1.0, sh, one_sided),
        select(-1.0, ab, one_sided && crash),
        -q.x,
        th - q.y,
        th - q.z,
    );
}

fn mass_matrix(t2: vec2<f32>, t3: vec2<f32>) -> mat3x3<f32> {
    let m1 = p.occ_m1_kg;
    let m2 = p.occ_m2_kg;
    let m3 = p.occ_m3_kg;
    let l2 = p.occ_l2_m;
    let a2 = p.occ_l2_m * 0.5;
    let a3 = p.occ_l3_m * 0.5;
    let b2 = m2 * a2 + m3 * l2;
    let m11 = m1 + m2 + m3;
    let m12 = b2 * t2.y;
    let m13 = m3 * a3 * t3.y;
    let m22 = m2 * a2 * a2 + m3 * l2 * l2 + p.occ_i2_kgm2;
    let m23 = m3 * l2 * a3 * angle_sub(t2, t3).y;
    let m33 = m3 * a3 * a3 + p.occ_i3_kgm2;
    return mat3x3<f32>(vec3<f32>(m11, m12, m13), vec3<f32>(m12, m22, m23), vec3<f32>(m13, m23, m33));
}

// Cholesky solve of the symmetric positive definite 3x3 M x = f (NaN if M is not SPD, which
// the NaN check then flags), nalgebra's cholesky().solve() on the Rust side.
fn solve_spd3(m: mat3x3<f32>, f: vec3<f32>) -> vec3<f32> {
    let l11 = sqrt(m[0][0]);
    let l21 = m[0][1] / l11;
    let l31 = m[0][2] / l11;
    let l22 = sqrt(m[1][1] - l21 * l21);
    let l32 = (m[1][2] - l31 * l21) / l22;
    let l33 = sqrt(m[2][2] - l31 * l31 - l32 * l32);
    let y1 = f.x / l11;
    let y2 = (f.y - l21 * y1) / l22;
    let y3 = (f.z - l31 * y1 - l32 * y2) / l33;
    let x3 = y3 / l33;
    let x2 = (y2 - l32 * x3) / l22;
    let x1 = (y1 - l21 * x2 - l31 * x3) / l11;
    return vec3<f32>(x1, x2, x3);
}

struct OccupantRhs {
    qdd: vec3<f32>,
    aux: OccupantAux,
}

fn occupant_rhs(dr: Drive, q: vec3<f32>, qd: vec3<f32>, airbag_on: bool) -> OccupantRhs {
    let m2 = p.occ_m2_kg;
    let m3 = p.occ_m3_kg;
    let mtot = p.occ_m1_kg + m2 + m3;
    let l1 = p.occ_l1_m;
    let l2 = p.occ_l2_m;
    let a2 = p.occ_l2_m * 0.5;
    let a3 = p.occ_l3_m * 0.5;
    let b2 = m2 * a2 + m3 * l2;
    let pitch = dr.pitch;
    let t2 = sincos(q.y);
    let t3 = sincos(q.z);
    let s2 = t2.x;
    let c2 = t2.y;
    let s3 = t3.x;
    let c3 = t3.y;
    let w2 = qd.y;
    let w3 = qd.z;
    let g = p.gravity_mps2;

    // Acceleration of the pelvis point carried by the body.
    let bt = angle_sub(point_angle(p.occ_sin_beta, p.occ_cos_beta), pitch);
    let sb = bt.x;
    let cb = bt.y;
    let a0x = dr.acc_x + l1 * (cb * dr.th_acc + sb * dr.om * dr.om);
    let a0y = l1 * (sb * dr.th_acc - cb * dr.om * dr.om);

    // Gravity, joint springs (and optional dampers).
    var f = vec3<f32>(0.0, g * b2 * s2, g * m3 * a3 * s3);
    let hip = p.hip_k_nmprad * (q.y - dr.th) + p.hip_c_nmsprad * (w2 - dr.om);
    let neck = p.neck_k_nmprad * (q.z - q.y) + p.neck_c_nmsprad * (w3 - w2);
    f.y += neck - hip;
    f.z -= neck;

    // Restraints.
    var aux: OccupantAux;
    let lap = lap_deflection(q);
    aux.lap_belt_n = restraint_force(p.lap_k_npm, p.lap_c_nspm, p.lap_slack_m, lap, deflection_rate(lap, qd, dr.om));
    let sh = shoulder_deflection(pitch, q, t2);
    aux.shoulder_belt_n = restraint_force(p.shoulder_k_npm, p.shoulder_c_nspm, p.shoulder_slack_m, sh, deflection_rate(sh, qd, dr.om));
    let ab = airbag_deflection(pitch, q, t2, t3);
    let ab_force = restraint_force(p.airbag_k_npm, p.airbag_c_nspm, p.airbag_slack_m, ab, deflection_rate(ab, qd, dr.om));
    aux.airbag_n = select(0.0, ab_force, airbag_on);
    f.x -= aux.lap_belt_n * lap.d_xi;
    f.y -= aux.lap_belt_n * lap.d_th2;
    f.z -= aux.lap_belt_n * lap.d_th3;
    f.x -= aux.shoulder_belt_n * sh.d_xi;
    f.y -= aux.shoulder_belt_n * sh.d_th2;
    f.z -= aux.shoulder_belt_n * sh.d_th3;
    f.x -= aux.airbag_n * ab.d_xi;
    f.y -= aux.airbag_n * ab.d_th2;
    f.z -= aux.airbag_n * ab.d_th3;

    // Seat pan, seat back, head restraint.
    aux.seat_pan_n = contact_force(p.pan_k_npm, p.pan_c_nspm, -q.x, -qd.x);
    aux.seat_back_nm = contact_force(p.back_k_nmprad, p.back_c_nmsprad, dr.th - q.y, dr.om - w2);
    aux.head_restraint_nm = contact_force(p.headrest_k_nmprad, p.headrest_c_nmsprad, dr.th - q.z, dr.om - w3);
    f.x += aux.seat_pan_n;
    f.y += aux.seat_back_nm;
    f.z += aux.head_restraint_nm;

    // Inertial terms of the moving base and the chain's velocity-squared terms.
    let s23 = angle_sub(t2, t3).x;
    f.x += -mtot * a0x + b2 * s2 * w2 * w2 + m3 * a3 * s3 * w3 * w3;
    f.y += -b2 * (c2 * a0x - s2 * a0y) - m3 * l2 * a3 * s23 * w3 * w3;
    f.z += -m3 * a3 * (c3 * a0x - s3 * a0y) + m3 * l2 * a3 * s23 * w2 * w2;

    let qdd = solve_spd3(mass_matrix(t2, t3), f);

    // World-frame accelerations of the three CGs.
    let d1 = qdd.x;
    let d2 = qdd.y;
    let d3 = qdd.z;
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
    return OccupantRhs(qdd, aux);
}
