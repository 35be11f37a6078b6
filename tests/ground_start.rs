//! Whether a real log starts on the ground ([`altfuse::fusion::ground`]), and the height above
//! take-off of one that does not: the PX4 log that starts in the air against the autopilot's
//! own `−z`; every log that starts on the ground still does; the synthetic survey cut to start
//! mid-flight is detected.
//!
//! The logs are part of the repository: a missing one fails the test that reads it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::fusion::{fuse, FusedTrack, Zero};
use altfuse::logs::{read_logs, select_flight, ColumnMap, FlightLog, InputFile};
use altfuse::params::Params;

const AERO: &str = "px4_aero_rangefinder_esc_status";

fn read(data: &[(String, Vec<u8>)]) -> FlightLog {
    let inputs: Vec<InputFile> = data
        .iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect();
    select_flight(read_logs(&inputs, &ColumnMap::new()).unwrap(), None).unwrap()
}

/// The log of a folder: its binary log where it has one, else its CSV exports.
fn folder_log(name: &str) -> FlightLog {
    let bin = common::log_binaries(name);
    read(&if bin.is_empty() {
        common::log_folder(name)
    } else {
        bin
    })
}

/// `(t, −z)` of the aero log's `vehicle_local_position` export, t in s of its boot clock.
fn aero_minus_z() -> Vec<(f64, f64)> {
    let text = String::from_utf8(common::log_file(
        AERO,
        "esc_status_log_vehicle_local_position_0.csv",
    ))
    .unwrap();
    let cols = common::read_columns(&text);
    cols["timestamp"]
        .iter()
        .zip(&cols["z"])
        .map(|(t, z)| (t * 1e-6, -z))
        .collect()
}

/// h_rel − (−z) at every fused epoch inside the autopilot's samples (linear interpolation).
fn against_minus_z(track: &FusedTrack, log: &FlightLog) -> Vec<f64> {
    let z = aero_minus_z();
    track
        .epochs
        .iter()
        .filter_map(|e| {
            let t = e.t + log.time_origin;
            let k = z.partition_point(|s| s.0 <= t);
            let (a, b) = (z.get(k.checked_sub(1)?)?, z.get(k)?);
            let r = a.1 + (t - a.0) / (b.0 - a.0) * (b.1 - a.1);
            Some(e.h_rel - r)
        })
        .collect()
}

/// The aero log starts 12 m up and climbing. It is detected in the air from the autopilot's
/// own height above its origin; the height above take-off is measured from that origin
/// (`ref_alt`, 419.89 m), so it is the autopilot's `−z`. Before, the first seconds were taken
/// for a take-off and h_rel started at 0 where −z is 12.3 m.
///
/// The bound: PX4 fuses the same baro (EKF2_HGT_MODE = 0) with its own noise (EKF2_BARO_NOISE
/// = 2 m) and the GPS sets its origin, so the two heights share every sensor but differ by the
/// baro's scatter (σ 0.5 m here) and the two filters' different trust in it: a mean within
/// 2 m (one EKF2 baro σ) and an RMS within 3 m, where the take-off assumption was 14 m off at the
/// start.
#[test]
fn the_aero_log_starts_in_the_air_and_its_height_is_the_autopilots_minus_z() {
    for data in [common::log_binaries(AERO), common::log_folder(AERO)] {
        let log = read(&data);
        let track = fuse(&log, &Params::default()).unwrap();
        let start = track.summary.start.clone().unwrap();
        assert!(
            start.starts_with("in the air") && start.contains("height above its origin"),
            "{start}"
        );
        // The .ulg has PX4's land detector, not landed from its first sample (the exports in
        // tests/data leave `vehicle_land_detected` out): it is named first, and agrees.
        if log.states.is_empty() {
            assert!(!start.contains("land detector"), "{start}");
        } else {
            assert!(
                start.contains(
                    "not a take-off: the autopilot's land detector says in the air (vehicle_land_detected at"
                ) && !start.contains("outranks"),
                "{start}"
            );
        }
        let tk = track.summary.takeoff.unwrap();
        assert!(!tk.on_ground);
        assert_eq!(tk.zero, Zero::AutopilotOrigin);
        // ref_alt as logged on every row of vehicle_local_position.
        assert!((tk.h_zero - 419.888_15).abs() < 1e-3, "{}", tk.h_zero);
        let d = against_minus_z(&track, &log);
        assert!(d.len() > 300, "{} epochs compared", d.len());
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        let first = d[0];
        println!(
            "aero: h_rel − (−z): mean {mean:+.2} m, RMS {rms:.2} m, first {first:+.2} m, {} epochs",
            d.len()
        );
        assert!(mean.abs() < 2.0 && rms < 3.0, "mean {mean}, RMS {rms}");
        assert!(first.abs() < 3.0, "first epoch {first} m from −z");
        // Neither the noise nor the accelerometer offset took the in-air window.
        let noise: Vec<&str> = track
            .summary
            .noise
            .iter()
            .map(|n| n.source.as_str())
            .collect();
        assert!(
            noise
                .iter()
                .filter(|s| s.contains("no stationary window"))
                .count()
                == 2,
            "{noise:?}"
        );
        assert!(
            track
                .warnings
                .iter()
                .any(
                    |w| w.contains("starts in the air") && w.contains("accelerometer offset")
                        || w.contains("starts in the air: vertical-acceleration offset")
                ),
            "{:?}",
            track.warnings
        );
        // No ground to measure a ground effect from: the dead zone changes nothing.
        let mut off = Params::default();
        off.fusion.ground_effect_dead_zone = 0.0;
        let without = fuse(&log, &off).unwrap();
        assert_eq!(track.epochs, without.epochs);
    }
}

/// Every other log in tests/data starts on the ground: the ArduPilot copters (log0036, log0039,
/// the forum fmuv5 log), the tlog, the F3A plane, the PX4 CubeOrange, hexa and static RTK logs,
/// and the synthetic survey; the static RTK log (480 s standing) has no lift-off, so its baro
/// never gets the dead zone.
#[test]
fn every_log_that_starts_on_the_ground_is_detected_on_the_ground() {
    let names = common::log_dirs();
    assert!(names.len() >= 10, "{names:?}");
    let mut with_states = 0;
    for name in names.iter().filter(|n| *n != AERO) {
        let log = folder_log(name);
        let track = fuse(&log, &Params::default()).unwrap();
        let start = track.summary.start.clone().unwrap();
        println!("{name}: {start}\n  {}", track.summary.ground_effect);
        assert!(start.starts_with("on the ground"), "{name}: {start}");
        // Where the log has the autopilot's own state (the PX4 CubeOrange's land detector,
        // the ArduPilot logs' EV, the tlog's HEARTBEAT) it is the first evidence named, and
        // the rest agrees with it.
        if !log.states.is_empty() {
            let said = if name.ends_with("_tlog") {
                ": the autopilot is disarmed (HEARTBEAT at"
            } else if name.starts_with("px4_") {
                ": the autopilot's land detector says landed (vehicle_land_detected at"
            } else {
                ": the autopilot's land detector says landed (until in the air at"
            };
            assert!(start.contains(said), "{name}: {start}");
            assert!(!start.contains("outranks"), "{name}: {start}");
            with_states += 1;
        }
        let tk = track.summary.takeoff.unwrap();
        assert!(tk.on_ground && tk.zero == Zero::Takeoff, "{name}");
        assert_eq!(tk.h_zero, tk.plane.altitude, "{name}");
        if name == "px4_rtk_static_baro_toothsmile" {
            assert!(
                track.summary.ground_effect.contains("never applied"),
                "{name}: {}",
                track.summary.ground_effect
            );
        }
    }
    assert_eq!(with_states, 5, "logs with the autopilot's state");
}

/// `log` without its GPS, baro, accelerometer and attitude samples before `t0` (s): the log of
/// the same flight had it started later.
fn starting_at(log: &FlightLog, t0: f64) -> FlightLog {
    let mut c = log.clone();
    let keep = |t: f64| t >= t0;
    for g in &mut c.gps {
        g.samples.retain(|s| keep(s.t));
    }
    for b in &mut c.baro {
        b.samples.retain(|s| keep(s.t));
    }
    for a in &mut c.accel {
        a.samples.retain(|s| keep(s.t));
    }
    if let Some(att) = &mut c.attitude {
        att.samples.retain(|s| keep(s.t));
    }
    c
}

/// The autopilot's own state against the other evidence, on the synthetic survey (which logs
/// none of its own): cut on a leg at 80 m (the baro 80 m above its ground calibration says
/// the air), a land detector that says landed wins, and so does a disarmed heartbeat; the
/// whole log (standing still for 20 s, every other sign says the ground) with a land detector
/// that says in the air is in the air. The land detector wins because it decides from what
/// the log does not give (PX4 `LNDMC_*` and ArduCopter's `land_complete` use the thrust or
/// throttle and the motors, over a trigger time; neither autopilot disarms in flight unless
/// forced): `altfuse::fusion::ground`. The report names the evidence that disagreed.
#[test]
fn the_autopilots_land_detector_outranks_the_other_evidence() {
    use altfuse::logs::{StateChange, VehicleState};
    let log = folder_log("synthetic_survey");
    assert!(log.states.is_empty());
    let t_start = log.baro[0].samples[0].t;
    let cut = |from: f64| starting_at(&log, t_start + from);
    let with = |mut l: FlightLog, state: VehicleState, source: &str| {
        let t = l.baro[0].samples[0].t;
        l.states.push(StateChange {
            t,
            state,
            source: source.into(),
        });
        fuse(&l, &Params::default()).unwrap().summary.start.unwrap()
    };
    let leg = fuse(&cut(150.0), &Params::default()).unwrap();
    assert!(leg.summary.start.unwrap().starts_with("in the air"));
    let start = with(cut(150.0), VehicleState::Landed, "vehicle_land_detected");
    println!("leg, land detector landed: {start}");
    assert!(
        start.starts_with("on the ground")
            && start.contains("land detector says landed")
            && start.contains("outranks the other evidence, which says the air")
            && start.contains("height above its origin"),
        "{start}"
    );
    let start = with(cut(150.0), VehicleState::Disarmed, "HEARTBEAT");
    println!("leg, disarmed: {start}");
    assert!(
        start.starts_with("on the ground") && start.contains("disarmed"),
        "{start}"
    );
    // Armed alone decides nothing: the other evidence does.
    let start = with(cut(150.0), VehicleState::Armed, "HEARTBEAT");
    assert!(
        start.starts_with("in the air") && !start.contains("armed"),
        "{start}"
    );
    let start = with(cut(0.0), VehicleState::InAir, "vehicle_land_detected");
    println!("whole log, land detector in the air: {start}");
    assert!(
        start.starts_with("in the air")
            && start.contains("land detector says in the air")
            && start.contains("outranks the other evidence, which says the ground"),
        "{start}"
    );
}

/// The synthetic survey (20 s on the ground, a 40 s climb to 80 m, legs at 80 m) cut to start
/// in the climb (t = 40 s, climbing at 3.7 m/s) and on a leg (t = 150 s, steady at 80 m) is
/// detected in the air: the first from its vertical speed, the second from the baro altitude
/// 80 m above its ground calibration (ArduPilot `BARO.Alt`, which the cut log keeps). The
/// whole log is detected on the ground.
#[test]
fn the_survey_cut_mid_flight_starts_in_the_air() {
    let log = folder_log("synthetic_survey");
    let whole = fuse(&log, &Params::default()).unwrap();
    assert!(whole.summary.takeoff.unwrap().on_ground);
    let t_start = log.baro[0].samples[0].t;
    for (cut, evidence) in [(40.0, "vertical speed"), (150.0, "height above its origin")] {
        let c = starting_at(&log, t_start + cut);
        let track = fuse(&c, &Params::default()).unwrap();
        let start = track.summary.start.clone().unwrap();
        println!("survey cut at {cut} s: {start}");
        assert!(
            start.starts_with("in the air") && start.contains(evidence),
            "cut at {cut} s: {start}"
        );
        let tk = track.summary.takeoff.unwrap();
        assert!(!tk.on_ground);
        // The survey logs no autopilot estimate: the zero is the log's first position.
        assert_eq!(tk.zero, Zero::LogStart);
    }
}
