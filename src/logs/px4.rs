//! PX4 ULog topics exported by pyulog's `ulog2csv` (`<log>_<topic>_<instance>.csv`).
//!
//! The first column is `timestamp` in µs since boot; where a topic has `timestamp_sample` (the
//! time the sensor was sampled), that is used instead, except on rows where it is not set (0, as
//! PX4 1.14's `vehicle_gps_position` logs it) or implausible: those take `timestamp`, noted. A
//! time of 0 otherwise means "not set" and drops the row. The topic comes from the file name; a file renamed beyond recognition is still known by
//! its columns (`baro_pressure_pa`, `accelerometer_m_s2[2]`, `q[0]`, `ref_alt`, …).
//!
//! | topic | stream | columns (units) |
//! |---|---|---|
//! | `vehicle_air_data` | baro | `baro_pressure_pa` Pa, `baro_alt_meter` m standard-atmosphere altitude, `baro_temp_celcius` °C |
//! | `sensor_baro` | baro | `pressure` **hPa in PX4 ≤ 1.12, Pa later: decided by magnitude** and reported, `temperature` °C |
//! | `vehicle_gps_position`, `sensor_gps` | GPS | `alt` mm MSL (or `altitude_msl_m` m), `epv` m, `fix_type` (≥ 3 = fix) |
//! | `sensor_combined` | accel | `accelerometer_m_s2[0..2]` m/s² FRD at `timestamp + accelerometer_timestamp_relative` |
//! | `sensor_accel` | accel | `x`, `y`, `z` m/s² |
//! | `vehicle_attitude` | attitude | quaternion `q[0..3]` (w, x, y, z), body FRD → NED |
//! | `vehicle_local_position` | reference | `−z + ref_alt` m MSL when the origin is global (`z_global`, or `ref_alt` ≠ 0), else `−z` m above the EKF origin; rows with `z_valid = 0` dropped. `dist_bottom` m: the EKF's height above ground, a second reference (frame `Ground`), rows with `dist_bottom_valid = 0` dropped; `ref_alt`, when one value on every row, kept as the origin's altitude ([`super::Datum::origin_msl`]) |
//! | `vehicle_global_position` | reference | `alt` m MSL |
//!
//! Other topics (`airspeed`, `vehicle_land_detected`, `vehicle_imu`, …) are recognised and
//! reported as not used; `vehicle_status`, `distance_sensor` and `camera_capture` are read by
//! `logs::events`.

use super::table::Table;
use super::units::{guess_pressure_unit, median};
use super::{nan, AccelAxes, AltFrame, Clock, Ctx, Fields, Raw, TimeAxis, Unit, UnitSource};
use crate::error::{Error, Result};

/// Topics this reader turns into streams.
pub(crate) const USED: [&str; 9] = [
    "vehicle_air_data",
    "sensor_baro",
    "vehicle_gps_position",
    "sensor_gps",
    "sensor_combined",
    "sensor_accel",
    "vehicle_attitude",
    "vehicle_local_position",
    "vehicle_global_position",
];

/// Every column the topic readers below read from the topics that carry most of a log's
/// values (`sensor_combined` at up to 400 Hz, the 40 fields of `vehicle_local_position`, the 25
/// of `vehicle_gps_position`, `vehicle_air_data` and `vehicle_attitude` at 50 Hz). A binary
/// ULog (`binary::ulog`) keeps only these as values, which makes reading it about twice as fast
/// and its tables less than half as large; the topics' other fields keep their header (for
/// recognition, and the report), after the kept ones, and read as empty. Every other topic
/// keeps every field. A reader that starts to read another column of these topics adds it
/// here; `binary::ulog`'s test `kept_columns_are_those_the_readers_use` reads the real ULogs
/// both ways.
pub(crate) const COLUMNS: [(&str, &[&str]); 5] = [
    (
        "vehicle_air_data",
        &[
            "timestamp",
            "timestamp_sample",
            "baro_pressure_pa",
            "baro_alt_meter",
            "baro_temp_celcius",
            "baro_temp_celsius",
        ],
    ),
    (
        "vehicle_gps_position",
        &[
            "timestamp",
            "timestamp_sample",
            "alt",
            "altitude_msl_m",
            "epv",
            "fix_type",
        ],
    ),
    (
        "sensor_combined",
        &[
            "timestamp",
            "accelerometer_timestamp_relative",
            "accelerometer_m_s2[0]",
            "accelerometer_m_s2[1]",
            "accelerometer_m_s2[2]",
        ],
    ),
    (
        "vehicle_attitude",
        &[
            "timestamp",
            "timestamp_sample",
            "q[0]",
            "q[1]",
            "q[2]",
            "q[3]",
        ],
    ),
    (
        "vehicle_local_position",
        &[
            "timestamp",
            "timestamp_sample",
            "z",
            "ref_alt",
            "z_valid",
            "z_global",
            "dist_bottom",
            "dist_bottom_valid",
        ],
    ),
];

/// Topics recognised as PX4 but without anything used here.
const UNUSED: [&str; 22] = [
    // read by `logs::events` (`logged_messages` is a binary ULog's logged strings)
    "camera_capture",
    "logged_messages",
    "airspeed",
    "airspeed_validated",
    "vehicle_land_detected",
    "vehicle_status",
    "vehicle_imu",
    "vehicle_imu_status",
    "vehicle_angular_velocity",
    "vehicle_acceleration",
    "vehicle_magnetometer",
    "sensor_gyro",
    "sensor_mag",
    "battery_status",
    "estimator_status",
    "estimator_innovations",
    "actuator_outputs",
    "actuator_controls_0",
    "input_rc",
    "vehicle_local_position_setpoint",
    "vehicle_attitude_setpoint",
    "distance_sensor",
];

/// `(topic, instance)` from a `ulog2csv` file name, when it names a known topic.
fn topic_from_name(name: &str) -> Option<(String, u32)> {
    let base = name.rsplit(['/', '\\']).next().unwrap_or(name);
    let stem = base
        .strip_suffix(".csv")
        .or_else(|| base.strip_suffix(".CSV"))
        .unwrap_or(base);
    let (rest, instance) = match stem.rsplit_once('_') {
        Some((r, n)) if !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()) => {
            (r, n.parse().unwrap_or(0))
        }
        _ => (stem, 0),
    };
    USED.iter()
        .chain(UNUSED.iter())
        .filter(|t| rest == **t || rest.ends_with(&format!("_{t}")))
        .max_by_key(|t| t.len())
        .map(|t| ((*t).to_owned(), instance))
}

/// The topic from the columns alone.
fn topic_from_header(t: &Table) -> Option<&'static str> {
    let has = |c: &str| t.find(c).is_some();
    if has("baro_pressure_pa") {
        Some("vehicle_air_data")
    } else if has("accelerometer_m_s2[2]") {
        Some("sensor_combined")
    } else if has("q[0]") && has("q[3]") {
        Some("vehicle_attitude")
    } else if has("ref_alt") && has("z") {
        Some("vehicle_local_position")
    } else if has("fix_type") && (has("alt") || has("altitude_msl_m")) && has("lat") {
        Some("vehicle_gps_position")
    } else if has("pressure") && has("temperature") && has("device_id") {
        Some("sensor_baro")
    } else {
        None
    }
}

/// `Some(topic)` when the file is a `ulog2csv` export: `timestamp` first, and a known topic in
/// the name or a known column signature.
pub(crate) fn recognise(t: &Table) -> Option<String> {
    if t.headers.first().map(String::as_str) != Some("timestamp") {
        return None;
    }
    topic_from_name(t.name)
        .map(|(topic, _)| topic)
        .or_else(|| topic_from_header(t).map(str::to_owned))
}

/// Roll and pitch (rad) from a unit quaternion (w, x, y, z) rotating body FRD to NED.
pub(crate) fn roll_pitch(q: [f64; 4]) -> (f64, f64) {
    let [w, x, y, z] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    (roll, pitch)
}

fn need(ctx: &Ctx, topic: &str, column: &str) -> Result<usize> {
    ctx.col(column).ok_or_else(|| {
        Error::input(
            ctx.table.name,
            Some(1),
            Some(column),
            format!("PX4 topic `{topic}` needs this column, which the header does not have"),
        )
    })
}

/// Reads one PX4 topic: the sample time column, then the topic family's own reader.
pub(crate) fn read(ctx: &mut Ctx, topic: &str) -> Result<Vec<Raw>> {
    ctx.report.topic = Some(topic.to_owned());
    let instance = topic_from_name(ctx.table.name).map_or(0, |(_, i)| i);
    if !USED.contains(&topic) {
        ctx.note(format!(
            "PX4 topic `{topic}` has nothing used for altitude fusion"
        ));
        return Ok(Vec::new());
    }
    // The time column: the sample time where the topic has it, with the publication time
    // beside it for the rows whose sample time is not set.
    let (tcol, fallback) = match ctx.col("timestamp_sample") {
        Some(c) => (c, ctx.col("timestamp").filter(|&p| p != c)),
        None => (need(ctx, topic, "timestamp")?, None),
    };
    let src = Source {
        topic,
        name: format!("{topic}_{instance}"),
        inst: u8::try_from(instance).unwrap_or(9),
        tcol,
        fallback,
    };
    let raw = match topic {
        "vehicle_air_data" | "sensor_baro" => read_baro(ctx, src)?,
        "vehicle_gps_position" | "sensor_gps" => read_gps(ctx, src)?,
        "sensor_combined" | "sensor_accel" => read_accel(ctx, src)?,
        "vehicle_attitude" => read_attitude(ctx, src)?,
        "vehicle_local_position" => {
            let (raw, agl) = read_local_position(ctx, src)?;
            return Ok(std::iter::once(raw).chain(agl).collect());
        }
        _ => read_global_position(ctx, src)?,
    };
    Ok(vec![raw])
}

/// The file a topic reader works on: its topic, the stream name `<topic>_<instance>`, the
/// instance as a priority, and the header index of its time column (and of `timestamp`, when the
/// time column is `timestamp_sample`).
struct Source<'s> {
    topic: &'s str,
    name: String,
    inst: u8,
    tcol: usize,
    fallback: Option<usize>,
}

impl Source<'_> {
    /// The stream priority: the instance for the `primary` topic of a family, 10 + the instance
    /// for the other.
    fn priority(&self, primary: &str) -> u8 {
        if self.topic == primary {
            self.inst
        } else {
            self.inst.saturating_add(10)
        }
    }

    /// The columns to read, the time column first (slot 0), then `timestamp` when the time
    /// column is `timestamp_sample` (slot 1).
    fn wanted(&self) -> Wanted {
        Wanted(std::iter::once(self.tcol).chain(self.fallback).collect())
    }
}

/// The header indices of the columns to read in one pass; a column's slot in the values read
/// is its position here.
struct Wanted(Vec<usize>);

impl Wanted {
    /// Adds a column and returns its slot.
    fn add(&mut self, col: usize) -> usize {
        self.0.push(col);
        self.0.len() - 1
    }
}

/// `vehicle_air_data` and `sensor_baro`: pressure (Pa), the standard-atmosphere altitude (m,
/// `vehicle_air_data` only) and the temperature (°C) as one baro stream.
fn read_baro(ctx: &mut Ctx, src: Source) -> Result<Raw> {
    let topic = src.topic;
    let (pc, a, temp) = if topic == "vehicle_air_data" {
        (
            need(ctx, topic, "baro_pressure_pa")?,
            ctx.col("baro_alt_meter"),
            ctx.col("baro_temp_celcius")
                .or_else(|| ctx.col("baro_temp_celsius")),
        )
    } else {
        (need(ctx, topic, "pressure")?, None, ctx.col("temperature"))
    };
    let mut w = src.wanted();
    let (sp, sa, st) = (w.add(pc), a.map(|c| w.add(c)), temp.map(|c| w.add(c)));
    let mut c = ctx.read(&w.0)?;
    let t = time(ctx, &mut c.values, &src);
    let n = c.rows();
    let mut pressure = std::mem::take(&mut c.values[sp]);
    let (unit, source) = if topic == "vehicle_air_data" {
        (Unit::Pa, UnitSource::ColumnName)
    } else {
        sensor_baro_unit(ctx, &pressure)
    };
    ctx.convert(&mut pressure, pc, "baro pressure", unit, source);
    let mut alt = sa.map_or_else(|| nan(n), |s| std::mem::take(&mut c.values[s]));
    if let Some(ac) = a {
        ctx.convert(
            &mut alt,
            ac,
            "baro altitude (standard atmosphere)",
            Unit::M,
            UnitSource::ColumnName,
        );
    }
    let mut tc = st.map_or_else(|| nan(n), |s| std::mem::take(&mut c.values[s]));
    if let Some(tcc) = temp {
        ctx.convert(
            &mut tc,
            tcc,
            "baro temperature",
            Unit::DegC,
            UnitSource::Format,
        );
    }
    let prio = src.priority("vehicle_air_data");
    let fields = Fields::Baro {
        pressure,
        alt,
        temp_c: tc,
    };
    Ok(Raw::new(src.name, c.lines, fields)
        .time(t)
        .priority(prio)
        .frame(
            AltFrame::StandardAtmosphere,
            "standard atmosphere (1013.25 hPa at 0 m)",
        ))
}

/// The unit of `sensor_baro`'s `pressure` (hPa up to PX4 1.12, Pa later), decided from the
/// median of the raw values and noted; Pa when the median fits neither.
fn sensor_baro_unit(ctx: &mut Ctx, pressure: &[f64]) -> (Unit, UnitSource) {
    let typical = median(pressure).unwrap_or(f64::NAN);
    match guess_pressure_unit(typical) {
        Some(u) => {
            ctx.note(format!(
                "sensor_baro `pressure` read as {u} (median {typical:.2}; PX4 up to 1.12 logs hPa, later Pa)"
            ));
            (u, UnitSource::Magnitude)
        }
        None => {
            ctx.note(format!(
                "sensor_baro `pressure` median {typical} is neither Pa nor hPa; read as Pa"
            ));
            (Unit::Pa, UnitSource::Default)
        }
    }
}

/// `vehicle_gps_position` and `sensor_gps`: the altitude (m MSL, from mm `alt` or m
/// `altitude_msl_m`), `epv` (m) and whether `fix_type` ≥ 3 as one GPS stream.
fn read_gps(ctx: &mut Ctx, src: Source) -> Result<Raw> {
    let (acol, unit) = match ctx.col("altitude_msl_m") {
        Some(c) => (c, Unit::M),
        None => (need(ctx, src.topic, "alt")?, Unit::Mm),
    };
    let mut w = src.wanted();
    let sa = w.add(acol);
    let epv = ctx.col("epv").map(|c| w.add(c));
    let fixc = ctx.col("fix_type");
    let sf = fixc.map(|c| w.add(c));
    let mut c = ctx.read(&w.0)?;
    let t = time(ctx, &mut c.values, &src);
    let n = c.rows();
    let mut alt = std::mem::take(&mut c.values[sa]);
    ctx.convert(&mut alt, acol, "GPS altitude MSL", unit, UnitSource::Format);
    let mut vacc = epv.map_or_else(|| nan(n), |s| std::mem::take(&mut c.values[s]));
    if let Some(ec) = ctx.col("epv") {
        ctx.convert(
            &mut vacc,
            ec,
            "GPS vertical accuracy",
            Unit::M,
            UnitSource::Format,
        );
    }
    let fix: Vec<f64> = match sf {
        Some(s) => c.values[s]
            .iter()
            .map(|&f| f64::from(u8::from(f >= 3.0)))
            .collect(),
        None => vec![1.0; n],
    };
    if let Some(fc) = fixc {
        ctx.record(fc, "GPS fix type (≥ 3 = fix)");
    }
    let prio = src.priority("vehicle_gps_position");
    let fields = Fields::Gps {
        alt,
        vacc,
        fix_ok: fix,
    };
    Ok(Raw::new(src.name, c.lines, fields)
        .time(t)
        .priority(prio)
        .frame(AltFrame::Msl, "mean sea level"))
}

/// `sensor_combined` and `sensor_accel`: the specific force (m/s², body FRD) as one accel
/// stream; `sensor_combined` at its accelerometer's own time (`timestamp +
/// accelerometer_timestamp_relative`).
fn read_accel(ctx: &mut Ctx, src: Source) -> Result<Raw> {
    let topic = src.topic;
    let names: [&str; 3] = if topic == "sensor_combined" {
        [
            "accelerometer_m_s2[0]",
            "accelerometer_m_s2[1]",
            "accelerometer_m_s2[2]",
        ]
    } else {
        ["x", "y", "z"]
    };
    let mut idx = [0; 3];
    for (k, nm) in names.iter().enumerate() {
        idx[k] = need(ctx, topic, nm)?;
    }
    let mut w = src.wanted();
    let s: Vec<usize> = idx.iter().map(|&i| w.add(i)).collect();
    let rel = ctx.col("accelerometer_timestamp_relative");
    let srel = rel.map(|c| w.add(c));
    let mut c = ctx.read(&w.0)?;
    if let (Some(sr), Some(_)) = (srel, rel) {
        // The accelerometer's own time: timestamp + relative offset (µs);
        // INT32_MAX marks an invalid offset.
        let relv = std::mem::take(&mut c.values[sr]);
        for (t, r) in c.values[0].iter_mut().zip(relv) {
            *t = if r == f64::from(i32::MAX) {
                f64::NAN
            } else {
                *t + r
            };
        }
        ctx.note("accelerometer time = timestamp + accelerometer_timestamp_relative");
    }
    let t = time(ctx, &mut c.values, &src);
    let mut axis = |k: usize| {
        let mut col = std::mem::take(&mut c.values[s[k]]);
        ctx.convert(
            &mut col,
            idx[k],
            "specific force, body FRD",
            Unit::Mps2,
            UnitSource::ColumnName,
        );
        col
    };
    let fields = Fields::Accel {
        x: axis(0),
        y: axis(1),
        z: axis(2),
        axes: AccelAxes::Xyz,
    };
    let prio = src.priority("sensor_combined");
    Ok(Raw::new(src.name, c.lines, fields).time(t).priority(prio))
}

/// `vehicle_attitude`: roll and pitch (rad) from the quaternion `q[0..3]`; a row whose
/// quaternion is not within 0.1 of unit norm has none.
fn read_attitude(ctx: &mut Ctx, src: Source) -> Result<Raw> {
    let mut idx = [0; 4];
    for (k, i) in idx.iter_mut().enumerate() {
        *i = need(ctx, src.topic, &format!("q[{k}]"))?;
    }
    let mut w = src.wanted();
    let s: Vec<usize> = idx.iter().map(|&i| w.add(i)).collect();
    let mut c = ctx.read(&w.0)?;
    let t = time(ctx, &mut c.values, &src);
    let n = c.rows();
    let (mut roll, mut pitch) = (nan(n), nan(n));
    for i in 0..n {
        let q = [
            c.values[s[0]][i],
            c.values[s[1]][i],
            c.values[s[2]][i],
            c.values[s[3]][i],
        ];
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm.is_finite() && (norm - 1.0).abs() < 0.1 {
            let (r, p) = roll_pitch(q.map(|x| x / norm));
            roll[i] = r;
            pitch[i] = p;
        }
    }
    for &i in &idx {
        ctx.record(i, "attitude quaternion (w, x, y, z)");
    }
    Ok(Raw::new(src.name, c.lines, Fields::Attitude { roll, pitch }).time(t))
}

/// `vehicle_local_position`: the reference altitude `−z + ref_alt` (m MSL) when every row's
/// origin is global, else `−z` (m above the EKF origin); rows with `z_valid = 0` marked. Beside
/// it, where the topic has `dist_bottom`, the EKF's own height above ground as a reference
/// stream of frame [`AltFrame::Ground`] (rows with `dist_bottom_valid = 0` marked).
fn read_local_position(ctx: &mut Ctx, src: Source) -> Result<(Raw, Option<Raw>)> {
    let zc = need(ctx, src.topic, "z")?;
    let mut w = src.wanted();
    let sz = w.add(zc);
    let sref = ctx.col("ref_alt").map(|c| w.add(c));
    let svalid = ctx.col("z_valid").map(|c| w.add(c));
    let sglobal = ctx.col("z_global").map(|c| w.add(c));
    let dist = ctx.col("dist_bottom");
    let sdist = dist.map(|c| w.add(c));
    let sdist_valid = ctx.col("dist_bottom_valid").map(|c| w.add(c));
    let mut c = ctx.read(&w.0)?;
    let t = time(ctx, &mut c.values, &src);
    let agl = match (sdist, dist) {
        (Some(s), Some(dc)) => {
            let mut d = std::mem::take(&mut c.values[s]);
            ctx.convert(
                &mut d,
                dc,
                "EKF height above ground",
                Unit::M,
                UnitSource::Format,
            );
            let invalid: Vec<bool> = match sdist_valid {
                Some(i) => c.values[i].iter().map(|&v| v != 1.0).collect(),
                None => Vec::new(),
            };
            Some(
                Raw::new(
                    format!("{}.dist_bottom", src.name),
                    c.lines.clone(),
                    Fields::Reference { alt: d },
                )
                .time(t.clone())
                .frame(AltFrame::Ground, "the ground under the vehicle")
                .mark(&invalid, "dist_bottom_valid = 0"),
            )
        }
        _ => None,
    };
    let n = c.rows();
    let mut z = std::mem::take(&mut c.values[sz]);
    ctx.convert(
        &mut z,
        zc,
        "EKF position, down",
        Unit::M,
        UnitSource::Format,
    );
    let ref_alt = sref.map_or_else(|| vec![0.0; n], |s| std::mem::take(&mut c.values[s]));
    let global: Vec<bool> = match sglobal {
        Some(s) => c.values[s].iter().map(|&g| g == 1.0).collect(),
        None => ref_alt.iter().map(|&r| r != 0.0 && r.is_finite()).collect(),
    };
    let all_global = global.iter().all(|&g| g);
    let invalid: Vec<bool> = match svalid {
        Some(i) => c.values[i].iter().map(|&v| v == 0.0).collect(),
        None => Vec::new(),
    };
    let (alt, frame, datum): (Vec<f64>, _, _) = if all_global {
        if let Some(rc) = ctx.col("ref_alt") {
            ctx.convert(
                &mut [],
                rc,
                "EKF origin altitude MSL",
                Unit::M,
                UnitSource::Format,
            );
        }
        (
            z.iter().zip(&ref_alt).map(|(z, r)| -z + r).collect(),
            AltFrame::Msl,
            "mean sea level (−z + ref_alt)",
        )
    } else {
        ctx.note("the EKF origin has no global altitude (ref_alt / z_global): the reference is −z above the EKF origin");
        (
            z.iter().map(|z| -z).collect(),
            AltFrame::Relative,
            "EKF origin (−z)",
        )
    };
    // The origin's altitude, when one value holds on every row (an origin reset changes it).
    let origin = ref_alt
        .first()
        .copied()
        .filter(|&r| all_global && r.is_finite() && ref_alt.iter().all(|&x| x == r));
    let mut raw = Raw::new(src.name, c.lines, Fields::Reference { alt })
        .time(t)
        .frame(frame, datum)
        .mark(&invalid, "z_valid = 0");
    raw.origin_msl = origin;
    Ok((raw, agl))
}

/// `vehicle_global_position`: the EKF's `alt` (m MSL) as a reference stream.
fn read_global_position(ctx: &mut Ctx, src: Source) -> Result<Raw> {
    let ac = need(ctx, src.topic, "alt")?;
    let mut w = src.wanted();
    let sa = w.add(ac);
    let mut c = ctx.read(&w.0)?;
    let t = time(ctx, &mut c.values, &src);
    let mut alt = std::mem::take(&mut c.values[sa]);
    ctx.convert(
        &mut alt,
        ac,
        "EKF altitude MSL",
        Unit::M,
        UnitSource::Format,
    );
    Ok(Raw::new(src.name, c.lines, Fields::Reference { alt })
        .time(t)
        .priority(1)
        .frame(AltFrame::Msl, "mean sea level"))
}

/// The longest a PX4 driver holds a sample before publishing it (µs): a GPS receiver reports
/// its fix within about 0.2 s, and nothing PX4 logs is older than this at publication.
const MAX_SAMPLE_AGE_US: f64 = 1.0e6;

/// The µs-since-boot time column as seconds; 0 (not set) becomes NaN. Where the time column is
/// `timestamp_sample`, a row whose sample time is not set (0, as PX4 1.14's
/// `vehicle_gps_position` logs it) or implausible (after its publication `timestamp`, or more
/// than [`MAX_SAMPLE_AGE_US`] before it) takes the publication time instead, and the count is
/// noted.
fn time(ctx: &mut Ctx, values: &mut [Vec<f64>], src: &Source) -> TimeAxis {
    let mut v = std::mem::take(&mut values[0]);
    if src.fallback.is_some() {
        let published = &values[1];
        let mut replaced = 0usize;
        for (x, &p) in v.iter_mut().zip(published) {
            let plausible = *x > 0.0 && *x <= p && p - *x <= MAX_SAMPLE_AGE_US;
            if !plausible && p.is_finite() && p > 0.0 {
                *x = p;
                replaced += 1;
            }
        }
        if replaced > 0 {
            ctx.note(format!(
                "PX4 topic `{}`: {replaced} of {} rows have no plausible `timestamp_sample` (0, after `timestamp`, or over {:.0} s before it); their `timestamp` is used",
                src.topic,
                v.len(),
                MAX_SAMPLE_AGE_US / 1e6
            ));
        }
    }
    for x in v.iter_mut() {
        if *x == 0.0 {
            *x = f64::NAN;
        }
    }
    ctx.time_column(v, src.tcol, Clock::Boot, Unit::Us, UnitSource::Format)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn topic_and_instance_from_file_names() {
        assert_eq!(
            topic_from_name("log_376_2018-11-1-10-18-58_vehicle_air_data_0.csv"),
            Some(("vehicle_air_data".into(), 0))
        );
        assert_eq!(
            topic_from_name("dir/sample_log_small_sensor_baro_1.csv"),
            Some(("sensor_baro".into(), 1))
        );
        // The longest known topic wins (vehicle_local_position_setpoint vs vehicle_local_position).
        assert_eq!(
            topic_from_name("x_vehicle_local_position_setpoint_0.csv"),
            Some(("vehicle_local_position_setpoint".into(), 0))
        );
        assert_eq!(topic_from_name("flight_1.csv"), None);
    }

    #[test]
    fn quaternion_to_roll_pitch() {
        let (r, p) = roll_pitch([1.0, 0.0, 0.0, 0.0]);
        assert_eq!((r, p), (0.0, 0.0));
        // 30° roll about x.
        let a = 30f64.to_radians() / 2.0;
        let (r, p) = roll_pitch([a.cos(), a.sin(), 0.0, 0.0]);
        assert_relative_eq!(r, 30f64.to_radians(), epsilon = 1e-12);
        assert_relative_eq!(p, 0.0, epsilon = 1e-12);
        // 10° pitch about y.
        let b = 10f64.to_radians() / 2.0;
        let (r, p) = roll_pitch([b.cos(), 0.0, b.sin(), 0.0]);
        assert_relative_eq!(r, 0.0, epsilon = 1e-12);
        assert_relative_eq!(p, 10f64.to_radians(), epsilon = 1e-12);
    }

    /// PX4 1.14 `vehicle_gps_position` (the `sensor_gps` layout, `timestamp_sample` second) as
    /// some 1.14 builds log it: `timestamp_sample = 0` on every row. The rows are the first five
    /// fixes of `tests/data/px4_cubeorange_vtol_ground_pyulog` (times, mm altitudes as m, epv)
    /// in that layout; the last row has a plausible sample time 150 ms before publication.
    #[test]
    fn gps_without_sample_time_uses_the_publication_time() {
        let csv = "timestamp,timestamp_sample,device_id,latitude_deg,longitude_deg,altitude_msl_m,altitude_ellipsoid_m,s_variance_m_s,c_variance_rad,fix_type,eph,epv\n\
            20471648,0,11010053,63.4170622,10.4082151,66.814,106.766,0.651,0.70382655,3,3.2600002,6.984\n\
            20658637,0,11010053,63.4170612,10.4082146,66.692,106.643,0.625,0.70385075,3,3.226,6.9030004\n\
            20861638,0,11010053,63.4170601,10.4082149,66.538,106.490,0.6,0.7038,3,3.193,6.8190002\n\
            21055662,0,11010053,63.4170594,10.4082152,66.351,106.302,0.6,0.7038,3,3.1610003,6.7400002\n\
            21260638,21110638,11010053,63.4170587,10.4082152,66.205,106.157,0.6,0.7038,3,3.131,6.6610003\n";
        let name = "log_vehicle_gps_position_0.csv";
        let files = [crate::logs::InputFile {
            name,
            bytes: csv.as_bytes(),
        }];
        let log = crate::logs::read_logs(&files, &crate::logs::ColumnMap::new()).unwrap();
        let g = &log.gps[0].samples;
        assert_eq!(g.len(), 5, "every fix kept: {}", log.report());
        let published = [20.471648, 20.658637, 20.861638, 21.055662];
        for (s, p) in g.iter().zip(published) {
            assert_relative_eq!(s.t + log.time_origin, p, epsilon = 1e-9);
        }
        assert_relative_eq!(g[4].t + log.time_origin, 21.110638, epsilon = 1e-9);
        assert_relative_eq!(g[0].alt, 66.814, epsilon = 1e-9);
        assert_relative_eq!(g[4].vacc.unwrap(), 6.6610003, epsilon = 1e-9);
        assert!(log
            .report()
            .contains("4 of 5 rows have no plausible `timestamp_sample`"));
    }
}
