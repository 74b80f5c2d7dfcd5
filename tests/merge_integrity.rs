//! `merge` gives the files of a single run (scenarios.csv included, every shard's backend and
//! timing in the manifest) and refuses shards that are damaged, edited or mixed.

use crate::common;
use common::{names_in, run_cli, scratch_dir, short_sweep, sweep_cli};
use crashsweep::io::sweep_files::checksum;
use std::path::{Path, PathBuf};

fn sweep(config: &Path, out: &Path, extra: &[&str]) {
    let (code, err) = sweep_cli(config, out, extra);
    assert_eq!(code, Some(0), "{err}");
}

fn merge(out: &Path, shards: &[&PathBuf], extra: &[&str]) -> (Option<i32>, String) {
    let mut args = vec!["merge".to_string(), out.display().to_string()];
    args.extend(shards.iter().map(|s| s.display().to_string()));
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    run_cli(&args)
}

/// Rewrite a shard's partial.json body through `edit`, with a correct checksum when `reseal`.
fn tamper(shard: &Path, reseal: bool, edit: impl FnOnce(&mut serde_json::Value)) {
    let path = shard.join("partial.json");
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let mut body = file["body"].clone();
    edit(&mut body);
    let body_text = serde_json::to_string_pretty(&body).unwrap();
    let sum = if reseal {
        checksum(&body_text)
    } else {
        file["checksum"].as_str().unwrap().to_string()
    };
    let text = format!(
        "{{\"format\": {}, \"checksum\": \"{sum}\", \"body\": {body_text}}}",
        file["format"]
    );
    std::fs::write(path, text).unwrap();
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

#[test]
fn merged_shards_are_the_files_of_one_run_and_damaged_shards_are_refused() {
    let dir = scratch_dir("merge-integrity");
    let config = short_sweep(&dir, 45, "sobol", "");
    let f32 = ["--precision", "f32"];
    let whole = dir.join("whole");
    sweep(&config, &whole, &f32);
    let shards: Vec<PathBuf> = (0..3).map(|i| dir.join(format!("s{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        let shard = format!("{i}/3");
        sweep(&config, s, &["--precision", "f32", "--shard", &shard]);
    }
    let merged = dir.join("merged");
    let (code, err) = merge(&merged, &[&shards[2], &shards[0], &shards[1]], &[]);
    assert_eq!(code, Some(0), "{err}");
    for f in [
        "summary.csv",
        "exceedance.csv",
        "risk.csv",
        "histograms.csv",
        "scenarios.csv",
    ] {
        assert_eq!(
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
            "{f}: merged equals the single run, byte for byte"
        );
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(m["backend"], "cpu");
    assert_eq!(m["precision"], "f32");
    assert_eq!(m["mixed"], false);
    assert_eq!(m["scenarios"], 45);
    let listed = m["shards"].as_array().unwrap();
    assert_eq!(listed.len(), 3);
    for (i, s) in listed.iter().enumerate() {
        assert_eq!(s["index"], i);
        assert_eq!(s["backend"], "cpu");
        assert_eq!(s["precision"], "f32");
        assert!(s["wall_time_s"].as_f64().unwrap() > 0.0);
        assert!(s["scenarios_per_s"].as_f64().unwrap() > 0.0);
    }
    assert!(m["wall_time_s"].as_f64().unwrap() > 0.0);

    // Damaged copies of shard 1, each refused by name with nothing written.
    let refused = |name: &str, shard: &PathBuf, extra: &[&str], needles: &[&str]| {
        let out = dir.join(format!("m-{name}"));
        let before = names_in(&dir);
        let (code, err) = merge(&out, &[&shards[0], shard, &shards[2]], extra);
        assert_eq!(code, Some(2), "{name}: {err}");
        for n in needles {
            assert!(
                err.contains(n),
                "{name}: message should contain `{n}`: {err}"
            );
        }
        assert_eq!(names_in(&dir), before, "{name}: nothing written");
    };
    let bad = |name: &str| {
        let d = dir.join(name);
        copy_dir(&shards[1], &d);
        d
    };
    // A group deleted (the report's case) without and with a recomputed checksum.
    let d = bad("group-deleted");
    tamper(&d, false, |b| {
        b["aggregate"]["groups"]
            .as_object_mut()
            .unwrap()
            .remove("case3");
    });
    refused(
        "group",
        &d,
        &[],
        &["group-deleted/partial.json", "checksum mismatch"],
    );
    let d = bad("group-deleted-resealed");
    tamper(&d, true, |b| {
        b["aggregate"]["groups"]
            .as_object_mut()
            .unwrap()
            .remove("case3");
    });
    refused(
        "group-resealed",
        &d,
        &[],
        &[
            "group-deleted-resealed/partial.json",
            "do not add up to group `all`",
        ],
    );
    // The embedded n edited, alone and together with the sweep config's.
    let d = bad("n-edited");
    tamper(&d, true, |b| b["n"] = serde_json::json!(4500));
    refused(
        "n",
        &d,
        &[],
        &[
            "n-edited/partial.json",
            "n = 4500 but its sweep config says n = 45",
        ],
    );
    let d = bad("n-both-edited");
    tamper(&d, true, |b| {
        b["n"] = serde_json::json!(60);
        b["sweep"]["sweep"]["n"] = serde_json::json!(60);
    });
    refused(
        "n-both",
        &d,
        &[],
        &[
            "n-both-edited/partial.json",
            "shard 1/3 of n = 60 is 20..40",
        ],
    );
    // A count edited.
    let d = bad("count-edited");
    tamper(&d, true, |b| {
        b["aggregate"]["groups"]["case2"]["scenarios"] = serde_json::json!(99);
    });
    refused(
        "count",
        &d,
        &[],
        &["count-edited/partial.json", "inconsistent"],
    );
    // A truncated scenarios.csv.
    let d = bad("csv-short");
    let csv = std::fs::read_to_string(d.join("scenarios.csv")).unwrap();
    let short: Vec<&str> = csv.lines().take(5).collect();
    std::fs::write(d.join("scenarios.csv"), short.join("\n") + "\n").unwrap();
    refused(
        "csv",
        &d,
        &[],
        &["csv-short/scenarios.csv", "4 rows, the shard holds 15"],
    );

    // A CPU f64 shard among f32 ones: refused, or merged and recorded with --allow-mixed.
    let f64_shard = dir.join("s1-f64");
    sweep(&config, &f64_shard, &["--shard", "1/3"]);
    refused(
        "mixed",
        &f64_shard,
        &[],
        &[
            "different backends or precisions",
            "s1-f64 (cpu f64)",
            "--allow-mixed",
        ],
    );
    let out = dir.join("m-mixed-allowed");
    let (code, err) = merge(
        &out,
        &[&shards[0], &f64_shard, &shards[2]],
        &["--allow-mixed"],
    );
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("warning: merging shards of different backends or precisions"));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(m["mixed"], true);
    assert_eq!(m["precision"], "mixed");
    assert_eq!(m["shards"][1]["precision"], "f64");
}
