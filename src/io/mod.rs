//! Input and output: configs, CSV files, output directories, console reports.

pub mod config;
pub mod csv;
pub mod error;
pub mod output_dir;
pub mod paper_table;
pub mod progress;
pub mod ranges;
pub mod results;
pub mod signals;
pub mod sweep_files;
pub mod sweep_job;

/// A long user-given text cut for an error message: its start, its end and its length.
pub fn excerpt(s: &str, max_chars: usize) -> String {
    let n = s.chars().count();
    if n <= max_chars {
        return s.to_string();
    }
    let head: String = s.chars().take(max_chars / 2).collect();
    let tail: String = s.chars().skip(n - max_chars / 4).collect();
    format!("{head}…{tail} ({n} characters)")
}
