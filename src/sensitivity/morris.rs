//! Morris trajectories (Morris 1991, as SALib's `sample.morris` builds them): on a p-level grid
//! of the unit cube with step Δ = p / (2 (p − 1)), a random base point, then one factor at a
//! time, in random order, up or down by Δ. Trajectory t is a pure function of (seed, t). With
//! optimal selection, r of M candidates are kept, the most spread by Campolongo et al.'s
//! (2007) distance, chosen greedily (as SALib's local optimisation, Ruano et al. 2012).

use crate::sweep::rng::uniform01;

const STREAM: u64 = 0x6d07_7150;

/// One trajectory: D + 1 points, and the (factor, signed step) between consecutive points.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub points: Vec<Vec<f64>>,
    pub steps: Vec<(usize, f64)>,
}

/// Δ = p / (2 (p − 1)).
pub fn delta(levels: u32) -> f64 {
    levels as f64 / (2.0 * (levels as f64 - 1.0))
}

/// Candidate trajectory `t` over `d` factors on `levels` levels.
pub fn trajectory(seed: u64, t: u64, d: usize, levels: u32) -> Trajectory {
    let u = |stream: u64| uniform01(seed ^ STREAM, t, stream);
    let step = delta(levels);
    // Base levels k/(p − 1) with k/(p − 1) + Δ ≤ 1: k = 0..=(p − 2)/2.
    let choices = (levels as u64 - 2) / 2 + 1;
    let mut x: Vec<f64> = (0..d)
        .map(|j| {
            let k = ((u(j as u64) * choices as f64) as u64).min(choices - 1);
            k as f64 / (levels as f64 - 1.0)
        })
        .collect();
    let up: Vec<bool> = (0..d).map(|j| u(10_000 + j as u64) < 0.5).collect();
    for j in 0..d {
        if !up[j] {
            x[j] += step;
        }
    }
    // Fisher–Yates order of the factors.
    let mut order: Vec<usize> = (0..d).collect();
    for i in (1..d).rev() {
        let k = ((u(20_000 + i as u64) * (i + 1) as f64) as usize).min(i);
        order.swap(i, k);
    }
    let mut points = vec![x.clone()];
    let mut steps = Vec::with_capacity(d);
    for &j in &order {
        let s = if up[j] { step } else { -step };
        x[j] += s;
        points.push(x.clone());
        steps.push((j, s));
    }
    Trajectory { points, steps }
}

/// Campolongo's distance: the sum of the Euclidean distances between every point of one and
/// every point of the other.
fn distance(a: &Trajectory, b: &Trajectory) -> f64 {
    a.points
        .iter()
        .flat_map(|p| {
            b.points.iter().map(move |q| {
                p.iter()
                    .zip(q)
                    .map(|(x, y)| (x - y) * (x - y))
                    .sum::<f64>()
                    .sqrt()
            })
        })
        .sum()
}

/// The design's `r` trajectories: the first r candidates, or with `optimal_from = Some(m)` the
/// r of m candidates chosen greedily for spread (the farthest pair, then each time the candidate
/// farthest in total from those chosen; ties to the lower index).
pub fn design(
    seed: u64,
    r: u64,
    d: usize,
    levels: u32,
    optimal_from: Option<u64>,
) -> Vec<Trajectory> {
    let Some(m) = optimal_from else {
        return (0..r).map(|t| trajectory(seed, t, d, levels)).collect();
    };
    let cand: Vec<Trajectory> = (0..m).map(|t| trajectory(seed, t, d, levels)).collect();
    let m = m as usize;
    use rayon::prelude::*;
    let dist: Vec<f64> = (0..m * m)
        .into_par_iter()
        .map(|k| {
            let (i, j) = (k / m, k % m);
            if i < j {
                distance(&cand[i], &cand[j])
            } else {
                0.0
            }
        })
        .collect();
    let dd = |i: usize, j: usize| dist[i.min(j) * m + i.max(j)];
    let mut best = (0, 1, f64::NEG_INFINITY);
    for i in 0..m {
        for j in i + 1..m {
            if dd(i, j) > best.2 {
                best = (i, j, dd(i, j));
            }
        }
    }
    let mut chosen = vec![best.0, best.1];
    let mut total: Vec<f64> = (0..m).map(|k| dd(k, best.0) + dd(k, best.1)).collect();
    while (chosen.len() as u64) < r {
        let next = (0..m)
            .filter(|k| !chosen.contains(k))
            .fold(None, |acc: Option<usize>, k| match acc {
                Some(b) if total[b] >= total[k] => Some(b),
                _ => Some(k),
            })
            .expect("m >= r candidates");
        chosen.push(next);
        for (k, t) in total.iter_mut().enumerate() {
            *t += dd(k, next);
        }
    }
    chosen.into_iter().map(|k| cand[k].clone()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectories_move_one_factor_by_delta_on_the_grid() {
        for levels in [2, 4, 6] {
            let step = delta(levels);
            for t in 0..50 {
                let tr = trajectory(5, t, 6, levels);
                assert_eq!(tr.points.len(), 7);
                let mut moved = [false; 6];
                for (s, &(j, dx)) in tr.steps.iter().enumerate() {
                    assert!(!moved[j], "each factor moves once");
                    moved[j] = true;
                    assert!((dx.abs() - step).abs() < 1e-12);
                    for k in 0..6 {
                        let diff = tr.points[s + 1][k] - tr.points[s][k];
                        assert!(if k == j {
                            (diff - dx).abs() < 1e-12
                        } else {
                            diff == 0.0
                        });
                    }
                }
                for p in &tr.points {
                    for x in p {
                        assert!((-1e-12..=1.0 + 1e-12).contains(x), "{x} off the cube");
                        let level = x * (levels as f64 - 1.0);
                        assert!((level - level.round()).abs() < 1e-9, "{x} off the grid");
                    }
                }
            }
        }
    }

    #[test]
    fn optimal_selection_spreads_more_than_the_first_r() {
        let spread = |ts: &[Trajectory]| {
            let mut s = 0.0;
            for i in 0..ts.len() {
                for j in i + 1..ts.len() {
                    s += distance(&ts[i], &ts[j]);
                }
            }
            s
        };
        let plain = design(3, 10, 4, 4, None);
        let chosen = design(3, 10, 4, 4, Some(100));
        assert_eq!(chosen.len(), 10);
        assert!(spread(&chosen) > spread(&plain));
    }
}
