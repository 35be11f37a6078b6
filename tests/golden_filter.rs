//! The filter and smoother against an independent implementation (filterpy + numpy, see
//! `tests/golden/make_golden.py`) on the same measurement streams.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::params::Params;
use altfuse::simulation::{run_filter, Sample};
use approx::assert_relative_eq;
use common::{golden, read_columns};

fn check_case(name: &str) {
    let input =
        read_columns(&std::fs::read_to_string(golden(&format!("{name}_input.csv"))).unwrap());
    let want =
        read_columns(&std::fs::read_to_string(golden(&format!("{name}_filterpy.csv"))).unwrap());
    let params = Params::from_json(
        &std::fs::read_to_string(golden(&format!("{name}_params.json"))).unwrap(),
    )
    .unwrap();
    let samples: Vec<Sample> = (0..input["t"].len())
        .map(|k| Sample {
            t: input["t"][k],
            truth: [0.0; 4],
            gps: [Some(input["gps1"][k]), Some(input["gps2"][k])],
            baro: Some(input["baro"][k]),
            baro_pressure: None,
            accel: Some(input["accel"][k]),
        })
        .collect();
    let out = run_filter(&params, &samples).unwrap();
    assert_eq!(out.filtered.len(), want["h"].len());
    #[allow(clippy::needless_range_loop)] // indexes output and golden columns alike
    for k in 0..samples.len() {
        let (f, s) = (&out.filtered[k], &out.smoothed[k]);
        for (j, col) in ["h", "v", "a", "b"].iter().enumerate() {
            assert_relative_eq!(f.x[j], want[*col][k], max_relative = 1e-9, epsilon = 1e-9);
            assert_relative_eq!(
                s.x[j],
                want[&format!("{col}_smooth")][k],
                max_relative = 1e-9,
                epsilon = 1e-9
            );
        }
        for (j, col) in ["p_hh", "p_vv", "p_aa", "p_bb"].iter().enumerate() {
            assert_relative_eq!(
                f.var[j],
                want[*col][k],
                max_relative = 1e-9,
                epsilon = 1e-12
            );
        }
        assert_relative_eq!(
            s.var[0],
            want["p_hh_smooth"][k],
            max_relative = 1e-8,
            epsilon = 1e-12
        );
        assert_relative_eq!(
            s.var[3],
            want["p_bb_smooth"][k],
            max_relative = 1e-8,
            epsilon = 1e-12
        );
    }
}

#[test]
fn paper_preset_matches_filterpy() {
    check_case("paper");
}

#[test]
fn irregular_steps_random_walk_bias_and_scale_match_filterpy() {
    check_case("irregular");
}

/// The committed stream was produced by the native simulator; a changed generator (or platform
/// difference) shows here first. The browser test `tests/web.rs` compares wasm against the same
/// file, so together they check that wasm and native give the same numbers for the same seed.
#[test]
fn native_simulation_reproduces_the_committed_stream() {
    let input = read_columns(&std::fs::read_to_string(golden("paper_input.csv")).unwrap());
    let run = altfuse::simulation::simulate(&Params::default()).unwrap();
    for (k, s) in run.samples.iter().enumerate() {
        let got = [
            s.t,
            s.gps[0].unwrap(),
            s.gps[1].unwrap(),
            s.baro.unwrap(),
            s.accel.unwrap(),
        ];
        for (g, col) in got.iter().zip(["t", "gps1", "gps2", "baro", "accel"]) {
            let want = input[col][k];
            assert!(
                (g - want).abs() <= 1e-9 * want.abs().max(1.0),
                "row {k} {col}: {g} vs {want}"
            );
        }
    }
}
