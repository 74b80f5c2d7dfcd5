//! Shared helpers of the integration tests.
#![allow(dead_code)]

use crashsweep::catalogue::value;
use crashsweep::config::{load_config, LoadedConfig};
use crashsweep::cpu::{self, Precision};
use crashsweep::model::Outputs;
use std::path::{Path, PathBuf};

pub fn paper_config(sets: &[&str]) -> LoadedConfig {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_config(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("configs/paper.toml")
            .as_path(),
        &sets,
    )
    .expect("paper config loads")
}

pub fn run(cfg: &LoadedConfig, case: u32, precision: Precision) -> Outputs {
    cpu::run_scenario(&cfg.resolve(case).expect("case resolves"), precision)
}

/// All six cases, in parallel.
pub fn run_six(cfg: &LoadedConfig, precision: Precision) -> Vec<Outputs> {
    let params: Vec<_> = (1..=6).map(|c| cfg.resolve(c).unwrap()).collect();
    cpu::run_batch(&params, precision)
}

pub fn num(o: &Outputs, name: &str) -> f64 {
    value(o, name)
        .and_then(|v| v.num())
        .unwrap_or_else(|| panic!("{name} is missing"))
}

/// Relative difference with an absolute floor for values near zero.
pub fn rel_diff(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(floor)
}

/// The paper config cut to a short run (0.2 s pre-crash, to 0.3 s), as `DIR/base.toml`.
pub fn short_base(dir: &Path) {
    let paper =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper.toml"))
            .unwrap();
    let base = paper
        .replace("t0_s = -1.5 ", "t0_s = -0.2 ")
        .replace("t_end_s = 1.5 ", "t_end_s = 0.3 ");
    assert_ne!(base, paper);
    std::fs::write(dir.join("base.toml"), base).unwrap();
}

/// A crash-model Sobol design over a short run (`short_base`) of 2 inputs, the case fixed: the
/// mass normal and wide, its draws outside the valid range rejected, so some runs fail.
pub fn sensitivity_with_rejected_runs(dir: &Path, n: u64) -> PathBuf {
    short_base(dir);
    let path = dir.join("crash.toml");
    std::fs::write(
        &path,
        format!(
            r#"[sensitivity]
base = "base.toml"
seed = 21
method = "sobol"
n = {n}
resamples = 100
backend = "cpu"
design_csv = true

[inputs.case]
dist = "fixed"
value = 4

[inputs.impact_speed_kmh]
dist = "uniform"
lo = 40.0
hi = 64.0

[inputs.mass_kg]
dist = "normal"
mean = 1000.0
sd = 550.0
out_of_range = "reject"
"#
        ),
    )
    .unwrap();
    path
}

/// A sweep over a short run (0.2 s pre-crash, to 0.3 s) so tests integrate hundreds of scenarios.
pub fn short_sweep(dir: &Path, n: u64, plan: &str, extra: &str) -> PathBuf {
    short_base(dir);
    let text = format!(
        r#"[sweep]
base = "base.toml"
n = {n}
seed = 99
plan = "{plan}"
backend = "cpu"
batch_size = 0
scenarios_csv = true
histogram_bins = 12

[inputs.case]
dist = "discrete"
values = [1, 2, 3, 4, 5, 6]

[inputs.impact_speed_kmh]
dist = "uniform"
lo = 40.0
hi = 64.0

[inputs.mass_kg]
dist = "normal"
mean = 1250.0
sd = 80.0
out_of_range = "reject"

[inputs."rails.force_scale"]
dist = "triangular"
lo = 0.85
mode = 1.0
hi = 1.15
{extra}"#
    );
    let path = dir.join("sweep.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The crashsweep binary, run from the repository root.
pub fn cli() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_crashsweep"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// A fresh scratch directory for one test.
pub fn scratch_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crashsweep-t-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run the binary to completion: exit code and stderr.
pub fn run_cli(args: &[&str]) -> (Option<i32>, String) {
    let o = cli().args(args).output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// The names in `dir` (sorted), hidden ones included.
pub fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

/// Wait (at most `secs`) until `cond` holds.
pub fn wait_for(secs: f64, mut cond: impl FnMut() -> bool) -> bool {
    let t = std::time::Instant::now();
    while t.elapsed().as_secs_f64() < secs {
        if cond() {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    cond()
}

/// `short_sweep` with a normal mass wide enough (mean 1000 kg, sd 550 kg, rejected outside its
/// range) that about 10 % of the draws fall below 300 kg and are rejected.
pub fn sweep_with_rejected_draws(dir: &Path, n: u64) -> PathBuf {
    let config = short_sweep(dir, n, "random", "");
    edit_file(
        &config,
        "mean = 1250.0\nsd = 80.0",
        "mean = 1000.0\nsd = 550.0",
    );
    config
}

/// Replace `from` by `to` in a file (which must contain it).
pub fn edit_file(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{}: no `{from}`", path.display());
    std::fs::write(path, text.replace(from, to)).unwrap();
}

/// `crashsweep sweep CONFIG --out OUT EXTRA...` to completion: exit code and stderr.
pub fn sweep_cli(config: &Path, out: &Path, extra: &[&str]) -> (Option<i32>, String) {
    let mut args = vec![
        "sweep",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    run_cli(&args)
}

/// The CSV files of a directory by name (not the manifest, which records the run's own
/// timing).
pub fn files_of(dir: &Path) -> std::collections::BTreeMap<String, String> {
    names_in(dir)
        .into_iter()
        .filter(|n| n.ends_with(".csv"))
        .map(|n| {
            let text = std::fs::read_to_string(dir.join(&n)).unwrap();
            (n, text)
        })
        .collect()
}

/// The CSV files of two result directories are the same, byte for byte.
pub fn assert_same_csv(a: &Path, b: &Path, what: &str) {
    let (fa, fb) = (files_of(a), files_of(b));
    assert!(!fa.is_empty(), "{what}: no CSV in {}", a.display());
    assert_eq!(
        fa.keys().collect::<Vec<_>>(),
        fb.keys().collect::<Vec<_>>(),
        "{what}"
    );
    for (name, text) in &fa {
        assert!(*text == fb[name], "{what}: {name} differs");
    }
}

/// Held by the tests that must not overlap: the resume test that kills a sweep at moments
/// measured against a reference run of it (a load that comes and goes between the reference
/// and the killed runs moves those moments), and the Python package's pytest suite, which keeps
/// both cores busy for minutes.
pub static TIMED: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Take `TIMED` (a test that panicked while holding it leaves it usable).
pub fn timed() -> std::sync::MutexGuard<'static, ()> {
    TIMED.lock().unwrap_or_else(|e| e.into_inner())
}
