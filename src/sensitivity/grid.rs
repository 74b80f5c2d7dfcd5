//! Full-factorial grids over one or two inputs: point p of the grid is the p-th combination of
//! the axes' values, the first axis varying slowest; each point runs once per listed case. An
//! axis's values are checked here too (`axis_values`).

use super::config::{GridAxis, MAX_GRID_POINTS};
use crate::error::InputError;

/// The values of grid point `p` (one per axis, in axis order).
pub fn point(axes: &[(String, Vec<f64>)], mut p: u64) -> Vec<f64> {
    let mut out = vec![0.0; axes.len()];
    for (k, (_, values)) in axes.iter().enumerate().rev() {
        let n = values.len() as u64;
        out[k] = values[(p % n) as usize];
        p /= n;
    }
    out
}

/// Points of the grid.
pub fn points(axes: &[(String, Vec<f64>)]) -> u64 {
    axes.iter().map(|(_, v)| v.len() as u64).product()
}

/// A grid axis's values, checked.
pub fn axis_values(source: &str, name: &str, a: &GridAxis) -> Result<Vec<f64>, InputError> {
    let key = format!("grid.{name}");
    let err = |k: &str, m: &str| InputError::new(source, format!("{key}{k}"), m.to_string());
    match (&a.values, a.lo, a.hi, a.points) {
        (Some(v), None, None, None) => {
            if v.is_empty() {
                return Err(err(
                    ".values",
                    "is empty: a grid axis needs at least one point",
                ));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(err(".values", "must be finite numbers"));
            }
            if v.len() as u64 > MAX_GRID_POINTS {
                return Err(err(".values", "too many points"));
            }
            // A repeated point would run twice under two indices; an unsorted axis draws
            // its curves out of order. (Sorted, not compared pairwise: 10^5 values took 1.1 s.)
            let mut sorted = v.clone();
            sorted.sort_by(f64::total_cmp);
            let mut twice: Vec<f64> = sorted
                .windows(2)
                .filter(|w| w[0] == w[1])
                .map(|w| w[0])
                .collect();
            twice.dedup();
            if let Some(x) = v[1..]
                .iter()
                .copied()
                .find(|x| twice.binary_search_by(|y| y.total_cmp(x)).is_ok())
            {
                return Err(err(
                    ".values",
                    &format!("{x} appears twice: each grid point once"),
                ));
            }
            for w in v.windows(2) {
                if w[1] < w[0] {
                    return Err(err(
                        ".values",
                        &format!(
                            "must be increasing ({} after {}): list the points in order",
                            w[1], w[0]
                        ),
                    ));
                }
            }
            Ok(v.clone())
        }
        (None, Some(lo), Some(hi), Some(points)) => {
            if points == 0 {
                return Err(err(".points", "is 0: a grid axis needs at least one point"));
            }
            if points > MAX_GRID_POINTS {
                return Err(err(".points", "too many points"));
            }
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(err("", "needs finite lo <= hi"));
            }
            if points == 1 && lo != hi {
                return Err(err(
                    ".points",
                    "is 1 but lo != hi: give values = [x] for one point",
                ));
            }
            Ok((0..points)
                .map(|k| {
                    if points == 1 {
                        lo
                    } else {
                        lo + (hi - lo) * k as f64 / (points - 1) as f64
                    }
                })
                .collect())
        }
        _ => Err(err(
            "",
            "give either values = [...] or lo, hi and points (evenly spaced, ends included)",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_axis_slowest() {
        let axes = vec![
            ("a".to_string(), vec![1.0, 2.0]),
            ("b".into(), vec![10.0, 20.0, 30.0]),
        ];
        assert_eq!(points(&axes), 6);
        let all: Vec<Vec<f64>> = (0..6).map(|p| point(&axes, p)).collect();
        assert_eq!(all[0], vec![1.0, 10.0]);
        assert_eq!(all[2], vec![1.0, 30.0]);
        assert_eq!(all[3], vec![2.0, 10.0]);
    }
}
