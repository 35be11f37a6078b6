//! The paper's experiment (`SPEC.md` §6): a simulated 200 s flight, its sensor streams, the
//! filtered and smoothed estimates, and summary metrics.
//!
//! Truth: `h(t) = H₀ + A·sin(ω·t)`, `v = A·ω·cos(ω·t)`, `a = −A·ω²·sin(ω·t)`; by default
//! H₀ = 500 m, A = 10 m, ω = 0.1 rad/s.
//!
//! Timing convention (so an independent implementation reproduces a run exactly): samples at
//! `t_k = k·dt`, `k = 0..=duration/dt`; at k = 0 the filter updates X̂(0)/P(0) with the first
//! samples (no prediction); for k ≥ 1 it predicts one step, then applies the scalar updates in the
//! order gps1, gps2, baro, accel.

use crate::atmosphere::GravityModel;
use crate::error::{Error, Result};
use crate::kalman::{rts_smooth, Estimate, Innovation};
use crate::model::{AltitudeFilter, Measurement, SensorKind, NX};
use crate::params::Params;
use crate::sensors::{Accelerometer, Barometer, Gps, Noise};
use serde::Serialize;

/// Names of the simulated sensors, in update order.
pub const SENSOR_NAMES: [&str; 4] = ["gps1", "gps2", "baro", "accel"];

/// One time sample: the truth and what each sensor reported.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time (s).
    pub t: f64,
    /// True [h (m), v (m/s), a (m/s²), baro bias b (m)].
    pub truth: [f64; 4],
    /// GPS altitudes of receivers 1 and 2 (m).
    pub gps: [f64; 2],
    /// Barometric altitude (m) converted from the reported pressure.
    pub baro: f64,
    /// The pressure the barometer reported (Pa).
    pub baro_pressure: f64,
    /// Measured vertical acceleration (m/s²).
    pub accel: f64,
}

impl Sample {
    /// The scalar measurements of this sample in update order, with the variances the filter
    /// assumes.
    pub fn measurements(&self, p: &Params) -> [Measurement; 4] {
        let f = &p.filter;
        [
            Measurement {
                kind: SensorKind::Gps,
                z: self.gps[0],
                r: f.gps_var[0],
            },
            Measurement {
                kind: SensorKind::Gps,
                z: self.gps[1],
                r: f.gps_var[1],
            },
            Measurement {
                kind: SensorKind::Baro,
                z: self.baro,
                r: f.baro_var,
            },
            Measurement {
                kind: SensorKind::Accel,
                z: self.accel,
                r: f.accel_var,
            },
        ]
    }
}

/// A state estimate reduced to what is reported: mean and variances (diagonal of P).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    /// [h, v, a, b].
    pub x: [f64; 4],
    /// [P_hh, P_vv, P_aa, P_bb].
    pub var: [f64; 4],
}

impl From<&Estimate<NX>> for Summary {
    fn from(e: &Estimate<NX>) -> Self {
        Summary {
            x: [e.x[0], e.x[1], e.x[2], e.x[3]],
            var: [e.p[(0, 0)], e.p[(1, 1)], e.p[(2, 2)], e.p[(3, 3)]],
        }
    }
}

/// The filter's output over a sample stream.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterRun {
    /// Estimate after each sample's updates.
    pub filtered: Vec<Summary>,
    /// Rauch–Tung–Striebel smoothed estimate at each sample.
    pub smoothed: Vec<Summary>,
    /// Innovation of each sensor at each sample, in [`SENSOR_NAMES`] order.
    pub innovations: Vec<[Innovation; 4]>,
}

/// A whole simulated run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The parameters it ran with.
    pub params: Params,
    /// Truth and sensor readings.
    pub samples: Vec<Sample>,
    /// Filter output.
    pub output: FilterRun,
    /// Summary metrics.
    pub metrics: Metrics,
}

/// Root-mean-square error over the whole run and after settling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Rmse {
    /// Over every sample (m).
    pub overall: f64,
    /// Over samples with t ≥ settle (m); NaN-free: equals `overall` if no sample is that late.
    pub after_settle: f64,
}

/// RMSE of each altitude source against the true altitude.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct RmseTable {
    /// The filter's estimate.
    pub estimate: Rmse,
    /// The smoother's estimate.
    pub smoothed: Rmse,
    /// GPS receiver 1 alone.
    pub gps1: Rmse,
    /// GPS receiver 2 alone.
    pub gps2: Rmse,
    /// The barometer alone (bias included).
    pub baro: Rmse,
    /// The plain average of the two GPS receivers.
    pub gps_mean: Rmse,
}

/// Mean NIS of each sensor (1 for a consistent filter).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct NisTable {
    /// GPS 1.
    pub gps1: f64,
    /// GPS 2.
    pub gps2: f64,
    /// Barometer.
    pub baro: f64,
    /// Accelerometer.
    pub accel: f64,
}

/// Summary metrics of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Metrics {
    /// Number of samples.
    pub samples: usize,
    /// The settle time used (s).
    pub settle: f64,
    /// RMSE of the estimate and of each raw source.
    pub rmse: RmseTable,
    /// Mean normalised innovation squared per sensor.
    pub mean_nis: NisTable,
    /// First time after which |h − ĥ| stays below 3 m to the end (s); None if it never does.
    pub convergence_time: Option<f64>,
    /// Largest |h − ĥ| after settling (m).
    pub max_abs_error_after_settle: f64,
    /// Filter's σ_h at the end of the run (m).
    pub final_sigma_h: f64,
}

/// The convergence band for [`Metrics::convergence_time`] (m).
pub const CONVERGENCE_BAND: f64 = 3.0;

/// Generates the truth and the sensor streams for `p` (validated first).
pub fn generate(p: &Params) -> Result<Vec<Sample>> {
    p.validate()?;
    let s = &p.scenario;
    let se = &p.sensors;
    let seed = s.seed;
    let mut gps = [
        Gps::new(se.gps_var[0], Noise::new(seed, 0)),
        Gps::new(se.gps_var[1], Noise::new(seed, 1)),
    ];
    let mut baro = Barometer::new(
        se.baro_var,
        se.baro_scale,
        p.sensor_bias()?,
        Noise::new(seed, 2),
        Noise::new(seed, 3),
    );
    let mut accel = Accelerometer::new(se.accel_var, Noise::new(seed, 4));
    let plane = p.atmosphere.reference;
    let gravity: GravityModel = p.atmosphere.gravity;
    let n = p.samples();
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * s.dt;
        let (sn, cs) = (s.omega * t).sin_cos();
        let h = s.base_altitude + s.amplitude * sn;
        let v = s.amplitude * s.omega * cs;
        let a = -s.amplitude * s.omega * s.omega * sn;
        if k > 0 {
            baro.step(s.dt);
        }
        let g = [gps[0].read(h), gps[1].read(h)];
        let indicated = baro.read(h);
        let pressure = plane.pressure_at(gravity.geopotential(indicated))?;
        let baro_alt = gravity.geometric(plane.altitude(pressure)?);
        out.push(Sample {
            t,
            truth: [h, v, a, baro.bias()],
            gps: g,
            baro: baro_alt,
            baro_pressure: pressure,
            accel: accel.read(a),
        });
    }
    Ok(out)
}

/// Runs the filter of `p` over `samples` (in time order) and smooths the result.
pub fn run_filter(p: &Params, samples: &[Sample]) -> Result<FilterRun> {
    p.validate()?;
    if samples.is_empty() {
        return Err(Error::param("samples", 0, "the run has no samples"));
    }
    let model = p.process_model()?;
    let (x0, p0) = p.initial();
    let mut filter = AltitudeFilter::new(model, x0, p0, p.filter.baro_scale, p.filter.gate_sigma)?;
    let n = samples.len();
    let mut priors = Vec::with_capacity(n);
    let mut posts = Vec::with_capacity(n);
    let mut dts = Vec::with_capacity(n);
    let mut innovations = Vec::with_capacity(n);
    for s in samples {
        dts.push(filter.advance(s.t)?);
        priors.push(*filter.estimate());
        let m = s.measurements(p);
        let inn = [
            filter.fuse(&m[0])?,
            filter.fuse(&m[1])?,
            filter.fuse(&m[2])?,
            filter.fuse(&m[3])?,
        ];
        innovations.push(inn);
        posts.push(*filter.estimate());
    }
    let smoothed = rts_smooth(&priors, &posts, |k| model.f(dts[k]))?;
    Ok(FilterRun {
        filtered: posts.iter().map(Summary::from).collect(),
        smoothed: smoothed.iter().map(Summary::from).collect(),
        innovations,
    })
}

fn rmse(samples: &[Sample], settle: f64, err: impl Fn(usize, &Sample) -> f64) -> Rmse {
    let (mut all, mut late, mut n_late) = (0.0, 0.0, 0usize);
    for (i, s) in samples.iter().enumerate() {
        let e = err(i, s);
        all += e * e;
        if s.t >= settle {
            late += e * e;
            n_late += 1;
        }
    }
    let overall = (all / samples.len().max(1) as f64).sqrt();
    Rmse {
        overall,
        after_settle: if n_late > 0 {
            (late / n_late as f64).sqrt()
        } else {
            overall
        },
    }
}

/// Computes the summary metrics of a filtered run against its truth.
pub fn metrics(p: &Params, samples: &[Sample], out: &FilterRun) -> Metrics {
    let settle = p.scenario.settle;
    let f = &out.filtered;
    let sm = &out.smoothed;
    let rmse = RmseTable {
        estimate: rmse(samples, settle, |i, s| f[i].x[0] - s.truth[0]),
        smoothed: rmse(samples, settle, |i, s| sm[i].x[0] - s.truth[0]),
        gps1: rmse(samples, settle, |_, s| s.gps[0] - s.truth[0]),
        gps2: rmse(samples, settle, |_, s| s.gps[1] - s.truth[0]),
        baro: rmse(samples, settle, |_, s| s.baro - s.truth[0]),
        gps_mean: rmse(samples, settle, |_, s| {
            0.5 * (s.gps[0] + s.gps[1]) - s.truth[0]
        }),
    };
    let n = out.innovations.len().max(1) as f64;
    let nis = |j: usize| out.innovations.iter().map(|inn| inn[j].nis).sum::<f64>() / n;
    let mut convergence_time = None;
    for (i, s) in samples.iter().enumerate().rev() {
        if (f[i].x[0] - s.truth[0]).abs() >= CONVERGENCE_BAND {
            break;
        }
        convergence_time = Some(s.t);
    }
    let max_abs_error_after_settle = samples
        .iter()
        .zip(f)
        .filter(|(s, _)| s.t >= settle)
        .fold(0.0_f64, |m, (s, e)| m.max((e.x[0] - s.truth[0]).abs()));
    Metrics {
        samples: samples.len(),
        settle,
        rmse,
        mean_nis: NisTable {
            gps1: nis(0),
            gps2: nis(1),
            baro: nis(2),
            accel: nis(3),
        },
        convergence_time,
        max_abs_error_after_settle,
        final_sigma_h: f.last().map_or(0.0, |e| e.var[0].sqrt()),
    }
}

/// Runs the whole experiment: generate, filter, smooth, measure.
pub fn simulate(p: &Params) -> Result<Run> {
    let samples = generate(p)?;
    let output = run_filter(p, &samples)?;
    let metrics = metrics(p, &samples, &output);
    Ok(Run {
        params: p.clone(),
        samples,
        output,
        metrics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truth_follows_the_papers_trajectory() {
        let s = generate(&Params::default()).unwrap();
        assert_eq!(s.len(), 2001);
        let last = s[2000];
        assert!((last.t - 200.0).abs() < 1e-9);
        assert!((last.truth[0] - (500.0 + 10.0 * (20.0_f64).sin())).abs() < 1e-9);
        assert!((last.truth[1] - (20.0_f64).cos()).abs() < 1e-9);
        assert!((last.truth[2] + 0.1 * (20.0_f64).sin()).abs() < 1e-9);
    }

    #[test]
    fn baro_round_trips_through_pressure() {
        // With no noise the barometer's altitude equals (1 + λ)h + b after the pressure round trip.
        let mut p = Params::default();
        p.sensors.baro_var = 1e-20;
        p.sensors.baro_scale = 0.01;
        for s in generate(&p).unwrap().iter().step_by(97) {
            let expect = 1.01 * s.truth[0] + s.truth[3];
            assert!((s.baro - expect).abs() < 1e-6, "{} vs {}", s.baro, expect);
            assert!(s.baro_pressure > 90_000.0 && s.baro_pressure < 101_325.0);
        }
    }

    #[test]
    fn convergence_time_is_none_when_it_never_converges() {
        let mut p = Params::default();
        p.scenario.duration = 5.0;
        let run = simulate(&p).unwrap();
        assert_eq!(run.metrics.convergence_time, None);
    }
}
