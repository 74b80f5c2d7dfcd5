//! The Saltelli-design estimators: equal to SALib 1.x's formulas on a fixed array, mergeable bit
//! for bit, and right on the Ishigami function (a = 7, b = 0.1) at N = 2^14.

use crashsweep::stats::sobol_indices::SaltelliSums;
use crashsweep::sweep::plan::Plan;
use crashsweep::sweep::rng::uniform01;

/// A fixed design's outputs: f(A), f(B), f(AB_j), f(BA_j).
struct Outputs {
    a: Vec<f64>,
    b: Vec<f64>,
    ab: Vec<Vec<f64>>,
    ba: Vec<Vec<f64>>,
}

fn fixed(n: usize, d: usize) -> Outputs {
    let u = |i: usize, s: u64| 3.0 + 2.0 * uniform01(77, i as u64, s) - 1.0;
    Outputs {
        a: (0..n).map(|i| u(i, 0)).collect(),
        b: (0..n).map(|i| u(i, 1)).collect(),
        ab: (0..n)
            .map(|i| (0..d).map(|j| u(i, 10 + j as u64)).collect())
            .collect(),
        ba: (0..n)
            .map(|i| (0..d).map(|j| u(i, 100 + j as u64)).collect())
            .collect(),
    }
}

fn sums(o: &Outputs, rows: std::ops::Range<usize>, d: usize) -> SaltelliSums {
    let mut s = SaltelliSums::new(d, true);
    for i in rows {
        s.add_row(o.a[i], o.b[i], &o.ab[i], Some(&o.ba[i]));
    }
    s
}

fn mean(x: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = x.clone().count() as f64;
    x.sum::<f64>() / n
}

#[test]
fn the_estimators_are_salibs_formulas() {
    let (n, d) = (37, 4);
    let o = fixed(n, d);
    let got = sums(&o, 0..n, d).indices();
    // SALib: V = np.var(np.r_[A, B]); S1 = mean(B (AB_j - A)) / V; ST = 0.5 mean((A - AB_j)^2)
    // / V; S2 = mean(BA_j AB_k - A B) / V - S1_j - S1_k.
    let all: Vec<f64> = o.a.iter().chain(&o.b).copied().collect();
    let m = mean(all.iter().copied());
    let v = mean(all.iter().map(|x| (x - m).powi(2)));
    for j in 0..d {
        let s1 = mean((0..n).map(|i| o.b[i] * (o.ab[i][j] - o.a[i]))) / v;
        let st = 0.5 * mean((0..n).map(|i| (o.a[i] - o.ab[i][j]).powi(2))) / v;
        assert!(
            (got.s1[j] - s1).abs() < 1e-12,
            "S1[{j}] {} vs {s1}",
            got.s1[j]
        );
        assert!(
            (got.st[j] - st).abs() < 1e-12,
            "ST[{j}] {} vs {st}",
            got.st[j]
        );
        for k in j + 1..d {
            let s1k = mean((0..n).map(|i| o.b[i] * (o.ab[i][k] - o.a[i]))) / v;
            let vjk = mean((0..n).map(|i| o.ba[i][j] * o.ab[i][k] - o.a[i] * o.b[i])) / v;
            let s2 = vjk - s1 - s1k;
            let g = got.s2.as_ref().unwrap()[j][k];
            assert!((g - s2).abs() < 1e-12, "S2[{j}][{k}] {g} vs {s2}");
        }
    }
}

#[test]
fn shards_merge_into_the_single_run_bit_for_bit() {
    let (n, d) = (101, 3);
    let o = fixed(n, d);
    let whole = sums(&o, 0..n, d);
    for cut in [1, 50, 100] {
        let mut merged = sums(&o, cut..n, d);
        merged.merge(&sums(&o, 0..cut, d));
        assert_eq!(merged, whole, "cut at {cut}");
        let (a, b) = (merged.indices(), whole.indices());
        for j in 0..d {
            assert_eq!(a.s1[j].to_bits(), b.s1[j].to_bits());
            assert_eq!(a.st[j].to_bits(), b.st[j].to_bits());
        }
    }
}

fn ishigami(x: &[f64]) -> f64 {
    let (a, b) = (7.0, 0.1);
    x[0].sin() + a * x[1].sin().powi(2) + b * x[2].powi(4) * x[0].sin()
}

#[test]
fn ishigami_indices_are_within_0_01_of_the_analytic_values() {
    let (n, d) = (1u64 << 14, 3usize);
    let pi = std::f64::consts::PI;
    let x = |i: u64, dim: usize| -pi + 2.0 * pi * Plan::Sobol.unit(5, n, i, dim);
    let mut s = SaltelliSums::new(d, true);
    for i in 0..n {
        let a: Vec<f64> = (0..d).map(|j| x(i, j)).collect();
        let b: Vec<f64> = (0..d).map(|j| x(i, d + j)).collect();
        let with = |base: &[f64], from: &[f64], j: usize| {
            let mut r = base.to_vec();
            r[j] = from[j];
            ishigami(&r)
        };
        let ab: Vec<f64> = (0..d).map(|j| with(&a, &b, j)).collect();
        let ba: Vec<f64> = (0..d).map(|j| with(&b, &a, j)).collect();
        s.add_row(ishigami(&a), ishigami(&b), &ab, Some(&ba));
    }
    let got = s.indices();
    let (a, b) = (7.0f64, 0.1f64);
    let v = a * a / 8.0 + b * pi.powi(4) / 5.0 + b * b * pi.powi(8) / 18.0 + 0.5;
    let v1 = 0.5 * (1.0 + b * pi.powi(4) / 5.0).powi(2);
    let v2 = a * a / 8.0;
    let v13 = 8.0 * b * b * pi.powi(8) / 225.0;
    let s1 = [v1 / v, v2 / v, 0.0];
    let st = [(v1 + v13) / v, v2 / v, v13 / v];
    for j in 0..d {
        assert!(
            (got.s1[j] - s1[j]).abs() < 0.01,
            "S1[{j}] {} vs {}",
            got.s1[j],
            s1[j]
        );
        assert!(
            (got.st[j] - st[j]).abs() < 0.01,
            "ST[{j}] {} vs {}",
            got.st[j],
            st[j]
        );
    }
    // Second order: only x1 and x3 interact.
    let s2 = got.s2.unwrap();
    for (j, k, want) in [(0, 1, 0.0), (0, 2, v13 / v), (1, 2, 0.0)] {
        assert!(
            (s2[j][k] - want).abs() < 0.01,
            "S2[{j}][{k}] {} vs {want}",
            s2[j][k]
        );
    }
}
