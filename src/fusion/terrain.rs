//! Height above ground: a one-state terrain filter and its Rauch–Tung–Striebel smoother, run
//! after the main smoother on the rangefinder's vertical distances
//! ([`super::sensors::range`]), as both autopilots have done beside their main filter (PX4
//! EKF2's `terrain_estimator.cpp` before 1.14; ArduPilot EKF3's single-state
//! `EstimateTerrainOffset`).
//!
//! ## Model
//!
//! State g: the ground's height under the vehicle in the fused height's own frame, so that the
//! height above ground is `h_agl = ĥ − g`. A random walk, `g_{k+1} = g_k + w`,
//! `w ~ N(0, q·Δt)`. Both autopilots grow the terrain variance with (gradient × horizontal
//! speed)² (PX4 `EKF2_TERR_GRAD` 0.5 plus `EKF2_TERR_NOISE` 5 m/s; ArduPilot `EK3_TERR_GRAD`
//! 0.1); the logs give altfuse no horizontal velocity, and PX4's defaults grow the variance by
//! tens of m² per second, which puts the range innovations' NIS far below 1 on a real flight.
//! So q is **fitted to the data**: the value that maximises the range innovations'
//! log-likelihood `−½ Σ (ln s + y²/s)` (golden-section search on ln q over
//! [`TERRAIN_PSD_BOUNDS`]), as `--fit` does for the main filter's noise. (A moment estimate
//! from the spread of z's increments at two lags was tried first: a real z drifts smoothly, not
//! as a random walk, and a q fitted at lags of seconds made the one-step NIS 0.3 on the real
//! log, one at lags of a sample drowned in the range noise on the synthetic one.) With fewer
//! than [`MIN_FIT_SAMPLES`] samples q = [`TERRAIN_PSD`] = (0.1 · 5 m/s)² (ArduPilot's gradient
//! at a typical survey speed). q covers the terrain's own change and the
//! drift of the fused height's error, which g absorbs as well.
//!
//! Measurement: `z = ĥ(t) − d_v` (ĥ the smoothed altitude interpolated at the sample time,
//! d_v the vertical range) with row 1 and R the rangefinder's variance. The fused height's
//! error e is common to ĥ and to every z, so g absorbs it and `h_agl = ĥ − ĝ` does not carry
//! it: `σ(h_agl) = √P_gg` (the smoothed variance), not `√(P_hh + P_gg)`.
//!
//! Gate and reset: an innovation beyond [`TERRAIN_GATE_SIGMA`] σ (PX4 `EKF2_RNG_GATE`,
//! ArduPilot `EK3_RNG_I_GATE`, both 5) is rejected; when every sample has been rejected for
//! [`TERRAIN_RESET_S`] (the vehicle went over a step: a roof, a wall), the state restarts at
//! the first sample of that run of rejections (where the ground changed), g = z with P = R, the
//! run is fused again from there, and the smoother does not smooth across the restart.
//!
//! Where no sample has been accepted yet, h_agl is empty; past the last sample it is the last
//! estimate with a σ that grows with the random walk.

use super::sensors::range::RangeSet;
use super::{AboveGround, FusedEpoch};
use crate::error::{Error, Result};
use serde::Serialize;

/// The terrain random walk's variance growth q (m²/s) where the data cannot measure it:
/// (0.1 · 5 m/s)², ArduPilot's `EK3_TERR_GRAD` at a typical horizontal speed.
pub const TERRAIN_PSD: f64 = 0.25;
/// The bounds of the measured q (m²/s).
pub const TERRAIN_PSD_BOUNDS: (f64, f64) = (1e-4, 25.0);
/// Steps of the golden-section search for q (each narrows ln q by 0.618).
pub const Q_SEARCH_STEPS: usize = 30;
/// Fewest range samples q is fitted on.
pub const MIN_FIT_SAMPLES: usize = 30;
/// The range innovation gate of the terrain filter (standard deviations).
pub const TERRAIN_GATE_SIGMA: f64 = 5.0;
/// After this long (s) with every range sample rejected, the terrain state restarts.
pub const TERRAIN_RESET_S: f64 = 1.0;

/// What the terrain filter (or, under `--height-ref range`, the main filter) made of the
/// rangefinder.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "camelCase")]
pub struct RangefinderSummary {
    /// The rangefinder stream used.
    pub name: String,
    /// `"terrain filter"`, or `"height reference"` under `--height-ref range`.
    pub fused_in: String,
    /// Samples offered to the filter (after the rejections below).
    pub measurements: usize,
    /// Of those, accepted by the gate.
    pub accepted: usize,
    /// Rejected by the gate.
    pub rejected: usize,
    /// Restarts of the terrain state (resets of the main filter under `range`).
    pub resets: usize,
    /// Mean NIS of the accepted samples (about 1 for a consistent filter).
    pub mean_nis: f64,
    /// Samples left out before the filter, by reason.
    pub left_out: super::sensors::range::RangeRejections,
    /// The noise σ̂ measured from the data (m), when there were enough samples.
    pub noise_sigma: Option<f64>,
    /// Where R came from.
    pub noise_source: String,
    /// The times (s) the terrain state restarted (a step in the ground): the height above
    /// ground is not interpolated across one.
    pub restarts: Vec<f64>,
    /// The terrain filter's random-walk q (m²/s); `None` under `--height-ref range`.
    pub terrain_psd: Option<f64>,
    /// Where q came from.
    pub terrain_psd_source: Option<String>,
}

/// The terrain filter's output: per epoch the height above ground and its 1σ (None before the
/// first accepted sample), and the summary.
pub(super) struct Terrain {
    pub agl: Vec<Option<AboveGround>>,
    pub summary: RangefinderSummary,
}

/// One node of the terrain pass: an epoch or a range sample.
#[derive(Clone, Copy)]
struct Node {
    t: f64,
    g: f64,
    p: f64,
    /// The state restarted here (no smoothing across).
    restart: bool,
    /// Index of the epoch this node is, if it is one.
    epoch: Option<usize>,
}

/// The altitude `epochs` give at `t` (smoothed where present), linearly interpolated; `k` is a
/// cursor moving forward; `None` outside their span.
fn height_at(epochs: &[FusedEpoch], k: &mut usize, t: f64) -> Option<f64> {
    let best = |e: &FusedEpoch| e.h_best;
    let first = epochs.first()?;
    if t < first.t || t > epochs.last()?.t {
        return None;
    }
    while *k + 1 < epochs.len() && epochs[*k + 1].t <= t {
        *k += 1;
    }
    let a = &epochs[*k];
    match epochs.get(*k + 1) {
        Some(b) if t > a.t => {
            let w = (t - a.t) / (b.t - a.t);
            Some(best(a) + w * (best(b) - best(a)))
        }
        _ => Some(best(a)),
    }
}

/// One range measurement of the terrain: z = ĥ(t) − d_v and its variance.
#[derive(Clone, Copy)]
struct Obs {
    t: f64,
    z: f64,
    var: f64,
}

/// The forward pass at one q: the nodes, the counts and the innovation log-likelihood.
struct Forward {
    nodes: Vec<Node>,
    measurements: usize,
    accepted: usize,
    rejected: usize,
    resets: usize,
    nis_sum: f64,
    nis_n: usize,
    /// `−½ Σ (ln s + y²/s)` over the gated, accepted updates (2π left out).
    ll: f64,
}

/// The terrain filter forward over the epochs and the observations, with random walk `q`.
fn forward(epochs: &[FusedEpoch], obs: &[Obs], q: f64, keep: bool) -> Forward {
    let mut f = Forward {
        nodes: Vec::with_capacity(if keep { epochs.len() + obs.len() } else { 0 }),
        measurements: 0,
        accepted: 0,
        rejected: 0,
        resets: 0,
        nis_sum: 0.0,
        nis_n: 0,
        ll: 0.0,
    };
    let mut state: Option<(f64, f64, f64)> = None; // (t, g, P)
    let mut last_accept = f64::NEG_INFINITY;
    let (mut i, mut j) = (0usize, 0usize);
    // Where the current run of rejections began: (epoch index, sample index, nodes, measurements,
    // rejected) then. A restart goes back there: the ground changed at the first rejection, not
    // a second later.
    let mut run: Option<(usize, usize, usize, usize, usize)> = None;
    let mut force_restart = false;
    let gate2 = TERRAIN_GATE_SIGMA * TERRAIN_GATE_SIGMA;
    let predict = |s: (f64, f64, f64), t: f64| (t, s.1, s.2 + q * (t - s.0).max(0.0));
    while i < epochs.len() || j < obs.len() {
        // Range samples at an epoch's time come first, so that the epoch holds their update.
        let take_sample = j < obs.len() && (i >= epochs.len() || obs[j].t <= epochs[i].t);
        if !take_sample {
            let e = &epochs[i];
            if let Some(s) = state {
                let s = predict(s, e.t);
                state = Some(s);
                if keep {
                    f.nodes.push(Node {
                        t: e.t,
                        g: s.1,
                        p: s.2,
                        restart: false,
                        epoch: Some(i),
                    });
                }
            }
            i += 1;
            continue;
        }
        let v = obs[j];
        j += 1;
        f.measurements += 1;
        let restart = match state {
            None => {
                f.accepted += 1;
                true
            }
            Some(_) if force_restart => {
                force_restart = false;
                true
            }
            Some(s) => {
                let (t, g, p) = predict(s, v.t);
                let sv = p + v.var;
                let y = v.z - g;
                let nis = y * y / sv;
                if nis <= gate2 {
                    let k = p / sv;
                    // Scalar Joseph form: (1 − k)²P + k²R, never negative.
                    let p_new = (1.0 - k) * (1.0 - k) * p + k * k * v.var;
                    state = Some((t, g + k * y, p_new));
                    f.accepted += 1;
                    f.nis_sum += nis;
                    f.nis_n += 1;
                    f.ll -= 0.5 * (sv.ln() + nis);
                    last_accept = v.t;
                    run = None;
                    false
                } else {
                    if run.is_none() {
                        run = Some((i, j - 1, f.nodes.len(), f.measurements - 1, f.rejected));
                    }
                    f.rejected += 1;
                    state = Some((t, g, p));
                    match run {
                        Some((ri, rj, rn, rm, rr)) if v.t - last_accept >= TERRAIN_RESET_S => {
                            // Back to the run's first sample, which restarts the state.
                            f.nodes.truncate(rn);
                            (i, j, f.measurements, f.rejected) = (ri, rj, rm, rr + 1);
                            f.resets += 1;
                            run = None;
                            force_restart = true;
                            continue;
                        }
                        _ => false,
                    }
                }
            }
        };
        if restart {
            state = Some((v.t, v.z, v.var));
            last_accept = v.t;
        }
        if let (true, Some(s)) = (keep, state) {
            f.nodes.push(Node {
                t: v.t,
                g: s.1,
                p: s.2,
                restart,
                epoch: None,
            });
        }
    }
    f
}

/// The q (m²/s) that maximises the range innovations' likelihood: golden-section search on
/// ln q over [`TERRAIN_PSD_BOUNDS`] ([`Q_SEARCH_STEPS`] steps).
fn fit_psd(epochs: &[FusedEpoch], obs: &[Obs]) -> f64 {
    let ll = |x: f64| forward(epochs, obs, x.exp(), false).ll;
    let (mut a, mut b) = (TERRAIN_PSD_BOUNDS.0.ln(), TERRAIN_PSD_BOUNDS.1.ln());
    let r = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (ll(c), ll(d));
    for _ in 0..Q_SEARCH_STEPS {
        if fc >= fd {
            b = d;
            (d, fd) = (c, fc);
            c = b - r * (b - a);
            fc = ll(c);
        } else {
            a = c;
            (c, fc) = (d, fd);
            d = a + r * (b - a);
            fd = ll(d);
        }
    }
    (0.5 * (a + b)).exp()
}

/// Runs the terrain filter and smoother over `epochs` with the rangefinder `set`.
pub(super) fn terrain(epochs: &[FusedEpoch], set: &RangeSet) -> Result<Terrain> {
    let mut cursor = 0usize;
    let mut obs = Vec::with_capacity(set.samples.len());
    for v in &set.samples {
        let Some(h) = height_at(epochs, &mut cursor, v.t) else {
            continue;
        };
        let z = h - v.z;
        if !(z.is_finite() && v.var > 0.0 && v.var.is_finite()) {
            return Err(Error::NonFinite(format!(
                "a terrain measurement ({} at {:.3} s)",
                set.name, v.t
            )));
        }
        obs.push(Obs {
            t: v.t,
            z,
            var: v.var,
        });
    }
    let (q, psd_source) = if obs.len() >= MIN_FIT_SAMPLES {
        let q = fit_psd(epochs, &obs);
        (
            q,
            format!(
                "{q:.3e} m²/s, the maximum likelihood of {} range innovations",
                obs.len()
            ),
        )
    } else {
        (
            TERRAIN_PSD,
            format!(
                "{TERRAIN_PSD} m²/s (too few samples to fit: ArduPilot EK3_TERR_GRAD 0.1 at 5 m/s)"
            ),
        )
    };
    let Forward {
        mut nodes,
        measurements,
        accepted,
        rejected,
        resets,
        nis_sum,
        nis_n,
        ..
    } = forward(epochs, &obs, q, true);
    let restarts: Vec<f64> = nodes
        .iter()
        .skip(1)
        .filter(|n| n.restart)
        .map(|n| n.t)
        .collect();
    // Rauch–Tung–Striebel, backwards within each segment: P⁻ = P_k + qΔt, C = P_k/P⁻,
    // g_k ← g_k + C(g_{k+1} − g_k), P_k ← P_k + C²(P_{k+1} − P⁻).
    for k in (0..nodes.len().saturating_sub(1)).rev() {
        let next = nodes[k + 1];
        if next.restart {
            continue;
        }
        let cur = &mut nodes[k];
        let prior = cur.p + q * (next.t - cur.t).max(0.0);
        if prior <= 0.0 {
            continue;
        }
        let c = cur.p / prior;
        cur.g += c * (next.g - cur.g);
        cur.p = (cur.p + c * c * (next.p - prior)).max(0.0);
    }
    let mut agl = vec![None; epochs.len()];
    for n in &nodes {
        if let Some(k) = n.epoch {
            let e = &epochs[k];
            let (a, var) = (e.h_best - n.g, n.p);
            if !(a.is_finite() && var.is_finite() && var >= 0.0) {
                return Err(Error::NonFinite(format!(
                    "the height above ground at {:.3} s",
                    e.t
                )));
            }
            agl[k] = Some(AboveGround {
                h: a,
                sigma: var.sqrt(),
            });
        }
    }
    Ok(Terrain {
        agl,
        summary: RangefinderSummary {
            name: set.name.clone(),
            fused_in: "terrain filter".into(),
            measurements,
            accepted,
            rejected,
            resets,
            mean_nis: if nis_n > 0 {
                nis_sum / nis_n as f64
            } else {
                0.0
            },
            left_out: set.rejected,
            noise_sigma: set.sigma,
            noise_source: set.noise_source.clone(),
            restarts,
            terrain_psd: Some(q),
            terrain_psd_source: Some(psd_source),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fusion::Vertical;

    fn epoch(t: f64, h: f64) -> FusedEpoch {
        FusedEpoch {
            t,
            h,
            v: 0.0,
            a: 0.0,
            b: 0.0,
            p_hh: 1.0,
            h_best: h,
            p_hh_best: 1.0,
            h_rel: h,
        }
    }

    /// A rangefinder stream `name` of the vertical ranges `samples`, nothing left out.
    fn ranges(name: &str, samples: Vec<Vertical>) -> RangeSet {
        RangeSet {
            name: name.into(),
            samples,
            rejected: Default::default(),
            sigma: None,
            noise_source: String::new(),
            warnings: Vec::new(),
        }
    }

    /// The smoother is the batch solution. With the q it reports, the RTS estimate at every
    /// epoch equals the minimiser of `Σ (z_i − g_i)²/R_i + Σ (g_{k+1} − g_k)²/(qΔt_k)` over
    /// every node from the first sample on, and its variance the diagonal of that problem's
    /// inverse information matrix: a dense solve (nalgebra), not a recursion.
    #[test]
    fn the_smoothed_ground_is_the_batch_least_squares_solution() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(21);
        let noise = Normal::new(0.0, 0.05).unwrap();
        let height = |t: f64| 30.0 + 2.0 * (0.3 * t).sin();
        let ground = |t: f64| 0.5 * (0.2 * t).sin() + 0.02 * t;
        // Epochs at 10 Hz, range samples at 5 Hz between them, from 1 s on.
        let epochs: Vec<FusedEpoch> = (0..=200)
            .map(|k| epoch(k as f64 / 10.0, height(k as f64 / 10.0)))
            .collect();
        let samples: Vec<Vertical> = (0..90)
            .map(|k| {
                let t = 1.05 + k as f64 / 5.0;
                Vertical {
                    t,
                    z: height(t) - ground(t) + noise.sample(&mut rng),
                    var: 0.05 * 0.05,
                }
            })
            .collect();
        let out = terrain(&epochs, &ranges("distance_sensor", samples.clone())).unwrap();
        assert_eq!(out.summary.accepted, 90);
        assert_eq!(out.summary.resets, 0);
        let q = out.summary.terrain_psd.unwrap();
        assert!(
            q > TERRAIN_PSD_BOUNDS.0 && q < TERRAIN_PSD_BOUNDS.1,
            "q {q}"
        );

        // The nodes in time order from the first sample on: (t, measurement, epoch index).
        let mut nodes: Vec<(f64, Option<&Vertical>, Option<usize>)> = samples
            .iter()
            .map(|v| (v.t, Some(v), None))
            .chain(
                epochs
                    .iter()
                    .enumerate()
                    .filter(|(_, e)| e.t > samples[0].t)
                    .map(|(k, e)| (e.t, None, Some(k))),
            )
            .collect();
        nodes.sort_by(|a, b| a.0.total_cmp(&b.0));
        let n = nodes.len();
        let mut info = nalgebra::DMatrix::<f64>::zeros(n, n);
        let mut rhs = nalgebra::DVector::<f64>::zeros(n);
        for (k, (_, v, _)) in nodes.iter().enumerate() {
            if let Some(v) = v {
                info[(k, k)] += 1.0 / v.var;
                // ĥ at a sample midway between two epochs: their mean (linear interpolation).
                let h = 0.5 * (height(v.t - 0.05) + height(v.t + 0.05));
                rhs[k] += (h - v.z) / v.var;
            }
            if k + 1 < n {
                let w = 1.0 / (q * (nodes[k + 1].0 - nodes[k].0));
                info[(k, k)] += w;
                info[(k + 1, k + 1)] += w;
                info[(k, k + 1)] -= w;
                info[(k + 1, k)] -= w;
            }
        }
        let cov = info.try_inverse().unwrap();
        let g = &cov * &rhs;
        let mut checked = 0;
        for (k, (_, _, epoch)) in nodes.iter().enumerate() {
            let Some(i) = epoch else { continue };
            let agl = out.agl[*i].unwrap();
            let g_rts = epochs[*i].h_best - agl.h;
            assert!(
                (g_rts - g[k]).abs() < 1e-6,
                "t {}: g {g_rts} against {}",
                epochs[*i].t,
                g[k]
            );
            assert!(
                (agl.sigma - cov[(k, k)].sqrt()).abs() < 1e-6,
                "t {}: σ {} against {}",
                epochs[*i].t,
                agl.sigma,
                cov[(k, k)].sqrt()
            );
            checked += 1;
        }
        assert_eq!(checked, 190);
        // Before the first sample there is no estimate.
        assert!(out.agl[..=10].iter().all(Option::is_none));
    }

    /// One wild range sample (a bird, a spike) is rejected by the gate and changes nothing:
    /// the state restarts only after [`TERRAIN_RESET_S`] of nothing but rejections, not at
    /// the first one.
    #[test]
    fn a_single_outlier_is_rejected_without_a_restart() {
        let epochs: Vec<FusedEpoch> = (0..=100).map(|k| epoch(k as f64 / 10.0, 30.0)).collect();
        let samples: Vec<Vertical> = (0..50)
            .map(|k| Vertical {
                t: 0.05 + k as f64 / 5.0,
                z: if k == 25 {
                    20.0
                } else {
                    30.0 + if k % 2 == 0 { 0.05 } else { -0.05 }
                },
                var: 0.05 * 0.05,
            })
            .collect();
        let out = terrain(&epochs, &ranges("RFND", samples)).unwrap();
        let s = &out.summary;
        assert_eq!((s.accepted, s.rejected, s.resets), (49, 1, 0), "{s:?}");
        assert!(s.restarts.is_empty(), "{:?}", s.restarts);
        // Around the spike at 5.05 s the height above ground stays the flat 30 m.
        for k in 45..=56 {
            let a = out.agl[k].unwrap();
            assert!((a.h - 30.0).abs() < 0.05, "t {}: {}", epochs[k].t, a.h);
        }
    }

    /// A step in the ground (onto a 10 m roof at 5 s, the range 30 → 20 m): the gate rejects
    /// the roof's samples for [`TERRAIN_RESET_S`], then the state restarts at the first of them
    /// (5.05 s, not a second later) and fuses the run again from there. Every sample is
    /// counted once (50), the first roof sample as the one rejection; the height above ground
    /// is 30 m before the step and 20 m after it.
    #[test]
    fn a_step_in_the_ground_restarts_the_state_at_its_first_sample() {
        let epochs: Vec<FusedEpoch> = (0..=100).map(|k| epoch(k as f64 / 10.0, 30.0)).collect();
        let samples: Vec<Vertical> = (0..50)
            .map(|k| {
                let t = 0.05 + k as f64 / 5.0;
                Vertical {
                    t,
                    z: if k < 25 { 30.0 } else { 20.0 } + if k % 2 == 0 { 0.05 } else { -0.05 },
                    var: 0.05 * 0.05,
                }
            })
            .collect();
        let out = terrain(&epochs, &ranges("RFND", samples)).unwrap();
        let s = &out.summary;
        assert_eq!(
            (s.measurements, s.accepted, s.rejected, s.resets),
            (50, 49, 1, 1),
            "{s:?}"
        );
        assert_eq!(s.restarts.len(), 1, "{:?}", s.restarts);
        assert!((s.restarts[0] - 5.05).abs() < 1e-9, "{:?}", s.restarts);
        // From the first sample to the last (none before the first: no estimate yet).
        let within = |e: &FusedEpoch| e.t >= 0.05 && e.t <= 9.85;
        for (k, e) in epochs.iter().enumerate().filter(|(_, e)| within(e)) {
            let want = if e.t < 5.05 { 30.0 } else { 20.0 };
            let a = out.agl[k].unwrap();
            assert!((a.h - want).abs() < 0.05, "t {}: {} not {want}", e.t, a.h);
        }
    }

    /// The fused altitude at `t` is interpolated between epochs, is an epoch's own at its time
    /// (the last one's included) and is none outside their span.
    #[test]
    fn the_height_between_epochs_is_interpolated_and_none_outside() {
        let epochs: Vec<FusedEpoch> = (0..=2).map(|k| epoch(k as f64, 10.0 * k as f64)).collect();
        let mut k = 0;
        let at: Vec<Option<f64>> = [-0.1, 0.0, 0.25, 1.0, 1.5, 2.0, 2.1]
            .iter()
            .map(|&t| height_at(&epochs, &mut k, t))
            .collect();
        assert_eq!(
            at,
            [
                None,
                Some(0.0),
                Some(2.5),
                Some(10.0),
                Some(15.0),
                Some(20.0),
                None
            ]
        );
    }

    /// A range sample that is not a number, or whose variance is not a positive finite
    /// number, stops the terrain filter with an error naming it, before it reaches the state.
    #[test]
    fn a_non_finite_range_sample_is_named() {
        let epochs: Vec<FusedEpoch> = (0..=20).map(|k| epoch(k as f64 / 10.0, 30.0)).collect();
        let set = |z: f64, var: f64| {
            let first = Vertical {
                t: 0.5,
                z: 30.0,
                var: 0.01,
            };
            ranges("RFND", vec![first, Vertical { t: 1.05, z, var }])
        };
        assert!(terrain(&epochs, &set(29.0, 0.01)).is_ok());
        for (z, var) in [
            (f64::NAN, 0.01),
            (29.0, 0.0),
            (29.0, f64::INFINITY),
            (f64::INFINITY, 0.01),
        ] {
            match terrain(&epochs, &set(z, var)) {
                Err(e) => assert!(
                    e.to_string()
                        .contains("a terrain measurement (RFND at 1.050 s)"),
                    "z {z}, R {var}: {e}"
                ),
                Ok(_) => panic!("z {z}, R {var} accepted"),
            }
        }
    }

    /// The altitude between two epochs is their linear interpolation; outside the span, none.
    #[test]
    fn the_height_between_epochs_is_linear() {
        let e = [epoch(0.0, 0.0), epoch(2.0, 10.0), epoch(3.0, 4.0)];
        let mut k = 0;
        assert_eq!(height_at(&e, &mut k, 0.5), Some(2.5));
        assert_eq!(height_at(&e, &mut k, 2.0), Some(10.0));
        assert_eq!(height_at(&e, &mut k, 2.75), Some(5.5));
        assert_eq!(height_at(&e, &mut k, 3.5), None);
        assert_eq!(height_at(&e, &mut 0, -0.1), None);
    }
}
