//! The command line end to end: outputs of `paper` and `run`, and bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub(crate) fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_crashsweep"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

pub(crate) fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crashsweep-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub(crate) fn paper_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper.toml"))
        .unwrap()
}

pub(crate) fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).to_string()
}

/// Run `run --case N` on a config text; expect exit 2, a message with every `needles`, no output.
pub(crate) fn expect_bad_config(name: &str, text: &str, extra: &[&str], needles: &[&str]) {
    expect_bad_case(name, text, "1", extra, needles)
}

pub(crate) fn expect_bad_case(
    name: &str,
    text: &str,
    case: &str,
    extra: &[&str],
    needles: &[&str],
) {
    let dir = scratch(name);
    let cfg = dir.join("bad.toml");
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join("out");
    let o = bin()
        .args([
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--case",
            case,
            "--out",
            out.to_str().unwrap(),
        ])
        .args(extra)
        .output()
        .unwrap();
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{name}: exit code, stderr: {msg}");
    for n in needles {
        assert!(
            msg.contains(n),
            "{name}: message should contain `{n}`: {msg}"
        );
    }
    assert!(!out.exists(), "{name}: nothing written");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(
        leftovers.len(),
        1,
        "{name}: no staging directory left behind: {leftovers:?}"
    );
}

#[test]
fn run_writes_summary_and_history_and_never_overwrites_without_force() {
    let dir = scratch("run");
    let out = dir.join("res");
    let args = |force: bool| {
        let mut a = vec![
            "run".to_string(),
            "--config".into(),
            "configs/paper.toml".into(),
            "--case".into(),
            "4".into(),
            "--set".into(),
            "scenario.impact_speed_kmh=50".into(),
            "--out".into(),
            out.to_str().unwrap().into(),
        ];
        if force {
            a.push("--force".into());
        }
        a
    };
    let o = bin().args(args(false)).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let lines: Vec<&str> = summary.lines().collect();
    assert_eq!(lines.len(), 2);
    let header: Vec<&str> = lines[0].split(',').collect();
    let row: Vec<&str> = lines[1].split(',').collect();
    let col = |n: &str| {
        row[header
            .iter()
            .position(|h| *h == n)
            .unwrap_or_else(|| panic!("column {n}"))]
    };
    assert!((col("impact_speed_kmh").parse::<f64>().unwrap() - 50.0).abs() < 1e-3);
    assert_eq!(col("case"), "4");
    assert!(out.join("histories/case4.csv").exists());

    // A second run without --force refuses and leaves the first result alone.
    std::fs::write(out.join("marker"), "first").unwrap();
    let o = bin().args(args(false)).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(out.join("marker")).unwrap(),
        "first"
    );
    // With --force it is replaced whole.
    let o = bin().args(args(true)).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!out.join("marker").exists());
    assert!(out.join("summary.csv").exists());
}

#[test]
fn paper_writes_six_histories_and_the_summary_columns() {
    let dir = scratch("paper");
    let out = dir.join("paper");
    let o = bin()
        .args(["paper", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("paper") && table.contains("EB + ABS + UPC"),
        "{table}"
    );
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let mut lines = summary.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for required in [
        "case",
        "v0_kmh",
        "impact_speed_kmh",
        "pitch_at_impact_deg",
        "max_deformation_m",
        "peak_decel_g",
        "t_zero_velocity_s",
        "bumper_bottom_time_s",
        "front_wheels_reached_barrier",
        "rear_wheel_lifted",
        "max_pitch_deg",
        "min_pitch_deg",
        "peak_pitch_acc_degps2",
        "rebound_speed_mps",
        "energy_initial_j",
        "energy_rails_j",
        "energy_bumper_j",
        "energy_brakes_j",
        "energy_residual_frac",
        "max_pelvis_disp_m",
        "peak_pelvis_decel_g",
        "max_chest_angle_deg",
        "peak_chest_acc_degps2",
        "min_chest_acc_degps2",
        "max_head_angle_deg",
        "peak_head_acc_radps2",
        "peak_head_omega_radps",
        "peak_head_accel_g",
        "hic15",
        "bric",
        "chest_clip3ms_g",
        "asi",
        "p_head_ais3_hic",
        "p_head_ais3_bric",
        "p_concussion_rotational",
        "exceeds_hic15_700",
        "exceeds_head_acc_9400",
        "exceeds_chest_clip_60g",
        "exceeds_asi_1",
    ] {
        assert!(header.contains(&required), "summary.csv lacks {required}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6);
    let bottom = header
        .iter()
        .position(|h| *h == "bumper_bottom_time_s")
        .unwrap();
    let lifted = header
        .iter()
        .position(|h| *h == "rear_wheel_lifted")
        .unwrap();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len());
        assert_eq!(
            r[bottom].is_empty(),
            i < 3,
            "bumper time empty without the bumper"
        );
        assert!(r[lifted] == "true" || r[lifted] == "false");
    }
    for case in 1..=6 {
        let h = std::fs::read_to_string(out.join(format!("histories/case{case}.csv"))).unwrap();
        let mut hl = h.lines();
        let cols = hl.next().unwrap();
        assert!(cols.starts_with("t_s,x_m,"));
        for c in [
            "pelvis_disp_m",
            "pelvis_decel_g",
            "chest_angle_deg",
            "chest_acc_degps2",
            "head_angle_deg",
            "head_acc_degps2",
        ] {
            assert!(cols.split(',').any(|h| h == c), "history lacks {c}");
        }
        let times: Vec<f64> = hl
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect();
        // 2 kHz from t0 = -1.5 s to t_end = 1.5 s.
        assert_eq!(times.len(), 6001);
        assert!((times[0] + 1.5).abs() < 1e-9 && (times[6000] - 1.5).abs() < 1e-6);
        assert!(times
            .windows(2)
            .all(|w| ((w[1] - w[0]) - 5e-4).abs() < 1e-6));
    }
}

#[test]
fn job_array_errors_name_the_variables_and_arrays_may_start_at_1() {
    use crashsweep::jobs::sweep::shard_from_env;
    let env = |vars: &'static [(&'static str, &'static str)]| {
        move |k: &str| {
            vars.iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    };
    // sbatch --array=1-16: task ids 1..16 are shards 0..15.
    let slurm = env(&[
        ("SLURM_ARRAY_TASK_ID", "16"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "16"),
    ]);
    let s = shard_from_env(None, &slurm).unwrap();
    assert_eq!((s.index, s.count), (15, 16));
    let bad = env(&[
        ("SLURM_ARRAY_TASK_ID", "16"),
        ("SLURM_ARRAY_TASK_COUNT", "16"),
    ]);
    let e = shard_from_env(None, &bad).unwrap_err().to_string();
    assert!(
        e.contains("SLURM_ARRAY_TASK_ID=16") && e.contains("SLURM_ARRAY_TASK_COUNT=16"),
        "{e}"
    );
    assert!(
        !e.contains("--shard `"),
        "speaks of the variables, not of --shard: {e}"
    );
    let junk = env(&[
        ("SLURM_ARRAY_TASK_ID", "x"),
        ("SLURM_ARRAY_TASK_COUNT", "4"),
    ]);
    let e = shard_from_env(None, &junk).unwrap_err().to_string();
    assert!(
        e.contains("SLURM_ARRAY_TASK_ID=x: not a whole number"),
        "{e}"
    );
    let k8s = env(&[("JOB_COMPLETION_INDEX", "3"), ("CRASHSWEEP_SHARDS", "3")]);
    let e = shard_from_env(None, &k8s).unwrap_err().to_string();
    assert!(
        e.contains("JOB_COMPLETION_INDEX=3 with CRASHSWEEP_SHARDS=3"),
        "{e}"
    );
    let e = shard_from_env(Some("3/3"), &k8s).unwrap_err().to_string();
    assert!(e.starts_with("--shard"), "{e}");
}

#[test]
fn a_verify_failure_names_the_tolerance_and_the_scenario() {
    use crashsweep::stats::agreement::compare;
    let cfg = paper_config();
    let cols = cfg.columns();
    let reference: Vec<crashsweep::model::Outputs> = (0..4)
        .map(|_| crashsweep::model::Outputs {
            hic15: 500.0,
            ..bytemuck::Zeroable::zeroed()
        })
        .collect();
    let mut other = reference.clone();
    other[2].hic15 = 520.0;
    let report = compare(&cols, &reference, &other);
    assert!(!report.ok());
    let lines = report.failures(&|i| format!("inputs of {i}"));
    assert_eq!(lines.len(), 1, "{lines:?}");
    let l = &lines[0];
    assert!(
        l.starts_with("hic15:")
            && l.contains("exceeds the tolerance 5.0e-3")
            && l.contains("worst: scenario 2 (inputs of 2)")
            && l.contains("reference 500, compared 520"),
        "{l}"
    );
    // A status that differs is named with the scenario, in words.
    let mut other = reference.clone();
    other[3].status = crashsweep::model::outputs::STATUS_V0_NOT_CONVERGED;
    let lines = compare(&cols, &reference, &other).failures(&|i| format!("inputs of {i}"));
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("statuses differ in 1 of 4")
                && l.contains(
                    "first: scenario 3 (inputs of 3): reference ok, compared v0_not_converged"
                )),
        "{lines:?}"
    );
}

pub(crate) fn paper_config() -> crashsweep::config::LoadedConfig {
    crashsweep::config::load_config(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/paper.toml"),
        &[],
    )
    .unwrap()
}

#[test]
fn every_flag_of_every_command_has_a_description() {
    for cmd in ["paper", "run", "sweep", "merge", "verify", "devices"] {
        let o = bin().args([cmd, "-h"]).output().unwrap();
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        let mut flags = 0;
        for line in text.lines().filter(|l| l.trim_start().starts_with('-')) {
            flags += 1;
            // `  --flag <VALUE>  Description`: two spaces part the flag from its description.
            let described = line
                .trim()
                .split_once("  ")
                .is_some_and(|(_, d)| !d.trim().is_empty());
            assert!(described, "{cmd}: `{}` has no description", line.trim());
        }
        assert!(flags >= 1, "{cmd}: {text}");
    }
}

#[test]
fn mesas_runtime_dir_warning_is_kept_off_the_terminal() {
    let child = bin()
        .arg("devices")
        .env_remove("XDG_RUNTIME_DIR")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success());
    let err = stderr(&o);
    assert!(!err.contains("XDG_RUNTIME_DIR"), "{err}");
    let private = std::env::temp_dir().join(format!("crashsweep-runtime-{pid}"));
    assert!(!private.exists(), "{} left behind", private.display());
}

#[test]
fn a_risk_or_limit_named_like_a_metric_is_refused() {
    // Regression: a risk named `hic15` made risk.csv report the mean HIC (111.6) as a
    // probability, since risks, limits and metrics were looked up by name in one namespace.
    let text = paper_text().replace("name = \"p_head_ais3_hic\"", "name = \"hic15\"");
    expect_bad_config(
        "risk-hic15",
        &text,
        &[],
        &["risks[0].name", "`hic15` is the name of a summary metric"],
    );
    let text = paper_text().replace("name = \"exceeds_asi_1\"", "name = \"p_head_ais3_bric\"");
    expect_bad_config(
        "limit-risk",
        &text,
        &[],
        &["limits[3].name", "also a risk curve's name"],
    );
}

#[test]
fn risk_csv_takes_each_risk_by_its_slot_not_its_name() {
    use crashsweep::io::sweep_files::risk_csv;
    use crashsweep::stats::SweepAgg;
    let cfg = paper_config();
    let cols = cfg.columns();
    let mut agg = SweepAgg::new(&cols);
    let mut o: crashsweep::model::Outputs = bytemuck::Zeroable::zeroed();
    o.hic15 = 111.6;
    o.risk = [0.25, 0.5, 0.75, 0.0];
    agg.add(&cols, &o, 1);
    // Rename the risk columns after aggregation: the lookup must not depend on names.
    agg.continuous = agg
        .continuous
        .iter()
        .map(|n| n.replace("p_head_ais3_hic", "hic15"))
        .collect();
    let csv = risk_csv(&agg, &cfg);
    let row = csv
        .lines()
        .find(|l| l.starts_with("all,p_head_ais3_hic,hic15,1,"))
        .unwrap_or_else(|| panic!("{csv}"));
    let mean_risk: f64 = row.split(',').nth(4).unwrap().parse().unwrap();
    assert_eq!(mean_risk, 0.25, "{row}");
}

#[test]
fn a_backend_failure_exits_1_with_its_reason_and_leaves_nothing() {
    let dir = scratch("backend-error");
    let out = dir.join("out");
    // No Metal on this platform: the GPU path cannot open.
    let o = bin()
        .args(["paper", "--backend", "gpu", "--out", out.to_str().unwrap()])
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("no GPU adapter"), "{err}");
    assert!(!out.exists());
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert!(
        left.is_empty(),
        "no staging directory or lock left: {left:?}"
    );
}
