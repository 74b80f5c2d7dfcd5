//! An output directory has one writer, is replaced only on purpose, and an interrupted run
//! leaves nothing behind: with real processes and real signals.

use crate::common;
use common::{cli, names_in, run_cli, scratch_dir, short_sweep, sweep_cli, wait_for};
use std::path::Path;
use std::process::{Child, Stdio};

/// A CPU sweep of `n` short scenarios into `out`, started in the background.
fn start_sweep(config: &Path, out: &Path, extra: &[&str]) -> Child {
    cli()
        .arg("sweep")
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(["--backend", "cpu", "--progress", "off"])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

fn finish(child: Child) -> (Option<i32>, String) {
    let o = child.wait_with_output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).to_string(),
    )
}

fn has_staging(dir: &Path) -> bool {
    names_in(dir).iter().any(|n| n.starts_with(".out.partial-"))
}

#[test]
fn a_second_run_into_the_same_output_is_refused_naming_the_holder() {
    let dir = scratch_dir("two-writers");
    // Long enough to be still running while the second writers try: at this session's
    // speed (about 1,400 scenarios/s for these short scenarios) 400 of them took 0.3 s.
    let config = short_sweep(&dir, 4000, "random", "");
    let out = dir.join("out");
    let first = start_sweep(&config, &out, &[]);
    let pid = first.id();
    assert!(
        wait_for(60.0, || has_staging(&dir)),
        "the first run started"
    );
    for extra in [&[][..], &["--force"][..]] {
        let (code, err) = sweep_cli(&config, &out, extra);
        assert_eq!(code, Some(2), "second writer {extra:?}: {err}");
        assert!(
            err.contains("another crashsweep run is writing this output")
                && err.contains(&format!("pid {pid}")),
            "names the holder: {err}"
        );
    }
    let (code, err) = finish(first);
    assert_eq!(code, Some(0), "{err}");
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(
        manifest.contains("\"scenarios\": 4000"),
        "the first run's files are in place"
    );
    assert_eq!(
        names_in(&dir),
        ["base.toml", "out", "sweep.toml"],
        "no lock, no staging left"
    );
}

fn interrupt_with(signal: &str, code: i32) {
    let dir = scratch_dir(&format!("signal-{signal}"));
    // Far more than can finish before the signal 0.3 s in (400 finished first once the solver
    // got faster, and the run exited 0 before SIGTERM arrived); it is killed long before the end.
    let config = short_sweep(&dir, 100_000, "random", "");
    let out = dir.join("out");
    let child = start_sweep(&config, &out, &[]);
    assert!(wait_for(60.0, || has_staging(&dir)), "the run started");
    std::thread::sleep(std::time::Duration::from_millis(300));
    let killed = std::process::Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let (got, err) = finish(child);
    assert_eq!(got, Some(code), "exit code after SIG{signal}: {err}");
    assert!(
        err.contains("interrupted: removed the staging directory"),
        "{err}"
    );
    assert_eq!(
        names_in(&dir),
        ["base.toml", "sweep.toml"],
        "SIG{signal} leaves no output, staging directory or lock"
    );
}

#[test]
fn sigint_and_sigterm_leave_nothing_behind() {
    interrupt_with("INT", 130);
    interrupt_with("TERM", 143);
}

#[test]
fn leftovers_of_a_killed_run_are_removed_and_reported() {
    let dir = scratch_dir("stale");
    let config = short_sweep(&dir, 6, "random", "");
    // What a SIGKILL or a power cut leaves: a staging directory and a moved-aside old output.
    std::fs::create_dir_all(dir.join(".out.partial-999999/sub")).unwrap();
    std::fs::write(dir.join(".out.partial-999999/sub/summary.csv"), "x").unwrap();
    std::fs::create_dir_all(dir.join(".out.old-999998")).unwrap();
    let out = dir.join("out");
    let (code, err) = sweep_cli(&config, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        err.contains(".out.partial-999999, left by an interrupted run")
            && err.contains(".out.old-999998, left by an interrupted run"),
        "says what it removed: {err}"
    );
    assert_eq!(names_in(&dir), ["base.toml", "out", "sweep.toml"]);
}

#[test]
fn force_replaces_only_a_crashsweep_output_directory() {
    let dir = scratch_dir("force");
    let config = short_sweep(&dir, 6, "random", "");
    let c = config.to_str().unwrap();
    // A regular file is never replaced, with or without --force, and nothing is left beside it.
    let file = dir.join("results");
    std::fs::write(&file, "mine").unwrap();
    for extra in ["--backend=cpu", "--force"] {
        let (code, err) = run_cli(&["sweep", c, "--out", file.to_str().unwrap(), extra]);
        assert_eq!(code, Some(2), "{err}");
        assert!(
            err.contains("is a regular file, not an output directory"),
            "{err}"
        );
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "mine");
    // A directory that is not a crashsweep output is not replaced either.
    let foreign = dir.join("home");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("thesis.tex"), "years").unwrap();
    let (code, err) = run_cli(&["sweep", c, "--out", foreign.to_str().unwrap(), "--force"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("replaces only a crashsweep output directory"),
        "{err}"
    );
    assert!(foreign.join("thesis.tex").exists());
    // A crashsweep output is replaced with --force, without leaving the old one aside.
    let out = dir.join("out");
    let (code, err) = run_cli(&["sweep", c, "--out", out.to_str().unwrap()]);
    assert_eq!(code, Some(0), "{err}");
    let (code, err) = run_cli(&["sweep", c, "--out", out.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("pass --force"), "{err}");
    let (code, err) = run_cli(&["sweep", c, "--out", out.to_str().unwrap(), "--force"]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        names_in(&dir),
        ["base.toml", "home", "out", "results", "sweep.toml"]
    );
    // Results are written with the permissions any new file gets here (the umask's), not the
    // owner-only ones of a temporary file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        let probe = dir.join("probe");
        std::fs::write(&probe, "").unwrap();
        for f in ["summary.csv", "manifest.json", "scenarios.csv"] {
            assert_eq!(mode(&out.join(f)), mode(&probe), "{f}");
        }
    }
}
