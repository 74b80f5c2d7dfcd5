//! CMA-ES (`analysis::cmaes`) held to pycma: on the 10-D sphere and Rosenbrock, the median
//! evaluations to 1e-8 over 10 seeds within 2× of pycma's; on the 10-D Rastrigin with IPOP
//! restarts and 2·10⁵ evaluations, the global optimum (1e-8) in at least as many of 10 seeds
//! as pycma; its default bound transformation to 1e-12 of the box. Needs a Python with `cma`
//! (`CRASHSWEEP_PYTHON`); SKIP without, a failure in CI (`CRASHSWEEP_REQUIRE_READERS=1`).
//! Also: one seed gives the same search bit for bit, and a bounded search finds an optimum on
//! the bounds.

use crate::csv_readers::python;
use crashsweep::analysis::bounds::Bound;
use crashsweep::analysis::cmaes::{minimize, minimize_bounded, Found, Ipop};

fn sphere(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

fn rosenbrock(x: &[f64]) -> f64 {
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|v| v * v - 10.0 * (std::f64::consts::TAU * v).cos())
            .sum::<f64>()
}

fn run(f: fn(&[f64]) -> f64, x0: &[f64], sigma0: f64, restarts: u32, max: u64, seed: u64) -> Found {
    let options = Ipop {
        sigma0,
        max_evals: max,
        target: 1e-8,
        restarts,
        seed,
        ..Default::default()
    };
    minimize(x0, options, &mut |xs| xs.iter().map(|x| f(x)).collect())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2] + v[(v.len() - 1) / 2]) / 2.0
}

/// Evaluations to 1e-8 of the seeds that reached it (a seed that did not counts as the most).
fn evaluations(found: &[Found]) -> Vec<f64> {
    found
        .iter()
        .map(|f| {
            if f.best_value <= 1e-8 {
                f.evaluations as f64
            } else {
                f64::INFINITY
            }
        })
        .collect()
}

#[test]
fn one_seed_gives_the_same_search_and_the_sphere_is_solved() {
    let a = run(sphere, &[1.0; 10], 0.5, 0, 100_000, 3);
    let b = run(sphere, &[1.0; 10], 0.5, 0, 100_000, 3);
    assert_eq!(a, b);
    assert!(a.best_value <= 1e-8, "{a:?}");
    assert_ne!(a, run(sphere, &[1.0; 10], 0.5, 0, 100_000, 4));
}

#[test]
fn cma_es_does_as_well_as_pycma() {
    let Some(py) = python("numpy, cma", "cma_es_does_as_well_as_pycma") else {
        return;
    };
    let o = std::process::Command::new(&py)
        .arg(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/readers/pycma_reference.py"),
        )
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let theirs: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let of = |k: &str| -> Vec<f64> {
        theirs[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap_or(f64::INFINITY))
            .collect()
    };
    let seeds = 1..=10u64;
    for (name, f, x0) in [
        ("sphere", sphere as fn(&[f64]) -> f64, [1.0; 10]),
        ("rosenbrock", rosenbrock, [0.0; 10]),
    ] {
        let ours: Vec<Found> = seeds
            .clone()
            .map(|s| run(f, &x0, 0.5, 0, 1_000_000, s))
            .collect();
        let (m_ours, m_theirs) = (median(evaluations(&ours)), median(of(name)));
        eprintln!("{name}: median evaluations to 1e-8 {m_ours} (pycma {m_theirs})");
        assert!(
            m_ours <= 2.0 * m_theirs,
            "{name}: {m_ours} against pycma's {m_theirs}"
        );
    }
    let solved = seeds
        .filter(|&s| {
            let x0: Vec<f64> = (0..10)
                .map(|i| -5.0 + 10.0 * crashsweep::sweep::rng::uniform01(s, i, 77))
                .collect();
            let found = run(rastrigin, &x0, 2.0, 9, 200_000, s);
            eprintln!(
                "rastrigin seed {s}: {:.3e} in {} evaluations, {} runs",
                found.best_value, found.evaluations, found.runs
            );
            found.best_value <= 1e-8
        })
        .count();
    let theirs_solved = theirs["rastrigin_success"].as_u64().unwrap() as usize;
    eprintln!("rastrigin: {solved} of 10 seeds solved (pycma {theirs_solved})");
    assert!(
        solved >= theirs_solved,
        "{solved} against pycma's {theirs_solved}"
    );

    // Bounds as pycma handles them: its box transformation, point for point.
    let mut worst = 0.0f64;
    for case in theirs["transform"].as_array().unwrap() {
        let b = Bound {
            lo: case["lo"].as_f64().unwrap(),
            hi: case["hi"].as_f64().unwrap(),
        };
        let (xs, ys) = (case["x"].as_array().unwrap(), case["y"].as_array().unwrap());
        for (x, y) in xs.iter().zip(ys) {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            let ours = b.transform(x);
            let d = (ours - y).abs() / (b.hi - b.lo);
            worst = worst.max(d);
            assert!(
                d <= 1e-12,
                "[{}, {}] at {x}: {ours} against {y}",
                b.lo,
                b.hi
            );
        }
    }
    eprintln!("bound transformation: largest difference {worst:.1e} of the box's width");
}

#[test]
fn a_bounded_search_finds_an_optimum_on_the_bounds() {
    // The sphere about 3 in the box [-1, 1]^10: the optimum is the corner at 1, f = 40.
    let bounds = vec![Bound { lo: -1.0, hi: 1.0 }; 10];
    let options = Ipop {
        sigma0: 0.5,
        max_evals: 50_000,
        target: f64::NEG_INFINITY,
        restarts: 0,
        seed: 5,
        ..Default::default()
    };
    let found = minimize_bounded(&[0.0; 10], &bounds, options, &mut |xs| {
        xs.iter()
            .map(|x| x.iter().map(|v| (v - 3.0).powi(2)).sum())
            .collect()
    });
    assert!(
        found.best_x.iter().all(|v| (-1.0..=1.0).contains(v)),
        "{found:?}"
    );
    assert!(found.best_value - 40.0 < 1e-8, "{found:?}");
}
