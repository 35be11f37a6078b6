//! The atmosphere model against published ISA values (ISO 2533 / ICAO tables, geopotential
//! altitude), and its internal consistency.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use altfuse::atmosphere::{self, ReferencePlane, R_AIR};
use approx::assert_relative_eq;

/// (H m, T K, P Pa, ρ kg/m³) from the published standard-atmosphere tables.
const TABLE: [(f64, f64, f64, f64); 7] = [
    (0.0, 288.15, 101_325.0, 1.2250),
    (1_000.0, 281.65, 89_874.6, 1.1117),
    (5_000.0, 255.65, 54_019.9, 0.73612),
    (11_000.0, 216.65, 22_632.1, 0.36392),
    (20_000.0, 216.65, 5_474.89, 0.088035),
    (25_000.0, 221.65, 2_511.02, 0.039466),
    (32_000.0, 228.65, 868.019, 0.013225),
];

#[test]
fn matches_published_table_to_a_tenth_of_a_percent() {
    for (h, t, p, rho) in TABLE {
        let s = atmosphere::isa(h).unwrap();
        assert_relative_eq!(s.temperature, t, max_relative = 1e-3);
        assert_relative_eq!(s.pressure, p, max_relative = 1e-3);
        assert_relative_eq!(s.density, rho, max_relative = 1e-3);
    }
}

#[test]
fn density_obeys_the_ideal_gas_law_in_every_layer() {
    // The density formulas (eqs. 4, 6, 8) and ρ = P/(R·T) are independent routes.
    let mut h = -2_000.0;
    while h <= 32_000.0 {
        let s = atmosphere::isa(h).unwrap();
        assert_relative_eq!(
            s.density,
            s.pressure / (R_AIR * s.temperature),
            max_relative = 1e-4
        );
        h += 250.0;
    }
}

#[test]
fn layers_join_continuously() {
    for b in [11_000.0, 20_000.0] {
        let (lo, hi) = (
            atmosphere::isa(b - 1e-6).unwrap(),
            atmosphere::isa(b + 1e-6).unwrap(),
        );
        assert_relative_eq!(lo.pressure, hi.pressure, max_relative = 1e-9);
        assert_relative_eq!(lo.temperature, hi.temperature, max_relative = 1e-9);
        assert_relative_eq!(lo.density, hi.density, max_relative = 1e-9);
    }
}

#[test]
fn pressure_and_altitude_round_trip_in_all_layers() {
    let mut h = -2_000.0;
    while h <= 32_000.0 {
        let p = atmosphere::pressure(h).unwrap();
        assert_relative_eq!(
            atmosphere::altitude_from_pressure(p).unwrap(),
            h,
            epsilon = 1e-6
        );
        h += 123.0;
    }
}

#[test]
fn take_off_plane_gives_height_above_take_off() {
    // A take-off site at 1500 m in a warm standard-like day: pressure and temperature there.
    let site = atmosphere::isa(1_500.0).unwrap();
    let plane = ReferencePlane {
        temperature: site.temperature,
        pressure: site.pressure,
        altitude: 0.0,
    };
    assert_relative_eq!(plane.altitude(site.pressure).unwrap(), 0.0, epsilon = 1e-9);
    // 100 m higher in the same atmosphere is 100 m above take-off (same lapse rate, exact).
    let p100 = atmosphere::pressure(1_600.0).unwrap();
    assert_relative_eq!(plane.altitude(p100).unwrap(), 100.0, epsilon = 1e-6);
    // And the inverse.
    assert_relative_eq!(
        plane.pressure_at(100.0).unwrap(),
        p100,
        max_relative = 1e-12
    );
}
