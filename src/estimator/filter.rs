//! The running filter: [`AltitudeFilter`] predicts to each measurement time and fuses scalar
//! updates, each written out for the model's structure.

use super::{all_finite, check_measurement, screen, Estimate, Innovation};
use crate::error::{check_finite, check_positive, Error, Result};
use crate::model::{sparse_row, Mat4, Measurement, ProcessModel, State, NX};

/// `P ← F P Fᵀ + Q`, `x ← F x` for this model's F (kinematic block upper-triangular with the
/// pattern [[1, T, T²/2], [0, 1, T], [0, 0, 1]], bias factor φ), on the ten entries of the upper
/// triangle and mirrored, instead of two 4×4 products. With M = F·P, the upper triangle of
/// M·Fᵀ needs only the upper triangle of M, and that only the upper triangle of P (P is
/// symmetric: every operation of the estimator leaves it so, and [`Estimate::new`] makes it
/// so). The result equals the textbook `F P Fᵀ + Q` with [`ProcessModel::f`] to rounding
/// (tested against `tests/common/textbook.rs`).
pub fn predict_structured(est: &mut Estimate<NX>, dt: f64, phi: f64, q: &Mat4) -> Result<()> {
    let h2 = 0.5 * dt * dt;
    let x = &mut est.x;
    x[0] += dt * x[1] + h2 * x[2];
    x[1] += dt * x[2];
    x[3] *= phi;
    let p = &mut est.p;
    // The upper triangle of M = F·P (row operations; row 2 of F is e₂ᵀ).
    let (m00, m01, m02, m03) = (
        p[(0, 0)] + (dt * p[(1, 0)] + h2 * p[(2, 0)]),
        p[(0, 1)] + (dt * p[(1, 1)] + h2 * p[(2, 1)]),
        p[(0, 2)] + (dt * p[(1, 2)] + h2 * p[(2, 2)]),
        p[(0, 3)] + (dt * p[(1, 3)] + h2 * p[(2, 3)]),
    );
    let (m11, m12, m13) = (
        p[(1, 1)] + dt * p[(2, 1)],
        p[(1, 2)] + dt * p[(2, 2)],
        p[(1, 3)] + dt * p[(2, 3)],
    );
    let (m22, m23, m33) = (p[(2, 2)], p[(2, 3)], phi * p[(3, 3)]);
    // The upper triangle of M·Fᵀ + Q (the same operations on the columns), mirrored. The sums
    // are grouped as the earlier full-matrix version grouped them.
    let upper = [
        (0, 0, m00 + (dt * m01 + h2 * m02)),
        (0, 1, m01 + dt * m02),
        (0, 2, m02),
        (0, 3, phi * m03),
        (1, 1, m11 + dt * m12),
        (1, 2, m12),
        (1, 3, phi * m13),
        (2, 2, m22),
        (2, 3, phi * m23),
        (3, 3, phi * m33),
    ];
    for (i, j, v) in upper {
        let v = v + q[(i, j)];
        p[(i, j)] = v;
        p[(j, i)] = v;
    }
    if all_finite(&est.x, &est.p) {
        Ok(())
    } else {
        Err(Error::NonFinite("the predicted state".into()))
    }
}

/// The scalar update (Joseph form) for an observation row with at most two non-zero entries
/// `[(a, c), (b, d)]`: the same checks, gate and Joseph-form covariance, with `P h` reduced to
/// the two columns that h selects and the symmetric result computed once per pair of entries.
/// Equal to the textbook dense update to rounding (tested).
///
/// The rows of the model's sensors ([`AltitudeFilter::fuse`]) go to a copy of the update
/// compiled for their entries (a single 1 at h, v or a; the baro row's two); any other row runs
/// the same code with its entries read at run time.
#[inline]
pub fn update_sparse(
    est: &mut Estimate<NX>,
    z: f64,
    row: [(usize, f64); 2],
    r: f64,
    gate: Option<f64>,
) -> Result<Innovation> {
    match row {
        [(0, c), (0, 0.0)] => update_fixed::<0, 0, false>(est, z, c, 0.0, r, gate),
        [(1, c), (1, 0.0)] => update_fixed::<1, 1, false>(est, z, c, 0.0, r, gate),
        [(2, c), (2, 0.0)] => update_fixed::<2, 2, false>(est, z, c, 0.0, r, gate),
        [(0, c), (3, d)] => update_fixed::<0, 3, true>(est, z, c, d, r, gate),
        [(a, c), (b, d)] => {
            if a >= NX || b >= NX {
                return Err(Error::param(
                    "observation row",
                    a.max(b),
                    "names a state beyond the four",
                ));
            }
            joseph(est, z, (a, c), (b, d), true, r, gate)
        }
    }
}

/// [`joseph`] with the row's indices (and whether it has a second entry) fixed at compile time.
#[inline(never)]
fn update_fixed<const A: usize, const B: usize, const TWO: bool>(
    est: &mut Estimate<NX>,
    z: f64,
    c: f64,
    d: f64,
    r: f64,
    gate: Option<f64>,
) -> Result<Innovation> {
    joseph(est, z, (A, c), (B, d), TWO, r, gate)
}

/// `hᵀv` for `h = c·e_a + d·e_b` (`c·e_a` alone when not `two`), `v` read by index.
#[inline(always)]
fn hdot(two: bool, (a, c): (usize, f64), (b, d): (usize, f64), v: impl Fn(usize) -> f64) -> f64 {
    if two {
        c * v(a) + d * v(b)
    } else {
        c * v(a)
    }
}

/// The Joseph-form scalar update for `h = c·e_a + d·e_b` (`d·e_b` left out when not `two`;
/// `a`, `b` < [`NX`]). Inlined into each caller, so the fixed rows' copies do only the work of
/// their entries.
#[inline(always)]
fn joseph(
    est: &mut Estimate<NX>,
    z: f64,
    (a, c): (usize, f64),
    (b, d): (usize, f64),
    two: bool,
    r: f64,
    gate: Option<f64>,
) -> Result<Innovation> {
    check_measurement(z, r)?;
    // Plain loops over arrays (no closures or `from_fn`): each fixed row's copy then keeps every
    // value in registers.
    let p = &est.p;
    let mut ph = [0.0; NX];
    for (i, v) in ph.iter_mut().enumerate() {
        *v = hdot(two, (a, c), (b, d), |j| p[(i, j)]);
    }
    let s = hdot(two, (a, c), (b, d), |j| ph[j]) + r;
    // The largest prior variance the row touches, in the measurement's units²: the size of the
    // entries whose differences the update takes (see the check at the end).
    let touched = if two {
        (c * c * p[(a, a)]).max(d * d * p[(b, b)])
    } else {
        c * c * p[(a, a)]
    };
    let y = z - hdot(two, (a, c), (b, d), |j| est.x[j]);
    let inn = screen(y, s, gate)?;
    if !inn.accepted {
        return Ok(inn);
    }
    // One division: the gain is the reciprocal of s times Ph.
    let inv = 1.0 / s;
    let mut k = [0.0; NX];
    for ((k, v), x) in k.iter_mut().zip(ph).zip(est.x.iter_mut()) {
        *k = v * inv;
        *x += *k * y;
    }
    // The Joseph form P⁺ = (I − khᵀ) P (I − khᵀ)ᵀ + k r kᵀ, as its two factors: B = (I − khᵀ)P
    // = P − k(Ph)ᵀ, then P⁺ = B(I − khᵀ)ᵀ + r kkᵀ = B − (Bh)kᵀ + r kkᵀ, on the upper triangle
    // and mirrored, so P⁺ is symmetric by construction. Bh is computed from the B just formed
    // (not replaced by its exact value r·k): that is what makes an error in k enter P⁺ only to
    // second order, so a precise measurement of a very uncertain state (P ~ 1e12, r ~ 1e-12)
    // leaves a variance of about r instead of the rounding noise of P − k(Ph)ᵀ, which can be
    // zero or negative (tests/hostile_estimator.rs checks it against a double-double Joseph
    // reference). Only the entries of B that Bh and P⁺'s upper triangle read are formed: Bh
    // from B's columns a and b, before P is overwritten; entry (i, j) of P⁺ (i ≤ j) reads only
    // B's entry (i, j), so the upper triangle is written as it is computed.
    let p = &mut est.p;
    let mut bh = [0.0; NX];
    for (i, v) in bh.iter_mut().enumerate() {
        let ki = k[i];
        *v = hdot(two, (a, c), (b, d), |j| p[(i, j)] - ki * ph[j]);
    }
    for i in 0..NX {
        for j in i..NX {
            let v = (p[(i, j)] - k[i] * ph[j]) - bh[i] * k[j] + r * k[i] * k[j];
            p[(i, j)] = v;
            p[(j, i)] = v;
        }
    }
    if !all_finite(&est.x, &est.p) {
        return Err(Error::NonFinite("the updated state".into()));
    }
    if let Some(i) = non_positive_variance(&est.p) {
        return Err(Error::NotPositiveDefinite(format!(
            "the updated variance P[{i}][{i}] = {} is not positive (the covariance lost its definiteness to rounding)",
            est.p[(i, i)]
        )));
    }
    if s.max(touched) > PRECISE_MEASUREMENT * r {
        condition(&mut est.p)?;
    }
    Ok(inn)
}

/// How much more precise than the prediction a measurement must be before the update checks the
/// posterior's definiteness ([`condition`]): the update's rounding, relative to the posterior,
/// grows with this ratio; below it the check would never fire and costs a factorisation per
/// update. The ratio is taken both to the innovation variance `s` and to the largest prior
/// variance the row touches: a measured combination of two strongly correlated states (the
/// baro's `h + b` after earlier baro updates) can have `s ≈ r` while its entries are 10¹² times
/// larger, and then the update's rounding in those entries exceeds the combination's variance
/// (`tests/hostile_params.rs`, a proptest case: a baro variance of 1e-9 beside state variances of
/// 4e3 left `h + b` with a variance of −2.2e-8 after 38 updates).
pub const PRECISE_MEASUREMENT: f64 = 1e4;

/// Restores the definiteness a precise measurement's update, or a prediction that makes states
/// nearly collinear, can cost a covariance to rounding:
/// when `p` is not [`numerically_positive_definite`], adds `δ·diag(P)` with the smallest δ of
/// 1e-12, 1e-11, … 1e-6 that makes it so (each variance grows by at most a millionth: more
/// uncertainty, never less). A covariance that needs more is an error.
pub fn condition(p: &mut Mat4) -> Result<()> {
    if numerically_positive_definite(p) {
        return Ok(());
    }
    let d = Mat4::from_diagonal(&p.diagonal());
    let mut delta = 1e-12;
    while delta <= 1.000_001e-6 {
        let q = *p + d * delta;
        if numerically_positive_definite(&q) {
            *p = q;
            return Ok(());
        }
        delta *= 10.0;
    }
    Err(Error::NotPositiveDefinite(
        "the covariance lost its definiteness to rounding (a measurement far more precise than \
         the prediction, or a step too long for the process model)"
            .into(),
    ))
}

/// Largest variance a prediction may leave in any state (m², (m/s)², (m/s²)²): a standard
/// deviation of 10⁸ m, m/s or m/s², which says the state is unknown. Beyond it even the Joseph
/// form cannot update with the most precise measurement the parameters allow (a variance of
/// 1e-12): the second-order error it leaves, about ε²·P, would exceed the measurement's own
/// variance once P/r passes 1/ε² ≈ 1e32; at this bound P/r stays below 1e28.
pub const MAX_VARIANCE: f64 = 1e16;

/// Smallest fraction of a variance that may remain once the states before it are known (the
/// pivot `d_j / P_jj` of `P = L D Lᵀ`, which is 1 − R² of state j on the states before it).
/// Below it, P is positive definite in name only: an update would take the difference of two
/// numbers equal to about 12 digits and leave rounding noise, or a negative variance.
pub const MIN_PIVOT_FRACTION: f64 = 1e-12;

/// Whether `p` is positive definite with room to spare for rounding: every pivot of its
/// square-root-free Cholesky factorisation `P = L D Lᵀ` is positive, finite and at least
/// [`MIN_PIVOT_FRACTION`] of its diagonal entry.
///
/// The filter asks this after every prediction, so it is written for speed: `scaled_pivots_pass`
/// answers without a division, and only a matrix it does not pass (rare: one that needs
/// [`condition`], or whose products overflow or underflow) is factorised again by
/// `ldl_pivots_pass`, which decides.
pub fn numerically_positive_definite(p: &Mat4) -> bool {
    scaled_pivots_pass(p) || ldl_pivots_pass(p)
}

/// The pivot test of [`numerically_positive_definite`] with the pivots scaled instead of divided
/// out (fraction-free elimination): eliminating states 0 and 1 leaves a 2×2 Schur complement
/// `S`, computed times `P₀₀²·d₁` so that no step divides, and each test `d_j > f·P_jj` becomes a
/// comparison of products. The differences it takes are those the factorisation takes, so it
/// loses the same digits. Its products reach the eighth power of P's entries, so a matrix whose
/// entries are beyond about 1e±38 fails it and is left to `ldl_pivots_pass`.
#[inline]
pub(super) fn scaled_pivots_pass(p: &Mat4) -> bool {
    const F: f64 = MIN_PIVOT_FRACTION;
    let (p00, p11, p22, p33) = (p[(0, 0)], p[(1, 1)], p[(2, 2)], p[(3, 3)]);
    let (p10, p20, p30) = (p[(1, 0)], p[(2, 0)], p[(3, 0)]);
    // Eliminating state 0, each entry scaled by P₀₀ (no division): e = P₀₀·d₁ and the Schur
    // complement's entries times P₀₀.
    let e = p11 * p00 - p10 * p10;
    let w21 = p[(2, 1)] * p00 - p20 * p10;
    let w31 = p[(3, 1)] * p00 - p30 * p10;
    let a22 = p22 * p00 - p20 * p20;
    let a32 = p[(3, 2)] * p00 - p30 * p20;
    let a33 = p33 * p00 - p30 * p30;
    // Eliminating state 1 the same way: T = P₀₀²·d₁·S.
    let t22 = a22 * e - w21 * w21;
    let t32 = a32 * e - w31 * w21;
    let t33 = a33 * e - w31 * w31;
    let det = t22 * t33 - t32 * t32;
    // d₁ = e/P₀₀, d₂ = t₂₂/(P₀₀·e), d₃ = det/(P₀₀·e·t₂₂): each test `d_j > f·P_jj` times
    // its denominator, which the tests before it made positive. Each also says its pivot is
    // positive: a non-positive P_jj makes the left side at most P_jj times the (positive)
    // factor, which is at most f times it. A NaN fails every comparison it reaches. An
    // overflow of e or t₂₂ makes the next right side infinite (or the left side NaN) and fails;
    // `det` overflowing alone decides rightly, as its right side is at least f·det (d₃ ≤ P₃₃)
    // and so finite only when d₃ > f·P₃₃. An underflow fails the test it reaches.
    let f0 = F * p00;
    let f1 = f0 * e;
    (p00 > 0.0) & (e > f0 * p11) & (t22 > f1 * p22) & (det > f1 * t22 * p33)
}

/// The pivot test of [`numerically_positive_definite`] by the factorisation itself.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(super) fn ldl_pivots_pass(p: &Mat4) -> bool {
    // P = L D Lᵀ column by column, keeping both w_ij = l_ij·d_j and l_ij (one product each
    // term of the sums instead of two: l_ik·l_jk·d_k = l_ik·w_jk), on P's lower triangle.
    let mut w = [[0.0; NX]; NX];
    let mut l = [[0.0; NX]; NX];
    for j in 0..NX {
        let mut dj = p[(j, j)];
        for k in 0..j {
            dj -= l[j][k] * w[j][k];
        }
        if !(dj < f64::INFINITY && dj > MIN_PIVOT_FRACTION * p[(j, j)] && dj > 0.0) {
            return false;
        }
        let inv = 1.0 / dj;
        for i in (j + 1)..NX {
            let mut v = p[(i, j)];
            for k in 0..j {
                v -= l[i][k] * w[j][k];
            }
            w[i][j] = v;
            l[i][j] = v * inv;
        }
    }
    true
}

/// The index of the first diagonal entry of `p` that is not a positive number, if any.
#[inline]
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(crate) fn non_positive_variance(p: &Mat4) -> Option<usize> {
    // Not `> 0` (a NaN is not either): one comparison each.
    (0..NX).find(|&i| !(p[(i, i)] > 0.0))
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
    restarts: Vec<Restart>,
}

/// A restart of the filter after a step too long for its process model: the prediction over the
/// step left a covariance that double precision cannot carry on with, either not positive
/// definite even after [`condition`] or with a variance beyond
/// [`MAX_VARIANCE`] (with white jerk the variance of h grows as `q·T⁵/20`: a log whose time is
/// read in the wrong unit, or a pause of days). Instead of carrying on with it,
/// [`AltitudeFilter::advance`] kept the predicted mean and replaced P by `4·diag(P)`, each
/// variance at most [`MAX_VARIANCE`] (`n·diag(P)` is at least P: `n·diag(P) − P` is positive
/// semi-definite for any n×n positive semi-definite P), dropping the correlations. The next
/// measurements take over as after an initialisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Restart {
    /// The time of the epoch the step led to (s).
    pub t: f64,
    /// The step (s).
    pub dt: f64,
}

impl std::fmt::Display for Restart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "t = {} s: the step of {} s into it is too long for the process model (the predicted \
             covariance is beyond what double precision can update); the filter restarted from its \
             prediction with the correlations dropped",
            self.t, self.dt
        )
    }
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
            restarts: Vec::new(),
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

    /// The restarts so far ([`Restart`]), in time order.
    pub fn restarts(&self) -> &[Restart] {
        &self.restarts
    }

    /// Moves the estimate to time `t` (s): no prediction at the first epoch, otherwise one
    /// prediction over `t − t_prev`. Returns the time step used (0 at the first epoch).
    /// Time going backwards is an error.
    ///
    /// The predicted covariance is checked to be positive definite with room to spare for
    /// rounding ([`numerically_positive_definite`], restored by [`condition`] when it is so to
    /// within a millionth of its variances) and its variances to be at most [`MAX_VARIANCE`];
    /// when a step is so long that it is not, the filter restarts ([`Restart`],
    /// listed by [`restarts`](Self::restarts)); when even its variances are not positive, the
    /// step is an [`Error::NotPositiveDefinite`] naming it.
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
            let p = &self.est.p;
            // The common case in one test: the scaled pivots passing says every variance is
            // positive (each leading minor is) and that no conditioning is needed.
            if scaled_pivots_pass(p) && (0..NX).all(|i| p[(i, i)] <= MAX_VARIANCE) {
                self.t = Some(t);
                return Ok(dt);
            }
            if let Some(i) = non_positive_variance(p) {
                return Err(Error::NotPositiveDefinite(format!(
                    "the predicted variance P[{i}][{i}] = {} over the step of {dt} s to t = {t} s is not positive",
                    p[(i, i)]
                )));
            }
            let beyond = (0..NX).any(|i| p[(i, i)] > MAX_VARIANCE);
            if beyond || condition(&mut self.est.p).is_err() {
                let d = self
                    .est
                    .p
                    .diagonal()
                    .map(|v| (v * NX as f64).min(MAX_VARIANCE));
                self.est.p = Mat4::from_diagonal(&d);
                self.restarts.push(Restart { t, dt });
            }
        }
        self.t = Some(t);
        Ok(dt)
    }

    /// Fuses one scalar measurement at the current time.
    #[inline]
    pub fn fuse(&mut self, m: &Measurement) -> Result<Innovation> {
        self.fuse_gated(m, self.gate)
    }

    /// Fuses one measurement with an explicit gate, overriding the filter's own.
    #[inline]
    pub fn fuse_gated(&mut self, m: &Measurement, gate: Option<f64>) -> Result<Innovation> {
        let row = sparse_row(m.kind, self.baro_scale);
        update_sparse(&mut self.est, m.z, row, m.r, gate)
    }
}
