//! Summaries of measured samples (timings, solve times), with one
//! definition of a quantile for every table and benchmark hrrtc prints:
//! linear interpolation between order statistics (Hyndman and Fan's type 7,
//! the default of R and numpy), so that p50 is the median.

use std::fmt;

/// The `q`-quantile (q in [0, 1]) of `sorted`, ascending and finite; NaN
/// for an empty slice.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        n => {
            let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
            let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
            sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
        }
    }
}

/// p50, p99, max and mean of a set of samples (microseconds by convention).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    pub count: usize,
    pub p50: f64,
    pub p99: f64,
    pub max: f64,
    pub mean: f64,
}

impl Summary {
    /// The finite samples' summary; none gives zeros.
    pub fn of(samples: &[f64]) -> Summary {
        let mut s: Vec<f64> = samples.iter().copied().filter(|v| v.is_finite()).collect();
        if s.is_empty() {
            return Summary::default();
        }
        s.sort_by(f64::total_cmp);
        Summary {
            count: s.len(),
            p50: quantile(&s, 0.50),
            p99: quantile(&s, 0.99),
            max: s[s.len() - 1],
            mean: s.iter().sum::<f64>() / s.len() as f64,
        }
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs (mean {:.1}, n = {})",
            self.p50, self.p99, self.max, self.mean, self.count
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolated_quantiles() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = Summary::of(&v);
        assert_eq!((s.count, s.p50, s.max, s.mean), (100, 50.5, 100.0, 50.5));
        assert!((s.p99 - 99.01).abs() < 1e-9);
        assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
        assert!(quantile(&[], 0.5).is_nan());
        assert_eq!(Summary::of(&[f64::NAN, f64::INFINITY]), Summary::default());
    }
}
