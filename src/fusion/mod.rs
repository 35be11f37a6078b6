//! Fusion of real flight logs: every stream of a [`FlightLog`] through the one estimator
//! ([`crate::estimator`], the four-state model of [`crate::model`], eqs. 24–26), then the
//! Rauch–Tung–Striebel smoother, and a maximum-likelihood fit of the noise parameters.
//!
//! | part | what |
//! |---|---|
//! | this module | the output types and [`fuse`] |
//! | `sensors/` | one module per kind of measurement: GPS, barometer, rangefinder, accelerometer (conversion, noise, gate, reset) |
//! | [`takeoff`] | the take-off plane (P_b, T_b, H_b of eq. 10) and the zero of the height above take-off |
//! | [`terrain`] | height above ground: the one-state terrain filter and smoother on the rangefinder |
//! | [`ground`] | whether the log starts on the ground; the baro's ground-effect windows and dead zone |
//! | `pass` | the filter pass: epochs, gating, resets, the log-likelihood |
//! | `reference` | the autopilot's own estimate on the fused epochs |
//! | [`fit`] | the maximum-likelihood noise fit |
//! | [`optimise`] | the Nelder–Mead minimiser |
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
//! measurements (all sensors). [`fit_noise`] maximises it over the GPS variance (or the
//! accuracy scale k), `baroVar`, `accelVar`, `jerkPsd` and the bias noise with Nelder–Mead,
//! each inside a physical range, on the **gated** filter whose accept/reject/reset decisions are
//! those of a first run at the starting parameters and are then held fixed: the likelihood is
//! that of one fixed set of measurements, so values at different parameters are comparable. It
//! fits the first half of the flight and scores the second, and rejects a fit that scores worse
//! there than the start ([`fit`]).
//!
//! ## Memory
//!
//! Per epoch the filter keeps the posterior mean and the upper triangle of its covariance (14
//! f64, 112 B, with the time): the output row itself ([`FusedEpoch`], 72 B) holds the mean, P₀₀
//! and, until the smoother has passed it, three more entries of P; the other six wait beside it
//! in blocks (`pass::LogEpochs`). The smoother rebuilds each prior from the previous posterior
//! (the prediction is deterministic) instead of storing it. The autopilot's estimate and the
//! height above ground are columns of the track, not of the row, so a log without them pays
//! nothing for them: a one-hour log's 360 000 epochs take 26 MB, and WebAssembly memory never
//! shrinks.

mod fit;
pub mod ground;
mod height_ref;
mod landed;
pub mod noise;
pub mod optimise;
mod pass;
mod reference;
mod sensors;
mod takeoff;
pub mod terrain;

pub use fit::{fit_noise, BoundSide, FitResult, FittedValue, HeldOut};
pub use noise::NoiseValue;
pub use optimise::{nelder_mead, Minimum};
pub use sensors::accel::{vertical_acceleration, vertical_acceleration_level};
pub use sensors::range::{vertical_ranges, RangeRejections, RangeSet, Vertical};
pub use takeoff::{takeoff_plane, TakeoffPlane, Zero};
pub use terrain::RangefinderSummary;

use crate::error::{Error, Result};
use crate::estimator::smooth;
use crate::logs::FlightLog;
use crate::model::SensorKind;
use crate::params::Params;
use pass::{consuming_pass, LogPass};
use reference::reference_on;
use sensors::{prepare_found, Prepared};
use serde::Serialize;
use std::fmt;

/// One output epoch: the filtered state and the altitude the outputs use. The autopilot's
/// estimate and the height above ground are columns of their own in [`FusedTrack`] (most logs
/// have no rangefinder, and a one-hour log has 360 000 epochs).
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
    /// The altitude the outputs use (m): the smoothed one on a smoothed track
    /// ([`FusedTrack::smoothed`]), else the filtered `h`.
    pub h_best: f64,
    /// Its variance (m²): the smoothed P_hh on a smoothed track, else `p_hh`.
    pub p_hh_best: f64,
    /// Height above the take-off plane (m): `h_best` minus H_b; for a log that starts in the
    /// air, minus the autopilot's origin where the log gives one ([`TakeoffPlane::h_zero`]).
    pub h_rel: f64,
}

/// The height above ground at one epoch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AboveGround {
    /// Height above ground (m): the smoothed altitude minus the terrain filter's smoothed
    /// ground height ([`terrain`]); under `--height-ref range` the height above the take-off
    /// plane (flat ground).
    pub h: f64,
    /// Its 1σ (m): √P_gg of the terrain filter (the fused height's error is common to the
    /// altitude and the ground height and cancels), √P_hh under `range`.
    pub sigma: f64,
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
    /// False when the gate rejected the measurement.
    pub accepted: bool,
    /// True when the filter was re-initialised from this measurement (`y`, `s` are then those
    /// before the reset).
    pub reset: bool,
}

impl InnovationRecord {
    /// Normalised innovation squared y²/s (as the update computed it: not stored, so that a
    /// record is as small as the measurement it replaces in memory, `pass::consuming_pass`).
    pub fn nis(&self) -> f64 {
        self.y * self.y / self.s
    }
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
    /// Lag-one autocorrelation of the normalised innovations y/√s of the accepted measurements,
    /// in their order ([`crate::stats::Lag1`]): about 0 when the sensor's errors are white, as
    /// the filter assumes; near 1 when they are correlated over many samples, and then the σ the
    /// filter gives is too small ([`CORRELATED_LAG1`]). `None` with fewer than three.
    pub innovation_lag1: Option<f64>,
}

impl SensorSummary {
    /// A sensor named `name` with nothing counted yet.
    pub fn new(name: &str, kind: SensorKind) -> SensorSummary {
        SensorSummary {
            name: name.to_owned(),
            kind,
            measurements: 0,
            accepted: 0,
            rejected: 0,
            resets: 0,
            dropped: 0,
            mean_nis: 0.0,
            innovation_lag1: None,
        }
    }
}

/// The lag-one autocorrelation of a height sensor's innovations above which the track warns
/// that its errors are correlated and the fused σ understates the error (when it is also
/// beyond chance: 4/√n). White innovations give about ±2/√n; a GPS whose error wanders over
/// tens of seconds gives 0.8–1.0 at 5–10 Hz (the shared logs under `gnss`).
pub const CORRELATED_LAG1: f64 = 0.5;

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
    /// The height reference fused with (`baro` or `gnss`) and why.
    pub height_ref: String,
    /// The noise values estimated from the log, each with its source (empty when
    /// `fusion.noiseFromLog` is off: the `filter` values were used as given).
    pub noise: Vec<NoiseValue>,
    /// The rangefinder, when one was fused: its NIS, what was left out, its noise source.
    pub rangefinder: Option<RangefinderSummary>,
    /// Whether the log starts on the ground, with the evidence ([`ground::detect`]).
    pub start: Option<String>,
    /// The baro ground-effect dead zone: where it applied and how many innovations it changed.
    pub ground_effect: String,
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
                "  {:<6} {:<28} {:>7} used {:>7} accepted {:>6} rejected {:>4} resets {:>6} dropped  mean NIS {:.3}{}",
                format!("{:?}", s.kind).to_lowercase(),
                s.name,
                s.measurements,
                s.accepted,
                s.rejected,
                s.resets,
                s.dropped,
                s.mean_nis,
                s.innovation_lag1
                    .map_or(String::new(), |r| format!("  lag-1 {r:+.2}"))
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
        if let Some(s) = &self.start {
            writeln!(f, "  start: {s}")?;
        }
        writeln!(f, "  ground effect: {}", self.ground_effect)?;
        if let Some(r) = &self.reference {
            writeln!(f, "  reference: {r}")?;
        }
        writeln!(f, "  height reference {}", self.height_ref)?;
        if self.noise.is_empty() {
            writeln!(f, "  noise: the parameters as given (noiseFromLog off)")?;
        }
        for n in &self.noise {
            writeln!(
                f,
                "  noise {:<24} {:>10.4e} {:<8} {}",
                n.parameter, n.value, n.unit, n.source
            )?;
        }
        if let Some(r) = &self.rangefinder {
            let l = &r.left_out;
            writeln!(
                f,
                "  rangefinder {} ({}): {} used, {} accepted, {} rejected, {} resets, mean NIS {:.3}; left out: {} outside [min, max], {} tilted > 45°, {} bad quality, {} not facing down, {} no distance; noise {}",
                r.name,
                r.fused_in,
                r.measurements,
                r.accepted,
                r.rejected,
                r.resets,
                r.mean_nis,
                l.out_of_limits,
                l.tilted,
                l.bad_quality,
                l.not_downward,
                l.no_value,
                r.noise_source
            )?;
            if let Some(q) = &r.terrain_psd_source {
                writeln!(f, "  terrain random walk q {q}")?;
            }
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
    /// Whether the epochs' `h_best` and `p_hh_best` are smoothed (`fusion.smooth`).
    pub smoothed: bool,
    /// The autopilot's own altitude estimate at each epoch, in the fused frame (m): one per
    /// epoch, `None` where it has no sample near; empty when the log has none.
    pub h_ref: Vec<Option<f64>>,
    /// The height above ground at each epoch: one per epoch, `None` before the rangefinder's
    /// first accepted sample; empty without a rangefinder.
    pub above_ground: Vec<Option<AboveGround>>,
    /// Every measurement update, in order.
    pub innovations: Vec<InnovationRecord>,
    /// The sensors, indexed by [`InnovationRecord::sensor`] (same as `summary.sensors`).
    pub sensors: Vec<SensorSummary>,
    /// What a user should know: approximations made, samples dropped.
    pub warnings: Vec<String>,
    /// Totals.
    pub summary: FusionSummary,
}

impl FusedTrack {
    /// The autopilot's altitude at epoch `k` ([`FusedTrack::h_ref`]).
    pub fn h_ref_at(&self, k: usize) -> Option<f64> {
        self.h_ref.get(k).copied().flatten()
    }

    /// The best altitude minus the autopilot's estimate, at each epoch that has one, in order.
    pub fn minus_reference(&self) -> impl Iterator<Item = f64> + '_ {
        self.epochs
            .iter()
            .zip(&self.h_ref)
            .filter_map(|(e, r)| r.map(|r| e.h_best - r))
    }

    /// The height above ground at epoch `k` ([`FusedTrack::above_ground`]).
    pub fn above_ground_at(&self, k: usize) -> Option<AboveGround> {
        self.above_ground.get(k).copied().flatten()
    }
}

/// Fuses every stream of `log` (see the module documentation) and smooths the result.
///
/// Errors: invalid parameters (named by their JSON path), a log of several flights (fuse one:
/// [`crate::logs::select_flight`]), a log with no height measurement, a numerical failure.
pub fn fuse(log: &FlightLog, params: &Params) -> Result<FusedTrack> {
    fuse_marked(log, params, &mut |_| {})
}

/// [`fuse`], calling `mark` with the name of each phase as it ends (the same name for each of
/// the noise-matching passes): the benchmarks time and weigh the phases with it
/// (`benches/tools/fuse_timing.rs`, `benches/tools/mem_phases.rs`).
pub fn fuse_marked(
    log: &FlightLog,
    params: &Params,
    mark: &mut dyn FnMut(&'static str),
) -> Result<FusedTrack> {
    params.validate()?;
    crate::logs::single_flight(log)?;
    let Configured {
        params,
        height_ref,
        noise,
        mut prep,
    } = configure(log, params, mark)?;
    let params = &params;
    let pass = consuming_pass(&mut prep, params).map_err(|e| name_the_files(e, log))?;
    mark("filter pass");
    let Prepared {
        sensors,
        warnings: prep_warnings,
        takeoff,
        start,
        ground_effect: windows,
        ..
    } = prep;
    let LogPass {
        epochs: kept,
        innovations,
        skipped,
        log_likelihood,
        restarts,
        dead_zoned,
        ..
    } = pass;
    let mut sensors = sensors;
    for (s, n) in sensors.iter_mut().zip(skipped) {
        s.dropped += n;
    }
    let h_b = takeoff.map_or(0.0, |t| t.h_zero);
    let ground_effect = ground_effect_report(
        &params.fusion,
        takeoff.as_ref(),
        &windows,
        dead_zoned,
        sensors::baro::ground_effect_comp_off(log),
    );
    let mut kept = kept;
    if params.fusion.smooth {
        smooth(&mut kept, &params.process_model()?)?;
    }
    mark("smoother");
    let epochs = kept.into_rows(h_b);
    let (h_ref, reference) = reference_on(log, params, &epochs, takeoff.as_ref());
    mark("rows, the autopilot's estimate on them");
    let (resets, mean_height_nis) = nis_report(&mut sensors, &innovations);
    let mut warnings = log.warnings.clone();
    warnings.extend(prep_warnings);
    warnings.extend(restarts);
    warnings.extend(correlated_innovations(&sensors));
    let (above_ground, rangefinder) = above_ground(log, params, &epochs, &sensors, &mut warnings)?;
    mark("NIS report, height above ground");
    let summary = FusionSummary {
        epochs: epochs.len(),
        sensors: sensors.clone(),
        resets,
        mean_height_nis,
        log_likelihood,
        takeoff,
        reference,
        height_ref,
        noise,
        rangefinder,
        start: start.map(|s| s.evidence),
        ground_effect,
    };
    Ok(FusedTrack {
        epochs,
        smoothed: params.fusion.smooth,
        h_ref,
        above_ground,
        innovations,
        sensors,
        warnings,
        summary,
    })
}

/// Each epoch's height above ground from the rangefinder (module [`terrain`]), and its
/// summary; the column empty and `None` without a rangefinder sample accepted.
fn above_ground(
    log: &FlightLog,
    params: &Params,
    epochs: &[FusedEpoch],
    sensors: &[SensorSummary],
    warnings: &mut Vec<String>,
) -> Result<AboveGroundColumn> {
    let none = Ok((Vec::new(), None));
    let Some(set) = sensors::range::vertical_ranges(log) else {
        return none;
    };
    if params.fusion.height_ref == crate::params::HeightRef::Range {
        // The range is the height: above the take-off plane is above the (flat) ground. Its
        // warnings are already in (the sensor's prepare).
        let Some(s) = sensors.iter().find(|s| s.kind == SensorKind::Range) else {
            return none;
        };
        if s.accepted == 0 {
            return none;
        }
        let column = epochs
            .iter()
            .map(|e| {
                Some(AboveGround {
                    h: e.h_rel,
                    sigma: e.p_hh_best.max(0.0).sqrt(),
                })
            })
            .collect();
        let summary = RangefinderSummary {
            name: set.name,
            fused_in: "height reference".into(),
            measurements: s.measurements,
            accepted: s.accepted,
            rejected: s.rejected,
            resets: s.resets,
            mean_nis: s.mean_nis,
            left_out: set.rejected,
            noise_sigma: set.sigma,
            noise_source: format!(
                "{}; R = {:.3}·σ̂² as the height (fusion.rangeVarScale: the relief under the vehicle)",
                set.noise_source, params.fusion.range_var_scale
            ),
            restarts: Vec::new(),
            terrain_psd: None,
            terrain_psd_source: None,
        };
        return Ok((column, Some(summary)));
    }
    warnings.extend(set.warnings.iter().cloned());
    if set.samples.is_empty() {
        return none;
    }
    let t = terrain::terrain(epochs, &set)?;
    if t.summary.accepted == 0 {
        return none;
    }
    Ok((t.agl, Some(t.summary)))
}

/// The height-above-ground column of [`FusedTrack::above_ground`] and the rangefinder's
/// summary.
type AboveGroundColumn = (Vec<Option<AboveGround>>, Option<RangefinderSummary>);

/// The parameters a log is fused with: the height reference resolved (never `auto`), the noise
/// estimated from the log when `fusion.noiseFromLog` is on ([`noise`]); and the log's
/// measurements, which do not depend on the noise ([`sensors::prepare_found`]).
struct Configured {
    /// The parameters to fuse with (`fusion.noiseFromLog` still as given).
    params: Params,
    /// The height reference and why it was chosen.
    height_ref: String,
    /// The values estimated from the log.
    noise: Vec<NoiseValue>,
    /// The measurements, prepared once for the noise matching's passes and the fusion's.
    prep: Prepared,
}

/// Resolves the height reference, prepares the measurements of `log` and estimates their noise
/// ([`Configured`]); `mark` is called at the end of each phase ([`fuse_marked`]).
fn configure(
    log: &FlightLog,
    params: &Params,
    mark: &mut dyn FnMut(&'static str),
) -> Result<Configured> {
    let (r, why) = height_ref::resolve(log, params.fusion.height_ref)?;
    // The plane depends only on `fusion` parameters the noise does not set: found once.
    let found = takeoff::find(log, params);
    let mut resolved = params.clone();
    resolved.fusion.height_ref = r;
    let (mut p, mut noise) = noise::from_log(log, &resolved, found.as_ref().map(|f| &f.plane));
    p.validate()?;
    mark("take-off plane, noise from the log");
    let prep = prepare_found(log, &p, found)?;
    mark("prepare the measurements");
    noise::match_innovations(&prep, &mut p, &mut noise, mark)
        .map_err(|e| name_the_files(e, log))?;
    p.validate()?;
    Ok(Configured {
        params: p,
        height_ref: why,
        noise,
        prep,
    })
}

/// The report line of the baro ground-effect dead zone: its size, its windows and the number of
/// innovations it changed.
fn ground_effect_report(
    fp: &crate::params::FusionParams,
    takeoff: Option<&TakeoffPlane>,
    windows: &[(f64, f64)],
    dead_zoned: usize,
    comp_off: bool,
) -> String {
    let dz = fp.ground_effect_dead_zone;
    if dz <= 0.0 {
        return "dead zone off (fusion.groundEffectDeadZone = 0)".into();
    }
    if takeoff.is_some_and(|t| !t.on_ground) {
        return "none: the log starts in the air (no ground to measure from)".into();
    }
    if comp_off {
        return "dead zone off: the log's GND_EFFECT_COMP = 0 (its autopilot applied none)".into();
    }
    if windows.is_empty() {
        return format!("{dz} m dead zone never applied: no lift-off or touch-down seen");
    }
    let shown: Vec<String> = windows
        .iter()
        .take(4)
        .map(|(a, b)| format!("{a:.1}–{b:.1} s"))
        .collect();
    format!(
        "{dz} m dead zone on negative baro innovations within {} s of a lift-off or touch-down ({}{}) and below {} m: {dead_zoned} innovations changed",
        ground::GROUND_EFFECT_S,
        shown.join(", "),
        if windows.len() > shown.len() { ", …" } else { "" },
        ground::zone_height_of(fp)
    )
}

/// Each sensor's NIS report from the innovations (measurements, accepted, rejected, resets,
/// mean NIS over the accepted ones that were not resets); returns the resets and the mean NIS
/// over every such height measurement.
fn nis_report(sensors: &mut [SensorSummary], innovations: &[InnovationRecord]) -> (usize, f64) {
    let mut nis_sum = vec![0.0; sensors.len()];
    let mut lag = vec![crate::stats::Lag1::default(); sensors.len()];
    let mut resets = 0;
    for inn in innovations {
        let s = &mut sensors[inn.sensor];
        s.measurements += 1;
        if inn.reset {
            s.resets += 1;
            resets += 1;
        }
        if inn.accepted {
            s.accepted += 1;
            if !inn.reset {
                nis_sum[inn.sensor] += inn.nis();
                lag[inn.sensor].push(inn.y / inn.s.sqrt());
            }
        } else {
            s.rejected += 1;
        }
    }
    let (mut height_sum, mut height_count) = (0.0, 0usize);
    for ((s, sum), lag) in sensors.iter_mut().zip(&nis_sum).zip(&lag) {
        let used = s.accepted.saturating_sub(s.resets);
        s.mean_nis = if used > 0 { sum / used as f64 } else { 0.0 };
        s.innovation_lag1 = lag.value();
        if matches!(
            s.kind,
            SensorKind::Gps | SensorKind::Baro | SensorKind::Range
        ) {
            height_sum += sum;
            height_count += used;
        }
    }
    let mean = if height_count > 0 {
        height_sum / height_count as f64
    } else {
        0.0
    };
    (resets, mean)
}

/// A warning for each height sensor whose innovations are correlated ([`CORRELATED_LAG1`]).
fn correlated_innovations(sensors: &[SensorSummary]) -> Vec<String> {
    sensors
        .iter()
        .filter(|s| {
            matches!(
                s.kind,
                SensorKind::Gps | SensorKind::Baro | SensorKind::Range
            )
        })
        .filter_map(|s| {
            let n = s.accepted.saturating_sub(s.resets);
            let r = s.innovation_lag1?;
            (r > CORRELATED_LAG1 && r > 4.0 / (n as f64).sqrt()).then(|| {
                format!(
                    "{}: its innovations are correlated (lag-one autocorrelation {r:.2} over {n} \
                     measurements; about 0 if its errors were white, as the filter assumes): the \
                     σ of the fused height, and of each photo, understates its error",
                    s.name
                )
            })
        })
        .collect()
}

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

#[cfg(test)]
mod ground_tests;
#[cfg(test)]
mod tests;
