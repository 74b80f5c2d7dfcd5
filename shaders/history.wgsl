// Mirror of src/model/history.rs: the time-history channels in SI units.

const HISTORY_CHANNELS: u32 = 40u;

fn history_channels(t: f32, y: State, a: Aux) -> array<f32, 40> {
    return array<f32, 40>(
        t,
        y.x,
        y.vx,
        a.decel_mps2,
        y.th,
        y.om,
        a.pitch_acc_radps2,
        y.z,
        y.xcl,
        a.rail_upper_n,
        a.rail_lower_n,
        a.defl_upper_m,
        a.defl_lower_m,
        a.normal_front_n,
        a.normal_rear_n,
        a.tyre_front_n,
        a.tyre_rear_n,
        a.slip_front,
        a.slip_rear,
        y.tbf,
        y.tbr,
        y.uf,
        y.ur,
        y.xi,
        -a.occ.pelvis_acc_x_mps2,
        y.th2 - y.th,
        a.occ.chest_ang_acc_radps2 - a.pitch_acc_radps2,
        y.th3 - y.th2,
        a.occ.head_ang_acc_radps2 - a.occ.chest_ang_acc_radps2,
        y.th3,
        y.om3,
        a.occ.head_ang_acc_radps2,
        a.occ.head_acc_mps2,
        a.occ.chest_acc_mps2,
        a.occ.lap_belt_n,
        a.occ.shoulder_belt_n,
        a.occ.airbag_n,
        a.occ.seat_pan_n,
        a.occ.seat_back_nm,
        a.occ.head_restraint_nm
    );
}
