//! Bad model configs and overrides on the command line: refused with exit 2, naming the file
//! and the key, before anything runs or is written.

use super::cli::*;
use std::path::Path;

#[test]
fn unknown_key_is_rejected_naming_file_and_key() {
    let text = paper_text().replace("[vehicle]\n", "[vehicle]\nmass_lb = 2600.0\n");
    expect_bad_config(
        "unknown",
        &text,
        &[],
        &["bad.toml", "vehicle.mass_lb", "unknown field"],
    );
}

#[test]
fn missing_value_is_rejected_naming_the_key() {
    let text = paper_text().replace("mass_kg = 1200.0", "");
    expect_bad_config(
        "missing",
        &text,
        &[],
        &["bad.toml", "vehicle.mass_kg", "missing"],
    );
}

#[test]
fn negative_mass_is_rejected_naming_the_key() {
    let text = paper_text().replace("mass_kg = 1200.0", "mass_kg = -1200.0");
    expect_bad_config(
        "negative",
        &text,
        &[],
        &["bad.toml", "vehicle.mass_kg", "outside the valid range"],
    );
}

#[test]
fn non_increasing_breakpoints_are_rejected() {
    let text = paper_text().replace(
        "deflection_m = [0.0, 0.10, 0.50, 0.60, 0.70]     # m\nforce_kn = [0.0, 115.0",
        "deflection_m = [0.0, 0.10, 0.50, 0.50, 0.70]     # m\nforce_kn = [0.0, 115.0",
    );
    assert_ne!(text, paper_text());
    expect_bad_config(
        "table",
        &text,
        &[],
        &["bad.toml", "rails.lower.deflection_m", "increasing"],
    );
}

#[test]
fn unknown_case_is_rejected() {
    expect_bad_case(
        "case",
        &paper_text(),
        "7",
        &[],
        &["--case", "unknown case 7", "bad.toml"],
    );
}

#[test]
fn malformed_set_is_rejected() {
    expect_bad_config(
        "set1",
        &paper_text(),
        &["--set", "vehicle.mass_kg"],
        &["--set", "key=value"],
    );
    expect_bad_config(
        "set2",
        &paper_text(),
        &["--set", "vehicle.mass_slugs=80"],
        &["--set", "vehicle.mass_slugs", "unknown key"],
    );
    expect_bad_config(
        "set3",
        &paper_text(),
        &["--set", "vehicle.mass_kg=heavy"],
        &["--set", "vehicle.mass_kg", "not a number"],
    );
    expect_bad_config(
        "set4",
        &paper_text(),
        &["--set", "vehicle.mass_kg=-5"],
        &["vehicle.mass_kg", "outside the valid range"],
    );
}

#[test]
fn bad_occupant_input_is_rejected() {
    let t = paper_text();
    expect_bad_config(
        "occ_mass",
        &t.replace("torso_mass_kg = 46.06", "torso_mass_kg = -46.06"),
        &[],
        &[
            "bad.toml",
            "occupant.torso_mass_kg",
            "outside the valid range",
        ],
    );
    expect_bad_config(
        "occ_len",
        &t.replace("head_length_m = 0.24", "head_length_m = -0.24"),
        &[],
        &[
            "bad.toml",
            "occupant.head_length_m",
            "outside the valid range",
        ],
    );
    expect_bad_config(
        "risk_kind",
        &t.replace("kind = \"weibull\"", "kind = \"gompertz\""),
        &[],
        &["bad.toml", "risks", "gompertz"],
    );
    expect_bad_config(
        "risk_coeff",
        &t.replace("sigma = 0.73998", ""),
        &[],
        &["bad.toml", "risks", "sigma", "missing"],
    );
    expect_bad_config(
        "risk_sigma",
        &t.replace("sigma = 0.73998", "sigma = -0.7"),
        &[],
        &["bad.toml", "risks[0].sigma", "> 0"],
    );
}

fn run_args(args: &[&str]) -> (Option<i32>, String) {
    let o = bin().args(args).output().unwrap();
    (o.status.code(), stderr(&o))
}

/// `run --config CONFIG --case 1 --out OUT EXTRA...`: exit code and stderr.
fn run_case1(config: &str, out: &Path, extra: &[&str]) -> (Option<i32>, String) {
    let o = out.to_str().unwrap();
    let base = ["run", "--config", config, "--case", "1", "--out", o];
    run_args(&[&base[..], extra].concat())
}

#[test]
fn a_bad_set_value_is_reported_as_the_set_not_at_a_line_of_the_config() {
    let dir = scratch("set-type");
    let out = dir.join("out");
    let (code, err) = run_case1(
        "configs/paper.toml",
        &out,
        &["--set", "vehicle.mass_kg=abc"],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--set") && err.contains("vehicle.mass_kg") && err.contains("not a number"),
        "{err}"
    );
    assert!(
        !err.contains("line"),
        "no line number of a re-serialised config: {err}"
    );
    let (code, err) = run_case1(
        "configs/paper.toml",
        &out,
        &["--set", "options.abs_model=true"],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("options.abs_model") && err.contains("not a string"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn huge_values_are_never_echoed_whole() {
    let dir = scratch("huge");
    let text = paper_text().replace(
        "abs_model = \"slip\"",
        &format!("abs_model = \"{}\"", "b".repeat(200_000)),
    );
    let cfg = dir.join("big.toml");
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join("out");
    let (code, err) = run_case1(cfg.to_str().unwrap(), &out, &[]);
    assert_eq!(code, Some(2));
    assert!(err.len() < 2_000, "{} bytes of message", err.len());
    assert!(
        err.contains("options.abs_model") && err.contains("characters)"),
        "{err}"
    );
    let huge = format!("vehicle.mass_kg={}", "9".repeat(100_000));
    let (code, err) = run_case1("configs/paper.toml", &out, &["--set", &huge]);
    assert_eq!(code, Some(2));
    assert!(err.len() < 2_000, "{} bytes of message", err.len());
}

#[test]
fn options_the_backend_cannot_honour_are_refused_not_changed() {
    let dir = scratch("refuse-options");
    let out = dir.join("out");
    let (code, err) = run_case1("configs/paper.toml", &out, &["--steps-per-dispatch", "0"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("--steps-per-dispatch") && err.contains("1..=10000"),
        "{err}"
    );
    let (code, err) = run_case1(
        "configs/paper.toml",
        &out,
        &["--backend", "gpu", "--precision", "f64"],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--precision f64 with --backend gpu"), "{err}");
    let (code, err) = run_args(&["verify", "--n", "10", "--backend", "cpu"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("verify compares the GPU path against the CPU reference"),
        "{err}"
    );
    let (code, err) = run_args(&["verify", "--n", "0"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--n: must be between 1 and 1000000"), "{err}");
    assert!(!out.exists());
}
