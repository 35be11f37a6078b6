//! The one estimator: a four-state linear Kalman filter with scalar updates and its
//! Rauch–Tung–Striebel smoother (eqs. 24–26), run by the simulation, the Monte Carlo and the
//! fusion of flight logs alike.
//!
//! Notation: state estimate x̂ with covariance P; transition `x ← F·x + w`, `w ~ N(0, Q)`
//! ([`crate::model::ProcessModel`]); scalar observation `z = hᵀ·x + v`, `v ~ N(0, r)`. One update
//! computes
//!
//! * innovation `y = z − hᵀx̂` and its variance `s = hᵀPh + r`,
//! * gain `k = Ph / s`, state `x̂ ← x̂ + k·y`,
//! * covariance in **Joseph form** `P ← (I − khᵀ) P (I − khᵀ)ᵀ + k·r·kᵀ`, evaluated on the upper
//!   triangle and mirrored, which keeps P symmetric positive semi-definite under rounding where
//!   the short form `(I − khᵀ)P` does not,
//! * normalised innovation squared `NIS = y²/s`, which is χ²(1) when the filter is consistent.
//!
//! Scalar updates let each sensor be fused at its own rate and in any order; for uncorrelated
//! measurement noise they give the same result as one vector update.
//!
//! | part | what |
//! |---|---|
//! | [`filter`] | [`AltitudeFilter`]: predict to a time, fuse a scalar measurement (sparse row, Joseph form, gate) |
//! | [`pass`] | [`Pass`]: a filter run over epochs, keeping each epoch's posterior for smoothing in an [`Epochs`] store |
//! | [`smoother`] | the RTS smoother over a pass, and the square-root-free Cholesky factorisation it solves with |
//!
//! Every operation is written out for this model's structure (F's fixed pattern, observation rows
//! with one or two non-zero entries, symmetric P). A textbook dense filter and smoother, generic
//! over the dimension, is kept only as a test oracle (`tests/common/textbook.rs`): the tests check
//! every structured operation against it.

use crate::error::{Error, Result};
use nalgebra::{SMatrix, SVector};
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
    /// A new estimate; `p` must be positive definite, and is made exactly symmetric (the mean of
    /// each off-diagonal pair), as the estimator's structured operations assume.
    pub fn new(x: Vector<N>, mut p: Mat<N>) -> Result<Self> {
        symmetrize(&mut p);
        let est = Estimate { x, p };
        est.check("initial state")?;
        if nalgebra::Cholesky::new(p).is_none() {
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
}

/// The checks every scalar update makes first: a finite measurement and a finite, positive
/// noise variance.
#[inline]
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(crate) fn check_measurement(z: f64, r: f64) -> Result<()> {
    // Comparisons (false for a NaN) rather than `is_finite`'s bit tests: two instructions each.
    if !(z.abs() < f64::INFINITY) {
        return Err(Error::NonFinite(format!("a measurement ({z})")));
    }
    if !(r > 0.0 && r < f64::INFINITY) {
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
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(crate) fn screen(y: f64, s: f64, gate: Option<f64>) -> Result<Innovation> {
    if !(s > 0.0 && s < f64::INFINITY) {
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

impl<const N: usize> From<&Estimate<N>> for Estimate<N> {
    fn from(e: &Estimate<N>) -> Self {
        *e
    }
}

pub mod filter;
pub mod pass;
pub mod smoother;

pub use filter::{AltitudeFilter, Restart, StepCache};
pub use pass::{Epoch, Epochs, Kept, Pass};
pub use smoother::{smooth, Cholesky};

#[cfg(test)]
mod tests;
