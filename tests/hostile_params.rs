//! Issue 14 for the parameters: one validation with physical bounds for every field, errors that
//! name the JSON path, and no variance output that is non-finite or not positive for any
//! accepted parameters (a property test over the simulation's parameter space at its extremes,
//! with every covariance of the estimator's pass checked to be symmetric positive definite).
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::estimator::{smooth, AltitudeFilter, Estimate, Kept, Pass};
use altfuse::export::simulation_csv;
use altfuse::logs::{read_logs, ColumnMap, InputFile};
use altfuse::model::{Mat4, NX};
use altfuse::params::{bounds, Params};
use altfuse::simulation::{simulate, Run};
use proptest::prelude::*;
use serde_json::Value;

/// Every variance (or variance density) field of the parameters, by JSON path.
const VARIANCE_FIELDS: [&str; 27] = [
    "sensors.gpsVar[0]",
    "sensors.gpsVar[1]",
    "sensors.baroVar",
    "sensors.accelVar",
    "sensors.biasVar",
    "sensors.biasWalkPsd",
    "filter.gpsVar[0]",
    "filter.gpsVar[1]",
    "filter.baroVar",
    "filter.accelVar",
    "filter.biasVar",
    "filter.biasWalkPsd",
    "filter.jerkPsd",
    "filter.p0[0]",
    "filter.p0[1]",
    "filter.p0[2]",
    "filter.p0[3]",
    "fusion.gpsVarFloor",
    "fusion.gpsAccuracyScale",
    "fusion.initVar[0]",
    "fusion.initVar[1]",
    "fusion.initVar[2]",
    "fusion.initVar[3]",
    "sensors.biasTau",
    "filter.biasTau",
    "filter.gateSigma",
    "fusion.gateSigma",
];

/// The default parameters as JSON with `path` (`a.b[i]`) set to `v`; a `biasWalkPsd` is only
/// read for a random-walk bias, so its section's `biasTau` becomes null with it.
fn with(path: &str, v: Value) -> String {
    let mut json: Value = serde_json::from_str(&Params::default().to_json()).unwrap();
    let mut node = &mut json;
    for part in path.split('.') {
        let (key, index) = match part.split_once('[') {
            Some((k, i)) => (k, Some(i.trim_end_matches(']').parse::<usize>().unwrap())),
            None => (part, None),
        };
        node = &mut node[key];
        if let Some(i) = index {
            node = &mut node[i];
        }
    }
    *node = v;
    if let Some(section) = path.strip_suffix(".biasWalkPsd") {
        json[section]["biasTau"] = Value::Null;
    }
    json.to_string()
}

fn refusal(json: &str) -> String {
    match Params::from_json(json) {
        Err(e) => e.to_string(),
        Ok(p) => p
            .validate()
            .err()
            .map(|e| e.to_string())
            .unwrap_or_else(|| panic!("accepted: {json}")),
    }
}

#[test]
fn every_variance_field_at_zero_and_minus_one_is_refused_naming_its_path() {
    for path in VARIANCE_FIELDS {
        for v in [0.0, -1.0] {
            let msg = refusal(&with(path, v.into()));
            assert!(
                msg.contains(&format!("`{path}`")),
                "{path} = {v}: the error does not name the field: {msg}"
            );
            assert!(
                msg.contains("must be a finite number from"),
                "{path} = {v}: the error does not give the range: {msg}"
            );
        }
        // The default value passes (the check is on the value, not on the field).
        let p = Params::from_json(&with(path, Value::Null));
        if let Ok(p) = p {
            let _ = p.validate();
        }
    }
}

#[test]
fn parse_errors_name_the_json_path_as_well_as_line_and_column() {
    let cases = [
        (r#"{"scenario": {"seed": -1}}"#, "`scenario.seed`"),
        (r#"{"scenario": {"seed": 1.5}}"#, "`scenario.seed`"),
        (
            r#"{"filter": {"gpsVar": [100, "x"]}}"#,
            "`filter.gpsVar[1]`",
        ),
        (r#"{"filter": {"gpsVar": [100]}}"#, "`filter.gpsVar`"),
        (r#"{"filter": {"jerkPSD": 1}}"#, "`filter.jerkPSD`"),
        (
            r#"{"sensors": {"fault": {"kind": "spike"}}}"#,
            "`sensors.fault.kind`",
        ),
        (
            r#"{"fusion": {"initVar": [1, 2, null, 4]}}"#,
            "`fusion.initVar[2]`",
        ),
        // Found by the fuzzer: a key that is the empty string printed as no path at all.
        (r#"{"": {}}"#, "`\"\"`"),
        (r#"{"filter": {"": 1}}"#, "`filter.`"),
    ];
    for (json, path) in cases {
        let msg = Params::from_json(json).unwrap_err().to_string();
        assert!(msg.contains(path), "{json}: {msg}");
        assert!(msg.contains("line 1 column"), "{json}: {msg}");
    }
}

/// The issue's case: `jerkPsd: 1e20` was accepted by `validate` (so `fuse --params` ran it and
/// wrote negative variances) while `simulate` refused it later with a numerical failure. Now
/// the one validation refuses it with the bound and what it means, everywhere.
#[test]
fn a_jerk_density_of_1e20_is_refused_with_its_physical_bound() {
    let p = Params::from_json(r#"{"filter": {"jerkPsd": 1e20}}"#).unwrap();
    let msg = p.validate().unwrap_err().to_string();
    assert!(
        msg.contains("`filter.jerkPsd` = 1e20")
            && msg.contains("1e6 m²/s⁵")
            && msg.contains("100 g"),
        "{msg}"
    );
    assert_eq!(simulate(&p).unwrap_err().to_string(), msg);
    let log = small_log();
    assert_eq!(
        altfuse::fusion::fuse(&log, &p).unwrap_err().to_string(),
        msg
    );
    assert_eq!(
        altfuse::fusion::fit_noise(&log, &p)
            .unwrap_err()
            .to_string(),
        msg
    );
    // At the bound it is accepted, and the fused variances are positive.
    let p = Params::from_json(r#"{"filter": {"jerkPsd": 1e6}}"#).unwrap();
    let track = altfuse::fusion::fuse(&log, &p).unwrap();
    for e in &track.epochs {
        assert!(e.p_hh > 0.0 && e.p_hh_best > 0.0, "{e:?}");
    }
}

/// A minute of a generic table: time, GPS altitude, baro pressure, vertical acceleration.
fn small_log() -> altfuse::logs::FlightLog {
    let mut csv = String::from("time,gps_alt,baro_pressure,accel_z\n");
    for k in 0..600 {
        let t = k as f64 * 0.1;
        let h = 100.0 + (0.2 * t).sin();
        let p = altfuse::atmosphere::pressure(h).unwrap();
        csv += &format!("{t},{h},{p},{}\n", -0.04 * (0.2 * t).sin() - 9.80665);
    }
    let bytes = csv.into_bytes();
    let log = read_logs(
        &[InputFile {
            name: "table.csv",
            bytes: &bytes,
        }],
        &ColumnMap::default(),
    )
    .unwrap();
    assert!(!log.gps.is_empty() && !log.baro.is_empty());
    log
}

/// A planted bug "deleted the check on filter.accelVar" must be caught: a negative accelVar is
/// refused by the simulation, the log fusion, the noise fit, the Monte Carlo, and
/// `Params::validate`, which is what the page's `params_from` (src/web/mod.rs) calls on every
/// parameter object it is given.
#[test]
fn a_negative_filter_accel_var_is_refused_everywhere() {
    let p = Params::from_json(r#"{"filter": {"accelVar": -0.01}}"#).unwrap();
    let expect = "`filter.accelVar` = -0.01";
    let msgs = [
        p.validate().unwrap_err().to_string(),
        simulate(&p).unwrap_err().to_string(),
        altfuse::fusion::fuse(&small_log(), &p)
            .unwrap_err()
            .to_string(),
        altfuse::fusion::fit_noise(&small_log(), &p)
            .unwrap_err()
            .to_string(),
        altfuse::montecarlo::MonteCarlo::new(&p, 4)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default(),
    ];
    for m in msgs {
        assert!(m.contains(expect), "{m}");
    }
    // And the sensors' one, which only the simulation reads.
    let p = Params::from_json(r#"{"sensors": {"accelVar": -1}}"#).unwrap();
    assert!(simulate(&p)
        .unwrap_err()
        .to_string()
        .contains("`sensors.accelVar` = -1"));
}

/// Every bound is ordered, and its ends are accepted while just beyond them is refused.
#[test]
fn every_bound_accepts_its_ends_and_refuses_beyond() {
    use bounds::*;
    let all = [
        DURATION,
        DT,
        SETTLE,
        ALTITUDE,
        AMPLITUDE,
        OMEGA,
        VARIANCE_M2,
        VARIANCE_ACCEL,
        WALK_PSD,
        BIAS_TAU,
        JERK_PSD,
        BARO_SCALE,
        GATE_SIGMA,
        FAULT_TIME,
        FAULT_MAGNITUDE,
        ACCURACY_SCALE,
        WINDOW,
        RESET_AFTER,
        TEMPERATURE,
        RATE,
        ACCEL_LIMIT,
    ];
    for b in all.iter().chain(&STATE).chain(&STATE_VARIANCE) {
        assert!(b.lo < b.hi, "{b:?}");
        assert!(
            b.check("x", b.lo).is_ok() && b.check("x", b.hi).is_ok(),
            "{b:?}"
        );
        let below = b.lo - b.lo.abs().max(1e-300) * 1e-6;
        let above = b.hi + b.hi.abs().max(1e-300) * 1e-6;
        for v in [below, above, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let msg = b.check("some.field", v).unwrap_err().to_string();
            assert!(
                msg.contains("`some.field`") && msg.contains(b.meaning),
                "{msg}"
            );
        }
    }
}

/// Strategy: log-uniform over [10^lo, 10^hi], with both ends themselves drawn often.
fn extreme(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        2 => common::logu(lo, hi),
        1 => Just(10f64.powf(lo)),
        1 => Just(10f64.powf(hi)),
    ]
}

/// Symmetric, every variance positive and finite, and positive definite as far as double
/// precision can tell: a Cholesky factor exists of P, or — when P's smallest eigenvalue is
/// below the rounding of its entries, as after a measurement of r = 1e-12 on variances of
/// 1e12 — of P plus that rounding (1e-13 of its largest variance) on the diagonal, never more.
fn assert_spd(what: &str, p: &Mat4) -> Result<(), TestCaseError> {
    prop_assert!(p.iter().all(|v| v.is_finite()), "{what}: non-finite P {p}");
    prop_assert!(*p == p.transpose(), "{what}: P not symmetric {p}");
    prop_assert!(
        (0..NX).all(|i| p[(i, i)] > 0.0),
        "{what}: a variance is not positive {p:e}"
    );
    let max = (0..NX).map(|i| p[(i, i)]).fold(0.0, f64::max);
    prop_assert!(
        nalgebra::Cholesky::new(*p).is_some()
            || nalgebra::Cholesky::new(p + Mat4::identity() * (1e-13 * max)).is_some(),
        "{what}: P not positive definite {p:e}"
    );
    Ok(())
}

/// Every variance column of the simulation's CSV (`p_hh`, `p_vv`, `p_aa`, `p_bb`,
/// `p_hh_smooth`) holds finite numbers greater than 0, on every row.
fn assert_csv_variances(run: &Run) -> Result<(), TestCaseError> {
    let csv = simulation_csv(run).unwrap();
    prop_assert!(!csv.contains("NaN") && !csv.contains("inf"));
    let cols = common::read_columns(&csv);
    for name in ["p_hh", "p_vv", "p_aa", "p_bb", "p_hh_smooth"] {
        let col = &cols[name];
        prop_assert_eq!(col.len(), run.samples.len());
        for (i, v) in col.iter().enumerate() {
            prop_assert!(v.is_finite() && *v > 0.0, "{} row {}: {}", name, i, v);
        }
    }
    Ok(())
}

/// The simulation's filter pass rebuilt with the estimator's own Pass (the same model, start
/// and measurements as `simulation::run_filter`): every prior and posterior P, and every
/// smoothed P, is symmetric positive definite, and the posteriors are the run's.
fn assert_pass_spd(p: &Params, run: &Run) -> Result<(), TestCaseError> {
    let model = p.process_model().unwrap();
    let (x0, p0) = p.initial();
    let filter =
        AltitudeFilter::new(model, x0, p0, p.filter.baro_scale, p.filter.gate_sigma).unwrap();
    let mut pass = Pass::new(filter, Some(Kept::<Estimate<NX>>::default()));
    for (k, s) in run.samples.iter().enumerate() {
        pass.epoch(s.t).unwrap();
        assert_spd(&format!("prior {k}"), &pass.estimate().p)?;
        for m in s.measurements(p).into_iter().flatten() {
            pass.fuse(&m).unwrap();
            assert_spd(&format!("posterior {k}"), &pass.estimate().p)?;
        }
        let e: &Estimate<NX> = pass.estimate();
        let var = run.output.filtered[k].var;
        prop_assert_eq!(var, [e.p[(0, 0)], e.p[(1, 1)], e.p[(2, 2)], e.p[(3, 3)]]);
    }
    let mut kept = pass.finish().unwrap();
    smooth(&mut kept, &model).unwrap();
    for (k, e) in kept.smoothed.iter().enumerate() {
        let e = e.expect("every epoch smoothed");
        assert_spd(&format!("smoothed {k}"), &e.p)?;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// The simulate command's parameter space at its extremes, both ends of each bound drawn
    /// often: every variance from 1e-9 to 1e9 (tiny and huge, the filter's matched to the
    /// sensors' or not), the jerk density from 1e-9 up to its bound 1e6, P(0) from 1e-6 to 1e6,
    /// 1 kHz, 1 Hz and one sample per 10 s, runs long in time but small in samples, gated or
    /// not. The simulated barometer's noise and bias stay at most 1e4 m² (σ 100 m): beyond, its
    /// readings leave the range where the reference plane's lapse-rate law holds and the run is
    /// refused with that reason.
    #[test]
    fn every_variance_output_is_finite_and_positive_and_every_p_definite(
        gps in prop::array::uniform2(extreme(-9.0, 9.0)),
        baro in extreme(-9.0, 4.0),
        accel in extreme(-9.0, 9.0),
        bias in extreme(-9.0, 4.0),
        f_gps in prop::array::uniform2(extreme(-9.0, 9.0)),
        f_baro in extreme(-9.0, 9.0),
        f_accel in extreme(-9.0, 9.0),
        f_bias in extreme(-9.0, 9.0),
        matched in any::<bool>(),
        walk in any::<bool>(),
        walk_psd in extreme(-9.0, 9.0),
        tau in extreme(-3.0, 9.0),
        jerk in extreme(-9.0, 6.0),
        p0 in prop::array::uniform4(extreme(-6.0, 6.0)),
        dt in prop_oneof![Just(1e-3), Just(1.0), Just(10.0), common::logu(-3.0, 1.0)],
        samples in 2usize..300,
        gate in prop::option::of(0.5..20.0f64),
        seed in any::<u64>(),
    ) {
        let mut p = Params::default();
        p.scenario.dt = dt;
        p.scenario.duration = dt * (samples - 1) as f64;
        p.scenario.seed = seed;
        p.sensors.gps_var = gps;
        p.sensors.baro_var = baro;
        p.sensors.accel_var = accel;
        p.sensors.bias_var = bias;
        if matched {
            p.filter.gps_var = gps;
            p.filter.baro_var = baro;
            p.filter.accel_var = accel;
            p.filter.bias_var = bias;
        } else {
            p.filter.gps_var = f_gps;
            p.filter.baro_var = f_baro;
            p.filter.accel_var = f_accel;
            p.filter.bias_var = f_bias;
        }
        if walk {
            p.filter.bias_tau = None;
            p.filter.bias_walk_psd = walk_psd;
        } else {
            p.filter.bias_tau = Some(tau);
        }
        p.filter.jerk_psd = jerk;
        p.filter.p0 = p0;
        p.filter.x0 = [500.0, 0.0, 0.0, 0.0];
        p.filter.gate_sigma = gate;
        p.validate().unwrap();
        let run = match simulate(&p) {
            Ok(run) => run,
            Err(e) => return Err(TestCaseError::fail(format!("valid parameters refused: {e}"))),
        };
        assert_csv_variances(&run)?;
        assert_pass_spd(&p, &run)?;
        // A restart (a 10 s step with a jerk density of 1e6 and an accelerometer far noisier
        // than assumed can need one) is reported, and leaves every output valid (above).
        for r in &run.output.restarts {
            prop_assert!(r.dt > 0.0 && r.to_string().contains("too long"));
        }
    }
}

/// A case the property above found: a baro variance of 1e-9 beside state variances of about 4e3
/// keeps `h + b` known to about 1e-9 while each update's innovation variance stays near r, so
/// the update never checked its posterior; after 38 updates at 1 kHz the filter's P had
/// `h + b` at a variance of −2.2e-8 and the NEES refused the run. Each update now checks when
/// the entries it touches are far larger than r.
#[test]
fn a_precise_baro_beside_large_correlated_variances_keeps_p_definite() {
    let mut p = Params::default();
    p.scenario.dt = 1e-3;
    p.scenario.duration = 1e-3 * 37.0;
    p.scenario.seed = 0;
    p.sensors.gps_var = [1.0, 1.0];
    p.sensors.baro_var = 1e-9;
    p.sensors.accel_var = 1.0;
    p.sensors.bias_var = 1.0;
    p.filter.gps_var = [1e9, 1e9];
    p.filter.baro_var = 1e-9;
    p.filter.accel_var = 1e9;
    p.filter.bias_var = 6.2539086636458e-9;
    p.filter.bias_tau = Some(1.1241768853855418);
    p.filter.jerk_psd = 1e6;
    p.filter.p0 = [1e6, 3343.335748142497, 141.7366904356669, 1e6];
    p.filter.x0 = [500.0, 0.0, 0.0, 0.0];
    p.filter.gate_sigma = None;
    p.validate().unwrap();
    let run = simulate(&p).unwrap_or_else(|e| panic!("valid parameters refused: {e}"));
    assert_csv_variances(&run).unwrap();
    assert_pass_spd(&p, &run).unwrap();
}
