//! `altfuse` — the command-line tool over the altfuse core.
//!
//! ```text
//! altfuse params [--preset paper]
//! altfuse simulate [--params FILE] [--seed N] [--out FILE] [--summary FILE]
//! altfuse calibrate TABLE.csv
//! altfuse isa --altitude H
//! altfuse isa --pressure P [--ref-pressure Pb --ref-temperature Tb --ref-altitude Hb]
//! altfuse fuse FILE... [--params FILE] [--map column=role[:unit]]... [--no-smooth] [--out FILE] [--fit]
//!             [--flight N] [--height-ref auto|baro|gnss|range]
//! altfuse photos FILE... [--params FILE] [--map ...]... [--no-smooth] [--out photos.csv] [--geo geo.txt]
//!                [--image-name PATTERN] [--image-offset N] [--horz-accuracy M] [--flight N] [--height-ref ...]
//! ```
//!
//! `photos` fuses the log as `fuse` does and writes one row per camera trigger
//! ([`altfuse::photos`]: the fused height MSL and above take-off with their 1σ, beside the
//! autopilot's) to `--out` or stdout, and with `--geo` OpenDroneMap's `geo.txt`.
//!
//! `fuse` reads flight-log CSVs, fuses them ([`altfuse::fusion::fuse`]) and writes the fused
//! CSV (columns `t,h,v,a,b,p_hh,h_smooth,p_hh_smooth,h_rel,h_ref`) to `--out` or stdout; what
//! was recognised and the fusion summary go to stderr. With `--fit` the noise is fitted first
//! ([`altfuse::fusion::fit_noise`]), the CSV is the fusion with the fitted parameters, and the
//! fitted parameter JSON goes to stdout when `--out` is given (stdout is then free), else to
//! stderr (stdout carries the CSV).
//!
//! Errors print one line on stderr and exit with status 1 (2 for bad command-line usage).
//!
//! Input paths must be regular files, or `-` for standard input (once): a directory, a FIFO or
//! a device is refused by its metadata before it is opened. `--out` and `--summary` may not be
//! an input (the same file under any name) nor each other; `-` means standard output. Every
//! output, stderr included, is written without panicking: a full disk or a closed pipe ends
//! the run with status 1 and, where stderr still takes it, a one-line message; when only stderr
//! fails, the other outputs are still written (and the status is 1). On stderr at most 20
//! lines of one kind are printed (the same text once file names and numbers are set aside),
//! then `… and N more like: <the first>`. No JSON or CSV output ever holds a NaN or an
//! infinity (serde_json would write `null`): a non-finite result is an error naming its input.

use altfuse::atmosphere::{self, ReferencePlane};
use altfuse::compensation::{self, CalibrationRow};
use altfuse::error::{Error, Result};
use altfuse::logs::{self, ColumnMap};
use altfuse::params::Params;
use altfuse::{export, fusion, photos, simulation};
use clap::{Parser, Subcommand, ValueEnum};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "altfuse",
    version,
    about = "UAV altitude fusion: dual GPS + barometer + IMU Kalman filter"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Preset {
    /// The paper's experiment (docs/METHOD.md §6).
    Paper,
}

#[derive(Subcommand)]
enum Command {
    /// Print the full parameter JSON.
    Params {
        /// Which preset.
        #[arg(long, value_enum, default_value = "paper")]
        preset: Preset,
    },
    /// Run the simulated experiment and write CSV (stdout by default); metrics go to stderr.
    Simulate {
        /// Parameter JSON (missing fields take the paper's values).
        #[arg(long)]
        params: Option<PathBuf>,
        /// Random seed (overrides the file's).
        #[arg(long)]
        seed: Option<u64>,
        /// Where to write the CSV.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Where to write the metrics JSON (default: stderr).
        #[arg(long)]
        summary: Option<PathBuf>,
    },
    /// Fit the temperature-compensation matrix C_t from a table `u_s,u_t,u_ref`.
    Calibrate {
        /// The calibration table (CSV with header u_s,u_t,u_ref).
        table: PathBuf,
    },
    /// Standard atmosphere: state at an altitude, or pressure altitude of a pressure.
    Isa {
        /// Geopotential altitude (m): print temperature, pressure and density.
        #[arg(
            long,
            conflicts_with = "pressure",
            required_unless_present = "pressure"
        )]
        altitude: Option<f64>,
        /// Measured pressure (Pa): print the pressure altitude.
        #[arg(long)]
        pressure: Option<f64>,
        /// Reference-plane pressure P_b (Pa).
        #[arg(long, requires = "pressure")]
        ref_pressure: Option<f64>,
        /// Reference-plane temperature T_b (K).
        #[arg(long, requires = "pressure")]
        ref_temperature: Option<f64>,
        /// Reference-plane altitude H_b (m).
        #[arg(long, requires = "pressure")]
        ref_altitude: Option<f64>,
    },
    /// Fuse a real flight log: PX4 ULog, ArduPilot DataFlash, MAVLink tlog, their CSV exports, generic tables.
    Fuse {
        #[command(flatten)]
        flight: FlightArgs,
        /// Where to write the fused CSV (default stdout).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Fit the noise parameters by maximum likelihood first and print them as JSON.
        #[arg(long)]
        fit: bool,
    },
    /// Fuse every flight under some folders or log files, in parallel: one summary row each.
    Batch(BatchArgs),
    /// The photography altitude of every camera trigger: CSV, and OpenDroneMap's geo.txt.
    Photos(PhotosArgs),
}

/// The arguments of `fuse` and `photos` that choose one flight and how it is fused.
#[derive(clap::Args)]
struct FlightArgs {
    /// The log files of one flight: a `.ulg`, `.bin` or `.tlog`, or its CSV exports (read by
    /// content).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Parameter JSON (missing fields take defaults; see the `fusion` section).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Column override `column=role[:unit]`, e.g. `press=baro_pressure:hPa` (repeatable).
    #[arg(long = "map")]
    map: Vec<String>,
    /// Skip the RTS smoother (the heights and σ are then the filtered ones; h_smooth and
    /// p_hh_smooth empty).
    #[arg(long)]
    no_smooth: bool,
    /// Which flight (1, 2, …) when the log holds several (gaps over 10 min, or logs one after
    /// another); default: the longest.
    #[arg(long)]
    flight: Option<usize>,
    /// The height reference: auto (the log's parameters say; baro without them), baro (GPS
    /// height not fused), gnss (GPS height fused, baro bias estimated), range (the downward
    /// rangefinder over flat ground; GPS height not fused).
    #[arg(long, value_parser = HEIGHT_REFS)]
    height_ref: Option<String>,
}

/// The arguments of `altfuse photos`.
#[derive(clap::Args)]
struct PhotosArgs {
    /// The flight, with its camera triggers.
    #[command(flatten)]
    flight: FlightArgs,
    /// Where to write the photo CSV (default stdout).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write OpenDroneMap's image geolocation file here.
    #[arg(long)]
    geo: Option<PathBuf>,
    /// Image file name, `{}` or `{:0N}` standing for the image index.
    #[arg(long, default_value = "IMG_{:04}.JPG")]
    image_name: String,
    /// Added to the image index before naming.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    image_offset: i64,
    /// Horizontal 1σ accuracy (m) for geo.txt (the log gives none; 10 m is ODM's own default).
    #[arg(long, default_value_t = 10.0)]
    horz_accuracy: f64,
}

/// The arguments of `altfuse batch`.
#[derive(clap::Args)]
struct BatchArgs {
    /// Folders (a folder of CSV exports is one flight; searched recursively) and log files.
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// Parameter JSON for every flight (missing fields take defaults).
    #[arg(long)]
    params: Option<PathBuf>,
    /// Column override `column=role[:unit]` for every flight (repeatable).
    #[arg(long = "map")]
    map: Vec<String>,
    /// Skip the RTS smoother.
    #[arg(long)]
    no_smooth: bool,
    /// Where to write the summary CSV (default stdout).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also write each flight's fused CSV into this folder (created if missing).
    #[arg(long)]
    out_dir: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// The height reference for every flight (see `altfuse fuse --help`).
    #[arg(long, value_parser = HEIGHT_REFS)]
    height_ref: Option<String>,
}

/// The values of `--height-ref`.
const HEIGHT_REFS: [&str; 4] = ["auto", "baro", "gnss", "range"];

/// Sets `fusion.heightRef` from `--height-ref`, when given.
fn set_height_ref(p: &mut Params, name: Option<&str>) -> Result<()> {
    if let Some(name) = name {
        p.fusion.height_ref = serde_json::from_value(serde_json::Value::String(name.to_owned()))
            .map_err(|e| Error::input("--height-ref", None, None, format!("{name}: {e}")))?;
    }
    Ok(())
}

/// An input path as given: `-` is standard input, anything else must be a regular file.
#[derive(Debug, Clone)]
enum Input {
    Stdin,
    File { path: PathBuf, id: FileId },
}

/// What makes two paths the same file: device and inode on Unix, the canonical path elsewhere.
#[derive(Debug, Clone, PartialEq, Eq)]
struct FileId(#[cfg(unix)] (u64, u64), #[cfg(not(unix))] PathBuf);

impl FileId {
    fn of(path: &Path, md: &std::fs::Metadata) -> FileId {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let _ = path;
            FileId((md.dev(), md.ino()))
        }
        #[cfg(not(unix))]
        {
            let _ = md;
            FileId(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()))
        }
    }
}

/// What a path that is not a regular file is, in words.
fn kind_of(md: &std::fs::Metadata) -> &'static str {
    let t = md.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a named pipe (FIFO)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

impl Input {
    /// Checks `path` before anything opens it (a FIFO would block `open`, `/dev/zero` would
    /// be read forever): `-`, or a regular file (symbolic links followed).
    fn check(path: &Path) -> Result<Input> {
        if path.as_os_str() == "-" {
            return Ok(Input::Stdin);
        }
        let name = path.display().to_string();
        let md = std::fs::metadata(path)
            .map_err(|e| Error::input(&name, None, None, format!("cannot read: {e}")))?;
        if !md.is_file() {
            return Err(Error::input(
                &name,
                None,
                None,
                format!(
                    "is {}, not a regular file: altfuse reads files (or `-` for standard input)",
                    kind_of(&md)
                ),
            ));
        }
        Ok(Input::File {
            path: path.to_path_buf(),
            id: FileId::of(path, &md),
        })
    }

    fn name(&self) -> String {
        match self {
            Input::Stdin => "<stdin>".into(),
            Input::File { path, .. } => path.display().to_string(),
        }
    }

    fn read(&self) -> Result<Vec<u8>> {
        let cannot =
            |e: std::io::Error| Error::input(self.name(), None, None, format!("cannot read: {e}"));
        match self {
            Input::Stdin => {
                let mut buf = Vec::new();
                std::io::stdin()
                    .lock()
                    .read_to_end(&mut buf)
                    .map_err(cannot)?;
                Ok(buf)
            }
            Input::File { path, .. } => std::fs::read(path).map_err(cannot),
        }
    }
}

/// Checks every input path; `-` may be given once (standard input can be read only once).
fn check_inputs<'a>(paths: impl IntoIterator<Item = &'a PathBuf>) -> Result<Vec<Input>> {
    let inputs = paths
        .into_iter()
        .map(|p| Input::check(p))
        .collect::<Result<Vec<_>>>()?;
    if inputs.iter().filter(|i| matches!(i, Input::Stdin)).count() > 1 {
        return Err(Error::input(
            "<stdin>",
            None,
            None,
            "`-` (standard input) is given more than once",
        ));
    }
    Ok(inputs)
}

/// Where an output goes: standard output (no `--out`, or `--out -`) or a file.
#[derive(Debug, Clone)]
enum Output {
    Stdout,
    File(PathBuf),
}

impl Output {
    fn from(path: Option<&Path>) -> Output {
        match path {
            None => Output::Stdout,
            Some(p) if p.as_os_str() == "-" => Output::Stdout,
            Some(p) => Output::File(p.to_path_buf()),
        }
    }

    fn name(&self) -> String {
        match self {
            Output::Stdout => "<stdout>".into(),
            Output::File(p) => p.display().to_string(),
        }
    }

    /// The file's identity when it exists already.
    fn id(&self) -> Option<FileId> {
        match self {
            Output::Stdout => None,
            Output::File(p) => std::fs::metadata(p).ok().map(|md| FileId::of(p, &md)),
        }
    }

    /// Refuses an output that is one of the inputs (the same file under any name, hard links
    /// included): writing it would destroy the input.
    fn check_not_input(&self, flag: &str, inputs: &[Input]) -> Result<()> {
        let Some(id) = self.id() else { return Ok(()) };
        for i in inputs {
            if let Input::File { id: other, .. } = i {
                if *other == id {
                    return Err(Error::input(
                        self.name(),
                        None,
                        None,
                        format!(
                            "{flag} is the input {}: refusing to overwrite an input",
                            i.name()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Writes through `write` into a buffered writer: standard output, or the file (created or
    /// truncated; removed again when writing fails, so no partial file is left). An I/O error
    /// names the output; another error (a non-finite value) is returned as it is.
    fn write_with(&self, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
        let cannot = |e: &std::io::Error| {
            Error::input(self.name(), None, None, format!("cannot write: {e}"))
        };
        match self {
            Output::Stdout => {
                let mut w = Tracked::new(std::io::BufWriter::new(std::io::stdout().lock()));
                let res = write(&mut w).and_then(|()| w.flush().map_err(|e| cannot(&e)));
                w.result(res, cannot)
            }
            Output::File(path) => {
                let file = std::fs::File::create(path).map_err(|e| cannot(&e))?;
                let regular = file.metadata().map(|m| m.is_file()).unwrap_or(false);
                let mut w = Tracked::new(std::io::BufWriter::new(file));
                let res = write(&mut w).and_then(|()| w.flush().map_err(|e| cannot(&e)));
                let res = w.result(res, cannot);
                if res.is_err() && regular {
                    let _ = std::fs::remove_file(path);
                }
                res
            }
        }
    }

    fn write_bytes(&self, bytes: &[u8]) -> Result<()> {
        self.write_with(|w| {
            w.write_all(bytes)
                .map_err(|e| Error::input(self.name(), None, None, format!("cannot write: {e}")))
        })
    }
}

/// A writer that remembers its first I/O error, so that an error coming back through a
/// library writer (the CSV writer wraps it) can be reported as the output's.
struct Tracked<W: Write> {
    inner: W,
    error: Option<std::io::Error>,
}

impl<W: Write> Tracked<W> {
    fn new(inner: W) -> Self {
        Tracked { inner, error: None }
    }

    fn result(&mut self, res: Result<()>, cannot: impl Fn(&std::io::Error) -> Error) -> Result<()> {
        match (&self.error, res) {
            (Some(e), Err(_)) => Err(cannot(e)),
            (_, res) => res,
        }
    }
}

impl<W: Write> Write for Tracked<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf).inspect_err(|e| {
            if self.error.is_none() {
                self.error = Some(std::io::Error::new(e.kind(), e.to_string()));
            }
        })
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush().inspect_err(|e| {
            if self.error.is_none() {
                self.error = Some(std::io::Error::new(e.kind(), e.to_string()));
            }
        })
    }
}

/// Two outputs must not be one file (the second would overwrite the first); a device such as
/// `/dev/null` may take both.
fn check_distinct(a: (&str, &Output), b: (&str, &Output)) -> Result<()> {
    let device = |p: &Path| std::fs::metadata(p).is_ok_and(|m| !m.is_file());
    let same = match (a.1, b.1) {
        (Output::Stdout, Output::Stdout) => true,
        (Output::File(x), Output::File(_)) if device(x) => false,
        (Output::File(x), Output::File(y)) => {
            x == y || matches!((a.1.id(), b.1.id()), (Some(i), Some(j)) if i == j)
        }
        _ => false,
    };
    if same {
        return Err(Error::input(
            a.1.name(),
            None,
            None,
            format!("{} and {} are the same output", a.0, b.0),
        ));
    }
    Ok(())
}

/// A log file as a stream for [`logs::read_logs_streaming`].
fn open_log(input: &Input) -> Result<logs::LogStream<'static>> {
    let cannot =
        |e: std::io::Error| Error::input(input.name(), None, None, format!("cannot read: {e}"));
    match input {
        Input::Stdin => Ok(logs::LogStream {
            reader: Box::new(std::io::stdin()),
            len: 0,
        }),
        Input::File { path, .. } => {
            let file = std::fs::File::open(path).map_err(cannot)?;
            let len = file.metadata().map_err(cannot)?.len();
            Ok(logs::LogStream {
                reader: Box::new(file),
                len,
            })
        }
    }
}

/// The parameters of `--params` (the paper's without it), validated; an error names the file.
fn load_params(input: Option<&Input>) -> Result<Params> {
    let Some(input) = input else {
        return Ok(Params::default());
    };
    let bytes = input.read()?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|_| Error::input(input.name(), None, None, "is not UTF-8 text"))?;
    let mut p = Params::from_json(text)
        .and_then(|p| p.validate().map(|()| p))
        .map_err(|e| Error::input(input.name(), None, None, e.to_string()))?;
    // The user's values are used as given: the noise is estimated from the log only when the
    // file asks for it (`"fusion": {"noiseFromLog": true}`).
    let asks = serde_json::from_str::<serde_json::Value>(text)
        .ok()
        .and_then(|v| v.pointer("/fusion/noiseFromLog").cloned())
        .is_some();
    if !asks {
        p.fusion.noise_from_log = false;
    }
    Ok(p)
}

/// stderr, written without ever panicking: what the tool has to say besides its output
/// (what was recognised, warnings, the fusion summary, metrics), with at most
/// [`NOTE_LIMIT`] lines of one kind (the same text once file names and numbers are set aside),
/// then one line saying how many more there were. The first write error is kept: the run goes
/// on (a `--out` file is still written) and ends with a non-zero exit code.
struct Console {
    names: std::collections::HashSet<String>,
    kinds: std::collections::HashMap<String, (usize, String)>,
    order: Vec<String>,
    failed: Option<std::io::Error>,
}

/// Most lines of one kind the CLI prints on stderr; the rest are counted in one line.
const NOTE_LIMIT: usize = 20;

impl Console {
    fn new() -> Console {
        Console {
            names: Default::default(),
            kinds: Default::default(),
            order: Vec::new(),
            failed: None,
        }
    }

    /// File names (as given and their last component) that make no difference to a line's
    /// kind.
    fn with_names<'a>(mut self, names: impl IntoIterator<Item = &'a str>) -> Console {
        for n in names {
            self.names.insert(n.to_string());
            if let Some(base) = Path::new(n).file_name() {
                self.names.insert(base.to_string_lossy().into_owned());
            }
        }
        self
    }

    /// The kind of a line: its words with input file names replaced and digits collapsed.
    fn kind(&self, line: &str) -> String {
        let mut k = String::with_capacity(line.len());
        for (i, word) in line.split(' ').enumerate() {
            if i > 0 {
                k.push(' ');
            }
            let core = word.trim_matches(|c: char| ":;,()[]`'\"".contains(c));
            if !core.is_empty() && self.names.contains(core) {
                k.push_str("<file>");
                continue;
            }
            let mut digits = false;
            for c in word.chars() {
                if c.is_ascii_digit() {
                    if !digits {
                        k.push('#');
                    }
                    digits = true;
                } else {
                    digits = false;
                    k.push(c);
                }
            }
        }
        k
    }

    fn raw(&mut self, text: &str) {
        if self.failed.is_some() {
            return;
        }
        let mut err = std::io::stderr().lock();
        if let Err(e) = err.write_all(text.as_bytes()).and_then(|()| err.flush()) {
            self.failed = Some(e);
        }
    }

    /// Prints each line of `text`, the first [`NOTE_LIMIT`] of each kind.
    fn lines(&mut self, text: &str) {
        for line in text.lines() {
            let kind = self.kind(line);
            let entry = self
                .kinds
                .entry(kind.clone())
                .or_insert_with(|| (0, line.to_string()));
            entry.0 += 1;
            if entry.0 == NOTE_LIMIT + 1 {
                self.order.push(kind);
            }
            if entry.0 <= NOTE_LIMIT {
                self.raw(&format!("{line}\n"));
            }
        }
    }

    /// One line per kind that went over the limit: how many more there were, and the first.
    fn summarise(&mut self) {
        for kind in std::mem::take(&mut self.order) {
            let Some((n, first)) = self.kinds.get(&kind).cloned() else {
                continue;
            };
            let mut first: String = first.chars().take(100).collect();
            if first.len() < self.kinds[&kind].1.len() {
                first.push('…');
            }
            let text = format!("… and {} more like: {first}\n", grouped(n - NOTE_LIMIT));
            self.raw(&text);
            self.kinds.remove(&kind);
        }
    }
}

/// `5995` as `5 995`.
fn grouped(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

fn read_calibration(input: &Input) -> Result<Vec<CalibrationRow>> {
    let name = input.name();
    let bytes = input.read()?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(bytes.as_slice());
    let headers = rdr
        .headers()
        .map_err(|e| Error::input(&name, Some(1), None, format!("cannot read the header: {e}")))?
        .clone();
    let col = |want: &str| {
        headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case(want))
            .ok_or_else(|| {
                Error::input(
                    &name,
                    Some(1),
                    Some(want),
                    "missing column (the header must have u_s,u_t,u_ref)",
                )
            })
    };
    let (cs, ct, cr) = (col("u_s")?, col("u_t")?, col("u_ref")?);
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line());
            Error::input(&name, line, None, e.to_string())
        })?;
        let line = rec.position().map(|p| p.line());
        let num = |i: usize, col: &str| -> Result<f64> {
            let cell = rec.get(i).unwrap_or("");
            let v = cell.parse::<f64>().map_err(|_| {
                Error::input(&name, line, Some(col), format!("`{cell}` is not a number"))
            })?;
            compensation::check_value(col, v).map_err(|e| Error::input(&name, line, Some(col), e))
        };
        rows.push(CalibrationRow {
            us: num(cs, "u_s")?,
            ut: num(ct, "u_t")?,
            reference: num(cr, "u_ref")?,
        });
    }
    Ok(rows)
}

/// A flight log read for `fuse` and `photos`, with its parameters.
struct Loaded {
    log: logs::FlightLog,
    params: Params,
    /// The inputs' full names, for errors.
    full: Vec<String>,
}

/// Checks the inputs (regular files or `-` once, no output an input), reads the parameters and
/// the log, and reports what was recognised on stderr.
fn load_flight(
    con: &mut Console,
    args: &FlightArgs,
    outputs: &[(&str, &Output)],
) -> Result<Loaded> {
    let FlightArgs {
        files,
        params,
        map,
        no_smooth,
        flight,
        height_ref,
    } = args;
    let params = params.as_deref().map(Input::check).transpose()?;
    let mut inputs = check_inputs(files)?;
    let all: Vec<Input> = inputs.iter().cloned().chain(params.clone()).collect();
    if params.is_some() && all.iter().filter(|i| matches!(i, Input::Stdin)).count() > 1 {
        return Err(Error::input(
            "<stdin>",
            None,
            None,
            "`-` (standard input) is given more than once",
        ));
    }
    for (flag, out) in outputs {
        out.check_not_input(flag, &all)?;
    }
    let mut p = load_params(params.as_ref())?;
    if *no_smooth {
        p.fusion.smooth = false;
    }
    set_height_ref(&mut p, height_ref.as_deref())?;
    p.validate()?;
    let map = ColumnMap::parse(&map.join(","))?;
    let names: Vec<String> = inputs
        .iter()
        .zip(files)
        .map(|(i, f)| match i {
            Input::Stdin => "<stdin>".to_string(),
            Input::File { .. } => f
                .file_name()
                .map_or_else(|| f.display().to_string(), |n| n.to_string_lossy().into()),
        })
        .collect();
    let name_refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let full: Vec<String> = inputs.iter().map(Input::name).collect();
    *con = std::mem::replace(con, Console::new()).with_names(
        name_refs
            .iter()
            .copied()
            .chain(full.iter().map(String::as_str)),
    );
    // Each file is parsed as it is read, in chunks: no file is in memory as a whole.
    let log = logs::read_logs_streaming(&name_refs, &mut |i| open_log(&inputs[i]), &map, &|_| {})?;
    inputs.clear();
    let flights = log.flights().len();
    let log = logs::select_flight(log, *flight)?;
    con.lines(&log.report());
    if flights > 1 {
        con.lines(&format!(
            "note: fuse another flight with --flight N (1–{flights}), or every one with `altfuse batch`\n"
        ));
    }
    con.summarise();
    Ok(Loaded {
        log,
        params: p,
        full,
    })
}

/// Prints the track's warnings (those the reader did not already print) and its summary.
fn report_track(con: &mut Console, log: &logs::FlightLog, track: &fusion::FusedTrack) {
    let warnings: Vec<String> = track
        .warnings
        .iter()
        .filter(|w| !log.warnings.contains(w))
        .map(|w| format!("warning: {w}"))
        .collect();
    con.lines(&warnings.join("\n"));
    con.summarise();
    con.lines(&track.summary.to_string());
    con.summarise();
}

fn fuse_command(con: &mut Console, args: &FlightArgs, out: Option<&Path>, fit: bool) -> Result<()> {
    let out = Output::from(out);
    let Loaded {
        log,
        params: mut p,
        full,
    } = load_flight(con, args, &[("--out", &out)])?;
    if fit {
        let r = fusion::fit_noise(&log, &p)?;
        // Both halves' log-likelihoods, the cap, values on a bound, a rejection.
        con.lines(&r.to_string());
        let text = export::to_json_checked(&r.params)?;
        match out {
            // stdout is free: the fitted parameters go there.
            Output::File(_) => Output::Stdout.write_bytes(text.as_bytes())?,
            Output::Stdout => con.raw(&text),
        }
        p = r.params;
    }
    let track = fusion::fuse(&log, &p)?;
    report_track(con, &log, &track);
    drop(log);
    // Streamed: a 1-hour log's CSV is not held in memory a second time.
    out.write_with(|w| export::write_fused_csv(&track, w))
        .map_err(|e| match e {
            Error::Input(_) => e,
            other => Error::input(full.join(", "), None, None, format!("fusing: {other}")),
        })
}

fn photos_command(con: &mut Console, args: PhotosArgs) -> Result<()> {
    let opts = photos::PhotoOptions {
        pattern: args.image_name,
        offset: args.image_offset,
        horz_accuracy: args.horz_accuracy,
    };
    // The options are checked before the log is read.
    opts.name(0)?;
    if !(opts.horz_accuracy.is_finite() && opts.horz_accuracy > 0.0) {
        return Err(Error::InvalidParameter {
            name: "--horz-accuracy".into(),
            value: opts.horz_accuracy.to_string(),
            reason: "must be a positive number of metres".into(),
        });
    }
    let out = Output::from(args.out.as_deref());
    let geo = args.geo.as_deref().map(|g| Output::from(Some(g)));
    let mut outputs = vec![("--out", &out)];
    if let Some(g) = &geo {
        check_distinct(("--out", &out), ("--geo", g))?;
        outputs.push(("--geo", g));
    }
    let Loaded { log, params, full } = load_flight(con, &args.flight, &outputs)?;
    if log.photos.iter().all(|s| s.samples.is_empty()) {
        return Err(Error::input(
            full.join(", "),
            None,
            None,
            "no camera triggers in the log (ArduPilot CAM/TRIG, PX4 camera_capture, MAVLink CAMERA_FEEDBACK)",
        ));
    }
    let track = fusion::fuse(&log, &params)?;
    report_track(con, &log, &track);
    let table = photos::photo_table(&log, &track, &opts)?;
    drop(log);
    let named = |e: Error| match e {
        Error::Input(_) => e,
        other => Error::input(full.join(", "), None, None, format!("photos: {other}")),
    };
    let lines: Vec<String> = table
        .warnings
        .iter()
        .map(|w| format!("warning: {w}"))
        .collect();
    con.lines(&lines.join("\n"));
    con.lines(&format!(
        "photos: {} trigger(s), {} with a fused MSL height and a position",
        table.rows.len(),
        table.placed()
    ));
    con.summarise();
    out.write_with(|w| photos::write_photos_csv(&table, w))
        .map_err(named)?;
    if let Some(g) = geo {
        let mut left_out = 0;
        g.write_with(|w| {
            left_out = photos::write_geo_txt(&table, &opts, w)?;
            Ok(())
        })
        .map_err(named)?;
        if left_out > 0 {
            con.lines(&format!(
                "warning: geo.txt: {left_out} photo(s) left out (no fused MSL height, latitude or longitude)"
            ));
        }
    }
    Ok(())
}

fn simulate_command(
    con: &mut Console,
    params: Option<&Path>,
    seed: Option<u64>,
    out: Option<&Path>,
    summary: Option<&Path>,
) -> Result<()> {
    let params = params.map(Input::check).transpose()?;
    let inputs: Vec<Input> = params.iter().cloned().collect();
    let out = Output::from(out);
    let summary = summary.map(|s| Output::from(Some(s)));
    out.check_not_input("--out", &inputs)?;
    if let Some(s) = &summary {
        s.check_not_input("--summary", &inputs)?;
        check_distinct(("--out", &out), ("--summary", s))?;
    }
    let mut p = load_params(params.as_ref())?;
    if let Some(s) = seed {
        p.scenario.seed = s;
    }
    let what = params.as_ref().map_or_else(
        || "the simulation".to_string(),
        |i| format!("the simulation of {}", i.name()),
    );
    let in_context = |e: Error| match e {
        Error::Input(_) => e,
        other => Error::input(&what, None, None, other.to_string()),
    };
    let run = simulation::simulate(&p)?;
    let restarts: Vec<String> = run
        .output
        .restarts
        .iter()
        .map(|r| format!("warning: {r}"))
        .collect();
    con.lines(&restarts.join("\n"));
    // The metrics first: a non-finite one stops the run before anything is written.
    let metrics = export::to_json_checked(&run.metrics).map_err(in_context)?;
    out.write_with(|w| export::write_simulation_csv(&run, w))
        .map_err(in_context)?;
    match summary {
        Some(s) => s.write_bytes(metrics.as_bytes()),
        None => {
            con.raw(&metrics);
            Ok(())
        }
    }
}

fn isa_command(
    altitude: Option<f64>,
    pressure: Option<f64>,
    ref_pressure: Option<f64>,
    ref_temperature: Option<f64>,
    ref_altitude: Option<f64>,
) -> Result<()> {
    if let Some(h) = altitude {
        let state = atmosphere::isa(h)
            .map_err(|e| Error::input("--altitude", None, None, e.to_string()))?;
        let text = export::to_json_checked(&state)
            .map_err(|e| Error::input(format!("--altitude {h}"), None, None, e.to_string()))?;
        return Output::Stdout.write_bytes(text.as_bytes());
    }
    let p = pressure.unwrap_or(f64::NAN);
    let custom = ref_pressure.is_some() || ref_temperature.is_some() || ref_altitude.is_some();
    let (alt, plane) = if custom {
        let plane = ReferencePlane {
            temperature: ReferencePlane::TEMPERATURE.check(
                "--ref-temperature",
                ref_temperature.unwrap_or(atmosphere::T0),
            )?,
            pressure: ReferencePlane::PRESSURE
                .check("--ref-pressure", ref_pressure.unwrap_or(atmosphere::P0))?,
            altitude: ReferencePlane::ALTITUDE
                .check("--ref-altitude", ref_altitude.unwrap_or(0.0))?,
        };
        let alt = plane
            .altitude(p)
            .map_err(|e| Error::input("--pressure", None, None, e.to_string()))?;
        (alt, plane)
    } else {
        let alt = atmosphere::altitude_from_pressure(p)
            .map_err(|e| Error::input("--pressure", None, None, e.to_string()))?;
        (alt, ReferencePlane::STANDARD)
    };
    let v = serde_json::json!({
        "altitude": alt,
        "pressure": p,
        "reference": plane,
        "model": if custom { "eq. 10, lapse rate -0.0065 K/m from the reference plane" } else { "ISA 0-32 km (eqs. 3, 5, 7 inverted)" },
    });
    // serde_json already wrote a non-finite number as null in `v`: check the numbers themselves.
    for (what, x) in [
        ("altitude", alt),
        ("pressure", p),
        ("reference.temperature", plane.temperature),
        ("reference.pressure", plane.pressure),
        ("reference.altitude", plane.altitude),
    ] {
        if !x.is_finite() {
            return Err(Error::input(
                format!("--pressure {p}"),
                None,
                None,
                format!("the {what} came out {x}, not a finite number"),
            ));
        }
    }
    let text = export::to_json_checked(&v)?;
    Output::Stdout.write_bytes(text.as_bytes())
}

/// `altfuse batch`: every flight under `paths` through [`altfuse::batch::run_batch`], the summary
/// CSV to `out`; a flight that fails is a row with its error, never the end of the batch.
fn batch_command(con: &mut Console, args: BatchArgs) -> Result<()> {
    let params = args.params.as_deref().map(Input::check).transpose()?;
    let mut p = load_params(params.as_ref())?;
    if args.no_smooth {
        p.fusion.smooth = false;
    }
    set_height_ref(&mut p, args.height_ref.as_deref())?;
    let opts = altfuse::batch::BatchOptions {
        params: p,
        map: ColumnMap::parse(&args.map.join(","))?,
        out_dir: args.out_dir,
        threads: args.threads,
    };
    let rows = altfuse::batch::run_batch(&args.paths, &opts)?;
    let failed = rows.iter().filter(|r| !r.error.is_empty()).count();
    con.lines(&format!("batch: {} flights, {failed} failed\n", rows.len()));
    let mut csv = Vec::new();
    altfuse::batch::write_summary_csv(&rows, &mut csv)?;
    Output::from(args.out.as_deref()).write_bytes(&csv)
}

fn run(cli: Cli, con: &mut Console) -> Result<()> {
    match cli.command {
        Command::Params {
            preset: Preset::Paper,
        } => {
            let text = export::to_json_checked(&Params::default())?;
            Output::Stdout.write_bytes(text.as_bytes())
        }
        Command::Simulate {
            params,
            seed,
            out,
            summary,
        } => simulate_command(
            con,
            params.as_deref(),
            seed,
            out.as_deref(),
            summary.as_deref(),
        ),
        Command::Calibrate { table } => {
            let input = Input::check(&table)?;
            let rows = read_calibration(&input)?;
            let fit = compensation::fit(&rows)
                .and_then(|fit| export::to_json_checked(&fit))
                .map_err(|e| Error::input(input.name(), None, None, e.to_string()))?;
            Output::Stdout.write_bytes(fit.as_bytes())
        }
        Command::Isa {
            altitude,
            pressure,
            ref_pressure,
            ref_temperature,
            ref_altitude,
        } => isa_command(
            altitude,
            pressure,
            ref_pressure,
            ref_temperature,
            ref_altitude,
        ),
        Command::Fuse { flight, out, fit } => fuse_command(con, &flight, out.as_deref(), fit),
        Command::Batch(args) => batch_command(con, args),
        Command::Photos(args) => photos_command(con, args),
    }
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout, usage errors to stderr; either may be closed or
            // full, which must not turn into a panic.
            let code = e.exit_code();
            return match (e.print(), code) {
                (Ok(()), 0) => ExitCode::SUCCESS,
                (Err(_), 0) => ExitCode::FAILURE,
                _ => ExitCode::from(u8::try_from(code).unwrap_or(2)),
            };
        }
    };
    let mut con = Console::new();
    let res = run(cli, &mut con);
    con.summarise();
    match res {
        Ok(()) if con.failed.is_none() => ExitCode::SUCCESS,
        Ok(()) => {
            // stderr failed: the outputs are written, but what stderr was to carry is lost.
            ExitCode::FAILURE
        }
        Err(e) => {
            con.raw(&format!("altfuse: error: {e}\n"));
            ExitCode::FAILURE
        }
    }
}
