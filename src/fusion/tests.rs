//! The log fusion on synthetic logs with known truth.

use super::pass::filter_pass;
use super::sensors::prepare;
use super::*;
use crate::atmosphere::{ReferencePlane, G_N};
use crate::estimator::Epochs;
use crate::export::write_fused_csv;
use crate::logs::{synth, AltFrame};
use crate::logs::{AccelSample, AttitudeSample, AttitudeStream, BaroSample, GpsSample};
use crate::model::NX;
use crate::textbook::{self, Gaussian};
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
    let mut log = synth::flight();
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
    log.gps.push(synth::gps(gps));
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
        // Not `Relative`: a relative baro altitude of +7 m at the start would say the
        // vehicle is 7 m above its ground calibration, in the air (`fusion::ground`).
        log.baro.push(synth::baro(AltFrame::Unknown, baro));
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
    log.accel.push(synth::imu(acc));
    log
}

/// The synthetic logs' parameters, used as given (not estimated from the log), GPS and baro
/// both fused (`gnss`).
fn log_params() -> Params {
    let mut p = Params::default();
    p.fusion.noise_from_log = false;
    p.fusion.height_ref = crate::params::HeightRef::Gnss;
    p.filter.baro_var = 0.09;
    p.filter.jerk_psd = 1e-3;
    p
}

fn errors(track: &FusedTrack, from: f64) -> (f64, f64, f64) {
    let (mut sf, mut ss, mut worst, mut n) = (0.0, 0.0, 0.0f64, 0.0);
    for e in track.epochs.iter().filter(|e| e.t >= from) {
        let h = truth(e.t).0;
        let hs = e.h_best;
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
    let dropped = acc.unwrap().dropped;
    assert!(dropped >= 5);
    // The user is told, with the count; a log without a spike says nothing of it.
    let said = |t: &FusedTrack| {
        t.warnings
            .iter()
            .any(|w| w.contains("samples with |a_up| >"))
    };
    assert!(
        track
            .warnings
            .iter()
            .any(|w| w.contains(&format!("{dropped} samples with |a_up| >"))),
        "{:?}",
        track.warnings
    );
    assert!(!said(
        &fuse(&synthetic(120.0, glitch, true), &log_params()).unwrap()
    ));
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
    assert!((before.h_best - truth(before.t).0).abs() < 3.0);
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
    let mut log = synth::flight();
    let h = |t: f64| {
        if t < 8.0 {
            300.0
        } else {
            300.0 + 5.0 * (t - 8.0)
        }
    };
    log.gps.push(synth::gps(
        (0..100)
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
    ));
    log.baro.push(synth::baro(
        AltFrame::Unknown,
        (0..200)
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
    ));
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
        meta: (),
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
fn the_fused_smoothed_track_equals_the_textbook_rts_over_its_epochs() {
    let log = synthetic(20.0, |_| 0.0, true);
    let p = log_params();
    let prep = prepare(&log, &p).unwrap();
    let pass = filter_pass(&prep, &p, None, true).unwrap();
    let model = p.process_model().unwrap();
    let kept = &pass.epochs;
    let posts: Vec<Gaussian<NX>> = (0..kept.len())
        .map(|k| {
            let e = kept.posterior(k);
            Gaussian { x: e.x, p: e.p }
        })
        .collect();
    let dt = |k: usize| kept.step(k).1;
    let priors: Vec<Gaussian<NX>> = (0..posts.len())
        .map(|k| {
            if k == 0 {
                return posts[0];
            }
            let mut g = posts[k - 1];
            g.predict(&model.f(dt(k)), &model.q(dt(k)));
            g
        })
        .collect();
    let oracle = textbook::rts_smooth(&priors, &posts, |k| model.f(dt(k)));
    let track = fuse(&log, &p).unwrap();
    assert_eq!(track.epochs.len(), oracle.len());
    assert!(
        track.summary.resets == 0,
        "a reset would split the smoothing"
    );
    assert!(track.smoothed);
    for (a, b) in track.epochs.iter().zip(&oracle) {
        assert_relative_eq!(a.h_best, b.x[0], max_relative = 1e-9);
        assert_relative_eq!(a.p_hh_best, b.p[(0, 0)], max_relative = 1e-6);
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

#[test]
fn a_fused_row_is_nine_numbers_and_the_optional_columns_are_the_tracks() {
    // The page's memory budget for a one-hour log (360 000 rows): the row holds the filtered
    // state, P₀₀, the best altitude, its variance and the height above take-off, nothing
    // optional (the pass keeps three entries of P in the last three while it runs).
    assert_eq!(std::mem::size_of::<FusedEpoch>(), 9 * 8);
    let log = synthetic(20.0, |t| 3.0 * t, true);
    let track = fuse(&log, &log_params()).unwrap();
    assert!(track.smoothed && !track.epochs.is_empty());
    assert!(track.h_ref.is_empty() && track.above_ground.is_empty());
    let mut p = log_params();
    p.fusion.smooth = false;
    let filtered = fuse(&log, &p).unwrap();
    assert!(!filtered.smoothed);
    for e in &filtered.epochs {
        assert_eq!((e.h_best, e.p_hh_best), (e.h, e.p_hh), "at {}", e.t);
    }
    // Smoothing changes the best altitude somewhere (it is not the filtered one relabelled).
    assert!(track
        .epochs
        .iter()
        .zip(&filtered.epochs)
        .any(|(s, f)| (s.h_best - f.h).abs() > 1e-6));
}

/// A replayed rejection is undone (the noise fit replays one pass's decisions with other
/// parameters): the pass that replays "reject" for every accelerometer measurement, which its
/// own gate accepts, scores as the pass over the log without them.
#[test]
fn a_replayed_rejection_undoes_the_update() {
    use super::pass::Decision;
    let log = synthetic(20.0, |t| 3.0 * t, true);
    let p = log_params();
    let prep = prepare(&log, &p).unwrap();
    let is_accel = |prep: &super::sensors::Prepared, e: &super::sensors::Event| {
        prep.channels[usize::from(e.channel)].sensor.kind() == SensorKind::Accel
    };
    let own = filter_pass(&prep, &p, None, false).unwrap();
    let replay: Vec<Decision> = own
        .decisions
        .iter()
        .zip(&prep.events)
        .map(|(&d, e)| match d {
            Decision::Accept if is_accel(&prep, e) => Decision::Reject,
            d => d,
        })
        .collect();
    assert!(replay.iter().zip(&own.decisions).any(|(a, b)| a != b));
    let replayed = filter_pass(&prep, &p, Some(&replay), false).unwrap();
    let mut without = prepare(&log, &p).unwrap();
    let kept: Vec<_> = without
        .events
        .iter()
        .filter(|e| !is_accel(&without, e))
        .copied()
        .collect();
    without.events = kept;
    let alone = filter_pass(&without, &p, None, false).unwrap();
    let (a, b) = (replayed.log_likelihood, alone.log_likelihood);
    assert!((a - b).abs() <= 1e-9 * b.abs(), "{a} against {b}");
}

#[test]
fn the_fusions_pass_writes_the_innovations_where_the_measurements_were() {
    // The memory of a one-hour log: the records take the measurements' allocation instead of
    // a second one beside it. And the pass is the borrowing pass's, record for record.
    assert_eq!(
        std::mem::size_of::<InnovationRecord>(),
        std::mem::size_of::<super::sensors::Event>()
    );
    let log = synthetic(20.0, |t| 3.0 * t, true);
    let p = log_params();
    let mut prep = prepare(&log, &p).unwrap();
    let borrowed = filter_pass(&prep, &p, None, true).unwrap();
    let (at, room) = (prep.events.as_ptr() as usize, prep.events.capacity());
    let n = prep.events.len();
    let pass = super::pass::consuming_pass(&mut prep, &p).unwrap();
    assert!(prep.events.is_empty());
    assert_eq!(pass.innovations.as_ptr() as usize, at);
    assert_eq!(pass.innovations.capacity(), room);
    let skipped: usize = pass.skipped.iter().sum();
    assert_eq!(pass.innovations.len() + skipped, n);
    assert_eq!(pass.innovations, borrowed.innovations);
    assert_eq!(pass.decisions, borrowed.decisions);
    assert_eq!(
        pass.log_likelihood.to_bits(),
        borrowed.log_likelihood.to_bits()
    );
    assert_eq!(pass.epochs.len(), borrowed.epochs.len());
}

#[test]
fn a_height_sensor_with_correlated_innovations_is_a_warning_and_only_then() {
    let sensor = |name: &str, kind: SensorKind, lag: Option<f64>, n: usize| SensorSummary {
        measurements: n,
        accepted: n,
        mean_nis: 1.0,
        innovation_lag1: lag,
        ..SensorSummary::new(name, kind)
    };
    let warned = |s: Vec<SensorSummary>| correlated_innovations(&s);
    // Above 0.5 and beyond chance (4/√100 = 0.4): warned, naming the sensor and its value.
    let w = warned(vec![sensor("GPS", SensorKind::Gps, Some(0.9), 100)]);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("GPS: ") && w[0].contains("0.90 over 100"),
        "{w:?}"
    );
    for kind in [SensorKind::Baro, SensorKind::Range] {
        assert_eq!(warned(vec![sensor("H", kind, Some(0.6), 100)]).len(), 1);
    }
    // Below the threshold; within chance (4/√30 = 0.73 > 0.6); not a height sensor; no value.
    assert!(warned(vec![sensor("GPS", SensorKind::Gps, Some(0.45), 10_000)]).is_empty());
    assert!(warned(vec![sensor("GPS", SensorKind::Gps, Some(0.6), 30)]).is_empty());
    assert!(warned(vec![sensor("IMU", SensorKind::Accel, Some(0.95), 10_000)]).is_empty());
    assert!(warned(vec![sensor("GPS", SensorKind::Gps, None, 2)]).is_empty());
    // The count is the accepted measurements that were not resets.
    let mut s = sensor("GPS", SensorKind::Gps, Some(0.6), 100);
    s.resets = 75; // 25 left: 4/√25 = 0.8 > 0.6
    assert!(warned(vec![s]).is_empty());
}

/// The mean height NIS is over the height sensors' used innovations alone (GPS 1 and 3, baro
/// 2: mean 2; the accelerometer's 10 left out), and 0, not 0/0, where none was used.
#[test]
fn the_mean_height_nis_is_over_the_height_sensors_and_finite_without_them() {
    let record = |sensor: usize, y: f64| InnovationRecord {
        t: 0.0,
        sensor,
        y,
        s: 1.0,
        accepted: true,
        reset: false,
    };
    let sensors = || {
        vec![
            SensorSummary::new("GPS", SensorKind::Gps),
            SensorSummary::new("BARO", SensorKind::Baro),
            SensorSummary::new("IMU", SensorKind::Accel),
        ]
    };
    let inn = [
        record(0, 1.0),
        record(0, 3f64.sqrt()),
        record(1, 2f64.sqrt()),
        record(2, 10f64.sqrt()),
    ];
    let (resets, mean) = nis_report(&mut sensors(), &inn);
    assert_eq!(resets, 0);
    assert!((mean - 2.0).abs() < 1e-12, "{mean}");
    let (_, none) = nis_report(&mut sensors(), &inn[3..]);
    assert_eq!(none, 0.0);
}

#[test]
fn the_summary_reports_each_sensors_lag_one_autocorrelation() {
    // The records of one sensor alternating ±1 (r₁ = −(n−1)/n), and another's all alike.
    let mut sensors = vec![
        SensorSummary::new("GPS", SensorKind::Gps),
        SensorSummary::new("BARO", SensorKind::Baro),
    ];
    let inn: Vec<InnovationRecord> = (0..8)
        .map(|k| InnovationRecord {
            t: k as f64,
            sensor: k % 2,
            y: if k % 4 < 2 { 2.0 } else { -2.0 },
            s: 4.0,
            accepted: true,
            reset: false,
        })
        .collect();
    nis_report(&mut sensors, &inn);
    // Sensor 0 sees 1, −1, 1, −1: mean 0, Σ u_k·u_{k−1} = −3, Σ u² = 4.
    assert_eq!(sensors[0].innovation_lag1, Some(-0.75));
    assert_eq!(sensors[1].innovation_lag1, Some(-0.75));
    assert_eq!(sensors[0].mean_nis, 1.0);
    // Each innovation is normalised by its own σ: y = ±1, ∓2, ±3, ∓4 with S = 1, 4, 9, 16
    // is 1, −1, 1, −1 again (y·√S would be 1, −4, 9, −16: r₁ ≈ −0.54).
    let mut range = vec![SensorSummary::new("RNG", SensorKind::Range)];
    let inn: Vec<InnovationRecord> = (1..=4)
        .map(|k| InnovationRecord {
            t: f64::from(k),
            sensor: 0,
            y: f64::from(k) * if k % 2 == 1 { 1.0 } else { -1.0 },
            s: f64::from(k * k),
            accepted: true,
            reset: false,
        })
        .collect();
    nis_report(&mut range, &inn);
    assert_eq!(range[0].innovation_lag1, Some(-0.75));
    assert_eq!(range[0].mean_nis, 1.0);
}

/// GNSS as the height reference, the rest the defaults: the GPS variance is then fused and
/// taken from the log.
fn gnss_params() -> Params {
    let mut p = Params::default();
    p.fusion.height_ref = crate::params::HeightRef::Gnss;
    p
}

/// `log` with its GPS's reported accuracy removed, fused with [`gnss_params`], and the noise
/// report's GPS variance (a GPS without vAcc has its R from the log).
fn fused_without_vacc(mut log: FlightLog) -> (FusedTrack, NoiseValue) {
    for s in &mut log.gps[0].samples {
        s.vacc = None;
    }
    let track = fuse(&log, &gnss_params()).unwrap();
    let gps = track
        .summary
        .noise
        .iter()
        .find(|n| n.parameter == "filter.gpsVar[0]")
        .expect("the GPS variance from the log")
        .clone();
    (track, gps)
}

#[test]
fn a_gps_without_reported_accuracy_is_matched_on_its_innovations_beside_a_baro() {
    // Its R starts from its white scatter and covariance matching scales it; a GPS that
    // reports vAcc keeps the autopilots' rule instead. The baro's and the IMU's events carry
    // their own `aux` (0 and the block size): only this GPS's events say whether it reports.
    let (_, gps) = fused_without_vacc(synthetic(120.0, |_| 0.0, true));
    assert!(gps.source.contains("covariance matching"), "{}", gps.source);
    // The report's factor is the value over the start, the white scatter σ̂² (σ 1 m here,
    // above the floor): both numbers are in the text.
    let number_after = |key: &str| -> f64 {
        let rest = &gps.source[gps.source.find(key).expect(key) + key.len()..];
        let end = rest
            .find(|c: char| !(c.is_ascii_digit() || c == '.'))
            .unwrap();
        rest[..end].parse().unwrap()
    };
    let (sigma, k) = (number_after("σ "), number_after("×"));
    assert!(sigma > 0.75, "{}", gps.source);
    assert!(
        (k - gps.value / (sigma * sigma)).abs() < 0.01 * k,
        "{}",
        gps.source
    );
    let log = synthetic(120.0, |_| 0.0, true);
    let track = fuse(&log, &gnss_params()).unwrap();
    assert!(track
        .summary
        .noise
        .iter()
        .all(|n| n.parameter != "filter.gpsVar[0]"));
}

#[test]
fn the_autopilots_estimate_is_interpolated_onto_the_epochs_within_its_span() {
    // An MSL reference (as the GPS: no shift) every 1 s from 5 s, climbing 2 m/s: between two
    // samples it is their line, exactly; before its first sample and across a gap longer than
    // fusion.referenceMaxGap, none.
    let mut log = synthetic(30.0, |_| 0.0, true);
    let line = |t: f64| 100.0 + 2.0 * t;
    let samples = (5..=25)
        .filter(|&k| !(15..20).contains(&k))
        .map(|k| crate::logs::ReferenceSample {
            t: f64::from(k),
            alt: line(f64::from(k)),
        })
        .collect();
    log.reference
        .push(synth::reference("POS", AltFrame::Msl, samples));
    // A relative estimate logged before it is passed over: beside an MSL GPS the MSL one is
    // the reference.
    let relative = (0..=30)
        .map(|k| crate::logs::ReferenceSample {
            t: f64::from(k),
            alt: 7.0,
        })
        .collect();
    log.reference
        .insert(0, synth::reference("CTUN", AltFrame::Relative, relative));
    let mut p = log_params();
    p.fusion.reference_max_gap = 2.0;
    let track = fuse(&log, &p).unwrap();
    assert_eq!(track.h_ref.len(), track.epochs.len());
    let mut inside = 0;
    for (e, r) in track.epochs.iter().zip(&track.h_ref) {
        let want = (e.t >= 5.0 && e.t <= 25.0 && !(e.t > 14.0 && e.t < 20.0)).then(|| line(e.t));
        match (r, want) {
            (Some(r), Some(w)) => {
                assert!((r - w).abs() < 1e-9, "at {}: {r} vs {w}", e.t);
                inside += 1;
            }
            (None, None) => {}
            _ => panic!("at {}: {r:?} vs {want:?}", e.t),
        }
    }
    assert!(inside > 500, "{inside} epochs with the reference");
}

/// A relative reference with no sample in the take-off window (its first at 15 s) is shifted
/// to the fused altitude's mean over the overlap instead: there it is the fused altitude on
/// average.
#[test]
fn a_relative_reference_without_take_off_samples_is_shifted_to_the_overlap() {
    let mut log = synthetic(30.0, |_| 0.0, true);
    let samples = (15..=30)
        .map(|k| crate::logs::ReferenceSample {
            t: f64::from(k),
            alt: 5.0 + 0.01 * f64::from(k),
        })
        .collect();
    log.reference
        .push(synth::reference("CTUN", AltFrame::Relative, samples));
    let track = fuse(&log, &log_params()).unwrap();
    let how = track.summary.reference.clone().unwrap_or_default();
    assert!(how.contains("over the overlap"), "{how}");
    let d: Vec<f64> = track
        .epochs
        .iter()
        .zip(&track.h_ref)
        .filter_map(|(e, r)| r.map(|r| r - e.h_best))
        .collect();
    assert!(d.len() > 500, "{} epochs", d.len());
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    assert!(mean.abs() < 1e-6, "mean h_ref − h_best {mean} m ({how})");
}

/// A reference in a relative frame is shifted to equal H_b over the take-off window: a stream
/// that reads 0.5 m from just after the window's start to just after its end (standing: within
/// the start detection's ±5 m) and 50.5 m from then on lies at H_b there and H_b + 50 m after
/// (from the window's values alone, not the flight's, nor the epochs before the window).
#[test]
fn a_relative_reference_is_shifted_by_its_values_in_the_takeoff_window() {
    let mut log = synthetic(30.0, |_| 0.0, true);
    let p = log_params();
    let tk = fuse(&log, &p).unwrap().summary.takeoff.unwrap();
    assert!(
        tk.on_ground && tk.t_start > 0.0 && tk.t_end < 25.0,
        "{tk:?}"
    );
    // From 0.3 s on: no reference value before the window's start (0.01 s).
    let samples = (3..300)
        .map(|k| {
            let t = f64::from(k) * 0.1;
            crate::logs::ReferenceSample {
                t,
                alt: if t <= tk.t_end + 0.2 { 0.5 } else { 50.5 },
            }
        })
        .collect();
    log.reference
        .push(synth::reference("POS", AltFrame::Relative, samples));
    let track = fuse(&log, &p).unwrap();
    assert!(track.summary.takeoff.unwrap().on_ground);
    let hb = tk.plane.altitude;
    let (mut window, mut after) = (0, 0);
    for (e, r) in track.epochs.iter().zip(&track.h_ref) {
        let Some(r) = r else { continue };
        if e.t >= 0.3 && e.t + 0.1 <= tk.t_end {
            assert!((r - hb).abs() < 1e-6, "at {}: {r} vs H_b {hb}", e.t);
            window += 1;
        } else if e.t >= tk.t_end + 0.4 {
            assert!(
                (r - hb - 50.0).abs() < 1e-6,
                "at {}: {r} vs {}",
                e.t,
                hb + 50.0
            );
            after += 1;
        }
    }
    assert!(
        window > 10 && after > 10,
        "{window} in the window, {after} after"
    );
}

#[test]
fn the_log_likelihood_sums_the_accepted_measurements_only() {
    // A GPS fault gates some fixes out (and resets the filter): ℓ = −½ Σ (ln 2πs + y²/s) over
    // the accepted records that are not resets, recomputed from the records themselves.
    let log = synthetic(
        80.0,
        |t| if (30.0..34.0).contains(&t) { 40.0 } else { 0.0 },
        true,
    );
    let track = fuse(&log, &log_params()).unwrap();
    let rejected = track.innovations.iter().filter(|r| !r.accepted).count();
    assert!(rejected > 5, "{rejected} gated out");
    let ll: f64 = track
        .innovations
        .iter()
        .filter(|r| r.accepted && !r.reset)
        .map(|r| -0.5 * ((2.0 * std::f64::consts::PI * r.s).ln() + r.nis()))
        .sum();
    let got = track.summary.log_likelihood;
    assert!((got - ll).abs() < 1e-6 * ll.abs(), "{got} vs {ll}");
}

#[test]
fn a_gps_with_fewer_innovations_than_the_matching_needs_keeps_its_white_scatter() {
    // 20 fixes without reported accuracy (4 s at 5 Hz): enough for the white scatter's σ̂,
    // too few (< 30 accepted innovations) for covariance matching, which leaves its R at σ̂².
    let mut log = synthetic(120.0, |_| 0.0, true);
    log.gps[0].samples.truncate(20);
    let (track, gps) = fused_without_vacc(log);
    assert!(gps.source.contains("σ "), "{}", gps.source);
    assert!(
        !gps.source.contains("covariance matching"),
        "{}",
        gps.source
    );
    let accepted = track
        .summary
        .sensors
        .iter()
        .find(|s| s.kind == SensorKind::Gps);
    assert!(accepted.is_some_and(|s| s.accepted > 0 && s.accepted < 30));
}

#[test]
fn the_noise_matching_stops_once_every_value_has_settled() {
    // Matched values that change by less than 1 % end the matching before its cap of
    // passes: on a log whose noise is as generated, it settles within the cap.
    let log = synthetic(120.0, |_| 0.0, true);
    let mut passes = 0;
    fuse_marked(&log, &Params::default(), &mut |phase| {
        if phase == "noise matching pass" {
            passes += 1;
        }
    })
    .unwrap();
    assert!(
        (1..super::noise::MATCHING_PASSES).contains(&passes),
        "{passes} passes"
    );
}
