//! `altfuse::batch` over the real logs of `tests/data` and over a folder of bad flights: one row
//! per flight in path order, each successful row what fusing that flight alone gives (whatever
//! the thread count), the RMS against the autopilot's estimate as recomputed from the fused CSV
//! written to the out folder, and every bad flight (a folder with no log, an empty folder, a
//! garbage CSV, a FIFO, a binary log the readers do not read yet) an error row that does not
//! stop the others.
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::batch::{discover, run_batch, write_summary_csv, BatchOptions, FlightSummary};
use altfuse::export::{FUSED_AGL_COLUMNS, FUSED_COLUMNS};
use altfuse::fusion::{fuse, FusedTrack};
use altfuse::logs::{read_logs, ColumnMap, InputFile};
use altfuse::model::SensorKind;
use altfuse::params::Params;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A fresh, empty folder under cargo's temporary folder for integration tests.
fn scratch(name: &str) -> PathBuf {
    let dir =
        Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("batch_{name}_{}", std::process::id()));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Fuses one log folder's CSVs alone, as `altfuse fuse DIR/*.csv` does, each flight of the log
/// on its own (the forum log holds two).
fn fuse_alone(folder: &str) -> Vec<FusedTrack> {
    let files: Vec<(String, Vec<u8>)> = common::log_folder(folder)
        .into_iter()
        .filter(|(n, _)| n.ends_with(".csv"))
        .collect();
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect();
    let log = read_logs(&inputs, &ColumnMap::new()).unwrap();
    match log.flights().len() {
        1 => vec![fuse(&log, &Params::default()).unwrap()],
        n => (0..n)
            .map(|k| fuse(&log.flight(k).unwrap(), &Params::default()).unwrap())
            .collect(),
    }
}

/// Mean NIS of one sensor kind from the per-sensor summaries (each sensor's mean weighted by the
/// measurements it was taken over): another route than the batch's, over the innovations.
fn kind_nis(track: &FusedTrack, kind: SensorKind) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for s in track.sensors.iter().filter(|s| s.kind == kind) {
        let used = s.accepted - s.resets;
        sum += s.mean_nis * used as f64;
        n += used;
    }
    (n > 0).then(|| sum / n as f64)
}

fn close(a: Option<f64>, b: Option<f64>, what: &str, name: &str) {
    match (a, b) {
        (Some(a), Some(b)) => assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "{name}: {what} {a} != {b}"
        ),
        (a, b) => assert_eq!(a, b, "{name}: {what}"),
    }
}

#[test]
fn the_batch_over_tests_data_is_each_log_folder_fused_alone_in_path_order() {
    let root = PathBuf::from(common::LOGS);
    let one = run_batch(
        std::slice::from_ref(&root),
        &BatchOptions {
            threads: Some(1),
            ..BatchOptions::default()
        },
    )
    .unwrap();
    let two = run_batch(
        std::slice::from_ref(&root),
        &BatchOptions {
            threads: Some(2),
            ..BatchOptions::default()
        },
    )
    .unwrap();
    assert_eq!(one, two, "one thread and two give different rows");
    let mut summary = Vec::new();
    write_summary_csv(&one, &mut summary).unwrap();
    println!("{}", String::from_utf8(summary).unwrap());

    // `tests/data` itself has a CSV directly inside (the calibration table of `altfuse
    // calibrate`), so it is a flight too, the first in path order, and not one that fuses.
    let dirs = common::log_dirs();
    // One row per flight: the forum log's two flights (its README: two segments, 628 s apart)
    // are two rows.
    let expected: Vec<(&String, usize, FusedTrack)> = dirs
        .iter()
        .flat_map(|name| {
            fuse_alone(name)
                .into_iter()
                .enumerate()
                .map(move |(k, t)| (name, k + 1, t))
        })
        .collect();
    assert_eq!(one.len(), expected.len() + 1, "{one:#?}");
    assert_eq!(
        expected.len(),
        dirs.len() + 1,
        "only the forum log holds two flights"
    );
    let first = &one[0];
    assert_eq!(first.path, root.display().to_string());
    assert!(
        first.error.contains("calibration_example.csv"),
        "{}",
        first.error
    );
    for ((name, k, t), row) in expected.iter().zip(&one[1..]) {
        let name = name.as_str();
        assert_eq!(row.path, root.join(name).display().to_string());
        assert_eq!(row.flight, Some(*k), "{name}");
        assert!(row.error.is_empty(), "{name}: {}", row.error);
        let (a, b) = (t.epochs.first().unwrap(), t.epochs.last().unwrap());
        close(row.duration_s, Some(b.t - a.t), "duration", name);
        let max_h = t.epochs.iter().map(|e| e.h_rel).fold(f64::MIN, f64::max);
        close(row.max_height_m, Some(max_h), "max height", name);
        assert_eq!(row.resets, Some(t.summary.resets), "{name}");
        assert_eq!(row.warnings, Some(t.warnings.len()), "{name}");
        close(row.nis_gps, kind_nis(t, SensorKind::Gps), "GPS NIS", name);
        close(
            row.nis_baro,
            kind_nis(t, SensorKind::Baro),
            "baro NIS",
            name,
        );
        close(
            row.nis_accel,
            kind_nis(t, SensorKind::Accel),
            "accel NIS",
            name,
        );
        let used: Vec<String> = t
            .sensors
            .iter()
            .filter(|s| s.accepted > 0)
            .map(|s| s.name.clone())
            .collect();
        assert_eq!(row.sensors, used, "{name}");
        assert!(!row.sensors.is_empty(), "{name}");
        assert_eq!(
            row.rms_vs_ref_m.is_some(),
            t.h_ref.iter().any(Option::is_some)
        );
        // The CSV exports do not say which firmware or vehicle they come from.
        assert_eq!((row.firmware.as_str(), row.vehicle.as_str()), ("", ""));
        assert!(row.fused_csv.is_empty(), "no out folder, no file");
    }
}

#[test]
fn the_out_folder_has_one_fused_csv_per_flight_and_the_rms_is_that_of_its_columns() {
    let out = scratch("out");
    let rows = run_batch(
        &[PathBuf::from(common::LOGS)],
        &BatchOptions {
            out_dir: Some(out.clone()),
            ..BatchOptions::default()
        },
    )
    .unwrap();
    let ok: Vec<&FlightSummary> = rows.iter().filter(|r| r.error.is_empty()).collect();
    // One per flight: the forum log holds two.
    assert_eq!(ok.len(), common::log_dirs().len() + 1);
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let mut named: Vec<String> = ok.iter().map(|r| r.fused_csv.clone()).collect();
    named.sort();
    assert_eq!(files, named, "one file per successful flight, nothing else");
    let mut with_reference = 0;
    for row in &ok {
        let text = std::fs::read_to_string(out.join(&row.fused_csv)).unwrap();
        let header = text.lines().next().unwrap();
        // A log with a rangefinder adds the height above ground (the aero log).
        let ranged = row.path.contains("px4_aero_rangefinder");
        let want = if ranged {
            FUSED_AGL_COLUMNS.join(",")
        } else {
            FUSED_COLUMNS.join(",")
        };
        assert_eq!(header, want, "{}", row.path);
        let cols = common::read_columns(&text);
        let (t, h_rel) = (&cols["t"], &cols["h_rel"]);
        // Independently of the library: the mean difference removed, then the RMS.
        let d: Vec<f64> = cols["h_smooth"]
            .iter()
            .zip(&cols["h_ref"])
            .filter(|(_, r)| !r.is_nan())
            .map(|(s, r)| s - r)
            .collect();
        if d.is_empty() {
            assert_eq!(row.rms_vs_ref_m, None, "{}", row.path);
        } else {
            with_reference += 1;
            let m = d.iter().sum::<f64>() / d.len() as f64;
            let rms = (d.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / d.len() as f64).sqrt();
            let got = row.rms_vs_ref_m.unwrap();
            assert!(
                (got - rms).abs() <= 1e-9 * rms.max(1e-3),
                "{}: {got} != {rms}",
                row.path
            );
            println!("{}: RMS against the autopilot {rms:.3} m", row.path);
        }
        assert_eq!(row.duration_s, Some(t[t.len() - 1] - t[0]));
        assert_eq!(
            row.max_height_m,
            Some(h_rel.iter().copied().fold(f64::MIN, f64::max))
        );
    }
    assert!(
        with_reference >= 4,
        "{with_reference} logs with a reference"
    );
    std::fs::remove_dir_all(&out).ok();
}

fn copy_csvs(from: &str, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for (name, bytes) in common::log_folder(from) {
        if name.ends_with(".csv") {
            std::fs::write(to.join(name), bytes).unwrap();
        }
    }
}

fn mkfifo(path: &Path) {
    let status = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("run mkfifo");
    assert!(status.success(), "mkfifo {}", path.display());
}

#[test]
fn bad_flights_are_error_rows_and_the_good_ones_still_fuse() {
    let root = scratch("bad");
    let good = "px4_aero_rangefinder_esc_status";
    copy_csvs(good, &root.join("good"));
    // The same CSVs with a binary log beside them: the binary is their source, not a flight.
    copy_csvs(good, &root.join("mixed"));
    std::fs::write(root.join("mixed/log.ulg"), b"ULog\x01\x12\x35\x01junk").unwrap();
    std::fs::create_dir(root.join("empty")).unwrap();
    std::fs::create_dir(root.join("not_a_log")).unwrap();
    std::fs::write(root.join("not_a_log/notes.txt"), "flown on Tuesday\n").unwrap();
    std::fs::write(
        root.join("not_a_log/photo.jpg"),
        [0xFF, 0xD8, 0xFF, 0xE0, 0, 0x10],
    )
    .unwrap();
    std::fs::create_dir(root.join("garbage")).unwrap();
    std::fs::write(
        root.join("garbage/flight.csv"),
        "no,such\ncolumns,here\n1,2\n",
    )
    .unwrap();
    std::fs::create_dir(root.join("binary_csv")).unwrap();
    let noise: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    std::fs::write(root.join("binary_csv/flight.csv"), &noise).unwrap();
    // Binary logs on their own: one flight each (an error row until the binary readers land).
    std::fs::create_dir(root.join("bin")).unwrap();
    std::fs::write(root.join("bin/a.ulg"), b"ULog\x01\x12\x35\x01\x00\x00").unwrap();
    std::fs::write(root.join("bin/b.dat"), [0xA3, 0x95, 0x80, 0x80, 0x59, 0x00]).unwrap();
    // FIFOs: one named on the command line and found in the folder too, one in a folder.
    mkfifo(&root.join("lone.fifo"));
    std::fs::create_dir(root.join("pipes")).unwrap();
    mkfifo(&root.join("pipes/pipe.csv"));

    let paths = vec![root.clone(), root.join("lone.fifo")];
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let rows = run_batch(&paths, &BatchOptions::default());
        tx.send(rows).ok();
    });
    let rows = rx
        .recv_timeout(Duration::from_secs(300))
        .expect("the batch blocked (on a FIFO?)")
        .unwrap();

    let rel: Vec<String> = rows
        .iter()
        .map(|r| {
            Path::new(&r.path)
                .strip_prefix(&root)
                .unwrap()
                .display()
                .to_string()
        })
        .collect();
    assert_eq!(
        rel,
        [
            "bin/a.ulg",
            "bin/b.dat",
            "binary_csv",
            "empty",
            "garbage",
            "good",
            "lone.fifo",
            "mixed",
            "not_a_log",
            "pipes/pipe.csv"
        ]
    );
    let row = |name: &str| &rows[rel.iter().position(|r| r == name).unwrap()];
    for ok in ["good", "mixed"] {
        assert!(row(ok).error.is_empty(), "{ok}: {}", row(ok).error);
        assert!(row(ok).duration_s.unwrap() > 0.0);
    }
    let numbers = |r: &FlightSummary| FlightSummary {
        path: String::new(),
        ..r.clone()
    };
    assert_eq!(numbers(row("good")), numbers(row("mixed")));
    let expect = [
        ("bin/a.ulg", "not a ULog file"),
        ("bin/b.dat", "b.dat"),
        ("binary_csv", "flight.csv"),
        ("empty", "the folder is empty"),
        ("garbage", "flight.csv"),
        ("lone.fifo", "FIFO"),
        ("not_a_log", "notes.txt"),
        ("pipes/pipe.csv", "FIFO"),
    ];
    for (name, says) in expect {
        let r = row(name);
        assert!(r.error.contains(says), "{name}: {}", r.error);
        assert!(!r.error.contains('\n'), "{name}: {}", r.error);
        assert_eq!(
            (r.duration_s, r.resets, r.warnings, r.sensors.len()),
            (None, None, None, 0),
            "{name}"
        );
        println!("{name}: {}", r.error);
    }

    // The summary CSV: its header, one record per row, the errors read back as written.
    let mut csv_bytes = Vec::new();
    write_summary_csv(&rows, &mut csv_bytes).unwrap();
    let mut rdr = csv::Reader::from_reader(csv_bytes.as_slice());
    let header: Vec<String> = rdr.headers().unwrap().iter().map(str::to_owned).collect();
    assert_eq!(header, altfuse::batch::SUMMARY_COLUMNS);
    let records: Vec<csv::StringRecord> = rdr.records().map(Result::unwrap).collect();
    assert_eq!(records.len(), rows.len());
    for (rec, r) in records.iter().zip(&rows) {
        assert_eq!(&rec[0], r.path);
        assert_eq!(&rec[14], r.error);
        assert_eq!(rec[4].is_empty(), r.duration_s.is_none());
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn discovery_sorts_and_lists_a_flight_reached_twice_once() {
    let root = scratch("discover");
    copy_csvs("px4_rtk_static_baro_toothsmile", &root.join("b"));
    copy_csvs("px4_rtk_static_baro_toothsmile", &root.join("a/inner"));
    let flights = discover(&[root.join("b"), root.clone(), root.join("./a/inner")]);
    let rel: Vec<PathBuf> = flights
        .iter()
        .map(|f| f.path.strip_prefix(&root).unwrap().to_path_buf())
        .collect();
    assert_eq!(rel, [PathBuf::from("a/inner"), PathBuf::from("b")]);
    assert!(flights
        .iter()
        .all(|f| f.refused.is_none() && f.files.len() == 2));
    std::fs::remove_dir_all(&root).ok();
}
