//! The files of a sweep: summary.csv (long format), exceedance.csv, risk.csv, histograms.csv,
//! scenarios.csv, manifest.json, and a shard's partial.json (the mergeable aggregate).

use super::csv::{fmt_cell, fmt_f32, fmt_f64, CsvDoc};
use crate::catalogue::{Column, Kind, Source};
use crate::config::LoadedConfig;
use crate::error::AppError;
use crate::model::Outputs;
use crate::stats::aggregate::{FlagAgg, GroupAgg, MetricAgg};
use crate::stats::interval::clopper_pearson;
use crate::stats::SweepAgg;
use crate::sweep::run::Draw;
use serde::{Deserialize, Serialize};
use std::io::Write;

pub const QUANTILES: [(&str, f64); 7] = [
    ("p01", 0.01),
    ("p05", 0.05),
    ("p25", 0.25),
    ("p50", 0.50),
    ("p75", 0.75),
    ("p95", 0.95),
    ("p99", 0.99),
];

fn opt(v: Option<f64>) -> String {
    v.map(fmt_f64).unwrap_or_default()
}

/// The columns aggregated as continuous values, in the aggregate's order.
fn continuous(columns: &[Column]) -> Vec<&Column> {
    columns
        .iter()
        .filter(|c| c.kind == Kind::Continuous)
        .collect()
}

pub fn summary_csv(agg: &SweepAgg, columns: &[Column]) -> String {
    let mut header = vec!["group", "metric", "unit", "n", "mean", "sd", "min"];
    header.extend(QUANTILES.iter().map(|q| q.0));
    header.push("max");
    let mut doc = CsvDoc::new(&header);
    let cols = continuous(columns);
    debug_assert_eq!(cols.len(), agg.continuous.len());
    for (group, g) in &agg.groups {
        for (col, m) in cols.iter().zip(&g.metrics) {
            let mut row = vec![
                group.to_string(),
                col.name.to_string(),
                col.unit.to_string(),
                m.n.to_string(),
            ];
            row.push(opt(m.mean()));
            row.push(opt(m.sd()));
            row.push(opt((m.n > 0).then_some(m.min)));
            // Sketch values lie within 0.5 % of a value of the right rank; never outside the range.
            row.extend(
                QUANTILES
                    .iter()
                    .map(|(_, q)| opt(m.sketch.quantile(*q).map(|v| v.clamp(m.min, m.max)))),
            );
            row.push(opt((m.n > 0).then_some(m.max)));
            doc.row(row);
        }
    }
    doc.finish()
}

/// Risk curve `slot`'s aggregate: found by the column's source, never by its name (a name is
/// only a label; a risk named like a metric once made risk.csv report the metric).
fn risk_agg<'a>(columns: &[Column], g: &'a GroupAgg, slot: usize) -> Option<&'a MetricAgg> {
    continuous(columns)
        .iter()
        .position(|c| matches!(c.source, Source::Risk(i) if i == slot))
        .map(|i| &g.metrics[i])
}

/// Limit `slot`'s exceedance counts, by the column's source.
fn limit_agg<'a>(columns: &[Column], g: &'a GroupAgg, slot: usize) -> Option<&'a FlagAgg> {
    columns
        .iter()
        .filter(|c| c.kind == Kind::Flag)
        .position(|c| matches!(c.source, Source::Limit(i) if i == slot))
        .map(|i| &g.flags[i])
}

/// exceedance.csv: one row per group and limit, the share of scenarios over it with its
/// Clopper–Pearson 95 % interval; `name` is the limit's (`[[limits]]`). Its own table, not rows
/// of risk.csv: a table whose rows are of two kinds leaves half its cells empty, and pandas
/// then reads the counts as floats.
pub fn exceedance_csv(agg: &SweepAgg, cfg: &LoadedConfig) -> String {
    let header = [
        "group",
        "name",
        "criterion",
        "limit",
        "unit",
        "n",
        "k",
        "p_exceed",
        "ci_low",
        "ci_high",
        "ci_method",
    ];
    let mut doc = CsvDoc::new(&header);
    let columns = cfg.columns();
    for (group, g) in &agg.groups {
        for (slot, l) in cfg.config.limits.iter().enumerate() {
            let f = limit_agg(&columns, g, slot);
            let (n, k) = f.map(|f| (f.n, f.k)).unwrap_or((0, 0));
            let (lo, hi) = clopper_pearson(k, n, 0.95);
            doc.row([
                group.to_string(),
                l.name.to_string(),
                l.criterion.name().to_string(),
                fmt_f64(l.value),
                l.criterion.unit().to_string(),
                n.to_string(),
                k.to_string(),
                if n > 0 {
                    fmt_f64(k as f64 / n as f64)
                } else {
                    String::new()
                },
                fmt_f64(lo),
                fmt_f64(hi),
                "clopper-pearson-95".to_string(),
            ]);
        }
    }
    doc.finish()
}

/// risk.csv: one row per group and risk curve, the expected risk over the scenarios with its
/// standard error; `name` is the curve's (`[[risks]]`).
pub fn risk_csv(agg: &SweepAgg, cfg: &LoadedConfig) -> String {
    let header = ["group", "name", "criterion", "n", "mean_risk", "risk_se"];
    let mut doc = CsvDoc::new(&header);
    let columns = cfg.columns();
    for (group, g) in &agg.groups {
        for (slot, r) in cfg.config.risks.iter().enumerate() {
            let m = risk_agg(&columns, g, slot);
            doc.row([
                group.to_string(),
                r.name().to_string(),
                r.criterion().name().to_string(),
                m.map(|m| m.n).unwrap_or(0).to_string(),
                opt(m.and_then(|m| m.mean())),
                opt(m.and_then(|m| m.se())),
            ]);
        }
    }
    doc.finish()
}

/// Equal-width bins between each metric's min and max; each sketch bucket's count goes to the
/// bin holding its representative value (within the sketch's 0.5 % of every value in it).
pub fn histograms_csv(agg: &SweepAgg, bins: u32) -> String {
    let mut doc = CsvDoc::new(&["group", "metric", "bin_lo", "bin_hi", "count"]);
    for (group, g) in &agg.groups {
        for (name, m) in agg.continuous.iter().zip(&g.metrics) {
            if m.n == 0 {
                continue;
            }
            let (lo, hi) = (m.min, m.max);
            let nb = if hi > lo { bins as usize } else { 1 };
            let width = if hi > lo { (hi - lo) / nb as f64 } else { 1.0 };
            let mut counts = vec![0u64; nb];
            for (blo, bhi, c) in m.sketch.buckets() {
                let centre = (0.5 * (blo + bhi)).clamp(lo, hi);
                let b = (((centre - lo) / width) as usize).min(nb - 1);
                counts[b] += c;
            }
            for (b, c) in counts.iter().enumerate() {
                let a = lo + width * b as f64;
                let z = if b + 1 == nb { hi.max(a) } else { a + width };
                doc.row([
                    group.to_string(),
                    name.to_string(),
                    fmt_f64(a),
                    fmt_f64(z),
                    c.to_string(),
                ]);
            }
        }
    }
    doc.finish()
}

/// A scenario row's first columns: `scenario, case`, the drawn inputs as `input_NAME` (the
/// case has its own column).
fn scenario_header(input_names: &[String]) -> Vec<String> {
    let mut header = vec!["scenario".to_string(), "case".to_string()];
    header.extend(
        input_names
            .iter()
            .filter(|n| *n != "case")
            .map(|n| format!("input_{n}")),
    );
    header
}

/// scenarios.csv, streamed row by row into a file of the staging directory.
pub struct ScenarioCsv<W: Write> {
    out: csv::Writer<W>,
    columns: Vec<Column>,
    /// Which drawn values to write (all but the case).
    keep: Vec<bool>,
}

impl<W: Write> ScenarioCsv<W> {
    pub fn new(out: W, input_names: &[String], columns: &[Column]) -> std::io::Result<Self> {
        let mut csv = Self::continuing(out, input_names, columns);
        let mut header = scenario_header(input_names);
        header.extend(columns.iter().map(|c| c.name.clone()));
        header.push("status".into());
        csv.out.write_record(&header)?;
        Ok(csv)
    }

    /// The file of a resumed run, its header and earlier rows already written.
    pub fn continuing(out: W, input_names: &[String], columns: &[Column]) -> Self {
        let out = csv::WriterBuilder::new().from_writer(out);
        Self {
            out,
            columns: columns.to_vec(),
            keep: input_names.iter().map(|n| n != "case").collect(),
        }
    }

    pub fn row(&mut self, d: &Draw, o: &Outputs) -> std::io::Result<()> {
        let cells = self.cells(d, o);
        Ok(self.out.write_record(&cells)?)
    }

    /// A chunk's rows, formatted in parallel, written in order.
    pub fn rows(&mut self, draws: &[Draw], outputs: &[Outputs]) -> std::io::Result<()> {
        use rayon::prelude::*;
        let (columns, keep) = (&self.columns, &self.keep);
        let rows: Vec<Vec<String>> = draws
            .par_iter()
            .zip(outputs)
            .map(|(d, o)| scenario_cells(columns, keep, d, o))
            .collect();
        for r in rows {
            self.out.write_record(&r)?;
        }
        Ok(())
    }

    fn cells(&self, d: &Draw, o: &Outputs) -> Vec<String> {
        scenario_cells(&self.columns, &self.keep, d, o)
    }

    pub fn finish(self) -> std::io::Result<W> {
        self.out
            .into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))
    }
}

impl ScenarioCsv<std::io::BufWriter<std::fs::File>> {
    /// Flush every row written to disk: the file's length (a checkpoint records it).
    pub fn synced_len(&mut self) -> std::io::Result<u64> {
        self.out.flush()?;
        crate::io::csv::synced_len(self.out.get_ref().get_ref())
    }
}

/// One scenarios.csv row: index, case, the drawn inputs kept, every column, the status.
fn scenario_cells(columns: &[Column], keep: &[bool], d: &Draw, o: &Outputs) -> Vec<String> {
    let mut cells = vec![d.index.to_string(), d.case.to_string()];
    cells.extend(
        d.values
            .iter()
            .zip(keep)
            .filter(|(_, k)| **k)
            .map(|(v, _)| fmt_f64(*v)),
    );
    if o.status & crate::model::outputs::STATUS_INPUT_REJECTED != 0 {
        // Never integrated: no value means anything.
        cells.extend(columns.iter().map(|_| String::new()));
    } else {
        cells.extend(columns.iter().map(|c| fmt_cell(c.unit, c.get(o))));
    }
    cells.push(crate::catalogue::status_text(o));
    cells
}

/// The name of the failed runs' file, beside the results of every job with one.
pub const FAILURES_CSV: &str = "failures.csv";

/// failures.csv: which scenarios the failed counts of manifest.json are, one row per failed
/// scenario: `scenario, case`, the drawn inputs as `input_NAME`, `status`, and the speed
/// solve's `v0_mps` and residual `v0_error_mps` (empty for a rejected input, never
/// integrated). Written beside the results whenever a scenario failed.
pub struct FailuresCsv {
    doc: CsvDoc,
    keep: Vec<bool>,
    pub rows: u64,
}

impl FailuresCsv {
    pub fn new(input_names: &[String]) -> Self {
        let mut header = scenario_header(input_names);
        header.extend(["status", "v0_mps", "v0_error_mps"].map(String::from));
        FailuresCsv {
            doc: CsvDoc::new(&header.iter().map(String::as_str).collect::<Vec<_>>()),
            keep: input_names.iter().map(|n| n != "case").collect(),
            rows: 0,
        }
    }

    /// The failed scenarios of a chunk.
    pub fn rows(&mut self, draws: &[Draw], outputs: &[Outputs]) {
        for (d, o) in draws.iter().zip(outputs).filter(|(_, o)| o.failed()) {
            let mut cells = vec![d.index.to_string(), d.case.to_string()];
            cells.extend(
                d.values
                    .iter()
                    .zip(&self.keep)
                    .filter(|(_, k)| **k)
                    .map(|(v, _)| fmt_f64(*v)),
            );
            cells.push(crate::catalogue::status_text(o));
            let integrated = o.status & crate::model::outputs::STATUS_INPUT_REJECTED == 0;
            for v in [o.v0_mps, o.v0_error_mps] {
                cells.push(if integrated {
                    fmt_f32(v)
                } else {
                    String::new()
                });
            }
            self.doc.row(cells);
            self.rows += 1;
        }
    }

    /// The file's text, or `None` when no scenario failed (then there is no file).
    pub fn finish(self) -> Option<String> {
        (self.rows > 0).then(|| self.doc.finish())
    }

    /// The rows so far, for a checkpoint; `restore` goes on from them.
    pub fn state(&mut self) -> crate::io::csv::DocState {
        self.doc.state(self.rows)
    }

    pub fn restore(&mut self, state: crate::io::csv::DocState) {
        (self.doc, self.rows) = state.into_doc();
    }
}

/// Failures per group, for the manifest.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct GroupCounts {
    pub scenarios: u64,
    pub failed: u64,
    pub failed_non_finite: u64,
    pub failed_v0_not_converged: u64,
    pub failed_energy_residual: u64,
    pub failed_input_rejected: u64,
    pub failed_step_cap: u64,
}

pub fn group_counts(agg: &SweepAgg) -> std::collections::BTreeMap<String, GroupCounts> {
    agg.groups
        .iter()
        .map(|(k, g)| {
            (
                k.clone(),
                GroupCounts {
                    scenarios: g.scenarios,
                    failed: g.failed,
                    failed_non_finite: g.failed_nan,
                    failed_v0_not_converged: g.failed_v0,
                    failed_energy_residual: g.failed_energy,
                    failed_input_rejected: g.failed_input,
                    failed_step_cap: g.failed_step_cap,
                },
            )
        })
        .collect()
}

/// Where and how a run (or shard) ran, for manifests and for merge's mix check.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RunInfo {
    /// `cpu` or `gpu`.
    pub backend: String,
    /// The adapter's name (GPU runs).
    pub adapter: Option<String>,
    /// `f32` or `f64`: the float type the scenarios were integrated in.
    pub precision: String,
    /// The runner as one line (`gpu f32: llvmpipe ... (Vulkan, Cpu)`).
    pub description: String,
    pub wall_time_s: f64,
    pub scenarios_per_s: f64,
    /// Scenarios whose inputs were refused, and the first few reasons.
    pub rejected: u64,
    pub rejected_examples: Vec<String>,
    /// The checkpoints the run wrote and the resumes it took (none: it wrote none and was
    /// not resumed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoints: Option<crate::io::checkpoint::CheckpointInfo>,
}

/// A shard's mergeable result, with the configs the merged files need.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Partial {
    pub identity: String,
    pub version: String,
    pub shard_index: u64,
    pub shard_count: u64,
    pub n: u64,
    /// The shard's scenario indices, [first, end).
    pub first: u64,
    pub end: u64,
    /// Whether the shard wrote scenarios.csv (merge concatenates them).
    pub scenarios_csv: bool,
    pub run: RunInfo,
    pub sweep: crate::sweep::config::SweepFile,
    pub base: crate::config::Config,
    pub aggregate: SweepAgg,
}

pub fn to_json<T: Serialize>(v: &T) -> Result<String, AppError> {
    serde_json::to_string_pretty(v).map_err(|e| AppError::Runtime(format!("json: {e}")))
}

/// The checksum partial.json carries of its body (FNV-1a, 64 bit, of the body's exact text):
/// it catches an edited or truncated file, not a forger.
pub fn checksum(text: &str) -> String {
    format!(
        "fnv1a64:{:016x}",
        crate::sweep::config::fnv1a64(text.as_bytes())
    )
}

/// File format tag of a sweep shard's partial.json.
pub const PARTIAL_FORMAT: &str = "crashsweep-partial-2";

#[derive(Deserialize)]
struct PartialFile<'a> {
    format: String,
    checksum: String,
    #[serde(borrow)]
    body: &'a serde_json::value::RawValue,
}

/// partial.json: the format tag, the checksum, then the body it covers.
pub fn partial_json(p: &Partial) -> Result<String, AppError> {
    envelope_json(PARTIAL_FORMAT, p)
}

/// Any shard file: `format`, the checksum of the body's exact text, the body.
pub fn envelope_json<T: Serialize>(format: &str, body: &T) -> Result<String, AppError> {
    envelope_of(format, to_json(body)?)
}

/// `envelope_json` with the body on one line: a checkpoint, written often and read by
/// crashsweep alone (a third of the pretty text's bytes).
pub fn compact_envelope_json<T: Serialize>(format: &str, body: &T) -> Result<String, AppError> {
    envelope_of(
        format,
        serde_json::to_string(body).map_err(|e| AppError::Runtime(format!("json: {e}")))?,
    )
}

fn envelope_of(format: &str, body: String) -> Result<String, AppError> {
    Ok(format!(
        "{{\n\"format\": \"{format}\",\n\"checksum\": \"{}\",\n\"body\": {body}\n}}\n",
        checksum(&body)
    ))
}

pub fn read_partial(dir: &std::path::Path) -> Result<Partial, AppError> {
    read_envelope(dir, PARTIAL_FORMAT)
}

/// The format tag of a shard directory's partial.json (which job wrote it).
pub fn partial_format(dir: &std::path::Path) -> Result<String, AppError> {
    let (path, text) = read_partial_text(dir)?;
    let file: PartialFile = serde_json::from_str(&text).map_err(|e| {
        AppError::Refused(format!(
            "{}: not a crashsweep partial aggregate: {e}",
            path.display()
        ))
    })?;
    Ok(file.format)
}

fn read_partial_text(dir: &std::path::Path) -> Result<(std::path::PathBuf, String), AppError> {
    let path = dir.join("partial.json");
    let text = crate::error::read_text(&path).map_err(|e| {
        AppError::Refused(format!(
            "{}: cannot read a shard's partial.json: {e}",
            path.display()
        ))
    })?;
    Ok((path, text))
}

/// Read a shard file written by `envelope_json` with tag `format`, checking tag and checksum.
pub fn read_envelope<T: serde::de::DeserializeOwned>(
    dir: &std::path::Path,
    format: &str,
) -> Result<T, AppError> {
    let (path, text) = read_partial_text(dir)?;
    parse_envelope(&path, &text, format)
}

/// An envelope's text (`envelope_json`), read from `path`: its body, once tag and checksum
/// are checked.
pub fn parse_envelope<T: serde::de::DeserializeOwned>(
    path: &std::path::Path,
    text: &str,
    format: &str,
) -> Result<T, AppError> {
    let bad = |what: String| AppError::Refused(format!("{}: {what}", path.display()));
    let file: PartialFile = serde_json::from_str(text)
        .map_err(|e| bad(format!("not a crashsweep partial aggregate: {e}")))?;
    if file.format != format {
        return Err(bad(format!(
            "format `{}`, expected `{format}` (written by another crashsweep version or job)",
            file.format
        )));
    }
    let actual = checksum(file.body.get());
    if actual != file.checksum {
        return Err(bad(format!(
            "checksum mismatch (the file says {}, its content gives {actual}): the file was \
             edited or damaged",
            file.checksum
        )));
    }
    serde_json::from_str(file.body.get())
        .map_err(|e| bad(format!("not a crashsweep partial aggregate: {e}")))
}
