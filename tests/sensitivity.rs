//! The `sensitivity` job end to end: the estimators on the analytic test functions against
//! their known indices, Morris' ranking, the streamed bootstrap against a direct computation,
//! shard + merge bit for bit, determinism, failed runs dropping exactly their base row, and
//! bad configs refused naming the key.

use crate::common;

use common::{files_of, run_cli, scratch_dir, sensitivity_with_rejected_runs, short_base};
use crashsweep::sensitivity::saltelli::analytic;
use crashsweep::stats::bootstrap::{poisson1_weight, BootstrapSums};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A CSV file as rows of (header → cell).
pub(crate) fn read_csv(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            header
                .iter()
                .cloned()
                .zip(rec.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}

pub(crate) fn f(row: &BTreeMap<String, String>, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = `{}` is not a number", row[key]))
}

pub(crate) fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Run `sensitivity CONFIG --out OUT` (plus `extra`), expecting success.
pub(crate) fn sensitivity(config: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "sensitivity",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--progress",
        "off",
    ];
    args.extend_from_slice(extra);
    let (code, err) = run_cli(&args);
    assert_eq!(code, Some(0), "sensitivity failed: {err}");
}

pub(crate) fn by_parameter(
    rows: &[BTreeMap<String, String>],
) -> BTreeMap<String, BTreeMap<String, String>> {
    rows.iter()
        .map(|r| (r["parameter"].clone(), r.clone()))
        .collect()
}

#[test]
fn ishigami_and_g_function_indices_match_the_analytic_values_at_n_2_14() {
    let dir = scratch_dir("sens-analytic");
    let cases: [(&str, Vec<f64>, Vec<f64>); 2] = [
        ("ishigami", analytic::ishigami_indices().0.to_vec(), {
            analytic::ishigami_indices().1.to_vec()
        }),
        (
            "g_function",
            analytic::g_function_indices(&crashsweep::sensitivity::config::G_FUNCTION_A).0,
            analytic::g_function_indices(&crashsweep::sensitivity::config::G_FUNCTION_A).1,
        ),
    ];
    for (model, s1, st) in cases {
        let cfg = write(
            &dir,
            &format!("{model}.toml"),
            &format!(
                "[sensitivity]\nseed = 5\nmethod = \"sobol\"\nmodel = \"{model}\"\nn = 16384\n"
            ),
        );
        let out = dir.join(model);
        sensitivity(&cfg, &out, &[]);
        let rows = by_parameter(&read_csv(&out.join("sobol.csv")));
        assert_eq!(rows.len(), s1.len());
        for (j, (s1, st)) in s1.iter().zip(&st).enumerate() {
            let r = &rows[&format!("x{}", j + 1)];
            assert_eq!(r["n_effective"], "16384");
            for (name, want) in [("S1", s1), ("ST", st)] {
                let (got, conf) = (f(r, name), f(r, &format!("{name}_conf")));
                assert!(
                    (got - want).abs() < 0.01,
                    "{model} {name} x{}: {got} vs analytic {want}",
                    j + 1
                );
                assert!(
                    (got - want).abs() <= conf,
                    "{model} {name} x{}: {got} ± {conf} misses {want}",
                    j + 1
                );
            }
        }
        // Convergence: the last row per parameter is the full design.
        let conv = read_csv(&out.join("convergence.csv"));
        let last = conv
            .iter()
            .find(|r| r["parameter"] == "x1" && r["n"] == "16384")
            .expect("N = 2^14 in convergence.csv");
        assert_eq!(last["S1"], rows["x1"]["S1"]);
        assert_eq!(
            conv.iter().filter(|r| r["parameter"] == "x1").count(),
            15,
            "N = 1, 2, 4, ..., 2^14"
        );
    }
}

#[test]
fn morris_ranks_the_g_function_factors_by_a() {
    let dir = scratch_dir("sens-morris");
    for optimal in ["", "optimal_from = 100\n"] {
        let cfg = write(
            &dir,
            "g.toml",
            &format!(
                "[sensitivity]\nseed = 3\nmethod = \"morris\"\nmodel = \"g_function\"\n\
                 trajectories = 40\nlevels = 4\n{optimal}"
            ),
        );
        let out = dir.join(format!("out{}", optimal.len()));
        sensitivity(&cfg, &out, &[]);
        let rows = by_parameter(&read_csv(&out.join("morris.csv")));
        let mu_star: Vec<f64> = (1..=8)
            .map(|k| f(&rows[&format!("x{k}")], "mu_star"))
            .collect();
        // a = 0, 1, 4.5, 9 strictly ordered, then the four a = 99 far below all of them.
        for k in 0..3 {
            assert!(mu_star[k] > mu_star[k + 1], "{optimal}: mu* {mu_star:?}");
        }
        let negligible = mu_star[4..].iter().cloned().fold(0.0, f64::max);
        assert!(negligible < mu_star[3] / 3.0, "{optimal}: mu* {mu_star:?}");
        for k in 1..=8 {
            let r = &rows[&format!("x{k}")];
            assert!(f(r, "mu_star") >= f(r, "mu").abs());
            assert!(f(r, "mu_star_conf") > 0.0);
            assert_eq!(r["n_effective"], "40");
        }
    }
}

/// The streamed bootstrap's sums equal the weighted sums computed directly from the Poisson
/// weights, and its resample estimates are the estimator applied to those sums.
#[test]
fn the_streamed_bootstrap_equals_the_direct_weighted_sums() {
    let (n, width, resamples, seed) = (300u64, 4, 20, 17);
    let terms = |i: u64| -> Vec<f64> {
        (0..width)
            .map(|k| crashsweep::sweep::rng::uniform01(2, i, k as u64) * (k + 1) as f64)
            .collect()
    };
    let mut boot = BootstrapSums::new(seed, resamples, width);
    (0..n).for_each(|i| boot.add_row(i, &terms(i)));
    boot.flush();
    for r in 0..resamples {
        let got = boot.resample(r, 0..width);
        for (k, g) in got.iter().enumerate() {
            let want: f64 = (0..n)
                .map(|i| poisson1_weight(seed, i, r as u64) as f64 * terms(i)[k])
                .sum();
            assert!(
                ((g - want) / want).abs() < 1e-12,
                "resample {r} term {k}: {g} vs {want}"
            );
        }
    }
}

/// The Morris statistics equal SALib's formulas on a fixed set of effects.
#[test]
fn morris_statistics_equal_salib_formulas() {
    use crashsweep::stats::design_failures::RunValues;
    use crashsweep::stats::morris_effects::MorrisGroup;
    let (d, r) = (2, 7);
    let mut g = MorrisGroup::new("all", d, 1);
    let mut effects: Vec<Vec<f64>> = vec![Vec::new(); d];
    for t in 0..r {
        let y: Vec<f64> = (0..=d)
            .map(|s| crashsweep::sweep::rng::uniform01(4, t, s as u64) * 10.0 - 5.0)
            .collect();
        let vals: Vec<Vec<f64>> = y.iter().map(|v| vec![*v]).collect();
        let runs: Vec<RunValues> = vals
            .iter()
            .map(|v| RunValues {
                status: 0,
                values: v,
            })
            .collect();
        // Factor 1 moves first (down), then factor 0 (up).
        let steps = [(1, -2.0 / 3.0), (0, 2.0 / 3.0)];
        g.add_trajectory(t, &runs, &steps);
        effects[1].push((y[1] - y[0]) / (-2.0 / 3.0));
        effects[0].push((y[2] - y[1]) / (2.0 / 3.0));
    }
    let stats = g.results(50, 0.95, 1);
    for (j, ee) in effects.iter().enumerate() {
        let n = ee.len() as f64;
        let mu = ee.iter().sum::<f64>() / n;
        let mu_star = ee.iter().map(|x| x.abs()).sum::<f64>() / n;
        let sigma = (ee.iter().map(|x| (x - mu) * (x - mu)).sum::<f64>() / (n - 1.0)).sqrt();
        let s = stats[0][j];
        for (got, want) in [(s.mu, mu), (s.mu_star, mu_star), (s.sigma, sigma)] {
            assert!(
                (got - want).abs() < 1e-12 * want.abs().max(1.0),
                "{got} vs {want}"
            );
        }
    }
}

pub(crate) fn shard_and_merge(dir: &Path, cfg: &Path, shards: u64, extra: &[&str]) -> PathBuf {
    let mut parts = Vec::new();
    for i in 0..shards {
        let out = dir.join(format!("shard{i}"));
        let spec = format!("{i}/{shards}");
        let mut args = vec!["--shard", spec.as_str()];
        args.extend_from_slice(extra);
        sensitivity(cfg, &out, &args);
        assert!(out.join("partial.json").exists());
        parts.push(out);
    }
    let merged = dir.join("merged");
    let mut args = vec!["merge".to_string(), merged.display().to_string()];
    // Any order.
    args.extend(parts.iter().rev().map(|p| p.display().to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (code, err) = run_cli(&args);
    assert_eq!(code, Some(0), "merge failed: {err}");
    merged
}

#[test]
fn shards_merge_to_the_single_run_bit_for_bit_for_every_method() {
    let dir = scratch_dir("sens-shards");
    let configs = [
        (
            "sobol",
            "[sensitivity]\nseed = 8\nmethod = \"sobol\"\nmodel = \"ishigami\"\nn = 1024\n\
             second_order = true\nresamples = 200\ndesign_csv = true\n",
        ),
        (
            "morris",
            "[sensitivity]\nseed = 8\nmethod = \"morris\"\nmodel = \"g_function\"\n\
             trajectories = 30\nlevels = 6\noptimal_from = 60\ndesign_csv = true\n",
        ),
    ];
    for (name, text) in configs {
        let sub = dir.join(name);
        std::fs::create_dir_all(&sub).unwrap();
        let cfg = write(&sub, "c.toml", text);
        let whole = sub.join("whole");
        sensitivity(&cfg, &whole, &[]);
        let merged = shard_and_merge(&sub, &cfg, 3, &[]);
        let (a, b) = (files_of(&whole), files_of(&merged));
        assert!(a.contains_key("design.csv"));
        assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
        for (k, v) in &a {
            assert!(
                *v == b[k],
                "{name}: {k} differs between one run and 3 merged shards"
            );
        }
        // Same thread count or not, the same bits.
        let one_thread = sub.join("one-thread");
        let o = common::cli()
            .env("RAYON_NUM_THREADS", "1")
            .args([
                "sensitivity",
                cfg.to_str().unwrap(),
                "--out",
                one_thread.to_str().unwrap(),
                "--progress",
                "off",
            ])
            .output()
            .unwrap();
        assert!(o.status.success());
        assert_eq!(files_of(&one_thread), a, "{name}: one thread differs");
    }
}

#[test]
fn a_failed_run_drops_exactly_its_base_row_and_shards_still_merge() {
    use crashsweep::stats::sobol_indices::SaltelliSums;
    let dir = scratch_dir("sens-failed");
    let n = 128;
    let cfg = sensitivity_with_rejected_runs(&dir, n);
    let whole = dir.join("whole");
    sensitivity(&cfg, &whole, &["--precision", "f32"]);
    let design = read_csv(&whole.join("design.csv"));
    assert_eq!(design.len() as u64, n * 4, "A, AB_1, AB_2, B per base row");
    // The rows with a failed run, from design.csv.
    let mut failed_rows = std::collections::BTreeSet::new();
    for r in &design {
        if r["status"] != "ok" {
            failed_rows.insert(r["base_row"].parse::<u64>().unwrap());
        }
    }
    assert!(
        !failed_rows.is_empty() && (failed_rows.len() as u64) < n / 2,
        "the wide mass must reject some but not most rows ({} of {n})",
        failed_rows.len()
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("manifest.json")).unwrap())
            .unwrap();
    let all = &manifest["groups"]["all"];
    assert_eq!(all["dropped"], failed_rows.len() as u64);
    assert_eq!(all["dropped_input_rejected"], failed_rows.len() as u64);
    assert_eq!(all["n_effective"], n - failed_rows.len() as u64);
    // Recompute HIC15's indices from design.csv without those rows: the same numbers.
    let mut sums = SaltelliSums::new(2, false);
    let val = |r: &BTreeMap<String, String>| f(r, "hic15");
    for row in 0..n {
        if failed_rows.contains(&row) {
            continue;
        }
        let runs: Vec<&BTreeMap<String, String>> = design
            .iter()
            .filter(|r| r["base_row"] == row.to_string())
            .collect();
        let m = |label: &str| val(runs.iter().find(|r| r["matrix"] == label).unwrap());
        sums.add_row(m("A"), m("B"), &[m("AB_1"), m("AB_2")], None);
    }
    let want = sums.indices();
    let sobol = read_csv(&whole.join("sobol.csv"));
    let hic: Vec<&BTreeMap<String, String>> =
        sobol.iter().filter(|r| r["output"] == "hic15").collect();
    assert_eq!(hic[0]["parameter"], "impact_speed_kmh");
    for (j, r) in hic.iter().enumerate() {
        assert_eq!(r["n_effective"], (n - failed_rows.len() as u64).to_string());
        assert!((f(r, "S1") - want.s1[j]).abs() < 1e-12, "S1 {j}");
        assert!((f(r, "ST") - want.st[j]).abs() < 1e-12, "ST {j}");
    }
    // Two shards (one block of base rows each) merge to the same files.
    let merged = shard_and_merge(&dir, &cfg, 2, &["--precision", "f32"]);
    assert_eq!(files_of(&merged), files_of(&whole));
}

#[test]
fn a_grid_runs_every_point_and_case_and_shards_merge() {
    let dir = scratch_dir("sens-grid");
    short_base(&dir);
    let cfg = write(
        &dir,
        "grid.toml",
        r#"[sensitivity]
base = "base.toml"
seed = 1
method = "grid"
backend = "cpu"
cases = [1, 6]

[grid.impact_speed_kmh]
lo = 40.0
hi = 60.0
points = 3

[grid."restraints.belt_total_stiffness_npm"]
values = [80000.0, 120000.0]

[nominal]
mass_kg = 1300.0
"#,
    );
    let whole = dir.join("whole");
    sensitivity(&cfg, &whole, &["--precision", "f32"]);
    let rows = read_csv(&whole.join("grid.csv"));
    assert_eq!(rows.len(), 3 * 2 * 2);
    assert_eq!(rows[0]["input_impact_speed_kmh"], "40.0");
    assert_eq!(rows[0]["case"], "1");
    assert_eq!(rows[1]["case"], "6");
    assert_eq!(
        rows[2]["input_restraints.belt_total_stiffness_npm"],
        "120000.0"
    );
    assert_eq!(rows[4]["input_impact_speed_kmh"], "50.0");
    assert!(rows
        .iter()
        .all(|r| r["status"] == "ok" && !r["hic15"].is_empty()));
    // HIC15 rises with speed at fixed stiffness and case.
    let hic = |k: usize| f(&rows[k], "hic15");
    assert!(hic(0) < hic(4) && hic(4) < hic(8));
    let merged = shard_and_merge(&dir, &cfg, 5, &["--precision", "f32"]);
    assert_eq!(files_of(&merged), files_of(&whole));
}

/// With a GPU: the batch size changes nothing, to the bit.
#[test]
fn gpu_designs_do_not_depend_on_the_batch_size() {
    let dir = scratch_dir("sens-gpu");
    let cfg = sensitivity_with_rejected_runs(&dir, 64);
    let mut outs = Vec::new();
    for batch in ["7", "256"] {
        let out = dir.join(format!("b{batch}"));
        let (code, err) = run_cli(&[
            "sensitivity",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--backend",
            "gpu",
            "--batch-size",
            batch,
            "--progress",
            "off",
        ]);
        if code != Some(0) {
            if std::env::var("CRASHSWEEP_REQUIRE_GPU").as_deref() == Ok("1") {
                panic!("CRASHSWEEP_REQUIRE_GPU=1 but the GPU run failed: {err}");
            }
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "SKIP gpu_designs_do_not_depend_on_the_batch_size: no GPU path ({})",
                err.trim()
            );
            return;
        }
        outs.push(files_of(&out));
    }
    assert_eq!(outs[0], outs[1]);
}

pub(crate) const CRASH_HEAD: &str = "[sensitivity]\nbase = \"base.toml\"\nseed = 1\n";
pub(crate) const SPEED: &str =
    "[inputs.impact_speed_kmh]\ndist = \"uniform\"\nlo = 40.0\nhi = 60.0\n";
pub(crate) const CASE: &str = "[inputs.case]\ndist = \"fixed\"\nvalue = 2\n";

/// 64 varied inputs (dotted keys of the base config, ±0.5 % around their values): the design
/// has 128 Sobol dimensions, every run resolves and integrates, every input gets its indices.
#[test]
fn a_design_of_64_inputs_runs_end_to_end() {
    use crashsweep::config::ranges::range_of;
    let dir = scratch_dir("sens-64");
    short_base(&dir);
    let base: toml::Table =
        toml::from_str(&std::fs::read_to_string(dir.join("base.toml")).unwrap()).unwrap();
    let mut keys = Vec::new();
    fn walk(t: &toml::Table, prefix: &str, out: &mut Vec<(String, f64)>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(sub) => walk(sub, &key, out),
                toml::Value::Float(x) => out.push((key, *x)),
                _ => {}
            }
        }
    }
    walk(&base, "", &mut keys);
    // Physics keys only (the schedule sets the run's cost; the criteria's windows must stay
    // whole multiples of their sample period), each with a range that holds the ±0.5 % band.
    let mut inputs = String::new();
    let mut count = 0;
    for (key, v) in keys {
        if key.starts_with("schedule.") || key.starts_with("criteria.") || v == 0.0 || count == 64 {
            continue;
        }
        let Some(r) = range_of(&key) else { continue };
        let (lo, hi) = (v.min(v * 0.995), v.max(v * 1.005));
        if r.integer || !r.contains_interval(lo, hi) {
            continue;
        }
        inputs.push_str(&format!(
            "[inputs.\"{key}\"]\ndist = \"uniform\"\nlo = {lo:?}\nhi = {hi:?}\n"
        ));
        count += 1;
    }
    assert_eq!(count, 64, "the paper config has 64 physics keys to vary");
    let cfg = write(
        &dir,
        "d64.toml",
        &format!(
            "[sensitivity]\nbase = \"base.toml\"\nseed = 4\nmethod = \"sobol\"\nn = 2\n\
             resamples = 10\nbackend = \"cpu\"\n\n[inputs.case]\ndist = \"fixed\"\nvalue = 5\n\
             {inputs}"
        ),
    );
    let out = dir.join("out");
    sensitivity(&cfg, &out, &["--precision", "f32"]);
    let rows = read_csv(&out.join("sobol.csv"));
    let params: std::collections::BTreeSet<&str> =
        rows.iter().map(|r| r["parameter"].as_str()).collect();
    assert_eq!(params.len(), 64);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["D"], 64);
    assert_eq!(manifest["runs"], 2 * 66);
    assert_eq!(manifest["groups"]["all"]["dropped"], 0);
}

/// `by_case = true`: one analysis per listed case, each run in its group's case.
#[test]
fn by_case_runs_one_analysis_per_case() {
    let dir = scratch_dir("sens-by-case");
    short_base(&dir);
    let cfg = write(
        &dir,
        "c.toml",
        &format!(
            "{CRASH_HEAD}method = \"sobol\"\nn = 8\nresamples = 20\nbackend = \"cpu\"\n\
             by_case = true\ncases = [1, 6]\ndesign_csv = true\n{SPEED}"
        ),
    );
    let out = dir.join("out");
    sensitivity(&cfg, &out, &["--precision", "f32"]);
    let sobol = read_csv(&out.join("sobol.csv"));
    let groups: std::collections::BTreeSet<&str> =
        sobol.iter().map(|r| r["group"].as_str()).collect();
    assert_eq!(groups, ["case1", "case6"].into_iter().collect());
    let design = read_csv(&out.join("design.csv"));
    assert_eq!(design.len(), 2 * 8 * 3);
    for r in &design {
        assert_eq!(format!("case{}", r["case"]), r["group"]);
    }
    // The same design in both groups: the same inputs row for row.
    let (c1, c6): (Vec<_>, Vec<_>) = design.iter().partition(|r| r["group"] == "case1");
    for (a, b) in c1.iter().zip(&c6) {
        assert_eq!(a["input_impact_speed_kmh"], b["input_impact_speed_kmh"]);
    }
    // Free rolling (case 1) and EB + ABS + UPC (case 6) do not give the same indices.
    let s1 = |g: &str| {
        sobol
            .iter()
            .find(|r| r["group"] == g && r["output"] == "v0_kmh")
            .unwrap()["S1"]
            .clone()
    };
    assert_ne!(s1("case1"), s1("case6"));
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    assert_eq!(manifest["groups"]["case1"]["units"], 8);
    assert_eq!(manifest["groups"]["case6"]["units"], 8);
}
