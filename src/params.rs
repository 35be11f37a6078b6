//! All run parameters in one serde structure: the library, the CLI (`--params FILE`) and the
//! dashboard's sliders share this JSON shape.
//!
//! JSON is camel-case; every field is optional on input (a missing field takes the paper's
//! value, [`Params::default`]); an unknown field is an error naming it. `sensors` is what the
//! simulated sensors really do, `filter` what the filter assumes; they are equal by default.
//!
//! ```
//! let p = altfuse::params::Params::from_json(r#"{"filter": {"jerkPsd": 1e-3}}"#).unwrap();
//! assert_eq!(p.filter.jerk_psd, 1e-3);
//! assert_eq!(p.filter.x0, [2001.0, 1.0, 0.01, 0.0]); // the paper's X̂(0)
//! assert!(altfuse::params::Params::from_json(r#"{"filter": {"jerkPSD": 1}}"#).is_err());
//! ```

use crate::atmosphere::{GravityModel, ReferencePlane};
use crate::error::{Error, Result};
use crate::model::{BiasProcess, Mat4, ProcessModel, State};
use serde::{Deserialize, Serialize};

/// Largest number of samples one simulation may have (memory guard: ~1 KB a sample).
pub const MAX_SAMPLES: usize = 2_000_001;

/// Every parameter of a run.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct Params {
    /// Time base, seed and true trajectory.
    pub scenario: Scenario,
    /// What the simulated sensors really do.
    pub sensors: SensorParams,
    /// What the filter assumes.
    pub filter: FilterParams,
    /// Barometric reference plane and gravity model.
    pub atmosphere: AtmosphereParams,
    /// Fusion of real flight logs ([`crate::fusion`]); the noise variances, jerk density and
    /// bias process come from `filter`.
    pub fusion: FusionParams,
}

/// The simulated experiment (`docs/METHOD.md` §6): `h(t) = base + amplitude·sin(ω·t)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct Scenario {
    /// Length of the run (s). Default 200.
    pub duration: f64,
    /// Sampling interval T (s). Default 0.1 (2001 samples).
    pub dt: f64,
    /// Random seed; the same seed gives the same run everywhere. Default 1.
    pub seed: u64,
    /// Metrics marked "after settling" use samples with t ≥ settle (s). Default 50.
    pub settle: f64,
    /// Mean true altitude (m). Default 500.
    pub base_altitude: f64,
    /// Amplitude of the true altitude's oscillation (m). Default 10.
    pub amplitude: f64,
    /// Angular frequency ω of the oscillation (rad/s). Default 0.1.
    pub omega: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            duration: 200.0,
            dt: 0.1,
            seed: 1,
            settle: 50.0,
            base_altitude: 500.0,
            amplitude: 10.0,
            omega: 0.1,
        }
    }
}

/// The true behaviour of the simulated sensors (eqs. 16–17).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct SensorParams {
    /// GPS noise variances of receivers 1 and 2 (m²). Default [100, 100].
    pub gps_var: [f64; 2],
    /// Barometer white-noise variance σ_ap² (m²). Default 255.
    pub baro_var: f64,
    /// Accelerometer noise variance σ_g² ((m/s²)²). Default 0.01.
    pub accel_var: f64,
    /// Baro bias steady-state variance σ_b² (m²). Default 25.
    pub bias_var: f64,
    /// Baro bias correlation time τ_b (s); `null` makes the bias a random walk. Default 60.
    pub bias_tau: Option<f64>,
    /// Random-walk variance growth of the bias (m²/s), used when `biasTau` is null.
    /// Default 2·25/60, the Gauss–Markov default's short-term rate.
    pub bias_walk_psd: f64,
    /// Baro scale-factor error λ (dimensionless). Default 0.
    pub baro_scale: f64,
    /// Which sensors are fitted (a switched-off sensor reports nothing). Default all on.
    pub enabled: SensorSwitches,
    /// A fault injected on one sensor. Default none.
    pub fault: Fault,
}

/// One switch per simulated sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct SensorSwitches {
    /// GPS receiver 1.
    pub gps1: bool,
    /// GPS receiver 2.
    pub gps2: bool,
    /// Barometer.
    pub baro: bool,
    /// Accelerometer.
    pub accel: bool,
}

impl Default for SensorSwitches {
    fn default() -> Self {
        SensorSwitches {
            gps1: true,
            gps2: true,
            baro: true,
            accel: true,
        }
    }
}

impl SensorSwitches {
    /// The switches in update order gps1, gps2, baro, accel.
    pub fn as_array(&self) -> [bool; 4] {
        [self.gps1, self.gps2, self.baro, self.accel]
    }
}

/// Which simulated sensor a fault hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum FaultSensor {
    /// GPS receiver 1.
    #[default]
    Gps1,
    /// GPS receiver 2.
    Gps2,
    /// Barometer.
    Baro,
    /// Accelerometer.
    Accel,
}

impl FaultSensor {
    /// Index in update order gps1, gps2, baro, accel.
    pub fn index(self) -> usize {
        match self {
            FaultSensor::Gps1 => 0,
            FaultSensor::Gps2 => 1,
            FaultSensor::Baro => 2,
            FaultSensor::Accel => 3,
        }
    }
}

/// The shape of an injected fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum FaultKind {
    /// No fault.
    #[default]
    None,
    /// The reading jumps by `magnitude` during the window.
    Step,
    /// The reading drifts linearly from 0 to `magnitude` across the window.
    Ramp,
    /// The sensor reports nothing during the window.
    Dropout,
}

/// A fault on one sensor over the window [start, end) s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct Fault {
    /// Which sensor.
    pub sensor: FaultSensor,
    /// Step, ramp, dropout or none.
    pub kind: FaultKind,
    /// Window start (s). Default 100.
    pub start: f64,
    /// Window end (s). Default 130.
    pub end: f64,
    /// Size of a step or the end value of a ramp (m, or m/s² for the accelerometer). Default 50.
    pub magnitude: f64,
}

impl Default for Fault {
    fn default() -> Self {
        Fault {
            sensor: FaultSensor::Gps1,
            kind: FaultKind::None,
            start: 100.0,
            end: 130.0,
            magnitude: 50.0,
        }
    }
}

impl Fault {
    /// The fault's effect on `sensor` at time `t`: `None` = dropout, `Some(offset)` otherwise.
    pub fn offset(&self, sensor: usize, t: f64) -> Option<f64> {
        if self.kind == FaultKind::None
            || sensor != self.sensor.index()
            || t < self.start
            || t >= self.end
        {
            return Some(0.0);
        }
        match self.kind {
            FaultKind::None => Some(0.0),
            FaultKind::Step => Some(self.magnitude),
            FaultKind::Ramp => Some(self.magnitude * (t - self.start) / (self.end - self.start)),
            FaultKind::Dropout => None,
        }
    }
}

impl Default for SensorParams {
    fn default() -> Self {
        SensorParams {
            gps_var: [100.0, 100.0],
            baro_var: 255.0,
            accel_var: 0.01,
            bias_var: 25.0,
            bias_tau: Some(60.0),
            bias_walk_psd: 2.0 * 25.0 / 60.0,
            baro_scale: 0.0,
            enabled: SensorSwitches::default(),
            fault: Fault::default(),
        }
    }
}

/// What the filter assumes (eqs. 24–26).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct FilterParams {
    /// Assumed GPS noise variances (m²). Default [100, 100].
    pub gps_var: [f64; 2],
    /// Assumed baro noise variance (m²). Default 255.
    pub baro_var: f64,
    /// Assumed accelerometer noise variance ((m/s²)²). Default 0.01.
    pub accel_var: f64,
    /// Assumed bias steady-state variance (m²). Default 25.
    pub bias_var: f64,
    /// Assumed bias correlation time (s); `null` = random walk. Default 60.
    pub bias_tau: Option<f64>,
    /// Assumed bias random-walk variance growth (m²/s), used when `biasTau` is null.
    pub bias_walk_psd: f64,
    /// Jerk spectral density q_a (m²/s⁵). Default 1e-4.
    pub jerk_psd: f64,
    /// Assumed baro scale-factor error λ̂. Default 0.
    pub baro_scale: f64,
    /// Initial state X̂(0) = [h (m), v (m/s), a (m/s²), b (m)]. Default [2001, 1, 0.01, 0].
    pub x0: [f64; 4],
    /// Diagonal of P(0) (m², (m/s)², (m/s²)², m²). Default [10, 10, 10, 10].
    pub p0: [f64; 4],
    /// Innovation gate in standard deviations; `null` = no gating (the paper). Default null.
    pub gate_sigma: Option<f64>,
}

impl Default for FilterParams {
    fn default() -> Self {
        FilterParams {
            gps_var: [100.0, 100.0],
            baro_var: 255.0,
            accel_var: 0.01,
            bias_var: 25.0,
            bias_tau: Some(60.0),
            bias_walk_psd: 2.0 * 25.0 / 60.0,
            jerk_psd: 1e-4,
            baro_scale: 0.0,
            x0: [2001.0, 1.0, 0.01, 0.0],
            p0: [10.0, 10.0, 10.0, 10.0],
            gate_sigma: None,
        }
    }
}

/// The barometric reference plane and the gravity model (`docs/METHOD.md` §1).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct AtmosphereParams {
    /// Plane the baro altitude is measured from (eq. 10). Default the standard plane.
    pub reference: ReferencePlane,
    /// `"constant"` (the paper) or `"inverseSquare"` (eq. 11). Default constant.
    pub gravity: GravityModel,
}

/// How a real flight log is fused ([`crate::fusion::fuse`]). The sensor noise variances, the
/// jerk density and the bias process are those of `filter`; this section says how the log's
/// streams become measurements and how outliers are handled.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, rename_all = "camelCase", deny_unknown_fields)]
pub struct FusionParams {
    /// Innovation gate on every height measurement (GPS, baro), in standard deviations: a
    /// measurement with NIS = y²/s > gateSigma² is rejected. `null` = no gating. Default 5.
    /// (Accelerations are not gated; see `accelLimit`.)
    pub gate_sigma: Option<f64>,
    /// Floor under a GPS variance (m²): R = max(gpsAccuracyScale·vAcc², gpsVarFloor), so an
    /// over-optimistic receiver (RTK reports 7 mm) cannot pin the filter. Default 0.25 (0.5 m).
    pub gps_var_floor: f64,
    /// Use the receiver's reported 1σ vertical accuracy (PX4 `epv`, ArduPilot `GPA.VAcc`) for
    /// the GPS variance when logged; otherwise, and when false, `filter.gpsVar[i]`. Default true.
    pub use_reported_accuracy: bool,
    /// Factor on the reported accuracy's square (dimensionless); what `altfuse fuse --fit`
    /// estimates when the receiver reports its accuracy. Default 1.
    pub gps_accuracy_scale: f64,
    /// Re-initialisation time (s): when every height measurement has been rejected for this
    /// long, the altitude is re-initialised from the next height measurement (v = a = 0 with
    /// `initVar`, the bias kept), so a poisoned estimate cannot stay captured. Default 5.
    pub reset_after: f64,
    /// Run the Rauch–Tung–Striebel smoother after the filter. Default true.
    pub smooth: bool,
    /// Length of the take-off window (s): pressure, temperature and GPS altitude are averaged
    /// over the first `stationarySeconds` from the time both a pressure and a valid GPS fix
    /// exist, and define the baro reference plane (eq. 10). Default 5.
    pub stationary_seconds: f64,
    /// Temperature T_b of the take-off plane (K); `null` = the mean logged baro temperature
    /// there (a die temperature, as ArduPilot uses), or the ISA temperature at the GPS
    /// altitude when none is logged. Default null.
    pub takeoff_temperature: Option<f64>,
    /// Rate (Hz) the accelerometer is block-averaged down to before fusing: the samples in
    /// each 1/accelRate bin become one measurement at their mean time with variance
    /// `filter.accelVar / n` (n averaged). Bounds epochs and memory for 200 Hz IMUs. Default 50.
    pub accel_rate: f64,
    /// Add the vibration variance measured from the accelerometer data (exponential average of
    /// ½(Δa)² between raw samples) to `filter.accelVar` in each averaged measurement's R.
    /// Default true.
    pub accel_noise_from_data: bool,
    /// Remove the mean vertical acceleration over the take-off window (accelerometer bias; the
    /// vehicle is not accelerating vertically there). Default true.
    pub accel_bias_from_takeoff: bool,
    /// Largest credible vertical acceleration |a_up| (m/s²); raw samples beyond it (impact
    /// spikes, clipping) are dropped before averaging and counted. Default 80 (≈ 8 g).
    pub accel_limit: f64,
    /// Initial / reset variances of [h (m²), v ((m/s)²), a ((m/s²)²), b (m²)]. The initial h
    /// is the first height measurement. Default [100, 25, 25, 25].
    pub init_var: [f64; 4],
    /// Largest interval (s) between two reference samples across which the autopilot's estimate
    /// is interpolated; wider gaps give an empty `h_ref`. Default 5.
    pub reference_max_gap: f64,
    /// Most objective evaluations `fit_noise` may spend (Nelder–Mead). Default 400.
    pub fit_max_evaluations: usize,
    /// Estimate the noise from the log itself before fusing (`crate::fusion::noise`): the
    /// baro and accelerometer variances from the take-off window, the GPS variance from the
    /// receiver's accuracy floored as PX4 EKF2 does, the jerk density from the accelerometer's
    /// own signal, the baro bias as PX4's random walk. `false` = the `filter` values as given
    /// (what `altfuse fuse --params FILE` does). Default true.
    pub noise_from_log: bool,
    /// The height reference, as the autopilots choose it: `"auto"` (the log's own parameters
    /// say; `baro` when it has none), `"baro"` (GPS height not fused; ArduPilot
    /// `EK3_SRC1_POSZ = 1`), `"gnss"` (GPS height fused, the baro bias estimated; PX4
    /// `EKF2_HGT_REF = 1`), `"range"` (the downward rangefinder over flat ground at the
    /// take-off plane, GPS height not fused, the baro bias estimated; PX4 `EKF2_HGT_REF = 2`).
    /// Default auto.
    pub height_ref: HeightRef,
    /// Baro ground-effect dead zone (m): near a take-off or a landing
    /// (`crate::fusion::ground`), a negative baro innovation (the baro reads low: propwash
    /// raises the static pressure) is moved towards zero by up to this much, as PX4 EKF2
    /// (`EKF2_GND_EFF_DZ`) and ArduPilot EKF3 (`EK3_GND_EFF_DZ`) do; 0 = off. Default 4.
    pub ground_effect_dead_zone: f64,
    /// Factor k on the rangefinder's measured variance under `heightRef = "range"`:
    /// R = k·σ̂², σ̂ the sensor's own white noise (`crate::fusion::vertical_ranges`). The
    /// ground's relief under the vehicle is in the range-as-height but not in σ̂, so the
    /// log's noise estimate sets k by covariance matching on the range innovations, never
    /// below 1 (`crate::fusion::noise`). Not used under the other references (the terrain
    /// filter models the relief as its state). Default 1.
    pub range_var_scale: f64,
}

/// Which sensor is the height reference ([`FusionParams::height_ref`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum HeightRef {
    /// The one the log's parameters name (`EK3_SRC1_POSZ`, `EK2_ALT_SOURCE`, `EKF2_HGT_REF`,
    /// `EKF2_HGT_MODE`); the barometer when the log has none.
    #[default]
    Auto,
    /// The barometer: GPS height is not fused.
    Baro,
    /// The GNSS receiver: GPS height fused, the baro bias estimated.
    Gnss,
    /// The downward rangefinder: its height over flat ground at the take-off plane is fused,
    /// GPS height is not, the baro bias is estimated.
    Range,
}

impl HeightRef {
    /// The name as the CLI and the JSON spell it.
    pub fn name(self) -> &'static str {
        match self {
            HeightRef::Auto => "auto",
            HeightRef::Baro => "baro",
            HeightRef::Gnss => "gnss",
            HeightRef::Range => "range",
        }
    }
}

impl Default for FusionParams {
    fn default() -> Self {
        FusionParams {
            gate_sigma: Some(5.0),
            gps_var_floor: 0.25,
            use_reported_accuracy: true,
            gps_accuracy_scale: 1.0,
            reset_after: 5.0,
            smooth: true,
            stationary_seconds: 5.0,
            takeoff_temperature: None,
            accel_rate: 50.0,
            accel_noise_from_data: true,
            accel_bias_from_takeoff: true,
            accel_limit: 80.0,
            init_var: [100.0, 25.0, 25.0, 25.0],
            reference_max_gap: 5.0,
            fit_max_evaluations: 400,
            noise_from_log: true,
            height_ref: HeightRef::Auto,
            ground_effect_dead_zone: 4.0,
            range_var_scale: 1.0,
        }
    }
}

impl FusionParams {
    /// Checks every field against its bound ([`bounds`]); the error names the first invalid one
    /// (`fusion.…`) and says its range.
    pub fn validate(&self) -> Result<()> {
        if let Some(g) = self.gate_sigma {
            bounds::GATE_SIGMA.check("fusion.gateSigma", g)?;
        }
        bounds::VARIANCE_M2.check("fusion.gpsVarFloor", self.gps_var_floor)?;
        bounds::ACCURACY_SCALE.check("fusion.gpsAccuracyScale", self.gps_accuracy_scale)?;
        bounds::RESET_AFTER.check("fusion.resetAfter", self.reset_after)?;
        bounds::WINDOW.check("fusion.stationarySeconds", self.stationary_seconds)?;
        if let Some(t) = self.takeoff_temperature {
            bounds::TEMPERATURE.check("fusion.takeoffTemperature", t)?;
        }
        bounds::RATE.check("fusion.accelRate", self.accel_rate)?;
        bounds::ACCEL_LIMIT.check("fusion.accelLimit", self.accel_limit)?;
        for (i, v) in self.init_var.iter().enumerate() {
            bounds::STATE_VARIANCE[i].check(&format!("fusion.initVar[{i}]"), *v)?;
        }
        bounds::WINDOW.check("fusion.referenceMaxGap", self.reference_max_gap)?;
        bounds::DEAD_ZONE.check("fusion.groundEffectDeadZone", self.ground_effect_dead_zone)?;
        bounds::VARIANCE_SCALE.check("fusion.rangeVarScale", self.range_var_scale)?;
        if !(1..=bounds::MAX_FIT_EVALUATIONS).contains(&self.fit_max_evaluations) {
            return Err(Error::param(
                "fusion.fitMaxEvaluations",
                self.fit_max_evaluations,
                format!(
                    "must be from 1 to {} (objective evaluations of the noise fit)",
                    bounds::MAX_FIT_EVALUATIONS
                ),
            ));
        }
        Ok(())
    }
}

impl Params {
    /// Parses parameter JSON; missing fields take defaults, unknown fields are errors. An error
    /// names the JSON path of the value it is about (`scenario.seed`, `filter.gpsVar[1]`), as
    /// well as the line and column.
    pub fn from_json(text: &str) -> Result<Params> {
        let mut de = serde_json::Deserializer::from_str(text);
        let p = Self::deserialize_named(&mut de)?;
        de.end().map_err(|e| Error::Params(e.to_string()))?;
        Ok(p)
    }

    /// Reads parameters from any serde deserializer (JSON text, a JavaScript object through
    /// `serde_wasm_bindgen::Deserializer`), naming the JSON path of a value that cannot be read
    /// ([`serde_path_to_error`]): `` `filter.gpsVar[1]`: invalid type: string "x", expected f64``.
    pub fn deserialize_named<'de, D>(de: D) -> Result<Params>
    where
        D: serde::Deserializer<'de>,
        D::Error: std::fmt::Display,
    {
        serde_path_to_error::deserialize(de).map_err(|e| {
            let at_root = e.path().iter().next().is_none();
            // A key that is the empty string prints as nothing: name it as JSON writes it.
            let path = match e.path().to_string() {
                p if p.is_empty() => "\"\"".to_owned(),
                p => p,
            };
            let inner = e.into_inner().to_string();
            Error::Params(if at_root {
                inner
            } else {
                format!("`{path}`: {inner}")
            })
        })
    }

    /// Pretty-printed JSON of every parameter.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// Number of samples of the run: t_k = k·dt for k = 0..=duration/dt.
    pub fn samples(&self) -> usize {
        // `as` saturates (a huge duration gives usize::MAX); the + 1 must too, or it overflows
        // (wrapping to 0 in release, which would pass the sample limit).
        (((self.scenario.duration / self.scenario.dt) + 1e-9).floor() as usize).saturating_add(1)
    }

    /// Checks every field against its bound ([`bounds`]); the error names the first invalid one
    /// by its JSON path and says the range and what it means. This is the one validation of the
    /// parameters: the simulation, the log fusion, the noise fit (its result) and the page all
    /// call it.
    pub fn validate(&self) -> Result<()> {
        let s = &self.scenario;
        bounds::DURATION.check("scenario.duration", s.duration)?;
        bounds::DT.check("scenario.dt", s.dt)?;
        if s.dt > s.duration {
            return Err(Error::param(
                "scenario.dt",
                s.dt,
                "must not exceed scenario.duration",
            ));
        }
        let n = self.samples();
        if n > MAX_SAMPLES {
            return Err(Error::param(
                "scenario.duration",
                s.duration,
                format!(
                    "with dt = {} this is {n} samples; at most {MAX_SAMPLES} are allowed",
                    s.dt
                ),
            ));
        }
        bounds::SETTLE.check("scenario.settle", s.settle)?;
        bounds::ALTITUDE.check("scenario.baseAltitude", s.base_altitude)?;
        bounds::AMPLITUDE.check("scenario.amplitude", s.amplitude)?;
        bounds::OMEGA.check("scenario.omega", s.omega)?;
        let se = &self.sensors;
        bounds::noise("sensors", se.gps_var, se.baro_var, se.accel_var)?;
        self.sensor_bias()?;
        bounds::BARO_SCALE.check("sensors.baroScale", se.baro_scale)?;
        let fault = &se.fault;
        bounds::FAULT_TIME.check("sensors.fault.start", fault.start)?;
        bounds::FAULT_TIME.check("sensors.fault.end", fault.end)?;
        if fault.end < fault.start || (fault.kind == FaultKind::Ramp && fault.end == fault.start) {
            return Err(Error::param(
                "sensors.fault.end",
                fault.end,
                format!(
                    "must be after sensors.fault.start ({}): the fault's window is [start, end)",
                    fault.start
                ),
            ));
        }
        bounds::FAULT_MAGNITUDE.check("sensors.fault.magnitude", fault.magnitude)?;
        let f = &self.filter;
        bounds::noise("filter", f.gps_var, f.baro_var, f.accel_var)?;
        self.process_model()?;
        bounds::BARO_SCALE.check("filter.baroScale", f.baro_scale)?;
        for (i, v) in f.x0.iter().enumerate() {
            bounds::STATE[i].check(&format!("filter.x0[{i}]"), *v)?;
        }
        for (i, v) in f.p0.iter().enumerate() {
            bounds::STATE_VARIANCE[i].check(&format!("filter.p0[{i}]"), *v)?;
        }
        if let Some(g) = f.gate_sigma {
            bounds::GATE_SIGMA.check("filter.gateSigma", g)?;
        }
        self.atmosphere.reference.validate()?;
        self.fusion.validate()?;
        Ok(())
    }

    /// The true bias process of the simulated barometer.
    pub fn sensor_bias(&self) -> Result<BiasProcess> {
        let s = &self.sensors;
        bounds::bias("sensors", s.bias_var, s.bias_tau, s.bias_walk_psd)?;
        BiasProcess::from_fields("sensors", s.bias_var, s.bias_tau, s.bias_walk_psd)
    }

    /// The filter's process model.
    pub fn process_model(&self) -> Result<ProcessModel> {
        let f = &self.filter;
        bounds::bias("filter", f.bias_var, f.bias_tau, f.bias_walk_psd)?;
        Ok(ProcessModel {
            jerk_psd: bounds::JERK_PSD.check("filter.jerkPsd", f.jerk_psd)?,
            bias: BiasProcess::from_fields("filter", f.bias_var, f.bias_tau, f.bias_walk_psd)?,
        })
    }

    /// The filter's initial state X̂(0) and covariance P(0) = diag(p0).
    pub fn initial(&self) -> (State, Mat4) {
        let f = &self.filter;
        (State::from(f.x0), Mat4::from_diagonal(&State::from(f.p0)))
    }
}

/// The bound of every parameter, in its unit, with what the bound means; [`Params::validate`]
/// checks each field against one of these, and its error says the range and the meaning:
///
/// ```
/// let p = altfuse::params::Params::from_json(r#"{"filter": {"jerkPsd": 1e20}}"#).unwrap();
/// let msg = p.validate().unwrap_err().to_string();
/// assert!(msg.contains("filter.jerkPsd") && msg.contains("1e6 m²/s⁵"), "{msg}");
/// ```
///
/// The noise variances span 18 decades (a standard deviation from 0.03 mm to 30 km, or its
/// equivalent, the range the noise fit searches), beyond every sensor a UAV carries; P(0) and
/// the fusion's initial variances 12 (1 mm to 1 km); the jerk density is bounded by what a
/// vehicle can do. The bounds also keep the filter inside double precision: a covariance filter
/// loses the definiteness of P once a variance and a measurement's differ by about 1/ε ≈ 1e16,
/// and `tests/hostile_params.rs` checks over these ranges that every variance output is positive
/// and every P positive definite.
pub mod bounds {
    use crate::error::{Error, Result};

    /// A closed range `[lo, hi]` of a parameter, its unit and what the range means.
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Bound {
        /// Smallest valid value.
        pub lo: f64,
        /// Largest valid value.
        pub hi: f64,
        /// The unit, as written after a number (`"m²"`; empty when dimensionless).
        pub unit: &'static str,
        /// What the range means physically, for the error message.
        pub meaning: &'static str,
    }

    /// A number for a message: plain when it reads well (`0.25`, `1000`), else in exponent form
    /// (`1e-12`, `2.592e6`).
    pub fn number(v: f64) -> String {
        let a = v.abs();
        if v == 0.0 || !v.is_finite() || (1e-3..1e5).contains(&a) {
            format!("{v}")
        } else {
            format!("{v:e}")
        }
    }

    impl Bound {
        /// `value` when it is finite and within the bound, else an
        /// [`Error::InvalidParameter`] naming `name` with the range and its meaning.
        pub fn check(&self, name: &str, value: f64) -> Result<f64> {
            if value.is_finite() && self.lo <= value && value <= self.hi {
                return Ok(value);
            }
            let unit = if self.unit.is_empty() {
                String::new()
            } else {
                format!(" {}", self.unit)
            };
            Err(Error::param(
                name,
                number(value),
                format!(
                    "must be a finite number from {} to {}{unit} ({})",
                    number(self.lo),
                    number(self.hi),
                    self.meaning
                ),
            ))
        }

        /// Whether `value` is within the bound.
        pub fn contains(&self, value: f64) -> bool {
            value.is_finite() && self.lo <= value && value <= self.hi
        }
    }

    const fn b(lo: f64, hi: f64, unit: &'static str, meaning: &'static str) -> Bound {
        Bound {
            lo,
            hi,
            unit,
            meaning,
        }
    }

    /// Thirty days (s): the longest run, window or gap any time parameter describes.
    pub const MONTH: f64 = 2_592_000.0;

    /// `scenario.duration` (s).
    pub const DURATION: Bound = b(1e-4, MONTH, "s", "a run of at most 30 days");
    /// `scenario.dt` (s).
    pub const DT: Bound = b(
        1e-4,
        10.0,
        "s",
        "a sample rate from 10 kHz to one sample per 10 s",
    );
    /// `scenario.settle` (s).
    pub const SETTLE: Bound = b(0.0, MONTH, "s", "a time into the run of at most 30 days");
    /// `scenario.baseAltitude` (m).
    pub const ALTITUDE: Bound = b(
        crate::atmosphere::H_MIN,
        crate::atmosphere::H_MAX,
        "m",
        "the standard atmosphere's range",
    );
    /// `scenario.amplitude` (m).
    pub const AMPLITUDE: Bound = b(-1e4, 1e4, "m", "a climb of at most 10 km either way");
    /// `scenario.omega` (rad/s).
    pub const OMEGA: Bound = b(-100.0, 100.0, "rad/s", "an oscillation of at most 16 Hz");
    /// Variances in m²: GPS, baro, bias, the GPS floor.
    pub const VARIANCE_M2: Bound = b(
        1e-9,
        1e9,
        "m²",
        "a standard deviation from 0.03 mm to 30 km, the noise fit's range",
    );
    /// The accelerometer's variance ((m/s²)²).
    pub const VARIANCE_ACCEL: Bound = b(
        1e-9,
        1e9,
        "(m/s²)²",
        "a standard deviation from 3e-5 to 3e4 m/s², the noise fit's range",
    );
    /// The bias random-walk density (m²/s).
    pub const WALK_PSD: Bound = b(
        1e-9,
        1e9,
        "m²/s",
        "a drift from 0.03 mm to 30 km in one second, the noise fit's range",
    );
    /// The bias correlation time τ_b (s).
    pub const BIAS_TAU: Bound = b(1e-3, 1e9, "s", "from 1 ms to about 30 years");
    /// The jerk spectral density q_a (m²/s⁵).
    pub const JERK_PSD: Bound = b(
        1e-9,
        1e6,
        "m²/s⁵",
        "the acceleration's standard deviation grows by at most 1 000 m/s², about 100 g, in one second",
    );
    /// The baro scale-factor error λ (dimensionless).
    pub const BARO_SCALE: Bound = b(-0.5, 0.5, "", "a scale error of at most 50 %");
    /// The initial state X̂(0): h (m), v (m/s), a (m/s²), b (m).
    pub const STATE: [Bound; 4] = [
        b(-1e5, 1e5, "m", "an altitude within 100 km"),
        b(-1e4, 1e4, "m/s", "a speed of at most 10 km/s"),
        b(-1e4, 1e4, "m/s²", "an acceleration of at most 1 000 g"),
        b(-1e5, 1e5, "m", "a baro bias within 100 km"),
    ];
    /// Variances of the state [h, v, a, b] (P(0), the fusion's initial and reset variances).
    pub const STATE_VARIANCE: [Bound; 4] = [
        b(1e-6, 1e6, "m²", "a standard deviation from 1 mm to 1 km"),
        b(
            1e-6,
            1e6,
            "(m/s)²",
            "a standard deviation from 1 mm/s to 1 km/s",
        ),
        b(
            1e-6,
            1e6,
            "(m/s²)²",
            "a standard deviation from 0.001 to 1 000 m/s²",
        ),
        b(1e-6, 1e6, "m²", "a standard deviation from 1 mm to 1 km"),
    ];
    /// An innovation gate (standard deviations).
    pub const GATE_SIGMA: Bound = b(
        0.5,
        1000.0,
        "σ",
        "a gate below half a standard deviation rejects most good measurements",
    );
    /// A fault's start and end (s).
    pub const FAULT_TIME: Bound = b(-MONTH, MONTH, "s", "within 30 days of the start");
    /// A fault's step or ramp size (m, or m/s² on the accelerometer).
    pub const FAULT_MAGNITUDE: Bound = b(-1e6, 1e6, "m or m/s²", "at most 1 000 km");
    /// The factor on a receiver's reported variance.
    pub const ACCURACY_SCALE: Bound = b(
        1e-9,
        1e9,
        "",
        "a factor on the square of a reported accuracy, within the noise fit's range",
    );
    /// The factor on a measured variance (the rangefinder's σ̂² under the range reference).
    pub const VARIANCE_SCALE: Bound = b(1e-9, 1e9, "", "a factor on a measured variance");
    /// The fusion's re-initialisation time (s); a huge value turns resets off.
    pub const RESET_AFTER: Bound = b(
        1e-3,
        1e9,
        "s",
        "from 1 ms to about 30 years, which turns resets off",
    );
    /// Windows and gaps of the fusion (s).
    pub const WINDOW: Bound = b(1e-3, MONTH, "s", "from 1 ms to 30 days");
    /// A baro ground-effect dead zone: ArduPilot's `EK3_GND_EFF_DZ` range.
    pub const DEAD_ZONE: Bound = b(0.0, 10.0, "m", "from 0 (off) to 10 m");
    /// A temperature (K).
    pub const TEMPERATURE: Bound = b(
        crate::atmosphere::T11,
        400.0,
        "K",
        "from −56.5 °C, the tropopause's temperature, where the lapse-rate law of eq. 10 ends, \
         to 127 °C, beyond any sensor die",
    );
    /// The accelerometer's averaging rate (Hz).
    pub const RATE: Bound = b(1e-3, 1e5, "Hz", "from one sample per 1 000 s to 100 kHz");
    /// The largest credible vertical acceleration (m/s²).
    pub const ACCEL_LIMIT: Bound = b(1e-3, 1e4, "m/s²", "at most 1 000 g");
    /// The most objective evaluations of the noise fit.
    pub const MAX_FIT_EVALUATIONS: usize = 1_000_000;

    // The ranges the noise fit ([`crate::fusion::fit_noise`]) searches. They are narrower than
    // the ranges a value may be given in (above, which only keep the arithmetic sound): each
    // says what a real sensor on a real airframe can be, so a fitted value is never degenerate.
    // A fit that ends within a few % of one of these ends says so.

    /// Fit range of `fusion.gpsAccuracyScale` k in `R = k·vAcc²`: vAcc is the receiver's
    /// reported 1σ, and the real error is taken to be 0.5 to 5 times it, so k = 0.5² … 5².
    /// PX4 EKF2 uses 1.5σ (k = 2.25, `gps_control.cpp`); a receiver that overstates its
    /// accuracy fivefold, or understates it twofold, is beyond what the receivers' own
    /// statistics allow.
    pub const FIT_GPS_ACCURACY_SCALE: Bound = b(
        0.25,
        25.0,
        "",
        "the real error from 0.5 to 5 times the reported 1σ",
    );
    /// Fit range of `filter.gpsVar` (m², a receiver that reports no accuracy): σ from 0.01 m to
    /// 15 m, PX4 `EKF2_GPS_P_NOISE`'s range 0.01–10 m with EKF2's vertical factor 1.5
    /// (ArduPilot `EK3_POSNE_M_NSE` is 0.1–10 m).
    pub const FIT_GPS_VAR: Bound = b(1e-4, 225.0, "m²", "σ from 0.01 m (RTK) to 15 m");
    /// Fit range of `filter.baroVar` (m²): σ from 0.01 m to 15 m, PX4 `EKF2_BARO_NOISE`'s
    /// range (default 3.5 m; ArduPilot `EK3_ALT_M_NSE` is 0.1–10 m, default 2 m on copters).
    pub const FIT_BARO_VAR: Bound = b(1e-4, 225.0, "m²", "σ from 0.01 m to 15 m");
    /// Fit range of `filter.accelVar` ((m/s²)², per raw sample, vibration included when the
    /// log's noise is used): σ from 0.01 m/s², PX4 `EKF2_ACC_NOISE`'s minimum and the white
    /// noise of a MEMS IMU at its sample rate (ICM-20602: 100 µg/√Hz over ~1 kHz ≈ 0.03 m/s²),
    /// to 30 m/s², ArduPilot's limit of acceptable vibration (its "Measuring Vibration" page:
    /// `VIBE` levels below 30 m/s² are normally acceptable, above it may have problems).
    pub const FIT_ACCEL_VAR: Bound = b(1e-4, 900.0, "(m/s²)²", "σ from 0.01 to 30 m/s²");
    /// Fit range of `filter.jerkPsd` q (m²/s⁵): the vertical acceleration's random walk grows
    /// by √q in one second, from 0.01 m/s² (a vehicle at rest; below an IMU's own noise) to
    /// 100 m/s² (10 g in one second, an aerobatic plane's pull-up).
    pub const FIT_JERK_PSD: Bound = b(1e-4, 1e4, "m²/s⁵", "√q from 0.01 to 100 m/s² in 1 s");
    /// Fit range of `filter.biasWalkPsd` (m²/s, `biasTau` null): the baro bias's random walk
    /// density from 0.001 to 1 m/s/√Hz squared; PX4 EKF2's `baro_bias_nsd` is 0.13 m/s/√Hz
    /// (`EKF/common.h`, a constant). 1 m/s/√Hz drifts 60 m (1σ) in an hour, 0.001 m/s/√Hz 6 cm.
    pub const FIT_BIAS_WALK_PSD: Bound = b(
        1e-6,
        1.0,
        "m²/s",
        "a drift from 6 cm to 60 m (1σ) in an hour",
    );
    /// Fit range of `filter.biasVar` (m², the Gauss–Markov bias with `biasTau`): σ_b from
    /// 0.1 m to 100 m, the baro-versus-GPS offset a day's weather and a sensor's temperature
    /// drift can make once the take-off plane has removed the weather at take-off.
    pub const FIT_BIAS_VAR: Bound = b(1e-2, 1e4, "m²", "σ from 0.1 m to 100 m");

    /// Checks the noise variances `{prefix}.gpsVar[0]`, `gpsVar[1]`, `baroVar` and `accelVar`,
    /// in that order: the true ones (`sensors`) and the filter's assumed ones (`filter`).
    pub fn noise(prefix: &str, gps_var: [f64; 2], baro_var: f64, accel_var: f64) -> Result<()> {
        for (i, v) in gps_var.iter().enumerate() {
            VARIANCE_M2.check(&format!("{prefix}.gpsVar[{i}]"), *v)?;
        }
        VARIANCE_M2.check(&format!("{prefix}.baroVar"), baro_var)?;
        VARIANCE_ACCEL.check(&format!("{prefix}.accelVar"), accel_var)?;
        Ok(())
    }

    /// Checks the bias fields `{prefix}.biasVar`, `biasTau` (`None`: a random walk) and
    /// `biasWalkPsd`: the ones the chosen process uses.
    pub fn bias(prefix: &str, variance: f64, tau: Option<f64>, walk_psd: f64) -> Result<()> {
        match tau {
            Some(tau) => {
                VARIANCE_M2.check(&format!("{prefix}.biasVar"), variance)?;
                BIAS_TAU.check(&format!("{prefix}.biasTau"), tau)?;
            }
            None => {
                WALK_PSD.check(&format!("{prefix}.biasWalkPsd"), walk_psd)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_duration_is_refused_not_an_overflow() {
        // Found by the fuzzer: duration/dt beyond usize::MAX overflowed `samples() + 1`.
        let p = Params::from_json(r#"{"scenario": {"duration": 1e60}}"#).unwrap();
        assert_eq!(p.samples(), usize::MAX);
        let msg = p.validate().unwrap_err().to_string();
        assert!(msg.contains("scenario.duration"), "{msg}");
    }

    #[test]
    fn defaults_are_the_papers_values() {
        let p = Params::default();
        assert_eq!(p.samples(), 2001);
        assert_eq!(p.sensors.gps_var, [100.0, 100.0]);
        assert_eq!(p.sensors.baro_var, 255.0);
        assert_eq!(p.sensors.accel_var, 0.01);
        assert_eq!(p.sensors.bias_var, 25.0);
        assert_eq!(p.filter.p0, [10.0; 4]);
        assert_eq!(p.filter.x0, [2001.0, 1.0, 0.01, 0.0]);
        assert_eq!(p.filter.gate_sigma, None);
        p.validate().unwrap();
    }

    #[test]
    fn json_round_trips_and_uses_the_issue_shape() {
        let p = Params::default();
        let text = p.to_json();
        assert!(
            text.contains("\"gpsVar\"")
                && text.contains("\"jerkPsd\"")
                && text.contains("\"gateSigma\": null")
        );
        assert_eq!(Params::from_json(&text).unwrap(), p);
        assert_eq!(Params::from_json("{}").unwrap(), p);
    }

    #[test]
    fn unknown_fields_are_named() {
        let e = Params::from_json(r#"{"sensors": {"gpsVariance": [1, 2]}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gpsVariance"), "{e}");
        let e = Params::from_json(r#"{"fusion": {"gateSigmas": 3}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gateSigmas"), "{e}");
        let p = Params::from_json(r#"{"fusion": {"resetAfter": 2}}"#).unwrap();
        assert_eq!(p.fusion.reset_after, 2.0);
        assert_eq!(p.fusion.gate_sigma, Some(5.0));
        let e = Params::from_json(r#"{"scenery": {}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("scenery"), "{e}");
    }

    #[test]
    fn invalid_values_name_their_field() {
        let cases = [
            (r#"{"scenario": {"dt": 0}}"#, "scenario.dt"),
            (r#"{"scenario": {"dt": -0.1}}"#, "scenario.dt"),
            (r#"{"sensors": {"gpsVar": [100, -1]}}"#, "sensors.gpsVar[1]"),
            (r#"{"filter": {"baroVar": 0}}"#, "filter.baroVar"),
            (r#"{"filter": {"p0": [10, 10, 0, 10]}}"#, "filter.p0[2]"),
            (r#"{"filter": {"biasTau": 0}}"#, "filter.biasTau"),
            (r#"{"filter": {"gateSigma": -3}}"#, "filter.gateSigma"),
            (r#"{"fusion": {"accelRate": 0}}"#, "fusion.accelRate"),
            (
                r#"{"fusion": {"initVar": [1, 1, -1, 1]}}"#,
                "fusion.initVar[2]",
            ),
            (r#"{"fusion": {"gateSigma": 0}}"#, "fusion.gateSigma"),
            (
                r#"{"scenario": {"duration": 1e9, "dt": 0.001}}"#,
                "scenario.duration",
            ),
        ];
        for (json, name) in cases {
            let e = Params::from_json(json)
                .unwrap()
                .validate()
                .unwrap_err()
                .to_string();
            assert!(e.contains(name), "{json}: {e}");
        }
    }

    #[test]
    fn null_bias_tau_selects_random_walk() {
        let p = Params::from_json(r#"{"filter": {"biasTau": null}}"#).unwrap();
        assert_eq!(p.filter.bias_tau, None);
        assert!(matches!(
            p.process_model().unwrap().bias,
            BiasProcess::RandomWalk { .. }
        ));
    }
}
