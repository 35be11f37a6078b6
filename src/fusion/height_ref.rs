//! The height reference, as the autopilots choose it (`fusion.heightRef`).
//!
//! | reference | what is fused | autopilot setting |
//! |---|---|---|
//! | `baro` | the barometer; GPS height is not fused (it still sets H_b, the take-off plane's MSL height) | ArduPilot `EK3_SRC1_POSZ = 1`, `EK2_ALT_SOURCE = 0`; PX4 `EKF2_HGT_REF = 0`, `EKF2_HGT_MODE = 0` |
//! | `gnss` | GPS height and the barometer, whose bias is estimated | ArduPilot `EK3_SRC1_POSZ = 3`, `EK2_ALT_SOURCE = 2`; PX4 `EKF2_HGT_REF = 1`, `EKF2_HGT_MODE = 1` |
//! | `range` | the downward rangefinder over flat ground at the take-off plane (`H_b + d·cos φ·cos θ`); GPS height is not fused, the baro bias is estimated; refused for a log without a downward rangefinder | ArduPilot `EK3_SRC1_POSZ = 2`, `EK2_ALT_SOURCE = 1`; PX4 `EKF2_HGT_REF = 2`, `EKF2_HGT_MODE = 2` |
//!
//! `auto` reads the log's own parameters: ArduPilot's `AHRS_EKF_TYPE` says which EKF flew
//! (3: `EK3_SRC1_POSZ`, else `EK3_ALT_SOURCE`; 2: `EK2_ALT_SOURCE`), PX4's `EKF2_HGT_REF`
//! (1.14 and later) or `EKF2_HGT_MODE` (earlier). A log without them (every CSV export) takes
//! `baro`, both autopilots' long-standing default, and says so. A log without a barometer takes
//! `gnss`, one without GPS `baro`.

use crate::error::{Error, Result};
use crate::logs::FlightLog;
use crate::params::HeightRef;

/// The reference a parameter value names: `(parameter, baro value, gnss value, range value)`.
type Mapping = (&'static str, f64, f64, f64);

/// ArduPilot EKF3 (`EK3_SRC1_POSZ`: 1 baro, 2 range, 3 GPS), EKF3 before 4.1
/// (`EK3_ALT_SOURCE`) and EKF2 (`EK2_ALT_SOURCE`: 0 baro, 1 range, 2 GPS), PX4 (`EKF2_HGT_REF`,
/// `EKF2_HGT_MODE`: 0 baro, 1 GNSS, 2 range).
const EK3_SRC: Mapping = ("EK3_SRC1_POSZ", 1.0, 3.0, 2.0);
const EK3_ALT: Mapping = ("EK3_ALT_SOURCE", 0.0, 2.0, 1.0);
const EK2_ALT: Mapping = ("EK2_ALT_SOURCE", 0.0, 2.0, 1.0);
const PX4_REF: Mapping = ("EKF2_HGT_REF", 0.0, 1.0, 2.0);
const PX4_MODE: Mapping = ("EKF2_HGT_MODE", 0.0, 1.0, 2.0);

/// Whether `log` has a rangefinder with a downward sample.
fn has_range(log: &FlightLog) -> bool {
    log.ranges
        .iter()
        .any(|r| r.samples.iter().any(|s| s.downward()))
}

/// The reference to fuse with, never `Auto`, and a line saying why; `Range` for a log without
/// a downward rangefinder is an error.
pub(super) fn resolve(log: &FlightLog, wanted: HeightRef) -> Result<(HeightRef, String)> {
    let (has_baro, has_gps) = (!log.baro.is_empty(), !log.gps.is_empty());
    let (r, why) = match wanted {
        HeightRef::Range if !has_range(log) => {
            return Err(Error::param(
                "fusion.heightRef",
                "range",
                "needs a downward-facing rangefinder (RFND, distance_sensor, DISTANCE_SENSOR), which the log does not have; use baro, gnss or auto",
            ))
        }
        HeightRef::Range | HeightRef::Baro | HeightRef::Gnss => (wanted, "asked for".to_owned()),
        HeightRef::Auto => from_parameters(log),
    };
    Ok(match r {
        HeightRef::Baro if !has_baro && has_gps => (
            HeightRef::Gnss,
            format!("gnss: {} ({why}), but the log has no barometer", r.name()),
        ),
        HeightRef::Gnss if !has_gps && has_baro => (
            HeightRef::Baro,
            format!("baro: {} ({why}), but the log has no GPS", r.name()),
        ),
        _ => (r, format!("{}: {why}", r.name())),
    })
}

/// `auto`: the reference the log's parameters name, and why.
fn from_parameters(log: &FlightLog) -> (HeightRef, String) {
    let p = &log.parameters;
    let ekf = p.get("AHRS_EKF_TYPE").copied();
    let order: &[Mapping] = match ekf {
        Some(2.0) => &[EK2_ALT, EK3_SRC, EK3_ALT, PX4_REF, PX4_MODE],
        _ => &[EK3_SRC, EK3_ALT, EK2_ALT, PX4_REF, PX4_MODE],
    };
    for &(name, baro, gnss, range) in order {
        let Some(&v) = p.get(name) else {
            continue;
        };
        let said = format!("the log's {name} = {v}");
        return if v == baro {
            (HeightRef::Baro, said)
        } else if v == gnss {
            (HeightRef::Gnss, said)
        } else if v == range && has_range(log) {
            (HeightRef::Range, said)
        } else if v == range {
            (
                HeightRef::Baro,
                format!(
                    "{said} names the rangefinder, but the log has no downward rangefinder: baro assumed"
                ),
            )
        } else {
            (
                HeightRef::Baro,
                format!("{said} names a source altfuse does not fuse: baro assumed"),
            )
        };
    }
    let why = if p.is_empty() {
        "assumed: the log carries no parameters (a CSV export); the barometer is the default of both autopilots (pass --height-ref gnss for a log whose autopilot used GNSS)"
    } else {
        "assumed: the log's parameters name no height source (EK3_SRC1_POSZ, EK2_ALT_SOURCE, EKF2_HGT_REF, EKF2_HGT_MODE)"
    };
    (HeightRef::Baro, why.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::{synth, AltFrame, RangeSample, RangeStream};

    fn log_with(params: &[(&str, f64)]) -> FlightLog {
        let mut log = synth::flight();
        log.gps.push(synth::gps(Vec::new()));
        log.baro.push(synth::baro(AltFrame::Unknown, Vec::new()));
        log.parameters = params.iter().map(|(k, v)| ((*k).to_owned(), *v)).collect();
        log
    }

    /// `auto` on a log with a barometer and no GPS: whatever the parameters name, the baro is
    /// the only height there is, so `gnss` (PX4 `EKF2_HGT_REF = 1`, ArduPilot
    /// `EK3_SRC1_POSZ = 3`) falls back to `baro` and the reason names the missing GPS; the
    /// mirror case (GPS, no baro, `baro` named) picks `gnss`. Asked for explicitly, `gnss`
    /// falls back the same way.
    #[test]
    fn auto_without_a_gps_takes_the_baro_and_says_why() {
        for params in [
            &[("EKF2_HGT_REF", 1.0)][..],
            &[("EK3_SRC1_POSZ", 3.0)],
            &[("AHRS_EKF_TYPE", 2.0), ("EK2_ALT_SOURCE", 2.0)],
        ] {
            let mut log = log_with(params);
            log.gps.clear();
            let (got, why) = resolve(&log, HeightRef::Auto).unwrap();
            assert_eq!(got, HeightRef::Baro, "{params:?}: {why}");
            assert!(why.starts_with("baro: "), "{why}");
            assert!(why.contains("no GPS"), "{why}");
            // The parameter that named gnss is still quoted.
            assert!(why.contains(params[params.len() - 1].0), "{why}");
            let (got, why) = resolve(&log, HeightRef::Gnss).unwrap();
            assert_eq!(got, HeightRef::Baro, "{why}");
            assert_eq!(why, "baro: gnss (asked for), but the log has no GPS");
        }
        // Without parameters, a baro-only log: baro, assumed (no fallback line).
        let mut log = log_with(&[]);
        log.gps.clear();
        let (got, why) = resolve(&log, HeightRef::Auto).unwrap();
        assert_eq!(got, HeightRef::Baro);
        assert!(why.contains("assumed") && !why.contains("no GPS"), "{why}");
        // GPS and no baro, the parameters naming the baro: gnss.
        let mut log = log_with(&[("EK3_SRC1_POSZ", 1.0)]);
        log.baro.clear();
        let (got, why) = resolve(&log, HeightRef::Auto).unwrap();
        assert_eq!(got, HeightRef::Gnss, "{why}");
        assert!(why.contains("no barometer"), "{why}");
    }

    #[test]
    fn auto_follows_the_autopilots_parameters() {
        let cases: [(&[(&str, f64)], HeightRef); 7] = [
            (&[("EK3_SRC1_POSZ", 1.0)], HeightRef::Baro),
            (&[("EK3_SRC1_POSZ", 3.0)], HeightRef::Gnss),
            (
                &[
                    ("AHRS_EKF_TYPE", 2.0),
                    ("EK2_ALT_SOURCE", 2.0),
                    ("EK3_SRC1_POSZ", 1.0),
                ],
                HeightRef::Gnss,
            ),
            (
                &[
                    ("AHRS_EKF_TYPE", 3.0),
                    ("EK2_ALT_SOURCE", 2.0),
                    ("EK3_SRC1_POSZ", 1.0),
                ],
                HeightRef::Baro,
            ),
            (&[("EKF2_HGT_REF", 1.0)], HeightRef::Gnss),
            (&[("EKF2_HGT_MODE", 0.0)], HeightRef::Baro),
            (&[], HeightRef::Baro),
        ];
        for (params, want) in cases {
            let (got, why) = resolve(&log_with(params), HeightRef::Auto).unwrap();
            assert_eq!(got, want, "{params:?}: {why}");
        }
        let (_, why) = resolve(&log_with(&[]), HeightRef::Auto).unwrap();
        assert!(why.contains("assumed"), "{why}");
        // The parameters name the rangefinder but the log has none: auto falls back to the
        // baro, saying so; asked for, it is refused.
        let (got, why) = resolve(&log_with(&[("EK2_ALT_SOURCE", 1.0)]), HeightRef::Auto).unwrap();
        assert_eq!(got, HeightRef::Baro);
        assert!(why.contains("rangefinder"), "{why}");
        let e = resolve(&log_with(&[]), HeightRef::Range).unwrap_err();
        assert!(e.to_string().contains("fusion.heightRef"), "{e}");
        // With a downward rangefinder, each autopilot's "range" value picks it.
        for params in [
            &[("EK3_SRC1_POSZ", 2.0)][..],
            &[("AHRS_EKF_TYPE", 2.0), ("EK2_ALT_SOURCE", 1.0)],
            &[("EKF2_HGT_REF", 2.0)],
            &[("EKF2_HGT_MODE", 2.0)],
        ] {
            let mut log = log_with(params);
            log.ranges.push(RangeStream {
                name: "distance_sensor_0".into(),
                sources: Vec::new(),
                meta: (),
                samples: vec![RangeSample {
                    t: 0.0,
                    distance: 3.0,
                    min: None,
                    max: None,
                    quality: None,
                    orientation: Some(25),
                    status: None,
                }],
            });
            let (got, why) = resolve(&log, HeightRef::Auto).unwrap();
            assert_eq!(got, HeightRef::Range, "{params:?}: {why}");
            assert_eq!(resolve(&log, HeightRef::Range).unwrap().0, HeightRef::Range);
        }
    }
}
