//! One module per kind of measurement the log fusion takes. Each owns how a log's readings become
//! scalar measurements ([`Sensor::prepare`]), their noise ([`Sensor::variance`]), their gate
//! ([`Sensor::gate`]), whether and how they start or re-initialise the height
//! ([`Sensor::height`]), and the warnings about what it left out. The pass gathers each one's
//! innovations into its NIS report ([`crate::fusion::SensorSummary`]).
//!
//! | module | measurement | observation row |
//! |---|---|---|
//! | [`gps`] | every receiver with a 3D fix: the altitude, R from the reported vertical accuracy | `[1, 0, 0, 0]` |
//! | [`baro`] | the primary barometer: pressure → altitude against the take-off plane (eq. 10) | `[1 + λ̂, 0, 0, 1]` |
//! | [`range`] | the downward rangefinder under `--height-ref range`: `H_b + d·cos φ·cos θ` (else it feeds the terrain filter) | `[1, 0, 0, 0]` |
//! | [`accel`] | the primary accelerometer: specific force rotated to vertical, block-averaged | `[0, 0, 1, 0]` |
//!
//! A new sensor is a new module implementing [`Sensor`], its reader mappings in
//! [`crate::logs`], and one entry in [`SENSORS`].

pub(super) mod accel;
pub(super) mod baro;
pub(super) mod gps;
pub(super) mod range;

use super::{takeoff, SensorSummary, TakeoffPlane};
use crate::error::{Error, Result};
use crate::logs::FlightLog;
use crate::model::SensorKind;
use crate::params::Params;

/// Every kind of measurement the log fusion takes, in the order their measurements are fused
/// at one time (the heights before the accelerometer).
pub(super) static SENSORS: [&dyn Sensor; 4] =
    [&gps::Gps, &baro::Baro, &range::Range, &accel::Accel];

/// One kind of measurement (module documentation).
pub(super) trait Sensor: Sync {
    /// The observation row its measurements use.
    fn kind(&self) -> SensorKind;

    /// About how many measurements `log` gives (room is reserved for them).
    fn expected(&self, log: &FlightLog, params: &Params) -> usize;

    /// Adds this sensor's channels ([`Prepared::channel`]) and their measurements from `log`,
    /// with a warning for everything left out.
    fn prepare(&'static self, log: &FlightLog, params: &Params, out: &mut Prepared) -> Result<()>;

    /// The noise variance of one measurement under `params` (unit²); `index` is the channel's
    /// [`Channel::index`].
    fn variance(&self, ev: &Event, index: usize, params: &Params) -> f64;

    /// The innovation gate under `params`, in standard deviations (`None`: never rejected).
    fn gate(&self, _params: &Params) -> Option<f64> {
        None
    }

    /// For a height measurement (which starts the filter, and re-initialises it after a
    /// sustained rejection), the altitude h that measurement `z` gives with baro bias `bias`;
    /// `None` for a sensor that does not measure the height.
    fn height(&self, _z: f64, _bias: f64, _params: &Params) -> Option<f64> {
        None
    }

    /// The dead zone (m) on this measurement's negative innovations
    /// ([`super::ground::dead_zone`]); `None`: none.
    fn dead_zone(&self, _ev: &Event, _params: &Params) -> Option<f64> {
        None
    }
}

/// One measurement waiting to be fused. `aux` is what R is built from at run time (so a fit can
/// change the variances without rebuilding the events): vAcc² (m², NaN when not reported) for
/// GPS, the number averaged for the accelerometer, 1 for a baro measurement in ground effect
/// (else 0).
#[derive(Debug, Clone, Copy)]
pub(super) struct Event {
    /// Time (s).
    pub t: f64,
    /// The measured value.
    pub z: f64,
    /// See the type's documentation.
    pub aux: f64,
    /// Measured part of R (unit²), before division by `aux` (accelerometer vibration; else 0).
    pub var: f64,
    /// Index into [`Prepared::channels`].
    pub channel: u16,
}

/// One stream of the log as the filter sees it.
#[derive(Clone, Copy)]
pub(super) struct Channel {
    /// Its kind of measurement.
    pub sensor: &'static dyn Sensor,
    /// Which one of its kind it is (the GPS receiver's `filter.gpsVar` slot).
    pub index: usize,
}

/// The measurements of a log in time order, their channels, and what was said about them.
pub(super) struct Prepared {
    pub events: Vec<Event>,
    pub channels: Vec<Channel>,
    /// One per channel.
    pub sensors: Vec<SensorSummary>,
    pub warnings: Vec<String>,
    pub takeoff: Option<TakeoffPlane>,
    /// Whether the log starts on the ground, and why ([`super::ground`]).
    pub start: Option<super::ground::Start>,
    /// The baro's ground-effect windows (s), where its dead zone applies.
    pub ground_effect: Vec<(f64, f64)>,
}

impl Prepared {
    /// Adds a channel named `name` and returns its id for [`Event::channel`].
    pub fn channel(
        &mut self,
        sensor: &'static dyn Sensor,
        name: &str,
        index: usize,
    ) -> Result<u16> {
        let id = u16::try_from(self.channels.len())
            .map_err(|_| Error::param("flight log", self.channels.len(), "has too many sensors"))?;
        self.channels.push(Channel { sensor, index });
        self.sensors.push(SensorSummary::new(name, sensor.kind()));
        Ok(id)
    }

    /// Counts `n` samples of channel `id` as not used.
    pub fn dropped(&mut self, id: u16, n: usize) {
        self.sensors[usize::from(id)].dropped += n;
    }
}

/// Every sensor's measurements of `log`, in time order (at equal times in channel order, stable).
///
/// They depend on `params` only through `fusion` and `filter.baroScale`, never through the
/// variances (`filter.baroVar`, `accelVar`, `gpsVar`: each measurement's R is computed when it
/// is fused, [`Sensor::variance`]): the noise matching and the fit re-run the filter over one
/// set of them.
#[cfg(test)]
pub(super) fn prepare(log: &FlightLog, params: &Params) -> Result<Prepared> {
    prepare_found(log, params, takeoff::find(log, params))
}

/// The measurements of `log` (as `prepare` in the tests: in time order, at equal times in
/// channel order, stable; independent of the variances) with the take-off plane already found
/// ([`takeoff::find`] with the same `fusion` parameters), so that it is not looked for twice.
pub(super) fn prepare_found(
    log: &FlightLog,
    params: &Params,
    found: Option<takeoff::Found>,
) -> Result<Prepared> {
    let expected = SENSORS.iter().map(|s| s.expected(log, params)).sum();
    let (takeoff, warnings, start) = match found {
        Some(f) => (Some(f.plane), f.warnings, Some(f.start)),
        None => (None, Vec::new(), None),
    };
    let mut out = Prepared {
        events: Vec::with_capacity(expected),
        channels: Vec::new(),
        sensors: Vec::new(),
        warnings,
        takeoff,
        start,
        ground_effect: Vec::new(),
    };
    for sensor in SENSORS {
        sensor.prepare(log, params, &mut out)?;
    }
    // Grown by pushes in a number only estimated (the accelerometer is block-averaged): give
    // back the slack before the filter pass allocates beside it.
    out.events.shrink_to_fit();
    out.events
        .sort_by(|a, b| a.t.total_cmp(&b.t).then(a.channel.cmp(&b.channel)));
    Ok(out)
}
