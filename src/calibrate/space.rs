//! The parameter space: each fitted parameter's box, searched in unit coordinates (0 at lo,
//! 1 at hi, uniform in the value or in its logarithm), so that CMA-ES's one step size, the
//! global stage's Sobol points and the covariance's correlations mean the same for a
//! stiffness in N/m and a lag in seconds.

use super::config::Scale;

/// One fitted parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// As the config names it: a first-class input, a dotted key, `key[i]` or a list whole.
    pub name: String,
    pub lo: f64,
    pub hi: f64,
    pub scale: Scale,
    /// The base config's value (1 for a factor on a list).
    pub base_value: f64,
    /// The model config key it changes (the list, for an element or a factor).
    pub key: String,
    /// A scale factor on every element of a list.
    pub factor: bool,
}

impl Parameter {
    /// The value at unit coordinate u (clamped into [0, 1]).
    pub fn value(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        // The ends exactly (exp(ln lo) need not be lo): a bound is a value the user wrote.
        if u == 0.0 {
            return self.lo;
        }
        if u == 1.0 {
            return self.hi;
        }
        let v = match self.scale {
            Scale::Linear => self.lo + u * (self.hi - self.lo),
            Scale::Log => (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp(),
        };
        // Rounding must not step outside the key's range.
        v.clamp(self.lo, self.hi)
    }

    /// The unit coordinate of a value (outside [0, 1] for a value outside the box).
    pub fn unit(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => (v - self.lo) / (self.hi - self.lo),
            Scale::Log => (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln()),
        }
    }
}

/// Every fitted parameter, in the config's (name) order.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    pub parameters: Vec<Parameter>,
}

impl Space {
    pub fn dim(&self) -> usize {
        self.parameters.len()
    }

    /// The values at unit coordinates `u`.
    pub fn values(&self, u: &[f64]) -> Vec<f64> {
        self.parameters
            .iter()
            .zip(u)
            .map(|(p, u)| p.value(*u))
            .collect()
    }

    /// The base config's values.
    pub fn base_values(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.base_value).collect()
    }

    /// The base's unit coordinates, when the base lies inside every box.
    pub fn base_unit(&self) -> Option<Vec<f64>> {
        let u: Vec<f64> = self
            .parameters
            .iter()
            .map(|p| p.unit(p.base_value))
            .collect();
        u.iter().all(|u| (0.0..=1.0).contains(u)).then_some(u)
    }

    pub fn names(&self) -> Vec<&str> {
        self.parameters.iter().map(|p| p.name.as_str()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_coordinates_map_both_scales_and_keep_the_ends() {
        let p = Parameter {
            name: "k".into(),
            lo: 10.0,
            hi: 1000.0,
            scale: Scale::Log,
            base_value: 100.0,
            key: "k".into(),
            factor: false,
        };
        assert!((p.value(0.5) - 100.0).abs() < 1e-9);
        assert_eq!(p.value(0.0), 10.0);
        assert_eq!(p.value(1.0), 1000.0);
        assert_eq!(p.value(7.0), 1000.0);
        assert!((p.unit(100.0) - 0.5).abs() < 1e-12);
        let q = Parameter {
            scale: Scale::Linear,
            ..p
        };
        assert!((q.value(0.25) - 257.5).abs() < 1e-12);
        assert!((q.unit(q.value(0.3)) - 0.3).abs() < 1e-12);
    }
}
