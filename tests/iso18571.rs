//! ISO/TS 18571's rating (`stats::iso18571`) held to a public implementation: TU Graz's
//! `objective_rating_metrics` rates fifteen pairs of signals (its README's two examples, then
//! scale, offset, noise, shifts either way, crash pulses, damped oscillations, steps), and
//! ours agrees on every sub-rating and the overall rating to 1e-3. Needs a Python with
//! `objective_rating_metrics` (`CRASHSWEEP_PYTHON`); SKIP without, a failure in CI
//! (`CRASHSWEEP_REQUIRE_READERS=1`).

use crate::common::scratch_dir;
use crate::csv_readers::python;
use crashsweep::stats::iso18571::Iso18571;

#[test]
fn the_rating_agrees_with_objective_rating_metrics_to_1e_3() {
    let test = "the_rating_agrees_with_objective_rating_metrics_to_1e_3";
    let Some(py) = python("numpy, objective_rating_metrics", test) else {
        return;
    };
    let dir = scratch_dir("iso18571");
    let json = dir.join("oracle.json");
    let o = std::process::Command::new(&py)
        .arg(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/readers/iso18571_oracle.py"),
        )
        .arg(&json)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cases: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(cases.len(), 15);
    let series = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let iso = Iso18571::default();
    let mut worst = (0.0f64, String::new());
    for case in &cases {
        let name = case["name"].as_str().unwrap();
        let r = iso
            .rate(
                &series(&case["reference"]),
                &series(&case["comparison"]),
                1e-4,
            )
            .unwrap();
        for (what, ours) in [
            ("corridor", r.corridor),
            ("phase", r.phase),
            ("magnitude", r.magnitude),
            ("slope", r.slope),
            ("overall", r.overall),
        ] {
            let theirs = case[what].as_f64().unwrap();
            let d = (ours - theirs).abs();
            assert!(d <= 1e-3, "{name}: {what} {ours} against {theirs}");
            if d > worst.0 {
                worst = (d, format!("{name} {what}"));
            }
        }
        eprintln!(
            "{name}: overall {:.4} (shift {} samples)",
            r.overall, r.shift_samples
        );
    }
    eprintln!("largest difference {:.2e} ({})", worst.0, worst.1);
}
