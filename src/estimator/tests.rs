//! The structured estimator against the textbook dense oracle (`tests/common/textbook.rs`) and
//! closed forms.

use super::filter::{predict_structured, update_sparse};
use super::smoother::smooth_step;
use super::*;
use crate::model::{observation_row, sparse_row, BiasProcess, Mat4, Measurement, SensorKind};
use crate::model::{ProcessModel, State, NX};
use crate::textbook::{self, Gaussian};
use approx::assert_relative_eq;

/// A symmetric positive-definite covariance with every correlation non-zero.
fn covariance() -> Mat4 {
    #[rustfmt::skip]
    let p = Mat4::new(
        9.0, 1.0, 0.2, 0.5,
        1.0, 4.0, 0.3, -0.1,
        0.2, 0.3, 1.0, 0.05,
        0.5, -0.1, 0.05, 16.0,
    );
    p
}

fn model() -> ProcessModel {
    ProcessModel {
        jerk_psd: 1e-4,
        bias: BiasProcess::GaussMarkov {
            variance: 25.0,
            tau: 60.0,
        },
    }
}

fn oracle(e: &Estimate<NX>) -> Gaussian<NX> {
    Gaussian { x: e.x, p: e.p }
}

#[test]
fn advance_predicts_and_refuses_time_reversal() {
    let p0 = Mat4::identity() * 10.0;
    let mut f =
        AltitudeFilter::new(model(), State::new(0.0, 1.0, 0.0, 0.0), p0, 0.0, None).unwrap();
    assert_eq!(f.advance(5.0).unwrap(), 0.0);
    assert_eq!(f.estimate().x[0], 0.0);
    assert_relative_eq!(f.advance(7.0).unwrap(), 2.0);
    assert_relative_eq!(f.estimate().x[0], 2.0);
    assert!(f.advance(6.0).is_err());
}

#[test]
fn a_scale_error_of_minus_one_or_less_is_refused() {
    let bad = AltitudeFilter::new(model(), State::zeros(), Mat4::identity(), -1.0, None);
    assert!(bad.is_err());
}

#[test]
fn structured_predict_equals_the_textbook_one() {
    let m = model();
    let p = covariance();
    let x = State::new(100.0, -2.0, 0.3, 4.0);
    for dt in [1e-3, 0.1, 2.5] {
        let mut general = Gaussian { x, p };
        general.predict(&m.f(dt), &m.q(dt));
        let mut fast = Estimate::new(x, p).unwrap();
        predict_structured(&mut fast, dt, m.f(dt)[(3, 3)], &m.q(dt)).unwrap();
        assert_relative_eq!(fast.x, general.x, max_relative = 1e-13);
        assert_relative_eq!(fast.p, general.p, max_relative = 1e-12, epsilon = 1e-12);
    }
}

/// The sparse update, and the filter's `fuse` that reaches it through the kind's row, equal the
/// textbook update with the kind's observation row, the baro's scale error included.
#[test]
fn sparse_update_equals_the_textbook_one_for_every_sensor() {
    let p = covariance();
    let x = State::new(100.0, -2.0, 0.3, 4.0);
    for kind in [
        SensorKind::Gps,
        SensorKind::Baro,
        SensorKind::Accel,
        SensorKind::Climb,
        SensorKind::Range,
    ] {
        for gate in [None, Some(3.0), Some(0.01)] {
            let mut general = Gaussian { x, p };
            let gi = general.update(97.5, &observation_row(kind, 0.02), 2.0, gate);
            let mut sparse = Estimate::new(x, p).unwrap();
            let si = update_sparse(&mut sparse, 97.5, sparse_row(kind, 0.02), 2.0, gate).unwrap();
            let mut f = AltitudeFilter::new(model(), x, p, 0.02, gate).unwrap();
            let (z, r) = (97.5, 2.0);
            let fi = f.fuse(&Measurement { kind, z, r }).unwrap();
            for (inn, est) in [(si, &sparse), (fi, f.estimate())] {
                assert_eq!(inn.accepted, gi.accepted, "{kind:?} {gate:?}");
                assert_relative_eq!(inn.nis, gi.nis, max_relative = 1e-14);
                assert_relative_eq!(est.x, general.x, max_relative = 1e-14);
                assert_relative_eq!(est.p, general.p, max_relative = 1e-13, epsilon = 1e-13);
            }
        }
    }
    let mut e = Estimate::new(x, p).unwrap();
    assert!(update_sparse(
        &mut e,
        f64::NAN,
        sparse_row(SensorKind::Gps, 0.0),
        1.0,
        None
    )
    .is_err());
    assert!(update_sparse(&mut e, 1.0, sparse_row(SensorKind::Gps, 0.0), 0.0, None).is_err());
    assert!(update_sparse(&mut e, 1.0, sparse_row(SensorKind::Gps, 0.0), -1.0, None).is_err());
}

#[test]
fn the_update_is_symmetric_by_construction_and_matches_the_short_form() {
    // Textbook short form P⁺ = P − K hᵀ P, on a well-conditioned case.
    let p = covariance();
    let x = State::new(1.0, 2.0, 0.0, 0.0);
    let h = observation_row(SensorKind::Baro, 0.0);
    let r = 2.0;
    let mut e = Estimate::new(x, p).unwrap();
    let inn = update_sparse(&mut e, 3.0, sparse_row(SensorKind::Baro, 0.0), r, None).unwrap();
    let s = (h.transpose() * p * h)[(0, 0)] + r;
    let k = p * h / s;
    assert_relative_eq!(inn.s, s, max_relative = 1e-14);
    assert_relative_eq!(e.p, p - k * h.transpose() * p, max_relative = 1e-12);
    assert_eq!(e.p, e.p.transpose());
}

#[test]
fn the_gate_rejects_an_outlier_and_leaves_the_estimate() {
    let mut e = Estimate::new(State::zeros(), Mat4::identity()).unwrap();
    let before = e;
    let row = sparse_row(SensorKind::Gps, 0.0);
    let inn = update_sparse(&mut e, 100.0, row, 1.0, Some(3.0)).unwrap();
    assert!(!inn.accepted);
    assert_relative_eq!(inn.nis, 100.0 * 100.0 / 2.0);
    assert_eq!(e, before);
    assert!(
        update_sparse(&mut e, 1.0, row, 1.0, Some(3.0))
            .unwrap()
            .accepted
    );
    assert_relative_eq!(e.x[0], 0.5);
}

#[test]
fn all_finite_sees_a_nan_or_infinity_anywhere() {
    let x = State::new(1.0, -2.0, 3.0, 4.0);
    let p = Mat4::identity() * 5.0;
    assert!(all_finite(&x, &p));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for i in 0..4 {
            let mut y = x;
            y[i] = bad;
            assert!(!all_finite(&y, &p));
            for j in 0..4 {
                let mut q = p;
                q[(i, j)] = bad;
                assert!(!all_finite(&x, &q), "{bad} at ({i}, {j})");
            }
        }
    }
}

#[test]
fn an_initial_covariance_that_is_not_positive_definite_is_refused() {
    let mut p = Mat4::identity();
    p[(0, 1)] = 2.0;
    p[(1, 0)] = 2.0;
    assert!(Estimate::new(State::zeros(), p).is_err());
    assert!(Estimate::new(State::zeros(), Mat4::identity() * f64::NAN).is_err());
}

#[test]
fn cholesky_solve_and_quadratic_form_match_nalgebra() {
    let p = covariance();
    let c = Cholesky::new(&p).unwrap();
    let l = c.lower();
    assert_relative_eq!(l * l.transpose(), p, max_relative = 1e-14);
    assert_relative_eq!(
        l,
        nalgebra::Cholesky::new(p).unwrap().l(),
        max_relative = 1e-14
    );
    let e = State::new(1.0, -2.0, 0.5, 3.0);
    let inv = p.try_inverse().unwrap();
    let direct = e.dot(&(inv * e));
    assert_relative_eq!(c.quadratic_form_inv(&e), direct, max_relative = 1e-13);
    assert_relative_eq!(c.solve(&e), inv * e, max_relative = 1e-12);
    let mut singular = p;
    for i in 0..3 {
        singular[(i, 3)] = 0.0;
        singular[(3, i)] = 0.0;
    }
    singular[(3, 3)] = 0.0;
    assert!(Cholesky::new(&singular).is_none());
    assert!(Cholesky::new(&(p * f64::NAN)).is_none());
}

#[test]
fn structured_smoother_step_equals_the_textbook_rts() {
    let m = model();
    let p = covariance();
    let post0 = Estimate::new(State::new(100.0, -2.0, 0.3, 4.0), p).unwrap();
    for dt in [1e-3, 0.1, 2.5] {
        let mut prior1 = oracle(&post0);
        prior1.predict(&m.f(dt), &m.q(dt));
        let mut post1 = prior1;
        post1.update(97.0, &State::new(1.0, 0.0, 0.0, 0.0), 4.0, None);
        post1.update(0.2, &State::new(0.0, 0.0, 1.0, 0.0), 0.01, None);
        let general =
            textbook::rts_smooth(&[oracle(&post0), prior1], &[oracle(&post0), post1], |_| {
                m.f(dt)
            });
        let phi = m.f(dt)[(3, 3)];
        let as_est = |g: Gaussian<NX>| Estimate { x: g.x, p: g.p };
        let fast = smooth_step(&post0, &as_est(prior1), &as_est(post1), dt, phi, &m.q(dt)).unwrap();
        assert_relative_eq!(fast.x, general[0].x, max_relative = 1e-12);
        assert_relative_eq!(fast.p, general[0].p, max_relative = 1e-10, epsilon = 1e-12);
        assert!(
            (fast.p[(0, 0)] - post0.p[(0, 0)]).abs() > 1e-6,
            "smoothing changed nothing"
        );
    }
}

/// A whole pass over irregular epochs (some with two measurements, one with none, a repeated
/// time) and its smoother, against the textbook filter and smoother run on the same epochs.
#[test]
fn a_pass_and_its_smoother_equal_the_textbook_run() {
    let m = model();
    let x0 = State::new(10.0, 0.0, 0.0, 0.0);
    let p0 = Mat4::from_diagonal(&State::new(100.0, 10.0, 1.0, 25.0));
    let times = [0.0, 0.1, 0.25, 0.25, 0.9, 1.0, 3.0, 3.05, 3.1];
    let meas = |k: usize| -> Vec<Measurement> {
        let z = 10.0 + (k as f64).sin();
        let mut v = vec![Measurement {
            kind: SensorKind::Gps,
            z,
            r: 4.0,
        }];
        if k % 2 == 0 {
            v.push(Measurement {
                kind: SensorKind::Baro,
                z: z + 1.0,
                r: 9.0,
            });
        }
        if k == 4 {
            v.clear();
        }
        v
    };
    let filter = AltitudeFilter::new(m, x0, p0, 0.0, None).unwrap();
    let mut pass = Pass::new(filter, Some(Kept::<Estimate<NX>>::default()));
    let mut g = Gaussian { x: x0, p: p0 };
    let (mut priors, mut posts) = (Vec::new(), Vec::new());
    for (k, &t) in times.iter().enumerate() {
        pass.epoch(t).unwrap();
        if k > 0 {
            let dt = t - times[k - 1];
            g.predict(&m.f(dt), &m.q(dt));
        }
        priors.push(g);
        for me in meas(k) {
            pass.fuse(&me).unwrap();
            g.update(me.z, &observation_row(me.kind, 0.0), me.r, None);
        }
        posts.push(g);
        assert_relative_eq!(pass.estimate().x, g.x, max_relative = 1e-12);
        assert_relative_eq!(
            pass.estimate().p,
            g.p,
            max_relative = 1e-10,
            epsilon = 1e-12
        );
    }
    let mut kept = pass.finish().unwrap();
    assert_eq!(kept.len(), times.len());
    let oracle = textbook::rts_smooth(&priors, &posts, |k| m.f(times[k] - times[k - 1]));
    smooth(&mut kept, &m).unwrap();
    assert_eq!(kept.smoothed.len(), times.len());
    for (k, e) in kept.smoothed.iter().enumerate() {
        let e = e.expect("every epoch smoothed");
        assert_relative_eq!(e.x, oracle[k].x, max_relative = 1e-9, epsilon = 1e-9);
        assert_relative_eq!(e.p, oracle[k].p, max_relative = 1e-7, epsilon = 1e-9);
    }
}

/// A restart begins a new segment: the epochs before it are smoothed as if the pass ended
/// there.
#[test]
fn the_smoother_does_not_smooth_across_a_restart() {
    let m = model();
    let p0 = Mat4::identity() * 10.0;
    let run = |restart: bool| {
        let filter = AltitudeFilter::new(m, State::zeros(), p0, 0.0, None).unwrap();
        let mut pass = Pass::new(filter, Some(Kept::<Estimate<NX>>::default()));
        for k in 0..8 {
            pass.epoch(k as f64 * 0.5).unwrap();
            if restart && k == 4 {
                pass.restart(Estimate::new(State::new(50.0, 0.0, 0.0, 0.0), p0).unwrap());
            }
            let gps = Measurement {
                kind: SensorKind::Gps,
                z: if k < 4 { 1.0 } else { 50.0 },
                r: 1.0,
            };
            pass.fuse(&gps).unwrap();
        }
        let mut kept = pass.finish().unwrap();
        assert_eq!(kept.epochs[4].new_segment, restart);
        smooth(&mut kept, &m).unwrap();
        let h: Vec<f64> = kept.smoothed.iter().map(|e| e.unwrap().x[0]).collect();
        (kept.epochs, h)
    };
    let (epochs, h) = run(true);
    // Before the restart: the smoothed value of the last epoch equals its filtered one.
    assert_eq!(h[3], epochs[3].x()[0]);
    assert!(h[..4].iter().all(|v| (v - 1.0).abs() < 1.0), "{h:?}");
    // Without the restart the 50 m measurements pull the earlier epochs.
    let (_, pulled) = run(false);
    assert!(pulled[3] > h[3] + 1.0, "{pulled:?}");
}

#[test]
fn a_pass_that_keeps_nothing_runs_the_same_filter() {
    let m = model();
    let p0 = Mat4::identity() * 10.0;
    let make = || AltitudeFilter::new(m, State::zeros(), p0, 0.0, None).unwrap();
    let (mut kept, mut bare) = (
        Pass::new(make(), Some(Kept::<Estimate<NX>>::default())),
        Pass::<Kept>::new(make(), None),
    );
    for k in 0..4 {
        let gps = Measurement {
            kind: SensorKind::Gps,
            z: k as f64,
            r: 2.0,
        };
        for p in [&mut kept, &mut bare] {
            p.epoch(k as f64).unwrap();
            p.fuse(&gps).unwrap();
        }
    }
    assert_eq!(kept.estimate(), bare.estimate());
    assert_eq!(kept.finish().unwrap().len(), 4);
    assert!(bare.finish().is_none());
}

#[test]
fn an_epoch_packs_and_unpacks_its_posterior_exactly() {
    let e = Estimate::new(State::new(1.0, 2.0, 3.0, 4.0), covariance()).unwrap();
    let ep = Epoch::new(5.0, 0.1, false, &e);
    assert_eq!(ep.estimate(), e);
    assert_eq!(ep.p_hh(), 9.0);
    assert_eq!(ep.x(), [1.0, 2.0, 3.0, 4.0]);
}

/// The definiteness test's fast path (`scaled_pivots_pass`, no division) against the
/// factorisation (`ldl_pivots_pass`) and against the pivots the matrices were built with:
/// P = L D Lᵀ with a unit lower-triangular L (entries in ±2) and pivots d_j of 1e-30…1e12, so
/// each pivot fraction d_j / P_jj is known from the construction, up to the rounding of P's
/// entries (each pivot moves by at most about 16ε·max|P|, with multipliers of at most 2). A
/// matrix is used only when that leaves the answer certain with a factor 10 to spare.
#[test]
fn scaled_pivot_test_agrees_with_the_factorisation_and_the_construction() {
    use super::filter::{ldl_pivots_pass, scaled_pivots_pass, MIN_PIVOT_FRACTION as F};
    use rand::{Rng, SeedableRng};
    let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
    let (mut passed, mut failed) = (0, 0);
    for _ in 0..20_000 {
        let mut l = Mat4::identity();
        for i in 1..NX {
            for j in 0..i {
                l[(i, j)] = rng.random_range(-2.0..2.0);
            }
        }
        // A common scale over 1e±10, pivots spread 1e±2 about it, and some far below it.
        let scale = 10f64.powf(rng.random_range(-10.0..10.0));
        let d: [f64; NX] = std::array::from_fn(|_| {
            let e = if rng.random_bool(0.2) {
                rng.random_range(-20.0..-14.0)
            } else {
                rng.random_range(-2.0..2.0)
            };
            scale * 10f64.powf(e)
        });
        let dm = Mat4::from_diagonal(&State::from(d));
        let p = l * dm * l.transpose();
        let p = (p + p.transpose()) * 0.5;
        let rounding = 16.0 * f64::EPSILON * p.amax();
        let certain_pass = (0..NX).all(|j| (d[j] - rounding) / p[(j, j)] > 10.0 * F);
        let certain_fail = (0..NX).any(|j| (d[j] + rounding) / p[(j, j)] < F / 10.0);
        if certain_pass == certain_fail {
            continue;
        }
        assert_eq!(
            scaled_pivots_pass(&p),
            certain_pass,
            "fast path on {p} {d:?}"
        );
        assert_eq!(
            ldl_pivots_pass(&p),
            certain_pass,
            "factorisation on {p} {d:?}"
        );
        if certain_pass {
            passed += 1;
        } else {
            failed += 1;
        }
    }
    // Both outcomes were exercised many times.
    assert!(
        passed > 1000 && failed > 1000,
        "{passed} passed, {failed} failed"
    );
}

/// Beyond the fast path's range (its products reach P's entries to the eighth power), a
/// positive definite matrix fails it by overflow or underflow and the factorisation decides;
/// NaN, an infinity and a negative definite matrix fail both.
#[test]
fn huge_and_tiny_covariances_fall_back_to_the_factorisation() {
    use super::filter::{ldl_pivots_pass, numerically_positive_definite, scaled_pivots_pass};
    let c = covariance();
    assert!(scaled_pivots_pass(&c) && ldl_pivots_pass(&c));
    for s in [1e60, 1e-60] {
        let p = c * s;
        assert!(
            !scaled_pivots_pass(&p),
            "{s}: the fast path should be out of range"
        );
        assert!(numerically_positive_definite(&p), "{s}");
    }
    for bad in [f64::NAN, f64::INFINITY] {
        let mut p = c;
        p[(3, 2)] = bad;
        p[(2, 3)] = bad;
        assert!(
            !scaled_pivots_pass(&p) && !numerically_positive_definite(&p),
            "{bad}"
        );
    }
    assert!(!scaled_pivots_pass(&(c * -1.0)));
}
