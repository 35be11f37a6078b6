//! ArduPilot DataFlash logs exported by `mavlogdump.py --format csv --types TYPE LOG.bin`.
//!
//! One file per message type. The columns are `timestamp` (Unix s, which pymavlink derives from
//! GPS time), `TimeUS` (µs since boot), then the fields with their bare names. The type comes from
//! the file name (`…_BARO.csv`) or, failing that, from the field names. Newer firmware logs
//! several instances in one type with an instance column (`I`, or `C` for the EKF core); those
//! become one stream each, named `BARO[0]`, `BARO[1]`.
//!
//! | type | stream | fields (units) |
//! |---|---|---|
//! | `BARO`, `BAR2`, `BAR3` | baro | `Press` Pa, `Alt` m **relative to the ground calibration at boot**, `Temp` °C |
//! | `GPS`, `GPS2` | GPS | `Alt` m MSL, `Status` (≥ 3 = 3D fix) |
//! | `GPA`, `GPA2` | GPS accuracy | `VAcc` m, joined to `GPS`/`GPS2` by nearest time (≤ 0.1 s) |
//! | `IMU`, `IMU2`, `IMU3` | accel | `AccX`, `AccY`, `AccZ` m/s² body FRD |
//! | `ATT` | attitude (preferred) | `Roll`, `Pitch` **degrees** |
//! | `NKF1`, `XKF1` | attitude (second choice), reference | `Roll`, `Pitch` degrees; `PD` m **down** from the EKF origin, negated |
//! | `AHR2` | attitude (third choice) | `Roll`, `Pitch` degrees (backup DCM) |
//! | `POS` | reference | `Alt` m MSL |
//! | `CTUN` | reference | `Alt` m above home |
//!
//! Other types are recognised and reported as not used.

use super::table::Table;
use super::toolkit::Picked;
use super::{AccelAxes, AltFrame, Clock, Ctx, Fields, Raw, TimeAxis, Unit, UnitSource};
use crate::error::{Error, Result};

/// The message types with streams, and the rest this reader knows by signature.
const KNOWN: [&str; 18] = [
    "BARO", "BAR2", "BAR3", "GPS", "GPS2", "GPA", "GPA2", "IMU", "IMU2", "IMU3", "ATT", "NKF1",
    "XKF1", "AHR2", "POS", "CTUN", "MODE", "RCOU",
];

/// `Some(type)` when the table has a `TimeUS` column: the type from the file name's last
/// `_`-separated part, else from the fields.
pub(crate) fn recognise(t: &Table) -> Option<String> {
    t.find("TimeUS")?;
    let base = t.name.rsplit(['/', '\\']).next().unwrap_or(t.name);
    let stem = base.rsplit_once('.').map_or(base, |(s, _)| s);
    let last = stem.rsplit('_').next().unwrap_or(stem);
    let from_name = last.to_ascii_uppercase();
    let plausible = !last.is_empty()
        && last.len() <= 4
        && last
            .bytes()
            .all(|b| b.is_ascii_uppercase() || b.is_ascii_digit());
    if KNOWN.contains(&from_name.as_str()) || plausible {
        return Some(from_name);
    }
    let has = |c: &str| t.find(c).is_some();
    let ty = if has("Press") && has("Alt") {
        "BARO"
    } else if has("Status") && has("NSats") && has("Alt") {
        "GPS"
    } else if has("VAcc") {
        "GPA"
    } else if has("AccZ") {
        "IMU"
    } else if has("PD") && has("VD") {
        "NKF1"
    } else if has("DAlt") && has("BAlt") {
        "CTUN"
    } else if has("DesRoll") {
        "ATT"
    } else if has("Roll") && has("Alt") && has("Lat") {
        "AHR2"
    } else if has("Alt") && has("Lat") && has("Lng") {
        "POS"
    } else {
        "unknown"
    };
    Some(ty.to_owned())
}

fn need(ctx: &Ctx, ty: &str, column: &str) -> Result<()> {
    match ctx.col(column) {
        Some(_) => Ok(()),
        None => Err(Error::input(
            ctx.table.name,
            Some(1),
            Some(column),
            format!("ArduPilot message `{ty}` needs this column, which the header does not have"),
        )),
    }
}

/// `1` for `BAR2`/`GPS2`/`IMU2`, `2` for `BAR3`/`IMU3`, else `0`.
fn numbered(ty: &str) -> u8 {
    match ty.as_bytes().last() {
        Some(b'2') => 1,
        Some(b'3') => 2,
        _ => 0,
    }
}

/// The fields a message type's streams are made of (after `TimeUS`, `timestamp`, `I`, `C`),
/// `None` for a type with nothing used here.
fn fields_of(ty: &str) -> Option<&'static [&'static str]> {
    Some(match ty {
        "BARO" | "BAR2" | "BAR3" => &["Press", "Alt", "Temp"],
        "GPS" | "GPS2" => &["Alt", "Status"],
        "GPA" | "GPA2" => &["VAcc"],
        "IMU" | "IMU2" | "IMU3" => &["AccX", "AccY", "AccZ"],
        "ATT" | "AHR2" => &["Roll", "Pitch"],
        "NKF1" | "XKF1" => &["Roll", "Pitch", "PD"],
        "POS" | "CTUN" => &["Alt"],
        _ => return None,
    })
}

/// The time axes every stream of a message gets: `TimeUS` (µs since boot, 0 = not set) and,
/// when present and plausible, the Unix `timestamp` (s).
struct Times {
    boot: TimeAxis,
    epoch: Option<TimeAxis>,
}

impl Times {
    /// The `TimeUS` and `timestamp` columns (picked first and second) as time axes.
    fn read(ctx: &mut Ctx, p: &mut Picked) -> Times {
        let epoch_values = p.take(1);
        let epoch = ctx.epoch_axis(epoch_values, p.idx[1]);
        let mut boot = p.take(0);
        for t in boot.iter_mut() {
            if *t == 0.0 {
                *t = f64::NAN;
            }
        }
        let boot = ctx.time_column(
            boot,
            p.idx[0].unwrap_or(0),
            Clock::Boot,
            Unit::Us,
            UnitSource::ColumnName,
        );
        Times { boot, epoch }
    }

    /// `raw` with the boot axis and, if there is one, the Unix axis.
    fn on(&self, raw: Raw) -> Raw {
        let raw = raw.time(self.boot.clone());
        match &self.epoch {
            Some(e) => raw.time(e.clone()),
            None => raw,
        }
    }
}

/// What a message family's reader gets: the type, the picked columns (`TimeUS`, `timestamp`,
/// `I`, `C`, then the type's fields from slot 4), the rows' line numbers and the time axes.
struct Msg<'m> {
    ty: &'m str,
    p: Picked,
    lines: Vec<u64>,
    times: Times,
}

impl Msg<'_> {
    /// The field in slot `k`, converted from the unit the format gives to `unit` and recorded
    /// as used for `used_as`.
    fn field(&mut self, ctx: &mut Ctx, k: usize, used_as: &str, unit: Unit) -> Vec<f64> {
        ctx.take(&mut self.p, k, used_as, unit, UnitSource::Format)
    }

    /// The message's last (or only) stream: `fields` named `name`, on its rows and time axes.
    fn stream(self, name: impl Into<String>, fields: Fields) -> Raw {
        self.times.on(Raw::new(name, self.lines, fields))
    }
}

/// Reads one ArduPilot message type: its fields, time axes and instance column, then the
/// message family's own reader; several instances become one stream each.
pub(crate) fn read(ctx: &mut Ctx, ty: &str) -> Result<Vec<Raw>> {
    ctx.report.topic = Some(ty.to_owned());
    let Some(fields) = fields_of(ty) else {
        ctx.note(format!(
            "ArduPilot message `{ty}` has nothing used for altitude fusion"
        ));
        return Ok(Vec::new());
    };
    for f in fields {
        if !(ty.starts_with("BAR") && *f != "Press" && ctx.col(f).is_none()) {
            need(ctx, ty, f)?;
        }
    }
    let mut names = vec!["TimeUS", "timestamp", "I", "C"];
    names.extend_from_slice(fields);
    let mut p = ctx.pick(&names)?;
    let lines = p.lines();
    let instance = if p.has(2) {
        p.get(2).to_vec()
    } else {
        p.get(3).to_vec()
    };
    if let Some(c) = p.idx[2].or(p.idx[3]) {
        ctx.record(c, "instance (one stream per value)");
    }
    let times = Times::read(ctx, &mut p);
    let m = Msg {
        ty,
        p,
        lines,
        times,
    };
    let mut out = match ty {
        "BARO" | "BAR2" | "BAR3" => vec![read_baro(ctx, m)],
        "GPS" | "GPS2" => vec![read_gps(ctx, m)],
        "GPA" | "GPA2" => vec![read_gpa(ctx, m)],
        "IMU" | "IMU2" | "IMU3" => vec![read_imu(ctx, m)],
        "ATT" | "AHR2" | "NKF1" | "XKF1" => read_attitude(ctx, m),
        "POS" => vec![read_pos(ctx, m)],
        _ => vec![read_ctun(ctx, m)],
    };
    if instance.iter().any(|v| v.is_finite()) {
        out = out
            .into_iter()
            .flat_map(|r| r.split_instances(&instance))
            .collect();
    }
    Ok(out)
}

/// `BARO`, `BAR2`, `BAR3`: pressure (Pa), altitude (m above the boot calibration) and
/// temperature (°C) as one baro stream.
fn read_baro(ctx: &mut Ctx, mut m: Msg) -> Raw {
    let pressure = m.field(ctx, 4, "baro pressure", Unit::Pa);
    let alt = m.field(ctx, 5, "baro altitude above the boot calibration", Unit::M);
    let temp_c = m.field(ctx, 6, "baro temperature", Unit::DegC);
    let ty = m.ty;
    let fields = Fields::Baro {
        pressure,
        alt,
        temp_c,
    };
    m.stream(ty, fields)
        .priority(numbered(ty))
        .frame(AltFrame::Relative, "ground calibration at boot")
}

/// `GPS`, `GPS2`: the altitude (m MSL) and whether `Status` ≥ 3 as one GPS stream, its vertical
/// accuracy left for `GPA` to join.
fn read_gps(ctx: &mut Ctx, mut m: Msg) -> Raw {
    let n = m.p.rows();
    let alt = m.field(ctx, 4, "GPS altitude MSL", Unit::M);
    let status = m.p.take(5);
    if let Some(c) = m.p.idx[5] {
        ctx.record(c, "GPS fix status (≥ 3 = 3D fix)");
    }
    let fix = status
        .iter()
        .map(|&s| f64::from(u8::from(s >= 3.0)))
        .collect();
    let fields = Fields::Gps {
        alt,
        vacc: super::nan(n),
        fix_ok: fix,
    };
    let ty = m.ty;
    m.stream(ty, fields)
        .priority(numbered(ty))
        .frame(AltFrame::Msl, "mean sea level")
}

/// `GPA`, `GPA2`: the vertical accuracy (m), to be joined to `GPS` / `GPS2`.
fn read_gpa(ctx: &mut Ctx, mut m: Msg) -> Raw {
    let vacc = m.field(ctx, 4, "GPS vertical accuracy", Unit::M);
    let ty = m.ty;
    let mut raw = m.stream(ty, Fields::GpsVacc { vacc });
    raw.join = Some(if ty == "GPA2" { "GPS2" } else { "GPS" }.to_owned());
    raw
}

/// `IMU`, `IMU2`, `IMU3`: the specific force (m/s², body FRD) as one accel stream.
fn read_imu(ctx: &mut Ctx, mut m: Msg) -> Raw {
    let mut axis = |k| m.field(ctx, k, "specific force, body FRD", Unit::Mps2);
    let (x, y, z) = (axis(4), axis(5), axis(6));
    let fields = Fields::Accel {
        x,
        y,
        z,
        axes: AccelAxes::Xyz,
    };
    let ty = m.ty;
    m.stream(ty, fields).priority(numbered(ty))
}

/// The attitude sources `ATT` (preferred), `NKF1`/`XKF1`, `AHR2`: roll and pitch (degrees,
/// converted to rad); the EKF types also give the reference `−PD` (m above the EKF origin).
fn read_attitude(ctx: &mut Ctx, mut m: Msg) -> Vec<Raw> {
    let roll = m.field(ctx, 4, "roll", Unit::Deg);
    let pitch = m.field(ctx, 5, "pitch", Unit::Deg);
    let ty = m.ty;
    let prio = match ty {
        "ATT" => 0,
        "NKF1" | "XKF1" => 1,
        _ => 2,
    };
    let attitude = Fields::Attitude { roll, pitch };
    if !ty.ends_with("KF1") {
        return vec![m.stream(ty, attitude).priority(prio)];
    }
    let mut out = vec![m
        .times
        .on(Raw::new(ty, m.lines.clone(), attitude))
        .priority(prio)];
    let pd = m.field(ctx, 6, "EKF position, down (negated)", Unit::M);
    let up = pd.iter().map(|d| -d).collect();
    out.push(
        m.stream(format!("{ty}.PD"), Fields::Reference { alt: up })
            .frame(AltFrame::Relative, "EKF origin (−PD)"),
    );
    out
}

/// `POS`: the EKF altitude (m MSL) as a reference stream.
fn read_pos(ctx: &mut Ctx, mut m: Msg) -> Raw {
    let alt = m.field(ctx, 4, "EKF altitude MSL", Unit::M);
    m.stream("POS.Alt", Fields::Reference { alt })
        .priority(1)
        .frame(AltFrame::Msl, "mean sea level")
}

/// `CTUN`: the EKF altitude above home (m) as a reference stream.
fn read_ctun(ctx: &mut Ctx, mut m: Msg) -> Raw {
    let alt = m.field(ctx, 4, "EKF altitude above home", Unit::M);
    m.stream("CTUN.Alt", Fields::Reference { alt })
        .priority(2)
        .frame(AltFrame::Relative, "home")
}

#[cfg(test)]
mod tests {
    use super::super::{read_logs, ColumnMap, InputFile};

    #[test]
    fn instance_column_splits_streams_and_degrees_become_radians() {
        let baro = b"timestamp,TimeUS,I,Alt,Press,Temp\n\
            1.0,1000000,0,0.5,101000,30\n1.0,1000000,1,0.7,100990,31\n\
            1.1,1100000,0,0.6,100999,30\n1.1,1100000,1,0.8,100989,31\n";
        let att = b"timestamp,TimeUS,Roll,Pitch,Yaw\n1.0,1000000,90,-45,0\n";
        let log = read_logs(
            &[
                InputFile {
                    name: "a_BARO.csv",
                    bytes: baro,
                },
                InputFile {
                    name: "a_ATT.csv",
                    bytes: att,
                },
            ],
            &ColumnMap::new(),
        )
        .unwrap();
        let names: Vec<&str> = log.baro.iter().map(|b| b.name.as_str()).collect();
        assert_eq!(names, ["BARO[0]", "BARO[1]"]);
        assert_eq!(log.baro[1].samples.len(), 2);
        assert_eq!(log.baro[1].samples[0].pressure_pa, Some(100_990.0));
        let a = log.attitude.unwrap();
        assert!((a.samples[0].roll - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!((a.samples[0].pitch + std::f64::consts::FRAC_PI_4).abs() < 1e-12);
    }

    #[test]
    fn missing_field_is_an_error_naming_it() {
        let gps = b"timestamp,TimeUS,Status,Lat\n1.0,1000000,3,1.0\n";
        let e = read_logs(
            &[InputFile {
                name: "a_GPS.csv",
                bytes: gps,
            }],
            &ColumnMap::new(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("a_GPS.csv") && e.contains("`Alt`"), "{e}");
    }
}
