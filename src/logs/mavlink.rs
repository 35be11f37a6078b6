//! MAVLink telemetry (`.tlog`) exported by `mavlogdump.py --format csv`.
//!
//! Every column but `timestamp` is `TYPE.field`. With one `--types` there is one type per file;
//! with several, one **sparse** table: each row is one message and the other types' cells are
//! empty. A row belongs to a type when any of that type's used cells is non-empty, so both shapes
//! read the same way.
//!
//! Times: the message's own `time_boot_ms` (ms) or `time_usec` (µs) since boot, preferred; a
//! `time_usec` above 10¹⁵ is Unix time in µs (PX4 sends GPS time there) and goes on the Unix
//! clock. A time of 0 (ArduPilot's `GPS_RAW_INT.time_usec` before the first fix) means "not set".
//! `timestamp` is the Unix time at which the ground station **received** the message; it is the
//! fallback clock when the boot clock restarts.
//!
//! | type | stream | fields (units) |
//! |---|---|---|
//! | `SCALED_PRESSURE`, `…2`, `…3` | baro | `press_abs` **hPa** (checked by magnitude), `temperature` **centi-°C** |
//! | `GPS_RAW_INT`, `GPS2_RAW` | GPS | `alt` **mm** MSL, `fix_type` (≥ 3), `v_acc` mm (0 = unknown) |
//! | `RAW_IMU`, `SCALED_IMU`, `…2`, `…3` | accel | `xacc`, `yacc`, `zacc` **milli-g** body FRD |
//! | `HIGHRES_IMU` | accel | `xacc`, `yacc`, `zacc` m/s² |
//! | `ATTITUDE` | attitude | `roll`, `pitch` rad |
//! | `GLOBAL_POSITION_INT` | reference ×2 | `alt` mm MSL (rows with `lat` = `lon` = 0, no position yet, dropped); `relative_alt` mm above home |
//! | `LOCAL_POSITION_NED` | reference | `z` m **down** from the EKF origin, negated |
//!
//! Other types (`VFR_HUD`, `AHRS2`, …) are recognised and reported as not used.

use super::table::{Columns, Table};
use super::units::{guess_pressure_unit, median};
use super::{nan, AccelAxes, AltFrame, Clock, Ctx, Fields, Kind, Raw, TimeAxis, Unit, UnitSource};
use crate::error::Result;
use std::collections::BTreeMap;

/// Whether a header is `TYPE.field` with an upper-case MAVLink message name.
fn split_type(h: &str) -> Option<(&str, &str)> {
    let (ty, field) = h.split_once('.')?;
    let ok_ty = !ty.is_empty()
        && ty.as_bytes()[0].is_ascii_uppercase()
        && ty
            .bytes()
            .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit() || b == b'_');
    (ok_ty && !field.is_empty()).then_some((ty, field))
}

/// The message type of a `TYPE.field` column.
pub(crate) fn type_of(h: &str) -> Option<&str> {
    split_type(h).map(|(ty, _)| ty)
}

/// Whether this reader makes streams of message type `ty`.
pub(crate) fn uses(ty: &str) -> bool {
    spec(ty).is_some()
}

/// A mavlogdump tlog CSV: at least half the columns are `TYPE.field`.
pub(crate) fn recognise(t: &Table) -> bool {
    let typed = t.headers.iter().filter(|h| split_type(h).is_some()).count();
    typed > 0 && typed * 2 >= t.headers.len()
}

/// What one message type gives.
struct Spec {
    kind: Kind,
    priority: u8,
    /// Fields, in the order of the stream's values (plus extra fields handled per kind).
    fields: &'static [(&'static str, Unit, &'static str)],
}

fn spec(ty: &str) -> Option<Spec> {
    const BARO: &[(&str, Unit, &str)] = &[
        ("press_abs", Unit::HPa, "baro pressure"),
        ("temperature", Unit::CentiDegC, "baro temperature"),
    ];
    const GPS: &[(&str, Unit, &str)] = &[
        ("alt", Unit::Mm, "GPS altitude MSL"),
        ("v_acc", Unit::Mm, "GPS vertical accuracy (0 = unknown)"),
        ("fix_type", Unit::One, "GPS fix type (≥ 3 = 3D fix)"),
    ];
    const IMU_MG: &[(&str, Unit, &str)] = &[
        ("xacc", Unit::MilliG, "specific force x, body FRD"),
        ("yacc", Unit::MilliG, "specific force y, body FRD"),
        ("zacc", Unit::MilliG, "specific force z, body FRD"),
    ];
    const IMU_SI: &[(&str, Unit, &str)] = &[
        ("xacc", Unit::Mps2, "specific force x, body FRD"),
        ("yacc", Unit::Mps2, "specific force y, body FRD"),
        ("zacc", Unit::Mps2, "specific force z, body FRD"),
    ];
    const ATT: &[(&str, Unit, &str)] =
        &[("roll", Unit::Rad, "roll"), ("pitch", Unit::Rad, "pitch")];
    const GPI: &[(&str, Unit, &str)] = &[
        ("alt", Unit::Mm, "EKF altitude MSL"),
        ("relative_alt", Unit::Mm, "EKF altitude above home"),
        ("lat", Unit::One, "latitude (0 = no position yet)"),
        ("lon", Unit::One, "longitude (0 = no position yet)"),
    ];
    const LPN: &[(&str, Unit, &str)] = &[("z", Unit::M, "EKF position, down (negated)")];
    let (kind, priority, fields) = match ty {
        "SCALED_PRESSURE" => (Kind::Baro, 0, BARO),
        "SCALED_PRESSURE2" => (Kind::Baro, 1, BARO),
        "SCALED_PRESSURE3" => (Kind::Baro, 2, BARO),
        "GPS_RAW_INT" => (Kind::Gps, 0, GPS),
        "GPS2_RAW" => (Kind::Gps, 1, GPS),
        "HIGHRES_IMU" => (Kind::Accel, 0, IMU_SI),
        "RAW_IMU" => (Kind::Accel, 0, IMU_MG),
        "SCALED_IMU" => (Kind::Accel, 1, IMU_MG),
        "SCALED_IMU2" => (Kind::Accel, 2, IMU_MG),
        "SCALED_IMU3" => (Kind::Accel, 3, IMU_MG),
        "ATTITUDE" => (Kind::Attitude, 0, ATT),
        "GLOBAL_POSITION_INT" => (Kind::Reference, 0, GPI),
        "LOCAL_POSITION_NED" => (Kind::Reference, 1, LPN),
        _ => return None,
    };
    Some(Spec {
        kind,
        priority,
        fields,
    })
}

/// Reads every supported message type of a tlog CSV: finds the types and their columns, reads
/// them in one pass, then per type selects its rows, converts its fields and time axes and
/// builds its streams.
pub(crate) fn read(ctx: &mut Ctx) -> Result<Vec<Raw>> {
    let types = types_of(ctx.table);
    ctx.report.topic = Some(types.join(", "));
    let layout = layout(ctx, &types);
    if !layout.unused.is_empty() {
        ctx.note(format!(
            "MAVLink messages not used for altitude fusion: {}",
            layout.unused.join(", ")
        ));
    }
    if layout.plans.is_empty() {
        return Ok(Vec::new());
    }
    let mut c = ctx.read(&layout.wanted)?;
    let epoch_all = layout
        .timestamp
        .and_then(|(col, s)| ctx.epoch_axis(std::mem::take(&mut c.values[s]), Some(col)));
    let mut out = Vec::new();
    for plan in layout.plans {
        let Some(sel) = Selected::of(&plan, &c) else {
            continue;
        };
        let vals = convert_fields(ctx, &plan, &c, &sel);
        let times = time_axes(ctx, &plan, &c, &sel, epoch_all.as_ref());
        let rows = Rows {
            priority: plan.spec.priority,
            lines: sel.lines,
            times,
            rows: sel.rows,
        };
        out.extend(streams(&plan.ty, plan.spec.kind, &rows, vals));
    }
    Ok(out)
}

/// The message types in order of first appearance in the header.
fn types_of(table: &Table) -> Vec<String> {
    let mut types: Vec<String> = Vec::new();
    for h in &table.headers {
        if let Some((ty, _)) = split_type(h) {
            if !types.iter().any(|t| t == ty) {
                types.push(ty.to_owned());
            }
        }
    }
    types
}

/// One supported message type's columns: its time column (header index, slot in the read,
/// unit) and each of its spec's fields (header index, slot) when the header has it.
struct Plan {
    ty: String,
    spec: Spec,
    time: Option<(usize, usize, Unit)>,
    fields: Vec<Option<(usize, usize)>>,
}

/// Every column needed, to be read in one pass (each column once, whichever types use it).
struct Layout {
    /// Header indices in read order; a column's slot is its position here.
    wanted: Vec<usize>,
    /// `timestamp`: header index and slot.
    timestamp: Option<(usize, usize)>,
    /// The supported types, in header order.
    plans: Vec<Plan>,
    /// The types without a [`Spec`].
    unused: Vec<String>,
}

/// Finds the `timestamp` column and each type's time and field columns.
fn layout(ctx: &Ctx, types: &[String]) -> Layout {
    let mut wanted: Vec<usize> = Vec::new();
    let mut slot_of: BTreeMap<usize, usize> = BTreeMap::new();
    let mut want = |c: usize| -> usize {
        *slot_of.entry(c).or_insert_with(|| {
            wanted.push(c);
            wanted.len() - 1
        })
    };
    let timestamp = ctx.col("timestamp").map(|c| (c, want(c)));
    let mut plans = Vec::new();
    let mut unused = Vec::new();
    for ty in types {
        let Some(spec) = spec(ty) else {
            unused.push(ty.clone());
            continue;
        };
        let time = [("time_boot_ms", Unit::Ms), ("time_usec", Unit::Us)]
            .into_iter()
            .find_map(|(f, u)| ctx.col(&format!("{ty}.{f}")).map(|c| (c, want(c), u)));
        let fields = spec
            .fields
            .iter()
            .map(|(f, _, _)| ctx.col(&format!("{ty}.{f}")).map(|c| (c, want(c))))
            .collect();
        plans.push(Plan {
            ty: ty.clone(),
            spec,
            time,
            fields,
        });
    }
    Layout {
        wanted,
        timestamp,
        plans,
        unused,
    }
}

/// The rows of one message type: those where any of its cells is non-empty.
struct Selected {
    keep: Vec<bool>,
    /// How many rows are kept.
    rows: usize,
    /// Their line numbers.
    lines: Vec<u64>,
}

impl Selected {
    /// The rows of `plan`'s type in the columns read, `None` when it has none.
    fn of(plan: &Plan, c: &Columns) -> Option<Selected> {
        let mut keep = vec![false; c.rows()];
        let slots = plan
            .fields
            .iter()
            .flatten()
            .map(|f| f.1)
            .chain(plan.time.iter().map(|t| t.1));
        for s in slots {
            for (k, v) in keep.iter_mut().zip(&c.values[s]) {
                *k |= !v.is_nan();
            }
        }
        let rows = keep.iter().filter(|&&k| k).count();
        if rows == 0 {
            return None;
        }
        let lines: Vec<u64> = c
            .lines
            .iter()
            .zip(&keep)
            .filter(|(_, &k)| k)
            .map(|(l, _)| *l)
            .collect();
        Some(Selected { keep, rows, lines })
    }

    /// A column's values on the selected rows.
    fn pick(&self, v: &[f64]) -> Vec<f64> {
        v.iter()
            .zip(&self.keep)
            .filter(|(_, &k)| k)
            .map(|(x, _)| *x)
            .collect()
    }
}

/// The type's fields on its rows in spec order, converted to SI units (and recorded); NaNs for
/// a field the header does not have.
fn convert_fields(ctx: &mut Ctx, plan: &Plan, c: &Columns, sel: &Selected) -> Vec<Vec<f64>> {
    let ty = &plan.ty;
    let mut vals: Vec<Vec<f64>> = Vec::new();
    for (k, f) in plan.fields.iter().enumerate() {
        let (_, unit, used_as) = plan.spec.fields[k];
        let v = match f {
            Some((col, s)) => {
                let mut v = sel.pick(&c.values[*s]);
                let (unit, source) = field_unit(ctx, ty, unit, &v);
                ctx.convert(&mut v, *col, &format!("{ty} {used_as}"), unit, source);
                v
            }
            None => nan(sel.rows),
        };
        vals.push(v);
    }
    vals
}

/// The unit to read a field's raw values `v` in: MAVLink's `unit`, except that a pressure in
/// hPa whose median fits another pressure unit better is read in that one (with a note).
fn field_unit(ctx: &mut Ctx, ty: &str, unit: Unit, v: &[f64]) -> (Unit, UnitSource) {
    if unit == Unit::HPa {
        let typical = median(v).unwrap_or(f64::NAN);
        if let Some(g) = guess_pressure_unit(typical).filter(|&g| g != unit) {
            ctx.note(format!(
                "{ty}.press_abs median {typical:.1} is not hPa as MAVLink defines it: read as {g}"
            ));
            return (g, UnitSource::Magnitude);
        }
    }
    (unit, UnitSource::Format)
}

/// The type's time axes (s) on its rows: its own `time_boot_ms` / `time_usec` (0 = not set,
/// noted; a `time_usec` median above 10¹⁵ µs is Unix time), then the file's `timestamp`.
fn time_axes(
    ctx: &mut Ctx,
    plan: &Plan,
    c: &Columns,
    sel: &Selected,
    epoch_all: Option<&TimeAxis>,
) -> Vec<TimeAxis> {
    let mut times: Vec<TimeAxis> = Vec::new();
    if let Some((col, s, unit)) = plan.time {
        let mut t = sel.pick(&c.values[s]);
        let not_set = t.iter().filter(|&&x| x == 0.0).count();
        for x in t.iter_mut() {
            if *x == 0.0 {
                *x = f64::NAN;
            }
        }
        if not_set > 0 {
            ctx.note(format!("{}: {not_set} rows with time 0 (not set)", plan.ty));
        }
        let epoch_us = unit == Unit::Us && median(&t).is_some_and(|m| m > 1.0e15);
        let clock = if epoch_us {
            Clock::UnixEpoch
        } else {
            Clock::Boot
        };
        times.push(ctx.time_column(t, col, clock, unit, UnitSource::ColumnName));
    }
    if let Some(e) = epoch_all {
        times.push(TimeAxis {
            clock: e.clock.clone(),
            column: e.column.clone(),
            t: sel.pick(&e.t),
        });
    }
    times
}

/// What every stream of one type shares: its priority, its rows' line numbers and time axes,
/// and the row count.
struct Rows {
    priority: u8,
    lines: Vec<u64>,
    times: Vec<TimeAxis>,
    rows: usize,
}

impl Rows {
    /// A stream named `name` of `fields` on these rows, at the type's priority.
    fn raw(&self, name: &str, fields: Fields) -> Raw {
        let mut r = Raw::new(name, self.lines.clone(), fields).priority(self.priority);
        r.times = self.times.clone();
        r
    }

    /// The converted fields in spec order, to be taken one after the other.
    fn fields(&self, vals: Vec<Vec<f64>>) -> Vals {
        Vals {
            it: vals.into_iter(),
            rows: self.rows,
        }
    }
}

/// Converted fields taken in spec order.
struct Vals {
    it: std::vec::IntoIter<Vec<f64>>,
    rows: usize,
}

impl Vals {
    /// The next field's values, NaNs past the last.
    fn next(&mut self) -> Vec<f64> {
        self.it.next().unwrap_or_else(|| nan(self.rows))
    }
}

/// The streams of one type from its converted fields, by kind.
fn streams(ty: &str, kind: Kind, r: &Rows, vals: Vec<Vec<f64>>) -> Vec<Raw> {
    let mut v = r.fields(vals);
    match kind {
        Kind::Baro => {
            let (pressure, temp_c) = (v.next(), v.next());
            let fields = Fields::Baro {
                pressure,
                alt: nan(r.rows),
                temp_c,
            };
            vec![r.raw(ty, fields)]
        }
        Kind::Gps => vec![gps(ty, r, v)],
        Kind::Accel => {
            let (x, y, z) = (v.next(), v.next(), v.next());
            let axes = AccelAxes::Xyz;
            vec![r.raw(ty, Fields::Accel { x, y, z, axes })]
        }
        Kind::Attitude => {
            let (roll, pitch) = (v.next(), v.next());
            vec![r.raw(ty, Fields::Attitude { roll, pitch })]
        }
        _ if ty == "GLOBAL_POSITION_INT" => global_position(r, v),
        _ => {
            let up = v.next().iter().map(|z| -z).collect();
            vec![r
                .raw("LOCAL_POSITION_NED.z", Fields::Reference { alt: up })
                .priority(r.priority + 1)
                .frame(AltFrame::Relative, "EKF origin (−z)")]
        }
    }
}

/// `GPS_RAW_INT` / `GPS2_RAW`: the altitude (m MSL), the vertical accuracy (m; 0 = unknown
/// becomes NaN) and whether `fix_type` ≥ 3.
fn gps(ty: &str, r: &Rows, mut v: Vals) -> Raw {
    let alt = v.next();
    let vacc: Vec<f64> = v
        .next()
        .into_iter()
        .map(|v| if v > 0.0 { v } else { f64::NAN })
        .collect();
    let fix = v.it.next().map_or_else(
        || vec![1.0; r.rows],
        |f| f.iter().map(|&x| f64::from(u8::from(x >= 3.0))).collect(),
    );
    let fields = Fields::Gps {
        alt,
        vacc,
        fix_ok: fix,
    };
    r.raw(ty, fields).frame(AltFrame::Msl, "mean sea level")
}

/// `GLOBAL_POSITION_INT`: the references `alt` (m MSL; rows with `lat` = `lon` = 0 marked)
/// and `relative_alt` (m above home).
fn global_position(r: &Rows, mut v: Vals) -> Vec<Raw> {
    let (alt, rel, lat, lon) = (v.next(), v.next(), v.next(), v.next());
    let no_pos: Vec<bool> = lat
        .iter()
        .zip(&lon)
        .map(|(a, b)| *a == 0.0 && *b == 0.0)
        .collect();
    vec![
        r.raw("GLOBAL_POSITION_INT.alt", Fields::Reference { alt })
            .frame(AltFrame::Msl, "mean sea level")
            .mark(&no_pos, "lat = lon = 0: no global position yet"),
        r.raw(
            "GLOBAL_POSITION_INT.relative_alt",
            Fields::Reference { alt: rel },
        )
        .priority(r.priority + 1)
        .frame(AltFrame::Relative, "home"),
    ]
}

#[cfg(test)]
mod tests {
    use super::super::{read_logs, ColumnMap, InputFile};
    use super::*;

    #[test]
    fn type_columns() {
        assert_eq!(
            split_type("SCALED_PRESSURE.press_abs"),
            Some(("SCALED_PRESSURE", "press_abs"))
        );
        assert_eq!(split_type("mavlink_gps_raw_int_t.lat"), None);
        assert_eq!(split_type("timestamp"), None);
    }

    #[test]
    fn sparse_table_units_and_unset_times() {
        let csv = b"timestamp,SCALED_PRESSURE.time_boot_ms,SCALED_PRESSURE.press_abs,SCALED_PRESSURE.temperature,GPS_RAW_INT.time_usec,GPS_RAW_INT.fix_type,GPS_RAW_INT.alt,RAW_IMU.time_usec,RAW_IMU.xacc,RAW_IMU.yacc,RAW_IMU.zacc\n\
            1537227848.9,13041,1010.25,3575,,,,,,,\n\
            1537227849.0,,,,0,0,0,,,,\n\
            1537227849.1,,,,,,,13041307,13,1,-991\n\
            1537227849.9,14041,1010.20,3579,,,,,,,\n\
            1537227850.0,,,,14000000,3,85560,,,,\n";
        let log = read_logs(
            &[InputFile {
                name: "m.csv",
                bytes: csv,
            }],
            &ColumnMap::new(),
        )
        .unwrap();
        assert_eq!(log.clock, Clock::Boot);
        let b = &log.baro[0];
        assert_eq!(b.samples.len(), 2);
        assert!((b.samples[0].pressure_pa.unwrap() - 101_025.0).abs() < 1e-6);
        assert!((b.samples[0].temp_c.unwrap() - 35.75).abs() < 1e-9);
        // GPS: the row with time_usec = 0 is dropped; the fixed one is kept in m.
        let g = &log.gps[0];
        assert_eq!(g.samples.len(), 1);
        assert!((g.samples[0].alt - 85.56).abs() < 1e-9 && g.samples[0].fix_ok);
        let a = &log.accel[0];
        assert!((a.samples[0].body[2] + 0.991 * 9.806_65).abs() < 1e-9);
        assert_eq!(log.time_origin, 13.041);
        assert!(log
            .warnings
            .iter()
            .any(|w| w.contains("GPS_RAW_INT") && w.contains("no valid time")));
    }
}
