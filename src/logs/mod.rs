//! Flight-log readers: autopilot CSV exports → typed sensor streams on one clock.
//!
//! [`read_logs`] takes the **bytes** of one or more files (so the same code runs in the browser,
//! where JavaScript reads the `File`, and natively) and returns a [`FlightLog`]: every GPS
//! receiver, barometer and accelerometer found, the attitude, and the autopilot's own altitude
//! estimates, each a stream of samples strictly increasing in time, in SI units, with a report
//! of what was read, which units were assumed and which rows were dropped and why.
//!
//! ## Formats recognised (from the header, and the file name where that helps)
//!
//! | format | how it is recognised | module |
//! |---|---|---|
//! | PX4 `ulog2csv`, one file per topic and instance | a known topic in the name `<log>_<topic>_<n>.csv`, or the topic's column signature | `px4` |
//! | ArduPilot DataFlash through `mavlogdump --format csv`, one file per message type | a `TimeUS` column | `ardupilot` |
//! | MAVLink telemetry (`.tlog`) through `mavlogdump`, per type or one sparse multi-type table | columns `TYPE.field` with an upper-case `TYPE` | `mavlink` |
//! | any other table with a time column | column roles guessed from the names, or given by a [`ColumnMap`] | `generic` |
//! | PX4 ULog, ArduPilot DataFlash, MAVLink `.tlog` **binary logs** | their first bytes (never the name) | `binary`, then the three readers above |
//!
//! A binary log is read natively, streamed, into the columns its CSV export would have (one
//! table per topic instance or message type), which go through the same readers: the streams
//! are those of the export (`tests/binary_logs.rs` checks it on every log of `tests/data/`).
//! Its report ([`FileReport::messages`], notes, warnings) says what it held and what was
//! skipped where (byte offsets); its parameters, firmware and vehicle are in [`FlightLog`].
//! Documentation (`.md`) and other binary data given alongside are skipped with a line in the
//! report.
//!
//! Beside the sensors, every format's flight modes, logged messages, camera triggers and
//! rangefinders are read (`events`: [`FlightLog::modes`], [`FlightLog::messages`],
//! [`FlightLog::photos`], [`FlightLog::ranges`]), on the same clock.
//!
//! ## Conventions of the output
//!
//! * Time `t` in seconds from [`FlightLog::time_origin`], on the one [`Clock`] shared by every file
//!   of the set ([`FlightLog::clock`]): the autopilot's time since boot when every stream has it
//!   and it does not restart, else the Unix time that `mavlogdump` writes (`timestamp`).
//! * Altitudes in m, up positive; each stream says what its zero is ([`AltFrame`]).
//! * Pressure in Pa, temperature in °C, angles in rad, accelerations in m/s² as **specific force
//!   in body FRD axes** (about −9.8 m/s² on z at rest).
//! * No NaN or infinity ever appears in a sample: rows with an empty or non-finite required cell,
//!   or one beyond ±1e9 in SI units (a corrupt number), are dropped and counted (such an optional
//!   cell, a temperature or an accuracy, is left out); exact duplicate rows are dropped and
//!   counted, and a row whose time does not advance is dropped and reported with its line number.

mod ardupilot;
mod binary;
mod combine;
mod events;
mod flights;
mod generic;
mod map;
mod mavlink;
mod px4;
#[doc(hidden)]
pub mod synth;
pub mod synthetic;
mod table;
mod toolkit;
mod types;
pub mod units;

pub use flights::{select_flight, single_flight, FlightSpan, FLIGHT_GAP_S};
use map::MapUse;
pub use map::{ColumnMap, MapEntry, Role};
pub use types::*;
pub use units::{Quantity, Unit};

use crate::error::{Error, Result};
use combine::{choose_clock, combine};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fmt;
use table::{CellKind, Columns, Table};
use toolkit::{nan, Ctx, Fields, Kind, Raw, TimeAxis};

/// One file handed to [`read_logs`]: its name (used for format detection and messages) and bytes.
#[derive(Debug, Clone, Copy)]
pub struct InputFile<'a> {
    /// The file name as the user sees it (no directory needed), e.g. `log_0036_BARO.csv`.
    pub name: &'a str,
    /// The whole file content.
    pub bytes: &'a [u8],
}

/// Classifies a file that is not a CSV table: documentation by its name, anything else by its
/// content (binary logs are read by [`binary`], other binary data is skipped).
fn skip_reason(file: &InputFile) -> Option<(LogFormat, String)> {
    let lower = file.name.to_ascii_lowercase();
    let b = file.bytes;
    let ext = lower.rsplit_once('.').map_or("", |(_, e)| e);
    if binary::sniff(b).is_some() {
        return None;
    }
    if matches!(
        ext,
        "md" | "markdown" | "pdf" | "html" | "json" | "yaml" | "yml" | "param" | "parm"
    ) {
        return Some((
            LogFormat::NotALog,
            format!("skipped: `.{ext}` is documentation or settings, not a log table"),
        ));
    }
    if table::looks_binary(b) && table::utf16_bom(b).is_none() {
        let what = match ext {
            "ulg" => "binary data without the ULog header (`ULog` + version) a PX4 log starts with",
            "bin" => "binary data that does not start with a DataFlash FMT record (`A3 95 80`)",
            "tlog" => "binary data that does not start with a time-stamped MAVLink frame",
            _ => "binary data, not a CSV table or a flight log",
        };
        return Some((
            LogFormat::Binary(BinaryKind::Other),
            format!("skipped: {what}"),
        ));
    }
    None
}

/// The content of one CSV file: all in memory, or its first bytes and a reader of the rest.
enum Body<'b> {
    Whole(&'b [u8]),
    Stream {
        head: Vec<u8>,
        rest: Box<dyn std::io::Read + 'b>,
        len: usize,
    },
}

/// At most this many header names of a generic table are kept in its report.
const MAX_HEADERS_REPORTED: usize = 500;

/// Reads one CSV file into raw streams.
fn read_file(
    name: &str,
    body: Body<'_>,
    map: &ColumnMap,
    uses: &mut MapUse,
    progress: &dyn Fn(f64),
) -> Result<(FileReport, Vec<Raw>, Vec<events::EventRaw>)> {
    let mut table = match body {
        Body::Whole(bytes) => Table::open(name, bytes)?,
        Body::Stream { head, rest, len } => Table::open_stream(name, head, rest, len)?,
    };
    table.progress = Some(table::Progress(progress));
    uses.record(name, &table.headers);
    read_table(&table, map, None)
}

/// Reads an opened table: recognises its format (or takes the one given, for a binary log's
/// message type) and runs that format's reader.
fn read_table(
    table: &Table<'_>,
    map: &ColumnMap,
    given: Option<(LogFormat, Option<String>)>,
) -> Result<(FileReport, Vec<Raw>, Vec<events::EventRaw>)> {
    let name = table.name;
    let forced_generic = table
        .headers
        .iter()
        .any(|h| map.get(h).is_some_and(|e| e.role == Role::Time));
    let (format, topic) = if let Some(g) = given {
        g
    } else if forced_generic {
        (LogFormat::Generic, None)
    } else if mavlink::recognise(table) {
        (LogFormat::MavlinkCsv, None)
    } else if let Some(t) = ardupilot::recognise(table) {
        (LogFormat::ArduPilotCsv, Some(t))
    } else if let Some(t) = px4::recognise(table) {
        (LogFormat::Px4Csv, Some(t))
    } else {
        (LogFormat::Generic, None)
    };
    let mut ctx = Ctx {
        table,
        map,
        report: FileReport::new(name, format),
    };
    if format == LogFormat::Generic {
        ctx.report.headers = table
            .headers
            .iter()
            .take(MAX_HEADERS_REPORTED)
            .cloned()
            .collect();
    }
    if table.had_bom {
        ctx.note("UTF-8 byte-order mark skipped");
    }
    if let Some(endian) = table.utf16 {
        ctx.note(format!(
            "the file is UTF-16 text ({endian}, with a byte-order mark), decoded to UTF-8"
        ));
    }
    if table.decimal_comma {
        ctx.note("decimal commas read as points (`;`-separated, numbers written like `1,5`)");
    }
    for (column, idx) in &table.duplicates {
        let numbers: Vec<String> = idx.iter().map(|i| (i + 1).to_string()).collect();
        let and = |v: &[String]| match v {
            [] => String::new(),
            [one] => one.clone(),
            [init @ .., last] => format!("{} and {last}", init.join(", ")),
        };
        let rest = numbers.get(1..).unwrap_or_default();
        ctx.report.warnings.push(format!(
            "columns {} of the header are {} named `{column}`: column {} (the first) is used, column{} {} ignored",
            and(&numbers),
            if numbers.len() > 2 { "all" } else { "both" },
            numbers[0],
            if rest.len() > 1 { "s" } else { "" },
            and(rest)
        ));
    }
    if let Some(ev) = events::read(&mut ctx, format, topic.as_deref())? {
        return Ok((ctx.report, Vec::new(), ev));
    }
    let raws = match (format, topic) {
        (LogFormat::MavlinkCsv, _) => mavlink::read(&mut ctx)?,
        (LogFormat::ArduPilotCsv, Some(t)) => ardupilot::read(&mut ctx, &t)?,
        (LogFormat::Px4Csv, Some(t)) => px4::read(&mut ctx, &t)?,
        _ => generic::read(&mut ctx)?,
    };
    Ok((ctx.report, raws, Vec::new()))
}

/// Reads a set of log files (one flight) and combines them on one clock.
///
/// Files that are not CSV tables are skipped with a report line; a CSV that cannot be read is an
/// error when the set has nothing else, and a warning (the file left out) otherwise.
///
/// ```
/// use altfuse::logs::{read_logs, ColumnMap, InputFile, LogFormat};
/// let baro = b"timestamp,TimeUS,Alt,Press,Temp\n1.0,1000000,0.5,101000,30\n1.1,1100000,0.6,100999,30\n";
/// let log = read_logs(&[InputFile { name: "x_BARO.csv", bytes: baro }], &ColumnMap::new()).unwrap();
/// assert_eq!(log.files[0].format, LogFormat::ArduPilotCsv);
/// assert_eq!(log.baro[0].samples[1].pressure_pa, Some(100_999.0));
/// assert!((log.baro[0].samples[1].t - 0.1).abs() < 1e-9);
/// ```
pub fn read_logs(files: &[InputFile], map: &ColumnMap) -> Result<FlightLog> {
    read_logs_with_progress(files, map, &|_| {})
}

/// [`read_logs`], reporting how far it is for a progress bar: `progress(x)` with `x` the files
/// read so far, fractional within a file (2.25: two files read and a quarter of the third's
/// rows). The CLI and the browser's worker read from streams instead
/// ([`read_logs_streaming`]).
pub fn read_logs_with_progress(
    files: &[InputFile],
    map: &ColumnMap,
    progress: &dyn Fn(f64),
) -> Result<FlightLog> {
    let names: Vec<&str> = files.iter().map(|f| f.name).collect();
    read_logs_impl(
        &names,
        &mut |i| Ok(Loaded::Whole(Cow::Borrowed(files[i].bytes))),
        map,
        progress,
        None,
    )
}

/// One file's content for [`read_logs_streaming`]: a reader from its first byte, and its size.
pub struct LogStream<'a> {
    /// Reads the file's bytes from the start.
    pub reader: Box<dyn std::io::Read + 'a>,
    /// The file's size in bytes, for the progress (0 when unknown).
    pub len: u64,
}

impl fmt::Debug for LogStream<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "LogStream({} bytes)", self.len)
    }
}

/// [`read_logs_with_progress`] for files that `open(i)` gives as readers, one at a time: each
/// file is parsed as it is read, in chunks, so neither a whole file nor more than one file's
/// reader is in memory, only the parsed samples (the CLI and the browser's worker read logs this
/// way). The format is recognised from the first 64 KiB, as from the whole file; UTF-16 text is
/// read whole to be decoded. An error from `open`, or from reading those first bytes, stops the
/// read; a later read error leaves the file out, as a file that cannot be parsed.
pub fn read_logs_streaming<'a>(
    names: &[&str],
    open: &mut dyn FnMut(usize) -> Result<LogStream<'a>>,
    map: &ColumnMap,
    progress: &dyn Fn(f64),
) -> Result<FlightLog> {
    read_logs_impl(
        names,
        &mut |i| open(i).map(Loaded::Stream),
        map,
        progress,
        None,
    )
}

/// [`read_logs`] taking from binary logs only the message types (DataFlash, MAVLink: `BARO`,
/// `SCALED_PRESSURE`) and ULog topics (`sensor_baro`, or one instance, `sensor_baro_1`) in
/// `only`, as a set of CSV exports of just those types would give. CSV files are read whole.
///
/// ```
/// use altfuse::logs::{read_logs_only, ColumnMap, InputFile};
/// let baro = b"timestamp,TimeUS,Alt,Press,Temp\n1.0,1000000,0.5,101000,30\n1.1,1100000,0.6,100999,30\n";
/// let files = [InputFile { name: "x_BARO.csv", bytes: baro }];
/// let log = read_logs_only(&files, &ColumnMap::new(), &["BARO"]).unwrap();
/// assert_eq!(log.baro.len(), 1);
/// ```
pub fn read_logs_only(files: &[InputFile], map: &ColumnMap, only: &[&str]) -> Result<FlightLog> {
    let names: Vec<&str> = files.iter().map(|f| f.name).collect();
    read_logs_impl(
        &names,
        &mut |i| Ok(Loaded::Whole(Cow::Borrowed(files[i].bytes))),
        map,
        &|_| {},
        Some(only),
    )
}

enum Loaded<'a> {
    Whole(Cow<'a, [u8]>),
    Stream(LogStream<'a>),
}

/// The first bytes of a stream, as many as [`table::HeadScan`] asks for (the whole file
/// when it is shorter).
#[derive(Debug)]
struct Head {
    bytes: Vec<u8>,
    /// Whether the stream ended there.
    ended: bool,
    /// How many bytes of the head were looked at to decide that it was enough
    /// ([`table::HeadScan::examined`]): at most its length, however small the reads. Kept for
    /// the tests, which count it instead of timing the read.
    #[cfg_attr(not(test), allow(dead_code))]
    examined: usize,
}

/// Reads a stream's [`Head`]: linear in its length whatever the size of each read (each read is
/// copied once from one reused buffer and each byte scanned once).
fn read_head(name: &str, reader: &mut dyn std::io::Read) -> Result<Head> {
    let mut bytes = Vec::with_capacity(table::SNIFF_BYTES + 4096);
    let mut buf = vec![0u8; table::SNIFF_BYTES];
    let mut scan = table::HeadScan::default();
    loop {
        if scan.enough(&bytes) {
            let examined = scan.examined;
            return Ok(Head {
                bytes,
                ended: false,
                examined,
            });
        }
        let n = loop {
            match reader.read(&mut buf) {
                Ok(n) => break n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(Error::input(name, None, None, format!("cannot read: {e}"))),
            }
        };
        if n == 0 {
            let examined = scan.examined;
            return Ok(Head {
                bytes,
                ended: true,
                examined,
            });
        }
        bytes.extend_from_slice(&buf[..n.min(buf.len())]);
    }
}

fn read_logs_impl<'a>(
    names: &[&str],
    load: &mut dyn FnMut(usize) -> Result<Loaded<'a>>,
    map: &ColumnMap,
    progress: &dyn Fn(f64),
    only: Option<&[&str]>,
) -> Result<FlightLog> {
    if names.is_empty() {
        return Err(Error::input(
            "(no files)",
            None,
            None,
            "no log files were given",
        ));
    }
    // One name and one report per input file, and per message type of a binary log (the
    // streams of which are named after these).
    let mut all_names: Vec<String> = Vec::with_capacity(names.len());
    let mut reports = Vec::with_capacity(names.len());
    let mut raws: Vec<(usize, Raw)> = Vec::new();
    let mut event_raws: Vec<(usize, events::EventRaw)> = Vec::new();
    let mut errors: Vec<Error> = Vec::new();
    let mut extra = Extracted::default();
    let mut uses = MapUse::new(map);
    for (i, name) in names.iter().enumerate() {
        // A whole file, or the first bytes of a streamed one (all of it when it is short).
        let (bytes, rest) = match load(i)? {
            Loaded::Whole(bytes) => (bytes, None),
            Loaded::Stream(LogStream { mut reader, len }) => {
                let head = read_head(name, &mut *reader)?;
                if head.ended {
                    (Cow::Owned(head.bytes), None)
                } else {
                    (Cow::Owned(head.bytes), Some((reader, len)))
                }
            }
        };
        let file = &InputFile {
            name,
            bytes: &bytes,
        };
        if let Some(kind) = binary::sniff(file.bytes) {
            let len = rest.as_ref().map_or(bytes.len() as u64, |(_, l)| *l);
            let head = std::io::Cursor::new(&bytes[..]);
            let mut reader: Box<dyn std::io::Read + '_> = match rest {
                Some((rest, _)) => Box::new(std::io::Read::chain(head, rest)),
                None => Box::new(head),
            };
            let read = binary::read(name, kind, &mut *reader, len, &|f| {
                progress(i as f64 + 0.9 * f)
            });
            // Its records are read; its tables become streams next.
            progress(i as f64 + 0.95);
            match read {
                Ok(log) => read_binary(
                    name,
                    kind,
                    log,
                    map,
                    &mut all_names,
                    &mut reports,
                    &mut raws,
                    &mut event_raws,
                    &mut extra,
                    &mut uses,
                    only,
                ),
                Err(e) => {
                    all_names.push((*name).to_owned());
                    let mut r = FileReport::new(name, LogFormat::Unreadable);
                    r.notes.push(e.to_string());
                    reports.push(r);
                    errors.push(e);
                }
            }
            progress((i + 1) as f64);
            continue;
        }
        all_names.push((*name).to_owned());
        if let Some((format, why)) = skip_reason(file) {
            let mut r = FileReport::new(file.name, format);
            r.notes.push(why);
            reports.push(r);
            progress((i + 1) as f64);
            continue;
        }
        let body = match rest {
            None => Body::Whole(&bytes),
            Some((rest, len)) => Body::Stream {
                head: bytes.into_owned(),
                rest,
                len: usize::try_from(len).unwrap_or(usize::MAX),
            },
        };
        let fi = all_names.len() - 1;
        match read_file(name, body, map, &mut uses, &|f| progress(i as f64 + f)) {
            Ok((mut report, file_raws, file_events)) => {
                if file_raws.is_empty() && file_events.is_empty() && report.notes.is_empty() {
                    report.notes.push("no usable columns".into());
                }
                raws.extend(file_raws.into_iter().map(|r| (fi, r)));
                event_raws.extend(file_events.into_iter().map(|r| (fi, r)));
                reports.push(report);
            }
            Err(e) => {
                let mut r = FileReport::new(name, LogFormat::Unreadable);
                r.notes.push(e.to_string());
                reports.push(r);
                errors.push(e);
            }
        }
        progress((i + 1) as f64);
    }
    // A map entry that names no column of any file is the user's mistake (a typo, the wrong
    // log): refused, listing the columns there are, before anything is fused without it.
    uses.check()?;
    two_kinds_of_binary_log(&reports)?;
    let names: Vec<&str> = all_names.iter().map(String::as_str).collect();
    if raws.is_empty() {
        if let Some(e) = errors.into_iter().next() {
            return Err(e);
        }
        let detail: Vec<String> = reports
            .iter()
            .map(|r| {
                let said: Vec<&str> = r
                    .notes
                    .iter()
                    .chain(&r.warnings)
                    .map(String::as_str)
                    .collect();
                format!("{} ({:?}: {})", r.name, r.format, said.join("; "))
            })
            .collect();
        return Err(Error::input(
            names[0],
            None,
            None,
            format!(
                "no GPS, barometer, accelerometer, attitude or altitude-estimate data found in {}",
                detail.join(", ")
            ),
        ));
    }
    let mut warnings: Vec<String> = reports
        .iter()
        .flat_map(|r| r.warnings.iter().map(move |w| format!("{}: {w}", r.name)))
        .collect();
    warnings.extend(errors.iter().map(|e| format!("file left out: {e}")));
    let mut notes = Vec::new();
    let offsets: Vec<bool> = reports.iter().map(|r| r.rows_are_offsets).collect();
    let clock = choose_clock(&raws, &names, &offsets, &mut notes, &mut warnings);
    let clock_offsets = events::clock_offsets(&raws, &clock);
    let mut log = combine(&names, raws, clock, reports, warnings, notes)?;
    log.parameters = extra.parameters;
    log.firmware = extra.firmware;
    log.vehicle = extra.vehicle;
    events::place(event_raws, &names, &clock_offsets, &mut log);
    Ok(log)
}

/// An error when a PX4 ULog and an ArduPilot DataFlash log are given together: never one log
/// (a `.tlog` may be the telemetry of either, so it is not refused with them).
fn two_kinds_of_binary_log(reports: &[FileReport]) -> Result<()> {
    let of = |kind: BinaryKind| {
        reports
            .iter()
            .find(|r| r.format == LogFormat::Binary(kind))
            .map(|r| r.name.as_str())
    };
    if let (Some(u), Some(d)) = (of(BinaryKind::ULog), of(BinaryKind::DataFlash)) {
        return Err(Error::input(
            d,
            None,
            None,
            format!(
                "a PX4 ULog ({u}) and an ArduPilot DataFlash log ({d}) are two different logs, not one: fuse each on its own, or put each in its own folder and give them to `altfuse batch`"
            ),
        ));
    }
    Ok(())
}

/// What binary logs give beside their streams.
#[derive(Default)]
struct Extracted {
    parameters: BTreeMap<String, f64>,
    firmware: Option<String>,
    vehicle: Option<String>,
}

/// Hands each table of a binary log to its format's reader, as the CSV export of that message
/// type would be, and records the log's own report (counts, skipped bytes, parameters).
#[allow(clippy::too_many_arguments)]
fn read_binary(
    name: &str,
    kind: BinaryKind,
    log: binary::BinLog,
    map: &ColumnMap,
    all_names: &mut Vec<String>,
    reports: &mut Vec<FileReport>,
    raws: &mut Vec<(usize, Raw)>,
    event_raws: &mut Vec<(usize, events::EventRaw)>,
    extra: &mut Extracted,
    uses: &mut MapUse,
    only: Option<&[&str]>,
) {
    let mut r = FileReport::new(name, LogFormat::Binary(kind));
    let records: usize = log.counts.values().sum();
    r.rows = records;
    r.notes.push(format!(
        "read natively: {records} records of {} message types; {} parameters; the rows of its tables are numbered by the byte offset of their record",
        log.counts.len(),
        log.parameters.len()
    ));
    if let Some(fw) = &log.firmware {
        r.notes.push(format!("firmware: {fw}"));
    }
    if let Some(v) = &log.vehicle {
        r.notes.push(format!("vehicle: {v}"));
    }
    r.notes.extend(log.notes);
    r.warnings.extend(log.warnings);
    r.messages = log.counts;
    all_names.push(name.to_owned());
    reports.push(r);
    extra.parameters.extend(log.parameters);
    extra.firmware = extra.firmware.take().or(log.firmware);
    extra.vehicle = extra.vehicle.take().or(log.vehicle);
    for t in log.tables {
        let binary::MemTable {
            name: tname,
            ty,
            headers,
            values,
            text,
            lines,
            ..
        } = t;
        uses.record(&tname, &headers);
        let topic = ty.rsplit_once('_').map_or(ty.as_str(), |(t, _)| t);
        if only.is_some_and(|o| !o.iter().any(|w| *w == ty || *w == topic)) {
            continue;
        }
        let table = Table::memory(&tname, headers, values, text, lines);
        let given = match kind {
            BinaryKind::ULog => px4::recognise(&table).map(|t| (LogFormat::Px4Csv, Some(t))),
            BinaryKind::DataFlash => {
                let ty = tname.rsplit('_').next().unwrap_or_default().to_owned();
                Some((LogFormat::ArduPilotCsv, Some(ty)))
            }
            _ => Some((LogFormat::MavlinkCsv, None)),
        };
        let Some(given) = given else {
            continue;
        };
        let fi = all_names.len();
        all_names.push(tname.clone());
        match read_table(&table, map, Some(given)) {
            Ok((mut report, file_raws, file_events)) => {
                report.rows_are_offsets = true;
                raws.extend(file_raws.into_iter().map(|r| (fi, r)));
                event_raws.extend(file_events.into_iter().map(|r| (fi, r)));
                reports.push(report);
            }
            Err(e) => {
                let mut r = FileReport::new(&tname, LogFormat::Unreadable);
                r.notes.push(e.to_string());
                r.warnings.push(e.to_string());
                reports.push(r);
            }
        }
    }
}

#[cfg(test)]
mod tests;
