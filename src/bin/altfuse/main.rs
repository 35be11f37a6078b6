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

mod args;
mod console;
mod flight;
mod io;
mod model;

use altfuse::error::Result;
use altfuse::export;
use altfuse::params::Params;
use args::{Cli, Command, Preset};
use clap::Parser;
use console::Console;
use flight::{batch_command, fuse_command, photos_command};
use io::Output;
use model::{calibrate_command, isa_command, simulate_command};
use std::process::ExitCode;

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
        Command::Calibrate { table } => calibrate_command(&table),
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
