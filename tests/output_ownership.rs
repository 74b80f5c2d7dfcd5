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
                && err.contains(&format!("pid {pid}"))
                && err.contains(" UTC, writing")
                && !err.contains("unix time"),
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

/// Every file below `dir` with its bytes, to show a refused command changed nothing.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().to_string();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn force_replaces_only_what_the_same_command_wrote() {
    let dir = scratch_dir("force-kinds");
    let config = short_sweep(&dir, 6, "random", "");
    let base = dir.join("base.toml");
    let ishigami = dir.join("ishigami.toml");
    std::fs::write(
        &ishigami,
        "[sensitivity]\nseed = 1\nmethod = \"morris\"\nmodel = \"ishigami\"\ntrajectories = 4\n",
    )
    .unwrap();
    let calibration = dir.join("calibrate.toml");
    std::fs::write(
        &calibration,
        "[calibration]\nbase = \"base.toml\"\nseed = 1\nbudget = 12\nglobal = 4\n\
         profile_points = 3\nbackend = \"cpu\"\n\n[parameters.\"rails.force_scale\"]\nlo = 0.9\n\
         hi = 1.1\n\n[[targets]]\nkind = \"scalar\"\nmetric = \"peak_decel_g\"\ncase = 1\n\
         value = 31.0\nrel_tol = 0.02\n",
    )
    .unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let out = |name: &str| s(&dir.join(name));
    // Two shards for merge.
    for k in 0..2 {
        let shard = format!("{k}/2");
        let (code, err) = sweep_cli(
            &config,
            &dir.join(format!("shard{k}")),
            &["--shard", &shard],
        );
        assert_eq!(code, Some(0), "{err}");
    }
    // Each command with its own output, in the order of main's subcommands.
    let commands: Vec<(&str, Vec<String>)> = vec![
        (
            "paper",
            vec![
                "paper".into(),
                "--config".into(),
                s(&base),
                "--backend".into(),
                "cpu".into(),
            ],
        ),
        (
            "run",
            vec![
                "run".into(),
                "--config".into(),
                s(&base),
                "--case".into(),
                "2".into(),
                "--backend".into(),
                "cpu".into(),
            ],
        ),
        (
            "sweep",
            vec![
                "sweep".into(),
                s(&config),
                "--progress".into(),
                "off".into(),
            ],
        ),
        (
            "sensitivity",
            vec![
                "sensitivity".into(),
                s(&ishigami),
                "--progress".into(),
                "off".into(),
            ],
        ),
        ("calibrate", vec!["calibrate".into(), s(&calibration)]),
        (
            "merge",
            vec!["merge".into(), "{OUT}".into(), out("shard0"), out("shard1")],
        ),
        (
            "plot",
            vec!["plot".into(), out("sweep"), "--format".into(), "svg".into()],
        ),
    ];
    let args_for = |args: &[String], target: &str| -> Vec<String> {
        let mut a: Vec<String> = args.iter().map(|x| x.replace("{OUT}", target)).collect();
        if !args.iter().any(|x| x == "{OUT}") {
            a.extend(["--out".into(), target.to_string()]);
        }
        a
    };
    let run = |a: &[String]| run_cli(&a.iter().map(String::as_str).collect::<Vec<_>>());
    for (name, args) in &commands {
        let (code, err) = run(&args_for(args, &out(name)));
        assert_eq!(code, Some(0), "{name}: {err}");
        assert_eq!(
            std::fs::read_to_string(dir.join(name).join(".crashsweep-output")).unwrap(),
            format!("{name}\n"),
            "{name} records its command"
        );
    }
    // Into another command's output: refused, with or without --force, nothing changed.
    for (name, args) in &commands {
        for (other, _) in commands.iter().filter(|(o, _)| o != name) {
            let before = contents(&dir.join(other));
            for force in [false, true] {
                let mut a = args_for(args, &out(other));
                if force {
                    a.push("--force".into());
                }
                let (code, err) = run(&a);
                assert_eq!(code, Some(2), "{name} into {other} (force {force}): {err}");
                // (plot's input is the sweep: that refusal comes first.)
                let why = if (*name, *other) == ("plot", "sweep") {
                    "--out is the directory being plotted".to_string()
                } else {
                    format!("holds the output of `crashsweep {other}`")
                };
                assert!(err.contains(&why), "{name} into {other}: {err}");
            }
            assert!(
                contents(&dir.join(other)) == before,
                "{name} changed {other}'s output"
            );
        }
        // Its own: replaced with --force only.
        let (code, err) = run(&args_for(args, &out(name)));
        assert_eq!(code, Some(2), "{name} again: {err}");
        assert!(err.contains("pass --force"), "{err}");
        let mut a = args_for(args, &out(name));
        a.push("--force".into());
        let (code, err) = run(&a);
        assert_eq!(code, Some(0), "{name} --force: {err}");
    }
    // plot into the directory it plots: refused, its results intact.
    let sweep_files = contents(&dir.join("sweep"));
    for extra in [&[][..], &["--force"][..]] {
        let mut a = vec!["plot", &*out("sweep"), "--out", &*out("sweep")]
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>();
        a.extend(extra.iter().map(|x| x.to_string()));
        let (code, err) = run(&a);
        assert_eq!(code, Some(2), "{err}");
        assert!(
            err.contains("--out is the directory being plotted"),
            "{err}"
        );
    }
    assert!(contents(&dir.join("sweep")) == sweep_files);
    // An output written before outputs named their command: results are still results.
    std::fs::remove_file(dir.join("paper").join(".crashsweep-output")).unwrap();
    let (code, err) = run(&[
        "plot".into(),
        out("sweep"),
        "--out".into(),
        out("paper"),
        "--force".into(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("holds a run's results"), "{err}");
}
