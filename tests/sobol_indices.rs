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
    // SALib 1.x: Y = (Y - Y.mean()) / Y.std() over every run of the design; then
    // V = np.var(np.r_[A, B]); S1 = mean(B (AB_j - A)) / V; ST = 0.5 mean((A - AB_j)^2) / V;
    // S2 = mean(BA_j AB_k - A B) / V - S1_j - S1_k.
    let every: Vec<f64> = (0..n)
        .flat_map(|i| {
            let mut r = vec![o.a[i], o.b[i]];
            r.extend(&o.ab[i]);
            r.extend(&o.ba[i]);
            r
        })
        .collect();
    let (mu, sd) = {
        let m = mean(every.iter().copied());
        (m, mean(every.iter().map(|x| (x - m).powi(2))).sqrt())
    };
    let z = |x: f64| (x - mu) / sd;
    let o = Outputs {
        a: o.a.iter().map(|x| z(*x)).collect(),
        b: o.b.iter().map(|x| z(*x)).collect(),
        ab: o
            .ab
            .iter()
            .map(|r| r.iter().map(|x| z(*x)).collect())
            .collect(),
        ba: o
            .ba
            .iter()
            .map(|r| r.iter().map(|x| z(*x)).collect())
            .collect(),
    };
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

#[test]
fn ishigami_second_order_indices_are_within_0_01_of_the_analytic_values() {
    use crashsweep::sensitivity::saltelli::{analytic, SaltelliRow};
    let (n, d) = (1u64 << 14, 3usize);
    let f = analytic::ishigami;
    let mut s = SaltelliSums::new(d, true);
    for i in 0..n {
        let r = SaltelliRow::new(Plan::Sobol, 5, n, i, d);
        let ab: Vec<f64> = (0..d).map(|j| f(&r.ab(j))).collect();
        let ba: Vec<f64> = (0..d).map(|j| f(&r.ba(j))).collect();
        s.add_row(f(&r.a), f(&r.b), &ab, Some(&ba));
    }
    // Only x1 and x3 interact: S2_13 is x3's total effect, the other pairs are 0.
    let (_, st) = analytic::ishigami_indices();
    let s2 = s.indices().s2.unwrap();
    for (j, k, want) in [(0, 1, 0.0), (0, 2, st[2]), (1, 2, 0.0)] {
        assert!(
            (s2[j][k] - want).abs() < 0.01,
            "S2[{j}][{k}] {} vs {want}",
            s2[j][k]
        );
    }
}

/// The indices of `f` from a Saltelli design of `n` base rows over `d` inputs.
fn analyse(
    f: &dyn Fn(&[f64]) -> f64,
    n: u64,
    d: usize,
) -> crashsweep::stats::sobol_indices::SobolIndices {
    use crashsweep::sensitivity::saltelli::SaltelliRow;
    let mut s = SaltelliSums::new(d, false);
    for i in 0..n {
        let r = SaltelliRow::new(Plan::Sobol, 11, n, i, d);
        let ab: Vec<f64> = (0..d).map(|j| f(&r.ab(j))).collect();
        s.add_row(f(&r.a), f(&r.b), &ab, None);
    }
    s.indices()
}

#[test]
fn the_design_recovers_ishigami_and_the_g_function_at_n_2_14() {
    use crashsweep::sensitivity::saltelli::analytic::*;
    let n = 1u64 << 14;
    let got = analyse(&ishigami, n, 3);
    let (s1, st) = ishigami_indices();
    for j in 0..3 {
        assert!(
            (got.s1[j] - s1[j]).abs() < 0.01,
            "Ishigami S1[{j}] {} vs {}",
            got.s1[j],
            s1[j]
        );
        assert!(
            (got.st[j] - st[j]).abs() < 0.01,
            "Ishigami ST[{j}] {} vs {}",
            got.st[j],
            st[j]
        );
    }
    let a = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0, 99.0, 99.0];
    let got = analyse(&|u: &[f64]| g_function(u, &a), n, a.len());
    let (s1, st) = g_function_indices(&a);
    for j in 0..a.len() {
        assert!(
            (got.s1[j] - s1[j]).abs() < 0.01,
            "G S1[{j}] {} vs {}",
            got.s1[j],
            s1[j]
        );
        assert!(
            (got.st[j] - st[j]).abs() < 0.01,
            "G ST[{j}] {} vs {}",
            got.st[j],
            st[j]
        );
    }
    // The factors rank by a: the smaller a_j, the larger its total effect.
    assert!(
        got.st.windows(2).take(4).all(|w| w[0] > w[1]),
        "{:?}",
        got.st
    );
}
