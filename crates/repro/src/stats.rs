//! Mean and 95 % confidence interval over seeds.

/// Two-sided 97.5 % quantiles of Student's t for 1..=30 degrees of freedom.
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131, 2.120,
    2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
];

/// Mean, half-width of the 95 % confidence interval of the mean (Student's
/// t; 0 for a single value) and count of the finite values.
pub fn mean_ci(values: &[f64]) -> Option<(f64, f64, usize)> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let k = v.len();
    if k == 0 {
        return None;
    }
    let mean = v.iter().sum::<f64>() / k as f64;
    if k == 1 {
        return Some((mean, 0.0, 1));
    }
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (k - 1) as f64;
    let t = T975.get(k - 2).copied().unwrap_or(1.96);
    Some((mean, t * (var / k as f64).sqrt(), k))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_values() {
        assert_eq!(mean_ci(&[]), None);
        assert_eq!(mean_ci(&[f64::NAN]), None);
        assert_eq!(mean_ci(&[3.0]), Some((3.0, 0.0, 1)));
        // 1, 2, 3: mean 2, sd 1, t(2) = 4.303: 4.303 / sqrt(3).
        let (m, ci, k) = mean_ci(&[1.0, 2.0, 3.0]).unwrap();
        assert_eq!((m, k), (2.0, 3));
        assert!((ci - 4.303 / 3f64.sqrt()).abs() < 1e-12);
        // NaN (a missing value) is left out.
        assert_eq!(mean_ci(&[1.0, f64::NAN, 3.0]).unwrap().0, 2.0);
    }
}
