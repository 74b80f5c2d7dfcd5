//! The time-history channels of one scenario (MODEL.md section 5), in SI units: what a recorder
//! stores at each output tick. The CPU keeps them in memory; the GPU writes them to a buffer for
//! the few scenarios asked for. Units for display are applied by `io`.

use super::real::Real;
use super::state::*;

/// Channel count; names and display units are in `metrics::history::HISTORY_COLUMNS`.
pub const HISTORY_CHANNELS: usize = 40;

/// The channels at time t, SI (m, m/s, m/s², rad, rad/s, rad/s², N, N·m).
pub fn history_channels<T: Real>(t: T, y: &State<T>, a: &Aux<T>) -> [T; HISTORY_CHANNELS] {
    [
        t,
        y[X],
        y[VX],
        a.decel_mps2,
        y[TH],
        y[OM],
        a.pitch_acc_radps2,
        y[Z],
        y[XCL],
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
        y[TBF],
        y[TBR],
        y[UF],
        y[UR],
        y[XI],
        -a.occ.pelvis_acc_x_mps2,
        y[TH2] - y[TH],
        a.occ.chest_ang_acc_radps2 - a.pitch_acc_radps2,
        y[TH3] - y[TH2],
        a.occ.head_ang_acc_radps2 - a.occ.chest_ang_acc_radps2,
        y[TH3],
        y[OM3],
        a.occ.head_ang_acc_radps2,
        a.occ.head_acc_mps2,
        a.occ.chest_acc_mps2,
        a.occ.lap_belt_n,
        a.occ.shoulder_belt_n,
        a.occ.airbag_n,
        a.occ.seat_pan_n,
        a.occ.seat_back_nm,
        a.occ.head_restraint_nm,
    ]
}
