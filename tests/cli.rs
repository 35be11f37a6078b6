//! The `altfuse` command-line tool, run as a user runs it.
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{altfuse, assert_clean_error};

fn tmp(name: &str, contents: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("altfuse-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, contents).unwrap();
    p
}

#[test]
fn params_prints_the_paper_preset_json() {
    let out = altfuse(&["params", "--preset", "paper"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        v["filter"]["x0"],
        serde_json::json!([2001.0, 1.0, 0.01, 0.0])
    );
    assert_eq!(v["sensors"]["baroVar"], serde_json::json!(255.0));
    assert_eq!(v["scenario"]["dt"], serde_json::json!(0.1));
}

#[test]
fn simulate_writes_the_contract_csv_and_a_summary() {
    let params = tmp("p.json", r#"{"scenario": {"duration": 20}}"#);
    let summary = std::env::temp_dir().join(format!("altfuse-sum-{}.json", std::process::id()));
    let out = altfuse(&[
        "simulate",
        "--params",
        params.to_str().unwrap(),
        "--seed",
        "3",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with(
        "t,h_true,v_true,a_true,b_true,gps1,gps2,baro,accel,h,v,a,b,p_hh,p_vv,p_aa,p_bb"
    ));
    let cols = common::read_columns(&text);
    assert_eq!(cols["t"].len(), 201);
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(m["samples"], 201);
    // Same seed through the library gives the same numbers as the CLI.
    let mut p = altfuse::params::Params::default();
    p.scenario.duration = 20.0;
    p.scenario.seed = 3;
    let run = altfuse::simulation::simulate(&p).unwrap();
    assert_eq!(cols["h"][200], run.output.filtered[200].x[0]);
}

#[test]
fn calibrate_recovers_coefficients_from_a_table() {
    let ct = [[1.0, 0.1, 0.001], [0.98, -0.002, 1e-5], [1e-5, 0.0, 0.0]];
    let mut csv = String::from("u_s,u_t,u_ref\n");
    for ut in [0.0, 15.0, 30.0, 45.0] {
        for us in [10.0, 50.0, 90.0, 130.0] {
            let v = altfuse::compensation::apply(&ct, us, ut);
            csv += &format!("{us},{ut},{v}\n");
        }
    }
    let out = altfuse(&["calibrate", tmp("cal.csv", &csv).to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for i in 0..3 {
        for j in 0..3 {
            let got = v["ct"][i][j].as_f64().unwrap();
            assert!(
                (got - ct[i][j]).abs() < 1e-9 * (1.0 + ct[i][j].abs()),
                "ct[{i}][{j}] = {got}"
            );
        }
    }
    assert!(v["residuals"].as_array().unwrap().len() == 16);
}

#[test]
fn calibrate_errors_name_file_line_and_column() {
    let out = altfuse(&[
        "calibrate",
        tmp("bad.csv", "u_s,u_t,u_ref\n1,2,3\n4,x,6\n")
            .to_str()
            .unwrap(),
    ]);
    assert_clean_error(&out, &["line 3, column `u_t`"]);
    let out = altfuse(&[
        "calibrate",
        tmp("short.csv", "u_s,u_t,u_ref\n1,2,3\n").to_str().unwrap(),
    ]);
    assert_clean_error(&out, &["at least 9 rows"]);
    let out = altfuse(&[
        "calibrate",
        tmp("nocol.csv", "a,b\n1,2\n").to_str().unwrap(),
    ]);
    assert_clean_error(&out, &["column `u_s`"]);
    let out = altfuse(&["calibrate", "/nonexistent/table.csv"]);
    assert_clean_error(&out, &["/nonexistent/table.csv"]);
}

#[test]
fn isa_altitude_and_pressure_calculator() {
    let out = altfuse(&["isa", "--altitude", "11000"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["pressure"].as_f64().unwrap() - 22632.1).abs() < 1.0);
    assert!((v["temperature"].as_f64().unwrap() - 216.65).abs() < 1e-9);
    let out = altfuse(&["isa", "--pressure", "89874.6"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["altitude"].as_f64().unwrap() - 1000.0).abs() < 0.1);
    let out = altfuse(&[
        "isa",
        "--pressure",
        "95000",
        "--ref-pressure",
        "95000",
        "--ref-temperature",
        "280",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["altitude"].as_f64().unwrap().abs() < 1e-9);
}

#[test]
fn bad_input_is_one_line_and_nonzero_exit() {
    assert_clean_error(&altfuse(&["isa", "--altitude", "40000"]), &["out of range"]);
    let bad = tmp("bad.json", r#"{"filter": {"gpsVar": [100, 0]}}"#);
    assert_clean_error(
        &altfuse(&["simulate", "--params", bad.to_str().unwrap()]),
        &["filter.gpsVar[1]"],
    );
    let unknown = tmp("unk.json", r#"{"filter": {"gspVar": [1, 1]}}"#);
    assert_clean_error(
        &altfuse(&["simulate", "--params", unknown.to_str().unwrap()]),
        &["gspVar"],
    );
    let broken = tmp("broken.json", "{ not json");
    assert_clean_error(
        &altfuse(&["simulate", "--params", broken.to_str().unwrap()]),
        &["broken.json"],
    );
}
