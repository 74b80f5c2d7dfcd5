//! Windowed injury criteria computed while integrating, from samples on a fixed grid
//! (`criteria_ticks`), with short ring buffers instead of a history: HIC15 (FMVSS 208), the chest
//! 3 ms clip, and the vehicle's ASI (EN 1317, frontal form). Peak criteria (BrIC, head angular
//! acceleration) are plain maxima kept in `Outputs`.

use super::params::Params;
use super::real::*;

pub const HIC_RING: usize = 64;
pub const CLIP_RING: usize = 16;
pub const ASI_RING: usize = 128;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Criteria<T> {
    /// Samples taken inside the occupant window, and the head's ∫a dt (g·s) at each.
    pub hic_samples: u32,
    pub hic_last_g: T,
    pub hic_cum: [T; HIC_RING],
    pub hic15: T,
    /// Chest resultant acceleration samples (g) inside the occupant window.
    pub clip_samples: u32,
    pub clip_ring: [T; CLIP_RING],
    pub clip_g: T,
    /// Vehicle deceleration samples (g) over the whole run, and their running integral.
    pub asi_samples: u32,
    pub asi_last_g: T,
    pub asi_cum: [T; ASI_RING],
    pub asi: T,
}

impl<T: Real> Criteria<T> {
    pub fn new() -> Self {
        Self {
            hic_samples: 0,
            hic_last_g: T::zero(),
            hic_cum: [T::zero(); HIC_RING],
            hic15: T::zero(),
            clip_samples: 0,
            clip_ring: [T::zero(); CLIP_RING],
            clip_g: T::zero(),
            asi_samples: 0,
            asi_last_g: T::zero(),
            asi_cum: [T::zero(); ASI_RING],
            asi: T::zero(),
        }
    }
}

impl<T: Real> Default for Criteria<T> {
    fn default() -> Self {
        Self::new()
    }
}

/// The trapezoid running integral one sample on: `prev` plus the mean of the last and this
/// sample over `dt`, from 0 at the first sample (HIC and ASI keep it in their rings).
#[inline]
pub fn running_integral<T: Real>(prev: T, last: T, x: T, dt: T, first: bool) -> T {
    select(prev + to_real::<T>(0.5) * (last + x) * dt, T::zero(), first)
}

/// HIC: max over windows of at most `hic_window_samples` intervals ending at this sample of
/// (t2 − t1) [∫a dt / (t2 − t1)]^2.5, with ∫a dt by the trapezoid rule on the sample grid.
#[inline]
pub fn hic_sample<T: Real>(p: &Params, cr: &mut Criteria<T>, head_g: T) {
    let dt = to_real::<T>(p.criteria_period_s);
    let n = cr.hic_samples;
    let prev = cr.hic_cum[((n + HIC_RING as u32 - 1) % HIC_RING as u32) as usize];
    let cum = running_integral(prev, cr.hic_last_g, head_g, dt, n == 0);
    cr.hic_cum[(n % HIC_RING as u32) as usize] = cum;
    for k in 1..=p.hic_window_samples {
        if k <= n {
            let width = T::of_u32(k) * dt;
            let avg = (cum - cr.hic_cum[((n - k) % HIC_RING as u32) as usize]) / width;
            let hic = width * avg * avg * sqrt(max(avg, T::zero()));
            cr.hic15 = max(cr.hic15, hic);
        }
    }
    cr.hic_last_g = head_g;
    cr.hic_samples = n + 1;
}

/// 3 ms clip: the highest level the chest acceleration stays above for a continuous window of
/// `clip_window_samples` intervals (max over windows of the window minimum).
#[inline]
pub fn clip_sample<T: Real>(p: &Params, cr: &mut Criteria<T>, chest_g: T) {
    let n = cr.clip_samples;
    cr.clip_ring[(n % CLIP_RING as u32) as usize] = chest_g;
    let w = p.clip_window_samples;
    if n >= w {
        let mut lowest = chest_g;
        for k in 1..=w {
            lowest = min(lowest, cr.clip_ring[((n - k) % CLIP_RING as u32) as usize]);
        }
        cr.clip_g = max(cr.clip_g, lowest);
    }
    cr.clip_samples = n + 1;
}

/// ASI for a pure frontal pulse: max |ā_x| / limit, ā the `asi_window_samples`-interval moving
/// average of the deceleration.
#[inline]
pub fn asi_sample<T: Real>(p: &Params, cr: &mut Criteria<T>, decel_g: T) {
    let dt = to_real::<T>(p.criteria_period_s);
    let n = cr.asi_samples;
    let prev = cr.asi_cum[((n + ASI_RING as u32 - 1) % ASI_RING as u32) as usize];
    let cum = running_integral(prev, cr.asi_last_g, decel_g, dt, n == 0);
    cr.asi_cum[(n % ASI_RING as u32) as usize] = cum;
    let w = p.asi_window_samples;
    if n >= w {
        let avg = (cum - cr.asi_cum[((n - w) % ASI_RING as u32) as usize]) / (T::of_u32(w) * dt);
        cr.asi = max(cr.asi, abs(avg) / to_real::<T>(p.asi_limit_g));
    }
    cr.asi_last_g = decel_g;
    cr.asi_samples = n + 1;
}
