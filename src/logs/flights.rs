//! The flights of one log: its timeline split where no measurement comes for longer than
//! [`FLIGHT_GAP_S`] (a telemetry log paused for 30 hours, a day of flights in one `.tlog`), and
//! where one input takes over a stream from another whose samples end before
//! ([`FlightLog::breaks`]: the next log of a day given with the first).
//!
//! A fused track never spans two flights: [`crate::fusion::fuse`] refuses a log of several
//! ([`single_flight`]), the CLI and the page fuse the one [`select_flight`] picks (the longest,
//! or the one asked for, with a warning naming the others), and `altfuse batch` writes one row
//! per flight.

use super::{FlightLog, LogMessage, ModeChange, Sample, StateChange, Stream};
use crate::error::{Error, Result};

/// The longest time without any GPS, barometer or accelerometer sample inside one flight (s):
/// 10 minutes. A longer one separates two flights.
pub const FLIGHT_GAP_S: f64 = 600.0;

/// One flight of a log: the time of its first and last measurement (s from
/// [`FlightLog::time_origin`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightSpan {
    /// The first measurement (s).
    pub start: f64,
    /// The last measurement (s).
    pub end: f64,
}

impl FlightSpan {
    /// `end − start` (s).
    pub fn duration(&self) -> f64 {
        self.end - self.start
    }
}

/// The pieces of one stream's times: split where a step exceeds [`FLIGHT_GAP_S`] or crosses a
/// break (`t_prev < b ≤ t`), each as (first, last).
fn pieces(t: impl Iterator<Item = f64>, breaks: &[f64], out: &mut Vec<FlightSpan>) {
    let mut cur: Option<FlightSpan> = None;
    for x in t {
        cur = Some(match cur {
            None => FlightSpan { start: x, end: x },
            Some(c) => {
                let crosses = breaks.iter().any(|&b| c.end < b && b <= x);
                if x - c.end > FLIGHT_GAP_S || crosses {
                    out.push(c);
                    FlightSpan { start: x, end: x }
                } else {
                    FlightSpan { end: x, ..c }
                }
            }
        });
    }
    out.extend(cur);
}

/// Samples of `s` in `span` (inclusive), their times shifted by `−shift`; `None` when there are
/// none.
fn cut<S: Sample>(s: &Stream<S>, span: FlightSpan, shift: f64) -> Option<Stream<S>> {
    let lo = s.samples.partition_point(|x| x.t() < span.start);
    let hi = s.samples.partition_point(|x| x.t() <= span.end);
    (lo < hi).then(|| Stream {
        name: s.name.clone(),
        sources: s.sources.clone(),
        meta: s.meta.clone(),
        samples: s.samples[lo..hi]
            .iter()
            .map(|x| x.with_t(x.t() - shift))
            .collect(),
    })
}

/// The mode changes of one flight, its times from the flight's start: the mode in force when
/// the flight starts (set before it) at 0, then the changes inside it.
fn modes_in(modes: &[ModeChange], span: FlightSpan, shift: f64) -> Vec<ModeChange> {
    let lo = modes.partition_point(|m| m.t < span.start);
    let hi = modes.partition_point(|m| m.t <= span.end);
    let at_start = lo
        .checked_sub(1)
        .filter(|_| modes.get(lo).is_none_or(|m| m.t > span.start))
        .map(|i| ModeChange {
            t: 0.0,
            ..modes[i].clone()
        });
    at_start
        .into_iter()
        .chain(modes[lo..hi].iter().map(|m| ModeChange {
            t: m.t - shift,
            ..m.clone()
        }))
        .collect()
}

/// The autopilot's state changes of one flight, its times from the flight's start: of each
/// kind (land detector, arming) the state in force when the flight starts at 0, then the
/// changes inside it.
fn states_in(states: &[StateChange], span: FlightSpan, shift: f64) -> Vec<StateChange> {
    let lo = states.partition_point(|s| s.t < span.start);
    let hi = states.partition_point(|s| s.t <= span.end);
    let mut out: Vec<StateChange> = Vec::new();
    for arming in [false, true] {
        let before = states[..lo]
            .iter()
            .rev()
            .find(|s| s.state.is_arming() == arming);
        let first_inside = states[lo..hi]
            .iter()
            .find(|s| s.state.is_arming() == arming);
        if let Some(b) = before.filter(|_| first_inside.is_none_or(|f| f.t > span.start)) {
            out.push(StateChange {
                t: 0.0,
                ..b.clone()
            });
        }
    }
    out.extend(states[lo..hi].iter().map(|s| StateChange {
        t: s.t - shift,
        ..s.clone()
    }));
    out
}

impl FlightLog {
    /// The flights of the log, in time order (see the module documentation): the spans of its
    /// GPS, barometer and accelerometer samples, split at every gap over [`FLIGHT_GAP_S`] in
    /// them all and at every [`FlightLog::breaks`]. One span for an ordinary log; none for a
    /// log without a measurement. Linear in the samples.
    ///
    /// ```
    /// use altfuse::logs::{read_logs, ColumnMap, InputFile};
    /// // Two minutes of GPS at 1 Hz, a day's pause, two more minutes.
    /// let mut csv = String::from("time,gps_alt\n");
    /// for k in 0..240 {
    ///     let t = if k < 120 { k } else { 86_400 + k };
    ///     csv += &format!("{t}.0,{}\n", 100.0 + k as f64 * 0.01);
    /// }
    /// let log = read_logs(&[InputFile { name: "t.csv", bytes: csv.as_bytes() }], &ColumnMap::new()).unwrap();
    /// let f = log.flights();
    /// assert_eq!(f.len(), 2);
    /// assert_eq!((f[0].start, f[0].end, f[1].start), (0.0, 119.0, 86_520.0));
    /// ```
    pub fn flights(&self) -> Vec<FlightSpan> {
        let mut all = Vec::new();
        let b = &self.breaks;
        for s in &self.gps {
            pieces(s.samples.iter().map(|x| x.t), b, &mut all);
        }
        for s in &self.baro {
            pieces(s.samples.iter().map(|x| x.t), b, &mut all);
        }
        for s in &self.accel {
            pieces(s.samples.iter().map(|x| x.t), b, &mut all);
        }
        all.sort_by(|x, y| x.start.total_cmp(&y.start));
        let mut out: Vec<FlightSpan> = Vec::new();
        for p in all {
            match out.last_mut() {
                Some(c)
                    if p.start <= c.end
                        || (p.start - c.end <= FLIGHT_GAP_S
                            && !b.iter().any(|&x| c.end < x && x <= p.start)) =>
                {
                    c.end = c.end.max(p.end);
                }
                _ => out.push(p),
            }
        }
        out
    }

    /// Flight `k` (0-based, of [`FlightLog::flights`]) as a log of its own: every stream cut to
    /// the flight's span (streams with no sample there left out), its times from the flight's
    /// first measurement, [`FlightLog::time_origin`] moved there; the files, warnings and notes
    /// are the whole log's. `None` when there is no flight `k`.
    pub fn flight(&self, k: usize) -> Option<FlightLog> {
        let span = *self.flights().get(k)?;
        let shift = span.start;
        Some(FlightLog {
            gps: self
                .gps
                .iter()
                .filter_map(|s| cut(s, span, shift))
                .collect(),
            baro: self
                .baro
                .iter()
                .filter_map(|s| cut(s, span, shift))
                .collect(),
            accel: self
                .accel
                .iter()
                .filter_map(|s| cut(s, span, shift))
                .collect(),
            attitude: self.attitude.as_ref().and_then(|s| cut(s, span, shift)),
            reference: self
                .reference
                .iter()
                .filter_map(|s| cut(s, span, shift))
                .collect(),
            photos: self
                .photos
                .iter()
                .filter_map(|s| cut(s, span, shift))
                .collect(),
            ranges: self
                .ranges
                .iter()
                .filter_map(|s| cut(s, span, shift))
                .collect(),
            modes: modes_in(&self.modes, span, shift),
            states: states_in(&self.states, span, shift),
            messages: self
                .messages
                .iter()
                .filter(|m| m.t >= span.start && m.t <= span.end)
                .map(|m| LogMessage {
                    t: m.t - shift,
                    ..m.clone()
                })
                .collect(),
            time_origin: self.time_origin + shift,
            breaks: Vec::new(),
            ..self.clone_without_streams()
        })
    }

    /// The log's files, warnings, notes, clock and parameters, without its streams.
    fn clone_without_streams(&self) -> FlightLog {
        FlightLog {
            files: self.files.clone(),
            warnings: self.warnings.clone(),
            notes: self.notes.clone(),
            breaks: self.breaks.clone(),
            parameters: self.parameters.clone(),
            firmware: self.firmware.clone(),
            vehicle: self.vehicle.clone(),
            ..FlightLog::empty(self.clock.clone(), self.time_origin)
        }
    }
}

/// The flights of a log in words: `1: 0.0–312.4 s, 2: 108 312.4–108 900.0 s`.
fn list(spans: &[FlightSpan], skip: Option<usize>) -> String {
    spans
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != skip)
        .map(|(i, s)| format!("flight {} {:.1}–{:.1} s", i + 1, s.start, s.end))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The names of the log's files, for messages.
fn file_names(log: &FlightLog) -> String {
    let names: Vec<&str> = log.files.iter().map(|f| f.name.as_str()).collect();
    if names.is_empty() {
        "the log".to_owned()
    } else {
        names.join(", ")
    }
}

/// The one flight of `log` to fuse: the log itself when it holds one (or none); else flight
/// `choice` (1-based, as the CLI's `--flight N`) or, without a choice, the longest (the first
/// of equals), with a warning in its [`FlightLog::warnings`] naming the others and their time
/// ranges. The CLI and the page both call this, so both fuse the same flight. An error names a
/// choice that is not a flight of the log.
pub fn select_flight(log: FlightLog, choice: Option<usize>) -> Result<FlightLog> {
    let spans = log.flights();
    let n = spans.len();
    let bad_choice = |k: usize| {
        Error::param(
            "flight",
            k,
            format!(
                "{} holds {n} flight{}{}; choose 1{}",
                file_names(&log),
                if n == 1 { "" } else { "s" },
                if n > 1 {
                    format!(" ({})", list(&spans, None))
                } else {
                    String::new()
                },
                if n > 1 {
                    format!("–{n}")
                } else {
                    String::new()
                }
            ),
        )
    };
    if n <= 1 {
        return match choice {
            Some(k) if k != 1 => Err(bad_choice(k)),
            _ => Ok(log),
        };
    }
    let k = match choice {
        Some(k) if (1..=n).contains(&k) => k - 1,
        Some(k) => return Err(bad_choice(k)),
        None => (0..n).fold(0, |best, i| {
            if spans[i].duration() > spans[best].duration() {
                i
            } else {
                best
            }
        }),
    };
    let mut one = log.flight(k).ok_or_else(|| bad_choice(k + 1))?;
    one.warnings.push(format!(
        "the log holds {n} flights (split where no measurement comes for over {} min{}; times in s from the start of the log): flight {} {:.1}–{:.1} s is fused ({}); not fused: {}",
        FLIGHT_GAP_S / 60.0,
        if log.breaks.is_empty() {
            ""
        } else {
            ", and where the next log begins"
        },
        k + 1,
        spans[k].start,
        spans[k].end,
        if choice.is_some() {
            "the one chosen"
        } else {
            "the longest"
        },
        list(&spans, Some(k))
    ));
    Ok(one)
}

/// An error when `log` holds more than one flight ([`FlightLog::flights`]): the fusion fuses one
/// flight at a time, never two as one.
pub fn single_flight(log: &FlightLog) -> Result<()> {
    let spans = log.flights();
    if spans.len() <= 1 {
        return Ok(());
    }
    Err(Error::input(
        file_names(log),
        None,
        None,
        format!(
            "the log holds {} flights ({}; times in s from the start of the log), which are never fused as one: fuse one at a time (`altfuse fuse --flight N`, or logs::select_flight), or all with `altfuse batch` (one row per flight)",
            spans.len(),
            list(&spans, None)
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::{BaroSample, Clock, Datum, GpsSample};

    #[test]
    fn a_flight_keeps_the_mode_in_force_at_its_start_and_its_own_changes() {
        let m = |t: f64, name: &str| ModeChange {
            t,
            number: 0,
            name: name.into(),
        };
        let modes = [m(0.0, "A"), m(5.0, "B"), m(700.0, "C"), m(900.0, "D")];
        let span = FlightSpan {
            start: 650.0,
            end: 800.0,
        };
        let got: Vec<(f64, String)> = modes_in(&modes, span, 650.0)
            .into_iter()
            .map(|x| (x.t, x.name))
            .collect();
        assert_eq!(got, [(0.0, "B".into()), (50.0, "C".into())]);
        // A change exactly at the start is the one in force, once.
        let got = modes_in(
            &modes,
            FlightSpan {
                start: 5.0,
                end: 6.0,
            },
            5.0,
        );
        assert_eq!(got.len(), 1);
        assert_eq!((got[0].t, got[0].name.as_str()), (0.0, "B"));
    }

    /// Of each kind (land detector, arming) the state in force at the flight's start, at 0,
    /// then the changes inside it; a change of the other kind does not hide it.
    #[test]
    fn a_flight_keeps_the_states_in_force_at_its_start_and_its_own_changes() {
        use crate::logs::VehicleState::{self, *};
        let c = |t: f64, state: VehicleState| StateChange {
            t,
            state,
            source: "EV".into(),
        };
        let states = [
            c(0.0, Armed),
            c(3.0, InAir),
            c(40.0, Landed),
            c(41.0, Disarmed),
            c(660.0, Armed),
            c(700.0, InAir),
        ];
        let span = FlightSpan {
            start: 650.0,
            end: 800.0,
        };
        let got: Vec<(f64, VehicleState)> = states_in(&states, span, 650.0)
            .into_iter()
            .map(|x| (x.t, x.state))
            .collect();
        assert_eq!(
            got,
            [(0.0, Landed), (0.0, Disarmed), (10.0, Armed), (50.0, InAir)]
        );
        // A change exactly at the start is the one in force, once.
        let got = states_in(
            &states,
            FlightSpan {
                start: 3.0,
                end: 5.0,
            },
            3.0,
        );
        let got: Vec<(f64, VehicleState)> = got.into_iter().map(|x| (x.t, x.state)).collect();
        assert_eq!(got, [(0.0, Armed), (0.0, InAir)]);
    }

    fn gps(times: &[f64]) -> crate::logs::GpsStream {
        Stream {
            name: "GPS".into(),
            sources: vec!["a".into()],
            meta: crate::logs::AltFrame::Msl,
            samples: times
                .iter()
                .map(|&t| GpsSample {
                    t,
                    alt: 100.0,
                    vacc: None,
                    fix_ok: true,
                })
                .collect(),
        }
    }

    fn baro(times: &[f64]) -> crate::logs::BaroStream {
        Stream {
            name: "BARO".into(),
            sources: vec!["a".into()],
            meta: Datum {
                frame: crate::logs::AltFrame::Relative,
                name: String::new(),
                origin_msl: None,
            },
            samples: times
                .iter()
                .map(|&t| BaroSample {
                    t,
                    pressure_pa: Some(1e5),
                    alt_m: None,
                    temp_c: None,
                })
                .collect(),
        }
    }

    #[test]
    fn gaps_over_ten_minutes_in_every_stream_split_the_log() {
        let mut log = FlightLog::empty(Clock::Boot, 50.0);
        // GPS pauses 700 s but the baro goes on: one flight. Then both pause 601 s.
        log.gps
            .push(gps(&[0.0, 10.0, 710.0, 720.0, 1321.0, 1400.0]));
        log.baro
            .push(baro(&[0.0, 300.0, 600.0, 720.0, 1321.0, 1330.0]));
        let f = log.flights();
        assert_eq!(
            f,
            vec![
                FlightSpan {
                    start: 0.0,
                    end: 720.0
                },
                FlightSpan {
                    start: 1321.0,
                    end: 1400.0
                }
            ]
        );
        // A gap of exactly 600 s is inside one flight.
        let mut log = FlightLog::empty(Clock::Boot, 0.0);
        log.gps.push(gps(&[0.0, 600.0, 1200.0]));
        assert_eq!(log.flights().len(), 1);
        // A break splits where no gap does.
        log.breaks = vec![600.0];
        assert_eq!(log.flights().len(), 2);
        assert!(single_flight(&log).is_err());
    }

    #[test]
    fn the_longest_flight_is_chosen_and_the_others_named() {
        let mut log = FlightLog::empty(Clock::UnixEpoch, 1.0e9);
        log.gps
            .push(gps(&[0.0, 1.0, 2.0, 5000.0, 5001.0, 5010.0, 9000.0]));
        log.baro.push(baro(&[0.5, 5005.0]));
        let one = select_flight(log.clone(), None).unwrap();
        assert_eq!(one.time_origin, 1.0e9 + 5000.0);
        let t: Vec<f64> = one.gps[0].samples.iter().map(|s| s.t).collect();
        assert_eq!(t, vec![0.0, 1.0, 10.0]);
        assert_eq!(one.baro[0].samples[0].t, 5.0);
        assert_eq!(one.flights().len(), 1);
        let w = one.warnings.last().unwrap();
        assert!(
            w.contains("3 flights")
                && w.contains("flight 2 5000.0–5010.0 s is fused (the longest)")
                && w.contains("flight 1 0.0–2.0 s")
                && w.contains("flight 3 9000.0–9000.0 s"),
            "{w}"
        );
        // A chosen flight: the first, whose baro is its only sample there.
        let first = select_flight(log.clone(), Some(1)).unwrap();
        assert_eq!(first.gps[0].samples.len(), 3);
        assert_eq!(first.baro[0].samples[0].t, 0.5);
        for k in [0, 4] {
            let e = select_flight(log.clone(), Some(k)).unwrap_err().to_string();
            assert!(
                e.contains("holds 3 flights") && e.contains("choose 1–3"),
                "{e}"
            );
        }
        // One flight: the log itself, and only `--flight 1` is valid.
        let one_more = select_flight(one.clone(), Some(1)).unwrap();
        assert_eq!(one_more, one);
        assert!(select_flight(one, Some(2)).is_err());
    }
}
