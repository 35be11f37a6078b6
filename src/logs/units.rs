//! Units of logged quantities, their conversion to SI, and guessing a unit from data.
//!
//! Every reader converts to one unit per quantity before a value leaves it:
//!
//! | quantity | SI unit used in the streams | units accepted |
//! |---|---|---|
//! | time | s | `s`, `ms`, `us` (µs), `ns` |
//! | length (altitude, accuracy) | m | `m`, `cm`, `mm`, `ft` |
//! | pressure | Pa | `Pa`, `hPa` (= mbar), `kPa` |
//! | acceleration (specific force) | m/s² | `m/s2`, `g`, `mg` (milli-g), with g = 9.80665 m/s² |
//! | temperature | °C | `C`, `cC` (centi-°C, MAVLink), `K` |
//! | angle | rad | `rad`, `deg`, `cdeg` (centidegrees) |
//! | dimensionless (fix type, flags) | 1 | `1` |
//!
//! When neither the log format nor the [`ColumnMap`](super::ColumnMap) fixes a unit, a few
//! quantities can be told apart by magnitude alone, because their plausible ranges for a UAV
//! (below 10 km, so above 25 kPa) do not overlap: see [`guess_pressure_unit`] and
//! [`guess_accel_unit`]. A bare time column's unit is inferred from its sample rate instead
//! ([`guess_time_unit`]), and every stream's rate is checked against [`PLAUSIBLE_RATE_HZ`].

use crate::atmosphere::G_N;
use crate::error::{Error, Result};
use std::fmt;

/// A physical quantity, which decides the SI unit a value is converted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// Time, converted to s.
    Time,
    /// Length (altitude, accuracy), converted to m.
    Length,
    /// Pressure, converted to Pa.
    Pressure,
    /// Acceleration or specific force, converted to m/s².
    Acceleration,
    /// Temperature, converted to °C.
    Temperature,
    /// Plane angle, converted to rad.
    Angle,
    /// A count, flag or code (fix type): no conversion.
    Dimensionless,
}

/// A unit a log column can be in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    /// Seconds.
    S,
    /// Milliseconds.
    Ms,
    /// Microseconds.
    Us,
    /// Nanoseconds.
    Ns,
    /// Metres.
    M,
    /// Centimetres.
    Cm,
    /// Millimetres.
    Mm,
    /// International feet (0.3048 m).
    Ft,
    /// Pascals.
    Pa,
    /// Hectopascals, the same as millibars.
    HPa,
    /// Kilopascals.
    KPa,
    /// Metres per second squared.
    Mps2,
    /// Standard gravities (9.80665 m/s²).
    G,
    /// Milli-g (0.001 × 9.80665 m/s²), MAVLink's `RAW_IMU`/`SCALED_IMU` unit.
    MilliG,
    /// Degrees Celsius.
    DegC,
    /// Hundredths of a degree Celsius, MAVLink's `SCALED_PRESSURE.temperature` unit.
    CentiDegC,
    /// Kelvin.
    Kelvin,
    /// Radians.
    Rad,
    /// Degrees.
    Deg,
    /// Hundredths of a degree.
    CentiDeg,
    /// No unit (counts, codes, flags).
    One,
}

impl Unit {
    /// Every unit, for parsing and for listing in messages.
    pub const ALL: [Unit; 21] = [
        Unit::S,
        Unit::Ms,
        Unit::Us,
        Unit::Ns,
        Unit::M,
        Unit::Cm,
        Unit::Mm,
        Unit::Ft,
        Unit::Pa,
        Unit::HPa,
        Unit::KPa,
        Unit::Mps2,
        Unit::G,
        Unit::MilliG,
        Unit::DegC,
        Unit::CentiDegC,
        Unit::Kelvin,
        Unit::Rad,
        Unit::Deg,
        Unit::CentiDeg,
        Unit::One,
    ];

    /// The quantity this unit measures.
    pub fn quantity(self) -> Quantity {
        use Unit::*;
        match self {
            S | Ms | Us | Ns => Quantity::Time,
            M | Cm | Mm | Ft => Quantity::Length,
            Pa | HPa | KPa => Quantity::Pressure,
            Mps2 | G | MilliG => Quantity::Acceleration,
            DegC | CentiDegC | Kelvin => Quantity::Temperature,
            Rad | Deg | CentiDeg => Quantity::Angle,
            One => Quantity::Dimensionless,
        }
    }

    /// The SI unit values of this unit's quantity are converted to.
    pub fn si(self) -> Unit {
        match self.quantity() {
            Quantity::Time => Unit::S,
            Quantity::Length => Unit::M,
            Quantity::Pressure => Unit::Pa,
            Quantity::Acceleration => Unit::Mps2,
            Quantity::Temperature => Unit::DegC,
            Quantity::Angle => Unit::Rad,
            Quantity::Dimensionless => Unit::One,
        }
    }

    /// `(multiplier, divisor, offset)` such that `si = value · multiplier / divisor + offset`.
    /// Sub-units divide by an exact power of ten, so integer µs, ms and mm convert to the
    /// correctly rounded SI value (4 900 000 µs is exactly `4.9`).
    fn factors(self) -> (f64, f64, f64) {
        use Unit::*;
        match self {
            S | M | Pa | Mps2 | DegC | Rad | One => (1.0, 1.0, 0.0),
            Ms => (1.0, 1e3, 0.0),
            Us => (1.0, 1e6, 0.0),
            Ns => (1.0, 1e9, 0.0),
            Cm => (1.0, 1e2, 0.0),
            Mm => (1.0, 1e3, 0.0),
            Ft => (0.3048, 1.0, 0.0),
            HPa => (100.0, 1.0, 0.0),
            KPa => (1000.0, 1.0, 0.0),
            G => (G_N, 1.0, 0.0),
            MilliG => (G_N, 1e3, 0.0),
            CentiDegC => (1.0, 1e2, 0.0),
            Kelvin => (1.0, 1.0, -273.15),
            Deg => (std::f64::consts::PI, 180.0, 0.0),
            CentiDeg => (std::f64::consts::PI, 18_000.0, 0.0),
        }
    }

    /// Converts one value to the SI unit of its quantity ([`Unit::si`]).
    pub fn to_si(self, value: f64) -> f64 {
        let (mul, div, offset) = self.factors();
        value * mul / div + offset
    }

    /// Converts a whole column in place (NaN stays NaN).
    pub(crate) fn convert_in_place(self, values: &mut [f64]) {
        if self.factors() != (1.0, 1.0, 0.0) {
            for v in values {
                *v = self.to_si(*v);
            }
        }
    }

    /// The short symbol used in reports and accepted by [`Unit::parse`].
    pub fn symbol(self) -> &'static str {
        use Unit::*;
        match self {
            S => "s",
            Ms => "ms",
            Us => "us",
            Ns => "ns",
            M => "m",
            Cm => "cm",
            Mm => "mm",
            Ft => "ft",
            Pa => "Pa",
            HPa => "hPa",
            KPa => "kPa",
            Mps2 => "m/s2",
            G => "g",
            MilliG => "mg",
            DegC => "C",
            CentiDegC => "cC",
            Kelvin => "K",
            Rad => "rad",
            Deg => "deg",
            CentiDeg => "cdeg",
            One => "1",
        }
    }

    /// Parses a unit symbol, case-insensitively, with common aliases (`µs`, `usec`, `mbar`,
    /// `m/s^2`, `mps2`, `millig`, `degC`, `centidegC`, `cdegC`, `degrees`, …).
    pub fn parse(text: &str) -> Option<Unit> {
        use Unit::*;
        let t = text.trim().to_ascii_lowercase().replace('µ', "u");
        Some(match t.as_str() {
            "s" | "sec" | "second" | "seconds" => S,
            "ms" | "msec" | "millisecond" | "milliseconds" => Ms,
            "us" | "usec" | "microsecond" | "microseconds" => Us,
            "ns" | "nsec" | "nanosecond" | "nanoseconds" => Ns,
            "m" | "meter" | "metre" | "meters" | "metres" => M,
            "cm" => Cm,
            "mm" => Mm,
            "ft" | "feet" | "foot" => Ft,
            "pa" => Pa,
            "hpa" | "mbar" | "mb" => HPa,
            "kpa" => KPa,
            "m/s2" | "m/s^2" | "mps2" | "m/s/s" | "ms2" | "m_s2" => Mps2,
            "g" => G,
            "mg" | "millig" | "milli-g" => MilliG,
            "c" | "degc" | "°c" | "celsius" => DegC,
            "cc" | "cdegc" | "centidegc" | "centi-degc" => CentiDegC,
            "k" | "kelvin" => Kelvin,
            "rad" | "radian" | "radians" => Rad,
            "deg" | "degree" | "degrees" | "°" => Deg,
            "cdeg" | "centideg" | "centidegrees" => CentiDeg,
            "1" | "none" | "count" => One,
            _ => return None,
        })
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.symbol())
    }
}

impl std::str::FromStr for Unit {
    type Err = Error;
    fn from_str(s: &str) -> Result<Unit> {
        Unit::parse(s).ok_or_else(|| {
            let known: Vec<&str> = Unit::ALL.iter().map(|u| u.symbol()).collect();
            Error::param(
                "unit",
                s,
                format!("unknown unit; use one of {}", known.join(", ")),
            )
        })
    }
}

pub(crate) use crate::stats::median;

/// Guesses a pressure unit from a typical (median) value.
///
/// The ranges cover pressures from 25 kPa (about 10 km altitude) to 110 kPa and do not overlap:
/// 25 000–110 000 → Pa, 250–1 100 → hPa, 25–110 → kPa. Anything else gives `None`.
pub fn guess_pressure_unit(typical: f64) -> Option<Unit> {
    if (25_000.0..=110_000.0).contains(&typical) {
        Some(Unit::Pa)
    } else if (250.0..=1_100.0).contains(&typical) {
        Some(Unit::HPa)
    } else if (25.0..=110.0).contains(&typical) {
        Some(Unit::KPa)
    } else {
        None
    }
}

/// The sample rates a stream of a UAV log can have (Hz): one sample in 20 s (a slow GPS
/// logger) to 5 kHz (beyond any IMU a log records sample by sample). A median rate outside
/// this band means the time is not in the unit it is read in.
pub const PLAUSIBLE_RATE_HZ: (f64, f64) = (0.05, 5_000.0);

/// The rate the units of a bare time column are judged against (Hz): the geometric middle of
/// [`PLAUSIBLE_RATE_HZ`], about 16 Hz.
const TYPICAL_RATE_HZ: f64 = 15.811_388_300_841_896;

/// The time units a bare time column may be in, largest first.
pub const TIME_UNITS: [Unit; 4] = [Unit::S, Unit::Ms, Unit::Us, Unit::Ns];

/// Whether a median sample rate (Hz) is in [`PLAUSIBLE_RATE_HZ`].
pub fn plausible_rate(rate_hz: f64) -> bool {
    (PLAUSIBLE_RATE_HZ.0..=PLAUSIBLE_RATE_HZ.1).contains(&rate_hz)
}

/// The median of the positive steps between successive values (rows in file order; NaN, zero
/// and backward steps left out, so a repeated or an outlying stamp does not move it); `None`
/// when there is no positive step.
pub fn median_step(values: &[f64]) -> Option<f64> {
    let steps: Vec<f64> = values
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    median(&steps)
}

/// A time unit inferred from a column's median step ([`guess_time_unit`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TimeUnitGuess {
    /// The unit chosen.
    pub unit: Unit,
    /// The median rate in that unit (Hz).
    pub rate_hz: f64,
    /// The other units that also give a plausible rate, with that rate (Hz): the guess is
    /// ambiguous when this is not empty.
    pub also: Vec<(Unit, f64)>,
}

/// Infers the unit of a bare time column from its median step (in the column's own numbers):
/// of s, ms, µs and ns, those that put the median rate in [`PLAUSIBLE_RATE_HZ`], the one whose
/// rate is nearest (in ratio) to 16 Hz, the larger unit on a tie. So a step of 1 is 1 Hz in s
/// (not 1 kHz in ms), 100 is 10 Hz in ms, 100 000 is 10 Hz in µs, 10⁸ is 10 Hz in ns; the
/// chosen rate is in 0.5–500 Hz whenever one is. `None` when no unit fits (a step of 10¹², or
/// 10⁻⁶), or the step is not a positive finite number.
///
/// ```
/// use altfuse::logs::units::guess_time_unit;
/// use altfuse::logs::Unit;
/// assert_eq!(guess_time_unit(0.1).unwrap().unit, Unit::S);
/// assert_eq!(guess_time_unit(1.0e5).unwrap().unit, Unit::Us);
/// assert_eq!(guess_time_unit(1.0e8).unwrap().unit, Unit::Ns);
/// assert!(guess_time_unit(1.0e12).is_none());
/// ```
pub fn guess_time_unit(step: f64) -> Option<TimeUnitGuess> {
    if !(step.is_finite() && step > 0.0) {
        return None;
    }
    let fits: Vec<(Unit, f64)> = TIME_UNITS
        .iter()
        .map(|&u| (u, 1.0 / u.to_si(step)))
        .filter(|&(_, r)| plausible_rate(r))
        .collect();
    let far = |r: f64| (r / TYPICAL_RATE_HZ).ln().abs();
    let &(unit, rate_hz) = fits
        .iter()
        .reduce(|best, x| if far(x.1) < far(best.1) { x } else { best })?;
    let also = fits.into_iter().filter(|&(u, _)| u != unit).collect();
    Some(TimeUnitGuess {
        unit,
        rate_hz,
        also,
    })
}

/// Guesses an accelerometer unit from the median magnitude of one axis (the vertical one reads
/// about 1 g at rest): above 100 → milli-g, 0.2–3 → g, otherwise m/s².
pub fn guess_accel_unit(typical_abs: f64) -> Unit {
    if typical_abs > 100.0 {
        Unit::MilliG
    } else if (0.2..=3.0).contains(&typical_abs) {
        Unit::G
    } else {
        Unit::Mps2
    }
}

/// Guesses an angle unit from the largest magnitude in a column: more than 2π → degrees.
pub fn guess_angle_unit(max_abs: f64) -> Unit {
    if max_abs > std::f64::consts::TAU + 1e-6 {
        Unit::Deg
    } else {
        Unit::Rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn conversions_to_si() {
        assert_relative_eq!(Unit::HPa.to_si(1013.25), 101_325.0);
        assert_relative_eq!(Unit::KPa.to_si(101.325), 101_325.0);
        assert_relative_eq!(Unit::Mm.to_si(247_661.0), 247.661);
        assert_relative_eq!(Unit::Ft.to_si(1000.0), 304.8);
        assert_relative_eq!(Unit::Cm.to_si(250.0), 2.5);
        assert_relative_eq!(Unit::MilliG.to_si(-1000.0), -9.806_65);
        assert_relative_eq!(Unit::G.to_si(-1.0), -9.806_65);
        assert_relative_eq!(Unit::CentiDegC.to_si(4167.0), 41.67);
        assert_relative_eq!(Unit::Kelvin.to_si(300.0), 26.85, epsilon = 1e-9);
        assert_relative_eq!(Unit::Deg.to_si(180.0), std::f64::consts::PI);
        assert_relative_eq!(Unit::CentiDeg.to_si(9000.0), std::f64::consts::FRAC_PI_2);
        assert_eq!(Unit::Us.to_si(717_093_622.0), 717.093_622);
        assert_eq!(Unit::Us.to_si(4_900_000.0), 4.9);
        assert_eq!(Unit::Mm.to_si(85_560.0), 85.56);
        assert_relative_eq!(Unit::Ms.to_si(12_540.0), 12.54);
        assert_eq!(Unit::Mps2.to_si(-9.7), -9.7);
    }

    #[test]
    fn column_conversion_keeps_nan() {
        let mut v = [1.0, f64::NAN, 2.0];
        Unit::HPa.convert_in_place(&mut v);
        assert_eq!(v[0], 100.0);
        assert!(v[1].is_nan());
        assert_eq!(v[2], 200.0);
    }

    #[test]
    fn every_symbol_parses_back_and_aliases_work() {
        for u in Unit::ALL {
            assert_eq!(Unit::parse(u.symbol()), Some(u), "{u}");
            assert_eq!(u.si().quantity(), u.quantity());
        }
        assert_eq!(Unit::parse("mbar"), Some(Unit::HPa));
        assert_eq!(Unit::parse("µs"), Some(Unit::Us));
        assert_eq!(Unit::parse("nsec"), Some(Unit::Ns));
        assert_eq!(Unit::parse(" M/S^2 "), Some(Unit::Mps2));
        assert_eq!(Unit::parse("milli-g"), Some(Unit::MilliG));
        assert_eq!(Unit::parse("furlong"), None);
        let err = "furlong".parse::<Unit>().unwrap_err().to_string();
        assert!(err.contains("furlong") && err.contains("hPa"), "{err}");
    }

    #[test]
    fn pressure_unit_by_magnitude() {
        // The logs: vehicle_air_data (Pa), sensor_baro v1.11 (hPa), SCALED_PRESSURE (hPa).
        assert_eq!(guess_pressure_unit(100_294.49), Some(Unit::Pa));
        assert_eq!(guess_pressure_unit(1002.97), Some(Unit::HPa));
        assert_eq!(guess_pressure_unit(1010.25), Some(Unit::HPa));
        assert_eq!(guess_pressure_unit(101.3), Some(Unit::KPa));
        assert_eq!(guess_pressure_unit(0.0), None);
        assert_eq!(guess_pressure_unit(5_000.0), None);
        assert_eq!(guess_pressure_unit(2.0e6), None);
    }

    #[test]
    fn time_unit_by_sample_rate() {
        // 10 Hz in each unit, and the ends: rates by hand (1 / (step · unit)).
        for (step, unit) in [
            (0.1, Unit::S),
            (100.0, Unit::Ms),
            (1.0e5, Unit::Us),
            (1.0e8, Unit::Ns),
        ] {
            let g = guess_time_unit(step).unwrap();
            assert_eq!(g.unit, unit, "{step}");
            assert!((g.rate_hz - 10.0).abs() < 1e-9, "{step}: {}", g.rate_hz);
        }
        // 1 per second: 1 Hz in s (1 kHz in ms is also plausible, and named).
        let g = guess_time_unit(1.0).unwrap();
        assert_eq!(g.unit, Unit::S);
        assert_eq!(g.also, vec![(Unit::Ms, 1000.0)]);
        // 2 kHz in s is plausible only in s; 1 per 10 s only in s; 1 per 19 s of ns.
        assert_eq!(guess_time_unit(5.0e-4).unwrap().unit, Unit::S);
        assert_eq!(guess_time_unit(1.9e10).unwrap().unit, Unit::Ns);
        // Beyond every unit: faster than 5 kHz in s, slower than 0.05 Hz in ns.
        assert!(guess_time_unit(1.0e-4).is_none());
        assert!(guess_time_unit(2.1e10).is_none());
        assert!(guess_time_unit(0.0).is_none());
        assert!(guess_time_unit(f64::NAN).is_none());
        // Steps 1, 1, (NaN), (NaN), (−4), 5, (0): the median of 1, 1, 5.
        let t = [1.0, 2.0, 3.0, f64::NAN, 4.0, 0.0, 5.0, 5.0];
        assert_eq!(median_step(&t), Some(1.0));
    }

    #[test]
    fn accel_and_angle_units_by_magnitude() {
        assert_eq!(guess_accel_unit(991.0), Unit::MilliG);
        assert_eq!(guess_accel_unit(1.0), Unit::G);
        assert_eq!(guess_accel_unit(9.69), Unit::Mps2);
        assert_eq!(guess_angle_unit(3.1), Unit::Rad);
        assert_eq!(guess_angle_unit(45.0), Unit::Deg);
    }

    #[test]
    fn median_ignores_nan() {
        assert_eq!(median(&[3.0, f64::NAN, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[f64::NAN]), None);
        assert_eq!(median(&[]), None);
    }
}
