//! Issue 14, time units and flights: a bare `time` column in µs or ns is read in the unit its
//! sample rate gives (a rate no unit explains is refused), a gap of over 10 minutes splits a log
//! into flights that are never fused as one, and two different logs given together are refused
//! (or, when one follows the other, are separate flights). Every fused variance stays finite
//! and positive. The committed cases are in `tests/corpus/hostile/` (its README lists them).
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::fusion::{fuse, FusedTrack};
use altfuse::logs::{read_logs, select_flight, ColumnMap, FlightLog, InputFile, Unit};
use altfuse::params::Params;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_altfuse");

fn corpus_path(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/corpus/hostile")
        .join(name);
    common::require(&p);
    p.display().to_string()
}

fn read_named(files: &[(String, Vec<u8>)]) -> altfuse::error::Result<FlightLog> {
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(name, bytes)| InputFile { name, bytes })
        .collect();
    read_logs(&inputs, &ColumnMap::new())
}

fn corpus_log(name: &str) -> altfuse::error::Result<FlightLog> {
    let bytes = std::fs::read(corpus_path(name)).unwrap();
    read_named(&[(name.to_owned(), bytes)])
}

/// Every variance of a track finite and positive, the filtered and the smoothed.
fn assert_spd(what: &str, t: &FusedTrack) {
    assert!(!t.epochs.is_empty(), "{what}: no epochs");
    for e in &t.epochs {
        assert!(e.p_hh.is_finite() && e.p_hh > 0.0, "{what}: {e:?}");
        let s = e.p_hh_best;
        assert!(s.is_finite() && s > 0.0, "{what}: {e:?}");
        assert!(e.h.is_finite() && e.h_best.is_finite(), "{what}: {e:?}");
    }
}

/// The corpus tables are 400 rows at 10 Hz of a 120 ± 5 m flight (GPS σ 1.5 m, baro σ 8 Pa).
#[test]
fn a_bare_time_column_in_us_or_ns_is_read_in_the_unit_its_rate_gives() {
    for (file, unit) in [
        ("generic_time_us.csv", Unit::Us),
        ("generic_time_ns.csv", Unit::Ns),
    ] {
        let log = corpus_log(file).unwrap();
        let time = log.files[0]
            .columns
            .iter()
            .find(|c| c.used_as == "time")
            .unwrap();
        assert_eq!(time.unit, unit, "{file}");
        let st = log.gps[0].stats();
        assert!((st.rate_hz.unwrap() - 10.0).abs() < 1e-6, "{file}: {st:?}");
        assert!((st.duration() - 39.9).abs() < 1e-6, "{file}: {st:?}");
        let said =
            format!("{file}: column `time`: time read as {unit}, inferred from the sample rate");
        assert!(
            log.warnings.iter().any(|w| w.starts_with(&said)),
            "{file}: {:#?}",
            log.warnings
        );
        let t = fuse(&log, &Params::default()).unwrap();
        assert_spd(file, &t);
        // Before: read as s (a step of 1e5 s), every GPS sample reset the filter.
        assert_eq!(t.summary.resets, 0, "{file}");
        assert!(t.summary.mean_height_nis < 2.0, "{file}: {}", t.summary);
        // The variance settles (GPS 100 m², baro 255 m²): far below either, far above 0.
        let last = t.epochs.last().unwrap();
        assert!(last.p_hh > 1.0 && last.p_hh < 100.0, "{file}: {last:?}");
    }
}

#[test]
fn a_time_column_whose_rate_no_unit_explains_is_refused_naming_file_and_column() {
    // A step of 10¹¹ (10 Hz in picoseconds): 10⁻² Hz even in ns.
    let e = corpus_log("generic_time_picoseconds.csv")
        .unwrap_err()
        .to_string();
    for needle in [
        "generic_time_picoseconds.csv",
        "column `time`",
        "in no time unit",
        "0.05 Hz–5 kHz",
    ] {
        assert!(e.contains(needle), "{needle}: {e}");
    }
    // A unit the map gives is taken, but a rate it makes implausible leaves the stream out,
    // and with nothing left the read is refused, saying why.
    let bytes = std::fs::read(corpus_path("generic_time_us.csv")).unwrap();
    let map = ColumnMap::parse("time=time:s").unwrap();
    let inputs = [InputFile {
        name: "us_as_s.csv",
        bytes: &bytes,
    }];
    let e = read_logs(&inputs, &map).unwrap_err().to_string();
    assert!(
        e.contains("us_as_s.csv") && e.contains("not in the unit it is read in"),
        "{e}"
    );
}

#[test]
fn a_gap_of_1e5_s_splits_the_log_and_fuse_refuses_to_fuse_both_as_one() {
    let log = corpus_log("generic_gap_1e5_s.csv").unwrap();
    // 200 rows at 10 Hz, 100 000 s, 200 more: by hand, 0–19.9 s and 100 020–100 039.9 s.
    let f = log.flights();
    assert_eq!(f.len(), 2, "{f:?}");
    assert!(f[0].start == 0.0 && (f[0].end - 19.9).abs() < 1e-6, "{f:?}");
    assert!((f[1].start - 100_020.0).abs() < 1e-6 && (f[1].end - 100_039.9).abs() < 1e-6);
    let e = fuse(&log, &Params::default()).unwrap_err().to_string();
    assert!(
        e.contains("generic_gap_1e5_s.csv") && e.contains("2 flights") && e.contains("--flight"),
        "{e}"
    );
    for k in [1, 2] {
        let one = select_flight(log.clone(), Some(k)).unwrap();
        assert_eq!(one.flights().len(), 1);
        assert_eq!(one.gps[0].samples.len(), 200);
        let t = fuse(&one, &Params::default()).unwrap();
        assert_spd(&format!("flight {k}"), &t);
        assert!(
            t.epochs.last().unwrap().t < 20.0,
            "flight {k} spans the gap"
        );
        assert_eq!(t.summary.resets, 0);
    }
}

/// The forum log's README (from `mavlogdump`): TimeUS 208.7–251.4 s and 879.4–909.3 s, nothing
/// logged for 628 s in between. Two flights.
#[test]
fn the_forum_log_is_two_flights_as_its_readme_says() {
    let files: Vec<(String, Vec<u8>)> = common::log_folder("ap_copter364_fmuv5_forum42329")
        .into_iter()
        .filter(|(n, _)| n.ends_with(".csv"))
        .collect();
    let log = read_named(&files).unwrap();
    let f = log.flights();
    assert_eq!(f.len(), 2, "{f:?}");
    let on_boot = |t: f64| log.time_origin + t;
    for (span, (a, b)) in f.iter().zip([(208.7, 251.4), (879.4, 909.3)]) {
        assert!((on_boot(span.start) - a).abs() < 0.1, "{span:?}");
        assert!((on_boot(span.end) - b).abs() < 0.1, "{span:?}");
    }
    let longest = select_flight(log, None).unwrap();
    assert!((longest.time_origin - 208.7).abs() < 0.1);
    let w = longest.warnings.last().unwrap();
    assert!(
        w.contains("2 flights") && w.contains("flight 1") && w.contains("the longest"),
        "{w}"
    );
    assert_spd(
        "forum flight 1",
        &fuse(&longest, &Params::default()).unwrap(),
    );
}

/// The tlog's frames (8-byte big-endian µs stamp + MAVLink v1/v2 frame), with `shift` µs added
/// to every stamp.
fn shifted_tlog(bytes: &[u8], shift: u64) -> Vec<u8> {
    let mut out = bytes.to_vec();
    let mut i = 0;
    while i + 10 <= out.len() {
        let ts = u64::from_be_bytes(out[i..i + 8].try_into().unwrap());
        out[i..i + 8].copy_from_slice(&(ts + shift).to_be_bytes());
        let len = usize::from(out[i + 9]);
        let frame = match out[i + 8] {
            0xFE => 6 + len + 2,
            0xFD => 10 + len + 2 + if out[i + 10] & 1 == 1 { 13 } else { 0 },
            m => panic!("not a clean tlog: byte {m:#x} at {i}"),
        };
        i += 8 + frame;
    }
    assert_eq!(i, out.len(), "the tlog ends mid-frame");
    out
}

/// One tlog recorded over two sessions 30 h apart (the vehicle rebooted in between): the real
/// tlog followed by itself 30 h later. The boot clock restarts, so the Unix time is used, and the
/// 30-h pause splits it into two flights, each fused alone with positive variances.
#[test]
fn a_tlog_paused_for_30_hours_is_two_flights() {
    let dir = "ap_phoenix_ubc_20180917_tlog";
    let tlog = common::log_file(dir, "2018-09-17_16-44-06.tlog");
    let mut both = tlog.clone();
    both.extend(shifted_tlog(&tlog, 30 * 3600 * 1_000_000));
    let log = read_named(&[("paused.tlog".into(), both)]).unwrap();
    assert_eq!(log.clock, altfuse::logs::Clock::UnixEpoch);
    let f = log.flights();
    assert_eq!(f.len(), 2, "{f:?}");
    assert!((f[1].start - f[0].start - 108_000.0).abs() < 1.0, "{f:?}");
    assert!(fuse(&log, &Params::default()).is_err());
    let alone = read_named(&[("one.tlog".into(), tlog)]).unwrap();
    let t_alone = fuse(&alone, &Params::default()).unwrap();
    for k in [1, 2] {
        let one = select_flight(log.clone(), Some(k)).unwrap();
        let t = fuse(&one, &Params::default()).unwrap();
        assert_spd(&format!("paused tlog flight {k}"), &t);
        // Each flight is the tlog alone.
        assert_eq!(t.epochs.len(), t_alone.epochs.len(), "flight {k}");
    }
}

/// The CSV exports of one ArduPilot log, with every `TimeUS` moved by `shift_us` and every
/// pressure by `dp` Pa: another log of the same vehicle.
fn other_copter_log(shift_us: i64, dp: f64) -> Vec<(String, Vec<u8>)> {
    common::log_folder("ap_copter346_pixhawk1_log0039")
        .into_iter()
        .filter(|(n, _)| n.ends_with("_BARO.csv") || n.ends_with("_GPS.csv"))
        .map(|(name, bytes)| {
            let text = String::from_utf8(bytes).unwrap();
            let mut lines = text.lines();
            let header: Vec<&str> = lines.next().unwrap().split(',').collect();
            let col = |h: &str| header.iter().position(|x| *x == h);
            let (tu, press, ts) = (col("TimeUS").unwrap(), col("Press"), col("timestamp"));
            let mut out = header.join(",") + "\n";
            for l in lines {
                let mut c: Vec<String> = l.split(',').map(str::to_owned).collect();
                c[tu] = (c[tu].parse::<i64>().unwrap() + shift_us).to_string();
                if let Some(p) = press {
                    c[p] = format!("{}", c[p].parse::<f64>().unwrap() + dp);
                }
                if let Some(ts) = ts {
                    c[ts] = format!("{}", c[ts].parse::<f64>().unwrap() + shift_us as f64 / 1e6);
                }
                out += &(c.join(",") + "\n");
            }
            (format!("other_{name}"), out.into_bytes())
        })
        .collect()
}

#[test]
fn two_logs_over_the_same_time_are_refused_naming_both_files() {
    let mut files = common::log_folder("ap_copter346_pixhawk1_log0039")
        .into_iter()
        .filter(|(n, _)| n.ends_with("_BARO.csv") || n.ends_with("_GPS.csv"))
        .collect::<Vec<_>>();
    // 30.5 s later on the boot clock: overlapping, no sample at the same time.
    files.extend(other_copter_log(30_500_017, 3.0));
    let e = read_named(&files).unwrap_err().to_string();
    assert!(
        e.contains("log_0039_") && e.contains("other_log_0039_"),
        "not both files: {e}"
    );
    assert!(
        e.contains("two different logs") && e.contains("altfuse batch"),
        "{e}"
    );
    // Given twice, one log is still one log (every sample kept once).
    let one = common::log_folder("ap_copter346_pixhawk1_log0039")
        .into_iter()
        .filter(|(n, _)| n.ends_with("_BARO.csv"))
        .collect::<Vec<_>>();
    let mut twice = one.clone();
    twice.push(("copy_of_BARO.csv".into(), one[0].1.clone()));
    let (a, b) = (read_named(&one).unwrap(), read_named(&twice).unwrap());
    assert_eq!(a.baro[0].samples, b.baro[0].samples);
}

#[test]
fn a_log_that_begins_after_another_ends_is_a_separate_flight() {
    let mut files = common::log_folder("ap_copter346_pixhawk1_log0039")
        .into_iter()
        .filter(|(n, _)| n.ends_with("_BARO.csv") || n.ends_with("_GPS.csv"))
        .collect::<Vec<_>>();
    // 200 s later on the boot clock (the log lasts about 95 s): less than 10 minutes after it.
    files.extend(other_copter_log(200_000_000, 0.0));
    let log = read_named(&files).unwrap();
    let f = log.flights();
    assert_eq!(f.len(), 2, "{f:?}");
    assert!(
        f[1].start - f[0].end < 600.0,
        "split by the break, not a gap: {f:?}"
    );
    assert!((f[1].start - f[0].start - 200.0).abs() < 0.5, "{f:?}");
    assert!(log
        .notes
        .iter()
        .any(|n| n.contains("the next log, a separate flight")));
    for k in [1, 2] {
        let t = fuse(
            &select_flight(log.clone(), Some(k)).unwrap(),
            &Params::default(),
        )
        .unwrap();
        assert_spd(&format!("flight {k}"), &t);
    }
}

#[test]
fn a_ulog_and_a_dataflash_log_together_are_refused() {
    let ulg = common::log_file("px4_aero_rangefinder_esc_status", "esc_status_log.ulg");
    let bin = common::log_file("ap_copter346_pixhawk1_log0039", "log_0039.bin");
    let e = read_named(&[("a.ulg".into(), ulg), ("b.bin".into(), bin)])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("a.ulg") && e.contains("b.bin") && e.contains("two different logs"),
        "{e}"
    );
}

fn run(args: &[&str]) -> std::process::Output {
    Command::new(BIN).args(args).output().unwrap()
}

#[test]
fn fuse_picks_the_longest_flight_or_the_one_asked_for_and_batch_writes_one_row_each() {
    let src = corpus_path("generic_gap_1e5_s.csv");
    let dir = std::env::temp_dir().join(format!("altfuse-flights-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("f.csv").display().to_string();
    let o = run(&["fuse", &src, "--out", &out]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("the log holds 2 flights") && err.contains("--flight N (1–2)"),
        "{err}"
    );
    let cols = common::read_columns(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(cols["t"].len(), 200);
    assert!(cols["p_hh"].iter().all(|&v| v.is_finite() && v > 0.0));
    assert!(cols["p_hh_smooth"]
        .iter()
        .all(|&v| v.is_finite() && v > 0.0));
    let o = run(&["fuse", &src, "--flight", "2", "--out", &out]);
    assert!(o.status.success());
    let o = run(&["fuse", &src, "--flight", "3", "--out", &out]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`flight` = 3") && err.contains("choose 1–2"),
        "{err}"
    );
    // µs and ns tables fuse with exit 0 and positive variances.
    for f in ["generic_time_us.csv", "generic_time_ns.csv"] {
        let o = run(&["fuse", &corpus_path(f), "--out", &out]);
        assert!(o.status.success(), "{f}");
        let cols = common::read_columns(&std::fs::read_to_string(&out).unwrap());
        assert_eq!(cols["t"].len(), 400, "{f}");
        assert!(
            cols["p_hh_smooth"]
                .iter()
                .all(|&v| v.is_finite() && v > 0.0),
            "{f}"
        );
    }
    let o = run(&["fuse", &corpus_path("generic_time_picoseconds.csv")]);
    assert_eq!(o.status.code(), Some(1));
    assert!(o.stdout.is_empty());
    // The batch: one row per flight, numbered.
    let o = run(&["batch", &src]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let rows: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 2, "{text}");
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(&r[1], (k + 1).to_string(), "{text}");
        assert_eq!(&r[14], "", "{text}");
        let d: f64 = r[4].parse().unwrap();
        assert!((d - 19.9).abs() < 1e-6, "{text}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
