//! Robust statistics, for the values a few samples must not set for a whole flight (the take-off
//! plane, the accelerometer offset, the reference's offset): the median, the median absolute
//! deviation (MAD), and a mean that leaves out what lies too far from the median.
//!
//! For normal data 1.4826·MAD estimates the standard deviation; a value more than
//! [`OUTLIER_SIGMAS`] of those from the median is an outlier. Each caller gives a floor for that
//! spread in its own unit (a stationary GPS or barometer varies a little even when the MAD of a
//! quantised sensor is 0), so a constant series with one spike loses the spike and nothing else.
//!
//! And the lag-one autocorrelation of a sequence ([`Lag1`]), the whiteness check of a filter's
//! innovations.

/// How many robust standard deviations from the median make an outlier.
pub const OUTLIER_SIGMAS: f64 = 5.0;

/// The median of the finite values (`None` when there is none).
///
/// ```
/// assert_eq!(altfuse::stats::median(&[3.0, f64::NAN, 1.0, 2.0, 1e9]), Some(2.5));
/// ```
pub fn median(values: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    median_in_place(&mut v)
}

/// [`median`] of `v`, which it reorders (and from which it removes the non-finite values)
/// instead of copying.
pub fn median_in_place(v: &mut Vec<f64>) -> Option<f64> {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return None;
    }
    let (n, mid) = (v.len(), v.len() / 2);
    let (lower, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    let m = *m;
    if n % 2 == 1 {
        return Some(m);
    }
    let below = lower.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some(0.5 * (below + m))
}

/// A robust summary of a set of values ([`robust_mean`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Robust {
    /// The mean of the values kept.
    pub mean: f64,
    /// The median of all finite values.
    pub median: f64,
    /// The spread used: max(1.4826·MAD, floor).
    pub sigma: f64,
    /// How many values were kept.
    pub kept: usize,
    /// The indices (into the input) of the values left out, non-finite ones included.
    pub outliers: Vec<usize>,
}

/// The mean of the values within [`OUTLIER_SIGMAS`]·max(1.4826·MAD, `floor`) of their median,
/// with the indices of the others; `None` when no value is finite.
///
/// ```
/// use altfuse::stats::robust_mean;
/// let r = robust_mean(&[100.0, 100.2, 99.8, 1e6, 100.0], 0.5).unwrap();
/// assert_eq!(r.outliers, vec![3]);
/// assert!((r.mean - 100.0).abs() < 1e-12);
/// ```
pub fn robust_mean(values: &[f64], floor: f64) -> Option<Robust> {
    let med = median(values)?;
    let dev: Vec<f64> = values.iter().map(|v| (v - med).abs()).collect();
    let mad = median(&dev).unwrap_or(0.0);
    let sigma = (1.482_6 * mad).max(floor);
    let limit = OUTLIER_SIGMAS * sigma;
    let (mut sum, mut kept) = (0.0, 0usize);
    let mut outliers = Vec::new();
    for (i, (&v, &d)) in values.iter().zip(&dev).enumerate() {
        if d <= limit {
            sum += v;
            kept += 1;
        } else {
            outliers.push(i);
        }
    }
    Some(Robust {
        mean: sum / kept as f64,
        median: med,
        sigma,
        kept,
        outliers,
    })
}

/// The lag-one autocorrelation of a sequence, accumulated one value at a time (no buffer: a
/// one-hour log has hundreds of thousands of innovations):
/// `r₁ = Σ_{k≥1} (u_k − ū)(u_{k−1} − ū) / Σ_k (u_k − ū)²`, the standard (biased) estimator.
/// For white noise r₁ is about 0, within ±2/√n; a sequence whose values are correlated over many
/// samples gives r₁ near 1.
///
/// ```
/// let mut r = altfuse::stats::Lag1::default();
/// for u in [1.0, -1.0, 1.0, -1.0] {
///     r.push(u);
/// }
/// // ū = 0, Σ u_k·u_{k−1} = −3, Σ u² = 4.
/// assert_eq!(r.value(), Some(-0.75));
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Lag1 {
    n: usize,
    sum: f64,
    sum_sq: f64,
    /// Σ_{k≥1} u_k·u_{k−1}.
    sum_lag: f64,
    first: f64,
    last: f64,
}

impl Lag1 {
    /// Adds the next value (a non-finite one is left out).
    pub fn push(&mut self, u: f64) {
        if !u.is_finite() {
            return;
        }
        if self.n == 0 {
            self.first = u;
        } else {
            self.sum_lag += u * self.last;
        }
        self.n += 1;
        self.sum += u;
        self.sum_sq += u * u;
        self.last = u;
    }

    /// The number of values pushed.
    pub fn count(&self) -> usize {
        self.n
    }

    /// r₁; `None` for fewer than three values or a constant sequence.
    pub fn value(&self) -> Option<f64> {
        if self.n < 3 {
            return None;
        }
        let n = self.n as f64;
        let mean = self.sum / n;
        let var = self.sum_sq - n * mean * mean;
        // Σ_{k≥1} (u_k − ū)(u_{k−1} − ū), expanded: the two partial sums leave out the last
        // and the first value.
        let cov = self.sum_lag - mean * ((self.sum - self.first) + (self.sum - self.last))
            + (n - 1.0) * mean * mean;
        (var > 1e-12 * self.sum_sq.max(f64::MIN_POSITIVE)).then(|| (cov / var).clamp(-1.0, 1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::Lag1;

    /// The streamed r₁ against the two-pass definition, on an AR(1) sequence (u_k = φ·u_{k−1} +
    /// e_k, whose r₁ tends to φ) and on white noise (r₁ within 4/√n of 0), offset by 100 so that
    /// the expanded sums must cancel a large mean.
    #[test]
    fn lag_one_autocorrelation_is_the_two_pass_value_and_finds_phi() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let normal = Normal::new(0.0, 1.0).unwrap();
        for phi in [0.0, 0.5, 0.9] {
            let mut u = Vec::new();
            let mut x = 0.0;
            for _ in 0..20_000 {
                x = phi * x + normal.sample(&mut rng);
                u.push(100.0 + x);
            }
            let mut r = Lag1::default();
            u.iter().for_each(|&v| r.push(v));
            let n = u.len() as f64;
            let m = u.iter().sum::<f64>() / n;
            let var: f64 = u.iter().map(|v| (v - m).powi(2)).sum();
            let cov: f64 = u.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum();
            let got = r.value().unwrap();
            assert!(
                (got - cov / var).abs() < 1e-9,
                "φ {phi}: {got} vs {}",
                cov / var
            );
            assert!((got - phi).abs() < 4.0 / n.sqrt(), "φ {phi}: r₁ {got}");
        }
        let mut r = Lag1::default();
        [1.0, 1.0, 1.0, f64::NAN].iter().for_each(|&v| r.push(v));
        assert_eq!(
            (r.count(), r.value()),
            (3, None),
            "a constant sequence has no r₁"
        );
    }

    use super::*;

    #[test]
    fn median_of_odd_and_even_counts_ignoring_non_finite() {
        assert_eq!(median(&[5.0, 1.0, 3.0]), Some(3.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&[f64::NAN, f64::INFINITY, 7.0]), Some(7.0));
        assert_eq!(median(&[f64::NAN]), None);
        assert_eq!(median(&[]), None);
    }

    #[test]
    fn one_spike_in_a_constant_series_is_the_only_outlier() {
        // MAD 0: the floor sets the spread.
        let mut v = vec![287.5; 40];
        v[17] = 1e6;
        let r = robust_mean(&v, 1.0).unwrap();
        assert_eq!(r.outliers, vec![17]);
        assert_eq!(r.mean, 287.5);
        assert_eq!(r.kept, 39);
    }

    #[test]
    fn normal_noise_keeps_everything_and_a_gross_error_goes() {
        // A deterministic, roughly normal sample (sum of uniforms) of σ ≈ 1.
        let mut x = 0.5_f64;
        let mut v: Vec<f64> = (0..200)
            .map(|_| {
                let mut s = 0.0;
                for _ in 0..12 {
                    x = (x * 997.0 + 0.123).fract();
                    s += x;
                }
                s - 6.0
            })
            .collect();
        let clean = robust_mean(&v, 0.0).unwrap();
        assert!(clean.outliers.is_empty(), "{:?}", clean.outliers);
        assert!((clean.sigma - 1.0).abs() < 0.25, "{}", clean.sigma);
        v.push(40.0);
        v.push(f64::NAN);
        let dirty = robust_mean(&v, 0.0).unwrap();
        assert_eq!(dirty.outliers, vec![200, 201]);
        assert!((dirty.mean - clean.mean).abs() < 1e-12);
    }
}
