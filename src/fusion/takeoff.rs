//! The take-off plane: P_b, T_b and H_b of eq. 10, from the first stationary seconds of the log.
//!
//! The window is `fusion.stationarySeconds` long and starts once both a baro sample and a GPS fix
//! exist (either alone when the other is missing); it ends early at the autopilot's lift-off
//! where the log has its land detector ([`super::landed::lift_off`]: PX4 `vehicle_land_detected`,
//! ArduPilot `EV` NOT_LANDED), so that the plane, the stationary noise statistics
//! ([`super::noise`]), the accelerometer offset and the reference's offset average no flight,
//! unless that leaves less than [`MIN_WINDOW_S`] or too few samples (then the full window is
//! kept and a warning says how much flight it holds). P_b and T_b are averaged over the baro samples
//! in it (T_b from the logged temperature, else the ISA temperature at H_b), H_b over the GPS
//! fixes (0 without GPS: the baro altitude is then height above take-off). Every one of these
//! is a robust mean ([`crate::stats::robust_mean`]): one corrupt sample in the window (a GPS
//! altitude of 1e6 m, a pressure of 9e8 Pa) is left out with a warning naming it, instead of
//! setting the plane for the whole flight. A log with a baro
//! altitude but no pressure gets the offset that puts that altitude into the GPS frame instead.
//!
//! A log that does not start on the ground ([`super::ground::detect`]) keeps the plane as the
//! baro's reference (P_b, T_b at the GPS altitude H_b of the same seconds, which eq. 10 needs,
//! wherever the vehicle was), but the height above take-off is then measured from the
//! autopilot's own origin where the log gives one (PX4 `ref_alt`: `h_rel` is the autopilot's
//! `−z`), else from H_b, and the fusion report says which ([`Zero`]).

use super::ground::{detect, Start};
use crate::atmosphere::{ReferencePlane, BETA};
use crate::logs::{AltFrame, BaroSample, FlightLog};
use crate::params::Params;
use crate::stats::robust_mean;
use serde::Serialize;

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
    /// Whether the window stood on the ground ([`super::ground::detect`]); when not, it is no
    /// take-off: the plane is only the baro's reference there, and `h_zero` is not the ground.
    pub on_ground: bool,
    /// The altitude (m, GPS frame) the height above take-off `h_rel` is measured from: H_b on a
    /// take-off; in the air, the autopilot's own origin where the log gives it, else H_b (the
    /// GPS altitude at the log's start).
    pub h_zero: f64,
    /// Where `h_zero` came from.
    pub zero: Zero,
}

/// Where the zero of the height above take-off came from ([`TakeoffPlane::h_zero`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "camelCase")]
pub enum Zero {
    /// The take-off plane: the log starts on the ground.
    Takeoff,
    /// The autopilot's own origin (PX4 `vehicle_local_position.ref_alt`; an ArduPilot or
    /// MAVLink height above home or the EKF origin beside its MSL altitude): the log starts in
    /// the air, and `h_rel` is the autopilot's height above its origin.
    AutopilotOrigin,
    /// The log's first position (H_b, from the GPS at its start when it has one): the log starts
    /// in the air and says nothing of its origin.
    LogStart,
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

/// Floors of the robust spread (see [`crate::stats`]) in the take-off window: what a stationary
/// sensor varies by anyway. A value more than five of these (or five robust standard
/// deviations, if larger) from the window's median is left out of the plane.
const GPS_ALT_FLOOR_M: f64 = 5.0;
const PRESSURE_FLOOR_PA: f64 = 20.0;
const TEMPERATURE_FLOOR_C: f64 = 2.0;
const BARO_ALT_FLOOR_M: f64 = 2.0;

/// Finds the take-off plane: the window of `params.fusion.stationarySeconds` starting when both
/// a baro sample and a valid GPS fix exist (either alone when the other is missing). `None`
/// when the log has neither a barometer nor a GPS.
pub fn takeoff_plane(log: &FlightLog, params: &Params) -> Option<TakeoffPlane> {
    find(log, params).map(|f| f.plane)
}

/// The robust mean of `(t, value)` samples of `what` (in `unit`), and a warning naming what it
/// left out.
fn robust(
    samples: &[(f64, f64)],
    floor: f64,
    what: &str,
    unit: &str,
    warnings: &mut Vec<String>,
) -> Option<f64> {
    let values: Vec<f64> = samples.iter().map(|s| s.1).collect();
    let r = robust_mean(&values, floor)?;
    if !r.outliers.is_empty() {
        let shown: Vec<String> = r
            .outliers
            .iter()
            .take(3)
            .map(|&i| format!("{} {unit} at t = {:.2} s", samples[i].1, samples[i].0))
            .collect();
        let more = r.outliers.len().saturating_sub(shown.len());
        warnings.push(format!(
            "take-off window: {} of {} {what} samples left out as outliers ({}{}), more than {:.1} {unit} from the median {:.2} {unit}",
            r.outliers.len(),
            values.len(),
            shown.join(", "),
            if more > 0 { format!(" and {more} more") } else { String::new() },
            crate::stats::OUTLIER_SIGMAS * r.sigma,
            r.median
        ));
    }
    Some(r.mean)
}

/// What [`find`] found: the plane, the warnings about the samples it left out, and the decision
/// on the start with its evidence.
pub(super) struct Found {
    pub plane: TakeoffPlane,
    pub warnings: Vec<String>,
    pub start: Start,
}

/// The altitude (m MSL) of the autopilot's own origin over `[t0, t1]`: an estimate's logged
/// origin ([`crate::logs::Datum::origin_msl`]), else the median of an MSL estimate minus a
/// relative one (ArduPilot `POS.Alt − CTUN.Alt`: home) at the same times (within 0.2 s); with
/// the stream it came from.
fn autopilot_origin(log: &FlightLog, t0: f64, t1: f64) -> Option<(f64, String)> {
    if let Some(r) = log.reference.iter().find(|r| r.meta.origin_msl.is_some()) {
        return r.meta.origin_msl.map(|o| (o, format!("{} origin", r.name)));
    }
    let msl = log
        .reference
        .iter()
        .find(|r| r.meta.frame == AltFrame::Msl)?;
    let rel = log
        .reference
        .iter()
        .find(|r| r.meta.frame == AltFrame::Relative)?;
    let mut j = 0usize;
    let mut d = Vec::new();
    for s in msl.samples.iter().filter(|s| s.t >= t0 && s.t <= t1) {
        while j + 1 < rel.samples.len() && rel.samples[j + 1].t <= s.t {
            j += 1;
        }
        let near = rel.samples[j..]
            .iter()
            .take(2)
            .min_by(|a, b| (a.t - s.t).abs().total_cmp(&(b.t - s.t).abs()));
        if let Some(r) = near.filter(|r| (r.t - s.t).abs() <= 0.2) {
            d.push(s.alt - r.alt);
        }
    }
    crate::stats::median(&d).map(|o| {
        (
            o,
            format!("{} − {} ({})", msl.name, rel.name, rel.meta.name),
        )
    })
}

/// Shortest take-off window (s) the autopilot's lift-off may leave: a second of a 10 Hz baro
/// and a 5 Hz GPS.
pub const MIN_WINDOW_S: f64 = 1.0;
/// Fewest baro samples the shortened window must keep (what the noise statistics need,
/// [`super::noise`]).
const MIN_WINDOW_BARO: usize = 10;
/// Fewest GPS fixes the shortened window must keep, where the log has fixes in the full one.
const MIN_WINDOW_GPS: usize = 3;

/// The end of the take-off window that starts at `t_start` and would end at `t_full`: the
/// autopilot's lift-off ([`super::landed::lift_off`]) where it comes before `t_full`, so that
/// no flight is averaged into the plane, the noise statistics and the accelerometer offset;
/// `t_full` when there is none, or when it would leave less than [`MIN_WINDOW_S`] or too few
/// samples (a warning says so: the window then averages flight).
fn window_end(log: &FlightLog, t_start: f64, t_full: f64, warnings: &mut Vec<String>) -> f64 {
    let Some(c) = super::landed::lift_off(log, t_start, t_full) else {
        return t_full;
    };
    let within = |t: f64, t1: f64| t >= t_start && t <= t1;
    let baro = |t1: f64| {
        log.baro
            .first()
            .map_or(0, |b| b.samples.iter().filter(|s| within(s.t, t1)).count())
    };
    let gps = |t1: f64| {
        log.gps
            .iter()
            .flat_map(|g| &g.samples)
            .filter(|s| s.fix_ok && within(s.t, t1))
            .count()
    };
    let (nb, ng) = (baro(c.t), gps(c.t));
    let short = c.t - t_start < MIN_WINDOW_S
        || (baro(t_full) > 0 && nb < MIN_WINDOW_BARO)
        || (gps(t_full) > 0 && ng < MIN_WINDOW_GPS);
    if short {
        warnings.push(format!(
            "take-off window: the autopilot's lift-off ({} {} at {:.2} s) leaves {:.2} s ({nb} baro samples, {ng} GPS fixes), less than {MIN_WINDOW_S} s, {MIN_WINDOW_BARO} baro samples or {MIN_WINDOW_GPS} GPS fixes: the window keeps its {:.1}–{:.1} s and averages {:.2} s of flight",
            c.source,
            c.state,
            c.t,
            c.t - t_start,
            t_start,
            t_full,
            t_full - c.t
        ));
        return t_full;
    }
    warnings.push(format!(
        "take-off window: ended at the autopilot's lift-off ({} {} at {:.2} s), {:.2} s before its full {:.1} s: {:.2} s on the ground, {nb} baro samples, {ng} GPS fixes",
        c.source,
        c.state,
        c.t,
        t_full - c.t,
        t_full - t_start,
        c.t - t_start
    ));
    c.t
}

/// [`takeoff_plane`] with the warnings about the samples it left out and the start's evidence.
pub(super) fn find(log: &FlightLog, params: &Params) -> Option<Found> {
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
    let mut warnings = Vec::new();
    let t_end = window_end(log, t_start, t_start + fp.stationary_seconds, &mut warnings);
    let inside = |t: f64| t >= t_start && t <= t_end;
    let gps_alts: Vec<(f64, f64)> = log
        .gps
        .iter()
        .flat_map(|g| g.samples.iter())
        .filter(|s| s.fix_ok && inside(s.t))
        .map(|s| (s.t, s.alt))
        .collect();
    let h_b = robust(
        &gps_alts,
        GPS_ALT_FLOOR_M,
        "GPS altitude",
        "m",
        &mut warnings,
    )
    .unwrap_or(0.0);
    let window: Vec<_> = baro
        .map(|b| b.samples.iter().filter(|s| inside(s.t)).collect())
        .unwrap_or_default();
    let series = |f: fn(&BaroSample) -> Option<f64>| -> Vec<(f64, f64)> {
        window
            .iter()
            .filter_map(|s| f(s).map(|v| (s.t, v)))
            .collect()
    };
    let pressure = robust(
        &series(|s| s.pressure_pa),
        PRESSURE_FLOOR_PA,
        "pressure",
        "Pa",
        &mut warnings,
    );
    let temp_c = robust(
        &series(|s| s.temp_c),
        TEMPERATURE_FLOOR_C,
        "temperature",
        "°C",
        &mut warnings,
    );
    let temperature = fp.takeoff_temperature.unwrap_or(match temp_c {
        Some(c) => c + 273.15,
        None => crate::atmosphere::T0 + BETA * h_b,
    });
    let baro_alt_offset = if pressure.is_none() {
        robust(
            &series(|s| s.alt_m),
            BARO_ALT_FLOOR_M,
            "baro altitude",
            "m",
            &mut warnings,
        )
        .map(|m| h_b - m)
    } else {
        None
    };
    let start = detect(log, params, t_start, t_end);
    let gps_msl = !gps_alts.is_empty() && log.gps.first().is_some_and(|g| g.meta == AltFrame::Msl);
    let (h_zero, zero) = if start.on_ground {
        (h_b, Zero::Takeoff)
    } else {
        match autopilot_origin(log, t_start, t_end).filter(|_| gps_msl) {
            Some((o, from)) => {
                warnings.push(format!(
                    "the log starts in the air: the height above take-off is the height above the autopilot's own origin, {o:.2} m MSL ({from})"
                ));
                (o, Zero::AutopilotOrigin)
            }
            None => {
                warnings.push(format!(
                    "the log starts in the air and gives no origin of the autopilot's: the height above take-off is the height above the log's first position ({})",
                    if gps_alts.is_empty() {
                        "the baro at its start, no GPS".to_owned()
                    } else {
                        format!("H_b = {h_b:.2} m, the GPS at its start")
                    }
                ));
                (h_b, Zero::LogStart)
            }
        }
    };
    let plane = TakeoffPlane {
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
        on_ground: start.on_ground,
        h_zero,
        zero,
    };
    Some(Found {
        plane,
        warnings,
        start,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::{synth, AltFrame, GpsSample};
    use approx::assert_relative_eq;

    /// Home from ArduPilot-style estimates: the median of MSL − relative at the same times
    /// (within 0.2 s) over the window only; a relative origin reset after the window does not
    /// move it; an estimate whose times are never within 0.2 s of the other's gives none.
    #[test]
    fn the_autopilots_origin_is_msl_minus_relative_over_the_window() {
        let stream = |name: &str, frame: AltFrame, f: &dyn Fn(f64) -> f64, step: f64, dt: f64| {
            let samples = (0..(30.0 / step) as usize)
                .map(|k| {
                    let t = k as f64 * step + dt;
                    crate::logs::ReferenceSample { t, alt: f(t) }
                })
                .collect();
            synth::reference(name, frame, samples)
        };
        let h = |t: f64| 3.0 * t.sin();
        let reset = move |t: f64| if t > 10.0 { h(t) - 20.0 } else { h(t) };
        let mut log = synth::flight();
        log.reference
            .push(stream("POS", AltFrame::Msl, &|t| 150.0 + h(t), 0.2, 0.0));
        log.reference
            .push(stream("CTUN", AltFrame::Relative, &reset, 0.2, 0.0));
        let (o, from) = autopilot_origin(&log, 0.0, 10.0).unwrap();
        assert!((o - 150.0).abs() < 1e-9, "{o} from {from}");
        assert!(from.starts_with("POS − CTUN"), "{from}");
        // A window late in the log, after the reset, pairs the samples there: 150 − (−20).
        let (late, _) = autopilot_origin(&log, 20.0, 29.0).expect("pairs in a late window");
        assert!((late - 170.0).abs() < 1e-9, "{late}");
        // Once a second each: the relative estimate 0.1 s late is paired, 0.5 s late is not.
        let pair = |late: f64| {
            let mut log = synth::flight();
            log.reference
                .push(stream("POS", AltFrame::Msl, &|t| 150.0 + h(t), 1.0, 0.0));
            log.reference
                .push(stream("CTUN", AltFrame::Relative, &h, 1.0, late));
            autopilot_origin(&log, 0.0, 10.0)
        };
        assert!(pair(0.1).is_some());
        assert_eq!(pair(0.5), None, "0.5 s apart at best");
    }

    /// Of the two relative samples around an MSL one, the nearer is paired. Both climb at
    /// 10 m/s, the relative one sampled 0.05 s after each MSL sample (and so 0.15 s after the
    /// one before): the nearer pairing is off by the 0.5 m climbed in 0.05 s, the farther by
    /// 1.5 m.
    #[test]
    fn the_nearer_relative_sample_is_paired() {
        let stream = |frame: AltFrame, dt: f64| {
            let samples = (0..100)
                .map(|k| {
                    let t = 1.0 + k as f64 * 0.2 + dt;
                    crate::logs::ReferenceSample { t, alt: 10.0 * t }
                })
                .collect();
            synth::reference("EST", frame, samples)
        };
        let mut log = synth::flight();
        log.reference.push(stream(AltFrame::Msl, 0.0));
        log.reference.push(stream(AltFrame::Relative, 0.05));
        let (o, _) = autopilot_origin(&log, 0.0, 30.0).unwrap();
        // msl(t) − rel(t + 0.05) = −0.5 m: home is at 0 m MSL.
        assert!((o + 0.5).abs() < 1e-9, "origin {o}, not −0.5");
    }

    /// A log with GPS at `h` m and a pressure but no temperature.
    fn log_at(h: f64) -> FlightLog {
        let mut log = synth::flight();
        log.gps.push(synth::gps(
            (0..50)
                .map(|k| GpsSample {
                    t: k as f64 * 0.2,
                    alt: h,
                    vacc: None,
                    fix_ok: true,
                })
                .collect(),
        ));
        log.baro.push(synth::baro(
            AltFrame::Unknown,
            (0..100)
                .map(|k| BaroSample {
                    t: k as f64 * 0.1,
                    pressure_pa: Some(85_000.0),
                    alt_m: None,
                    temp_c: None,
                })
                .collect(),
        ));
        log
    }

    /// Without a logged temperature, T_b is the standard atmosphere's at the take-off height:
    /// the ICAO table (Doc 7488) gives 278.40 K at 1 500 m, 268.65 K at 3 000 m and 288.15 K
    /// at 0 m (T = 288.15 K − 6.5 K/km · h).
    #[test]
    fn no_logged_temperature_takes_the_standard_atmosphere_at_the_takeoff_height() {
        for (h, t_isa) in [(1500.0, 278.40), (3000.0, 268.65), (0.0, 288.15)] {
            let tk = takeoff_plane(&log_at(h), &Params::default()).unwrap();
            assert_relative_eq!(tk.plane.altitude, h, epsilon = 1e-9);
            assert_relative_eq!(tk.plane.temperature, t_isa, epsilon = 1e-9);
        }
    }

    /// A take-off at 500 m MSL (GPS every `gps_dt` s and a pressure every `baro_dt` s over
    /// 10 s) whose autopilot logs its lift-off at `lift` s, climbing at 3 m/s from there.
    fn lifting_off(lift: f64, baro_dt: f64, gps_dt: f64) -> FlightLog {
        use crate::atmosphere::pressure;
        use crate::logs::{StateChange, VehicleState};
        let climb = |t: f64| 500.0 + 3.0 * (t - lift).max(0.0);
        let mut log = log_at(500.0);
        log.gps[0].samples = (0..(10.0 / gps_dt) as usize)
            .map(|k| GpsSample {
                t: k as f64 * gps_dt,
                alt: climb(k as f64 * gps_dt),
                vacc: None,
                fix_ok: true,
            })
            .collect();
        log.baro[0].samples = (0..(10.0 / baro_dt) as usize)
            .map(|k| BaroSample {
                t: k as f64 * baro_dt,
                pressure_pa: Some(pressure(climb(k as f64 * baro_dt)).unwrap()),
                alt_m: None,
                temp_c: None,
            })
            .collect();
        log.states = vec![
            StateChange {
                t: 0.0,
                state: VehicleState::Armed,
                source: "EV".into(),
            },
            StateChange {
                t: lift,
                state: VehicleState::InAir,
                source: "EV".into(),
            },
        ];
        log
    }

    /// A take-off at 500 m MSL whose autopilot logs NOT_LANDED at 3.0 s, 3 s into the 5 s
    /// window, and then climbs at 3 m/s: over the full window the GPS mean is biased by the
    /// 11 flight fixes of 0–6 m (mean 3 m, 26 fixes: +1.27 m), the pressure mean likewise.
    /// Ended at the lift-off, H_b is the ground's 500 m and P_b the ground's pressure; a
    /// lift-off 0.5 s in leaves too little, and the full window is kept with a warning.
    #[test]
    fn the_window_ends_at_the_autopilots_lift_off() {
        use crate::atmosphere::altitude_from_pressure;
        let ground = 500.0;
        let flight = |lift: f64| lifting_off(lift, 0.1, 0.2);
        let p = Params::default();
        let mut no_states = flight(3.0);
        no_states.states.clear();
        let biased = find(&no_states, &p).unwrap();
        assert_relative_eq!(biased.plane.t_end, 5.0, epsilon = 1e-9);
        assert!(
            biased.plane.plane.altitude - ground > 1.0,
            "{:?}",
            biased.plane
        );
        let f = find(&flight(3.0), &p).unwrap();
        assert!(f.plane.on_ground, "{}", f.start.evidence);
        assert_relative_eq!(f.plane.t_end, 3.0, epsilon = 1e-9);
        assert_relative_eq!(f.plane.plane.altitude, ground, epsilon = 1e-9);
        assert_relative_eq!(
            altitude_from_pressure(f.plane.plane.pressure).unwrap(),
            ground,
            epsilon = 1e-6
        );
        assert!(
            f.warnings
                .iter()
                .any(|w| w.contains("ended at the autopilot's lift-off")),
            "{:?}",
            f.warnings
        );
        let short = find(&flight(0.5), &p).unwrap();
        assert_relative_eq!(short.plane.t_end, 5.0, epsilon = 1e-9);
        assert!(
            short
                .warnings
                .iter()
                .any(|w| w.contains("keeps its 0.0–5.0 s")),
            "{:?}",
            short.warnings
        );
    }

    /// Each rule of a window too short to end at the lift-off, alone: 0.8 s with samples
    /// enough (50 Hz baro, 10 Hz GPS: 41 and 9 before the lift-off); 3 s with 7 baro samples
    /// (2 Hz), fewer than 10, however many come after the lift-off; 3 s with 2 GPS fixes (one
    /// every 2 s), fewer than 3, however many the log has. All keep the full window.
    #[test]
    fn a_lift_off_too_soon_or_with_too_few_samples_keeps_the_full_window() {
        let p = Params::default();
        for (log, why) in [
            (lifting_off(0.8, 0.02, 0.1), "0.8 s"),
            (lifting_off(3.0, 0.5, 0.2), "7 baro samples"),
            (lifting_off(3.0, 0.02, 2.0), "2 GPS fixes"),
        ] {
            let f = find(&log, &p).unwrap();
            assert_relative_eq!(f.plane.t_end, 5.0, epsilon = 1e-9);
            assert!(
                f.warnings.iter().any(|w| w.contains("keeps its 0.0–5.0 s")),
                "{why}: {:?}",
                f.warnings
            );
        }
        // The same sampling with the lift-off later does end the window there.
        let f = find(&lifting_off(3.0, 0.02, 0.1), &p).unwrap();
        assert_relative_eq!(f.plane.t_end, 3.0, epsilon = 1e-9);
        // The 0.8 s is counted from the window's start, not from the log's clock: the same
        // log 30 s later still keeps its full window.
        let mut late = lifting_off(0.8, 0.02, 0.1);
        late.gps[0].samples.iter_mut().for_each(|s| s.t += 30.0);
        late.baro[0].samples.iter_mut().for_each(|s| s.t += 30.0);
        late.states.iter_mut().for_each(|s| s.t += 30.0);
        let f = find(&late, &p).unwrap();
        assert_relative_eq!(f.plane.t_start, 30.0, epsilon = 1e-9);
        assert_relative_eq!(f.plane.t_end, 35.0, epsilon = 1e-9);
        assert!(
            f.warnings
                .iter()
                .any(|w| w.contains("keeps its 30.0–35.0 s")),
            "{:?}",
            f.warnings
        );
    }
}
