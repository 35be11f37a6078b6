//! The maximum-likelihood noise fit: the innovation log-likelihood of the gated filter, with
//! its decisions held fixed, maximised over the logarithms of the noise parameters.

use super::optimise::nelder_mead;
use super::pass::filter_pass;
use super::sensors::prepare;
use crate::error::Result;
use crate::logs::FlightLog;
use crate::model::SensorKind;
use crate::params::{bounds, Params};
use serde::Serialize;

/// The result of [`fit_noise`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct FitResult {
    /// The parameters with the fitted values in place.
    pub params: Params,
    /// Names (JSON paths) of the fitted parameters.
    pub fitted: Vec<String>,
    /// Innovation log-likelihood at the starting parameters (fixed decisions).
    pub log_likelihood_before: f64,
    /// Innovation log-likelihood at the fitted parameters (same decisions).
    pub log_likelihood_after: f64,
    /// Nelder–Mead iterations.
    pub iterations: usize,
    /// Objective evaluations.
    pub evaluations: usize,
}

#[derive(Clone, Copy)]
enum Knob {
    GpsScale,
    GpsVar,
    BaroVar,
    AccelVar,
    JerkPsd,
    BiasVar,
}

impl Knob {
    fn name(self) -> &'static str {
        match self {
            Knob::GpsScale => "fusion.gpsAccuracyScale",
            Knob::GpsVar => "filter.gpsVar",
            Knob::BaroVar => "filter.baroVar",
            Knob::AccelVar => "filter.accelVar",
            Knob::JerkPsd => "filter.jerkPsd",
            Knob::BiasVar => "filter.biasVar",
        }
    }
    /// The parameter's valid range ([`crate::params::bounds`]): the fit searches inside it, so a
    /// fitted value always validates.
    fn bound(self, p: &Params) -> bounds::Bound {
        match self {
            Knob::GpsScale => bounds::ACCURACY_SCALE,
            Knob::GpsVar | Knob::BaroVar => bounds::VARIANCE_M2,
            Knob::AccelVar => bounds::VARIANCE_ACCEL,
            Knob::JerkPsd => bounds::JERK_PSD,
            Knob::BiasVar if p.filter.bias_tau.is_some() => bounds::VARIANCE_M2,
            Knob::BiasVar => bounds::WALK_PSD,
        }
    }

    fn get(self, p: &Params) -> f64 {
        match self {
            Knob::GpsScale => p.fusion.gps_accuracy_scale,
            Knob::GpsVar => p.filter.gps_var[0],
            Knob::BaroVar => p.filter.baro_var,
            Knob::AccelVar => p.filter.accel_var,
            Knob::JerkPsd => p.filter.jerk_psd,
            Knob::BiasVar => {
                if p.filter.bias_tau.is_some() {
                    p.filter.bias_var
                } else {
                    p.filter.bias_walk_psd
                }
            }
        }
    }
    fn set(self, p: &mut Params, v: f64) {
        match self {
            Knob::GpsScale => p.fusion.gps_accuracy_scale = v,
            Knob::GpsVar => p.filter.gps_var = [v, v],
            Knob::BaroVar => p.filter.baro_var = v,
            Knob::AccelVar => p.filter.accel_var = v,
            Knob::JerkPsd => p.filter.jerk_psd = v,
            Knob::BiasVar => {
                if p.filter.bias_tau.is_some() {
                    p.filter.bias_var = v
                } else {
                    p.filter.bias_walk_psd = v
                }
            }
        }
    }
}

/// Fits the noise parameters of `params` to `log` by maximising the innovation log-likelihood
/// (module documentation): the GPS variance (`fusion.gpsAccuracyScale` when the receivers report
/// their accuracy, else `filter.gpsVar`, both receivers alike), `filter.baroVar`,
/// `filter.accelVar`, `filter.jerkPsd` and `filter.biasVar` (the random-walk density when
/// `biasTau` is null), each only when its sensor is in the log. Nelder–Mead in log-space, at most
/// `fusion.fitMaxEvaluations` evaluations.
pub fn fit_noise(log: &FlightLog, params: &Params) -> Result<FitResult> {
    params.validate()?;
    crate::logs::single_flight(log)?;
    // The fit starts from the noise the log gives (when `fusion.noiseFromLog` is on) and then
    // moves it: the parameters it tries, and the ones it returns, are used as given.
    let mut configured = super::configure(log, params)?.params;
    configured.fusion.noise_from_log = false;
    let params = &configured;
    let prep = prepare(log, params)?;
    let first = filter_pass(&prep, params, None, false)?;
    let decisions = first.decisions;
    let has = |k: SensorKind| prep.sensors.iter().any(|s| s.kind == k);
    let reported = prep.events.iter().any(|e| {
        prep.channels[usize::from(e.channel)].sensor.kind() == SensorKind::Gps && e.aux.is_finite()
    });
    let mut knobs = Vec::new();
    if has(SensorKind::Gps) {
        knobs.push(if reported {
            Knob::GpsScale
        } else {
            Knob::GpsVar
        });
    }
    if has(SensorKind::Baro) {
        knobs.push(Knob::BaroVar);
        knobs.push(Knob::BiasVar);
    }
    if has(SensorKind::Accel) {
        knobs.push(Knob::AccelVar);
    }
    knobs.push(Knob::JerkPsd);
    let start: Vec<f64> = knobs.iter().map(|k| k.get(params).ln()).collect();
    let with = |theta: &[f64]| -> Params {
        let mut p = params.clone();
        for (k, th) in knobs.iter().zip(theta) {
            let b = k.bound(params);
            k.set(&mut p, th.clamp(b.lo.ln(), b.hi.ln()).exp());
        }
        p
    };
    let objective = |theta: &[f64]| -> f64 {
        let p = with(theta);
        match filter_pass(&prep, &p, Some(&decisions), false) {
            Ok(pass) if pass.log_likelihood.is_finite() => -pass.log_likelihood,
            _ => f64::INFINITY,
        }
    };
    let before = -objective(&start);
    let (best, f_best, iterations, evaluations) =
        nelder_mead(&objective, &start, 1.0, params.fusion.fit_max_evaluations);
    let (theta, after) = if -f_best > before {
        (best, -f_best)
    } else {
        (start, before)
    };
    let fitted = with(&theta);
    fitted.validate()?;
    Ok(FitResult {
        params: fitted,
        fitted: knobs.iter().map(|k| k.name().to_owned()).collect(),
        log_likelihood_before: before,
        log_likelihood_after: after,
        iterations,
        evaluations,
    })
}
