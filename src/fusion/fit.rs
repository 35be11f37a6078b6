//! The maximum-likelihood noise fit: the innovation log-likelihood of the gated filter, with
//! its decisions held fixed, maximised over the noise parameters, and checked on data it did
//! not see.
//!
//! * **Physical bounds.** Each parameter is searched inside its `bounds::FIT_*` range
//!   ([`crate::params::bounds`]: PX4 EKF2 and ArduPilot EKF3 parameter ranges, datasheets).
//!   With u = ln(value) ∈ [a, b], m = (a + b)/2 and w = (b − a)/2, Nelder–Mead moves an
//!   unbounded θ and the value is `exp(m + w·tanh(θ/w))`: near the middle u ≈ m + θ (the old
//!   log-space search), and no θ reaches outside the range, so the optimum can never be a
//!   degenerate 1e-9. A value that ends within 5 % of an end of its range is named.
//! * **Train and test.** The gate's accept / reject / reset decisions come from one run over the
//!   whole log at the starting parameters. The measurements from the filter's start to the
//!   midpoint of the flight's time span are the *first half*: the fit maximises their
//!   log-likelihood. The *second half* is then scored with the fitted and with the starting
//!   parameters: the filter runs on through it (its innovations are one-step predictions from
//!   the past only), so its log-likelihood is the full run's minus the first half's, at the same
//!   decisions. When the fitted parameters score worse there, the fit is rejected and the
//!   starting parameters are returned, with a note.
//! * **Messages.** The iterations and evaluations, whether the simplex converged or stopped at
//!   the evaluation cap (`fusion.fitMaxEvaluations`), each value on a bound, and a start that
//!   lay outside its range.
//!
//! What it cannot see: the measurements the start's gate rejected. A start far too confident in
//! a sensor (a GPS of σ 8 m started at 0.7 m) keeps only that sensor's small errors, and the fit
//! finds a variance too small for it (on tests/fit.rs's synthetic flight, k ≈ 4 for a true 64).

use super::optimise::nelder_mead;
use super::pass::{filter_pass, Decision};
use crate::error::{Error, Result};
use crate::logs::FlightLog;
use crate::model::SensorKind;
use crate::params::{bounds, Params};
use serde::Serialize;
use std::fmt;

/// A fitted value within this factor of an end of its range is reported as on the bound.
pub const NEAR_BOUND: f64 = 1.05;
/// Nelder–Mead stops when its simplex values (negative log-likelihoods) agree within this
/// relative tolerance, `tol·(1 + |ℓ|)`: 1e-3 nats on a log of 10⁶ measurements.
const TOLERANCE: f64 = 1e-9;
/// The search starts at most this fraction of the half-range from the middle (in ln), where the
/// tanh map still moves the value (a start on a bound would be a flat direction).
const START_INSIDE: f64 = 0.9;

/// Which end of its range a fitted value ended at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum BoundSide {
    /// Within [`NEAR_BOUND`] of the lower end.
    Lower,
    /// Within [`NEAR_BOUND`] of the upper end.
    Upper,
}

/// One fitted parameter: where it started, where the fit left it, and its range.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct FittedValue {
    /// JSON path, e.g. `filter.baroVar`.
    pub parameter: String,
    /// Its unit (empty when dimensionless).
    pub unit: String,
    /// The starting value (from the log's noise, or as given).
    pub start: f64,
    /// The value the fit found (the returned parameters hold it only when the fit is accepted).
    pub value: f64,
    /// Lower end of the fit's range.
    pub lo: f64,
    /// Upper end of the fit's range.
    pub hi: f64,
    /// Set when `value` ended on (within [`NEAR_BOUND`] of) an end of the range.
    pub at_bound: Option<BoundSide>,
}

/// The score of the second half of the flight, which the fit did not see.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct HeldOut {
    /// The split (s, log time): the fit used the measurements before it.
    pub split_time: f64,
    /// Accepted measurements in the second half (the log-likelihood's terms).
    pub measurements: usize,
    /// Its innovation log-likelihood at the starting parameters.
    pub log_likelihood_before: f64,
    /// Its innovation log-likelihood at the fitted parameters.
    pub log_likelihood_after: f64,
    /// `log_likelihood_before` per measurement.
    pub per_measurement_before: f64,
    /// `log_likelihood_after` per measurement.
    pub per_measurement_after: f64,
}

/// The result of [`fit_noise`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct FitResult {
    /// The parameters to fuse with: the fitted values when the fit is accepted, else the
    /// starting ones (the log's noise in place, `fusion.noiseFromLog` off).
    pub params: Params,
    /// Names (JSON paths) of the fitted parameters.
    pub fitted: Vec<String>,
    /// Each fitted parameter's start, fitted value and range.
    pub values: Vec<FittedValue>,
    /// Innovation log-likelihood of the first half at the starting parameters (fixed
    /// decisions).
    pub log_likelihood_before: f64,
    /// Innovation log-likelihood of the first half at the fitted parameters (same decisions).
    pub log_likelihood_after: f64,
    /// Accepted measurements in the first half.
    pub fit_measurements: usize,
    /// The second half's score.
    pub held_out: HeldOut,
    /// True when the fitted parameters are returned (they improved the first half and did not
    /// score worse on the second).
    pub accepted: bool,
    /// Nelder–Mead iterations.
    pub iterations: usize,
    /// Objective evaluations.
    pub evaluations: usize,
    /// The cap on them (`fusion.fitMaxEvaluations`).
    pub max_evaluations: usize,
    /// False when the cap stopped the search before it converged.
    pub converged: bool,
    /// What the user should know: the cap, values on a bound, a start outside its range, a
    /// rejection.
    pub notes: Vec<String>,
}

impl fmt::Display for FitResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let h = &self.held_out;
        let per = |ll: f64, n: usize| if n > 0 { ll / n as f64 } else { 0.0 };
        writeln!(
            f,
            "fit: log-likelihood {:.3} -> {:.3} on the first half (t < {:.1} s, {} measurements; {:.4} -> {:.4} per measurement)",
            self.log_likelihood_before,
            self.log_likelihood_after,
            h.split_time,
            self.fit_measurements,
            per(self.log_likelihood_before, self.fit_measurements),
            per(self.log_likelihood_after, self.fit_measurements),
        )?;
        writeln!(
            f,
            "  held out, the second half ({} measurements): {:.4} -> {:.4} per measurement ({:.3} -> {:.3})",
            h.measurements,
            h.per_measurement_before,
            h.per_measurement_after,
            h.log_likelihood_before,
            h.log_likelihood_after
        )?;
        writeln!(
            f,
            "  {} iterations, {} of at most {} evaluations, {}",
            self.iterations,
            self.evaluations,
            self.max_evaluations,
            if self.converged {
                "converged"
            } else {
                "not converged"
            }
        )?;
        for v in &self.values {
            writeln!(
                f,
                "  {:<24} {:>11.4e} -> {:>11.4e} {:<8} range {}–{}{}",
                v.parameter,
                v.start,
                v.value,
                v.unit,
                bounds::number(v.lo),
                bounds::number(v.hi),
                match v.at_bound {
                    Some(BoundSide::Lower) => "  ON THE LOWER BOUND",
                    Some(BoundSide::Upper) => "  ON THE UPPER BOUND",
                    None => "",
                }
            )?;
        }
        for n in &self.notes {
            writeln!(f, "  {n}")?;
        }
        writeln!(
            f,
            "  {}",
            if self.accepted {
                "the fitted parameters are used"
            } else {
                "the fit is rejected: the starting parameters are used"
            }
        )
    }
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
    fn name(self, p: &Params) -> &'static str {
        match self {
            Knob::GpsScale => "fusion.gpsAccuracyScale",
            Knob::GpsVar => "filter.gpsVar",
            Knob::BaroVar => "filter.baroVar",
            Knob::AccelVar => "filter.accelVar",
            Knob::JerkPsd => "filter.jerkPsd",
            Knob::BiasVar if p.filter.bias_tau.is_some() => "filter.biasVar",
            Knob::BiasVar => "filter.biasWalkPsd",
        }
    }

    /// The physical range the fit searches ([`crate::params::bounds`], `FIT_*`). Each lies
    /// inside the parameter's valid range, so a fitted value always validates.
    fn bound(self, p: &Params) -> bounds::Bound {
        match self {
            Knob::GpsScale => bounds::FIT_GPS_ACCURACY_SCALE,
            Knob::GpsVar => bounds::FIT_GPS_VAR,
            Knob::BaroVar => bounds::FIT_BARO_VAR,
            Knob::AccelVar => bounds::FIT_ACCEL_VAR,
            Knob::JerkPsd => bounds::FIT_JERK_PSD,
            Knob::BiasVar if p.filter.bias_tau.is_some() => bounds::FIT_BIAS_VAR,
            Knob::BiasVar => bounds::FIT_BIAS_WALK_PSD,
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

/// The map from the search variable θ to a value in `[lo, hi]` (module documentation) and back.
#[derive(Clone, Copy)]
struct Squash {
    mid: f64,
    half: f64,
    lo: f64,
    hi: f64,
}

impl Squash {
    fn new(b: bounds::Bound) -> Squash {
        let (a, c) = (b.lo.ln(), b.hi.ln());
        Squash {
            mid: 0.5 * (a + c),
            half: 0.5 * (c - a),
            lo: b.lo,
            hi: b.hi,
        }
    }

    fn value(self, theta: f64) -> f64 {
        (self.mid + self.half * (theta / self.half).tanh())
            .exp()
            .clamp(self.lo, self.hi)
    }

    /// θ of `value`, moved inside [`START_INSIDE`] of the half-range.
    fn theta(self, value: f64) -> f64 {
        let r = START_INSIDE;
        let u = value
            .ln()
            .clamp(self.mid - r * self.half, self.mid + r * self.half);
        self.half * ((u - self.mid) / self.half).atanh()
    }

    fn side(self, value: f64) -> Option<BoundSide> {
        if value <= self.lo * NEAR_BOUND {
            Some(BoundSide::Lower)
        } else if value >= self.hi / NEAR_BOUND {
            Some(BoundSide::Upper)
        } else {
            None
        }
    }
}

/// Fits the noise parameters of `params` to `log` (module documentation): the GPS variance
/// (`fusion.gpsAccuracyScale` when the receivers report their accuracy, else `filter.gpsVar`,
/// both receivers alike), `filter.baroVar`, `filter.accelVar`, `filter.jerkPsd` and the bias
/// (`filter.biasWalkPsd` when `biasTau` is null, else `filter.biasVar`), each only when its
/// sensor is in the log, on the first half of the flight, at most `fusion.fitMaxEvaluations`
/// evaluations; scored on the second half.
///
/// Errors: invalid parameters, a log of several flights, a log with no height measurement, or
/// one too short to split into two halves with measurements in each.
pub fn fit_noise(log: &FlightLog, params: &Params) -> Result<FitResult> {
    params.validate()?;
    crate::logs::single_flight(log)?;
    // The fit starts from the noise the log gives (when `fusion.noiseFromLog` is on) and then
    // moves it: the parameters it tries, and the ones it returns, are used as given.
    let super::Configured {
        params: mut configured,
        mut prep,
        ..
    } = super::configure(log, params, &mut |_| {})?;
    configured.fusion.noise_from_log = false;
    let params = &configured;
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

    // The split: the midpoint of the time from the filter's start to the last measurement.
    let too_short = |why: &str| {
        let names: Vec<&str> = log.files.iter().map(|f| f.name.as_str()).collect();
        Error::input(
            names.join(", "),
            None,
            None,
            format!("too short to fit the noise: {why}"),
        )
    };
    let start = decisions
        .iter()
        .position(|d| *d != Decision::Skip)
        .ok_or_else(|| too_short("the filter never started"))?;
    let (t0, t1) = (
        prep.events[start].t,
        prep.events.last().map_or(f64::NAN, |e| e.t),
    );
    let split_time = 0.5 * (t0 + t1);
    let split = prep.events.partition_point(|e| e.t < split_time);
    let accepted_in = |d: &[Decision]| d.iter().filter(|d| **d == Decision::Accept).count();
    let (n_fit, n_held) = (
        accepted_in(&decisions[..split]),
        accepted_in(&decisions[split..]),
    );
    if split <= start || n_fit == 0 || n_held == 0 {
        return Err(too_short(&format!(
            "the flight from {t0:.3} s to {t1:.3} s does not split into two halves with accepted measurements in each ({n_fit} and {n_held})"
        )));
    }

    let squash: Vec<Squash> = knobs.iter().map(|k| Squash::new(k.bound(params))).collect();
    let starts: Vec<f64> = knobs.iter().map(|k| k.get(params)).collect();
    let mut notes = Vec::new();
    for ((k, s), v) in knobs.iter().zip(&squash).zip(&starts) {
        if *v < s.lo || *v > s.hi {
            notes.push(format!(
                "{} started at {}, outside its physical range {}–{} {} ({}): the search started inside it",
                k.name(params),
                bounds::number(*v),
                bounds::number(s.lo),
                bounds::number(s.hi),
                k.bound(params).unit,
                k.bound(params).meaning
            ));
        }
    }
    let theta0: Vec<f64> = squash
        .iter()
        .zip(&starts)
        .map(|(s, v)| s.theta(*v))
        .collect();
    let with = |theta: &[f64]| -> Params {
        let mut p = params.clone();
        for ((k, s), th) in knobs.iter().zip(&squash).zip(theta) {
            k.set(&mut p, s.value(*th));
        }
        p
    };

    // The first half: the events before the split (the rest are put back to score it).
    let second: Vec<_> = prep.events.split_off(split);
    let fit_decisions = &decisions[..split];
    let first_half = |p: &Params| -> f64 {
        match filter_pass(&prep, p, Some(fit_decisions), false) {
            Ok(pass) if pass.log_likelihood.is_finite() => pass.log_likelihood,
            _ => f64::NEG_INFINITY,
        }
    };
    let before = first_half(params);
    let max_evaluations = params.fusion.fit_max_evaluations;
    let min = nelder_mead(
        &|theta: &[f64]| -first_half(&with(theta)),
        &theta0,
        1.0,
        max_evaluations,
        TOLERANCE,
    );
    // The start is kept when the search found nothing better on the first half.
    let improved = -min.value > before;
    let (fitted, after) = if improved {
        (with(&min.x), -min.value)
    } else {
        (params.clone(), before)
    };
    fitted.validate()?;
    prep.events.extend(second);

    // The second half, held out: the whole run minus the first half, at the same decisions.
    let whole = |p: &Params| -> Result<f64> {
        Ok(filter_pass(&prep, p, Some(&decisions), false)?.log_likelihood)
    };
    let held_before = whole(params)? - before;
    let held_after = whole(&fitted)? - after;
    let held_out = HeldOut {
        split_time,
        measurements: n_held,
        log_likelihood_before: held_before,
        log_likelihood_after: held_after,
        per_measurement_before: held_before / n_held as f64,
        per_measurement_after: held_after / n_held as f64,
    };

    if min.converged {
        notes.push(format!(
            "converged after {} iterations ({} evaluations)",
            min.iterations, min.evaluations
        ));
    } else {
        notes.push(format!(
            "stopped at the cap of {max_evaluations} evaluations (fusion.fitMaxEvaluations) after {} iterations, before converging: raise the cap to let it finish",
            min.iterations
        ));
    }
    let mut values = Vec::new();
    for ((k, s), v0) in knobs.iter().zip(&squash).zip(&starts) {
        let v = k.get(&fitted);
        let side = s.side(v);
        if let Some(side) = side {
            let (end, way) = match side {
                BoundSide::Lower => (s.lo, "lower"),
                BoundSide::Upper => (s.hi, "upper"),
            };
            notes.push(format!(
                "{} = {v:.4e} is on the {way} bound {} {} of its physical range ({}): the data ask for a value outside it, so a sensor or the model is not what the range assumes",
                k.name(params),
                bounds::number(end),
                k.bound(params).unit,
                k.bound(params).meaning
            ));
        }
        values.push(FittedValue {
            parameter: k.name(params).to_owned(),
            unit: k.bound(params).unit.to_owned(),
            start: *v0,
            value: v,
            lo: s.lo,
            hi: s.hi,
            at_bound: side,
        });
    }
    let accepted = improved && held_after >= held_before;
    if !improved {
        notes.push("the search found nothing better than the start on the first half".into());
    } else if !accepted {
        notes.push(format!(
            "rejected: on the held-out second half the fit scores {:.4} per measurement against {:.4} at the start, so it fits the first half's noise, not the sensors'",
            held_out.per_measurement_after, held_out.per_measurement_before
        ));
    }
    Ok(FitResult {
        params: if accepted { fitted } else { configured.clone() },
        fitted: knobs.iter().map(|k| k.name(params).to_owned()).collect(),
        values,
        log_likelihood_before: before,
        log_likelihood_after: after,
        fit_measurements: n_fit,
        held_out,
        accepted,
        iterations: min.iterations,
        evaluations: min.evaluations,
        max_evaluations,
        converged: min.converged,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each knob's name is the JSON path of the parameter it sets (the names the report and
    /// the fitted parameter file use), for either bias model: set through the knob, the value
    /// is found at that path of the serialised parameters.
    #[test]
    fn each_knob_is_named_by_the_parameter_it_sets() {
        let knobs = [
            Knob::GpsScale,
            Knob::GpsVar,
            Knob::BaroVar,
            Knob::AccelVar,
            Knob::JerkPsd,
            Knob::BiasVar,
        ];
        for tau in [None, Some(60.0)] {
            for k in knobs {
                let mut p = Params::default();
                p.filter.bias_tau = tau;
                k.set(&mut p, 0.123_456);
                let json = serde_json::to_value(&p).expect("serialise");
                let name = k.name(&p);
                let at = name
                    .split('.')
                    .try_fold(&json, |v, key| v.get(key))
                    .unwrap_or_else(|| panic!("{name}: no such parameter"));
                // gpsVar is one variance per receiver, both set.
                let value = at.get(0).unwrap_or(at).as_f64();
                assert_eq!(value, Some(0.123_456), "{name} (bias τ {tau:?}): {at}");
                assert_eq!(k.get(&p), 0.123_456, "{name}");
            }
        }
        // The bias knob is bounded as the parameter it sets: the random walk's density in
        // m²/s, the Gauss–Markov variance in m².
        let mut p = Params::default();
        p.filter.bias_tau = None;
        assert_eq!(Knob::BiasVar.bound(&p), bounds::FIT_BIAS_WALK_PSD);
        assert_eq!(Knob::BiasVar.bound(&p).unit, "m²/s");
        p.filter.bias_tau = Some(60.0);
        assert_eq!(Knob::BiasVar.bound(&p), bounds::FIT_BIAS_VAR);
        assert_eq!(Knob::BiasVar.bound(&p).unit, "m²");
    }

    /// A flight whose second half holds no accepted measurement has nothing to score the fit
    /// on: it is refused with a message, not scored over nothing. GPS at 100 m once a second
    /// for 10 s, then one fix 1 km off at 20 s, which the gate rejects: the split at 10 s
    /// leaves that fix alone in the second half.
    #[test]
    fn a_flight_with_nothing_accepted_in_one_half_is_not_fitted() {
        use crate::logs::{synth, GpsSample};
        let fix = |t: f64, alt: f64| GpsSample {
            t,
            alt,
            vacc: Some(1.0),
            fix_ok: true,
        };
        let mut log = synth::flight();
        let mut fixes: Vec<GpsSample> = (0..10).map(|k| fix(k as f64, 100.0)).collect();
        fixes.push(fix(20.0, 1100.0));
        log.gps.push(synth::gps(fixes));
        let e = fit_noise(&log, &Params::default()).unwrap_err().to_string();
        assert!(
            e.contains("does not split into two halves") && e.contains("(10 and 0)"),
            "{e}"
        );
    }

    #[test]
    fn the_map_never_leaves_the_range_and_is_the_log_search_near_the_middle() {
        for b in [
            bounds::FIT_BARO_VAR,
            bounds::FIT_GPS_ACCURACY_SCALE,
            bounds::FIT_JERK_PSD,
        ] {
            let s = Squash::new(b);
            for th in [-1e300, -1e6, -50.0, 0.0, 50.0, 1e6, 1e300] {
                let v = s.value(th);
                assert!(v >= b.lo && v <= b.hi, "{th} -> {v}");
            }
            assert_eq!(s.side(s.value(-1e6)), Some(BoundSide::Lower));
            assert_eq!(s.side(s.value(1e6)), Some(BoundSide::Upper));
            // At the middle (the geometric mean of the ends) dln(value)/dθ = 1.
            let mid = (b.lo * b.hi).sqrt();
            let (a, c) = (s.value(-1e-4).ln(), s.value(1e-4).ln());
            assert!(((c - a) / 2e-4 - 1.0).abs() < 1e-6);
            assert!((s.value(0.0) / mid - 1.0).abs() < 1e-12);
            assert_eq!(s.side(mid), None);
            // A start inside round-trips, above the middle and below it; one on or beyond an
            // end starts inside.
            for v in [mid * 3.0, mid / 3.0] {
                assert!((s.value(s.theta(v)) / v - 1.0).abs() < 1e-9, "{v}");
            }
            for v in [b.lo, b.lo / 1e3, b.hi, b.hi * 1e3] {
                assert_eq!(s.side(s.value(s.theta(v))), None, "{v}");
            }
        }
    }
}
