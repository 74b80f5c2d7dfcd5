// Mirror of src/model/suspension.rs (static_loads is resolved on the host, in f64).

fn front_travel(z: f32, a: vec2<f32>) -> f32 {
    return z - p.l_f_m * a.x;
}

fn rear_travel(z: f32, a: vec2<f32>) -> f32 {
    return z + p.l_r_m * a.x;
}

fn axle_force(k: f32, cd: f32, travel: f32, travel_rate: f32, u: f32, static_load: f32) -> f32 {
    return min(k * travel + cd * travel_rate - u, static_load);
}

// (F_Sf, F_Sr) with lift-off.
fn suspension_forces(z: f32, vz: f32, a: vec2<f32>, om: f32, uf: f32, ur: f32) -> vec2<f32> {
    let cth = a.y;
    let ff = axle_force(p.k_f_npm, p.c_f_nspm, front_travel(z, a), vz - p.l_f_m * om * cth, uf, p.static_load_front_n);
    let fr = axle_force(p.k_r_npm, p.c_r_nspm, rear_travel(z, a), vz + p.l_r_m * om * cth, ur, p.static_load_rear_n);
    return vec2<f32>(ff, fr);
}

// Static load minus the uncapped axle force, (front, rear): > 0 on the ground.
fn lift_margins(z: f32, vz: f32, a: vec2<f32>, om: f32, uf: f32, ur: f32) -> vec2<f32> {
    let cth = a.y;
    let front = p.k_f_npm * front_travel(z, a) + p.c_f_nspm * (vz - p.l_f_m * om * cth) - uf;
    let rear = p.k_r_npm * rear_travel(z, a) + p.c_r_nspm * (vz + p.l_r_m * om * cth) - ur;
    return vec2<f32>(p.static_load_front_n - front, p.static_load_rear_n - rear);
}
