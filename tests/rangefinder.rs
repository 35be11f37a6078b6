//! The rangefinder and the height above ground: the sample screening against closed forms
//! (range·cos φ·cos θ, the 45° tilt limit, the sensor's [min, max], the signal quality), the
//! terrain filter on a synthetic flight over a known 5 m box, and the real PX4 log with a
//! rangefinder against the autopilot's own height above ground (`dist_bottom`).
//!
//! The logs are part of the repository: a missing one fails the test that reads it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::atmosphere::G_N;
use altfuse::fusion::{fuse, vertical_ranges, AboveGround, FusedTrack};
use altfuse::logs::{
    read_logs, synth, AccelSample, AltFrame, AttitudeSample, AttitudeStream, ColumnMap, FlightLog,
    GpsSample, InputFile, RangeSample, RangeStream,
};
use altfuse::params::{HeightRef, Params};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

fn sample(t: f64, d: f64) -> RangeSample {
    RangeSample {
        t,
        distance: d,
        min: Some(0.2),
        max: Some(20.0),
        quality: None,
        orientation: Some(25),
        status: None,
    }
}

fn ranges(name: &str, samples: Vec<RangeSample>) -> RangeStream {
    RangeStream {
        name: name.into(),
        sources: Vec::new(),
        meta: (),
        samples,
    }
}

fn attitude(samples: Vec<AttitudeSample>) -> Option<AttitudeStream> {
    Some(AttitudeStream {
        name: "ATT".into(),
        sources: Vec::new(),
        meta: (),
        samples,
    })
}

/// A constant attitude (roll 0.3 rad, pitch −0.2 rad): every vertical range is the closed form
/// d·cos φ·cos θ.
#[test]
fn the_vertical_range_is_range_times_cos_roll_times_cos_pitch() {
    let (roll, pitch) = (0.3f64, -0.2f64);
    let mut log = synth::flight();
    log.attitude = attitude(
        (0..=10)
            .map(|k| AttitudeSample {
                t: k as f64,
                roll,
                pitch,
            })
            .collect(),
    );
    log.ranges.push(ranges(
        "distance_sensor_0",
        (0..90)
            .map(|k| sample(0.05 + k as f64 * 0.1, 2.0 + 0.1 * k as f64))
            .collect(),
    ));
    let set = vertical_ranges(&log).unwrap();
    assert_eq!(set.samples.len(), 90);
    for (v, k) in set.samples.iter().zip(0..) {
        let d = 2.0 + 0.1 * k as f64;
        let want = d * roll.cos() * pitch.cos();
        assert!((v.z - want).abs() < 1e-12, "{} vs {want}", v.z);
    }
}

/// The tilt limit is on the angle between the sensor axis and the vertical,
/// acos(cos φ·cos θ) ≤ 45°: roll 44.9° is kept, 45.1° is not; roll 30° with pitch 36° (each
/// below 45°, together 45.5°) is not either. Attitude is held between its samples here (one
/// sample per range time).
#[test]
fn a_range_at_44_9_degrees_of_tilt_is_kept_and_at_45_1_rejected() {
    let cases = [
        (44.9f64, 0.0f64, true),
        (45.1, 0.0, false),
        (0.0, 44.9, true),
        (0.0, -45.1, false),
        (30.0, 36.0, false),
        (30.0, 30.0, true),
    ];
    let mut log = synth::flight();
    log.attitude = attitude(
        cases
            .iter()
            .enumerate()
            .map(|(k, &(r, p, _))| AttitudeSample {
                t: k as f64,
                roll: r.to_radians(),
                pitch: p.to_radians(),
            })
            .collect(),
    );
    log.ranges.push(ranges(
        "distance_sensor_0",
        (0..cases.len()).map(|k| sample(k as f64, 5.0)).collect(),
    ));
    let set = vertical_ranges(&log).unwrap();
    let kept: Vec<f64> = set.samples.iter().map(|v| v.t).collect();
    let want: Vec<f64> = (0..cases.len())
        .filter(|&k| cases[k].2)
        .map(|k| k as f64)
        .collect();
    assert_eq!(kept, want);
    assert_eq!(set.rejected.tilted, 3);
    let (r, p) = (30f64.to_radians(), 30f64.to_radians());
    assert!((set.samples[2].z - 5.0 * r.cos() * p.cos()).abs() < 1e-12);
}

/// Outside the sensor's own [min, max] (inclusive bounds, as PX4's `isDataInRange`), at
/// signal quality 0 (PX4: invalid; None, unknown, is kept), at an ArduPilot status other than
/// 4 (Good), facing another way: left out and counted by reason. Without its own limits an
/// ArduPilot rangefinder takes `RNGFND1_MIN_CM` / `RNGFND1_MAX_CM`.
#[test]
fn out_of_range_bad_quality_and_sideways_samples_are_rejected() {
    let mut log = synth::flight();
    let mut s = vec![
        sample(0.0, 0.1),  // below min
        sample(0.1, 0.2),  // = min: kept
        sample(0.2, 20.0), // = max: kept
        sample(0.3, 20.5), // above max
        sample(0.4, 5.0),  // kept
        sample(0.5, 5.0),  // quality 0
        sample(0.6, 5.0),  // quality 50: kept
        sample(0.7, 5.0),  // status 3 (too far)
        sample(0.8, 5.0),  // status 4: kept
        sample(0.9, 5.0),  // forward-facing
        sample(1.0, f64::NAN),
    ];
    s[5].quality = Some(0.0);
    s[6].quality = Some(50.0);
    s[7].status = Some(3);
    s[8].status = Some(4);
    s[9].orientation = Some(0);
    log.ranges.push(ranges("distance_sensor_0", s));
    let set = vertical_ranges(&log).unwrap();
    let kept: Vec<f64> = set.samples.iter().map(|v| v.t).collect();
    assert_eq!(kept, vec![0.1, 0.2, 0.4, 0.6, 0.8]);
    let r = set.rejected;
    assert_eq!(
        (
            r.out_of_limits,
            r.bad_quality,
            r.not_downward,
            r.no_value,
            r.tilted
        ),
        (2, 2, 1, 1, 0),
        "{r:?}"
    );
    assert!(
        set.warnings.iter().any(|w| w.contains("6 of 11")),
        "{:?}",
        set.warnings
    );

    // ArduPilot: no limits in the message, the parameters give [0.5, 7] m.
    let mut log = synth::flight();
    let mut rfnd: Vec<RangeSample> = [0.3, 2.0, 6.9, 7.5]
        .iter()
        .enumerate()
        .map(|(k, &d)| sample(k as f64, d))
        .collect();
    for x in &mut rfnd {
        (x.min, x.max) = (None, None);
    }
    log.ranges.push(ranges("RFND[0]", rfnd));
    log.parameters.insert("RNGFND1_MIN_CM".into(), 50.0);
    log.parameters.insert("RNGFND1_MAX_CM".into(), 700.0);
    let set = vertical_ranges(&log).unwrap();
    let kept: Vec<f64> = set.samples.iter().map(|v| v.z).collect();
    assert_eq!(kept, vec![2.0, 6.9]);
    assert_eq!(set.rejected.out_of_limits, 2);
}

/// White noise of σ on a slowly climbing range (2 → 22 m): the noise from the second
/// differences is σ within 10 % (2 000 samples) and R = σ̂², floored at (1 cm)² (σ = 2 mm);
/// with fewer than 20 samples R is PX4 EKF2's model 0.1² + (0.05·d)².
#[test]
fn the_range_noise_is_measured_from_the_data_and_floored_at_a_centimetre() {
    for (sigma, seed) in [(0.3, 5u64), (0.03, 6), (0.002, 7)] {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let n1 = Normal::new(0.0, 1.0).unwrap();
        let mut log = synth::flight();
        let d = |t: f64| 2.0 + t / 10.0;
        log.ranges.push(ranges(
            "distance_sensor_0",
            (0..2000)
                .map(|k| {
                    let t = k as f64 * 0.1;
                    let mut s = sample(t, d(t) + sigma * n1.sample(&mut rng));
                    s.max = Some(30.0);
                    s
                })
                .collect(),
        ));
        let set = vertical_ranges(&log).unwrap();
        let est = set.sigma.unwrap();
        assert!(
            (est / sigma - 1.0).abs() < 0.1,
            "σ̂ {est} for σ {sigma}: {}",
            set.noise_source
        );
        let want = (est * est).max(1e-4);
        assert!(set.samples.iter().all(|v| v.var == want), "R {want}");
        if sigma < 0.01 {
            assert_eq!(want, 1e-4);
        }
    }
    let mut log = synth::flight();
    log.ranges.push(ranges(
        "distance_sensor_0",
        (0..10).map(|k| sample(k as f64, 4.0 + k as f64)).collect(),
    ));
    let set = vertical_ranges(&log).unwrap();
    assert!(set.sigma.is_none());
    for (v, k) in set.samples.iter().zip(0..) {
        let d = 4.0 + k as f64;
        assert!((v.var - (0.01 + 0.0025 * d * d)).abs() < 1e-12);
    }
}

/// The synthetic flight over a known terrain: truth, the log, the truth's height above ground.
struct Survey {
    log: FlightLog,
    /// Per time: the true height above ground.
    agl: Box<dyn Fn(f64) -> f64>,
}

/// 150 s at about 12 m over flat ground with a 5 m-high box under the vehicle from 60 to 90 s;
/// the height oscillates by ±3 m (period 40 s). GPS 5 Hz with vAcc 0.5 m, a level 100 Hz
/// accelerometer (σ 0.3 m/s²), a 20 Hz rangefinder with white noise of σ `sigma(d)` at range d.
fn survey(sigma: fn(f64) -> f64) -> Survey {
    survey_over(sigma, |t| {
        100.0 + if (60.0..90.0).contains(&t) { 5.0 } else { 0.0 }
    })
}

/// [`survey`] over the ground `ground(t)` (m MSL under the vehicle at time t).
fn survey_over(sigma: fn(f64) -> f64, ground: fn(f64) -> f64) -> Survey {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(77);
    let n1 = Normal::new(0.0, 1.0).unwrap();
    let w = std::f64::consts::TAU / 40.0;
    let h = move |t: f64| 112.0 + 3.0 * (w * t).sin();
    let a = move |t: f64| -3.0 * w * w * (w * t).sin();
    let mut log = synth::flight();
    log.gps.push(synth::gps(
        (0..750)
            .map(|k| {
                let t = k as f64 * 0.2;
                GpsSample {
                    t,
                    alt: h(t) + 0.5 * n1.sample(&mut rng),
                    vacc: Some(0.5),
                    fix_ok: true,
                }
            })
            .collect(),
    ));
    log.accel.push(synth::imu(
        (0..15_000)
            .map(|k| {
                let t = k as f64 * 0.01 + 0.003;
                AccelSample {
                    t,
                    body: [0.0, 0.0, -(G_N + a(t) + 0.3 * n1.sample(&mut rng))],
                }
            })
            .collect(),
    ));
    log.attitude = attitude(
        (0..=150)
            .map(|k| AttitudeSample {
                t: k as f64,
                roll: 0.0,
                pitch: 0.0,
            })
            .collect(),
    );
    let range_samples = (0..3000)
        .map(|k| {
            let t = k as f64 * 0.05 + 0.01;
            let d = h(t) - ground(t);
            let mut s = sample(t, d + sigma(d) * n1.sample(&mut rng));
            s.max = Some(40.0);
            s
        })
        .collect();
    log.ranges.push(ranges("distance_sensor_0", range_samples));
    Survey {
        log,
        agl: Box::new(move |t| h(t) - ground(t)),
    }
}

/// Over the box, with a laser rangefinder: the smoothed height above ground lies within its 2σ
/// of the truth at ≥ 90 % of the epochs (measured 97.6 %; the two steps, which the random walk
/// cannot follow, take most of the rest), its RMS error away from the steps is below 5 cm
/// (measured 1.0 cm), and the terrain filter's range innovations have a mean NIS in [0.5, 2]
/// (measured 0.90): the σ it reports is right. The `fuse` CSV has the two columns. An h_agl
/// from h_rel (no terrain state) fails: over the box h_rel is 5 m off.
/// A laser rangefinder's noise: 5 cm (the real log's is 3 cm).
fn laser(_d: f64) -> f64 {
    0.05
}

/// PX4 EKF2's default model, σ² = 0.1² + (0.05·d)²: a sonar-like 0.5–0.8 m at 9–15 m.
fn px4_model(d: f64) -> f64 {
    (0.01 + (0.05 * d).powi(2)).sqrt()
}

#[test]
fn the_height_above_a_known_box_is_within_its_two_sigma() {
    let (frac, rms, nis) = over_the_box(laser);
    assert!(frac >= 0.90, "{:.1} % within 2σ", 100.0 * frac);
    assert!(rms < 0.05, "RMS {rms} m away from the steps");
    assert!((0.5..=2.0).contains(&nis), "mean NIS {nis}");
}

/// With a rangefinder ten times noisier than the fused height's fast error, the terrain filter
/// (its q fitted to that noise) cannot follow the fused height's error, which then does not
/// cancel in h_agl: √P_gg understates the error (measured 79 % within 2σ, RMS 6.7 cm; the
/// module documentation of `altfuse::fusion::terrain` says so). The NIS (1.13) still holds.
#[test]
fn over_the_box_with_px4s_default_range_noise_the_nis_and_rms_hold() {
    let (frac, rms, nis) = over_the_box(px4_model);
    assert!(frac >= 0.7, "{:.1} % within 2σ", 100.0 * frac);
    assert!(rms < 0.15, "RMS {rms} m away from the steps");
    assert!((0.5..=2.0).contains(&nis), "mean NIS {nis}");
}

/// The box flight with range noise `sigma`: the fraction of epochs whose h_agl is within its
/// 2σ of the truth, the RMS error away from the steps and the mean NIS; checks the columns,
/// the 5 m of h_rel over the box and the σ's size on the way.
fn over_the_box(sigma: fn(f64) -> f64) -> (f64, f64, f64) {
    let s = survey(sigma);
    let mut p = Params::default();
    p.fusion.height_ref = HeightRef::Gnss;
    let track = fuse(&s.log, &p).unwrap();
    let r = track
        .summary
        .rangefinder
        .clone()
        .expect("rangefinder summary");
    println!("{}", track.summary);
    let (mut inside, mut n, mut se, mut n_away) = (0usize, 0usize, 0.0, 0usize);
    let mut sigma_box = Vec::new();
    for (e, agl) in track.epochs.iter().zip(&track.above_ground) {
        let Some(AboveGround { h: a, sigma: sd }) = *agl else {
            continue;
        };
        let err = a - (s.agl)(e.t);
        n += 1;
        // The RMS away from the two steps (±3 s), where the random walk cannot follow.
        if (e.t - 60.0).abs() > 3.0 && (e.t - 90.0).abs() > 3.0 {
            n_away += 1;
            se += err * err;
        }
        if err.abs() <= 2.0 * sd {
            inside += 1;
        }
        if (70.0..80.0).contains(&e.t) {
            sigma_box.push(sd);
        }
    }
    let frac = inside as f64 / n as f64;
    let rms = (se / n_away as f64).sqrt();
    println!(
        "synthetic box: {n} epochs with h_agl, {:.1} % within 2σ, RMS {rms:.3} m, mean NIS {:.3}, {} resets",
        100.0 * frac,
        r.mean_nis,
        r.resets
    );
    assert!(n > 7000, "{n} epochs with a height above ground");
    // Over the box the h_rel (height above take-off) is 5 m more than the truth: the terrain
    // state is what makes h_agl right.
    let k = track.epochs.partition_point(|e| e.t < 75.0);
    let mid = &track.epochs[k];
    assert!(((track.above_ground_at(k).unwrap().h - (s.agl)(mid.t)).abs()) < 1.0);
    assert!((mid.h_rel - (s.agl)(mid.t)).abs() > 4.0);
    let mean_sd = sigma_box.iter().sum::<f64>() / sigma_box.len() as f64;
    assert!(mean_sd > 0.01 && mean_sd < 0.5, "σ over the box {mean_sd}");
    let mut csv = Vec::new();
    altfuse::export::write_fused_csv(&track, &mut csv).unwrap();
    let header = String::from_utf8(csv).unwrap();
    let header = header.lines().next().unwrap();
    assert!(header.ends_with("h_ref,h_agl,h_agl_sigma"), "{header}");
    (frac, rms, r.mean_nis)
}

/// Before the first accepted range there is no height above ground; past the last one it is
/// kept with a σ that grows as the random walk's √(P + q·Δt); without a rangefinder the CSV
/// keeps its ten columns.
#[test]
fn no_height_above_ground_before_the_first_range_and_a_growing_sigma_after_the_last() {
    let mut s = survey(laser);
    s.log.ranges[0]
        .samples
        .retain(|x| (20.0..40.0).contains(&x.t));
    let mut p = Params::default();
    p.fusion.height_ref = HeightRef::Gnss;
    let track = fuse(&s.log, &p).unwrap();
    let first = s.log.ranges[0].samples[0].t;
    assert_eq!(track.above_ground.len(), track.epochs.len());
    for (k, e) in track.epochs.iter().enumerate() {
        assert_eq!(
            track.above_ground_at(k).is_some(),
            e.t >= first,
            "at {}",
            e.t
        );
    }
    let at = |t: f64| track.epochs.partition_point(|e| e.t < t);
    let sigma_at = |t: f64| track.above_ground_at(at(t)).unwrap().sigma;
    let (s50, s100) = (sigma_at(50.0), sigma_at(100.0));
    let q = track
        .summary
        .rangefinder
        .as_ref()
        .unwrap()
        .terrain_psd
        .unwrap();
    let time = |t: f64| track.epochs[at(t)].t;
    let want = (s50 * s50 + q * (time(100.0) - time(50.0))).sqrt();
    assert!((s100 - want).abs() < 1e-6 * want, "σ {s100} vs {want}");
    s.log.ranges.clear();
    let track: FusedTrack = fuse(&s.log, &p).unwrap();
    assert!(track.summary.rangefinder.is_none());
    assert!(track.above_ground.is_empty());
    let mut csv = Vec::new();
    altfuse::export::write_fused_csv(&track, &mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    assert_eq!(
        text.lines().next().unwrap(),
        altfuse::export::FUSED_COLUMNS.join(",")
    );
}

fn aero() -> FlightLog {
    let b = common::log_file("px4_aero_rangefinder_esc_status", "esc_status_log.ulg");
    read_logs(
        &[InputFile {
            name: "esc_status_log.ulg",
            bytes: &b,
        }],
        &ColumnMap::new(),
    )
    .unwrap()
}

/// The autopilot's height above ground (`vehicle_local_position.dist_bottom` where
/// `dist_bottom_valid`), linearly interpolated at `t` between samples at most 0.5 s apart.
fn dist_bottom(log: &FlightLog) -> impl Fn(f64) -> Option<f64> + '_ {
    let r = log
        .reference
        .iter()
        .find(|r| r.meta.frame == AltFrame::Ground)
        .expect("dist_bottom read as a Ground reference");
    assert!(r.name.ends_with("dist_bottom"), "{}", r.name);
    assert!(r.samples.len() > 200, "{} samples", r.samples.len());
    move |t: f64| {
        let s = &r.samples;
        let k = s.partition_point(|x| x.t <= t);
        let (a, b) = (s.get(k.checked_sub(1)?)?, s.get(k)?);
        (b.t - a.t <= 0.5).then(|| a.alt + (t - a.t) / (b.t - a.t) * (b.alt - a.alt))
    }
}

/// The aero log (PX4 1.9, 44 s in the air, distance_sensor 0.44–12.7 m), with its own
/// parameters (`auto`): altfuse's height above ground against PX4 EKF2's `dist_bottom`, which
/// came from the same rangefinder through EKF2's terrain estimator. The RMS of the difference is
/// bounded at 0.25 m (measured 0.12 m, mean −0.07 m: the two terrain filters differ in process
/// noise and altfuse's is smoothed), and the rangefinder's NIS is in [0.5, 2] (measured 0.93,
/// with R from the measured σ̂ = 3.1 cm and the fitted q = 0.079 m²/s).
#[test]
fn the_aero_logs_height_above_ground_follows_px4s_dist_bottom() {
    let log = aero();
    let track = fuse(&log, &Params::default()).unwrap();
    println!("{}", track.summary);
    let r = track
        .summary
        .rangefinder
        .clone()
        .expect("rangefinder fused");
    assert_eq!(r.fused_in, "terrain filter");
    let db = dist_bottom(&log);
    let d: Vec<f64> = track
        .epochs
        .iter()
        .zip(&track.above_ground)
        .filter_map(|(e, agl)| Some(agl.as_ref()?.h - db(e.t)?))
        .collect();
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    println!(
        "aero: h_agl − dist_bottom over {} epochs: RMS {rms:.3} m, mean {mean:+.3} m; rangefinder NIS {:.3}, {} accepted, {} rejected, {} resets",
        d.len(),
        r.mean_nis,
        r.accepted,
        r.rejected,
        r.resets
    );
    assert!(d.len() > 400, "{} epochs compared", d.len());
    assert!(rms < 0.25, "RMS {rms} m against dist_bottom");
    assert!(
        (0.5..=2.0).contains(&r.mean_nis),
        "rangefinder NIS {}",
        r.mean_nis
    );
}

/// `--height-ref range` on the aero log: the rangefinder is the height, so the height above
/// take-off follows the vertical range d·cos φ·cos θ (both are above the zero H_0, whatever
/// it is: this log starts in the air, so H_0 is the autopilot's origin); RMS bounded at 0.1 m (measured 4.7 cm), and h_agl is h_rel.
/// GPS height is not fused. The range's mean NIS is in [0.5, 2], as every fused sensor's: with
/// R = σ̂² (3.1 cm, the sensor's white noise) it was 2.43, because the ground's relief is in
/// the range-as-height and not in σ̂; covariance matching sets `fusion.rangeVarScale` k > 1
/// (measured k = 3.2, NIS 1.08, h_rel − d_v RMS 5.1 cm), and the report says so. The NIS is
/// held to [0.8, 1.25]: the matching once ran into a 2-cycle (k 1 ↔ 5.7, NIS 2.44 ↔ 0.70)
/// and stopped on whichever the pass count hit.
#[test]
fn under_height_ref_range_the_height_above_take_off_follows_the_range() {
    let log = aero();
    let mut p = Params::default();
    p.fusion.height_ref = HeightRef::Range;
    let track = fuse(&log, &p).unwrap();
    println!("{}", track.summary);
    assert!(track.summary.height_ref.starts_with("range"));
    let r = track
        .summary
        .rangefinder
        .clone()
        .expect("rangefinder fused");
    assert_eq!(r.fused_in, "height reference");
    assert!(track
        .warnings
        .iter()
        .any(|w| w.contains("GPS height not fused (height reference range)")));
    let set = vertical_ranges(&log).unwrap();
    let e = &track.epochs;
    let mut d = Vec::new();
    for v in &set.samples {
        let k = e.partition_point(|x| x.t < v.t);
        if let Some(x) = e.get(k).filter(|x| x.t == v.t) {
            d.push(x.h_rel - v.z);
        }
    }
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    println!(
        "aero, range reference: h_rel − d·cosφcosθ over {} samples: RMS {rms:.3} m; NIS {:.3}",
        d.len(),
        r.mean_nis
    );
    assert!(d.len() > 300, "{} samples", d.len());
    assert!(rms < 0.1, "RMS {rms} m");
    assert_eq!(track.above_ground.len(), e.len());
    for (x, agl) in e.iter().zip(&track.above_ground) {
        assert_eq!(agl.map(|a| a.h), Some(x.h_rel));
    }
    assert!(
        (0.8..=1.25).contains(&r.mean_nis),
        "rangefinder NIS {} under the range reference",
        r.mean_nis
    );
    let k = track
        .summary
        .noise
        .iter()
        .find(|n| n.parameter == "fusion.rangeVarScale")
        .expect("the range's factor in the noise report");
    assert!(k.value > 1.0, "{k:?}");
    assert!(k.source.contains("covariance matching"), "{k:?}");
    assert!(
        r.noise_source.contains("fusion.rangeVarScale"),
        "{}",
        r.noise_source
    );
}

/// The range reference over flat ground with white range noise of known σ (5 cm): nothing but
/// σ̂ is in the range, so covariance matching leaves k near 1 (≤ 1.3) and the NIS is about 1.
/// Over rolling ground (±0.3 m, an 8 s period: too slow for the second differences, which
/// still measure σ̂ = 5 cm, and unseen by the accelerometer) R = σ̂² is too small; k grows
/// (the relief's variance is 0.045 m², 18 σ̂²) and the NIS is back in [0.5, 2]. Against the
/// known σ, not the code's own output.
#[test]
fn under_the_range_reference_the_factor_on_r_measures_the_relief() {
    let flat: fn(f64) -> f64 = |_| 100.0;
    let rolling: fn(f64) -> f64 = |t| 100.0 + 0.3 * (std::f64::consts::TAU * t / 8.0).sin();
    let k_and_nis = |ground: fn(f64) -> f64, what: &str| {
        let s = survey_over(laser, ground);
        let mut p = Params::default();
        p.fusion.height_ref = HeightRef::Range;
        let track = fuse(&s.log, &p).unwrap();
        let k = track
            .summary
            .noise
            .iter()
            .find(|n| n.parameter == "fusion.rangeVarScale")
            .expect("fusion.rangeVarScale reported")
            .value;
        let r = track.summary.rangefinder.clone().unwrap();
        let sigma = r.noise_sigma.unwrap();
        println!(
            "range reference, {what} ground: σ̂ {sigma:.4} m, k {k:.3}, NIS {:.3}",
            r.mean_nis
        );
        assert!((sigma / 0.05 - 1.0).abs() < 0.1, "σ̂ {sigma}");
        (k, r.mean_nis)
    };
    let (k_flat, nis_flat) = k_and_nis(flat, "flat");
    assert!((1.0..=1.3).contains(&k_flat), "k {k_flat} over flat ground");
    assert!(
        (0.8..=1.25).contains(&nis_flat),
        "NIS {nis_flat} over flat ground"
    );
    let (k_rolling, nis_rolling) = k_and_nis(rolling, "rolling");
    assert!(k_rolling > 3.0, "k {k_rolling} over rolling ground");
    assert!(
        (0.5..=2.0).contains(&nis_rolling),
        "NIS {nis_rolling} over rolling ground"
    );
}

/// The photo table takes its `h_agl` and `h_agl_sigma` from the terrain filter: triggers every
/// 2 s over the box flight (laser rangefinder) each get a height above ground within 3σ of the
/// truth (and ≥ 90 % within 2σ), a σ of the epochs' size, and the CSV cells filled; the two
/// 13 ms after the steps onto and off the box, across the terrain filter's restarts, get none.
#[test]
fn photos_over_the_box_get_their_height_above_ground() {
    let mut s = survey(laser);
    s.log.photos.push(altfuse::logs::PhotoStream {
        name: "camera_capture_0".into(),
        sources: Vec::new(),
        meta: (),
        samples: (0..70)
            .map(|k| altfuse::logs::PhotoSample {
                t: 10.0 + 2.0 * k as f64 + 0.013,
                image: Some(k + 1),
                lat: None,
                lon: None,
                alt_msl: None,
                rel_alt: None,
                gps_alt: None,
                agl: None,
            })
            .collect(),
    });
    let mut p = Params::default();
    p.fusion.height_ref = HeightRef::Gnss;
    let track = fuse(&s.log, &p).unwrap();
    let table =
        altfuse::photos::photo_table(&s.log, &track, &altfuse::photos::PhotoOptions::default())
            .unwrap();
    assert_eq!(table.rows.len(), 70);
    let restarts = &track.summary.rangefinder.as_ref().unwrap().restarts;
    assert_eq!(restarts.len(), 2, "{restarts:?}");
    assert!(restarts[0] > 60.0 && restarts[0] < 60.1, "{restarts:?}");
    assert!(restarts[1] > 90.0 && restarts[1] < 90.1, "{restarts:?}");
    let mut within2 = 0;
    for r in &table.rows {
        if (r.t - 60.0).abs() < 0.05 || (r.t - 90.0).abs() < 0.05 {
            // The photos 13 ms after the steps onto and off the box, between the epoch before
            // the terrain filter's restart and the one after it: no height above ground.
            assert_eq!(r.h_agl, None, "at {}", r.t);
            continue;
        }
        let (a, sd) = (r.h_agl.unwrap(), r.h_agl_sigma.unwrap());
        let err = a - (s.agl)(r.t);
        assert!(
            err.abs() <= 3.0 * sd,
            "photo at {}: error {err} m, σ {sd}",
            r.t
        );
        assert!(sd > 0.0 && sd < 0.5, "σ {sd}");
        if err.abs() <= 2.0 * sd {
            within2 += 1;
        }
    }
    assert!(within2 >= 62, "{within2} of 68 within 2σ");
    let mut csv = Vec::new();
    altfuse::photos::write_photos_csv(&table, &mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let cols = common::read_columns(&text);
    assert_eq!(cols["h_agl"].iter().filter(|v| v.is_finite()).count(), 68);
    assert!(cols["h_agl_sigma"].iter().all(|v| v.is_nan() || *v > 0.0));
}
