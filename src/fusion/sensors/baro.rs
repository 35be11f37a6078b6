//! Barometric height: the primary barometer's pressure turned into an altitude against the
//! take-off plane (eq. 10), `z = (1 + λ̂)h + b + ω₂`, `R = filter.baroVar`; gated, a height that
//! starts and re-initialises the filter (keeping the bias).
//!
//! A log with only a baro altitude (ArduPilot `BARO.Alt` without pressure, a generic table) uses
//! it shifted into the GPS frame over the take-off window ([`TakeoffPlane::baro_altitude`]).
//!
//! Near a lift-off or a touch-down (the autopilot's, from its land detector where the log has
//! it, [`crate::fusion::landed::ground_transitions`]; else those of
//! [`crate::fusion::ground::ground_effect_windows`]) its
//! negative innovations get PX4 EKF2's ground-effect dead zone of `fusion.groundEffectDeadZone`
//! ([`crate::fusion::ground::dead_zone`]): the downwash raises the static pressure, and the baro
//! reads low. Not on an ArduPilot log whose `GND_EFFECT_COMP` is 0: its autopilot applied no
//! dead zone (on log0036, log0039 and the fmuv5 log, the dead zone at the autopilot's own
//! lift-offs and touch-downs moved the RMS against its estimate from 0.54 to 0.82 m and from
//! 0.12 to 1.64 m).

use super::{Event, Prepared, Sensor};
use crate::error::Result;
use crate::fusion::ground::{ground_effect_windows, windows_in_air, GROUND_EFFECT_S};
use crate::fusion::landed::ground_transitions;
use crate::fusion::TakeoffPlane;
use crate::logs::FlightLog;
use crate::model::SensorKind;
use crate::params::Params;

/// ArduCopter's switch of its ground-effect compensation: with it 0 the vehicle's EKF never
/// applies `EK3_GND_EFF_DZ` (`update_ground_effect_detector` clears takeoff and touchdown
/// expected), and neither does the fusion of its log.
const GND_EFFECT_COMP: &str = "GND_EFFECT_COMP";

/// Whether the log is an ArduPilot log whose `GND_EFFECT_COMP` is 0: its autopilot applied no
/// dead zone, so neither does the fusion.
pub(crate) fn ground_effect_comp_off(log: &FlightLog) -> bool {
    log.parameters
        .get(GND_EFFECT_COMP)
        .is_some_and(|v| *v == 0.0)
}

/// The barometric height measurement.
pub(in crate::fusion) struct Baro;

impl Sensor for Baro {
    fn kind(&self) -> SensorKind {
        SensorKind::Baro
    }

    fn expected(&self, log: &FlightLog, _params: &Params) -> usize {
        log.baro.first().map_or(0, |b| b.samples.len())
    }

    fn prepare(&'static self, log: &FlightLog, params: &Params, out: &mut Prepared) -> Result<()> {
        let (Some(b), Some(tk)) = (log.baro.first(), out.takeoff) else {
            return Ok(());
        };
        let id = out.channel(self, &b.name, 0)?;
        if log.baro.len() > 1 {
            out.warnings.push(format!(
                "{} barometers in the log; only the primary one ({}) is fused (one bias state)",
                log.baro.len(),
                b.name
            ));
        }
        if tk.gps_samples == 0 {
            out.warnings.push(
                "no GPS fix in the take-off window: the baro altitude is height above take-off (H_b = 0)"
                    .into(),
            );
        }
        if tk.baro_samples == 0 {
            out.warnings.push(format!(
                "{}: no samples in the take-off window {:.1}–{:.1} s; the barometer is not used",
                b.name, tk.t_start, tk.t_end
            ));
            return Ok(());
        }
        let mut bad = 0usize;
        let first = out.events.len();
        for s in &b.samples {
            match TakeoffPlane::baro_altitude(&tk, s) {
                Some(z) => out.events.push(Event {
                    t: s.t,
                    z,
                    aux: 0.0,
                    var: 0.0,
                    channel: id,
                }),
                None => bad += 1,
            }
        }
        // Ground effect: within seconds of each lift-off and touch-down of a log that starts on
        // the ground (a log that starts in the air has no ground to measure from): the
        // autopilot's own where its land detector is logged, else those the data show.
        let wanted = tk.on_ground && params.fusion.ground_effect_dead_zone > 0.0;
        if wanted && ground_effect_comp_off(log) {
            out.warnings.push(format!(
                "ground effect: no baro dead zone: the log's {GND_EFFECT_COMP} = 0, its autopilot applied none (ArduCopter sets EKF3's takeoff/touchdown expected only with it on), and its estimate, the reference, follows the baro through the propwash"
            ));
        } else if wanted {
            let heights: Vec<(f64, f64)> = out.events[first..]
                .iter()
                .map(|e| (e.t, e.z - tk.plane.altitude))
                .collect();
            let gps: Vec<(f64, f64)> = log
                .gps
                .first()
                .map(|g| {
                    g.samples
                        .iter()
                        .filter(|s| s.fix_ok)
                        .map(|s| (s.t, s.alt))
                        .collect()
                })
                .unwrap_or_default();
            let autopilot = ground_transitions(log);
            let windows = if autopilot.is_empty() {
                ground_effect_windows(&heights, &gps)
            } else {
                out.warnings.push(autopilot_note(log, &autopilot));
                windows_in_air(&autopilot)
            };
            let mut k = 0usize;
            for e in &mut out.events[first..] {
                while k < windows.len() && windows[k].1 < e.t {
                    k += 1;
                }
                if windows.get(k).is_some_and(|w| w.0 <= e.t) {
                    e.aux = 1.0;
                }
            }
            out.ground_effect = windows;
        }
        if bad > 0 {
            out.warnings.push(format!(
                "{}: {bad} samples without a usable pressure/altitude not used",
                b.name
            ));
        }
        out.dropped(id, bad);
        Ok(())
    }

    fn variance(&self, _ev: &Event, _index: usize, params: &Params) -> f64 {
        params.filter.baro_var
    }

    fn gate(&self, params: &Params) -> Option<f64> {
        params.fusion.gate_sigma
    }

    fn height(&self, z: f64, bias: f64, params: &Params) -> Option<f64> {
        Some((z - bias) / (1.0 + params.filter.baro_scale))
    }

    fn dead_zone(&self, ev: &Event, params: &Params) -> Option<f64> {
        let dz = params.fusion.ground_effect_dead_zone;
        (ev.aux > 0.0 && dz > 0.0).then_some(dz)
    }
}

/// The report's note on ground-effect windows from the autopilot's land detector.
fn autopilot_note(log: &FlightLog, transitions: &[(f64, bool)]) -> String {
    let source = log
        .states
        .iter()
        .find(|c| !c.state.is_arming())
        .map_or("", |c| c.source.as_str());
    let times = |up: bool| -> String {
        let t: Vec<String> = transitions
            .iter()
            .filter(|a| a.1 == up)
            .map(|a| format!("{:.1} s", a.0))
            .collect();
        if t.is_empty() {
            "none".into()
        } else {
            t.join(", ")
        }
    };
    format!(
        "ground effect: the baro dead zone applies over the {GROUND_EFFECT_S} s after each of the autopilot's lift-offs ({}) and before each of its touch-downs ({}), from its land detector ({source}), not around those the data show",
        times(true),
        times(false)
    )
}

#[cfg(test)]
mod tests {
    use super::super::Sensor;
    use super::Baro;
    use crate::model::{observation_row, SensorKind, State};
    use crate::params::Params;

    /// The height a baro reading re-initialises the filter with inverts the baro's own
    /// observation row, z = (1 + λ̂)·h + b: for a state [h, 0, 0, b], the reading that row
    /// predicts gives back h, with a bias of either sign and a non-zero scale. (`z + b` in
    /// place of `z − b` puts h off by 2b; the fused logs only show it after a baro reset.)
    #[test]
    fn the_reset_height_inverts_the_observation_row() {
        for (scale, bias) in [(0.0, 7.5), (0.0, -12.0), (0.02, 3.0), (-0.01, -4.0)] {
            let mut p = Params::default();
            p.filter.baro_scale = scale;
            let h = 123.25;
            let z = observation_row(SensorKind::Baro, scale).dot(&State::new(h, 0.0, 0.0, bias));
            let back = Baro.height(z, bias, &p).unwrap();
            assert!(
                (back - h).abs() < 1e-9,
                "scale {scale}, bias {bias}: {back} for {h}"
            );
        }
    }

    /// Baro samples without a usable pressure (none logged, or not positive) are not fused,
    /// counted as dropped, and the report says how many: 3 of 100 here (a baro-only log).
    #[test]
    fn samples_without_a_usable_pressure_are_counted() {
        use crate::logs::{synth, AltFrame, BaroSample};
        let mut log = synth::flight();
        log.baro.push(synth::baro(
            AltFrame::Unknown,
            (0..100)
                .map(|k| BaroSample {
                    t: k as f64 * 0.1,
                    pressure_pa: match k {
                        40 | 41 => None,
                        70 => Some(-5.0),
                        _ => Some(100_000.0),
                    },
                    alt_m: None,
                    temp_c: None,
                })
                .collect(),
        ));
        let track = crate::fusion::fuse(&log, &Params::default()).unwrap();
        let baro = track
            .sensors
            .iter()
            .find(|s| s.kind == SensorKind::Baro)
            .unwrap();
        assert_eq!((baro.measurements, baro.dropped), (97, 3), "{baro:?}");
        assert!(
            track
                .warnings
                .iter()
                .any(|w| w.ends_with(": 3 samples without a usable pressure/altitude not used")),
            "{:?}",
            track.warnings
        );
    }
}
