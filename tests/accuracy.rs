//! The adaptive solver's accuracy gate (`verify --accuracy`): against RK4 at a quarter of the
//! configured steps in f64, on the six paper cases and on random scenarios over the default
//! sweep ranges, every continuous metric within 0.1 % at the 99.9th percentile (the floors of
//! `floor_for`), booleans and statuses in 99.9 % of scenarios; and its cost: at least 10x
//! fewer right-hand sides than RK4 on the configured steps.

use crate::common;
use common::paper_config;
use crashsweep::jobs::accuracy::accuracy_report;

#[test]
fn adaptive_solver_meets_the_accuracy_gate_at_a_tenth_of_the_cost() {
    let cfg = paper_config(&[]);
    let n = std::env::var("CRASHSWEEP_ACCURACY_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let report = accuracy_report(&cfg, n, 1).expect("accuracy runs");
    println!("{}", report.text);
    for (name, adaptive, _) in &report.sets {
        let failures = adaptive.failures(&|i| format!("scenario {i}"));
        assert!(adaptive.ok(), "{name}:\n{}", failures.join("\n"));
    }
    assert_eq!(
        report.adaptive_failed_alone, 0,
        "no scenario fails only with dp5"
    );
    let (rk4, dp5) = report.rhs_per_scenario;
    assert!(
        rk4 / dp5 >= 10.0,
        "right-hand sides: rk4 {rk4:.0} vs dp5 {dp5:.0}"
    );
}
