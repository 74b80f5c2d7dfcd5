//! The CSV files as pandas and DuckDB read them: statuses no reader takes for missing values,
//! float columns typed as floats, and statistics that a reader recomputes from scenarios.csv.
//! Needs a Python with pandas and duckdb (`CRASHSWEEP_PYTHON`, else `python3`); without one
//! the test prints SKIP, and fails when `CRASHSWEEP_REQUIRE_READERS=1` (CI).

use crate::common;
use common::{
    edit_file, run_cli, scratch_dir, sensitivity_with_rejected_runs, sweep_cli,
    sweep_with_rejected_draws,
};
use crashsweep::catalogue::status_text;
use crashsweep::model::outputs::*;
use crashsweep::model::Outputs;

#[test]
fn status_names_are_words_no_reader_takes_for_missing() {
    let with = |status: u32| {
        status_text(&Outputs {
            status,
            ..bytemuck::Zeroable::zeroed()
        })
    };
    assert_eq!(with(0), "ok");
    assert_eq!(with(STATUS_NAN), "non_finite");
    assert_eq!(
        with(STATUS_NAN | STATUS_ENERGY_RESIDUAL),
        "non_finite+energy_residual"
    );
    assert_eq!(with(STATUS_V0_NOT_CONVERGED), "v0_not_converged");
    assert_eq!(with(STATUS_INPUT_REJECTED), "input_rejected");
}

/// The Python to run the reader scripts with, if it imports `modules`; else SKIP (or, with
/// `CRASHSWEEP_REQUIRE_READERS=1`, fail) naming the test.
pub(crate) fn python(modules: &str, test: &str) -> Option<String> {
    let py = std::env::var("CRASHSWEEP_PYTHON").unwrap_or_else(|_| "python3".into());
    let ok = std::process::Command::new(&py)
        .args(["-c", &format!("import {modules}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if ok {
        return Some(py);
    }
    let why = format!("no Python with {modules} (set CRASHSWEEP_PYTHON)");
    if std::env::var("CRASHSWEEP_REQUIRE_READERS").as_deref() == Ok("1") {
        panic!("CRASHSWEEP_REQUIRE_READERS=1 but {why}");
    }
    eprintln!("SKIP {test}: {why}");
    None
}

/// Run a reader script on an output directory; it must succeed.
fn run_script(py: &str, script: &str, dir: &std::path::Path) {
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(script);
    let o = std::process::Command::new(py)
        .arg(script)
        .arg(dir)
        .output()
        .unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{said}");
    eprintln!("{said}");
}

#[test]
fn pandas_and_duckdb_read_the_sweep_files_as_typed_and_recompute_the_statistics() {
    let Some(py) = python(
        "pandas, duckdb",
        "pandas_and_duckdb_read_the_sweep_files_as_typed_and_recompute_the_statistics",
    ) else {
        return;
    };
    let dir = scratch_dir("readers");
    // Draws below 300 kg are rejected; a tight energy check fails the EB cases: the files hold
    // ok, input_rejected and energy_residual rows.
    let config = sweep_with_rejected_draws(&dir, 240);
    // On RK4's schedule, where only the EB cases' balance misses 1e-12 (the adaptive solver's
    // residuals are all its energy integrals' error, 1e-9 to 1e-8).
    edit_file(
        &dir.join("base.toml"),
        "energy_residual_tolerance = 0.005",
        "energy_residual_tolerance = 1e-12",
    );
    edit_file(
        &dir.join("base.toml"),
        "method = \"dp5\"",
        "method = \"rk4\"",
    );
    let out = dir.join("out");
    let (code, err) = sweep_cli(&config, &out, &[]);
    assert_eq!(code, Some(0), "{err}");
    run_script(&py, "tests/readers/check_csv.py", &out);
}

/// design.csv is what SALib needs: its `sobol.analyze` on a group's output column, in the
/// file's row order (failed base rows dropped), gives sobol.csv's and sobol2.csv's indices.
#[test]
fn salib_recomputes_the_sobol_indices_from_design_csv() {
    let Some(py) = python(
        "pandas, SALib",
        "salib_recomputes_the_sobol_indices_from_design_csv",
    ) else {
        return;
    };
    let dir = scratch_dir("readers-salib");
    let ishigami = dir.join("ishigami.toml");
    std::fs::write(
        &ishigami,
        "[sensitivity]\nseed = 2\nmethod = \"sobol\"\nmodel = \"ishigami\"\nn = 256\n\
         second_order = true\nresamples = 50\ndesign_csv = true\n",
    )
    .unwrap();
    let crash = sensitivity_with_rejected_runs(&dir, 64);
    // Inputs varied by a few parts in 10⁵: every output's mean is some 10⁴ times its spread,
    // where sums of raw squares would lose 8 digits of the variance (the sums are shifted).
    let narrow = dir.join("narrow.toml");
    std::fs::write(
        &narrow,
        "[sensitivity]\nbase = \"base.toml\"\nseed = 3\nmethod = \"sobol\"\nn = 64\n\
         second_order = true\nresamples = 20\nbackend = \"cpu\"\ndesign_csv = true\n\n\
         [inputs.case]\ndist = \"fixed\"\nvalue = 2\n\n\
         [inputs.impact_speed_kmh]\ndist = \"uniform\"\nlo = 50.0\nhi = 50.002\n\n\
         [inputs.mass_kg]\ndist = \"uniform\"\nlo = 1200.0\nhi = 1200.05\n",
    )
    .unwrap();
    for (cfg, extra) in [
        (&ishigami, vec![]),
        (&crash, vec!["--precision", "f32"]),
        (&narrow, vec![]),
    ] {
        let out = dir.join(cfg.file_stem().unwrap());
        let mut args = vec![
            "sensitivity",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--progress",
            "off",
        ];
        args.extend(extra);
        let (code, err) = run_cli(&args);
        assert_eq!(code, Some(0), "{err}");
        run_script(&py, "tests/readers/check_salib.py", &out);
    }
}
