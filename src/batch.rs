//! Fleet-scale fusion: every flight found under a set of paths, fused in parallel, one summary
//! row per flight (`altfuse batch`).
//!
//! ## What a flight is ([`discover`])
//!
//! * A **folder with `.csv` files directly inside** is one flight: all those CSVs together, as
//!   `altfuse fuse DIR/*.csv` reads them (a PX4 `ulog2csv` or `mavlogdump` export, as in
//!   `tests/data/<log>/`). Binary logs beside them are taken to be the log the CSVs were exported
//!   from, so they are not a second flight; other files (a `README.md`) are ignored.
//! * A **binary log file** (PX4 `.ulg`, ArduPilot DataFlash `.bin`, MAVLink `.tlog`) in a folder
//!   without CSVs is a flight of its own. It is recognised by its content, not its name: the ULog
//!   magic `ULog 01 12 35`, a DataFlash file's first FMT record `A3 95 80`, or a tlog's 8-byte
//!   big-endian µs time stamp (a date in 2000–2103) followed by a MAVLink start byte `FE`/`FD`.
//! * A **file named on the command line** is a flight of its own, whatever it is (a merged
//!   table, a binary log); the log readers say when it is not a log.
//! * Folders are searched recursively (the folders below a flight's folder too), following
//!   symbolic links but never entering one folder twice.
//! * A folder in which nothing is found (empty, or only files that are not logs), a FIFO, socket
//!   or device, and a path that cannot be read each become an **error row**: a FIFO is recognised
//!   from its metadata and never opened, so the batch cannot block on it.
//!
//! Flights are in the order of their paths (sorted component by component), whatever the order
//! of the arguments or of the directory listing; a flight reached twice is listed once.
//!
//! ## One row per flight ([`run_batch`], [`FlightSummary`])
//!
//! Each flight is read ([`logs::read_logs_streaming`]: the files parsed as they are read), fused
//! ([`fusion::fuse`]) and summarised. A log that holds several flights (a gap over
//! [`logs::FLIGHT_GAP_S`] without a measurement, or logs one after another:
//! [`FlightLog::flights`]) gives one row per flight, numbered in the `flight` column. A flight that fails is a row whose `error` says why (the
//! error's `Display`, on one line), and the batch goes on; a panic inside one flight (there
//! should never be one) is caught and becomes such a row too. Flights run in parallel on a rayon
//! pool (every core, or [`BatchOptions::threads`]); the rows come back in flight order, and each
//! row is the same whatever the thread count.
//!
//! ## Spreading a fleet over a cluster
//!
//! Each row is a pure function of its flight's files and the parameters: no state is shared
//! between flights, and the fused CSV's name in the out folder ([`fused_csv_name`]) is derived
//! from the flight's path alone, so shards writing into one shared out folder never collide. So
//! any job runner can split the paths into shards, run one `altfuse batch` per shard (each with
//! its own `--out`), and concatenate the summaries, keeping the header of the first only. With a
//! fleet folder that holds one folder (or binary log) per flight, or per day, its entries are
//! disjoint trees, so no flight is in two shards:
//!
//! ```text
//! ls -d fleet/* > entries.txt && split -n r/8 -e entries.txt shard.   # 8 shards: shard.aa, shard.ab, …
//! # one job per shard, anywhere that sees fleet/ and fused/ (here shard.aa):
//! mapfile -t p < shard.aa && altfuse batch --out shard.aa.csv --out-dir fused "${p[@]}"
//! # when every job is done:
//! { head -n 1 shard.aa.csv; tail -q -n +2 shard.??.csv; } > fleet.csv
//! ```
//!
//! The rows of `fleet.csv` are in shard order, each shard's in path order.

use crate::error::{Error, Result};
use crate::export;
use crate::fusion::{self, FusedTrack};
use crate::logs::{self, ColumnMap, FlightLog, LogStream};
use crate::model::SensorKind;
use crate::params::Params;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::HashSet;
use std::fs;
use std::io::{Read, Write};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Component, Path, PathBuf};

/// How to run a batch.
#[derive(Debug, Clone, Default)]
pub struct BatchOptions {
    /// The parameters every flight is fused with (`filter` and `fusion` sections apply).
    pub params: Params,
    /// Column overrides applied to every flight (as `altfuse fuse --map`); usually empty.
    pub map: ColumnMap,
    /// When set, each successful flight's fused CSV ([`export::write_fused_csv`]) is written
    /// into this folder (created if missing) as [`fused_csv_name`] of the flight's path.
    pub out_dir: Option<PathBuf>,
    /// Worker threads: `None` (or `Some(0)`) for one per core (rayon's global pool), `Some(n)`
    /// for a pool of its own with `n` threads (`Some(1)`: one flight after another).
    pub threads: Option<usize>,
}

/// One flight found by [`discover`]: its files, or why it was refused without being read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Flight {
    /// The folder of a CSV export, or the log file itself.
    pub path: PathBuf,
    /// The files to read together, sorted (empty when refused).
    pub files: Vec<PathBuf>,
    /// Why the path is not a flight that can be read (a FIFO or device, an empty folder, an
    /// unreadable path); the row of such a flight is an error row with this text.
    pub refused: Option<String>,
}

/// One summary row: what a flight gave, or why it failed.
///
/// Every value is `None` (an empty cell in the CSV) when the flight failed, and `rms_vs_ref_m`
/// also when the log has no estimate of the autopilot's own. Field names are the CSV's columns
/// ([`SUMMARY_COLUMNS`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightSummary {
    /// The flight's path (the export folder or the log file), as found.
    pub path: String,
    /// Which flight of the log at `path` the row is (1, 2, …): a log whose timeline has a gap
    /// over [`logs::FLIGHT_GAP_S`], or logs one after another, holds several
    /// ([`FlightLog::flights`]), each its own row; `None` when the log could not be read.
    pub flight: Option<usize>,
    /// The autopilot firmware and its version, e.g. `ArduCopter V3.6.4`; empty when the log does
    /// not say. The CSV exports carry no such information; it will come from the log's
    /// parameters and version messages once the binary readers land (today: a
    /// [`FlightLog::notes`] line `firmware: …`, if a reader writes one).
    pub firmware: String,
    /// The vehicle type, e.g. `copter`, `plane`, `VTOL`; empty when the log does not say (as
    /// [`FlightSummary::firmware`]: a note `vehicle: …`).
    pub vehicle: String,
    /// The fused track's span, from its first to its last epoch (s).
    pub duration_s: Option<f64>,
    /// The maximum height above take-off of the smoothed track (m; the filtered one when
    /// smoothing is off): the maximum of the fused CSV's `h_rel`.
    pub max_height_m: Option<f64>,
    /// The sensors that gave at least one accepted measurement (stream names, in the fusion's
    /// order), `;`-separated in the CSV.
    pub sensors: Vec<String>,
    /// Re-initialisations after a sustained rejection of every height measurement.
    pub resets: Option<usize>,
    /// Mean NIS of the accepted GPS measurements, every receiver together (resets left out);
    /// `None` when no GPS measurement was accepted.
    pub nis_gps: Option<f64>,
    /// Mean NIS of the accepted barometer measurements.
    pub nis_baro: Option<f64>,
    /// Mean NIS of the accepted accelerometer measurements.
    pub nis_accel: Option<f64>,
    /// RMS of `h_smooth − h_ref` (m; `h` when smoothing is off) over the epochs where the
    /// autopilot's estimate exists, after removing their mean difference (the two altitudes'
    /// datums differ by a constant): the population standard deviation of the difference.
    pub rms_vs_ref_m: Option<f64>,
    /// The number of warnings (the log readers' and the fusion's).
    pub warnings: Option<usize>,
    /// The fused CSV's file name in the out folder; empty without one or when nothing was
    /// written.
    pub fused_csv: String,
    /// Why the flight failed, on one line; empty on success. A flight that fused but whose CSV
    /// could not be written keeps its numbers and says so here.
    pub error: String,
}

/// The summary CSV's header, in order ([`write_summary_csv`]).
pub const SUMMARY_COLUMNS: [&str; 15] = [
    "path",
    "flight",
    "firmware",
    "vehicle",
    "duration_s",
    "max_height_m",
    "sensors",
    "resets",
    "nis_gps",
    "nis_baro",
    "nis_accel",
    "rms_vs_ref_m",
    "warnings",
    "fused_csv",
    "error",
];

impl FlightSummary {
    /// A row with no values, for `path`.
    fn empty(path: &Path) -> FlightSummary {
        FlightSummary {
            path: path.display().to_string(),
            flight: None,
            firmware: String::new(),
            vehicle: String::new(),
            duration_s: None,
            max_height_m: None,
            sensors: Vec::new(),
            resets: None,
            nis_gps: None,
            nis_baro: None,
            nis_accel: None,
            rms_vs_ref_m: None,
            warnings: None,
            fused_csv: String::new(),
            error: String::new(),
        }
    }

    /// An error row for `path`.
    fn failed(path: &Path, why: &str) -> FlightSummary {
        FlightSummary {
            error: one_line(why),
            ..FlightSummary::empty(path)
        }
    }

    /// The row's numbers from a fused track (no out file, no error yet).
    fn from_track(path: &Path, log: &FlightLog, track: &FusedTrack) -> FlightSummary {
        let (firmware, vehicle) = identity(log);
        let duration_s = match (track.epochs.first(), track.epochs.last()) {
            (Some(a), Some(b)) => Some(b.t - a.t),
            _ => None,
        };
        let max_height_m = track.epochs.iter().map(|e| e.h_rel).reduce(f64::max);
        let sensors = track
            .sensors
            .iter()
            .filter(|s| s.accepted > 0)
            .map(|s| s.name.clone())
            .collect();
        let nis = |kind: SensorKind| mean_nis(track, kind);
        FlightSummary {
            firmware,
            vehicle,
            duration_s,
            max_height_m,
            sensors,
            resets: Some(track.summary.resets),
            nis_gps: nis(SensorKind::Gps),
            nis_baro: nis(SensorKind::Baro),
            nis_accel: nis(SensorKind::Accel),
            rms_vs_ref_m: rms_vs_reference(track),
            warnings: Some(track.warnings.len()),
            ..FlightSummary::empty(path)
        }
    }
}

/// The firmware and vehicle type the log states (see [`FlightSummary::firmware`]).
fn identity(log: &FlightLog) -> (String, String) {
    let find = |key: &str| {
        log.notes
            .iter()
            .find_map(|n| n.strip_prefix(key))
            .map_or_else(String::new, |v| one_line(v.trim()))
    };
    (find("firmware:"), find("vehicle:"))
}

/// Mean NIS of the accepted, non-reset measurements of one kind of sensor, every sensor of that
/// kind together (the same measurements as [`fusion::SensorSummary::mean_nis`]).
fn mean_nis(track: &FusedTrack, kind: SensorKind) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for inn in &track.innovations {
        let is_kind = track
            .sensors
            .get(inn.sensor)
            .is_some_and(|s| s.kind == kind);
        if is_kind && inn.accepted && !inn.reset {
            sum += inn.nis();
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64)
}

/// RMS of the smoothed altitude against the autopilot's estimate with their mean difference
/// removed (see [`FlightSummary::rms_vs_ref_m`]); two passes, for accuracy.
fn rms_vs_reference(track: &FusedTrack) -> Option<f64> {
    let d: Vec<f64> = track.minus_reference().collect();
    if d.is_empty() {
        return None;
    }
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    Some((d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt())
}

/// A message on one line: line breaks and tabs become spaces, runs of them one space.
fn one_line(s: &str) -> String {
    s.split(['\n', '\r', '\t'])
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

// ---------------------------------------------------------------------------------------------
// Discovery
// ---------------------------------------------------------------------------------------------

/// Which binary log a file's first bytes say it is, if any (see the module documentation).
fn binary_log_kind(head: &[u8]) -> Option<logs::BinaryKind> {
    const ULOG: [u8; 7] = [b'U', b'L', b'o', b'g', 0x01, 0x12, 0x35];
    if head.starts_with(&ULOG) {
        return Some(logs::BinaryKind::ULog);
    }
    if head.starts_with(&[0xA3, 0x95, 0x80]) {
        return Some(logs::BinaryKind::DataFlash);
    }
    if head.len() > 8 && matches!(head[8], 0xFE | 0xFD) {
        let mut stamp = [0u8; 8];
        stamp.copy_from_slice(&head[..8]);
        // µs since 1970: 2000-01-01 … 2103, so that a text file with 0xFE as its ninth byte is
        // not taken for a tlog.
        if (946_684_800_000_000..4_200_000_000_000_000).contains(&u64::from_be_bytes(stamp)) {
            return Some(logs::BinaryKind::Tlog);
        }
    }
    None
}

/// The first bytes of a regular file (fewer when it is shorter; empty when it cannot be read).
fn head_of(path: &Path) -> Vec<u8> {
    let mut head = Vec::with_capacity(16);
    if let Ok(f) = fs::File::open(path) {
        let _ = f.take(16).read_to_end(&mut head);
    }
    head
}

fn is_csv_name(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// `path` without `.` components (so `./a/b` and `a/b` are one flight).
fn tidy(path: &Path) -> PathBuf {
    let tidy: PathBuf = path
        .components()
        .filter(|c| !matches!(c, Component::CurDir))
        .collect();
    if tidy.as_os_str().is_empty() {
        PathBuf::from(".")
    } else {
        tidy
    }
}

/// What a path's metadata says it is, for a message about a path that is neither a regular file
/// nor a folder.
fn special_kind(meta: &fs::Metadata) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_socket() {
            return "a socket";
        }
        if t.is_block_device() || t.is_char_device() {
            return "a device";
        }
    }
    let _ = meta;
    "not a regular file"
}

struct Walk {
    found: Vec<Flight>,
    /// Folders entered, by canonical path (a symbolic link loop is entered once).
    seen: HashSet<PathBuf>,
}

impl Walk {
    fn refuse(&mut self, path: &Path, why: String) {
        self.found.push(Flight {
            path: path.to_path_buf(),
            files: Vec::new(),
            refused: Some(why),
        });
    }

    fn flight(&mut self, path: &Path, files: Vec<PathBuf>) {
        self.found.push(Flight {
            path: path.to_path_buf(),
            files,
            refused: None,
        });
    }

    /// A path given by the user.
    fn visit(&mut self, path: &Path) {
        match fs::metadata(path) {
            Err(e) => self.refuse(path, format!("cannot read: {e}")),
            Ok(m) if m.is_dir() => self.folder(path),
            Ok(m) if m.is_file() => self.flight(path, vec![path.to_path_buf()]),
            Ok(m) => self.refuse(
                path,
                format!("{}: refused without opening it", special_kind(&m)),
            ),
        }
    }

    fn folder(&mut self, dir: &Path) {
        if let Ok(canonical) = fs::canonicalize(dir) {
            if !self.seen.insert(canonical) {
                return;
            }
        }
        let entries = match fs::read_dir(dir) {
            Ok(rd) => rd.collect::<std::io::Result<Vec<_>>>(),
            Err(e) => Err(e),
        };
        let mut paths: Vec<PathBuf> = match entries {
            Ok(es) => es.into_iter().map(|e| tidy(&e.path())).collect(),
            Err(e) => return self.refuse(dir, format!("cannot list the folder: {e}")),
        };
        paths.sort();
        let before = self.found.len();
        let (mut csvs, mut binaries, mut subdirs, mut ignored) = (vec![], vec![], vec![], vec![]);
        for p in paths {
            match fs::metadata(&p) {
                Err(e) => self.refuse(&p, format!("cannot read: {e}")),
                Ok(m) if m.is_dir() => subdirs.push(p),
                Ok(m) if m.is_file() => {
                    if binary_log_kind(&head_of(&p)).is_some() {
                        binaries.push(p);
                    } else if is_csv_name(&p) {
                        csvs.push(p);
                    } else {
                        ignored.push(p);
                    }
                }
                Ok(m) => self.refuse(
                    &p,
                    format!("{}: refused without opening it", special_kind(&m)),
                ),
            }
        }
        if !csvs.is_empty() {
            self.flight(dir, csvs);
        } else {
            for b in binaries {
                self.flight(&b, vec![b.clone()]);
            }
        }
        for sub in subdirs {
            self.folder(&sub);
        }
        if self.found.len() == before {
            let why = if ignored.is_empty() {
                "no flight log found: the folder is empty".to_owned()
            } else {
                let names: Vec<String> = ignored
                    .iter()
                    .take(5)
                    .map(|p| p.file_name().unwrap_or_default().to_string_lossy().into())
                    .collect();
                format!(
                    "no flight log found: no CSV export or binary log (.ulg, .bin, .tlog) in the folder, only {}{}",
                    names.join(", "),
                    if ignored.len() > 5 { ", …" } else { "" }
                )
            };
            self.refuse(dir, why);
        }
    }
}

/// Finds the flights under `paths` (files or folders; see the module documentation), sorted by
/// path, each once.
pub fn discover(paths: &[PathBuf]) -> Vec<Flight> {
    let mut walk = Walk {
        found: Vec::new(),
        seen: HashSet::new(),
    };
    // Sorted first, so that a folder reached by two paths (a symbolic link) is always listed
    // under the same one.
    let mut given: Vec<PathBuf> = paths.iter().map(|p| tidy(p)).collect();
    given.sort();
    for p in &given {
        walk.visit(p);
    }
    let mut found = walk.found;
    found.sort_by(|a, b| a.path.cmp(&b.path));
    found.dedup_by(|a, b| a.path == b.path);
    found
}

// ---------------------------------------------------------------------------------------------
// One flight
// ---------------------------------------------------------------------------------------------

/// The fused CSV's file name for a flight: the path's components joined with `__`, then `.csv`.
///
/// Distinct paths give distinct names, so flights (and shards of a batch) never overwrite each
/// other's files: within a component, `%` is written `%25` and `#` `%23` (a `#k` before `.csv`
/// is flight k of a log that holds several), and an `_` next to another `_` or at
/// either end is written `%5F`, so `__` only ever separates components (an absolute path starts
/// with `__`). `.` components are left out, `..` kept. A name that would pass 200 bytes keeps
/// its first 180 and a 64-bit FNV-1a hash of the whole (distinct but for a hash collision).
///
/// ```
/// use altfuse::batch::fused_csv_name;
/// use std::path::Path;
/// assert_eq!(fused_csv_name(Path::new("fleet/2024-05-01/log_0036")), "fleet__2024-05-01__log_0036.csv");
/// assert_ne!(fused_csv_name(Path::new("a/b__c")), fused_csv_name(Path::new("a__b/c")));
/// ```
pub fn fused_csv_name(path: &Path) -> String {
    let parts: Vec<String> = path
        .components()
        .filter_map(|c| match c {
            Component::Normal(s) => Some(s.to_string_lossy().into_owned()),
            Component::ParentDir => Some("..".to_owned()),
            Component::Prefix(p) => Some(p.as_os_str().to_string_lossy().into_owned()),
            // The root is an empty first component: `/a/b` is `__a__b`, not `a/b`'s `a__b`.
            Component::RootDir => Some(String::new()),
            Component::CurDir => None,
        })
        .map(|s| escape_component(&s))
        .collect();
    let mut name = match parts.as_slice() {
        [] => "%2E".to_owned(),
        [root] if root.is_empty() => "%2F".to_owned(),
        _ => parts.join("__"),
    };
    const LIMIT: usize = 200;
    if name.len() + 4 > LIMIT {
        let hash = fnv1a(name.as_bytes());
        let mut cut = 179;
        while !name.is_char_boundary(cut) {
            cut -= 1;
        }
        name.truncate(cut);
        name.push_str(&format!("~{hash:016x}"));
    }
    name + ".csv"
}

fn escape_component(s: &str) -> String {
    let chars: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len());
    for (i, &c) in chars.iter().enumerate() {
        let lone_inner_underscore =
            i > 0 && i + 1 < chars.len() && chars[i - 1] != '_' && chars[i + 1] != '_';
        match c {
            '%' => out.push_str("%25"),
            '#' => out.push_str("%23"),
            '_' if !lone_inner_underscore => out.push_str("%5F"),
            c => out.push(c),
        }
    }
    out
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// Opens one file of a flight for [`logs::read_logs_streaming`], refusing anything but a regular
/// file (checked before opening, so a FIFO is never opened, and again on the open file).
fn open_regular(path: &Path) -> Result<LogStream<'static>> {
    let name = path.display().to_string();
    let cannot = |e: std::io::Error| Error::input(&name, None, None, format!("cannot read: {e}"));
    let meta = fs::metadata(path).map_err(cannot)?;
    if !meta.is_file() {
        return Err(Error::input(
            &name,
            None,
            None,
            format!("{}: refused without opening it", special_kind(&meta)),
        ));
    }
    let file = fs::File::open(path).map_err(cannot)?;
    let meta = file.metadata().map_err(cannot)?;
    if !meta.is_file() {
        return Err(Error::input(
            &name,
            None,
            None,
            format!("{}: refused", special_kind(&meta)),
        ));
    }
    Ok(LogStream {
        reader: Box::new(file),
        len: meta.len(),
    })
}

/// Reads the log of one flight entry and fuses, writes (when asked) and summarises each of its
/// flights ([`FlightLog::flights`]: one for an ordinary log), one row each. Never fails: an
/// error is the row's `error` (a panic is not caught here; [`run_batch`] catches it).
fn fuse_flight(flight: &Flight, opts: &BatchOptions) -> Vec<FlightSummary> {
    if let Some(why) = &flight.refused {
        return vec![FlightSummary::failed(&flight.path, why)];
    }
    let names: Vec<String> = flight
        .files
        .iter()
        .map(|f| {
            f.file_name()
                .map_or_else(|| f.display().to_string(), |n| n.to_string_lossy().into())
        })
        .collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let log = match logs::read_logs_streaming(
        &names,
        &mut |i| open_regular(&flight.files[i]),
        &opts.map,
        &|_| {},
    ) {
        Ok(log) => log,
        Err(e) => return vec![FlightSummary::failed(&flight.path, &e.to_string())],
    };
    let n = log.flights().len();
    if n <= 1 {
        return vec![fuse_one(&flight.path, &log, None, opts)];
    }
    (0..n)
        .map(|k| match log.flight(k) {
            Some(one) => fuse_one(&flight.path, &one, Some(k + 1), opts),
            None => FlightSummary::failed(&flight.path, "internal error: a flight went missing"),
        })
        .collect()
}

/// Fuses one flight of the log at `path` (`k`: which, when the log holds several), writes its
/// fused CSV when asked ([`fused_csv_name`], with `#k` before `.csv` for flight k of several)
/// and summarises it.
fn fuse_one(path: &Path, log: &FlightLog, k: Option<usize>, opts: &BatchOptions) -> FlightSummary {
    let flight = Some(k.unwrap_or(1));
    let track = match fusion::fuse(log, &opts.params) {
        Ok(t) => t,
        Err(e) => {
            return FlightSummary {
                flight,
                ..FlightSummary::failed(path, &e.to_string())
            }
        }
    };
    let mut row = FlightSummary {
        flight,
        ..FlightSummary::from_track(path, log, &track)
    };
    if let Some(dir) = &opts.out_dir {
        let mut name = fused_csv_name(path);
        if let Some(k) = k {
            name.truncate(name.len() - ".csv".len());
            name.push_str(&format!("#{k}.csv"));
        }
        let target = dir.join(&name);
        let written = fs::File::create(&target)
            .map_err(|e| e.to_string())
            .and_then(|f| {
                let mut w = std::io::BufWriter::new(f);
                export::write_fused_csv(&track, &mut w).map_err(|e| e.to_string())?;
                w.flush().map_err(|e| e.to_string())
            });
        match written {
            Ok(()) => row.fused_csv = name,
            Err(e) => {
                row.error = one_line(&format!(
                    "fused, but the CSV could not be written to {}: {e}",
                    target.display()
                ))
            }
        }
    }
    row
}

/// The text of a panic's payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_owned())
}

/// `each` over `flights` in parallel (on `threads` threads, see [`BatchOptions::threads`]), the
/// rows of each (one per flight of its log) in flight order, a panic in one turned into its
/// error row.
fn run_each<F>(flights: &[Flight], threads: Option<usize>, each: F) -> Result<Vec<FlightSummary>>
where
    F: Fn(&Flight) -> Vec<FlightSummary> + Sync,
{
    let guarded = |f: &Flight| {
        catch_unwind(AssertUnwindSafe(|| each(f))).unwrap_or_else(|payload| {
            vec![FlightSummary::failed(
                &f.path,
                &format!(
                    "internal error (a panic, please report it): {}",
                    panic_text(&*payload)
                ),
            )]
        })
    };
    let all = || {
        flights
            .par_iter()
            .flat_map_iter(guarded)
            .collect::<Vec<_>>()
    };
    match threads {
        None | Some(0) => Ok(all()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .thread_name(|i| format!("altfuse-batch-{i}"))
                .build()
                .map_err(|e| {
                    Error::param("threads", n, format!("cannot start the threads: {e}"))
                })?;
            Ok(pool.install(all))
        }
    }
}

/// Finds the flights under `paths` ([`discover`]) and reads, fuses and summarises each in
/// parallel (see the module documentation): one row per flight, in flight order.
///
/// Errors only for the batch as a whole: invalid parameters, an out folder that cannot be
/// created, a thread pool that cannot start. Every flight's own failure is its row's `error`.
pub fn run_batch(paths: &[PathBuf], opts: &BatchOptions) -> Result<Vec<FlightSummary>> {
    opts.params.validate()?;
    if let Some(dir) = &opts.out_dir {
        fs::create_dir_all(dir).map_err(|e| {
            Error::input(
                dir.display().to_string(),
                None,
                None,
                format!("cannot create the out folder: {e}"),
            )
        })?;
    }
    let flights = discover(paths);
    run_each(&flights, opts.threads, |f| fuse_flight(f, opts))
}

/// Writes `rows` as CSV: the header [`SUMMARY_COLUMNS`], one row per flight, an empty cell for a
/// missing value, numbers in Rust's shortest round-trip form, `sensors` joined with `;`, and
/// cells with a comma, quote or line break (an error message, a path) quoted by the csv crate.
pub fn write_summary_csv<W: Write>(rows: &[FlightSummary], out: W) -> Result<()> {
    let io = |e: csv::Error| Error::input("summary", None, None, format!("could not write: {e}"));
    let mut w = csv::Writer::from_writer(out);
    w.write_record(SUMMARY_COLUMNS).map_err(io)?;
    let num = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
    let count = |v: Option<usize>| v.map_or_else(String::new, |v| v.to_string());
    for r in rows {
        let record: [String; SUMMARY_COLUMNS.len()] = [
            r.path.clone(),
            count(r.flight),
            r.firmware.clone(),
            r.vehicle.clone(),
            num(r.duration_s),
            num(r.max_height_m),
            r.sensors.join(";"),
            count(r.resets),
            num(r.nis_gps),
            num(r.nis_baro),
            num(r.nis_accel),
            num(r.rms_vs_ref_m),
            count(r.warnings),
            r.fused_csv.clone(),
            r.error.clone(),
        ];
        w.write_record(&record).map_err(io)?;
    }
    w.flush()
        .map_err(|e| Error::input("summary", None, None, format!("could not write: {e}")))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn flight(path: &str) -> Flight {
        Flight {
            path: PathBuf::from(path),
            files: vec![PathBuf::from(path)],
            refused: None,
        }
    }

    #[test]
    fn a_panic_in_one_flight_is_its_error_row_and_the_others_run() {
        let flights: Vec<Flight> = ["a", "b", "c", "d"].iter().map(|p| flight(p)).collect();
        for threads in [Some(1), Some(2), None] {
            let rows = run_each(&flights, threads, |f| {
                if f.path == Path::new("c") {
                    panic!("boom in {}", f.path.display());
                }
                vec![FlightSummary::empty(&f.path)]
            })
            .unwrap();
            let paths: Vec<&str> = rows.iter().map(|r| r.path.as_str()).collect();
            assert_eq!(paths, ["a", "b", "c", "d"]);
            assert!(rows[2].error.contains("panic") && rows[2].error.contains("boom in c"));
            assert!(rows.iter().filter(|r| r.error.is_empty()).count() == 3);
        }
    }

    #[test]
    fn rows_come_back_in_flight_order_whatever_finishes_first() {
        let flights: Vec<Flight> = (0..64).map(|i| flight(&format!("f{i:02}"))).collect();
        let rows = run_each(&flights, Some(4), |f| {
            // Earlier flights take longer.
            let i: u64 = f.path.to_string_lossy()[1..].parse().unwrap();
            std::thread::sleep(std::time::Duration::from_micros(64 - i));
            vec![FlightSummary::empty(&f.path)]
        })
        .unwrap();
        for (f, r) in flights.iter().zip(&rows) {
            assert_eq!(r.path, f.path.display().to_string());
        }
    }

    #[test]
    fn binary_logs_are_recognised_by_their_first_bytes() {
        use logs::BinaryKind;
        assert_eq!(
            binary_log_kind(b"ULog\x01\x12\x35\x01rest"),
            Some(BinaryKind::ULog)
        );
        assert_eq!(
            binary_log_kind(&[0xA3, 0x95, 0x80, 0x80, 0x59]),
            Some(BinaryKind::DataFlash)
        );
        // 2018-09-17 in µs, then a MAVLink 1 start byte.
        let mut tlog = 1_537_199_046_000_000u64.to_be_bytes().to_vec();
        tlog.extend([0xFE, 0x09]);
        assert_eq!(binary_log_kind(&tlog), Some(BinaryKind::Tlog));
        // A text line with 0xFE as its ninth byte is no tlog; nor is a short or empty file.
        let mut text = b"t,alt,pr".to_vec();
        text.push(0xFE);
        assert_eq!(binary_log_kind(&text), None);
        assert_eq!(binary_log_kind(b"ULog"), None);
        assert_eq!(binary_log_kind(b""), None);
        assert_eq!(binary_log_kind(b"timestamp,TimeUS,Alt\n"), None);
    }

    #[test]
    fn fused_csv_names_are_distinct_for_distinct_paths() {
        let paths = [
            "a/b__c", "a__b/c", "a_/b", "a/_b", "a___b", "a/b", "/a/b", "a/b.csv", "/a/b.csv",
            "a%5F/b", "a%/b", "../a/b", "a/..b", "a_b/c", "a_b_c", "a/b_/c", "/", ".",
        ];
        let mut names: Vec<String> = paths.iter().map(|p| fused_csv_name(Path::new(p))).collect();
        assert_eq!(fused_csv_name(Path::new("a_b/c")), "a_b__c.csv");
        assert_eq!(fused_csv_name(Path::new("./x/./y")), "x__y.csv");
        assert_eq!(fused_csv_name(Path::new("/x/y")), "__x__y.csv");
        assert_eq!(fused_csv_name(Path::new("x/_y_")), "x__%5Fy%5F.csv");
        for n in &names {
            assert!(!n.contains('/'), "{n}");
        }
        names.sort();
        names.dedup();
        assert_eq!(names.len(), paths.len(), "{names:?}");
        let long = "x".repeat(150) + "/" + &"y".repeat(150);
        let name = fused_csv_name(Path::new(&long));
        assert!(name.len() <= 200, "{}", name.len());
        assert_ne!(
            name,
            fused_csv_name(Path::new(&(long.clone() + "z"))),
            "the hash tells long names apart"
        );
    }

    #[test]
    fn errors_are_one_line() {
        assert_eq!(one_line("a\nb\r\n\tc  \n"), "a b c");
        let r = FlightSummary::failed(Path::new("p"), "first\nsecond");
        assert_eq!(r.error, "first second");
    }

    #[test]
    fn the_summary_csv_has_its_header_empty_cells_and_quoted_errors() {
        let mut ok = FlightSummary::empty(Path::new("fleet/a"));
        ok.duration_s = Some(12.5);
        ok.sensors = vec!["GPS".into(), "BARO".into()];
        ok.resets = Some(0);
        ok.flight = Some(2);
        let bad = FlightSummary::failed(Path::new("fleet/b"), "x.csv, line 3: \"bad\" cell");
        let mut out = Vec::new();
        write_summary_csv(&[ok, bad], &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], SUMMARY_COLUMNS.join(","));
        assert_eq!(lines[1], "fleet/a,2,,,12.5,,GPS;BARO,0,,,,,,,");
        assert_eq!(
            lines[2],
            "fleet/b,,,,,,,,,,,,,,\"x.csv, line 3: \"\"bad\"\" cell\""
        );
    }
}
