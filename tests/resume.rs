//! Resume after a kill (issue 24 point 3): a sweep and a sensitivity study killed with SIGKILL
//! at random moments (several seeds; the study also while a checkpoint is being written) and
//! resumed with `--resume` write the files of an uninterrupted run byte for byte; a torn newest
//! checkpoint is skipped for the one before; a resume with a changed config, another binary or
//! another precision is refused naming what changed, the checkpoint kept; SIGTERM (Slurm's
//! pre-emption) keeps a checkpointed staging directory; a run without --resume removes it.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

/// The staging directories beside `out` (`.NAME.partial-PID`).
fn stagings(out: &Path) -> Vec<PathBuf> {
    let name = out.file_name().unwrap().to_string_lossy().to_string();
    let parent = out.parent().unwrap();
    names_in(parent)
        .into_iter()
        .filter(|n| n.starts_with(&format!(".{name}.partial-")))
        .map(|n| parent.join(n))
        .collect()
}

/// The checkpoint files of `out`'s staging directories, temporary ones apart.
fn checkpoints(out: &Path) -> Vec<PathBuf> {
    stagings(out)
        .iter()
        .map(|s| s.join("checkpoint"))
        .filter(|c| c.is_dir())
        .flat_map(|c| {
            names_in(&c)
                .into_iter()
                .filter(|n| !n.starts_with('.'))
                .map(move |n| c.join(n))
        })
        .collect()
}

/// A write of a checkpoint under way: its temporary file exists.
fn writing_checkpoint(out: &Path) -> bool {
    stagings(out).iter().any(|s| {
        std::fs::read_dir(s.join("checkpoint"))
            .map(|d| {
                d.flatten()
                    .any(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            })
            .unwrap_or(false)
    })
}

fn spawn(args: &[String]) -> Child {
    cli()
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn stderr_of(child: Child) -> (Option<i32>, String) {
    let o = child.wait_with_output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

/// A fraction in [0, 1) from (seed, k): the random moments, the same on every machine.
fn fraction(seed: u64, k: u64) -> f64 {
    let mut x = seed
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
        .wrapping_add(k.wrapping_mul(0xbf58_476d_1ce4_e5b9));
    x ^= x >> 31;
    x = x.wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// Wait until `child` ends or `until` holds; then SIGKILL it if it still runs. Whether it
/// was killed (false: it had finished).
fn kill_when(child: &mut Child, limit: Duration, mut until: impl FnMut() -> bool) -> bool {
    let t = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        if until() || t.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            return true;
        }
        std::thread::sleep(Duration::from_micros(500));
    }
}

/// `command` with `--resume` until it completes, each attempt but the last `kills` killed by
/// `kill` (given the attempt): the stderr of every attempt.
fn kill_and_resume(
    command: &[String],
    kills: u64,
    mut kill: impl FnMut(&mut Child, u64) -> bool,
) -> Vec<String> {
    let mut logs = Vec::new();
    let mut killed = 0;
    for attempt in 0..20u64 {
        let mut args = command.to_vec();
        if attempt > 0 {
            args.push("--resume".into());
        }
        let mut child = spawn(&args);
        if killed < kills && kill(&mut child, attempt) {
            killed += 1;
            logs.push(String::from_utf8_lossy(&child.wait_with_output().unwrap().stderr).into());
            continue;
        }
        let (code, err) = stderr_of(child);
        assert_eq!(code, Some(0), "attempt {attempt}: {err}");
        logs.push(err);
        return logs;
    }
    panic!("never completed: {logs:?}");
}

fn args(parts: &[&str]) -> Vec<String> {
    parts.iter().map(|s| s.to_string()).collect()
}

/// `crashsweep JOB CONFIG --out OUT`, quiet, checkpointing after every chunk of `chunk` runs.
fn checkpointed(job: &str, config: &Path, out: &Path, chunk: u32) -> Vec<String> {
    let chunk = chunk.to_string();
    args(&[
        job,
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--progress",
        "off",
        "--chunk",
        &chunk,
        "--checkpoint-interval",
        "0",
    ])
}

#[test]
fn a_sweep_killed_at_random_moments_resumes_to_the_uninterrupted_files() {
    let _alone = crate::common::timed();
    let dir = scratch_dir("resume-sweep");
    // Rejected draws: failures.csv and the refused-input count are part of the state.
    let config = sweep_with_rejected_draws(&dir, 1200);
    let reference = dir.join("reference");
    let t = Instant::now();
    let (code, err) = sweep_cli(&config, &reference, &["--progress", "off"]);
    assert_eq!(code, Some(0), "{err}");
    let t_ref = t.elapsed();
    assert!(reference.join("failures.csv").exists());
    let mut resumed = 0;
    for seed in [1u64, 2, 3] {
        let out = dir.join(format!("run{seed}"));
        let command = checkpointed("sweep", &config, &out, 60);
        // Killed twice, each time at a random moment of the run.
        let logs = kill_and_resume(&command, 2, |child, attempt| {
            let at = t_ref.mul_f64(0.2 + 1.2 * fraction(seed, attempt));
            kill_when(child, at, || false)
        });
        resumed += logs.iter().filter(|l| l.contains("resuming from")).count();
        assert_same_csv(&reference, &out, &format!("seed {seed}"));
        assert!(stagings(&out).is_empty(), "{:?}", stagings(&out));
        assert!(names_in(&out).iter().all(|n| n != "checkpoint"));
    }
    assert!(
        resumed >= 3,
        "too few kills came after a checkpoint: {resumed}"
    );

    // A torn newest checkpoint (a disk that lied about its flush) and the temporary file of a
    // write cut off: the one before is used, and the files are still the uninterrupted run's.
    let out = dir.join("torn");
    let command = checkpointed("sweep", &config, &out, 60);
    let mut child = spawn(&command);
    assert!(kill_when(&mut child, t_ref * 20, || checkpoints(&out)
        .len()
        >= 2));
    let mut files = checkpoints(&out);
    files.sort();
    let newest = files.last().unwrap().clone();
    let text = std::fs::read(&newest).unwrap();
    std::fs::write(&newest, &text[..text.len() * 2 / 3]).unwrap();
    std::fs::write(
        newest.with_file_name(".00009999.json.tmp-cut"),
        &text[..text.len() / 3],
    )
    .unwrap();
    let resume: Vec<&str> = command
        .iter()
        .map(String::as_str)
        .chain(["--resume"])
        .collect();
    let (code, err) = run_cli(&resume);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("skipped a damaged checkpoint"), "{err}");
    assert!(err.contains("resuming from"), "{err}");
    assert_same_csv(&reference, &out, "torn checkpoint");
}

#[test]
fn a_study_killed_while_writing_a_checkpoint_resumes_to_the_uninterrupted_files() {
    let dir = scratch_dir("resume-study");
    // A crash-model Sobol design with rejected runs and design.csv; its checkpoint (the
    // bootstrap's sums, about 4 MB) takes long enough to write to be caught at it.
    let config = sensitivity_with_rejected_runs(&dir, 512);
    let reference = dir.join("reference");
    let t = Instant::now();
    let (code, err) = run_cli(&[
        "sensitivity",
        config.to_str().unwrap(),
        "--out",
        reference.to_str().unwrap(),
        "--progress",
        "off",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let t_ref = t.elapsed();
    let mut mid_write = 0;
    for seed in [4u64, 5] {
        let out = dir.join(format!("run{seed}"));
        let command = checkpointed("sensitivity", &config, &out, 96);
        // First while a checkpoint is being written (after one or two whole ones), then at a
        // random moment.
        let logs = kill_and_resume(&command, 2, |child, attempt| {
            if attempt == 0 {
                let after = 1 + (fraction(seed, 9) * 2.0) as usize;
                let caught = kill_when(child, t_ref * 20, || {
                    checkpoints(&out).len() >= after && writing_checkpoint(&out)
                });
                mid_write += caught as u32;
                caught
            } else {
                kill_when(child, t_ref.mul_f64(0.3 + fraction(seed, attempt)), || {
                    false
                })
            }
        });
        assert!(
            logs.iter().any(|l| l.contains("resuming from")),
            "seed {seed}: never resumed: {logs:?}"
        );
        assert_same_csv(&reference, &out, &format!("seed {seed}"));
    }
    assert!(mid_write >= 1, "no kill landed in a checkpoint's write");
}

#[test]
fn a_resume_that_does_not_fit_is_refused_naming_what_changed_and_keeps_the_checkpoint() {
    let dir = scratch_dir("resume-refused");
    let config = short_sweep(&dir, 900, "random", "");
    let out = dir.join("out");
    let command = checkpointed("sweep", &config, &out, 50);
    // SIGTERM (how Slurm pre-empts) keeps the staging directory for its checkpoint.
    let mut child = spawn(&command);
    assert!(wait_for(60.0, || checkpoints(&out).len() >= 2));
    Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143));
    let kept = stagings(&out);
    assert_eq!(kept.len(), 1, "{kept:?}");
    let with = |extra: &[&str]| -> (Option<i32>, String) {
        let mut a = command.clone();
        a.extend(args(extra));
        run_cli(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };

    // Another precision: refused (exit 2), nothing touched.
    let (code, err) = with(&["--resume", "--precision", "f32"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("in f64, this run is on cpu in f32"), "{err}");
    assert_eq!(stagings(&out), kept);

    // A changed config: refused, naming the key.
    let text = std::fs::read_to_string(&config).unwrap();
    edit_file(&config, "hi = 64.0", "hi = 65.0");
    let (code, err) = with(&["--resume"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("the config changed since"), "{err}");
    assert!(err.contains("impact_speed_kmh"), "{err}");
    assert_eq!(stagings(&out), kept);
    std::fs::write(&config, text).unwrap();

    // Another binary (the same version, one byte more): refused, naming the executables.
    let other = dir.join("crashsweep-other");
    std::fs::copy(env!("CARGO_BIN_EXE_crashsweep"), &other).unwrap();
    let mut bytes = std::fs::read(&other).unwrap();
    bytes.push(0);
    std::fs::write(&other, bytes).unwrap();
    let o = Command::new(&other)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(&command)
        .arg("--resume")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("another crashsweep binary"), "{err}");
    assert!(err.contains("executable fnv1a64:"), "{err}");
    assert_eq!(stagings(&out), kept);

    // The right command resumes it.
    let (code, err) = with(&["--resume"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("resuming from"), "{err}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["checkpoints"]["resumes"], 1, "{manifest}");

    // Without --resume, a checkpointed leftover is removed, and said so.
    let out2 = dir.join("out2");
    let mut command2 = command.clone();
    command2[3] = out2.to_str().unwrap().into();
    let mut child = spawn(&command2);
    assert!(kill_when(&mut child, Duration::from_secs(60), || {
        !checkpoints(&out2).is_empty()
    }));
    let (code, err) = run_cli(&command2.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("--resume would have continued it"), "{err}");
    assert!(!err.contains("resuming from"), "{err}");

    // --resume with nothing to resume starts from the beginning.
    let out3 = dir.join("out3");
    let (code, err) = sweep_cli(&config, &out3, &["--progress", "off", "--resume"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("starting from the beginning"), "{err}");
    assert_same_csv(&out, &out3, "resumed vs fresh");
    assert_same_csv(&out2, &out3, "restarted vs fresh");
}
