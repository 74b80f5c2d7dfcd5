//! A measured curve (a test's deceleration pulse, a dummy's head rotation) as a user hands it
//! in: a CSV file of `t_s, value` rows at any sampling, checked whole before anything runs,
//! and resampled onto the 10 kHz grid ISO/TS 18571 rates on (`stats::iso18571`).

use crate::error::InputError;
use std::path::Path;

/// The sampling interval ISO/TS 18571 asks for: 10 kHz.
pub const ISO_DT_S: f64 = 1e-4;

/// A curve read from a file: strictly increasing times and finite values.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub source: String,
    pub t_s: Vec<f64>,
    pub value: Vec<f64>,
}

impl Curve {
    /// Read `path`: a header line, then rows `t_s, value` (further columns are refused).
    /// Refused, naming the file and line: a missing or unreadable file, a row that is not two
    /// numbers, a non-finite value, a time not after the one before (unsorted or repeated),
    /// fewer than two rows.
    pub fn read(path: &Path) -> Result<Curve, InputError> {
        let source = path.display().to_string();
        let text = crate::error::read_text(path)
            .map_err(|e| InputError::new(&source, "", format!("cannot read the curve: {e}")))?;
        Self::parse(&source, &text)
    }

    /// `read` of a file's text.
    pub fn parse(source: &str, text: &str) -> Result<Curve, InputError> {
        let at =
            |line: usize, msg: String| InputError::new(source, "", format!("line {line}: {msg}"));
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let Some((_, header)) = lines.next() else {
            return Err(InputError::new(
                source,
                "",
                "empty: expected a header `t_s,value` and rows",
            ));
        };
        if header.split(',').count() != 2 {
            return Err(at(
                1,
                "the header must name two columns, `t_s,value`".into(),
            ));
        }
        let (mut t_s, mut value) = (Vec::new(), Vec::new());
        for (i, line) in lines {
            let n = i + 1;
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let [t, v] = cells[..] else {
                return Err(at(
                    n,
                    format!("{} cells, expected two: t_s, value", cells.len()),
                ));
            };
            let num = |s: &str, what: &str| -> Result<f64, InputError> {
                let x: f64 = s.parse().map_err(|_| {
                    at(
                        n,
                        format!("{what} `{}` is not a number", crate::error::excerpt(s, 40)),
                    )
                })?;
                if x.is_finite() {
                    Ok(x)
                } else {
                    Err(at(n, format!("{what} {x} is not finite")))
                }
            };
            let (t, v) = (num(t, "time")?, num(v, "value")?);
            if let Some(&before) = t_s.last() {
                if t <= before {
                    return Err(at(
                        n,
                        format!(
                            "time {t} s is not after the row before's {before} s (times must \
                             increase strictly: unsorted or repeated)"
                        ),
                    ));
                }
            }
            t_s.push(t);
            value.push(v);
        }
        if t_s.len() < 2 {
            return Err(InputError::new(
                source,
                "",
                format!("{} rows: a curve needs at least two", t_s.len()),
            ));
        }
        Ok(Curve {
            source: source.to_string(),
            t_s,
            value,
        })
    }

    /// The curve linearly interpolated at `t0_s, t0_s + dt_s, …` up to `t1_s` (inclusive to
    /// rounding): the window must lie inside the curve's times, else refused naming both.
    pub fn resample(&self, t0_s: f64, t1_s: f64, dt_s: f64) -> Result<Vec<f64>, InputError> {
        let (first, last) = (self.t_s[0], self.t_s[self.t_s.len() - 1]);
        let inside = t0_s.is_finite() && t1_s.is_finite() && t0_s >= first && t1_s <= last;
        if t1_s <= t0_s || !inside {
            return Err(InputError::new(
                &self.source,
                "",
                format!(
                    "the window {t0_s} s to {t1_s} s is not inside the curve's {first} s to \
                     {last} s"
                ),
            ));
        }
        let n = ((t1_s - t0_s) / dt_s + 1e-9).floor() as usize + 1;
        let mut out = Vec::with_capacity(n);
        let mut k = 0;
        for i in 0..n {
            let t = (t0_s + i as f64 * dt_s).min(last);
            while k + 2 < self.t_s.len() && self.t_s[k + 1] < t {
                k += 1;
            }
            let (ta, tb) = (self.t_s[k], self.t_s[k + 1]);
            let s = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
            out.push(self.value[k] + s * (self.value[k + 1] - self.value[k]));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_curve_is_read_and_resampled_linearly() {
        let c = Curve::parse("pulse.csv", "t_s,value\n0,0\n0.001,10\n\n0.003,30\n").unwrap();
        let r = c.resample(0.0, 0.003, ISO_DT_S).unwrap();
        assert_eq!(r.len(), 31);
        assert!(
            (r[5] - 5.0).abs() < 1e-12 && (r[20] - 20.0).abs() < 1e-9,
            "{r:?}"
        );
        assert_eq!(r[30], 30.0);
    }

    #[test]
    fn bad_curves_are_refused_naming_file_and_line() {
        let bad = [
            ("", "empty"),
            ("t_s,value\n0,1\n", "1 rows"),
            ("t_s,value,x\n0,1\n", "line 1"),
            ("t_s,value\n0,1\n0.1,2,3\n", "line 3: 3 cells"),
            ("t_s,value\n0,1\nx,2\n", "line 3: time `x`"),
            (
                "t_s,value\n0,1\n0.1,inf\n",
                "line 3: value inf is not finite",
            ),
            (
                "t_s,value\n0,1\n0.2,2\n0.1,3\n",
                "line 4: time 0.1 s is not after",
            ),
            ("t_s,value\n0,1\n0.1,2\n0.1,3\n", "unsorted or repeated"),
        ];
        for (text, says) in bad {
            let e = Curve::parse("test.csv", text).unwrap_err().to_string();
            assert!(
                e.starts_with("test.csv: ") && e.contains(says),
                "{text:?}: {e}"
            );
        }
        let c = Curve::parse("test.csv", "t_s,value\n0,1\n0.1,2\n").unwrap();
        let e = c.resample(0.0, 0.2, ISO_DT_S).unwrap_err().to_string();
        assert!(e.contains("not inside the curve's 0 s to 0.1 s"), "{e}");
        assert!(Curve::read(Path::new("/nonexistent/curve.csv")).is_err());
    }
}
