//! One group's Sobol analysis of every output at once: the point estimate's exact sums kept
//! per dyadic band of base rows (so the indices at N = 2^k come out too, for convergence), and
//! the Poisson bootstrap's weighted sums for the intervals. Rows with a failed run are dropped
//! whole; an output without a finite value in one of a row's runs (a time that never came)
//! leaves that row out of that output only, so each output has its own N_effective.
//!
//! The sums are of the outputs less a shift per output (`shift_of`: a value of the design's
//! first base row), the same in every shard, so that an output whose mean is far larger than
//! its spread keeps its digits: the variance E[x²] − E[x]² of raw outputs with mean 10⁴ times
//! the spread loses 8 of them to cancellation, of shifted ones none. The indices do not depend
//! on the shift; only the rounding does.

use super::bootstrap::{sample_sd, z_for, BootstrapSums};
use super::design_failures::{DesignFailures, RunValues};
use super::index_flags::Spread;
use super::sobol_indices::{SaltelliSums, SobolIndices, TermLayout};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;

/// Band of base row `row`: 0 for row 0, k for rows [2^(k−1), 2^k).
fn band(row: u64) -> usize {
    (64 - row.leading_zeros()) as usize
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SobolGroup {
    pub name: String,
    pub layout: TermLayout,
    pub outputs: usize,
    /// Base rows seen, kept or not.
    pub rows: u64,
    pub dropped: DesignFailures,
    /// Per output, what its sums are of the output less (`shift_of`). A shard written before
    /// the shift reads as empty, which `check` refuses.
    #[serde(default)]
    shift: Vec<f64>,
    /// `bands[output][k]`.
    bands: Vec<Vec<SaltelliSums>>,
    boot: BootstrapSums,
    /// Per output, how many of the kept rows' runs it varies in (the `rare_output` flag). A
    /// shard written before there was one reads as empty, which `check` refuses.
    #[serde(default)]
    spread: Vec<Spread>,
}

/// One output's indices with their intervals (half-widths, as SALib's `_conf`).
#[derive(Debug, Clone, PartialEq)]
pub struct SobolResult {
    pub n_effective: u64,
    /// How many of the kept rows' runs the output varies in.
    pub spread: Spread,
    pub indices: SobolIndices,
    pub s1_conf: Vec<f64>,
    pub st_conf: Vec<f64>,
    pub s2_conf: Option<Vec<Vec<f64>>>,
}

/// The shift of each of `outputs` outputs: its first finite value among the runs of the
/// design's first base row that did not fail (0 where there is none). Every shard evaluates
/// that row, so every shard shifts by the same values and merges bit for bit; the value is
/// within the output's range, which is all the conditioning needs.
pub fn shift_of(first_row: &[RunValues], outputs: usize) -> Vec<f64> {
    (0..outputs)
        .map(|o| {
            first_row
                .iter()
                .filter(|r| !r.failed())
                .map(|r| r.values[o])
                .find(|v| v.is_finite())
                .unwrap_or(0.0)
        })
        .collect()
}

impl SobolGroup {
    /// A group with no row yet, whose sums are of the outputs less `shift` (`shift_of`).
    pub fn new(
        name: &str,
        layout: TermLayout,
        seed: u64,
        resamples: usize,
        shift: Vec<f64>,
    ) -> Self {
        let outputs = shift.len();
        Self {
            name: name.into(),
            layout,
            outputs,
            shift,
            rows: 0,
            dropped: DesignFailures::default(),
            bands: vec![Vec::new(); outputs],
            boot: BootstrapSums::new(seed, resamples, outputs * layout.len()),
            spread: vec![Spread::default(); outputs],
        }
    }

    /// Runs per base row: A, AB_1..AB_D, (BA_1..BA_D,) B: SALib's order.
    pub fn runs_per_row(&self) -> usize {
        self.layout.runs()
    }

    /// Base row `row`'s runs in SALib's order. Rows must come in increasing order.
    pub fn add_row(&mut self, row: u64, runs: &[RunValues]) {
        assert_eq!(runs.len(), self.runs_per_row());
        self.rows += 1;
        if self.dropped.check(runs) {
            return;
        }
        let (d, t) = (self.layout.d, self.layout.len());
        let mut terms = vec![0.0; self.outputs * t];
        let k = band(row);
        for o in 0..self.outputs {
            let raw = |r: usize| runs[r].values[o];
            (0..runs.len()).for_each(|r| self.spread[o].add(raw(r)));
            if !(0..runs.len()).all(|r| raw(r).is_finite()) {
                continue;
            }
            let shift = self.shift[o];
            let f = |r: usize| raw(r) - shift;
            let fab: Vec<f64> = (0..d).map(|j| f(1 + j)).collect();
            let fba: Option<Vec<f64>> = self
                .layout
                .second_order
                .then(|| (0..d).map(|j| f(1 + d + j)).collect());
            let out = &mut terms[o * t..(o + 1) * t];
            self.layout
                .row_terms(f(0), f(runs.len() - 1), &fab, fba.as_deref(), out);
            if !out.iter().all(|x| x.is_finite()) {
                // A product overflowed (outputs near 1e154): the row cannot count for this
                // output, and an exact sum would skip the term while counting the row.
                out.iter_mut().for_each(|x| *x = 0.0);
                continue;
            }
            let bands = &mut self.bands[o];
            while bands.len() <= k {
                bands.push(SaltelliSums::new(d, self.layout.second_order));
            }
            bands[k].add_terms(out);
        }
        self.boot.add_row(row, &terms);
    }

    /// The first broken invariant of a group read from a shard file, in words: its name,
    /// inputs, outputs, rows, bands and bootstrap must be those of the design.
    pub fn check(
        &self,
        name: &str,
        d: usize,
        outputs: usize,
        rows: u64,
        seed: u64,
        resamples: usize,
    ) -> Result<(), String> {
        if self.name != name || self.layout.d != d || self.outputs != outputs {
            return Err(format!(
                "group `{}` with {} inputs and {} outputs, expected `{name}` with {d} and {outputs}",
                self.name, self.layout.d, self.outputs
            ));
        }
        if self.rows != rows || self.dropped.units > rows {
            return Err(format!(
                "group `{name}` counts {} base rows ({} dropped), the shard holds {rows}",
                self.rows, self.dropped.units
            ));
        }
        let kept = rows - self.dropped.units;
        let bands_ok = self.bands.len() == outputs
            && self.bands.iter().all(|b| {
                b.iter().all(|s| s.layout == self.layout)
                    && b.iter().map(|s| s.rows).sum::<u64>() <= kept
            });
        if self.shift.len() != outputs || !self.shift.iter().all(|k| k.is_finite()) {
            return Err(format!(
                "group `{name}` has no finite shift per output (a shard written by a \
                 crashsweep before the sums were shifted: rerun it)"
            ));
        }
        if self.spread.len() != outputs {
            return Err(format!(
                "group `{name}` has no tally of how many runs each output varies in (a shard \
                 written by a crashsweep before the flag column: rerun it)"
            ));
        }
        if !bands_ok {
            return Err(format!(
                "group `{name}`: its sums do not fit its rows and outputs"
            ));
        }
        if !self
            .boot
            .is_shaped(seed, resamples, outputs * self.layout.len())
        {
            return Err(format!("group `{name}`: its bootstrap is not the design's"));
        }
        if !self.boot.is_flushed() {
            return Err(format!(
                "group `{name}`: its bootstrap has an open block (a checkpoint's state, not a \
                 finished shard's)"
            ));
        }
        Ok(())
    }

    /// End of the shard's rows.
    pub fn finish(&mut self) {
        self.boot.flush();
    }

    pub fn merge(&mut self, o: &SobolGroup) {
        assert_eq!(
            (&self.name, self.layout, self.outputs),
            (&o.name, o.layout, o.outputs)
        );
        let o = &self.shifted_like(o);
        self.rows += o.rows;
        self.dropped.merge(&o.dropped);
        for (mine, theirs) in self.bands.iter_mut().zip(&o.bands) {
            for (k, b) in theirs.iter().enumerate() {
                if mine.len() <= k {
                    mine.push(SaltelliSums::new(self.layout.d, self.layout.second_order));
                }
                mine[k].merge(b);
            }
        }
        self.boot.merge(&o.boot);
        for (a, b) in self.spread.iter_mut().zip(&o.spread) {
            a.merge(b);
        }
    }

    /// `o` with its sums of this group's shifts. Shards of one backend and build evaluate
    /// the first row alike and share the shifts (`o` comes back as it is, and the merge is
    /// exact); shards of a mix of backends (`--allow-mixed`) do not, and their sums are
    /// moved onto this group's shifts, rounding once per sum (such a merge was never exact:
    /// their runs differ in the last bits anyway).
    fn shifted_like<'a>(&self, o: &'a SobolGroup) -> Cow<'a, SobolGroup> {
        // (shifts are never NaN: `check` and `shift_of` see to it)
        if o.shift == self.shift {
            return Cow::Borrowed(o);
        }
        let mut o = o.clone();
        let t = self.layout.len();
        let theirs_all = std::mem::replace(&mut o.shift, self.shift.clone());
        for (out, (&mine, &theirs)) in self.shift.iter().zip(&theirs_all).enumerate() {
            // theirs: f − K_o; ours: f − K_s = (f − K_o) + (K_o − K_s).
            let delta = theirs - mine;
            if delta == 0.0 {
                continue;
            }
            for b in &mut o.bands[out] {
                b.shift_by(delta);
            }
            o.boot.add_per_resample(out * t..(out + 1) * t, |sums| {
                self.layout.shift_increments(sums, delta)
            });
        }
        Cow::Owned(o)
    }

    /// Output `o`'s sums over the base rows below 2^k (all rows for `None`).
    fn prefix(&self, o: usize, k: Option<usize>) -> SaltelliSums {
        let mut s = SaltelliSums::new(self.layout.d, self.layout.second_order);
        for b in self.bands[o].iter().take(k.map_or(usize::MAX, |k| k + 1)) {
            s.merge(b);
        }
        s
    }

    /// Every output's indices and intervals at `level`.
    pub fn results(&self, level: f64) -> Vec<SobolResult> {
        let z = z_for(level);
        let t = self.layout.len();
        (0..self.outputs)
            .into_par_iter()
            .map(|o| {
                let point = self.prefix(o, None);
                let c = self.layout.centre(&point.sums());
                let boots: Vec<SobolIndices> = (0..self.boot.resamples)
                    .map(|r| {
                        self.layout
                            .estimate(&self.boot.resample(r, o * t..(o + 1) * t), c)
                    })
                    .collect();
                let conf = |f: &dyn Fn(&SobolIndices) -> f64| z * sample_sd(boots.iter().map(f));
                let d = self.layout.d;
                SobolResult {
                    n_effective: point.rows,
                    spread: self.spread[o],
                    indices: point.indices(),
                    s1_conf: (0..d).map(|j| conf(&|s| s.s1[j])).collect(),
                    st_conf: (0..d).map(|j| conf(&|s| s.st[j])).collect(),
                    s2_conf: self.layout.second_order.then(|| {
                        (0..d)
                            .map(|j| {
                                (0..d)
                                    .map(|k| {
                                        if k > j {
                                            conf(&|s| s.s2.as_ref().expect("second order")[j][k])
                                        } else {
                                            f64::NAN
                                        }
                                    })
                                    .collect()
                            })
                            .collect()
                    }),
                }
            })
            .collect()
    }

    /// The point estimates over the first 2^k base rows, for every k with 2^k ≤ `n`:
    /// (2^k, per output (N_effective, indices)).
    pub fn convergence(&self, n: u64) -> Vec<(u64, Vec<(u64, SobolIndices)>)> {
        (0..64)
            .map(|k| (k, 1u64 << k))
            .take_while(|(_, rows)| *rows <= n)
            .map(|(k, rows)| {
                let per_output = (0..self.outputs)
                    .map(|o| {
                        let s = self.prefix(o, Some(k));
                        (s.rows, s.indices())
                    })
                    .collect();
                (rows, per_output)
            })
            .collect()
    }
}
