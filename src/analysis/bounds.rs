//! Box bounds for CMA-ES as pycma handles them by default (its `BoundTransform`): the search
//! runs unbounded, and every candidate is mapped into [lo, hi] by a periodic transformation
//! that is the identity over most of the box (all but a margin of max(1, |bound|) / 20 at
//! each end, at most half the box), quadratic in the margins (so it is continuously
//! differentiable and the search feels no wall), and mirrored and periodic beyond. Written
//! from pycma's documentation of the transformation and held to it (tests/cmaes.rs).

/// Bounds `lo < hi` on one coordinate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    pub lo: f64,
    pub hi: f64,
}

impl Bound {
    /// The widths of the quadratic margins at the lower and upper bound.
    fn margins(&self) -> (f64, f64) {
        let half = (self.hi - self.lo) / 2.0;
        let width = |b: f64| b.abs().max(1.0) / 20.0;
        (half.min(width(self.lo)), half.min(width(self.hi)))
    }

    /// `x` mapped into [lo, hi].
    pub fn transform(&self, x: f64) -> f64 {
        let (lo, hi) = (self.lo, self.hi);
        let (al, au) = self.margins();
        let mut x = x;
        // Far outside: shift by whole periods into [start, start + period).
        let start = lo - 2.0 * al - (hi - lo) / 2.0;
        if x < start || x > hi + 2.0 * au + (hi - lo) / 2.0 {
            let period = 2.0 * (hi - lo + al + au);
            x -= period * ((x - start) / period).floor();
        }
        // Mirror into the invertible domain [lo − al, hi + au].
        if x > hi + au {
            x -= 2.0 * (x - hi - au);
        }
        if x < lo - al {
            x += 2.0 * (lo - al - x);
        }
        if x < lo + al {
            lo + (x - (lo - al)).powi(2) / 4.0 / al
        } else if x < hi - au {
            x
        } else {
            hi - (x - (hi + au)).powi(2) / 4.0 / au
        }
    }
}

/// Every coordinate of `x` mapped into its bound.
pub fn transform(bounds: &[Bound], x: &[f64]) -> Vec<f64> {
    bounds.iter().zip(x).map(|(b, v)| b.transform(*v)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_identity_inside_and_the_bounds_never_left() {
        let b = Bound { lo: 1.0, hi: 11.0 };
        assert_eq!(b.transform(5.0), 5.0);
        for k in -2000..2000 {
            let y = b.transform(k as f64 * 0.37);
            assert!((1.0..=11.0).contains(&y), "{k}: {y}");
        }
        // Continuous at the margins' edges.
        let (al, _) = b.margins();
        assert!((b.transform(1.0 + al) - (1.0 + al)).abs() < 1e-12);
    }
}
