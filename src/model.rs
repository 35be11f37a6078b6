//! The paper's altitude model (eqs. 24–26, `docs/METHOD.md` §5): the four states, their process
//! model and the observation rows, which the one estimator ([`crate::estimator`]) runs.
//!
//! State `x = [h, v, a, b]ᵀ`: altitude h (m), vertical velocity v (m/s, up positive), vertical
//! acceleration a (m/s²) and barometer bias b (m). With step T (s):
//!
//! ```text
//! h ← h + T·v + T²/2·a      v ← v + T·a      a ← a + w_a      b ← φ_b·b + w_b
//! ```
//!
//! * `w_a` comes from continuous white jerk of spectral density q (m²/s⁵), so the [h, v, a] block
//!   of Q is `q·[[T⁵/20, T⁴/8, T³/6], [T⁴/8, T³/3, T²/2], [T³/6, T²/2, T]]`.
//! * The bias is a first-order Gauss–Markov process with steady-state variance σ_b² (m²) and
//!   correlation time τ_b (s): `φ_b = exp(−T/τ_b)`, process variance `σ_b²·(1 − φ_b²)`; or a
//!   random walk (`τ_b = ∞`) with variance growth q_b (m²/s): `φ_b = 1`, process variance `q_b·T`.
//!
//! Observation rows (eqs. 16–17 and 23): GPS (and a rangefinder height) `[1, 0, 0, 0]`, barometer `[1 + λ̂, 0, 0, 1]` with
//! the assumed scale-factor error λ̂, accelerometer `[0, 0, 1, 0]`, air-data climb rate
//! `[0, 1, 0, 0]`. Each measurement is fused as a scalar update at its own time.

use crate::error::{check_positive, Result};
use crate::estimator::{Mat, Vector};
use serde::{Deserialize, Serialize};

/// Number of states.
pub const NX: usize = 4;
/// 4×4 matrix.
pub type Mat4 = Mat<NX>;
/// State vector [h, v, a, b].
pub type State = Vector<NX>;

/// The barometer bias process.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BiasProcess {
    /// First-order Gauss–Markov: steady-state variance (m²) and correlation time (s).
    GaussMarkov {
        /// Steady-state variance σ_b² (m²).
        variance: f64,
        /// Correlation time τ_b (s).
        tau: f64,
    },
    /// Random walk with variance growth `psd` (m²/s).
    RandomWalk {
        /// Variance growth q_b (m²/s).
        psd: f64,
    },
}

impl BiasProcess {
    /// Builds the process from the JSON fields `biasVar`, `biasTau` (None = random walk) and
    /// `biasWalkPsd`; `prefix` names the section in errors.
    pub fn from_fields(
        prefix: &str,
        variance: f64,
        tau: Option<f64>,
        walk_psd: f64,
    ) -> Result<Self> {
        match tau {
            Some(tau) => Ok(BiasProcess::GaussMarkov {
                variance: check_positive(&format!("{prefix}.biasVar"), variance)?,
                tau: check_positive(&format!("{prefix}.biasTau"), tau)?,
            }),
            None => Ok(BiasProcess::RandomWalk {
                psd: check_positive(&format!("{prefix}.biasWalkPsd"), walk_psd)?,
            }),
        }
    }

    /// Transition factor φ_b and process-noise variance over a step of `dt` seconds.
    pub fn discrete(&self, dt: f64) -> (f64, f64) {
        match *self {
            BiasProcess::GaussMarkov { variance, tau } => {
                let phi = (-dt / tau).exp();
                // 1 − φ² computed without cancellation for small dt/τ.
                (phi, variance * -(-2.0 * dt / tau).exp_m1())
            }
            BiasProcess::RandomWalk { psd } => (1.0, psd * dt),
        }
    }
}

/// The process model: white-jerk kinematics plus the bias process.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessModel {
    /// Jerk spectral density q_a (m²/s⁵).
    pub jerk_psd: f64,
    /// Barometer bias process.
    pub bias: BiasProcess,
}

impl ProcessModel {
    /// Transition matrix F for a step of `dt` seconds.
    pub fn f(&self, dt: f64) -> Mat4 {
        let (phi, _) = self.bias.discrete(dt);
        #[rustfmt::skip]
        let f = Mat4::new(
            1.0, dt,  0.5 * dt * dt, 0.0,
            0.0, 1.0, dt,            0.0,
            0.0, 0.0, 1.0,           0.0,
            0.0, 0.0, 0.0,           phi,
        );
        f
    }

    /// Process-noise covariance Q for a step of `dt` seconds.
    pub fn q(&self, dt: f64) -> Mat4 {
        let q = self.jerk_psd;
        let (t2, t3) = (dt * dt, dt * dt * dt);
        let (t4, t5) = (t3 * dt, t3 * t2);
        let (_, qb) = self.bias.discrete(dt);
        #[rustfmt::skip]
        let m = Mat4::new(
            q * t5 / 20.0, q * t4 / 8.0, q * t3 / 6.0, 0.0,
            q * t4 / 8.0,  q * t3 / 3.0, q * t2 / 2.0, 0.0,
            q * t3 / 6.0,  q * t2 / 2.0, q * dt,       0.0,
            0.0,           0.0,          0.0,          qb,
        );
        m
    }
}

/// The kinds of measurement the filter fuses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum SensorKind {
    /// A GPS altitude, `h + ω` (eq. 16).
    Gps,
    /// A barometric altitude, `(1 + λ)h + b + ω₂` (eq. 17).
    Baro,
    /// A vertical acceleration, `a + ω₃`.
    Accel,
    /// An air-data climb rate (eq. 23), `v + ω`.
    Climb,
    /// A rangefinder height over flat ground at the take-off plane (`--height-ref range`),
    /// `h + ω`: the GPS row, a sensor of its own in the reports.
    Range,
}

/// One scalar measurement: what it is, its value and its noise variance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Which kind of sensor produced it (sets the observation row).
    pub kind: SensorKind,
    /// The measured value (m, m/s² or m/s).
    pub z: f64,
    /// Its noise variance (unit²).
    pub r: f64,
}

/// Observation row h for a sensor kind; `baro_scale` is the assumed λ̂.
pub fn observation_row(kind: SensorKind, baro_scale: f64) -> State {
    match kind {
        SensorKind::Gps | SensorKind::Range => State::new(1.0, 0.0, 0.0, 0.0),
        SensorKind::Baro => State::new(1.0 + baro_scale, 0.0, 0.0, 1.0),
        SensorKind::Accel => State::new(0.0, 0.0, 1.0, 0.0),
        SensorKind::Climb => State::new(0.0, 1.0, 0.0, 0.0),
    }
}

/// [`observation_row`] as its (at most two) non-zero entries: `h = c·e_a + d·e_b`.
pub(crate) fn sparse_row(kind: SensorKind, baro_scale: f64) -> [(usize, f64); 2] {
    match kind {
        SensorKind::Gps | SensorKind::Range => [(0, 1.0), (0, 0.0)],
        SensorKind::Baro => [(0, 1.0 + baro_scale), (3, 1.0)],
        SensorKind::Accel => [(2, 1.0), (2, 0.0)],
        SensorKind::Climb => [(1, 1.0), (1, 0.0)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn model() -> ProcessModel {
        ProcessModel {
            jerk_psd: 1e-4,
            bias: BiasProcess::GaussMarkov {
                variance: 25.0,
                tau: 60.0,
            },
        }
    }

    #[test]
    fn f_composes_over_steps() {
        // Kinematics: two steps of T equal one step of 2T (the bias part too: φ(T)² = φ(2T)).
        let m = model();
        assert_relative_eq!(m.f(0.1) * m.f(0.1), m.f(0.2), max_relative = 1e-12);
    }

    #[test]
    fn q_composes_over_steps() {
        // Continuous-time discretisation: Q(2T) = F(T) Q(T) F(T)ᵀ + Q(T).
        let m = model();
        let (f, q) = (m.f(0.5), m.q(0.5));
        assert_relative_eq!(f * q * f.transpose() + q, m.q(1.0), max_relative = 1e-10);
    }

    #[test]
    fn gauss_markov_keeps_steady_state_variance() {
        let b = BiasProcess::GaussMarkov {
            variance: 25.0,
            tau: 60.0,
        };
        let (phi, q) = b.discrete(0.1);
        assert_relative_eq!(phi * phi * 25.0 + q, 25.0, max_relative = 1e-12);
        let rw = BiasProcess::RandomWalk { psd: 2.0 };
        assert_eq!(rw.discrete(0.5), (1.0, 1.0));
        assert!(BiasProcess::from_fields("filter", 25.0, Some(0.0), 1.0).is_err());
        assert!(BiasProcess::from_fields("filter", -1.0, Some(60.0), 1.0).is_err());
        assert!(BiasProcess::from_fields("filter", -1.0, None, 1.0).is_ok());
    }

    #[test]
    fn baro_row_carries_scale_and_bias() {
        assert_eq!(
            observation_row(SensorKind::Baro, 0.02),
            State::new(1.02, 0.0, 0.0, 1.0)
        );
    }
}
