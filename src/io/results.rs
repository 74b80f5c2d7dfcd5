//! Result files of single scenarios (`paper`, `run`): `summary.csv` and `histories/caseN.csv`.

use super::csv::{fmt_cell, fmt_f32, fmt_f64, CsvDoc};
use super::output_dir::OutputDir;
use crate::catalogue::history::{History, HISTORY_COLUMNS};
use crate::catalogue::status_text;
use crate::catalogue::Column;
use crate::cpu::Precision;
use crate::error::AppError;
use crate::model::Outputs;

/// One integrated case, ready to write.
pub struct CaseResult {
    pub case_id: u32,
    pub name: String,
    pub outputs: Outputs,
    pub history: History,
}

pub fn summary_csv(columns: &[Column], results: &[CaseResult]) -> String {
    let mut header = vec!["case", "name"];
    header.extend(columns.iter().map(|m| m.name.as_str()));
    header.push("status");
    let mut doc = CsvDoc::new(&header);
    for r in results {
        let mut cells = vec![r.case_id.to_string(), r.name.to_string()];
        cells.extend(columns.iter().map(|m| fmt_cell(m.unit, m.get(&r.outputs))));
        cells.push(status_text(&r.outputs));
        doc.row(cells);
    }
    doc.finish()
}

pub fn history_csv(h: &History) -> String {
    let names: Vec<&str> = HISTORY_COLUMNS.iter().map(|c| c.0).collect();
    let mut doc = CsvDoc::new(&names);
    for row in &h.rows {
        // t_s is a whole number of ticks of the f32 `tick_s` on every path: an f32 grid value,
        // written as one (-1.5, not -1.4999999621068127).
        let t = fmt_f32(row[0] as f32);
        match h.precision {
            Precision::F64 => {
                doc.row(std::iter::once(t).chain(row[1..].iter().map(|v| fmt_f64(*v))))
            }
            Precision::F32 => {
                doc.row(std::iter::once(t).chain(row[1..].iter().map(|v| fmt_f32(*v as f32))))
            }
        }
    }
    doc.finish()
}

/// Write `summary.csv` and one history per case into the (staging) directory.
pub fn write_case_results(
    dir: &OutputDir,
    columns: &[Column],
    results: &[CaseResult],
) -> Result<(), AppError> {
    for r in results {
        dir.write(
            &format!("histories/case{}.csv", r.case_id),
            &history_csv(&r.history),
        )?;
    }
    dir.write("summary.csv", &summary_csv(columns, results))
}
