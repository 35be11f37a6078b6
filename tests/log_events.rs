//! Flight modes, logged messages, camera triggers and rangefinders: counted as pyulog and
//! pymavlink count them (`tests/data/message_counts.json`, `events`), the same from a binary
//! log and from its CSV exports (`tests/events/`), and read from the CSV layouts the firmware
//! versions write.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::logs::{read_logs, ColumnMap, FlightLog, InputFile, Severity};

fn read(files: &[(String, Vec<u8>)]) -> FlightLog {
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect();
    read_logs(&inputs, &ColumnMap::new()).unwrap()
}

fn events_file(name: &str) -> (String, Vec<u8>) {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/events")
        .join(name);
    common::require(&p);
    (name.to_owned(), std::fs::read(p).unwrap())
}

/// The events of every binary log equal pyulog's and pymavlink's counts, and the mode names
/// pymavlink gives (its own ArduPilot mode tables).
#[test]
fn event_counts_equal_pyulog_and_pymavlink() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/message_counts.json");
    common::require(&path);
    let expected: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let mut seen = 0;
    for folder in common::log_dirs() {
        for (name, bytes) in common::log_binaries(&folder) {
            let key = format!("{folder}/{name}");
            let want = &expected[&key]["events"];
            assert!(
                want.is_object(),
                "{key}: no `events` in message_counts.json"
            );
            let log = read(&[(name.clone(), bytes)]);
            let n = |k: &str| want[k].as_u64().unwrap() as usize;
            assert_eq!(log.modes.len(), n("modes"), "{key}: mode changes");
            assert_eq!(log.messages.len(), n("messages"), "{key}: messages");
            let photos: usize = log.photos.iter().map(|p| p.samples.len()).sum();
            let ranges: usize = log.ranges.iter().map(|p| p.samples.len()).sum();
            assert_eq!(photos, n("photos"), "{key}: camera triggers");
            assert_eq!(ranges, n("ranges"), "{key}: rangefinder samples");
            if let Some(names) = want["mode_names"].as_array() {
                let ours: Vec<&str> = log.modes.iter().map(|m| m.name.as_str()).collect();
                let theirs: Vec<&str> = names.iter().map(|v| v.as_str().unwrap()).collect();
                assert_eq!(ours, theirs, "{key}: mode names");
            }
            // Modes are changes, in time order.
            for w in log.modes.windows(2) {
                assert!(w[0].t <= w[1].t && w[0].number != w[1].number, "{key}");
            }
            seen += 1;
        }
    }
    assert_eq!(seen, 6);
}

/// The ULog with a rangefinder: `distance_sensor` 0.44–12.71 m (pyulog's min and max), range
/// 0.05–25 m, quality 90–100 %, looking down (orientation 25); `nav_state` 3 (AUTO_MISSION)
/// then 5 (AUTO_RTL).
#[test]
fn px4_rangefinder_and_modes_are_as_pyulog_reads_them() {
    let log = read(&[(
        "esc_status_log.ulg".into(),
        common::log_file("px4_aero_rangefinder_esc_status", "esc_status_log.ulg"),
    )]);
    assert_eq!(log.ranges.len(), 1);
    let r = &log.ranges[0];
    assert_eq!(r.name, "distance_sensor_0");
    let d: Vec<f64> = r.samples.iter().map(|s| s.distance).collect();
    let (lo, hi) = d
        .iter()
        .fold((f64::MAX, f64::MIN), |a, &x| (a.0.min(x), a.1.max(x)));
    assert!(
        (lo - 0.44).abs() < 1e-6 && (hi - 12.71).abs() < 1e-6,
        "{lo} {hi}"
    );
    assert!(r.samples.iter().all(|s| s.downward()
        && s.min == Some(0.05)
        && s.max == Some(25.0)
        && s.quality.is_some_and(|q| (90.0..=100.0).contains(&q))));
    let modes: Vec<(u32, &str)> = log
        .modes
        .iter()
        .map(|m| (m.number, m.name.as_str()))
        .collect();
    assert_eq!(modes, [(3, "AUTO_MISSION"), (5, "AUTO_RTL")]);
    // 5081572164 µs − the log's t = 0 (its earliest sensor sample).
    assert!((log.modes[0].t - (5081.572164 - log.time_origin)).abs() < 1e-9);
    assert!(log.report().contains("rangefinder samples: 361"));
}

/// The CSV exports of the events give what the binary gives: the same modes (number, name,
/// time), messages and ranges.
#[test]
fn csv_exports_give_the_binary_events() {
    for (folder, binary, stem, extra) in [
        (
            "ap_copter346_pixhawk1_log0039",
            "log_0039.bin",
            "log_0039",
            &["log_0039_MODE.csv", "log_0039_MSG.csv"][..],
        ),
        (
            "ap_phoenix_ubc_20180917_tlog",
            "2018-09-17_16-44-06.tlog",
            "2018-09-17_16-44-06",
            &[
                "2018-09-17_16-44-06_HEARTBEAT.csv",
                "2018-09-17_16-44-06_STATUSTEXT.csv",
            ][..],
        ),
        (
            "px4_aero_rangefinder_esc_status",
            "esc_status_log.ulg",
            "esc_status_log",
            &[
                "esc_status_log_vehicle_status_0.csv",
                "esc_status_log_distance_sensor_0.csv",
            ][..],
        ),
    ] {
        let b = read(&[(binary.to_owned(), common::log_file(folder, binary))]);
        let mut files: Vec<(String, Vec<u8>)> = common::log_folder(folder)
            .into_iter()
            .filter(|(n, _)| {
                n.starts_with(&format!("{stem}_")) && n.ends_with(".csv") && !n.contains("merged")
            })
            .collect();
        files.extend(extra.iter().map(|n| events_file(n)));
        let c = read(&files);
        assert!(!b.modes.is_empty(), "{folder}: modes");
        assert_eq!(b.modes.len(), c.modes.len(), "{folder}: modes");
        for (x, y) in b.modes.iter().zip(&c.modes) {
            assert_eq!((x.number, &x.name), (y.number, &y.name), "{folder}");
            assert!((x.t - y.t).abs() < 1e-6, "{folder}: {} vs {}", x.t, y.t);
        }
        assert_eq!(b.messages.len(), c.messages.len(), "{folder}: messages");
        for (x, y) in b.messages.iter().zip(&c.messages) {
            assert_eq!((&x.text, x.level), (&y.text, y.level), "{folder}");
            assert!((x.t - y.t).abs() < 1e-6, "{folder}");
        }
        assert_eq!(
            b.ranges,
            c.ranges
                .iter()
                .map(|r| altfuse::logs::RangeStream {
                    sources: b
                        .ranges
                        .first()
                        .map(|x| x.sources.clone())
                        .unwrap_or_default(),
                    ..r.clone()
                })
                .collect::<Vec<_>>(),
            "{folder}: ranges"
        );
    }
}

/// A minute of baro, so that a set of event tables has a clock.
fn baro() -> (String, Vec<u8>) {
    let mut s = String::from("timestamp,TimeUS,Alt,Press,Temp\n");
    for k in 0..600 {
        s += &format!(
            "{},{},{},101000,30\n",
            1.5e9 + k as f64 * 0.1,
            100_000_000 + k * 100_000,
            0.0
        );
    }
    ("a_BARO.csv".into(), s.into_bytes())
}

/// `CAM` as ArduPilot 3.6 logs it (no image number) and as newer firmware does (`I`, `Img`,
/// `R`, `P`, `Y`); `TRIG` with the same columns.
#[test]
fn camera_triggers_of_both_layouts() {
    let old = "timestamp,TimeUS,GPSTime,GPSWeek,Lat,Lng,Alt,RelAlt,GPSAlt,Roll,Pitch,Yaw\n\
        1500000001.0,101000000,310000000,2000,49.2600000,-123.2500000,182.31,80.02,181.9,1.2,-0.5,90\n\
        1500000003.0,103000000,310002000,2000,49.2601000,-123.2500000,182.45,80.11,182.0,1.1,-0.4,90\n";
    let new = "timestamp,TimeUS,I,Img,GPSTime,GPSWeek,Lat,Lng,Alt,RelAlt,GPSAlt,R,P,Y\n\
        1500000002.0,102000000,0,7,310001000,2000,49.26,-123.25,182.4,80.1,182.0,0,0,0\n\
        1500000004.0,104000000,0,8,310003000,2000,0,0,182.5,80.2,182.1,0,0,0\n";
    let log = read(&[
        baro(),
        ("x_CAM.csv".into(), old.as_bytes().to_vec()),
        ("y_TRIG.csv".into(), new.as_bytes().to_vec()),
    ]);
    let names: Vec<&str> = log.photos.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["CAM", "TRIG"]);
    let cam = &log.photos[0].samples;
    assert_eq!(cam.len(), 2);
    assert_eq!(cam[0].image, None);
    assert_eq!(cam[0].lat, Some(49.26));
    assert_eq!(cam[0].lon, Some(-123.25));
    assert_eq!(cam[0].alt_msl, Some(182.31));
    assert_eq!(cam[0].rel_alt, Some(80.02));
    assert_eq!(cam[0].gps_alt, Some(181.9));
    // TimeUS 101 s, the baro's first sample at 100 s.
    assert!((cam[0].t - 1.0).abs() < 1e-9);
    let trig = &log.photos[1].samples;
    assert_eq!(trig[0].image, Some(7));
    // 0, 0 is no position, not a place.
    assert_eq!((trig[1].lat, trig[1].lon), (None, None));
    assert_eq!(trig[1].alt_msl, Some(182.5));
    assert!(log.report().contains("camera triggers: 4 (CAM 2, TRIG 2)"));
}

/// `RFND` of ArduPilot 3.x (two sensors in one row) and 4.x (one row per instance), and a
/// distance logged in cm by mistake (1250): dropped and counted, not taken as 1.25 km.
#[test]
fn rangefinders_of_both_layouts_and_an_implausible_distance() {
    let old = "timestamp,TimeUS,Dist1,Orient1,Dist2,Orient2\n\
        1.0,101000000,1.25,25,0,0\n1.0,101100000,1.30,25,0,0\n1.0,101200000,1250,25,0,0\n";
    let new = "timestamp,TimeUS,Instance,Dist,Stat,Orient\n\
        1.0,101000000,0,2.5,4,25\n1.0,101000000,1,3.5,4,0\n1.0,101100000,0,2.6,4,25\n";
    let log = read(&[baro(), ("x_RFND.csv".into(), old.as_bytes().to_vec())]);
    assert_eq!(log.ranges.len(), 1);
    assert_eq!(log.ranges[0].name, "RFND[0]");
    let d: Vec<f64> = log.ranges[0].samples.iter().map(|s| s.distance).collect();
    assert_eq!(d, [1.25, 1.30]);
    assert!(
        log.warnings
            .iter()
            .any(|w| w.contains("1 `RFND[0]` row dropped") && w.contains("0–1000 m")),
        "{:?}",
        log.warnings
    );
    let log = read(&[baro(), ("y_RFND.csv".into(), new.as_bytes().to_vec())]);
    let names: Vec<&str> = log.ranges.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(names, ["RFND[0]", "RFND[1]"]);
    assert_eq!(log.ranges[0].samples.len(), 2);
    assert_eq!(log.ranges[0].samples[0].status, Some(4));
    assert!(log.ranges[0].samples[0].downward());
    assert!(!log.ranges[1].samples[0].downward());
}

/// MAVLink: DISTANCE_SENSOR in cm becomes m, its quality 0 is "unknown"; CAMERA_FEEDBACK's
/// degE7 becomes degrees; STATUSTEXT's severity sorts errors from warnings; a HEARTBEAT of the
/// ground station (type 6, autopilot 8) is not a mode.
#[test]
fn mavlink_units_severities_and_the_autopilots_heartbeat() {
    let ds = "timestamp,DISTANCE_SENSOR.time_boot_ms,DISTANCE_SENSOR.min_distance,DISTANCE_SENSOR.max_distance,DISTANCE_SENSOR.current_distance,DISTANCE_SENSOR.type,DISTANCE_SENSOR.id,DISTANCE_SENSOR.orientation,DISTANCE_SENSOR.covariance,DISTANCE_SENSOR.signal_quality\n\
        1500000001.0,1000,20,4000,1234,0,0,25,0,0\n1500000001.1,1100,20,4000,1240,0,0,25,0,80\n";
    let cf = "timestamp,CAMERA_FEEDBACK.time_usec,CAMERA_FEEDBACK.lat,CAMERA_FEEDBACK.lng,CAMERA_FEEDBACK.alt_msl,CAMERA_FEEDBACK.alt_rel,CAMERA_FEEDBACK.img_idx\n\
        1500000002.0,0,492600000,-1232500000,182.5,80.25,3\n";
    let st = "timestamp,STATUSTEXT.severity,STATUSTEXT.text\n\
        1500000003.0,4,EKF variance\n1500000004.0,2,PreArm: Throttle below Failsafe\n1500000005.0,6,Mission: 1 WP\n";
    let hb = "timestamp,HEARTBEAT.type,HEARTBEAT.autopilot,HEARTBEAT.base_mode,HEARTBEAT.custom_mode,HEARTBEAT.system_status\n\
        1500000001.0,2,3,81,0,3\n1500000001.5,6,8,0,5,0\n1500000002.0,2,3,81,5,3\n1500000003.0,2,3,81,5,3\n";
    let log = read(&[
        baro(),
        ("a_DISTANCE_SENSOR.csv".into(), ds.as_bytes().to_vec()),
        ("a_CAMERA_FEEDBACK.csv".into(), cf.as_bytes().to_vec()),
        ("a_STATUSTEXT.csv".into(), st.as_bytes().to_vec()),
        ("a_HEARTBEAT.csv".into(), hb.as_bytes().to_vec()),
    ]);
    let r = &log.ranges[0].samples;
    assert_eq!(r[0].distance, 12.34);
    assert_eq!((r[0].min, r[0].max), (Some(0.2), Some(40.0)));
    assert_eq!((r[0].quality, r[1].quality), (None, Some(80.0)));
    let p = &log.photos[0].samples[0];
    assert_eq!(
        (p.lat, p.lon, p.image),
        (Some(49.26), Some(-123.25), Some(3))
    );
    assert_eq!((p.alt_msl, p.rel_alt), (Some(182.5), Some(80.25)));
    let sev: Vec<Severity> = log.messages.iter().map(|m| m.severity()).collect();
    assert_eq!(sev, [Severity::Warning, Severity::Error, Severity::Info]);
    // ArduCopter (MAV_TYPE 2, autopilot 3): 0 STABILIZE, 5 LOITER.
    let modes: Vec<(&str, f64)> = log.modes.iter().map(|m| (m.name.as_str(), m.t)).collect();
    assert_eq!(modes.len(), 2);
    assert_eq!(modes[0].0, "STABILIZE");
    assert_eq!(modes[1].0, "LOITER");
    assert!((modes[1].1 - 2.0).abs() < 1e-6, "{modes:?}");
}

/// Hostile text: control characters dropped, a very long message cut, a non-number mode an
/// error naming the file, the line and the column.
#[test]
fn hostile_event_tables() {
    let long = "x".repeat(5000);
    let msg =
        format!("timestamp,TimeUS,Message\n1.0,101000000,bad\u{7}bell\n1.0,101100000,{long}\n");
    let log = read(&[baro(), ("a_MSG.csv".into(), msg.into_bytes())]);
    assert_eq!(log.messages[0].text, "badbell");
    assert!(log.messages[1].text.chars().count() <= 201);
    let mode = b"timestamp,TimeUS,Mode,ModeNum,Rsn\n1.0,101000000,LOITER,5,1\n".to_vec();
    let inputs = [baro(), ("a_MODE.csv".to_owned(), mode)];
    let files: Vec<InputFile> = inputs
        .iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect();
    let log = read_logs(&files, &ColumnMap::new()).unwrap();
    let w = log.warnings.join("\n");
    assert!(
        w.contains("a_MODE.csv") && w.contains("line 2") && w.contains("Mode"),
        "{w}"
    );
    assert!(log.modes.is_empty());
}

/// The autopilot's land-detector and arming states of the binary logs, change by change,
/// against what pyulog 1.3.0 (`vehicle_land_detected` `landed` / `maybe_landed` /
/// `ground_contact`, `vehicle_status.arming_state`) and pymavlink 2.4.50 (`EV.Id` 10, 11, 17,
/// 18, 28; the autopilot's `HEARTBEAT.base_mode & 128`) give: the same states in the same order
/// at the same times (boot-clock µs; the tlog's receive times put on the log's clock by one
/// offset, so its intervals are compared). The F3A, hexa, RTK and survey exports carry none.
#[test]
fn the_autopilots_land_and_arming_states_equal_pyulog_and_pymavlink() {
    use altfuse::logs::VehicleState::{self, *};
    type Want = &'static [(f64, VehicleState)];
    let cases: [(&str, Want, bool); 6] = [
        (
            "px4_aero_rangefinder_esc_status",
            &[
                (5080.501645, InAir),
                (5081.572164, Armed),
                (5118.748058, GroundContact),
                (5119.368186, Landed),
                (5120.372183, Disarmed),
            ],
            true,
        ),
        (
            "px4_cubeorange_vtol_ground_pyulog",
            &[
                (19.501444, Landed),
                (20.220673, Armed),
                (22.673775, GroundContact),
                (22.732534, InAir),
                (23.265308, GroundContact),
                (23.51938, MaybeLanded),
                (23.822439, Landed),
                (25.829736, Disarmed),
            ],
            true,
        ),
        (
            "ap_copter344rc1_pixhawk1_log0036",
            &[
                (224.602238, Armed),
                (228.075573, InAir),
                (374.467539, MaybeLanded),
                (375.270177, Landed),
                (375.310169, Disarmed),
            ],
            true,
        ),
        (
            "ap_copter346_pixhawk1_log0039",
            &[
                (80.472319, Armed),
                (84.634760, InAir),
                (173.605198, MaybeLanded),
                (174.407906, Landed),
                (175.995102, Disarmed),
            ],
            true,
        ),
        (
            "ap_copter364_fmuv5_forum42329",
            &[
                (208.573026, Armed),
                (214.281666, InAir),
                (250.624381, MaybeLanded),
                (251.426693, Landed),
                (251.429357, Disarmed),
                (879.332458, Armed),
                (886.919313, InAir),
                (908.524376, MaybeLanded),
                (909.326727, Landed),
                (909.336590, Disarmed),
            ],
            true,
        ),
        (
            "ap_phoenix_ubc_20180917_tlog",
            &[
                (1537227848.949, Disarmed),
                (1537228090.419, Armed),
                (1537228118.551, Disarmed),
                (1537228138.121, Armed),
                (1537228210.584, Disarmed),
                (1537228274.46, Armed),
                (1537228346.414, Disarmed),
                (1537228384.462, Armed),
                (1537228456.632, Disarmed),
                (1537228490.035, Armed),
                (1537228568.9, Disarmed),
                (1537228613.901, Armed),
                (1537228685.208, Disarmed),
            ],
            false,
        ),
    ];
    for (folder, want, same_clock) in cases {
        let bin = common::log_binaries(folder);
        assert_eq!(bin.len(), 1, "{folder}");
        let log = read(&bin);
        let got: Vec<(f64, VehicleState)> = log
            .states
            .iter()
            .map(|c| (c.t + log.time_origin, c.state))
            .collect();
        let states = |v: &[(f64, VehicleState)]| v.iter().map(|x| x.1).collect::<Vec<_>>();
        assert_eq!(states(&got), states(want), "{folder}");
        let off = if same_clock {
            0.0
        } else {
            got[0].0 - want[0].0
        };
        for (g, w) in got.iter().zip(want) {
            assert!((g.0 - off - w.0).abs() < 2e-3, "{folder}: {g:?} vs {w:?}");
        }
        assert!(log.report().contains("autopilot states:"), "{folder}");
    }
    for folder in [
        "ap_plane_f3a_kd0aij_merged_csv",
        "px4_hexa_log376_flight_toothsmile",
        "px4_rtk_static_baro_toothsmile",
        "synthetic_survey",
    ] {
        assert!(
            read(&common::log_folder(folder)).states.is_empty(),
            "{folder}"
        );
    }
}
