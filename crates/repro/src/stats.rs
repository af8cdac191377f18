//! A figure's value over seeds: the mean, and a spread that never leaves
//! the values it summarises.
//!
//! With five seeds or more the spread is a 95 % percentile bootstrap
//! interval of the mean; with two to four it is the seeds' range (too few
//! for an interval that claims a distribution), drawn with every seed's
//! value; one seed has none. Both lie between the smallest and the largest
//! value, so a share stays in [0, 1] and a non-negative quantity above 0.

use rand::{RngExt, SeedableRng};

/// Seeds from which the spread is a bootstrap interval.
pub const BOOTSTRAP_MIN_SEEDS: usize = 5;

/// Bootstrap resamples per estimate.
pub const RESAMPLES: usize = 2000;

/// What the spread of an [`Estimate`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spread {
    /// One value, or a derived value without an interval.
    None,
    /// The smallest to the largest of 2 to 4 seeds' values.
    Range,
    /// The 2.5 % and 97.5 % quantiles of the means of [`RESAMPLES`]
    /// resamples, with replacement, of 5 or more seeds' values.
    Bootstrap,
}

impl Spread {
    /// Its name in the aggregate CSVs.
    pub fn name(self) -> &'static str {
        match self {
            Spread::None => "none",
            Spread::Range => "range",
            Spread::Bootstrap => "bootstrap95",
        }
    }
}

/// The mean of the finite values and their spread.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The mean.
    pub mean: f64,
    /// Lower end of the spread (the mean without one).
    pub lo: f64,
    /// Upper end of the spread (the mean without one).
    pub hi: f64,
    /// What `lo..hi` is.
    pub spread: Spread,
    /// The values, in the order given (seed order).
    pub values: Vec<f64>,
    /// Seeds behind the estimate (for a derived value, the fewest behind
    /// what it was derived from).
    pub count: usize,
}

/// The estimate of `values`, leaving out those that are not finite (a
/// missing value); `None` if none is. The bootstrap's resamples are drawn
/// from a stream seeded by the values themselves, so the same values always
/// give the same interval.
pub fn estimate(values: &[f64]) -> Option<Estimate> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let k = v.len();
    if k == 0 {
        return None;
    }
    let mean = mean(&v);
    let (lo, hi, spread) = match k {
        1 => (mean, mean, Spread::None),
        k if k < BOOTSTRAP_MIN_SEEDS => {
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo, hi, Spread::Range)
        }
        _ => {
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(fingerprint(&v));
            let mut means: Vec<f64> =
                (0..RESAMPLES).map(|_| (0..k).map(|_| v[rng.random_range(0..k)]).sum::<f64>() / k as f64).collect();
            means.sort_by(f64::total_cmp);
            let at = |q: f64| means[((q * RESAMPLES as f64) as usize).min(RESAMPLES - 1)];
            (at(0.025), at(0.975), Spread::Bootstrap)
        }
    };
    Some(Estimate { mean, lo, hi, spread, values: v, count: k })
}

/// A value derived from estimates of `count` seeds (a relative
/// difference), without spread.
pub fn bare(mean: f64, count: usize) -> Estimate {
    Estimate { mean, lo: mean, hi: mean, spread: Spread::None, values: Vec::new(), count }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// FNV-1a over the values' bits.
fn fingerprint(v: &[f64]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in v.iter().flat_map(|x| x.to_bits().to_le_bytes()) {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The window of the rolling mean drawn over a share's time series, s.
pub const ROLLING_S: f64 = 10.0;

/// Each sample replaced by the mean of the samples of the last
/// [`ROLLING_S`] up to it (times in ms, ascending; missing values left out).
pub fn rolling(v: &[(u64, f64)]) -> Vec<(u64, f64)> {
    let window = (ROLLING_S * 1000.0) as u64;
    let (mut from, mut sum, mut k) = (0, 0.0, 0usize);
    let mut out = Vec::with_capacity(v.len());
    for &(t, x) in v {
        if x.is_finite() {
            sum += x;
            k += 1;
        }
        while v[from].0 + window <= t {
            if v[from].1.is_finite() {
                sum -= v[from].1;
                k -= 1;
            }
            from += 1;
        }
        out.push((t, if k > 0 { sum / k as f64 } else { f64::NAN }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn few_seeds_give_their_range_many_a_bootstrap_inside_it() {
        assert_eq!(estimate(&[]), None);
        assert_eq!(estimate(&[f64::NAN]), None);
        let one = estimate(&[3.0]).unwrap();
        assert_eq!((one.mean, one.lo, one.hi, one.spread), (3.0, 3.0, 3.0, Spread::None));
        // Two seeds of a share: the range, never a Student's t interval
        // (which here would reach 0.523 +- 2.28).
        let two = estimate(&[0.4, 0.646]).unwrap();
        assert_eq!((two.lo, two.hi, two.spread), (0.4, 0.646, Spread::Range));
        assert!((two.mean - 0.523).abs() < 1e-12);
        // NaN (a missing value) is left out.
        assert_eq!(estimate(&[1.0, f64::NAN, 3.0]).unwrap().values, [1.0, 3.0]);
        // Ten shares, two of them at the bounds: the interval holds the
        // mean and stays inside [min, max].
        let v = [0.0, 0.1, 0.2, 0.3, 0.35, 0.4, 0.5, 0.6, 0.9, 1.0];
        let e = estimate(&v).unwrap();
        assert_eq!(e.spread, Spread::Bootstrap);
        assert!(0.0 <= e.lo && e.lo < e.mean && e.mean < e.hi && e.hi <= 1.0, "{e:?}");
        // Roughly the normal interval of the mean: 0.435 +- 1.96 * 0.1.
        assert!((e.lo - 0.25).abs() < 0.06 && (e.hi - 0.62).abs() < 0.06, "{e:?}");
        // The same values give the same interval.
        assert_eq!(estimate(&v), Some(e));
        // Equal values: no spread at all.
        let flat = estimate(&[2.0; 6]).unwrap();
        assert_eq!((flat.lo, flat.hi), (2.0, 2.0));
    }

    #[test]
    fn the_rolling_mean_covers_the_last_ten_seconds() {
        // Samples every second: 0 up to 9 s, then 1.
        let v: Vec<(u64, f64)> = (0..30).map(|t| (t * 1000, if t < 10 { 0.0 } else { 1.0 })).collect();
        let r = rolling(&v);
        assert_eq!(r[0], (0, 0.0));
        assert_eq!(r[10], (10_000, 0.1), "1 s of ones in the window (1 s .. 10 s)");
        assert!((r[14].1 - 0.5).abs() < 1e-12);
        assert_eq!(r[19], (19_000, 1.0));
        // A missing sample is left out of the mean.
        let r = rolling(&[(0, 1.0), (1000, f64::NAN), (2000, 0.0)]);
        assert_eq!(r[1].1, 1.0);
        assert_eq!(r[2].1, 0.5);
    }
}
