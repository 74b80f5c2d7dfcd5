//! The shipped Slurm scripts on a real one-node Slurm (`.ci/slurm_up` starts one in CI): a
//! sweep array and a sensitivity array, each merged by a job that depends on its array, equal a
//! single run byte for byte (manifest timings aside); a cancelled task leaves the merge
//! refusing and naming the missing shard, and rerunning that shard alone as part of the same
//! set makes the merge equal the single run again. Without Slurm it prints SKIP;
//! CRASHSWEEP_REQUIRE_SLURM=1 (CI) makes that a failure.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::*;

/// Whether a Slurm controller answers; SKIP (or, required, a failure) when none does.
fn slurm_up(test: &str) -> bool {
    let up = Command::new("sinfo")
        .args(["-h", "-o", "%T"])
        .output()
        .map(|o| o.status.success() && !o.stdout.is_empty())
        .unwrap_or(false);
    if !up {
        if std::env::var("CRASHSWEEP_REQUIRE_SLURM").as_deref() == Ok("1") {
            panic!("{test}: CRASHSWEEP_REQUIRE_SLURM=1 but no Slurm controller answers sinfo");
        }
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "SKIP {test}: no Slurm (sinfo does not answer; .ci/slurm_up starts a one-node cluster)"
        );
    }
    up
}

/// `sbatch ARGS` from the repository root with the test's binary as CRASHSWEEP and the logs in
/// `logs`: the job id (`--parsable`).
fn sbatch(logs: &Path, args: &[&str], env: &[(&str, &str)]) -> String {
    let o = Command::new("sbatch")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("CRASHSWEEP", env!("CARGO_BIN_EXE_crashsweep"))
        .envs(env.iter().copied())
        .arg("--parsable")
        .arg(format!("--output={}/%x-%A_%a.log", logs.display()))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "sbatch {args:?}: {err}");
    let out = String::from_utf8_lossy(&o.stdout);
    out.trim().split(';').next().unwrap().to_string()
}

/// Wait for job `id` (every task of an array) to end, by a job that depends on it.
fn wait_for_job(logs: &Path, id: &str) {
    sbatch(
        logs,
        &[
            "--wait",
            &format!("--dependency=afterany:{id}"),
            "--wrap",
            "true",
        ],
        &[],
    );
}

/// Shards of `kind` as an array of `count` tasks into `results`, then the merge as a job that
/// depends on it (and waits): the merged directory.
fn array_then_merge(logs: &Path, kind: &str, config: &Path, results: &Path, count: u32) -> PathBuf {
    let (config, results_s) = (config.to_str().unwrap(), results.to_str().unwrap());
    let array = format!("--array=0-{}", count - 1);
    let id = sbatch(
        logs,
        &[
            &array,
            "deploy/slurm_shards.sh",
            kind,
            config,
            results_s,
            "--progress",
            "off",
        ],
        &[],
    );
    merge_after(logs, &id, results)
}

/// The merge as a job that depends on array `id` (and waits): the merged directory.
fn merge_after(logs: &Path, id: &str, results: &Path) -> PathBuf {
    sbatch(
        logs,
        &[
            "--wait",
            "--kill-on-invalid-dep=yes",
            &format!("--dependency=afterok:{id}"),
            "deploy/slurm_merge.sh",
            results.to_str().unwrap(),
        ],
        &[],
    );
    results.join("merged")
}

#[test]
fn slurm_arrays_merge_to_the_single_run_and_a_lost_shard_is_named_and_rerun() {
    if !slurm_up("slurm") {
        return;
    }
    let dir = scratch_dir("slurm");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();

    // A sweep: three shards, the backend passed through (the script adds none of its own).
    let sweep = short_sweep(&dir, 60, "random", "");
    let single = dir.join("sweep-single");
    let (code, err) = sweep_cli(&sweep, &single, &["--progress", "off"]);
    assert_eq!(code, Some(0), "{err}");
    let merged = array_then_merge(&logs, "sweep", &sweep, &dir.join("sweep-results"), 3);
    assert_same_csv(&single, &merged, "sweep array");

    // A sensitivity study (an analytic model: what is tested is the scripts).
    let study = dir.join("sobol.toml");
    std::fs::write(
        &study,
        "[sensitivity]\nseed = 8\nmethod = \"sobol\"\nmodel = \"ishigami\"\nn = 512\n\
         resamples = 100\n",
    )
    .unwrap();
    let single_study = dir.join("study-single");
    let (code, err) = run_cli(&[
        "sensitivity",
        study.to_str().unwrap(),
        "--out",
        single_study.to_str().unwrap(),
        "--progress",
        "off",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let merged = array_then_merge(&logs, "sensitivity", &study, &dir.join("study-results"), 2);
    assert_same_csv(&single_study, &merged, "sensitivity array");

    // A task cancelled before it runs: the merge refuses naming the shard; rerun alone as shard
    // 1 of the same 3, the merge equals the single run.
    let results = dir.join("cancelled");
    let results_s = results.to_str().unwrap();
    let (sweep_s, logs_s) = (sweep.to_str().unwrap(), &logs);
    let id = sbatch(
        logs_s,
        &[
            "--hold",
            "--array=0-2",
            "deploy/slurm_shards.sh",
            "sweep",
            sweep_s,
            results_s,
        ],
        &[],
    );
    let cancel = Command::new("scancel")
        .arg(format!("{id}_1"))
        .status()
        .unwrap();
    assert!(cancel.success());
    assert!(Command::new("scontrol")
        .args(["release", &id])
        .status()
        .unwrap()
        .success());
    wait_for_job(logs_s, &id);
    assert!(
        !results.join("shard-1").exists(),
        "the cancelled shard wrote nothing"
    );
    let shards: Vec<String> = ["shard-0", "shard-2"]
        .iter()
        .map(|s| results.join(s).to_str().unwrap().to_string())
        .collect();
    let merged = results.join("merged");
    let (code, err) = run_cli(&["merge", merged.to_str().unwrap(), &shards[0], &shards[1]]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("missing shards 1 of 3"), "{err}");
    assert!(!merged.exists());
    sbatch(
        logs_s,
        &[
            "--wait",
            "deploy/slurm_shards.sh",
            "sweep",
            sweep_s,
            results_s,
        ],
        &[("SHARD", "1"), ("SHARDS", "3")],
    );
    sbatch(logs_s, &["--wait", "deploy/slurm_merge.sh", results_s], &[]);
    assert_same_csv(&single, &merged, "after the rerun");
}

/// The state of job `id` (one task) as squeue shows it; empty once it ended.
fn job_state(id: &str) -> String {
    let o = Command::new("squeue")
        .args(["-h", "-j", id, "-o", "%T"])
        .output()
        .unwrap();
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

#[test]
fn slurm_requeues_a_killed_task_and_it_resumes_from_its_checkpoint() {
    if !slurm_up("slurm requeue") {
        return;
    }
    let dir = scratch_dir("slurm-requeue");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).unwrap();
    let sweep = short_sweep(&dir, 1500, "random", "");
    let single = dir.join("single");
    let (code, err) = sweep_cli(&sweep, &single, &["--progress", "off"]);
    assert_eq!(code, Some(0), "{err}");
    let results = dir.join("results");
    let results_s = results.to_str().unwrap();
    let id = sbatch(
        &logs,
        &[
            "--array=0-1",
            "deploy/slurm_shards.sh",
            "sweep",
            sweep.to_str().unwrap(),
            results_s,
            "--progress",
            "off",
            "--chunk",
            "50",
            "--checkpoint-interval",
            "0",
        ],
        &[],
    );
    // Task 0 is killed as a pre-emption kills it, once it has a checkpoint: Slurm requeues it.
    let task = format!("{id}_0");
    let checkpointed = || {
        names_in(&results).iter().any(|n| {
            n.starts_with(".shard-0.partial-")
                && results.join(n).join("checkpoint").is_dir()
                && names_in(&results.join(n).join("checkpoint"))
                    .iter()
                    .any(|c| c.ends_with(".json") && !c.starts_with('.'))
        })
    };
    assert!(
        wait_for(120.0, || results.is_dir() && checkpointed()),
        "task 0 wrote no checkpoint"
    );
    assert!(Command::new("scontrol")
        .args(["requeue", &task])
        .status()
        .unwrap()
        .success());
    // A requeued job waits two minutes before it is eligible again: start it now.
    assert!(wait_for(60.0, || job_state(&task) == "PENDING"));
    assert!(Command::new("scontrol")
        .args(["update", &format!("JobId={task}"), "StartTime=now"])
        .status()
        .unwrap()
        .success());
    let merged = merge_after(&logs, &id, &results);
    let log = std::fs::read_to_string(logs.join(format!("crashsweep-{id}_0.log"))).unwrap();
    assert!(log.contains("DUE TO JOB REQUEUE"), "{log}");
    assert!(log.contains("task requeued (restart 1)"), "{log}");
    assert!(log.contains("resuming from"), "{log}");
    assert_same_csv(&single, &merged, "requeued array");
}
