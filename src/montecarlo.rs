//! Monte-Carlo runs of the simulation: the same parameters with different seeds, accumulated
//! over time to check the filter against its own covariance.
//!
//! For each time step the accumulator keeps, across runs, the mean and spread of the altitude
//! error e = ĥ − h, its RMSE, the mean σ_h the filter claims, and the average NEES
//! `ε̄ = (1/N) Σ eᵀP⁻¹e` of the 4-state. For a consistent filter `N·ε̄ ~ χ²(4N)`, so ε̄ lies within
//! `[χ²₀.₀₂₅(4N)/N, χ²₀.₉₇₅(4N)/N]` 95 % of the time (Bar-Shalom, Li & Kirubarajan, §5.4).
//!
//! Runs are taken one at a time ([`MonteCarlo::step`]) so the browser can interleave them with
//! redraws and a progress bar; memory is O(samples), not O(runs × samples).

use crate::error::{Error, Result};
use crate::params::Params;
use crate::simulation::simulate;

/// Inverse of the standard normal CDF (Acklam's rational approximation, relative error
/// < 1.2e-9 over (0, 1)).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    if !(p > 0.0 && p < 1.0) {
        return if p <= 0.0 {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        };
    }
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// Quantile of the χ² distribution with `dof` degrees of freedom (Wilson–Hilferty). Against
/// scipy's exact values the relative error is 0.75 % at 10 degrees of freedom (lower 2.5 %
/// tail), under 0.05 % from 40 up (10 Monte-Carlo runs of the 4-state) and under 1e-5 at 400.
pub fn chi2_quantile(p: f64, dof: f64) -> f64 {
    let z = normal_quantile(p);
    let k = 2.0 / (9.0 * dof);
    dof * (1.0 - k + z * k.sqrt()).powi(3).max(0.0)
}

/// Accumulated Monte-Carlo statistics.
#[derive(Debug, Clone)]
pub struct MonteCarlo {
    params: Params,
    total: usize,
    done: usize,
    t: Vec<f64>,
    sum_e: Vec<f64>,
    sum_e2: Vec<f64>,
    sum_sigma: Vec<f64>,
    sum_nees: Vec<f64>,
    rmse_after_settle: Vec<f64>,
}

/// What the Monte-Carlo runs found, in numbers.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "camelCase")]
pub struct McSummary {
    /// Runs finished.
    pub runs: usize,
    /// Runs asked for.
    pub total: usize,
    /// Mean over runs of each run's RMSE after settling (m).
    pub mean_rmse_after_settle: f64,
    /// Spread (standard deviation) of that RMSE across runs (m).
    pub sd_rmse_after_settle: f64,
    /// Average NEES over runs and over time steps after settling.
    pub mean_nees_after_settle: f64,
    /// Lower 95 % bound of the average NEES.
    pub nees_lower: f64,
    /// Upper 95 % bound of the average NEES.
    pub nees_upper: f64,
    /// Fraction of time steps after settling whose average NEES is inside the bounds.
    pub fraction_inside: f64,
}

impl MonteCarlo {
    /// Prepares `runs` runs of `params`, with seeds `params.scenario.seed + i`.
    pub fn new(params: &Params, runs: usize) -> Result<Self> {
        params.validate()?;
        if !(1..=10_000).contains(&runs) {
            return Err(Error::param("runs", runs, "must be between 1 and 10 000"));
        }
        let n = params.samples();
        if n.saturating_mul(runs) > 200_000_000 {
            return Err(Error::param(
                "runs",
                runs,
                format!("{runs} runs of {n} samples is too much work; lower the runs or the rate"),
            ));
        }
        let dt = params.scenario.dt;
        Ok(MonteCarlo {
            params: params.clone(),
            total: runs,
            done: 0,
            t: (0..n).map(|k| k as f64 * dt).collect(),
            sum_e: vec![0.0; n],
            sum_e2: vec![0.0; n],
            sum_sigma: vec![0.0; n],
            sum_nees: vec![0.0; n],
            rmse_after_settle: Vec::with_capacity(runs),
        })
    }

    /// Runs one more seed. Returns false when all runs are done.
    pub fn step(&mut self) -> Result<bool> {
        if self.done >= self.total {
            return Ok(false);
        }
        let mut p = self.params.clone();
        p.scenario.seed = self.params.scenario.seed.wrapping_add(self.done as u64);
        let run = simulate(&p)?;
        for (k, (s, f)) in run.samples.iter().zip(&run.output.filtered).enumerate() {
            let e = f.x[0] - s.truth[0];
            self.sum_e[k] += e;
            self.sum_e2[k] += e * e;
            self.sum_sigma[k] += f.var[0].sqrt();
            self.sum_nees[k] += run.output.nees[k];
        }
        self.rmse_after_settle
            .push(run.metrics.rmse.estimate.after_settle);
        self.done += 1;
        Ok(self.done < self.total)
    }

    /// The parameters of the runs.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Runs finished.
    pub fn done(&self) -> usize {
        self.done
    }

    /// Runs asked for.
    pub fn total(&self) -> usize {
        self.total
    }

    /// Sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    fn per_run(&self, v: &[f64]) -> Vec<f64> {
        let n = self.done.max(1) as f64;
        v.iter().map(|x| x / n).collect()
    }

    /// Mean altitude error across runs at each time (m).
    pub fn mean_error(&self) -> Vec<f64> {
        self.per_run(&self.sum_e)
    }

    /// Standard deviation of the altitude error across runs at each time (m).
    pub fn sd_error(&self) -> Vec<f64> {
        let n = self.done as f64;
        self.sum_e
            .iter()
            .zip(&self.sum_e2)
            .map(|(s, s2)| {
                if n > 1.0 {
                    ((s2 - s * s / n) / (n - 1.0)).max(0.0).sqrt()
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// RMSE of the altitude across runs at each time (m).
    pub fn rmse(&self) -> Vec<f64> {
        self.per_run(&self.sum_e2)
            .into_iter()
            .map(f64::sqrt)
            .collect()
    }

    /// Mean σ_h the filter reported at each time (m).
    pub fn mean_sigma(&self) -> Vec<f64> {
        self.per_run(&self.sum_sigma)
    }

    /// Average NEES across runs at each time.
    pub fn mean_nees(&self) -> Vec<f64> {
        self.per_run(&self.sum_nees)
    }

    /// Two-sided 95 % bounds of the average NEES over the runs done.
    pub fn nees_bounds(&self) -> (f64, f64) {
        let n = self.done.max(1) as f64;
        (
            chi2_quantile(0.025, 4.0 * n) / n,
            chi2_quantile(0.975, 4.0 * n) / n,
        )
    }

    /// The numbers of the runs so far.
    pub fn summary(&self) -> McSummary {
        let settle = self.params.scenario.settle;
        let r = &self.rmse_after_settle;
        let m = r.len().max(1) as f64;
        let mean_r = r.iter().sum::<f64>() / m;
        let sd_r = if r.len() > 1 {
            (r.iter().map(|x| (x - mean_r).powi(2)).sum::<f64>() / (m - 1.0)).sqrt()
        } else {
            0.0
        };
        let (lo, hi) = self.nees_bounds();
        let nees = self.mean_nees();
        let late: Vec<f64> = self
            .t
            .iter()
            .zip(&nees)
            .filter(|(t, _)| **t >= settle)
            .map(|(_, v)| *v)
            .collect();
        let late = if late.is_empty() { nees.clone() } else { late };
        let k = late.len().max(1) as f64;
        McSummary {
            runs: self.done,
            total: self.total,
            mean_rmse_after_settle: mean_r,
            sd_rmse_after_settle: sd_r,
            mean_nees_after_settle: late.iter().sum::<f64>() / k,
            nees_lower: lo,
            nees_upper: hi,
            fraction_inside: late.iter().filter(|v| **v >= lo && **v <= hi).count() as f64 / k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn quantiles_match_published_tables() {
        assert_relative_eq!(normal_quantile(0.975), 1.959_963_985, max_relative = 1e-8);
        assert_relative_eq!(normal_quantile(0.5), 0.0, epsilon = 1e-12);
        assert_relative_eq!(normal_quantile(0.001), -3.090_232_306, max_relative = 1e-8);
        // χ² table values (e.g. NIST/SEMATECH e-Handbook, Table 1.3.6.7.4).
        assert_relative_eq!(chi2_quantile(0.975, 100.0), 129.561, max_relative = 1e-3);
        assert_relative_eq!(chi2_quantile(0.025, 100.0), 74.222, max_relative = 1e-3);
        assert_relative_eq!(chi2_quantile(0.975, 10.0), 20.483, max_relative = 2e-3);
        assert_relative_eq!(chi2_quantile(0.025, 10.0), 3.247, max_relative = 1e-2);
        // scipy.stats.chi2.ppf at 400 degrees of freedom (100 runs × 4 states).
        assert_relative_eq!(
            chi2_quantile(0.975, 400.0),
            457.305_481_966,
            max_relative = 1e-5
        );
        assert_relative_eq!(
            chi2_quantile(0.025, 400.0),
            346.481_765_363,
            max_relative = 1e-5
        );
    }

    #[test]
    fn consistent_filter_average_nees_is_inside_its_bounds() {
        // Start at the truth with an honest P(0). The truth is a deterministic sinusoid, not
        // white jerk, so no jerk density makes the filter exactly consistent: at the paper's
        // 1e-4 it is slightly optimistic (mean NEES ≈ 4.9), at ≥ 1e-3 pessimistic (≈ 3.3);
        // 2e-4 is the best match, with the average NEES inside its 95 % bounds.
        let mut p = Params::default();
        p.scenario.duration = 60.0;
        p.scenario.settle = 20.0;
        p.filter.x0 = [500.0, 1.0, 0.0, 0.0];
        p.filter.p0 = [100.0, 1.0, 0.01, 25.0];
        p.filter.jerk_psd = 2e-4;
        let mut mc = MonteCarlo::new(&p, 20).unwrap();
        while mc.step().unwrap() {}
        let s = mc.summary();
        assert_eq!(s.runs, 20);
        assert!(
            s.mean_nees_after_settle > s.nees_lower && s.mean_nees_after_settle < s.nees_upper,
            "{s:?}"
        );
        assert!(s.fraction_inside > 0.6, "{s:?}");
        // The paper's far start is inconsistent at first: NEES far above the bound early on.
        let mut mc = MonteCarlo::new(
            &Params {
                scenario: p.scenario.clone(),
                ..Params::default()
            },
            3,
        )
        .unwrap();
        while mc.step().unwrap() {}
        assert!(mc.mean_nees()[10] > mc.nees_bounds().1 * 10.0);
    }

    #[test]
    fn bad_run_counts_are_refused() {
        assert!(MonteCarlo::new(&Params::default(), 0).is_err());
        let mut p = Params::default();
        p.scenario.dt = 0.001;
        assert!(MonteCarlo::new(&p, 5000).is_err());
    }
}
