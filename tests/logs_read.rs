//! Every real flight log in `tests/data/` read with all its files, checked against the numbers
//! its README states (rows, rates, spans, value ranges, units).
//!
//! The logs are part of the repository (`tests/data/SOURCES.md`): a missing one fails the test
//! that reads it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::logs::{
    read_logs, AccelAxes, AltFrame, Clock, ColumnMap, FlightLog, InputFile, LogFormat, Role,
    StreamStats, Unit, UnitSource,
};
use std::path::Path;

use common::{log_file as file, log_folder as folder};

fn inputs(data: &[(String, Vec<u8>)]) -> Vec<InputFile<'_>> {
    data.iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect()
}

fn read(data: &[(String, Vec<u8>)]) -> FlightLog {
    let log = read_logs(&inputs(data), &ColumnMap::new()).unwrap();
    println!("{}", log.report());
    log
}

/// The finite min and max of a sequence.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        assert!(v.is_finite(), "non-finite value {v}");
        (lo.min(v), hi.max(v))
    })
}

/// The values span `[lo, hi]` to within `tol` at both ends.
fn assert_span(what: &str, values: impl Iterator<Item = f64>, lo: f64, hi: f64, tol: f64) {
    let (min, max) = range(values);
    assert!(
        (min - lo).abs() <= tol && (max - hi).abs() <= tol,
        "{what}: range {min} .. {max}, expected {lo} .. {hi} (± {tol})"
    );
}

/// The rate is within 10 % of the README's.
fn assert_rate(what: &str, st: StreamStats, hz: f64) {
    let r = st.rate_hz.unwrap();
    assert!(
        (r - hz).abs() <= 0.1 * hz,
        "{what}: rate {r:.2} Hz, expected {hz} Hz ± 10 %"
    );
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Every stream strictly increasing in time, starting at t ≥ 0.
fn assert_monotonic(log: &FlightLog) {
    let check = |name: &str, t: Vec<f64>| {
        assert!(t.windows(2).all(|w| w[1] > w[0]), "{name} not increasing");
        assert!(
            t.first().map_or(true, |&t0| t0 >= 0.0),
            "{name} starts before 0"
        );
    };
    for s in &log.gps {
        check(&s.name, s.samples.iter().map(|x| x.t).collect());
    }
    for s in &log.baro {
        check(&s.name, s.samples.iter().map(|x| x.t).collect());
    }
    for s in &log.accel {
        check(&s.name, s.samples.iter().map(|x| x.t).collect());
    }
    for s in &log.reference {
        check(&s.name, s.samples.iter().map(|x| x.t).collect());
    }
    if let Some(a) = &log.attitude {
        check(&a.name, a.samples.iter().map(|x| x.t).collect());
    }
}

fn names<T>(v: &[T], f: impl Fn(&T) -> &str) -> Vec<&str> {
    v.iter().map(f).collect()
}

fn format_of(log: &FlightLog, file_suffix: &str) -> LogFormat {
    log.files
        .iter()
        .find(|f| f.name.ends_with(file_suffix))
        .unwrap_or_else(|| panic!("no file {file_suffix}"))
        .format
}

/// The format the one binary log of a folder is read as, alone and under a CSV name (so by its
/// content).
fn binary_format(folder: &str) -> LogFormat {
    let bins = common::log_binaries(folder);
    assert_eq!(bins.len(), 1, "{folder}");
    let log = read_logs(
        &[InputFile {
            name: "upload.csv",
            bytes: &bins[0].1,
        }],
        &ColumnMap::new(),
    )
    .unwrap();
    log.files[0].format
}

/// The whole span of all streams (s).
fn span(log: &FlightLog) -> f64 {
    let last = log
        .gps
        .iter()
        .map(|s| s.stats().last_t)
        .chain(log.baro.iter().map(|s| s.stats().last_t))
        .chain(log.accel.iter().map(|s| s.stats().last_t))
        .chain(log.reference.iter().map(|s| s.stats().last_t))
        .fold(0.0, f64::max);
    last
}

#[test]
fn px4_cubeorange_vtol_ground_pyulog() {
    let data = folder("px4_cubeorange_vtol_ground_pyulog");
    let log = read(&data);
    assert_monotonic(&log);
    assert_eq!(log.clock, Clock::Boot);
    // The binary log beside the exports is read natively (tests/binary_logs.rs compares the
    // two), recognised by its content.
    assert_eq!(
        binary_format("px4_cubeorange_vtol_ground_pyulog"),
        LogFormat::Binary(altfuse::logs::BinaryKind::ULog)
    );
    assert_eq!(format_of(&log, "README.md"), LogFormat::NotALog);
    for f in log.files.iter().filter(|f| f.name.ends_with(".csv")) {
        assert_eq!(f.format, LogFormat::Px4Csv, "{}", f.name);
    }
    // Topic data covers 20.3–26.8 s since boot (6.5 s).
    assert!((log.time_origin - 20.3).abs() < 0.05, "{}", log.time_origin);
    assert!((span(&log) - 6.5).abs() < 0.2, "{}", span(&log));

    assert_eq!(names(&log.gps, |g| &g.name), ["vehicle_gps_position_0"]);
    let gps = &log.gps[0];
    assert_eq!(gps.samples.len(), 32);
    assert_rate("gps", gps.stats(), 5.0);
    assert_eq!(gps.meta, AltFrame::Msl);
    assert_span(
        "gps alt (mm → m)",
        gps.samples.iter().map(|s| s.alt),
        62.938,
        66.814,
        1e-6,
    );
    assert!(gps.samples.iter().all(|s| s.fix_ok));
    // epv ≈ 7 m (5.2–7.0 in the file).
    assert_span(
        "gps vacc",
        gps.samples.iter().map(|s| s.vacc.unwrap()),
        5.222,
        6.984,
        1e-3,
    );

    assert_eq!(
        names(&log.baro, |b| &b.name),
        ["vehicle_air_data_0", "sensor_baro_0", "sensor_baro_1"]
    );
    let air = &log.baro[0];
    assert_eq!(air.samples.len(), 120);
    assert_rate("vehicle_air_data", air.stats(), 20.0);
    assert_eq!(air.meta.frame, AltFrame::StandardAtmosphere);
    assert_span(
        "air pressure",
        air.samples.iter().map(|s| s.pressure_pa.unwrap()),
        100_292.0,
        100_299.0,
        0.6,
    );
    assert_span(
        "air baro alt",
        air.samples.iter().map(|s| s.alt_m.unwrap()),
        85.8,
        86.4,
        0.05,
    );
    // 36.4 °C in the README; 36.37–36.75 in the file.
    assert_span(
        "air temp",
        air.samples.iter().map(|s| s.temp_c.unwrap()),
        36.37,
        36.75,
        0.005,
    );
    // sensor_baro is in hPa in this PX4 v1.11 log: detected, converted, and said.
    for (b, hpa, temp) in [(&log.baro[1], 1002.97, 36.5), (&log.baro[2], 1002.70, 25.8)] {
        assert_eq!(b.samples.len(), 6);
        assert_rate(&b.name, b.stats(), 1.0);
        let p = median(b.samples.iter().map(|s| s.pressure_pa.unwrap()).collect());
        assert!((p - hpa * 100.0).abs() < 5.0, "{}: {p}", b.name);
        let t = median(b.samples.iter().map(|s| s.temp_c.unwrap()).collect());
        assert!((t - temp).abs() < 0.25, "{}: {t}", b.name);
    }
    let baro0 = log
        .files
        .iter()
        .find(|f| f.name.ends_with("sensor_baro_0.csv"))
        .unwrap();
    let pcol = baro0
        .columns
        .iter()
        .find(|c| c.column == "pressure")
        .unwrap();
    assert_eq!(
        (pcol.unit, pcol.unit_source),
        (Unit::HPa, UnitSource::Magnitude)
    );
    assert!(
        baro0.notes.iter().any(|n| n.contains("hPa")),
        "{:?}",
        baro0.notes
    );

    assert_eq!(
        names(&log.accel, |a| &a.name),
        [
            "sensor_combined_0",
            "sensor_accel_0",
            "sensor_accel_1",
            "sensor_accel_2"
        ]
    );
    let imu = &log.accel[0];
    assert_eq!(imu.samples.len(), 1298);
    assert_eq!(imu.meta, AccelAxes::Xyz);
    assert_rate("sensor_combined", imu.stats(), 205.0);
    let z = median(imu.samples.iter().map(|s| s.body[2]).collect());
    assert!((z + 9.63).abs() < 0.05, "{z}");
    assert!(log.accel[1..].iter().all(|a| a.samples.len() == 6));

    assert_eq!(
        names(&log.reference, |r| &r.name),
        [
            "vehicle_local_position_0",
            "vehicle_local_position_0.dist_bottom"
        ]
    );
    // The EKF's height above ground (`dist_bottom`, all 636 rows valid): 0.10–0.198 m on the
    // ground, as pyulog reads it.
    let agl = &log.reference[1];
    assert_eq!(agl.meta.frame, AltFrame::Ground);
    assert_eq!(agl.samples.len(), 636);
    assert_span(
        "dist_bottom",
        agl.samples.iter().map(|s| s.alt),
        0.1,
        0.198,
        0.001,
    );
    let lp = &log.reference[0];
    assert_eq!(lp.samples.len(), 636);
    assert_rate("local position", lp.stats(), 100.0);
    // ref_alt = 0 (no global origin): −z above the EKF origin, 1.17 → 0.15 m while converging.
    assert_eq!(lp.meta.frame, AltFrame::Relative);
    assert_span(
        "local −z",
        lp.samples.iter().map(|s| s.alt),
        0.13,
        1.18,
        0.01,
    );
    assert!(log.attitude.is_none());
}

#[test]
fn px4_hexa_log376_flight() {
    let data = folder("px4_hexa_log376_flight_toothsmile");
    let log = read(&data);
    assert_monotonic(&log);
    assert!(log
        .files
        .iter()
        .all(|f| f.format == LogFormat::Px4Csv || f.name == "README.md"));
    assert_eq!(
        (
            log.gps.len(),
            log.baro.len(),
            log.accel.len(),
            log.reference.len()
        ),
        (1, 1, 1, 0)
    );
    // 717.1 → 874.8 s since boot.
    assert!((log.time_origin - 717.0).abs() < 0.2, "{}", log.time_origin);
    assert!((span(&log) - 157.8).abs() < 0.3, "{}", span(&log));

    let baro = &log.baro[0];
    assert_eq!(baro.samples.len(), 10_367);
    assert_rate("baro", baro.stats(), 88.0);
    assert_span(
        "pressure",
        baro.samples.iter().map(|s| s.pressure_pa.unwrap()),
        99_278.0,
        99_450.0,
        0.5,
    );
    assert_span(
        "baro alt",
        baro.samples.iter().map(|s| s.alt_m.unwrap()),
        157.3,
        171.8,
        0.05,
    );
    assert_span(
        "baro temp",
        baro.samples.iter().map(|s| s.temp_c.unwrap()),
        45.7,
        46.1,
        0.03,
    );
    // The one logging dropout of about 2.2 s.
    assert!(
        (baro.stats().max_gap_s - 2.2).abs() < 0.2,
        "{}",
        baro.stats().max_gap_s
    );

    let gps = &log.gps[0];
    assert_eq!(gps.samples.len(), 760);
    assert_rate("gps", gps.stats(), 5.0);
    assert_span(
        "gps alt",
        gps.samples.iter().map(|s| s.alt),
        246.280,
        258.476,
        1e-6,
    );
    assert_span(
        "gps vacc",
        gps.samples.iter().map(|s| s.vacc.unwrap()),
        0.89,
        0.99,
        0.005,
    );
    assert!(gps.samples.iter().all(|s| s.fix_ok)); // fix_type 4
                                                   // GPS MSL is about 89 m above the standard-atmosphere baro altitude at take-off.
    let d = gps.samples[0].alt - baro.samples[0].alt_m.unwrap();
    assert!((d - 89.0).abs() < 1.0, "{d}");

    let imu = &log.accel[0];
    assert_eq!(imu.samples.len(), 37_989);
    assert_rate("imu", imu.stats(), 250.0);
    let z = median(imu.samples.iter().map(|s| s.body[2]).collect());
    assert!((z + 9.64).abs() < 0.02, "{z}");
    assert_span(
        "imu z",
        imu.samples.iter().map(|s| s.body[2]),
        -47.7,
        23.7,
        0.05,
    );
}

#[test]
fn px4_rtk_static_baro() {
    let data = folder("px4_rtk_static_baro_toothsmile");
    let log = read(&data);
    assert_monotonic(&log);
    assert_eq!(
        (
            log.gps.len(),
            log.baro.len(),
            log.accel.len(),
            log.reference.len()
        ),
        (1, 1, 0, 0)
    );
    let baro = &log.baro[0];
    assert_eq!(baro.samples.len(), 32_241);
    assert_rate("baro", baro.stats(), 87.0);
    // baro 7.4–486.9 s since boot.
    assert!((log.time_origin - 7.4).abs() < 0.05);
    assert!((baro.stats().duration() - 479.5).abs() < 0.5);
    assert_span(
        "pressure",
        baro.samples.iter().map(|s| s.pressure_pa.unwrap()),
        98_762.0,
        98_816.0,
        0.5,
    );
    assert_span(
        "baro alt",
        baro.samples.iter().map(|s| s.alt_m.unwrap()),
        211.0,
        215.6,
        0.05,
    );
    let gps = &log.gps[0];
    assert_eq!(gps.samples.len(), 2267);
    assert_rate("gps", gps.stats(), 5.0);
    assert!(
        (gps.stats().max_gap_s - 13.0).abs() < 1.0,
        "{}",
        gps.stats().max_gap_s
    );
    // RTK fixed (epv ≈ 7 mm) for 2203 rows, altitude 265.3–266.8 m.
    let fixed: Vec<_> = gps
        .samples
        .iter()
        .filter(|s| s.vacc.unwrap() < 0.01)
        .collect();
    assert_eq!(fixed.len(), 2203);
    assert_span(
        "rtk alt",
        fixed.iter().map(|s| s.alt),
        265.284,
        266.842,
        1e-6,
    );
}

/// The three ArduPilot DataFlash folders share a layout.
struct ApExpect {
    folder: &'static str,
    baro_rows: usize,
    gps_rows: usize,
    imu_rows: usize,
    ekf_rows: usize,
    t0: f64,
    span: f64,
    baro_alt: (f64, f64),
    press: (f64, f64),
    gps_alt: (f64, f64),
    vacc: (f64, f64),
    pd_up: (f64, f64),
    max_gap: f64,
}

fn ardupilot(e: ApExpect) {
    let data = folder(e.folder);
    let log = read(&data);
    assert_monotonic(&log);
    assert_eq!(log.clock, Clock::Boot);
    for f in log.files.iter().filter(|f| f.name.ends_with(".csv")) {
        assert_eq!(f.format, LogFormat::ArduPilotCsv, "{}", f.name);
    }
    // The binary log beside the exports is read natively (tests/binary_logs.rs compares the
    // two), recognised by its content.
    assert_eq!(
        binary_format(e.folder),
        LogFormat::Binary(altfuse::logs::BinaryKind::DataFlash)
    );
    assert!(
        (log.time_origin - e.t0).abs() < 0.05,
        "{}: t0 {}",
        e.folder,
        log.time_origin
    );
    assert!(
        (span(&log) - e.span).abs() < 0.3,
        "{}: span {}",
        e.folder,
        span(&log)
    );

    assert_eq!(names(&log.baro, |b| &b.name), ["BARO"]);
    let b = &log.baro[0];
    assert_eq!(b.samples.len(), e.baro_rows);
    assert_rate("BARO", b.stats(), 10.0);
    assert_eq!(b.meta.frame, AltFrame::Relative);
    assert_span(
        "BARO.Alt",
        b.samples.iter().map(|s| s.alt_m.unwrap()),
        e.baro_alt.0,
        e.baro_alt.1,
        0.06,
    );
    assert_span(
        "BARO.Press",
        b.samples.iter().map(|s| s.pressure_pa.unwrap()),
        e.press.0,
        e.press.1,
        1.0,
    );
    assert!((b.stats().max_gap_s - e.max_gap).abs() < 0.5);

    assert_eq!(names(&log.gps, |g| &g.name), ["GPS"]);
    let g = &log.gps[0];
    assert_eq!(g.samples.len(), e.gps_rows);
    assert_rate("GPS", g.stats(), 5.0);
    assert!(g.samples.iter().all(|s| s.fix_ok));
    assert_span(
        "GPS.Alt",
        g.samples.iter().map(|s| s.alt),
        e.gps_alt.0,
        e.gps_alt.1,
        0.006,
    );
    // GPA.VAcc joined onto every GPS sample.
    assert_span(
        "GPA.VAcc",
        g.samples.iter().map(|s| s.vacc.unwrap()),
        e.vacc.0,
        e.vacc.1,
        0.006,
    );

    assert_eq!(names(&log.accel, |a| &a.name), ["IMU", "IMU2"]);
    for a in &log.accel {
        assert_eq!(a.samples.len(), e.imu_rows);
        assert_rate(&a.name, a.stats(), 25.0);
        let z = median(a.samples.iter().map(|s| s.body[2]).collect());
        assert!((-10.2..-9.4).contains(&z), "{} median z {z}", a.name);
    }

    assert_eq!(
        names(&log.reference, |r| &r.name),
        ["NKF1.PD", "POS.Alt", "CTUN.Alt"]
    );
    let pd = &log.reference[0];
    assert_eq!(pd.samples.len(), e.ekf_rows);
    assert_eq!(pd.meta.frame, AltFrame::Relative);
    assert_span(
        "−NKF1.PD",
        pd.samples.iter().map(|s| s.alt),
        e.pd_up.0,
        e.pd_up.1,
        0.06,
    );
    assert_eq!(log.reference[1].meta.frame, AltFrame::Msl);
    assert_eq!(log.reference[2].meta.frame, AltFrame::Relative);
    // CTUN.Alt is −PD: the same numbers.
    assert_span(
        "CTUN.Alt",
        log.reference[2].samples.iter().map(|s| s.alt),
        e.pd_up.0,
        e.pd_up.1,
        0.06,
    );
    // POS.Alt (MSL) lies near the GPS altitude.
    let pos = median(log.reference[1].samples.iter().map(|s| s.alt).collect());
    let gm = median(g.samples.iter().map(|s| s.alt).collect());
    assert!((pos - gm).abs() < 3.0, "{pos} vs {gm}");

    let att = log.attitude.as_ref().unwrap();
    assert_eq!(att.name, "NKF1");
    assert_eq!(att.samples.len(), e.ekf_rows);
    // Degrees converted to rad: a hovering quad's median |roll| is a few degrees at most, and
    // nothing exceeds π (log0036's crash tumbles to 105° = 1.83 rad).
    let med = median(att.samples.iter().map(|s| s.roll.abs()).collect());
    assert!(med < 0.1, "median |roll| {med}");
    assert!(att
        .samples
        .iter()
        .all(|s| s.roll.abs() < 3.2 && s.pitch.abs() < 1.6));
}

#[test]
fn ap_copter344rc1_pixhawk1_log0036() {
    ardupilot(ApExpect {
        folder: "ap_copter344rc1_pixhawk1_log0036",
        baro_rows: 1501,
        gps_rows: 753,
        imu_rows: 3755,
        ekf_rows: 1502,
        t0: 224.6,
        span: 150.7,
        baro_alt: (0.9, 14.6),
        press: (100_987.0, 101_144.0),
        gps_alt: (211.08, 224.53),
        vacc: (0.75, 0.98),
        pd_up: (0.88, 13.88),
        max_gap: 0.1,
    });
    // The crash: an AccX spike of 115 m/s².
    let data = folder("ap_copter344rc1_pixhawk1_log0036");
    let log = read_logs(&inputs(&data), &ColumnMap::new()).unwrap();
    let (_, max) = range(log.accel[0].samples.iter().map(|s| s.body[0]));
    assert!((max - 115.6).abs() < 0.1, "{max}");
    let (_, roll) = range(log.attitude.unwrap().samples.iter().map(|s| s.roll.abs()));
    assert!((roll - 105f64.to_radians()).abs() < 0.01, "{roll}");
}

#[test]
fn ap_copter346_pixhawk1_log0039() {
    ardupilot(ApExpect {
        folder: "ap_copter346_pixhawk1_log0039",
        baro_rows: 955,
        gps_rows: 478,
        imu_rows: 2388,
        ekf_rows: 955,
        t0: 80.47,
        span: 95.5,
        baro_alt: (1.0, 5.4),
        press: (99_296.1, 99_347.5),
        gps_alt: (145.67, 148.84),
        vacc: (1.2, 1.47),
        pd_up: (1.4, 5.1),
        max_gap: 0.1,
    });
}

#[test]
fn ap_copter364_fmuv5_forum42329() {
    ardupilot(ApExpect {
        folder: "ap_copter364_fmuv5_forum42329",
        baro_rows: 728,
        gps_rows: 365,
        imu_rows: 1820,
        ekf_rows: 728,
        t0: 208.66,
        // TimeUS 208.7 → 909.3 s, with a 628 s hole.
        span: 700.6,
        baro_alt: (1.64, 5.77),
        press: (103_000.0, 103_049.0),
        gps_alt: (45.12, 51.38),
        vacc: (0.93, 1.42),
        pd_up: (1.58, 4.95),
        max_gap: 628.0,
    });
}

#[test]
fn ap_phoenix_ubc_20180917_tlog() {
    let data = folder("ap_phoenix_ubc_20180917_tlog");
    let log = read(&data);
    assert_monotonic(&log);
    // The binary log beside the exports is read natively (tests/binary_logs.rs compares the
    // two), recognised by its content.
    assert_eq!(
        binary_format("ap_phoenix_ubc_20180917_tlog"),
        LogFormat::Binary(altfuse::logs::BinaryKind::Tlog)
    );
    assert_eq!(
        format_of(&log, "_merged_multi_type.csv"),
        LogFormat::MavlinkCsv
    );
    assert_eq!(
        format_of(&log, "_SCALED_PRESSURE.csv"),
        LogFormat::MavlinkCsv
    );
    assert_eq!(format_of(&log, "parsed_raw.csv"), LogFormat::Generic);
    // time_boot_ms restarts (the autopilot rebooted during the 28 s telemetry gap), so the set is
    // put on the ground station's Unix receive time, and that is said.
    assert_eq!(log.clock, Clock::UnixEpoch);
    assert!(
        log.warnings
            .iter()
            .any(|w| w.contains("restarts") && w.contains("line")),
        "{:?}",
        log.warnings
    );
    assert!((log.time_origin - 1_537_227_848.94).abs() < 0.01);
    assert!((span(&log) - 867.0).abs() < 1.0, "{}", span(&log));
    // The third-party export is on local clock time: left out of this set, with a warning.
    assert!(log
        .warnings
        .iter()
        .any(|w| w.contains("thirdparty") && w.contains("left out")));

    assert_eq!(
        names(&log.baro, |b| &b.name),
        ["SCALED_PRESSURE", "SCALED_PRESSURE2"]
    );
    assert_eq!(log.baro[0].samples.len(), 782);
    assert_eq!(log.baro[1].samples.len(), 783);
    for b in &log.baro {
        assert_rate(&b.name, b.stats(), 1.1);
        // hPa → Pa: 1008–1010 hPa.
        let (lo, hi) = range(b.samples.iter().map(|s| s.pressure_pa.unwrap()));
        assert!(lo > 100_770.0 && hi < 101_035.0, "{}: {lo} .. {hi}", b.name);
        assert!(b.samples.iter().all(|s| s.alt_m.is_none()));
    }
    // centi-°C → °C: 3575–4187.
    assert_span(
        "temperature",
        log.baro[0].samples.iter().map(|s| s.temp_c.unwrap()),
        35.75,
        41.87,
        1e-9,
    );
    // Duplicate streams from the per-type and the multi-type CSV were merged into one.
    assert_eq!(log.baro[0].sources.len(), 2);

    assert_eq!(names(&log.gps, |g| &g.name), ["GPS_RAW_INT"]);
    let g = &log.gps[0];
    assert_eq!(g.samples.len(), 786);
    assert_rate("gps", g.stats(), 1.1);
    // 0 before the fix (fix_type 0, 5 rows), then 81.53–111 m (the README's 85.56 is the first
    // fixed value; the file's minimum with fix_type 3 is 81 530 mm).
    assert_eq!(g.samples.iter().filter(|s| !s.fix_ok).count(), 5);
    assert!(g.samples.iter().filter(|s| !s.fix_ok).all(|s| s.alt == 0.0));
    assert_span(
        "gps alt",
        g.samples.iter().filter(|s| s.fix_ok).map(|s| s.alt),
        81.53,
        111.0,
        1e-9,
    );

    assert_eq!(
        names(&log.accel, |a| &a.name),
        ["RAW_IMU", "SCALED_IMU2", "SCALED_IMU3"]
    );
    assert_eq!(
        log.accel
            .iter()
            .map(|a| a.samples.len())
            .collect::<Vec<_>>(),
        [784, 783, 781]
    );
    // milli-g → m/s²: zacc ≈ −991 mg at rest.
    let z = median(log.accel[0].samples.iter().map(|s| s.body[2]).collect());
    assert!((z + 0.991 * 9.806_65).abs() < 0.15, "{z}");

    assert_eq!(
        names(&log.reference, |r| &r.name),
        [
            "GLOBAL_POSITION_INT.alt",
            "GLOBAL_POSITION_INT.relative_alt",
            "LOCAL_POSITION_NED.z"
        ]
    );
    let rel = &log.reference[1];
    assert_eq!(rel.samples.len(), 782);
    assert_span(
        "relative_alt",
        rel.samples.iter().map(|s| s.alt),
        -2.6,
        20.2,
        1e-9,
    );
    let lpn = &log.reference[2];
    assert_eq!(lpn.samples.len(), 526);
    assert_span(
        "−LOCAL_POSITION_NED.z",
        lpn.samples.iter().map(|s| s.alt),
        -2.61,
        20.2,
        0.01,
    );
    // LOCAL_POSITION_NED appears only once the EKF has an origin, from t + 259 s.
    assert!(
        (lpn.samples[0].t - 259.0).abs() < 1.0,
        "{}",
        lpn.samples[0].t
    );
    let att = log.attitude.as_ref().unwrap();
    assert_eq!((att.name.as_str(), att.samples.len()), ("ATTITUDE", 902));
}

#[test]
fn tlog_datalogger_export_alone() {
    let data = folder("ap_phoenix_ubc_20180917_tlog");
    let one: Vec<_> = data
        .into_iter()
        .filter(|(n, _)| n.starts_with("thirdparty_"))
        .collect();
    let log = read(&one);
    assert_eq!(log.files[0].format, LogFormat::Generic);
    assert_eq!(log.files[0].rows, 2442);
    assert_eq!(log.clock, Clock::LocalTime);
    // 9/17/2018 4:44:08 (a 12-hour clock, really 16:44 local).
    let origin = 17_791.0 * 86_400.0 + 4.0 * 3600.0 + 44.0 * 60.0 + 8.0;
    assert_eq!(log.time_origin, origin);
    // No GPS altitude, barometer or accelerometer; TERRAIN_REPORT.current_height is an estimate.
    assert!(log.gps.is_empty() && log.baro.is_empty() && log.accel.is_empty());
    assert_eq!(log.reference.len(), 1);
    let r = &log.reference[0];
    assert_eq!(r.meta.frame, AltFrame::Relative);
    // 1 s resolution with duplicated rows: at most one sample per second, the span 4:44:08–4:58:36.
    assert!(
        r.samples.len() <= 869 && r.samples.len() > 700,
        "{}",
        r.samples.len()
    );
    assert!((r.stats().duration() - 868.0).abs() < 1.0);
    assert!(log.warnings.iter().any(|w| w.contains("exact duplicate")));
    assert!(log.attitude.is_some());
}

#[test]
fn ap_plane_f3a_merged_csv() {
    let data = folder("ap_plane_f3a_kd0aij_merged_csv");
    let log = read(&data);
    assert_monotonic(&log);
    let f = log
        .files
        .iter()
        .find(|f| f.name == "ekfv3_test.csv")
        .unwrap();
    assert_eq!(f.format, LogFormat::Generic);
    assert_eq!(f.rows, 5998);
    // The empty columns are reported.
    let empty = f
        .notes
        .iter()
        .find(|n| n.starts_with("empty in every row"))
        .unwrap();
    for c in [
        "rpm_0",
        "rpm_1",
        "airspeed_1",
        "current_0",
        "current_3",
        "battery_0",
        "battery_1",
    ] {
        assert!(empty.contains(c), "{empty}");
    }
    assert!(matches!(log.clock, Clock::Table(_)));
    // time_flight: s since boot, 16.87 … 617.97.
    assert!((log.time_origin - 16.866).abs() < 0.001);
    for st in [
        log.gps[0].stats(),
        log.baro[0].stats(),
        log.accel[0].stats(),
    ] {
        assert_eq!(st.samples, 5998);
        assert_rate("merged", st, 10.0);
        assert!((st.duration() - 601.1).abs() < 0.2);
    }
    assert_eq!(names(&log.gps, |g| &g.name), ["altitude_gps"]);
    assert_eq!(log.gps[0].meta, AltFrame::Unknown);
    assert!((log.gps[0].samples[0].alt + 5.08).abs() < 1e-9);
    assert_span(
        "altitude_gps",
        log.gps[0].samples.iter().map(|s| s.alt),
        -6.23,
        378.45,
        1e-6,
    );
    assert_eq!(names(&log.baro, |b| &b.name), ["altitude_baro"]);
    assert!((log.baro[0].samples[0].alt_m.unwrap() + 0.422).abs() < 1e-3);
    assert!(log.baro[0].samples.iter().all(|s| s.pressure_pa.is_none()));
    let (_, top) = range(log.baro[0].samples.iter().map(|s| s.alt_m.unwrap()));
    assert!((top - 373.2).abs() < 0.05);
    assert_eq!(log.accel[0].meta, AccelAxes::Xyz);
    assert!((log.accel[0].samples[0].body[2] + 9.688).abs() < 1e-3);
    // position_z is NED down: negated into an up altitude, 384 m at the top.
    assert_eq!(log.reference.len(), 1);
    assert!((log.reference[0].samples[0].alt + 0.4877).abs() < 1e-3);
    let (_, top) = range(log.reference[0].samples.iter().map(|s| s.alt));
    assert!((top - 383.84).abs() < 0.01);
    let att = log.attitude.as_ref().unwrap();
    assert!(att
        .samples
        .iter()
        .all(|s| s.roll.abs() < 3.2 && s.pitch.abs() < 1.7)); // rad
}

// ---------------------------------------------------------------------------------------------
// The same flight in other units gives the same streams.
// ---------------------------------------------------------------------------------------------

/// Rewrites one column of a CSV with `f` (and renames it when `rename` is given).
fn rewrite(bytes: &[u8], column: &str, rename: Option<&str>, f: impl Fn(f64) -> f64) -> Vec<u8> {
    let text = std::str::from_utf8(bytes).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let k = header.split(',').position(|h| h == column).unwrap();
    let mut out = String::new();
    let new_header: Vec<&str> = header
        .split(',')
        .enumerate()
        .map(|(i, h)| if i == k { rename.unwrap_or(h) } else { h })
        .collect();
    out.push_str(&new_header.join(","));
    out.push('\n');
    for line in lines {
        let cells: Vec<String> = line
            .split(',')
            .enumerate()
            .map(|(i, c)| {
                if i == k {
                    format!("{}", f(c.parse::<f64>().unwrap()))
                } else {
                    c.to_owned()
                }
            })
            .collect();
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out.into_bytes()
}

fn one(name: &str, bytes: &[u8], map: &ColumnMap) -> FlightLog {
    read_logs(&[InputFile { name, bytes }], map).unwrap()
}

#[test]
fn sensor_baro_in_hpa_and_in_pa_gives_the_same_stream() {
    let hpa = file(
        "px4_cubeorange_vtol_ground_pyulog",
        "sample_log_small_sensor_baro_0.csv",
    );
    let pa = rewrite(&hpa, "pressure", None, |p| p * 100.0);
    let a = one(
        "sample_log_small_sensor_baro_0.csv",
        &hpa,
        &ColumnMap::new(),
    );
    let b = one("sample_log_small_sensor_baro_0.csv", &pa, &ColumnMap::new());
    assert_eq!(a.baro[0].samples.len(), 6);
    for (x, y) in a.baro[0].samples.iter().zip(&b.baro[0].samples) {
        assert_eq!(x.t, y.t);
        assert!((x.pressure_pa.unwrap() - y.pressure_pa.unwrap()).abs() < 1e-6);
    }
    let unit = |log: &FlightLog| {
        log.files[0]
            .columns
            .iter()
            .find(|c| c.column == "pressure")
            .unwrap()
            .unit
    };
    assert_eq!((unit(&a), unit(&b)), (Unit::HPa, Unit::Pa));
}

#[test]
fn gps_alt_in_mm_and_altitude_msl_m_give_the_same_stream() {
    let mm = file(
        "px4_hexa_log376_flight_toothsmile",
        "log_376_2018-11-1-10-18-58_vehicle_gps_position_0.csv",
    );
    let m = rewrite(&mm, "alt", Some("altitude_msl_m"), |a| a / 1000.0);
    let name = "log_376_2018-11-1-10-18-58_vehicle_gps_position_0.csv";
    let a = one(name, &mm, &ColumnMap::new());
    let b = one(name, &m, &ColumnMap::new());
    assert_eq!(a.gps[0].samples.len(), 760);
    assert_eq!(a.gps[0].samples.len(), b.gps[0].samples.len());
    for (x, y) in a.gps[0].samples.iter().zip(&b.gps[0].samples) {
        assert_eq!((x.t, x.vacc, x.fix_ok), (y.t, y.vacc, y.fix_ok));
        assert!((x.alt - y.alt).abs() < 1e-9);
    }
}

#[test]
fn ardupilot_baro_in_hpa_with_a_column_map_gives_the_same_stream() {
    let pa = file("ap_copter346_pixhawk1_log0039", "log_0039_BARO.csv");
    let hpa = rewrite(&pa, "Press", None, |p| p / 100.0);
    let a = one("log_0039_BARO.csv", &pa, &ColumnMap::new());
    let map = ColumnMap::new().with("Press", Role::BaroPressure, Some(Unit::HPa));
    let b = one("log_0039_BARO.csv", &hpa, &map);
    for (x, y) in a.baro[0].samples.iter().zip(&b.baro[0].samples) {
        assert_eq!((x.t, x.alt_m, x.temp_c), (y.t, y.alt_m, y.temp_c));
        assert!((x.pressure_pa.unwrap() - y.pressure_pa.unwrap()).abs() < 1e-6);
    }
    let c = b.files[0]
        .columns
        .iter()
        .find(|c| c.column == "Press")
        .unwrap();
    assert_eq!((c.unit, c.unit_source), (Unit::HPa, UnitSource::ColumnMap));
}

#[test]
fn generic_table_pressure_unit_by_magnitude_and_by_map() {
    let air = file(
        "px4_rtk_static_baro_toothsmile",
        "rtk_vehicle_air_data_0.csv",
    );
    // A renamed copy is no longer a PX4 topic: a generic table with `timestamp` in µs.
    let map: ColumnMap = "timestamp=time:us".parse().unwrap();
    let pa = one("baro_pa.csv", &air, &map);
    let hpa_bytes = rewrite(&air, "baro_pressure_pa", Some("static_pressure"), |p| {
        p / 100.0
    });
    let hpa = one("baro_hpa.csv", &hpa_bytes, &map);
    assert_eq!(pa.files[0].format, LogFormat::Generic);
    let reference = one("rtk_vehicle_air_data_0.csv", &air, &ColumnMap::new());
    let (x, y, r) = (&pa.baro[0], &hpa.baro[0], &reference.baro[0]);
    assert_eq!(x.samples.len(), 32_241);
    assert_eq!(y.samples.len(), x.samples.len());
    for ((a, b), c) in x.samples.iter().zip(&y.samples).zip(&r.samples) {
        assert!((a.t - c.t).abs() < 1e-9 && (b.t - c.t).abs() < 1e-9);
        assert!((a.pressure_pa.unwrap() - c.pressure_pa.unwrap()).abs() < 1e-6);
        assert!((b.pressure_pa.unwrap() - c.pressure_pa.unwrap()).abs() < 1e-6);
    }
    let u = hpa.files[0]
        .columns
        .iter()
        .find(|c| c.column == "static_pressure")
        .unwrap();
    assert_eq!((u.unit, u.unit_source), (Unit::HPa, UnitSource::Magnitude));
}

#[test]
fn a_binary_log_alone_is_read_by_its_content() {
    let ulg = file("px4_cubeorange_vtol_ground_pyulog", "sample_log_small.ulg");
    for name in ["sample_log_small.ulg", "upload.csv", "no_extension"] {
        let log = read_logs(&[InputFile { name, bytes: &ulg }], &ColumnMap::new()).unwrap();
        assert_eq!(
            log.files[0].format,
            LogFormat::Binary(altfuse::logs::BinaryKind::ULog),
            "{name}"
        );
        assert!(!log.baro.is_empty() && !log.gps.is_empty(), "{name}");
    }
    // Binary data that is none of the three logs is still refused, and says so.
    let junk: Vec<u8> = (0..4000u32).map(|i| (i * 7919 % 251) as u8).collect();
    let e = read_logs(
        &[InputFile {
            name: "upload.bin",
            bytes: &junk,
        }],
        &ColumnMap::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("DataFlash"), "{e}");
}

#[test]
fn a_bad_cell_names_file_line_and_column_or_leaves_the_file_out() {
    let baro = file("ap_copter346_pixhawk1_log0039", "log_0039_BARO.csv");
    let gps = file("ap_copter346_pixhawk1_log0039", "log_0039_GPS.csv");
    let text = String::from_utf8(baro).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    lines[9] = lines[9].replacen("99", "9x9", 1); // line 10, inside `Press`
    let bad = (lines.join("\n") + "\n").into_bytes();
    let e = read_logs(
        &[InputFile {
            name: "log_0039_BARO.csv",
            bytes: &bad,
        }],
        &ColumnMap::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("log_0039_BARO.csv, line 10, column `Press`: not a number"),
        "{e}"
    );
    // With another file that can carry the set, the bad one is left out with a warning.
    let log = read_logs(
        &[
            InputFile {
                name: "log_0039_BARO.csv",
                bytes: &bad,
            },
            InputFile {
                name: "log_0039_GPS.csv",
                bytes: &gps,
            },
        ],
        &ColumnMap::new(),
    )
    .unwrap();
    assert!(log.baro.is_empty() && log.gps.len() == 1);
    assert!(log
        .warnings
        .iter()
        .any(|w| w.contains("line 10") && w.contains("Press")));
    assert_eq!(log.files[0].format, LogFormat::Unreadable);
}

/// A 1-hour log with a 200 Hz IMU (720 000 rows of `sensor_combined`). Ignored by default
/// because a debug build is ~10× slower than release; run it with
/// `cargo test --release --test logs_read -- --ignored` (budget 1 s), or in debug (budget 10 s).
#[test]
#[ignore]
fn one_hour_of_200_hz_imu_parses_quickly() {
    use std::fmt::Write;
    let mut csv = String::from(
        "timestamp,gyro_rad[0],gyro_rad[1],gyro_rad[2],gyro_integral_dt,accelerometer_timestamp_relative,accelerometer_m_s2[0],accelerometer_m_s2[1],accelerometer_m_s2[2],accelerometer_integral_dt\n",
    );
    for i in 0..720_000u64 {
        let t = 1_000_000 + i * 5000;
        let z = -9.81 + (i % 97) as f64 * 1e-3;
        let _ = writeln!(
            csv,
            "{t},0.0005026654,-0.0006613289,0.002907477,5000,0,0.20591551,0.29812604,{z:.7},5000"
        );
    }
    let start = std::time::Instant::now();
    let log = one(
        "big_sensor_combined_0.csv",
        csv.as_bytes(),
        &ColumnMap::new(),
    );
    let took = start.elapsed().as_secs_f64();
    println!("{} MB, 720 000 rows: {took:.3} s", csv.len() / 1_000_000);
    assert_eq!(log.accel[0].samples.len(), 720_000);
    let budget = if cfg!(debug_assertions) { 10.0 } else { 1.0 };
    assert!(took < budget, "{took} s");
}

/// A reader that gives at most `piece` bytes per call, to put chunk boundaries everywhere.
struct Pieces<'a> {
    bytes: &'a [u8],
    piece: usize,
}

impl std::io::Read for Pieces<'_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let n = out.len().min(self.piece).min(self.bytes.len());
        out[..n].copy_from_slice(&self.bytes[..n]);
        self.bytes = &self.bytes[n..];
        Ok(n)
    }
}

/// Every log in `tests/data` and every file of the malformed corpus read as a stream (as the CLI and the
/// page read them), in pieces of several sizes, gives the same log or the same error as read
/// from memory.
#[test]
fn streamed_reading_equals_reading_from_memory() {
    let mut sets: Vec<Vec<(String, Vec<u8>)>> =
        common::log_dirs().iter().map(|n| folder(n)).collect();
    let bad = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/bad");
    let mut corpus: Vec<_> = std::fs::read_dir(&bad).unwrap().flatten().collect();
    corpus.sort_by_key(|e| e.file_name());
    for e in corpus {
        let bytes = std::fs::read(e.path()).unwrap();
        sets.push(vec![(e.file_name().to_string_lossy().into_owned(), bytes)]);
    }
    // A long file: many chunks of the streamed reader, a quoted cell across lines, CRLF.
    let mut long = b"timestamp,baro_pressure_pa,baro_alt_meter,note\r\n".to_vec();
    for i in 0..40_000u64 {
        let note = if i % 997 == 0 {
            "\"two\r\nlines\""
        } else {
            "x"
        };
        long.extend(
            format!(
                "{},{},{},{note}\r\n",
                1_000_000 + i * 10_000,
                101_325 - i % 50,
                i % 7
            )
            .bytes(),
        );
        if i % 5_003 == 0 {
            long.extend(b"\r\n");
        }
    }
    sets.push(vec![("long_vehicle_air_data_0.csv".into(), long.clone())]);
    long.extend(b"1,zz,3,x\n");
    sets.push(vec![("bad_vehicle_air_data_0.csv".into(), long)]);
    assert!(sets.len() > 30);
    for set in &sets {
        let names: Vec<&str> = set.iter().map(|(n, _)| n.as_str()).collect();
        let whole = read_logs(&inputs(set), &ColumnMap::new()).map_err(|e| e.to_string());
        for piece in [1 << 20, 65_536, 4093] {
            let streamed = altfuse::logs::read_logs_streaming(
                &names,
                &mut |i| {
                    Ok(altfuse::logs::LogStream {
                        reader: Box::new(Pieces {
                            bytes: &set[i].1,
                            piece,
                        }),
                        len: set[i].1.len() as u64,
                    })
                },
                &ColumnMap::new(),
                &|_| {},
            )
            .map_err(|e| e.to_string());
            assert!(
                format!("{whole:?}") == format!("{streamed:?}"),
                "{names:?} in pieces of {piece} bytes"
            );
        }
    }
}
