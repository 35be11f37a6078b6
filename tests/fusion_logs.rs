//! Every real flight log in `tests/data/` through [`altfuse::fusion::fuse`]: finite
//! output everywhere; on the logs with the autopilot's own estimate, the smoothed altitude
//! stays close to it once a constant datum offset is removed; the noise fit raises the
//! likelihood of the first half and is kept only when the held-out second half agrees; the same flight in other units fuses to the same result.
//!
//! The logs are part of the repository: a missing one fails the test that reads it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::fusion::{fit_noise, fuse, FusedTrack};
use altfuse::logs::{read_logs, select_flight, ColumnMap, FlightLog, InputFile, Role, Unit};
use altfuse::params::Params;

use common::log_folder as folder;

fn read(data: &[(String, Vec<u8>)], map: &ColumnMap) -> FlightLog {
    let inputs: Vec<InputFile> = data
        .iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect();
    // The forum log holds two flights: its longest, as `altfuse fuse` fuses by default.
    select_flight(read_logs(&inputs, map).unwrap(), None).unwrap()
}

fn assert_finite(name: &str, track: &FusedTrack) {
    assert!(!track.epochs.is_empty(), "{name}: no epochs");
    for e in &track.epochs {
        let vals = [e.t, e.h, e.v, e.a, e.b, e.p_hh, e.h_rel];
        assert!(vals.iter().all(|v| v.is_finite()), "{name}: {e:?}");
        assert!(e.h_best.is_finite() && e.p_hh_best >= 0.0);
    }
    assert!(track.smoothed, "{name}");
    assert!(track.h_ref.iter().flatten().all(|r| r.is_finite()));
    assert!(track.summary.log_likelihood.is_finite());
}

/// RMS of smoothed − reference after removing their mean difference, and the count.
fn rms_vs_reference(track: &FusedTrack) -> (f64, usize) {
    let d: Vec<f64> = track.minus_reference().collect();
    let m = d.iter().sum::<f64>() / d.len() as f64;
    let rms = (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
    (rms, d.len())
}

#[test]
fn every_log_fuses_to_finite_output() {
    let names = common::log_dirs();
    assert!(names.len() >= 8, "{names:?}");
    for name in names {
        let data = folder(&name);
        let log = read(&data, &ColumnMap::new());
        let track = fuse(&log, &Params::default()).unwrap();
        println!("{name}\n{}", track.summary);
        assert_finite(&name, &track);
    }
}

/// (folder, RMS bound in m) for the logs whose autopilot estimate is available. The bounds are
/// about twice what the default parameters reach (printed).
const REFERENCE_LOGS: [(&str, f64); 4] = [
    ("ap_copter344rc1_pixhawk1_log0036", 1.5),
    ("ap_copter346_pixhawk1_log0039", 1.5),
    ("ap_copter364_fmuv5_forum42329", 2.5),
    ("px4_cubeorange_vtol_ground_pyulog", 1.0),
];

#[test]
fn smoothed_altitude_follows_the_autopilot_estimate() {
    for (name, bound) in REFERENCE_LOGS {
        let data = folder(name);
        let log = read(&data, &ColumnMap::new());
        let track = fuse(&log, &Params::default()).unwrap();
        let (rms, n) = rms_vs_reference(&track);
        println!(
            "{name}: RMS vs {} = {rms:.3} m over {n} epochs (bound {bound} m)",
            track.summary.reference.as_deref().unwrap_or("?")
        );
        assert!(n > 400, "{name}: only {n} epochs with a reference");
        assert!(rms < bound, "{name}: RMS {rms:.3} m ≥ {bound} m");
        // The frame is the GPS frame: the reference is within metres of the fused altitude.
        let offset = track.minus_reference().sum::<f64>() / n as f64;
        assert!(offset.abs() < 5.0, "{name}: datum offset {offset}");
    }
}

#[test]
fn fit_raises_the_likelihood_on_real_logs_and_is_scored_on_the_held_out_half() {
    for name in [
        "ap_copter346_pixhawk1_log0039",
        "ap_copter364_fmuv5_forum42329",
        "px4_cubeorange_vtol_ground_pyulog",
    ] {
        let data = folder(name);
        let log = read(&data, &ColumnMap::new());
        let p = Params::default();
        let fit = fit_noise(&log, &p).unwrap();
        println!("{name}: {fit}");
        assert!(
            fit.log_likelihood_after > fit.log_likelihood_before,
            "{name}: {fit}"
        );
        // The two halves add up to the default filter's likelihood on the same decisions.
        let base = fuse(&log, &p).unwrap().summary.log_likelihood;
        let sum = fit.log_likelihood_before + fit.held_out.log_likelihood_before;
        assert!(
            (base - sum).abs() <= 1e-6 * base.abs(),
            "{name}: {base} vs {sum}"
        );
        // A fit is kept only when the held-out half does not score worse.
        let h = &fit.held_out;
        assert_eq!(
            fit.accepted,
            h.log_likelihood_after >= h.log_likelihood_before,
            "{name}: {fit}"
        );
        for v in &fit.values {
            assert!(v.value >= v.lo && v.value <= v.hi, "{name}: {fit}");
        }
        fit.params.validate().unwrap();
        assert_finite(name, &fuse(&log, &fit.params).unwrap());
    }
}

/// Rewrites column `col` of a CSV with `f`, keeping every other byte.
fn rewrite(csv: &[u8], col: &str, f: impl Fn(f64) -> f64) -> Vec<u8> {
    let text = std::str::from_utf8(csv).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let i = header.split(',').position(|h| h == col).unwrap();
    let mut out = String::from(header);
    out.push('\n');
    for line in lines {
        let cells: Vec<String> = line
            .split(',')
            .enumerate()
            .map(|(k, c)| match (k == i, c.parse::<f64>()) {
                (true, Ok(v)) => f(v).to_string(),
                _ => c.to_owned(),
            })
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out.into_bytes()
}

#[test]
fn same_flight_in_other_units_fuses_the_same() {
    let name = "px4_cubeorange_vtol_ground_pyulog";
    let data = folder(name);
    let base = fuse(&read(&data, &ColumnMap::new()), &Params::default()).unwrap();
    // Pressure in hPa instead of Pa, GPS altitude in m instead of mm.
    let changed: Vec<(String, Vec<u8>)> = data
        .iter()
        .map(|(n, b)| {
            let b = if n.ends_with("vehicle_air_data_0.csv") {
                rewrite(b, "baro_pressure_pa", |p| p / 100.0)
            } else if n.ends_with("vehicle_gps_position_0.csv") {
                rewrite(b, "alt", |mm| mm / 1000.0)
            } else {
                b.clone()
            };
            (n.clone(), b)
        })
        .collect();
    let map = ColumnMap::new()
        .with("baro_pressure_pa", Role::BaroPressure, Some(Unit::HPa))
        .with("alt", Role::GpsAlt, Some(Unit::M));
    let other = fuse(&read(&changed, &map), &Params::default()).unwrap();
    // Without the map the reader would take the rewritten values in Pa and mm: different.
    let wrong = fuse(&read(&changed, &ColumnMap::new()), &Params::default());
    assert!(wrong.map_or(true, |w| (w.epochs[10].h - base.epochs[10].h).abs() > 1.0));
    assert_eq!(base.epochs.len(), other.epochs.len());
    for (a, b) in base.epochs.iter().zip(&other.epochs) {
        assert!((a.t - b.t).abs() < 1e-9);
        assert!((a.h - b.h).abs() < 1e-6, "{a:?} vs {b:?}");
        assert!((a.h_best - b.h_best).abs() < 1e-6);
        assert!((a.h_rel - b.h_rel).abs() < 1e-6);
    }
}

/// The summary's NIS figures, recomputed from the track's own innovation records: each sensor's
/// mean over its accepted updates that were not resets, the height sensors' (GPS, baro,
/// rangefinder) pooled over all of theirs, and the same numbers in the printed summary.
#[test]
fn the_summary_nis_is_the_mean_of_the_innovations_and_is_printed() {
    use altfuse::model::SensorKind;
    for name in common::log_dirs() {
        let log = read(&folder(&name), &ColumnMap::new());
        let track = fuse(&log, &Params::default()).unwrap();
        let s = &track.summary;
        let used = |i: usize| {
            track
                .innovations
                .iter()
                .filter(move |r| r.sensor == i && r.accepted && !r.reset)
                .map(|r| r.nis())
        };
        let (mut pooled, mut n_pooled) = (0.0, 0usize);
        let text = s.to_string();
        for (i, sensor) in s.sensors.iter().enumerate() {
            let nis: Vec<f64> = used(i).collect();
            let mean = if nis.is_empty() {
                0.0
            } else {
                nis.iter().sum::<f64>() / nis.len() as f64
            };
            assert!(
                (sensor.mean_nis - mean).abs() <= 1e-9 * mean.max(1.0),
                "{name} {}: {} vs {mean}",
                sensor.name,
                sensor.mean_nis
            );
            if matches!(
                sensor.kind,
                SensorKind::Gps | SensorKind::Baro | SensorKind::Range
            ) {
                pooled += nis.iter().sum::<f64>();
                n_pooled += nis.len();
            }
            assert!(
                text.contains(&format!("mean NIS {mean:.3}")),
                "{name}: {}'s NIS {mean:.3} not printed:\n{text}",
                sensor.name
            );
        }
        assert!(n_pooled > 0, "{name}: no height measurement");
        let pooled = pooled / n_pooled as f64;
        assert!(
            (s.mean_height_nis - pooled).abs() <= 1e-9 * pooled.max(1.0),
            "{name}: {} vs {pooled}",
            s.mean_height_nis
        );
        assert!(
            text.contains(&format!(
                "{} epochs, {} resets, mean height NIS {pooled:.3}",
                track.epochs.len(),
                s.resets
            )),
            "{name}:\n{text}"
        );
    }
}

/// A record's NIS is y²/s: an innovation of 3 m with a variance of 4 m² is 2.25.
#[test]
fn a_records_nis_is_its_innovation_squared_over_its_variance() {
    let r = altfuse::fusion::InnovationRecord {
        t: 0.0,
        sensor: 0,
        y: 3.0,
        s: 4.0,
        accepted: true,
        reset: false,
    };
    assert_eq!(r.nis(), 2.25);
}
