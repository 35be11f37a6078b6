//! Synthetic flights for the tests: the one place a [`FlightLog`] is put together by hand.
//!
//! A test draws its own samples (its truth, rates, noise and seed are what it tests) and hands
//! them here to be wrapped in streams the way the readers would: no source files, the usual
//! names (`GPS`, `BARO`, `IMU`), a GPS in MSL, a baro in the frame the test names, an IMU with
//! all three axes.
//!
//! It is `pub` (hidden from the docs) rather than `#[cfg(test)]` so that the lib's unit tests
//! (`crate::logs::synth`) and the integration tests in `tests/` (`altfuse::logs::synth`) share
//! it: a `#[cfg(test)]` module is not compiled into the lib the integration tests link, and a
//! cargo feature would have to be switched on for every `cargo test` run. It holds no logic
//! the readers or the fusion use, and nothing in it allocates beyond the vectors it is given.
//!
//! ```
//! use altfuse::logs::{synth, AltFrame, GpsSample};
//! let mut log = synth::flight();
//! log.gps.push(synth::gps(vec![GpsSample { t: 0.0, alt: 100.0, vacc: None, fix_ok: true }]));
//! log.baro.push(synth::baro(AltFrame::Unknown, Vec::new()));
//! assert_eq!((log.gps[0].name.as_str(), log.baro[0].meta.frame), ("GPS", AltFrame::Unknown));
//! ```

use super::{
    AccelAxes, AccelSample, AccelStream, AltFrame, BaroSample, BaroStream, Clock, Datum, FlightLog,
    GpsSample, GpsStream, ReferenceSample, ReferenceStream,
};

/// An empty log on the boot clock with times from 0 s.
pub fn flight() -> FlightLog {
    FlightLog::empty(Clock::Boot, 0.0)
}

/// A GPS stream `GPS` of altitudes in MSL.
pub fn gps(samples: Vec<GpsSample>) -> GpsStream {
    GpsStream {
        name: "GPS".into(),
        sources: Vec::new(),
        meta: AltFrame::Msl,
        samples,
    }
}

/// A barometer stream `BARO` whose altitudes are in `frame` (a datum with no name and no
/// origin).
pub fn baro(frame: AltFrame, samples: Vec<BaroSample>) -> BaroStream {
    BaroStream {
        name: "BARO".into(),
        sources: Vec::new(),
        meta: bare_datum(frame),
        samples,
    }
}

/// An autopilot estimate `name` whose altitudes are in `frame` (a datum with no name and no
/// origin).
pub fn reference(name: &str, frame: AltFrame, samples: Vec<ReferenceSample>) -> ReferenceStream {
    ReferenceStream {
        name: name.into(),
        sources: Vec::new(),
        meta: bare_datum(frame),
        samples,
    }
}

/// A datum in `frame` with no name and no origin.
fn bare_datum(frame: AltFrame) -> Datum {
    Datum {
        frame,
        name: String::new(),
        origin_msl: None,
    }
}

/// An accelerometer stream `IMU` with all three body axes.
pub fn imu(samples: Vec<AccelSample>) -> AccelStream {
    AccelStream {
        name: "IMU".into(),
        sources: Vec::new(),
        meta: AccelAxes::Xyz,
        samples,
    }
}
