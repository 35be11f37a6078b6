//! The commands over flight logs: `fuse` and `photos` (one flight), `batch` (many).

use crate::args::{BatchArgs, FlightArgs, FusionArgs, PhotosArgs};
use crate::console::Console;
use crate::io::{check_distinct, check_inputs, load_params, open_log, Input, Output};
use altfuse::error::{Error, Result};
use altfuse::logs::{self, ColumnMap};
use altfuse::params::Params;
use altfuse::{export, fusion, photos};
use std::path::Path;

impl FusionArgs {
    /// The parameters of `--params` (see [`load_params`]) with `--no-smooth` and
    /// `--height-ref` applied.
    fn read_params(&self, input: Option<&Input>) -> Result<Params> {
        let mut p = load_params(input)?;
        if self.no_smooth {
            p.fusion.smooth = false;
        }
        // Sets `fusion.heightRef` from `--height-ref`, when given.
        if let Some(name) = &self.height_ref {
            p.fusion.height_ref = serde_json::from_value(serde_json::Value::String(
                name.to_owned(),
            ))
            .map_err(|e| Error::input("--height-ref", None, None, format!("{name}: {e}")))?;
        }
        Ok(p)
    }

    /// The column overrides of `--map`.
    fn column_map(&self) -> Result<ColumnMap> {
        ColumnMap::parse(&self.map.join(","))
    }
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
        fusion,
        flight,
    } = args;
    let params = fusion.params.as_deref().map(Input::check).transpose()?;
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
    let p = fusion.read_params(params.as_ref())?;
    p.validate()?;
    let map = fusion.column_map()?;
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

/// `altfuse fuse`: one flight fused (its noise fitted first with `--fit`), the fused CSV to `out`.
pub(crate) fn fuse_command(
    con: &mut Console,
    args: &FlightArgs,
    out: Option<&Path>,
    fit: bool,
) -> Result<()> {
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

/// `altfuse photos`: one flight fused, a row per camera trigger to `--out`, and `--geo`'s geo.txt.
pub(crate) fn photos_command(con: &mut Console, args: PhotosArgs) -> Result<()> {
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

/// `altfuse batch`: every flight under `paths` through [`altfuse::batch::run_batch`], the summary
/// CSV to `out`; a flight that fails is a row with its error, never the end of the batch.
pub(crate) fn batch_command(con: &mut Console, args: BatchArgs) -> Result<()> {
    let params = args
        .fusion
        .params
        .as_deref()
        .map(Input::check)
        .transpose()?;
    let opts = altfuse::batch::BatchOptions {
        params: args.fusion.read_params(params.as_ref())?,
        map: args.fusion.column_map()?,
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
