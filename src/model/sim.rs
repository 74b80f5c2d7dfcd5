//! What one scenario carries between the integrator's steps (`Sim`), and the recorder of its
//! time histories. The integrator (`integrate`) is a resumable state machine over `Sim`: the
//! GPU runs the same machine in bounded dispatches with `Sim` kept in a buffer, the CPU runs it
//! to the end.

use super::criteria::Criteria;
use super::outputs::Outputs;
use super::state::{Aux, Discrete, State};

/// Everything one scenario carries between steps.
#[derive(Clone, Copy, Debug)]
pub struct Sim<T> {
    pub y: State<T>,
    pub d: Discrete<T>,
    pub out: Outputs,
    pub tick: u32,
    pub phase: u32,
    /// Pre-crash solve iteration under way (the last one continues into the crash).
    pub iteration: u32,
    pub v0_mps: T,
    pub v0_prev_mps: T,
    pub err_prev_mps: T,
    /// The error of the trial before the last (DP5's convergence estimate).
    pub err_before_mps: T,
    /// The speed solve's bracket: the root lies in [v0_lo_mps, v0_hi_mps] (from physics at the
    /// start, narrowed by every integration's sign).
    pub v0_lo_mps: T,
    pub v0_hi_mps: T,
    pub energy_initial_j: T,
    pub cr: Criteria<T>,
    /// This integration is the last of the speed solve (the occupant is on, the summary kept).
    pub final_run: bool,
    // --- the adaptive solver's memory ------------------------------------------------------
    /// The controller's proposed step, in ticks (before clipping to events).
    pub h_ticks: T,
    /// The last accepted step's error norm (PI control).
    pub err_prev: T,
    /// f(y) at the current point, valid while `fsal` (first same as last).
    pub k1: State<T>,
    pub fsal: bool,
    /// At a new point: controllers still to sample, k1 and the observation still to take.
    pub fresh: bool,
    /// A state event located inside a trial step: the step is re-taken to end at `land_tick`,
    /// the last tick before it, then one short step to `cross_tick`, the first after it (0:
    /// none).
    pub land_tick: u32,
    pub cross_tick: u32,
    /// The last tick whose state was observed (each point once).
    pub observed_tick: u32,
}

/// Receives the state at output ticks of the final pre-crash iteration and the crash.
pub trait Recorder<T> {
    fn record(&mut self, t_s: T, y: &State<T>, aux: &Aux<T>);
    /// Whether it keeps anything: the adaptive solver evaluates the dense output at output
    /// ticks only for a recorder that does.
    fn wants(&self) -> bool {
        true
    }
}

/// Records nothing.
pub struct NoRecord;
impl<T> Recorder<T> for NoRecord {
    #[inline(always)]
    fn record(&mut self, _t_s: T, _y: &State<T>, _aux: &Aux<T>) {}
    fn wants(&self) -> bool {
        false
    }
}
