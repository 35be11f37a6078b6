//! Any other table: one time column and columns whose roles are guessed from their names, or
//! given by the user's [`ColumnMap`](super::ColumnMap).
//!
//! ## Guessing rules
//!
//! A name is split into lower-case words at every character that is not a letter or digit
//! (`mavlink_attitude_t.roll` → `mavlink attitude t roll`). The first rule that matches wins:
//!
//! | role | rule |
//! |---|---|
//! | time | the name is `t`, or its first word is `time`/`timestamp`/`timeus` (preferred in this order: a name with `boot` or `flight`, then `timeus`/`timestamp`, then `time`, then any other `time…`); or a `Date` plus `Time` pair (see below) |
//! | temperature | a word `temp`, `temperature` |
//! | GPS vertical accuracy | a word `vacc`, `epv`, or `v_acc` in the name |
//! | GPS fix | a word `fix`, or `fix_type` in the name |
//! | GPS altitude | a word `gps`/`gnss` and a word `alt`, `altitude`, `height`, `msl`, `hmsl` |
//! | baro pressure | a word `press`, `pressure`, `baro_pressure` and none of `diff`, `differential`, `dynamic` |
//! | baro altitude | a word `baro`, `barometer`, `barometric`, `balt` and an altitude word (or `balt` alone) |
//! | accel x/y/z | a word starting with `acc` (or `xacc`, `yacc`, `zacc`) and an axis word `x`/`y`/`z` or `0`/`1`/`2` (`accz`, `acc_z`, `acceleration_z`, `accelerometer_m_s2[2]`); not `gyro` |
//! | roll, pitch | a word `roll`/`pitch` and none of `rate`, `speed`, `axis`, `des`, `desired`, `target`, `sp`, `setpoint` |
//! | reference, down | last word `z` with a word `position`/`pos`/`local`, or a word `pd` (NED down, negated) |
//! | reference, up | an altitude word (`alt`, `altitude`, `height`) and none of `desired`, `target`, `max`, `min`, `rate`, `climb` |
//!
//! Units, in order: the column map; a unit word in the name (`_mm`, `_cm`, `_ft`, `_m`, `_pa`,
//! `_hpa`, `_mbar`, `_kpa`, `_mg`, `_deg`, `_rad`, `_c`, `_k`, `_ms`, `_us`, `_s`, `m_s2`);
//! the magnitude (pressure: Pa/hPa/kPa; acceleration: m/s², g, milli-g from the median |z|;
//! angle: degrees when any value exceeds 2π; temperature: K when the median exceeds 200);
//! else the SI unit. Every choice is in the file report.
//!
//! ## Time
//!
//! A time column is in the unit the map or its name gives, else in the one its median sample
//! rate gives: of s, ms, µs and ns those that put it in 0.05 Hz–5 kHz, the one nearest 16 Hz
//! (a step of 100 000 is 10 Hz in µs); a unit other than s, or a choice between two, is a
//! warning naming the column, and a rate that no unit makes plausible is an error. A time
//! column (in s once converted) whose median exceeds 10⁹ s is Unix time; otherwise it is
//! the table's own clock, which cannot be combined with other files. A `Date` + `Time` pair (the
//! ground-station export: `9/17/2018`, `4:44:08`, a 12-hour clock without AM/PM) is read as local
//! time; a backwards jump of 11–13 h is taken as the 12-hour clock passing 12:59:59 and undone.
//!
//! Altitude frames are [`AltFrame::Unknown`](super::AltFrame::Unknown) unless the name says
//! (`msl`/`amsl` → MSL, `rel`/`relative`/`home`/`agl`/`terrain` → relative). Columns that are empty
//! in every row are reported and ignored.

use super::table::{CellKind, Columns};
use super::units::{
    guess_accel_unit, guess_angle_unit, guess_pressure_unit, guess_time_unit, median, median_step,
    PLAUSIBLE_RATE_HZ, TIME_UNITS,
};
use super::{AccelAxes, AltFrame, Clock, Ctx, Fields, Raw, Role, TimeAxis, Unit, UnitSource};
use crate::error::{Error, Result};

fn words(name: &str) -> Vec<String> {
    name.to_ascii_lowercase()
        .split(|c: char| !c.is_ascii_alphanumeric())
        .filter(|w| !w.is_empty())
        .map(str::to_owned)
        .collect()
}

const ALT_WORDS: [&str; 5] = ["alt", "altitude", "height", "msl", "hmsl"];

/// The role a column name suggests (see the module documentation), `None` when nothing fits.
pub(crate) fn guess_role(name: &str) -> Option<Role> {
    let n = name.to_ascii_lowercase();
    let w = words(name);
    let has = |x: &str| w.iter().any(|v| v == x);
    let any = |xs: &[&str]| xs.iter().any(|x| has(x));
    let alt = any(&ALT_WORDS[..3]);
    if n == "t"
        || matches!(
            w.first().map(String::as_str),
            Some("time" | "timestamp" | "timeus")
        )
    {
        return Some(Role::Time);
    }
    if any(&["temp", "temperature"]) {
        return Some(Role::Temperature);
    }
    if any(&["vacc", "epv"]) || n.contains("v_acc") {
        return Some(Role::GpsVacc);
    }
    if has("fix") || n.contains("fix_type") {
        return Some(Role::GpsFix);
    }
    if any(&["gps", "gnss"]) && any(&ALT_WORDS) {
        return Some(Role::GpsAlt);
    }
    if any(&["press", "pressure"]) && !any(&["diff", "differential", "dynamic"]) {
        return Some(Role::BaroPressure);
    }
    if has("balt") || (any(&["baro", "barometer", "barometric"]) && alt) {
        return Some(Role::BaroAlt);
    }
    let acc = w
        .iter()
        .any(|v| v.starts_with("acc") || matches!(v.as_str(), "xacc" | "yacc" | "zacc"));
    if acc && !has("gyro") {
        let axis = w.iter().rev().find_map(|v| match v.as_str() {
            "x" | "0" | "accx" | "xacc" => Some(Role::AccelX),
            "y" | "1" | "accy" | "yacc" => Some(Role::AccelY),
            "z" | "2" | "accz" | "zacc" => Some(Role::AccelZ),
            _ => None,
        });
        if axis.is_some() {
            return axis;
        }
    }
    let control = any(&[
        "rate", "speed", "axis", "des", "desired", "target", "sp", "setpoint",
    ]);
    if has("roll") && !control {
        return Some(Role::Roll);
    }
    if has("pitch") && !control {
        return Some(Role::Pitch);
    }
    if (w.last().map(String::as_str) == Some("z") && any(&["position", "pos", "local"]))
        || has("pd")
    {
        return Some(Role::ReferenceDown);
    }
    if alt && !any(&["desired", "target", "max", "min", "rate", "climb"]) {
        return Some(Role::Reference);
    }
    None
}

/// A unit named in the column name that fits the role's quantity.
fn unit_from_name(name: &str, role: Role) -> Option<Unit> {
    let n = name.to_ascii_lowercase();
    if role.quantity() == super::Quantity::Acceleration
        && (n.contains("m_s2") || n.contains("m/s2") || n.contains("mps2") || n.contains("m_s_2"))
    {
        return Some(Unit::Mps2);
    }
    if role == Role::Time && (n == "timeus" || n.contains("usec")) {
        return Some(Unit::Us);
    }
    words(name).iter().rev().find_map(|w| {
        let u = match w.as_str() {
            "celcius" | "celsius" | "degc" => Unit::DegC,
            "sec" => Unit::S,
            other => Unit::parse(other)?,
        };
        (u.quantity() == role.quantity() && u != Unit::One).then_some(u)
    })
}

fn frame_from_name(name: &str) -> (AltFrame, String) {
    let w = words(name);
    let has = |x: &str| w.iter().any(|v| v == x);
    if has("msl") || has("amsl") || has("hmsl") {
        (
            AltFrame::Msl,
            "mean sea level (from the column name)".into(),
        )
    } else if has("terrain") {
        (AltFrame::Relative, "terrain (from the column name)".into())
    } else if has("rel") || has("relative") || has("home") || has("agl") {
        (
            AltFrame::Relative,
            "a local zero (from the column name)".into(),
        )
    } else {
        (AltFrame::Unknown, "not known (generic table)".into())
    }
}

/// The SI unit of a quantity.
fn si_unit(q: super::Quantity) -> Unit {
    use super::Quantity::*;
    match q {
        Time => Unit::S,
        Length => Unit::M,
        Pressure => Unit::Pa,
        Acceleration => Unit::Mps2,
        Temperature => Unit::DegC,
        Angle => Unit::Rad,
        Dimensionless => Unit::One,
    }
}

/// A column's role as the reader takes it.
#[derive(Debug, Clone, Copy)]
struct Assigned {
    /// The role, `None` when nothing fits.
    role: Option<Role>,
    /// The unit the user's map gives.
    map_unit: Option<Unit>,
    /// Whether the role is the map's rather than guessed.
    mapped: bool,
}

/// A column with its role and parsed values.
struct Col {
    idx: usize,
    role: Role,
    map_unit: Option<Unit>,
    /// Whether the role is the map's rather than guessed.
    mapped: bool,
    values: Vec<f64>,
}

/// Where a generic table's time comes from.
#[derive(Debug, Clone, Copy)]
enum TimeSource {
    /// One column of numbers (header index).
    Column(usize),
    /// A `Date` column and a clock `Time` column (header indices).
    DateTime(usize, usize),
}

impl TimeSource {
    /// The header indices of the time columns.
    fn columns(self) -> Vec<usize> {
        match self {
            TimeSource::Column(c) => vec![c],
            TimeSource::DateTime(d, t) => vec![d, t],
        }
    }
}

/// Reads a generic table: the time, the roles of the other columns and their units, then one
/// stream per kind found (GPS, baro, accel, attitude, references).
pub(crate) fn read(ctx: &mut Ctx) -> Result<Vec<Raw>> {
    let table = ctx.table;
    let roles = assign_roles(ctx);
    let source = time_source(ctx, &roles)?;
    let time_cols = source.columns();
    let (role_cols, other_cols) = split_columns(&roles, &time_cols);
    let mut specs: Vec<(usize, CellKind)> = match source {
        TimeSource::DateTime(d, t) => vec![(d, CellKind::Date), (t, CellKind::ClockTime)],
        TimeSource::Column(c) => vec![(c, CellKind::Number)],
    };
    specs.extend(role_cols.iter().map(|&i| (i, CellKind::Number)));
    specs.extend(other_cols.iter().map(|&i| (i, CellKind::Presence)));
    let mut c = ctx.read_kinds(&specs)?;
    let n = c.rows();
    let t = match source {
        TimeSource::DateTime(d, tc) => {
            let days = std::mem::take(&mut c.values[0]);
            let tod = std::mem::take(&mut c.values[1]);
            date_time_axis(ctx, d, tc, &days, &tod)
        }
        TimeSource::Column(tc) => {
            let v = std::mem::take(&mut c.values[0]);
            time_column_axis(ctx, &roles, tc, v)?
        }
    };
    let first = time_cols.len();
    let mut cols = role_columns(ctx, &mut c, first, &role_cols, &other_cols, &roles);
    convert_units(ctx, &mut cols);
    let mut pool = Pool {
        headers: &table.headers,
        cols,
        lines: c.lines.clone(),
        t,
        n,
    };
    let mut out = gps_streams(&mut pool);
    out.extend(baro_streams(ctx, &mut pool));
    out.extend(accel_streams(ctx, &mut pool));
    out.extend(attitude_stream(&mut pool));
    out.extend(reference_streams(&mut pool));
    Ok(out)
}

/// Every column's role: the user's map entry, else the guess from its name; a second column
/// with the name of an earlier one is ignored (the table warns about it).
fn assign_roles(ctx: &Ctx) -> Vec<Assigned> {
    let table = ctx.table;
    let assigned = |role, map_unit, mapped| Assigned {
        role,
        map_unit,
        mapped,
    };
    table
        .headers
        .iter()
        .enumerate()
        .map(|(i, h)| match ctx.map.get(h) {
            _ if table.find(h) != Some(i) => assigned(Some(Role::Ignore), None, false),
            Some(e) => assigned(Some(e.role), e.unit, true),
            None => assigned(guess_role(h), None, false),
        })
        .collect()
}

/// The time: the column the map names as time, else a `Date` + `Time` pair, else the
/// best-ranked column guessed as time ([`time_rank`], then the first); an error listing the
/// header when there is none.
fn time_source(ctx: &Ctx, roles: &[Assigned]) -> Result<TimeSource> {
    let table = ctx.table;
    if let Some(m) = roles
        .iter()
        .position(|r| r.mapped && r.role == Some(Role::Time))
    {
        return Ok(TimeSource::Column(m));
    }
    if let (Some(d), Some(t)) = (table.find_ci("date"), table.find_ci("time")) {
        return Ok(TimeSource::DateTime(d, t));
    }
    let guessed = (0..table.headers.len())
        .filter(|&i| roles[i].role == Some(Role::Time))
        .min_by_key(|&i| (time_rank(&table.headers[i]), i));
    guessed.map(TimeSource::Column).ok_or_else(|| {
        Error::input(
            table.name,
            Some(1),
            None,
            format!(
                "not a known log format and no time column (looked for `time`, `timestamp`, `TimeUS`, `time_…`, or `Date` + `Time`) among: {}; name the time column with the column map, e.g. `{}=time:s`",
                table.headers.join(", "),
                table.headers.first().map_or("column", String::as_str)
            ),
        )
    })
}

/// How good a time column's name is, lower better: one with `boot` or `flight` (0), `timeus`
/// or `timestamp` (1), `time` (2), any other (3).
fn time_rank(h: &str) -> u8 {
    let n = h.to_ascii_lowercase();
    if n.contains("boot") || n.contains("flight") {
        0
    } else if n == "timeus" || n == "timestamp" {
        1
    } else if n == "time" {
        2
    } else {
        3
    }
}

/// The columns to read besides the time, in header order: those with a role, and those
/// without one (or a second time column), read only to tell the empty ones.
fn split_columns(roles: &[Assigned], time_cols: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let mut role_cols = Vec::new();
    let mut other_cols = Vec::new();
    for (i, a) in roles.iter().enumerate() {
        if time_cols.contains(&i) {
            continue;
        }
        match a.role {
            Some(Role::Ignore) => {}
            Some(Role::Time) | None => other_cols.push(i),
            Some(_) => role_cols.push(i),
        }
    }
    (role_cols, other_cols)
}

/// The time axis of a `Date` + `Time` pair: local time in s (the 12-hour clock's wraps undone),
/// with a note on how it was read.
fn date_time_axis(ctx: &mut Ctx, d: usize, tc: usize, days: &[f64], tod: &[f64]) -> TimeAxis {
    let headers = &ctx.table.headers;
    let (t, wraps) = local_times(days, tod);
    let integral = t.iter().filter(|x| x.is_finite()).all(|x| x.fract() == 0.0);
    ctx.note(format!(
        "time from `{}` + `{}` (local date and clock time, time zone unknown{}{})",
        headers[d],
        headers[tc],
        if integral { "; 1 s resolution" } else { "" },
        if wraps > 0 {
            format!("; a 12-hour clock without AM/PM: {wraps} wraps undone")
        } else {
            String::new()
        }
    ));
    ctx.record(d, "date (M/D/YYYY)");
    ctx.record(tc, "clock time (H:MM:SS)");
    ctx.time_axis(Clock::LocalTime, tc, Unit::S, t)
}

/// Each row's local time (s) from its date (days) and clock time (s); a backwards jump of
/// 11–13 h is the 12-hour clock passing 12:59:59 and adds 12 h from there on. Returns the
/// times and the number of such wraps.
fn local_times(days: &[f64], tod: &[f64]) -> (Vec<f64>, usize) {
    let mut offset = 0.0;
    let mut last = f64::NEG_INFINITY;
    let mut wraps = 0;
    let t: Vec<f64> = days
        .iter()
        .zip(tod)
        .map(|(d, s)| {
            let mut t = d * 86_400.0 + s + offset;
            if t < last - 11.0 * 3600.0 && t > last - 13.0 * 3600.0 {
                offset += 12.0 * 3600.0;
                t += 12.0 * 3600.0;
                wraps += 1;
            }
            if t.is_finite() {
                last = last.max(t);
            }
            t
        })
        .collect();
    (t, wraps)
}

/// The time axis of one time column `tc` with raw values `v`: in the map's unit, else the one
/// its name gives, else the one its sample rate gives ([`guess_time_unit`], with a warning: a
/// bare `time` in µs or ns is no longer read as seconds), else s; Unix time when the median
/// exceeds 10⁹ s, else the table's own clock. Other time columns are noted as not used. A bare
/// time column whose rate fits no unit is an error.
fn time_column_axis(
    ctx: &mut Ctx,
    roles: &[Assigned],
    tc: usize,
    mut v: Vec<f64>,
) -> Result<TimeAxis> {
    let table = ctx.table;
    let name = &table.headers[tc];
    let (unit, source) = match roles[tc].map_unit {
        Some(u) => (u, UnitSource::ColumnMap),
        None => match unit_from_name(name, Role::Time) {
            Some(u) => (u, UnitSource::ColumnName),
            None => time_unit_from_rate(ctx, name, &v)?,
        },
    };
    unit.convert_in_place(&mut v);
    let clock = if median(&v).is_some_and(|m| m > 1.0e9) {
        Clock::UnixEpoch
    } else {
        Clock::Table(table.name.to_owned())
    };
    ctx.report.columns.push(super::ColumnUse {
        column: name.clone(),
        used_as: "time".into(),
        unit,
        unit_source: source,
    });
    let others: Vec<&str> = (0..table.headers.len())
        .filter(|&i| i != tc && roles[i].role == Some(Role::Time))
        .map(|i| table.headers[i].as_str())
        .collect();
    if !others.is_empty() {
        ctx.note(format!(
            "other time columns not used: {}",
            others.join(", ")
        ));
    }
    Ok(ctx.time_axis(clock, tc, unit, v))
}

/// The unit of a bare time column `name` (raw values `v`) from its median step
/// ([`guess_time_unit`]): s without a warning when s is the only unit that fits (or there is no
/// step to judge by), any other choice or an ambiguous one with a warning naming the column,
/// the unit and the rates; an error naming the file and column when no unit fits.
fn time_unit_from_rate(ctx: &mut Ctx, name: &str, v: &[f64]) -> Result<(Unit, UnitSource)> {
    let Some(step) = median_step(v) else {
        return Ok((Unit::S, UnitSource::Default));
    };
    let rate = |u: Unit| 1.0 / u.to_si(step);
    let Some(guess) = guess_time_unit(step) else {
        let rates: Vec<String> = TIME_UNITS
            .iter()
            .map(|&u| format!("{} in {u}", hz(rate(u))))
            .collect();
        return Err(Error::input(
            ctx.table.name,
            None,
            Some(name),
            format!(
                "the time column's median step is {step}, a sample rate of {}: none in {}–{}, so it is in no time unit; name its unit with the column map, e.g. `{name}=time:s`",
                rates.join(", "),
                hz(PLAUSIBLE_RATE_HZ.0),
                hz(PLAUSIBLE_RATE_HZ.1)
            ),
        ));
    };
    let unit = guess.unit;
    if unit != Unit::S || !guess.also.is_empty() {
        let also: Vec<String> = guess
            .also
            .iter()
            .map(|&(u, r)| format!("{} in {u}", hz(r)))
            .collect();
        ctx.report.warnings.push(format!(
            "column `{name}`: time read as {unit}, inferred from the sample rate (median step {step}: {} in {unit}{}{}); name its unit with the column map if that is wrong, e.g. `{name}=time:s`",
            hz(guess.rate_hz),
            if also.is_empty() { "" } else { ", or " },
            also.join(", ")
        ));
    }
    Ok((unit, UnitSource::SampleRate))
}

/// A rate for messages: `10 Hz`, `2.5 kHz`, `0.05 Hz`, `1e-5 Hz`.
fn hz(r: f64) -> String {
    let short = |x: f64| {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    };
    if (1e3..1e6).contains(&r) {
        format!("{} kHz", short(r / 1e3))
    } else if (0.01..1e3).contains(&r) {
        format!("{} Hz", short(r))
    } else {
        format!("{r:.0e} Hz")
    }
}

/// The role columns with at least one value, their values moved out of `c` (read from slot
/// `first` on, then the columns without a role); the columns empty in every row and those
/// without a role are noted.
fn role_columns(
    ctx: &mut Ctx,
    c: &mut Columns,
    first: usize,
    role_cols: &[usize],
    other_cols: &[usize],
    roles: &[Assigned],
) -> Vec<Col> {
    let headers = &ctx.table.headers;
    let n = c.rows();
    let first_other = first + role_cols.len();
    let mut empty = Vec::new();
    let mut unused = Vec::new();
    for (k, &i) in other_cols.iter().enumerate() {
        if c.empty[first_other + k] == n {
            empty.push(headers[i].as_str());
        } else {
            unused.push(headers[i].as_str());
        }
    }
    let mut cols: Vec<Col> = Vec::new();
    for (k, &i) in role_cols.iter().enumerate() {
        let slot = first + k;
        if c.empty[slot] == n {
            empty.push(headers[i].as_str());
            continue;
        }
        let a = roles[i];
        cols.push(Col {
            idx: i,
            role: a.role.unwrap_or(Role::Ignore),
            map_unit: a.map_unit,
            mapped: a.mapped,
            values: std::mem::take(&mut c.values[slot]),
        });
    }
    if !empty.is_empty() {
        ctx.note(format!("empty in every row, ignored: {}", empty.join(", ")));
    }
    if !unused.is_empty() {
        let shown: Vec<&str> = unused.iter().take(30).copied().collect();
        ctx.note(format!(
            "columns without a role, not used: {}{}",
            shown.join(", "),
            if unused.len() > shown.len() {
                ", …"
            } else {
                ""
            }
        ));
    }
    cols
}

/// Converts every role column to SI units in place, recording each and noting a unit that
/// was guessed or assumed.
fn convert_units(ctx: &mut Ctx, cols: &mut [Col]) {
    let z_typical = cols
        .iter()
        .find(|c| c.role == Role::AccelZ)
        .and_then(|c| median(&c.values.iter().map(|v| v.abs()).collect::<Vec<_>>()));
    for col in cols {
        let name = ctx.table.headers[col.idx].clone();
        let (unit, source) = unit_of(col, &name, z_typical);
        let used_as = format!("{} (guessed from the name)", col.role.keyword());
        let used_as = if col.mapped {
            col.role.keyword().to_owned()
        } else {
            used_as
        };
        ctx.convert(&mut col.values, col.idx, &used_as, unit, source);
        if source == UnitSource::Magnitude || source == UnitSource::Default {
            ctx.note(format!(
                "`{name}` read as {unit} ({})",
                if source == UnitSource::Magnitude {
                    "guessed from the magnitude"
                } else {
                    "no unit given"
                }
            ));
        }
    }
}

/// A role column's unit: the map's, else one in its name, else one guessed from the magnitude
/// of its raw values (an accelerometer's from `z_typical`, the median |z|), else the SI unit.
fn unit_of(col: &Col, name: &str, z_typical: Option<f64>) -> (Unit, UnitSource) {
    if let Some(u) = col.map_unit {
        return (u, UnitSource::ColumnMap);
    }
    if let Some(u) = unit_from_name(name, col.role) {
        return (u, UnitSource::ColumnName);
    }
    match col.role {
        Role::BaroPressure => match median(&col.values).and_then(guess_pressure_unit) {
            Some(u) => (u, UnitSource::Magnitude),
            None => (Unit::Pa, UnitSource::Default),
        },
        Role::AccelX | Role::AccelY | Role::AccelZ => match z_typical {
            Some(z) => (guess_accel_unit(z), UnitSource::Magnitude),
            None => (Unit::Mps2, UnitSource::Default),
        },
        Role::Roll | Role::Pitch => {
            let max = col
                .values
                .iter()
                .filter(|v| v.is_finite())
                .fold(0.0, |m: f64, v| m.max(v.abs()));
            (guess_angle_unit(max), UnitSource::Magnitude)
        }
        Role::Temperature if median(&col.values).is_some_and(|m| m > 200.0) => {
            (Unit::Kelvin, UnitSource::Magnitude)
        }
        Role::GpsFix => (Unit::One, UnitSource::Default),
        r => (si_unit(r.quantity()), UnitSource::Default),
    }
}

/// The converted role columns not yet in a stream, and what every stream of the table shares.
struct Pool<'h> {
    headers: &'h [String],
    cols: Vec<Col>,
    lines: Vec<u64>,
    t: TimeAxis,
    /// Number of rows.
    n: usize,
}

/// A column's header name and its values in SI units.
type Named = (String, Vec<f64>);

impl Pool<'_> {
    /// Takes out the columns of `role`, in header order.
    fn take(&mut self, role: Role) -> Vec<Named> {
        let mut out = Vec::new();
        let headers = self.headers;
        self.cols.retain_mut(|c| {
            if c.role == role {
                out.push((headers[c.idx].clone(), std::mem::take(&mut c.values)));
                false
            } else {
                true
            }
        });
        out
    }

    /// A stream named `name` of `fields` on the table's rows and time axis.
    fn raw(&self, name: impl Into<String>, fields: Fields) -> Raw {
        Raw::new(name, self.lines.clone(), fields).time(self.t.clone())
    }

    /// NaNs, one per row.
    fn nan(&self) -> Vec<f64> {
        super::nan(self.n)
    }
}

/// The k-th of `count` streams' companion column from `list`: the k-th when there is one per
/// stream, the only one when there is one, else `None`.
fn paired(list: &[Named], k: usize, count: usize) -> Option<Vec<f64>> {
    (list.len() == count || list.len() == 1).then(|| list[k.min(list.len() - 1)].1.clone())
}

/// One GPS stream per GPS altitude column (m), with the vertical accuracy (m) and the fix
/// (≥ 3) paired to it when there is one per altitude or just one.
fn gps_streams(pool: &mut Pool) -> Vec<Raw> {
    let gps = pool.take(Role::GpsAlt);
    let vacc = pool.take(Role::GpsVacc);
    let fix = pool.take(Role::GpsFix);
    let mut out = Vec::new();
    for (k, (name, alt)) in gps.iter().enumerate() {
        let v = paired(&vacc, k, gps.len()).unwrap_or_else(|| pool.nan());
        let f = paired(&fix, k, gps.len()).map_or_else(
            || vec![1.0; pool.n],
            |f| f.iter().map(|&x| f64::from(u8::from(x >= 3.0))).collect(),
        );
        let (frame, datum) = frame_from_name(name);
        let fields = Fields::Gps {
            alt: alt.clone(),
            vacc: v,
            fix_ok: f,
        };
        out.push(
            pool.raw(name.clone(), fields)
                .frame(frame, &datum)
                .priority(u8::try_from(k).unwrap_or(9)),
        );
    }
    out
}

/// The baro streams: one pressure (Pa) and one altitude (m) column together, else one stream
/// per column; a temperature (°C) paired to each when there is one per stream or just one.
fn baro_streams(ctx: &mut Ctx, pool: &mut Pool) -> Vec<Raw> {
    let press = pool.take(Role::BaroPressure);
    let balt = pool.take(Role::BaroAlt);
    let temps = pool.take(Role::Temperature);
    let mut baros: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
    if press.len() == 1 && balt.len() == 1 {
        baros.push((press[0].0.clone(), press[0].1.clone(), balt[0].1.clone()));
    } else {
        baros.extend(
            press
                .iter()
                .map(|(nm, p)| (nm.clone(), p.clone(), pool.nan())),
        );
        baros.extend(
            balt.iter()
                .map(|(nm, a)| (nm.clone(), pool.nan(), a.clone())),
        );
    }
    if baros.is_empty() && !temps.is_empty() {
        ctx.note("temperature columns without a barometer column: not used");
    }
    let nb = baros.len();
    let mut out = Vec::new();
    for (k, (name, p, a)) in baros.into_iter().enumerate() {
        let temp = paired(&temps, k, nb).unwrap_or_else(|| pool.nan());
        let (frame, datum) = frame_from_name(if balt.len() == 1 { &balt[0].0 } else { &name });
        let fields = Fields::Baro {
            pressure: p,
            alt: a,
            temp_c: temp,
        };
        out.push(
            pool.raw(name, fields)
                .frame(frame, &datum)
                .priority(u8::try_from(k).unwrap_or(9)),
        );
    }
    out
}

/// The accelerometer streams (m/s², body FRD): one x, y, z stream when there is exactly one
/// column of each, else one z-only stream per z column (x/y columns noted as not used).
fn accel_streams(ctx: &mut Ctx, pool: &mut Pool) -> Vec<Raw> {
    let (ax, ay, az) = (
        pool.take(Role::AccelX),
        pool.take(Role::AccelY),
        pool.take(Role::AccelZ),
    );
    if az.len() == 1 && ax.len() == 1 && ay.len() == 1 {
        let fields = Fields::Accel {
            x: ax[0].1.clone(),
            y: ay[0].1.clone(),
            z: az[0].1.clone(),
            axes: AccelAxes::Xyz,
        };
        return vec![pool.raw(az[0].0.clone(), fields)];
    }
    if !ax.is_empty() || !ay.is_empty() {
        ctx.note("accelerometer x/y columns without exactly one matching z: only z used");
    }
    let mut out = Vec::new();
    for (k, (name, z)) in az.into_iter().enumerate() {
        let fields = Fields::Accel {
            x: pool.nan(),
            y: pool.nan(),
            z,
            axes: AccelAxes::ZOnly,
        };
        out.push(
            pool.raw(name, fields)
                .priority(u8::try_from(k).unwrap_or(9)),
        );
    }
    out
}

/// The attitude (rad) from the first roll and the first pitch column, when there are both.
fn attitude_stream(pool: &mut Pool) -> Option<Raw> {
    let (roll, pitch) = (pool.take(Role::Roll), pool.take(Role::Pitch));
    let (r, p) = (roll.first()?, pitch.first()?);
    let fields = Fields::Attitude {
        roll: r.1.clone(),
        pitch: p.1.clone(),
    };
    Some(pool.raw(format!("{}, {}", r.0, p.0), fields))
}

/// One reference stream (m, up) per altitude column, then one per down column, negated.
fn reference_streams(pool: &mut Pool) -> Vec<Raw> {
    let mut out = Vec::new();
    for (k, (name, v)) in pool.take(Role::Reference).into_iter().enumerate() {
        let (frame, datum) = frame_from_name(&name);
        out.push(
            pool.raw(name, Fields::Reference { alt: v })
                .frame(frame, &datum)
                .priority(u8::try_from(k).unwrap_or(9)),
        );
    }
    for (k, (name, v)) in pool.take(Role::ReferenceDown).into_iter().enumerate() {
        let (frame, datum) = frame_from_name(&name);
        let up = v.iter().map(|d| -d).collect();
        out.push(
            pool.raw(format!("{name} (negated)"), Fields::Reference { alt: up })
                .frame(frame, &datum)
                .priority(u8::try_from(10 + k).unwrap_or(19)),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn roles_from_header_names() {
        let cases = [
            ("time_flight", Some(Role::Time)),
            ("TimeUS", Some(Role::Time)),
            ("t", Some(Role::Time)),
            ("altitude_gps", Some(Role::GpsAlt)),
            ("gps_alt_msl_mm", Some(Role::GpsAlt)),
            ("GPS.Alt", Some(Role::GpsAlt)),
            ("altitude_baro", Some(Role::BaroAlt)),
            ("baro_pressure_pa", Some(Role::BaroPressure)),
            ("press_abs", Some(Role::BaroPressure)),
            ("press_diff", None),
            ("baro_temp_celcius", Some(Role::Temperature)),
            ("acceleration_z", Some(Role::AccelZ)),
            ("AccZ", Some(Role::AccelZ)),
            ("accelerometer_m_s2[2]", Some(Role::AccelZ)),
            ("acceleration_x", Some(Role::AccelX)),
            ("gyro_acc_z", None),
            ("attitude_roll", Some(Role::Roll)),
            ("mavlink_attitude_t.pitch", Some(Role::Pitch)),
            ("axis_rate_roll", None),
            ("position_z", Some(Role::ReferenceDown)),
            ("velocity_z", None),
            (
                "mavlink_terrain_report_t.current_height",
                Some(Role::Reference),
            ),
            ("desired_alt", None),
            ("epv", Some(Role::GpsVacc)),
            ("fix_type", Some(Role::GpsFix)),
            ("gps_sat_count_0", None),
            ("rpm_0", None),
        ];
        for (name, role) in cases {
            assert_eq!(guess_role(name), role, "{name}");
        }
    }

    #[test]
    fn units_from_names() {
        assert_eq!(unit_from_name("gps_alt_mm", Role::GpsAlt), Some(Unit::Mm));
        assert_eq!(
            unit_from_name("baro_pressure_pa", Role::BaroPressure),
            Some(Unit::Pa)
        );
        assert_eq!(
            unit_from_name("pressure_mbar", Role::BaroPressure),
            Some(Unit::HPa)
        );
        assert_eq!(
            unit_from_name("accelerometer_m_s2[2]", Role::AccelZ),
            Some(Unit::Mps2)
        );
        assert_eq!(unit_from_name("time_boot_ms", Role::Time), Some(Unit::Ms));
        assert_eq!(unit_from_name("TimeUS", Role::Time), Some(Unit::Us));
        assert_eq!(unit_from_name("time_usec", Role::Time), Some(Unit::Us));
        assert_eq!(
            unit_from_name("baro_temp_celcius", Role::Temperature),
            Some(Unit::DegC)
        );
        assert_eq!(unit_from_name("altitude_gps", Role::GpsAlt), None);
        assert_eq!(unit_from_name("time_index", Role::Time), None);
    }
}
