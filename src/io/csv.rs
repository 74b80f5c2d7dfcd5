//! CSV writing: RFC 4180 quoting, numbers with 7 significant digits, empty cells for missing.

use crate::metrics::Value;
use std::fmt::Write;

/// A number rounded to 7 significant digits, shortest form (`0.3`, not `0.30000001192092896`).
pub fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "NaN".into()
        } else if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        };
    }
    let rounded: f64 = format!("{v:.6e}").parse().expect("formatted float parses");
    let mag = rounded.abs();
    if mag != 0.0 && !(1e-4..1e15).contains(&mag) {
        format!("{rounded:e}")
    } else {
        format!("{rounded}")
    }
}

pub fn fmt_value(v: Value) -> String {
    match v {
        Value::Num(x) => fmt_num(x),
        Value::Flag(b) => b.to_string(),
        Value::Missing => String::new(),
    }
}

/// Quote a text cell if it needs it.
pub fn fmt_text(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Builds a CSV document in memory (files are written whole, atomically, by `output_dir`).
#[derive(Default)]
pub struct CsvDoc {
    pub text: String,
}

impl CsvDoc {
    pub fn new(header: &[&str]) -> Self {
        let mut d = Self::default();
        d.row(header.iter().map(|h| fmt_text(h)));
        d
    }
    pub fn row<I: IntoIterator<Item = String>>(&mut self, cells: I) {
        let mut first = true;
        for c in cells {
            if !first {
                self.text.push(',');
            }
            first = false;
            let _ = write!(self.text, "{c}");
        }
        self.text.push('\n');
    }
}
