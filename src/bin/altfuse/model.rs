//! The commands that read no flight log: `simulate`, `isa` and `calibrate`.

use crate::console::Console;
use crate::io::{check_distinct, load_params, Input, Output};
use altfuse::atmosphere::{self, ReferencePlane};
use altfuse::compensation::{self, CalibrationRow};
use altfuse::error::{Error, Result};
use altfuse::{export, simulation};
use std::path::Path;

/// `altfuse simulate`: the simulated experiment's CSV to `out`, its metrics JSON to `summary`.
pub(crate) fn simulate_command(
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

/// `altfuse isa`: the standard atmosphere at an altitude, or the altitude of a pressure, as JSON.
pub(crate) fn isa_command(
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

/// `altfuse calibrate`: the temperature-compensation fit of a table `u_s,u_t,u_ref`, as JSON on
/// stdout.
pub(crate) fn calibrate_command(table: &Path) -> Result<()> {
    let input = Input::check(table)?;
    let rows = read_calibration(&input)?;
    let fit = compensation::fit(&rows)
        .and_then(|fit| export::to_json_checked(&fit))
        .map_err(|e| Error::input(input.name(), None, None, e.to_string()))?;
    Output::Stdout.write_bytes(fit.as_bytes())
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
