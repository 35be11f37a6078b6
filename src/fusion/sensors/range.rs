//! Rangefinder: the distance d a downward-facing rangefinder measures along its axis, turned
//! into the vertical distance to the ground `d_v = d·cos φ·cos θ` (φ roll, θ pitch; flat ground
//! under the vehicle), with its noise from the data.
//!
//! ## Which samples
//!
//! The first stream of [`FlightLog::ranges`] with a downward sample is used (ArduPilot `RFND`,
//! PX4 `distance_sensor`, MAVLink `DISTANCE_SENSOR` / `RANGEFINDER`); the others are named in
//! the warnings. A sample is left out, and counted by reason ([`RangeRejections`]), when
//!
//! * it does not look down: orientation other than 25 (`MAV_SENSOR_ROTATION_PITCH_270`); a
//!   sample without an orientation is taken as down, the autopilots' default;
//! * its distance is outside the sensor's own `[min, max]` (PX4 `min_distance`/`max_distance`,
//!   MAVLink the same in cm) or, where the message has none, ArduPilot's `RNGFNDn_MIN_CM` /
//!   `RNGFNDn_MAX_CM` (`RNGFNDn_MIN` / `RNGFNDn_MAX` in m from 4.6) for instance n − 1 — PX4
//!   `isDataInRange` and ArduPilot's driver status both refuse such a range;
//! * its signal quality says it is invalid: PX4 `signal_quality` 0 (−1, unknown, is accepted,
//!   as PX4 EKF2 does), ArduPilot `RFND.Stat` other than 4 ("Good") where the field exists;
//! * the vehicle is tilted more than [`MAX_TILT_DEG`] (45°) from level, `cos φ·cos θ < cos 45°`,
//!   with φ, θ interpolated at the sample time as the accelerometer does
//!   ([`super::accel::attitude_at`]): PX4 EKF2's `range_cos_max_tilt` is cos 45° too. Without
//!   attitude in the log the tilt is taken as 0, with a warning.
//!
//! ## Noise
//!
//! From the data: the second difference `Δ²d_v` of successive accepted samples (closer than
//! [`MAX_NOISE_GAP_S`]) removes the slow motion, and white noise of σ gives `var(Δ²d_v) = 6σ²`,
//! so `σ̂ = 1.4826·MAD(Δ²d_v)/√6` (robust: a step onto a roof or a spike does not set it), and
//! `R = max(σ̂², (1 cm)²)` (the centimetre the messages resolve). With fewer than
//! [`MIN_NOISE_SAMPLES`] differences, PX4 EKF2's model is used instead, and the report says so:
//! `R = σ_0² + (k·d)²` (`EKF2_RNG_NOISE` σ_0 = 0.1 m, `EKF2_RNG_SFE` k = 0.05 per metre).
//!
//! PX4's model is not a floor under σ̂: it is a default for any sensor, and on the real log with
//! a rangefinder (`px4_aero_rangefinder_esc_status`, σ̂ = 0.031 m at 0.4–12.7 m) it is ten times
//! the measured noise and gives the terrain filter's range innovations a mean NIS of 0.12 (0.25
//! with `EKF2_RNG_NOISE` alone as the floor); with σ̂ the NIS is in [0.5, 2]
//! (`tests/rangefinder.rs`).
//!
//! ## As the height reference (`--height-ref range`)
//!
//! The measurement is `z = H_0 + d_v` with the row `[1, 0, 0, 0]` ([`SensorKind::Range`]):
//! the height over flat ground at the zero of the height above take-off H_0
//! ([`crate::fusion::TakeoffPlane::h_zero`]: the take-off plane H_b, or for a log that starts in
//! the air the autopilot's origin), like PX4's `EKF2_HGT_REF = 2`. It is
//! gated like the other heights and starts and re-initialises the filter. Under the other
//! references the same measurements feed the terrain filter ([`crate::fusion::terrain`]) instead.
//!
//! As the height, z also carries the ground's relief under the vehicle (and whatever else is
//! not flat ground: a hand, grass, a slope), which σ̂ does not see: Δ²d removes anything that
//! changes slowly over three samples, and relief at walking-to-survey speeds does. Its R is
//! therefore `k·σ̂²` with k = `fusion.rangeVarScale`, which the log's noise estimate sets by
//! covariance matching on the range innovations, never below 1 ([`crate::fusion::noise`]): on
//! the aero log k = 3.2 (R = (5.6 cm)²), and the range's NIS goes from 2.43 to 1.08.
//!
//! PX4 EKF2 covers the same with fixed parameters, `R = EKF2_RNG_NOISE² + (EKF2_RNG_SFE·d)²`
//! (0.1 m, 5 %), a default for any sensor and any ground, which on this log is ten times the
//! sensor's noise; with `EKF2_HGT_REF = 2` it assumes flat ground and leaves the relief to
//! that R. altfuse measures both parts instead: σ̂ from the sensor's own second differences,
//! the relief's share (k) from the innovations, as it does for the baro, the accelerometer and
//! a GPS without a reported accuracy. A relief model of R (σ² + (slope·speed·Δt)²) would need
//! the ground speed, which the logs do not give the fusion (the same reason the terrain
//! filter's q is fitted, [`crate::fusion::terrain`]).

use super::{Event, Prepared, Sensor};
use crate::error::Result;
use crate::logs::{FlightLog, RangeSample};
use crate::model::SensorKind;
use crate::params::{HeightRef, Params};
use crate::stats::median;
use serde::Serialize;

/// The largest tilt from level (°) at which a range is used (PX4 EKF2 `range_cos_max_tilt`).
pub const MAX_TILT_DEG: f64 = 45.0;
/// PX4 `EKF2_RNG_NOISE`: the range noise floor (m, 1σ).
pub const RNG_NOISE_M: f64 = 0.1;
/// PX4 `EKF2_RNG_SFE`: the range noise that grows with the range (m per m, 1σ).
pub const RNG_SFE: f64 = 0.05;
/// The floor under the measured noise σ̂ (m): the centimetre the rangefinder messages resolve
/// (MAVLink `DISTANCE_SENSOR` and ArduPilot `RFND` carry cm).
pub const RANGE_RESOLUTION_M: f64 = 0.01;
/// The longest interval (s) between three successive samples whose second difference measures
/// the noise.
pub const MAX_NOISE_GAP_S: f64 = 1.0;
/// Fewest second differences the noise is measured on.
pub const MIN_NOISE_SAMPLES: usize = 20;

/// The rangefinder height measurement (`--height-ref range` only).
pub(in crate::fusion) struct Range;

/// Why rangefinder samples were left out, and how many.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct RangeRejections {
    /// Not facing down (orientation ≠ 25).
    pub not_downward: usize,
    /// Outside the sensor's `[min, max]`.
    pub out_of_limits: usize,
    /// Signal quality 0, or ArduPilot status other than Good.
    pub bad_quality: usize,
    /// Tilted more than 45° from level.
    pub tilted: usize,
    /// A distance that is not a finite positive number.
    pub no_value: usize,
}

impl RangeRejections {
    /// Every sample left out.
    pub fn total(&self) -> usize {
        self.not_downward + self.out_of_limits + self.bad_quality + self.tilted + self.no_value
    }
}

/// One accepted rangefinder sample: the vertical distance to the ground and its variance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Vertical {
    /// Time (s).
    pub t: f64,
    /// `d·cos φ·cos θ` (m).
    pub z: f64,
    /// Its noise variance R (m²).
    pub var: f64,
}

/// What the rangefinder of a log gives ([`vertical_ranges`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct RangeSet {
    /// The stream used.
    pub name: String,
    /// The accepted samples, in time order.
    pub samples: Vec<Vertical>,
    /// What was left out.
    pub rejected: RangeRejections,
    /// The noise σ̂ measured from the data (m), when there were enough samples.
    pub sigma: Option<f64>,
    /// Where the noise came from, in words.
    pub noise_source: String,
    /// Warnings (other streams, no attitude, what was left out).
    pub warnings: Vec<String>,
}

/// The tilt cosine `cos φ·cos θ` below which a range is not used.
fn min_tilt_cos() -> f64 {
    MAX_TILT_DEG.to_radians().cos()
}

/// The ArduPilot rangefinder instance (0-based) of a stream name `RFND[n]` (0 otherwise).
fn instance(name: &str) -> usize {
    name.strip_suffix(']')
        .and_then(|s| s.rsplit_once('['))
        .and_then(|(_, n)| n.parse().ok())
        .unwrap_or(0)
}

/// The `[min, max]` (m) the log's ArduPilot parameters give rangefinder `inst` (0-based).
fn param_limits(log: &FlightLog, inst: usize) -> (Option<f64>, Option<f64>) {
    let p = &log.parameters;
    let n = inst + 1;
    let get = |cm: &str, m: &str| {
        p.get(&format!("RNGFND{n}_{cm}"))
            .map(|v| v / 100.0)
            .or_else(|| p.get(&format!("RNGFND{n}_{m}")).copied())
            .filter(|v| v.is_finite() && *v >= 0.0)
    };
    (
        get("MIN_CM", "MIN"),
        get("MAX_CM", "MAX").filter(|v| *v > 0.0),
    )
}

/// Why sample `s` is left out (before the tilt), if it is; `limits` are the parameters' `[min,
/// max]` used where the sample has none.
fn screen(s: &RangeSample, limits: (Option<f64>, Option<f64>)) -> Option<fn(&mut RangeRejections)> {
    if !s.downward() {
        return Some(|r| r.not_downward += 1);
    }
    if !(s.distance.is_finite() && s.distance > 0.0) {
        return Some(|r| r.no_value += 1);
    }
    if s.quality == Some(0.0) || s.status.is_some_and(|st| st != 4) {
        return Some(|r| r.bad_quality += 1);
    }
    let min = s.min.or(limits.0).filter(|v| v.is_finite());
    let max = s.max.or(limits.1).filter(|v| v.is_finite() && *v > 0.0);
    if min.is_some_and(|m| s.distance < m) || max.is_some_and(|m| s.distance > m) {
        return Some(|r| r.out_of_limits += 1);
    }
    None
}

/// The variance floor at slant range `d` (m²): PX4's `EKF2_RNG_NOISE² + (EKF2_RNG_SFE·d)²`.
pub fn variance_floor(d: f64) -> f64 {
    RNG_NOISE_M * RNG_NOISE_M + (RNG_SFE * d) * (RNG_SFE * d)
}

/// The noise σ (m) of the series `(t, z)` from its second differences (module documentation),
/// and how many there were; `None` below [`MIN_NOISE_SAMPLES`].
pub(in crate::fusion) fn noise_sigma(samples: &[(f64, f64)]) -> Option<(f64, usize)> {
    let d2: Vec<f64> = samples
        .windows(3)
        .filter(|w| w[2].0 - w[0].0 <= MAX_NOISE_GAP_S)
        .map(|w| w[2].1 - 2.0 * w[1].1 + w[0].1)
        .collect();
    if d2.len() < MIN_NOISE_SAMPLES {
        return None;
    }
    let med = median(&d2)?;
    let dev: Vec<f64> = d2.iter().map(|v| (v - med).abs()).collect();
    let mad = median(&dev)?;
    let sigma = 1.482_6 * mad / 6f64.sqrt();
    sigma.is_finite().then_some((sigma, d2.len()))
}

/// The accepted vertical ranges of `log` with their noise (module documentation); `None` when
/// the log has no rangefinder with a downward sample.
///
/// ```
/// use altfuse::fusion::vertical_ranges;
/// use altfuse::logs::{Clock, FlightLog, RangeSample, RangeStream};
/// let mut log = FlightLog::empty(Clock::Boot, 0.0);
/// let s = |t: f64, d: f64| RangeSample { t, distance: d, min: Some(0.2), max: Some(20.0),
///     quality: None, orientation: Some(25), status: None };
/// log.ranges.push(RangeStream { name: "distance_sensor_0".into(), sources: vec![], meta: (),
///     samples: vec![s(0.0, 5.0), s(0.1, 25.0)] });
/// let set = vertical_ranges(&log).unwrap();
/// assert_eq!(set.samples.len(), 1); // 25 m is beyond the sensor's 20 m
/// assert_eq!(set.rejected.out_of_limits, 1);
/// ```
pub fn vertical_ranges(log: &FlightLog) -> Option<RangeSet> {
    let k = log
        .ranges
        .iter()
        .position(|r| r.samples.iter().any(RangeSample::downward))?;
    let stream = &log.ranges[k];
    let mut warnings = Vec::new();
    for (i, other) in log.ranges.iter().enumerate() {
        if i != k {
            warnings.push(format!(
                "{}: rangefinder not used ({} samples); the height above ground is from {}",
                other.name,
                other.samples.len(),
                stream.name
            ));
        }
    }
    let limits = param_limits(log, instance(&stream.name));
    let att = log.attitude.as_ref().filter(|a| !a.samples.is_empty());
    if att.is_none() {
        warnings.push(format!(
            "{}: no attitude in the log; the rangefinder is taken as vertical (tilt 0)",
            stream.name
        ));
    }
    let cos_max = min_tilt_cos();
    let mut rejected = RangeRejections::default();
    let mut kept: Vec<(f64, f64, f64)> = Vec::with_capacity(stream.samples.len());
    let mut j = 0usize;
    for s in &stream.samples {
        if let Some(count) = screen(s, limits) {
            count(&mut rejected);
            continue;
        }
        let c = match att {
            Some(a) => {
                let (roll, pitch) = super::accel::attitude_at(&a.samples, &mut j, s.t);
                roll.cos() * pitch.cos()
            }
            None => 1.0,
        };
        // NaN (an attitude sample without a value) is tilted too.
        if c.is_nan() || c < cos_max {
            rejected.tilted += 1;
            continue;
        }
        kept.push((s.t, s.distance * c, s.distance));
    }
    let series: Vec<(f64, f64)> = kept.iter().map(|&(t, z, _)| (t, z)).collect();
    let measured = noise_sigma(&series);
    let noise_source = match measured {
        Some((sigma, n)) => format!(
            "σ̂ {sigma:.3} m from the MAD of {n} second differences (floor {RANGE_RESOLUTION_M} m)"
        ),
        None => format!(
            "too few samples to measure: PX4's EKF2_RNG_NOISE {RNG_NOISE_M} m + EKF2_RNG_SFE {RNG_SFE}·range"
        ),
    };
    let sigma = measured.map(|(s, _)| s);
    let var_of = |d: f64| match sigma {
        Some(s) => (s * s).max(RANGE_RESOLUTION_M * RANGE_RESOLUTION_M),
        None => variance_floor(d),
    };
    let samples = kept
        .iter()
        .map(|&(t, z, d)| Vertical {
            t,
            z,
            var: var_of(d),
        })
        .collect();
    let r = rejected;
    if r.total() > 0 {
        warnings.push(format!(
            "{}: {} of {} rangefinder samples not used: {} outside [min, max], {} tilted beyond {MAX_TILT_DEG}°, {} at bad signal quality, {} not facing down, {} without a distance",
            stream.name,
            r.total(),
            stream.samples.len(),
            r.out_of_limits,
            r.tilted,
            r.bad_quality,
            r.not_downward,
            r.no_value
        ));
    }
    Some(RangeSet {
        name: stream.name.clone(),
        samples,
        rejected,
        sigma,
        noise_source,
        warnings,
    })
}

impl Sensor for Range {
    fn kind(&self) -> SensorKind {
        SensorKind::Range
    }

    fn expected(&self, log: &FlightLog, params: &Params) -> usize {
        if params.fusion.height_ref == HeightRef::Range {
            log.ranges.first().map_or(0, |r| r.samples.len())
        } else {
            0
        }
    }

    fn prepare(&'static self, log: &FlightLog, params: &Params, out: &mut Prepared) -> Result<()> {
        if params.fusion.height_ref != HeightRef::Range {
            return Ok(());
        }
        let Some(set) = vertical_ranges(log) else {
            return Ok(());
        };
        let id = out.channel(self, &set.name, 0)?;
        let h_0 = out.takeoff.map_or(0.0, |t| t.h_zero);
        for v in &set.samples {
            out.events.push(Event {
                t: v.t,
                z: h_0 + v.z,
                aux: 0.0,
                var: v.var,
                channel: id,
            });
        }
        out.dropped(id, set.rejected.total());
        out.warnings.extend(set.warnings);
        Ok(())
    }

    fn variance(&self, ev: &Event, _index: usize, params: &Params) -> f64 {
        params.fusion.range_var_scale * ev.var
    }

    fn gate(&self, params: &Params) -> Option<f64> {
        params.fusion.gate_sigma
    }

    fn height(&self, z: f64, _bias: f64, _params: &Params) -> Option<f64> {
        Some(z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(distance: f64, min: Option<f64>, max: Option<f64>) -> RangeSample {
        RangeSample {
            t: 1.0,
            distance,
            min,
            max,
            quality: None,
            orientation: None,
            status: None,
        }
    }

    /// The reason `screen` gives, as the counter it bumps.
    fn reason(s: &RangeSample, limits: (Option<f64>, Option<f64>)) -> Option<RangeRejections> {
        screen(s, limits).map(|count| {
            let mut r = RangeRejections::default();
            count(&mut r);
            r
        })
    }

    /// A distance of 0 is no return, not a range of 0 m (many sensors log 0 for "nothing
    /// seen"): it is left out as no value even where no minimum is known.
    #[test]
    fn a_zero_distance_is_no_value() {
        let r = reason(&sample(0.0, None, None), (None, None)).unwrap();
        assert_eq!(r.no_value, 1, "{r:?}");
        assert_eq!(reason(&sample(0.01, None, None), (None, None)), None);
    }

    /// A maximum of 0 (or below) is "not set", not a limit every range exceeds: the sample's
    /// own, else the parameters'. A positive one is a limit.
    #[test]
    fn a_maximum_of_zero_is_no_maximum() {
        assert_eq!(reason(&sample(5.0, None, Some(0.0)), (None, None)), None);
        assert_eq!(reason(&sample(5.0, None, None), (None, Some(0.0))), None);
        assert_eq!(reason(&sample(5.0, None, Some(-1.0)), (None, None)), None);
        let r = reason(&sample(5.0, None, Some(4.0)), (None, None)).unwrap();
        assert_eq!(r.out_of_limits, 1, "{r:?}");
        let r = reason(&sample(0.1, None, None), (Some(0.2), Some(0.0))).unwrap();
        assert_eq!(r.out_of_limits, 1, "{r:?}");
    }

    /// The noise is measured from [`MIN_NOISE_SAMPLES`] (20) second differences and no fewer.
    /// A range alternating 0, c, 0, c, … at 10 Hz has second differences −2c, 2c, …: median 0,
    /// MAD 2c, so σ = 1.4826·2c/√6 (white noise of σ has var(Δ²) = 6σ²).
    #[test]
    fn the_range_noise_takes_twenty_second_differences_and_no_fewer() {
        let c = 0.05;
        let series = |n: usize| -> Vec<(f64, f64)> {
            (0..n)
                .map(|k| (k as f64 * 0.1, if k % 2 == 1 { c } else { 0.0 }))
                .collect()
        };
        assert_eq!(noise_sigma(&series(MIN_NOISE_SAMPLES + 1)), None);
        let (sigma, n) = noise_sigma(&series(MIN_NOISE_SAMPLES + 2)).unwrap();
        assert_eq!(n, MIN_NOISE_SAMPLES);
        let expected = 1.4826 * 2.0 * c / 6f64.sqrt();
        assert!(
            (sigma - expected).abs() < 1e-12,
            "{sigma} against {expected}"
        );
    }
}
