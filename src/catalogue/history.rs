//! Time histories of one scenario in display units, and the name and unit factor of every
//! channel: what both paths' recordings become (the GPU's rows and the CPU's recorder).

use super::G0_MPS2;
use crate::model::history::HISTORY_CHANNELS;

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// Column names with units, `t_s` first, and the factor from the SI channel to that unit.
pub const HISTORY_COLUMNS: [(&str, f64); HISTORY_CHANNELS] = [
    ("t_s", 1.0),
    ("x_m", 1.0),
    ("speed_mps", 1.0),
    ("decel_g", 1.0 / G0_MPS2),
    ("pitch_deg", DEG),
    ("pitch_rate_degps", DEG),
    ("pitch_acc_degps2", DEG),
    ("heave_m", 1.0),
    ("bumper_stroke_m", 1.0),
    ("rail_upper_force_n", 1.0),
    ("rail_lower_force_n", 1.0),
    ("rail_upper_defl_m", 1.0),
    ("rail_lower_defl_m", 1.0),
    ("tyre_load_front_n", 1.0),
    ("tyre_load_rear_n", 1.0),
    ("brake_force_front_n", 1.0),
    ("brake_force_rear_n", 1.0),
    ("slip_front", 1.0),
    ("slip_rear", 1.0),
    ("brake_torque_front_nm", 1.0),
    ("brake_torque_rear_nm", 1.0),
    ("u_front_n", 1.0),
    ("u_rear_n", 1.0),
    ("pelvis_disp_m", 1.0),
    ("pelvis_decel_g", 1.0 / G0_MPS2),
    ("chest_angle_deg", DEG),
    ("chest_acc_degps2", DEG),
    ("head_angle_deg", DEG),
    ("head_acc_degps2", DEG),
    ("head_abs_angle_deg", DEG),
    ("head_omega_radps", 1.0),
    ("head_abs_acc_radps2", 1.0),
    ("head_accel_g", 1.0 / G0_MPS2),
    ("chest_accel_g", 1.0 / G0_MPS2),
    ("lap_belt_n", 1.0),
    ("shoulder_belt_n", 1.0),
    ("airbag_n", 1.0),
    ("seat_pan_n", 1.0),
    ("seat_back_nm", 1.0),
    ("head_restraint_nm", 1.0),
];

/// Rows in display units, in time order; x is 0 at contact (negative before).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct History {
    pub rows: Vec<[f64; HISTORY_CHANNELS]>,
    /// The float type the rows were integrated in: what they are written with.
    pub precision: crate::model::real::Precision,
}

impl History {
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = HISTORY_COLUMNS.iter().position(|c| c.0 == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }

    /// Channel `name` at `t_s`, linear between the rows either side; None outside the rows or
    /// for a name that is no channel.
    pub fn value_at(&self, name: &str, t_s: f64) -> Option<f64> {
        let i = HISTORY_COLUMNS.iter().position(|c| c.0 == name)?;
        let after = self.rows.partition_point(|r| r[0] < t_s);
        let b = self.rows.get(after)?;
        if b[0] == t_s {
            return Some(b[i]);
        }
        let a = self.rows.get(after.checked_sub(1)?)?;
        let w = (t_s - a[0]) / (b[0] - a[0]);
        Some(a[i] + w * (b[i] - a[i]))
    }

    /// Build from SI rows (as any recorder stores them), given the pre-crash travel.
    pub fn from_si_rows(
        rows: impl IntoIterator<Item = [f64; HISTORY_CHANNELS]>,
        precrash_travel_m: f64,
        precision: crate::model::real::Precision,
    ) -> Self {
        let rows = rows
            .into_iter()
            .map(|mut r| {
                if r[0] < 0.0 {
                    // Before contact x counted from t0; the travel to contact makes it relative.
                    r[1] -= precrash_travel_m;
                }
                for (v, (_, scale)) in r.iter_mut().zip(HISTORY_COLUMNS.iter()) {
                    *v *= scale;
                }
                r
            })
            .collect();
        Self { rows, precision }
    }
}
