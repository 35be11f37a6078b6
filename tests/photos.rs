//! The photography altitude of every photo ([`altfuse::photos`]): on a synthetic survey with
//! known truth, and on a real ArduCopter 3.6.4 log's export with a CAM table added.
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod survey;

use altfuse::fusion::{fuse, FusedTrack};
use altfuse::logs::{read_logs, ColumnMap, InputFile};
use altfuse::params::Params;
use altfuse::photos::{geo_txt, photo_table, photos_csv, PhotoOptions, PhotoTable};
use std::path::{Path, PathBuf};

fn data(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(rel)
}

fn table_of(files: &[(String, Vec<u8>)], params: &Params) -> PhotoTable {
    track_and_table(files, params).1
}

fn track_and_table(files: &[(String, Vec<u8>)], params: &Params) -> (FusedTrack, PhotoTable) {
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect();
    // The forum log holds two flights (a 628 s pause): its longest, as `altfuse photos` takes.
    let log = altfuse::logs::select_flight(
        read_logs(&inputs, &ColumnMap::default()).expect("the log reads"),
        None,
    )
    .expect("a flight");
    let track = fuse(&log, params).expect("the log fuses");
    let table = photo_table(&log, &track, &PhotoOptions::default()).expect("the photos are placed");
    (track, table)
}

fn survey_files(gps: survey::GpsError) -> Vec<(String, Vec<u8>)> {
    survey::tables_with(gps)
        .into_iter()
        .map(|(n, t)| (n, t.into_bytes()))
        .collect()
}

/// The committed copy the page test uploads is the generator's output, byte for byte
/// (`ALTFUSE_WRITE_SURVEY=1 cargo test --test photos` rewrites it).
#[test]
fn committed_survey_is_the_generators() {
    let dir = data("synthetic_survey");
    for (name, text) in survey::tables() {
        let path = dir.join(&name);
        if std::env::var_os("ALTFUSE_WRITE_SURVEY").is_some() {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &text).unwrap();
        }
        let committed = std::fs::read_to_string(&path)
            .unwrap_or_else(|e| panic!("fixture {} is missing: {e}", path.display()));
        assert!(
            committed == text,
            "{} differs from the generator",
            path.display()
        );
    }
}

struct Errors {
    rms: f64,
    max: f64,
    within_2s: f64,
    n: usize,
}

fn errors(pairs: &[(f64, f64, f64)]) -> Errors {
    let n = pairs.len();
    let sq: f64 = pairs.iter().map(|(e, t, _)| (e - t).powi(2)).sum();
    Errors {
        rms: (sq / n as f64).sqrt(),
        max: pairs
            .iter()
            .map(|(e, t, _)| (e - t).abs())
            .fold(0.0, f64::max),
        within_2s: pairs
            .iter()
            .filter(|(e, t, s)| (e - t).abs() <= 2.0 * s)
            .count() as f64
            / n as f64,
        n,
    }
}

struct Survey {
    msl: Errors,
    rel: Errors,
    autopilot: Errors,
    mean_sigma: f64,
}

/// The photo heights of the survey against the known truth, with the default parameters
/// (nothing tuned to the generator).
fn survey_errors(gps: survey::GpsError) -> Survey {
    // The survey's tables carry no parameters, so `auto` would assume the baro reference
    // (ArduPilot's default), whose height drifts with the baro: photogrammetry wants the GNSS
    // reference, which estimates the drift.
    let mut params = Params::default();
    params.fusion.height_ref = altfuse::params::HeightRef::Gnss;
    let table = table_of(&survey_files(gps), &params);
    let times = survey::trigger_times();
    assert_eq!(table.rows.len(), times.len(), "one row per trigger");
    let mut msl = Vec::new();
    let mut rel = Vec::new();
    let mut autopilot = Vec::new();
    for (r, &t) in table.rows.iter().zip(&times) {
        assert!((r.t - t).abs() < 1e-5, "trigger time {} vs {t}", r.t);
        assert!(r.image_logged);
        assert_eq!(r.h_agl, None, "no terrain state: no height above ground");
        let truth = survey::truth_h(t);
        let (h, s) = (r.h_msl.expect("an MSL height"), r.h_msl_sigma.unwrap());
        assert!(s > 0.0 && s.is_finite());
        msl.push((h, truth, s));
        rel.push((
            r.h_rel.unwrap(),
            truth - survey::GROUND_MSL,
            r.h_rel_sigma.unwrap(),
        ));
        autopilot.push((r.autopilot_alt_msl.unwrap(), truth, 1.0));
    }
    let mean_sigma = msl.iter().map(|p| p.2).sum::<f64>() / msl.len() as f64;
    let out = Survey {
        msl: errors(&msl),
        rel: errors(&rel),
        autopilot: errors(&autopilot),
        mean_sigma,
    };
    let (m, h, a) = (&out.msl, &out.rel, &out.autopilot);
    println!(
        "survey photos, GPS error {gps:?} (n = {}): h_msl RMS {:.3} m, max {:.3} m, mean σ {:.3} m, \
         within 2σ {:.1} %; h_rel RMS {:.3} m, max {:.3} m; the autopilot's Alt (baro, drifting) \
         RMS {:.3} m, max {:.3} m",
        m.n,
        m.rms,
        m.max,
        out.mean_sigma,
        100.0 * m.within_2s,
        h.rms,
        h.max,
        a.rms,
        a.max
    );
    out
}

/// The realistic survey (the committed fixture): the baro drifts 5 m over the flight, the GPS
/// error is correlated (σ 0.8 m, τ 20 s). The fusion removes the drift the autopilot's baro
/// height keeps. Its σ treats every GPS fix as independent, so it is too small for a correlated
/// error: the fraction within 2σ is printed for the report, not asserted (the noise model is
/// another change's; see [`survey_sigma_is_consistent_when_the_gps_error_is_white`]).
#[test]
fn survey_photo_heights_match_the_truth() {
    let s = survey_errors(survey::GpsError::Realistic);
    assert!(s.msl.rms < 1.0, "h_msl RMS {:.3} m", s.msl.rms);
    assert!(s.msl.max < 2.5, "h_msl max {:.3} m", s.msl.max);
    assert!(s.rel.rms < 1.5, "h_rel RMS {:.3} m", s.rel.rms);
    assert!(
        s.msl.rms < 0.5 * s.autopilot.rms,
        "fused {:.3} m vs autopilot {:.3} m",
        s.msl.rms,
        s.autopilot.rms
    );
}

/// Where the GPS error is what the filter assumes (white, of the reported σ), the photo σ is
/// consistent: about 95 % of Gaussian errors lie within 2σ.
#[test]
fn survey_sigma_is_consistent_when_the_gps_error_is_white() {
    let s = survey_errors(survey::GpsError::White);
    assert!(s.msl.rms < 1.0, "h_msl RMS {:.3} m", s.msl.rms);
    assert!(
        s.msl.within_2s >= 0.85,
        "only {:.1} % within 2σ",
        100.0 * s.msl.within_2s
    );
    // Not a σ so large that anything passes: the RMS error is of the size of σ.
    assert!(
        s.mean_sigma < 2.0 * s.msl.rms,
        "mean σ {:.3} m for an RMS error of {:.3} m",
        s.mean_sigma,
        s.msl.rms
    );
}

/// The innovations say which survey's σ can be trusted: with the correlated GPS error the GPS
/// innovations' lag-one autocorrelation is high and the track warns that σ understates the
/// error; with the white error it is near 0 (the filter's model) and there is no warning. The
/// baro's error is white in both (its drift is the bias state's random walk).
#[test]
fn correlated_gps_innovations_are_flagged_white_ones_are_not() {
    let mut params = Params::default();
    params.fusion.height_ref = altfuse::params::HeightRef::Gnss;
    let lag = |t: &FusedTrack, kind: altfuse::model::SensorKind| {
        let s = t
            .sensors
            .iter()
            .find(|s| s.kind == kind)
            .expect("the sensor");
        (s.innovation_lag1.expect("a lag-one value"), s.accepted)
    };
    let flagged = |t: &FusedTrack| {
        t.warnings
            .iter()
            .filter(|w| w.contains("innovations are correlated"))
            .cloned()
            .collect::<Vec<_>>()
    };
    let (real, _) = track_and_table(&survey_files(survey::GpsError::Realistic), &params);
    let (white, _) = track_and_table(&survey_files(survey::GpsError::White), &params);
    let (rg, n) = lag(&real, altfuse::model::SensorKind::Gps);
    let (wg, wn) = lag(&white, altfuse::model::SensorKind::Gps);
    let (wb, bn) = lag(&white, altfuse::model::SensorKind::Baro);
    println!("survey GPS lag-1: correlated {rg:.3} (n {n}), white {wg:.3} (n {wn}); baro {wb:.3}");
    assert!(rg > 0.5, "correlated GPS: lag-1 {rg}");
    // White: a small multiple of 1/√n (0.022 here) from 0, far below the warning's threshold
    // (the GPS's is not quite 0: R = (1.5·vAcc)², EKF2's scale, is not the generator's σ).
    let quiet = altfuse::fusion::CORRELATED_LAG1 / 4.0;
    assert!(wg.abs() < quiet, "white GPS: lag-1 {wg} over {wn}");
    assert!(wb.abs() < quiet, "white baro: lag-1 {wb} over {bn}");
    let w = flagged(&real);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("GPS: ") && w[0].contains("understates"),
        "{}",
        w[0]
    );
    assert!(flagged(&white).is_empty(), "{:?}", flagged(&white));
    assert!(real
        .summary
        .to_string()
        .contains(&format!("lag-1 {rg:+.2}")));
}

/// The ArduCopter 3.6.4 log's CSV export, with the CAM table `make_cam.py` made from its own
/// POS, GPS and AHR2 rows (3.6 columns: no `I`, `Img`).
fn copter364() -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    for ty in ["BARO", "GPS", "GPA", "IMU", "AHR2", "POS"] {
        let name = format!("sample_{ty}.csv");
        let path = data("ap_copter364_fmuv5_forum42329").join(&name);
        files.push((name, std::fs::read(&path).expect("fixture present")));
    }
    let cam = data("ap_copter364_fmuv5_sample_CAM.csv");
    files.push((
        "sample_CAM.csv".into(),
        std::fs::read(&cam).expect("fixture present"),
    ));
    files
}

#[test]
fn real_log_with_a_cam_table() {
    let (track, table) = track_and_table(&copter364(), &Params::default());
    let cam = std::fs::read_to_string(data("ap_copter364_fmuv5_sample_CAM.csv")).unwrap();
    let rows: Vec<Vec<&str>> = cam
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    // The log's first flight is its longest: its photos are the CAM rows before the pause of
    // over 10 min in their own `TimeUS`.
    let time_us = |r: &Vec<&str>| r[1].parse::<f64>().unwrap();
    let first_flight = 1 + rows
        .windows(2)
        .position(|w| time_us(&w[1]) - time_us(&w[0]) > 600e6)
        .expect("the CAM table spans both flights");
    assert!(first_flight < rows.len());
    assert_eq!(table.rows.len(), first_flight);
    let mut d = Vec::new();
    for (i, (r, c)) in table.rows.iter().zip(&rows).enumerate() {
        // 3.6 logs no image index: numbered in time order from 1.
        assert_eq!(r.image, i as i64 + 1);
        assert!(!r.image_logged);
        assert_eq!(r.image_name, format!("IMG_{:04}.JPG", i + 1));
        assert_eq!(r.lat, Some(c[4].parse().unwrap()));
        assert_eq!(r.lon, Some(c[5].parse().unwrap()));
        let alt: f64 = c[6].parse().unwrap();
        assert_eq!(r.autopilot_alt_msl, Some(alt));
        assert_eq!(r.autopilot_rel_alt, Some(c[7].parse().unwrap()));
        assert_eq!(r.autopilot_gps_alt, Some(c[8].parse().unwrap()));
        assert!(r.note.is_none(), "photo {i}: {:?}", r.note);
        let h = r.h_msl.unwrap();
        d.push(h - alt);
        // CAM.Alt is the POS row of the trigger's time, and the track's h_ref is POS.Alt on the
        // epochs: the photo's difference to the autopilot is the track's at the nearest epoch,
        // up to the motion over half an epoch (a trigger put on the wrong clock is not).
        let k = track
            .epochs
            .partition_point(|e| e.t < r.t)
            .min(track.epochs.len() - 1);
        let e = &track.epochs[k];
        let at_epoch = e.h_best - track.h_ref_at(k).expect("POS.Alt on the epochs");
        assert!(
            ((h - alt) - at_epoch).abs() < 0.1,
            "photo {i} at {:.3} s: {:.3} m from CAM.Alt, the track {at_epoch:.3} m from POS.Alt at {:.3} s",
            r.t,
            h - alt,
            e.t
        );
    }
    // Against the autopilot's own estimate (CAM.Alt is its EKF altitude), one constant offset
    // removed, printed for the report (the 1 m target is the height reference's work).
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let rms = (d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / d.len() as f64).sqrt();
    println!(
        "copter 3.6.4 + CAM: {} photos, fused h_msl − CAM.Alt: offset {mean:.3} m, RMS about it {rms:.3} m",
        d.len()
    );

    // The CSV and geo.txt carry the same numbers.
    let csv = photos_csv(&table).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.contains("h_msl,h_msl_sigma,h_rel,h_rel_sigma,h_agl,h_agl_sigma"));
    let geo = geo_txt(&table, &PhotoOptions::default()).unwrap();
    let mut lines = geo.lines();
    assert_eq!(lines.next(), Some("EPSG:4326"));
    for (line, r) in lines.zip(&table.rows) {
        let f: Vec<&str> = line.split(' ').collect();
        assert_eq!(f.len(), 9, "{line}");
        assert_eq!(f[0], r.image_name);
        // geo_x is the longitude, geo_y the latitude (EPSG:4326 as ODM reads it).
        assert_eq!(f[1].parse::<f64>().unwrap(), r.lon.unwrap());
        assert_eq!(f[2].parse::<f64>().unwrap(), r.lat.unwrap());
        assert_eq!(f[3].parse::<f64>().unwrap(), r.h_msl.unwrap());
        assert_eq!(&f[4..7], ["0", "0", "0"]);
        assert_eq!(f[7], "10");
        assert_eq!(f[8].parse::<f64>().unwrap(), r.h_msl_sigma.unwrap());
    }
}

/// `altfuse photos`: the CSV and geo.txt, and the refusals `fuse` has.
#[test]
fn cli_photos() {
    let bin = env!("CARGO_BIN_EXE_altfuse");
    let dir = std::env::temp_dir().join(format!("altfuse-photos-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut args: Vec<PathBuf> = ["BARO", "GPS", "GPA", "IMU", "AHR2", "POS"]
        .iter()
        .map(|t| data(&format!("ap_copter364_fmuv5_forum42329/sample_{t}.csv")))
        .collect();
    args.push(data("ap_copter364_fmuv5_sample_CAM.csv"));
    let (out, geo) = (dir.join("photos.csv"), dir.join("geo.txt"));
    let run = |extra: &[&std::ffi::OsStr]| {
        std::process::Command::new(bin)
            .arg("photos")
            .args(&args)
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&[
        "--out".as_ref(),
        out.as_os_str(),
        "--geo".as_ref(),
        geo.as_os_str(),
        "--image-name".as_ref(),
        "DSC{:05}.JPG".as_ref(),
        "--image-offset".as_ref(),
        "100".as_ref(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The log holds two flights: the longest by default, the other with --flight 2; between
    // them, every one of the table's 36 triggers, once.
    let csv = std::fs::read_to_string(&out).unwrap();
    let g = std::fs::read_to_string(&geo).unwrap();
    assert!(g.starts_with("EPSG:4326\nDSC00101.JPG "), "{g}");
    assert_eq!(g.lines().count(), csv.lines().count());
    let o2 = run(&["--flight".as_ref(), "2".as_ref()]);
    assert!(
        o2.status.success(),
        "{}",
        String::from_utf8_lossy(&o2.stderr)
    );
    let csv2 = String::from_utf8(o2.stdout).unwrap();
    let cam_rows = std::fs::read_to_string(&args[6]).unwrap().lines().count() - 1;
    assert_eq!(cam_rows, 36);
    assert!(csv.lines().count() > 1 && csv2.lines().count() > 1);
    assert_eq!(csv.lines().count() - 1 + csv2.lines().count() - 1, cam_rows);

    // --out an input, --geo the same file as --out, a pattern without a placeholder.
    let cam = data("ap_copter364_fmuv5_sample_CAM.csv");
    let o = run(&["--out".as_ref(), cam.as_os_str()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to overwrite an input"));
    let o = run(&[
        "--out".as_ref(),
        out.as_os_str(),
        "--geo".as_ref(),
        out.as_os_str(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("the same output"));
    let o = run(&["--image-name".as_ref(), "photo.jpg".as_ref()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("image name pattern"));
    // A log without triggers is refused, naming its files.
    let o = std::process::Command::new(bin)
        .arg("photos")
        .args(&args[..6])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no camera triggers"));
    let _ = std::fs::remove_dir_all(&dir);
}
