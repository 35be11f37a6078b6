//! The synthetic flight (shared by the `.ulg` of [`super::ulog`] and the benchmarks' CSV export,
//! `benches/tools/synth_log.rs`): climb to 60 m over two minutes, a slow 20 m oscillation, descend
//! over the last two minutes; the take-off point 250 m above mean sea level under a reference
//! plane of 293.15 K and 990 hPa. Each sensor reading is the truth plus noise drawn from the
//! [`Noise`] the caller passes (deterministic for a fixed seed and stream).
use crate::atmosphere::ReferencePlane;
use crate::sensors::Noise;

/// The flight: its duration and where it happens.
pub struct Flight {
    /// Duration (s).
    pub dur: f64,
    /// The first sample's time stamp (µs since boot).
    pub t0_us: u64,
    /// The take-off point above mean sea level (m).
    pub msl: f64,
    /// GPS altitude above the ellipsoid minus above mean sea level (m).
    pub geoid: f64,
    /// The atmosphere the barometer reads.
    pub plane: ReferencePlane,
}

impl Flight {
    /// A flight of `dur` seconds.
    pub fn new(dur: f64) -> Flight {
        Flight {
            dur,
            t0_us: 10_000_000,
            msl: 250.0,
            geoid: -26.0,
            plane: ReferencePlane {
                temperature: 293.15,
                pressure: 99_000.0,
                altitude: 0.0,
            },
        }
    }

    /// The true height above take-off (m) at `t` s.
    pub fn height(&self, t: f64) -> f64 {
        let up = (t / 120.0).min(1.0);
        let down = ((self.dur - t) / 120.0).clamp(0.0, 1.0);
        60.0 * up.min(down) + 20.0 * (t / 90.0).sin() * up.min(down)
    }

    /// The true vertical velocity (m/s, up) at `t` s, by central difference.
    pub fn climb_rate(&self, t: f64) -> f64 {
        (self.height(t + 0.01) - self.height(t - 0.01)) / 0.02
    }

    /// The accelerometer's specific force (m/s², body FRD, level) at `t` s: x, y and z.
    pub fn specific_force(&self, t: f64, noise: &mut Noise) -> [f64; 3] {
        let (h0, h1, h2) = (self.height(t - 0.01), self.height(t), self.height(t + 0.01));
        let a = (h2 - 2.0 * h1 + h0) / 1e-4;
        let fz = -(a + 9.80665) + noise.gaussian(0.04);
        [noise.gaussian(0.01), noise.gaussian(0.01), fz]
    }

    /// The barometer at `t` s: its altitude above take-off (m: truth, noise and a slow drift)
    /// and the pressure (Pa) the reference plane gives at that altitude.
    pub fn baro(&self, t: f64, noise: &mut Noise) -> (f64, f64) {
        let h = self.height(t) + noise.gaussian(0.25) + 2.0 * (t / 600.0).sin();
        // The plane is a valid standard atmosphere: NaN is never written.
        let p = self.plane.pressure_at(h).unwrap_or(f64::NAN);
        (h, p)
    }

    /// The GPS altitude above mean sea level (mm) at `t` s.
    pub fn gps_alt_mm(&self, t: f64, noise: &mut Noise) -> i64 {
        ((self.height(t) + self.msl + noise.gaussian(1.0)) * 1000.0).round() as i64
    }
}
