//! The Nelder–Mead simplex minimiser the noise fit uses.

/// What [`nelder_mead`] found, and whether it got there.
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// The best point.
    pub x: Vec<f64>,
    /// `f` there.
    pub value: f64,
    /// Simplex iterations (reflections, with their expansion, contraction or shrink).
    pub iterations: usize,
    /// Evaluations of `f`.
    pub evaluations: usize,
    /// True when the spread of the simplex values fell below the tolerance; false when the
    /// evaluation cap stopped it first.
    pub converged: bool,
}

/// Minimises `f` from `x0` with the Nelder–Mead simplex (reflection 1, expansion 2, contraction
/// ½, shrink ½; initial simplex `x0 + step·e_i`), for at most `max_evals` evaluations or until
/// the spread of the simplex values falls below `tol`·(1 + |f_best|) (then
/// [`Minimum::converged`]).
pub fn nelder_mead(
    f: &impl Fn(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    max_evals: usize,
    tol: f64,
) -> Minimum {
    let n = x0.len();
    let evals = std::cell::Cell::new(0usize);
    let eval = |x: &[f64]| {
        evals.set(evals.get() + 1);
        f(x)
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(n + 1);
    let v0 = eval(x0);
    simplex.push((x0.to_vec(), v0));
    for i in 0..n {
        let mut x = x0.to_vec();
        x[i] += step;
        let v = eval(&x);
        simplex.push((x, v));
    }
    let mut iterations = 0;
    let mut converged = n == 0;
    let lerp = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
        a.iter().zip(b).map(|(a, b)| a + t * (b - a)).collect()
    };
    while !converged {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (lo, hi) = (simplex[0].1, simplex[n].1);
        if (hi - lo).abs() <= tol * (1.0 + lo.abs()) {
            converged = true;
            break;
        }
        if evals.get() >= max_evals {
            break;
        }
        iterations += 1;
        let mut c = vec![0.0; n];
        for (x, _) in &simplex[..n] {
            for (ci, xi) in c.iter_mut().zip(x) {
                *ci += xi / n as f64;
            }
        }
        let worst = simplex[n].0.clone();
        let xr = lerp(&c, &worst, -1.0);
        let fr = eval(&xr);
        if fr < simplex[0].1 {
            let xe = lerp(&c, &worst, -2.0);
            let fe = eval(&xe);
            simplex[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[n - 1].1 {
            simplex[n] = (xr, fr);
        } else {
            let (xc, fc) = if fr < simplex[n].1 {
                let x = lerp(&c, &xr, 0.5);
                let v = eval(&x);
                (x, v)
            } else {
                let x = lerp(&c, &worst, 0.5);
                let v = eval(&x);
                (x, v)
            };
            if fc < simplex[n].1.min(fr) {
                simplex[n] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    s.0 = lerp(&best, &s.0, 0.5);
                    s.1 = eval(&s.0);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, value) = simplex.swap_remove(0);
    Minimum {
        x,
        value,
        iterations,
        evaluations: evals.get(),
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Minima far from the start need the simplex to travel (reflections and expansions about
    /// the centroid of the better points): a quadratic centred at (30, −20) from the origin,
    /// and Rosenbrock's valley from (−1.2, 1), whose minimum is (1, 1). The counts it reports
    /// agree with the method: n + 1 evaluations for the first simplex, then 1 (a reflection),
    /// 2 (an expansion or a contraction) or 2 + n (a shrink) an iteration.
    #[test]
    fn travels_to_minima_far_from_the_start() {
        let far = |x: &[f64]| (x[0] - 30.0).powi(2) + 4.0 * (x[1] + 20.0).powi(2);
        let counts = |m: &Minimum| {
            m.iterations > 0
                && m.evaluations >= 3 + m.iterations
                && m.evaluations <= 3 + 4 * m.iterations
        };
        let m = nelder_mead(&far, &[0.0, 0.0], 1.0, 2000, 1e-14);
        assert!(m.converged && counts(&m), "{m:?}");
        assert!(
            (m.x[0] - 30.0).abs() < 1e-3 && (m.x[1] + 20.0).abs() < 1e-3,
            "{m:?}"
        );
        let rosenbrock = |x: &[f64]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
        let m = nelder_mead(&rosenbrock, &[-1.2, 1.0], 0.5, 2000, 1e-14);
        assert!(m.converged && counts(&m), "{m:?}");
        assert!(
            (m.x[0] - 1.0).abs() < 1e-3 && (m.x[1] - 1.0).abs() < 1e-3,
            "{m:?}"
        );
    }

    #[test]
    fn finds_a_quadratic_minimum_and_says_it_converged() {
        let f = |x: &[f64]| (x[0] - 1.0).powi(2) + 10.0 * (x[1] + 2.0).powi(2);
        let m = nelder_mead(&f, &[0.0, 0.0], 1.0, 500, 1e-12);
        assert!(m.converged, "{m:?}");
        assert!(m.value < 1e-8 && (m.x[0] - 1.0).abs() < 1e-3 && (m.x[1] + 2.0).abs() < 1e-3);
        assert!(m.evaluations <= 500);
    }

    /// The expansion lets the simplex grow: from 1 000 step-lengths away a 1-D quadratic is
    /// reached in a few dozen evaluations (each expansion doubles the step), where reflections
    /// of a fixed size alone would need about a thousand.
    #[test]
    fn expansion_crosses_a_long_way_in_few_evaluations() {
        let f = |x: &[f64]| (x[0] - 1000.3).powi(2);
        let m = nelder_mead(&f, &[0.0], 1.0, 200, 1e-12);
        assert!(m.converged && (m.x[0] - 1000.3).abs() < 1e-3, "{m:?}");
        assert!(m.evaluations < 200, "{m:?}");
    }

    #[test]
    fn the_cap_stops_it_and_it_says_so() {
        // Rosenbrock from (−1.2, 1) needs well over 20 evaluations.
        let f = |x: &[f64]| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2);
        let m = nelder_mead(&f, &[-1.2, 1.0], 0.5, 20, 1e-12);
        assert!(!m.converged, "{m:?}");
        // The cap is checked before each iteration, which spends at most n + 2 = 4 more.
        assert!(m.evaluations >= 20 && m.evaluations <= 24, "{m:?}");
        let m = nelder_mead(&f, &[-1.2, 1.0], 0.5, 5_000, 1e-12);
        assert!(m.converged && (m.x[0] - 1.0).abs() < 1e-3, "{m:?}");
        // The standard simplex (reflection 1, expansion 2, contraction ½, shrink ½) takes a
        // couple of hundred evaluations on Rosenbrock from the standard start (about 180 here);
        // one that keeps a contraction point worse than what it replaces needs over 300.
        assert!(m.evaluations < 250, "{m:?}");
    }
}
