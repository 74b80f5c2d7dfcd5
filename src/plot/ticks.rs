//! Tick labels: as many decimals as the ticks' step needs, and whole numbers only on an axis of
//! whole-number values (a count, a case, a generation).

/// The tick labels of an axis over [lo, hi]: one number of decimals for all of them, as
/// many as the ticks' step needs (plotters puts about ten), so whole numbers read "50", not
/// "50.0", and 0.45 beside 0.05, not 0.450 beside 0.0500. Very large or small values in
/// scientific notation.
pub fn ticks(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let step = (hi - lo).abs() / 10.0;
    let decimals = if step > 0.0 && step.is_finite() {
        (-step.log10()).ceil().clamp(0.0, 12.0) as usize
    } else {
        0
    };
    let big = lo.abs().max(hi.abs());
    move |v: &f64| {
        if big >= 1e6 || (decimals > 6 && big > 0.0) {
            format!("{v:.1e}")
        } else if v.abs() < 0.5 * 10f64.powi(-(decimals as i32)) {
            "0".into()
        } else {
            format!("{v:.decimals$}")
        }
    }
}

/// Whether an axis' values are whole numbers over a range of at most 40 (a count, a case, a
/// generation): then it gets whole-number ticks only (`integer_ticks`), not "2.5 steps".
pub fn whole_numbers(values: &[f64]) -> bool {
    let finite = || values.iter().filter(|v| v.is_finite());
    let (lo, hi) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(*v), b.max(*v))
    });
    finite().next().is_some() && finite().all(|v| v.fract() == 0.0) && hi - lo <= 40.0
}

/// How many tick labels to ask plotters for on a whole-number axis over [lo, hi] (one per
/// whole number while they fit, else about ten), and their labels: the whole numbers among
/// the ticks, the others left unlabelled.
pub fn integer_ticks(lo: f64, hi: f64) -> (usize, impl Fn(&f64) -> String) {
    let count = ((hi.floor() - lo.ceil()) as usize + 1).clamp(2, 11);
    (count, |v: &f64| {
        let r = v.round();
        if (v - r).abs() < 1e-9 {
            format!("{}", r as i64)
        } else {
            String::new()
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_number_axes_label_only_whole_numbers() {
        assert!(whole_numbers(&[0.0, 3.0, 10.0, f64::NAN]));
        assert!(!whole_numbers(&[0.0, 2.5]));
        assert!(
            !whole_numbers(&[0.0, 100.0]),
            "a wide range keeps plain ticks"
        );
        assert!(!whole_numbers(&[f64::NAN]));
        let (count, label) = integer_ticks(-0.2, 6.2);
        assert_eq!(count, 7);
        assert_eq!((label(&3.0), label(&2.5)), ("3".to_string(), String::new()));
    }

    #[test]
    fn tick_decimals_follow_the_step() {
        let t = ticks(0.0, 500.0);
        assert_eq!(t(&50.0), "50");
        let t = ticks(0.0, 0.5);
        assert_eq!(
            (t(&0.45), t(&0.05)),
            ("0.45".to_string(), "0.05".to_string())
        );
    }
}
