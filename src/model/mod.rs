//! The physics of one scenario: pure functions and plain structs, no I/O.
//!
//! `shaders/` mirrors these files one to one (same split, function names and order).

pub mod abs;
pub mod bs3;
pub mod controller;
pub mod criteria;
pub mod curve;
pub mod derive;
pub mod dopri;
pub mod events;
pub mod fuzzy;
pub mod history;
pub mod integrate;
pub mod layout;
pub mod method;
pub mod observe;
pub mod occupant;
pub mod outputs;
pub mod params;
pub mod rails;
pub mod real;
pub mod risk;
pub mod rk4;
pub mod scenario;
pub mod schedule;
pub mod sim;
pub mod state;
pub mod suspension;
pub mod tyre;
pub mod vehicle;

pub use integrate::simulate;
pub use outputs::Outputs;
pub use params::Params;
pub use real::Real;
pub use sim::{NoRecord, Recorder};
