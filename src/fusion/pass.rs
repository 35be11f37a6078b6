//! The filter pass over a log's measurements: one [`crate::estimator::Pass`] epoch per distinct
//! time, each measurement fused with its sensor's noise and gate, a re-initialisation after a
//! sustained rejection of every height, the innovation log-likelihood, and the accept / reject /
//! reset decisions (which the noise fit replays with the parameters it tries). A measurement
//! with a dead zone (the baro in ground effect) is fused as the one whose innovation is the
//! dead-zoned one.

use super::ground::{self, dead_zone};
use super::sensors::Prepared;
use super::{FusedEpoch, InnovationRecord};
use crate::error::{Error, Result};
use crate::estimator::{AltitudeFilter, Epochs, Estimate, Innovation, Pass};
use crate::model::{observation_row, Mat4, Measurement, ProcessModel, State, NX};
use crate::params::Params;

/// The upper triangle of P past P₀₀, row by row (P₀₀ is in the output row): the estimator's
/// own order with its first entry left out.
const UPPER: &[(usize, usize)] = crate::estimator::pass::UPPER.split_at(1).1;

/// A log pass's epochs, kept as the output rows themselves ([`FusedEpoch`]: the filtered mean,
/// P₀₀, and the smoothed altitude the smoother fills in) plus, per epoch, the rest of the upper
/// triangle of P, the step into it and its segment flag: every number once.
#[derive(Debug, Default)]
pub(super) struct LogEpochs {
    pub rows: Vec<FusedEpoch>,
    rest: Vec<Rest>,
}

#[derive(Debug, Clone, Copy)]
struct Rest {
    dt: f64,
    p: [f64; 9],
    new_segment: bool,
}

impl LogEpochs {
    fn with_capacity(n: usize) -> LogEpochs {
        LogEpochs {
            rows: Vec::with_capacity(n),
            rest: Vec::with_capacity(n),
        }
    }
}

impl Epochs for LogEpochs {
    fn keep(&mut self, t: f64, dt: f64, new_segment: bool, e: &Estimate<NX>) {
        self.rows.push(FusedEpoch {
            t,
            h: e.x[0],
            v: e.x[1],
            a: e.x[2],
            b: e.x[3],
            p_hh: e.p[(0, 0)],
            h_smooth: None,
            p_hh_smooth: None,
            h_rel: 0.0,
            h_ref: None,
            h_agl: None,
            h_agl_sigma: None,
        });
        self.rest.push(Rest {
            dt,
            p: std::array::from_fn(|k| {
                let (i, j) = UPPER[k];
                e.p[(i, j)]
            }),
            new_segment,
        });
    }
    fn len(&self) -> usize {
        self.rows.len()
    }
    fn step(&self, k: usize) -> (f64, f64, bool) {
        (self.rows[k].t, self.rest[k].dt, self.rest[k].new_segment)
    }
    fn posterior(&self, k: usize) -> Estimate<NX> {
        let (row, rest) = (&self.rows[k], &self.rest[k]);
        let mut p = Mat4::zeros();
        p[(0, 0)] = row.p_hh;
        for (v, &(i, j)) in rest.p.iter().zip(UPPER) {
            p[(i, j)] = *v;
            p[(j, i)] = *v;
        }
        Estimate {
            x: State::new(row.h, row.v, row.a, row.b),
            p,
        }
    }
    fn smoothed(&mut self, k: usize, e: &Estimate<NX>) {
        self.rows[k].h_smooth = Some(e.x[0]);
        self.rows[k].p_hh_smooth = Some(e.p[(0, 0)]);
    }
}

impl LogEpochs {
    /// The output rows, with `h_rel` set against the take-off plane at `h_b`.
    pub fn into_rows(self, h_b: f64) -> Vec<FusedEpoch> {
        let mut rows = self.rows;
        for r in &mut rows {
            r.h_rel = r.h_smooth.unwrap_or(r.h) - h_b;
        }
        rows
    }
}

/// What the gate decided for one measurement (held fixed when fitting).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Decision {
    /// Not fused: the filter had not started (no height measurement yet).
    Skip,
    Accept,
    Reject,
    /// Re-initialised the height from this measurement.
    Reset,
}

/// The output of one filter pass.
pub(super) struct LogPass {
    /// One per epoch (with `keep`): the output rows and what the smoother needs besides.
    pub epochs: LogEpochs,
    /// One per fused measurement (with `keep`).
    pub innovations: Vec<InnovationRecord>,
    /// One per measurement (without `replay`).
    pub decisions: Vec<Decision>,
    /// `−½ Σ (ln 2πs + y²/s)` over the accepted measurements that were not resets.
    pub log_likelihood: f64,
    /// The estimator's restarts after a step too long for the model, as warnings.
    pub restarts: Vec<String>,
    /// Baro innovations the ground-effect dead zone changed ([`super::ground::dead_zone`]).
    pub dead_zoned: usize,
}

/// The estimate a height `h` starts or re-initialises the filter at: v = a = 0, bias `b`,
/// P = diag(`fusion.initVar`).
fn initial_estimate(h: f64, b: f64, params: &Params) -> Result<Estimate<NX>> {
    let v = params.fusion.init_var;
    Estimate::new(
        State::new(h, 0.0, 0.0, b),
        Mat4::from_diagonal(&State::from(v)),
    )
}

/// The decision of the gate on a fresh run: accepted, or rejected, or, for a height rejected
/// when no height has been accepted for `reset_after` s (`since_accept`), a reset.
fn gate_decision(accepted: bool, height: bool, since_accept: f64, reset_after: f64) -> Decision {
    if accepted {
        Decision::Accept
    } else if height && since_accept >= reset_after {
        Decision::Reset
    } else {
        Decision::Reject
    }
}

/// Makes the update `inn` of measurement `m` follow a replayed decision: a measurement the
/// replay accepts is fused even where this run's gate would not, one it rejects is undone (the
/// estimate put back to `before`); a reset is done by the caller.
fn replay_decision(
    p: &mut Pass<LogEpochs>,
    m: &Measurement,
    d: Decision,
    before: &Estimate<NX>,
    inn: &mut Innovation,
) -> Result<()> {
    match d {
        Decision::Accept | Decision::Skip if !inn.accepted => *inn = p.fuse_gated(m, None)?,
        Decision::Reject if inn.accepted => {
            p.restore(*before);
            inn.accepted = false;
        }
        _ => {}
    }
    Ok(())
}

/// Runs the filter over the measurements. With `replay`, the decisions are taken from it
/// instead of the gate; with `keep`, epochs and innovations are stored.
pub(super) fn filter_pass(
    prep: &Prepared,
    params: &Params,
    replay: Option<&[Decision]>,
    keep: bool,
) -> Result<LogPass> {
    let model: ProcessModel = params.process_model()?;
    let reset_after = params.fusion.reset_after;
    let n = prep.events.len();
    let mut pass: Option<Pass<LogEpochs>> = None;
    let mut innovations = Vec::with_capacity(if keep { n } else { 0 });
    let mut decisions = Vec::with_capacity(if replay.is_none() { n } else { 0 });
    let mut ll = 0.0;
    let mut last_height_accept = f64::NEG_INFINITY;
    let mut dead_zoned = 0usize;
    let ln2pi = (2.0 * std::f64::consts::PI).ln();
    for (k, ev) in prep.events.iter().enumerate() {
        let channel = &prep.channels[usize::from(ev.channel)];
        let sensor = channel.sensor;
        let mut m = Measurement {
            kind: sensor.kind(),
            z: ev.z,
            r: sensor.variance(ev, channel.index, params),
        };
        let decided = replay.and_then(|d| d.get(k).copied());
        let height = sensor.height(ev.z, 0.0, params);
        // Start at the first height measurement.
        let p = match pass.as_mut() {
            Some(p) => p,
            None => {
                let Some(h) = height.filter(|_| decided != Some(Decision::Skip)) else {
                    if replay.is_none() {
                        decisions.push(Decision::Skip);
                    }
                    continue;
                };
                let est = initial_estimate(h, 0.0, params)?;
                let filter =
                    AltitudeFilter::new(model, est.x, est.p, params.filter.baro_scale, None)?;
                last_height_accept = ev.t;
                pass.insert(Pass::new(filter, keep.then(|| LogEpochs::with_capacity(n))))
            }
        };
        if p.time() != Some(ev.t) {
            p.epoch(ev.t)?;
        }
        let before = *p.estimate();
        // Only within the dead zone's own height of the take-off plane: above it the ground is
        // too far for a propwash offset of that size.
        let low = |x: f64| {
            prep.takeoff
                .is_some_and(|tk| x - tk.h_zero < ground::zone_height(params))
        };
        if let Some(dz) = sensor.dead_zone(ev, params).filter(|_| low(before.x[0])) {
            // The dead zone on the innovation y = z − Hx̂⁻, as a measurement that gives it.
            let predicted = observation_row(m.kind, params.filter.baro_scale).dot(&before.x);
            let y = m.z - predicted;
            let kept = dead_zone(y, dz);
            if kept != y {
                m.z = predicted + kept;
                dead_zoned += 1;
            }
        }
        let mut inn = p.fuse_gated(&m, sensor.gate(params))?;
        let decision = match decided {
            Some(d) => {
                replay_decision(p, &m, d, &before, &mut inn)?;
                d
            }
            None => gate_decision(
                inn.accepted,
                height.is_some(),
                ev.t - last_height_accept,
                reset_after,
            ),
        };
        let reset = decision == Decision::Reset;
        if reset {
            // Re-initialise the height from this measurement, keeping the bias and its variance.
            let b = before.x[3];
            let h = sensor.height(ev.z, b, params).unwrap_or(before.x[0]);
            let mut est = initial_estimate(h, b, params)?;
            est.p[(3, 3)] = before.p[(3, 3)];
            p.restart(Estimate::new(est.x, est.p)?);
            // From the measurement as it is: the dead zone was on the innovation before.
            m.z = ev.z;
            inn.accepted = p.fuse_gated(&m, None)?.accepted;
        }
        if inn.accepted && height.is_some() {
            last_height_accept = ev.t;
        }
        if inn.accepted && !reset {
            ll -= 0.5 * (ln2pi + inn.s.ln() + inn.nis);
        }
        if replay.is_none() {
            decisions.push(decision);
        }
        if keep {
            innovations.push(InnovationRecord {
                t: ev.t,
                sensor: usize::from(ev.channel),
                y: inn.y,
                s: inn.s,
                nis: inn.nis,
                accepted: inn.accepted,
                reset,
            });
        }
    }
    let Some(pass) = pass else {
        return Err(Error::NothingToFuse(
            "it has no GPS fix and no usable barometer sample, so there is no height to fuse"
                .into(),
        ));
    };
    let restarts = pass
        .restarts()
        .iter()
        .map(|r| format!("filter: {r}"))
        .collect();
    Ok(LogPass {
        restarts,
        epochs: pass.finish().unwrap_or_default(),
        innovations,
        decisions,
        log_likelihood: ll,
        dead_zoned,
    })
}
