//! A synthetic survey flight with known truth, written as the `mavlogdump --format csv` tables
//! of an ArduCopter log (`BARO`, `GPS`, `GPA`, `IMU`, `AHR2`, `CAM` with the newer `I,Img`
//! columns), for the photo-altitude tests and the page test (`tests/data/synthetic_survey/`).
//!
//! The flight (deterministic, seed [`SEED`]):
//! * 0–20 s on the ground at [`GROUND_MSL`] m MSL; climb to [`SURVEY_HEIGHT`] m above take-off
//!   over 40 s (quintic smooth step); eight lawn-mower legs of 240 m at 8 m/s (30 s each) 30 m
//!   apart, joined by 6 s turns; descent over 40 s; 15 s on the ground. On the legs the height
//!   holds 80 m with a slow ±0.6 m altitude-hold wander (sinusoids of 23 s and 41 s).
//! * a camera trigger every 2 s on each leg (`CAM`, `I` = 0, `Img` from 1);
//! * barometer, 10 Hz: the pressure of the standard atmosphere at the true height plus a
//!   **weather drift** that raises the apparent altitude by [`BARO_DRIFT_M`] m linearly over
//!   the flight, plus white noise 0.25 m; `Alt` relative to the first sample as ArduPilot logs it;
//! * GPS, 5 Hz (3D fix): true MSL altitude plus ([`GpsError::Realistic`], the committed
//!   fixture) a first-order Gauss–Markov error (σ 0.8 m, τ 20 s) plus white noise 0.4 m, or
//!   ([`GpsError::White`]) white noise of the reported σ only, the filter's own assumption;
//!   `GPA.VAcc` reports 1.2 m, as a u-blox does;
//! * IMU, 25 Hz from t = 0 (the log's time origin): level attitude (`AHR2` roll = pitch = 0), `AccZ = −(g + ḧ) + noise` with 0.3 m/s²
//!   of vibration and a constant 0.05 m/s² bias; `AccX`, `AccY` noise only.
//!
//! The truth of every photo is [`truth_h`] at its time.

use std::fmt::Write as _;

/// The generator's seed.
pub const SEED: u64 = 0x5eed_2017;
/// Ground altitude (m MSL).
pub const GROUND_MSL: f64 = 112.0;
/// Survey height above take-off (m).
pub const SURVEY_HEIGHT: f64 = 80.0;
/// The baro's weather drift over the flight (m of apparent altitude).
pub const BARO_DRIFT_M: f64 = 5.0;

const G: f64 = 9.80665;
const CLIMB_START: f64 = 20.0;
const CLIMB: f64 = 40.0;
const LEGS: usize = 8;
const LEG_S: f64 = 30.0;
const TURN_S: f64 = 6.0;
const SPEED: f64 = 8.0;
const SPACING: f64 = 30.0;
const DESCENT: f64 = 40.0;
const LAND_S: f64 = 15.0;
const BOOT_US: f64 = 30_000_000.0;
const UNIX0: f64 = 1_700_000_000.0;
const LAT0: f64 = 47.397742;
const LON0: f64 = 8.545594;

fn survey_start() -> f64 {
    CLIMB_START + CLIMB
}
fn survey_end() -> f64 {
    survey_start() + LEGS as f64 * LEG_S + (LEGS - 1) as f64 * TURN_S
}
/// Duration of the flight (s).
pub fn duration() -> f64 {
    survey_end() + DESCENT + LAND_S
}

/// Quintic smooth step on [0, 1].
fn step(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
}

/// The true altitude (m MSL) at time t (s from the first sample).
pub fn truth_h(t: f64) -> f64 {
    let up = step((t - CLIMB_START) / CLIMB);
    let down = step((t - survey_end()) / DESCENT);
    let air = up - down;
    let wander = 0.4 * (2.0 * std::f64::consts::PI * t / 23.0).sin()
        + 0.2 * (2.0 * std::f64::consts::PI * t / 41.0).sin();
    GROUND_MSL + SURVEY_HEIGHT * air + wander * air * air
}

/// The true vertical acceleration (m/s², up), by a central difference of [`truth_h`].
fn truth_a(t: f64) -> f64 {
    let d = 1e-3;
    (truth_h(t + d) - 2.0 * truth_h(t) + truth_h(t - d)) / (d * d)
}

/// Horizontal position (m east, m north) on the lawn-mower pattern.
fn position(t: f64) -> (f64, f64) {
    let s = t - survey_start();
    if s <= 0.0 {
        return (0.0, 0.0);
    }
    let period = LEG_S + TURN_S;
    let leg = ((s / period).floor() as usize).min(LEGS - 1);
    let within = s - leg as f64 * period;
    let len = SPEED * LEG_S;
    let y = leg as f64 * SPACING;
    let forward = leg % 2 == 0;
    if within <= LEG_S || leg == LEGS - 1 {
        let along = (within.min(LEG_S) * SPEED).min(len);
        (if forward { along } else { len - along }, y)
    } else {
        let f = (within - LEG_S) / TURN_S;
        (if forward { len } else { 0.0 }, y + f * SPACING)
    }
}

/// The trigger times: every 2 s along each leg.
pub fn trigger_times() -> Vec<f64> {
    let mut out = Vec::new();
    for leg in 0..LEGS {
        let start = survey_start() + leg as f64 * (LEG_S + TURN_S);
        let mut t = start + 1.0;
        while t <= start + LEG_S - 1.0 + 1e-9 {
            out.push(t);
            t += 2.0;
        }
    }
    out
}

/// splitmix64 and Box–Muller: a deterministic normal generator with no dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        ((self.next() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

fn latlon(t: f64) -> (f64, f64) {
    let (e, n) = position(t);
    let lat = LAT0 + n / 111_132.954;
    let lon = LON0 + e / (111_319.488 * LAT0.to_radians().cos());
    (lat, lon)
}

/// Standard-atmosphere pressure (Pa) at geopotential altitude h (troposphere).
fn isa_pressure(h: f64) -> f64 {
    101_325.0 * (1.0 - 0.0065 * h / 288.15).powf(5.255_877)
}

fn stamp(t: f64) -> (String, i64) {
    let us = (BOOT_US + t * 1e6).round() as i64;
    (format!("{:.6}", UNIX0 + us as f64 * 1e-6), us)
}

/// The GPS altitude error of the synthetic flight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpsError {
    /// Correlated (Gauss–Markov σ 0.8 m, τ 20 s) plus white 0.4 m: what a receiver does.
    Realistic,
    /// White, of the reported σ (1.2 m): what the filter assumes.
    White,
}

/// The realistic tables, `(file name, CSV text)`, named `survey_<TYPE>.csv` as mavlogdump's are.
pub fn tables() -> Vec<(String, String)> {
    tables_with(GpsError::Realistic)
}

/// The tables with the GPS error `gps`.
pub fn tables_with(gps_error: GpsError) -> Vec<(String, String)> {
    let mut rng = Rng(SEED);
    let end = duration();
    let drift = |t: f64| BARO_DRIFT_M * t / end;

    let mut baro = String::from("timestamp,TimeUS,Alt,Press,Temp,CRt\n");
    let mut alt0 = None;
    let n = (end * 10.0) as usize;
    for i in 0..=n {
        let t = i as f64 / 10.0 + 0.013;
        let apparent = truth_h(t) + drift(t) + 0.25 * rng.normal();
        let press = isa_pressure(apparent);
        let alt = apparent - *alt0.get_or_insert(apparent);
        let (ts, us) = stamp(t);
        writeln!(baro, "{ts},{us},{alt:.4},{press:.3},31.2,0").unwrap();
    }

    let mut gps =
        String::from("timestamp,TimeUS,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,U\n");
    let mut gpa = String::from("timestamp,TimeUS,VDop,HAcc,VAcc,SAcc,VV,SMS,Delta\n");
    let (tau, sigma_gm) = (20.0, 0.8);
    let phi = (-0.2_f64 / tau).exp();
    let mut gm = sigma_gm * rng.normal();
    let n = (end * 5.0) as usize;
    for i in 0..=n {
        let t = i as f64 / 5.0 + 0.021;
        gm = phi * gm + sigma_gm * (1.0 - phi * phi).sqrt() * rng.normal();
        let err = match gps_error {
            GpsError::Realistic => gm + 0.4 * rng.normal(),
            GpsError::White => 1.2 * rng.normal(),
        };
        let alt = truth_h(t) + err;
        let (lat, lon) = latlon(t);
        let (ts, us) = stamp(t);
        let gms = 300_000_000 + (t * 1000.0) as i64;
        writeln!(
            gps,
            "{ts},{us},3,{gms},2290,17,0.7,{lat:.7},{lon:.7},{alt:.2},0,0,0,1"
        )
        .unwrap();
        writeln!(gpa, "{ts},{us},1.1,0.8,1.2,0.3,1,{},200", us / 1000).unwrap();
    }

    let mut imu =
        String::from("timestamp,TimeUS,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz\n");
    let mut ahr2 = String::from("timestamp,TimeUS,Roll,Pitch,Yaw,Alt,Lat,Lng,Q1,Q2,Q3,Q4\n");
    let n = (end * 25.0) as usize;
    for i in 0..=n {
        let t = i as f64 / 25.0;
        let fz = -(G + truth_a(t)) + 0.05 + 0.3 * rng.normal();
        let (fx, fy) = (0.3 * rng.normal(), 0.3 * rng.normal());
        let (ts, us) = stamp(t);
        writeln!(
            imu,
            "{ts},{us},0,0,0,{fx:.5},{fy:.5},{fz:.5},0,0,35,1,1,1000,1000"
        )
        .unwrap();
        if i % 2 == 0 {
            let (lat, lon) = latlon(t);
            writeln!(
                ahr2,
                "{ts},{us},0,0,90,{:.2},{lat:.7},{lon:.7},1,0,0,0",
                truth_h(t)
            )
            .unwrap();
        }
    }

    // The autopilot's altitude with the photo: ArduPilot's default height source is the baro
    // (EK3_SRC1_POSZ = 1), so it carries the weather drift.
    let mut cam = String::from(
        "timestamp,TimeUS,I,Img,GPSTime,GPSWeek,Lat,Lng,Alt,RelAlt,GPSAlt,Roll,Pitch,Yaw\n",
    );
    for (k, &t) in trigger_times().iter().enumerate() {
        let (lat, lon) = latlon(t);
        let (ts, us) = stamp(t);
        let ap = truth_h(t) + drift(t) + 0.1 * rng.normal();
        writeln!(
            cam,
            "{ts},{us},0,{},{},2290,{lat:.7},{lon:.7},{ap:.2},{:.2},{:.2},0,0,90",
            k + 1,
            300_000_000 + (t * 1000.0) as i64,
            ap - GROUND_MSL,
            truth_h(t) + 0.8 * rng.normal()
        )
        .unwrap();
    }
    [
        ("BARO", baro),
        ("GPS", gps),
        ("GPA", gpa),
        ("IMU", imu),
        ("AHR2", ahr2),
        ("CAM", cam),
    ]
    .into_iter()
    .map(|(ty, text)| (format!("survey_{ty}.csv"), text))
    .collect()
}
