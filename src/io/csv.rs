//! CSV writing: RFC 4180 quoting (the `csv` crate), numbers that every reader types correctly
//! and that read back exactly, empty cells for missing or non-finite values.
//!
//! - A float is always written as a float (`1.0`, `1.0e20`, never `1`), so DuckDB's and pandas'
//!   type detection give DOUBLE, not BIGINT.
//! - f64 values (statistics, f64 histories) use the shortest decimal that reads back as the same
//!   f64; f32 values (every per-scenario output: the engine's outputs are f32 on every path) the
//!   shortest that reads back as the same f32.
//! - Non-finite values (a failed scenario's NaN) are empty cells: `inf` or `NaN` in a numeric
//!   column turns it into text in DuckDB's detection.

use crate::catalogue::{Unit, Value};

/// Rust's shortest round-trip form (`{:?}`: `0.1`, `1.0`, `1e20`), with `.0` before a bare
/// exponent so that no reader can take it for an integer.
fn float_text(shortest: String) -> String {
    match shortest.find('e') {
        Some(e) if !shortest[..e].contains('.') => {
            format!("{}.0{}", &shortest[..e], &shortest[e..])
        }
        _ => shortest,
    }
}

/// An f64 as the shortest decimal that reads back as the same f64; empty when not finite.
pub fn fmt_f64(v: f64) -> String {
    if v.is_finite() {
        float_text(format!("{v:?}"))
    } else {
        String::new()
    }
}

/// An f32 as the shortest decimal that reads back as the same f32; empty when not finite.
pub fn fmt_f32(v: f32) -> String {
    if v.is_finite() {
        float_text(format!("{v:?}"))
    } else {
        String::new()
    }
}

/// A per-scenario value: metrics are f32 results (see `metrics::Column::get`).
/// A metric's cell: counts as whole numbers (exact to 2^53), the rest as `fmt_value`.
pub fn fmt_cell(unit: Unit, v: Value) -> String {
    match (unit, v) {
        (Unit::Count, Value::Num(x)) if x.is_finite() => format!("{}", x as u64),
        _ => fmt_value(v),
    }
}

pub fn fmt_value(v: Value) -> String {
    match v {
        Value::Num(x) => fmt_f32(x as f32),
        Value::Flag(b) => b.to_string(),
        Value::Missing => String::new(),
    }
}

/// A CSV document built in memory (files are written whole, atomically, by `output_dir`):
/// the `csv` crate quotes what needs it (RFC 4180).
pub struct CsvDoc {
    out: csv::Writer<Vec<u8>>,
}

impl CsvDoc {
    pub fn new(header: &[&str]) -> Self {
        let mut d = Self {
            out: csv::WriterBuilder::new().from_writer(Vec::new()),
        };
        d.row(header.iter().map(|h| h.to_string()));
        d
    }

    pub fn row<I: IntoIterator<Item = String>>(&mut self, cells: I) {
        // Writing into a Vec cannot fail.
        self.out.write_record(cells).expect("CSV into memory");
    }

    pub fn finish(self) -> String {
        let bytes = self.out.into_inner().expect("CSV into memory");
        String::from_utf8(bytes).expect("CSV of UTF-8 cells")
    }

    /// The text so far and its count of `rows`, as a checkpoint keeps them.
    pub fn state(&mut self, rows: u64) -> DocState {
        self.out.flush().expect("CSV into memory");
        DocState {
            text: String::from_utf8(self.out.get_ref().clone()).expect("CSV of UTF-8 cells"),
            rows,
        }
    }
}

/// An in-memory CSV document's rows so far, as a checkpoint keeps them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DocState {
    pub text: String,
    pub rows: u64,
}

impl DocState {
    /// The document to go on from, and its count of rows.
    pub fn into_doc(self) -> (CsvDoc, u64) {
        let out = csv::WriterBuilder::new().from_writer(self.text.into_bytes());
        (CsvDoc { out }, self.rows)
    }
}

/// A streamed file's length once what was written to it is on disk (the caller flushed its
/// writers): what a checkpoint records of it.
pub fn synced_len(f: &std::fs::File) -> std::io::Result<u64> {
    f.sync_data()?;
    Ok(f.metadata()?.len())
}

/// A streamed file of a resumed run, cut back to the length its checkpoint recorded (rows
/// written after the checkpoint are written again) and continued from there.
pub fn continue_streamed(
    path: &std::path::Path,
    len: u64,
) -> std::io::Result<std::io::BufWriter<std::fs::File>> {
    use std::io::Seek;
    let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
    let have = f.metadata()?.len();
    if have < len {
        return Err(std::io::Error::other(format!(
            "{}: {have} bytes, shorter than the {len} its checkpoint recorded",
            path.display()
        )));
    }
    f.set_len(len)?;
    f.seek(std::io::SeekFrom::End(0))?;
    Ok(std::io::BufWriter::new(f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_floats_and_read_back_exactly() {
        assert_eq!(fmt_f64(1.0), "1.0");
        assert_eq!(fmt_f64(0.1), "0.1");
        assert_eq!(fmt_f64(1e20), "1.0e20");
        assert_eq!(fmt_f64(-2.5e-7), "-2.5e-7");
        assert_eq!(fmt_f32(0.1), "0.1");
        assert_eq!(fmt_f32(16_777_216.0), "16777216.0");
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(fmt_f64(v), "");
            assert_eq!(fmt_f32(v as f32), "");
        }
        let mut x = 0.123_456_789_012_345_67_f64;
        for _ in 0..200 {
            x = x * 7.3 + 1e-3;
            x = x.fract() * 10f64.powi((x * 1e6) as i32 % 40 - 20);
            let s = fmt_f64(x);
            assert!(s.contains('.'), "{s}");
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
            let y = x as f32;
            assert_eq!(fmt_f32(y).parse::<f32>().unwrap().to_bits(), y.to_bits());
        }
    }
}
