//! The integration method as one descriptor, read by every layer that needs to know which
//! integrator a scenario runs (the GPU engine's kernels and dispatch budget, progress, the
//! accuracy gate's labels) instead of each testing `Params::method` on its own: its pairs and
//! their right-hand sides per step, the weight of one of its steps in a GPU dispatch's loop
//! budget, its pipeline constants, and its step counts (expected, for progress; bounded, for
//! the dispatch cap). Adding a method is a variant here, its step in `integrate`, and its twin.

use super::bs3::BS3_RHS_PER_STEP;
use super::dopri::DP5_RHS_PER_STEP;
use super::params::{Params, METHOD_DP5, PRECRASH_PAIR_BS3};
use super::schedule::solve_iterations;

/// One step formula (a Runge–Kutta tableau, embedded or not).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Pair {
    /// Classical fourth-order Runge–Kutta, no error estimate (`rk4`).
    Rk4,
    /// Dormand–Prince 5(4), FSAL, 4th-order dense output (`dopri`).
    Dp5,
    /// Bogacki–Shampine 3(2), FSAL, cubic Hermite dense output (`bs3`).
    Bs3,
}

impl Pair {
    /// Its name in configs and reports.
    pub const fn name(self) -> &'static str {
        match self {
            Pair::Rk4 => "rk4",
            Pair::Dp5 => "dp5",
            Pair::Bs3 => "bs3",
        }
    }

    /// Right-hand sides one step costs (an FSAL pair's first stage is the last step's last).
    pub const fn rhs_per_step(self) -> u32 {
        match self {
            Pair::Rk4 => 4,
            Pair::Dp5 => DP5_RHS_PER_STEP,
            Pair::Bs3 => BS3_RHS_PER_STEP,
        }
    }
}

/// The integrator of a scenario (`schedule.method`, and the adaptive one's pair before contact,
/// `schedule.precrash_pair`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// RK4 over MODEL.md section 4's fixed step schedule.
    Rk4,
    /// Error-controlled steps: `precrash` before contact, Dormand–Prince after.
    Adaptive { precrash: Pair },
}

/// RK4 steps an adaptive attempt counts as against a GPU dispatch's `steps_per_dispatch`: the
/// default 250 gives 15 attempts per dispatch, under 30,000 shader loop iterations at the worst
/// (12-step event bisections over the rail curves and contacts, the peak searches; a
/// controller sample's fuzzy centroid, 530 iterations when this was set, is now 16), under half
/// lavapipe's 65,535 (seven right-hand sides, a controller sample, event, extremum and peak
/// searches, the grid samples inside the step).
pub const ADAPTIVE_ATTEMPT_WEIGHT: u32 = 16;

impl Method {
    /// The method `p` runs.
    pub fn of(p: &Params) -> Method {
        if p.method != METHOD_DP5 {
            return Method::Rk4;
        }
        let precrash = if p.precrash_pair == PRECRASH_PAIR_BS3 {
            Pair::Bs3
        } else {
            Pair::Dp5
        };
        Method::Adaptive { precrash }
    }

    /// Error-controlled (steps are attempts, accepted or rejected).
    pub const fn adaptive(self) -> bool {
        matches!(self, Method::Adaptive { .. })
    }

    /// Its name in configs and reports (`schedule.method`).
    pub const fn name(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Adaptive { .. } => "dp5",
        }
    }

    /// The pairs before and after contact.
    pub const fn pairs(self) -> (Pair, Pair) {
        match self {
            Method::Rk4 => (Pair::Rk4, Pair::Rk4),
            Method::Adaptive { precrash } => (precrash, Pair::Dp5),
        }
    }

    /// RK4 steps one of its steps counts as in a GPU dispatch's loop budget.
    pub const fn attempt_weight(self) -> u32 {
        match self {
            Method::Rk4 => 1,
            Method::Adaptive { .. } => ADAPTIVE_ATTEMPT_WEIGHT,
        }
    }

    /// Its steps per dispatch for a budget of `rk4_steps` RK4 steps (at least one).
    pub const fn steps_per_dispatch(self, rk4_steps: u32) -> u32 {
        let n = rk4_steps / self.attempt_weight();
        if n == 0 {
            1
        } else {
            n
        }
    }

    /// kernel.wgsl's pipeline constants that specialise a kernel to it: `ADAPTIVE` and
    /// `PRECRASH_BS3`.
    pub const fn pipeline_constants(self) -> [(&'static str, bool); 2] {
        let (adaptive, bs3) = match self {
            Method::Rk4 => (false, false),
            Method::Adaptive { precrash } => (true, matches!(precrash, Pair::Bs3)),
        };
        [("ADAPTIVE", adaptive), ("PRECRASH_BS3", bs3)]
    }

    /// The steps (adaptive attempts) a scenario is expected to take, for progress reports only.
    /// RK4: every solve iteration's pre-crash steps, then the fine step through the occupant
    /// window (or the fine hold after a typical 0.1 s of rail contact, if longer), the post
    /// step after. Adaptive, roughly: the controllers' samples are landed on while they act,
    /// about 800 steps through the crash otherwise.
    pub fn expected_steps(self, p: &Params) -> u64 {
        if self.adaptive() {
            let controlled = p.abs_on != 0 || p.upc_on != 0;
            let runs = solve_iterations(p).min(3) as u64;
            let pre = if controlled {
                (p.precrash_ticks / p.controller_ticks.max(1)) as u64
            } else {
                50
            };
            let post = if controlled {
                ((p.total_ticks - p.precrash_ticks) / p.controller_ticks.max(1)) as u64
            } else {
                300
            };
            return pre * runs + 800 + post;
        }
        let pre = (p.precrash_ticks / p.pre_step_ticks.max(1)) as u64 * solve_iterations(p) as u64;
        let after = (p.total_ticks - p.precrash_ticks) as u64;
        let typical_rails_off = (0.1 / p.tick_s as f64) as u64;
        let fine = (p.occupant_window_end_tick.saturating_sub(p.precrash_ticks) as u64)
            .max(typical_rails_off + p.fine_hold_ticks as u64)
            .min(after);
        pre + fine + (after - fine) / p.post_step_ticks.max(1) as u64
    }

    /// An upper bound of the steps a scenario can take: RK4, all solve iterations with the
    /// crash phase at the fine step throughout; adaptive, the attempt cap (STATUS_STEP_CAP past
    /// it).
    pub fn max_steps(self, p: &Params) -> u64 {
        if self.adaptive() {
            return p.max_attempts as u64 + 2;
        }
        let pre = (p.precrash_ticks / p.pre_step_ticks) as u64 * p.v0_iterations.max(1) as u64;
        pre + (p.total_ticks - p.precrash_ticks) as u64 + 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::{METHOD_RK4, PRECRASH_PAIR_DP5};

    #[test]
    fn the_descriptor_reads_params_and_names_what_it_reads() {
        let mut p: Params = bytemuck::Zeroable::zeroed();
        p.method = METHOD_RK4;
        p.precrash_pair = PRECRASH_PAIR_BS3;
        // RK4 has no pre-crash pair.
        assert_eq!(Method::of(&p), Method::Rk4);
        assert_eq!(
            Method::Rk4.pipeline_constants(),
            [("ADAPTIVE", false), ("PRECRASH_BS3", false)]
        );
        p.method = METHOD_DP5;
        let m = Method::of(&p);
        assert_eq!(
            m,
            Method::Adaptive {
                precrash: Pair::Bs3
            }
        );
        assert_eq!(m.pairs(), (Pair::Bs3, Pair::Dp5));
        assert_eq!(
            m.pipeline_constants(),
            [("ADAPTIVE", true), ("PRECRASH_BS3", true)]
        );
        p.precrash_pair = PRECRASH_PAIR_DP5;
        assert_eq!(
            Method::of(&p).pipeline_constants()[1],
            ("PRECRASH_BS3", false)
        );
        assert_eq!((m.name(), Method::Rk4.name()), ("dp5", "rk4"));
        assert_eq!(
            [Pair::Rk4, Pair::Dp5, Pair::Bs3].map(Pair::rhs_per_step),
            [4, 6, 3]
        );
        // The dispatch budget: 250 RK4 steps are 15 attempts; never none.
        assert_eq!(m.steps_per_dispatch(250), 15);
        assert_eq!(m.steps_per_dispatch(3), 1);
        assert_eq!(Method::Rk4.steps_per_dispatch(250), 250);
    }
}
