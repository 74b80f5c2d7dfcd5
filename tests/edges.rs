//! The smaller defects of the field report (issue 23), each reproduced: what a user typed, and
//! what crashsweep must say or do.

use crate::common;
use common::{cli, run_cli, scratch_dir, short_sweep, sweep_cli, wait_for};
use std::process::Stdio;

#[test]
fn an_out_below_a_file_is_refused_naming_the_file() {
    let dir = scratch_dir("out-below-file");
    let config = short_sweep(&dir, 6, "random", "");
    let file = dir.join("afile.txt");
    std::fs::write(&file, "mine").unwrap();
    let (code, err) = sweep_cli(&config, &file.join("sub"), &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains(&format!("{} is a file, not a directory", file.display())),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
}

#[test]
fn an_unwritable_out_is_refused_naming_the_out() {
    let dir = scratch_dir("out-unwritable");
    let config = short_sweep(&dir, 6, "random", "");
    let (code, err) = sweep_cli(&config, std::path::Path::new("/proc/nope"), &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("/proc/nope: cannot be written: /proc takes no new files"),
        "{err}"
    );
}

#[test]
fn plot_of_a_missing_directory_says_it_does_not_exist() {
    let (code, err) = run_cli(&["plot", "/nonexistent/run"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("/nonexistent/run: does not exist"), "{err}");
}

#[test]
fn a_bad_shard_is_named_once() {
    let dir = scratch_dir("shard-named-once");
    let config = short_sweep(&dir, 6, "random", "");
    let (code, err) = sweep_cli(&config, &dir.join("out"), &["--shard", "3/3"]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(err.matches("--shard").count(), 1, "{err}");
    assert!(err.contains("shards count from 0"), "{err}");
}

#[test]
fn batch_size_zero_means_automatic_on_the_command_line_as_in_a_config() {
    let dir = scratch_dir("batch-zero");
    let config = short_sweep(&dir, 6, "random", "");
    let (code, err) = sweep_cli(&config, &dir.join("out"), &["--batch-size", "0"]);
    assert_eq!(code, Some(0), "{err}");
    // The memory budget an automatic batch follows has a floor and names its flag.
    let (code, err) = sweep_cli(&config, &dir.join("out2"), &["--gpu-memory-mib", "8"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--gpu-memory-mib"), "{err}");
    assert!(!dir.join("out2").exists());
}

/// The private runtime directory crashsweep gives Mesa is none of the run's results: an
/// interruption removes it without a word, and those of killed runs are removed by the next.
#[test]
fn the_private_runtime_directory_is_cleaned_quietly_and_never_piles_up() {
    let dir = scratch_dir("runtime-dir");
    let tmp = dir.join("tmp");
    std::fs::create_dir_all(tmp.join("crashsweep-runtime-4000000000")).unwrap();
    std::fs::create_dir_all(tmp.join("crashsweep-runtime-1")).unwrap();
    let config = short_sweep(&dir, 100_000, "random", "");
    let out = dir.join("out");
    let child = cli()
        .arg("sweep")
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .args(["--backend", "cpu", "--progress", "off"])
        .env_remove("XDG_RUNTIME_DIR")
        .env("TMPDIR", &tmp)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let own = tmp.join(format!("crashsweep-runtime-{}", child.id()));
    assert!(
        wait_for(60.0, || own.is_dir()),
        "the run made its runtime dir"
    );
    assert!(
        !tmp.join("crashsweep-runtime-4000000000").exists(),
        "a dead run's runtime directory is removed"
    );
    assert!(
        tmp.join("crashsweep-runtime-1").exists(),
        "a live process's is kept"
    );
    std::thread::sleep(std::time::Duration::from_millis(300));
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(!err.contains("crashsweep-runtime"), "{err}");
    assert!(!own.exists(), "its own runtime directory is gone");
}

#[test]
fn an_unbounded_draw_of_a_bounded_key_is_refused_in_plain_words() {
    let dir = scratch_dir("unbounded");
    // mass_kg drawn from a normal without out_of_range: refused, the message without runs of
    // spaces inside it (the field report quoted "…kg:      use truncated_normal").
    let text = std::fs::read_to_string(short_sweep(&dir, 6, "random", ""))
        .unwrap()
        .replace("out_of_range = \"reject\"\n", "");
    let config = dir.join("unbounded.toml");
    std::fs::write(&config, text).unwrap();
    let (code, err) = sweep_cli(&config, &dir.join("out"), &[]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("use truncated_normal"), "{err}");
    assert!(!err.contains("  "), "{err}");
}

#[test]
fn a_grid_axis_with_a_repeated_or_unsorted_value_is_refused() {
    let dir = scratch_dir("grid-axis");
    common::short_base(&dir);
    for (values, why) in [
        ("[1200.0, 1000.0, 1200.0]", "appears twice"),
        ("[1200.0, 1000.0]", "increasing"),
    ] {
        let config = dir.join("grid.toml");
        std::fs::write(
            &config,
            format!(
                "[sensitivity]\nbase = \"base.toml\"\nseed = 1\nmethod = \"grid\"\n\n\
                 [grid.mass_kg]\nvalues = {values}\n"
            ),
        )
        .unwrap();
        let (code, err) = run_cli(&[
            "sensitivity",
            config.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ]);
        assert_eq!(code, Some(2), "{values}: {err}");
        assert!(
            err.contains("grid.mass_kg.values") && err.contains(why),
            "{values}: {err}"
        );
    }
}

#[test]
fn grid_csv_writes_flags_and_counts_as_scenarios_csv_does() {
    let dir = scratch_dir("grid-types");
    common::short_base(&dir);
    let config = dir.join("grid.toml");
    std::fs::write(
        &config,
        "[sensitivity]\nbase = \"base.toml\"\nseed = 1\nmethod = \"grid\"\ncases = [1]\n\n\
         [grid.mass_kg]\nvalues = [1100.0, 1300.0]\n",
    )
    .unwrap();
    let out = dir.join("out");
    let (code, err) = run_cli(&[
        "sensitivity",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let text = std::fs::read_to_string(out.join("grid.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    for r in &rows {
        assert!(
            ["true", "false"].contains(&r[col("exceeds_hic15_700")]),
            "a flag: {}",
            r[col("exceeds_hic15_700")]
        );
        assert!(
            r[col("steps")].parse::<u64>().is_ok(),
            "a count: {}",
            r[col("steps")]
        );
        assert!(r[col("input_mass_kg")].parse::<f64>().is_ok());
    }
}

/// The rows of a CSV file after its header.
fn csv_rows(path: &std::path::Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn failures_csv_names_every_failed_scenario_and_merges_from_shards() {
    let dir = scratch_dir("failures-sweep");
    let config = common::sweep_with_rejected_draws(&dir, 200);
    let whole = dir.join("whole");
    let (code, err) = sweep_cli(&config, &whole, &[]);
    assert_eq!(code, Some(0), "{err}");
    // Exactly the scenarios scenarios.csv marks failed, with their status.
    let failed: Vec<(String, String)> = csv_rows(&whole.join("scenarios.csv"))
        .into_iter()
        .filter(|r| r.last().unwrap() != "ok")
        .map(|r| (r[0].clone(), r.last().unwrap().clone()))
        .collect();
    assert!(!failed.is_empty(), "the config rejects some draws");
    let rows = csv_rows(&whole.join("failures.csv"));
    let listed: Vec<(String, String)> = rows
        .iter()
        .map(|r| (r[0].clone(), r[r.len() - 3].clone()))
        .collect();
    assert_eq!(listed, failed);
    let manifest = std::fs::read_to_string(whole.join("manifest.json")).unwrap();
    assert!(
        manifest.contains(&format!("\"failed\": {}", failed.len())),
        "{manifest}"
    );
    // Shards write theirs; the merge gives the single run's file.
    for k in 0..2 {
        let shard = format!("{k}/2");
        let (code, err) = sweep_cli(&config, &dir.join(format!("s{k}")), &["--shard", &shard]);
        assert_eq!(code, Some(0), "{err}");
    }
    let merged = dir.join("merged");
    let (code, err) = run_cli(&[
        "merge",
        merged.to_str().unwrap(),
        dir.join("s0").to_str().unwrap(),
        dir.join("s1").to_str().unwrap(),
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        std::fs::read(merged.join("failures.csv")).unwrap(),
        std::fs::read(whole.join("failures.csv")).unwrap()
    );
    // A run without a failure has no failures.csv.
    let clean = short_sweep(&dir, 6, "random", "");
    let (code, err) = sweep_cli(&clean, &dir.join("clean"), &[]);
    assert_eq!(code, Some(0), "{err}");
    assert!(!dir.join("clean").join("failures.csv").exists());
}

#[test]
fn failures_csv_names_every_failed_design_run_and_merges_from_shards() {
    let dir = scratch_dir("failures-design");
    let config = common::sensitivity_with_rejected_runs(&dir, 128);
    let c = config.to_str().unwrap();
    let out = |n: &str| dir.join(n).to_str().unwrap().to_string();
    let (code, err) = run_cli(&[
        "sensitivity",
        c,
        "--out",
        &out("whole"),
        "--progress",
        "off",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let failed: Vec<Vec<String>> = csv_rows(&dir.join("whole").join("design.csv"))
        .into_iter()
        .filter(|r| r.last().unwrap() != "ok")
        .collect();
    assert!(!failed.is_empty(), "the config rejects some runs");
    let rows = csv_rows(&dir.join("whole").join("failures.csv"));
    assert_eq!(rows.len(), failed.len());
    for (r, d) in rows.iter().zip(&failed) {
        // group, case, base_row, matrix: as design.csv has them; then the status.
        assert_eq!(r[..4], d[..4]);
        assert_eq!(r[r.len() - 3], *d.last().unwrap());
    }
    for k in 0..2 {
        let shard = format!("{k}/2");
        let (code, err) = run_cli(&[
            "sensitivity",
            c,
            "--out",
            &out(&format!("s{k}")),
            "--shard",
            &shard,
            "--progress",
            "off",
        ]);
        assert_eq!(code, Some(0), "{err}");
    }
    let (code, err) = run_cli(&["merge", &out("merged"), &out("s0"), &out("s1")]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        std::fs::read(dir.join("merged").join("failures.csv")).unwrap(),
        std::fs::read(dir.join("whole").join("failures.csv")).unwrap()
    );
}
