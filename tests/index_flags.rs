//! sobol.csv's and morris.csv's `flag` column: recomputed here from design.csv by the rule the
//! docs state (an output varying in fewer than 1 % of the runs or fewer than 30 is
//! `rare_output`; an interval half-width over 0.1 or an index outside [−0.1, 1.1] is
//! `unreliable`), on a crash-model design that has both kinds; the column is the last and the
//! others are what they were; the rules are configurable and checked.

use crate::common;
use crate::sensitivity::{f, read_csv, sensitivity, write, CASE, CRASH_HEAD, SPEED};
use common::{run_cli, scratch_dir, short_base};
use std::collections::BTreeMap;

/// Runs of `column` in `rows` that differ from the more frequent of its two extremes.
fn varying(rows: &[&BTreeMap<String, String>], column: &str) -> (usize, usize) {
    let values: Vec<f64> = rows
        .iter()
        .filter_map(|r| r[column].parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .collect();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo == hi {
        return (0, values.len());
    }
    let at = |x: f64| values.iter().filter(|&&v| v == x).count();
    (values.len() - at(lo).max(at(hi)), values.len())
}

#[test]
fn sobol_flags_follow_the_stated_rule_on_a_crash_design() {
    let dir = scratch_dir("flags-sobol");
    short_base(&dir);
    let cfg = write(
        &dir,
        "s.toml",
        &format!(
            "{CRASH_HEAD}method = \"sobol\"\nn = 32\nresamples = 50\nbackend = \"cpu\"\n\
             design_csv = true\n{SPEED}{CASE}\
             [inputs.mass_kg]\ndist = \"uniform\"\nlo = 1200.0\nhi = 1700.0\n"
        ),
    );
    let out = dir.join("out");
    sensitivity(&cfg, &out, &["--precision", "f32"]);
    let text = std::fs::read_to_string(out.join("sobol.csv")).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        "group,output,parameter,S1,S1_conf,ST,ST_conf,n_effective,flag",
        "the flag is a new last column"
    );
    let design = read_csv(&out.join("design.csv"));
    let kept: Vec<_> = design.iter().filter(|r| r["status"] == "ok").collect();
    assert_eq!(kept.len(), design.len(), "no run failed in this design");
    let mut seen = BTreeMap::new();
    for r in read_csv(&out.join("sobol.csv")) {
        let (vary, runs) = varying(&kept, &r["output"]);
        let rare = vary < 30 || (vary as f64) < 0.01 * runs as f64;
        let bad = |k: &str| {
            let (x, half) = (f(&r, k), f(&r, &format!("{k}_conf")));
            !(x.is_finite() && half.is_finite()) || half > 0.1 || !(-0.1..=1.1).contains(&x)
        };
        let want = if rare {
            "rare_output"
        } else if bad("S1") || bad("ST") {
            "unreliable"
        } else {
            "ok"
        };
        assert_eq!(
            r["flag"], want,
            "{} × {}: {vary} of {runs} runs vary",
            r["output"], r["parameter"]
        );
        *seen.entry(want).or_insert(0) += 1;
    }
    assert!(
        seen.contains_key("rare_output") && seen.len() >= 2,
        "the design shows more than one verdict, rare outputs among them: {seen:?}"
    );
    // The report says how many are flagged, and greys their rows.
    let (code, err) = run_cli(&[
        "plot",
        out.to_str().unwrap(),
        "--out",
        dir.join("plots").to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let html = std::fs::read_to_string(dir.join("plots/report.html")).unwrap();
    assert!(
        html.contains("flagged indices"),
        "the report counts the flagged indices"
    );
    assert!(
        html.contains("<tr class=\"flagged\">"),
        "and greys their rows"
    );
    assert!(
        html.contains("driven most by") || html.contains("no index can be read"),
        "the summary says what drives the head risks"
    );
}

#[test]
fn morris_flags_and_configured_rules() {
    let dir = scratch_dir("flags-morris");
    // Ishigami's outputs vary in every run: with 30 trajectories of 4 runs nothing is rare by
    // the defaults, and everything is once 200 varying runs are asked for.
    let head =
        "[sensitivity]\nseed = 3\nmethod = \"morris\"\nmodel = \"ishigami\"\ntrajectories = 30\n";
    for (extra, rare) in [
        ("", false),
        ("[sensitivity.flags]\nrare_runs = 200\n", true),
    ] {
        let cfg = write(&dir, "m.toml", &format!("{head}{extra}"));
        let out = dir.join(format!("out-{rare}"));
        sensitivity(&cfg, &out, &[]);
        let rows = read_csv(&out.join("morris.csv"));
        let largest = rows.iter().map(|r| f(r, "mu_star")).fold(0.0, f64::max);
        for r in &rows {
            let want = if rare {
                "rare_output"
            } else if f(r, "mu_star_conf") > 0.1 * largest {
                "unreliable"
            } else {
                "ok"
            };
            assert_eq!(r["flag"], want, "{}", r["parameter"]);
        }
    }
    // A rule out of its range is refused before anything runs, naming the key.
    for (key, value) in [
        ("rare_fraction", "1.5"),
        ("half_width", "0.0"),
        ("index_margin", "-1.0"),
    ] {
        let cfg = write(
            &dir,
            "bad.toml",
            &format!("{head}[sensitivity.flags]\n{key} = {value}\n"),
        );
        let out = dir.join("bad");
        let (code, err) = run_cli(&[
            "sensitivity",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains(&format!("sensitivity.flags.{key}")), "{err}");
        assert!(!out.exists(), "nothing written");
    }
    let cfg = write(
        &dir,
        "typo.toml",
        &format!("{head}[sensitivity.flags]\nrare_run = 3\n"),
    );
    let (code, err) = run_cli(&[
        "sensitivity",
        cfg.to_str().unwrap(),
        "--out",
        dir.join("typo").to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("rare_run"), "{err}");
}
