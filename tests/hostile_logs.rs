//! Issue 14's hostile real logs: a real log with one value changed must give the flight the
//! unchanged log gives (within a few centimetres where that value was averaged), with a warning
//! naming what was left out, never a wrong flight with exit 0.
//!
//! Each case changes one cell of a real log in `tests/data` and fuses both versions.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::fusion::{fuse, FusedTrack};
use altfuse::logs::{read_logs, ColumnMap, InputFile};
use altfuse::params::Params;

/// The files of log `dir`, the CSVs only, with `file`'s data row `row` (0-based) having
/// `column` set to `value`.
fn changed(dir: &str, file: &str, column: &str, row: usize, value: &str) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = common::log_folder(dir)
        .into_iter()
        .filter(|(n, _)| n.ends_with(".csv"))
        .collect();
    let (_, bytes) = files
        .iter_mut()
        .find(|(n, _)| n == file)
        .unwrap_or_else(|| panic!("fixture {dir}/{file} is missing"));
    let text = String::from_utf8(bytes.clone()).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let col = lines[0]
        .split(',')
        .position(|h| h == column)
        .unwrap_or_else(|| panic!("{file} has no column {column}"));
    let mut cells: Vec<String> = lines[row + 1].split(',').map(str::to_owned).collect();
    cells[col] = value.to_owned();
    lines[row + 1] = cells.join(",");
    *bytes = (lines.join("\n") + "\n").into_bytes();
    files
}

fn fused(files: &[(String, Vec<u8>)]) -> FusedTrack {
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(name, bytes)| InputFile { name, bytes })
        .collect();
    let log = read_logs(&inputs, &ColumnMap::new()).unwrap();
    fuse(&log, &Params::default()).unwrap()
}

/// The largest difference of the smoothed height above take-off between two tracks, over the
/// epochs they share (each dropped sample may be one epoch fewer); at most ten may differ.
fn max_h_rel_difference(a: &FusedTrack, b: &FusedTrack) -> f64 {
    let by_time: std::collections::HashMap<u64, f64> =
        b.epochs.iter().map(|e| (e.t.to_bits(), e.h_rel)).collect();
    let shared: Vec<(f64, f64)> = a
        .epochs
        .iter()
        .filter_map(|e| by_time.get(&e.t.to_bits()).map(|&h| (e.h_rel, h)))
        .collect();
    assert!(
        shared.len() + 10 >= a.epochs.len().max(b.epochs.len()),
        "the epochs differ: {} shared of {} and {}",
        shared.len(),
        a.epochs.len(),
        b.epochs.len()
    );
    shared
        .iter()
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

const COPTER: &str = "ap_copter346_pixhawk1_log0039";

/// The log's CSVs as they are.
fn clean(dir: &str) -> FusedTrack {
    let files: Vec<(String, Vec<u8>)> = common::log_folder(dir)
        .into_iter()
        .filter(|(n, _)| n.ends_with(".csv"))
        .collect();
    fused(&files)
}

#[test]
fn one_gps_altitude_of_a_million_metres_in_the_takeoff_window_changes_nothing() {
    // Row 3 of GPS is 0.6 s after the first fix, inside the 5 s take-off window. 1e6 m is
    // dropped by the reader (implausible); 300 m above the rest is plausible alone and is left
    // out of the take-off plane as an outlier.
    let clean = clean(COPTER);
    for (value, says) in [
        ("1000000", "GPS altitude outside −500…10 000 m"),
        ("446.59", "outlier"),
    ] {
        let bad = fused(&changed(COPTER, "log_0039_GPS.csv", "Alt", 3, value));
        let d = max_h_rel_difference(&clean, &bad);
        assert!(d < 0.5, "{value}: height above take-off moved by {d} m");
        let h0 = clean.summary.takeoff.unwrap().plane.altitude;
        let h1 = bad.summary.takeoff.unwrap().plane.altitude;
        assert!((h0 - h1).abs() < 0.5, "{value}: H_b {h0} → {h1}");
        assert!(
            bad.warnings.iter().any(|w| w.contains(says)),
            "{value}: {:#?}",
            bad.warnings
        );
    }
}

#[test]
fn one_pressure_of_9e8_pa_in_the_takeoff_window_keeps_the_barometer() {
    // 9e8 Pa is dropped by the reader (outside 1–110 kPa); 60 kPa is plausible alone and is
    // left out of the take-off plane as an outlier.
    let clean = clean(COPTER);
    let baro = |t: &FusedTrack| {
        t.sensors
            .iter()
            .find(|s| s.name == "BARO")
            .unwrap()
            .measurements
    };
    for (value, says) in [
        ("900000000", "pressure outside 1–110 kPa"),
        ("60000", "outlier"),
    ] {
        let bad = fused(&changed(COPTER, "log_0039_BARO.csv", "Press", 10, value));
        assert!(
            baro(&bad) + 1 >= baro(&clean),
            "{value}: baro measurements {} → {}",
            baro(&clean),
            baro(&bad)
        );
        let d = max_h_rel_difference(&clean, &bad);
        assert!(d < 0.5, "{value}: height above take-off moved by {d} m");
        let (p0, p1) = (
            clean.summary.takeoff.unwrap().plane.pressure,
            bad.summary.takeoff.unwrap().plane.pressure,
        );
        assert!((p0 - p1).abs() < 5.0, "{value}: P_b {p0} → {p1}");
        assert!(
            bad.warnings.iter().any(|w| w.contains(says)),
            "{value}: {:#?}",
            bad.warnings
        );
    }
}

#[test]
fn one_temperature_of_a_million_degrees_in_the_takeoff_window_changes_nothing() {
    let clean = clean(COPTER);
    let bad = fused(&changed(COPTER, "log_0039_BARO.csv", "Temp", 10, "1000000"));
    let (t0, t1) = (
        clean.summary.takeoff.unwrap().plane.temperature,
        bad.summary.takeoff.unwrap().plane.temperature,
    );
    assert!((t0 - t1).abs() < 0.5, "T_b {t0} → {t1}");
    assert!(max_h_rel_difference(&clean, &bad) < 0.5);
    assert!(
        bad.warnings
            .iter()
            .any(|w| w.contains("temperature") && w.contains("outlier")),
        "{:#?}",
        bad.warnings
    );
}

#[test]
fn one_reference_value_of_a_million_does_not_shift_the_reference() {
    // The merged F3A table's EKF position_z is relative: the reference is shifted into the
    // fused frame over the take-off window, where row 5 lies.
    let dir = "ap_plane_f3a_kd0aij_merged_csv";
    let clean = clean(dir);
    let bad = fused(&changed(dir, "ekfv3_test.csv", "position_z", 5, "1000000"));
    let far_from_row_5 = |t: &FusedTrack| -> Vec<f64> {
        t.epochs
            .iter()
            .zip(&t.h_ref)
            .filter(|(e, _)| e.t > 10.0)
            .filter_map(|(_, r)| *r)
            .collect()
    };
    let (a, b) = (far_from_row_5(&clean), far_from_row_5(&bad));
    assert!(!a.is_empty());
    assert_eq!(a.len(), b.len());
    let d = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        d < 0.5,
        "the reference moved by {d} m away from the bad value"
    );
}

/// An ArduPilot table whose instance column has 100 000 distinct values: split in one pass (it
/// took over a minute when each instance scanned every row), and no stream per garbage value.
#[test]
fn an_instance_column_with_100_000_distinct_values_is_read_in_one_pass() {
    let mut csv = String::from("timestamp,TimeUS,I,Alt,Press,Temp\n");
    for k in 0..100_000u32 {
        let i = if k % 2 == 0 { 0 } else { k };
        csv.push_str(&format!(
            "{}.0,{},{i},1.0,{},20\n",
            1_000_000 + k,
            1_000_000 + u64::from(k) * 100_000,
            100_000.0 - f64::from(k % 7)
        ));
    }
    let log = read_logs(
        &[InputFile {
            name: "many_BARO.csv",
            bytes: csv.as_bytes(),
        }],
        &ColumnMap::new(),
    )
    .unwrap();
    // Instances 1–15 are real; the other odd values are marked invalid, not 50 000 streams.
    assert!(log.baro.len() <= 16, "{} baro streams", log.baro.len());
    assert_eq!(log.baro[0].name, "BARO[0]");
    assert_eq!(log.baro[0].samples.len(), 50_000);
    assert!(
        log.warnings
            .iter()
            .any(|w| w.contains("instance number outside 0–15")),
        "{:#?}",
        log.warnings
    );
}

/// A PX4 export named with instance 250: its priority (10 + the instance for a secondary topic)
/// overflowed a u8 and panicked in debug builds.
#[test]
fn a_px4_instance_number_of_250_is_read_without_overflow() {
    let csv = "timestamp,x,y,z\n1000000,0.1,0.2,-9.8\n1010000,0.1,0.2,-9.8\n";
    let log = read_logs(
        &[InputFile {
            name: "log_sensor_accel_250.csv",
            bytes: csv.as_bytes(),
        }],
        &ColumnMap::new(),
    )
    .unwrap();
    assert_eq!(log.accel.len(), 1);
    assert_eq!(log.accel[0].samples.len(), 2);
}

/// The GPS samples of the copter log with `file`'s row `row` having `TimeUS` = `value`.
fn gps_samples_with_time(row: usize, value: &str) -> (usize, altfuse::logs::FlightLog) {
    let files = changed(COPTER, "log_0039_GPS.csv", "TimeUS", row, value);
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(name, bytes)| InputFile { name, bytes })
        .collect();
    let log = read_logs(&inputs, &ColumnMap::new()).unwrap();
    (log.gps[0].samples.len(), log)
}

#[test]
fn one_timestamp_spike_loses_that_row_only() {
    let (clean, _) = gps_samples_with_time(0, "80512263"); // row 0 as it is
                                                           // 2^63 µs on the first GPS row: it kept that row and dropped every other as "backwards".
    let (spiked, log) = gps_samples_with_time(0, "9223372036854775808");
    assert_eq!(spiked, clean - 1, "{:#?}", log.warnings);
    assert!(
        log.warnings
            .iter()
            .any(|w| w.contains("GPS") && w.contains("isolated outlier")),
        "{:#?}",
        log.warnings
    );
    // A flipped bit (2^40 µs, about 12.7 days) in the middle: it dropped the 60 % after it.
    let t100: u64 = 80_512_263 + 100 * 200_000;
    let (flipped, _) = gps_samples_with_time(100, &(t100 ^ (1u64 << 40)).to_string());
    assert_eq!(flipped, clean - 1);
}

#[test]
fn a_stream_whose_times_are_mostly_out_of_order_is_refused_with_a_message() {
    let mut csv = String::from("timestamp,TimeUS,Alt,Press,Temp\n");
    for k in (0..50u64).rev() {
        csv.push_str(&format!(
            "{k}.0,{},1.0,100000,20\n",
            1_000_000 + k * 100_000
        ));
    }
    let gps =
        "timestamp,TimeUS,Status,Alt\n1.0,1000000,3,100\n1.2,1200000,3,100\n1.4,1400000,3,100\n";
    let log = read_logs(
        &[
            InputFile {
                name: "rev_BARO.csv",
                bytes: csv.as_bytes(),
            },
            InputFile {
                name: "ok_GPS.csv",
                bytes: gps.as_bytes(),
            },
        ],
        &ColumnMap::new(),
    )
    .unwrap();
    assert!(log.baro.is_empty());
    assert!(
        log.warnings
            .iter()
            .any(|w| w.contains("mostly out of order")),
        "{:#?}",
        log.warnings
    );
}

#[test]
fn gps_altitudes_in_millimetres_or_a_3d_fix_at_0_m_are_not_fused_as_metres() {
    // The whole GPS in mm (146 590 for 146.59 m): the take-off plane came out at 146 km.
    let files = common::log_folder(COPTER);
    let mut files: Vec<(String, Vec<u8>)> = files
        .into_iter()
        .filter(|(n, _)| n.ends_with(".csv"))
        .collect();
    let (_, gps) = files
        .iter_mut()
        .find(|(n, _)| n == "log_0039_GPS.csv")
        .unwrap();
    let text = String::from_utf8(gps.clone()).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().to_owned();
    let alt = head.split(',').position(|h| h == "Alt").unwrap();
    let mut out = vec![head];
    for l in lines {
        let mut c: Vec<String> = l.split(',').map(str::to_owned).collect();
        c[alt] = format!("{}", (c[alt].parse::<f64>().unwrap() * 1000.0).round());
        out.push(c.join(","));
    }
    *gps = (out.join("\n") + "\n").into_bytes();
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(name, bytes)| InputFile { name, bytes })
        .collect();
    let log = read_logs(&inputs, &ColumnMap::new()).unwrap();
    assert!(log.gps.is_empty() || log.gps[0].samples.is_empty());
    assert!(
        log.warnings.iter().any(|w| w.contains("in mm")),
        "{:#?}",
        log.warnings
    );
    let track = fuse(&log, &Params::default()).unwrap();
    let hb = track.summary.takeoff.unwrap().plane.altitude;
    assert!(
        hb.abs() < 1.0,
        "without GPS the plane is at 0 (height above take-off), not {hb} m"
    );
    // One 3D fix reporting exactly 0 m.
    let (n0, _) = gps_samples_with_time(0, "80512263");
    let files = changed(COPTER, "log_0039_GPS.csv", "Alt", 40, "0");
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(name, bytes)| InputFile { name, bytes })
        .collect();
    let log = read_logs(&inputs, &ColumnMap::new()).unwrap();
    assert_eq!(log.gps[0].samples.len(), n0 - 1);
    assert!(
        log.warnings.iter().any(|w| w.contains("exactly 0 m")),
        "{:#?}",
        log.warnings
    );
}

#[test]
fn pa_and_hpa_mixed_in_one_pressure_column_drop_the_odd_rows() {
    // Five rows of the copter's BARO in hPa among Pa.
    let mut files: Vec<(String, Vec<u8>)> =
        changed(COPTER, "log_0039_BARO.csv", "Press", 200, "993.4");
    for row in [201, 202, 300, 301] {
        let (_, baro) = files
            .iter_mut()
            .find(|(n, _)| n == "log_0039_BARO.csv")
            .unwrap();
        let text = String::from_utf8(baro.clone()).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        let col = lines[0].split(',').position(|h| h == "Press").unwrap();
        let mut c: Vec<String> = lines[row + 1].split(',').map(str::to_owned).collect();
        c[col] = "993.4".into();
        lines[row + 1] = c.join(",");
        *baro = (lines.join("\n") + "\n").into_bytes();
    }
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(name, bytes)| InputFile { name, bytes })
        .collect();
    let log = read_logs(&inputs, &ColumnMap::new()).unwrap();
    let clean = clean(COPTER);
    let bad = fuse(&log, &Params::default()).unwrap();
    assert!(
        log.warnings
            .iter()
            .any(|w| w.contains("5 rows dropped: pressure") && w.contains("unit")),
        "{:#?}",
        log.warnings
    );
    assert!(max_h_rel_difference(&clean, &bad) < 0.5);
}
