//! ArduPilot `MODE`, `MSG`, `CAM`, `TRIG`, `RFND`, `EV` and `ARM` (DataFlash, or
//! `mavlogdump --format csv`).
//!
//! Numbers as pymavlink gives them: `Lat`/`Lng` in degrees (÷ 1e7 of the logged integer),
//! `RFND.Dist` in m (the `C` format, cm ÷ 100 — FMTU `m`), altitudes in m.

use super::*;

/// The message types read here.
pub(crate) const TYPES: [&str; 7] = ["MODE", "MSG", "CAM", "TRIG", "RFND", "EV", "ARM"];

/// The time axes of an ArduPilot table: `TimeUS` since boot, and mavlogdump's Unix
/// `timestamp` when it has one.
fn times(ctx: &mut Ctx, c: &Cols) -> Vec<TimeAxis> {
    let mut out = Vec::new();
    if let Some(a) = boot_axis(ctx, c, "TimeUS", Unit::Us) {
        out.push(a);
    }
    if let Some(a) = epoch_axis(ctx, c) {
        out.push(a);
    }
    out
}

pub(crate) fn read(ctx: &mut Ctx, ty: &str) -> Result<Vec<EventRaw>> {
    if ctx.col("TimeUS").is_none() {
        return Err(Error::input(
            ctx.table.name,
            Some(1),
            Some("TimeUS"),
            format!("ArduPilot message `{ty}` needs this column, which the header does not have"),
        ));
    }
    match ty {
        "MODE" => read_mode(ctx),
        "MSG" => read_msg(ctx),
        "CAM" | "TRIG" => read_cam(ctx, ty),
        "EV" | "ARM" => read_states(ctx, ty),
        _ => read_rfnd(ctx),
    }
}

/// `MODE`: `Mode` (or `ModeNum`), named later by the vehicle type.
fn read_mode(ctx: &mut Ctx) -> Result<Vec<EventRaw>> {
    let c = Cols::read(
        ctx,
        &["TimeUS", "timestamp", "Mode", "ModeNum"],
        None,
        "flight mode",
    )?;
    let times = times(ctx, &c);
    let mode = if c.has("Mode") {
        c.get("Mode")
    } else {
        c.get("ModeNum")
    };
    let numbers: Vec<Option<u32>> = mode.iter().map(|&m| code(m, 255)).collect();
    let bad: Vec<Option<&'static str>> = numbers
        .iter()
        .map(|n| n.is_none().then_some("no mode number in 0–255"))
        .collect();
    let n = numbers.len();
    let raw = EventRaw {
        name: "MODE".into(),
        times,
        lines: c.lines.clone(),
        items: Items::Modes {
            numbers: numbers.iter().map(|n| n.unwrap_or(0)).collect(),
            names: vec![None; n],
        },
    };
    Ok(vec![drop_rows(ctx, raw, &bad)])
}

/// The `EV` (`LogEvent`) ids that are a state of the vehicle: 10 ARMED, 11 DISARMED, 17
/// LAND_COMPLETE_MAYBE, 18 LAND_COMPLETE, 28 NOT_LANDED (`AP_Logger/LogStructure.h`). The
/// other events (modes, fences, EKF resets) are not states and are not kept.
fn event_state(id: u32) -> Option<VehicleState> {
    Some(match id {
        10 => VehicleState::Armed,
        11 => VehicleState::Disarmed,
        17 => VehicleState::MaybeLanded,
        18 => VehicleState::Landed,
        28 => VehicleState::InAir,
        _ => return None,
    })
}

/// `EV` (`Id`) and `ARM` (`ArmState` 1 armed, 0 disarmed, ArduPilot 4.0 and later): the
/// vehicle's arming and land-detector states.
fn read_states(ctx: &mut Ctx, ty: &str) -> Result<Vec<EventRaw>> {
    let col = if ty == "EV" { "Id" } else { "ArmState" };
    let c = Cols::read(ctx, &["TimeUS", "timestamp", col], None, "vehicle state")?;
    if !c.has(col) {
        return Err(Error::input(
            ctx.table.name,
            Some(1),
            Some(col),
            format!("ArduPilot message `{ty}` needs this column, which the header does not have"),
        ));
    }
    let times = times(ctx, &c);
    let states: Vec<Option<VehicleState>> = c
        .get(col)
        .iter()
        .map(|&v| match (ty, code(v, 255)) {
            ("EV", Some(id)) => event_state(id),
            (_, Some(1)) => Some(VehicleState::Armed),
            (_, Some(0)) => Some(VehicleState::Disarmed),
            _ => None,
        })
        .collect();
    let keep: Vec<bool> = states.iter().map(Option::is_some).collect();
    // The rows left out (other events) hold a placeholder until `retain` drops them.
    let raw = EventRaw {
        name: ty.to_owned(),
        times,
        lines: c.lines.clone(),
        items: Items::States(
            states
                .iter()
                .map(|s| s.unwrap_or(VehicleState::Disarmed))
                .collect(),
        ),
    };
    Ok(vec![raw.retain(&keep)])
}

/// `MSG`: the text (ArduPilot logs no severity with it).
fn read_msg(ctx: &mut Ctx) -> Result<Vec<EventRaw>> {
    let c = Cols::read(ctx, &["TimeUS", "timestamp"], Some("Message"), "message")?;
    let times = times(ctx, &c);
    let n = c.rows();
    Ok(vec![EventRaw {
        name: "MSG".into(),
        times,
        lines: c.lines.clone(),
        items: Items::Messages {
            levels: vec![None; n],
            text: c.text,
        },
    }])
}

/// `CAM`, `TRIG`: the position and altitudes logged with each photo; `Img` (newer firmware)
/// as the image index. Several cameras (`I`) become `CAM[0]`, `CAM[1]`.
fn read_cam(ctx: &mut Ctx, ty: &str) -> Result<Vec<EventRaw>> {
    let c = Cols::read(
        ctx,
        &[
            "TimeUS",
            "timestamp",
            "I",
            "Img",
            "Lat",
            "Lng",
            "Alt",
            "RelAlt",
            "GPSAlt",
        ],
        None,
        "camera trigger",
    )?;
    let times = times(ctx, &c);
    let (img, lat, lng, alt, rel, galt) = (
        c.get("Img"),
        c.get("Lat"),
        c.get("Lng"),
        c.get("Alt"),
        c.get("RelAlt"),
        c.get("GPSAlt"),
    );
    let photos: Vec<PhotoSample> = (0..c.rows())
        .map(|i| photo(img[i], lat[i], lng[i], alt[i], rel[i], galt[i], f64::NAN))
        .collect();
    let raw = EventRaw {
        name: ty.to_owned(),
        times,
        lines: c.lines.clone(),
        items: Items::Photos(photos),
    };
    Ok(split(raw, &c.get("I")))
}

/// A photo from its logged values (NaN: not logged); implausible values are left out.
pub(crate) fn photo(
    img: f64,
    lat: f64,
    lon: f64,
    alt: f64,
    rel: f64,
    gps_alt: f64,
    agl: f64,
) -> PhotoSample {
    let alt_range = super::super::toolkit::GPS_ALT_RANGE_M;
    // 0, 0 is "no position yet", not a point in the Gulf of Guinea.
    let no_fix = lat == 0.0 && lon == 0.0;
    PhotoSample {
        t: f64::NAN,
        image: code(img, u32::MAX),
        lat: within(lat, LAT).filter(|_| !no_fix),
        lon: within(lon, LON).filter(|_| !no_fix),
        alt_msl: within(alt, alt_range),
        rel_alt: within(rel, REL_ALT_M),
        gps_alt: within(gps_alt, alt_range),
        agl: within(agl, RANGE_M),
    }
}

/// One raw per instance value (`NAME[i]`), or the raw itself for one instance or none.
pub(crate) fn split(raw: EventRaw, instance: &[f64]) -> Vec<EventRaw> {
    let mut ids: Vec<u32> = instance.iter().filter_map(|&v| code(v, 15)).collect();
    ids.sort_unstable();
    ids.dedup();
    if ids.len() <= 1 {
        return vec![raw];
    }
    ids.iter()
        .map(|&id| {
            let keep: Vec<bool> = instance.iter().map(|&v| code(v, 15) == Some(id)).collect();
            let mut r = raw.clone().retain(&keep);
            r.name = format!("{}[{id}]", raw.name);
            r
        })
        .collect()
}

/// `RFND`: per instance (`Instance` or `I`, with `Dist`, `Stat`, `Orient`), or the two
/// sensors of 3.x logs (`Dist1`, `Orient1`, `Dist2`, `Orient2`; the second only when it
/// reports anything).
fn read_rfnd(ctx: &mut Ctx) -> Result<Vec<EventRaw>> {
    let c = Cols::read(
        ctx,
        &[
            "TimeUS",
            "timestamp",
            "Instance",
            "I",
            "Dist",
            "Stat",
            "Orient",
            "Dist1",
            "Orient1",
            "Dist2",
            "Orient2",
        ],
        None,
        "rangefinder",
    )?;
    let times = times(ctx, &c);
    let n = c.rows();
    let lines = c.lines.clone();
    let make = |name: &str, dist: Vec<f64>, orient: Vec<f64>, stat: Vec<f64>| EventRaw {
        name: name.to_owned(),
        times: times.clone(),
        lines: lines.clone(),
        items: Items::Ranges(
            (0..n)
                .map(|i| RangeSample {
                    t: f64::NAN,
                    distance: dist[i],
                    min: None,
                    max: None,
                    quality: None,
                    orientation: code(orient[i], 255).map(|o| o as u8),
                    status: code(stat[i], 255).map(|s| s as u8),
                })
                .collect(),
        ),
    };
    let mut out = Vec::new();
    if c.has("Dist") {
        let raw = make("RFND", c.get("Dist"), c.get("Orient"), c.get("Stat"));
        let inst = if c.has("Instance") {
            c.get("Instance")
        } else {
            c.get("I")
        };
        out.extend(split(raw, &inst));
    } else if c.has("Dist1") {
        out.push(make("RFND[0]", c.get("Dist1"), c.get("Orient1"), nan(n)));
        let d2 = c.get("Dist2");
        if d2.iter().any(|&d| d.is_finite() && d != 0.0) {
            out.push(make("RFND[1]", d2, c.get("Orient2"), nan(n)));
        }
    } else {
        return Err(Error::input(
            ctx.table.name,
            Some(1),
            Some("Dist"),
            "ArduPilot message `RFND` needs `Dist` (or `Dist1`), which the header does not have",
        ));
    }
    Ok(out
        .into_iter()
        .map(|r| {
            let bad = range_checks(&r);
            drop_rows(ctx, r, &bad)
        })
        .collect())
}

/// Why each range row is not plausible, if it is not.
pub(crate) fn range_checks(r: &EventRaw) -> Vec<Option<&'static str>> {
    match &r.items {
        Items::Ranges(v) => v
            .iter()
            .map(|s| {
                within(s.distance, RANGE_M)
                    .is_none()
                    .then_some("distance outside 0–1000 m (another unit, or corrupt?)")
            })
            .collect(),
        _ => Vec::new(),
    }
}
