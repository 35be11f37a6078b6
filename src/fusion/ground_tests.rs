//! The start detection and the baro ground-effect dead zone on synthetic logs with known truth.

use super::*;
use crate::atmosphere::G_N;
use crate::logs::{synth, AccelSample, AltFrame, BaroSample, GpsSample};
use crate::params::HeightRef;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// Ground altitude (m MSL) of the synthetic take-off.
const GROUND: f64 = 300.0;
/// Lift-off time (s): 20 s standing first.
const LIFT_OFF: f64 = 20.0;
/// The climb (m) and its duration (s): a quintic smooth step.
const CLIMB_M: f64 = 20.0;
const CLIMB_S: f64 = 10.0;

/// True altitude and vertical acceleration at `t`: standing, then the smooth climb to
/// `GROUND + CLIMB_M`, held.
fn truth(t: f64) -> (f64, f64) {
    truth_to(CLIMB_M, t)
}

/// [`truth`] with a climb of `climb` m.
fn truth_to(climb: f64, t: f64) -> (f64, f64) {
    let x = ((t - LIFT_OFF) / CLIMB_S).clamp(0.0, 1.0);
    let h = GROUND + climb * x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
    let a = if (0.0..1.0).contains(&x) {
        climb * (60.0 * x - 180.0 * x * x + 120.0 * x * x * x) / (CLIMB_S * CLIMB_S)
    } else {
        0.0
    };
    (h, a)
}

/// A take-off log of `duration` s: GPS 5 Hz (σ 1 m, vAcc 1 m), baro altitude 20 Hz (σ 0.15 m)
/// read `propwash(t)` m low, a level IMU 100 Hz (σ 0.3 m/s²). Fixed seed.
fn take_off(duration: f64, propwash: impl Fn(f64) -> f64) -> FlightLog {
    take_off_to(CLIMB_M, duration, propwash)
}

/// [`take_off`] with a climb of `climb` m.
fn take_off_to(climb: f64, duration: f64, propwash: impl Fn(f64) -> f64) -> FlightLog {
    let truth = |t: f64| truth_to(climb, t);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(13);
    let n1 = Normal::new(0.0, 1.0).unwrap();
    let mut log = synth::flight();
    log.gps.push(synth::gps(
        (0..=(duration * 5.0) as usize)
            .map(|k| {
                let t = k as f64 / 5.0;
                GpsSample {
                    t,
                    alt: truth(t).0 + n1.sample(&mut rng),
                    vacc: Some(1.0),
                    fix_ok: true,
                }
            })
            .collect(),
    ));
    log.baro.push(synth::baro(
        AltFrame::Unknown,
        (0..=(duration * 20.0) as usize)
            .map(|k| {
                let t = k as f64 / 20.0 + 0.01;
                BaroSample {
                    t,
                    pressure_pa: None,
                    alt_m: Some(truth(t).0 - GROUND - propwash(t) + 0.15 * n1.sample(&mut rng)),
                    temp_c: None,
                }
            })
            .collect(),
    ));
    log.accel.push(synth::imu(
        (0..=(duration * 100.0) as usize)
            .map(|k| {
                let t = k as f64 / 100.0 + 0.003;
                AccelSample {
                    t,
                    body: [0.0, 0.0, -(truth(t).1 + 0.3 * n1.sample(&mut rng) + G_N)],
                }
            })
            .collect(),
    ));
    log
}

/// The noise as generated (not estimated), the baro the height reference (GPS height not fused:
/// ArduPilot's default, where the dead zone matters most), the dead zone `dz`.
fn params(dz: f64) -> Params {
    let mut p = Params::default();
    p.fusion.noise_from_log = false;
    p.fusion.height_ref = HeightRef::Baro;
    p.filter.baro_var = 0.15 * 0.15;
    p.filter.accel_var = 0.09;
    p.filter.jerk_psd = 1.0;
    p.fusion.ground_effect_dead_zone = dz;
    p
}

/// The propwash of the test: the baro reads 2 m low over the first 3 s after lift-off.
fn propwash(t: f64) -> f64 {
    if (LIFT_OFF..LIFT_OFF + 3.0).contains(&t) {
        2.0
    } else {
        0.0
    }
}

/// The largest |h_rel − true height above take-off| over `[a, b]` s, with the filtered
/// altitude (the smoother would spread the propwash both ways).
fn worst_error(track: &FusedTrack, a: f64, b: f64) -> f64 {
    track
        .epochs
        .iter()
        .filter(|e| e.t >= a && e.t <= b)
        .map(|e| (e.h - track.summary.takeoff.unwrap().h_zero - (truth(e.t).0 - GROUND)).abs())
        .fold(0.0, f64::max)
}

/// Propwash pushes the baro 2 m down for the first 3 s of the climb. Without the dead zone the
/// baro-referenced height follows it down: the filtered height is more than 1 m below the
/// truth. With PX4's 4 m dead zone those negative innovations are held at zero, so the height
/// comes from the accelerometer's climb: within 0.6 m (the σ of the standing height after 20 s
/// at 20 Hz is a few cm; the accelerometer integrated over 3 s at σ 0.3 m/s², 100 Hz, adds
/// less than 0.1 m; the rest is the first positive innovations' noise), and the report counts
/// the innovations it changed.
#[test]
fn the_dead_zone_holds_the_height_through_propwash_at_take_off() {
    let log = take_off(60.0, propwash);
    let off = fuse(&log, &params(0.0)).unwrap();
    let on = fuse(&log, &params(4.0)).unwrap();
    assert!(
        on.summary.takeoff.unwrap().on_ground,
        "{:?}",
        on.summary.start
    );
    let (a, b) = (LIFT_OFF, LIFT_OFF + 3.0);
    let (e_off, e_on) = (worst_error(&off, a, b), worst_error(&on, a, b));
    println!(
        "worst error over the propwash: {e_off:.3} m without, {e_on:.3} m with the dead zone; {}",
        on.summary.ground_effect
    );
    assert!(e_off > 1.0, "without the dead zone: worst error {e_off} m");
    assert!(
        e_on < 0.6,
        "with the dead zone: worst error {e_on} m (without: {e_off} m)"
    );
    let report = &on.summary.ground_effect;
    assert!(
        report.contains("innovations changed") && !report.contains(": 0 innovations"),
        "{report}"
    );
    assert!(
        off.summary.ground_effect.contains("off"),
        "{}",
        off.summary.ground_effect
    );
}

/// [`take_off`] standing 60 s, with an autopilot reference `POS` in `frame` (origin altitude
/// `origin`) reading `alt` over its first 10 s.
fn with_standing_reference(frame: AltFrame, origin: Option<f64>, alt: f64) -> FlightLog {
    let mut log = take_off(60.0, |_| 0.0);
    let samples = (0..100)
        .map(|k| crate::logs::ReferenceSample {
            t: f64::from(k) * 0.1,
            alt,
        })
        .collect();
    let mut r = synth::reference("POS", frame, samples);
    r.meta.origin_msl = origin;
    log.reference.push(r);
    log
}

/// The autopilot's height in a relative frame with no origin logged is its height above its
/// origin as it stands: 30 m over a still window says the log starts in the air (a steady
/// hover, which the speeds and the acceleration cannot tell from standing); 0.2 m says ground.
#[test]
fn a_relative_autopilot_height_without_an_origin_tells_a_hover_from_standing() {
    let with_reference = |h: f64| with_standing_reference(AltFrame::Relative, None, h);
    let p = params(0.0);
    let hover = super::ground::detect(&with_reference(30.0), &p, 0.0, 10.0);
    assert!(
        !hover.on_ground
            && hover
                .evidence
                .contains("height above its origin is +30.0 m"),
        "{hover:?}"
    );
    let standing = super::ground::detect(&with_reference(0.2), &p, 0.0, 10.0);
    assert!(standing.on_ground, "{standing:?}");
}

/// An autopilot's altitude in MSL with its origin's altitude logged is its height above that
/// origin: 0.2 m above a 300 m origin is standing, 30 m above it is in the air.
#[test]
fn an_autopilot_altitude_with_a_logged_origin_is_measured_from_the_origin() {
    let with_reference = |h: f64| with_standing_reference(AltFrame::Msl, Some(GROUND), GROUND + h);
    let p = params(0.0);
    let standing = super::ground::detect(&with_reference(0.2), &p, 0.0, 10.0);
    assert!(
        standing.on_ground && standing.evidence.contains("height above its origin +0.2 m"),
        "{standing:?}"
    );
    let hover = super::ground::detect(&with_reference(30.0), &p, 0.0, 10.0);
    assert!(
        !hover.on_ground
            && hover
                .evidence
                .contains("height above its origin is +30.0 m"),
        "{hover:?}"
    );
}

/// A log that starts in the air is measured from the autopilot's MSL origin only when its
/// GPS altitude is MSL too: with a GPS in another frame (relative, unknown) the origin and
/// H_b are in different frames, and the log's first position is the zero instead.
#[test]
fn the_autopilots_origin_is_the_zero_only_beside_an_msl_gps() {
    let mut log = with_standing_reference(AltFrame::Msl, Some(GROUND), GROUND + 30.0);
    let p = params(0.0);
    let found = super::takeoff::find(&log, &p).unwrap();
    assert!(!found.plane.on_ground);
    assert_eq!(found.plane.zero, Zero::AutopilotOrigin);
    assert_eq!(found.plane.h_zero, GROUND);
    for frame in [AltFrame::Relative, AltFrame::Unknown] {
        log.gps[0].meta = frame;
        let found = super::takeoff::find(&log, &p).unwrap();
        assert!(!found.plane.on_ground);
        assert_eq!(found.plane.zero, Zero::LogStart, "GPS in {frame:?}");
        assert_eq!(found.plane.h_zero, found.plane.plane.altitude);
    }
}

/// Without a baro, the vertical speed comes from the GPS: a climb at 3 m/s over the window
/// (beyond its 1 m/s) says the air, though the level accelerometer says nothing moves.
#[test]
fn without_a_baro_the_gps_climb_says_the_air() {
    let mut log = take_off(60.0, |_| 0.0);
    log.baro.clear();
    for s in &mut log.gps[0].samples {
        s.alt = GROUND + 3.0 * s.t + 0.3 * (s.t * 7.0).sin();
    }
    let start = super::ground::detect(&log, &params(0.0), 0.0, 10.0);
    assert!(
        !start.on_ground && start.evidence.contains("m/s (GPS,"),
        "{start:?}"
    );
    // With the GPS standing, the same log says the ground.
    for s in &mut log.gps[0].samples {
        s.alt = GROUND + 0.3 * (s.t * 7.0).sin();
    }
    let start = super::ground::detect(&log, &params(0.0), 0.0, 10.0);
    assert!(start.on_ground, "{start:?}");
}

/// With neither baro nor GPS the accelerometer alone tells: standing, its mean vertical
/// acceleration over the window is the ground's evidence; at a steady 2 m/s² up (beyond
/// ArduCopter's 1 m/s²) the same log says the air.
#[test]
fn without_baro_and_gps_the_accelerometer_tells_the_air() {
    let mut log = take_off(60.0, |_| 0.0);
    log.baro.clear();
    log.gps.clear();
    let start = super::ground::detect(&log, &params(0.0), 0.0, 10.0);
    assert!(
        start.on_ground && start.evidence.contains("mean vertical acceleration"),
        "{start:?}"
    );
    for s in &mut log.accel[0].samples {
        s.body[2] = -(2.0 + G_N);
    }
    let start = super::ground::detect(&log, &params(0.0), 0.0, 10.0);
    assert!(
        !start.on_ground
            && start
                .evidence
                .contains("mean vertical acceleration +2.00 m/s²"),
        "{start:?}"
    );
}

/// A log that starts in the air has no take-off window for the accelerometer's offset: the
/// whole log's mean vertical acceleration stands in for it (the vehicle hovers at the start and
/// at the end, so its mean acceleration is nil), with the attitude to take it from and within
/// a calibrated IMU's 0.4 m/s². An IMU reading 0.2 m/s² high gets about +0.2 removed; without
/// the attitude, none.
#[test]
fn in_the_air_the_accelerometer_offset_is_the_whole_logs_mean() {
    let mut log = take_off(60.0, |_| 0.0);
    for s in &mut log.accel[0].samples {
        s.body[2] -= 0.2;
    }
    log.reference.push(synth::reference(
        "POS",
        AltFrame::Relative,
        (0..600)
            .map(|k| crate::logs::ReferenceSample {
                t: f64::from(k) * 0.1,
                alt: 30.0,
            })
            .collect(),
    ));
    let offset = |log: &FlightLog| -> String {
        let track = fuse(log, &params(0.0)).unwrap();
        assert!(
            !track.summary.takeoff.unwrap().on_ground,
            "{:?}",
            track.summary.start
        );
        track
            .warnings
            .iter()
            .find(|w| w.contains("starts in the air") && w.contains("offset"))
            .cloned()
            .unwrap_or_default()
    };
    let without = offset(&log);
    assert!(without.contains("none removed"), "{without}");
    log.attitude = Some(crate::logs::AttitudeStream {
        name: "ATT".into(),
        sources: Vec::new(),
        meta: (),
        samples: (0..600)
            .map(|k| crate::logs::AttitudeSample {
                t: f64::from(k) * 0.1,
                roll: 0.0,
                pitch: 0.0,
            })
            .collect(),
    });
    let with = offset(&log);
    let m: f64 = with
        .split("offset ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN);
    assert!(
        with.contains("removed (no take-off window)") && (m - 0.2).abs() < 0.03,
        "{with}"
    );
}

/// Propwash deeper than the dead zone: the baro reads 6 m low, PX4's 4 m dead zone takes 4 m
/// off each of those innovations, and the 2 m left still pull the height down, as a 2 m dip
/// does with no dead zone: the filtered height is below the truth over the dip (by more than a
/// quarter of a metre on average), never above it by more than the noise.
#[test]
fn propwash_beyond_the_dead_zone_still_pulls_the_height_down() {
    let deep = |t: f64| 3.0 * propwash(t);
    let on = fuse(&take_off(60.0, deep), &params(4.0)).unwrap();
    let (a, b) = (LIFT_OFF + 0.5, LIFT_OFF + 3.0);
    let h0 = on.summary.takeoff.unwrap().h_zero;
    let errors: Vec<f64> = on
        .epochs
        .iter()
        .filter(|e| e.t >= a && e.t <= b)
        .map(|e| e.h - h0 - (truth(e.t).0 - GROUND))
        .collect();
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let highest = errors.iter().copied().fold(f64::MIN, f64::max);
    println!("6 m of propwash, 4 m dead zone: mean error {mean:.3} m, highest {highest:.3} m");
    assert!(
        mean < -0.25 && highest < 0.3,
        "mean {mean} m, highest {highest} m"
    );
}

/// The same log without propwash, cut to start at 40 s: a flight segment holding 20 m, above
/// the zone, with no lift-off or touch-down in it. (With no autopilot in the log, a steady hover
/// cannot be told from standing: it is taken as on the ground, with its plane at 20 m.) The dead
/// zone changes nothing at all: the output is bit-identical with and without it.
#[test]
fn a_flight_segment_above_the_zone_is_bit_identical_with_and_without_the_dead_zone() {
    let log = take_off(90.0, |_| 0.0);
    // From 40 s on the vehicle holds 20 m: no lift-off, no touch-down in the log.
    let mut cut = log.clone();
    cut.gps[0].samples.retain(|s| s.t >= 40.0);
    cut.baro[0].samples.retain(|s| s.t >= 40.0);
    cut.accel[0].samples.retain(|s| s.t >= 40.0);
    let on = fuse(&cut, &params(4.0)).unwrap();
    let off = fuse(&cut, &params(0.0)).unwrap();
    assert_eq!(on.epochs, off.epochs);
    assert_eq!(on.innovations, off.innovations);
    assert!(
        on.summary.ground_effect.contains("never applied")
            || on.summary.ground_effect.starts_with("none"),
        "{}",
        on.summary.ground_effect
    );
}

/// The dead zone is for the seconds around a lift-off or touch-down only: a baro that reads
/// 2 m low for 3 s while the vehicle stands, 11 s before its lift-off (outside the window of
/// [`ground::GROUND_EFFECT_S`] = 5 s around it), pulls the height down as it does without the
/// dead zone. The filter is causal, so up to the window every filtered height and innovation is
/// the same with the dead zone as without it, and inside the window the dead zone acts.
#[test]
fn the_dead_zone_leaves_a_standing_baro_dip_before_the_take_off_window_alone() {
    let dip = |t: f64| {
        if (6.0..9.0).contains(&t) {
            2.0
        } else {
            0.0
        }
    };
    let log = take_off(60.0, |t| dip(t) + propwash(t));
    let on = fuse(&log, &params(4.0)).unwrap();
    let off = fuse(&log, &params(0.0)).unwrap();
    let before = LIFT_OFF - ground::GROUND_EFFECT_S - 1.0;
    // (t, filtered h) of the epochs and (t, y) of the innovations before the window.
    type Early = (Vec<(f64, f64)>, Vec<(f64, f64)>);
    let early = |track: &FusedTrack| -> Early {
        (
            track
                .epochs
                .iter()
                .filter(|e| e.t < before)
                .map(|e| (e.t, e.h))
                .collect(),
            track
                .innovations
                .iter()
                .filter(|r| r.t < before)
                .map(|r| (r.t, r.y))
                .collect(),
        )
    };
    let (on_early, off_early) = (early(&on), early(&off));
    assert!(
        on_early.0.len() > 600 && on_early.1.len() > 600,
        "{} epochs, {} innovations",
        on_early.0.len(),
        on_early.1.len()
    );
    assert_eq!(on_early, off_early);
    // The dip is followed: the filtered height goes more than 1 m below the standing height.
    let h0 = on.summary.takeoff.unwrap().h_zero;
    let lowest = on
        .epochs
        .iter()
        .filter(|e| (6.0..9.0).contains(&e.t))
        .map(|e| e.h - h0)
        .fold(f64::INFINITY, f64::min);
    assert!(lowest < -1.0, "lowest height in the dip {lowest} m");
    // The propwash after lift-off is still held off.
    let (e_on, e_off) = (
        worst_error(&on, LIFT_OFF, LIFT_OFF + 3.0),
        worst_error(&off, LIFT_OFF, LIFT_OFF + 3.0),
    );
    assert!(
        e_on < 0.6 && e_off > 1.0,
        "{e_on} m with, {e_off} m without"
    );
}

/// The climb cut to start at 24 s (in the middle of it, 8 m up and climbing at 3.5 m/s): in the
/// air, from the vertical speed; the same log from its start: on the ground.
#[test]
fn a_log_cut_mid_climb_starts_in_the_air_and_from_its_start_on_the_ground() {
    let log = take_off(60.0, |_| 0.0);
    let whole = fuse(&log, &params(4.0)).unwrap();
    let tk = whole.summary.takeoff.unwrap();
    assert!(tk.on_ground && tk.zero == Zero::Takeoff);
    let start = whole.summary.start.clone().unwrap();
    assert!(start.starts_with("on the ground"), "{start}");
    let mut cut = log.clone();
    cut.gps[0].samples.retain(|s| s.t >= 24.0);
    cut.baro[0].samples.retain(|s| s.t >= 24.0);
    cut.accel[0].samples.retain(|s| s.t >= 24.0);
    let track = fuse(&cut, &params(4.0)).unwrap();
    let tk = track.summary.takeoff.unwrap();
    let start = track.summary.start.clone().unwrap();
    assert!(!tk.on_ground, "{start}");
    assert!(
        start.contains("in the air") && start.contains("vertical speed"),
        "{start}"
    );
    // No origin in this log: the zero is its first position, and the report says so.
    assert_eq!(tk.zero, Zero::LogStart);
    assert!(
        track.warnings.iter().any(|w| w.contains("first position")),
        "{:?}",
        track.warnings
    );
}

/// A hop to 1.5 m, below the 2 m the data's lift-off detection needs ([`AIRBORNE_M`]), with
/// the same 2 m of propwash over its first 3 s: from the data alone no lift-off is seen and
/// the baro drags the height down by more than 1 m. With the autopilot's NOT_LANDED logged
/// at the lift-off (ArduPilot `EV` 28 at 20 s), the dead zone applies over 20–25 s (the 5 s
/// in the air after it, as PX4 EKF2 applies it only in the air) and keeps most of the 2 m
/// propwash out: the worst error is under half of it (the filter sees only the positive
/// innovations' noise from the lift-off on; the climb's test above also had the seconds before
/// its crossing).
#[test]
fn the_autopilots_lift_off_places_the_dead_zone_where_the_data_sees_none() {
    use crate::logs::{StateChange, VehicleState};
    let hop = 1.5;
    let mut log = take_off_to(hop, 60.0, propwash);
    let data_only = fuse(&log, &params(4.0)).unwrap();
    assert!(
        data_only.summary.ground_effect.contains("never applied"),
        "{}",
        data_only.summary.ground_effect
    );
    log.states = vec![
        StateChange {
            t: LIFT_OFF - 1.0,
            state: VehicleState::Armed,
            source: "EV".into(),
        },
        StateChange {
            t: LIFT_OFF,
            state: VehicleState::InAir,
            source: "EV".into(),
        },
    ];
    let with_states = fuse(&log, &params(4.0)).unwrap();
    let report = &with_states.summary.ground_effect;
    assert!(
        report.contains("(20.0–25.0 s)") && !report.contains(": 0 innovations"),
        "{report}"
    );
    assert!(
        with_states
            .warnings
            .iter()
            .any(|w| w.contains("autopilot's lift-offs (20.0 s)")),
        "{:?}",
        with_states.warnings
    );
    let err = |track: &FusedTrack| {
        track
            .epochs
            .iter()
            .filter(|e| e.t >= LIFT_OFF && e.t <= LIFT_OFF + 3.0)
            .map(|e| {
                (e.h - track.summary.takeoff.unwrap().h_zero - (truth_to(hop, e.t).0 - GROUND))
                    .abs()
            })
            .fold(0.0, f64::max)
    };
    // ArduCopter with its ground-effect compensation off: no dead zone, as its EKF.
    let mut comp_off = log.clone();
    comp_off.parameters.insert("GND_EFFECT_COMP".into(), 0.0);
    let off = fuse(&comp_off, &params(4.0)).unwrap();
    assert!(
        off.summary.ground_effect.contains("GND_EFFECT_COMP = 0")
            && off
                .warnings
                .iter()
                .any(|w| w.contains("GND_EFFECT_COMP = 0")),
        "{} {:?}",
        off.summary.ground_effect,
        off.warnings
    );
    let (e_data, e_states) = (err(&data_only), err(&with_states));
    assert!(e_data > 1.5, "from the data alone: worst error {e_data} m");
    assert!(
        e_states < 1.0,
        "at the autopilot's lift-off: worst error {e_states} m (data alone {e_data} m)"
    );
}
