// Mirror of src/model/history.rs: the time-history channels in SI units, written straight into
// the history buffer row at `base` (building them as an array value first costs the whole
// kernel registers on lavapipe, recording or not).

// HISTORY_CHANNELS: constants.wgsl (generated).

fn history_channels(base: u32, t: f32, y: State, a: Aux) {
    history[base + 0u] = t;
    history[base + 1u] = y.x;
    history[base + 2u] = y.vx;
    history[base + 3u] = a.decel_mps2;
    history[base + 4u] = y.th;
    history[base + 5u] = y.om;
    history[base + 6u] = a.pitch_acc_radps2;
    history[base + 7u] = y.z;
    history[base + 8u] = y.xcl;
    history[base + 9u] = a.rail_upper_n;
    history[base + 10u] = a.rail_lower_n;
    history[base + 11u] = a.defl_upper_m;
    history[base + 12u] = a.defl_lower_m;
    history[base + 13u] = a.normal_front_n;
    history[base + 14u] = a.normal_rear_n;
    history[base + 15u] = a.tyre_front_n;
    history[base + 16u] = a.tyre_rear_n;
    history[base + 17u] = a.slip_front;
    history[base + 18u] = a.slip_rear;
    history[base + 19u] = y.tbf;
    history[base + 20u] = y.tbr;
    history[base + 21u] = y.uf;
    history[base + 22u] = y.ur;
    history[base + 23u] = y.xi;
    history[base + 24u] = -a.occ.pelvis_acc_x_mps2;
    history[base + 25u] = y.th2 - y.th;
    history[base + 26u] = a.occ.chest_ang_acc_radps2 - a.pitch_acc_radps2;
    history[base + 27u] = y.th3 - y.th2;
    history[base + 28u] = a.occ.head_ang_acc_radps2 - a.occ.chest_ang_acc_radps2;
    history[base + 29u] = y.th3;
    history[base + 30u] = y.om3;
    history[base + 31u] = a.occ.head_ang_acc_radps2;
    history[base + 32u] = a.occ.head_acc_mps2;
    history[base + 33u] = a.occ.chest_acc_mps2;
    history[base + 34u] = a.occ.lap_belt_n;
    history[base + 35u] = a.occ.shoulder_belt_n;
    history[base + 36u] = a.occ.airbag_n;
    history[base + 37u] = a.occ.seat_pan_n;
    history[base + 38u] = a.occ.seat_back_nm;
    history[base + 39u] = a.occ.head_restraint_nm;
}
