//! The whole scenario's right-hand side: the vehicle, then the occupant it drives.

use super::occupant::{occupant_rhs, Drive};
use super::params::Params;
use super::real::{sincos, Real};
use super::state::*;
use super::vehicle::vehicle_rhs;
use nalgebra::Vector3;

/// dy/dt of vehicle and occupant. One-way coupling: the occupant sees the vehicle's ẍ, θ, θ̇,
/// θ̈ of the same stage and does not act back.
pub fn scenario_rhs<T: Real>(p: &Params, d: &Discrete<T>, y: &State<T>) -> (State<T>, Aux<T>) {
    let pitch = sincos(y[TH]);
    let (mut dy, mut aux) = vehicle_rhs(p, d, y, pitch);
    if !d.occupant_on {
        return (dy, aux);
    }
    let drive = Drive {
        acc_x: dy[VX],
        th: y[TH],
        om: y[OM],
        th_acc: dy[OM],
        pitch,
    };
    let q = Vector3::new(y[XI], y[TH2], y[TH3]);
    let qd = Vector3::new(y[VXI], y[OM2], y[OM3]);
    let (qdd, occ) = occupant_rhs(p, &drive, &q, &qd, d.crash);
    dy[XI] = qd[0];
    dy[TH2] = qd[1];
    dy[TH3] = qd[2];
    dy[VXI] = qdd[0];
    dy[OM2] = qdd[1];
    dy[OM3] = qdd[2];
    aux.occ = occ;
    (dy, aux)
}
