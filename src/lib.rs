//! # altfuse — UAV altitude fusion
//!
//! Fuses two GPS receivers, a barometer and a vertical accelerometer with a linear Kalman filter,
//! after Li & Chen, "Research on automatic measurement of the photography altitude of low-altitude
//! UAVs" (Computer Measurement & Control, 2017), as restated in `docs/METHOD.md`.
//!
//! The core is pure Rust with no browser dependency:
//!
//! | module | what | paper |
//! |---|---|---|
//! | [`atmosphere`] | ISA 0–32 km, barometric altitude, gravity | eqs. 1–15 |
//! | [`sensors`] | GPS, barometer, accelerometer models, seeded noise | eqs. 16–17 |
//! | [`compensation`] | second-order temperature compensation and its fit | eqs. 18–22 |
//! | [`airdata`] | climb rate from air data | eq. 23 |
//! | [`model`] | the four-state altitude model [h, v, a, b]: process and observation rows | eqs. 24–26 |
//! | [`estimator`] | the one filter (scalar updates, Joseph form, gate), its pass over epochs and the RTS smoother | eqs. 24–26 |
//! | [`params`] | every parameter in one serde struct | §3 |
//! | [`simulation`] | the paper's 200 s experiment and its metrics | §3 |
//! | [`montecarlo`] | many seeds: RMSE band, NEES against χ² bounds | |
//! | [`stats`] | robust statistics: median, MAD, a mean without outliers | |
//! | [`plot`] | figures as data, drawn on any plotters backend | Figs. 3–6 |
//! | [`export`] | CSV of a run | |
//! | [`controls`] | the dashboard's sliders, column roles and figures as data | |
//! | [`fusion`] | real flight logs through the filter and smoother; noise fit by maximum likelihood | eqs. 10, 24–26 |
//! | [`logs`] | flight-log readers: PX4, ArduPilot, MAVLink and generic CSV → sensor streams | |
//! | [`photos`] | the photography altitude of every camera trigger on the fused track, as CSV and OpenDroneMap `geo.txt` | |
//! | `batch` (native, `cli` feature) | fleet scale: every flight under some folders fused in parallel, one summary row each | |
//! | `web` (wasm32 only) | the browser boundary: every `#[wasm_bindgen]` item | |
//!
//! ```
//! let run = altfuse::simulation::simulate(&altfuse::params::Params::default()).unwrap();
//! // After 50 s the fused altitude beats every sensor alone.
//! let r = run.metrics.rmse;
//! assert!(r.estimate.after_settle < r.gps_mean.unwrap().after_settle);
//! assert!(r.estimate.after_settle < r.baro.unwrap().after_settle);
//! ```

pub mod airdata;
pub mod atmosphere;
pub mod compensation;
pub mod controls;
pub mod error;
pub mod estimator;
pub mod export;
pub mod fusion;
pub mod logs;
pub mod model;
pub mod montecarlo;
pub mod params;
pub mod photos;
pub mod plot;
pub mod sensors;
pub mod simulation;
pub mod stats;

pub use error::{Error, Result};

#[cfg(all(not(target_arch = "wasm32"), feature = "cli"))]
pub mod batch;

#[cfg(target_arch = "wasm32")]
pub mod web;

/// The textbook dense filter and smoother, the oracle of the estimator's unit tests.
#[cfg(test)]
#[path = "../tests/common/textbook.rs"]
mod textbook;
