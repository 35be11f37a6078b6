//! Writes a synthetic one-hour PX4 `ulog2csv` export (200 Hz sensor_combined, 50 Hz
//! vehicle_air_data, 5 Hz vehicle_gps_position) into a folder, for the benchmarks:
//! `cargo run --release --example synth_log -- OUT_DIR [SECONDS]`. Deterministic (fixed seed).
//!
//! The flight is `altfuse::logs::synthetic::Flight`, the one `synth_ulog` writes as a `.ulg`.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use altfuse::logs::synthetic::Flight;
use altfuse::sensors::Noise;
use std::fmt::Write as _;
use std::io::Write;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::PathBuf::from(args.get(1).expect("usage: synth_log OUT_DIR [SECONDS]"));
    let dur: f64 = args.get(2).map_or(3600.0, |s| s.parse().unwrap());
    std::fs::create_dir_all(&dir).unwrap();
    let flight = Flight::new(dur);
    let t0 = flight.t0_us;
    let mut noise = Noise::new(42, 0);
    let write = |name: &str, text: &str| {
        let mut f = std::fs::File::create(dir.join(name)).unwrap();
        f.write_all(text.as_bytes()).unwrap();
    };

    let mut s = String::from("timestamp,gyro_rad[0],gyro_rad[1],gyro_rad[2],gyro_integral_dt,accelerometer_timestamp_relative,accelerometer_m_s2[0],accelerometer_m_s2[1],accelerometer_m_s2[2],accelerometer_integral_dt\n");
    let n = (dur * 200.0) as u64;
    for k in 0..n {
        let t = k as f64 / 200.0;
        let [fx, fy, fz] = flight.specific_force(t, &mut noise);
        let _ = writeln!(
            s,
            "{},0.0005,-0.0006,0.0029,5000,0,{fx:.6},{fy:.6},{fz:.6},5000",
            t0 + k * 5000,
        );
    }
    write("synth_sensor_combined_0.csv", &s);

    let mut s = String::from("timestamp,baro_alt_meter,baro_temp_celcius,baro_pressure_pa,rho\n");
    for k in 0..(dur * 50.0) as u64 {
        let (h, p) = flight.baro(k as f64 / 50.0, &mut noise);
        let _ = writeln!(
            s,
            "{},{:.4},35.5,{:.2},1.18",
            t0 + k * 20_000,
            h + flight.msl,
            p
        );
    }
    write("synth_vehicle_air_data_0.csv", &s);

    let mut s = String::from("timestamp,time_utc_usec,lat,lon,alt,alt_ellipsoid,s_variance_m_s,c_variance_rad,eph,epv,hdop,vdop,noise_per_ms,jamming_indicator,vel_m_s,vel_n_m_s,vel_e_m_s,vel_d_m_s,cog_rad,timestamp_time_relative,fix_type,vel_ned_valid,satellites_used\n");
    for k in 0..(dur * 5.0) as u64 {
        let alt_mm = flight.gps_alt_mm(k as f64 / 5.0, &mut noise);
        let _ = writeln!(
            s,
            "{},0,298044569,1065397053,{},{},0.16,0.73,0.6,1.0,0.6,0.9,100,10,0,0,0,0,0,0,3,1,16",
            t0 + k * 200_000,
            alt_mm,
            alt_mm + (flight.geoid * 1000.0) as i64
        );
    }
    write("synth_vehicle_gps_position_0.csv", &s);
    println!("wrote {dur} s of PX4 CSVs into {}", dir.display());
}
