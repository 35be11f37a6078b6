//! The honest noise fit (`altfuse::fusion::fit_noise`) on synthetic flights whose noise is
//! known: it recovers each noise parameter, the held-out half scores better, a truth outside a
//! physical range is named as on the bound, the evaluation cap is said, and a fit that only fits
//! the first half is rejected on the second.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use altfuse::fusion::{fit_noise, BoundSide, FitResult};
use altfuse::logs::{synth, AccelSample, AltFrame, BaroSample, FlightLog, GpsSample};
use altfuse::params::{HeightRef, Params};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

const G: f64 = 9.80665;
/// Stationary seconds at the start (the take-off window).
const STILL: f64 = 10.0;

/// The noise of a synthetic flight. Each `*_second` is the value from half-time on (a regime
/// change); equal to the first by default.
#[derive(Clone, Copy)]
struct Truth {
    duration: f64,
    /// GPS noise σ (m) and the vAcc the receiver reports (m): k = (σ/vAcc)².
    gps_sigma: f64,
    vacc: f64,
    /// Baro white noise σ (m), first and second half.
    baro_sigma: f64,
    baro_sigma_second: f64,
    /// Baro bias random walk density (m²/s).
    bias_walk_psd: f64,
    /// Accelerometer white noise σ per 100 Hz sample (m/s²).
    accel_sigma: f64,
    /// The vertical acceleration's random-walk density q (m²/s⁵) after the still start.
    jerk_psd: f64,
}

impl Default for Truth {
    fn default() -> Truth {
        Truth {
            duration: 400.0,
            gps_sigma: 1.5,
            vacc: 1.0,
            baro_sigma: 0.3,
            baro_sigma_second: 0.3,
            bias_walk_psd: 0.0169,
            accel_sigma: 0.3,
            jerk_psd: 0.05,
        }
    }
}

/// A flight with the noise of `truth`: 10 s still, then a vertical acceleration w + u: w a
/// random walk of density q (pulled back with a 30 s time constant), u a pull back to the start
/// (ω 0.1 rad/s, critically damped), so the vehicle stays within some 100 m. Over one 20 ms
/// accelerometer block q moves w by √(q·0.02) ≈ 0.03 m/s², the pulls by less than a tenth of
/// that. Truth on a 100 Hz grid; GPS 5 Hz, baro 10 Hz (bias a random walk), level IMU 100 Hz.
fn flight(truth: Truth, seed: u64) -> FlightLog {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let n = Normal::new(0.0, 1.0).unwrap();
    let dt = 0.01;
    let steps = (truth.duration / dt) as usize;
    let (mut h, mut v, mut w, mut b) = (100.0, 0.0, 0.0, 0.0);
    let mut log = synth::flight();
    let (mut gps, mut baro, mut acc) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..=steps {
        let t = k as f64 * dt;
        let moving = t >= STILL;
        let a = if moving {
            w - (h - 100.0) / 100.0 - v / 5.0
        } else {
            0.0
        };
        if k % 20 == 0 {
            gps.push(GpsSample {
                t,
                alt: h + truth.gps_sigma * n.sample(&mut rng),
                vacc: Some(truth.vacc),
                fix_ok: true,
            });
        }
        if k % 10 == 5 {
            let s = if t < 0.5 * truth.duration {
                truth.baro_sigma
            } else {
                truth.baro_sigma_second
            };
            baro.push(BaroSample {
                t,
                pressure_pa: None,
                alt_m: Some(h - 93.0 + b + s * n.sample(&mut rng)),
                temp_c: None,
            });
        }
        acc.push(AccelSample {
            t: t + 0.003,
            body: [0.0, 0.0, -(a + truth.accel_sigma * n.sample(&mut rng) + G)],
        });
        // Step the truth (exact for the double integration of a over one step).
        h += v * dt + 0.5 * a * dt * dt;
        v += a * dt;
        if moving {
            w += -w / 30.0 * dt + (truth.jerk_psd * dt).sqrt() * n.sample(&mut rng);
        }
        b += (truth.bias_walk_psd * dt).sqrt() * n.sample(&mut rng);
    }
    log.gps.push(synth::gps(gps));
    log.baro.push(synth::baro(AltFrame::Relative, baro));
    log.accel.push(synth::imu(acc));
    log
}

/// Starting parameters a decade or so from the truth, used as given; GPS and baro both fused
/// with the bias a random walk; R of the accelerometer is `accelVar / n` (no vibration term).
fn start() -> Params {
    let mut p = Params::default();
    p.fusion.noise_from_log = false;
    p.fusion.height_ref = HeightRef::Gnss;
    p.fusion.accel_noise_from_data = false;
    p.fusion.gps_accuracy_scale = 0.5;
    p.filter.baro_var = 1.0;
    p.filter.bias_tau = None;
    p.filter.bias_walk_psd = 1e-3;
    p.filter.accel_var = 1.0;
    p.filter.jerk_psd = 1.0;
    p.fusion.fit_max_evaluations = 3000;
    p
}

fn value(fit: &FitResult, name: &str) -> f64 {
    fit.values
        .iter()
        .find(|v| v.parameter == name)
        .unwrap_or_else(|| panic!("{name} not fitted: {:?}", fit.fitted))
        .value
}

fn notes(fit: &FitResult) -> String {
    fit.notes.join("\n")
}

#[test]
fn the_fit_recovers_known_noise_and_the_held_out_half_improves() {
    let truth = Truth::default();
    let fit = fit_noise(&flight(truth, 1), &start()).unwrap();
    println!("{fit}");
    assert!(fit.accepted, "{fit}");
    assert!(fit.converged, "{fit}");
    // Each within a stated factor of the truth: the white noises within ×1.5, the random walks
    // (seen only through what they add over the measurement noise) within ×2.
    let within = |name: &str, truth: f64, factor: f64| {
        let v = value(&fit, name);
        assert!(
            v > truth / factor && v < truth * factor,
            "{name}: fitted {v}, truth {truth} (×{factor})\n{fit}"
        );
    };
    within(
        "fusion.gpsAccuracyScale",
        (truth.gps_sigma / truth.vacc).powi(2),
        1.5,
    );
    within("filter.baroVar", truth.baro_sigma.powi(2), 1.5);
    within("filter.accelVar", truth.accel_sigma.powi(2), 1.5);
    within("filter.jerkPsd", truth.jerk_psd, 2.0);
    within("filter.biasWalkPsd", truth.bias_walk_psd, 2.0);
    // The returned parameters hold the fitted values.
    assert_eq!(fit.params.filter.baro_var, value(&fit, "filter.baroVar"));
    // Scored on the half it did not see, the fit is better than the start, per measurement too.
    let h = &fit.held_out;
    assert!(
        h.log_likelihood_after > h.log_likelihood_before + 100.0,
        "{fit}"
    );
    assert!(h.per_measurement_after > h.per_measurement_before, "{fit}");
    assert!(h.split_time > 0.45 * truth.duration && h.split_time < 0.55 * truth.duration);
    // Per measurement is the total over the count, on both halves, and printed so.
    let n_fit = fit.fit_measurements as f64;
    for (per, total, n) in [
        (
            h.per_measurement_before,
            h.log_likelihood_before,
            h.measurements as f64,
        ),
        (
            h.per_measurement_after,
            h.log_likelihood_after,
            h.measurements as f64,
        ),
    ] {
        assert!((per * n - total).abs() <= 1e-9 * total.abs(), "{fit}");
    }
    let first = format!(
        "{:.4} -> {:.4} per measurement)",
        fit.log_likelihood_before / n_fit,
        fit.log_likelihood_after / n_fit
    );
    assert!(fit.to_string().contains(&first), "{first}\n{fit}");
    // Nothing is on a bound.
    assert!(fit.values.iter().all(|v| v.at_bound.is_none()), "{fit}");
    // The held-out score is the whole run's minus the first half's: with the starting
    // parameters, the fusion's own log-likelihood over the whole log is their sum.
    let whole = altfuse::fusion::fuse(&flight(truth, 1), &start())
        .unwrap()
        .summary
        .log_likelihood;
    let sum = fit.log_likelihood_before + h.log_likelihood_before;
    assert!(
        (whole - sum).abs() <= 1e-9 * whole.abs(),
        "{whole} vs {sum}"
    );
    // The two halves of this steady flight score alike per measurement after the fit: the
    // held-out score is the whole run's minus the first half's (not plus).
    let first_half = fit.log_likelihood_after / n_fit;
    assert!(
        (h.per_measurement_after - first_half).abs() < 0.2 * first_half.abs(),
        "{first_half} vs {}\n{fit}",
        h.per_measurement_after
    );
}

#[test]
fn a_truth_outside_the_physical_range_is_named_as_on_the_bound() {
    // A baro with 1 mm of white noise (no real one: EKF2_BARO_NOISE starts at 0.01 m) whose
    // bias walks 4 cm between samples: the data ask for a baroVar of 1e-6 m², below the
    // range's 1e-4 m².
    let truth = Truth {
        baro_sigma: 0.001,
        baro_sigma_second: 0.001,
        duration: 200.0,
        ..Truth::default()
    };
    let fit = fit_noise(&flight(truth, 2), &start()).unwrap();
    println!("{fit}");
    let bv = fit
        .values
        .iter()
        .find(|v| v.parameter == "filter.baroVar")
        .unwrap();
    assert_eq!(bv.at_bound, Some(BoundSide::Lower), "{fit}");
    assert!(bv.value >= 1e-4 && bv.value <= 1.05e-4, "{fit}");
    let n = notes(&fit);
    assert!(
        n.contains("filter.baroVar") && n.contains("on the lower bound 1e-4 m²"),
        "{n}"
    );
    assert!(fit.to_string().contains("ON THE LOWER BOUND"), "{fit}");
    // The others are not on a bound.
    assert_eq!(
        fit.values.iter().filter(|v| v.at_bound.is_some()).count(),
        1,
        "{fit}"
    );
}

#[test]
fn an_evaluation_cap_of_5_is_said() {
    let mut p = start();
    p.fusion.fit_max_evaluations = 5;
    let fit = fit_noise(&flight(Truth::default(), 3), &p).unwrap();
    assert!(!fit.converged);
    // Five knobs: the first simplex alone is 6 evaluations; no iteration is started after it.
    assert_eq!((fit.iterations, fit.evaluations), (0, 6), "{fit}");
    let n = notes(&fit);
    assert!(
        n.contains("stopped at the cap of 5 evaluations (fusion.fitMaxEvaluations)"),
        "{n}"
    );
    assert!(fit.to_string().contains("not converged"), "{fit}");
}

#[test]
fn a_fit_to_a_quiet_first_half_is_rejected_on_a_noisy_second_half() {
    // The baro is 0.1 m in the first half and 3 m in the second: the first half asks for a
    // baroVar near 0.01 m², which the second half scores far worse than the start's 1 m².
    let truth = Truth {
        baro_sigma: 0.1,
        baro_sigma_second: 3.0,
        duration: 200.0,
        ..Truth::default()
    };
    let p = start();
    let fit = fit_noise(&flight(truth, 4), &p).unwrap();
    println!("{fit}");
    assert!(
        fit.log_likelihood_after > fit.log_likelihood_before,
        "the first half improves\n{fit}"
    );
    let bv = value(&fit, "filter.baroVar");
    assert!(bv < 0.05, "fitted to the quiet half: {bv}\n{fit}");
    let h = &fit.held_out;
    assert!(h.log_likelihood_after < h.log_likelihood_before, "{fit}");
    assert!(!fit.accepted, "{fit}");
    assert!(notes(&fit).contains("rejected"), "{fit}");
    // The starting parameters are returned.
    assert_eq!(fit.params.filter.baro_var, p.filter.baro_var);
    assert_eq!(fit.params.filter.accel_var, p.filter.accel_var);
    assert!(fit.to_string().contains("the fit is rejected"), "{fit}");
}

#[test]
fn a_start_outside_a_physical_range_is_said_and_the_fit_stays_inside() {
    // The paper's simulated baro (255 m², σ 16 m) is above EKF2_BARO_NOISE's 15 m.
    let mut p = start();
    p.filter.baro_var = 255.0;
    p.fusion.fit_max_evaluations = 400;
    let fit = fit_noise(&flight(Truth::default(), 5), &p).unwrap();
    let n = notes(&fit);
    assert!(
        n.contains("filter.baroVar started at 255, outside its physical range"),
        "{n}"
    );
    for v in &fit.values {
        assert!(v.value >= v.lo && v.value <= v.hi, "{fit}");
    }
}

/// A start below its range is said too: an accelerometer variance of 1e-6 (σ 0.001 m/s²) is
/// below EKF2_ACC_NOISE's minimum of 0.01 m/s².
#[test]
fn a_start_below_a_physical_range_is_said() {
    let mut p = start();
    p.filter.accel_var = 1e-6;
    let fit = fit_noise(&flight(Truth::default(), 5), &p).unwrap();
    let n = notes(&fit);
    assert!(
        n.contains("filter.accelVar started at 0.000001, outside its physical range")
            || n.contains("filter.accelVar started at 1e-6, outside its physical range"),
        "{n}"
    );
}

/// Without a reported vAcc the GPS's noise is fitted as its variance (σ² itself, within ×1.5 of
/// the truth); with one, as the scale on vAcc² (the test above). The accelerometer's and baro's
/// records carry values of their own beside the measurement, which must not count as a vAcc.
#[test]
fn a_gps_without_vacc_has_its_variance_fitted_not_an_accuracy_scale() {
    let truth = Truth::default();
    let mut log = flight(truth, 1);
    for g in &mut log.gps[0].samples {
        g.vacc = None;
    }
    let fit = fit_noise(&log, &start()).unwrap();
    println!("{fit}");
    assert!(
        !fit.fitted.iter().any(|f| f == "fusion.gpsAccuracyScale"),
        "{:?}",
        fit.fitted
    );
    let v = value(&fit, "filter.gpsVar");
    let t = truth.gps_sigma.powi(2);
    assert!(v > t / 1.5 && v < t * 1.5, "gpsVar {v}, truth {t}\n{fit}");
}

/// Only the sensors the log has are fitted: without a barometer, neither its variance nor its
/// bias walk.
#[test]
fn a_log_without_a_baro_fits_no_baro_parameter() {
    let mut log = flight(Truth::default(), 1);
    log.baro.clear();
    let fit = fit_noise(&log, &start()).unwrap();
    for name in ["filter.baroVar", "filter.biasWalkPsd"] {
        assert!(!fit.fitted.iter().any(|f| f == name), "{:?}", fit.fitted);
    }
    assert!(
        fit.fitted.iter().any(|f| f == "filter.accelVar"),
        "{:?}",
        fit.fitted
    );
}
