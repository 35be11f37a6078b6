//! The synthetic flight ([`Flight`]) as a PX4 ULog file: [`write`]. Deterministic (fixed
//! seeds, one noise stream per sensor). The benchmarks' hour is this
//! (`benches/tools/synth_ulog.rs`), and so is the short log the page reads at start-up to get
//! its reader and fusion compiled ([`crate::web`]'s warm-up).
//!
//! The topics, with PX4 v1.11's formats (as in `tests/data/px4_cubeorange_vtol_ground_pyulog`)
//! and at the rates of a high-rate logging profile:
//!
//! | topic | rate | what |
//! |---|---|---|
//! | `sensor_combined` | 200 Hz | specific force (m/s², FRD), gyro |
//! | `vehicle_air_data` | 50 Hz | baro pressure (Pa), altitude (m MSL) |
//! | `vehicle_gps_position` | 10 Hz | `alt` (mm MSL), `eph`/`epv` (m), `fix_type` 3 |
//! | `vehicle_attitude` | 50 Hz | level quaternion with a slow ±2° roll/pitch |
//! | `vehicle_local_position` | 10 Hz | the autopilot's height (`z`, `ref_alt`) |
//! | `vehicle_global_position` | 5 Hz | the autopilot's altitude (m MSL) |
//!
//! plus what a real log has before its data: the flag bits, the formats, the info messages
//! (`sys_name`, `ver_hw`, `ver_sw_release`, …), the parameters (`EKF2_HGT_MODE`, the EKF2 noise
//! settings, …), and during it one sync record per second and two logged strings (take-off and
//! landing). The autopilot's estimate is the true height (an independent check: the readers must
//! give back [`Flight::height`] at the logged times, to `float` precision).

use super::flight::Flight;
use super::ulog_writer::{Bytes, UlogWriter};
use crate::sensors::Noise;
use std::io::{self, Write};

const SENSOR_COMBINED: &[(&str, &str)] = &[
    ("uint64_t", "timestamp"),
    ("float[3]", "gyro_rad"),
    ("uint32_t", "gyro_integral_dt"),
    ("int32_t", "accelerometer_timestamp_relative"),
    ("float[3]", "accelerometer_m_s2"),
    ("uint32_t", "accelerometer_integral_dt"),
    ("uint8_t", "accelerometer_clipping"),
    ("uint8_t[3]", "_padding0"),
];
const VEHICLE_AIR_DATA: &[(&str, &str)] = &[
    ("uint64_t", "timestamp"),
    ("uint64_t", "timestamp_sample"),
    ("uint32_t", "baro_device_id"),
    ("float", "baro_alt_meter"),
    ("float", "baro_temp_celcius"),
    ("float", "baro_pressure_pa"),
    ("float", "rho"),
    ("uint8_t[4]", "_padding0"),
];
const VEHICLE_GPS_POSITION: &[(&str, &str)] = &[
    ("uint64_t", "timestamp"),
    ("uint64_t", "time_utc_usec"),
    ("int32_t", "lat"),
    ("int32_t", "lon"),
    ("int32_t", "alt"),
    ("int32_t", "alt_ellipsoid"),
    ("float", "s_variance_m_s"),
    ("float", "c_variance_rad"),
    ("float", "eph"),
    ("float", "epv"),
    ("float", "hdop"),
    ("float", "vdop"),
    ("int32_t", "noise_per_ms"),
    ("int32_t", "jamming_indicator"),
    ("float", "vel_m_s"),
    ("float", "vel_n_m_s"),
    ("float", "vel_e_m_s"),
    ("float", "vel_d_m_s"),
    ("float", "cog_rad"),
    ("int32_t", "timestamp_time_relative"),
    ("float", "heading"),
    ("float", "heading_offset"),
    ("uint8_t", "fix_type"),
    ("bool", "vel_ned_valid"),
    ("uint8_t", "satellites_used"),
    ("uint8_t[5]", "_padding0"),
];
const VEHICLE_ATTITUDE: &[(&str, &str)] = &[
    ("uint64_t", "timestamp"),
    ("float[4]", "q"),
    ("float[4]", "delta_q_reset"),
    ("uint8_t", "quat_reset_counter"),
    ("uint8_t[7]", "_padding0"),
];
const VEHICLE_LOCAL_POSITION: &[(&str, &str)] = &[
    ("uint64_t", "timestamp"),
    ("uint64_t", "ref_timestamp"),
    ("double", "ref_lat"),
    ("double", "ref_lon"),
    ("float", "x"),
    ("float", "y"),
    ("float", "z"),
    ("float[2]", "delta_xy"),
    ("float", "delta_z"),
    ("float", "vx"),
    ("float", "vy"),
    ("float", "vz"),
    ("float", "z_deriv"),
    ("float[2]", "delta_vxy"),
    ("float", "delta_vz"),
    ("float", "ax"),
    ("float", "ay"),
    ("float", "az"),
    ("float", "heading"),
    ("float", "delta_heading"),
    ("float", "ref_alt"),
    ("float", "dist_bottom"),
    ("float", "eph"),
    ("float", "epv"),
    ("float", "evh"),
    ("float", "evv"),
    ("float", "vxy_max"),
    ("float", "vz_max"),
    ("float", "hagl_min"),
    ("float", "hagl_max"),
    ("bool", "xy_valid"),
    ("bool", "z_valid"),
    ("bool", "v_xy_valid"),
    ("bool", "v_z_valid"),
    ("uint8_t", "xy_reset_counter"),
    ("uint8_t", "z_reset_counter"),
    ("uint8_t", "vxy_reset_counter"),
    ("uint8_t", "vz_reset_counter"),
    ("uint8_t", "heading_reset_counter"),
    ("bool", "xy_global"),
    ("bool", "z_global"),
    ("bool", "dist_bottom_valid"),
    ("uint8_t[4]", "_padding0"),
];
const VEHICLE_GLOBAL_POSITION: &[(&str, &str)] = &[
    ("uint64_t", "timestamp"),
    ("double", "lat"),
    ("double", "lon"),
    ("float", "alt"),
    ("float", "alt_ellipsoid"),
    ("float", "delta_alt"),
    ("float", "eph"),
    ("float", "epv"),
    ("float", "terrain_alt"),
    ("uint8_t", "lat_lon_reset_counter"),
    ("uint8_t", "alt_reset_counter"),
    ("bool", "terrain_alt_valid"),
    ("bool", "dead_reckoning"),
    ("uint8_t[4]", "_padding0"),
];

/// Message ids, in the order of the `A` records.
const IMU: u16 = 0;
const BARO: u16 = 1;
const GPS: u16 = 2;
const ATT: u16 = 3;
const LPOS: u16 = 4;
const GPOS: u16 = 5;

const LAT: f64 = 29.8044569;
const LON: f64 = 106.5397053;

/// Writes `dur` seconds of the synthetic flight into `out` as a ULog file; returns its length in
/// bytes.
pub fn write<W: Write>(out: W, dur: f64) -> io::Result<u64> {
    let flight = Flight::new(dur);
    let t0 = flight.t0_us;
    let mut w = UlogWriter::new(out, t0)?;

    for (name, fields) in [
        ("sensor_combined", SENSOR_COMBINED),
        ("vehicle_air_data", VEHICLE_AIR_DATA),
        ("vehicle_gps_position", VEHICLE_GPS_POSITION),
        ("vehicle_attitude", VEHICLE_ATTITUDE),
        ("vehicle_local_position", VEHICLE_LOCAL_POSITION),
        ("vehicle_global_position", VEHICLE_GLOBAL_POSITION),
    ] {
        w.format(name, fields)?;
    }
    w.info_str("ver_sw", "0000000000000000000000000000000000000000")?;
    // v1.11.2 release: 0xMMmmpp tt with type 255.
    w.info("uint32_t", "ver_sw_release", &0x010B_02FFu32.to_le_bytes())?;
    w.info_str("ver_hw", "PX4_FMU_V5")?;
    w.info_str("sys_name", "PX4")?;
    w.info_str("sys_os_name", "NuttX")?;
    w.info_str("ver_sw_branch", "synthetic-benchmark")?;
    w.info_str("sys_toolchain", "GNU GCC")?;
    w.info_str("sys_mcu", "STM32F76xxx, rev. Z")?;
    w.info("int32_t", "time_ref_utc", &0i32.to_le_bytes())?;
    for (k, v) in [
        ("EKF2_HGT_MODE", 0), // barometric height reference (PX4 ≤ 1.13's name)
        ("EKF2_AID_MASK", 1),
        ("EKF2_GPS_CHECK", 245),
        ("MAV_TYPE", 2),
        ("SYS_AUTOSTART", 4001),
        ("SDLOG_PROFILE", 3),
    ] {
        w.param_i32(k, v)?;
    }
    for (k, v) in [
        ("EKF2_BARO_NOISE", 3.5),
        ("EKF2_BARO_DELAY", 0.0),
        ("EKF2_GPS_P_NOISE", 0.5),
        ("EKF2_GPS_V_NOISE", 0.3),
        ("EKF2_GPS_DELAY", 110.0),
        ("EKF2_ACC_NOISE", 0.35),
    ] {
        w.param_f32(k, v)?;
    }
    for (id, name) in [
        (IMU, "sensor_combined"),
        (BARO, "vehicle_air_data"),
        (GPS, "vehicle_gps_position"),
        (ATT, "vehicle_attitude"),
        (LPOS, "vehicle_local_position"),
        (GPOS, "vehicle_global_position"),
    ] {
        w.add_logged(0, id, name)?;
    }

    let (mut n_imu, mut n_baro, mut n_gps) =
        (Noise::new(42, 1), Noise::new(42, 2), Noise::new(42, 3));
    let mut b = Bytes::default();
    let ticks = (dur * 200.0) as u64;
    for k in 0..ticks {
        let t = k as f64 / 200.0;
        let ts = t0 + k * 5000;
        if k % 200 == 0 {
            w.sync()?;
        }
        if k == 200 * 30 {
            w.logging(b'6', ts, "[commander] Takeoff detected")?;
        }
        if k + 200 * 30 == ticks {
            w.logging(b'6', ts, "[commander] Landing detected")?;
        }
        let [fx, fy, fz] = flight.specific_force(t, &mut n_imu);
        b.clear()
            .u64(ts)
            .f32(0.0005)
            .f32(-0.0006)
            .f32(0.0029)
            .u32(5000)
            .i32(0);
        b.f32(fx).f32(fy).f32(fz).u32(5000).u8(0);
        w.data(IMU, &b.0)?;
        let h = flight.height(t);
        if k % 4 == 0 {
            let (hb, p) = flight.baro(t, &mut n_baro);
            b.clear().u64(ts + 400).u64(ts).u32(4_915_465);
            b.f32(hb + flight.msl).f32(35.5).f32(p).f32(1.18);
            w.data(BARO, &b.0)?;
            let (roll, pitch) = (0.035 * (t / 7.0).sin(), 0.035 * (t / 11.0).cos());
            let (cr, sr, cp, sp) = (
                (roll / 2.0).cos(),
                (roll / 2.0).sin(),
                (pitch / 2.0).cos(),
                (pitch / 2.0).sin(),
            );
            b.clear().u64(ts + 200);
            b.f32(cr * cp).f32(sr * cp).f32(cr * sp).f32(-sr * sp);
            b.f32(1.0).f32(0.0).f32(0.0).f32(0.0).u8(0);
            w.data(ATT, &b.0)?;
        }
        if k % 20 == 0 {
            let alt = flight.gps_alt_mm(t, &mut n_gps);
            b.clear().u64(ts + 1000).u64(1_600_000_000_000_000 + ts);
            b.i32((LAT * 1e7) as i32).i32((LON * 1e7) as i32);
            b.i32(alt as i32)
                .i32((alt + (flight.geoid * 1000.0) as i64) as i32);
            b.f32(0.16)
                .f32(0.73)
                .f32(0.6)
                .f32(1.0)
                .f32(0.6)
                .f32(0.9)
                .i32(100)
                .i32(10);
            b.f32(0.0)
                .f32(0.0)
                .f32(0.0)
                .f32(-flight.climb_rate(t))
                .f32(0.0)
                .i32(0);
            b.f32(f64::NAN).f32(0.0).u8(3).u8(1).u8(16);
            w.data(GPS, &b.0)?;
            b.clear().u64(ts + 1500).u64(t0).f64(LAT).f64(LON);
            b.f32(0.0).f32(0.0).f32(-h).f32(0.0).f32(0.0).f32(0.0);
            b.f32(0.0)
                .f32(0.0)
                .f32(-flight.climb_rate(t))
                .f32(-flight.climb_rate(t));
            b.f32(0.0)
                .f32(0.0)
                .f32(0.0)
                .f32(0.0)
                .f32(0.0)
                .f32(0.0)
                .f32(0.0)
                .f32(0.0);
            b.f32(flight.msl).f32(h).f32(0.5).f32(0.8).f32(0.2).f32(0.3);
            b.f32(f64::INFINITY)
                .f32(f64::INFINITY)
                .f32(f64::INFINITY)
                .f32(f64::INFINITY);
            for v in [1, 1, 1, 1, 0, 0, 0, 0, 0, 1, 1, 0] {
                b.u8(v);
            }
            w.data(LPOS, &b.0)?;
        }
        if k % 40 == 0 {
            b.clear().u64(ts + 1600).f64(LAT).f64(LON);
            b.f32(h + flight.msl)
                .f32(h + flight.msl + flight.geoid)
                .f32(0.0);
            b.f32(0.5).f32(0.8).f32(f64::NAN).u8(0).u8(0).u8(0).u8(0);
            w.data(GPOS, &b.0)?;
        }
    }
    let bytes = w.bytes;
    w.finish()?;
    Ok(bytes)
}
