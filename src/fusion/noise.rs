//! The noise of a real log, from the log itself (`fusion.noiseFromLog`): what the fusion uses
//! instead of the paper's simulation values, each with where it came from.
//!
//! | value | from |
//! |---|---|
//! | `filter.baroVar` (m²) | the barometer's own scatter: the larger of the robust variance (1.4826·MAD)² of its altitude over the take-off window and of its white part over the flight (second differences, var(Δ²z) = 6σ²), floored at (0.1 m)² |
//! | `fusion.gpsAccuracyScale`, `fusion.gpsVarFloor` | PX4 EKF2 `R = (1.5·clamp(vAcc, EKF2_GPS_P_NOISE = 0.5 m, …))²`: scale 1.5² and floor (1.5·0.5 m)² |
//! | `filter.gpsVar[i]` (m², no reported accuracy) | the receiver's white scatter over the flight (second differences), floored at the same (1.5·0.5 m)² (ArduPilot EK3 `EK3_POSNE_M_NSE` 0.5 m × 1.5) |
//! | `filter.accelVar` ((m/s²)²) | the robust variance of the vertical acceleration over the take-off window (the vibration measured in flight is added per measurement, `fusion.accelNoiseFromData`) |
//! | `filter.jerkPsd` (m²/s⁵) | the accelerometer's own vertical signal: for a random-walk acceleration of density q the means of two adjacent windows of T s differ by var = 2qT/3; the white noise's 2σ²/N is removed first |
//! | bias | a random walk (`filter.biasTau = null`) of density 0.13 m/s/√Hz (PX4 EKF2 `baro_bias_nsd`), `filter.biasWalkPsd` = 0.0169 m²/s |
//! | `fusion.rangeVarScale` (under `heightRef = "range"` only) | starts at 1 (R = σ̂², the rangefinder's own white noise, [`super::sensors::range`]) and is set by the covariance matching below, never below 1, its step in ln k halved each time it changes direction: the ground's relief is in the range-as-height and only the innovations see it |
//!
//! A log that starts in the air ([`super::ground`]) has no stationary window: its baro and
//! accelerometer variances come from their white part over the flight alone, and the source
//! says so.
//!
//! A value the log cannot give (too few samples) keeps the value passed in, and says so.

use super::sensors::accel::vertical_series;
use super::sensors::range::vertical_ranges;
use super::TakeoffPlane;
use crate::logs::FlightLog;
use crate::params::{HeightRef, Params};
use crate::stats::median;
use serde::Serialize;

/// PX4 EKF2's floor under the GPS accuracy (`EKF2_GPS_P_NOISE`, m) and its factor on it.
const GPS_NOISE_FLOOR_M: f64 = 0.5;
const GPS_ACCURACY_FACTOR: f64 = 1.5;
/// PX4 EKF2's baro bias random walk (`baro_bias_nsd`, m/s/√Hz).
const BARO_BIAS_NSD: f64 = 0.13;
/// Floor under the baro's standard deviation (m): a quantised or heavily filtered baro reads
/// the same value for seconds, yet it is not a 1 cm sensor in flight.
const BARO_SIGMA_FLOOR_M: f64 = 0.1;
/// Floor under the accelerometer's standard deviation (m/s²).
const ACCEL_SIGMA_FLOOR: f64 = 0.01;
/// Window (s) of the accelerometer means the jerk density is measured on.
const JERK_WINDOW_S: f64 = 0.5;
/// Floor under the jerk density (m²/s⁵): the filter must follow some change of acceleration.
const JERK_PSD_FLOOR: f64 = 1e-3;
/// Fewest samples a statistic is taken from.
const MIN_SAMPLES: usize = 10;

/// One noise value the fusion used, and where it came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct NoiseValue {
    /// The parameter's JSON path, e.g. `filter.baroVar`.
    pub parameter: String,
    /// Its value, in `unit`.
    pub value: f64,
    /// Its unit.
    pub unit: String,
    /// Where it came from.
    pub source: String,
}

impl NoiseValue {
    fn new(parameter: &str, value: f64, unit: &str, source: String) -> NoiseValue {
        NoiseValue {
            parameter: parameter.into(),
            value,
            unit: unit.into(),
            source,
        }
    }
}

/// 1.4826·MAD of the finite values (`None` below [`MIN_SAMPLES`]).
fn robust_sigma(values: &[f64]) -> Option<f64> {
    if values.iter().filter(|v| v.is_finite()).count() < MIN_SAMPLES {
        return None;
    }
    let m = median(values)?;
    let dev: Vec<f64> = values.iter().map(|v| (v - m).abs()).collect();
    median(&dev).map(|mad| 1.482_6 * mad)
}

/// The white-noise σ of a sampled signal from its second differences (var(Δ²z) = 6σ² for
/// white noise; a smooth signal adds almost nothing), robustly.
fn white_sigma(z: &[f64]) -> Option<f64> {
    let d2: Vec<f64> = z.windows(3).map(|w| w[2] - 2.0 * w[1] + w[0]).collect();
    robust_sigma(&d2).map(|s| s / 6f64.sqrt())
}

/// `params` with the noise estimated from `log` (the module documentation), and the values
/// with their sources; `params` unchanged (and no values) when `fusion.noiseFromLog` is off.
pub(super) fn from_log(
    log: &FlightLog,
    params: &Params,
    takeoff: Option<&TakeoffPlane>,
) -> (Params, Vec<NoiseValue>) {
    let mut p = params.clone();
    let mut out = Vec::new();
    if !params.fusion.noise_from_log {
        return (p, out);
    }
    // A window that is not on the ground is flight, not "stationary" noise: left out, and the
    // white part over the flight is the next-best source.
    let in_air = takeoff.is_some_and(|tk| !tk.on_ground);
    let inside =
        |t: f64| takeoff.is_some_and(|tk| tk.on_ground && t >= tk.t_start && t <= tk.t_end);
    let no_window = "the log starts in the air: no stationary window";
    // Barometer.
    if let (Some(b), Some(tk)) = (log.baro.first(), takeoff) {
        let z: Vec<(f64, f64)> = b
            .samples
            .iter()
            .filter_map(|s| tk.baro_altitude(s).map(|z| (s.t, z)))
            .collect();
        let window: Vec<f64> = z.iter().filter(|s| inside(s.0)).map(|s| s.1).collect();
        let all: Vec<f64> = z.iter().map(|s| s.1).collect();
        let (w, f) = (robust_sigma(&window), white_sigma(&all));
        if w.is_some() || f.is_some() {
            let (w, f) = (w.unwrap_or(0.0), f.unwrap_or(0.0));
            let sigma = w.max(f).max(BARO_SIGMA_FLOOR_M);
            p.filter.baro_var = sigma * sigma;
            let why = if sigma == BARO_SIGMA_FLOOR_M {
                format!("the floor {BARO_SIGMA_FLOOR_M} m")
            } else if w >= f {
                format!("take-off window, {} samples", window.len())
            } else {
                format!("white part over the flight, {} samples", all.len())
            };
            let window_text = if in_air {
                no_window.to_owned()
            } else {
                format!("take-off window {w:.3} m")
            };
            out.push(NoiseValue::new(
                "filter.baroVar",
                p.filter.baro_var,
                "m²",
                format!(
                    "{}: σ {sigma:.3} m ({why}; {window_text}, flight {f:.3} m)",
                    b.name
                ),
            ));
        }
        p.filter.bias_tau = None;
        p.filter.bias_walk_psd = BARO_BIAS_NSD * BARO_BIAS_NSD;
        out.push(NoiseValue::new(
            "filter.biasWalkPsd",
            p.filter.bias_walk_psd,
            "m²/s",
            format!(
                "a random walk of {BARO_BIAS_NSD} m/s/√Hz (PX4 EKF2 baro_bias_nsd), so filter.biasTau is null (no Gauss–Markov pull)"
            ),
        ));
    }
    // GPS.
    if !log.gps.is_empty() {
        p.fusion.gps_accuracy_scale = GPS_ACCURACY_FACTOR * GPS_ACCURACY_FACTOR;
        p.fusion.gps_var_floor = (GPS_ACCURACY_FACTOR * GPS_NOISE_FLOOR_M).powi(2);
        let reported = log
            .gps
            .iter()
            .any(|g| g.samples.iter().any(|s| s.vacc.is_some()));
        if reported && params.fusion.use_reported_accuracy {
            out.push(NoiseValue::new(
                "fusion.gpsAccuracyScale",
                p.fusion.gps_accuracy_scale,
                "",
                format!(
                    "PX4 EKF2: R = ({GPS_ACCURACY_FACTOR}·max(vAcc, {GPS_NOISE_FLOOR_M} m))² from the receiver's reported accuracy"
                ),
            ));
            out.push(NoiseValue::new(
                "fusion.gpsVarFloor",
                p.fusion.gps_var_floor,
                "m²",
                format!("({GPS_ACCURACY_FACTOR}·{GPS_NOISE_FLOOR_M} m)², EKF2_GPS_P_NOISE"),
            ));
        }
        for (i, g) in log.gps.iter().enumerate().take(2) {
            let z: Vec<f64> = g
                .samples
                .iter()
                .filter(|s| s.fix_ok)
                .map(|s| s.alt)
                .collect();
            if let Some(s) = white_sigma(&z) {
                let var = (s * s).max(p.fusion.gps_var_floor);
                p.filter.gps_var[i] = var;
                if !reported || !params.fusion.use_reported_accuracy {
                    out.push(NoiseValue::new(
                        &format!("filter.gpsVar[{i}]"),
                        var,
                        "m²",
                        format!(
                            "{}: white part over the flight σ {s:.3} m, {} fixes, floored at ({GPS_ACCURACY_FACTOR}·{GPS_NOISE_FLOOR_M} m)² (EK3_POSNE_M_NSE)",
                            g.name,
                            z.len()
                        ),
                    ));
                }
            }
        }
    }
    // Accelerometer.
    if let Some((name, series)) = vertical_series(log, params) {
        let window: Vec<f64> = series.iter().filter(|s| inside(s.0)).map(|s| s.1).collect();
        let w = robust_sigma(&window);
        let f = successive_variance(&series).map(f64::sqrt);
        if w.is_some() || f.is_some() {
            let (w, f) = (w.unwrap_or(0.0), f.unwrap_or(0.0));
            let s = w.max(f).max(ACCEL_SIGMA_FLOOR);
            p.filter.accel_var = s * s;
            // The flight's vibration is in this variance (and matched on the innovations
            // below): not added again per measurement.
            p.fusion.accel_noise_from_data = false;
            out.push(NoiseValue::new(
                "filter.accelVar",
                p.filter.accel_var,
                "(m/s²)²",
                format!(
                    "{name}: σ {s:.3} m/s² per sample ({}; vibration over the flight ½(Δa)² {f:.3} m/s², {} samples)",
                    if in_air {
                        no_window.to_owned()
                    } else {
                        format!("take-off window {w:.3} m/s², {} samples", window.len())
                    },
                    series.len()
                ),
            ));
        }
        if let Some((q, n)) = jerk_density(&series) {
            p.filter.jerk_psd = q.max(JERK_PSD_FLOOR);
            out.push(NoiseValue::new(
                "filter.jerkPsd",
                p.filter.jerk_psd,
                "m²/s⁵",
                format!(
                    "{name}: {n} pairs of adjacent {JERK_WINDOW_S} s means of the vertical acceleration{}",
                    if q < JERK_PSD_FLOOR {
                        format!(" gave {q:.2e}; floored")
                    } else {
                        String::new()
                    }
                ),
            ));
        }
    }
    // Rangefinder, as the height reference: its σ̂ is measured where its samples are screened
    // (`vertical_ranges`); the factor on it is matched on the innovations.
    if p.fusion.height_ref == HeightRef::Range {
        if let Some(set) = vertical_ranges(log) {
            p.fusion.range_var_scale = 1.0;
            out.push(NoiseValue::new(
                "fusion.rangeVarScale",
                1.0,
                "",
                format!(
                    "{}: R = k·σ̂², {}; k starts at 1 (the relief under the vehicle is not in σ̂)",
                    set.name, set.noise_source
                ),
            ));
        }
    }
    (p, out)
}

/// The mean of ½(Δa)² between successive samples: the variance of the white part of `(t, a)`
/// (`None` below [`MIN_SAMPLES`]).
fn successive_variance(series: &[(f64, f64)]) -> Option<f64> {
    if series.len() < MIN_SAMPLES {
        return None;
    }
    let sum: f64 = series
        .windows(2)
        .map(|w| 0.5 * (w[1].1 - w[0].1).powi(2))
        .sum();
    Some(sum / (series.len() - 1) as f64)
}

/// The jerk density q (m²/s⁵) of a vertical-acceleration series `(t, a)`, and the number of
/// window pairs it came from: for a random-walk acceleration the means of adjacent windows of
/// T s differ with variance 2qT/3, and white noise of variance σ² adds 2σ²/N (N samples per
/// window; σ² from successive differences, ½(Δa)²).
fn jerk_density(series: &[(f64, f64)]) -> Option<(f64, usize)> {
    let t0 = series.first()?.0;
    let mut means: Vec<(i64, f64, usize)> = Vec::new();
    for &(t, a) in series {
        let k = ((t - t0) / JERK_WINDOW_S).floor() as i64;
        match means.last_mut() {
            Some(m) if m.0 == k => {
                m.1 += a;
                m.2 += 1;
            }
            _ => means.push((k, a, 1)),
        }
    }
    let white = successive_variance(series)?;
    let (mut sum, mut pairs) = (0.0, 0usize);
    for w in means.windows(2) {
        let ((k0, s0, n0), (k1, s1, n1)) = (w[0], w[1]);
        if k1 != k0 + 1 || n0 < 2 || n1 < 2 {
            continue;
        }
        let d = s1 / n1 as f64 - s0 / n0 as f64;
        let noise = white * (1.0 / n0 as f64 + 1.0 / n1 as f64);
        sum += d * d - noise;
        pairs += 1;
    }
    if pairs < MIN_SAMPLES {
        return None;
    }
    let q = (sum / pairs as f64) / (2.0 * JERK_WINDOW_S / 3.0);
    q.is_finite().then_some((q, pairs))
}

/// Passes of covariance matching after the first estimates.
pub(super) const MATCHING_PASSES: usize = 5;
/// Fewest accepted innovations of a sensor its variance is matched on.
const MIN_INNOVATIONS: usize = 30;
/// Largest change of a variance in one matching pass (factor either way).
const MAX_STEP: f64 = 30.0;
/// The matching stops when no variance moves by more than this fraction in a pass: 1 % of R
/// moves a mean NIS by under 1 %, a fifth of its own spread (√(2/n) ≈ 0.045 over 1 000
/// innovations).
const SETTLED: f64 = 0.01;

/// The part of `params` covariance matching sets for a kind of measurement.
#[derive(Clone, Copy, PartialEq)]
enum Matched {
    Baro,
    Accel,
    Gps(usize),
    Range,
}

impl Matched {
    fn path(self) -> String {
        match self {
            Matched::Baro => "filter.baroVar".into(),
            Matched::Accel => "filter.accelVar".into(),
            Matched::Gps(i) => format!("filter.gpsVar[{i}]"),
            Matched::Range => "fusion.rangeVarScale".into(),
        }
    }

    fn get(self, p: &Params) -> f64 {
        match self {
            Matched::Baro => p.filter.baro_var,
            Matched::Accel => p.filter.accel_var,
            Matched::Gps(i) => p.filter.gps_var[i],
            Matched::Range => p.fusion.range_var_scale,
        }
    }

    fn set(self, p: &mut Params, v: f64) {
        match self {
            Matched::Baro => p.filter.baro_var = v,
            Matched::Accel => p.filter.accel_var = v,
            Matched::Gps(i) => p.filter.gps_var[i] = v,
            Matched::Range => p.fusion.range_var_scale = v,
        }
    }
}

/// Covariance matching (Mehra 1972; Myers & Tapley 1976) of the variances estimated above: a
/// measurement's innovation y has E[y²] = HP⁻Hᵀ + R = s. Over a sensor's accepted innovations
/// its variance is scaled by the k that fits y² − HP⁻Hᵀ ≈ k·R in least squares weighted by
/// 1/s² (the weights of the NIS y²/s, so that its mean comes out near 1):
/// k = Σ (y² − s + R)·R/s² / Σ R²/s², at most ×[`MAX_STEP`] either way per pass, never below
/// the floor, for up to [`MATCHING_PASSES`] passes. What the take-off window and the white part
/// cannot see (vibration in flight, the baro's propwash) is measured on the flight itself.
/// A GPS that reports its accuracy keeps the autopilots' rule (module documentation).
pub(super) fn match_innovations(
    prep: &super::sensors::Prepared,
    p: &mut Params,
    out: &mut [NoiseValue],
    mark: &mut dyn FnMut(&'static str),
) -> crate::error::Result<()> {
    use crate::model::SensorKind;
    if !p.fusion.noise_from_log {
        return Ok(());
    }
    let all = [
        Matched::Baro,
        Matched::Accel,
        Matched::Gps(0),
        Matched::Gps(1),
        Matched::Range,
    ];
    let initial: Vec<f64> = all.iter().map(|m| m.get(p)).collect();
    let mut used = [0usize; 5];
    // Each value's step damping (below): the exponent on its k, and its last direction.
    let mut damping = [(1.0_f64, None::<bool>); 5];
    for _ in 0..MATCHING_PASSES {
        let pass = super::pass::innovations_pass(prep, p)?;
        // Per channel: Σ R over its events, and Σ (y² − s) and the count over its accepted
        // innovations.
        let nc = prep.channels.len();
        let (mut r_sum, mut r_n) = (vec![0.0; nc], vec![0usize; nc]);
        for ev in &prep.events {
            let c = prep.channels[usize::from(ev.channel)];
            r_sum[usize::from(ev.channel)] += c.sensor.variance(ev, c.index, p);
            r_n[usize::from(ev.channel)] += 1;
        }
        let r_mean: Vec<f64> = r_sum
            .iter()
            .zip(&r_n)
            .map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN })
            .collect();
        let (mut num, mut den, mut d_n) = (vec![0.0; nc], vec![0.0; nc], vec![0usize; nc]);
        for inn in pass.innovations.iter().filter(|i| i.accepted && !i.reset) {
            let (r, s2) = (r_mean[inn.sensor], inn.s * inn.s);
            num[inn.sensor] += (inn.y * inn.y - inn.s + r) * r / s2;
            den[inn.sensor] += r * r / s2;
            d_n[inn.sensor] += 1;
        }
        let mut changed = false;
        for (ch, c) in prep.channels.iter().enumerate() {
            let what = match c.sensor.kind() {
                SensorKind::Baro => Matched::Baro,
                SensorKind::Accel => Matched::Accel,
                SensorKind::Gps => {
                    let reported = prep
                        .events
                        .iter()
                        .any(|e| usize::from(e.channel) == ch && e.aux.is_finite());
                    if reported {
                        continue;
                    }
                    Matched::Gps(c.index)
                }
                SensorKind::Range => Matched::Range,
                _ => continue,
            };
            if d_n[ch] < MIN_INNOVATIONS || r_n[ch] == 0 {
                continue;
            }
            let k = (num[ch] / den[ch]).clamp(1.0 / MAX_STEP, MAX_STEP);
            if !k.is_finite() {
                continue;
            }
            // A sensor's R sets how closely the filter follows it, so HP⁻Hᵀ shrinks as R
            // grows and the full step can overshoot: the range as the height reference ran a
            // 2-cycle k 1 ↔ 5.7 on the aero log (NIS 2.44 ↔ 0.70), the baro and the
            // accelerometer smaller ones (NIS 0.986 ↔ 1.014, 0.912 ↔ 1.096). Each time a value's
            // step changes direction, its step in ln k is halved: once the fixed point is
            // bracketed, a bisection on ln k.
            let Some(i) = all.iter().position(|m| *m == what) else {
                continue;
            };
            let (step, last_up) = &mut damping[i];
            let up = k > 1.0;
            if last_up.is_some_and(|u| u != up) {
                *step *= 0.5;
            }
            *last_up = Some(up);
            let k = k.powf(*step);
            let floor = match what {
                Matched::Baro => BARO_SIGMA_FLOOR_M * BARO_SIGMA_FLOOR_M,
                Matched::Accel => 1e-6,
                Matched::Gps(_) => p.fusion.gps_var_floor,
                // The sensor's own white noise: relief only adds to it.
                Matched::Range => 1.0,
            };
            let v = (what.get(p) * k).max(floor);
            if (v / what.get(p) - 1.0).abs() > SETTLED {
                changed = true;
            }
            what.set(p, v);
            used[i] = d_n[ch];
        }
        mark("noise matching pass");
        if !changed {
            break;
        }
    }
    for ((what, start), n) in all.iter().zip(initial).zip(used) {
        let k = what.get(p) / start;
        if n == 0 {
            continue;
        }
        if let Some(o) = out.iter_mut().find(|o| o.parameter == what.path()) {
            o.value = what.get(p);
            o.source = format!(
                "{}; ×{k:.3} by covariance matching on {n} innovations",
                o.source
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::{synth, GpsSample};
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    fn normal(seed: u64, sigma: f64) -> impl FnMut() -> f64 {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
        let d = Normal::new(0.0, sigma).unwrap();
        move || d.sample(&mut rng)
    }

    /// 1.4826·MAD from [`MIN_SAMPLES`] values on, none below: 1..=10 has median 5.5 and
    /// absolute deviations 0.5, 0.5, 1.5, 1.5, …, 4.5, 4.5, whose median is 2.5.
    #[test]
    fn the_robust_sigma_takes_ten_values_and_no_fewer() {
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        assert_eq!(MIN_SAMPLES, v.len());
        assert_eq!(robust_sigma(&v), Some(1.482_6 * 2.5));
        assert_eq!(robust_sigma(&v[1..]), None);
    }

    /// The second differences see the white part only: σ 0.3 m on a ramp with an offset gives
    /// 0.3 m (4 000 samples: the MAD's spread is about 2 %).
    #[test]
    fn the_white_sigma_of_a_noisy_ramp_is_its_noise() {
        let mut e = normal(1, 0.3);
        let z: Vec<f64> = (0..4000).map(|k| 50.0 + 0.2 * k as f64 + e()).collect();
        let s = white_sigma(&z).unwrap();
        assert!((s - 0.3).abs() < 0.03, "σ {s}");
    }

    /// ½(Δa)² between successive samples: an alternating ±1 gives ½·2² = 2 each; too few
    /// samples, none.
    #[test]
    fn the_successive_variance_is_half_the_mean_squared_step() {
        let s: Vec<(f64, f64)> = (0..20)
            .map(|k| (k as f64, if k % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        assert_eq!(successive_variance(&s), Some(2.0));
        assert_eq!(successive_variance(&s[..MIN_SAMPLES - 1]), None);
    }

    /// A random-walk acceleration of density q = 0.05 m²/s⁵ at 50 Hz for 1 000 s, with white
    /// noise of σ 0.2 m/s² on top, gives back q (the window pairs' spread: about 3 %); a 5 s
    /// gap with a 5 m/s² step across it is not a window pair; a series of a few windows gives
    /// none.
    #[test]
    fn the_jerk_density_of_a_random_walk_is_its_q() {
        let (q, dt) = (0.05_f64, 0.02_f64);
        let mut walk = normal(2, (q * dt).sqrt());
        let mut white = normal(3, 0.2);
        let mut a = 0.0;
        let mut s = Vec::new();
        for k in 0..50_000 {
            a += walk();
            let t = k as f64 * dt;
            // The gap: 500–505 s, and the level 5 m/s² higher after it.
            if (500.0..505.0).contains(&t) {
                continue;
            }
            let step = if t >= 505.0 { 5.0 } else { 0.0 };
            s.push((t, a + step + white()));
        }
        let (got, pairs) = jerk_density(&s).unwrap();
        assert!((got / q - 1.0).abs() < 0.12, "q {got} from {pairs} pairs");
        assert!(pairs > 1900 && pairs < 2000, "{pairs} pairs");
        let short: Vec<(f64, f64)> = s.iter().take(200).copied().collect();
        assert_eq!(jerk_density(&short), None, "4 s: 7 pairs");
        // At 10 Hz a window holds n = 5 samples, each weighing a fifth of its mean: q again,
        // to within the estimator's bias at that n (its ½(Δa)² also holds the walk's q·dt/2, so
        // it gives q(1 − 1/n²), 4 % low) and 3 standard errors of 4 000 pairs (2.3 % each).
        let (q, dt) = (0.05_f64, 0.1_f64);
        let mut walk = normal(5, (q * dt).sqrt());
        let mut white = normal(6, 0.05);
        let mut a = 0.0;
        let coarse: Vec<(f64, f64)> = (0..20_000)
            .map(|k| {
                a += walk();
                (k as f64 * dt, a + white())
            })
            .collect();
        let (got, pairs) = jerk_density(&coarse).unwrap();
        assert!(
            (got / (q * (1.0 - 1.0 / 25.0)) - 1.0).abs() < 0.07,
            "q {got} from {pairs} pairs at 10 Hz"
        );
    }

    /// The noise from a baro logged as altitude `alt(t)` plus white noise of σ 0.4 m, 60 s at
    /// 20 Hz, the first 10 s its take-off window.
    fn baro_noise(alt: impl Fn(f64) -> f64) -> (Params, Vec<NoiseValue>) {
        baro_noise_of(alt, 0.4)
    }

    /// [`baro_noise`] with white noise of σ `sigma` m.
    fn baro_noise_of(alt: impl Fn(f64) -> f64, sigma: f64) -> (Params, Vec<NoiseValue>) {
        let mut e = normal(11, sigma);
        let samples: Vec<crate::logs::BaroSample> = (0..1200)
            .map(|k| {
                let t = k as f64 * 0.05;
                crate::logs::BaroSample {
                    t,
                    pressure_pa: None,
                    alt_m: Some(alt(t) + e()),
                    temp_c: None,
                }
            })
            .collect();
        let mut log = synth::flight();
        log.baro
            .push(synth::baro(crate::logs::AltFrame::Unknown, samples));
        let tk = TakeoffPlane {
            t_start: 0.0,
            t_end: 10.0,
            plane: crate::atmosphere::ReferencePlane {
                temperature: 288.15,
                pressure: 101_325.0,
                altitude: 0.0,
            },
            gps_samples: 0,
            baro_samples: 200,
            baro_alt_offset: Some(0.0),
            on_ground: true,
            h_zero: 0.0,
            zero: crate::fusion::Zero::Takeoff,
        };
        from_log(&log, &Params::default(), Some(&tk))
    }

    /// A standing baro with white noise of σ 0.4 m ([`baro_noise`]): its variance from the log
    /// is σ², 0.16 m², within the spread of the two estimators on 200 and 1 200 samples (not
    /// 2σ = 0.8, nor σ).
    #[test]
    fn a_standing_baro_of_known_sigma_gives_its_variance() {
        let (p, out) = baro_noise(|_| 0.0);
        assert!(
            (p.filter.baro_var - 0.16).abs() < 0.03,
            "baro variance {} m² for σ 0.4 m",
            p.filter.baro_var
        );
        assert!(
            out.iter().any(|o| o.parameter == "filter.baroVar"),
            "{out:?}"
        );
    }

    /// A baro quieter than the 0.1 m floor (σ 0.02 m) gets the floor's variance, 0.01 m², and
    /// its source says so; the σ 0.4 m baro's names where its σ came from instead.
    #[test]
    fn a_baro_below_the_floor_is_floored_and_the_source_says_so() {
        let baro = |out: &[NoiseValue]| {
            out.iter()
                .find(|o| o.parameter == "filter.baroVar")
                .map(|o| o.source.clone())
                .unwrap_or_default()
        };
        let (p, out) = baro_noise_of(|_| 0.0, 0.02);
        assert_eq!(p.filter.baro_var, BARO_SIGMA_FLOOR_M * BARO_SIGMA_FLOOR_M);
        assert!(baro(&out).contains("(the floor 0.1 m;"), "{out:?}");
        let (_, out) = baro_noise(|_| 0.0);
        let source = baro(&out);
        assert!(
            source.contains("(take-off window, 200 samples;")
                || source.contains("(white part over the flight, 1200 samples;"),
            "{source}"
        );
    }

    /// The same baro standing for its 10 s take-off window, then climbing 50 m at 1 m/s: the
    /// window alone gives its σ, 0.4 m (the climb's spread of altitudes is not noise), and the
    /// variance is 0.16 m² (the white part over the flight agrees).
    #[test]
    fn the_take_off_window_alone_gives_the_baro_noise_before_a_climb() {
        let (p, out) = baro_noise(|t| (t - 10.0).clamp(0.0, 50.0));
        assert!(
            (p.filter.baro_var - 0.16).abs() < 0.04,
            "baro variance {} m² for σ 0.4 m",
            p.filter.baro_var
        );
        assert!(
            out.iter()
                .any(|o| o.parameter == "filter.baroVar"
                    && o.source.contains("take-off window 0.40")),
            "{out:?}"
        );
    }

    /// A receiver that reports its vertical accuracy keeps the autopilots' rule, R =
    /// (1.5·max(vAcc, 0.5 m))² (PX4 EKF2 EKF2_GPS_P_NOISE 0.5 m, its 1.5 gate scale): the scale
    /// 1.5² and the floor, no white-part variance; one that does not gets the white part.
    #[test]
    fn a_gps_with_reported_accuracy_keeps_the_autopilots_rule() {
        let fixes = |vacc: Option<f64>| {
            let mut e = normal(4, 1.0);
            (0..600)
                .map(|k| GpsSample {
                    t: k as f64 * 0.2,
                    alt: 100.0 + e(),
                    vacc,
                    fix_ok: true,
                })
                .collect::<Vec<_>>()
        };
        let named = |out: &[NoiseValue], name: &str| out.iter().any(|o| o.parameter == name);
        let mut log = synth::flight();
        log.gps.push(synth::gps(fixes(Some(1.2))));
        let (p, out) = from_log(&log, &Params::default(), None);
        assert_eq!(p.fusion.gps_accuracy_scale, 2.25);
        assert!((p.fusion.gps_var_floor - 0.5625).abs() < 1e-12);
        assert!(named(&out, "fusion.gpsAccuracyScale") && !named(&out, "filter.gpsVar[0]"));
        let mut log = synth::flight();
        log.gps.push(synth::gps(fixes(None)));
        let (p, out) = from_log(&log, &Params::default(), None);
        assert!(named(&out, "filter.gpsVar[0]") && !named(&out, "fusion.gpsAccuracyScale"));
        // The white scatter, σ 1 m (above the floor's 0.75 m): about 1 m².
        assert!(
            (p.filter.gps_var[0] - 1.0).abs() < 0.15,
            "{}",
            p.filter.gps_var[0]
        );
    }
}
