//! Progress of long runs: a bar on a terminal, log lines otherwise (batch logs, CI), with an
//! honest rate (scenarios done over the time they took) and no ETA before there is a rate.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// `--progress`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ProgressMode {
    /// A bar on a terminal, log lines when stderr is not one.
    #[default]
    Auto,
    /// A bar (drawn only on a terminal).
    Bar,
    /// A line on stderr every --progress-interval seconds.
    Log,
    /// Nothing until the final line.
    Off,
}

/// The bar shows only for runs longer than this.
const BAR_DELAY: Duration = Duration::from_secs(1);
/// No rate (and so no ETA) is claimed before this much time and some work.
const RATE_AFTER: Duration = Duration::from_millis(500);
/// No ETA before this share of the work is done: the first scenarios pay for start-up (the
/// GPU's shader compile, the first batch filling), so an early rate predicts nothing (a
/// 32-second run once began with `ETA 3 h 58 min`).
const ETA_AFTER_FRACTION: f64 = 0.05;

pub struct Progress {
    total: u64,
    /// Scenarios (runs) evaluated.
    evaluated: f64,
    /// Runs folded into the estimators, for a run whose estimators take time of their own
    /// (`counting_estimators`): the position is then the mean of the two counts, so the bar
    /// does not stand at its end while the bootstrap folds the last chunk.
    folded: Option<f64>,
    /// What the count counts.
    label: &'static str,
    t0: Instant,
    mode: ProgressMode,
    interval: Duration,
    last_log: Option<Instant>,
    bar: Option<ProgressBar>,
    bar_shown: bool,
}

fn rate(done: f64, elapsed: Duration) -> Option<f64> {
    (done > 0.0 && elapsed >= RATE_AFTER).then(|| done / elapsed.as_secs_f64())
}

/// `1 h 02 min`, `3 min 05 s`, `42 s`.
pub fn fmt_duration(s: f64) -> String {
    if s < 59.95 {
        return format!("{:.1} s", s.max(0.0));
    }
    let s = s.round() as u64;
    if s >= 3600 {
        format!("{} h {:02} min", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{} min {:02} s", s / 60, s % 60)
    } else {
        format!("{s} s")
    }
}

/// `rate 250.1 scenarios/s, ETA 35 s`, or `rate -, ETA -` before there is a rate, and no ETA
/// before `ETA_AFTER_FRACTION` of the work.
fn rate_eta(done: f64, total: u64, elapsed: Duration) -> String {
    match rate(done, elapsed) {
        Some(r) if done >= ETA_AFTER_FRACTION * total as f64 => format!(
            "{r:.1} scenarios/s, ETA {}",
            fmt_duration((total as f64 - done).max(0.0) / r)
        ),
        Some(r) => format!("{r:.1} scenarios/s, ETA -"),
        None => "rate -, ETA -".into(),
    }
}

/// The bar's look: `label` after the count, then the rate and ETA.
fn bar_style(label: &str) -> ProgressStyle {
    ProgressStyle::with_template(&format!("{{bar:40}} {{pos}}/{{len}} {label}  {{rate_eta}}"))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .with_key(
            "rate_eta",
            |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = w.write_str(&rate_eta(s.pos() as f64, s.len().unwrap_or(0), s.elapsed()));
            },
        )
}

impl Progress {
    /// `interval`: between log lines (the bar redraws itself).
    pub fn new(mode: ProgressMode, total: u64, interval: Duration) -> Self {
        let mode = match mode {
            ProgressMode::Auto if std::io::stderr().is_terminal() => ProgressMode::Bar,
            ProgressMode::Auto => ProgressMode::Log,
            m => m,
        };
        let label = "scenarios";
        let bar = (mode == ProgressMode::Bar).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
            bar.set_style(bar_style(label));
            bar
        });
        Self {
            total,
            evaluated: 0.0,
            folded: None,
            label,
            t0: Instant::now(),
            mode,
            interval,
            last_log: None,
            bar,
            bar_shown: false,
        }
    }

    /// Count the runs folded into the estimators as well as those evaluated (`folded`).
    pub fn counting_estimators(mut self) -> Self {
        self.folded = Some(0.0);
        self.label = "runs, evaluated and folded into the estimates";
        if let Some(bar) = &self.bar {
            bar.set_style(bar_style(self.label));
        }
        self
    }

    /// `done` scenarios evaluated (fractional: GPU scenarios advance together) out of the
    /// total.
    pub fn update(&mut self, done: f64) {
        self.evaluated = done;
        self.show();
    }

    /// `done` runs folded into the estimators (with `counting_estimators`).
    pub fn folded(&mut self, done: f64) {
        self.folded = Some(done);
        self.show();
    }

    /// The count shown: the evaluated runs, or with the estimators counted the mean of the
    /// evaluated and the folded ones.
    fn position(&self) -> f64 {
        match self.folded {
            Some(folded) => (self.evaluated + folded) / 2.0,
            None => self.evaluated,
        }
    }

    fn show(&mut self) {
        let done = self.position();
        let elapsed = self.t0.elapsed();
        match self.mode {
            ProgressMode::Bar => {
                if let Some(bar) = &self.bar {
                    if !self.bar_shown && elapsed > BAR_DELAY {
                        bar.set_draw_target(ProgressDrawTarget::stderr());
                        self.bar_shown = true;
                    }
                    bar.set_position(done.floor() as u64);
                }
            }
            ProgressMode::Log => {
                let due = match self.last_log {
                    None => elapsed >= self.interval,
                    Some(t) => t.elapsed() >= self.interval,
                };
                if due && (done as u64) < self.total {
                    self.last_log = Some(Instant::now());
                    eprintln!(
                        "progress: {}/{} {} ({:.1} %), {}",
                        done.floor() as u64,
                        self.total,
                        self.label,
                        100.0 * done / self.total.max(1) as f64,
                        rate_eta(done, self.total, elapsed)
                    );
                }
            }
            ProgressMode::Auto | ProgressMode::Off => {}
        }
    }

    /// Say what runs after the scenarios (the estimators' last work), where the bar or the log
    /// would otherwise stand still.
    pub fn stage(&mut self, what: &str) {
        match self.mode {
            ProgressMode::Bar => {
                if let Some(bar) = &self.bar {
                    bar.set_message(what.to_string());
                    if self.bar_shown {
                        bar.println(format!("progress: {what}"));
                    }
                }
            }
            ProgressMode::Log => eprintln!("progress: {what}"),
            ProgressMode::Auto | ProgressMode::Off => {}
        }
    }

    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }

    pub fn elapsed_s(&self) -> f64 {
        self.t0.elapsed().as_secs_f64()
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimators_work_counts_once_asked_for() {
        let mut sweep = Progress::new(ProgressMode::Off, 100, Duration::from_secs(1));
        sweep.update(100.0);
        assert_eq!(sweep.position(), 100.0);
        let mut study =
            Progress::new(ProgressMode::Off, 100, Duration::from_secs(1)).counting_estimators();
        study.update(100.0);
        // Every run evaluated, none folded yet: half the work (the bar once stood at its end
        // here for minutes while the bootstrap folded).
        assert_eq!(study.position(), 50.0);
        study.folded(60.0);
        assert_eq!(study.position(), 80.0);
        study.folded(100.0);
        assert_eq!(study.position(), 100.0);
    }

    #[test]
    fn no_rate_or_eta_before_there_is_work_and_time() {
        assert_eq!(rate_eta(0.0, 100, Duration::from_secs(10)), "rate -, ETA -");
        assert_eq!(
            rate_eta(5.0, 100, Duration::from_millis(10)),
            "rate -, ETA -"
        );
        assert_eq!(
            rate_eta(50.0, 100, Duration::from_secs(10)),
            "5.0 scenarios/s, ETA 10.0 s"
        );
        // Start-up: a rate, but no ETA from 0.02 % of the work.
        assert_eq!(
            rate_eta(2.0, 10_000, Duration::from_secs(10)),
            "0.2 scenarios/s, ETA -"
        );
        assert_eq!(fmt_duration(3725.0), "1 h 02 min");
        assert_eq!(fmt_duration(185.0), "3 min 05 s");
    }
}
