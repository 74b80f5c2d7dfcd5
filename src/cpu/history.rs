//! Time histories of one scenario (MODEL.md section 5), recorded by the CPU path.

use crate::model::state::Aux;
use crate::model::state::*;
use crate::model::{Real, Recorder};

use crate::metrics::G0_MPS2;

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// Column names, `t_s` first; units in the names.
pub const HISTORY_COLUMNS: &[&str] = &[
    "t_s",
    "x_m",
    "speed_mps",
    "decel_g",
    "pitch_deg",
    "pitch_rate_degps",
    "pitch_acc_degps2",
    "heave_m",
    "bumper_stroke_m",
    "rail_upper_force_n",
    "rail_lower_force_n",
    "rail_upper_defl_m",
    "rail_lower_defl_m",
    "tyre_load_front_n",
    "tyre_load_rear_n",
    "brake_force_front_n",
    "brake_force_rear_n",
    "slip_front",
    "slip_rear",
    "brake_torque_front_nm",
    "brake_torque_rear_nm",
    "u_front_n",
    "u_rear_n",
    "pelvis_disp_m",
    "pelvis_decel_g",
    "chest_angle_deg",
    "chest_acc_degps2",
    "head_angle_deg",
    "head_acc_degps2",
    "head_abs_angle_deg",
    "head_omega_radps",
    "head_abs_acc_radps2",
    "head_accel_g",
    "chest_accel_g",
    "lap_belt_n",
    "shoulder_belt_n",
    "airbag_n",
    "seat_pan_n",
    "seat_back_nm",
    "head_restraint_nm",
];

/// Rows of `HISTORY_COLUMNS`, in time order.
#[derive(Debug, Clone, Default)]
pub struct History {
    pub rows: Vec<Vec<f64>>,
    precrash_rows: usize,
}

impl History {
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = HISTORY_COLUMNS.iter().position(|c| *c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

impl<T: Real> Recorder<T> for History {
    fn record(&mut self, t_s: T, y: &State<T>, a: &Aux<T>) {
        let f = |v: T| v.to_f64();
        self.rows.push(vec![
            f(t_s),
            f(y[X]),
            f(y[VX]),
            f(a.decel_mps2) / G0_MPS2,
            f(y[TH]) * DEG,
            f(y[OM]) * DEG,
            f(a.pitch_acc_radps2) * DEG,
            f(y[Z]),
            f(y[XCL]),
            f(a.rail_upper_n),
            f(a.rail_lower_n),
            f(a.defl_upper_m),
            f(a.defl_lower_m),
            f(a.normal_front_n),
            f(a.normal_rear_n),
            f(a.tyre_front_n),
            f(a.tyre_rear_n),
            f(a.slip_front),
            f(a.slip_rear),
            f(y[TBF]),
            f(y[TBR]),
            f(y[UF]),
            f(y[UR]),
            f(y[XI]),
            -f(a.occ.pelvis_acc_x_mps2) / G0_MPS2,
            f(y[TH2] - y[TH]) * DEG,
            f(a.occ.chest_ang_acc_radps2 - a.pitch_acc_radps2) * DEG,
            f(y[TH3] - y[TH2]) * DEG,
            f(a.occ.head_ang_acc_radps2 - a.occ.chest_ang_acc_radps2) * DEG,
            f(y[TH3]) * DEG,
            f(y[OM3]),
            f(a.occ.head_ang_acc_radps2),
            f(a.occ.head_acc_mps2) / G0_MPS2,
            f(a.occ.chest_acc_mps2) / G0_MPS2,
            f(a.occ.lap_belt_n),
            f(a.occ.shoulder_belt_n),
            f(a.occ.airbag_n),
            f(a.occ.seat_pan_n),
            f(a.occ.seat_back_nm),
            f(a.occ.head_restraint_nm),
        ]);
    }

    /// Pre-crash rows were recorded with x from t0; shift them so x = 0 at contact.
    fn contact(&mut self, travel_m: T) {
        let travel = travel_m.to_f64();
        for row in &mut self.rows[self.precrash_rows..] {
            row[1] -= travel;
        }
        self.precrash_rows = self.rows.len();
    }
}
