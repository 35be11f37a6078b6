//! Whether a log starts on the ground, and when its barometer is in ground effect.
//!
//! ## The start
//!
//! The take-off plane ([`super::takeoff`]) assumes the log's first `fusion.stationarySeconds`
//! stand on the ground. A log that starts in the air (logging started late, or a reboot in
//! flight) breaks that: its first seconds are flight, so neither a take-off plane, nor a
//! stationary noise level, nor an accelerometer offset can come from them. [`detect`] decides
//! from independent evidence over that window, the autopilot's first:
//!
//! 0. **The autopilot's own land detector or arming state**, where the log has it (PX4
//!    `vehicle_land_detected`, `vehicle_status.arming_state`; ArduPilot `EV`, `ARM`; MAVLink
//!    `HEARTBEAT.base_mode`): it decides, and the report names any other evidence that
//!    disagrees ([`super::landed`] says why it outranks the rest).
//! 1. **The autopilot's own height above its origin** (PX4 `vehicle_local_position`: `−z`, with
//!    `ref_alt` logged; ArduPilot `CTUN.Alt` above home, `NKF1.PD` below the EKF origin,
//!    `BARO.Alt` above its ground calibration; MAVLink `LOCAL_POSITION_NED`): the autopilots set
//!    these zeros on the ground (at boot, at arming), so a median beyond
//!    [`ORIGIN_HEIGHT_IN_AIR_M`] says the vehicle is in the air.
//! 2. **The vertical speed**, the least-squares slope of the baro altitude (of the GPS altitude
//!    without a baro) over the window, outliers left out: beyond [`VERTICAL_SPEED_IN_AIR`] the vehicle is not at
//!    rest (PX4's land detector `LNDMC_Z_VEL_MAX`, 0.5 m/s).
//! 3. **The vertical acceleration**, its robust mean over the window: beyond
//!    [`ACCEL_IN_AIR`] the vehicle is accelerating (ArduCopter's land detector
//!    `LAND_DETECTOR_ACCEL_MAX`, 1 m/s²).
//!
//! Without 0, any one of them says "in the air". None of them can tell a steady hover at the origin's
//! height from standing on the ground, which is why the autopilot's evidence comes first.
//!
//! ## Ground effect
//!
//! Near the ground, the rotors' downwash raises the static pressure under the vehicle: the
//! barometer reads low (by metres on a small copter) while it spools up, lifts off and touches
//! down. PX4 EKF2 (`EKF2_GND_EFF_DZ`, 4 m) and ArduPilot EKF3 (`EK3_GND_EFF_DZ`, 4 m) then apply
//! a dead zone to the **negative** baro innovations: PX4 moves y ∈ (−DZ, 0) to 0 and y ≤ −DZ to
//! y + DZ; ArduPilot does the same with the zero moved to −0.5 m. altfuse uses PX4's form
//! ([`dead_zone`]), `fusion.groundEffectDeadZone`.
//!
//! The autopilots know when to apply it from the land detector and the throttle: PX4's land
//! detector sets `vehicle_land_detected.in_ground_effect` in the take-off ramp-up, below
//! `LNDMC_ALT_GND` after it and on a descent without horizontal movement, EKF2 sets
//! `_control_status.flags.gnd_effect` from it and drops it 10 s after it was last set
//! (`GNDEFFECT_TIMEOUT`) or once landed; ArduCopter sets EKF3's `setTakeoffExpected` from
//! arming until 5 s after throttle-up or 0.5 m of climb and `setTouchdownExpected` on a slow
//! descent. altfuse reads neither PX4's `in_ground_effect` nor ArduCopter's flags, but where
//! the log has the land detector's states ([`super::landed::ground_transitions`]: PX4
//! `vehicle_land_detected`, ArduPilot `EV` NOT_LANDED / LAND_COMPLETE) the dead zone applies
//! in the air within [`GROUND_EFFECT_S`] of each of the autopilot's lift-offs and touch-downs
//! ([`windows_in_air`]: after a lift-off, before a touch-down), as PX4's estimator would. Without them, the log still
//! gives the whole flight: [`ground_effect_windows`] finds each time the baro altitude above the
//! take-off plane (median over ±[`SMOOTH_S`]) crosses [`AIRBORNE_M`] while climbing or
//! descending (and, with a GPS, the GPS agrees), a lift-off or a touch-down, and the dead zone
//! applies within [`GROUND_EFFECT_S`]
//! of it (ArduCopter's 5 s), while the predicted height is below the dead zone's own size above
//! the plane ([`zone_height`]). A log that starts in the air has no take-off plane to measure
//! from: no dead zone. A touch-down that the baro's drift over the flight hides (it lands
//! metres from the take-off plane) is not seen: no dead zone there.

use super::sensors::accel::vertical_series_within;
use crate::logs::{AltFrame, FlightLog};
use crate::params::Params;
use crate::stats::{median, robust_mean};
use serde::Serialize;

/// The autopilot's height above its origin (m) beyond which the log starts in the air. Its
/// origin is set on the ground; a vehicle standing there sees it drift by the baro's drift
/// since boot, a metre or two.
pub const ORIGIN_HEIGHT_IN_AIR_M: f64 = 5.0;
/// Vertical speed (m/s) beyond which the vehicle is not at rest (PX4 `LNDMC_Z_VEL_MAX`).
pub const VERTICAL_SPEED_IN_AIR: f64 = 0.5;
/// The same from the GPS alone (m/s): its altitude wanders more than a baro's.
pub const GPS_VERTICAL_SPEED_IN_AIR: f64 = 1.0;
/// Mean vertical acceleration (m/s²) beyond which the vehicle is accelerating (ArduCopter
/// `LAND_DETECTOR_ACCEL_MAX`).
pub const ACCEL_IN_AIR: f64 = 1.0;
/// Fewest samples a slope or a mean is taken from.
const MIN_SAMPLES: usize = 5;

/// Height above the take-off plane (m) whose crossing is a lift-off or a touch-down: above
/// what a vehicle is lifted by hand or onto a stand (the static RTK log's sensors were lifted
/// 1.4 m for two minutes, the baro and the RTK GPS agree).
pub const AIRBORNE_M: f64 = 2.0;
/// Half-width (s) of the running median the crossings are found on.
pub const SMOOTH_S: f64 = 1.0;
/// How long (s) before and after a lift-off or touch-down the dead zone applies (ArduCopter
/// ends `takeoff_expected` 5 s after throttle-up).
pub const GROUND_EFFECT_S: f64 = 5.0;
/// A crossing of [`AIRBORNE_M`] is a lift-off or touch-down when the height changes by at least
/// this much (m) over ±[`CROSSING_S`]: 0.25 m/s, half PX4's `LNDMC_Z_VEL_MAX`.
pub const CROSSING_CLIMB_M: f64 = 1.0;
/// See [`CROSSING_CLIMB_M`] (s).
pub const CROSSING_S: f64 = 2.0;

/// Where the log starts, and why that was decided.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Start {
    /// True when the evidence says the vehicle stood on the ground over the take-off window.
    pub on_ground: bool,
    /// The evidence, strongest first, in words with its numbers.
    pub evidence: String,
}

/// Decides whether `log` stands on the ground over `[t0, t1]` (module documentation).
pub(super) fn detect(log: &FlightLog, params: &Params, t0: f64, t1: f64) -> Start {
    let inside = |t: f64| t >= t0 && t <= t1;
    let mut air: Vec<String> = Vec::new();
    let mut ground: Vec<String> = Vec::new();
    // 1. The autopilot's height above its origin.
    let mut heights: Vec<(String, f64)> = Vec::new();
    for r in &log.reference {
        let zero = match (r.meta.origin_msl, r.meta.frame) {
            (Some(o), _) => o,
            (None, AltFrame::Relative) => 0.0,
            _ => continue,
        };
        let v: Vec<f64> = r
            .samples
            .iter()
            .filter(|s| inside(s.t))
            .map(|s| s.alt - zero)
            .collect();
        if let Some(m) = median(&v) {
            heights.push((format!("{} ({})", r.name, r.meta.name), m));
        }
    }
    for b in log
        .baro
        .iter()
        .filter(|b| b.meta.frame == AltFrame::Relative)
    {
        let v: Vec<f64> = b
            .samples
            .iter()
            .filter(|s| inside(s.t))
            .filter_map(|s| s.alt_m)
            .collect();
        if let Some(m) = median(&v) {
            heights.push((format!("{} ({})", b.name, b.meta.name), m));
        }
    }
    if let Some((name, h)) = heights
        .iter()
        .find(|(_, h)| h.abs() > ORIGIN_HEIGHT_IN_AIR_M)
    {
        air.push(format!(
            "the autopilot's height above its origin is {h:+.1} m ({name}; beyond ±{ORIGIN_HEIGHT_IN_AIR_M} m)"
        ));
    } else if let Some((name, h)) = heights.first() {
        ground.push(format!(
            "the autopilot's height above its origin {h:+.1} m ({name})"
        ));
    }
    // 2. The vertical speed.
    let baro: Vec<(f64, f64)> = log
        .baro
        .first()
        .map(|b| {
            b.samples
                .iter()
                .filter(|s| inside(s.t))
                .filter_map(|s| {
                    let z = match (s.pressure_pa, s.alt_m) {
                        (Some(p), _) => crate::atmosphere::altitude_from_pressure(p).ok(),
                        (None, a) => a,
                    };
                    z.filter(|z| z.is_finite()).map(|z| (s.t, z))
                })
                .collect()
        })
        .unwrap_or_default();
    let gps: Vec<(f64, f64)> = log
        .gps
        .first()
        .map(|g| {
            g.samples
                .iter()
                .filter(|s| s.fix_ok && inside(s.t))
                .map(|s| (s.t, s.alt))
                .collect()
        })
        .unwrap_or_default();
    let speed = match (
        slope(&inliers(baro.clone(), 2.0)),
        slope(&inliers(gps.clone(), 5.0)),
    ) {
        (Some(v), _) => Some((v, "baro", VERTICAL_SPEED_IN_AIR, baro.len())),
        (None, Some(v)) => Some((v, "GPS", GPS_VERTICAL_SPEED_IN_AIR, gps.len())),
        _ => None,
    };
    if let Some((v, what, limit, n)) = speed {
        let text = format!("vertical speed {v:+.2} m/s ({what}, {n} samples)");
        if v.abs() > limit {
            air.push(format!("{text}, beyond ±{limit} m/s"));
        } else {
            ground.push(text);
        }
    }
    // 3. The vertical acceleration.
    if let Some((name, series)) = vertical_series_within(log, params, t0, t1) {
        let a: Vec<f64> = series.iter().map(|s| s.1).collect();
        // Robust: a knock on the airframe is not an acceleration of the vehicle.
        if let Some(m) = (a.len() >= MIN_SAMPLES)
            .then(|| robust_mean(&a, 0.5))
            .flatten()
            .map(|r| r.mean)
        {
            let text = format!("mean vertical acceleration {m:+.2} m/s² ({name})");
            if m.abs() > ACCEL_IN_AIR {
                air.push(format!("{text}, beyond ±{ACCEL_IN_AIR} m/s²"));
            } else {
                ground.push(text);
            }
        }
    }
    let window = format!("{t0:.1}–{t1:.1} s");
    if let Some((on_ground, said)) = super::landed::autopilot_says(log, t0, t1) {
        let (agree, other) = if on_ground {
            (&ground, &air)
        } else {
            (&air, &ground)
        };
        let mut evidence = vec![said];
        evidence.extend(agree.iter().cloned());
        // What the rest alone would decide: any sign of flight says the air. A reading within
        // its limit (no acceleration in a steady hover) does not contradict "in the air".
        let by_the_rest = air.is_empty();
        if by_the_rest != on_ground && !other.is_empty() {
            evidence.push(format!(
                "it outranks the other evidence, which says {}: {}",
                if on_ground { "the air" } else { "the ground" },
                other.join("; ")
            ));
        }
        return Start {
            on_ground,
            evidence: if on_ground {
                format!("on the ground over {window}: {}", evidence.join("; "))
            } else {
                format!(
                    "in the air over {window}, not a take-off: {}",
                    evidence.join("; ")
                )
            },
        };
    }
    if air.is_empty() {
        Start {
            on_ground: true,
            evidence: if ground.is_empty() {
                format!("on the ground over {window} (assumed: no evidence either way)")
            } else {
                format!("on the ground over {window}: {}", ground.join("; "))
            },
        }
    } else {
        Start {
            on_ground: false,
            evidence: format!(
                "in the air over {window}, not a take-off: {}",
                air.join("; ")
            ),
        }
    }
}

/// `(t, z)` without the values [`robust_mean`] leaves out (spread floor `floor`): one corrupt
/// altitude does not make a slope.
fn inliers(s: Vec<(f64, f64)>, floor: f64) -> Vec<(f64, f64)> {
    let z: Vec<f64> = s.iter().map(|p| p.1).collect();
    match robust_mean(&z, floor) {
        Some(r) if !r.outliers.is_empty() => s
            .into_iter()
            .enumerate()
            .filter(|(i, _)| !r.outliers.contains(i))
            .map(|(_, p)| p)
            .collect(),
        _ => s,
    }
}

/// The least-squares slope of `(t, z)` (unit/s); `None` below [`MIN_SAMPLES`] or over no time.
fn slope(s: &[(f64, f64)]) -> Option<f64> {
    if s.len() < MIN_SAMPLES {
        return None;
    }
    let n = s.len() as f64;
    let (mt, mz) = s
        .iter()
        .fold((0.0, 0.0), |(a, b), &(t, z)| (a + t / n, b + z / n));
    let (sxy, sxx) = s.iter().fold((0.0, 0.0), |(a, b), &(t, z)| {
        (a + (t - mt) * (z - mz), b + (t - mt) * (t - mt))
    });
    (sxx > 0.0).then(|| sxy / sxx).filter(|v| v.is_finite())
}

/// The height above the take-off plane (m) below which the dead zone applies: the dead zone's
/// own size (a propwash offset of that size needs the ground that close).
pub fn zone_height(params: &Params) -> f64 {
    zone_height_of(&params.fusion)
}

/// [`zone_height`] from the fusion parameters.
pub fn zone_height_of(fp: &crate::params::FusionParams) -> f64 {
    fp.ground_effect_dead_zone
}

/// The innovation `y` after PX4 EKF2's ground-effect dead zone of `dz` m: a negative one is
/// moved towards zero by up to `dz` (y ∈ (−dz, 0) → 0, y ≤ −dz → y + dz); a positive one is
/// kept.
pub fn dead_zone(y: f64, dz: f64) -> f64 {
    if y < 0.0 {
        (y + dz).min(0.0)
    } else {
        y
    }
}

/// The time intervals (s) within [`GROUND_EFFECT_S`] of a lift-off or a touch-down: where the
/// running median (±[`SMOOTH_S`]) of the baro heights above the take-off plane `(t, h)`, in
/// time order, crosses [`AIRBORNE_M`] while it changes by at least [`CROSSING_CLIMB_M`] over
/// ±[`CROSSING_S`] (a climb or a descent, not the baro drifting across it on a standing
/// vehicle). Where a GPS altitude `gps` `(t, alt)`, in time order, is logged beside it, the
/// GPS must agree: its median over the [`GROUND_EFFECT_S`] after the crossing differs from the
/// one before by at least half of [`CROSSING_CLIMB_M`], the same way (a pressure step on a
/// standing vehicle, a gust or a door, is not a lift-off). Merged, in time order.
pub fn ground_effect_windows(heights: &[(f64, f64)], gps: &[(f64, f64)]) -> Vec<(f64, f64)> {
    // The running median, at most 20 a second: a 400 Hz baro costs no more than a 20 Hz one.
    let mut smooth: Vec<(f64, f64)> = Vec::new();
    let (mut lo, mut hi) = (0usize, 0usize);
    let mut window: Vec<f64> = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for &(t, _) in heights {
        if t - last < 0.05 {
            continue;
        }
        last = t;
        while lo < heights.len() && heights[lo].0 < t - SMOOTH_S {
            lo += 1;
        }
        while hi < heights.len() && heights[hi].0 <= t + SMOOTH_S {
            hi += 1;
        }
        window.clear();
        window.extend(heights[lo..hi].iter().map(|s| s.1));
        if let Some(m) = median(&window) {
            smooth.push((t, m));
        }
    }
    // The median nearest to time `t`.
    let at = |t: f64| -> f64 {
        let k = smooth.partition_point(|s| s.0 < t).min(smooth.len() - 1);
        smooth[k].1
    };
    let mut crossings: Vec<f64> = Vec::new();
    for w in smooth.windows(2) {
        let (t, up, was) = (w[1].0, w[1].1 > AIRBORNE_M, w[0].1 > AIRBORNE_M);
        let change = at(t + CROSSING_S) - at(t - CROSSING_S);
        if up == was || change.abs() < CROSSING_CLIMB_M {
            continue;
        }
        // `gps` is in time order: each window found by bisection, so that a log with a crossing
        // at every sample costs no scan of the whole GPS per crossing.
        let med = |a: f64, b: f64| {
            let (i, j) = (
                gps.partition_point(|g| g.0 < a),
                gps.partition_point(|g| g.0 < b),
            );
            let v: Vec<f64> = gps[i..j.max(i)].iter().map(|g| g.1).collect();
            (v.len() >= MIN_SAMPLES).then(|| median(&v)).flatten()
        };
        if let (Some(before), Some(after)) =
            (med(t - GROUND_EFFECT_S, t), med(t, t + GROUND_EFFECT_S))
        {
            let d = after - before;
            if d * change <= 0.0 || d.abs() < 0.5 * CROSSING_CLIMB_M {
                continue;
            }
        }
        crossings.push(t);
    }
    windows_around(&crossings)
}

/// The time intervals (s) within [`GROUND_EFFECT_S`] of each lift-off or touch-down at `times`
/// (in time order), merged where they overlap.
pub fn windows_around(times: &[f64]) -> Vec<(f64, f64)> {
    merged(
        times
            .iter()
            .map(|&t| (t - GROUND_EFFECT_S, t + GROUND_EFFECT_S)),
    )
}

/// The time intervals (s) in the air within [`GROUND_EFFECT_S`] of each of the autopilot's
/// lift-offs (`true`) and touch-downs (`false`) at `transitions` (in time order): the
/// [`GROUND_EFFECT_S`] after a lift-off and before a touch-down, merged. PX4 EKF2 applies its
/// dead zone only while its land detector says in the air (`gnd_effect` is cleared when not
/// `in_air`): on the ground a dead zone on the negative innovations only ratchets the height
/// up, as it did over the 5 s after the touch-down of log0039 and over a ground test's 0.5 s
/// "in the air" (the VTOL log).
/// Each interval ends at the next transition (a hop shorter than [`GROUND_EFFECT_S`] is
/// in the air only between its lift-off and its touch-down).
pub fn windows_in_air(transitions: &[(f64, bool)]) -> Vec<(f64, f64)> {
    merged((0..transitions.len()).map(|k| {
        let (t, lift_off) = transitions[k];
        if lift_off {
            let next = transitions.get(k + 1).map_or(f64::INFINITY, |n| n.0);
            (t, (t + GROUND_EFFECT_S).min(next))
        } else {
            let prev = k
                .checked_sub(1)
                .map_or(f64::NEG_INFINITY, |k| transitions[k].0);
            ((t - GROUND_EFFECT_S).max(prev), t)
        }
    }))
}

/// `intervals` (in order of their starts) merged where they overlap.
fn merged(intervals: impl Iterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (a, b) in intervals {
        match out.last_mut() {
            Some(last) if last.1 >= a => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// PX4's dead zone (EKF2 `baro_height_control`): −1 m in a 4 m zone is 0, −5 m is −1 m,
    /// +3 m is kept.
    #[test]
    fn the_dead_zone_is_px4s() {
        assert_eq!(dead_zone(-1.0, 4.0), 0.0);
        assert_eq!(dead_zone(-5.0, 4.0), -1.0);
        assert_eq!(dead_zone(-4.0, 4.0), 0.0);
        assert_eq!(dead_zone(3.0, 4.0), 3.0);
        assert_eq!(dead_zone(-2.0, 0.0), -2.0);
    }

    /// A climb from 0 to 20 m at 2 m/s starting at t = 30 s, held, then the same descent from
    /// t = 100 s: the median crosses 2 m 1 s after the lift-off and 1 s before the
    /// touch-down, and the windows are 5 s either side.
    #[test]
    fn windows_are_around_the_lift_off_and_the_touch_down() {
        let h = |t: f64| {
            if t < 30.0 {
                0.0
            } else if t < 40.0 {
                2.0 * (t - 30.0)
            } else if t < 100.0 {
                20.0
            } else if t < 110.0 {
                20.0 - 2.0 * (t - 100.0)
            } else {
                0.0
            }
        };
        let s: Vec<(f64, f64)> = (0..1500)
            .map(|k| k as f64 * 0.1)
            .map(|t| (t, h(t)))
            .collect();
        let w = ground_effect_windows(&s, &[]);
        assert_eq!(w.len(), 2, "{w:?}");
        // The running median of a ramp is the ramp: it crosses 2 m at t = 31 s and again at
        // 109 s (to a sample either way: the times are k·0.1 in floating point).
        assert!(
            (w[0].0 - 26.05).abs() < 0.11 && (w[0].1 - 36.05).abs() < 0.11,
            "{w:?}"
        );
        assert!(
            (w[1].0 - 104.05).abs() < 0.11 && (w[1].1 - 114.05).abs() < 0.11,
            "{w:?}"
        );
    }

    /// Standing still with noise, and a baro drifting across 2 m at 0.01 m/s: no window.
    #[test]
    fn a_vehicle_standing_still_has_no_window() {
        let s: Vec<(f64, f64)> = (0..3000)
            .map(|k| (k as f64 * 0.1, 0.3 * (k as f64 * 0.7).sin()))
            .collect();
        assert!(ground_effect_windows(&s, &[]).is_empty());
        let drift: Vec<(f64, f64)> = (0..3000)
            .map(|k| {
                (
                    k as f64 * 0.1,
                    0.01 * k as f64 * 0.1 + 0.1 * (k as f64 * 0.7).sin(),
                )
            })
            .collect();
        assert!(ground_effect_windows(&drift, &[]).is_empty());
        // A baro step of 3 m in 1 s on a standing vehicle, its GPS flat: weather, no window;
        // with the GPS climbing too, a lift-off.
        let step: Vec<(f64, f64)> = (0..3000)
            .map(|k| k as f64 * 0.1)
            .map(|t| (t, 3.0 * ((t - 150.0).clamp(0.0, 1.0))))
            .collect();
        let flat: Vec<(f64, f64)> = (0..1500).map(|k| (k as f64 * 0.2, 0.0)).collect();
        assert!(ground_effect_windows(&step, &flat).is_empty());
        let climbing: Vec<(f64, f64)> = (0..1500)
            .map(|k| k as f64 * 0.2)
            .map(|t| (t, 3.0 * ((t - 150.0).clamp(0.0, 1.0))))
            .collect();
        assert_eq!(ground_effect_windows(&step, &climbing).len(), 1);
        // The GPS must agree in both ways: a GPS that goes 3 m the other way, or the same way
        // by only 0.3 m (under half of CROSSING_CLIMB_M), makes it no lift-off either.
        let gps_step = |dz: f64| -> Vec<(f64, f64)> {
            (0..1500)
                .map(|k| k as f64 * 0.2)
                .map(|t| (t, dz * ((t - 150.0).clamp(0.0, 1.0))))
                .collect()
        };
        assert!(ground_effect_windows(&step, &gps_step(-3.0)).is_empty());
        assert!(ground_effect_windows(&step, &gps_step(0.3)).is_empty());
        assert_eq!(ground_effect_windows(&step, &gps_step(0.7)).len(), 1);
        // Only the GROUND_EFFECT_S on either side count: a GPS that climbed its 3 m at 140 s
        // and held them did not climb through the baro's step at 150 s.
        let earlier: Vec<(f64, f64)> = (0..1500)
            .map(|k| k as f64 * 0.2)
            .map(|t| (t, 3.0 * ((t - 140.0).clamp(0.0, 1.0))))
            .collect();
        assert!(ground_effect_windows(&step, &earlier).is_empty());
    }

    /// The autopilot's windows are in the air only: 5 s after a lift-off, 5 s before a
    /// touch-down, each cut at the transition next to it; a 3 s hop is one window from its
    /// lift-off to its touch-down.
    #[test]
    fn the_autopilots_windows_are_in_the_air() {
        let w = windows_in_air(&[(10.0, true), (60.0, false), (62.0, true), (100.0, false)]);
        assert_eq!(
            w,
            vec![(10.0, 15.0), (55.0, 60.0), (62.0, 67.0), (95.0, 100.0)]
        );
        assert_eq!(
            windows_in_air(&[(10.0, true), (13.0, false)]),
            vec![(10.0, 13.0)]
        );
        assert_eq!(windows_in_air(&[(0.0, false)]), vec![(-5.0, 0.0)]);
        assert!(windows_in_air(&[]).is_empty());
    }

    /// One corrupt baro altitude among 100 standing samples would make a climb of over
    /// 0.5 m/s (PX4's `LNDMC_Z_VEL_MAX`) on its own; without it the slope is the ground's 0.
    #[test]
    fn one_corrupt_altitude_does_not_make_a_slope() {
        let mut s: Vec<(f64, f64)> = (0..100)
            .map(|k| (0.05 * k as f64, 0.01 * (k % 3) as f64))
            .collect();
        s[99].1 = 500.0;
        assert!(slope(&s).unwrap() > VERTICAL_SPEED_IN_AIR);
        let kept = inliers(s, 2.0);
        assert_eq!(kept.len(), 99);
        assert!(slope(&kept).unwrap().abs() < 1e-3);
    }

    #[test]
    fn slope_of_a_line() {
        let s: Vec<(f64, f64)> = (0..10).map(|k| (k as f64, 3.0 - 0.7 * k as f64)).collect();
        assert!((slope(&s).unwrap() + 0.7).abs() < 1e-12);
        assert!(slope(&s[..3]).is_none());
    }
}
