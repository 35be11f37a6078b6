//! The command line as clap reads it: the subcommands and their arguments.

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "altfuse",
    version,
    about = "UAV altitude fusion: dual GPS + barometer + IMU Kalman filter"
)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum Preset {
    /// The paper's experiment (docs/METHOD.md §6).
    Paper,
}

#[derive(Subcommand)]
pub(crate) enum Command {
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
pub(crate) struct FlightArgs {
    /// The log files of one flight: a `.ulg`, `.bin` or `.tlog`, or its CSV exports (read by
    /// content).
    #[arg(required = true)]
    pub(crate) files: Vec<PathBuf>,
    /// How it is fused.
    #[command(flatten)]
    pub(crate) fusion: FusionArgs,
    /// Which flight (1, 2, …) when the log holds several (gaps over 10 min, or logs one after
    /// another); default: the longest.
    #[arg(long)]
    pub(crate) flight: Option<usize>,
}

/// How a flight is fused: the arguments `fuse`, `photos` and `batch` share (a batch fuses
/// every flight alike).
#[derive(clap::Args)]
pub(crate) struct FusionArgs {
    /// Parameter JSON (missing fields take defaults; see the `fusion` section).
    #[arg(long)]
    pub(crate) params: Option<PathBuf>,
    /// Column override `column=role[:unit]`, e.g. `press=baro_pressure:hPa` (repeatable).
    #[arg(long = "map")]
    pub(crate) map: Vec<String>,
    /// Skip the RTS smoother (the heights and σ are then the filtered ones; h_smooth and
    /// p_hh_smooth empty).
    #[arg(long)]
    pub(crate) no_smooth: bool,
    /// The height reference: auto (the log's parameters say; baro without them), baro (GPS
    /// height not fused), gnss (GPS height fused, baro bias estimated), range (the downward
    /// rangefinder over flat ground; GPS height not fused).
    #[arg(long, value_parser = HEIGHT_REFS)]
    pub(crate) height_ref: Option<String>,
}

/// The arguments of `altfuse photos`.
#[derive(clap::Args)]
pub(crate) struct PhotosArgs {
    /// The flight, with its camera triggers.
    #[command(flatten)]
    pub(crate) flight: FlightArgs,
    /// Where to write the photo CSV (default stdout).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Also write OpenDroneMap's image geolocation file here.
    #[arg(long)]
    pub(crate) geo: Option<PathBuf>,
    /// Image file name, `{}` or `{:0N}` standing for the image index.
    #[arg(long, default_value = "IMG_{:04}.JPG")]
    pub(crate) image_name: String,
    /// Added to the image index before naming.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub(crate) image_offset: i64,
    /// Horizontal 1σ accuracy (m) for geo.txt (the log gives none; 10 m is ODM's own default).
    #[arg(long, default_value_t = 10.0)]
    pub(crate) horz_accuracy: f64,
}

/// The arguments of `altfuse batch`.
#[derive(clap::Args)]
pub(crate) struct BatchArgs {
    /// Folders (a folder of CSV exports is one flight; searched recursively) and log files.
    #[arg(required = true)]
    pub(crate) paths: Vec<PathBuf>,
    /// How every flight is fused.
    #[command(flatten)]
    pub(crate) fusion: FusionArgs,
    /// Where to write the summary CSV (default stdout).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Also write each flight's fused CSV into this folder (created if missing).
    #[arg(long)]
    pub(crate) out_dir: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub(crate) threads: Option<usize>,
}

/// The values of `--height-ref`.
const HEIGHT_REFS: [&str; 4] = ["auto", "baro", "gnss", "range"];
