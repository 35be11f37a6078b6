//! A linear Kalman filter with scalar measurement updates, and the Rauch–Tung–Striebel smoother.
//!
//! This module is the textbook estimator, generic over the state dimension `N`; the paper's
//! altitude model (eqs. 24–26) is built on it in [`crate::model`].
//!
//! Notation: state estimate x̂ with covariance P; transition `x ← F·x + w`, `w ~ N(0, Q)`;
//! scalar observation `z = hᵀ·x + v`, `v ~ N(0, r)`. One update computes
//!
//! * innovation `y = z − hᵀx̂` and its variance `s = hᵀPh + r`,
//! * gain `k = Ph / s`, state `x̂ ← x̂ + k·y`,
//! * covariance in **Joseph form** `P ← (I − khᵀ) P (I − khᵀ)ᵀ + k·r·kᵀ`, then symmetrised, which
//!   keeps P symmetric positive semi-definite under rounding where the short form `(I − khᵀ)P`
//!   does not,
//! * normalised innovation squared `NIS = y²/s`, which is χ²(1) when the filter is consistent.
//!
//! Scalar updates let each sensor be fused at its own rate and in any order; for uncorrelated
//! measurement noise they give the same result as one vector update.

use crate::error::{Error, Result};
use nalgebra::{Cholesky, SMatrix, SVector};
use serde::Serialize;

/// N×N matrix of f64.
pub type Mat<const N: usize> = SMatrix<f64, N, N>;
/// N-vector of f64.
pub type Vector<const N: usize> = SVector<f64, N>;

/// A Gaussian state estimate: mean `x` and covariance `p`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate<const N: usize> {
    /// State mean x̂.
    pub x: Vector<N>,
    /// State covariance P.
    pub p: Mat<N>,
}

/// Makes `p` exactly symmetric: the mean of each off-diagonal pair.
pub fn symmetrize<const N: usize>(p: &mut Mat<N>) {
    for i in 0..N {
        for j in (i + 1)..N {
            let m = 0.5 * (p[(i, j)] + p[(j, i)]);
            p[(i, j)] = m;
            p[(j, i)] = m;
        }
    }
}

/// Whether every entry of `x` and `p` is finite: a NaN or ±∞ anywhere makes their sum
/// non-finite (so would entries near `f64::MAX`, which are a numerical failure too). One pass
/// without branches: `x` plus the columns of `p`, then the rows.
#[inline]
pub fn all_finite<const N: usize>(x: &Vector<N>, p: &Mat<N>) -> bool {
    (x + p.column_sum()).sum().is_finite()
}

/// The outcome of one scalar measurement update.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct Innovation {
    /// Innovation y = z − hᵀx̂ (measurement units).
    pub y: f64,
    /// Innovation variance s = hᵀPh + r.
    pub s: f64,
    /// Normalised innovation squared y²/s.
    pub nis: f64,
    /// False when the innovation gate rejected the measurement (the estimate is unchanged).
    pub accepted: bool,
}

impl<const N: usize> Estimate<N> {
    /// A new estimate; `p` must be symmetric positive definite.
    pub fn new(x: Vector<N>, p: Mat<N>) -> Result<Self> {
        let est = Estimate { x, p };
        est.check("initial state")?;
        if Cholesky::new(p).is_none() {
            return Err(Error::NotPositiveDefinite(
                "the initial covariance P(0) is not positive definite".into(),
            ));
        }
        Ok(est)
    }

    fn check(&self, what: &str) -> Result<()> {
        if all_finite(&self.x, &self.p) {
            Ok(())
        } else {
            Err(Error::NonFinite(what.to_string()))
        }
    }

    /// Time update: x̂ ← F x̂, P ← F P Fᵀ + Q.
    pub fn predict(&mut self, f: &Mat<N>, q: &Mat<N>) -> Result<()> {
        self.x = f * self.x;
        self.p = f * self.p * f.transpose() + q;
        symmetrize(&mut self.p);
        self.check("the predicted state")
    }

    /// Innovation of measurement `z` with observation row `h` and noise variance `r`, without
    /// updating.
    pub fn innovation(&self, z: f64, h: &Vector<N>, r: f64) -> Innovation {
        let ph = self.p * h;
        let s = h.dot(&ph) + r;
        let y = z - h.dot(&self.x);
        Innovation {
            y,
            s,
            nis: y * y / s,
            accepted: true,
        }
    }

    /// Scalar measurement update (Joseph form). With `gate = Some(g)` a measurement whose
    /// innovation exceeds `g` standard deviations (NIS > g²) is rejected: the estimate is left
    /// as it is and the returned innovation has `accepted = false`.
    pub fn update(
        &mut self,
        z: f64,
        h: &Vector<N>,
        r: f64,
        gate: Option<f64>,
    ) -> Result<Innovation> {
        check_measurement(z, r)?;
        let ph = self.p * h;
        let s = h.dot(&ph) + r;
        let y = z - h.dot(&self.x);
        let inn = screen(y, s, gate)?;
        if !inn.accepted {
            return Ok(inn);
        }
        let k = ph / s;
        self.x += k * y;
        // Joseph form (I − khᵀ)P(I − khᵀ)ᵀ + k r kᵀ, evaluated as two rank-1 corrections instead
        // of two N×N products (O(N²), the same expression by associativity; P is symmetric so
        // hᵀP = (Ph)ᵀ):  B = P − k(Ph)ᵀ,  P⁺ = B − (Bh)kᵀ + r·kkᵀ.
        let b = self.p - k * ph.transpose();
        let bh = b * h;
        self.p = b - bh * k.transpose() + k * (k.transpose() * r);
        symmetrize(&mut self.p);
        self.check("the updated state")?;
        Ok(inn)
    }
}

/// The checks every scalar update makes first: a finite measurement and a finite, positive
/// noise variance.
#[inline]
pub(crate) fn check_measurement(z: f64, r: f64) -> Result<()> {
    if !z.is_finite() {
        return Err(Error::NonFinite(format!("a measurement ({z})")));
    }
    if !(r.is_finite() && r > 0.0) {
        return Err(Error::param(
            "measurement variance",
            r,
            "must be finite and > 0",
        ));
    }
    Ok(())
}

/// The innovation `y` with variance `s`, refused when `s` is not positive, and marked not
/// accepted when the gate (in standard deviations) rejects it.
#[inline]
pub(crate) fn screen(y: f64, s: f64, gate: Option<f64>) -> Result<Innovation> {
    if !(s.is_finite() && s > 0.0) {
        return Err(Error::NotPositiveDefinite(format!(
            "innovation variance s = {s} is not positive"
        )));
    }
    let nis = y * y / s;
    Ok(Innovation {
        y,
        s,
        nis,
        accepted: gate.map_or(true, |g| nis <= g * g),
    })
}

/// One filter epoch kept for smoothing: the prediction into the epoch and the estimate after
/// all of its updates, plus the transition matrix that led into it (identity at the first epoch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Epoch<const N: usize> {
    /// The transition F from the previous epoch to this one.
    pub f: Mat<N>,
    /// The prior (predicted) estimate at this epoch.
    pub prior: Estimate<N>,
    /// The posterior estimate after this epoch's updates.
    pub posterior: Estimate<N>,
}

/// Rauch–Tung–Striebel fixed-interval smoother over a filtered run.
///
/// Backwards from the last epoch: `C_k = P_k Fᵀ_{k+1} (P⁻_{k+1})⁻¹`,
/// `x̂ˢ_k = x̂_k + C_k (x̂ˢ_{k+1} − x̂⁻_{k+1})`, `Pˢ_k = P_k + C_k (Pˢ_{k+1} − P⁻_{k+1}) C_kᵀ`.
/// `f_of(k)` gives the transition into epoch `k` (so the caller can rebuild it from the epoch's
/// time step rather than store it).
pub fn rts_smooth<const N: usize>(
    priors: &[Estimate<N>],
    posteriors: &[Estimate<N>],
    f_of: impl Fn(usize) -> Mat<N>,
) -> Result<Vec<Estimate<N>>> {
    let n = posteriors.len();
    if priors.len() != n {
        return Err(Error::param(
            "smoother input",
            priors.len(),
            format!("needs one prior per posterior ({n})"),
        ));
    }
    let mut out = posteriors.to_vec();
    for k in (0..n.saturating_sub(1)).rev() {
        let f = f_of(k + 1);
        let prior = &priors[k + 1];
        let chol = Cholesky::new(prior.p).ok_or_else(|| {
            Error::NotPositiveDefinite(format!(
                "the predicted covariance at epoch {} in smoothing",
                k + 1
            ))
        })?;
        let post = &posteriors[k];
        // C = P F' inv(Pp)  <=>  Cᵀ = inv(Pp) F P  (P, Pp symmetric)
        let c = chol.solve(&(f * post.p)).transpose();
        let next = out[k + 1];
        let x = post.x + c * (next.x - prior.x);
        let p = post.p + c * (next.p - prior.p) * c.transpose();
        let est = Estimate {
            x,
            p: (p + p.transpose()) * 0.5,
        };
        est.check("the smoothed state")?;
        out[k] = est;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Scalar random walk observed directly: the Riccati recursion has the closed-form fixed
    /// point P⁻ = (q + √(q² + 4qr))/2, P⁺ = P⁻r/(P⁻ + r).
    #[test]
    fn scalar_filter_reaches_closed_form_steady_state() {
        let (q, r) = (0.5, 4.0);
        let mut est = Estimate::<1>::new(Vector::<1>::new(0.0), Mat::<1>::new(100.0)).unwrap();
        let (f, qm, h) = (Mat::<1>::new(1.0), Mat::<1>::new(q), Vector::<1>::new(1.0));
        for _ in 0..200 {
            est.predict(&f, &qm).unwrap();
            est.update(1.0, &h, r, None).unwrap();
        }
        let p_prior = (q + (q * q + 4.0 * q * r).sqrt()) / 2.0;
        let p_post = p_prior * r / (p_prior + r);
        assert_relative_eq!(est.p[(0, 0)], p_post, max_relative = 1e-12);
    }

    #[test]
    fn joseph_update_equals_textbook_update_and_stays_symmetric() {
        let p = Mat::<2>::new(4.0, 1.0, 1.0, 3.0);
        let mut est = Estimate::<2>::new(Vector::<2>::new(1.0, 2.0), p).unwrap();
        let h = Vector::<2>::new(1.0, 0.5);
        let r = 2.0;
        let inn = est.update(3.0, &h, r, None).unwrap();
        // Textbook: K = P h / s; P+ = P − K hᵀ P
        let s = (h.transpose() * p * h)[(0, 0)] + r;
        let k = p * h / s;
        let p_short = p - k * h.transpose() * p;
        assert_relative_eq!(inn.s, s, max_relative = 1e-14);
        assert_relative_eq!(est.p, p_short, max_relative = 1e-12);
        assert_eq!(est.p, est.p.transpose());
        assert_relative_eq!(
            est.x,
            Vector::<2>::new(1.0, 2.0) + k * (3.0 - 2.0),
            max_relative = 1e-14
        );
    }

    #[test]
    fn gate_rejects_outliers_and_leaves_estimate() {
        let mut est = Estimate::<1>::new(Vector::<1>::new(0.0), Mat::<1>::new(1.0)).unwrap();
        let before = est;
        let h = Vector::<1>::new(1.0);
        let inn = est.update(100.0, &h, 1.0, Some(3.0)).unwrap();
        assert!(!inn.accepted);
        assert_relative_eq!(inn.nis, 100.0 * 100.0 / 2.0);
        assert_eq!(est, before);
        let inn = est.update(1.0, &h, 1.0, Some(3.0)).unwrap();
        assert!(inn.accepted);
        assert_relative_eq!(est.x[0], 0.5);
    }

    #[test]
    fn all_finite_sees_a_nan_or_infinity_anywhere() {
        let x = Vector::<4>::new(1.0, -2.0, 3.0, 4.0);
        let p = Mat::<4>::identity() * 5.0;
        assert!(all_finite(&x, &p));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in 0..4 {
                let mut y = x;
                y[i] = bad;
                assert!(!all_finite(&y, &p));
                for j in 0..4 {
                    let mut q = p;
                    q[(i, j)] = bad;
                    assert!(!all_finite(&x, &q), "{bad} at ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(
            Estimate::<2>::new(Vector::<2>::zeros(), Mat::<2>::new(1.0, 2.0, 2.0, 1.0)).is_err()
        );
        let mut est = Estimate::<1>::new(Vector::<1>::new(0.0), Mat::<1>::new(1.0)).unwrap();
        let h = Vector::<1>::new(1.0);
        assert!(est.update(f64::NAN, &h, 1.0, None).is_err());
        assert!(est.update(1.0, &h, 0.0, None).is_err());
        assert!(est.update(1.0, &h, -1.0, None).is_err());
        assert!(est
            .predict(&Mat::<1>::new(f64::INFINITY), &Mat::<1>::new(0.0))
            .is_err());
    }

    /// For a scalar random walk observed twice, the smoothed first estimate has the closed form
    /// of the two-measurement posterior: information adds.
    #[test]
    fn smoother_matches_batch_solution_for_two_epochs() {
        let (q, r, p0) = (0.3, 2.0, 5.0);
        let (z0, z1) = (1.0, 2.0);
        let (f, qm, h) = (Mat::<1>::new(1.0), Mat::<1>::new(q), Vector::<1>::new(1.0));
        let mut est = Estimate::<1>::new(Vector::<1>::new(0.0), Mat::<1>::new(p0)).unwrap();
        let prior0 = est;
        est.update(z0, &h, r, None).unwrap();
        let post0 = est;
        est.predict(&f, &qm).unwrap();
        let prior1 = est;
        est.update(z1, &h, r, None).unwrap();
        let post1 = est;
        let sm = rts_smooth(&[prior0, prior1], &[post0, post1], |_| f).unwrap();
        // Batch: x0 ~ N(0,p0); z0 = x0 + v; z1 = x0 + w + v'  => z1 carries x0 with variance q + r.
        let info = 1.0 / p0 + 1.0 / r + 1.0 / (q + r);
        let mean = (z0 / r + z1 / (q + r)) / info;
        assert_relative_eq!(sm[0].p[(0, 0)], 1.0 / info, max_relative = 1e-12);
        assert_relative_eq!(sm[0].x[0], mean, max_relative = 1e-12);
        assert_eq!(sm[1], post1);
    }
}
