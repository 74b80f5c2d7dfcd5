//! `crashsweep calibrate`: known parameters recovered from targets the model made itself (and
//! a curve it drew), the same files from two runs with one seed, calibrated.toml reproducing
//! the fit through `paper`, candidates that break a table's rule refused and counted, and every
//! refusal of a bad config or curve file before anything is written.

use super::common::*;
use crashsweep::config::load_config;
use crashsweep::cpu::Precision;
use std::path::{Path, PathBuf};

/// The truth the recovery test hides: four parameters of four kinds (a scalar key, a first-class
/// input, a list element and a list's scale factor).
const TRUTH: [(&str, &str, f64); 4] = [
    ("bumper.damping_nspm", "bumper.damping_nspm", 26_000.0),
    (
        "belt_total_stiffness_npm",
        "restraints.belt_total_stiffness_npm",
        88_000.0,
    ),
    ("rails.lower.force_kn[2]", "", 185.0),
    ("rails.upper.force_kn", "", 1.12),
];

/// The short base with the truth set, for the targets.
fn truth_config(dir: &Path) -> crashsweep::config::LoadedConfig {
    let sets = vec![
        "bumper.damping_nspm=26000.0".to_string(),
        "restraints.belt_total_stiffness_npm=88000.0".to_string(),
        "rails.lower.force_kn=[0.0, 115.0, 185.0, 215.0, 700.0]".to_string(),
        format!(
            "rails.upper.force_kn=[0.0, {}, {}, {}, {}]",
            85.0 * 1.12,
            130.0 * 1.12,
            160.0 * 1.12,
            500.0 * 1.12
        ),
    ];
    load_config(&dir.join("base.toml"), &sets).unwrap()
}

/// A calibration of the short base to figures (and a curve) of the truth.
fn recovery_config(dir: &Path) -> PathBuf {
    short_base(dir);
    let truth = truth_config(dir);
    let (c1, c4) = (
        run(&truth, 1, Precision::F64),
        run(&truth, 4, Precision::F64),
    );
    // The truth's deceleration pulse of case 1, as a "measured" curve at 10 kHz.
    let history = crashsweep::cpu::run_with_history(&truth.resolve(1).unwrap(), Precision::F64).1;
    let mut csv = String::from("t_s,decel_g\n");
    for r in history
        .rows
        .iter()
        .filter(|r| r[0] >= -0.01 && r[0] <= 0.13)
    {
        csv.push_str(&format!("{},{}\n", r[0], r[3]));
    }
    std::fs::write(dir.join("pulse.csv"), csv).unwrap();
    let target = |metric: &str, case: u32, v: f64| {
        format!(
            "[[targets]]\nkind = \"scalar\"\nmetric = \"{metric}\"\ncase = {case}\nvalue = {v}\n\
             rel_tol = 0.001\n\n"
        )
    };
    let mut text = String::from(
        "[calibration]\nbase = \"base.toml\"\nseed = 5\nbudget = 900\nglobal = 64\n\
         restarts = 2\nprofile_points = 7\nbackend = \"cpu\"\n\n\
         [parameters.\"bumper.damping_nspm\"]\nlo = 12000.0\nhi = 40000.0\nscale = \"log\"\n\n\
         [parameters.belt_total_stiffness_npm]\nlo = 60000.0\nhi = 130000.0\n\n\
         [parameters.\"rails.lower.force_kn[2]\"]\nlo = 130.0\nhi = 210.0\n\n\
         [parameters.\"rails.upper.force_kn\"]\nlo = 0.8\nhi = 1.4\n\n",
    );
    for (metric, id, o) in [
        ("energy_bumper_j", 4, &c4),
        ("peak_decel_g", 4, &c4),
        ("peak_lap_belt_n", 1, &c1),
        ("max_pelvis_disp_m", 1, &c1),
        ("peak_rail_upper_force_kn", 1, &c1),
        ("peak_rail_lower_force_kn", 1, &c1),
        ("energy_rail_upper_j", 1, &c1),
        ("energy_rail_lower_j", 1, &c1),
    ] {
        text.push_str(&target(metric, id, num(o, metric)));
    }
    // A late peak of a case without a curve, weighed as nearly nothing: fit.csv must still hold
    // what `paper` gives for it (a recorded run samples peaks at the output ticks too).
    text.push_str(&target("max_pitch_deg", 4, num(&c4, "max_pitch_deg")));
    text.push_str("weight = 0.0001\n\n");
    text.push_str(
        "[[targets]]\nkind = \"curve\"\nname = \"pulse\"\nfile = \"pulse.csv\"\n\
         channel = \"decel_g\"\ncase = 1\nwindow_s = [0.0, 0.12]\nrating = \"iso18571\"\n",
    );
    let path = dir.join("calibrate.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn calibrate(config: &Path, out: &Path, extra: &[&str]) -> (Option<i32>, String) {
    let mut args = vec![
        "calibrate",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    run_cli(&args)
}

/// The rows of a CSV file as maps from header to cell.
fn rows(path: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            header
                .iter()
                .zip(l.split(','))
                .map(|(h, v)| (h.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

#[test]
fn known_parameters_are_recovered_and_the_fit_reproduces() {
    let dir = scratch_dir("calibrate-recover");
    let config = recovery_config(&dir);
    let out = dir.join("out");
    let (code, err) = calibrate(&config, &out, &["--plot"]);
    assert_eq!(code, Some(0), "{err}");
    // Every parameter within 1 % of the truth.
    let id = rows(&out.join("identifiability.csv"));
    for (name, _, truth) in TRUTH {
        let row = id.iter().find(|r| r["parameter"] == name).unwrap();
        let got: f64 = row["calibrated_value"].parse().unwrap();
        println!("{name}: {got} (truth {truth})");
        assert!(
            ((got - truth) / truth).abs() < 0.01,
            "{name}: {got} against the truth {truth}\n{err}"
        );
    }
    // The model's own curve rates near 1 at the fit.
    let fit = rows(&out.join("fit.csv"));
    let pulse = fit.iter().find(|r| r["target"] == "pulse").unwrap();
    let rating: f64 = pulse["calibrated_value"].parse().unwrap();
    assert!(rating > 0.99, "ISO/TS 18571 rating {rating} at the fit");
    // calibrated.toml runs the fit: paper's summary.csv holds fit.csv's values, digit for digit.
    let paper = dir.join("paper");
    let toml = out.join("calibrated.toml");
    let (code, err) = run_cli(&[
        "paper",
        "--config",
        toml.to_str().unwrap(),
        "--out",
        paper.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let summary = rows(&paper.join("summary.csv"));
    for r in fit.iter().filter(|r| r["kind"] == "scalar") {
        let (metric, case) = r["target"].rsplit_once("_case").unwrap();
        let row = summary.iter().find(|s| s["case"] == case).unwrap();
        assert_eq!(row[metric], r["calibrated_value"], "{}", r["target"]);
    }
    // Two runs with one seed: the same files, byte for byte.
    let again = dir.join("again");
    let (code, err) = calibrate(&config, &again, &[]);
    assert_eq!(code, Some(0), "{err}");
    assert_same_csv(&out, &again, "two calibrations with one seed");
    assert_eq!(
        std::fs::read(out.join("calibrated.toml")).unwrap(),
        std::fs::read(again.join("calibrated.toml")).unwrap(),
        "calibrated.toml"
    );
    // --plot drew the search, the residuals, the profiles and the curve.
    let plots = names_in(&out.join("plots"));
    for f in [
        "calibration_progress.svg",
        "calibration_residuals.svg",
        "calibration_profiles.svg",
        "calibration_curve_pulse.svg",
        "report.html",
    ] {
        assert!(plots.contains(&f.to_string()), "{f} in {plots:?}");
    }
    // The report leads with the answer: the objective reached, the targets met, what is
    // pinned; its tables carry a unit column (the pulse a rating, `-`).
    let report = std::fs::read_to_string(out.join("plots/report.html")).unwrap();
    let answers = &report[report
        .find("The fit reaches an objective of")
        .expect("the fit")..];
    assert!(
        answers.contains("Targets within one tolerance:"),
        "{answers}"
    );
    assert!(
        answers.contains("What the targets pin: pinned ("),
        "{answers}"
    );
    assert_eq!(
        report.matches("<th>unit</th>").count(),
        2,
        "fit and identifiability"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn candidates_that_break_a_table_rule_are_refused_and_counted() {
    let dir = scratch_dir("calibrate-rule");
    short_base(&dir);
    // The upper rail's third breakpoint ranging past the fourth (160 kN): the breakpoints must
    // still increase, so those candidates are refused, scored and counted, never integrated.
    let config = dir.join("c.toml");
    std::fs::write(
        &config,
        "[calibration]\nbase = \"base.toml\"\nseed = 2\nbudget = 40\nglobal = 16\n\
         profile_points = 0\nbackend = \"cpu\"\n\n\
         [parameters.\"rails.upper.deflection_m[2]\"]\nlo = 0.2\nhi = 0.7\n\n\
         [[targets]]\nkind = \"scalar\"\nmetric = \"peak_decel_g\"\ncase = 1\nvalue = 31.0\n\
         abs_tol = 0.5\n",
    )
    .unwrap();
    let out = dir.join("out");
    let (code, err) = calibrate(&config, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    let candidates = rows(&out.join("candidates.csv"));
    let rejected: Vec<_> = candidates
        .iter()
        .filter(|r| r["status"] == "rejected_case1")
        .collect();
    assert!(!rejected.is_empty(), "no candidate broke the rule");
    for r in &rejected {
        let v: f64 = r["rails.upper.deflection_m[2]"].parse().unwrap();
        assert!(v >= 0.6, "{v} m was refused");
        assert_eq!(r["objective"], "1000000000.0");
    }
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["failed"], rejected.len());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A valid calibration config's text, for the refusals to break one key of.
const GOOD: &str = "[calibration]\nbase = \"base.toml\"\nseed = 1\nbudget = 40\nglobal = 8\n\n\
    [parameters.\"rails.force_scale\"]\nlo = 0.8\nhi = 1.2\n\n\
    [[targets]]\nkind = \"scalar\"\nmetric = \"peak_decel_g\"\ncase = 1\nvalue = 31.0\n\
    rel_tol = 0.02\n\n\
    [[targets]]\nkind = \"curve\"\nfile = \"pulse.csv\"\nchannel = \"decel_g\"\ncase = 1\n\
    window_s = [0.0, 0.1]\nrating = \"iso18571\"\n";

const PULSE: &str = "t_s,decel_g\n-0.01,0.0\n0.05,20.0\n0.12,0.0\n";

#[test]
fn bad_configs_and_curve_files_are_refused_before_anything_runs() {
    let dir = scratch_dir("calibrate-refusals");
    short_base(&dir);
    // (what is changed, from, to, what the message must name)
    let cases: &[(&str, &str, &str, &str)] = &[
        ("unknown key", "seed = 1", "seed = 1\nbudgett = 3", "budgett"),
        ("unknown parameter", "\"rails.force_scale\"]", "\"rails.force_scalar\"]", "parameters.\"rails.force_scalar\""),
        ("bounds outside the range", "lo = 0.8\nhi = 1.2", "lo = 0.8\nhi = 12.0", "parameters.\"rails.force_scale\""),
        ("lo not below hi", "lo = 0.8\nhi = 1.2", "lo = 1.2\nhi = 0.8", "parameters.\"rails.force_scale\""),
        ("log scale through zero", "\"rails.force_scale\"]\nlo = 0.8\nhi = 1.2", "\"upc.pitch_ref_deg\"]\nlo = -6.0\nhi = 0.0\nscale = \"log\"", "parameters.\"upc.pitch_ref_deg\".scale"),
        ("an integer key", "\"rails.force_scale\"]\nlo = 0.8\nhi = 1.2", "\"schedule.max_attempts\"]\nlo = 1000.0\nhi = 2000.0", "parameters.\"schedule.max_attempts\""),
        ("an element past the list", "\"rails.force_scale\"]", "\"rails.upper.force_kn[5]\"]", "parameters.\"rails.upper.force_kn[5]\""),
        ("a factor out of the elements' range", "\"rails.force_scale\"]\nlo = 0.8\nhi = 1.2", "\"rails.upper.force_kn\"]\nlo = 0.8\nhi = 5000.0", "parameters.\"rails.upper.force_kn\""),
        ("one key twice", "[[targets]]\nkind = \"scalar\"", "[parameters.\"vehicle.mass_kg\"]\nlo = 1000.0\nhi = 1400.0\n\n[parameters.mass_kg]\nlo = 1000.0\nhi = 1400.0\n\n[[targets]]\nkind = \"scalar\"", "parameters.\"vehicle.mass_kg\""),
        ("the mass with the inertia it scales", "[[targets]]\nkind = \"scalar\"", "[parameters.\"vehicle.iyy_kgm2\"]\nlo = 1200.0\nhi = 1800.0\n\n[parameters.mass_kg]\nlo = 1000.0\nhi = 1400.0\n\n[[targets]]\nkind = \"scalar\"", "parameters.\"vehicle.iyy_kgm2\""),
        ("an element by a second name", "\"rails.force_scale\"]", "\"rails.upper.force_kn[02]\"]", "parameters.\"rails.upper.force_kn[02]\""),
        ("budget below one generation", "budget = 40", "budget = 9", "calibration.budget"),
        ("unknown metric", "metric = \"peak_decel_g\"", "metric = \"peak_decel\"", "targets[0].metric"),
        ("unknown case", "case = 1\nvalue", "case = 9\nvalue", "targets[0].case"),
        ("a boolean on a number", "kind = \"scalar\"\nmetric = \"peak_decel_g\"\ncase = 1\nvalue = 31.0\nrel_tol = 0.02", "kind = \"boolean\"\nmetric = \"peak_decel_g\"\ncase = 1\nvalue = true", "targets[0].metric"),
        ("a scalar on a flag", "metric = \"peak_decel_g\"", "metric = \"rear_wheel_lifted\"", "targets[0].metric"),
        ("two tolerances", "rel_tol = 0.02", "rel_tol = 0.02\nabs_tol = 1.0", "targets[0].rel_tol"),
        ("a zero weight", "rel_tol = 0.02", "rel_tol = 0.02\nweight = 0.0", "targets[0].weight"),
        ("unknown channel", "channel = \"decel_g\"", "channel = \"decel\"", "targets[1].channel"),
        ("window outside the run", "window_s = [0.0, 0.1]", "window_s = [0.0, 0.5]", "targets[1].window_s"),
        ("a window to the run's last instant", "window_s = [0.0, 0.1]", "window_s = [0.0, 0.3]", "targets[1].window_s"),
        ("a missing curve file", "file = \"pulse.csv\"", "file = \"nothing.csv\"", "nothing.csv"),
        ("a curve too short for its window", "window_s = [0.0, 0.1]", "window_s = [0.0, 0.2]", "pulse.csv"),
        ("a duplicate name", "kind = \"curve\"", "kind = \"curve\"\nname = \"peak_decel_g_case1\"", "targets[1].name"),
    ];
    let check = |what: &str, text: &str, pulse: &str, named: &str| {
        std::fs::write(dir.join("c.toml"), text).unwrap();
        std::fs::write(dir.join("pulse.csv"), pulse).unwrap();
        let out = dir.join("out");
        let (code, err) = calibrate(&dir.join("c.toml"), &out, &[]);
        assert_eq!(code, Some(2), "{what}: {err}");
        assert!(
            err.contains("c.toml") || err.contains("pulse.csv"),
            "{what}: names no file: {err}"
        );
        assert!(
            err.contains(named),
            "{what}: does not name `{named}`: {err}"
        );
        assert!(!out.exists(), "{what}: wrote {}", out.display());
    };
    for (what, from, to, named) in cases {
        assert!(GOOD.contains(from), "{what}: `{from}` not in the config");
        check(what, &GOOD.replacen(from, to, 1), PULSE, named);
    }
    // Bad curve files: unsorted, repeated times, non-finite values, a third column.
    for (what, pulse) in [
        (
            "unsorted times",
            "t_s,decel_g\n-0.01,0.0\n0.12,0.0\n0.05,20.0\n",
        ),
        (
            "a repeated time",
            "t_s,decel_g\n-0.01,0.0\n0.05,20.0\n0.05,21.0\n0.12,0.0\n",
        ),
        (
            "a non-finite value",
            "t_s,decel_g\n-0.01,0.0\n0.05,nan\n0.12,0.0\n",
        ),
        (
            "three columns",
            "t_s,decel_g,x\n-0.01,0.0,1\n0.05,20.0,1\n0.12,0.0,1\n",
        ),
    ] {
        check(what, GOOD, pulse, "pulse.csv");
    }
    // The good config runs.
    std::fs::write(dir.join("c.toml"), GOOD).unwrap();
    std::fs::write(dir.join("pulse.csv"), PULSE).unwrap();
    let (code, err) = calibrate(&dir.join("c.toml"), &dir.join("out"), &["--backend", "cpu"]);
    assert_eq!(code, Some(0), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_parameters_seen_only_as_a_ratio_show_up_as_traded() {
    // A deceleration pulse sees the rails' force and the mass only as their ratio (the body's
    // equation of motion is m ẍ = −F): the fit must say so, not pick one pair as "the" answer.
    let dir = scratch_dir("calibrate-ratio");
    short_base(&dir);
    let config = dir.join("c.toml");
    std::fs::write(
        &config,
        "[calibration]\nbase = \"base.toml\"\nseed = 3\nbudget = 300\nglobal = 32\n\
         restarts = 0\nprofile_points = 5\nbackend = \"cpu\"\n\n\
         [parameters.\"rails.force_scale\"]\nlo = 0.8\nhi = 1.3\n\n\
         [parameters.mass_kg]\nlo = 1000.0\nhi = 1500.0\n\n\
         [[targets]]\nkind = \"scalar\"\nmetric = \"peak_decel_g\"\ncase = 1\nvalue = 33.0\n\
         rel_tol = 0.002\n",
    )
    .unwrap();
    let out = dir.join("out");
    let (code, err) = calibrate(&config, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    for r in rows(&out.join("identifiability.csv")) {
        let corr: f64 = r["correlation"].parse().unwrap();
        println!("{}: {} r = {corr}", r["parameter"], r["verdict"]);
        assert_eq!(r["verdict"], "traded", "{r:?}");
        assert!(corr > 0.9, "{r:?}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
