//! Streaming, mergeable aggregates of a sweep: per group (each VDCS case, and all scenarios) and
//! per metric: count, exact sums (mean, sd), min, max, a quantile sketch; per flag: the count.
//! Memory is bounded by groups × metrics × sketch buckets, whatever N is.

use super::exact_sum::ExactSum;
use super::sketch::{Sketch, SketchKey};
use crate::catalogue::{Column, Kind};
use crate::model::outputs::*;
use crate::model::Outputs;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Name of the group holding every scenario.
pub const ALL: &str = crate::sweep::ALL_GROUP;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetricAgg {
    pub n: u64,
    pub sum: ExactSum,
    pub sum_sq: ExactSum,
    /// ±∞ while empty, written as null in JSON (which has no infinities).
    #[serde(
        serialize_with = "finite_or_null",
        deserialize_with = "null_as_pos_inf"
    )]
    pub min: f64,
    #[serde(
        serialize_with = "finite_or_null",
        deserialize_with = "null_as_neg_inf"
    )]
    pub max: f64,
    pub sketch: Sketch,
}

fn finite_or_null<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_some(v)
    } else {
        s.serialize_none()
    }
}

fn null_as_pos_inf<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

fn null_as_neg_inf<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NEG_INFINITY))
}

impl Default for MetricAgg {
    fn default() -> Self {
        Self {
            n: 0,
            sum: ExactSum::default(),
            sum_sq: ExactSum::default(),
            min: f64::INFINITY,
            max: f64::NEG_INFINITY,
            sketch: Sketch::default(),
        }
    }
}

/// min and max in IEEE's total order (−0 < +0), so that which zero a merge keeps does not
/// depend on the order pieces merge in (`f64::min` may return either).
fn total_min(a: f64, b: f64) -> f64 {
    if b.total_cmp(&a).is_lt() {
        b
    } else {
        a
    }
}

fn total_max(a: f64, b: f64) -> f64 {
    if b.total_cmp(&a).is_gt() {
        b
    } else {
        a
    }
}

impl MetricAgg {
    pub fn add(&mut self, x: f64) {
        self.add_keyed(x, Sketch::key(x));
    }

    /// `add` with the value's sketch bucket already found.
    fn add_keyed(&mut self, x: f64, key: SketchKey) {
        self.n += 1;
        self.sum.add(x);
        self.sum_sq.add(x * x);
        self.min = total_min(self.min, x);
        self.max = total_max(self.max, x);
        self.sketch.add_key(key);
    }

    pub fn merge(&mut self, o: &MetricAgg) {
        self.n += o.n;
        self.sum.merge(&o.sum);
        self.sum_sq.merge(&o.sum_sq);
        self.min = total_min(self.min, o.min);
        self.max = total_max(self.max, o.max);
        self.sketch.merge(&o.sketch);
    }

    pub fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum.value() / self.n as f64)
    }

    /// Sample standard deviation (n − 1).
    pub fn sd(&self) -> Option<f64> {
        (self.n > 1).then(|| {
            let (s, s2, n) = (self.sum.value(), self.sum_sq.value(), self.n as f64);
            ((s2 - s * s / n) / (n - 1.0)).max(0.0).sqrt()
        })
    }

    /// Standard error of the mean.
    pub fn se(&self) -> Option<f64> {
        self.sd().map(|sd| sd / (self.n as f64).sqrt())
    }
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FlagAgg {
    pub n: u64,
    pub k: u64,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct GroupAgg {
    pub scenarios: u64,
    pub failed: u64,
    pub failed_nan: u64,
    pub failed_v0: u64,
    pub failed_energy: u64,
    /// Inputs refused (never integrated).
    #[serde(default)]
    pub failed_input: u64,
    /// Cut short at the adaptive solver's step cap.
    #[serde(default)]
    pub failed_step_cap: u64,
    /// One per continuous column, in column order.
    pub metrics: Vec<MetricAgg>,
    /// One per flag column, in column order.
    pub flags: Vec<FlagAgg>,
}

/// One scenario's column values, read once for every group that takes the scenario.
enum Entry {
    /// A continuous value (finite) with its sketch bucket, or none.
    Metric(Option<(f64, SketchKey)>),
    Flag(bool),
}

fn entries(columns: &[Column], o: &Outputs) -> Vec<Entry> {
    columns
        .iter()
        .map(|c| {
            let v = c.get(o);
            match c.kind {
                Kind::Continuous => Entry::Metric(
                    v.num()
                        .filter(|x| x.is_finite())
                        .map(|x| (x, Sketch::key(x))),
                ),
                Kind::Flag => Entry::Flag(v.num().map(|x| x != 0.0).unwrap_or(false)),
            }
        })
        .collect()
}

impl GroupAgg {
    fn add(&mut self, o: &Outputs, entries: &[Entry]) {
        self.scenarios += 1;
        if o.failed() {
            // Counted and reported, never aggregated.
            self.failed += 1;
            self.failed_nan += (o.status & STATUS_NAN != 0) as u64;
            self.failed_v0 += (o.status & STATUS_V0_NOT_CONVERGED != 0) as u64;
            self.failed_energy += (o.status & STATUS_ENERGY_RESIDUAL != 0) as u64;
            self.failed_input += (o.status & STATUS_INPUT_REJECTED != 0) as u64;
            self.failed_step_cap += (o.status & STATUS_STEP_CAP != 0) as u64;
            return;
        }
        let (mut m, mut f) = (0, 0);
        for e in entries {
            match *e {
                Entry::Metric(v) => {
                    if let Some((x, key)) = v {
                        self.metrics[m].add_keyed(x, key);
                    }
                    m += 1;
                }
                Entry::Flag(set) => {
                    self.flags[f].n += 1;
                    self.flags[f].k += set as u64;
                    f += 1;
                }
            }
        }
    }

    fn merge(&mut self, o: &GroupAgg) {
        self.scenarios += o.scenarios;
        self.failed += o.failed;
        self.failed_nan += o.failed_nan;
        self.failed_v0 += o.failed_v0;
        self.failed_energy += o.failed_energy;
        self.failed_input += o.failed_input;
        self.failed_step_cap += o.failed_step_cap;
        for (a, b) in self.metrics.iter_mut().zip(&o.metrics) {
            a.merge(b);
        }
        for (a, b) in self.flags.iter_mut().zip(&o.flags) {
            a.n += b.n;
            a.k += b.k;
        }
    }
}

/// The whole sweep's aggregate: what a shard writes and `merge` combines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepAgg {
    pub continuous: Vec<String>,
    pub flags: Vec<String>,
    pub groups: BTreeMap<String, GroupAgg>,
}

pub fn group_name(case: u32) -> String {
    format!("case{case}")
}

impl SweepAgg {
    pub fn new(columns: &[Column]) -> Self {
        let pick = |k: Kind| {
            columns
                .iter()
                .filter(|c| c.kind == k)
                .map(|c| c.name.clone())
                .collect::<Vec<_>>()
        };
        Self {
            continuous: pick(Kind::Continuous),
            flags: pick(Kind::Flag),
            groups: BTreeMap::new(),
        }
    }

    fn group(&mut self, name: &str) -> &mut GroupAgg {
        if !self.groups.contains_key(name) {
            let (m, f) = (self.continuous.len(), self.flags.len());
            self.groups.insert(
                name.to_string(),
                GroupAgg {
                    metrics: vec![MetricAgg::default(); m],
                    flags: vec![FlagAgg::default(); f],
                    ..Default::default()
                },
            );
        }
        self.groups.get_mut(name).expect("inserted")
    }

    /// Add one scenario of VDCS case `case`.
    pub fn add(&mut self, columns: &[Column], o: &Outputs, case: u32) {
        // A failed scenario is only counted: its values are not read.
        let e = if o.failed() {
            Vec::new()
        } else {
            entries(columns, o)
        };
        self.group(&group_name(case)).add(o, &e);
        self.group(ALL).add(o, &e);
    }

    /// Fold in another aggregate of the same columns (checked by the caller).
    pub fn merge(&mut self, other: &SweepAgg) {
        for (name, g) in &other.groups {
            self.group(name).merge(g);
        }
    }

    /// The aggregate of a chunk of scenarios (case, outputs), built in parallel: pieces
    /// aggregated on their own and merged. Every part of an aggregate merges exactly (exact
    /// sums, counts, min, max, sketch bucket counts), so this equals adding them one by one.
    pub fn of_chunk(columns: &[Column], items: &[(u32, &Outputs)]) -> SweepAgg {
        use rayon::prelude::*;
        /// Scenarios per piece: enough to amortise a piece's groups, small enough to share out.
        const PIECE: usize = 1024;
        items
            .par_chunks(PIECE)
            .map(|piece| {
                let mut a = SweepAgg::new(columns);
                for (case, o) in piece {
                    a.add(columns, o, *case);
                }
                a
            })
            .reduce_with(|mut a, b| {
                a.merge(&b);
                a
            })
            .unwrap_or_else(|| SweepAgg::new(columns))
    }
}

impl SweepAgg {
    /// The invariants every aggregate of `scenarios` scenarios of these columns and cases holds;
    /// the first broken one, in words. `merge` refuses a shard that breaks one (a group deleted,
    /// a count edited), which a well-formed file alone does not prove.
    pub fn check(&self, columns: &[Column], cases: &[u32], scenarios: u64) -> Result<(), String> {
        let fresh = SweepAgg::new(columns);
        if self.continuous != fresh.continuous || self.flags != fresh.flags {
            return Err("its metric columns are not those of its base config".into());
        }
        let allowed: Vec<String> = cases.iter().map(|c| group_name(*c)).collect();
        if let Some(g) = self
            .groups
            .keys()
            .find(|g| g.as_str() != ALL && !allowed.contains(g))
        {
            return Err(format!("group `{g}` is not a case of its base config"));
        }
        let empty = GroupAgg::default();
        let all = self.groups.get(ALL).unwrap_or(&empty);
        if all.scenarios != scenarios {
            return Err(format!(
                "group `all` counts {} scenarios, the shard's range holds {scenarios}",
                all.scenarios
            ));
        }
        let mut sum = GroupAgg {
            metrics: vec![MetricAgg::default(); self.continuous.len()],
            flags: vec![FlagAgg::default(); self.flags.len()],
            ..Default::default()
        };
        for (name, g) in &self.groups {
            if g.metrics.len() != self.continuous.len() || g.flags.len() != self.flags.len() {
                return Err(format!("group `{name}` has the wrong number of metrics"));
            }
            let failed_parts =
                g.failed_nan + g.failed_v0 + g.failed_energy + g.failed_input + g.failed_step_cap;
            if g.failed > g.scenarios || failed_parts < g.failed || failed_parts > 5 * g.failed {
                return Err(format!(
                    "group `{name}`: {} failed of {} scenarios, reasons counted {failed_parts}",
                    g.failed, g.scenarios
                ));
            }
            let ok = g.scenarios - g.failed;
            for (m, metric) in g.metrics.iter().zip(&self.continuous) {
                if m.n > ok {
                    return Err(format!(
                        "group `{name}`: metric `{metric}` counts {} values of {ok} scenarios",
                        m.n
                    ));
                }
            }
            for (f, flag) in g.flags.iter().zip(&self.flags) {
                if f.n != ok || f.k > f.n {
                    return Err(format!(
                        "group `{name}`: flag `{flag}` counts {} of {} (expected n = {ok})",
                        f.k, f.n
                    ));
                }
            }
            if name != ALL {
                sum.merge(g);
            }
        }
        let counts = |g: &GroupAgg| {
            [
                g.scenarios,
                g.failed,
                g.failed_nan,
                g.failed_v0,
                g.failed_energy,
                g.failed_input,
                g.failed_step_cap,
            ]
        };
        if counts(&sum) != counts(all) {
            return Err(format!(
                "the case groups' counts (scenarios, failed by reason) {:?} do not add up to \
                 group `all`'s {:?}",
                counts(&sum),
                counts(all)
            ));
        }
        for (i, metric) in self.continuous.iter().enumerate() {
            if sum.metrics[i].n != all.metrics[i].n {
                return Err(format!(
                    "metric `{metric}`: the case groups count {} values, group `all` {}",
                    sum.metrics[i].n, all.metrics[i].n
                ));
            }
        }
        for (i, flag) in self.flags.iter().enumerate() {
            if sum.flags[i] != all.flags[i] {
                return Err(format!(
                    "flag `{flag}`: the case groups count {:?}, group `all` {:?}",
                    sum.flags[i], all.flags[i]
                ));
            }
        }
        Ok(())
    }
}

/// Run a sweep (or a shard of it) into its aggregate alone: what benchmarks and tests need
/// (the sweep job also streams scenarios.csv, so it folds the outputs itself).
pub fn aggregate_sweep(
    sweep: &crate::sweep::config::LoadedSweep,
    runner: &mut crate::backend::Runner,
    shard: crate::sweep::run::Shard,
) -> Result<SweepAgg, crate::sweep::run::SweepError> {
    let cols = sweep.base.columns();
    let mut agg = SweepAgg::new(&cols);
    crate::sweep::run::run_sweep(
        sweep,
        runner,
        shard.range(sweep.file.sweep.n),
        crate::sweep::run::CHUNK,
        &mut |draws, outputs, _| {
            agg.merge(&chunk_aggregate(&cols, draws, outputs));
            Ok(())
        },
        &mut |_| {},
    )?;
    Ok(agg)
}

/// A sweep chunk's aggregate (`SweepAgg::of_chunk` of its draws' cases and outputs).
pub fn chunk_aggregate(
    columns: &[Column],
    draws: &[crate::sweep::run::Draw],
    outputs: &[Outputs],
) -> SweepAgg {
    let items: Vec<(u32, &Outputs)> = draws.iter().map(|d| d.case).zip(outputs).collect();
    SweepAgg::of_chunk(columns, &items)
}
