//! Sensitivity configs that must be refused before anything runs, naming the key, with
//! nothing written.

use super::sensitivity::{write, CASE, CRASH_HEAD, SPEED};
use crate::common::{names_in, run_cli, scratch_dir, short_base};

/// Expect exit 2, every needle in the message, and nothing written.
fn expect_refused(name: &str, text: &str, needles: &[&str]) {
    let dir = scratch_dir(&format!("sens-bad-{name}"));
    short_base(&dir);
    let cfg = write(&dir, "bad.toml", text);
    let out = dir.join("out");
    let (code, err) = run_cli(&[
        "sensitivity",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{name}: {err}");
    for n in needles {
        assert!(err.contains(n), "{name}: `{n}` not in: {err}");
    }
    assert!(!out.exists(), "{name}: wrote {}", out.display());
    assert_eq!(names_in(&dir), vec!["bad.toml", "base.toml"], "{name}");
}

#[test]
fn bad_configs_are_refused_naming_the_key_and_nothing_is_written() {
    let sobol = format!("{CRASH_HEAD}method = \"sobol\"\nn = 64\n");
    expect_refused(
        "method",
        &format!("{CRASH_HEAD}method = \"fast\"\n{CASE}{SPEED}"),
        &["sensitivity.method", "fast", "sobol, morris, grid"],
    );
    expect_refused("d0", &format!("{sobol}{CASE}"), &["inputs", "D = 0"]);
    expect_refused(
        "n",
        &format!("{CRASH_HEAD}method = \"sobol\"\nn = 1000\n{CASE}{SPEED}"),
        &["sensitivity.n", "power of two", "1000"],
    );
    expect_refused(
        "second-order",
        &format!("{CRASH_HEAD}method = \"sobol\"\nn = 64\nsecond_order = true\n{CASE}{SPEED}"),
        &["sensitivity.second_order", "D = 1"],
    );
    expect_refused(
        "grid-empty",
        &format!(
            "{CRASH_HEAD}method = \"grid\"\n[grid.mass_kg]\nlo = 1000.0\nhi = 1400.0\npoints = 0\n"
        ),
        &["grid.mass_kg.points", "at least one point"],
    );
    expect_refused(
        "grid-values",
        &format!("{CRASH_HEAD}method = \"grid\"\n[grid.mass_kg]\nvalues = []\n"),
        &["grid.mass_kg.values"],
    );
    expect_refused(
        "unknown-input",
        &format!(
            "{sobol}{CASE}[inputs.\"rails.no_such_key\"]\ndist = \"uniform\"\nlo = 0.9\nhi = 1.1\n"
        ),
        &["inputs.rails.no_such_key", "unknown parameter"],
    );
    expect_refused(
        "other-method-key",
        &format!("{sobol}trajectories = 10\n{CASE}{SPEED}"),
        &["sensitivity.trajectories", "morris"],
    );
    expect_refused(
        "no-case",
        &format!("{sobol}{SPEED}"),
        &["sensitivity.by_case", "[inputs.case]"],
    );
    expect_refused(
        "range",
        &format!("{sobol}{CASE}[inputs.mass_kg]\ndist = \"uniform\"\nlo = 100.0\nhi = 1400.0\n"),
        &["inputs.mass_kg", "valid range"],
    );
    expect_refused(
        "duplicate-case",
        &format!("{sobol}by_case = true\ncases = [2, 2]\n{SPEED}"),
        &["sensitivity.cases", "case 2 is listed twice"],
    );
    expect_refused(
        "one-resample",
        &format!("{sobol}resamples = 1\n{CASE}{SPEED}"),
        &["sensitivity.resamples", "at least two"],
    );
    expect_refused(
        "analytic-with-base",
        "[sensitivity]\nbase = \"base.toml\"\nseed = 1\nmethod = \"sobol\"\nmodel = \"ishigami\"\nn = 64\n",
        &["sensitivity.base", "ishigami"],
    );
    expect_refused(
        "grid-by-case",
        &format!(
            "{CRASH_HEAD}method = \"grid\"\nby_case = true\n[grid.mass_kg]\nvalues = [1200.0]\n"
        ),
        &["sensitivity.by_case", "grid"],
    );
    expect_refused(
        "unknown-key",
        &format!("{sobol}resample = 10\n{CASE}{SPEED}"),
        &["resample"],
    );
}

#[test]
fn more_shards_than_blocks_are_refused_before_anything_runs() {
    let dir = scratch_dir("sens-shard-count");
    let cfg = write(
        &dir,
        "c.toml",
        "[sensitivity]\nseed = 1\nmethod = \"sobol\"\nmodel = \"ishigami\"\nn = 128\n",
    );
    let out = dir.join("out");
    let (code, err) = run_cli(&[
        "sensitivity",
        cfg.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--shard",
        "2/3",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("at most 2 shards"), "{err}");
    assert!(!out.exists());
}
