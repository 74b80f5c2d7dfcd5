//! ISO/TS 18571's objective rating of how well a comparison signal (a model's) matches a
//! reference signal (a test's): the rating crash engineers quote to say that a model matches
//! a test, in [0, 1] (1: the same curve). Written from the standard's public descriptions and
//! held to a public implementation, TU Graz's `objective_rating_metrics` (tests/iso18571.rs
//! runs it as an oracle).
//!
//! Both signals are sampled at the same instants, `dt_s` apart (the standard asks for 10 kHz),
//! over the evaluation interval. Four sub-ratings, weighted into the overall rating:
//! - corridor Z: every sample scored by its distance from the reference against an inner and
//!   an outer corridor (5 % and 50 % of the reference's peak magnitude);
//! - phase E_P: the time shift (up to 20 % of the interval) that maximises the correlation
//!   of the two signals, scored against that maximum;
//! - magnitude E_M: after the shift, the signals' relative L1 distance along a dynamic time
//!   warping path (a Sakoe–Chiba band of 10 %), scored against 50 %;
//! - slope E_S: after the shift, the relative L1 distance of their derivatives (central
//!   differences, smoothed over 9 samples), scored against 200 %.

/// The standard's constants (all of them its defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iso18571 {
    /// Exponents of the corridor, phase and magnitude scores' regressions.
    pub k_z: i32,
    pub k_p: i32,
    pub k_m: i32,
    /// Inner and outer corridor half-widths, as shares of the reference's peak |value|.
    pub a0: f64,
    pub b0: f64,
    /// The largest time shift the phase search tries, as a share of the samples.
    pub max_shift: f64,
    /// Magnitude and slope errors that score 0.
    pub eps_m: f64,
    pub eps_s: f64,
    /// The dynamic time warping band, as a share of the samples.
    pub dtw_band: f64,
    /// Weights of corridor, phase, magnitude and slope in the overall rating.
    pub weights: [f64; 4],
}

impl Default for Iso18571 {
    fn default() -> Self {
        Self {
            k_z: 2,
            k_p: 1,
            k_m: 1,
            a0: 0.05,
            b0: 0.5,
            max_shift: 0.2,
            eps_m: 0.5,
            eps_s: 2.0,
            dtw_band: 0.1,
            weights: [0.4, 0.2, 0.2, 0.2],
        }
    }
}

/// A comparison's ratings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rating {
    pub corridor: f64,
    pub phase: f64,
    pub magnitude: f64,
    pub slope: f64,
    /// The weighted sum of the four.
    pub overall: f64,
    /// The time shift the phase search found, in samples (positive: the comparison lags).
    pub shift_samples: i64,
}

/// Why two signals cannot be rated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RatingError {
    #[error("the signals have {0} and {1} samples: they must be sampled at the same instants")]
    Lengths(usize, usize),
    #[error(
        "{0} samples: the rating needs at least {MIN_SAMPLES} (the slope's smoothing takes 9)"
    )]
    TooShort(usize),
    #[error("a sample is not a finite number")]
    NonFinite,
    #[error("the sampling interval {0} s is not a positive number")]
    Interval(f64),
    #[error("the reference is zero everywhere: its corridor has no width")]
    FlatReference,
}

/// Fewest samples a rating takes.
pub const MIN_SAMPLES: usize = 10;

impl Iso18571 {
    /// Rate `comparison` against `reference`, both sampled `dt_s` apart at the same instants.
    pub fn rate(
        &self,
        reference: &[f64],
        comparison: &[f64],
        dt_s: f64,
    ) -> Result<Rating, RatingError> {
        let n = reference.len();
        if comparison.len() != n {
            return Err(RatingError::Lengths(n, comparison.len()));
        }
        if n < MIN_SAMPLES {
            return Err(RatingError::TooShort(n));
        }
        if !reference.iter().chain(comparison).all(|v| v.is_finite()) {
            return Err(RatingError::NonFinite);
        }
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(RatingError::Interval(dt_s));
        }
        let peak = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if peak == 0.0 {
            return Err(RatingError::FlatReference);
        }
        let corridor = self.corridor(reference, comparison, peak);
        let shift = best_shift(reference, comparison, self.max_shift);
        let (r, c) = shifted(reference, comparison, shift);
        let phase = self.phase(n, shift.unsigned_abs() as usize);
        let magnitude = self.magnitude(r, c);
        let slope = self.slope(r, c, dt_s);
        let [wz, wp, wm, ws] = self.weights;
        Ok(Rating {
            corridor,
            phase,
            magnitude,
            slope,
            overall: wz * corridor + wp * phase + wm * magnitude + ws * slope,
            shift_samples: shift,
        })
    }

    fn corridor(&self, reference: &[f64], comparison: &[f64], peak: f64) -> f64 {
        let (inner, outer) = (self.a0 * peak, self.b0 * peak);
        let sum: f64 = reference
            .iter()
            .zip(comparison)
            .map(|(r, c)| {
                let d = (r - c).abs();
                if d < inner {
                    1.0
                } else if d > outer {
                    0.0
                } else {
                    ((outer - d) / (outer - inner)).powi(self.k_z)
                }
            })
            .sum();
        sum / reference.len() as f64
    }

    fn phase(&self, n: usize, shift: usize) -> f64 {
        let limit = n as f64 * self.max_shift;
        if shift == 0 {
            1.0
        } else if shift as f64 >= limit {
            0.0
        } else {
            ((limit - shift as f64) / limit).powi(self.k_p)
        }
    }

    fn magnitude(&self, reference: &[f64], comparison: &[f64]) -> f64 {
        let path = warping_path(comparison, reference, self.dtw_band);
        let (mut diff, mut norm) = (0.0, 0.0);
        for (i, j) in path {
            diff += (comparison[i] - reference[j]).abs();
            norm += reference[j].abs();
        }
        let e = diff / norm;
        if e == 0.0 {
            1.0
        } else if e > self.eps_m {
            0.0
        } else {
            ((self.eps_m - e) / self.eps_m).powi(self.k_m)
        }
    }

    fn slope(&self, reference: &[f64], comparison: &[f64], dt_s: f64) -> f64 {
        let (r, c) = (
            smoothed_slope(reference, dt_s),
            smoothed_slope(comparison, dt_s),
        );
        let diff: f64 = r.iter().zip(&c).map(|(a, b)| (b - a).abs()).sum();
        let norm: f64 = r.iter().map(|a| a.abs()).sum();
        let e = diff / norm;
        if e <= 0.0 {
            1.0
        } else if e >= self.eps_s {
            0.0
        } else {
            (self.eps_s - e) / self.eps_s
        }
    }
}

/// Pearson's correlation of two equally long slices.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    sab / (saa * sbb).sqrt()
}

/// The shift (in samples, |m| < floor(n · max_share) + 1) of the comparison that correlates
/// best with the reference: positive when the comparison lags (it is moved earlier). Only a
/// strictly better correlation replaces one found at a smaller shift, and at each shift the
/// comparison moved earlier is tried first, as the standard orders them.
fn best_shift(reference: &[f64], comparison: &[f64], max_share: f64) -> i64 {
    let n = reference.len();
    let shifts = (n as f64 * max_share).floor() as usize + 1;
    let score = |rho: f64| if rho.is_nan() { f64::NEG_INFINITY } else { rho };
    let (mut best, mut at) = (score(correlation(reference, comparison)), 0i64);
    for m in 1..shifts.min(n - 1) {
        let earlier = score(correlation(&reference[..n - m], &comparison[m..]));
        if earlier > best {
            (best, at) = (earlier, m as i64);
        }
        let later = score(correlation(&reference[m..], &comparison[..n - m]));
        if later > best {
            (best, at) = (later, -(m as i64));
        }
    }
    at
}

/// The overlapping parts of the two signals once the comparison is shifted by `shift`.
fn shifted<'a>(reference: &'a [f64], comparison: &'a [f64], shift: i64) -> (&'a [f64], &'a [f64]) {
    let n = reference.len();
    let m = shift.unsigned_abs() as usize;
    if shift >= 0 {
        (&reference[..n - m], &comparison[m..])
    } else {
        (&reference[m..], &comparison[..n - m])
    }
}

/// The dynamic time warping path between `x` and `y` (equally long): squared differences as
/// the local cost, steps (−1, 0), (0, −1) and (−1, −1) of weight one, within a Sakoe–Chiba band
/// |i − j| < ceil(band · n); from (0, 0) to (n − 1, n − 1), ties taken in that step order.
fn warping_path(x: &[f64], y: &[f64], band: f64) -> Vec<(usize, usize)> {
    let n = x.len();
    let w = ((band * n as f64).ceil() as usize).max(1) - 1;
    // Row i holds columns i − w ..= i + w (clipped): the band, not the n × n matrix.
    let width = 2 * w + 1;
    let mut cost = vec![f64::INFINITY; n * width];
    let at = |i: usize, j: usize| -> Option<usize> {
        (j + w >= i && j <= i + w && j < n).then(|| i * width + (j + w - i))
    };
    for i in 0..n {
        for j in i.saturating_sub(w)..(i + w + 1).min(n) {
            let local = (x[i] - y[j]).powi(2);
            let before = if i == 0 && j == 0 {
                0.0
            } else {
                let up = i.checked_sub(1).and_then(|p| at(p, j)).map(|k| cost[k]);
                let left = j.checked_sub(1).and_then(|q| at(i, q)).map(|k| cost[k]);
                let diag = (i > 0 && j > 0)
                    .then(|| at(i - 1, j - 1))
                    .flatten()
                    .map(|k| cost[k]);
                [up, left, diag]
                    .into_iter()
                    .flatten()
                    .fold(f64::INFINITY, f64::min)
            };
            cost[at(i, j).expect("inside the band")] = before + local;
        }
    }
    let mut path = vec![(n - 1, n - 1)];
    let (mut i, mut j) = (n - 1, n - 1);
    while (i, j) != (0, 0) {
        let candidates = [
            (i.checked_sub(1), Some(j)),
            (Some(i), j.checked_sub(1)),
            (i.checked_sub(1), j.checked_sub(1)),
        ];
        let mut best: Option<(f64, usize, usize)> = None;
        for (p, q) in candidates {
            if let (Some(p), Some(q)) = (p, q) {
                if let Some(k) = at(p, q) {
                    if best.is_none_or(|(c, _, _)| cost[k] < c) {
                        best = Some((cost[k], p, q));
                    }
                }
            }
        }
        let (_, p, q) = best.expect("a path back to the start");
        (i, j) = (p, q);
        path.push((i, j));
    }
    path.reverse();
    path
}

/// The derivative by central differences (one-sided at the ends), averaged over 9 samples
/// inside and over the 1, 3, 5 and 7 samples nearest each end at the first and last four.
fn smoothed_slope(y: &[f64], dt_s: f64) -> Vec<f64> {
    let n = y.len();
    let d: Vec<f64> = (0..n)
        .map(|i| match i {
            0 => (y[1] - y[0]) / dt_s,
            i if i == n - 1 => (y[n - 1] - y[n - 2]) / dt_s,
            i => (y[i + 1] - y[i - 1]) / (2.0 * dt_s),
        })
        .collect();
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64;
    let mut out = vec![0.0; n];
    for i in 4..n - 4 {
        out[i] = mean(&d[i - 4..=i + 4]);
    }
    for k in 0..4 {
        let m = 2 * k + 1;
        out[k] = mean(&d[..m]);
        out[n - 1 - k] = mean(&d[n - m..]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// scale · sin(20 t) at 10 kHz, samples `from..to` (t = i · 0.1 ms).
    fn sine(scale: f64, from: usize, to: usize) -> Vec<f64> {
        (from..to)
            .map(|i| scale * (i as f64 * 1e-4 * 20.0).sin())
            .collect()
    }

    #[test]
    fn the_published_examples() {
        // objective_rating_metrics' README: on 0–0.15 s at 10 kHz, 1.3 sin(20t) rates 0.713;
        // two sines 10 ms apart, cut to their common 0.14 s, 0.815.
        let iso = Iso18571::default();
        let r = iso
            .rate(&sine(1.0, 0, 1500), &sine(1.3, 0, 1500), 1e-4)
            .unwrap();
        assert!((r.overall - 0.713).abs() < 5e-4, "{r:?}");
        let r = iso
            .rate(&sine(1.0, 100, 1500), &sine(1.0, 0, 1400), 1e-4)
            .unwrap();
        assert!((r.overall - 0.815).abs() < 5e-4, "{r:?}");
        assert_eq!(r.shift_samples.abs(), 100);
        let s = sine(1.0, 0, 1500);
        assert_eq!(iso.rate(&s, &s, 1e-4).unwrap().overall, 1.0);
    }

    #[test]
    fn bad_signals_are_refused() {
        let iso = Iso18571::default();
        let s = sine(1.0, 0, 1501);
        assert_eq!(
            iso.rate(&s, &s[1..], 1e-4),
            Err(RatingError::Lengths(1501, 1500))
        );
        assert_eq!(
            iso.rate(&s[..5], &s[..5], 1e-4),
            Err(RatingError::TooShort(5))
        );
        let mut nan = s.clone();
        nan[7] = f64::NAN;
        assert_eq!(iso.rate(&s, &nan, 1e-4), Err(RatingError::NonFinite));
        assert_eq!(iso.rate(&s, &s, 0.0), Err(RatingError::Interval(0.0)));
        let zero = vec![0.0; 100];
        assert_eq!(
            iso.rate(&zero, &zero, 1e-4),
            Err(RatingError::FlatReference)
        );
    }
}
