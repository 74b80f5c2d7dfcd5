//! Events: the discrete updates at a step's end (the stop, the rails switching off, the bumper
//! bottoming, the front wheels at the barrier, the wheels locking), and the state events an
//! adaptive step lands on, detected at its end and located on its dense output.

use super::dopri::Dense;
use super::occupant::{contact_penetrations, CONTACTS};
use super::params::{Params, CURVE_POINTS};
use super::rails::*;
use super::real::*;
use super::schedule::{time_at, PHASE_CRASH, PHASE_POST};
use super::sim::Sim;
use super::state::*;
use super::suspension::lift_margins;
use super::vehicle::cross_member_free;
use nalgebra::Vector3;

/// Discrete updates at the end of a step (state `sim.y` at tick `sim.tick`).
pub fn after_step<T: Real>(sim: &mut Sim<T>, p: &Params, t_before: T, vx_before: T) {
    let t = time_at::<T>(p, sim.tick);
    let y = &mut sim.y;
    let d = &mut sim.d;
    let o = &mut sim.out;
    if d.crash {
        if !d.stopped && y[VX] <= T::zero() {
            d.stopped = true;
            d.stop_tick = sim.tick;
            let frac = vx_before / (vx_before - y[VX]);
            o.t_zero_velocity_s = (t_before + (t - t_before) * frac).to_f32();
        }
        let pitch = sincos(y[TH]);
        let du = upper_rail_deflection(p, y[X], pitch, upper_rail_gap(p));
        let dl = lower_rail_deflection(p, y[X], y[XCL], pitch);
        d.max_defl_upper_m = max(d.max_defl_upper_m, du);
        d.max_defl_lower_m = max(d.max_defl_lower_m, dl);
        if d.rails_on && d.stopped {
            let unloaded = upper_rail_force(p, du, d.max_defl_upper_m) <= T::zero()
                && lower_rail_force(p, dl, d.max_defl_lower_m) <= T::zero();
            if sim.tick - d.stop_tick >= p.rebound_ticks || unloaded {
                d.rails_on = false;
                d.rails_off_tick = sim.tick;
                o.rails_switched_off = 1;
                o.t_rails_off_s = t.to_f32();
            }
        }
        if p.eb_on != 0 && !d.bottomed && y[XCL] >= to_real(p.bumper_stroke_m) {
            // Plastic stop of the cross member on the bottomed cylinders.
            d.bottomed = true;
            d.energy_bottoming_j +=
                to_real::<T>(0.5) * to_real::<T>(p.cross_member_mass_kg) * y[VCL] * y[VCL];
            y[XCL] = to_real(p.bumper_stroke_m);
            y[VCL] = T::zero();
            o.bumper_bottomed = 1;
            o.bumper_bottom_time_s = t.to_f32();
            o.bumper_bottom_speed_mps = y[VX].to_f32();
        }
        let reach = to_real::<T>(p.wheel_reach_m)
            + select(T::zero(), to_real(p.bumper_stroke_m), p.eb_on != 0);
        if !d.front_at_barrier && y[X] >= reach {
            // Front wheels crushed against the barrier: their spin is lost, no more tyre force.
            d.front_at_barrier = true;
            let lost = to_real::<T>(0.5) * to_real::<T>(p.wheel_inertia_kgm2) * y[WF] * y[WF];
            y[E_TYRE_F] += lost;
            y[WF] = T::zero();
            y[TBF] = T::zero();
            o.front_wheels_reached_barrier = 1;
            o.t_front_wheels_barrier_s = t.to_f32();
        }
    }
    if p.abs_on != 0 && abs(y[VX]) < to_real(p.low_speed_mps) {
        // Below the ABS's working speed the braked wheels lock and slide.
        let half_j = to_real::<T>(0.5) * to_real::<T>(p.wheel_inertia_kgm2);
        if !d.locked_front {
            d.locked_front = true;
            let lost = half_j * y[WF] * y[WF];
            y[E_TYRE_F] += lost;
            y[WF] = T::zero();
            y[TBF] = T::zero();
        }
        if !d.locked_rear {
            d.locked_rear = true;
            let lost = half_j * y[WR] * y[WR];
            y[E_TYRE_R] += lost;
            y[WR] = T::zero();
            y[TBR] = T::zero();
        }
    }
    // The occupant window is integrated at the fine step too: the head's rebound whip off the
    // seat back (its BrIC peak, ~0.2 s) comes after the rails switch off, and at the coarse
    // step it moved BrIC by 0.2 % in f64 and amplified f32 rounding to 0.4 %.
    if sim.phase == PHASE_CRASH
        && !d.rails_on
        && sim.tick - d.rails_off_tick >= p.fine_hold_ticks
        && sim.tick >= p.occupant_window_end_tick
        && sim.tick.is_multiple_of(p.post_step_ticks)
    {
        sim.phase = PHASE_POST;
    }
}

/// The state events as g(y) that turns ≥ 0 inside a trial step: those that change the discrete
/// state at a step's end (bumper bottoming, front wheels at the barrier, wheels locking below
/// the ABS's speed) and the located kinks and jumps of the right-hand side (the rails, lift-off,
/// the occupant's contacts), each armed by the step's start `at`. The largest one (≥ 0 once any
/// has happened).
pub fn state_event<T: Real>(sim: &Sim<T>, p: &Params, at: &EventStart<T>, y: &State<T>) -> T {
    let d = &sim.d;
    let never = to_real::<T>(-1.0);
    let bottom = select(
        never,
        y[XCL] - to_real::<T>(p.bumper_stroke_m),
        d.crash && p.eb_on != 0 && !d.bottomed,
    );
    let reach =
        to_real::<T>(p.wheel_reach_m) + select(T::zero(), to_real(p.bumper_stroke_m), p.eb_on != 0);
    let wheels = select(never, y[X] - reach, d.crash && !d.front_at_barrier);
    let lock = select(
        never,
        to_real::<T>(p.low_speed_mps) - abs(y[VX]),
        p.abs_on != 0 && !(d.locked_front && d.locked_rear),
    );
    let pitch = sincos(y[TH]);
    // The rails' events can happen only in the crash with the rails on (each is armed by `at`,
    // false otherwise): before contact they are not evaluated at all.
    let rails = if d.crash && d.rails_on {
        rail_events(p, d, at, y, pitch)
    } else {
        [never; 6]
    };
    let [turn_u, turn_l, kink_u, kink_l, unload, onset] = rails;
    let mut g = max(max(bottom, max(wheels, lock)), max(turn_u, turn_l));
    g = max(g, max(max(kink_u, kink_l), max(unload, onset)));
    // An axle lifting off or landing: its suspension force's cap starts or stops acting.
    let m0 = at.lift;
    let m = lift_margins(p, y[Z], y[VZ], pitch, y[OM], y[UF], y[UR]);
    let lift = |now: T, then: T| {
        select(
            select(now, -now, then > T::zero()),
            never,
            then == T::zero(),
        )
    };
    g = max(g, max(lift(m.0, m0.0), lift(m.1, m0.1)));
    if d.occupant_on {
        // Occupant contacts that engage: those open at the current point (a contact at
        // exactly 0, as the seat at t0, starts closed: no damper jump there).
        let open = at.contacts;
        let q = Vector3::new(y[XI], y[TH2], y[TH3]);
        let pen = contact_penetrations(p, y[TH], &q, d.crash);
        for i in 0..CONTACTS {
            g = max(g, select(never, pen[i], open[i] < T::zero()));
        }
    }
    g
}

/// The rails' state events at y (see `state_event`), pitch = sincos(θ): turning, kink (upper,
/// lower), unloading after the stop, first contact.
pub fn rail_events<T: Real>(
    p: &Params,
    d: &Discrete<T>,
    at: &EventStart<T>,
    y: &State<T>,
    pitch: SinCos<T>,
) -> [T; 6] {
    let never = to_real::<T>(-1.0);
    // A rail on its loading curve that turns back: its deflection memory must take the peak,
    // or the stages after it would still load it (the unloading line is 40x stiffer).
    let (loading_u, loading_l) = at.loading;
    let (rate_u, rate_l) = rail_rates(p, d, y, pitch);
    let turn_u = select(never, -rate_u, loading_u);
    let turn_l = select(never, -rate_l, loading_l);
    // A rail on its loading curve reaching its next breakpoint: the force's slope changes there
    // (the deceleration's peaks sit on these kinks).
    let (du, dl) = rail_deflections(p, y, pitch);
    let (next_u, next_l) = at.next_breakpoints;
    let kink_u = select(never, du - next_u, loading_u && next_u.is_finite());
    let kink_l = select(never, dl - next_l, loading_l && next_l.is_finite());
    // A rail that first touches: its force jumps to the curve's initial crush force.
    let (open_u, open_l) = at.open;
    let onset = max(select(never, du, open_u), select(never, dl, open_l));
    // Both rails unloaded after the stop: they switch off there.
    let force = max(
        upper_rail_force(p, du, d.max_defl_upper_m),
        lower_rail_force(p, dl, d.max_defl_lower_m),
    );
    let unload = select(never, -force, at.loaded_after_stop);
    [turn_u, turn_l, kink_u, kink_l, unload, onset]
}

/// What the state events need of the current point (the start of the trial step), taken once
/// per attempt rather than in each of the bisection's evaluations.
pub struct EventStart<T> {
    loading: (bool, bool),
    next_breakpoints: (T, T),
    open: (bool, bool),
    loaded_after_stop: bool,
    lift: (T, T),
    /// The occupant's contact penetrations (with the occupant on).
    contacts: [T; CONTACTS],
}

pub fn event_start<T: Real>(sim: &Sim<T>, p: &Params) -> EventStart<T> {
    let y0 = &sim.y;
    let pitch = sincos(y0[TH]);
    let contacts = if sim.d.occupant_on {
        let q0 = Vector3::new(y0[XI], y0[TH2], y0[TH3]);
        contact_penetrations(p, y0[TH], &q0, sim.d.crash)
    } else {
        [T::zero(); CONTACTS]
    };
    // The rails' arming, only where their events can happen (as in `state_event`).
    let (loading, next_breakpoints, open, loaded_after_stop) = if sim.d.crash && sim.d.rails_on {
        let defl = rail_deflections(p, y0, pitch);
        (
            rails_loading(sim, p, defl, pitch),
            next_breakpoints(p, defl),
            rails_open(defl),
            rails_loaded_after_stop(sim, p, defl),
        )
    } else {
        let inf = T::one() / T::zero();
        ((false, false), (inf, inf), (false, false), false)
    };
    EventStart {
        loading,
        next_breakpoints,
        open,
        loaded_after_stop,
        lift: lift_margins(p, y0[Z], y0[VZ], pitch, y0[OM], y0[UF], y0[UR]),
        contacts,
    }
}

/// Whether each rail (deflections `defl` at the current point, in the crash with the rails on)
/// is being crushed on its loading curve (deflection at its maximum and growing).
pub fn rails_loading<T: Real>(
    sim: &Sim<T>,
    p: &Params,
    defl: (T, T),
    pitch: SinCos<T>,
) -> (bool, bool) {
    let d = &sim.d;
    let (du, dl) = defl;
    let (rate_u, rate_l) = rail_rates(p, d, &sim.y, pitch);
    (
        du > T::zero() && du >= d.max_defl_upper_m && rate_u > T::zero(),
        dl > T::zero() && dl >= d.max_defl_lower_m && rate_l > T::zero(),
    )
}

/// The next breakpoint of each rail's loading curve above its deflection `defl` (infinite past
/// the last).
pub fn next_breakpoints<T: Real>(p: &Params, defl: (T, T)) -> (T, T) {
    let (du, dl) = defl;
    let above = |defl: &[f32; CURVE_POINTS], d: T| {
        let mut next = T::one() / T::zero();
        for b in defl.iter() {
            let b = to_real::<T>(*b);
            next = select(next, min(next, b), b > d);
        }
        next
    };
    (
        above(&p.rail_upper_defl_m, du),
        above(&p.rail_lower_defl_m, dl),
    )
}

/// Whether each rail (deflections `defl`, in the crash with the rails on) is still short of
/// the barrier (or the cross member).
pub fn rails_open<T: Real>(defl: (T, T)) -> (bool, bool) {
    (defl.0 < T::zero(), defl.1 < T::zero())
}

/// After the stop, with the rails still on and either loaded (deflections `defl`).
pub fn rails_loaded_after_stop<T: Real>(sim: &Sim<T>, p: &Params, defl: (T, T)) -> bool {
    let d = &sim.d;
    if !d.stopped {
        return false;
    }
    let (du, dl) = defl;
    upper_rail_force(p, du, d.max_defl_upper_m) > T::zero()
        || lower_rail_force(p, dl, d.max_defl_lower_m) > T::zero()
}

/// Both rails' deflections at y (the after-contact measure: `x` from contact), pitch =
/// sincos(θ).
pub fn rail_deflections<T: Real>(p: &Params, y: &State<T>, pitch: SinCos<T>) -> (T, T) {
    (
        upper_rail_deflection(p, y[X], pitch, upper_rail_gap(p)),
        lower_rail_deflection(p, y[X], y[XCL], pitch),
    )
}

/// The rails' deflection rates, d/dt of `upper_rail_deflection` and `lower_rail_deflection`
/// (a = sincos(θ)).
pub fn rail_rates<T: Real>(p: &Params, d: &Discrete<T>, y: &State<T>, a: SinCos<T>) -> (T, T) {
    let vcl = select(T::zero(), y[VCL], cross_member_free(p, d));
    let lf = to_real::<T>(p.l_f_m);
    let up = y[VX] + y[OM] * (to_real::<T>(p.e1_m) * a.c - lf * a.s);
    let low = y[VX] - vcl - y[OM] * (to_real::<T>(p.e2_m) * a.c + lf * a.s);
    (up, low)
}

/// Bisections of the dense output that locate an event: 2^-12 of the step, finer than the
/// one-tick step the landing rounds to for any step up to 4,096 ticks.
pub const EVENT_BISECTIONS: u32 = 12;

/// The first θ ∈ (0, 1] with g(y(θ)) ≥ 0, bracketed to 2^-EVENT_BISECTIONS as (lo, hi) with
/// g(lo) < 0 ≤ g(hi), given g(y(1)) ≥ 0 > g(y(0)).
pub fn locate<T: Real, G: Fn(&State<T>) -> T>(dense: &Dense<T>, g: G) -> (T, T) {
    bisect(|theta| g(&dense.at(theta)))
}

/// `locate` of a function of θ.
pub fn bisect<T: Real, G: Fn(T) -> T>(g: G) -> (T, T) {
    let mut lo = T::zero();
    let mut hi = T::one();
    for _ in 0..EVENT_BISECTIONS {
        let mid = (lo + hi) * to_real(0.5);
        let crossed = g(mid) >= T::zero();
        hi = select(hi, mid, crossed);
        lo = select(mid, lo, crossed);
    }
    (lo, hi)
}
