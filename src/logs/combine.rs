//! Combining the raw streams of a set of files into one [`FlightLog`]: the clock every stream
//! can be put on, each stream's rows made valid and strictly increasing in time, streams found
//! in several files merged, the GPS accuracy joined to its receiver, one attitude chosen.

use super::toolkit::{
    accel_sample, attitude_sample, baro_sample, gps_sample, reference_sample, Fields, Row,
};
use super::*;

/// A large backwards step of a time axis (> 1 s) that leaves a run of rows behind (more than 1 %,
/// at least 4, outside the longest run in time order): the autopilot restarted, or the file is
/// not in time order. An isolated spike is not one. Returns the line and the two times.
pub(super) fn restart(raw: &Raw, axis: &TimeAxis) -> Option<(u64, f64, f64)> {
    // The rows with a time, by index.
    let t = &axis.t;
    let rows: Vec<usize> = (0..t.len()).filter(|&i| !t[i].is_nan()).collect();
    // A few rows out of order are outliers (dropped by `finalize`), not a restart: a restart
    // leaves a whole run of rows behind the longest one in order.
    let behind = longest_in_order(&rows, |&i| t[i])
        .iter()
        .filter(|k| !**k)
        .count();
    if behind <= (rows.len() / 100).max(3) {
        return None;
    }
    rows.windows(2)
        .find(|w| t[w[1]] < t[w[0]] - 1.0)
        .map(|w| (raw.lines[w[1]], t[w[0]], t[w[1]]))
}

/// Picks the clock that the most streams have without a restart (ties: boot before Unix time).
pub(super) fn choose_clock(
    raws: &[(usize, Raw)],
    names: &[&str],
    offsets: &[bool],
    notes: &mut Vec<String>,
    warnings: &mut Vec<String>,
) -> Clock {
    let mut score: BTreeMap<(u8, String), (Clock, usize, usize)> = BTreeMap::new();
    let mut restarts = Vec::new();
    for (fi, raw) in raws {
        for axis in &raw.times {
            let key = (axis.clock.preference(), format!("{:?}", axis.clock));
            let e = score.entry(key).or_insert((axis.clock.clone(), 0, 0));
            e.1 += 1;
            match restart(raw, axis) {
                None => e.2 += 1,
                Some((line, from, to)) => restarts.push((
                    axis.clock.clone(),
                    format!(
                        "{}, {} {line}: {} jumps back from {from:.3} s to {to:.3} s",
                        names[*fi],
                        if offsets.get(*fi) == Some(&true) {
                            "record at byte offset"
                        } else {
                            "line"
                        },
                        axis.column
                    ),
                )),
            }
        }
    }
    let best = score
        .values()
        .max_by(|a, b| {
            (a.2, std::cmp::Reverse(a.0.preference()))
                .cmp(&(b.2, std::cmp::Reverse(b.0.preference())))
        })
        .map(|e| e.0.clone())
        .unwrap_or(Clock::Boot);
    let dropped_boot: Vec<&String> = restarts
        .iter()
        .filter(|(c, _)| *c == Clock::Boot)
        .map(|(_, m)| m)
        .collect();
    if best != Clock::Boot && !dropped_boot.is_empty() {
        warnings.push(format!(
            "the time since boot restarts (the autopilot rebooted?): {}{}; every file is put on {best} instead",
            dropped_boot[0],
            if dropped_boot.len() > 1 {
                format!(" (and in {} more streams)", dropped_boot.len() - 1)
            } else {
                String::new()
            }
        ));
    }
    notes.push(format!("clock: {best}"));
    best
}

/// Largest magnitude a sample value may have, in SI units (m, Pa, m/s², rad, °C): far beyond
/// anything a UAV measures, and small enough that squares and sums stay finite.
const MAX_ABS_VALUE: f64 = 1e9;

/// The rows of one stream dropped for one reason.
#[derive(Default)]
struct Tally {
    rows: usize,
    /// The first five lines.
    lines: Vec<u64>,
    /// The first detail given (empty: none).
    detail: String,
}

/// The rows dropped from one stream, tallied per reason.
#[derive(Default)]
struct Drops(BTreeMap<&'static str, Tally>);

impl Drops {
    /// Counts a row on `line` dropped for `reason`; the first `detail` given is kept.
    fn add(&mut self, reason: &'static str, line: u64, detail: Option<String>) {
        let e = self.0.entry(reason).or_default();
        e.rows += 1;
        if e.lines.len() < 5 {
            e.lines.push(line);
        }
        if let (true, Some(d)) = (e.detail.is_empty(), detail) {
            e.detail = d;
        }
    }

    /// The tallies as the drop report of the stream named `stream`, in reason order.
    fn report(self, stream: &str) -> Vec<Dropped> {
        self.0
            .into_iter()
            .map(|(reason, tally)| Dropped {
                stream: stream.to_owned(),
                rows: tally.rows,
                reason: if tally.detail.is_empty() {
                    reason.to_owned()
                } else {
                    format!("{reason} ({})", tally.detail)
                },
                lines: tally.lines,
            })
            .collect()
    }
}

/// Applies the chosen clock to a raw stream: drops rows without time or required values, exact
/// duplicates and rows whose time does not advance; returns the kept rows and the drop report.
fn finalize(raw: &Raw, axis: &TimeAxis) -> (Vec<Row>, Vec<Dropped>) {
    let mut drops = Drops::default();
    let n = raw.lines.len();
    let cols = raw.fields.columns();
    let get = |k: usize, i: usize| cols[k].get(i).copied().unwrap_or(f64::NAN);
    // 1. The rows that are usable on their own: a valid time and the required values, with
    // the index of each in the raw stream beside them (two vectors, the rows compacted in place
    // below: a stream's rows are held once, not once per step).
    let mut index = RowIndex::default();
    let mut usable: Vec<Row> = Vec::with_capacity(n);
    for i in 0..n {
        let line = raw.lines[i];
        let t = axis.t[i];
        // A value beyond any physical magnitude is as unusable as a non-finite one: its square
        // (an innovation, a mean) would overflow to infinity downstream.
        let v = [get(0, i), get(1, i), get(2, i)].map(|x| {
            if x.abs() <= MAX_ABS_VALUE {
                x
            } else {
                f64::NAN
            }
        });
        match rejection(raw, i, (t, v), None) {
            Some((reason, detail)) => drops.add(reason, line, detail),
            None => {
                index.push(usable.len(), i);
                usable.push((t, v));
            }
        }
    }
    // A pressure far from the column's median is another unit in the same column (Pa and hPa
    // mixed), not a pressure: real ones stay within a factor of 2 over any flight.
    if let Fields::Baro { .. } = raw.fields {
        let pressures: Vec<f64> = usable.iter().map(|(_, v)| v[0]).collect();
        if let Some(m) = crate::stats::median(&pressures) {
            let mut kept = 0;
            for k in 0..usable.len() {
                let (i, v) = (index.get(k), usable[k].1);
                let off = v[0].is_finite() && !(0.5 * m..=2.0 * m).contains(&v[0]);
                if off {
                    drops.add(
                        "pressure more than a factor of 2 from the column's median (two units in one column?)",
                        raw.lines[i],
                        Some(format!("median {m:.1} Pa")),
                    );
                } else {
                    index.set(kept, i);
                    usable[kept] = usable[k];
                    kept += 1;
                }
            }
            usable.truncate(kept);
        }
    }
    // 2. The most rows that are in time order: an isolated spike (a flipped bit, a 2^63 µs
    // stamp) loses itself, not every row after it.
    let in_order = longest_in_order(&usable, |r| r.0);
    if usable.len() >= 4 && 2 * in_order.iter().filter(|&&k| k).count() < usable.len() {
        for k in 0..usable.len() {
            drops.add(
                "times mostly out of order: the stream is refused",
                raw.lines[index.get(k)],
                None,
            );
        }
        return (Vec::new(), drops.report(&raw.name));
    }
    // 3. Those rows, without duplicates: compacted in place, `kept` rows kept so far.
    let mut kept: usize = 0;
    for k in 0..usable.len() {
        let (i, row) = (index.get(k), usable[k]);
        let line = raw.lines[i];
        let last = kept.checked_sub(1).map(|j| usable[j]);
        if !in_order[k] {
            let (reason, detail) = out_of_order(line, row.0, last.map(|r| r.0));
            drops.add(reason, line, detail);
            continue;
        }
        match rejection(raw, i, row, last.as_ref()) {
            Some((reason, detail)) => drops.add(reason, line, detail),
            None => {
                usable[kept] = row;
                kept += 1;
            }
        }
    }
    usable.truncate(kept);
    usable.shrink_to_fit();
    (usable, drops.report(&raw.name))
}

/// The raw row of each usable row in [`finalize`]: stored only from the first row left out on
/// (before it, usable row k is raw row k), so a clean stream's rows need no index beside them.
#[derive(Default)]
struct RowIndex(Vec<usize>);

impl RowIndex {
    /// Usable row `k` (the next one) is raw row `i`.
    fn push(&mut self, k: usize, i: usize) {
        if self.0.is_empty() && k == i {
            return;
        }
        if self.0.is_empty() {
            self.0 = (0..k).collect();
        }
        self.0.push(i);
    }

    /// The raw row of usable row `k`.
    fn get(&self, k: usize) -> usize {
        self.0.get(k).copied().unwrap_or(k)
    }

    /// Usable row `k` is now raw row `i` (`k` ≤ the rows so far: the rows are compacted).
    fn set(&mut self, k: usize, i: usize) {
        if i == k && self.0.is_empty() {
            return;
        }
        if self.0.is_empty() {
            self.0 = (0..k).collect();
        }
        if k < self.0.len() {
            self.0[k] = i;
        } else {
            self.0.push(i);
        }
    }
}

/// Which of the rows belong to a longest run of non-decreasing times (one, when there are
/// several), found in O(n log n) by patience sorting.
fn longest_in_order<R>(rows: &[R], time: impl Fn(&R) -> f64) -> Vec<bool> {
    // A log's rows are nearly always in order already: then the run is all of them.
    if rows.windows(2).all(|w| time(&w[0]) <= time(&w[1])) {
        return vec![true; rows.len()];
    }
    // tails[l]: the row ending the best run of length l + 1 found so far (smallest end time).
    let mut tails: Vec<usize> = Vec::new();
    let mut prev: Vec<Option<usize>> = vec![None; rows.len()];
    for (k, row) in rows.iter().enumerate() {
        let t = time(row);
        let at = tails.partition_point(|&j| time(&rows[j]) <= t);
        prev[k] = at.checked_sub(1).map(|a| tails[a]);
        if at == tails.len() {
            tails.push(k);
        } else {
            tails[at] = k;
        }
    }
    let mut keep = vec![false; rows.len()];
    let mut k = tails.last().copied();
    while let Some(j) = k {
        keep[j] = true;
        k = prev[j];
    }
    keep
}

/// The reason a row outside the in-order run is dropped: its time is before the last row kept
/// (`last`), or it jumps ahead of the rows that follow it.
fn out_of_order(line: u64, t: f64, last: Option<f64>) -> (&'static str, Option<String>) {
    match last {
        Some(lt) if t < lt => (
            "time went backwards",
            Some(format!("first at line {line}: {t:.6} s after {lt:.6} s")),
        ),
        _ => (
            "time jumps ahead of the rows that follow (an isolated outlier)",
            Some(format!("first at line {line}: {t:.6} s")),
        ),
    }
}

/// Why row `i` of `raw` (its time and values `row`, the values capped at ±1e9)
/// cannot follow the last row kept, with a detail for the report; `None` when it is kept.
fn rejection(
    raw: &Raw,
    i: usize,
    (t, v): Row,
    last: Option<&Row>,
) -> Option<(&'static str, Option<String>)> {
    if !t.is_finite() {
        return Some(("no valid time", None));
    }
    if let Some(Some(reason)) = raw.marks.get(i) {
        return Some((reason, None));
    }
    if !raw.fields.required(&v) {
        return Some((
            "a required value is empty, not finite or beyond ±1e9 (SI units)",
            None,
        ));
    }
    if let Some(why) = raw.fields.implausible(&v) {
        return Some((why, None));
    }
    let &(lt, lv) = last?;
    if t == lt {
        let same = lv.iter().zip(&v).all(|(a, b)| a.to_bits() == b.to_bits());
        return Some(if same {
            ("exact duplicate of the previous row", None)
        } else {
            (
                "same time as the previous row but different values (the first was kept)",
                None,
            )
        });
    }
    if t < lt {
        return Some(out_of_order(raw.lines[i], t, Some(lt)));
    }
    None
}

/// A finalized stream before the typed conversion, keyed for merging.
struct Merged {
    raw: Raw,
    sources: Vec<String>,
    rows: Vec<Row>,
}

/// The key streams are merged by and sorted in: kind, priority, name.
type Key = (Kind, u8, String);

/// A GPS vertical accuracy logged in its own message, to be joined: the GPS stream's name, the
/// rows (`[vacc, -, -]`, time on the log's clock) and the files it came from.
type VaccRows = (String, Vec<Row>, Vec<String>);

/// Combines the raw streams of a set of files on `clock` into the flight log, in the numbered
/// steps below.
pub(super) fn combine(
    names: &[&str],
    raws: Vec<(usize, Raw)>,
    clock: Clock,
    mut reports: Vec<FileReport>,
    mut warnings: Vec<String>,
    mut notes: Vec<String>,
) -> Result<FlightLog> {
    // 1. Each raw stream on the chosen clock, the same stream from several files merged (or
    // refused: two logs), the times where one input takes over from another kept.
    let mut breaks = Vec::new();
    let merged = on_clock(
        names,
        raws,
        &clock,
        &mut reports,
        &mut warnings,
        (&mut notes, &mut breaks),
    )?;
    if merged.is_empty() {
        return Err(Error::input(
            names[0],
            None,
            None,
            format!("no stream has any valid row; {}", warnings.join("; ")),
        ));
    }
    // 2. The common time origin.
    let time_origin = time_origin(&merged);
    // 3. Typed streams.
    let (mut log, vacc, attitudes) = typed_streams(merged, clock, time_origin);
    log.breaks = breaks.iter().map(|b| b - time_origin).collect();
    log.breaks.sort_by(f64::total_cmp);
    log.breaks.dedup();
    // 4. GPS vertical accuracy logged in a separate message (ArduPilot GPA) joins its GPS by time.
    join_vacc(&mut log.gps, vacc, time_origin, &mut notes);
    // 5. One attitude: the best source.
    log.attitude = choose_attitude(attitudes, &mut notes);
    log.files = reports;
    log.warnings = warnings;
    log.notes = notes;
    Ok(log)
}

/// Step 1: each raw stream on `clock` ([`finalize`], its drops in its file's report and the
/// warnings), keyed for merging ([`add_stream`], which refuses two logs and records in
/// `breaks` the times where one input takes over from another); a stream without that clock,
/// without a valid row, or whose rate no time unit gives ([`implausible_rate`]) is left out
/// with a warning.
fn on_clock(
    names: &[&str],
    raws: Vec<(usize, Raw)>,
    clock: &Clock,
    reports: &mut [FileReport],
    warnings: &mut Vec<String>,
    (notes, breaks): (&mut Vec<String>, &mut Vec<f64>),
) -> Result<BTreeMap<Key, Merged>> {
    let mut merged: BTreeMap<Key, Merged> = BTreeMap::new();
    for (fi, mut raw) in raws {
        let file = names[fi];
        let Some(axis) = raw.times.iter().find(|a| a.clock == *clock) else {
            let have: Vec<String> = raw.times.iter().map(|a| a.column.clone()).collect();
            warnings.push(format!(
                "{file}: stream {} left out: its time ({}) cannot be put on the clock of the other files ({clock})",
                raw.name,
                have.join(", ")
            ));
            continue;
        };
        let (rows, mut dropped) = finalize(&raw, axis);
        let where_ = if reports[fi].rows_are_offsets {
            for d in &mut dropped {
                d.reason = d.reason.replace("first at line ", "first at byte offset ");
            }
            "records at byte offsets"
        } else {
            "lines"
        };
        warnings.extend(dropped.iter().map(|d| drop_warning(file, d, where_)));
        let report = &mut reports[fi];
        report.dropped.extend(dropped);
        if rows.is_empty() {
            warnings.push(format!("{file}: stream {} has no valid rows", raw.name));
            continue;
        }
        if let Some(why) = implausible_rate(&rows, axis) {
            warnings.push(format!("{file}: stream {} left out: {why}", raw.name));
            continue;
        }
        if !report.streams.contains(&raw.name) {
            report.streams.push(raw.name.clone());
        }
        // The rows are all that is read of the stream from here on.
        raw.drop_columns();
        add_stream(&mut merged, raw, file, rows, (notes, breaks))?;
    }
    Ok(merged)
}

/// Fewer rows than this are too few to judge a stream's rate by.
const RATE_CHECK_MIN_ROWS: usize = 8;

/// Why the kept `rows` of a stream on `axis` cannot be in the time unit they were read in,
/// when their median rate is outside [`units::PLAUSIBLE_RATE_HZ`] (a µs column that holds ns,
/// a table read in s whose times are µs): the format, the column name or the map fixed the
/// unit, and it is not the data's. `None` for a plausible rate, or fewer than
/// [`RATE_CHECK_MIN_ROWS`] rows.
fn implausible_rate(rows: &[Row], axis: &TimeAxis) -> Option<String> {
    if rows.len() < RATE_CHECK_MIN_ROWS {
        return None;
    }
    // The steps, in one vector whose median is found in place (the accelerometer's stream has
    // a row per 5 ms: a copy of its times, of its steps and of those again was the largest
    // allocation in reading a log).
    let mut steps: Vec<f64> = Vec::with_capacity(rows.len());
    steps.extend(
        rows.windows(2)
            .map(|w| w[1].0 - w[0].0)
            .filter(|d| d.is_finite() && *d > 0.0),
    );
    let step = crate::stats::median_in_place(&mut steps)?;
    let rate = 1.0 / step;
    if units::plausible_rate(rate) {
        return None;
    }
    let (lo, hi) = units::PLAUSIBLE_RATE_HZ;
    Some(format!(
        "its time {} has a median step of {step:.3e} s, a rate of {rate:.3e} Hz, outside {lo}–{hi} Hz: the time is not in the unit it is read in (give it with the column map, e.g. `time=time:us`)",
        axis.column
    ))
}

/// The warning for rows of a stream of `file` dropped for one reason.
fn drop_warning(file: &str, d: &Dropped, where_: &str) -> String {
    format!(
        "{file}: {}: {} rows dropped: {} ({where_} {}{})",
        d.stream,
        d.rows,
        d.reason,
        d.lines
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", "),
        if d.rows > d.lines.len() { ", …" } else { "" }
    )
}

/// At least this share of the samples of the shorter of two copies of one stream must be at
/// the same times for the copies to be one log exported twice (a `.bin` and its CSVs).
const SAME_LOG_SHARE: f64 = 0.5;

/// Adds the kept `rows` of `raw` from `file` to `merged`: a new stream, or the same stream from
/// another file, which is one of three things:
///
/// * the same samples exported twice (a per-type CSV and a multi-type CSV of one tlog, a binary
///   log and its CSV exports: at least [`SAME_LOG_SHARE`] of the shorter copy's times are in
///   the other), merged on time, keeping one copy of identical samples, with a note;
/// * the next log, after the first (the time ranges do not overlap: two tlogs of one day, two
///   `.bin` of one boot): merged on time, with a note and the middle of the time between them
///   in `breaks` (a flight boundary, see [`FlightLog::flights`]);
/// * another log over the same time, which is refused with an error naming both files.
fn add_stream(
    merged: &mut BTreeMap<Key, Merged>,
    raw: Raw,
    file: &str,
    rows: Vec<Row>,
    (notes, breaks): (&mut Vec<String>, &mut Vec<f64>),
) -> Result<()> {
    let key = (raw.kind(), raw.priority, raw.name.clone());
    let Some(m) = merged.get_mut(&key) else {
        let sources = vec![file.to_owned()];
        merged.insert(key, Merged { raw, sources, rows });
        return Ok(());
    };
    let span = |r: &[Row]| (r[0].0, r[r.len() - 1].0);
    let ((a0, a1), (b0, b1)) = (span(&m.rows), span(&rows));
    let shorter = m.rows.len().min(rows.len());
    let mut all = std::mem::take(&mut m.rows);
    let before = all.len() + rows.len();
    all.extend(rows);
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    all.dedup_by(|b, a| a.0 == b.0);
    let removed = before - all.len();
    let same_log = removed as f64 >= SAME_LOG_SHARE * shorter as f64;
    let disjoint = a1 < b0 || b1 < a0;
    if !same_log && !disjoint {
        return Err(Error::input(
            file,
            None,
            None,
            format!(
                "stream {} is also in {}, over the same time ({a0:.3}–{a1:.3} s there, {b0:.3}–{b1:.3} s here) with other samples ({removed} of {shorter} at the same times): these are two different logs, not one. Fuse each log on its own, or put each in its own folder and give them to `altfuse batch`, which fuses every flight separately",
                m.raw.name,
                m.sources.join(", "),
            ),
        ));
    }
    m.sources.push(file.to_owned());
    if same_log {
        notes.push(format!(
            "{}: the same stream is in {}; merged on time, {removed} samples present in more than one file were kept once",
            m.raw.name,
            m.sources.join(" and ")
        ));
    } else {
        // Between the earlier piece's last sample and the later one's first: in the gap the
        // other streams of the two logs share, so every stream is split at one place.
        let (earlier, later) = if a1 < b0 {
            (m.sources[..m.sources.len() - 1].join(", "), file.to_owned())
        } else {
            (file.to_owned(), m.sources[..m.sources.len() - 1].join(", "))
        };
        let (gap_start, gap_end) = if a1 < b0 { (a1, b0) } else { (b1, a0) };
        breaks.push(0.5 * (gap_start + gap_end));
        notes.push(format!(
            "{}: {later} begins after {earlier} ends ({gap_start:.3} s → {gap_end:.3} s on the clock): the next log, a separate flight",
            m.raw.name,
        ));
    }
    m.rows = all;
    Ok(())
}

/// Step 2: the time origin (s on the clock): the earliest first sample of any stream but a
/// GPS accuracy, 0 when there is none.
fn time_origin(merged: &BTreeMap<Key, Merged>) -> f64 {
    let time_origin = merged
        .values()
        .filter(|m| m.raw.kind() != Kind::GpsVacc)
        .filter_map(|m| m.rows.first().map(|r| r.0))
        .fold(f64::INFINITY, f64::min);
    if time_origin.is_finite() {
        time_origin
    } else {
        0.0
    }
}

/// Step 3: the merged streams as the typed streams of a log on `clock`, in key order, their
/// times in s from `time_origin`; returns the log, the GPS accuracies still to be joined and
/// the attitude candidates (in priority order).
fn typed_streams(
    merged: BTreeMap<Key, Merged>,
    clock: Clock,
    time_origin: f64,
) -> (FlightLog, Vec<VaccRows>, Vec<AttitudeStream>) {
    let mut log = FlightLog::empty(clock, time_origin);
    let mut vacc: Vec<VaccRows> = Vec::new();
    let mut attitudes: Vec<AttitudeStream> = Vec::new();
    for (_, m) in merged {
        let Merged { raw, sources, rows } = m;
        let t = |r: &Row| r.0 - time_origin;
        // The accelerometer's rows (the largest stream) are taken by value: its sample is the
        // size of a row and is written over it, in the same memory (`collect` from `into_iter`
        // reuses the allocation), instead of beside it. A smaller sample would keep the row's
        // room, so the other streams are copied.
        let datum = Datum {
            frame: raw.frame,
            name: raw.datum,
            origin_msl: raw.origin_msl,
        };
        match raw.fields {
            Fields::Gps { .. } => log.gps.push(GpsStream {
                name: raw.name,
                sources,
                meta: raw.frame,
                samples: rows.iter().map(|r| gps_sample(t(r), r.1)).collect(),
            }),
            Fields::GpsVacc { .. } => vacc.push((raw.join.unwrap_or_default(), rows, sources)),
            Fields::Baro { .. } => log.baro.push(BaroStream {
                name: raw.name,
                sources,
                meta: datum,
                samples: rows.iter().map(|r| baro_sample(t(r), r.1)).collect(),
            }),
            Fields::Accel { axes, .. } => log.accel.push(AccelStream {
                name: raw.name,
                sources,
                meta: axes,
                samples: rows
                    .into_iter()
                    .map(|r| accel_sample(t(&r), r.1, axes))
                    .collect(),
            }),
            Fields::Attitude { .. } => attitudes.push(AttitudeStream {
                name: raw.name,
                sources,
                meta: (),
                samples: rows.iter().map(|r| attitude_sample(t(r), r.1)).collect(),
            }),
            Fields::Reference { .. } => log.reference.push(ReferenceStream {
                name: raw.name,
                sources,
                meta: datum,
                samples: rows.iter().map(|r| reference_sample(t(r), r.1)).collect(),
            }),
        }
    }
    (log, vacc, attitudes)
}

/// Step 4: each vertical accuracy (m) joined to the samples of its GPS stream that have none,
/// from its nearest row within 0.1 s, with a note (or a note that there is no such stream).
fn join_vacc(
    gps: &mut [GpsStream],
    vacc: Vec<VaccRows>,
    time_origin: f64,
    notes: &mut Vec<String>,
) {
    for (target, rows, sources) in vacc {
        let Some(gps) = gps.iter_mut().find(|g| g.name == target) else {
            notes.push(format!(
                "{}: vertical accuracy for `{target}` not used: no such GPS stream",
                sources.join(", ")
            ));
            continue;
        };
        let times: Vec<f64> = rows.iter().map(|r| r.0 - time_origin).collect();
        let mut joined = 0;
        for s in gps.samples.iter_mut().filter(|s| s.vacc.is_none()) {
            if let Some(j) = nearest_within(&times, s.t) {
                s.vacc = Some(rows[j].1[0]); // the GpsVacc row: [vacc, -, -]
                joined += 1;
            }
        }
        gps.sources.extend(sources.iter().cloned());
        notes.push(format!(
            "{}: vertical accuracy joined to {} of {} `{target}` samples (nearest within 0.1 s)",
            sources.join(", "),
            joined,
            gps.samples.len()
        ));
    }
}

/// The index of the time in the sorted `times` (s) nearest to `t` (the earlier on a tie), when
/// it is within 0.1 s.
fn nearest_within(times: &[f64], t: f64) -> Option<usize> {
    let k = times.partition_point(|&x| x < t);
    let near = [k.checked_sub(1), Some(k)]
        .into_iter()
        .flatten()
        .filter(|&j| j < times.len())
        .min_by(|&a, &b| (times[a] - t).abs().total_cmp(&(times[b] - t).abs()));
    near.filter(|&j| (times[j] - t).abs() <= 0.1)
}

/// Step 5: the attitude from the best source (lowest priority value; `attitudes` come sorted by
/// it), the others noted as not used.
fn choose_attitude(
    attitudes: Vec<AttitudeStream>,
    notes: &mut Vec<String>,
) -> Option<AttitudeStream> {
    if let Some(first) = attitudes.first() {
        let others: Vec<&str> = attitudes[1..].iter().map(|a| a.name.as_str()).collect();
        if !others.is_empty() {
            notes.push(format!(
                "attitude from {}; not used: {}",
                first.name,
                others.join(", ")
            ));
        }
    }
    attitudes.into_iter().next()
}
