//! The streams of a log that are not sensors fused for height: **flight modes, logged
//! messages, camera triggers and rangefinders**, from the same tables the sensor readers see
//! (a CSV export, or a binary log's in-memory table with the export's column names).
//!
//! | what | ArduPilot (`.bin`, `mavlogdump` CSV) | PX4 (`.ulg`, `ulog2csv`) | MAVLink (`.tlog`, `mavlogdump` CSV) |
//! |---|---|---|---|
//! | modes ([`ModeChange`]) | `MODE.Mode` (`ModeNum`), named per vehicle type | `vehicle_status.nav_state` | `HEARTBEAT.custom_mode` of the autopilot |
//! | messages ([`LogMessage`]) | `MSG.Message` | logged strings (`L`, `C`; binary only) | `STATUSTEXT.text`, `.severity` |
//! | photos ([`PhotoSample`]) | `CAM`, `TRIG`: `Img`, `Lat`, `Lng` °, `Alt` m MSL, `RelAlt` m, `GPSAlt` m | `camera_capture`: `seq`, `lat`, `lon` °, `alt` m MSL, `ground_distance` m | `CAMERA_FEEDBACK`: `img_idx`, `lat`, `lng` degE7, `alt_msl`, `alt_rel` m |
//! | ranges ([`RangeSample`]) | `RFND`: `Dist` m (`Dist1`, `Dist2` before 4.0), `Stat`, `Orient`, per instance | `distance_sensor`: `current_distance`, `min_distance`, `max_distance` m, `signal_quality` %, `orientation` | `DISTANCE_SENSOR` cm, `RANGEFINDER.distance` m |
//! | autopilot states ([`StateChange`]) | `EV.Id` 10/11 armed/disarmed, 17/18 maybe landed/landed, 28 not landed; `ARM.ArmState` | `vehicle_land_detected`: `landed`, `maybe_landed`, `ground_contact`; `vehicle_status.arming_state` | `HEARTBEAT.base_mode` bit 128 (armed) of the autopilot |
//!
//! Each reader gives an [`EventRaw`]: the rows with their time axes (the same axes as the
//! sensor streams: `TimeUS`/`timestamp` µs since boot, mavlogdump's Unix `timestamp`), which
//! [`place`] puts on the log's clock once the sensors have chosen it. An event with no time on
//! that clock is put there by the median offset between the two clocks over the sensor
//! streams that have both (a tlog's `HEARTBEAT` has only the receive time), else left out and
//! counted. A mode holds until the next one: only changes are kept. A range or photo row whose
//! value is not plausible (a distance outside 0–1000 m, a latitude beyond ±90°) is dropped and
//! counted; optional values that are not plausible are left out (`None`).

mod ardupilot;
mod mavlink;
mod modes;
mod px4;

use super::table::CellKind;
use super::*;
use modes::Vehicle;

/// What the rows of an [`EventRaw`] are.
#[derive(Debug, Clone)]
pub(crate) enum Items {
    /// Mode numbers, with their names; `None` for an ArduPilot number, named at the end by the
    /// log's vehicle type.
    Modes {
        numbers: Vec<u32>,
        names: Vec<Option<String>>,
    },
    /// Logged text and its MAV_SEVERITY level, if any.
    Messages {
        levels: Vec<Option<u8>>,
        text: Vec<String>,
    },
    /// Camera triggers (`t` is set by [`place`]).
    Photos(Vec<PhotoSample>),
    /// Rangefinder samples (`t` is set by [`place`]).
    Ranges(Vec<RangeSample>),
    /// The autopilot's land-detector or arming state at each row.
    States(Vec<VehicleState>),
}

impl Items {
    fn len(&self) -> usize {
        match self {
            Items::Modes { numbers, .. } => numbers.len(),
            Items::Messages { text, .. } => text.len(),
            Items::Photos(p) => p.len(),
            Items::Ranges(r) => r.len(),
            Items::States(s) => s.len(),
        }
    }
}

/// The events one table gives, before they are on the log's clock.
#[derive(Debug, Clone)]
pub(crate) struct EventRaw {
    /// The stream name (`MODE`, `RFND[0]`, `distance_sensor_0`, `CAMERA_FEEDBACK`).
    pub name: String,
    /// The rows' times on each clock they have, in order of preference.
    pub times: Vec<TimeAxis>,
    /// The rows' lines (byte offsets for a binary log).
    pub lines: Vec<u64>,
    pub items: Items,
}

impl EventRaw {
    /// Keeps the rows where `keep` is true.
    fn retain(mut self, keep: &[bool]) -> EventRaw {
        let pick = |v: &mut Vec<f64>| {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&false));
        };
        for a in &mut self.times {
            pick(&mut a.t);
        }
        fn r<T>(v: &mut Vec<T>, keep: &[bool]) {
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&false));
        }
        r(&mut self.lines, keep);
        match &mut self.items {
            Items::Modes { numbers, names } => {
                r(numbers, keep);
                r(names, keep);
            }
            Items::Messages { levels, text } => {
                r(levels, keep);
                r(text, keep);
            }
            Items::Photos(p) => r(p, keep),
            Items::Ranges(x) => r(x, keep),
            Items::States(x) => r(x, keep),
        }
        self
    }
}

/// The columns an event reader asked for: numbers by name (NaN when absent), and one text
/// column.
pub(crate) struct Cols {
    names: Vec<String>,
    idx: Vec<Option<usize>>,
    values: Vec<Vec<f64>>,
    pub text: Vec<String>,
    pub lines: Vec<u64>,
}

impl Cols {
    /// Reads the numeric columns `names` (those present) and the text column `text`, in one
    /// pass; records each column used in the report.
    pub fn read(ctx: &mut Ctx, names: &[&str], text: Option<&str>, used_as: &str) -> Result<Cols> {
        let idx: Vec<Option<usize>> = names.iter().map(|n| ctx.col(n)).collect();
        let mut specs: Vec<(usize, CellKind)> = idx
            .iter()
            .flatten()
            .map(|&i| (i, CellKind::Number))
            .collect();
        let text_col = text.and_then(|t| ctx.col(t));
        if let Some(c) = text_col {
            specs.push((c, CellKind::Text));
        }
        let mut c = ctx.read_kinds(&specs)?;
        let n = c.rows();
        let mut values = Vec::with_capacity(names.len());
        let mut k = 0;
        for i in &idx {
            match i {
                Some(col) => {
                    values.push(std::mem::take(&mut c.values[k]));
                    ctx.record(*col, used_as);
                    k += 1;
                }
                None => values.push(nan(n)),
            }
        }
        let text = match text_col {
            Some(col) => {
                ctx.record(col, used_as);
                c.text.pop().unwrap_or_default()
            }
            None => Vec::new(),
        };
        Ok(Cols {
            names: names.iter().map(|s| (*s).to_owned()).collect(),
            idx,
            values,
            text: if text.len() == n {
                text
            } else {
                vec![String::new(); n]
            },
            lines: c.lines,
        })
    }

    /// The column `name` (NaN when absent or not asked for).
    pub fn get(&self, name: &str) -> Vec<f64> {
        self.names
            .iter()
            .position(|n| n == name)
            .and_then(|k| self.values.get(k).cloned())
            .unwrap_or_else(|| nan(self.lines.len()))
    }

    /// Whether the table has column `name`.
    pub fn has(&self, name: &str) -> bool {
        self.names
            .iter()
            .position(|n| n == name)
            .is_some_and(|k| self.idx[k].is_some())
    }

    /// The header index of `name`, for a time column.
    pub fn index(&self, name: &str) -> Option<usize> {
        let k = self.names.iter().position(|n| n == name)?;
        self.idx[k]
    }

    pub fn rows(&self) -> usize {
        self.lines.len()
    }
}

/// A boot-clock axis from a µs (or ms) column; 0 means "not set".
pub(crate) fn boot_axis(ctx: &mut Ctx, c: &Cols, name: &str, unit: Unit) -> Option<TimeAxis> {
    let col = c.index(name)?;
    let mut t = c.get(name);
    for x in &mut t {
        if *x == 0.0 {
            *x = f64::NAN;
        }
    }
    Some(ctx.time_column(t, col, Clock::Boot, unit, UnitSource::Format))
}

/// mavlogdump's Unix `timestamp` (s) as an axis, when present and plausible.
pub(crate) fn epoch_axis(ctx: &mut Ctx, c: &Cols) -> Option<TimeAxis> {
    let col = c.index("timestamp");
    ctx.epoch_axis(c.get("timestamp"), col)
}

/// `v` when finite and within `range`.
pub(crate) fn within(v: f64, range: (f64, f64)) -> Option<f64> {
    (v.is_finite() && v >= range.0 && v <= range.1).then_some(v)
}

/// A whole number in 0–`max` as an integer.
pub(crate) fn code(v: f64, max: u32) -> Option<u32> {
    (v.is_finite() && v >= 0.0 && v <= f64::from(max) && v.fract() == 0.0).then_some(v as u32)
}

/// The distances a rangefinder can report (m).
pub(crate) const RANGE_M: (f64, f64) = (0.0, 1000.0);

/// One row of a `distance_sensor` (PX4) or `DISTANCE_SENSOR` (MAVLink), in metres: the
/// distance, the sensor's limits when within [`RANGE_M`], the signal quality when within
/// `quality` (the range the format's valid values span: each marks "unknown" its own way) and
/// the orientation code. The time is set later.
pub(crate) fn distance_sensor_row(
    distance: f64,
    (min, max): (f64, f64),
    signal: f64,
    quality: (f64, f64),
    orientation: f64,
) -> RangeSample {
    RangeSample {
        t: f64::NAN,
        distance,
        min: within(min, RANGE_M),
        max: within(max, RANGE_M),
        quality: within(signal, quality),
        orientation: code(orientation, 255).map(|o| o as u8),
        status: None,
    }
}
/// Latitudes and longitudes (degrees).
pub(crate) const LAT: (f64, f64) = (-90.0, 90.0);
pub(crate) const LON: (f64, f64) = (-180.0, 180.0);
/// Heights above home or ground a photo can be logged with (m).
pub(crate) const REL_ALT_M: (f64, f64) = (-1_000.0, 10_000.0);

/// Drops the rows that `bad` names (a reason per row), each reason counted in the report.
pub(crate) fn drop_rows(ctx: &mut Ctx, raw: EventRaw, bad: &[Option<&'static str>]) -> EventRaw {
    let mut tally: BTreeMap<&'static str, Vec<u64>> = BTreeMap::new();
    for (line, why) in raw.lines.iter().zip(bad) {
        if let Some(w) = why {
            tally.entry(w).or_default().push(*line);
        }
    }
    for (reason, lines) in &tally {
        let first: Vec<String> = lines.iter().take(5).map(u64::to_string).collect();
        ctx.report.warnings.push(format!(
            "{} `{}` row{} dropped: {reason} (at {}{})",
            lines.len(),
            raw.name,
            if lines.len() == 1 { "" } else { "s" },
            first.join(", "),
            if lines.len() > 5 { ", …" } else { "" }
        ));
        ctx.report.dropped.push(Dropped {
            stream: raw.name.clone(),
            rows: lines.len(),
            reason: (*reason).to_owned(),
            lines: lines.iter().take(5).copied().collect(),
        });
    }
    let keep: Vec<bool> = bad.iter().map(Option::is_none).collect();
    raw.retain(&keep)
}

/// Reads the events of a table, when it is one of the event types; `None` for a sensor table.
pub(crate) fn read(
    ctx: &mut Ctx,
    format: LogFormat,
    topic: Option<&str>,
) -> Result<Option<Vec<EventRaw>>> {
    Ok(match (format, topic) {
        (LogFormat::ArduPilotCsv, Some(t)) if ardupilot::TYPES.contains(&t) => {
            ctx.report.topic = Some(t.to_owned());
            Some(ardupilot::read(ctx, t)?)
        }
        (LogFormat::Px4Csv, Some(t)) if px4::TOPICS.contains(&t) => {
            ctx.report.topic = Some(t.to_owned());
            Some(px4::read(ctx, t)?)
        }
        (LogFormat::MavlinkCsv, _) => mavlink::read(ctx)?,
        _ => None,
    })
}

/// For each clock other than `clock`, the offset (s) that puts it on `clock`: the median of
/// `t_clock − t_other` over the rows of the sensor streams that have both.
pub(crate) fn clock_offsets(raws: &[(usize, Raw)], clock: &Clock) -> Vec<(Clock, f64)> {
    let mut out: Vec<(Clock, f64)> = Vec::new();
    for (_, raw) in raws {
        let Some(on) = raw.times.iter().find(|a| &a.clock == clock) else {
            continue;
        };
        for other in raw.times.iter().filter(|a| &a.clock != clock) {
            if out.iter().any(|(c, _)| c == &other.clock) {
                continue;
            }
            let d: Vec<f64> =
                on.t.iter()
                    .zip(&other.t)
                    .map(|(a, b)| a - b)
                    .filter(|x| x.is_finite())
                    .collect();
            if let Some(m) = units::median(&d) {
                out.push((other.clock.clone(), m));
            }
        }
    }
    out
}

/// Puts the events on the log's clock and into the log: modes (changes only, named by the
/// vehicle type), messages, and one photo or range stream per name.
pub(crate) fn place(
    events: Vec<(usize, EventRaw)>,
    names: &[&str],
    offsets: &[(Clock, f64)],
    log: &mut FlightLog,
) {
    let mut modes: Vec<(f64, u32, Option<String>)> = Vec::new();
    let mut messages: Vec<LogMessage> = Vec::new();
    let mut states: Vec<StateChange> = Vec::new();
    let mut photos: BTreeMap<String, (Vec<String>, Vec<PhotoSample>)> = BTreeMap::new();
    let mut ranges: BTreeMap<String, (Vec<String>, Vec<RangeSample>)> = BTreeMap::new();
    for (fi, raw) in events {
        let file = names.get(fi).copied().unwrap_or("?");
        let n = raw.items.len();
        if n == 0 {
            continue;
        }
        let axis = raw
            .times
            .iter()
            .find(|a| a.clock == log.clock)
            .map(|a| (a, 0.0))
            .or_else(|| {
                raw.times.iter().find_map(|a| {
                    offsets
                        .iter()
                        .find(|(c, _)| *c == a.clock)
                        .map(|(_, off)| (a, *off))
                })
            });
        let Some((axis, off)) = axis else {
            log.warnings.push(format!(
                "{file}: {n} `{}` rows left out: they have no time on {} (nor on a clock that can be put on it)",
                raw.name, log.clock
            ));
            continue;
        };
        if off != 0.0 {
            log.notes.push(format!(
                "{file}: `{}` put on {} from {} ({:+.3} s, the median offset of the sensor streams that have both)",
                raw.name, log.clock, axis.column, off
            ));
        }
        let t: Vec<f64> = axis.t.iter().map(|v| v + off - log.time_origin).collect();
        let untimed = t.iter().filter(|x| !x.is_finite()).count();
        if untimed > 0 {
            log.notes.push(format!(
                "{file}: {untimed} `{}` rows have no valid time and are left out",
                raw.name
            ));
        }
        let ok = |i: usize| t.get(i).copied().filter(|x| x.is_finite());
        match raw.items {
            Items::Modes { numbers, names } => {
                for (i, (num, name)) in numbers.into_iter().zip(names).enumerate() {
                    if let Some(t) = ok(i) {
                        modes.push((t, num, name));
                    }
                }
            }
            Items::Messages { levels, text } => {
                for (i, (level, text)) in levels.into_iter().zip(text).enumerate() {
                    if let Some(t) = ok(i) {
                        messages.push(LogMessage { t, level, text });
                    }
                }
            }
            Items::Photos(p) => {
                let e = photos.entry(raw.name.clone()).or_default();
                e.0.push(file.to_owned());
                e.1.extend(
                    p.into_iter()
                        .enumerate()
                        .filter_map(|(i, s)| ok(i).map(|t| PhotoSample { t, ..s })),
                );
            }
            Items::States(v) => {
                for (i, state) in v.into_iter().enumerate() {
                    if let Some(t) = ok(i) {
                        states.push(StateChange {
                            t,
                            state,
                            source: raw.name.clone(),
                        });
                    }
                }
            }
            Items::Ranges(r) => {
                let e = ranges.entry(raw.name.clone()).or_default();
                e.0.push(file.to_owned());
                e.1.extend(
                    r.into_iter()
                        .enumerate()
                        .filter_map(|(i, s)| ok(i).map(|t| RangeSample { t, ..s })),
                );
            }
        }
    }
    // Modes: in time order, only changes; ArduPilot numbers named by the vehicle type.
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let vehicle = log
        .vehicle
        .as_deref()
        .and_then(Vehicle::from_name)
        .or_else(|| {
            messages
                .iter()
                .find_map(|m| Vehicle::from_name(m.text.split_whitespace().next()?))
        });
    let mut unnamed = false;
    for (t, number, name) in modes {
        let name =
            name.unwrap_or_else(|| match vehicle.and_then(|v| modes::ardupilot(v, number)) {
                Some(n) => n.to_owned(),
                None => {
                    unnamed = true;
                    modes::unnamed(number)
                }
            });
        if log
            .modes
            .last()
            .is_some_and(|m| m.number == number && m.name == name)
        {
            continue;
        }
        log.modes.push(ModeChange { t, number, name });
    }
    if unnamed && vehicle.is_none() {
        log.notes.push(
            "flight modes are numbered, not named: the log does not say the vehicle type (give its MSG export or the .bin to name them)".into(),
        );
    }
    messages.sort_by(|a, b| a.t.total_cmp(&b.t));
    messages.dedup_by(|b, a| a.t == b.t && a.text == b.text);
    log.messages = messages;
    // States: in time order, only changes of each kind (a PX4 land detector publishes its state
    // every second, a heartbeat its arming bit every second).
    states.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut last: [Option<VehicleState>; 2] = [None, None];
    for s in states {
        let k = usize::from(s.state.is_arming());
        if last[k] != Some(s.state) {
            last[k] = Some(s.state);
            log.states.push(s);
        }
    }
    log.photos = streams(photos, &mut log.notes);
    log.ranges = streams(ranges, &mut log.notes);
}

/// One stream per name, in time order, rows whose time does not advance dropped and counted.
fn streams<S: Sample>(
    by_name: BTreeMap<String, (Vec<String>, Vec<S>)>,
    notes: &mut Vec<String>,
) -> Vec<Stream<S>>
where
    S::Meta: Default,
{
    by_name
        .into_iter()
        .map(|(name, (mut sources, mut samples))| {
            samples.sort_by(|a, b| a.t().total_cmp(&b.t()));
            let before = samples.len();
            samples.dedup_by(|b, a| b.t() <= a.t());
            if samples.len() < before {
                notes.push(format!(
                    "{name}: {} rows at a time already taken dropped",
                    before - samples.len()
                ));
            }
            sources.dedup();
            Stream {
                name,
                sources,
                meta: S::Meta::default(),
                samples,
            }
        })
        .collect()
}

/// At most this many mode changes and messages are listed one by one in the report.
const LISTED: usize = 12;

impl FlightLog {
    /// The report's lines on modes, messages, camera triggers and rangefinders.
    pub(crate) fn events_report(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        if !self.modes.is_empty() {
            let list: Vec<String> = self
                .modes
                .iter()
                .take(LISTED)
                .map(|m| format!("{} at {:.1} s", m.name, secs(m.t)))
                .collect();
            let _ = writeln!(
                s,
                "modes: {} change{}: {}{}",
                self.modes.len(),
                if self.modes.len() == 1 { "" } else { "s" },
                list.join(", "),
                more(self.modes.len())
            );
        }
        if !self.messages.is_empty() {
            let count =
                |sev: Severity| self.messages.iter().filter(|m| m.severity() == sev).count();
            let _ = writeln!(
                s,
                "messages: {} ({} errors, {} warnings)",
                self.messages.len(),
                count(Severity::Error),
                count(Severity::Warning)
            );
            // Errors and warnings first, then the rest, each in time order.
            let mut shown: Vec<&LogMessage> = self
                .messages
                .iter()
                .filter(|m| m.severity() <= Severity::Warning)
                .chain(
                    self.messages
                        .iter()
                        .filter(|m| m.severity() > Severity::Warning),
                )
                .take(LISTED)
                .collect();
            shown.sort_by(|a, b| a.t.total_cmp(&b.t));
            for m in shown {
                let _ = writeln!(s, "  {:>8.1} s {:<7} {}", secs(m.t), m.severity(), m.text);
            }
            if self.messages.len() > LISTED {
                let _ = writeln!(s, "  … and {} more", self.messages.len() - LISTED);
            }
        }
        if !self.states.is_empty() {
            let list: Vec<String> = self
                .states
                .iter()
                .take(LISTED)
                .map(|c| format!("{} at {:.1} s ({})", c.state, secs(c.t), c.source))
                .collect();
            let _ = writeln!(
                s,
                "autopilot states: {} change{}: {}{}",
                self.states.len(),
                if self.states.len() == 1 { "" } else { "s" },
                list.join(", "),
                more(self.states.len())
            );
        }
        let photos: usize = self.photos.iter().map(|p| p.samples.len()).sum();
        let ranges: usize = self.ranges.iter().map(|p| p.samples.len()).sum();
        let each = |v: Vec<(String, usize)>| {
            v.into_iter()
                .map(|(n, k)| format!("{n} {k}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if photos > 0 {
            let _ = writeln!(
                s,
                "camera triggers: {photos} ({})",
                each(
                    self.photos
                        .iter()
                        .map(|p| (p.name.clone(), p.samples.len()))
                        .collect()
                )
            );
        }
        if ranges > 0 {
            let _ = writeln!(
                s,
                "rangefinder samples: {ranges} ({})",
                each(
                    self.ranges
                        .iter()
                        .map(|p| (p.name.clone(), p.samples.len()))
                        .collect()
                )
            );
        }
        s
    }
}

fn more(n: usize) -> String {
    if n > LISTED {
        format!(", … and {} more", n - LISTED)
    } else {
        String::new()
    }
}

/// A time for the report, `0.0` rather than `-0.0`.
fn secs(t: f64) -> f64 {
    if t.abs() < 0.05 {
        0.0
    } else {
        t
    }
}
