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

/// How many of [`UPPER`]'s entries an epoch's row holds until the smoother has passed it.
const IN_ROW: usize = 3;

/// The entries of [`UPPER`] kept beside the rows.
const BESIDE: usize = 9 - IN_ROW;

/// Epochs per block of [`LogEpochs::rest`].
const BLOCK: usize = 4096;

/// A log pass's epochs, kept as the output rows themselves ([`FusedEpoch`]: the filtered mean,
/// P₀₀, and the smoothed altitude the smoother fills in) plus the rest of the upper triangle of
/// P: every number once, in as little memory as the pass's output allows (the page's log worker
/// holds a one-hour log's 360 000 epochs; WebAssembly memory never shrinks).
///
/// * Until the smoother has passed an epoch, the three fields of its row that are only filled in
///   after smoothing (`h_best`, `p_hh_best`, `h_rel`) hold P₀₁, P₀₂ and P₀₃; the other six
///   entries are kept beside the rows, in blocks of [`BLOCK`] epochs (blocks fit in the gaps
///   the log's reading left, where one long vector would not). The smoother reads an epoch's
///   posterior before it writes its smoothed values, as [`Epochs::smoothed`] allows;
///   [`LogEpochs::into_rows`] sets all three fields.
/// * The step into an epoch is the difference of its time and the previous one's (the
///   filter's own step, the same subtraction), so it is not stored; the few epochs that start a
///   segment are listed by index.
#[derive(Debug, Default)]
pub(super) struct LogEpochs {
    pub rows: Vec<FusedEpoch>,
    rest: Vec<Vec<[f64; BESIDE]>>,
    /// The epochs that start a smoothing segment, in order.
    segments: Vec<usize>,
    /// Steps that are not the difference of the two times (none from a pass: kept so that
    /// [`Epochs::step`] returns whatever [`Epochs::keep`] was given).
    odd_steps: Vec<(usize, f64)>,
    /// The first epoch the smoother has passed (the number of epochs before it runs).
    smoothed_from: usize,
}

impl LogEpochs {
    fn with_capacity(n: usize) -> LogEpochs {
        LogEpochs {
            rows: Vec::with_capacity(n),
            rest: Vec::with_capacity(n.div_ceil(BLOCK)),
            ..LogEpochs::default()
        }
    }

    /// The step into epoch `k` as its time minus the previous one's (0 at the first).
    fn time_step(&self, k: usize) -> f64 {
        match k.checked_sub(1) {
            Some(j) => self.rows[k].t - self.rows[j].t,
            None => 0.0,
        }
    }
}

impl Epochs for LogEpochs {
    fn keep(&mut self, t: f64, dt: f64, new_segment: bool, e: &Estimate<NX>) {
        let k = self.rows.len();
        let p: [f64; 9] = std::array::from_fn(|m| {
            let (i, j) = UPPER[m];
            e.p[(i, j)]
        });
        self.rows.push(FusedEpoch {
            t,
            h: e.x[0],
            v: e.x[1],
            a: e.x[2],
            b: e.x[3],
            p_hh: e.p[(0, 0)],
            h_best: p[0],
            p_hh_best: p[1],
            h_rel: p[2],
        });
        if k % BLOCK == 0 {
            self.rest.push(Vec::with_capacity(BLOCK));
        }
        if let Some(block) = self.rest.last_mut() {
            block.push(std::array::from_fn(|m| p[IN_ROW + m]));
        }
        if new_segment {
            self.segments.push(k);
        }
        if dt.to_bits() != self.time_step(k).to_bits() {
            self.odd_steps.push((k, dt));
        }
        self.smoothed_from = k + 1;
    }
    fn len(&self) -> usize {
        self.rows.len()
    }
    fn step(&self, k: usize) -> (f64, f64, bool) {
        let dt = match self.odd_steps.binary_search_by_key(&k, |s| s.0) {
            Ok(i) => self.odd_steps[i].1,
            Err(_) => self.time_step(k),
        };
        (self.rows[k].t, dt, self.segments.binary_search(&k).is_ok())
    }
    fn posterior(&self, k: usize) -> Estimate<NX> {
        let row = &self.rows[k];
        let in_row = [row.h_best, row.p_hh_best, row.h_rel];
        let beside = self.rest[k / BLOCK][k % BLOCK];
        let mut p = Mat4::zeros();
        p[(0, 0)] = row.p_hh;
        for (v, &(i, j)) in in_row.iter().chain(&beside).zip(UPPER) {
            p[(i, j)] = *v;
            p[(j, i)] = *v;
        }
        Estimate {
            x: State::new(row.h, row.v, row.a, row.b),
            p,
        }
    }
    fn smoothed(&mut self, k: usize, e: &Estimate<NX>) {
        self.rows[k].h_best = e.x[0];
        self.rows[k].p_hh_best = e.p[(0, 0)];
        self.smoothed_from = self.smoothed_from.min(k);
    }
}

impl LogEpochs {
    /// The output rows, with `h_rel` set against the take-off plane at `h_b` (and the fields
    /// that held P's entries set: the filtered values where the smoother has not run).
    pub fn into_rows(self, h_b: f64) -> Vec<FusedEpoch> {
        let (from, mut rows) = (self.smoothed_from, self.rows);
        drop(self.rest);
        for (k, r) in rows.iter_mut().enumerate() {
            if k < from {
                (r.h_best, r.p_hh_best) = (r.h, r.p_hh);
            }
            r.h_rel = r.h_best - h_b;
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
    /// Per channel, its measurements skipped (before the filter started).
    pub skipped: Vec<usize>,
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
    run(prep, params, replay, keep, keep)
}

/// [`filter_pass`] storing the innovations but not the epochs (which are the most memory: the
/// noise matching reads only the innovations).
pub(super) fn innovations_pass(prep: &Prepared, params: &Params) -> Result<LogPass> {
    run(prep, params, None, true, false)
}

/// [`filter_pass`] keeping everything (the fusion's own pass), which consumes the measurements:
/// each one's innovation record is written where the measurement was (the two are the same
/// size, and collecting a `Vec`'s own iterator reuses its allocation), so the measurements and
/// the innovations are never in memory side by side. `prep.events` is left empty.
pub(super) fn consuming_pass(prep: &mut Prepared, params: &Params) -> Result<LogPass> {
    let events = std::mem::take(&mut prep.events);
    let mut runner = Runner::new(prep, &events, params, None, true)?;
    let mut failed = None;
    let innovations: Vec<InnovationRecord> = events
        .into_iter()
        .enumerate()
        .filter_map(|(k, ev)| {
            if failed.is_some() {
                return None;
            }
            runner.step(k, &ev).unwrap_or_else(|e| {
                failed = Some(e);
                None
            })
        })
        .collect();
    if let Some(e) = failed {
        return Err(e);
    }
    runner.finish(innovations)
}

fn run(
    prep: &Prepared,
    params: &Params,
    replay: Option<&[Decision]>,
    keep: bool,
    keep_epochs: bool,
) -> Result<LogPass> {
    let mut runner = Runner::new(prep, &prep.events, params, replay, keep_epochs)?;
    let mut innovations = Vec::with_capacity(if keep { prep.events.len() } else { 0 });
    for (k, ev) in prep.events.iter().enumerate() {
        if let Some(inn) = runner.step(k, ev)? {
            if keep {
                innovations.push(inn);
            }
        }
    }
    runner.finish(innovations)
}

/// The state of a filter pass between two measurements ([`Runner::step`]).
struct Runner<'a> {
    prep: &'a Prepared,
    params: &'a Params,
    model: ProcessModel,
    replay: Option<&'a [Decision]>,
    /// Room for the epochs when they are kept: one per distinct time.
    epochs: Option<usize>,
    pass: Option<Pass<LogEpochs>>,
    decisions: Vec<Decision>,
    skipped: Vec<usize>,
    ll: f64,
    last_height_accept: f64,
    dead_zoned: usize,
    /// ln 2π, of the log-likelihood.
    ln2pi: f64,
}

impl<'a> Runner<'a> {
    /// A pass over `events` (in time order) with the channels of `prep`.
    fn new(
        prep: &'a Prepared,
        events: &[super::sensors::Event],
        params: &'a Params,
        replay: Option<&'a [Decision]>,
        keep_epochs: bool,
    ) -> Result<Runner<'a>> {
        Ok(Runner {
            prep,
            params,
            model: params.process_model()?,
            replay,
            // Room for an epoch per distinct time (the events are in time order).
            epochs: keep_epochs.then(|| events.windows(2).filter(|w| w[0].t != w[1].t).count() + 1),
            pass: None,
            decisions: Vec::with_capacity(if replay.is_none() { events.len() } else { 0 }),
            skipped: vec![0; prep.channels.len()],
            ll: 0.0,
            last_height_accept: f64::NEG_INFINITY,
            dead_zoned: 0,
            ln2pi: (2.0 * std::f64::consts::PI).ln(),
        })
    }

    /// Fuses measurement `k`, `ev`: its record, or `None` when it is skipped (before the first
    /// height measurement).
    fn step(&mut self, k: usize, ev: &super::sensors::Event) -> Result<Option<InnovationRecord>> {
        let (prep, params) = (self.prep, self.params);
        let channel = &prep.channels[usize::from(ev.channel)];
        let sensor = channel.sensor;
        let mut m = Measurement {
            kind: sensor.kind(),
            z: ev.z,
            r: sensor.variance(ev, channel.index, params),
        };
        let decided = self.replay.and_then(|d| d.get(k).copied());
        let height = sensor.height(ev.z, 0.0, params);
        // Start at the first height measurement.
        let p = match self.pass.as_mut() {
            Some(p) => p,
            None => {
                let Some(h) = height.filter(|_| decided != Some(Decision::Skip)) else {
                    if self.replay.is_none() {
                        self.decisions.push(Decision::Skip);
                    }
                    self.skipped[usize::from(ev.channel)] += 1;
                    return Ok(None);
                };
                let est = initial_estimate(h, 0.0, params)?;
                let filter =
                    AltitudeFilter::new(self.model, est.x, est.p, params.filter.baro_scale, None)?;
                self.last_height_accept = ev.t;
                let epochs = self.epochs.map(LogEpochs::with_capacity);
                self.pass.insert(Pass::new(filter, epochs))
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
                self.dead_zoned += 1;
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
                ev.t - self.last_height_accept,
                params.fusion.reset_after,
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
            self.last_height_accept = ev.t;
        }
        if inn.accepted && !reset {
            self.ll -= 0.5 * (self.ln2pi + inn.s.ln() + inn.nis);
        }
        if self.replay.is_none() {
            self.decisions.push(decision);
        }
        Ok(Some(InnovationRecord {
            t: ev.t,
            sensor: usize::from(ev.channel),
            y: inn.y,
            s: inn.s,
            accepted: inn.accepted,
            reset,
        }))
    }

    /// The pass's output, with the innovations it gave (`innovations`, kept or not).
    fn finish(self, innovations: Vec<InnovationRecord>) -> Result<LogPass> {
        let Some(pass) = self.pass else {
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
            decisions: self.decisions,
            skipped: self.skipped,
            log_likelihood: self.ll,
            dead_zoned: self.dead_zoned,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The step into an epoch is its time minus the previous one's, so a pass whose steps are
    /// those differences lists no odd step (the memory of a one-hour log: nothing per epoch
    /// beyond the row and its six entries of P), and `step` gives each back.
    #[test]
    fn steps_that_are_time_differences_are_not_stored() {
        let e = initial_estimate(100.0, 0.0, &Params::default()).unwrap();
        let times = [0.0, 0.02, 0.05, 0.1, 0.1, 0.37];
        let mut kept = LogEpochs::with_capacity(times.len());
        for (k, &t) in times.iter().enumerate() {
            let dt = if k == 0 { 0.0 } else { t - times[k - 1] };
            kept.keep(t, dt, k == 0, &e);
        }
        assert!(kept.odd_steps.is_empty(), "{:?}", kept.odd_steps);
        for k in 1..times.len() {
            assert_eq!(kept.step(k), (times[k], times[k] - times[k - 1], false));
        }
        // A step that is not the difference is kept and given back.
        kept.keep(0.5, 0.1, false, &e);
        assert_eq!(kept.odd_steps, vec![(6, 0.1)]);
        assert_eq!(kept.step(6), (0.5, 0.1, false));
    }
}
