//! The scenario's state: the continuous vector RK4 integrates, and the discrete state that
//! changes only between steps (contact memory, latches, held controller outputs).

use super::abs::AbsChannel;
use super::occupant::OccupantAux;
use nalgebra::SVector;

/// Continuous states. Energy terms are integrated powers: the balance then checks the
/// integrator and every discrete event, like a crash code's energy report.
pub const X: usize = 0; // body travel since contact (m)
pub const VX: usize = 1;
pub const Z: usize = 2; // heave from static equilibrium (m)
pub const VZ: usize = 3;
pub const TH: usize = 4; // pitch, nose-down positive (rad)
pub const OM: usize = 5;
pub const XCL: usize = 6; // lower cross member travel = bumper stroke (m)
pub const VCL: usize = 7;
pub const WF: usize = 8; // wheel spin front/rear (rad/s)
pub const WR: usize = 9;
pub const TBF: usize = 10; // brake torque, actuator output (N·m)
pub const TBR: usize = 11;
pub const UF: usize = 12; // active suspension force, actuator output (N)
pub const UR: usize = 13;
pub const E_RAIL_U: usize = 14; // work absorbed (J)
pub const E_RAIL_L: usize = 15;
pub const E_BUMPER: usize = 16;
pub const E_TYRE_F: usize = 17;
pub const E_TYRE_R: usize = 18;
pub const E_SUSP: usize = 19;
pub const E_ACTIVE: usize = 20;
pub const XI: usize = 21; // occupant: pelvis travel relative to the body (m)
pub const TH2: usize = 22; // chest angle from vertical, forward positive (rad)
pub const TH3: usize = 23; // head angle from vertical (rad)
pub const VXI: usize = 24;
pub const OM2: usize = 25;
pub const OM3: usize = 26;
pub const NS: usize = 27;

pub type State<T> = SVector<T, NS>;

crate::shared_consts! {
    /// Error-control groups of the state: each has its own rtol and atol (`schedule.rtol_*`,
    /// `schedule.atol_*`), in its own units.
    pub STATE_GROUP_IDS {
        GROUP_VEHICLE = 0,
        GROUP_WHEELS = 1,
        GROUP_ACTUATORS = 2,
        GROUP_ENERGY = 3,
        GROUP_OCCUPANT = 4,
    }
}

/// The group of each state component, in state order.
pub const STATE_GROUP: [u32; NS] = [
    GROUP_VEHICLE,   // X
    GROUP_VEHICLE,   // VX
    GROUP_VEHICLE,   // Z
    GROUP_VEHICLE,   // VZ
    GROUP_VEHICLE,   // TH
    GROUP_VEHICLE,   // OM
    GROUP_VEHICLE,   // XCL
    GROUP_VEHICLE,   // VCL
    GROUP_WHEELS,    // WF
    GROUP_WHEELS,    // WR
    GROUP_WHEELS,    // TBF
    GROUP_WHEELS,    // TBR
    GROUP_ACTUATORS, // UF
    GROUP_ACTUATORS, // UR
    GROUP_ENERGY,    // E_RAIL_U
    GROUP_ENERGY,    // E_RAIL_L
    GROUP_ENERGY,    // E_BUMPER
    GROUP_ENERGY,    // E_TYRE_F
    GROUP_ENERGY,    // E_TYRE_R
    GROUP_ENERGY,    // E_SUSP
    GROUP_ENERGY,    // E_ACTIVE
    GROUP_OCCUPANT,  // XI
    GROUP_OCCUPANT,  // TH2
    GROUP_OCCUPANT,  // TH3
    GROUP_OCCUPANT,  // VXI
    GROUP_OCCUPANT,  // OM2
    GROUP_OCCUPANT,  // OM3
];

/// a == b component by component, every component compared: nalgebra's `==` walks the
/// vectors through an element iterator that stops at the first difference (about 600
/// instructions for 27 components, once per accepted step: 6 % of the CPU reference's
/// instructions); this reduction is vectorised.
#[inline]
pub fn state_equal<T: Copy + PartialEq>(a: &State<T>, b: &State<T>) -> bool {
    let mut same = true;
    for i in 0..NS {
        same &= a[i] == b[i];
    }
    same
}

/// Discrete state, constant within a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discrete<T> {
    /// t ≥ 0: rails and bumper exist.
    pub crash: bool,
    /// The occupant is integrated: in the final pre-crash iteration and after. The solve's
    /// earlier iterations need only the vehicle (one-way coupling), at half the cost.
    pub occupant_on: bool,
    pub rails_on: bool,
    /// ẋ has reached 0 (end of compression).
    pub stopped: bool,
    pub stop_tick: u32,
    pub rails_off_tick: u32,
    pub bottomed: bool,
    pub front_at_barrier: bool,
    /// Braked axle below `low_speed_mps`: wheel locked, sliding friction from then on.
    pub locked_front: bool,
    pub locked_rear: bool,
    pub max_defl_upper_m: T,
    pub max_defl_lower_m: T,
    pub abs_front: AbsChannel<T>,
    pub abs_rear: AbsChannel<T>,
    pub upc_demand_front_n: T,
    pub upc_demand_rear_n: T,
    /// Kinetic energy lost in plastic events (bumper bottoming), J.
    pub energy_bottoming_j: T,
    /// Energy entering at contact: the lower cross member, released with the body's speed.
    pub energy_released_j: T,
}

impl<T: nalgebra::RealField + Copy> Discrete<T> {
    pub fn new() -> Self {
        Self {
            crash: false,
            occupant_on: false,
            rails_on: true,
            stopped: false,
            stop_tick: 0,
            rails_off_tick: 0,
            bottomed: false,
            front_at_barrier: false,
            locked_front: false,
            locked_rear: false,
            max_defl_upper_m: T::zero(),
            max_defl_lower_m: T::zero(),
            abs_front: AbsChannel {
                torque_cmd_nm: T::zero(),
                integral_rad: T::zero(),
            },
            abs_rear: AbsChannel {
                torque_cmd_nm: T::zero(),
                integral_rad: T::zero(),
            },
            upc_demand_front_n: T::zero(),
            upc_demand_rear_n: T::zero(),
            energy_bottoming_j: T::zero(),
            energy_released_j: T::zero(),
        }
    }
}

impl<T: nalgebra::RealField + Copy> Default for Discrete<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// Quantities of the right-hand side worth observing (peaks, histories).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Aux<T> {
    pub decel_mps2: T,
    pub pitch_acc_radps2: T,
    pub rail_upper_n: T,
    pub rail_lower_n: T,
    pub defl_upper_m: T,
    pub defl_lower_m: T,
    pub susp_front_n: T,
    pub susp_rear_n: T,
    pub normal_front_n: T,
    pub normal_rear_n: T,
    pub tyre_front_n: T,
    pub tyre_rear_n: T,
    pub slip_front: T,
    pub slip_rear: T,
    pub occ: OccupantAux<T>,
}
