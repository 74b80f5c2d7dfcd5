//! `crashsweep plot DIR`: read an output directory, draw what fits its kind, write the images
//! and report.html into a directory of their own (DIR/plots unless --out), whole or not at all.
//! Everything is read and every figure built before the output is taken: a directory that
//! cannot be drawn is refused with nothing written.

use super::report_answers::{calibration_answers, cases_answers, study_answers, sweep_answers};
use crate::error::AppError;
use crate::io::output_dir::{OutputCommand, OutputDir};
use crate::io::tables::{output_kind, read_manifest, OutputKind, Table};
use crate::plot::calibration::CalibrationData;
use crate::plot::cases::CasesData;
use crate::plot::chart::Figure;
use crate::plot::labels::unit_of;
use crate::plot::report::{number, report_html, HtmlTable, ReportText};
use crate::plot::sensitivity::StudyData;
use crate::plot::sweep::SweepData;
use crate::plot::{chosen, render, ImageFormat, Outputs};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, Default)]
pub struct PlotOptions {
    pub format: ImageFormat,
    pub outputs: Outputs,
}

/// Where `plot DIR` writes without --out.
pub fn default_out(input: &Path) -> PathBuf {
    input.join("plots")
}

/// The columns `cols` of the table's rows that pass `keep`, as the report shows them.
fn rows_where(t: &Table, cols: &[usize], keep: impl Fn(usize) -> bool) -> Vec<Vec<String>> {
    (0..t.rows.len())
        .filter(|&r| keep(r))
        .map(|r| cols.iter().map(|&c| t.text(r, c).to_string()).collect())
        .collect()
}

fn columns(t: &Table, names: &[&str]) -> Result<Vec<usize>, AppError> {
    names.iter().map(|n| t.require(n)).collect()
}

fn whole(t: &Table, caption: &str) -> HtmlTable {
    HtmlTable {
        caption: caption.into(),
        header: t.header.clone(),
        rows: t.rows.clone(),
    }
}

/// A unit column after `after` (the metric's or output's name), for a table that has none:
/// the unit its name declares, `-` for a dimensionless one.
fn with_units(mut t: HtmlTable, after: &str, unit: impl Fn(&str) -> String) -> HtmlTable {
    if t.header.iter().any(|h| h == "unit") {
        return t;
    }
    let Some(at) = t.header.iter().position(|h| h == after) else {
        return t;
    };
    t.header.insert(at + 1, "unit".into());
    for r in &mut t.rows {
        let u = unit(r.get(at).map_or("", |c| c.as_str()));
        r.insert(at + 1, u);
    }
    t
}

/// A calibration target's unit: its metric's (the name before `_case`), `-` for a boolean.
fn target_unit(target: &str, kind: &str) -> String {
    if kind == "boolean" {
        return "-".into();
    }
    declared_unit(target.split("_case").next().unwrap_or(target))
}

/// A fitted parameter's unit: its config key's as the schema declares it (`key[i]` the list's),
/// `-` for a factor on a whole list, else what its name declares.
fn parameter_unit(name: &str) -> String {
    use crate::config::ranges::{range_of, Get};
    let key = name.split('[').next().unwrap_or(name);
    match range_of(key) {
        Some(r) if matches!(r.get, Get::Each(_)) && key == name => "-".into(),
        Some(r) => r.unit.to_string(),
        None => declared_unit(name),
    }
}

/// The unit a column's name declares, or `-`.
fn declared_unit(name: &str) -> String {
    unit_of(name).unwrap_or("-").to_string()
}

fn manifest_text(dir: &Path) -> Result<String, AppError> {
    let m = read_manifest(dir)?;
    serde_json::to_string_pretty(&m).map_err(|e| AppError::Runtime(format!("manifest: {e}")))
}

fn fact(m: &serde_json::Value, key: &str) -> Option<String> {
    match m.get(key)? {
        serde_json::Value::String(s) if !s.is_empty() => Some(s.clone()),
        serde_json::Value::String(_) | serde_json::Value::Null => None,
        serde_json::Value::Number(n) if n.is_f64() => n.as_f64().map(number),
        v => Some(v.to_string()),
    }
}

/// Figures and page text of a `paper` / `run` directory.
fn cases_report(dir: &Path) -> Result<(Vec<Figure>, ReportText), AppError> {
    let data = CasesData::load(dir)?;
    let figures = crate::plot::cases::figures(&data)?;
    // The summary transposed: a metric a row, a case a column, as the paper's tables read.
    let s = &data.summary;
    let mut header = vec!["metric".to_string(), "unit".to_string()];
    header.extend(data.cases.iter().map(|c| format!("{} {}", c.id, c.name)));
    let rows = (0..s.header.len())
        .filter(|&c| s.header[c] != "case" && s.header[c] != "name")
        .map(|c| {
            let mut row = vec![s.header[c].clone(), declared_unit(&s.header[c])];
            row.extend(
                data.cases
                    .iter()
                    .map(|k| s.text(k.summary_row, c).to_string()),
            );
            row
        })
        .collect();
    let text = ReportText {
        title: "crashsweep report: cases".into(),
        answers: cases_answers(&data),
        facts: vec![
            ("kind".into(), OutputKind::Cases.describe()),
            ("directory".into(), dir.display().to_string()),
            ("cases".into(), data.cases.len().to_string()),
        ],
        tables: vec![HtmlTable {
            caption: "summary.csv, a case per column".into(),
            header,
            rows,
        }],
        manifest: "paper and run write no manifest.json: the config is the one they were \
                   given, summary.csv and histories/ are the whole result."
            .into(),
    };
    Ok((figures, text))
}

/// The columns of summary.csv the sweep report's headline table shows.
const SWEEP_HEADLINE: [&str; 9] = [
    "metric", "unit", "n", "mean", "sd", "p05", "p50", "p95", "max",
];

fn sweep_report(dir: &Path, which: Outputs) -> Result<(Vec<Figure>, ReportText), AppError> {
    let data = SweepData::load(dir)?;
    let figures = crate::plot::sweep::figures(&data, which)?;
    let m = read_manifest(dir)?;
    let mut facts = vec![
        ("kind".to_string(), OutputKind::Sweep.describe()),
        ("directory".to_string(), dir.display().to_string()),
    ];
    for key in [
        "description",
        "scenarios",
        "failed",
        "seed",
        "wall_time_s",
        "scenarios_per_s",
        "version",
    ] {
        if let Some(v) = fact(&m, key) {
            facts.push((key.to_string(), v));
        }
    }
    if let Some(method) = m.pointer("/solver/method").and_then(|v| v.as_str()) {
        facts.push(("solver".into(), method.into()));
    }
    let s = &data.summary;
    let cols = columns(s, &SWEEP_HEADLINE)?;
    let g = s.require("group")?;
    let headline = HtmlTable {
        caption: "summary.csv, all scenarios".into(),
        header: SWEEP_HEADLINE.iter().map(|h| h.to_string()).collect(),
        rows: rows_where(s, &cols, |r| s.text(r, g) == "all"),
    };
    let text = ReportText {
        title: "crashsweep report: sweep".into(),
        answers: sweep_answers(&data, &m, dir),
        facts,
        tables: vec![
            headline,
            whole(
                &data.exceedance,
                "exceedance.csv: the share of scenarios over each limit, by group",
            ),
            with_units(
                whole(&data.risk, "risk.csv: expected risks, by group"),
                "criterion",
                |_| "probability".into(),
            ),
        ],
        manifest: manifest_text(dir)?,
    };
    Ok((figures, text))
}

fn study_report(
    dir: &Path,
    method: &str,
    which: Outputs,
) -> Result<(Vec<Figure>, ReportText), AppError> {
    let data = StudyData::load(dir, method)?;
    let figures = crate::plot::sensitivity::figures(&data, which)?;
    let m = read_manifest(dir)?;
    let mut facts = vec![
        (
            "kind".to_string(),
            OutputKind::Sensitivity(method.into()).describe(),
        ),
        ("directory".to_string(), dir.display().to_string()),
    ];
    for key in [
        "model",
        "description",
        "runs",
        "N",
        "D",
        "seed",
        "wall_time_s",
        "runs_per_s",
        "version",
    ] {
        if let Some(v) = fact(&m, key) {
            facts.push((key.to_string(), v));
        }
    }
    if let Some(p) = m.get("parameters").and_then(|p| p.as_array()) {
        let names: Vec<&str> = p.iter().filter_map(|v| v.as_str()).collect();
        facts.push(("inputs".into(), names.join(", ")));
    }
    // The headline table: the chosen outputs' rows of the method's main file.
    let (main, name) = match &data {
        StudyData::Sobol { first_total, .. } => (first_total, "sobol.csv"),
        StudyData::Morris(t) => (t, "morris.csv"),
        StudyData::Grid(t) => (t, "grid.csv"),
    };
    let headline = match main.column("output") {
        Some(o) => {
            let outputs = main.distinct(o);
            let keep = chosen(&outputs, which);
            HtmlTable {
                caption: format!("{name}, the outputs drawn"),
                header: main.header.clone(),
                rows: rows_where(main, &(0..main.header.len()).collect::<Vec<_>>(), |r| {
                    keep.contains(&main.text(r, o))
                }),
            }
        }
        None => whole(main, name),
    };
    if let Some(f) = main.column("flag") {
        let rows_flagged = |v: &str| {
            (0..main.rows.len())
                .filter(|&r| main.text(r, f) == v)
                .count()
        };
        let (rare, unreliable) = (rows_flagged("rare_output"), rows_flagged("unreliable"));
        facts.push((
            "flagged indices".into(),
            format!(
                "{} of {} rows of {name} (rare_output {rare}, unreliable {unreliable}); grey in \
                 the tables and figures, not to be read as effects: {}",
                rare + unreliable,
                main.rows.len(),
                crate::plot::sensitivity::FLAG_MEANING
            ),
        ));
    }
    let answers = study_answers(main, method, &m, dir);
    let headline = if method == "morris" {
        with_units(headline, "output", declared_unit)
    } else {
        with_units(headline, "output", |_| "-".into())
    };
    let text = ReportText {
        title: format!("crashsweep report: sensitivity ({method})"),
        answers,
        facts,
        tables: vec![headline],
        manifest: manifest_text(dir)?,
    };
    Ok((figures, text))
}

fn calibration_report(dir: &Path) -> Result<(Vec<Figure>, ReportText), AppError> {
    let data = CalibrationData::load(dir)?;
    let figures = crate::plot::calibration::figures(&data)?;
    let m = read_manifest(dir)?;
    let mut facts = vec![
        ("kind".to_string(), OutputKind::Calibration.describe()),
        ("directory".to_string(), dir.display().to_string()),
    ];
    for key in [
        "calibration",
        "base",
        "seed",
        "budget",
        "candidates",
        "failed",
        "base_objective",
        "backend",
        "adapter",
        "wall_time_s",
        "candidates_per_s",
        "version",
    ] {
        if let Some(v) = fact(&m, key) {
            facts.push((key.to_string(), v));
        }
    }
    if let Some(v) = m.pointer("/best/objective").and_then(|v| v.as_f64()) {
        facts.push(("best objective".into(), number(v)));
    }
    let kinds: std::collections::BTreeMap<String, String> =
        match (data.fit.column("target"), data.fit.column("kind")) {
            (Some(t), Some(k)) => (0..data.fit.rows.len())
                .map(|r| (data.fit.text(r, t).into(), data.fit.text(r, k).into()))
                .collect(),
            _ => Default::default(),
        };
    let text = ReportText {
        title: "crashsweep report: calibration".into(),
        answers: calibration_answers(&data, &m),
        facts,
        tables: vec![
            with_units(
                whole(
                    &data.fit,
                    "fit.csv: every target at the base and at the fit (values in the target's \
                     unit, residuals in tolerances, the cost weight × residual²)",
                ),
                "target",
                |t| target_unit(t, kinds.get(t).map_or("", String::as_str)),
            ),
            with_units(
                whole(
                    &data.identifiability,
                    "identifiability.csv: what the targets pin (profile width: the share of the \
                     range within one of the best objective)",
                ),
                "parameter",
                parameter_unit,
            ),
        ],
        manifest: manifest_text(dir)?,
    };
    Ok((figures, text))
}

/// Read `input`, build its figures and the report's text (nothing written).
pub fn prepare(
    input: &Path,
    which: Outputs,
) -> Result<(OutputKind, Vec<Figure>, ReportText), AppError> {
    let kind = output_kind(input)?;
    let (figures, text) = match &kind {
        OutputKind::Cases => cases_report(input)?,
        OutputKind::Sweep => sweep_report(input, which)?,
        OutputKind::Sensitivity(method) => study_report(input, method, which)?,
        OutputKind::Calibration => calibration_report(input)?,
    };
    Ok((kind, figures, text))
}

/// The plot job: returns the directory written.
pub fn plot_job(
    input: &Path,
    out: Option<&Path>,
    force: bool,
    opts: PlotOptions,
) -> Result<PathBuf, AppError> {
    let (kind, figures, text) = prepare(input, opts.outputs)?;
    let target = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| default_out(input));
    // The figures never go in place of what they show.
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same(input, &target) {
        return Err(AppError::Refused(format!(
            "{}: --out is the directory being plotted; the figures go beside its results, in \
             {} by default",
            target.display(),
            default_out(input).display()
        )));
    }
    let dir = OutputDir::prepare(&target, force, OutputCommand::Plot)?;
    let rendered: Vec<(String, Option<Vec<u8>>)> = figures
        .par_iter()
        .map(|f| {
            let svg = render::to_svg(f)?;
            let png = if opts.format.png() {
                Some(render::to_png(f)?)
            } else {
                None
            };
            Ok((svg, png))
        })
        .collect::<Result<_, AppError>>()?;
    let mut images = Vec::new();
    if opts.format.png() {
        images.push("png");
    }
    if opts.format.svg() {
        images.push("svg");
    }
    for (f, (svg, png)) in figures.iter().zip(&rendered) {
        if let Some(png) = png {
            dir.write_bytes(&format!("{}.png", f.name), png)?;
        }
        if opts.format.svg() {
            dir.write(&format!("{}.svg", f.name), svg)?;
        }
    }
    let pairs: Vec<(&Figure, String)> = figures
        .iter()
        .zip(rendered.into_iter().map(|r| r.0))
        .collect();
    dir.write("report.html", &report_html(&text, &pairs, &images))?;
    let path = dir.commit()?;
    eprintln!(
        "plot: {} figure(s) of {} {} -> {}",
        figures.len(),
        kind.describe(),
        input.display(),
        path.join("report.html").display()
    );
    Ok(path)
}
