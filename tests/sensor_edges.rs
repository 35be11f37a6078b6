//! Two sensor behaviours the fusion tests let a mutant change unnoticed (cargo-mutants on
//! `src/fusion/sensors/`): a GPS that reports a vertical accuracy of 0 has reported nothing,
//! and a barometer spike is gated out.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use altfuse::fusion::fuse;
use altfuse::logs::{synth, AccelSample, AltFrame, BaroSample, FlightLog, GpsSample};
use altfuse::model::SensorKind;
use altfuse::params::{HeightRef, Params};

const G: f64 = 9.80665;

/// A vehicle standing at 100 m for 60 s: GPS 5 Hz (a ±0.3 m square wave, vAcc `vacc`), and
/// with `baro`, a baro altitude at 10 Hz (±0.05 m) plus `spike(t)`; a level IMU at 100 Hz.
fn still(vacc: Option<f64>, baro: Option<&dyn Fn(f64) -> f64>) -> FlightLog {
    let mut log = synth::flight();
    let sq = |k: usize, a: f64| if k % 2 == 0 { a } else { -a };
    log.gps.push(synth::gps(
        (0..300)
            .map(|k| GpsSample {
                t: k as f64 * 0.2,
                alt: 100.0 + sq(k, 0.3),
                vacc,
                fix_ok: true,
            })
            .collect(),
    ));
    if let Some(spike) = baro {
        log.baro.push(synth::baro(
            AltFrame::Relative,
            (0..600)
                .map(|k| {
                    let t = k as f64 * 0.1 + 0.05;
                    BaroSample {
                        t,
                        pressure_pa: None,
                        alt_m: Some(sq(k, 0.05) + spike(t)),
                        temp_c: None,
                    }
                })
                .collect(),
        ));
    }
    log.accel.push(synth::imu(
        (0..6000)
            .map(|k| AccelSample {
                t: k as f64 * 0.01 + 0.003,
                body: [0.0, 0.0, -G],
            })
            .collect(),
    ));
    log
}

fn params() -> Params {
    let mut p = Params::default();
    p.fusion.noise_from_log = false;
    p.fusion.height_ref = HeightRef::Gnss;
    p.filter.gps_var = [100.0, 100.0];
    p.filter.baro_var = 0.01;
    p.filter.jerk_psd = 1e-3;
    p
}

#[test]
fn a_reported_vertical_accuracy_of_zero_or_less_is_no_accuracy() {
    // R = filter.gpsVar (100 m²) for every fix, so every GPS innovation variance s = P + R is
    // above 100; taken as reported, R would be the floor (0.25 m²).
    for vacc in [0.0, -1.0] {
        let track = fuse(&still(Some(vacc), None), &params()).unwrap();
        let gps = track
            .sensors
            .iter()
            .position(|s| s.kind == SensorKind::Gps)
            .unwrap();
        let inn: Vec<_> = track
            .innovations
            .iter()
            .filter(|i| i.sensor == gps)
            .collect();
        assert!(inn.len() > 250, "{}", inn.len());
        assert!(inn.iter().all(|i| i.s > 100.0), "vAcc {vacc}: {:?}", inn[5]);
    }
    // And a reported 0.5 m is used: R = max(1·0.25, 0.25); unless the user turned the
    // reported accuracy off (`fusion.useReportedAccuracy`), when R is gpsVar again.
    let track = fuse(&still(Some(0.5), None), &params()).unwrap();
    assert!(track.innovations.iter().skip(20).all(|i| i.s < 10.0));
    let mut p = params();
    p.fusion.use_reported_accuracy = false;
    let track = fuse(&still(Some(0.5), None), &p).unwrap();
    let gps = track
        .sensors
        .iter()
        .position(|s| s.kind == SensorKind::Gps)
        .unwrap();
    assert!(track
        .innovations
        .iter()
        .filter(|i| i.sensor == gps)
        .all(|i| i.s > 100.0));
}

#[test]
fn a_baro_spike_is_gated_out() {
    // +30 m on the baro for 2 s; the baro's σ is 0.1 m, so a 5σ gate rejects all of it.
    let spike = |t: f64| if (40.0..42.0).contains(&t) { 30.0 } else { 0.0 };
    let track = fuse(&still(Some(0.5), Some(&spike)), &params()).unwrap();
    let baro = track
        .sensors
        .iter()
        .find(|s| s.kind == SensorKind::Baro)
        .unwrap();
    assert!(baro.rejected >= 20, "{baro:?}");
    assert_eq!(track.summary.resets, 0);
    for e in track.epochs.iter().filter(|e| e.t > 39.0 && e.t < 44.0) {
        let h = e.h_best;
        assert!((h - 100.0).abs() < 1.0, "t {}: h {h}", e.t);
    }
}
