//! Reading back the files crashsweep wrote, for `plot`: a CSV table by column name, the
//! manifest, and which job wrote a directory. Every error names the file and what is wrong.

use crate::error::AppError;
use std::path::{Path, PathBuf};

/// A CSV file held whole: its header and its rows as text.
#[derive(Debug, Clone)]
pub struct Table {
    pub path: PathBuf,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

fn bad(path: &Path, what: impl std::fmt::Display) -> AppError {
    AppError::Refused(format!("{}: {what}", path.display()))
}

impl Table {
    pub fn read(path: &Path) -> Result<Self, AppError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_path(path)
            .map_err(|e| bad(path, format!("cannot read: {e}")))?;
        let header = reader
            .headers()
            .map_err(|e| bad(path, format!("no CSV header: {e}")))?
            .iter()
            .map(str::to_string)
            .collect::<Vec<_>>();
        let mut rows = Vec::new();
        for (i, record) in reader.records().enumerate() {
            let record = record.map_err(|e| bad(path, format!("row {}: {e}", i + 2)))?;
            rows.push(record.iter().map(str::to_string).collect());
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The column's index, or an error naming the file and the column.
    pub fn require(&self, name: &str) -> Result<usize, AppError> {
        self.column(name)
            .ok_or_else(|| bad(&self.path, format!("has no column `{name}`")))
    }

    pub fn text(&self, row: usize, col: usize) -> &str {
        self.rows[row].get(col).map(String::as_str).unwrap_or("")
    }

    /// A cell as a number: `None` when empty (the event did not happen) or not a number;
    /// `true`/`false` read as 1/0.
    pub fn num(&self, row: usize, col: usize) -> Option<f64> {
        match self.text(row, col) {
            "" => None,
            "true" => Some(1.0),
            "false" => Some(0.0),
            t => t.parse().ok(),
        }
    }

    /// The distinct values of a column, in the file's order.
    pub fn distinct(&self, col: usize) -> Vec<String> {
        self.distinct_in(0..self.rows.len(), col)
    }

    /// The distinct values of a column among `rows`, in their order.
    pub fn distinct_in(&self, rows: impl IntoIterator<Item = usize>, col: usize) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for r in rows {
            let v = self.text(r, col);
            if !out.iter().any(|o| o == v) {
                out.push(v.to_string());
            }
        }
        out
    }

    /// A whole column as numbers (`None` where a cell has none).
    pub fn numbers(&self, col: usize) -> Vec<Option<f64>> {
        (0..self.rows.len()).map(|r| self.num(r, col)).collect()
    }
}

/// Which job wrote an output directory, from the files it holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputKind {
    /// `paper` or `run`: summary.csv by case and histories/caseN.csv.
    Cases,
    /// `sweep` or `merge` of sweep shards: summary.csv, histograms.csv, exceedance.csv, risk.csv.
    Sweep,
    /// `sensitivity` (or its merge); the method: sobol, morris or grid.
    Sensitivity(String),
    /// `calibrate`: candidates.csv, fit.csv, profiles.csv, identifiability.csv, curves.csv.
    Calibration,
}

impl OutputKind {
    pub fn describe(&self) -> String {
        match self {
            OutputKind::Cases => "cases (paper or run)".into(),
            OutputKind::Sweep => "sweep".into(),
            OutputKind::Sensitivity(m) => format!("sensitivity ({m})"),
            OutputKind::Calibration => "calibration".into(),
        }
    }
}

/// The manifest, as JSON.
pub fn read_manifest(dir: &Path) -> Result<serde_json::Value, AppError> {
    let path = dir.join("manifest.json");
    let text =
        std::fs::read_to_string(&path).map_err(|e| bad(&path, format!("cannot read: {e}")))?;
    serde_json::from_str(&text).map_err(|e| bad(&path, format!("is not JSON: {e}")))
}

/// What wrote `dir`, or why it is not an output crashsweep can draw.
pub fn output_kind(dir: &Path) -> Result<OutputKind, AppError> {
    if !dir.exists() {
        return Err(bad(
            dir,
            "does not exist: give the output directory of a crashsweep run",
        ));
    }
    if !dir.is_dir() {
        return Err(bad(dir, "is not a directory"));
    }
    if dir.join("partial.json").exists() {
        return Err(bad(
            dir,
            "is one shard's partial result: merge the shards (`crashsweep merge`), then plot the \
             merged directory",
        ));
    }
    if dir.join("manifest.json").exists() {
        let manifest = read_manifest(dir)?;
        if manifest.get("command").and_then(|c| c.as_str()) == Some("calibrate") {
            return Ok(OutputKind::Calibration);
        }
        if let Some(method) = manifest.get("method").and_then(|m| m.as_str()) {
            return Ok(OutputKind::Sensitivity(method.to_string()));
        }
        if dir.join("histograms.csv").exists() && dir.join("summary.csv").exists() {
            return Ok(OutputKind::Sweep);
        }
        return Err(bad(
            &dir.join("manifest.json"),
            "is neither a sweep's (histograms.csv and summary.csv beside it) nor a sensitivity \
             study's (a `method` key)",
        ));
    }
    if dir.join("summary.csv").exists() && dir.join("histories").is_dir() {
        return Ok(OutputKind::Cases);
    }
    Err(bad(
        dir,
        "is not an output directory crashsweep wrote (no manifest.json, and no summary.csv with \
         histories/)",
    ))
}
