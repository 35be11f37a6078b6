//! The paper's altitude estimator (eqs. 24–26, `SPEC.md` §5): a four-state linear Kalman filter.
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
//! Observation rows (eqs. 16–17 and 23): GPS `[1, 0, 0, 0]`, barometer `[1 + λ̂, 0, 0, 1]` with
//! the assumed scale-factor error λ̂, accelerometer `[0, 0, 1, 0]`, air-data climb rate
//! `[0, 1, 0, 0]`. Each measurement is fused as a scalar update at its own time.

use crate::error::{check_finite, check_positive, Error, Result};
use crate::kalman::{Estimate, Innovation, Mat, Vector};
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

/// `P ← F P Fᵀ + Q`, `x ← F x` for this model's F (kinematic block upper-triangular with the
/// pattern [[1, T, T²/2], [0, 1, T], [0, 0, 1]], bias factor φ), as row then column operations
/// instead of two 4×4 products. The result equals [`Estimate::predict`] with [`ProcessModel::f`]
/// to rounding (tested).
pub fn predict_structured(est: &mut Estimate<NX>, dt: f64, phi: f64, q: &Mat4) -> Result<()> {
    let h2 = 0.5 * dt * dt;
    let x = &mut est.x;
    x[0] += dt * x[1] + h2 * x[2];
    x[1] += dt * x[2];
    x[3] *= phi;
    let p = &mut est.p;
    // M = F·P: rows.
    for j in 0..NX {
        p[(0, j)] += dt * p[(1, j)] + h2 * p[(2, j)];
        p[(1, j)] += dt * p[(2, j)];
        p[(3, j)] *= phi;
    }
    // M·Fᵀ: columns.
    for i in 0..NX {
        p[(i, 0)] += dt * p[(i, 1)] + h2 * p[(i, 2)];
        p[(i, 1)] += dt * p[(i, 2)];
        p[(i, 3)] *= phi;
    }
    *p += q;
    crate::kalman::symmetrize(p);
    if crate::kalman::all_finite(&est.x, &est.p) {
        Ok(())
    } else {
        Err(Error::NonFinite("the predicted state".into()))
    }
}

/// The square-root-free Cholesky factorisation `P = L D Lᵀ` (L unit lower-triangular, D
/// diagonal) of a symmetric positive definite 4×4 matrix, with D's reciprocals kept so that
/// every solve multiplies instead of divides. No square roots and four divisions per
/// factorisation: in WebAssembly the chain of `sqrt` and `div` of the `L Lᵀ` form was the
/// smoother's and the NEES's largest single cost.
#[derive(Debug, Clone, Copy)]
pub struct Cholesky {
    /// L below the diagonal (its unit diagonal is not stored).
    l: Mat4,
    d: [f64; NX],
    inv_d: [f64; NX],
}

impl Cholesky {
    /// Factorises `p` (only its lower triangle is read); None when it is not positive definite
    /// (or not finite).
    pub fn new(p: &Mat4) -> Option<Self> {
        let mut l = Mat4::zeros();
        let mut d = [0.0; NX];
        let mut inv_d = [0.0; NX];
        for j in 0..NX {
            // (L D) of row j, the products every entry of column j needs.
            let mut ld = [0.0; NX];
            let mut dj = p[(j, j)];
            for k in 0..j {
                ld[k] = l[(j, k)] * d[k];
                dj -= ld[k] * l[(j, k)];
            }
            if !(dj > 0.0 && dj.is_finite()) {
                return None;
            }
            d[j] = dj;
            inv_d[j] = 1.0 / dj;
            for i in (j + 1)..NX {
                let mut v = p[(i, j)];
                for k in 0..j {
                    v -= l[(i, k)] * ld[k];
                }
                l[(i, j)] = v * inv_d[j];
            }
        }
        Some(Cholesky { l, d, inv_d })
    }

    /// The usual lower-triangular factor `L √D` of `P = (L √D)(L √D)ᵀ`.
    pub fn lower(&self) -> Mat4 {
        Mat4::from_fn(|i, j| match i.cmp(&j) {
            std::cmp::Ordering::Greater => self.l[(i, j)] * self.d[j].sqrt(),
            std::cmp::Ordering::Equal => self.d[j].sqrt(),
            std::cmp::Ordering::Less => 0.0,
        })
    }

    /// `L⁻¹ b` (forward substitution, unit diagonal).
    fn forward(&self, b: &State) -> [f64; NX] {
        let l = &self.l;
        let mut y = [0.0; NX];
        for i in 0..NX {
            let mut v = b[i];
            for k in 0..i {
                v -= l[(i, k)] * y[k];
            }
            y[i] = v;
        }
        y
    }

    /// `P⁻¹ b`: forward substitution, D⁻¹, then back substitution with Lᵀ.
    pub fn solve(&self, b: &State) -> State {
        let l = &self.l;
        let y = self.forward(b);
        let mut x = State::zeros();
        for i in (0..NX).rev() {
            let mut v = y[i] * self.inv_d[i];
            for k in (i + 1)..NX {
                v -= l[(k, i)] * x[k];
            }
            x[i] = v;
        }
        x
    }

    /// `eᵀ P⁻¹ e = Σ yᵢ² / dᵢ` with `y = L⁻¹ e`, one forward substitution.
    pub fn quadratic_form_inv(&self, e: &State) -> f64 {
        let y = self.forward(e);
        (0..NX).map(|i| y[i] * y[i] * self.inv_d[i]).sum()
    }
}

/// One backward step of the Rauch–Tung–Striebel smoother for this model's F (see
/// [`predict_structured`]): from the posterior `post` at epoch k, the prediction `prior` into
/// epoch k+1 over `dt` (bias factor `phi`) and the smoothed estimate `next` at k+1, returns the
/// smoothed estimate at k:
///
/// `C = P F' (P⁻)⁻¹`, `x̂ˢ = x̂ + C (x̂ˢ₊ − x̂⁻)`, `Pˢ = P + C (Pˢ₊ − P⁻) C'`.
///
/// Written out for 4×4: `F P` by row operations (F's fixed pattern), `C'` by a Cholesky
/// factorisation of the symmetric P⁻ and two triangular solves, and only the upper triangle of
/// the symmetric `Pˢ`. The result equals [`crate::kalman::rts_smooth`] to rounding (tested).
pub fn smooth_step(
    post: &Estimate<NX>,
    prior: &Estimate<NX>,
    next: &Estimate<NX>,
    dt: f64,
    phi: f64,
) -> Result<Estimate<NX>> {
    let h2 = 0.5 * dt * dt;
    // A = F·P (rows 0, 1 and 3 change; row 2 is F's identity row).
    let mut a = post.p;
    for j in 0..NX {
        a[(0, j)] += dt * a[(1, j)] + h2 * a[(2, j)];
        a[(1, j)] += dt * a[(2, j)];
        a[(3, j)] *= phi;
    }
    let l = Cholesky::new(&prior.p).ok_or_else(|| {
        Error::NotPositiveDefinite("the predicted covariance in smoothing".into())
    })?;
    // Cᵀ = (P⁻)⁻¹ F P (P and P⁻ are symmetric), solved column by column: c[(i, j)] = Cᵀ[(j, i)].
    let mut c = Mat4::zeros();
    for col in 0..NX {
        c.set_row(col, &l.solve(&a.column(col).into_owned()).transpose());
    }
    let x = post.x + c * (next.x - prior.x);
    // Pˢ = P + C D Cᵀ with D = Pˢ₊ − P⁻ symmetric: E = C D, then the upper triangle of E Cᵀ.
    let e = c * (next.p - prior.p);
    let mut p = post.p;
    for i in 0..NX {
        for j in i..NX {
            let mut v = 0.0;
            for k in 0..NX {
                v += e[(i, k)] * c[(j, k)];
            }
            let v = post.p[(i, j)] + v;
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
    }
    if crate::kalman::all_finite(&x, &p) {
        Ok(Estimate { x, p })
    } else {
        Err(Error::NonFinite("the smoothed state".into()))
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
        SensorKind::Gps => State::new(1.0, 0.0, 0.0, 0.0),
        SensorKind::Baro => State::new(1.0 + baro_scale, 0.0, 0.0, 1.0),
        SensorKind::Accel => State::new(0.0, 0.0, 1.0, 0.0),
        SensorKind::Climb => State::new(0.0, 1.0, 0.0, 0.0),
    }
}

/// [`observation_row`] as its (at most two) non-zero entries: `h = c·e_a + d·e_b`.
fn sparse_row(kind: SensorKind, baro_scale: f64) -> [(usize, f64); 2] {
    match kind {
        SensorKind::Gps => [(0, 1.0), (0, 0.0)],
        SensorKind::Baro => [(0, 1.0 + baro_scale), (3, 1.0)],
        SensorKind::Accel => [(2, 1.0), (2, 0.0)],
        SensorKind::Climb => [(1, 1.0), (1, 0.0)],
    }
}

/// [`Estimate::update`] for an observation row with at most two non-zero entries
/// `[(a, c), (b, d)]`: the same checks, gate and Joseph-form covariance, with `P h` reduced to
/// the two columns that h selects and the symmetric result computed once per pair of entries.
/// Equal to the general update to rounding (tested).
pub fn update_sparse(
    est: &mut Estimate<NX>,
    z: f64,
    [(a, c), (b, d)]: [(usize, f64); 2],
    r: f64,
    gate: Option<f64>,
) -> Result<Innovation> {
    crate::kalman::check_measurement(z, r)?;
    let p = &est.p;
    let ph = State::from_fn(|i, _| c * p[(i, a)] + d * p[(i, b)]);
    let s = c * ph[a] + d * ph[b] + r;
    let y = z - (c * est.x[a] + d * est.x[b]);
    let inn = crate::kalman::screen(y, s, gate)?;
    if !inn.accepted {
        return Ok(inn);
    }
    // One division: the gain is the reciprocal of s times Ph.
    let k = ph * (1.0 / s);
    est.x += k * y;
    // The Joseph form (I − khᵀ)P(I − khᵀ)ᵀ + k r kᵀ expanded for a symmetric P, with hᵀPh + r = s:
    // P⁺ = P − k(Ph)ᵀ − (Ph)kᵀ + s·kkᵀ, evaluated on the upper triangle and mirrored, so P⁺ is
    // symmetric by construction (no simplification to P − k(Ph)ᵀ, which loses symmetry and
    // definiteness under rounding).
    let p = &mut est.p;
    for i in 0..NX {
        for j in i..NX {
            let v = p[(i, j)] - k[i] * ph[j] - ph[i] * k[j] + s * k[i] * k[j];
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
    }
    if crate::kalman::all_finite(&est.x, &est.p) {
        Ok(inn)
    } else {
        Err(Error::NonFinite("the updated state".into()))
    }
}

/// The running altitude filter: predicts to each measurement time, fuses scalar updates.
#[derive(Debug, Clone)]
pub struct AltitudeFilter {
    model: ProcessModel,
    baro_scale: f64,
    gate: Option<f64>,
    est: Estimate<NX>,
    t: Option<f64>,
    cache: StepCache,
}

/// The transition of the last time step (the bias factor φ and Q), reused while the steps agree
/// to 1e-9 relative: uniform sampling gives steps that differ only in their last bits
/// (k·T − (k−1)·T), and they share one model. The filter and the smoother each keep one, so
/// both see the same φ for the same sequence of steps.
#[derive(Debug, Clone, Copy, Default)]
pub struct StepCache(Option<(f64, f64, Mat4)>);

impl StepCache {
    /// `(φ, Q)` for a step of `dt` seconds under `model`.
    pub fn get(&mut self, model: &ProcessModel, dt: f64) -> (f64, &Mat4) {
        if !matches!(self.0, Some((cdt, _, _)) if (dt - cdt).abs() <= 1e-9 * cdt) {
            self.0 = None;
        }
        let (_, phi, q) = self
            .0
            .get_or_insert_with(|| (dt, model.bias.discrete(dt).0, model.q(dt)));
        (*phi, q)
    }
}

impl AltitudeFilter {
    /// A filter starting from `x0`, `p0` (P(0), symmetric positive definite), with the assumed
    /// baro scale error `baro_scale` (λ̂) and an optional innovation gate in standard deviations.
    pub fn new(
        model: ProcessModel,
        x0: State,
        p0: Mat4,
        baro_scale: f64,
        gate: Option<f64>,
    ) -> Result<Self> {
        check_positive("filter.jerkPsd", model.jerk_psd)?;
        check_finite("filter.baroScale", baro_scale)?;
        if baro_scale <= -1.0 {
            return Err(Error::param(
                "filter.baroScale",
                baro_scale,
                "must be greater than −1",
            ));
        }
        if let Some(g) = gate {
            check_positive("filter.gateSigma", g)?;
        }
        Ok(AltitudeFilter {
            model,
            baro_scale,
            gate,
            est: Estimate::new(x0, p0)?,
            t: None,
            cache: StepCache::default(),
        })
    }

    /// The process model.
    pub fn model(&self) -> &ProcessModel {
        &self.model
    }

    /// The current estimate.
    pub fn estimate(&self) -> &Estimate<NX> {
        &self.est
    }

    /// The time of the current estimate, None before the first epoch.
    pub fn time(&self) -> Option<f64> {
        self.t
    }

    /// Replaces the current estimate (used to reset the filter after a sustained rejection).
    pub fn reset(&mut self, est: Estimate<NX>) {
        self.est = est;
    }

    /// Moves the estimate to time `t` (s): no prediction at the first epoch, otherwise one
    /// prediction over `t − t_prev`. Returns the time step used (0 at the first epoch).
    /// Time going backwards is an error.
    pub fn advance(&mut self, t: f64) -> Result<f64> {
        check_finite("time", t)?;
        let dt = match self.t {
            None => 0.0,
            Some(prev) => t - prev,
        };
        if dt < 0.0 {
            return Err(Error::param(
                "time",
                t,
                format!("goes backwards (previous {})", self.t.unwrap_or(0.0)),
            ));
        }
        if dt > 0.0 {
            let (phi, q) = self.cache.get(&self.model, dt);
            predict_structured(&mut self.est, dt, phi, q)?;
        }
        self.t = Some(t);
        Ok(dt)
    }

    /// Fuses one scalar measurement at the current time.
    pub fn fuse(&mut self, m: &Measurement) -> Result<Innovation> {
        self.fuse_gated(m, self.gate)
    }

    /// Fuses one measurement with an explicit gate, overriding the filter's own.
    pub fn fuse_gated(&mut self, m: &Measurement, gate: Option<f64>) -> Result<Innovation> {
        let row = sparse_row(m.kind, self.baro_scale);
        update_sparse(&mut self.est, m.z, row, m.r, gate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A symmetric positive-definite covariance with every correlation non-zero.
    fn covariance() -> Mat4 {
        #[rustfmt::skip]
        let p = Mat4::new(
            9.0, 1.0, 0.2, 0.5,
            1.0, 4.0, 0.3, -0.1,
            0.2, 0.3, 1.0, 0.05,
            0.5, -0.1, 0.05, 16.0,
        );
        p
    }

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
    fn advance_predicts_and_refuses_time_reversal() {
        let p0 = Mat4::identity() * 10.0;
        let mut f =
            AltitudeFilter::new(model(), State::new(0.0, 1.0, 0.0, 0.0), p0, 0.0, None).unwrap();
        assert_eq!(f.advance(5.0).unwrap(), 0.0);
        assert_eq!(f.estimate().x[0], 0.0);
        assert_relative_eq!(f.advance(7.0).unwrap(), 2.0);
        assert_relative_eq!(f.estimate().x[0], 2.0);
        assert!(f.advance(6.0).is_err());
    }

    #[test]
    fn structured_predict_equals_the_general_one() {
        let m = model();
        let p = covariance();
        let x = State::new(100.0, -2.0, 0.3, 4.0);
        for dt in [1e-3, 0.1, 2.5] {
            let mut general = Estimate::new(x, p).unwrap();
            general.predict(&m.f(dt), &m.q(dt)).unwrap();
            let mut fast = Estimate::new(x, p).unwrap();
            predict_structured(&mut fast, dt, m.f(dt)[(3, 3)], &m.q(dt)).unwrap();
            assert_relative_eq!(fast.x, general.x, max_relative = 1e-13);
            assert_relative_eq!(fast.p, general.p, max_relative = 1e-12, epsilon = 1e-12);
        }
    }

    #[test]
    fn sparse_update_equals_the_general_one_for_every_sensor() {
        let p = covariance();
        let x = State::new(100.0, -2.0, 0.3, 4.0);
        for kind in [
            SensorKind::Gps,
            SensorKind::Baro,
            SensorKind::Accel,
            SensorKind::Climb,
        ] {
            for gate in [None, Some(3.0), Some(0.01)] {
                let mut general = Estimate::new(x, p).unwrap();
                let gi = general
                    .update(97.5, &observation_row(kind, 0.02), 2.0, gate)
                    .unwrap();
                let mut sparse = Estimate::new(x, p).unwrap();
                let si =
                    update_sparse(&mut sparse, 97.5, sparse_row(kind, 0.02), 2.0, gate).unwrap();
                assert_eq!(si.accepted, gi.accepted, "{kind:?} {gate:?}");
                assert_relative_eq!(si.nis, gi.nis, max_relative = 1e-14);
                assert_relative_eq!(sparse.x, general.x, max_relative = 1e-14);
                assert_relative_eq!(sparse.p, general.p, max_relative = 1e-13, epsilon = 1e-13);
            }
        }
        let mut e = Estimate::new(x, p).unwrap();
        assert!(update_sparse(
            &mut e,
            f64::NAN,
            sparse_row(SensorKind::Gps, 0.0),
            1.0,
            None
        )
        .is_err());
        assert!(update_sparse(&mut e, 1.0, sparse_row(SensorKind::Gps, 0.0), 0.0, None).is_err());
    }

    #[test]
    fn cholesky_solve_and_quadratic_form_match_nalgebra() {
        let p = covariance();
        let c = Cholesky::new(&p).unwrap();
        let l = c.lower();
        assert_relative_eq!(l * l.transpose(), p, max_relative = 1e-14);
        assert_relative_eq!(
            l,
            nalgebra::Cholesky::new(p).unwrap().l(),
            max_relative = 1e-14
        );
        let e = State::new(1.0, -2.0, 0.5, 3.0);
        let inv = p.try_inverse().unwrap();
        let direct = e.dot(&(inv * e));
        assert_relative_eq!(c.quadratic_form_inv(&e), direct, max_relative = 1e-13);
        assert_relative_eq!(c.solve(&e), inv * e, max_relative = 1e-12);
        let mut singular = p;
        singular[(3, 3)] = 0.0;
        singular[(0, 3)] = 0.0;
        singular[(3, 0)] = 0.0;
        singular[(1, 3)] = 0.0;
        singular[(3, 1)] = 0.0;
        singular[(2, 3)] = 0.0;
        singular[(3, 2)] = 0.0;
        assert!(Cholesky::new(&singular).is_none());
        assert!(Cholesky::new(&(p * f64::NAN)).is_none());
    }

    #[test]
    fn structured_smoother_step_equals_the_general_rts() {
        // Two epochs through the textbook smoother (kalman::rts_smooth with the full F) and
        // through smooth_step: the same smoothed first epoch.
        let m = model();
        let p = covariance();
        let post0 = Estimate::new(State::new(100.0, -2.0, 0.3, 4.0), p).unwrap();
        for dt in [1e-3, 0.1, 2.5] {
            let mut prior1 = post0;
            prior1.predict(&m.f(dt), &m.q(dt)).unwrap();
            let mut post1 = prior1;
            post1
                .update(97.0, &State::new(1.0, 0.0, 0.0, 0.0), 4.0, None)
                .unwrap();
            post1
                .update(0.2, &State::new(0.0, 0.0, 1.0, 0.0), 0.01, None)
                .unwrap();
            let general =
                crate::kalman::rts_smooth(&[post0, prior1], &[post0, post1], |_| m.f(dt)).unwrap();
            let phi = m.f(dt)[(3, 3)];
            let fast = smooth_step(&post0, &prior1, &post1, dt, phi).unwrap();
            assert_relative_eq!(fast.x, general[0].x, max_relative = 1e-12);
            assert_relative_eq!(fast.p, general[0].p, max_relative = 1e-10, epsilon = 1e-12);
            assert!(
                (fast.p[(0, 0)] - post0.p[(0, 0)]).abs() > 1e-6,
                "smoothing changed nothing"
            );
        }
    }

    #[test]
    fn baro_row_carries_scale_and_bias() {
        assert_eq!(
            observation_row(SensorKind::Baro, 0.02),
            State::new(1.02, 0.0, 0.0, 1.0)
        );
        let bad = AltitudeFilter::new(model(), State::zeros(), Mat4::identity(), -1.0, None);
        assert!(bad.is_err());
    }
}
