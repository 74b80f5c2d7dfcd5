//! The sensitivity files, tidy (one row per group, output and parameter) with SALib's column
//! names: sobol.csv, sobol2.csv, convergence.csv, morris.csv, grid.csv, and design.csv
//! streamed run by run.

use super::csv::{fmt_f64, CsvDoc};
use crate::catalogue::{Column, Kind, Unit};
use crate::sensitivity::runs::{DesignRun, Evaluated};
use crate::stats::index_flags::FlagRules;
use crate::stats::morris_effects::MorrisStat;
use crate::stats::sobol_analysis::SobolResult;
use crate::stats::sobol_indices::SobolIndices;
use std::io::Write;

/// sobol.csv: `group, output, parameter, S1, S1_conf, ST, ST_conf, n_effective, flag`, the
/// flag by `rules` (`stats::index_flags`): ok, rare_output or unreliable.
pub fn sobol_csv(
    groups: &[(String, Vec<SobolResult>)],
    outputs: &[String],
    params: &[String],
    rules: &FlagRules,
) -> String {
    let mut doc = CsvDoc::new(&[
        "group",
        "output",
        "parameter",
        "S1",
        "S1_conf",
        "ST",
        "ST_conf",
        "n_effective",
        "flag",
    ]);
    for (g, results) in groups {
        for (o, r) in outputs.iter().zip(results) {
            for (j, p) in params.iter().enumerate() {
                let ix = &r.indices;
                let flag = rules.sobol(
                    &r.spread,
                    &[(ix.s1[j], r.s1_conf[j]), (ix.st[j], r.st_conf[j])],
                );
                doc.row([
                    g.clone(),
                    o.clone(),
                    p.clone(),
                    fmt_f64(r.indices.s1[j]),
                    fmt_f64(r.s1_conf[j]),
                    fmt_f64(r.indices.st[j]),
                    fmt_f64(r.st_conf[j]),
                    r.n_effective.to_string(),
                    flag.name().to_string(),
                ]);
            }
        }
    }
    doc.finish()
}

/// sobol2.csv: `group, output, parameter_1, parameter_2, S2, S2_conf` for every pair.
pub fn sobol2_csv(
    groups: &[(String, Vec<SobolResult>)],
    outputs: &[String],
    params: &[String],
) -> String {
    let mut doc = CsvDoc::new(&[
        "group",
        "output",
        "parameter_1",
        "parameter_2",
        "S2",
        "S2_conf",
        "n_effective",
    ]);
    for (g, results) in groups {
        for (o, r) in outputs.iter().zip(results) {
            let (Some(s2), Some(conf)) = (&r.indices.s2, &r.s2_conf) else {
                continue;
            };
            for j in 0..params.len() {
                for k in j + 1..params.len() {
                    doc.row([
                        g.clone(),
                        o.clone(),
                        params[j].clone(),
                        params[k].clone(),
                        fmt_f64(s2[j][k]),
                        fmt_f64(conf[j][k]),
                        r.n_effective.to_string(),
                    ]);
                }
            }
        }
    }
    doc.finish()
}

/// One group's point estimates over the first n = 2^k base rows: (n, per output
/// (N_effective, indices)), as `SobolGroup::convergence` gives them.
pub type Convergence = Vec<(u64, Vec<(u64, SobolIndices)>)>;

/// convergence.csv: `group, output, parameter, n, n_effective, S1, ST`: the point estimates
/// over the first n = 2^k base rows, per group.
pub fn convergence_csv(
    groups: &[(String, Convergence)],
    outputs: &[String],
    params: &[String],
) -> String {
    let mut doc = CsvDoc::new(&[
        "group",
        "output",
        "parameter",
        "n",
        "n_effective",
        "S1",
        "ST",
    ]);
    for (group, conv) in groups {
        for (o, name) in outputs.iter().enumerate() {
            for (j, p) in params.iter().enumerate() {
                for (rows, per_output) in conv {
                    let (n_eff, ix) = &per_output[o];
                    doc.row([
                        group.clone(),
                        name.clone(),
                        p.clone(),
                        rows.to_string(),
                        n_eff.to_string(),
                        fmt_f64(ix.s1[j]),
                        fmt_f64(ix.st[j]),
                    ]);
                }
            }
        }
    }
    doc.finish()
}

/// morris.csv: `group, output, parameter, mu, mu_star, sigma, mu_star_conf, n_effective,
/// flag`, the flag by `rules` (`stats::index_flags`), μ*'s interval judged against the largest
/// μ* of the output in the group.
pub fn morris_csv(
    groups: &[(String, Vec<Vec<MorrisStat>>)],
    outputs: &[String],
    params: &[String],
    rules: &FlagRules,
) -> String {
    let mut doc = CsvDoc::new(&[
        "group",
        "output",
        "parameter",
        "mu",
        "mu_star",
        "sigma",
        "mu_star_conf",
        "n_effective",
        "flag",
    ]);
    for (g, stats) in groups {
        for (o, per_param) in outputs.iter().zip(stats) {
            let largest = per_param
                .iter()
                .map(|s| s.mu_star)
                .filter(|m| m.is_finite())
                .fold(0.0, f64::max);
            for (p, s) in params.iter().zip(per_param) {
                let flag = rules.morris(&s.spread, s.mu_star, s.mu_star_conf, largest);
                doc.row([
                    g.clone(),
                    o.clone(),
                    p.clone(),
                    fmt_f64(s.mu),
                    fmt_f64(s.mu_star),
                    fmt_f64(s.sigma),
                    fmt_f64(s.mu_star_conf),
                    s.n_effective.to_string(),
                    flag.name().to_string(),
                ]);
            }
        }
    }
    doc.finish()
}

/// One run's row: the varied inputs, every output (f64 as integrated, exactly), the status.
fn run_cells(run: &DesignRun, e: &Evaluated) -> Vec<String> {
    run.x
        .iter()
        .chain(&e.values)
        .map(|v| fmt_f64(*v))
        .chain(std::iter::once(crate::catalogue::status_name(e.status)))
        .collect()
}

/// An input's column, `input_NAME` as in scenarios.csv: an input and an output may share a
/// name (`impact_speed_kmh`).
fn input_column(name: &str) -> String {
    format!("input_{name}")
}

/// grid.csv, one row per grid point and case: `point, case`, the axes as `input_NAME`, every
/// output,
/// `status`.
pub fn grid_header(axes: &[String], outputs: &[String]) -> Vec<String> {
    let mut h = vec!["point".to_string(), "case".to_string()];
    h.extend(axes.iter().map(|a| input_column(a)));
    h.extend(outputs.iter().cloned());
    h.push("status".into());
    h
}

/// One grid.csv row, each output written as scenarios.csv writes its column: flags as
/// `true`/`false`, counts as whole numbers (pandas and DuckDB then read them as booleans and
/// integers), the rest as the exact f64.
pub fn grid_row(run: &DesignRun, e: &Evaluated, cases: usize, columns: &[Column]) -> Vec<String> {
    let mut cells = vec![(run.unit / cases as u64).to_string(), run.case.to_string()];
    cells.extend(run.x.iter().map(|v| fmt_f64(*v)));
    cells.extend(
        e.values
            .iter()
            .zip(columns)
            .map(|(&v, c)| match (c.kind, c.unit) {
                _ if !v.is_finite() => String::new(),
                (Kind::Flag, _) => (v != 0.0).to_string(),
                (_, Unit::Count) => format!("{}", v as u64),
                _ => fmt_f64(v),
            }),
    );
    cells.push(crate::catalogue::status_name(e.status));
    cells
}

pub fn grid_csv(axes: &[String], outputs: &[String], rows: &[Vec<String>]) -> String {
    let header = grid_header(axes, outputs);
    let mut doc = CsvDoc::new(&header.iter().map(String::as_str).collect::<Vec<_>>());
    for r in rows {
        doc.row(r.iter().cloned());
    }
    doc.finish()
}

/// design.csv, streamed: `group, case` (crash model), `unit, matrix`, the varied inputs, every
/// output,
/// `status`; per group in SALib's row order.
pub struct DesignCsv<W: Write> {
    out: csv::Writer<W>,
    groups: Vec<String>,
    /// The crash model's runs have a case; the analytic models' do not.
    with_case: bool,
}

impl<W: Write> DesignCsv<W> {
    /// `unit` names the design unit column (`base_row` or `trajectory`); `with_case` adds the
    /// case column (the crash model).
    pub fn new(
        out: W,
        unit: &str,
        with_case: bool,
        groups: Vec<String>,
        inputs: &[String],
        outputs: &[String],
    ) -> std::io::Result<Self> {
        let mut header = vec!["group".to_string()];
        if with_case {
            header.push("case".into());
        }
        header.extend([unit.to_string(), "matrix".into()]);
        header.extend(inputs.iter().map(|a| input_column(a)));
        header.extend(outputs.iter().cloned());
        header.push("status".into());
        let mut csv = Self::continuing(out, with_case, groups);
        csv.out.write_record(&header)?;
        Ok(csv)
    }

    /// The file of a resumed run, its header and earlier rows already written.
    pub fn continuing(out: W, with_case: bool, groups: Vec<String>) -> Self {
        Self {
            out: csv::WriterBuilder::new().from_writer(out),
            groups,
            with_case,
        }
    }

    pub fn row(&mut self, run: &DesignRun, e: &Evaluated) -> std::io::Result<()> {
        let mut cells = vec![self.groups[run.group].clone()];
        if self.with_case {
            cells.push(run.case.to_string());
        }
        cells.extend([run.unit.to_string(), run.matrix.label()]);
        cells.extend(run_cells(run, e));
        Ok(self.out.write_record(&cells)?)
    }

    pub fn finish(self) -> std::io::Result<W> {
        self.out
            .into_inner()
            .map_err(|e| std::io::Error::other(e.to_string()))
    }
}

impl DesignCsv<std::io::BufWriter<std::fs::File>> {
    /// Flush every row written to disk: the file's length (a checkpoint records it).
    pub fn synced_len(&mut self) -> std::io::Result<u64> {
        self.out.flush()?;
        crate::io::csv::synced_len(self.out.get_ref().get_ref())
    }
}

/// failures.csv of a design: one row per failed run (`group`, `case` for the crash model, the
/// design unit, `matrix`, the varied inputs as `input_NAME`, `status`, the speed solve's
/// `v0_kmh` and `v0_error_mps`): which runs dropped the units manifest.json counts.
pub struct DesignFailuresCsv {
    doc: CsvDoc,
    groups: Vec<String>,
    with_case: bool,
    /// Where v0 and its residual are among the outputs (the crash model's).
    v0: Option<(usize, usize)>,
    pub rows: u64,
}

impl DesignFailuresCsv {
    pub fn new(
        unit: &str,
        with_case: bool,
        groups: Vec<String>,
        inputs: &[String],
        outputs: &[String],
    ) -> Self {
        let mut header = vec!["group".to_string()];
        if with_case {
            header.push("case".into());
        }
        header.extend([unit.to_string(), "matrix".into()]);
        header.extend(inputs.iter().map(|a| input_column(a)));
        header.extend(["status", "v0_kmh", "v0_error_mps"].map(String::from));
        let at = |name: &str| outputs.iter().position(|o| o == name);
        DesignFailuresCsv {
            doc: CsvDoc::new(&header.iter().map(String::as_str).collect::<Vec<_>>()),
            groups,
            with_case,
            v0: at("v0_kmh").zip(at("v0_error_mps")),
            rows: 0,
        }
    }

    /// The failed runs of a chunk.
    pub fn rows(&mut self, runs: &[DesignRun], evals: &[Evaluated]) {
        for (run, e) in runs.iter().zip(evals).filter(|(_, e)| e.status != 0) {
            let mut cells = vec![self.groups[run.group].clone()];
            if self.with_case {
                cells.push(run.case.to_string());
            }
            cells.extend([run.unit.to_string(), run.matrix.label()]);
            cells.extend(run.x.iter().map(|v| fmt_f64(*v)));
            cells.push(crate::catalogue::status_name(e.status));
            match self.v0 {
                Some((v0, err)) => cells.extend([fmt_f64(e.values[v0]), fmt_f64(e.values[err])]),
                None => cells.extend([String::new(), String::new()]),
            }
            self.doc.row(cells);
            self.rows += 1;
        }
    }

    /// The file's text, or `None` when no run failed.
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
