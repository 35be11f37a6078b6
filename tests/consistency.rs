//! Filter consistency over 500 Monte-Carlo runs (issue 6, "numerical health").
//!
//! **The test** (Bar-Shalom, Li & Kirubarajan, *Estimation with Applications to Tracking and
//! Navigation*, 2001, §5.4.2, the Monte-Carlo form): N runs with different seeds; at every time
//! step k the run-averaged NEES `ε̄_k = (1/N) Σᵢ x̃ᵢᵀPᵢ⁻¹x̃ᵢ` of the 4-state is, for a consistent
//! filter, distributed as `χ²(4N)/N`, and the run-averaged NIS of each scalar sensor as `χ²(N)/N`.
//! A quantity passes when
//!
//! * the **fraction of time steps** (after the initial transient) at which it lies inside its
//!   two-sided 95 % band is at least [`MIN_INSIDE`] (95 % expected; the margin covers the
//!   sampling spread of a fraction over ~2000 steps and the time correlation of the NEES), and
//! * its **time average** over those steps lies inside the same band.
//!
//! The bands come from χ² quantiles computed independently of the crate with mpmath (exact
//! regularised incomplete gamma, `findroot`; the same procedure reproduces the scipy values at
//! 400 degrees of freedom in `src/montecarlo.rs`); the crate's Wilson–Hilferty
//! [`chi2_quantile`] is checked against them.
//!
//! **What holds** (measured with these seeds, 500 runs, 2001 steps of 0.1 s):
//!
//! * Truth from the filter's own model (white jerk of density 1e-4, the bias process, X(0) drawn
//!   from N(X̂(0), P(0))): consistent. NEES 4.03 on average, 96.9 % of the steps inside
//!   [3.756, 4.252]; every NIS 0.999–1.001 on average, 93.8–95.4 % inside [0.880, 1.128].
//!   A wrong R (GPS variance ×2) or Q (jerk density ÷10) fails (tested).
//! * The paper's preset as it is (sinusoidal truth, the filter started 1500 m off with P(0) =
//!   10·I): the NIS of GPS 1, GPS 2 and the barometer are consistent after the 50 s settling
//!   time (1.002 / 1.000 / 0.999 on average, 94.1–94.7 % inside). The accelerometer's NIS
//!   averages 1.028 (inside the band) but only 88 % of the steps are inside. **The NEES is not
//!   consistent**: 1.8·10⁵ at t = 0, 38 at 50 s; from about 100 s on the far start is forgotten
//!   (the run equals one started at the truth) and the NEES averages 5.3 with only 20 % of the
//!   steps inside [3.756, 4.252]: the filter is optimistic by about 25 %. The cause is the
//!   model: the sinusoid's jerk is deterministic, not white. No jerk density fixes it: with
//!   2e-4 the NEES after 50 s averages 4.9 (31 % of steps inside), with 1e-3 or 1e-2 4.4 (4 %
//!   inside): the NEES swings with the sinusoid's phase. The paper-preset test asserts these
//!   facts, so a change to the filter or the preset that moves them is seen.
//!
//! Run time: 1200 filter runs of 2001 steps, 1.5 s in `cargo test`, because the test profile
//! builds the crate with `opt-level = 2` (`[profile.test.package.altfuse]` in `Cargo.toml`;
//! unoptimised they took about 6 minutes). `cargo test --release --test consistency -- --ignored
//! --nocapture` prints the full table.
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use altfuse::model::ProcessModel;
use altfuse::montecarlo::chi2_quantile;
use altfuse::params::Params;
use altfuse::sensors::Noise;
use altfuse::simulation::{generate, run_filter, Sample, SENSOR_NAMES};
use nalgebra::{Matrix3, Vector3};

/// Monte-Carlo runs of the consistency tests (the issue asks for 500).
const RUNS: usize = 500;
/// Runs of the negative checks (a mistuned filter fails by far more than the band).
const FEW: usize = 100;
/// The truth's jerk density for [`Truth::WhiteJerk`] (m²/s⁵): the paper's filter value.
const TRUE_JERK_PSD: f64 = 1e-4;
/// Least fraction of time steps inside the 95 % band for a pass.
const MIN_INSIDE: f64 = 0.90;

/// χ² quantiles (p = 0.025, 0.975) by degrees of freedom, from mpmath 1.3.0:
/// `findroot(lambda x: gammainc(k/2, 0, x/2, regularized=True) - p, k)` at 30 digits.
const CHI2: [(f64, f64, f64); 4] = [
    (100.0, 74.221_927_474_923_7, 129.561_197_185_837),
    (400.0, 346.481_765_362_915, 457.305_481_966_065),
    (500.0, 439.935_991_261_875, 563.851_529_344_285),
    (2000.0, 1_877.946_036_815_39, 2_125.842_302_449_78),
];

/// The two-sided 95 % band of an N-run average of a χ²(dof) quantity.
fn band(dof: usize, runs: usize) -> (f64, f64) {
    let k = (dof * runs) as f64;
    let &(_, lo, hi) = CHI2.iter().find(|c| c.0 == k).expect("a tabulated dof");
    (lo / runs as f64, hi / runs as f64)
}

/// Where the truth comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Truth {
    /// The paper's sinusoid (`simulation::generate`).
    Paper,
    /// The filter's own model: white jerk of density [`TRUE_JERK_PSD`], the bias process of
    /// `sensors`, X(0) drawn from N(X̂(0), P(0)).
    WhiteJerk,
}

/// Truth and readings from the filter's own model, with the sensors' true noise variances.
fn white_jerk_samples(p: &Params, seed: u64) -> Vec<Sample> {
    // The truth's jerk density is the paper's, whatever the filter assumes.
    let model = ProcessModel {
        jerk_psd: TRUE_JERK_PSD,
        ..p.process_model().unwrap()
    };
    let bias = p.sensor_bias().unwrap();
    let dt = p.scenario.dt;
    let q = model.q(dt);
    let q3 = Matrix3::from_fn(|i, j| q[(i, j)]);
    let l = q3.cholesky().unwrap().l();
    let f = model.f(dt);
    let (phi, qb) = bias.discrete(dt);
    let mut noise: Vec<Noise> = (0..10).map(|s| Noise::new(seed, 100 + s)).collect();
    let f0 = &p.filter;
    let mut x = [0.0; 4];
    for i in 0..4 {
        x[i] = f0.x0[i] + noise[0].gaussian(f0.p0[i]);
    }
    let se = &p.sensors;
    let n = p.samples();
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        if k > 0 {
            let w = l * Vector3::new(
                noise[1].standard(),
                noise[1].standard(),
                noise[1].standard(),
            );
            let h = f[(0, 0)] * x[0] + f[(0, 1)] * x[1] + f[(0, 2)] * x[2] + w[0];
            let v = x[1] + f[(1, 2)] * x[2] + w[1];
            let a = x[2] + w[2];
            let b = phi * x[3] + noise[2].gaussian(qb);
            x = [h, v, a, b];
        }
        let gps1 = x[0] + noise[3].gaussian(se.gps_var[0]);
        let gps2 = x[0] + noise[4].gaussian(se.gps_var[1]);
        let baro = (1.0 + se.baro_scale) * x[0] + x[3] + noise[5].gaussian(se.baro_var);
        let accel = x[2] + noise[6].gaussian(se.accel_var);
        out.push(Sample {
            t: k as f64 * dt,
            truth: x,
            gps: [Some(gps1), Some(gps2)],
            baro: Some(baro),
            baro_pressure: None,
            accel: Some(accel),
        });
    }
    out
}

/// Run-averaged NEES and per-sensor NIS at every time step.
struct Averages {
    runs: usize,
    t: Vec<f64>,
    nees: Vec<f64>,
    nis: [Vec<f64>; 4],
}

fn monte_carlo(p: &Params, truth: Truth, runs: usize) -> Averages {
    let n = p.samples();
    let mut nees = vec![0.0; n];
    let mut nis: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; n]);
    let mut t = Vec::new();
    for r in 0..runs {
        let mut p = p.clone();
        p.scenario.seed = 1 + r as u64;
        let samples = match truth {
            Truth::Paper => generate(&p).unwrap(),
            Truth::WhiteJerk => white_jerk_samples(&p, p.scenario.seed),
        };
        if r == 0 {
            t = samples.iter().map(|s| s.t).collect();
        }
        let out = run_filter(&p, &samples).unwrap();
        for k in 0..n {
            nees[k] += out.nees[k];
            for j in 0..4 {
                nis[j][k] += out.innovations[k][j].unwrap().nis;
            }
        }
    }
    let m = runs as f64;
    nees.iter_mut().for_each(|v| *v /= m);
    nis.iter_mut().flatten().for_each(|v| *v /= m);
    Averages { runs, t, nees, nis }
}

/// One quantity's test result over the steps with t ≥ `from`.
#[derive(Debug, Clone, Copy)]
struct Check {
    mean: f64,
    inside: f64,
    lo: f64,
    hi: f64,
}

impl Check {
    fn new(v: &[f64], t: &[f64], from: f64, (lo, hi): (f64, f64)) -> Check {
        let late: Vec<f64> = v
            .iter()
            .zip(t)
            .filter(|(_, t)| **t >= from)
            .map(|(v, _)| *v)
            .collect();
        let k = late.len() as f64;
        Check {
            mean: late.iter().sum::<f64>() / k,
            inside: late.iter().filter(|v| (lo..=hi).contains(*v)).count() as f64 / k,
            lo,
            hi,
        }
    }

    fn mean_inside(&self) -> bool {
        (self.lo..=self.hi).contains(&self.mean)
    }

    fn passes(&self) -> bool {
        self.inside >= MIN_INSIDE && self.mean_inside()
    }
}

impl std::fmt::Display for Check {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "mean {:.3}, {:.1} % of steps inside [{:.3}, {:.3}]",
            self.mean,
            100.0 * self.inside,
            self.lo,
            self.hi
        )
    }
}

impl Averages {
    fn nees(&self, from: f64) -> Check {
        Check::new(&self.nees, &self.t, from, band(4, self.runs))
    }

    fn nis(&self, j: usize, from: f64) -> Check {
        Check::new(&self.nis[j], &self.t, from, band(1, self.runs))
    }

    fn table(&self, name: &str, from: f64) -> String {
        let mut s = format!("{name} (t ≥ {from} s):\n  NEES   {}\n", self.nees(from));
        for (j, sensor) in SENSOR_NAMES.iter().enumerate() {
            s += &format!("  NIS {sensor:5} {}\n", self.nis(j, from));
        }
        s
    }
}

#[test]
fn bands_agree_with_the_crates_wilson_hilferty_quantiles() {
    for &(dof, lo, hi) in &CHI2 {
        assert!((chi2_quantile(0.025, dof) / lo - 1.0).abs() < 2e-4, "{dof}");
        assert!((chi2_quantile(0.975, dof) / hi - 1.0).abs() < 2e-4, "{dof}");
    }
    let (lo, hi) = band(4, RUNS);
    assert!((lo - 3.755_892).abs() < 1e-6 && (hi - 4.251_685).abs() < 1e-6);
}

#[test]
fn the_filter_is_consistent_when_the_truth_follows_its_own_model() {
    let a = monte_carlo(&Params::default(), Truth::WhiteJerk, RUNS);
    // X(0) is drawn from the filter's prior, so there is no transient: every step counts.
    let table = a.table("white-jerk truth, paper filter", 0.0);
    println!("{table}");
    assert!(a.nees(0.0).passes(), "{table}");
    for j in 0..4 {
        assert!(a.nis(j, 0.0).passes(), "{table}");
    }
}

#[test]
fn a_wrong_r_or_q_makes_the_test_fail() {
    // GPS noise assumed twice the true one: GPS NIS ≈ 0.5, the NEES too small.
    let mut p = Params::default();
    p.filter.gps_var = [200.0, 200.0];
    let a = monte_carlo(&p, Truth::WhiteJerk, FEW);
    let table = a.table("white-jerk truth, GPS R × 2", 0.0);
    println!("{table}");
    for j in 0..2 {
        let c = a.nis(j, 0.0);
        assert!(!c.passes() && c.mean < c.lo, "{table}");
    }
    assert!(!a.nees(0.0).passes(), "{table}");
    // Jerk density assumed ten times too small: the filter trusts its kinematics, NEES ≫ 4.
    let mut p = Params::default();
    p.filter.jerk_psd = TRUE_JERK_PSD / 10.0;
    let a = monte_carlo(&p, Truth::WhiteJerk, FEW);
    let table = a.table("white-jerk truth, Q ÷ 10", 0.0);
    println!("{table}");
    let c = a.nees(0.0);
    assert!(!c.passes() && c.mean > 2.0 * c.hi, "{table}");
}

#[test]
fn the_paper_preset_nis_is_consistent_and_its_nees_is_optimistic() {
    let p = Params::default();
    let a = monte_carlo(&p, Truth::Paper, RUNS);
    let settle = p.scenario.settle;
    let table = a.table("paper preset", settle) + &a.table("paper preset", 100.0);
    println!("{table}");
    // GPS 1, GPS 2 and the barometer: consistent after the settling time.
    for j in 0..3 {
        assert!(a.nis(j, settle).passes(), "{table}");
    }
    // The accelerometer: inside on average, but not at 95 % of the steps (the sinusoid's
    // deterministic jerk); measured 1.028 and 88 %.
    let acc = a.nis(3, settle);
    assert!(acc.mean_inside() && acc.mean > 1.0, "{table}");
    assert!((0.8..0.95).contains(&acc.inside), "{table}");
    // NEES: far off during the transient from the 1500 m start ...
    let (_, hi) = band(4, RUNS);
    assert!(a.nees[0] > 1e4 * hi && a.nees[500] > 5.0 * hi, "{table}");
    // ... and, once the start is forgotten, above the band but within 1.5× its top:
    // optimistic by about 25 %, not diverging (measured 5.3, 20 % of the steps inside).
    let late = a.nees(100.0);
    assert!(late.mean > hi && late.mean < 1.5 * hi, "{table}");
    assert!(late.inside < 0.5, "{table}");
}

/// The numbers in the module documentation: `cargo test --release --test consistency --
/// --ignored --nocapture`.
#[test]
#[ignore]
fn print_the_table() {
    let p = Params::default();
    let a = monte_carlo(&p, Truth::Paper, RUNS);
    for from in [0.0, 50.0, 100.0, 150.0] {
        println!("{}", a.table("paper preset", from));
    }
    let at: Vec<String> = [0.0, 1.0, 5.0, 10.0, 20.0, 50.0, 100.0, 150.0, 200.0]
        .iter()
        .map(|t| format!("{t} s: {:.2}", a.nees[(t / p.scenario.dt).round() as usize]))
        .collect();
    println!("paper preset NEES at {}\n", at.join(", "));
    let mut q = p.clone();
    q.filter.x0 = [500.0, 1.0, 0.0, 0.0];
    let a = monte_carlo(&q, Truth::Paper, RUNS);
    println!("{}", a.table("paper preset started at the truth", 100.0));
    for jerk in [2e-4, 1e-3, 1e-2] {
        let mut q = p.clone();
        q.filter.jerk_psd = jerk;
        let a = monte_carlo(&q, Truth::Paper, RUNS);
        println!(
            "{}",
            a.table(&format!("paper preset, jerk density {jerk}"), 50.0)
        );
    }
    let a = monte_carlo(&p, Truth::WhiteJerk, RUNS);
    println!("{}", a.table("white-jerk truth", 0.0));
    for (name, gps, jerk) in [
        ("GPS R × 2", 200.0, 1e-4),
        ("GPS R ÷ 2", 50.0, 1e-4),
        ("Q × 10", 100.0, 1e-3),
        ("Q ÷ 10", 100.0, 1e-5),
    ] {
        let mut q = p.clone();
        q.filter.gps_var = [gps; 2];
        q.filter.jerk_psd = jerk;
        let a = monte_carlo(&q, Truth::WhiteJerk, RUNS);
        println!("{}", a.table(&format!("white-jerk truth, {name}"), 0.0));
    }
}
