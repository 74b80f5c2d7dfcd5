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

/// The Ishigami design's runs with every output `offset + scale × f`: per base row, SALib's
/// order (A, AB_1..AB_D, BA_1..BA_D, B).
fn ishigami_rows(n: u64, offset: f64, scale: f64) -> Vec<Vec<[f64; 1]>> {
    use crashsweep::sensitivity::saltelli::{analytic, SaltelliRow};
    let d = 3;
    let f = |x: &[f64]| offset + scale * analytic::ishigami(x);
    (0..n)
        .map(|i| {
            let r = SaltelliRow::new(Plan::Sobol, 5, n, i, d);
            let mut runs = vec![[f(&r.a)]];
            runs.extend((0..d).map(|j| [f(&r.ab(j))]));
            runs.extend((0..d).map(|j| [f(&r.ba(j))]));
            runs.push([f(&r.b)]);
            runs
        })
        .collect()
}

fn run_values(row: &[[f64; 1]]) -> Vec<crashsweep::stats::design_failures::RunValues<'_>> {
    row.iter()
        .map(|v| crashsweep::stats::design_failures::RunValues {
            status: 0,
            values: v,
        })
        .collect()
}

/// The group of base rows `rows` of the design, its sums of the output less `shift`.
fn ishigami_group(
    all: &[Vec<[f64; 1]>],
    rows: std::ops::Range<usize>,
    shift: f64,
) -> crashsweep::stats::sobol_analysis::SobolGroup {
    use crashsweep::stats::sobol_analysis::SobolGroup;
    use crashsweep::stats::sobol_indices::TermLayout;
    let mut g = SobolGroup::new("all", TermLayout::new(3, true), 3, 20, vec![shift]);
    for i in rows {
        g.add_row(i as u64, &run_values(&all[i]));
    }
    g.finish();
    g
}

/// The whole design's results, summed less the first row's `shift_of` (or less nothing).
fn ishigami_results(
    n: u64,
    offset: f64,
    scale: f64,
    shifted: bool,
) -> Vec<crashsweep::stats::sobol_analysis::SobolResult> {
    let all = ishigami_rows(n, offset, scale);
    let shift = if shifted {
        crashsweep::stats::sobol_analysis::shift_of(&run_values(&all[0]), 1)[0]
    } else {
        0.0
    };
    ishigami_group(&all, 0..all.len(), shift).results(0.95)
}

/// The largest difference between two results' S1, ST and S2 (the intervals too: their
/// resamples are sums of the same terms).
fn worst_difference(
    a: &crashsweep::stats::sobol_analysis::SobolResult,
    b: &crashsweep::stats::sobol_analysis::SobolResult,
) -> f64 {
    let flat = |r: &crashsweep::stats::sobol_analysis::SobolResult| -> Vec<f64> {
        let mut v: Vec<f64> = r.indices.s1.iter().chain(&r.indices.st).copied().collect();
        v.extend(r.s1_conf.iter().chain(&r.st_conf));
        for row in r.indices.s2.iter().flatten() {
            v.extend(row.iter().filter(|x| x.is_finite()));
        }
        v
    };
    flat(a)
        .iter()
        .zip(flat(b))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// An output whose mean is 10⁴ and 10⁶ times its spread has the indices and intervals of the
/// same output without the offset: the sums are of the outputs less a value of the first row,
/// so E[x²] − E[x]² does not cancel away 8 (or 12) digits. Summed without the shift, as before,
/// the same outputs miss by more than 1e-9 (10⁴) and 1e-5 (10⁶): the test can tell.
#[test]
fn an_output_whose_mean_is_far_larger_than_its_spread_keeps_its_digits() {
    let n = 1 << 10;
    let plain = ishigami_results(n, 0.0, 1.0, true);
    for (offset, shifted_tol, unshifted_miss) in [(1e4, 1e-10, 1e-9), (1e6, 1e-8, 1e-5)] {
        // Ishigami's standard deviation is about 3.7: scaled by 1/3.7 the spread is about 1,
        // so the offset is 10⁴ or 10⁶ spreads (the scale itself cancels in every index).
        let scale = 1.0 / 3.7;
        let plain_scaled = ishigami_results(n, 0.0, scale, true);
        assert!(worst_difference(&plain[0], &plain_scaled[0]) < 1e-12);
        let shifted = ishigami_results(n, offset, scale, true);
        let unshifted = ishigami_results(n, offset, scale, false);
        let (good, bad) = (
            worst_difference(&plain[0], &shifted[0]),
            worst_difference(&plain[0], &unshifted[0]),
        );
        eprintln!("offset {offset}: shifted sums miss by {good:.1e}, unshifted by {bad:.1e}");
        assert!(
            good < shifted_tol,
            "offset {offset}: shifted sums miss by {good:e}"
        );
        assert!(
            bad > unshifted_miss,
            "offset {offset}: unshifted sums miss by only {bad:e}"
        );
    }
}

/// Shards whose shifts differ (a mix of backends evaluates the first row differently) merge
/// onto the first's shift: the indices of the single run, to rounding, never a sum of
/// differently shifted terms (which would be off by the whole offset's square).
#[test]
fn shards_of_different_shifts_merge_onto_one() {
    let n = 1 << 10;
    let all = ishigami_rows(n, 1e4, 1.0 / 3.7);
    let k = crashsweep::stats::sobol_analysis::shift_of(&run_values(&all[0]), 1)[0];
    let whole = ishigami_group(&all, 0..all.len(), k);
    let mut merged = ishigami_group(&all, 0..512, k);
    merged.merge(&ishigami_group(&all, 512..all.len(), k * (1.0 + 1e-7)));
    let miss = worst_difference(&whole.results(0.95)[0], &merged.results(0.95)[0]);
    assert!(miss < 1e-10, "merged onto one shift: off by {miss:e}");
    // The same shifts: bit for bit.
    let mut same = ishigami_group(&all, 0..512, k);
    same.merge(&ishigami_group(&all, 512..all.len(), k));
    assert_eq!(same, whole);
}
