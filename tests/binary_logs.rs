//! The binary logs of `tests/data/` (`.ulg`, `.bin`, `.tlog`) read natively, against their CSV
//! exports beside them (`ulog2csv`, `mavlogdump`): the same streams, the same fused track.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::fusion::fuse;
use altfuse::logs::{read_logs, read_logs_only, ColumnMap, FlightLog, InputFile};
use altfuse::params::{HeightRef, Params};

fn inputs(data: &[(String, Vec<u8>)]) -> Vec<InputFile<'_>> {
    data.iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect()
}

/// The CSV exports of a folder (not the merged or third-party tables) and the message types
/// or topics they hold: `log_0039_BARO.csv` → `BARO`, `sample_log_small_sensor_baro_1.csv` →
/// `sensor_baro_1`, `2018-09-17_16-44-06_GPS_RAW_INT.csv` → `GPS_RAW_INT`.
fn exports(folder: &str, stem: &str) -> (Vec<(String, Vec<u8>)>, Vec<String>) {
    let mut files = Vec::new();
    let mut types = Vec::new();
    for (name, bytes) in common::log_folder(folder) {
        let Some(ty) = name
            .strip_prefix(&format!("{stem}_"))
            .and_then(|r| r.strip_suffix(".csv"))
        else {
            continue;
        };
        if ty.contains("merged") {
            continue;
        }
        types.push(ty.to_owned());
        files.push((name, bytes));
    }
    (files, types)
}

/// Every folder with a binary log and CSV exports of it: (folder, binary file, export stem).
const PAIRS: [(&str, &str, &str); 6] = [
    (
        "ap_copter344rc1_pixhawk1_log0036",
        "log_0036.bin",
        "log_0036",
    ),
    ("ap_copter346_pixhawk1_log0039", "log_0039.bin", "log_0039"),
    ("ap_copter364_fmuv5_forum42329", "sample.bin", "sample"),
    (
        "ap_phoenix_ubc_20180917_tlog",
        "2018-09-17_16-44-06.tlog",
        "2018-09-17_16-44-06",
    ),
    (
        "px4_aero_rangefinder_esc_status",
        "esc_status_log.ulg",
        "esc_status_log",
    ),
    (
        "px4_cubeorange_vtol_ground_pyulog",
        "sample_log_small.ulg",
        "sample_log_small",
    ),
];

fn binary(folder: &str, file: &str) -> Vec<(String, Vec<u8>)> {
    let b: Vec<_> = common::log_binaries(folder)
        .into_iter()
        .filter(|(n, _)| n == file)
        .collect();
    assert_eq!(b.len(), 1, "{folder}/{file} missing");
    b
}

/// Both forms of one log: (binary restricted to the exported types, CSV exports).
fn both(folder: &str, file: &str, stem: &str) -> (FlightLog, FlightLog) {
    let (csv, types) = exports(folder, stem);
    assert!(!csv.is_empty(), "{folder}: no CSV exports");
    // DataFlash: the binary reader has no pymavlink `timestamp` (Unix time from GPS), so the
    // CSVs are read on the boot clock `TimeUS` too.
    let map = if file.ends_with(".bin") {
        ColumnMap::new().with("timestamp", altfuse::logs::Role::Ignore, None)
    } else {
        ColumnMap::new()
    };
    let from_csv = read_logs(&inputs(&csv), &map).unwrap();
    let bin = binary(folder, file);
    let only: Vec<&str> = types.iter().map(String::as_str).collect();
    let from_bin = read_logs_only(&inputs(&bin), &ColumnMap::new(), &only).unwrap();
    (from_bin, from_csv)
}

fn same_times(what: &str, a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len(), "{what}: sample counts");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= 1e-9 * x.abs().max(1.0),
            "{what}[{i}]: {x} vs {y}"
        );
    }
}

#[test]
fn binaries_give_the_streams_of_their_csv_exports() {
    for (folder, file, stem) in PAIRS {
        let (b, c) = both(folder, file, stem);
        assert_eq!(b.clock, c.clock, "{folder}: clock");
        assert!((b.time_origin - c.time_origin).abs() < 1e-9, "{folder}");
        let names = |l: &FlightLog| -> Vec<String> {
            let mut v: Vec<String> = l.gps.iter().map(|s| s.name.clone()).collect();
            v.extend(l.baro.iter().map(|s| s.name.clone()));
            v.extend(l.accel.iter().map(|s| s.name.clone()));
            v.extend(l.reference.iter().map(|s| s.name.clone()));
            v.extend(l.attitude.iter().map(|s| s.name.clone()));
            v
        };
        assert_eq!(names(&b), names(&c), "{folder}: streams");
        for (x, y) in b.gps.iter().zip(&c.gps) {
            let t =
                |s: &altfuse::logs::GpsStream| s.samples.iter().map(|p| p.t).collect::<Vec<_>>();
            same_times(&format!("{folder} {}", x.name), &t(x), &t(y));
            for (p, q) in x.samples.iter().zip(&y.samples) {
                assert_eq!(p.alt, q.alt, "{folder} {}", x.name);
                assert_eq!(p.vacc, q.vacc, "{folder} {}", x.name);
            }
        }
        for (x, y) in b.baro.iter().zip(&c.baro) {
            let t =
                |s: &altfuse::logs::BaroStream| s.samples.iter().map(|p| p.t).collect::<Vec<_>>();
            same_times(&format!("{folder} {}", x.name), &t(x), &t(y));
            for (p, q) in x.samples.iter().zip(&y.samples) {
                assert_eq!(
                    (p.pressure_pa, p.alt_m, p.temp_c),
                    (q.pressure_pa, q.alt_m, q.temp_c),
                    "{folder} {} at {}",
                    x.name,
                    p.t
                );
            }
        }
        for (x, y) in b.accel.iter().zip(&c.accel) {
            assert_eq!(x.samples.len(), y.samples.len(), "{folder} {}", x.name);
            for (p, q) in x.samples.iter().zip(&y.samples) {
                assert_eq!(p.body, q.body, "{folder} {} at {}", x.name, p.t);
            }
        }
        for (x, y) in b.reference.iter().zip(&c.reference) {
            assert_eq!(x.samples.len(), y.samples.len(), "{folder} {}", x.name);
            for (p, q) in x.samples.iter().zip(&y.samples) {
                assert_eq!(p.alt, q.alt, "{folder} {} at {}", x.name, p.t);
            }
        }
    }
}

/// A CSV export carries no parameters, so `auto` could choose differently on the two: the
/// same height reference is passed explicitly to both, each one in turn (`range` where the
/// export includes the rangefinder). The height above ground must agree too.
#[test]
fn fusing_a_binary_gives_the_track_of_its_csv_exports() {
    let mut ranged = 0;
    for (folder, file, stem) in PAIRS {
        for r in [HeightRef::Baro, HeightRef::Gnss, HeightRef::Range] {
            let mut params = Params::default();
            params.fusion.height_ref = r;
            let (b, c) = both(folder, file, stem);
            let downward = |l: &FlightLog| {
                l.ranges
                    .iter()
                    .any(|s| s.samples.iter().any(|x| x.downward()))
            };
            assert_eq!(downward(&b), downward(&c), "{folder}: rangefinder");
            if r == HeightRef::Range {
                if !downward(&c) {
                    continue;
                }
                ranged += 1;
            }
            // The forum log holds two flights: the longest of each, as `altfuse fuse` chooses.
            let mut b = altfuse::logs::select_flight(b, None).unwrap();
            let c = altfuse::logs::select_flight(c, None).unwrap();
            // The exports carry neither the autopilot's land detector (`EV`), which ends the
            // take-off window and places the ground-effect windows, nor `GND_EFFECT_COMP`:
            // the binary is compared without them.
            b.states.clear();
            b.parameters.remove("GND_EFFECT_COMP");
            let tb = fuse(&b, &params).unwrap();
            let tc = fuse(&c, &params).unwrap();
            assert_eq!(tb.summary.height_ref, tc.summary.height_ref, "{folder}");
            assert_eq!(tb.epochs.len(), tc.epochs.len(), "{folder}: epochs");
            assert_eq!(
                tb.summary.rangefinder.is_some(),
                tc.summary.rangefinder.is_some(),
                "{folder}"
            );
            let mut max_dh = 0.0f64;
            for (k, (x, y)) in tb.epochs.iter().zip(&tc.epochs).enumerate() {
                assert!((x.t - y.t).abs() <= 1e-9, "{folder}: t {} vs {}", x.t, y.t);
                max_dh = max_dh.max((x.h - y.h).abs());
                let (p, q) = (tb.above_ground_at(k), tc.above_ground_at(k));
                assert_eq!(p.is_some(), q.is_some(), "{folder} at {}", x.t);
                if let (Some(p), Some(q)) = (p, q) {
                    max_dh = max_dh.max((p.h - q.h).abs());
                }
            }
            println!(
                "{folder} ({}): {} epochs, max |Δh| = {max_dh:e} m",
                r.name(),
                tb.epochs.len()
            );
            assert!(
                max_dh <= 1e-6,
                "{folder} ({}): max |Δh| = {max_dh} m",
                r.name()
            );
        }
    }
    assert!(ranged >= 1, "no pair was fused with --height-ref range");
}

#[test]
#[ignore]
fn show_reports() {
    for (folder, file, stem) in PAIRS {
        let (b, c) = both(folder, file, stem);
        println!("=== {folder} binary\n{}", b.report());
        println!("=== {folder} csv\n{}", c.report());
    }
}

/// The message counts per type and the number of parameters of every binary log equal what
/// pyulog and pymavlink read (`tests/data/message_counts.json`, made by
/// `tests/data/count_messages.py`).
#[test]
fn message_counts_equal_pyulog_and_pymavlink() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/message_counts.json");
    let expected: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).expect("message_counts.json")).unwrap();
    let expected = expected.as_object().unwrap();
    let mut seen = 0;
    for folder in common::log_dirs() {
        for (name, bytes) in common::log_binaries(&folder) {
            let key = format!("{folder}/{name}");
            let want = expected.get(&key).unwrap_or_else(|| {
                panic!("{key} is not in message_counts.json: run count_messages.py")
            });
            let log = read_logs(
                &[InputFile {
                    name: &name,
                    bytes: &bytes,
                }],
                &ColumnMap::new(),
            )
            .unwrap();
            let ours = &log.files[0].messages;
            let theirs: std::collections::BTreeMap<String, usize> = want["counts"]
                .as_object()
                .unwrap()
                .iter()
                .map(|(k, v)| (k.clone(), v.as_u64().unwrap() as usize))
                .collect();
            assert_eq!(ours, &theirs, "{key}: counts per message type");
            assert_eq!(
                log.parameters.len() as u64,
                want["parameters"].as_u64().unwrap(),
                "{key}: parameters"
            );
            seen += 1;
        }
    }
    assert_eq!(
        seen,
        expected.len(),
        "every binary of message_counts.json is in tests/data"
    );
    assert_eq!(seen, 6);
}

#[test]
fn firmware_vehicle_and_height_parameters_are_extracted() {
    for (folder, file, firmware, vehicle, param, value) in [
        (
            "ap_copter344rc1_pixhawk1_log0036",
            "log_0036.bin",
            "APM:Copter V3.4.4-rc1",
            "Copter (QUAD)",
            "EK2_ALT_SOURCE",
            0.0,
        ),
        (
            "ap_copter346_pixhawk1_log0039",
            "log_0039.bin",
            "APM:Copter V3.4.6",
            "Copter (QUAD)",
            "EK2_ALT_M_NSE",
            3.0,
        ),
        (
            "ap_copter364_fmuv5_forum42329",
            "sample.bin",
            "ArduCopter V3.6.4",
            "Copter",
            "EK2_ALT_SOURCE",
            0.0,
        ),
        (
            "ap_phoenix_ubc_20180917_tlog",
            "2018-09-17_16-44-06.tlog",
            "APM:Copter V3.5.7",
            "Copter (QUAD)",
            "EK2_ALT_SOURCE",
            0.0,
        ),
        (
            "px4_aero_rangefinder_esc_status",
            "esc_status_log.ulg",
            "PX4 v1.9.0-beta",
            "PX4_FMU_V3",
            "EKF2_BARO_NOISE",
            2.0,
        ),
        (
            "px4_cubeorange_vtol_ground_pyulog",
            "sample_log_small.ulg",
            "PX4 v1.11.2-dev",
            "CUBEPILOT_CUBEORANGE",
            "EKF2_BARO_NOISE",
            3.5,
        ),
    ] {
        let b = binary(folder, file);
        let log = read_logs(&inputs(&b), &ColumnMap::new()).unwrap();
        assert_eq!(log.firmware.as_deref(), Some(firmware), "{folder}");
        assert!(
            log.vehicle
                .as_deref()
                .is_some_and(|v| v.starts_with(vehicle)),
            "{folder}: {:?}",
            log.vehicle
        );
        assert_eq!(log.parameters.get(param), Some(&value), "{folder}");
        let report = log.report();
        assert!(
            report.contains(&format!("{param} = {value}")),
            "{folder}: {report}"
        );
    }
}
