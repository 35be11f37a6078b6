//! `altfuse fuse` run as a user runs it: on a real log folder, and on bad input.
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{altfuse, assert_clean_error};

use std::path::{Path, PathBuf};

fn tmp(name: &str, contents: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("altfuse-cli-fuse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

/// Every file of a log folder in `tests/data`, as paths (panics when the folder is missing).
fn files(folder: &str) -> Vec<String> {
    let dir = Path::new(common::LOGS).join(folder);
    common::require(&dir);
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .collect();
    v.sort();
    v
}

const CONTRACT: &str = "t,h,v,a,b,p_hh,h_smooth,p_hh_smooth,h_rel,h_ref";

#[test]
fn fuse_writes_the_contract_columns_for_a_real_log() {
    let files = files("ap_copter346_pixhawk1_log0039");
    let mut args = vec!["fuse"];
    args.extend(files.iter().map(String::as_str));
    let out = altfuse(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let csv = String::from_utf8(out.stdout).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), CONTRACT);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 3000, "{} rows", rows.len());
    for r in &rows {
        assert_eq!(r.len(), 10);
        for c in &r[..9] {
            assert!(c.parse::<f64>().unwrap().is_finite());
        }
    }
    // h_ref (POS.Alt, MSL) is filled on most rows, and h is MSL (~146 m) while h_rel is small.
    let with_ref = rows.iter().filter(|r| !r[9].is_empty()).count();
    assert!(with_ref > rows.len() * 9 / 10);
    let h: f64 = rows[100][1].parse().unwrap();
    let rel: f64 = rows[100][8].parse().unwrap();
    assert!((140.0..155.0).contains(&h) && rel.abs() < 10.0, "{h} {rel}");
    // stderr: what was recognised and the fusion summary.
    assert!(
        err.contains("baro      BARO") && err.contains("fusion:"),
        "{err}"
    );
    assert!(err.contains("take-off plane"), "{err}");
}

#[test]
fn fuse_no_smooth_out_file_and_fit() {
    let files = files("px4_cubeorange_vtol_ground_pyulog");
    let out_path = tmp("fused.csv", "");
    let out_s = out_path.display().to_string();
    let mut args = vec!["fuse", "--no-smooth", "--fit", "--out", &out_s];
    args.extend(files.iter().map(String::as_str));
    let out = altfuse(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    // With --out, the fitted parameters are the JSON on stdout.
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["filter"]["baroVar"].as_f64().unwrap() > 0.0);
    assert_eq!(v["fusion"]["smooth"], serde_json::json!(false));
    assert!(err.contains("fit: log-likelihood"), "{err}");
    let csv = std::fs::read_to_string(&out_path).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), CONTRACT);
    let row: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert!(row[6].is_empty() && row[7].is_empty(), "{row:?}");
}

#[test]
fn fuse_with_a_column_map_on_a_generic_table() {
    let p = tmp(
        "flight.csv",
        "time_ms,height_mm,press_hpa\n0,100000,1000.0\n200,100100,999.99\n400,100050,999.995\n600,100000,1000.0\n",
    );
    let path = p.display().to_string();
    let out = altfuse(&[
        "fuse",
        &path,
        "--map",
        "time_ms=time:ms",
        "--map",
        "height_mm=gps_alt:mm",
        "--map",
        "press_hpa=baro_pressure:hPa",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let csv = String::from_utf8(out.stdout).unwrap();
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert!(
        (first[1].parse::<f64>().unwrap() - 100.0).abs() < 1.0,
        "{csv}"
    );
}

#[test]
fn fuse_errors_are_one_line_with_file_line_and_column() {
    let bad = tmp("bad.csv", "t,alt\n0,1\n1,x\n");
    let out = altfuse(&["fuse", &bad.display().to_string()]);
    assert_clean_error(&out, &["bad.csv", "line 3", "column `alt`"]);

    let out = altfuse(&["fuse", "/nonexistent/log.csv"]);
    assert_clean_error(&out, &["/nonexistent/log.csv", "cannot read"]);

    let params = tmp("p.json", r#"{"fusion": {"gateSigmas": 3}}"#);
    let good = tmp("good.csv", "t,alt\n0,1\n1,2\n");
    let out = altfuse(&[
        "fuse",
        &good.display().to_string(),
        "--params",
        &params.display().to_string(),
    ]);
    assert_clean_error(&out, &["p.json", "gateSigmas"]);

    let out = altfuse(&["fuse", &good.display().to_string(), "--map", "alt=nope"]);
    assert_clean_error(&out, &["unknown role"]);
}
