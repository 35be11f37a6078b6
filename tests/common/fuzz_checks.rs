//! The properties the fuzz targets check, shared by `fuzz/fuzz_targets/*.rs` (libFuzzer, nightly)
//! and `tests/fuzz_regressions.rs` (stable `cargo test`, every file of `fuzz/regressions/`).
//!
//! Each `check_*` function takes the raw fuzz input, runs it through the library and panics when a
//! property is broken: a non-finite number in an output, a variance that is not positive (in the
//! filtered and smoothed runs, the simulation CSV's variance columns, a fused track), a number
//! the JSON output would write as `null`, a stream whose time does not advance, an empty error
//! message, a read error that names no input file, a parameter error that names no field path,
//! a log of several flights fused as one, a flight that spans a gap of over 10 minutes.
//! A panic inside the library is a failure in itself. On success it returns what happened, for
//! the regression test's table.
//!
//! Input layout of the `logs` target (so that one input can choose the file names and a column
//! map, and hold one or two files):
//!
//! | bytes | meaning |
//! |---|---|
//! | 0 | flags: bit 0 two files, bit 1 the first line of the rest is a column map |
//! | 1 | name of file A, an index into [`LOG_NAMES`] (modulo its length) |
//! | 2 | name of file B (two files only) |
//! | 3–4 | length of file A, u16 little-endian (two files only; clamped to what is left) |
//! | 5… | `[column map line \n]` file A `[`file B`]` |
//!
//! The `params` target takes the bytes as parameter JSON (lossy UTF-8).
#![allow(dead_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use altfuse::export::write_fused_csv;
use altfuse::fusion::{fuse, FusedTrack};
use altfuse::logs::{read_logs, select_flight, ColumnMap, FlightLog, InputFile, FLIGHT_GAP_S};
use altfuse::params::Params;
use altfuse::simulation::{simulate, Run};

/// File names the `logs` target chooses from: one or more per reader (PX4 `ulog2csv` topics,
/// ArduPilot `mavlogdump` message types, MAVLink telemetry types, generic tables) and the skipped
/// kinds (binary logs, documentation).
pub const LOG_NAMES: [&str; 32] = [
    "log_0_2024-1-1-00-00-00_sensor_baro_0.csv",
    "log_0_2024-1-1-00-00-00_vehicle_gps_position_0.csv",
    "log_0_2024-1-1-00-00-00_sensor_combined_0.csv",
    "log_0_2024-1-1-00-00-00_vehicle_air_data_0.csv",
    "log_0_2024-1-1-00-00-00_vehicle_attitude_0.csv",
    "log_0_2024-1-1-00-00-00_vehicle_local_position_0.csv",
    "log_0_2024-1-1-00-00-00_sensor_accel_0.csv",
    "log_0_2024-1-1-00-00-00_vehicle_global_position_0.csv",
    "flight_BARO.csv",
    "flight_GPS.csv",
    "flight_IMU.csv",
    "flight_GPA.csv",
    "flight_AHR2.csv",
    "flight_NKF1.csv",
    "flight_POS.csv",
    "flight_CTUN.csv",
    "tlog_SCALED_PRESSURE.csv",
    "tlog_GPS_RAW_INT.csv",
    "tlog_RAW_IMU.csv",
    "tlog_ATTITUDE.csv",
    "tlog_GLOBAL_POSITION_INT.csv",
    "tlog_merged_multi_type.csv",
    "table.csv",
    "table.txt",
    "notes.md",
    "flight.bin",
    "flight.ulg",
    "flight.tlog",
    "flight_IMU2.csv",
    "log_0_2024-1-1-00-00-00_sensor_baro_1.csv",
    "ekf.csv",
    "log_0_2024-1-1-00-00-00_vehicle_gps_position_1.csv",
];

/// Largest simulation the `params` target runs (samples); larger valid ones are only validated.
pub const MAX_SIM_SAMPLES: usize = 5000;

/// What one fuzz input led to.
#[derive(Debug)]
pub enum Outcome {
    /// The column map, the reader or the parameters refused the input (the message).
    Refused(String),
    /// Read, but the fusion refused it (the message).
    ReadNotFused {
        /// GPS + baro + accel streams read.
        streams: usize,
        /// The fusion's error.
        error: String,
    },
    /// Read and fused.
    Fused {
        /// GPS + baro + accel streams read.
        streams: usize,
        /// Fused epochs.
        epochs: usize,
    },
    /// Valid parameters (`simulated`: whether they were small enough to simulate).
    ValidParams {
        /// Whether [`simulate`] ran.
        simulated: bool,
    },
}

/// A decoded `logs` input.
#[derive(Debug)]
pub struct LogsInput<'a> {
    /// The column-map line, when the flag is set.
    pub map: Option<String>,
    /// One or two `(name, bytes)`.
    pub files: Vec<(&'static str, &'a [u8])>,
}

/// Splits a `logs` input into its column map and files (see the module docs); `None` when it is
/// shorter than the 5-byte header.
pub fn decode_logs_input(data: &[u8]) -> Option<LogsInput<'_>> {
    if data.len() < 5 {
        return None;
    }
    let flags = data[0];
    let name = |b: u8| LOG_NAMES[b as usize % LOG_NAMES.len()];
    let mut rest = &data[5..];
    let mut map = None;
    if flags & 2 != 0 {
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        map = Some(String::from_utf8_lossy(&rest[..end]).into_owned());
        rest = rest.get(end + 1..).unwrap_or(&[]);
    }
    let files = if flags & 1 != 0 {
        let len = (u16::from_le_bytes([data[3], data[4]]) as usize).min(rest.len());
        let (a, b) = rest.split_at(len);
        vec![(name(data[1]), a), (name(data[2]), b)]
    } else {
        vec![(name(data[1]), rest)]
    };
    Some(LogsInput { map, files })
}

fn assert_message(what: &str, msg: &str) {
    assert!(
        !msg.trim().is_empty(),
        "{what}: an error with an empty message"
    );
}

fn assert_finite(what: &str, v: f64) {
    assert!(v.is_finite(), "{what} is not finite: {v}");
}

fn assert_increasing(what: &str, t: impl Iterator<Item = f64>) {
    let mut last = f64::NEG_INFINITY;
    for (i, t) in t.enumerate() {
        assert_finite(&format!("{what} sample {i} time"), t);
        assert!(t > last, "{what}: sample {i} at t = {t} after t = {last}");
        last = t;
    }
}

/// Every sample of every stream is finite and every stream strictly increasing in time, as the
/// reader's documentation promises.
pub fn check_flight_log(log: &FlightLog) {
    assert_finite("time_origin", log.time_origin);
    for s in &log.gps {
        assert_increasing(&s.name, s.samples.iter().map(|x| x.t));
        for x in &s.samples {
            assert_finite(&format!("{} alt", s.name), x.alt);
            if let Some(v) = x.vacc {
                assert_finite(&format!("{} vacc", s.name), v);
            }
        }
    }
    for s in &log.baro {
        assert_increasing(&s.name, s.samples.iter().map(|x| x.t));
        for x in &s.samples {
            assert!(
                x.pressure_pa.is_some() || x.alt_m.is_some(),
                "{}: a baro sample with neither pressure nor altitude",
                s.name
            );
            for v in [x.pressure_pa, x.alt_m, x.temp_c].into_iter().flatten() {
                assert_finite(&format!("{} sample", s.name), v);
            }
        }
    }
    for s in &log.accel {
        assert_increasing(&s.name, s.samples.iter().map(|x| x.t));
        for x in &s.samples {
            for v in x.body {
                assert_finite(&format!("{} accel", s.name), v);
            }
        }
    }
    if let Some(s) = &log.attitude {
        assert_increasing(&s.name, s.samples.iter().map(|x| x.t));
        for x in &s.samples {
            assert_finite(&format!("{} roll", s.name), x.roll);
            assert_finite(&format!("{} pitch", s.name), x.pitch);
        }
    }
    for s in &log.reference {
        assert_increasing(&s.name, s.samples.iter().map(|x| x.t));
        for x in &s.samples {
            assert_finite(&format!("{} alt", s.name), x.alt);
        }
    }
    let _ = log.report();
}

/// The flights of a log ([`FlightLog::flights`]) are in time order and disjoint; a log of
/// several is never fused as one (the fusion refuses it, naming its files), and the longest
/// ([`select_flight`], as the CLI and the page pick it) is one flight whose measurements have no
/// gap over [`FLIGHT_GAP_S`]. Returns that flight.
pub fn one_flight(log: FlightLog) -> FlightLog {
    let spans = log.flights();
    for s in &spans {
        assert!(s.start.is_finite() && s.start <= s.end, "flight {s:?}");
    }
    for w in spans.windows(2) {
        assert!(w[0].end < w[1].start, "flights overlap: {spans:?}");
    }
    if spans.len() > 1 {
        let e = fuse(&log, &Params::default())
            .expect_err("a log of several flights was fused as one")
            .to_string();
        assert!(e.contains("flights"), "{e}");
    }
    let one = select_flight(log, None).expect("selecting the longest flight");
    assert!(one.flights().len() <= 1, "{:?}", one.flights());
    check_flight_log(&one);
    let mut t: Vec<f64> = one
        .gps
        .iter()
        .flat_map(|s| s.samples.iter().map(|x| x.t))
        .chain(one.baro.iter().flat_map(|s| s.samples.iter().map(|x| x.t)))
        .chain(one.accel.iter().flat_map(|s| s.samples.iter().map(|x| x.t)))
        .collect();
    t.sort_by(f64::total_cmp);
    for w in t.windows(2) {
        assert!(
            w[1] - w[0] <= FLIGHT_GAP_S,
            "one flight spans a gap of {} s",
            w[1] - w[0]
        );
    }
    one
}

/// Every number of a fused track is finite, and so is its CSV.
pub fn check_track(track: &FusedTrack) {
    for (k, e) in track.epochs.iter().enumerate() {
        let vals = [
            Some(e.t),
            Some(e.h),
            Some(e.v),
            Some(e.a),
            Some(e.b),
            Some(e.p_hh),
            Some(e.h_best),
            Some(e.p_hh_best),
            Some(e.h_rel),
            track.h_ref_at(k),
            track.above_ground_at(k).map(|a| a.h),
            track.above_ground_at(k).map(|a| a.sigma),
        ];
        for v in vals.into_iter().flatten() {
            assert_finite(&format!("fused epoch at t = {}", e.t), v);
        }
        assert!(
            e.p_hh > 0.0 && e.p_hh_best > 0.0,
            "fused epoch at t = {}: a variance that is not positive (p_hh {}, p_hh_best {})",
            e.t,
            e.p_hh,
            e.p_hh_best
        );
    }
    for c in [track.h_ref.len(), track.above_ground.len()] {
        assert!(
            c == 0 || c == track.epochs.len(),
            "a column of {c} for {} epochs",
            track.epochs.len()
        );
    }
    for r in &track.innovations {
        for v in [r.t, r.y, r.s, r.nis()] {
            assert_finite(&format!("innovation at t = {}", r.t), v);
        }
    }
    let s = &track.summary;
    assert_finite("summary mean height NIS", s.mean_height_nis);
    assert_finite("summary log-likelihood", s.log_likelihood);
    for x in &s.sensors {
        assert_finite(&format!("{} mean NIS", x.name), x.mean_nis);
    }
    if let Some(p) = &s.takeoff {
        for v in [
            p.t_start,
            p.t_end,
            p.plane.temperature,
            p.plane.pressure,
            p.plane.altitude,
        ] {
            assert_finite("take-off plane", v);
        }
    }
    let _ = s.to_string();
    let mut csv = Vec::new();
    write_fused_csv(track, &mut csv).expect("writing the fused CSV to memory");
    let csv = String::from_utf8(csv).expect("the fused CSV is UTF-8");
    assert!(
        !csv.contains("NaN") && !csv.contains("inf"),
        "the fused CSV has a non-finite number"
    );
}

/// The `logs` target: column map (optional), readers, then the fusion with default parameters.
pub fn check_logs_input(data: &[u8]) -> Outcome {
    let Some(input) = decode_logs_input(data) else {
        return Outcome::Refused("shorter than the header".into());
    };
    let map = match input.map.as_deref().map(ColumnMap::parse) {
        None => ColumnMap::default(),
        Some(Ok(m)) => m,
        Some(Err(e)) => {
            let msg = e.to_string();
            assert_message("ColumnMap::parse", &msg);
            return Outcome::Refused(msg);
        }
    };
    let files: Vec<InputFile> = input
        .files
        .iter()
        .map(|&(name, bytes)| InputFile { name, bytes })
        .collect();
    let log = match read_logs(&files, &map) {
        Ok(log) => log,
        Err(e) => {
            let msg = e.to_string();
            assert_message("read_logs", &msg);
            assert!(
                files.iter().any(|f| msg.contains(f.name)),
                "read_logs: the error names no input file: {msg}"
            );
            // A refused map entry is named, with the column it asked for.
            if msg.starts_with("invalid parameter `column map`") {
                assert!(
                    map.entries
                        .iter()
                        .any(|e| msg.contains(&format!("no column named `{}`", e.column))),
                    "read_logs: the map error names no entry of the map: {msg}"
                );
            }
            return Outcome::Refused(msg);
        }
    };
    // Every map entry of a read that succeeded names a column some file has: its name is in
    // that file's bytes (ignoring ASCII case). An entry naming no column is never ignored.
    for e in &map.entries {
        let needle = e.column.to_ascii_lowercase();
        assert!(
            files.iter().any(|f| f
                .bytes
                .to_ascii_lowercase()
                .windows(needle.len().max(1))
                .any(|w| w == needle.as_bytes())),
            "read_logs: the map entry `{}` names no column of the files, yet the read succeeded",
            e.column
        );
    }
    // Every input file has its report, first in the order given; a binary log adds one more per
    // table read from it (`log_0039.bin_GPS`), named after the file.
    let mut named = log.files.iter().map(|r| r.name.as_str()).peekable();
    for f in &files {
        assert_eq!(
            named.next(),
            Some(f.name),
            "a report per input file, in order"
        );
        while named
            .peek()
            .is_some_and(|n| n.len() > f.name.len() && n.starts_with(f.name))
        {
            named.next();
        }
    }
    assert_eq!(named.next(), None, "a report that belongs to no input file");
    check_flight_log(&log);
    let log = one_flight(log);
    let streams = log.gps.len() + log.baro.len() + log.accel.len();
    match fuse(&log, &Params::default()) {
        Ok(track) => {
            check_track(&track);
            Outcome::Fused {
                streams,
                epochs: track.epochs.len(),
            }
        }
        Err(e) => {
            let msg = e.to_string();
            assert_message("fuse", &msg);
            Outcome::ReadNotFused {
                streams,
                error: msg,
            }
        }
    }
}

/// Every number of a simulated run is finite and every filtered variance positive.
pub fn check_run(run: &Run) {
    for s in &run.samples {
        assert_finite("sample time", s.t);
        for v in s.truth {
            assert_finite(&format!("truth at t = {}", s.t), v);
        }
        for v in s.readings().into_iter().chain([s.baro_pressure]).flatten() {
            assert_finite(&format!("reading at t = {}", s.t), v);
        }
    }
    let out = &run.output;
    for (i, (f, s)) in out.filtered.iter().zip(&out.smoothed).enumerate() {
        for v in f.x.iter().chain(&f.var).chain(&s.x).chain(&s.var) {
            assert_finite(&format!("filter output {i}"), *v);
        }
        assert!(
            f.var.iter().all(|v| *v > 0.0),
            "filter output {i}: non-positive variance {:?}",
            f.var
        );
        assert!(
            s.var.iter().all(|v| *v > 0.0),
            "smoother output {i}: non-positive variance {:?}",
            s.var
        );
    }
    // What the CLI and the page write: the CSV (every variance column positive, no NaN) and the
    // metrics JSON (no number that serde_json would write as null).
    let csv = altfuse::export::simulation_csv(run).expect("the simulation CSV");
    assert!(
        !csv.contains("NaN") && !csv.contains("inf"),
        "the simulation CSV has a non-finite number"
    );
    // The simulation CSV has no quoted cells: a plain split reads it (the fuzz crate has no
    // CSV reader of its own).
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("the CSV header").split(',').collect();
    let variance: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("p_"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(variance.len(), 5, "p_hh, p_vv, p_aa, p_bb, p_hh_smooth");
    for (row, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "CSV row {row}: {line}");
        for &c in &variance {
            let v: f64 = cells[c].parse().expect("a number");
            assert!(
                v.is_finite() && v > 0.0,
                "CSV row {row}, column {}: variance {v}",
                header[c]
            );
        }
    }
    if let Err(e) = altfuse::export::to_json_checked(&run.metrics) {
        panic!("the metrics JSON: {e}");
    }
    for (i, inn) in out.innovations.iter().enumerate() {
        for x in inn.iter().flatten() {
            for v in [x.y, x.s, x.nis] {
                assert_finite(&format!("innovation {i}"), v);
            }
        }
    }
    for (i, v) in out.nees.iter().enumerate() {
        assert_finite(&format!("NEES {i}"), *v);
    }
    let m = &run.metrics;
    let mut vals = vec![
        m.settle,
        m.rmse.estimate.overall,
        m.rmse.estimate.after_settle,
        m.rmse.smoothed.overall,
        m.rmse.smoothed.after_settle,
        m.max_abs_error_after_settle,
        m.mean_nees,
        m.final_sigma_h,
    ];
    for r in [m.rmse.gps1, m.rmse.gps2, m.rmse.baro, m.rmse.gps_mean]
        .into_iter()
        .flatten()
    {
        vals.extend([r.overall, r.after_settle]);
    }
    vals.extend(
        [
            m.mean_nis.gps1,
            m.mean_nis.gps2,
            m.mean_nis.baro,
            m.mean_nis.accel,
            m.convergence_time,
        ]
        .into_iter()
        .flatten(),
    );
    for v in vals {
        assert_finite("a metric", v);
    }
}

/// The `params` target: JSON → [`Params`] → `validate` → round trip → [`simulate`] when small.
pub fn check_params_input(data: &[u8]) -> Outcome {
    let text = String::from_utf8_lossy(data);
    let p = match Params::from_json(&text) {
        Ok(p) => p,
        Err(e) => {
            let msg = e.to_string();
            assert_message("Params::from_json", &msg);
            // A wrong value in well-formed JSON: the error names the value's JSON path (but a
            // document that is no object at all has none to name).
            let data_error = [
                "invalid type",
                "invalid value",
                "invalid length",
                "unknown field",
                "unknown variant",
                "duplicate field",
                "missing field",
            ]
            .iter()
            .any(|k| msg.contains(k));
            // An unknown, duplicate or missing key of the top-level object has no path above
            // it: the message names the key itself.
            let top_level_key = msg.starts_with("parameters: unknown field `")
                || msg.starts_with("parameters: duplicate field `")
                || msg.starts_with("parameters: missing field `");
            if data_error && !top_level_key && !msg.starts_with("parameters: invalid type") {
                assert!(
                    msg.starts_with("parameters: `"),
                    "Params::from_json: the error names no field path: {msg}"
                );
            }
            return Outcome::Refused(msg);
        }
    };
    if let Err(e) = p.validate() {
        let msg = e.to_string();
        assert_message("Params::validate", &msg);
        // A validation error is about one field, and names it by its JSON path.
        match &e {
            altfuse::error::Error::InvalidParameter { name, .. } => {
                assert!(
                    name.contains('.') && msg.contains(&format!("`{name}`")),
                    "Params::validate: the error does not name a field path: {msg}"
                );
            }
            other => panic!("Params::validate: not an invalid-parameter error: {other:?}"),
        }
        return Outcome::Refused(msg);
    }
    let back = Params::from_json(&p.to_json()).expect("valid parameters re-read from to_json");
    assert_eq!(back, p, "valid parameters change through to_json/from_json");
    if p.samples() > MAX_SIM_SAMPLES {
        return Outcome::ValidParams { simulated: false };
    }
    match simulate(&p) {
        Ok(run) => check_run(&run),
        Err(e) => {
            let msg = e.to_string();
            assert_message("simulate", &msg);
            assert!(!msg.contains("NaN"), "simulate: unclear refusal: {msg}");
        }
    }
    Outcome::ValidParams { simulated: true }
}

/// Gives at most `n` bytes per read, so the binary readers see chunk boundaries everywhere.
struct Trickle<'a>(&'a [u8], usize);

impl std::io::Read for Trickle<'_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let n = self.0.len().min(out.len()).min(self.1);
        out[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        Ok(n)
    }
}

/// The first bytes of each binary log format, which [`check_binary_input`] puts before the
/// input so that the fuzzer starts inside a log the readers take: a ULog header (version 1,
/// start time 0), a DataFlash record header `A3 95` (the FMT type follows in the input or not),
/// and a tlog time stamp (2018) with a MAVLink 1 start byte.
pub const BINARY_PREFIXES: [&[u8]; 4] = [
    b"",
    b"ULog\x01\x12\x35\x01\0\0\0\0\0\0\0\0",
    b"\xA3\x95\x80",
    b"\x00\x05\x76\x1f\x2a\x3b\x4c\x5d\xFE",
];

/// The `logs` target, binary side: the input (after one byte that picks the chunk size, 1–97
/// bytes) behind each of [`BINARY_PREFIXES`], read as one streamed file in chunks. A log read
/// must pass [`check_flight_log`]; an error must name the file.
pub fn check_binary_input(data: &[u8]) -> Outcome {
    let Some((&c, body)) = data.split_first() else {
        return Outcome::Refused("empty".into());
    };
    let chunk = 1 + usize::from(c) % 97;
    let mut last = Outcome::Refused("no prefix".into());
    for prefix in BINARY_PREFIXES {
        let bytes: Vec<u8> = prefix.iter().chain(body).copied().collect();
        let name = "upload.log";
        let read = altfuse::logs::read_logs_streaming(
            &[name],
            &mut |_| {
                Ok(altfuse::logs::LogStream {
                    reader: Box::new(Trickle(&bytes, chunk)),
                    len: bytes.len() as u64,
                })
            },
            &ColumnMap::default(),
            &|p| assert!((0.0..=1.0).contains(&p), "progress {p}"),
        );
        last = match read {
            Ok(log) => {
                check_flight_log(&log);
                let streams = log.gps.len() + log.baro.len() + log.accel.len();
                one_flight(log);
                Outcome::ReadNotFused {
                    streams,
                    error: String::new(),
                }
            }
            Err(e) => {
                let msg = e.to_string();
                assert_message("binary read", &msg);
                assert!(msg.contains(name), "the error names no file: {msg}");
                Outcome::Refused(msg)
            }
        };
    }
    last
}
