//! What every job shares: how it shows its progress, what it reports to the command line when
//! it is done, and the warning about scenarios refused before they were integrated.

use std::path::PathBuf;

/// How a job shows its progress.
#[derive(Debug, Clone, Copy)]
pub struct ProgressOptions {
    pub mode: crate::io::progress::ProgressMode,
    pub interval: std::time::Duration,
}

/// What a finished job (sweep, sensitivity study, merge) reports to the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct JobOutcome {
    pub path: PathBuf,
    /// What `scenarios` and `failed` count: "scenario", or a design's unit ("base row", ...).
    pub unit: &'static str,
    pub scenarios: u64,
    pub failed: u64,
}

impl JobOutcome {
    /// Every scenario (unit) failed: the files are written and flagged, but the run did not work.
    pub fn all_failed(&self) -> bool {
        self.scenarios > 0 && self.failed == self.scenarios
    }
}

/// Warn about scenarios drawn outside their inputs' valid ranges (not integrated).
pub fn report_rejected(rejected: u64, examples: &[String]) {
    if rejected > 0 {
        eprintln!(
            "warning: {rejected} scenario(s) drawn outside their inputs' valid ranges were not \
             integrated (status input_rejected, counted as failed); first: {}",
            examples.first().map(String::as_str).unwrap_or("")
        );
    }
}
