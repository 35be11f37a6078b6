//! Vertical acceleration: the primary accelerometer's body FRD specific force f turned into
//! vertical acceleration, up positive, `z = a + ω₃`; never gated, never a height.
//!
//! With roll φ and pitch θ the down row of the body→NED rotation is
//! `[−sin θ, sin φ cos θ, cos φ cos θ]`, so `f_D = −sin θ·f_x + sin φ cos θ·f_y + cos φ cos θ·f_z`
//! and, since specific force is acceleration minus gravity (`g` down in NED),
//! `a_up = −(f_D + g_n)`: level at rest `f = [0, 0, −g_n]` gives 0. Without attitude (or with only
//! the z axis) the level-flight form `a_up ≈ −(f_z + g_n)` is used, with a warning. The attitude
//! is interpolated linearly between its samples (the roll difference wrapped to ±π).
//!
//! Samples with `|a_up| > fusion.accelLimit` are dropped; the rest are block-averaged to
//! `fusion.accelRate` (n samples per block → one measurement with
//! `R = (filter.accelVar + σ̂²_vib) / n`). σ̂²_vib is the vibration variance measured from the
//! data (`fusion.accelNoiseFromData`): an exponential average (weight 1/50) of ½(Δa)² between
//! successive raw samples — white noise fills it, a slowly varying true acceleration does not.
//! The mean of a_up over the take-off window, where the vehicle does not accelerate vertically,
//! is removed first (`fusion.accelBiasFromTakeoff`, a robust mean): accelerometer bias and the
//! level form's offset. A log that starts in the air has no such window: the whole log's mean
//! is removed instead (bias plus the change of vertical speed over its duration), when it is
//! within what a calibrated IMU shows.

use super::{Event, Prepared, Sensor};
use crate::atmosphere::G_N;
use crate::error::Result;
use crate::logs::{AccelAxes, FlightLog};
use crate::model::SensorKind;
use crate::params::Params;
use crate::stats::robust_mean;

/// Floor of the robust spread of a_up over the take-off window (m/s²; see [`crate::stats`]).
const ACCEL_OFFSET_FLOOR: f64 = 0.5;
/// The largest vertical-acceleration offset (m/s²) a standing vehicle with a known attitude
/// shows: beyond it the take-off window was not stationary.
const MAX_STANDING_OFFSET: f64 = 0.4;

/// The vertical-acceleration measurement.
pub(in crate::fusion) struct Accel;

impl Sensor for Accel {
    fn kind(&self) -> SensorKind {
        SensorKind::Accel
    }

    fn expected(&self, log: &FlightLog, params: &Params) -> usize {
        log.accel.first().map_or(0, |a| {
            let span =
                a.samples.last().map_or(0.0, |l| l.t) - a.samples.first().map_or(0.0, |f| f.t);
            a.samples
                .len()
                .min((span.max(0.0) * params.fusion.accel_rate) as usize + 2)
        })
    }

    fn prepare(&'static self, log: &FlightLog, params: &Params, out: &mut Prepared) -> Result<()> {
        let fp = &params.fusion;
        let Some(acc) = log.accel.first() else {
            return Ok(());
        };
        let id = out.channel(self, &acc.name, 0)?;
        if log.accel.len() > 1 {
            out.warnings.push(format!(
                "{} accelerometers in the log; only the primary one ({}) is fused",
                log.accel.len(),
                acc.name
            ));
        }
        let mut notes_accel_bias = None;
        let att = log
            .attitude
            .as_ref()
            .filter(|a| !a.samples.is_empty() && acc.meta == AccelAxes::Xyz);
        if att.is_none() {
            out.warnings.push(format!(
                "{}: {}; vertical acceleration from the level-flight approximation a_up ≈ −(f_z + g)",
                acc.name,
                if acc.meta == AccelAxes::ZOnly {
                    "only the z axis is logged"
                } else {
                    "no attitude in the log"
                }
            ));
        }
        let a_up_of = |j: &mut usize, s: &crate::logs::AccelSample| match att {
            Some(att) => {
                let (roll, pitch) = attitude_at(&att.samples, j, s.t);
                vertical_acceleration(s.body, roll, pitch)
            }
            None => vertical_acceleration_level(s.body[2]),
        };
        // Accelerometer bias (and the level approximation's offset): the vehicle does not
        // accelerate vertically on average while standing at take-off.
        let mut bias = 0.0;
        if let (true, Some(_)) = (
            fp.accel_bias_from_takeoff,
            out.takeoff.as_ref().filter(|t| !t.on_ground),
        ) {
            // In the air at the start: no stationary window. The next-best source is the whole
            // log's mean, bias + (v_end − v_start)/T (0.03 m/s² for a 44 s log that starts
            // climbing at 1.2 m/s and ends landed), kept only within what a calibrated IMU shows.
            let mut j = 0usize;
            let all: Vec<f64> = acc
                .samples
                .iter()
                .map(|s| a_up_of(&mut j, s))
                .filter(|a| a.abs() <= fp.accel_limit)
                .collect();
            let m = robust_mean(&all, ACCEL_OFFSET_FLOOR).map(|r| r.mean);
            match m {
                Some(m) if att.is_some() && m.abs() <= MAX_STANDING_OFFSET => {
                    bias = m;
                    out.warnings.push(format!(
                        "{}: the log starts in the air: vertical-acceleration offset {m:+.3} m/s² from the whole log's mean removed (no take-off window)",
                        acc.name
                    ));
                }
                _ => out.warnings.push(format!(
                    "{}: the log starts in the air: no take-off window for the accelerometer offset{}; none removed",
                    acc.name,
                    m.map_or(String::new(), |m| format!(
                        " and the whole log's mean {m:+.3} m/s² is beyond a calibrated IMU's"
                    ))
                )),
            }
        } else if let (true, Some(tk)) = (fp.accel_bias_from_takeoff, out.takeoff.as_ref()) {
            let mut j = 0usize;
            let in_window: Vec<f64> = acc
                .samples
                .iter()
                .filter(|s| s.t >= tk.t_start && s.t <= tk.t_end)
                .map(|s| a_up_of(&mut j, s))
                .filter(|a| a.abs() <= fp.accel_limit)
                .collect();
            // Robust: a knock on the airframe while it stands does not set the offset.
            if let Some(m) = robust_mean(&in_window, ACCEL_OFFSET_FLOOR).map(|r| r.mean) {
                // With the attitude known, a standing vehicle's vertical specific force is g to
                // a calibrated IMU's bias (PX4 and ArduPilot reject more than about 0.4 m/s²
                // at arming): an offset beyond that says the window was not on the ground.
                if att.is_some() && m.abs() > MAX_STANDING_OFFSET {
                    out.warnings.push(format!(
                        "{}: vertical acceleration {m:+.3} m/s² over the take-off window: the vehicle was not standing still there (in the air at the log's start?); no offset removed",
                        acc.name
                    ));
                } else {
                    bias = m;
                    notes_accel_bias = Some(m);
                }
            }
        }
        let mut j = 0usize;
        let mut over = 0usize;
        let mut blocks = Blocks::new(fp.accel_rate, acc.samples.first().map_or(0.0, |s| s.t));
        let event = |b: Block| b.event(id, fp.accel_noise_from_data);
        for s in &acc.samples {
            let a_up = a_up_of(&mut j, s) - bias;
            if a_up.is_nan() || a_up.abs() > fp.accel_limit {
                over += 1;
                continue;
            }
            if let Some(done) = blocks.push(s.t, a_up) {
                out.events.push(event(done));
            }
        }
        if let Some(last) = blocks.finish() {
            out.events.push(event(last));
        }
        if let Some(m) = notes_accel_bias {
            out.warnings.push(format!(
                "{}: vertical-acceleration offset {m:+.3} m/s² over the take-off window removed",
                acc.name
            ));
        }
        if over > 0 {
            out.warnings.push(format!(
                "{}: {over} samples with |a_up| > {} m/s² (impact spikes, clipping) dropped",
                acc.name, fp.accel_limit
            ));
        }
        out.dropped(id, over);
        Ok(())
    }

    fn variance(&self, ev: &Event, _index: usize, params: &Params) -> f64 {
        (params.filter.accel_var + ev.var) / ev.aux.max(1.0)
    }
}

/// The primary accelerometer's name and its raw vertical accelerations `(t, a_up)` (m/s², no
/// offset removed, beyond `fusion.accelLimit` left out), as [`Accel`] converts them; for the
/// noise estimates ([`crate::fusion::noise`]).
pub(in crate::fusion) fn vertical_series(
    log: &FlightLog,
    params: &Params,
) -> Option<(String, Vec<(f64, f64)>)> {
    vertical_series_within(log, params, f64::NEG_INFINITY, f64::INFINITY)
}

/// [`vertical_series`] over the samples with `t0 ≤ t ≤ t1` alone (the take-off window): the
/// attitude cursor walks over the others without converting them, so every value is the one
/// the whole series has there.
pub(in crate::fusion) fn vertical_series_within(
    log: &FlightLog,
    params: &Params,
    t0: f64,
    t1: f64,
) -> Option<(String, Vec<(f64, f64)>)> {
    let acc = log.accel.first()?;
    let att = log
        .attitude
        .as_ref()
        .filter(|a| !a.samples.is_empty() && acc.meta == AccelAxes::Xyz);
    let mut j = 0usize;
    let series = acc
        .samples
        .iter()
        .filter_map(|s| {
            if !(s.t >= t0 && s.t <= t1) {
                if let Some(att) = att {
                    advance(&att.samples, &mut j, s.t);
                }
                return None;
            }
            let a = match att {
                Some(att) => {
                    let (roll, pitch) = attitude_at(&att.samples, &mut j, s.t);
                    vertical_acceleration(s.body, roll, pitch)
                }
                None => vertical_acceleration_level(s.body[2]),
            };
            (a.abs() <= params.fusion.accel_limit).then_some((s.t, a))
        })
        .collect();
    Some((acc.name.clone(), series))
}

/// One block of raw samples averaged into one measurement.
struct Block {
    /// Index of the block (time from the first sample over the block width).
    bin: i64,
    /// Σt and Σa_up of its samples.
    sum_t: f64,
    sum_a: f64,
    /// Its number of samples.
    n: usize,
    /// The vibration variance when its last sample arrived ((m/s²)²).
    vib: f64,
}

impl Block {
    /// The measurement of this block: at the mean time, the mean acceleration, `aux` the count
    /// (R is divided by it), and the measured vibration variance when `with_vib`.
    fn event(&self, channel: u16, with_vib: bool) -> Event {
        let n = self.n as f64;
        Event {
            t: self.sum_t / n,
            z: self.sum_a / n,
            aux: n,
            var: if with_vib { self.vib } else { 0.0 },
            channel,
        }
    }
}

/// Block-averages vertical accelerations to a rate and measures the vibration variance on the
/// way: an exponential average (weight 1/50) of ½(Δa)² between successive raw samples, which
/// white noise fills and a slowly varying true acceleration does not.
struct Blocks {
    width: f64,
    t0: f64,
    open: Option<Block>,
    vib: Option<f64>,
    prev: Option<f64>,
}

impl Blocks {
    /// Blocks of `1/rate` s from time `t0`.
    fn new(rate: f64, t0: f64) -> Blocks {
        Blocks {
            width: 1.0 / rate,
            t0,
            open: None,
            vib: None,
            prev: None,
        }
    }

    /// Adds the sample `a_up` (m/s²) at `t`; returns the block it closed, if any.
    fn push(&mut self, t: f64, a_up: f64) -> Option<Block> {
        if let Some(p) = self.prev {
            let d2 = 0.5 * (a_up - p) * (a_up - p);
            self.vib = Some(self.vib.map_or(d2, |v| v + (d2 - v) / 50.0));
        }
        self.prev = Some(a_up);
        let vib = self.vib.unwrap_or(0.0);
        let bin = ((t - self.t0) / self.width).floor() as i64;
        match self.open.as_mut() {
            Some(b) if b.bin == bin => {
                b.sum_t += t;
                b.sum_a += a_up;
                b.n += 1;
                b.vib = vib;
                None
            }
            _ => self.open.replace(Block {
                bin,
                sum_t: t,
                sum_a: a_up,
                n: 1,
                vib,
            }),
        }
    }

    /// The last, still open block.
    fn finish(self) -> Option<Block> {
        self.open
    }
}

/// Vertical acceleration (m/s², up) from body FRD specific force `f` (m/s²) at roll `roll` and
/// pitch `pitch` (rad): `a_up = −(f_D + g_n)` with
/// `f_D = −sin θ·f_x + sin φ cos θ·f_y + cos φ cos θ·f_z`.
///
/// ```
/// use altfuse::fusion::vertical_acceleration;
/// // Level and at rest the accelerometer reads −g on z: no vertical acceleration.
/// assert!(vertical_acceleration([0.0, 0.0, -9.80665], 0.0, 0.0).abs() < 1e-12);
/// ```
pub fn vertical_acceleration(f: [f64; 3], roll: f64, pitch: f64) -> f64 {
    let (sp, cp) = roll.sin_cos();
    let (st, ct) = pitch.sin_cos();
    let f_down = -st * f[0] + sp * ct * f[1] + cp * ct * f[2];
    -(f_down + G_N)
}

/// The level-flight approximation `a_up ≈ −(f_z + g_n)` (m/s²) used without attitude.
pub fn vertical_acceleration_level(f_z: f64) -> f64 {
    -(f_z + G_N)
}

/// Moves the cursor `j` of [`attitude_at`] to time `t`.
fn advance(s: &[crate::logs::AttitudeSample], j: &mut usize, t: f64) {
    while *j + 1 < s.len() && s[*j + 1].t <= t {
        *j += 1;
    }
}

/// Roll and pitch at `t`, linearly interpolated (the roll difference wrapped to ±π), held at the
/// ends; `j` is a cursor that only moves forward for increasing `t`.
pub(in crate::fusion) fn attitude_at(
    s: &[crate::logs::AttitudeSample],
    j: &mut usize,
    t: f64,
) -> (f64, f64) {
    advance(s, j, t);
    let a = s[*j];
    match s.get(*j + 1) {
        Some(b) if t > a.t => {
            let w = (t - a.t) / (b.t - a.t);
            let wrap = |d: f64| {
                use std::f64::consts::{PI, TAU};
                // rem_euclid leaves [0, 2π) as it is: only a roll difference beyond ±π pays
                // for its fmod (a libm call in wasm, once per IMU sample otherwise).
                let x = d + PI;
                if (0.0..TAU).contains(&x) {
                    x - PI
                } else {
                    x.rem_euclid(TAU) - PI
                }
            };
            (
                a.roll + w * wrap(b.roll - a.roll),
                a.pitch + w * (b.pitch - a.pitch),
            )
        }
        _ => (a.roll, a.pitch),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Blocks start at the first sample: at twice the block rate every block holds two
    /// samples, the first block too, and sits at the mean of their times (dyadic times, so
    /// every bin is exact).
    #[test]
    fn blocks_start_at_the_first_sample() {
        let t0 = 0.125;
        let mut blocks = Blocks::new(2.0, t0);
        let mut done: Vec<Block> = (0..10)
            .filter_map(|k| blocks.push(t0 + 0.25 * f64::from(k), 1.0))
            .collect();
        done.extend(blocks.finish());
        let got: Vec<(usize, f64)> = done.iter().map(|b| (b.n, b.sum_t / b.n as f64)).collect();
        let want: Vec<(usize, f64)> = (0..5)
            .map(|j| (2, t0 + 0.5 * f64::from(j) + 0.125))
            .collect();
        assert_eq!(got, want);
    }

    /// [`vertical_series_within`] gives the samples inside its window, ends included, and no
    /// other: 1 g at rest along z, 10 Hz for 10 s, over [2, 4] s is 21 samples of 0 m/s².
    #[test]
    fn the_vertical_series_within_a_window_is_that_window() {
        let mut log = crate::logs::synth::flight();
        log.accel.push(crate::logs::synth::imu(
            (0..=100)
                .map(|k| crate::logs::AccelSample {
                    t: k as f64 / 10.0,
                    body: [0.0, 0.0, -crate::atmosphere::G_N],
                })
                .collect(),
        ));
        let p = Params::default();
        let (_, within) = vertical_series_within(&log, &p, 2.0, 4.0).unwrap();
        let times: Vec<f64> = within.iter().map(|s| s.0).collect();
        assert_eq!(times.len(), 21, "{times:?}");
        assert!(times.iter().all(|t| (2.0..=4.0).contains(t)), "{times:?}");
        let (_, whole) = vertical_series(&log, &p).unwrap();
        assert_eq!(whole.len(), 101);
    }

    /// The attitude is held at its ends, not extrapolated: before its first sample and after
    /// its last, an IMU sample takes that sample's roll and pitch; between them, the linear
    /// interpolation (a quarter of the way: roll 0.15, pitch 0.25).
    #[test]
    fn the_attitude_is_held_before_its_first_sample_and_after_its_last() {
        let s = [
            crate::logs::AttitudeSample {
                t: 1.0,
                roll: 0.1,
                pitch: 0.2,
            },
            crate::logs::AttitudeSample {
                t: 2.0,
                roll: 0.3,
                pitch: 0.4,
            },
        ];
        let mut j = 0;
        assert_eq!(attitude_at(&s, &mut j, 0.5), (0.1, 0.2));
        let (r, p) = attitude_at(&s, &mut j, 1.25);
        assert!(
            (r - 0.15).abs() < 1e-12 && (p - 0.25).abs() < 1e-12,
            "{r} {p}"
        );
        assert_eq!(attitude_at(&s, &mut j, 3.0), (0.3, 0.4));
    }
    use crate::fusion::fuse;
    use crate::fusion::sensors::prepare;
    use crate::logs::{synth, AccelSample, AttitudeSample, AttitudeStream, GpsSample};
    use crate::model::SensorKind;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// A vehicle standing still at 100 m for 120 s: GPS 5 Hz with σ = vAcc = 1 m, a level
    /// 200 Hz accelerometer with white noise of σ = 0.5 m/s². Averaged to 20 Hz (n = 10 per
    /// bin), each measurement's noise variance is σ²/10, and with `filter.accelVar` = σ² (the
    /// measured vibration off) the accelerometer's NIS has mean 1 (the jerk density is tiny, so
    /// P⁻_aa ≪ R). Over 2 400 measurements its standard error is √(2/2400) = 0.029: the band
    /// [0.85, 1.15] is five of them. An R not divided by n gives a mean NIS of about 0.1.
    #[test]
    fn white_accelerometer_noise_of_known_sigma_has_mean_nis_one() {
        let sigma = 0.5;
        let mut rng = rand_pcg::Pcg64::seed_from_u64(21);
        let n1 = Normal::new(0.0, 1.0).unwrap();
        let mut log = synth::flight();
        log.gps.push(synth::gps(
            (0..600)
                .map(|k| GpsSample {
                    t: k as f64 * 0.2,
                    alt: 100.0 + n1.sample(&mut rng),
                    vacc: Some(1.0),
                    fix_ok: true,
                })
                .collect(),
        ));
        log.accel.push(synth::imu(
            (0..24_000)
                .map(|k| AccelSample {
                    t: k as f64 / 200.0 + 0.001,
                    body: [0.0, 0.0, -(G_N + sigma * n1.sample(&mut rng))],
                })
                .collect(),
        ));
        let mut p = Params::default();
        p.fusion.noise_from_log = false;
        p.fusion.accel_rate = 20.0;
        p.fusion.accel_noise_from_data = false;
        p.fusion.accel_bias_from_takeoff = false;
        p.fusion.smooth = false;
        p.filter.accel_var = sigma * sigma;
        p.filter.jerk_psd = 1e-8;
        let track = fuse(&log, &p).unwrap();
        let acc = track
            .sensors
            .iter()
            .find(|s| s.kind == SensorKind::Accel)
            .unwrap();
        assert!(acc.accepted > 2_300, "{acc:?}");
        assert!(
            (0.85..=1.15).contains(&acc.mean_nis),
            "mean accelerometer NIS {} (expected 1 ± 0.15)",
            acc.mean_nis
        );
    }

    /// A pitch ramp θ(t) = 0.1 + 0.6·t rad and a roll ramp φ(t) = −0.2 + 0.3·t rad logged at
    /// 10 Hz, and a 125 Hz accelerometer reading a thrust-only specific force f = [0, 0, −15]
    /// m/s² in between. Linear interpolation of a linear ramp is exact, so each sample's vertical
    /// acceleration is the closed form a_up = 15·cos φ(t)·cos θ(t) − g_n. One sample per bin
    /// (accelRate 250 Hz), no offset removed: each measurement is one sample's a_up. A reversed
    /// interpolation weight puts θ up to 0.06 rad off, about 0.8 m/s² in a_up. A second
    /// accelerometer is named and left out; with only the z axis logged the attitude is not
    /// used (the level approximation).
    #[test]
    fn attitude_between_its_samples_is_interpolated_to_the_closed_form() {
        let pitch = |t: f64| 0.1 + 0.6 * t;
        let roll = |t: f64| -0.2 + 0.3 * t;
        let mut log = synth::flight();
        log.attitude = Some(AttitudeStream {
            name: "ATT".into(),
            sources: Vec::new(),
            meta: (),
            samples: (0..=20)
                .map(|k| {
                    let t = k as f64 * 0.1;
                    AttitudeSample {
                        t,
                        roll: roll(t),
                        pitch: pitch(t),
                    }
                })
                .collect(),
        });
        log.accel.push(synth::imu(
            (0..240)
                .map(|k| AccelSample {
                    t: 0.003 + k as f64 / 125.0,
                    body: [0.0, 0.0, -15.0],
                })
                .collect(),
        ));
        let mut p = Params::default();
        p.fusion.accel_rate = 250.0;
        p.fusion.accel_bias_from_takeoff = false;
        let prep = prepare(&log, &p).unwrap();
        assert_eq!(prep.events.len(), 240);
        let mut off_sample = 0;
        for ev in &prep.events {
            let expected = 15.0 * roll(ev.t).cos() * pitch(ev.t).cos() - G_N;
            assert!(
                (ev.z - expected).abs() < 1e-9,
                "t {}: a_up {} but the closed form gives {expected}",
                ev.t,
                ev.z
            );
            if ((ev.t * 10.0).round() - ev.t * 10.0).abs() > 0.1 {
                off_sample += 1;
            }
        }
        assert!(
            off_sample > 180,
            "{off_sample} samples between attitude samples"
        );
        assert!(!prep.warnings.iter().any(|w| w.contains("accelerometers")));
        // A second accelerometer is named and left out: the primary one's values stay.
        let mut two = log.clone();
        two.accel.push(synth::imu(vec![AccelSample {
            t: 0.0,
            body: [0.0, 0.0, 0.0],
        }]));
        let prep2 = prepare(&two, &p).unwrap();
        assert!(
            prep2
                .warnings
                .iter()
                .any(|w| w
                    .contains("2 accelerometers in the log; only the primary one (IMU) is fused")),
            "{:?}",
            prep2.warnings
        );
        let values =
            |p: &Prepared| -> Vec<(f64, f64)> { p.events.iter().map(|e| (e.t, e.z)).collect() };
        assert_eq!(values(&prep2), values(&prep));
        // With only its z axis logged, the attitude cannot turn the specific force: the series
        // and the measurements both take the level approximation, a_up = −(f_z + g) = 15 − g.
        log.accel[0].meta = AccelAxes::ZOnly;
        let level = 15.0 - G_N;
        let (_, series) = vertical_series(&log, &p).unwrap();
        assert_eq!(series.len(), 240);
        assert!(series.iter().all(|s| s.1 == level), "{:?}", &series[..3]);
        let prep = prepare(&log, &p).unwrap();
        assert!(prep.events.iter().all(|e| e.z == level));
    }
}
