//! Progress advances while scenarios run (per GPU dispatch, every 200 ms on the CPU), with a
//! rate only once there is one; seen through `--progress log`, as a batch log shows it.

use crate::common;
use common::{cli, edit_file, scratch_dir, short_sweep};

/// The `progress:` lines of a sweep: (done, the rest of the line).
fn progress_lines(backend: &str, n: u64) -> Result<Vec<(u64, String)>, String> {
    let dir = scratch_dir(&format!("progress-{backend}"));
    let config = short_sweep(&dir, n, "random", "");
    // On RK4's schedule: slow enough per scenario for several 200 ms reports in a batch of 150
    // on two cores (the adaptive solver finishes them in well under a second).
    edit_file(
        &dir.join("base.toml"),
        "method = \"dp5\"",
        "method = \"rk4\"",
    );
    let o = cli()
        .arg("sweep")
        .arg(&config)
        .arg("--out")
        .arg(dir.join("out"))
        .args([
            "--backend",
            backend,
            "--progress",
            "log",
            "--progress-interval",
            "0.2",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    if !o.status.success() {
        return Err(err);
    }
    Ok(err
        .lines()
        .filter_map(|l| l.strip_prefix("progress: "))
        .map(|l| {
            let done: u64 = l.split('/').next().unwrap().parse().unwrap();
            (done, l.to_string())
        })
        .collect())
}

fn check(lines: &[(u64, String)], n: u64) {
    assert!(lines.len() >= 3, "at least three progress lines: {lines:?}");
    for w in lines.windows(2) {
        assert!(w[1].0 > w[0].0, "progress advances: {lines:?}");
    }
    assert!(lines.iter().all(|(d, _)| *d < n), "{lines:?}");
    // No rate before there is work (and half a second of it); once there is one, it stays.
    let first_rate = lines
        .iter()
        .position(|(_, l)| l.contains(" scenarios/s, ETA "))
        .expect("a rate is shown once there is one");
    for (done, line) in &lines[..first_rate] {
        assert!(line.contains("rate -, ETA -"), "{done}: {line}");
    }
    for (_, line) in &lines[first_rate..] {
        assert!(line.contains(" scenarios/s, ETA "), "{line}");
    }
}

#[test]
fn cpu_progress_advances_within_a_batch() {
    // 150 scenarios are one batch of the CPU path (the old code reported only between 4,096-
    // scenario chunks: nothing until the end).
    let lines = progress_lines("cpu", 150).unwrap();
    check(&lines, 150);
}

#[test]
fn gpu_progress_advances_per_dispatch() {
    match progress_lines("gpu", 1200) {
        Ok(lines) => check(&lines, 1200),
        Err(err) => {
            if std::env::var("CRASHSWEEP_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("CRASHSWEEP_REQUIRE_GPU=1 but the GPU sweep failed: {err}");
            }
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "SKIP gpu_progress_advances_per_dispatch: {err}"
            );
        }
    }
}

/// A Sobol study's progress counts the runs folded into the estimators with those evaluated:
/// the bootstrap's folding once took minutes after the bar reached its end. The count rises to
/// the total, then the last stage is named.
#[test]
fn sensitivity_progress_counts_the_estimators_work() {
    let dir = scratch_dir("progress-sobol");
    let config = dir.join("c.toml");
    std::fs::write(
        &config,
        "[sensitivity]\nseed = 5\nmethod = \"sobol\"\nmodel = \"ishigami\"\nn = 16384\n\
         resamples = 1000\n",
    )
    .unwrap();
    let o = cli()
        .arg("sensitivity")
        .arg(&config)
        .arg("--out")
        .arg(dir.join("out"))
        .args(["--progress", "log", "--progress-interval", "0.05"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter_map(|l| l.strip_prefix("progress: "))
        .collect();
    let (last, counts) = lines.split_last().expect("progress lines");
    assert!(
        last.contains("81920 runs evaluated; computing the estimates"),
        "{err}"
    );
    assert!(counts.len() >= 2, "{err}");
    let mut before = 0;
    for l in counts {
        assert!(
            l.contains("/81920 runs, evaluated and folded into the estimates"),
            "{l}"
        );
        let done: u64 = l.split('/').next().unwrap().parse().unwrap();
        assert!(done > before && done < 81920, "{err}");
        before = done;
    }
}
