//! Parameters at the ends of every slider and beyond (issue 6): variances from 1e-12 to 1e12,
//! dt from 1 ms to 10 s, P(0) from 1e-12 to 1e12. The run either gives finite outputs with a
//! positive variance everywhere, or is refused with an error naming what is wrong; never NaN,
//! never a panic.
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use altfuse::params::Params;
use altfuse::simulation::simulate;
use proptest::prelude::*;

fn logu(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..hi).prop_map(|e: f64| 10f64.powf(e))
}

fn check(p: &Params) -> Result<(), TestCaseError> {
    match std::panic::catch_unwind(|| simulate(p)) {
        Err(_) => prop_assert!(false, "panicked for {:?}", p),
        Ok(Err(e)) => {
            let msg = e.to_string();
            prop_assert!(
                !msg.is_empty() && !msg.contains("NaN"),
                "unclear refusal: {msg}"
            );
        }
        Ok(Ok(run)) => {
            for (f, s) in run.output.filtered.iter().zip(&run.output.smoothed) {
                prop_assert!(
                    f.x.iter()
                        .chain(&f.var)
                        .chain(&s.x)
                        .chain(&s.var)
                        .all(|v| v.is_finite()),
                    "non-finite output"
                );
                prop_assert!(
                    f.var.iter().all(|v| *v > 0.0),
                    "non-positive variance {:?}",
                    f.var
                );
            }
            let m = &run.metrics;
            prop_assert!(
                m.rmse.estimate.overall.is_finite()
                    && m.mean_nees.is_finite()
                    && m.final_sigma_h.is_finite()
            );
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn any_variance_from_1e_minus_12_to_1e12(
        gps in prop::array::uniform2(logu(-12.0, 12.0)),
        baro in logu(-12.0, 12.0),
        accel in logu(-12.0, 12.0),
        jerk in logu(-12.0, 12.0),
        bias in logu(-12.0, 12.0),
        p0 in prop::array::uniform4(logu(-12.0, 12.0)),
        dt in logu(-3.0, 1.0),
        mistuned in any::<bool>(),
    ) {
        let mut p = Params::default();
        p.scenario.duration = 30.0;
        p.scenario.dt = dt;
        p.sensors.gps_var = gps;
        p.sensors.baro_var = baro;
        p.sensors.accel_var = accel;
        p.sensors.bias_var = bias;
        if mistuned {
            p.filter.gps_var = [1e12 / gps[0].max(1.0), 1e-12 * gps[1]];
        } else {
            p.filter.gps_var = gps;
            p.filter.baro_var = baro;
            p.filter.accel_var = accel;
            p.filter.bias_var = bias;
        }
        p.filter.jerk_psd = jerk;
        p.filter.p0 = p0;
        check(&p)?;
    }
}

#[test]
fn a_day_at_100_hz_is_refused_with_the_reason() {
    let mut p = Params::default();
    p.scenario.duration = 86_400.0;
    p.scenario.dt = 0.01;
    let msg = simulate(&p).unwrap_err().to_string();
    assert!(
        msg.contains("scenario.duration") && msg.contains("samples"),
        "{msg}"
    );
}

#[test]
fn ten_second_steps_and_one_millisecond_steps_run() {
    for dt in [10.0, 0.001] {
        let mut p = Params::default();
        p.scenario.duration = if dt > 1.0 { 200.0 } else { 20.0 };
        p.scenario.dt = dt;
        let run = simulate(&p).unwrap();
        assert!(run
            .output
            .filtered
            .iter()
            .all(|f| f.x.iter().all(|v| v.is_finite())));
    }
}
