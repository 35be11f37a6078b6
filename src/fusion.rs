//! Fusion of real flight logs: every stream of a [`FlightLog`] through the four-state filter of
//! [`crate::model`] (eqs. 24–26), then the Rauch–Tung–Striebel smoother, and a maximum-likelihood
//! fit of the noise parameters.
//!
//! ## Measurements
//!
//! All streams are merged into one time order; at each distinct time (an *epoch*) the filter
//! predicts to it and fuses that time's measurements as scalar updates.
//!
//! * **GPS** (every receiver with a 3D fix): `z = h + ω`, `R = max(k·vAcc², gpsVarFloor)` from
//!   the reported 1σ vertical accuracy (k = `fusion.gpsAccuracyScale`), else `filter.gpsVar[i]`.
//! * **Barometer** (the primary one): the pressure P_H turned into an altitude with eq. 10,
//!   `H_P = (T_b/β)·[(P_H/P_b)^(−βR/g_n) − 1] + H_b`, against the **take-off plane**: P_b and T_b
//!   averaged over the first `fusion.stationarySeconds` once both a pressure and a GPS fix exist,
//!   and H_b the mean GPS altitude there. So the baro altitude is in the GPS (MSL) frame up to the
//!   bias state b: `z = (1 + λ̂)h + b + ω₂`, `R = filter.baroVar`. A log with only a baro altitude
//!   (ArduPilot `BARO.Alt` without pressure, a generic table) uses it shifted by
//!   `H_b − mean(alt)` over the same window. Without GPS, H_b = 0 (height above take-off).
//! * **Accelerometer** (the primary one): body FRD specific force f turned into vertical
//!   acceleration, up positive. With roll φ and pitch θ the down row of the body→NED rotation is
//!   `[−sin θ, sin φ cos θ, cos φ cos θ]`, so `f_D = −sin θ·f_x + sin φ cos θ·f_y + cos φ cos θ·f_z`
//!   and, since specific force is acceleration minus gravity (`g` down in NED),
//!   `a_up = −(f_D + g_n)`: level at rest `f = [0, 0, −g_n]` gives 0. Without attitude (or with
//!   only the z axis) the level-flight form `a_up ≈ −(f_z + g_n)` is used, with a warning.
//!   Samples with `|a_up| > fusion.accelLimit` are dropped; the rest are block-averaged to
//!   `fusion.accelRate` (n samples per block → one measurement with
//!   `R = (filter.accelVar + σ̂²_vib) / n`). σ̂²_vib is the vibration variance measured from the
//!   data (`fusion.accelNoiseFromData`): an exponential average (weight 1/50) of ½(Δa)² between
//!   successive raw samples — white noise fills it, a slowly varying true acceleration does not —
//!   so a 250 Hz IMU on a vibrating frame is not trusted like the paper's 0.01 (m/s²)². The mean
//!   of a_up over the take-off window, where the vehicle does not accelerate vertically, is
//!   removed first (`fusion.accelBiasFromTakeoff`): accelerometer bias and the level form's
//!   offset.
//!
//! ## Outliers and resets
//!
//! Height measurements are gated at `fusion.gateSigma` (NIS = y²/s). When every height
//! measurement has been rejected for `fusion.resetAfter` s, the next one re-initialises the
//! altitude (h from it, v = a = 0 with `fusion.initVar`, the bias kept); the smoother does not
//! smooth across a reset. The filter starts at the first height measurement with
//! P = diag(`fusion.initVar`).
//!
//! ## Likelihood
//!
//! The innovation log-likelihood of a run is `ℓ = −½ Σ (ln 2πs + y²/s)` over the accepted
//! measurements (all sensors). [`fit_noise`] maximises it over the logarithms of the GPS
//! variance (or the accuracy scale k), `baroVar`, `accelVar`, `jerkPsd` and `biasVar` with
//! Nelder–Mead, on the **gated** filter whose accept/reject/reset decisions are those of a first
//! run at the starting parameters and are then held fixed: the likelihood is that of one fixed
//! set of measurements, so values at different parameters are comparable.
//!
//! ## Memory
//!
//! Per epoch the filter keeps the posterior mean and the upper triangle of its covariance and
//! the time step (15 f64); the smoother rebuilds each prior from the previous posterior (the
//! prediction is deterministic) instead of storing it.

use crate::atmosphere::{ReferencePlane, BETA, G_N};
use crate::error::{Error, Result};
use crate::kalman::Estimate;
use crate::logs::{AccelAxes, AltFrame, FlightLog};
use crate::model::{AltitudeFilter, Mat4, Measurement, ProcessModel, SensorKind, State, NX};
use crate::params::Params;
use serde::Serialize;
use std::fmt;
use std::io::Write;

// ---------------------------------------------------------------------------------------------
// Public types
// ---------------------------------------------------------------------------------------------

/// One output epoch: the filtered state, the smoothed altitude and the autopilot's estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct FusedEpoch {
    /// Time (s) from the log's [`FlightLog::time_origin`].
    pub t: f64,
    /// Filtered altitude (m, GPS frame: MSL for the autopilot formats).
    pub h: f64,
    /// Filtered vertical velocity (m/s, up).
    pub v: f64,
    /// Filtered vertical acceleration (m/s², up).
    pub a: f64,
    /// Filtered baro bias (m).
    pub b: f64,
    /// Filtered altitude variance P_hh (m²).
    pub p_hh: f64,
    /// Smoothed altitude (m); `None` when smoothing is off.
    pub h_smooth: Option<f64>,
    /// Smoothed altitude variance (m²); `None` when smoothing is off.
    pub p_hh_smooth: Option<f64>,
    /// Height above the take-off plane (m): the smoothed altitude (filtered without smoothing)
    /// minus H_b.
    pub h_rel: f64,
    /// The autopilot's own altitude estimate at `t`, in the same frame (m); `None` where there
    /// is none.
    pub h_ref: Option<f64>,
}

/// One recorded measurement update.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct InnovationRecord {
    /// Time (s).
    pub t: f64,
    /// Index into [`FusedTrack::sensors`].
    pub sensor: usize,
    /// Innovation y = z − hᵀx̂⁻ (m or m/s²).
    pub y: f64,
    /// Innovation variance s (unit²).
    pub s: f64,
    /// Normalised innovation squared y²/s.
    pub nis: f64,
    /// False when the gate rejected the measurement.
    pub accepted: bool,
    /// True when the filter was re-initialised from this measurement (`y`, `s` are then those
    /// before the reset).
    pub reset: bool,
}

/// What happened to one sensor's measurements.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct SensorSummary {
    /// Stream name, e.g. `GPS`, `BARO`, `IMU`.
    pub name: String,
    /// What kind of measurement it gave.
    pub kind: SensorKind,
    /// Measurements offered to the filter (after averaging, for the accelerometer).
    pub measurements: usize,
    /// Of those, accepted.
    pub accepted: usize,
    /// Rejected by the gate.
    pub rejected: usize,
    /// Resets triggered by this sensor.
    pub resets: usize,
    /// Samples not used (no fix, outside the pressure law, over `accelLimit`, before the
    /// filter started), with the reasons in the track's warnings.
    pub dropped: usize,
    /// Mean NIS of the accepted measurements (χ²(1) mean is 1 for a consistent filter).
    pub mean_nis: f64,
}

/// The take-off reference plane found in the log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct TakeoffPlane {
    /// Window start (s).
    pub t_start: f64,
    /// Window end (s).
    pub t_end: f64,
    /// T_b (K), P_b (Pa), H_b (m) of eq. 10. P_b is NaN-free: without a logged pressure it is
    /// the standard 101 325 Pa and unused.
    pub plane: ReferencePlane,
    /// Number of GPS samples averaged for H_b (0: no GPS, H_b = 0).
    pub gps_samples: usize,
    /// Number of baro samples averaged for P_b / the altitude offset.
    pub baro_samples: usize,
    /// Offset added to a logged baro altitude (m) when there is no pressure.
    pub baro_alt_offset: Option<f64>,
}

impl TakeoffPlane {
    /// The altitude (m, GPS frame) the fusion takes from one baro sample: its logged altitude
    /// plus the offset when the plane was set from logged altitudes, else its pressure against
    /// the plane (eq. 10); `None` when the sample has neither.
    pub fn baro_altitude(&self, s: &crate::logs::BaroSample) -> Option<f64> {
        match (s.pressure_pa, self.baro_alt_offset, s.alt_m) {
            (Some(p), None, _) => self.plane.altitude(p).ok(),
            (_, Some(off), Some(alt)) => Some(alt + off),
            _ => None,
        }
    }
}

/// Totals of a fusion run.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct FusionSummary {
    /// Number of epochs (distinct measurement times after the start).
    pub epochs: usize,
    /// Per sensor.
    pub sensors: Vec<SensorSummary>,
    /// Re-initialisations.
    pub resets: usize,
    /// Mean NIS over every accepted height measurement.
    pub mean_height_nis: f64,
    /// Innovation log-likelihood `−½Σ(ln 2πs + y²/s)` over the accepted measurements.
    pub log_likelihood: f64,
    /// The take-off plane, when a baro or GPS gave one.
    pub takeoff: Option<TakeoffPlane>,
    /// The reference stream `h_ref` comes from, and how it was put in the fused frame.
    pub reference: Option<String>,
}

impl fmt::Display for FusionSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "fusion: {} epochs, {} resets, mean height NIS {:.3}, log-likelihood {:.3}",
            self.epochs, self.resets, self.mean_height_nis, self.log_likelihood
        )?;
        for s in &self.sensors {
            writeln!(
                f,
                "  {:<6} {:<28} {:>7} used {:>7} accepted {:>6} rejected {:>4} resets {:>6} dropped  mean NIS {:.3}",
                format!("{:?}", s.kind).to_lowercase(),
                s.name,
                s.measurements,
                s.accepted,
                s.rejected,
                s.resets,
                s.dropped,
                s.mean_nis
            )?;
        }
        if let Some(p) = &self.takeoff {
            writeln!(
                f,
                "  take-off plane {:.1}–{:.1} s: T_b {:.2} K, P_b {:.1} Pa, H_b {:.2} m ({} GPS, {} baro samples)",
                p.t_start,
                p.t_end,
                p.plane.temperature,
                p.plane.pressure,
                p.plane.altitude,
                p.gps_samples,
                p.baro_samples
            )?;
        }
        if let Some(r) = &self.reference {
            writeln!(f, "  reference: {r}")?;
        }
        Ok(())
    }
}

/// The result of [`fuse`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct FusedTrack {
    /// One row per epoch, in time order.
    pub epochs: Vec<FusedEpoch>,
    /// Every measurement update, in order.
    pub innovations: Vec<InnovationRecord>,
    /// The sensors, indexed by [`InnovationRecord::sensor`] (same as `summary.sensors`).
    pub sensors: Vec<SensorSummary>,
    /// What a user should know: approximations made, samples dropped.
    pub warnings: Vec<String>,
    /// Totals.
    pub summary: FusionSummary,
}

// ---------------------------------------------------------------------------------------------
// Vertical acceleration and the take-off plane
// ---------------------------------------------------------------------------------------------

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

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// Finds the take-off plane: the window of `params.fusion.stationarySeconds` starting when both
/// a baro sample and a valid GPS fix exist (either alone when the other is missing). `None`
/// when the log has neither a barometer nor a GPS.
pub fn takeoff_plane(log: &FlightLog, params: &Params) -> Option<TakeoffPlane> {
    let fp = &params.fusion;
    let first_gps = log
        .gps
        .iter()
        .filter_map(|g| g.samples.iter().find(|s| s.fix_ok).map(|s| s.t))
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))));
    let baro = log.baro.first();
    let first_baro = baro.and_then(|b| b.samples.first()).map(|s| s.t);
    let t_start = match (first_gps, first_baro) {
        (Some(g), Some(b)) => g.max(b),
        (Some(g), None) => g,
        (None, Some(b)) => b,
        (None, None) => return None,
    };
    let t_end = t_start + fp.stationary_seconds;
    let inside = |t: f64| t >= t_start && t <= t_end;
    let gps_alts: Vec<f64> = log
        .gps
        .iter()
        .flat_map(|g| g.samples.iter())
        .filter(|s| s.fix_ok && inside(s.t))
        .map(|s| s.alt)
        .collect();
    let h_b = mean(gps_alts.iter().copied()).unwrap_or(0.0);
    let window: Vec<_> = baro
        .map(|b| b.samples.iter().filter(|s| inside(s.t)).collect())
        .unwrap_or_default();
    let pressure = mean(window.iter().filter_map(|s| s.pressure_pa));
    let temp_c = mean(window.iter().filter_map(|s| s.temp_c));
    let temperature = fp.takeoff_temperature.unwrap_or(match temp_c {
        Some(c) => c + 273.15,
        None => crate::atmosphere::T0 + BETA * h_b,
    });
    let baro_alt_offset = if pressure.is_none() {
        mean(window.iter().filter_map(|s| s.alt_m)).map(|m| h_b - m)
    } else {
        None
    };
    Some(TakeoffPlane {
        t_start,
        t_end,
        plane: ReferencePlane {
            temperature,
            pressure: pressure.unwrap_or(crate::atmosphere::P0),
            altitude: h_b,
        },
        gps_samples: gps_alts.len(),
        baro_samples: window.len(),
        baro_alt_offset,
    })
}

// ---------------------------------------------------------------------------------------------
// Measurement events
// ---------------------------------------------------------------------------------------------

/// One measurement waiting to be fused. `aux` is what R is built from at run time (so a fit can
/// change the variances without rebuilding the events): vAcc² (m², NaN when not reported) for
/// GPS, the number averaged for the accelerometer, unused for the baro.
#[derive(Debug, Clone, Copy)]
struct Event {
    t: f64,
    z: f64,
    aux: f64,
    /// Measured part of R (unit²), before division by `aux` (accelerometer vibration; else 0).
    var: f64,
    sensor: u16,
}

/// The measurements of a log in time order, the sensors, and what was said about them.
struct Prepared {
    events: Vec<Event>,
    sensors: Vec<SensorSummary>,
    /// `filter.gpsVar` index per sensor (GPS only).
    gps_index: Vec<usize>,
    warnings: Vec<String>,
    takeoff: Option<TakeoffPlane>,
}

fn prepare(log: &FlightLog, params: &Params) -> Result<Prepared> {
    let fp = &params.fusion;
    // Every GPS and baro sample is an event; the accelerometer gives about one per bin.
    let expected = log.gps.iter().map(|g| g.samples.len()).sum::<usize>()
        + log.baro.iter().map(|b| b.samples.len()).sum::<usize>()
        + log
            .accel
            .iter()
            .map(|a| {
                let span =
                    a.samples.last().map_or(0.0, |l| l.t) - a.samples.first().map_or(0.0, |f| f.t);
                a.samples
                    .len()
                    .min((span.max(0.0) * params.fusion.accel_rate) as usize + 2)
            })
            .sum::<usize>();
    let mut events: Vec<Event> = Vec::with_capacity(expected);
    let mut sensors: Vec<SensorSummary> = Vec::new();
    let mut gps_index = Vec::new();
    let mut warnings = Vec::new();
    fn add_sensor(sensors: &mut Vec<SensorSummary>, name: &str, kind: SensorKind) -> Result<u16> {
        let id = u16::try_from(sensors.len())
            .map_err(|_| Error::param("flight log", sensors.len(), "has too many sensors"))?;
        sensors.push(SensorSummary {
            name: name.to_owned(),
            kind,
            measurements: 0,
            accepted: 0,
            rejected: 0,
            resets: 0,
            dropped: 0,
            mean_nis: 0.0,
        });
        Ok(id)
    }

    // GPS: every receiver.
    for (i, g) in log.gps.iter().enumerate() {
        let id = add_sensor(&mut sensors, &g.name, SensorKind::Gps)?;
        gps_index.push(i.min(1));
        let mut no_fix = 0usize;
        for s in &g.samples {
            if !s.fix_ok {
                no_fix += 1;
                continue;
            }
            let vacc2 = match s.vacc {
                Some(v) if fp.use_reported_accuracy && v.is_finite() && v > 0.0 => v * v,
                _ => f64::NAN,
            };
            events.push(Event {
                t: s.t,
                z: s.alt,
                aux: vacc2,
                var: 0.0,
                sensor: id,
            });
        }
        if no_fix > 0 {
            warnings.push(format!(
                "{}: {no_fix} samples without a 3D fix not used",
                g.name
            ));
        }
        sensors[usize::from(id)].dropped += no_fix;
    }

    // Barometer: the primary one.
    let takeoff = takeoff_plane(log, params);
    if let (Some(b), Some(tk)) = (log.baro.first(), takeoff.as_ref()) {
        let id = add_sensor(&mut sensors, &b.name, SensorKind::Baro)?;
        gps_index.push(0);
        if log.baro.len() > 1 {
            warnings.push(format!(
                "{} barometers in the log; only the primary one ({}) is fused (one bias state)",
                log.baro.len(),
                b.name
            ));
        }
        if tk.gps_samples == 0 {
            warnings.push(
                "no GPS fix in the take-off window: the baro altitude is height above take-off (H_b = 0)"
                    .into(),
            );
        }
        if tk.baro_samples == 0 {
            warnings.push(format!(
                "{}: no samples in the take-off window {:.1}–{:.1} s; the barometer is not used",
                b.name, tk.t_start, tk.t_end
            ));
        } else {
            let mut bad = 0usize;
            for s in &b.samples {
                match tk.baro_altitude(s) {
                    Some(z) => events.push(Event {
                        t: s.t,
                        z,
                        aux: 0.0,
                        var: 0.0,
                        sensor: id,
                    }),
                    None => bad += 1,
                }
            }
            if bad > 0 {
                warnings.push(format!(
                    "{}: {bad} samples without a usable pressure/altitude not used",
                    b.name
                ));
            }
            sensors[usize::from(id)].dropped += bad;
        }
    }

    // Accelerometer: the primary one, block-averaged.
    if let Some(acc) = log.accel.first() {
        let id = add_sensor(&mut sensors, &acc.name, SensorKind::Accel)?;
        gps_index.push(0);
        if log.accel.len() > 1 {
            warnings.push(format!(
                "{} accelerometers in the log; only the primary one ({}) is fused",
                log.accel.len(),
                acc.name
            ));
        }
        let mut notes_accel_bias = None;
        let att = log
            .attitude
            .as_ref()
            .filter(|a| !a.samples.is_empty() && acc.axes == AccelAxes::Xyz);
        if att.is_none() {
            warnings.push(format!(
                "{}: {}; vertical acceleration from the level-flight approximation a_up ≈ −(f_z + g)",
                acc.name,
                if acc.axes == AccelAxes::ZOnly {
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
        if let (true, Some(tk)) = (fp.accel_bias_from_takeoff, takeoff.as_ref()) {
            let mut j = 0usize;
            let in_window = acc
                .samples
                .iter()
                .filter(|s| s.t >= tk.t_start && s.t <= tk.t_end)
                .map(|s| a_up_of(&mut j, s))
                .filter(|a| a.abs() <= fp.accel_limit);
            if let Some(m) = mean(in_window) {
                bias = m;
                notes_accel_bias = Some(m);
            }
        }
        let mut j = 0usize;
        let mut over = 0usize;
        let bin_width = 1.0 / fp.accel_rate;
        let t0 = acc.samples.first().map_or(0.0, |s| s.t);
        // (bin, Σt, Σa, n, vibration variance)
        let mut block: Option<(i64, f64, f64, usize, f64)> = None;
        let flush = |events: &mut Vec<Event>, b: (i64, f64, f64, usize, f64)| {
            let n = b.3 as f64;
            events.push(Event {
                t: b.1 / n,
                z: b.2 / n,
                aux: n,
                var: if fp.accel_noise_from_data { b.4 } else { 0.0 },
                sensor: id,
            });
        };
        // Vibration variance: exponential average (weight 1/50) of ½(Δa)² between successive
        // raw samples, which white noise fills and a slowly varying true acceleration does not.
        let mut vib: Option<f64> = None;
        let mut prev: Option<f64> = None;
        for s in &acc.samples {
            let a_up = a_up_of(&mut j, s) - bias;
            if a_up.is_nan() || a_up.abs() > fp.accel_limit {
                over += 1;
                continue;
            }
            if let Some(p) = prev {
                let d2 = 0.5 * (a_up - p) * (a_up - p);
                vib = Some(vib.map_or(d2, |v| v + (d2 - v) / 50.0));
            }
            prev = Some(a_up);
            let var = vib.unwrap_or(0.0);
            let bin = ((s.t - t0) / bin_width).floor() as i64;
            block = match block {
                Some(b) if b.0 == bin => Some((bin, b.1 + s.t, b.2 + a_up, b.3 + 1, var)),
                Some(b) => {
                    flush(&mut events, b);
                    Some((bin, s.t, a_up, 1, var))
                }
                None => Some((bin, s.t, a_up, 1, var)),
            };
        }
        if let Some(b) = block {
            flush(&mut events, b);
        }
        if let Some(m) = notes_accel_bias {
            warnings.push(format!(
                "{}: vertical-acceleration offset {m:+.3} m/s² over the take-off window removed",
                acc.name
            ));
        }
        if over > 0 {
            warnings.push(format!(
                "{}: {over} samples with |a_up| > {} m/s² (impact spikes, clipping) dropped",
                acc.name, fp.accel_limit
            ));
        }
        sensors[usize::from(id)].dropped += over;
    }
    // Grown by pushes in an unknown number (the accelerometer is block-averaged): give back the
    // slack before the filter pass allocates beside it.
    events.shrink_to_fit();
    // Time order; at equal times heights before accelerations (sensor order), stable.
    events.sort_by(|a, b| a.t.total_cmp(&b.t).then(a.sensor.cmp(&b.sensor)));
    Ok(Prepared {
        events,
        sensors,
        gps_index,
        warnings,
        takeoff,
    })
}

/// Roll and pitch at `t`, linearly interpolated (the roll difference wrapped to ±π), held at the
/// ends; `j` is a cursor that only moves forward for increasing `t`.
fn attitude_at(s: &[crate::logs::AttitudeSample], j: &mut usize, t: f64) -> (f64, f64) {
    while *j + 1 < s.len() && s[*j + 1].t <= t {
        *j += 1;
    }
    let a = s[*j];
    match s.get(*j + 1) {
        Some(b) if t > a.t => {
            let w = (t - a.t) / (b.t - a.t);
            let wrap = |d: f64| {
                (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
            };
            (
                a.roll + w * wrap(b.roll - a.roll),
                a.pitch + w * (b.pitch - a.pitch),
            )
        }
        _ => (a.roll, a.pitch),
    }
}

// ---------------------------------------------------------------------------------------------
// The filter pass
// ---------------------------------------------------------------------------------------------

/// What the gate decided for one event (held fixed when fitting).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Decision {
    Skip,
    Accept,
    Reject,
    Reset,
}

/// The part of an epoch's posterior that its [`FusedEpoch`] does not hold (which has the mean
/// as `h, v, a, b` and P₀₀ as `p_hh`): the rest of the upper triangle of P, the time step into
/// the epoch, and whether a reset started a new smoothing segment there. The RTS smoother
/// rebuilds each posterior from the two, so a pass stores every number once.
#[derive(Debug, Clone, Copy)]
struct Stored {
    dt: f64,
    p: [f64; 9],
    new_segment: bool,
}

const UPPER: [(usize, usize); 10] = [
    (0, 0),
    (0, 1),
    (0, 2),
    (0, 3),
    (1, 1),
    (1, 2),
    (1, 3),
    (2, 2),
    (2, 3),
    (3, 3),
];

/// The epoch row (smoothed values not yet filled in) and the rest of the posterior.
fn pack(e: &Estimate<NX>, t: f64, dt: f64, new_segment: bool) -> (FusedEpoch, Stored) {
    let mut p = [0.0; 9];
    for (k, &(i, j)) in UPPER[1..].iter().enumerate() {
        p[k] = e.p[(i, j)];
    }
    let epoch = FusedEpoch {
        t,
        h: e.x[0],
        v: e.x[1],
        a: e.x[2],
        b: e.x[3],
        p_hh: e.p[(0, 0)],
        h_smooth: None,
        p_hh_smooth: None,
        h_rel: 0.0,
        h_ref: None,
    };
    (epoch, Stored { dt, p, new_segment })
}

fn unpack(e: &FusedEpoch, s: &Stored) -> Estimate<NX> {
    let mut p = Mat4::zeros();
    p[(0, 0)] = e.p_hh;
    for (k, &(i, j)) in UPPER[1..].iter().enumerate() {
        p[(i, j)] = s.p[k];
        p[(j, i)] = s.p[k];
    }
    Estimate {
        x: State::new(e.h, e.v, e.a, e.b),
        p,
    }
}

/// The output of one filter pass.
struct Pass {
    /// One row per epoch (with `keep`), smoothed values and `h_rel` not yet filled in.
    epochs: Vec<FusedEpoch>,
    /// The rest of each epoch's posterior, for the smoother.
    stored: Vec<Stored>,
    innovations: Vec<InnovationRecord>,
    decisions: Vec<Decision>,
    log_likelihood: f64,
}

/// Measurement variance of an event under `params`.
fn variance(ev: &Event, kind: SensorKind, gps_index: usize, params: &Params) -> f64 {
    let f = &params.filter;
    let fp = &params.fusion;
    match kind {
        SensorKind::Gps => {
            if ev.aux.is_finite() {
                (fp.gps_accuracy_scale * ev.aux).max(fp.gps_var_floor)
            } else {
                f.gps_var[gps_index]
            }
        }
        SensorKind::Baro => f.baro_var,
        SensorKind::Accel => (f.accel_var + ev.var) / ev.aux.max(1.0),
        SensorKind::Climb => f.gps_var[0],
    }
}

fn initial_estimate(z: f64, kind: SensorKind, b: f64, params: &Params) -> Result<Estimate<NX>> {
    let v = params.fusion.init_var;
    let h = if kind == SensorKind::Baro {
        (z - b) / (1.0 + params.filter.baro_scale)
    } else {
        z
    };
    Estimate::new(
        State::new(h, 0.0, 0.0, b),
        Mat4::from_diagonal(&State::from(v)),
    )
}

/// Runs the filter over the events. With `replay`, the decisions are taken from it instead of
/// the gate; with `keep`, epochs and innovations are stored.
fn filter_pass(
    prep: &Prepared,
    params: &Params,
    replay: Option<&[Decision]>,
    keep: bool,
) -> Result<Pass> {
    let model: ProcessModel = params.process_model()?;
    let fp = &params.fusion;
    let gate = fp.gate_sigma;
    let mut filter: Option<AltitudeFilter> = None;
    // At most one epoch and one innovation per event: reserving that avoids the growth by
    // doubling that made these two vectors the largest part of the peak memory.
    let cap = if keep { prep.events.len() } else { 0 };
    let mut epochs: Vec<FusedEpoch> = Vec::with_capacity(cap);
    let mut stored: Vec<Stored> = Vec::with_capacity(cap);
    let mut innovations = Vec::with_capacity(cap);
    let mut decisions = Vec::with_capacity(if replay.is_none() {
        prep.events.len()
    } else {
        0
    });
    let mut ll = 0.0;
    let mut last_height_accept = f64::NEG_INFINITY;
    let mut epoch_t = f64::NAN;
    let mut epoch_dt = 0.0;
    let mut epoch_reset = false;
    let ln2pi = (2.0 * std::f64::consts::PI).ln();
    let n = prep.events.len();
    for (k, ev) in prep.events.iter().enumerate() {
        let kind = prep.sensors[usize::from(ev.sensor)].kind;
        let height = matches!(kind, SensorKind::Gps | SensorKind::Baro);
        let r = variance(ev, kind, prep.gps_index[usize::from(ev.sensor)], params);
        let m = Measurement { kind, z: ev.z, r };
        let decided = replay.and_then(|d| d.get(k).copied());
        // Start at the first height measurement.
        let f = match filter.as_mut() {
            Some(f) => f,
            None => {
                if !height || decided == Some(Decision::Skip) {
                    if replay.is_none() {
                        decisions.push(Decision::Skip);
                    }
                    continue;
                }
                let est = initial_estimate(ev.z, kind, 0.0, params)?;
                let mut f =
                    AltitudeFilter::new(model, est.x, est.p, params.filter.baro_scale, None)?;
                f.advance(ev.t)?;
                last_height_accept = ev.t;
                epoch_t = ev.t;
                epoch_dt = 0.0;
                epoch_reset = true;
                filter.insert(f)
            }
        };
        if ev.t != epoch_t {
            if keep {
                let (e, s) = pack(f.estimate(), epoch_t, epoch_dt, epoch_reset);
                epochs.push(e);
                stored.push(s);
            }
            epoch_dt = f.advance(ev.t)?;
            epoch_t = ev.t;
            epoch_reset = false;
        }
        let before = *f.estimate();
        let mut inn = f.fuse_gated(&m, if height { gate } else { None })?;
        let mut reset = false;
        let decision = match decided {
            Some(d) => {
                match d {
                    Decision::Accept | Decision::Skip => {
                        if !inn.accepted {
                            // The replayed decision accepts what this gate would not.
                            inn = f.fuse_gated(&m, None)?;
                        }
                    }
                    Decision::Reject => {
                        if inn.accepted {
                            f.reset(before);
                            inn.accepted = false;
                        }
                    }
                    Decision::Reset => reset = true,
                }
                d
            }
            None => {
                if inn.accepted {
                    Decision::Accept
                } else if ev.t - last_height_accept >= fp.reset_after {
                    reset = true;
                    Decision::Reset
                } else {
                    Decision::Reject
                }
            }
        };
        if reset {
            let est = initial_estimate(ev.z, kind, before.x[3], params)?;
            let mut p = est.p;
            p[(3, 3)] = before.p[(3, 3)];
            f.reset(Estimate::new(est.x, p)?);
            let after = f.fuse_gated(&m, None)?;
            inn.accepted = after.accepted;
            epoch_reset = true;
        }
        if inn.accepted && height {
            last_height_accept = ev.t;
        }
        if inn.accepted && !reset {
            ll -= 0.5 * (ln2pi + inn.s.ln() + inn.nis);
        }
        if replay.is_none() {
            decisions.push(decision);
        }
        if keep {
            innovations.push(InnovationRecord {
                t: ev.t,
                sensor: usize::from(ev.sensor),
                y: inn.y,
                s: inn.s,
                nis: inn.nis,
                accepted: inn.accepted,
                reset,
            });
        }
        if k + 1 == n && keep {
            let (e, s) = pack(f.estimate(), epoch_t, epoch_dt, epoch_reset);
            epochs.push(e);
            stored.push(s);
        }
    }
    if filter.is_none() {
        return Err(Error::NothingToFuse(
            "it has no GPS fix and no usable barometer sample, so there is no height to fuse"
                .into(),
        ));
    }
    Ok(Pass {
        epochs,
        stored,
        innovations,
        decisions,
        log_likelihood: ll,
    })
}

/// RTS smoother over compact posteriors, each prior rebuilt by predicting the previous
/// posterior: fills in `h_smooth` and `p_hh_smooth` of every epoch. A `new_segment` epoch (a
/// reset) is not smoothed into from the one before it.
fn smooth(epochs: &mut [FusedEpoch], stored: &[Stored], model: &ProcessModel) -> Result<()> {
    let n = epochs.len().min(stored.len());
    if n == 0 {
        return Ok(());
    }
    let mut next = unpack(&epochs[n - 1], &stored[n - 1]);
    let set = |e: &mut FusedEpoch, s: &Estimate<NX>| {
        e.h_smooth = Some(s.x[0]);
        e.p_hh_smooth = Some(s.p[(0, 0)]);
    };
    set(&mut epochs[n - 1], &next);
    // As the filter's own (and the simulation's smoother): φ and Q once per step length.
    let mut cache = crate::model::StepCache::default();
    for k in (0..n - 1).rev() {
        let post = unpack(&epochs[k], &stored[k]);
        let s1 = &stored[k + 1];
        if s1.new_segment || s1.dt <= 0.0 {
            next = post;
        } else {
            let (phi, q) = cache.get(model, s1.dt);
            let mut prior = post;
            crate::model::predict_structured(&mut prior, s1.dt, phi, q)?;
            next = crate::model::smooth_step(&post, &prior, &next, s1.dt, phi).map_err(
                |e| match e {
                    Error::NotPositiveDefinite(_) => Error::NotPositiveDefinite(format!(
                        "the predicted covariance at t = {} s in smoothing",
                        epochs[k + 1].t
                    )),
                    other => other,
                },
            )?;
        }
        set(&mut epochs[k], &next);
    }
    Ok(())
}

/// The reference stream to compare with (MSL preferred when the GPS is MSL), resampled onto
/// `times` and put in the fused frame. Returns the values and a description.
fn reference_on(
    log: &FlightLog,
    params: &Params,
    times: &[f64],
    fused: &[f64],
    takeoff: Option<&TakeoffPlane>,
) -> Option<(Vec<Option<f64>>, String)> {
    let gps_msl = log.gps.first().is_some_and(|g| g.frame == AltFrame::Msl);
    let r = log
        .reference
        .iter()
        .find(|r| gps_msl && r.frame == AltFrame::Msl && !r.samples.is_empty())
        .or_else(|| log.reference.iter().find(|r| !r.samples.is_empty()))?;
    let max_gap = params.fusion.reference_max_gap;
    let s = &r.samples;
    let mut j = 0usize;
    let mut vals: Vec<Option<f64>> = times
        .iter()
        .map(|&t| {
            while j + 1 < s.len() && s[j + 1].t <= t {
                j += 1;
            }
            let a = s[j];
            if t == a.t {
                return Some(a.alt);
            }
            let b = s.get(j + 1)?;
            if t < a.t || b.t - a.t > max_gap {
                return None;
            }
            Some(a.alt + (t - a.t) / (b.t - a.t) * (b.alt - a.alt))
        })
        .collect();
    let same_frame = gps_msl && r.frame == AltFrame::Msl;
    let how = if same_frame {
        "MSL, as logged".to_owned()
    } else {
        // Shift so that the reference equals H_b over the take-off window, or, when it has no
        // sample there, the fused altitude on average over the overlap.
        let window = takeoff.map(|tk| (tk.t_start, tk.t_end, tk.plane.altitude));
        let in_window = window.and_then(|(a, b, hb)| {
            mean(
                times
                    .iter()
                    .zip(&vals)
                    .filter(|(t, v)| **t >= a && **t <= b && v.is_some())
                    .filter_map(|(_, v)| *v),
            )
            .map(|m| (hb - m, "shifted to equal H_b over the take-off window"))
        });
        let (offset, how) = match in_window {
            Some(o) => o,
            None => (
                mean(vals.iter().zip(fused).filter_map(|(v, h)| v.map(|v| h - v)))?,
                "shifted to the fused altitude's mean over the overlap (no sample at take-off)",
            ),
        };
        for v in vals.iter_mut().flatten() {
            *v += offset;
        }
        format!("{:?} ({}), {how} ({offset:+.2} m)", r.frame, r.datum)
    };
    Some((vals, format!("{}: {how}", r.name)))
}

/// Fuses every stream of `log` (see the module documentation) and smooths the result.
///
/// Errors: invalid parameters (named by their JSON path), a log with no height measurement, a
/// numerical failure.
pub fn fuse(log: &FlightLog, params: &Params) -> Result<FusedTrack> {
    params.validate()?;
    let prep = prepare(log, params)?;
    let pass = filter_pass(&prep, params, None, true).map_err(|e| name_the_files(e, log))?;
    let Prepared {
        events,
        sensors,
        gps_index: _,
        warnings: prep_warnings,
        takeoff,
    } = prep;
    let Pass {
        mut epochs,
        stored,
        innovations,
        decisions,
        log_likelihood,
    } = pass;
    // The events are needed only for counting the skipped ones: freed before the smoother runs,
    // as the smoother's state is freed before the reference is resampled (peak memory).
    let mut sensors = sensors;
    for (_, ev) in decisions
        .iter()
        .zip(&events)
        .filter(|(d, _)| **d == Decision::Skip)
    {
        sensors[usize::from(ev.sensor)].dropped += 1;
    }
    drop(events);
    drop(decisions);
    if params.fusion.smooth {
        let model = params.process_model()?;
        smooth(&mut epochs, &stored, &model)?;
    }
    drop(stored);
    let h_b = takeoff.map_or(0.0, |t| t.plane.altitude);
    for e in &mut epochs {
        e.h_rel = e.h_smooth.unwrap_or(e.h) - h_b;
    }
    let times: Vec<f64> = epochs.iter().map(|e| e.t).collect();
    let best: Vec<f64> = epochs.iter().map(|e| e.h_smooth.unwrap_or(e.h)).collect();
    let reference = match reference_on(log, params, &times, &best, takeoff.as_ref()) {
        Some((vals, how)) => {
            for (e, v) in epochs.iter_mut().zip(vals) {
                e.h_ref = v;
            }
            Some(how)
        }
        None => None,
    };
    drop((times, best));
    let mut nis_sum = vec![0.0; sensors.len()];
    let mut resets = 0;
    for inn in &innovations {
        let s = &mut sensors[inn.sensor];
        s.measurements += 1;
        if inn.reset {
            s.resets += 1;
            resets += 1;
        }
        if inn.accepted {
            s.accepted += 1;
            if !inn.reset {
                nis_sum[inn.sensor] += inn.nis;
            }
        } else {
            s.rejected += 1;
        }
    }
    let (mut hn, mut hc) = (0.0, 0usize);
    for (s, sum) in sensors.iter_mut().zip(&nis_sum) {
        let used = s.accepted.saturating_sub(s.resets);
        s.mean_nis = if used > 0 { sum / used as f64 } else { 0.0 };
        if matches!(s.kind, SensorKind::Gps | SensorKind::Baro) {
            hn += sum;
            hc += used;
        }
    }
    let mut warnings = log.warnings.clone();
    warnings.extend(prep_warnings);
    let summary = FusionSummary {
        epochs: epochs.len(),
        sensors: sensors.clone(),
        resets,
        mean_height_nis: if hc > 0 { hn / hc as f64 } else { 0.0 },
        log_likelihood,
        takeoff,
        reference,
    };
    Ok(FusedTrack {
        epochs,
        innovations,
        sensors,
        warnings,
        summary,
    })
}

// ---------------------------------------------------------------------------------------------
// Maximum-likelihood noise fit
// ---------------------------------------------------------------------------------------------

/// Turns "nothing to fuse" into an input error naming the files that were read, so the user
/// knows which upload it is about.
fn name_the_files(e: Error, log: &FlightLog) -> Error {
    match e {
        Error::NothingToFuse(why) => {
            let names: Vec<&str> = log.files.iter().map(|f| f.name.as_str()).collect();
            Error::input(
                names.join(", "),
                None,
                None,
                format!("nothing to fuse: {why}"),
            )
        }
        other => other,
    }
}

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

/// Bounds of every fitted parameter's natural logarithm (values 1e-9 … 1e9).
const LN_BOUND: f64 = 20.7;

/// Fits the noise parameters of `params` to `log` by maximising the innovation log-likelihood
/// (module documentation): the GPS variance (`fusion.gpsAccuracyScale` when the receivers report
/// their accuracy, else `filter.gpsVar`, both receivers alike), `filter.baroVar`,
/// `filter.accelVar`, `filter.jerkPsd` and `filter.biasVar` (the random-walk density when
/// `biasTau` is null), each only when its sensor is in the log. Nelder–Mead in log-space, at most
/// `fusion.fitMaxEvaluations` evaluations.
pub fn fit_noise(log: &FlightLog, params: &Params) -> Result<FitResult> {
    params.validate()?;
    let prep = prepare(log, params)?;
    let first = filter_pass(&prep, params, None, false)?;
    let decisions = first.decisions;
    let has = |k: SensorKind| prep.sensors.iter().any(|s| s.kind == k);
    let reported = prep
        .events
        .iter()
        .any(|e| prep.sensors[usize::from(e.sensor)].kind == SensorKind::Gps && e.aux.is_finite());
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
            k.set(&mut p, th.clamp(-LN_BOUND, LN_BOUND).exp());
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

/// Minimises `f` from `x0` with the Nelder–Mead simplex (reflection 1, expansion 2, contraction
/// ½, shrink ½; initial simplex `x0 + step·e_i`), for at most `max_evals` evaluations or until
/// the spread of the simplex values falls below 1e-9 (relative) + 1e-9. Returns the best point,
/// its value, the iterations and the evaluations.
pub fn nelder_mead(
    f: &impl Fn(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    max_evals: usize,
) -> (Vec<f64>, f64, usize, usize) {
    let n = x0.len();
    let evals = std::cell::Cell::new(0usize);
    let eval = |x: &[f64]| {
        evals.set(evals.get() + 1);
        f(x)
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let v0 = eval(x0);
    simplex.push((x0.to_vec(), v0));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step;
        let v = eval(&x);
        simplex.push((x, v));
    }
    let mut iterations = 0;
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect()
    };
    while evals.get() < max_evals && n > 0 {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (lo, hi) = (simplex[0].1, simplex[n].1);
        if (hi - lo).abs() <= 1e-9 * lo.abs() + 1e-9 {
            break;
        }
        iterations += 1;
        let mut c = vec![0.0; n];
        for (x, _) in &simplex[..n] {
            for (ci, xi) in c.iter_mut().zip(x) {
                *ci += xi / n as f64;
            }
        }
        let worst = simplex[n].0.clone();
        let xr = lerp(&c, &worst, -1.0);
        let fr = eval(&xr);
        if fr < simplex[0].1 {
            let xe = lerp(&c, &worst, -2.0);
            let fe = eval(&xe);
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            let (xc, fc) = if fr < simplex[n].1 {
                let x = lerp(&c, &xr, 0.5);
                let v = eval(&x);
                (x, v)
            } else {
                let x = lerp(&c, &worst, 0.5);
                let v = eval(&x);
                (x, v)
            };
            if fc < simplex[n].1.min(fr) {
                simplex[n] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    s.0 = lerp(&best, &s.0, 0.5);
                    s.1 = eval(&s.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, v) = simplex.swap_remove(0);
    (x, v, iterations, evals.get())
}

// ---------------------------------------------------------------------------------------------
// CSV
// ---------------------------------------------------------------------------------------------

/// The columns of a fused-track CSV, in order (the CLI's contract; extras would follow).
pub const FUSED_COLUMNS: [&str; 10] = [
    "t",
    "h",
    "v",
    "a",
    "b",
    "p_hh",
    "h_smooth",
    "p_hh_smooth",
    "h_rel",
    "h_ref",
];

/// Writes `track` as CSV with [`FUSED_COLUMNS`], one row per epoch, an empty cell where a value
/// is `None`; numbers in Rust's shortest round-trip form.
pub fn write_fused_csv<W: Write>(track: &FusedTrack, out: W) -> Result<()> {
    let rows = track.epochs.iter().map(|e| {
        #[rustfmt::skip]
        let values: [Option<f64>; FUSED_COLUMNS.len()] = [
            Some(e.t), Some(e.h), Some(e.v), Some(e.a), Some(e.b), Some(e.p_hh),
            e.h_smooth, e.p_hh_smooth, Some(e.h_rel), e.h_ref,
        ];
        values
    });
    crate::export::write_rows(out, &FUSED_COLUMNS, rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::{
        AccelSample, AccelStream, AttitudeSample, AttitudeStream, BaroSample, BaroStream, Clock,
        GpsSample, GpsStream,
    };
    use approx::assert_relative_eq;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    const G: f64 = G_N;

    #[test]
    fn vertical_acceleration_hand_cases() {
        // Level at rest: the accelerometer reads −g on body z.
        assert!(vertical_acceleration([0.0, 0.0, -G], 0.0, 0.0).abs() < 1e-12);
        // At rest pitched 30° / rolled 20°: gravity seen in body axes is −g·(down row).
        let th = 30f64.to_radians();
        let f = [G * th.sin(), 0.0, -G * th.cos()];
        assert!(vertical_acceleration(f, 0.0, th).abs() < 1e-12);
        let ph = 20f64.to_radians();
        let f = [0.0, -G * ph.sin(), -G * ph.cos()];
        assert!(vertical_acceleration(f, ph, 0.0).abs() < 1e-12);
        // Thrust-only specific force of 12 m/s² along −z_body: a_up = 12·cos θ − g (pitched),
        // 12·cos φ − g (rolled), 12·cos φ·cos θ − g (both).
        let f = [0.0, 0.0, -12.0];
        assert_relative_eq!(
            vertical_acceleration(f, 0.0, th),
            12.0 * 3f64.sqrt() / 2.0 - 9.80665,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            vertical_acceleration(f, ph, 0.0),
            12.0 * 0.939_692_620_785_908_4 - 9.80665,
            max_relative = 1e-12
        );
        assert_relative_eq!(
            vertical_acceleration(f, ph, th),
            12.0 * 0.939_692_620_785_908_4 * 0.866_025_403_784_438_6 - 9.80665,
            max_relative = 1e-12
        );
        // Climbing level at 1 m/s²: f_z = −(g + 1).
        assert_relative_eq!(vertical_acceleration([0.0, 0.0, -G - 1.0], 0.0, 0.0), 1.0);
        assert_relative_eq!(vertical_acceleration_level(-G - 1.0), 1.0);
    }

    fn empty_log() -> FlightLog {
        FlightLog::empty(Clock::Boot, 0.0)
    }

    fn truth(t: f64) -> (f64, f64) {
        // Stationary for 10 s, then h = 100 + 10·(1 − cos(0.1(t − 10))).
        if t < 10.0 {
            (100.0, 0.0)
        } else {
            let w = 0.1;
            (
                100.0 + 10.0 * (1.0 - (w * (t - 10.0)).cos()),
                10.0 * w * w * (w * (t - 10.0)).cos(),
            )
        }
    }

    /// GPS 5 Hz (σ 1 m, vAcc 1), baro altitude 10 Hz (σ 0.3 m, +7 m offset), level IMU 100 Hz
    /// (σ 0.3 m/s²), for `duration` s; `gps_fault(t)` is added to the GPS.
    fn synthetic(duration: f64, gps_fault: impl Fn(f64) -> f64, with_baro: bool) -> FlightLog {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let n1 = Normal::new(0.0, 1.0).unwrap();
        let mut log = empty_log();
        let gps: Vec<GpsSample> = (0..=(duration * 5.0) as usize)
            .map(|k| {
                let t = k as f64 / 5.0;
                GpsSample {
                    t,
                    alt: truth(t).0 + n1.sample(&mut rng) + gps_fault(t),
                    vacc: Some(1.0),
                    fix_ok: true,
                }
            })
            .collect();
        log.gps.push(GpsStream {
            name: "GPS".into(),
            sources: Vec::new(),
            frame: AltFrame::Msl,
            samples: gps,
        });
        if with_baro {
            let baro = (0..=(duration * 10.0) as usize)
                .map(|k| {
                    let t = k as f64 / 10.0 + 0.01;
                    BaroSample {
                        t,
                        pressure_pa: None,
                        alt_m: Some(truth(t).0 - 93.0 + 0.3 * n1.sample(&mut rng)),
                        temp_c: None,
                    }
                })
                .collect();
            log.baro.push(BaroStream {
                name: "BARO".into(),
                sources: Vec::new(),
                alt_frame: AltFrame::Relative,
                alt_datum: String::new(),
                samples: baro,
            });
        }
        let acc = (0..=(duration * 100.0) as usize)
            .map(|k| {
                let t = k as f64 / 100.0 + 0.003;
                let a = truth(t).1 + 0.3 * n1.sample(&mut rng);
                AccelSample {
                    t,
                    body: [0.0, 0.0, -(a + G)],
                }
            })
            .collect();
        log.accel.push(AccelStream {
            name: "IMU".into(),
            sources: Vec::new(),
            axes: AccelAxes::Xyz,
            samples: acc,
        });
        log
    }

    fn log_params() -> Params {
        let mut p = Params::default();
        p.filter.baro_var = 0.09;
        p.filter.jerk_psd = 1e-3;
        p
    }

    fn errors(track: &FusedTrack, from: f64) -> (f64, f64, f64) {
        let (mut sf, mut ss, mut worst, mut n) = (0.0, 0.0, 0.0f64, 0.0);
        for e in track.epochs.iter().filter(|e| e.t >= from) {
            let h = truth(e.t).0;
            let hs = e.h_smooth.unwrap();
            sf += (e.h - h).powi(2);
            ss += (hs - h).powi(2);
            worst = worst.max((e.h - h).abs()).max((hs - h).abs());
            n += 1.0;
        }
        ((sf / n).sqrt(), (ss / n).sqrt(), worst)
    }

    #[test]
    fn smoother_beats_the_filter_on_known_truth() {
        let log = synthetic(120.0, |_| 0.0, true);
        let track = fuse(&log, &log_params()).unwrap();
        let (rf, rs, _) = errors(&track, 5.0);
        assert!(rs <= rf, "smoothed RMS {rs} > filtered {rf}");
        assert!(rf < 1.0 && rs < 0.6, "filtered {rf}, smoothed {rs}");
        // The baro offset (−93 m against GPS) is absorbed by the take-off plane.
        let tk = track.summary.takeoff.unwrap();
        assert_relative_eq!(tk.baro_alt_offset.unwrap(), 93.0, epsilon = 0.5);
        assert_eq!(track.summary.resets, 0);
    }

    #[test]
    fn glitch_and_impact_spike_do_not_capture_the_estimate() {
        let glitch = |t: f64| {
            if (40.0..43.0).contains(&t) {
                200.0
            } else {
                0.0
            }
        };
        let mut log = synthetic(120.0, glitch, true);
        // Impact spikes: 0.05 s at 100 m/s² (over the limit) and 0.1 s at 60 m/s² (under it).
        for s in log.accel[0].samples.iter_mut() {
            if (60.0..60.05).contains(&s.t) {
                s.body[2] = -(100.0 + G);
            }
            if (80.0..80.1).contains(&s.t) {
                s.body[2] = -(60.0 + G);
            }
        }
        let track = fuse(&log, &log_params()).unwrap();
        let gps = &track.summary.sensors[0];
        assert!(gps.rejected >= 15, "{gps:?}");
        assert_eq!(track.summary.resets, 0);
        let (_, _, worst) = errors(&track, 5.0);
        assert!(worst < 4.0, "worst error {worst} m");
        let acc = track
            .summary
            .sensors
            .iter()
            .find(|s| s.kind == SensorKind::Accel);
        assert!(acc.unwrap().dropped >= 5);
        // Ungated, the glitch drags the estimate by tens of metres.
        let mut p = log_params();
        p.fusion.gate_sigma = None;
        let (_, _, worst) = errors(&fuse(&log, &p).unwrap(), 5.0);
        assert!(worst > 20.0, "ungated worst {worst}");
    }

    #[test]
    fn sustained_rejection_resets_to_the_new_height() {
        // GPS only; at 50 s the GPS datum jumps by 50 m and stays: after resetAfter the filter
        // follows it.
        let step = |t: f64| if t >= 50.0 { 50.0 } else { 0.0 };
        let mut log = synthetic(90.0, step, false);
        log.accel.clear();
        let p = log_params();
        let track = fuse(&log, &p).unwrap();
        assert_eq!(track.summary.resets, 1);
        let reset = track.innovations.iter().find(|i| i.reset).unwrap();
        assert!(reset.t >= 54.5 && reset.t < 55.5, "reset at {} s", reset.t);
        let last = track.epochs.last().unwrap();
        assert!((last.h - (truth(last.t).0 + 50.0)).abs() < 3.0, "{last:?}");
        // The smoother does not smooth across the reset: just before it, the old level.
        let before = track.epochs.iter().rev().find(|e| e.t < 54.0).unwrap();
        assert!((before.h_smooth.unwrap() - truth(before.t).0).abs() < 3.0);
        // Without the reset rule the estimate is still held at the old level at 58 s.
        let mut p = log_params();
        p.fusion.reset_after = 1e9;
        let track = fuse(&log, &p).unwrap();
        let e = track.epochs.iter().find(|e| e.t >= 58.0).unwrap();
        assert!((e.h - (truth(e.t).0 + 50.0)).abs() > 20.0, "{e:?}");
    }

    #[test]
    fn takeoff_plane_from_a_stationary_segment() {
        let plane = ReferencePlane {
            temperature: 293.15,
            pressure: 98_000.0,
            altitude: 300.0,
        };
        let mut log = empty_log();
        let h = |t: f64| {
            if t < 8.0 {
                300.0
            } else {
                300.0 + 5.0 * (t - 8.0)
            }
        };
        log.gps.push(GpsStream {
            name: "GPS".into(),
            sources: Vec::new(),
            frame: AltFrame::Msl,
            samples: (0..100)
                .map(|k| {
                    let t = 2.0 + k as f64 * 0.2;
                    // ±0.5 m alternating noise averages out over the window.
                    let noise = if k % 2 == 0 { 0.5 } else { -0.5 };
                    GpsSample {
                        t,
                        alt: h(t) + noise,
                        vacc: None,
                        fix_ok: k >= 5,
                    }
                })
                .collect(),
        });
        log.baro.push(BaroStream {
            name: "BARO".into(),
            sources: Vec::new(),
            alt_frame: AltFrame::Unknown,
            alt_datum: String::new(),
            samples: (0..200)
                .map(|k| {
                    let t = k as f64 * 0.1;
                    BaroSample {
                        t,
                        pressure_pa: Some(plane.pressure_at(h(t)).unwrap()),
                        alt_m: None,
                        temp_c: Some(if k % 2 == 0 { 19.0 } else { 21.0 }),
                    }
                })
                .collect(),
        });
        let mut p = Params::default();
        p.fusion.stationary_seconds = 4.0;
        let tk = takeoff_plane(&log, &p).unwrap();
        // The window starts at the first 3D fix (t = 3 s), not at the first baro sample.
        assert_relative_eq!(tk.t_start, 3.0, epsilon = 1e-9);
        assert_eq!(tk.gps_samples, 21);
        assert_relative_eq!(tk.plane.altitude, 300.0 - 0.5 / 21.0, epsilon = 1e-9);
        assert_relative_eq!(tk.plane.pressure, 98_000.0, max_relative = 1e-12);
        assert_relative_eq!(tk.plane.temperature, 293.15, epsilon = 0.1);
        // 25 m above take-off: eq. 10 from the window's plane gives it back.
        let p25 = plane.pressure_at(325.0).unwrap();
        assert_relative_eq!(
            tk.plane.altitude(p25).unwrap(),
            325.0 - 0.5 / 21.0,
            epsilon = 0.01
        );
        // An explicit temperature overrides the logged one.
        p.fusion.takeoff_temperature = Some(250.0);
        assert_eq!(takeoff_plane(&log, &p).unwrap().plane.temperature, 250.0);
    }

    #[test]
    fn attitude_rotates_the_accelerometer() {
        // Pitched 30° at rest the whole time: a level-only conversion would see a constant
        // −g(1 − cos 30°)... removed by the take-off offset, but with attitude the raw
        // conversion is already 0: no offset warning beyond rounding.
        let mut log = synthetic(30.0, |_| 0.0, true);
        let th = 30f64.to_radians();
        for s in log.accel[0].samples.iter_mut() {
            let a_plus_g = -s.body[2];
            s.body = [a_plus_g * th.sin(), 0.0, -a_plus_g * th.cos()];
        }
        log.attitude = Some(AttitudeStream {
            name: "ATT".into(),
            sources: Vec::new(),
            samples: (0..=300)
                .map(|k| AttitudeSample {
                    t: k as f64 * 0.1,
                    roll: 0.0,
                    pitch: th,
                })
                .collect(),
        });
        let track = fuse(&log, &log_params()).unwrap();
        let offset = track
            .warnings
            .iter()
            .find(|w| w.contains("offset"))
            .unwrap();
        assert!(
            offset.contains("+0.0") || offset.contains("-0.0"),
            "{offset}"
        );
        assert!(!track.warnings.iter().any(|w| w.contains("level-flight")));
    }

    #[test]
    fn compact_smoother_equals_the_library_rts() {
        let log = synthetic(20.0, |_| 0.0, true);
        let p = log_params();
        let prep = prepare(&log, &p).unwrap();
        let mut pass = filter_pass(&prep, &p, None, true).unwrap();
        let model = p.process_model().unwrap();
        let posts: Vec<Estimate<NX>> = pass
            .epochs
            .iter()
            .zip(&pass.stored)
            .map(|(e, s)| unpack(e, s))
            .collect();
        smooth(&mut pass.epochs, &pass.stored, &model).unwrap();
        let priors: Vec<Estimate<NX>> = (0..posts.len())
            .map(|k| {
                if k == 0 {
                    return posts[0];
                }
                let dt = pass.stored[k].dt;
                let mut e = posts[k - 1];
                e.predict(&model.f(dt), &model.q(dt)).unwrap();
                e
            })
            .collect();
        let lib =
            crate::kalman::rts_smooth(&priors, &posts, |k| model.f(pass.stored[k].dt)).unwrap();
        assert_eq!(pass.epochs.len(), lib.len());
        for (a, b) in pass.epochs.iter().zip(&lib) {
            assert_relative_eq!(a.h_smooth.unwrap(), b.x[0], max_relative = 1e-9);
            assert_relative_eq!(a.p_hh_smooth.unwrap(), b.p[(0, 0)], max_relative = 1e-6);
        }
    }

    #[test]
    fn fit_raises_the_likelihood_and_finds_the_accel_noise() {
        let log = synthetic(60.0, |_| 0.0, true);
        let mut p = log_params();
        p.fusion.accel_noise_from_data = false;
        p.filter.baro_var = 100.0;
        let fit = fit_noise(&log, &p).unwrap();
        assert!(fit.log_likelihood_after > fit.log_likelihood_before + 100.0);
        // The true baro σ is 0.3 m: the fitted variance is within a factor of 3 of 0.09 m².
        let bv = fit.params.filter.baro_var;
        assert!(bv > 0.03 && bv < 0.27, "baroVar {bv}");
        assert!(fit.fitted.contains(&"filter.accelVar".to_owned()));
    }

    #[test]
    fn nelder_mead_finds_a_quadratic_minimum() {
        let f = |x: &[f64]| (x[0] - 1.0).powi(2) + 10.0 * (x[1] + 2.0).powi(2);
        let (x, v, _, evals) = nelder_mead(&f, &[0.0, 0.0], 1.0, 500);
        assert!(v < 1e-8 && (x[0] - 1.0).abs() < 1e-3 && (x[1] + 2.0).abs() < 1e-3);
        assert!(evals <= 500);
    }

    #[test]
    fn no_height_source_is_an_error() {
        let mut log = synthetic(5.0, |_| 0.0, false);
        log.gps.clear();
        let e = fuse(&log, &Params::default()).unwrap_err().to_string();
        assert!(e.contains("nothing to fuse"), "{e}");
    }

    #[test]
    fn csv_has_the_contract_columns() {
        let log = synthetic(5.0, |_| 0.0, true);
        let track = fuse(&log, &log_params()).unwrap();
        let mut buf = Vec::new();
        write_fused_csv(&track, &mut buf).unwrap();
        let text = String::from_utf8(buf).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines.next().unwrap(),
            "t,h,v,a,b,p_hh,h_smooth,p_hh_smooth,h_rel,h_ref"
        );
        let row = lines.next().unwrap();
        assert!(row.ends_with(','), "h_ref empty without a reference: {row}");
        assert_eq!(text.lines().count(), track.epochs.len() + 1);
    }
}
