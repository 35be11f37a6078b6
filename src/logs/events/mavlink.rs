//! MAVLink `HEARTBEAT` (the mode, and the armed bit of `base_mode`), `STATUSTEXT`, `CAMERA_FEEDBACK`, `DISTANCE_SENSOR` and `RANGEFINDER`
//! (a `.tlog`, or `mavlogdump --format csv`), on the `timestamp` the ground station received
//! them at (and `DISTANCE_SENSOR.time_boot_ms`).
//!
//! Modes come only from the autopilot's HEARTBEAT: a vehicle MAV_TYPE, an autopilot other than
//! MAV_AUTOPILOT_INVALID (8), and, where the table says who sent it (a binary log's
//! `HEARTBEAT.srcComponent`, which a mavlogdump export does not have), component 1. Their
//! `custom_mode` is named by the autopilot: ArduPilot's numbers per MAV_TYPE, PX4's main and
//! sub mode.

use super::ardupilot::{photo, range_checks, split};
use super::*;

/// The message types read here.
const TYPES: [&str; 5] = [
    "HEARTBEAT",
    "STATUSTEXT",
    "CAMERA_FEEDBACK",
    "DISTANCE_SENSOR",
    "RANGEFINDER",
];

/// The events of a tlog table with no sensor stream in it; `None` for a table the sensor reader
/// takes (with a note when it also holds event columns, which are then not read).
pub(crate) fn read(ctx: &mut Ctx) -> Result<Option<Vec<EventRaw>>> {
    let mut types: Vec<&str> = ctx
        .table
        .headers
        .iter()
        .filter_map(|h| super::super::mavlink::type_of(h))
        .collect();
    types.dedup();
    let events: Vec<&str> = TYPES
        .iter()
        .copied()
        .filter(|t| types.contains(t))
        .collect();
    if events.is_empty() {
        return Ok(None);
    }
    if types.iter().any(|t| super::super::mavlink::uses(t)) {
        ctx.note(format!(
            "the {} columns of this multi-type table are not read: export them on their own (`mavlogdump.py --format csv --types {}`)",
            events.join(", "),
            events.join(",")
        ));
        return Ok(None);
    }
    ctx.report.topic = Some(events.join(", "));
    let mut names: Vec<String> = vec!["timestamp".into()];
    for (ty, fields) in [
        (
            "HEARTBEAT",
            &[
                "type",
                "autopilot",
                "custom_mode",
                "base_mode",
                "srcComponent",
            ][..],
        ),
        ("STATUSTEXT", &["severity"][..]),
        (
            "CAMERA_FEEDBACK",
            &["img_idx", "lat", "lng", "alt_msl", "alt_rel"][..],
        ),
        (
            "DISTANCE_SENSOR",
            &[
                "time_boot_ms",
                "current_distance",
                "min_distance",
                "max_distance",
                "signal_quality",
                "orientation",
                "id",
            ][..],
        ),
        ("RANGEFINDER", &["distance"][..]),
    ] {
        names.extend(fields.iter().map(|f| format!("{ty}.{f}")));
    }
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let text = events.contains(&"STATUSTEXT").then_some("STATUSTEXT.text");
    let c = Cols::read(ctx, &refs, text, "MAVLink event")?;
    let epoch = epoch_axis(ctx, &c);
    let Some(epoch) = epoch else {
        return Err(Error::input(
            ctx.table.name,
            Some(1),
            Some("timestamp"),
            "a MAVLink table needs mavlogdump's Unix `timestamp` column, which the header does not have (or its values are not Unix times)",
        ));
    };
    let mut out = Vec::new();
    // The rows of one type: those where its key column has a value.
    let rows_of = |key: &str| -> Vec<bool> { c.get(key).iter().map(|v| v.is_finite()).collect() };
    let base = |name: &str, keep: &[bool], items: Items, times: Vec<TimeAxis>| {
        EventRaw {
            name: name.to_owned(),
            times,
            lines: c.lines.clone(),
            items,
        }
        .retain(keep)
    };
    let n = c.rows();
    if events.contains(&"HEARTBEAT") {
        let (ty, ap, mode, comp) = (
            c.get("HEARTBEAT.type"),
            c.get("HEARTBEAT.autopilot"),
            c.get("HEARTBEAT.custom_mode"),
            c.get("HEARTBEAT.srcComponent"),
        );
        let keep: Vec<bool> = (0..n)
            .map(|i| {
                let (t, a) = (code(ty[i], 255), code(ap[i], 255));
                t.is_some_and(modes::is_vehicle_type)
                    && a.is_some_and(|a| a != 8)
                    && code(mode[i], u32::MAX).is_some()
                    && (comp[i].is_nan() || comp[i] == 1.0)
            })
            .collect();
        let numbers: Vec<u32> = mode
            .iter()
            .map(|&m| code(m, u32::MAX).unwrap_or(0))
            .collect();
        let names: Vec<Option<String>> = (0..n)
            .map(|i| {
                let number = numbers[i];
                let named = match code(ap[i], 255) {
                    Some(3) => code(ty[i], 255)
                        .and_then(Vehicle::from_mav_type)
                        .and_then(|v| modes::ardupilot(v, number))
                        .map(str::to_owned),
                    Some(12) => modes::px4_custom_mode(number),
                    _ => None,
                };
                Some(named.unwrap_or_else(|| modes::unnamed(number)))
            })
            .collect();
        out.push(base(
            "HEARTBEAT",
            &keep,
            Items::Modes { numbers, names },
            vec![epoch.clone()],
        ));
        // The same heartbeats' armed bit (MAV_MODE_FLAG_SAFETY_ARMED, 128).
        let base_mode = c.get("HEARTBEAT.base_mode");
        let armed: Vec<bool> = base_mode
            .iter()
            .map(|&b| code(b, 255).is_some_and(|b| b & 128 != 0))
            .collect();
        let keep_armed: Vec<bool> = keep
            .iter()
            .zip(&base_mode)
            .map(|(k, &b)| *k && code(b, 255).is_some())
            .collect();
        out.push(base(
            "HEARTBEAT",
            &keep_armed,
            Items::States(
                armed
                    .iter()
                    .map(|&a| {
                        if a {
                            VehicleState::Armed
                        } else {
                            VehicleState::Disarmed
                        }
                    })
                    .collect(),
            ),
            vec![epoch.clone()],
        ));
    }
    if events.contains(&"STATUSTEXT") {
        let keep = rows_of("STATUSTEXT.severity");
        let levels = c
            .get("STATUSTEXT.severity")
            .iter()
            .map(|&l| code(l, 7).map(|l| l as u8))
            .collect();
        out.push(base(
            "STATUSTEXT",
            &keep,
            Items::Messages {
                levels,
                text: c.text.clone(),
            },
            vec![epoch.clone()],
        ));
    }
    if events.contains(&"CAMERA_FEEDBACK") {
        let keep = rows_of("CAMERA_FEEDBACK.img_idx");
        let (img, lat, lng, alt, rel) = (
            c.get("CAMERA_FEEDBACK.img_idx"),
            c.get("CAMERA_FEEDBACK.lat"),
            c.get("CAMERA_FEEDBACK.lng"),
            c.get("CAMERA_FEEDBACK.alt_msl"),
            c.get("CAMERA_FEEDBACK.alt_rel"),
        );
        let photos = (0..n)
            .map(|i| {
                photo(
                    img[i],
                    lat[i] / 1e7,
                    lng[i] / 1e7,
                    alt[i],
                    rel[i],
                    f64::NAN,
                    f64::NAN,
                )
            })
            .collect();
        out.push(base(
            "CAMERA_FEEDBACK",
            &keep,
            Items::Photos(photos),
            vec![epoch.clone()],
        ));
    }
    if events.contains(&"DISTANCE_SENSOR") {
        let keep = rows_of("DISTANCE_SENSOR.current_distance");
        let cm = |k: &str| -> Vec<f64> { c.get(k).iter().map(|v| v / 100.0).collect() };
        let (d, lo, hi) = (
            cm("DISTANCE_SENSOR.current_distance"),
            cm("DISTANCE_SENSOR.min_distance"),
            cm("DISTANCE_SENSOR.max_distance"),
        );
        let (q, o) = (
            c.get("DISTANCE_SENSOR.signal_quality"),
            c.get("DISTANCE_SENSOR.orientation"),
        );
        // Quality 0: unknown, 1: invalid, 100: perfect.
        let ranges = (0..n)
            .map(|i| distance_sensor_row(d[i], (lo[i], hi[i]), q[i], (1.0, 100.0), o[i]))
            .collect();
        let mut times = vec![epoch.clone()];
        if let Some(a) = boot_axis(ctx, &c, "DISTANCE_SENSOR.time_boot_ms", Unit::Ms) {
            times.insert(0, a);
        }
        let id: Vec<f64> = {
            let all = c.get("DISTANCE_SENSOR.id");
            all.iter()
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(v, _)| *v)
                .collect()
        };
        let raw = base("DISTANCE_SENSOR", &keep, Items::Ranges(ranges), times);
        for r in split(raw, &id) {
            let bad = range_checks(&r);
            out.push(drop_rows(ctx, r, &bad));
        }
    }
    if events.contains(&"RANGEFINDER") {
        let keep = rows_of("RANGEFINDER.distance");
        let d = c.get("RANGEFINDER.distance");
        let ranges = (0..n)
            .map(|i| RangeSample {
                t: f64::NAN,
                distance: d[i],
                min: None,
                max: None,
                quality: None,
                orientation: None,
                status: None,
            })
            .collect();
        let r = base("RANGEFINDER", &keep, Items::Ranges(ranges), vec![epoch]);
        let bad = range_checks(&r);
        out.push(drop_rows(ctx, r, &bad));
    }
    Ok(Some(out))
}
