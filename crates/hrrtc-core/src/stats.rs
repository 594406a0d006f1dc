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

/// Two samples compared by the Mann–Whitney U test (two-sided, normal
/// approximation with the tie correction), with the rank-biserial
/// correlation as the effect size: +1 when every value of `a` is above
/// every value of `b`, −1 when below, 0 for no difference.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct MannWhitney {
    /// U of `a`: the pairs (x in a, y in b) with x > y, ties counting half.
    pub u: f64,
    pub z: f64,
    pub p: f64,
    pub rank_biserial: f64,
}

/// The Mann–Whitney test of `a` against `b` (finite values; None when
/// either is empty or every value is the same).
pub fn mann_whitney(a: &[f64], b: &[f64]) -> Option<MannWhitney> {
    let (n1, n2) = (a.len() as f64, b.len() as f64);
    if a.is_empty() || b.is_empty() {
        return None;
    }
    let mut all: Vec<(f64, bool)> = a
        .iter()
        .map(|&x| (x, true))
        .chain(b.iter().map(|&y| (y, false)))
        .collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0));
    // Mid-ranks for ties, and the tie term of the variance.
    let (mut rank_a, mut ties) = (0.0, 0.0);
    let mut i = 0;
    while i < all.len() {
        let mut j = i;
        while j + 1 < all.len() && all[j + 1].0 == all[i].0 {
            j += 1;
        }
        let mid = (i + j) as f64 / 2.0 + 1.0;
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        rank_a += mid * all[i..=j].iter().filter(|x| x.1).count() as f64;
        i = j + 1;
    }
    let u = rank_a - n1 * (n1 + 1.0) / 2.0;
    let n = n1 + n2;
    let variance = n1 * n2 / 12.0 * ((n + 1.0) - ties / (n * (n - 1.0)));
    if variance <= 0.0 {
        return None;
    }
    let z = (u - n1 * n2 / 2.0) / variance.sqrt();
    Some(MannWhitney {
        u,
        z,
        p: 2.0 * (1.0 - normal_cdf(z.abs())),
        rank_biserial: 2.0 * u / (n1 * n2) - 1.0,
    })
}

/// Φ(x), the standard normal distribution function (Abramowitz and Stegun
/// 26.2.17, error below 7.5e-8).
fn normal_cdf(x: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.231_641_9 * x.abs());
    let poly = t
        * (0.319_381_530
            + t * (-0.356_563_782
                + t * (1.781_477_937 + t * (-1.821_255_978 + t * 1.330_274_429))));
    let tail = (-x * x / 2.0).exp() / (2.0 * std::f64::consts::PI).sqrt() * poly;
    if x >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

#[cfg(test)]
mod mann_whitney_tests {
    use super::*;

    #[test]
    fn separated_samples_give_the_extreme_effect_and_a_small_p() {
        let a: Vec<f64> = (10..30).map(f64::from).collect();
        let b: Vec<f64> = (0..10).map(f64::from).collect();
        let m = mann_whitney(&a, &b).unwrap();
        assert_eq!(m.u, 200.0);
        assert_eq!(m.rank_biserial, 1.0);
        assert!(m.p < 1e-4, "{m:?}");
        let back = mann_whitney(&b, &a).unwrap();
        assert_eq!(back.rank_biserial, -1.0);
        assert!((back.p - m.p).abs() < 1e-12);
    }

    #[test]
    fn a_known_case_matches_scipy() {
        // scipy 1.x: mannwhitneyu([1,2,3,4,5], [3,4,5,6,7,8],
        // method='asymptotic', use_continuity=False) gives U = 4.5,
        // p = 0.053578 (ties at 3, 4, 5); for 10..30 against 0..10,
        // U = 200, p = 1.0854e-5.
        let m = mann_whitney(&[1.0, 2.0, 3.0, 4.0, 5.0], &[3.0, 4.0, 5.0, 6.0, 7.0, 8.0]).unwrap();
        assert_eq!(m.u, 4.5);
        assert!((m.p - 0.053_578).abs() < 1e-5, "{m:?}");
        let far: Vec<f64> = (10..30).map(f64::from).collect();
        let near: Vec<f64> = (0..10).map(f64::from).collect();
        let p = mann_whitney(&far, &near).unwrap().p;
        assert!((p / 1.0854e-5 - 1.0).abs() < 1e-3, "{p}");
        assert!(normal_cdf(1.959_964) > 0.974_99 && normal_cdf(1.959_964) < 0.975_01);
        assert_eq!(mann_whitney(&[1.0, 1.0], &[1.0]), None);
    }
}
