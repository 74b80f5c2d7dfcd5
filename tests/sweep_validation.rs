//! Sweep inputs and sizes are checked against their declared ranges before anything is
//! integrated; draws outside a range are rejected and counted, never clipped; a run in which
//! every scenario failed says so with exit code 1.

use crate::common;
use common::{
    edit_file, names_in, run_cli, scratch_dir, short_sweep, sweep_cli, sweep_with_rejected_draws,
};
use std::path::Path;
use std::time::Instant;

/// Run a sweep config text (written into `dir`) and expect exit 2 naming every needle, at
/// once (no scenario integrated) and with nothing written.
fn expect_refused(dir: &Path, text: &str, needles: &[&str]) {
    let config = dir.join("bad.toml");
    std::fs::write(&config, text).unwrap();
    let before = names_in(dir);
    let t = Instant::now();
    let (code, err) = sweep_cli(&config, &dir.join("out"), &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        t.elapsed().as_secs_f64() < 5.0,
        "refused before integrating: {:?}",
        t.elapsed()
    );
    for n in needles {
        assert!(err.contains(n), "message should contain `{n}`: {err}");
    }
    assert_eq!(names_in(dir), before, "nothing written");
}

fn sweep_text(dir: &Path) -> String {
    std::fs::read_to_string(short_sweep(dir, 20_000, "random", "")).unwrap()
}

#[test]
fn an_input_whose_support_leaves_its_keys_range_is_refused_up_front() {
    let dir = scratch_dir("support");
    let text = sweep_text(&dir);
    // The report's case: a uniform mass over -0.05..1500 kg ran 56 s before failing.
    let bad = text.replace(
        "[inputs.mass_kg]\ndist = \"normal\"\nmean = 1250.0\nsd = 80.0\nout_of_range = \"reject\"",
        "[inputs.mass_kg]\ndist = \"uniform\"\nlo = -0.05\nhi = 1500.0",
    );
    assert_ne!(bad, text);
    expect_refused(
        &dir,
        &bad,
        &[
            "inputs.mass_kg",
            "[-0.05, 1500]",
            "vehicle.mass_kg",
            "[300, 5000] kg",
        ],
    );
    // An unbounded distribution on a bounded key needs truncation or an explicit rule.
    let unbounded = text.replace("out_of_range = \"reject\"\n", "");
    expect_refused(
        &dir,
        &unbounded,
        &[
            "inputs.mass_kg",
            "unbounded",
            "truncated_normal",
            "out_of_range = \"reject\"",
        ],
    );
    // Any dotted key, and discrete values, too.
    let scale = text.replace("hi = 1.15", "hi = 11.5");
    expect_refused(&dir, &scale, &["inputs.rails.force_scale", "(0, 10]"]);
    let speed = text.replace("hi = 64.0", "hi = 1000000.0");
    expect_refused(&dir, &speed, &["inputs.impact_speed_kmh", "(0, 200] km/h"]);
    // Integer keys are refused rather than fed a float that fails at run time.
    let grid = format!(
        "{text}\n[inputs.\"upc.grid_points\"]\ndist = \"uniform\"\nlo = 21.0\nhi = 101.0\n"
    );
    expect_refused(&dir, &grid, &["upc.grid_points", "whole numbers"]);
    // A rule tying keys together is found at the ends of the support, naming the input.
    let torso = format!(
        "{text}\n[inputs.\"occupant.torso_length_m\"]\ndist = \"uniform\"\nlo = 0.2\nhi = 0.5\n"
    );
    expect_refused(
        &dir,
        &torso,
        &[
            "inputs.occupant.torso_length_m",
            "at occupant.torso_length_m = 0.2",
            "shoulder_belt_contact_m",
        ],
    );
}

#[test]
fn every_size_has_a_stated_maximum() {
    let dir = scratch_dir("sizes");
    let text = sweep_text(&dir);
    for (from, to, key) in [
        (
            "histogram_bins = 12",
            "histogram_bins = 100000000",
            "sweep.histogram_bins",
        ),
        ("n = 20000", "n = 100000000000", "sweep.n"),
        (
            "batch_size = 0",
            "batch_size = 1000000000",
            "sweep.batch_size",
        ),
    ] {
        let bad = text.replace(from, to);
        assert_ne!(bad, text, "{from}");
        expect_refused(&dir, &bad, &[key, "must be between"]);
    }
    let many: String = (0..10_001).map(|i| format!("{i}.0, ")).collect();
    let bad = text.replace("values = [1, 2, 3, 4, 5, 6]", &format!("values = [{many}]"));
    expect_refused(&dir, &bad, &["inputs.case.values", "at most 10000 values"]);
}

#[test]
fn draws_outside_the_range_are_rejected_counted_and_never_clipped() {
    let dir = scratch_dir("reject");
    // A normal mass wide enough that about 10 % of the draws fall below 300 kg.
    let config = sweep_with_rejected_draws(&dir, 200);
    let out = dir.join("out");
    let (code, err) = sweep_cli(&config, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains("were not integrated (status input_rejected"),
        "{err}"
    );
    let csv = std::fs::read_to_string(out.join("scenarios.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let mass = header.iter().position(|h| *h == "input_mass_kg").unwrap();
    let hic = header.iter().position(|h| *h == "hic15").unwrap();
    let (mut rejected, mut kept) = (0, 0);
    for line in csv.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let m: f64 = cells[mass].parse().unwrap();
        let status = *cells.last().unwrap();
        if !(300.0..=5000.0).contains(&m) {
            assert_eq!(status, "input_rejected", "{line}");
            assert_eq!(cells[hic], "", "a rejected scenario has no values");
            rejected += 1;
        } else {
            assert_ne!(status, "input_rejected", "{line}");
            kept += 1;
        }
    }
    assert!(
        rejected > 5 && kept > 150,
        "{rejected} rejected, {kept} kept"
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["input_rejected"], rejected);
    assert_eq!(manifest["groups"]["all"]["failed_input_rejected"], rejected);
    assert!(manifest["rejected_examples"][0]
        .as_str()
        .unwrap()
        .contains("vehicle.mass_kg"));
    // The mass statistics hold only integrated scenarios: nothing piled up on a bound.
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    let n_all = summary
        .lines()
        .find(|l| l.starts_with("all,hic15,"))
        .unwrap()
        .split(',')
        .nth(3)
        .unwrap()
        .to_string();
    assert_eq!(n_all.parse::<u64>().unwrap(), kept as u64);
}

#[test]
fn implausible_values_are_refused_and_an_all_failed_run_exits_1() {
    let dir = scratch_dir("plausible");
    for (set, key) in [
        (
            "scenario.impact_speed_kmh=1000000",
            "scenario.impact_speed_kmh",
        ),
        ("vehicle.mass_kg=1e-9", "vehicle.mass_kg"),
        (
            "restraints.belt_total_stiffness_npm=1e12",
            "restraints.belt_total_stiffness_npm",
        ),
    ] {
        let out = dir.join("o");
        let (code, err) = run_cli(&[
            "run",
            "--config",
            "configs/paper.toml",
            "--case",
            "1",
            "--out",
            out.to_str().unwrap(),
            "--set",
            set,
        ]);
        assert_eq!(code, Some(2), "{set}: {err}");
        assert!(
            err.contains(key) && err.contains("outside the valid range"),
            "{err}"
        );
        assert!(!out.exists());
    }
    // Every scenario fails its energy check: files are written and flagged, the exit code is 1.
    // (EB cases: their energy residual is never exactly zero.)
    let config = short_sweep(&dir, 12, "random", "");
    edit_file(&config, "values = [1, 2, 3, 4, 5, 6]", "values = [5, 6]");
    edit_file(
        &dir.join("base.toml"),
        "energy_residual_tolerance = 0.005",
        "energy_residual_tolerance = 1e-12",
    );
    let out = dir.join("out");
    let (code, err) = sweep_cli(&config, &out, &[]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("every scenario failed (12 of 12)"), "{err}");
    let csv = std::fs::read_to_string(out.join("scenarios.csv")).unwrap();
    assert_eq!(
        csv.lines()
            .filter(|l| l.ends_with(",energy_residual"))
            .count(),
        12
    );
}

/// What the long fuzz run found (125,000 inputs): a quoted key holding an escaped quote was
/// named by its whole line, and a table that exists only as the parent of a sub-table's header
/// (an unquoted dotted input name) was not named at all for the field it lacks.
#[test]
fn escaped_quotes_and_implicit_parent_tables_are_named_as_the_file_has_them() {
    let dir = scratch_dir("fuzz-found");
    let text = sweep_text(&dir);
    expect_refused(
        &dir,
        &format!("\"odd\\\"key\" = [\"x = y\", true]\n{text}"),
        &["key `\"odd\\\"key\"`: unknown field `odd\"key`"],
    );
    let dotted = text.replace(
        "[inputs.\"rails.force_scale\"]",
        "[inputs.rails.force_scale]",
    );
    assert_ne!(dotted, text);
    expect_refused(
        &dir,
        &dotted,
        &["key `inputs.rails.dist`: missing field `dist`"],
    );
}

/// Also from the long fuzz run: a file that begins with a byte-order mark named a key of its
/// first table without the table.
#[test]
fn a_byte_order_mark_does_not_hide_the_first_table() {
    let dir = scratch_dir("fuzz-bom");
    let text = sweep_text(&dir);
    let sweep_first = format!(
        "\u{feff}[sweep]\nsigma = false\n{}",
        text.replacen("[sweep]\n", "", 1)
    );
    expect_refused(
        &dir,
        &sweep_first,
        &["key `sweep.sigma`: unknown field `sigma`"],
    );
}
