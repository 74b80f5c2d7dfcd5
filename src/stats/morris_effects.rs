//! Morris elementary effects, as SALib 1.x computes them (`SALib.analyze.morris`): per factor,
//! mu (the mean effect), mu* (the mean absolute effect), sigma (their standard deviation,
//! ddof 1), and a bootstrap interval on mu* (z times the standard deviation of mu* over
//! resampled trajectories). Effects are kept per trajectory, keyed by its index, so shards
//! merge to the same set and the statistics are computed in trajectory order whatever the
//! split: memory is trajectories × factors × outputs, which Morris keeps small by design.

use super::bootstrap::{sample_sd, z_for};
use super::design_failures::{DesignFailures, RunValues};
use super::index_flags::Spread;
use crate::sweep::rng::uniform01;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Stream of the trajectory resampling's uniforms.
const RESAMPLE_STREAM: u64 = 0x3077_1500;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MorrisGroup {
    pub name: String,
    pub d: usize,
    pub outputs: usize,
    /// Trajectories seen, kept or not.
    pub trajectories: u64,
    pub dropped: DesignFailures,
    /// Per kept trajectory: the effect of factor j on output o at `[o * d + j]` (None where
    /// the output had no finite value).
    effects: BTreeMap<u64, Vec<Option<f64>>>,
    /// Per output, how many of the kept trajectories' runs it varies in (the `rare_output`
    /// flag). A shard written before there was one reads as empty, which `check` refuses.
    #[serde(default)]
    spread: Vec<Spread>,
}

/// One output's statistics for one factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MorrisStat {
    pub n_effective: u64,
    /// How many of the kept trajectories' runs the output varies in.
    pub spread: Spread,
    pub mu: f64,
    pub mu_star: f64,
    pub sigma: f64,
    pub mu_star_conf: f64,
}

impl MorrisGroup {
    pub fn new(name: &str, d: usize, outputs: usize) -> Self {
        Self {
            name: name.into(),
            d,
            outputs,
            trajectories: 0,
            dropped: DesignFailures::default(),
            effects: BTreeMap::new(),
            spread: vec![Spread::default(); outputs],
        }
    }

    /// Trajectory `t`'s D + 1 runs; `steps[s]` = (factor moved, its signed step in the unit
    /// cube) between runs s and s + 1.
    pub fn add_trajectory(&mut self, t: u64, runs: &[RunValues], steps: &[(usize, f64)]) {
        assert_eq!((runs.len(), steps.len()), (self.d + 1, self.d));
        self.trajectories += 1;
        if self.dropped.check(runs) {
            return;
        }
        for r in runs {
            for (s, &v) in self.spread.iter_mut().zip(r.values) {
                s.add(v);
            }
        }
        let mut ee = vec![None; self.outputs * self.d];
        for (s, &(j, delta)) in steps.iter().enumerate() {
            for o in 0..self.outputs {
                let (y0, y1) = (runs[s].values[o], runs[s + 1].values[o]);
                if y0.is_finite() && y1.is_finite() {
                    ee[o * self.d + j] = Some((y1 - y0) / delta);
                }
            }
        }
        self.effects.insert(t, ee);
    }

    /// The first broken invariant of a group read from a shard file holding trajectories
    /// `units`, in words.
    pub fn check(
        &self,
        name: &str,
        d: usize,
        outputs: usize,
        units: std::ops::Range<u64>,
    ) -> Result<(), String> {
        if self.name != name || self.d != d || self.outputs != outputs {
            return Err(format!(
                "group `{}` with {} factors and {} outputs, expected `{name}` with {d} and {outputs}",
                self.name, self.d, self.outputs
            ));
        }
        let n = units.end - units.start;
        if self.trajectories != n || self.dropped.units + self.effects.len() as u64 != n {
            return Err(format!(
                "group `{name}` counts {} trajectories ({} kept, {} dropped), the shard holds {n}",
                self.trajectories,
                self.effects.len(),
                self.dropped.units
            ));
        }
        if self.spread.len() != outputs {
            return Err(format!(
                "group `{name}` has no tally of how many runs each output varies in (a shard \
                 written by a crashsweep before the flag column: rerun it)"
            ));
        }
        if let Some((t, _)) = self
            .effects
            .iter()
            .find(|(t, e)| !units.contains(t) || e.len() != outputs * d)
        {
            return Err(format!(
                "group `{name}`: trajectory {t} is not one of the shard's {}..{} or has the wrong \
                 number of effects",
                units.start, units.end
            ));
        }
        Ok(())
    }

    pub fn merge(&mut self, o: &MorrisGroup) {
        assert_eq!(
            (&self.name, self.d, self.outputs),
            (&o.name, o.d, o.outputs)
        );
        self.trajectories += o.trajectories;
        self.dropped.merge(&o.dropped);
        for (a, b) in self.spread.iter_mut().zip(&o.spread) {
            a.merge(b);
        }
        for (t, e) in &o.effects {
            assert!(
                self.effects.insert(*t, e.clone()).is_none(),
                "trajectory {t} in two shards"
            );
        }
    }

    /// How many of the kept trajectories' runs output `o` varies in.
    pub fn spread(&self, o: usize) -> Spread {
        self.spread[o]
    }

    /// `[output][factor]` statistics; the interval from `resamples` resamples at `level`.
    pub fn results(&self, resamples: usize, level: f64, seed: u64) -> Vec<Vec<MorrisStat>> {
        let z = z_for(level);
        (0..self.outputs)
            .map(|o| {
                (0..self.d)
                    .map(|j| {
                        let ee: Vec<f64> = self
                            .effects
                            .values()
                            .filter_map(|e| e[o * self.d + j])
                            .collect();
                        MorrisStat {
                            spread: self.spread[o],
                            ..stat(&ee, resamples, z, seed)
                        }
                    })
                    .collect()
            })
            .collect()
    }
}

fn stat(ee: &[f64], resamples: usize, z: f64, seed: u64) -> MorrisStat {
    let n = ee.len();
    if n == 0 {
        return MorrisStat {
            n_effective: 0,
            spread: Spread::default(),
            mu: f64::NAN,
            mu_star: f64::NAN,
            sigma: f64::NAN,
            mu_star_conf: f64::NAN,
        };
    }
    let mean = |xs: &mut dyn Iterator<Item = f64>| xs.sum::<f64>() / n as f64;
    let boot = (0..resamples as u64).map(|r| {
        mean(&mut (0..n as u64).map(|k| {
            let i = (uniform01(seed ^ RESAMPLE_STREAM, r, k) * n as f64) as usize;
            ee[i.min(n - 1)].abs()
        }))
    });
    MorrisStat {
        n_effective: n as u64,
        spread: Spread::default(),
        mu: mean(&mut ee.iter().copied()),
        mu_star: mean(&mut ee.iter().map(|x| x.abs())),
        sigma: sample_sd(ee.iter().copied()),
        mu_star_conf: z * sample_sd(boot),
    }
}
