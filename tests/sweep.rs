//! Monte Carlo sweeps: determinism, sharding and merge, interval coverage, the sampled
//! distributions, stratification of the plans, and bad sweep configs.

use crashsweep::backend::Runner;
use crashsweep::cpu::Precision;
use crashsweep::stats::aggregate::aggregate_sweep;
use crashsweep::stats::interval::clopper_pearson;
use crashsweep::stats::SweepAgg;
use crashsweep::sweep::config::load_sweep;
use crashsweep::sweep::dist::Dist;
use crashsweep::sweep::plan::Plan;
use crashsweep::sweep::run::{draw, Shard};
use statrs::distribution::{Continuous, ContinuousCDF, LogNormal, Normal, Triangular};
use std::path::{Path, PathBuf};

use crate::common;
use common::short_sweep;
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("crashsweep-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn aggregate(path: &Path, shard: Shard, threads: usize) -> SweepAgg {
    let sweep = load_sweep(path).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| aggregate_sweep(&sweep, &mut Runner::Cpu(Precision::F32), shard).unwrap())
}

#[test]
fn results_do_not_depend_on_threads_or_shard_split() {
    let dir = scratch("determinism");
    let path = short_sweep(&dir, 90, "sobol", "");
    let whole = aggregate(&path, Shard::WHOLE, 2);
    assert_eq!(whole.groups["all"].scenarios, 90);
    assert_eq!(
        aggregate(&path, Shard::WHOLE, 1),
        whole,
        "one thread vs two"
    );
    for parts in [2u64, 3, 7] {
        let mut merged = aggregate(
            &path,
            Shard {
                index: 0,
                count: parts,
            },
            2,
        );
        for i in 1..parts {
            merged.merge(&aggregate(
                &path,
                Shard {
                    index: i,
                    count: parts,
                },
                1,
            ));
        }
        assert_eq!(
            merged, whole,
            "{parts} shards merged equal the single run exactly"
        );
    }
    // Scenario i's inputs depend only on (seed, i): the same from a fresh load, different for
    // another scenario or another seed, and each input the quantile of the plan's number.
    let sweep = load_sweep(&path).unwrap();
    let again = load_sweep(&path).unwrap();
    let d41 = draw(&sweep, 41);
    assert_eq!(d41, draw(&again, 41));
    assert_ne!(d41.values, draw(&sweep, 42).values);
    let s = &sweep.file.sweep;
    for (d, dist) in sweep.file.inputs.values().enumerate() {
        assert_eq!(
            d41.values[d].to_bits(),
            dist.quantile(s.plan.unit(s.seed, s.n, 41, d)).to_bits()
        );
    }
    let mut reseeded = sweep.clone();
    reseeded.file.sweep.seed += 1;
    assert_ne!(d41.values, draw(&reseeded, 41).values);
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_crashsweep"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// `crashsweep sweep CONFIG --out OUT` and any further arguments.
fn sweep_cmd(config: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = bin();
    c.arg("sweep").arg(config).arg("--out").arg(out).args(extra);
    c
}

#[test]
fn merge_of_shards_gives_the_single_run_files_and_refuses_bad_sets() {
    let dir = scratch("merge");
    let path = short_sweep(&dir, 60, "lhs", "");
    let run = |args: &[&str]| {
        let o = bin().args(args).output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let p = path.to_str().unwrap();
    let whole = dir.join("whole");
    let (code, err) = run(&[
        "sweep",
        p,
        "--out",
        whole.to_str().unwrap(),
        "--precision",
        "f32",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("sweep: 60 scenarios"), "final line: {err}");
    let shards: Vec<PathBuf> = (0..3).map(|i| dir.join(format!("s{i}"))).collect();
    for (i, s) in shards.iter().enumerate() {
        let (code, err) = run(&[
            "sweep",
            p,
            "--out",
            s.to_str().unwrap(),
            "--shard",
            &format!("{i}/3"),
            "--precision",
            "f32",
        ]);
        assert_eq!(code, Some(0), "{err}");
        assert!(s.join("partial.json").exists() && !s.join("summary.csv").exists());
    }
    let merged = dir.join("merged");
    let mut args = vec!["merge", merged.to_str().unwrap()];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    let (code, err) = run(&args);
    assert_eq!(code, Some(0), "{err}");
    for f in [
        "summary.csv",
        "exceedance.csv",
        "risk.csv",
        "histograms.csv",
    ] {
        let a = std::fs::read_to_string(whole.join(f)).unwrap();
        let b = std::fs::read_to_string(merged.join(f)).unwrap();
        assert_eq!(a, b, "{f}: merged shards equal the single run");
    }
    let manifest = std::fs::read_to_string(whole.join("manifest.json")).unwrap();
    for key in [
        "\"version\"",
        "\"seed\"",
        "\"n\"",
        "\"failed\"",
        "\"wall_time_s\"",
        "\"scenarios_per_s\"",
        "\"backend\"",
        "\"sweep_config\"",
    ] {
        assert!(manifest.contains(key), "manifest lacks {key}");
    }
    // A missing shard, a duplicated one, and a shard of another config are refused by name.
    let (code, err) = run(&[
        "merge",
        dir.join("m2").to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[2].to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2));
    assert!(err.contains("missing shards 1 of 3"), "{err}");
    let (code, err) = run(&[
        "merge",
        dir.join("m3").to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
        shards[2].to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2));
    assert!(err.contains("duplicated shards: 0"), "{err}");
    let other = scratch("merge-other");
    let opath = short_sweep(&other, 60, "lhs", "");
    std::fs::write(
        &opath,
        std::fs::read_to_string(&opath)
            .unwrap()
            .replace("seed = 99", "seed = 100"),
    )
    .unwrap();
    let os = other.join("s1");
    let (code, err) = run(&[
        "sweep",
        opath.to_str().unwrap(),
        "--out",
        os.to_str().unwrap(),
        "--shard",
        "1/3",
        "--precision",
        "f32",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let (code, err) = run(&[
        "merge",
        dir.join("m4").to_str().unwrap(),
        shards[0].to_str().unwrap(),
        os.to_str().unwrap(),
        shards[2].to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2));
    assert!(err.contains("different sweep config"), "{err}");
    // An existing output is not replaced without --force.
    let (code, err) = run(&["sweep", p, "--out", whole.to_str().unwrap()]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--force"), "{err}");
}

#[test]
fn clopper_pearson_covers_at_least_the_nominal_rate() {
    // Synthetic Bernoulli data from a counter-based generator: coverage of the true p.
    for &p in &[0.01, 0.1, 0.5] {
        for &n in &[50u64, 400] {
            let trials = 2000;
            let mut covered = 0;
            for t in 0..trials {
                let k = (0..n)
                    .filter(|&j| crashsweep::sweep::rng::uniform01(t, j, 77) < p)
                    .count() as u64;
                let (lo, hi) = clopper_pearson(k, n, 0.95);
                if lo <= p && p <= hi {
                    covered += 1;
                }
            }
            let rate = covered as f64 / trials as f64;
            // Exact intervals are conservative: at least 95 % (less 3 binomial sigmas of the
            // 2000-trial estimate), and not the trivial [0, 1].
            assert!(
                rate >= 0.95 - 3.0 * (0.95 * 0.05 / trials as f64).sqrt(),
                "p {p} n {n}: coverage {rate}"
            );
            assert!(rate < 0.999, "p {p} n {n}: coverage {rate} (too wide)");
        }
    }
    assert_eq!(clopper_pearson(0, 10, 0.95).0, 0.0);
    assert_eq!(clopper_pearson(10, 10, 0.95).1, 1.0);
}

type Cdf = Box<dyn Fn(f64) -> f64>;

/// Kolmogorov–Smirnov distance of a sample from a CDF.
fn ks(mut xs: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len() as f64;
    xs.iter()
        .enumerate()
        .map(|(i, x)| {
            (cdf(*x) - i as f64 / n)
                .abs()
                .max((cdf(*x) - (i + 1) as f64 / n).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn sampled_inputs_have_the_configured_distributions() {
    let n = 20_000u64;
    let cases: Vec<(Dist, Cdf, f64, f64)> = vec![
        (
            Dist::Uniform { lo: 40.0, hi: 64.0 },
            Box::new(|x: f64| ((x - 40.0) / 24.0).clamp(0.0, 1.0)),
            52.0,
            24.0f64.powi(2) / 12.0,
        ),
        (
            Dist::Normal {
                mean: 1250.0,
                sd: 80.0,
                out_of_range: None,
            },
            {
                let d = Normal::new(1250.0, 80.0).unwrap();
                Box::new(move |x| d.cdf(x))
            },
            1250.0,
            6400.0,
        ),
        (
            Dist::Lognormal {
                mu: 0.0,
                sigma: 0.2,
                out_of_range: None,
            },
            {
                let d = LogNormal::new(0.0, 0.2).unwrap();
                Box::new(move |x| d.cdf(x))
            },
            (0.02f64).exp(),
            ((0.04f64).exp() - 1.0) * (0.04f64).exp(),
        ),
        (
            Dist::Triangular {
                lo: 0.85,
                mode: 1.0,
                hi: 1.15,
            },
            {
                let d = Triangular::new(0.85, 1.15, 1.0).unwrap();
                Box::new(move |x| d.cdf(x))
            },
            1.0,
            (0.85f64.powi(2) + 1.15f64.powi(2) + 1.0 - 0.85 * 1.15 - 0.85 - 1.15) / 18.0,
        ),
    ];
    for plan in [Plan::Random, Plan::Lhs, Plan::Sobol] {
        for (dist, cdf, mean, var) in &cases {
            let xs: Vec<f64> = (0..n)
                .map(|i| dist.quantile(plan.unit(5, n, i, 2)))
                .collect();
            let m = xs.iter().sum::<f64>() / n as f64;
            let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
            assert!(
                (m - mean).abs() < 4.0 * (var / n as f64).sqrt(),
                "{plan:?} {dist:?}: mean {m} vs {mean}"
            );
            assert!(
                (v / var - 1.0).abs() < 0.05,
                "{plan:?} {dist:?}: variance {v} vs {var}"
            );
            // KS at the 1 % level for plain random; the stratified plans sit far closer.
            let d = ks(xs, cdf);
            assert!(
                d < 1.63 / (n as f64).sqrt(),
                "{plan:?} {dist:?}: KS distance {d}"
            );
        }
    }
    // Truncated normal stays inside, with the truncated mean; discrete hits its weights.
    let t = Dist::TruncatedNormal {
        mean: 0.0,
        sd: 1.0,
        lo: -1.0,
        hi: 2.0,
    };
    let xs: Vec<f64> = (0..n)
        .map(|i| t.quantile(Plan::Random.unit(3, n, i, 0)))
        .collect();
    assert!(xs.iter().all(|x| (-1.0..=2.0).contains(x)));
    let nd = Normal::new(0.0, 1.0).unwrap();
    let z = nd.cdf(2.0) - nd.cdf(-1.0);
    let want = (nd.pdf(-1.0) - nd.pdf(2.0)) / z;
    let got = xs.iter().sum::<f64>() / n as f64;
    assert!((got - want).abs() < 0.02, "truncated mean {got} vs {want}");
    let disc = Dist::Discrete {
        values: vec![1.0, 2.0, 3.0],
        weights: Some(vec![1.0, 2.0, 1.0]),
    };
    let twos = (0..n)
        .filter(|&i| disc.quantile(Plan::Random.unit(3, n, i, 1)) == 2.0)
        .count() as f64
        / n as f64;
    assert!((twos - 0.5).abs() < 0.02, "discrete weight {twos}");
}

#[test]
fn latin_hypercube_and_sobol_stratify() {
    let n = 1024u64;
    for dim in 0..6 {
        let mut lhs: Vec<u64> = (0..n)
            .map(|i| (Plan::Lhs.unit(9, n, i, dim) * n as f64) as u64)
            .collect();
        lhs.sort();
        assert_eq!(
            lhs,
            (0..n).collect::<Vec<_>>(),
            "LHS dim {dim}: one point per stratum"
        );
        let mut sob: Vec<u64> = (0..n)
            .map(|i| (Plan::Sobol.unit(9, n, i, dim) * n as f64) as u64)
            .collect();
        sob.sort();
        assert_eq!(
            sob,
            (0..n).collect::<Vec<_>>(),
            "Sobol dim {dim}: one point per 1/1024 stratum"
        );
    }
    // Sobol's first two dimensions form a (0, 2)-net: one point in each of 32 x 32 cells.
    let mut cells = vec![0u32; 1024];
    for i in 0..n {
        let (a, b) = (Plan::Sobol.unit(9, n, i, 0), Plan::Sobol.unit(9, n, i, 1));
        cells[(a * 32.0) as usize * 32 + (b * 32.0) as usize] += 1;
    }
    assert!(
        cells.iter().all(|&c| c == 1),
        "2-D stratification of the first two Sobol dimensions"
    );
    // Plain random does not stratify (a sanity check that the test can fail).
    let mut rnd: Vec<u64> = (0..n)
        .map(|i| (Plan::Random.unit(9, n, i, 0) * n as f64) as u64)
        .collect();
    rnd.sort();
    rnd.dedup();
    assert!(rnd.len() < n as usize);
}

#[test]
fn bad_sweep_configs_are_rejected_naming_the_key() {
    let cases: [(&str, &str, &str, &[&str]); 6] = [
        (
            "dist",
            "dist = \"uniform\"\nlo = 40.0",
            "dist = \"gaussian\"\nlo = 40.0",
            &["unknown variant", "gaussian"],
        ),
        (
            "param",
            "[inputs.\"rails.force_scale\"]",
            "[inputs.\"rails.crumple\"]",
            &["inputs.rails.crumple", "unknown parameter"],
        ),
        (
            "lohi",
            "lo = 40.0\nhi = 64.0",
            "lo = 64.0\nhi = 40.0",
            &["inputs.impact_speed_kmh.lo", "above hi"],
        ),
        (
            "sd",
            "sd = 80.0",
            "sd = -80.0",
            &["inputs.mass_kg.sd", "> 0"],
        ),
        ("n", "n = 30", "n = 0", &["sweep.n"]),
        (
            "case",
            "values = [1, 2, 3, 4, 5, 6]",
            "values = [1, 2, 7]",
            &["inputs.case", "case 7"],
        ),
    ];
    for (name, from, to, needles) in cases {
        let dir = scratch(&format!("bad-{name}"));
        let path = short_sweep(&dir, 30, "random", "");
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains(from), "{name}: fixture");
        std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
        let out = dir.join("out");
        let o = sweep_cmd(&path, &out, &[]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains("sweep.toml"), "{name}: names the file: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: `{n}` in {err}");
        }
        assert!(!out.exists(), "{name}: nothing written");
    }
}

#[test]
fn shard_index_comes_from_the_job_array_when_not_given() {
    let dir = scratch("env-shard");
    let path = short_sweep(&dir, 12, "random", "");
    let out = dir.join("slurm");
    let o = sweep_cmd(&path, &out, &["--precision", "f32"])
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_ARRAY_TASK_COUNT", "3")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let manifest = std::fs::read_to_string(out.join("manifest.json")).unwrap();
    assert!(
        manifest.contains("\"index\": 2") && manifest.contains("\"count\": 3"),
        "{manifest}"
    );
    assert!(out.join("partial.json").exists());
    let out = dir.join("k8s");
    let o = sweep_cmd(&path, &out, &["--precision", "f32"])
        .env("JOB_COMPLETION_INDEX", "1")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "the shard count must be given");
    assert!(String::from_utf8_lossy(&o.stderr).contains("CRASHSWEEP_SHARDS"));
}

#[test]
fn sobol_has_1024_dimensions_each_stratified_and_the_first_16_unchanged() {
    use crashsweep::sweep::joe_kuo::JOE_KUO;
    use crashsweep::sweep::plan::{sobol_bits, SOBOL_DIMS};
    assert_eq!(SOBOL_DIMS, 1024);
    // The hand-written table the plan used before (dimensions 2..16): sweeps with up to 16
    // inputs draw exactly what they drew.
    let before: [(u32, u32, [u32; 6]); 15] = [
        (1, 0, [1, 0, 0, 0, 0, 0]),
        (2, 1, [1, 3, 0, 0, 0, 0]),
        (3, 1, [1, 3, 1, 0, 0, 0]),
        (3, 2, [1, 1, 1, 0, 0, 0]),
        (4, 1, [1, 1, 3, 3, 0, 0]),
        (4, 4, [1, 3, 5, 13, 0, 0]),
        (5, 2, [1, 1, 5, 5, 17, 0]),
        (5, 4, [1, 1, 5, 5, 5, 0]),
        (5, 7, [1, 1, 7, 11, 19, 0]),
        (5, 11, [1, 1, 5, 1, 1, 0]),
        (5, 13, [1, 1, 1, 3, 11, 0]),
        (5, 14, [1, 3, 5, 5, 31, 0]),
        (6, 1, [1, 3, 3, 9, 7, 49]),
        (6, 13, [1, 1, 1, 15, 21, 21]),
        (6, 16, [1, 3, 1, 13, 27, 49]),
    ];
    for (k, (s, a, m)) in before.iter().enumerate() {
        assert_eq!(
            (JOE_KUO[k].0, JOE_KUO[k].1),
            (*s, *a),
            "dimension {}",
            k + 2
        );
        assert_eq!(&JOE_KUO[k].2[..6], &m[..], "dimension {}", k + 2);
    }
    // Every dimension's first 2^m points are a (0, m, 1)-net: one point per 1/2^m stratum.
    let n = 4096u32;
    for dim in [16, 17, 63, 127, 255, 511, 777, 1023] {
        let mut strata: Vec<u32> = (0..n).map(|i| sobol_bits(i, dim) >> 20).collect();
        strata.sort();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "dimension {dim}");
    }
    // Distinct dimensions are distinct sequences.
    let seq = |d| (1..64).map(|i| sobol_bits(i, d)).collect::<Vec<_>>();
    assert_ne!(seq(500), seq(501));
}
