//! Full-factorial grids over one or two inputs: point p of the grid is the p-th combination of
//! the axes' values, the first axis varying slowest; each point runs once per listed case.

/// The values of grid point `p` (one per axis, in axis order).
pub fn point(axes: &[(String, Vec<f64>)], mut p: u64) -> Vec<f64> {
    let mut out = vec![0.0; axes.len()];
    for (k, (_, values)) in axes.iter().enumerate().rev() {
        let n = values.len() as u64;
        out[k] = values[(p % n) as usize];
        p /= n;
    }
    out
}

/// Points of the grid.
pub fn points(axes: &[(String, Vec<f64>)]) -> u64 {
    axes.iter().map(|(_, v)| v.len() as u64).product()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_axis_slowest() {
        let axes = vec![
            ("a".to_string(), vec![1.0, 2.0]),
            ("b".into(), vec![10.0, 20.0, 30.0]),
        ];
        assert_eq!(points(&axes), 6);
        let all: Vec<Vec<f64>> = (0..6).map(|p| point(&axes, p)).collect();
        assert_eq!(all[0], vec![1.0, 10.0]);
        assert_eq!(all[2], vec![1.0, 30.0]);
        assert_eq!(all[3], vec![2.0, 10.0]);
    }
}
