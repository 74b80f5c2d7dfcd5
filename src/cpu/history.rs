//! Time histories of one scenario (MODEL.md section 5), recorded by the CPU path.

use crate::model::state::*;
use crate::model::vehicle::Aux;
use crate::model::{Real, Recorder};

const DEG: f64 = 180.0 / std::f64::consts::PI;
/// Standard gravity, the unit "g" (a unit, not the model's gravity).
pub const G0_MPS2: f64 = 9.80665;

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
