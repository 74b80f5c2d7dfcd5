//! `benches/device.sh` at CI size on whatever adapter there is (lavapipe in CI), and `auto`'s
//! choice on a machine whose best adapter is a CPU device. Without an adapter both print SKIP
//! and why; with CRASHSWEEP_REQUIRE_GPU=1 they fail.

use crate::common::{cli, scratch_dir};
use crashsweep::gpu::GpuContext;
use std::path::Path;

/// The best adapter's name and whether it is a CPU device, or SKIP.
fn adapter(test: &str) -> Option<(String, bool)> {
    match GpuContext::open(None) {
        Ok(ctx) => Some((
            ctx.summary.name.clone(),
            ctx.summary.device_type == wgpu::DeviceType::Cpu,
        )),
        Err(e) => {
            if std::env::var("CRASHSWEEP_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("{test}: CRASHSWEEP_REQUIRE_GPU=1 but no adapter: {e}");
            }
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "SKIP {test}: no GPU adapter ({e})");
            None
        }
    }
}

#[test]
fn the_device_script_writes_its_table_and_refuses_a_cpu_device_unless_told() {
    let Some((name, cpu_device)) = adapter("device_script") else {
        return;
    };
    let out = scratch_dir("device-script");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/device.sh");
    let run = |extra: &[&str]| {
        std::process::Command::new("bash")
            .arg(&script)
            .args(["--out", out.to_str().unwrap()])
            .args([
                "--sweep-n",
                "64",
                "--sensitivity-n",
                "8",
                "--verify-n",
                "32",
            ])
            .args(extra)
            .env("CRASHSWEEP_BIN", env!("CARGO_BIN_EXE_crashsweep"))
            .output()
            .unwrap()
    };
    if cpu_device {
        let refused = run(&[]);
        assert_eq!(refused.status.code(), Some(3), "a CPU device is refused");
        assert!(String::from_utf8_lossy(&refused.stderr).contains("--accept-cpu-adapter"));
        assert!(!out.join("device.md").exists(), "nothing run, no table");
    }
    let o = run(&["--accept-cpu-adapter"]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let table = std::fs::read_to_string(out.join("device.md")).unwrap();
    for part in ["| sweep", "| sensitivity", "| verify --n 32"] {
        let row = table
            .lines()
            .find(|l| l.starts_with(part))
            .unwrap_or_else(|| panic!("no row `{part}` in\n{table}"));
        assert!(row.contains(&name), "{row}");
        assert!(row.contains("exit 0"), "{row}");
        // scenarios/s: a positive number in the fifth column.
        let rate: f64 = row.split('|').nth(5).unwrap().trim().parse().unwrap();
        assert!(rate > 0.0, "{row}");
    }
    assert!(table.contains("verify --n 32"), "{table}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn auto_takes_a_cpu_device_only_where_it_was_measured_faster() {
    let Some((name, cpu_device)) = adapter("auto_backend") else {
        return;
    };
    let cache = scratch_dir("auto-cache");
    let first_lines = |cache_json: Option<String>| {
        let _ = std::fs::remove_dir_all(&cache);
        std::fs::create_dir_all(&cache).unwrap();
        if let Some(j) = cache_json {
            std::fs::write(cache.join("auto-backend.json"), j).unwrap();
        }
        // One rolling case (the backend's choice is all this looks at).
        let out = cache.join("run");
        let o = cli()
            .args([
                "run",
                "--config",
                "configs/paper.toml",
                "--case",
                "1",
                "--backend",
                "auto",
            ])
            .args(["--out", out.to_str().unwrap()])
            .env("CRASHSWEEP_CACHE_DIR", &cache)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr)
            .lines()
            .take(2)
            .collect::<Vec<_>>()
            .join("\n")
    };
    let entry = |gpu: f64, cpu: f64| {
        format!(
            r#"[{{"version": "{}", "cpu_model": "{}", "scenarios": 600,
               "measured": {{"adapter": "{name}", "cpu_scenarios_per_s": {cpu},
                             "gpu_scenarios_per_s": {gpu}}}}}]"#,
            env!("CARGO_PKG_VERSION"),
            crashsweep::jobs::auto_backend::cpu_model()
        )
    };
    let uncalibrated = first_lines(None);
    let slower = first_lines(Some(entry(100.0, 200.0)));
    let faster = first_lines(Some(entry(300.0, 200.0)));
    if cpu_device {
        for (lines, why) in [
            (&uncalibrated, "not measured faster"),
            (&slower, "measured 100 scenarios/s here against 200"),
        ] {
            assert!(lines.starts_with("auto: the CPU path"), "{lines}");
            assert!(lines.contains(why), "{lines}");
            assert!(lines.contains("backend: cpu f64"), "{lines}");
        }
        assert!(faster.starts_with("auto: "), "{faster}");
        assert!(
            faster.contains("measured 300 scenarios/s here against 200"),
            "{faster}"
        );
        assert!(faster.contains("backend: gpu f32"), "{faster}");
    } else {
        for lines in [&uncalibrated, &slower, &faster] {
            assert!(
                lines.contains("backend: gpu f32"),
                "a GPU is always taken: {lines}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&cache);
}
