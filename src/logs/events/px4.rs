//! PX4 `vehicle_status` (`nav_state`, `arming_state`), `vehicle_land_detected`,
//! `distance_sensor`, `camera_capture` and the logged strings of a ULog
//! (the table `logged_messages_0`: `timestamp`, `log_level`, `message`), `timestamp` in µs since
//! boot.

use super::ardupilot::{photo, range_checks};
use super::*;

/// The topics read here.
pub(crate) const TOPICS: [&str; 5] = [
    "vehicle_status",
    "vehicle_land_detected",
    "distance_sensor",
    "camera_capture",
    "logged_messages",
];

/// The instance of a `<log>_<topic>_<n>` table (0 without one).
fn instance(name: &str) -> u32 {
    let stem = name.strip_suffix(".csv").unwrap_or(name);
    stem.rsplit_once('_')
        .and_then(|(_, n)| n.parse().ok())
        .unwrap_or(0)
}

pub(crate) fn read(ctx: &mut Ctx, topic: &str) -> Result<Vec<EventRaw>> {
    let name = format!("{topic}_{}", instance(ctx.table.name));
    let (fields, text): (&[&str], _) = match topic {
        "vehicle_status" => (&["timestamp", "nav_state", "arming_state"], None),
        "vehicle_land_detected" => (
            &["timestamp", "landed", "maybe_landed", "ground_contact"],
            None,
        ),
        "distance_sensor" => (
            &[
                "timestamp",
                "current_distance",
                "min_distance",
                "max_distance",
                "signal_quality",
                "orientation",
            ],
            None,
        ),
        "camera_capture" => (
            &["timestamp", "seq", "lat", "lon", "alt", "ground_distance"],
            None,
        ),
        _ => (&["timestamp", "log_level"], Some("message")),
    };
    let c = Cols::read(ctx, fields, text, topic)?;
    if !c.has("timestamp") || (text.is_none() && !c.has(fields[1])) {
        let missing = if c.has("timestamp") {
            fields[1]
        } else {
            "timestamp"
        };
        return Err(Error::input(
            ctx.table.name,
            Some(1),
            Some(missing),
            format!("PX4 topic `{topic}` needs this column, which the header does not have"),
        ));
    }
    let times: Vec<TimeAxis> = boot_axis(ctx, &c, "timestamp", Unit::Us)
        .into_iter()
        .collect();
    let lines = c.lines.clone();
    let n = c.rows();
    let raw = |items| EventRaw {
        name: name.clone(),
        times: times.clone(),
        lines: lines.clone(),
        items,
    };
    if topic == "vehicle_land_detected" {
        return Ok(vec![land_detected(ctx, &c, raw(Items::States(Vec::new())))]);
    }
    let mut out = Vec::new();
    if topic == "vehicle_status" && c.has("arming_state") {
        // ARMING_STATE_STANDBY 1, _ARMED 2, _STANDBY_ERROR 3 (1.14: DISARMED 1, ARMED 2); init,
        // shutdown and in-air-restore say neither, and are left out.
        let states: Vec<Option<VehicleState>> = c
            .get("arming_state")
            .iter()
            .map(|&v| match code(v, 255) {
                Some(2) => Some(VehicleState::Armed),
                Some(1 | 3) => Some(VehicleState::Disarmed),
                _ => None,
            })
            .collect();
        let keep: Vec<bool> = states.iter().map(Option::is_some).collect();
        // The rows left out hold a placeholder until `retain` drops them.
        let mut r = raw(Items::States(
            states
                .iter()
                .map(|s| s.unwrap_or(VehicleState::Disarmed))
                .collect(),
        ));
        r.name = "vehicle_status".into();
        out.push(r.retain(&keep));
    }
    out.push(match topic {
        "vehicle_status" => {
            let nav: Vec<Option<u32>> = c.get("nav_state").iter().map(|&v| code(v, 255)).collect();
            let bad: Vec<Option<&'static str>> = nav
                .iter()
                .map(|v| v.is_none().then_some("no nav_state in 0–255"))
                .collect();
            let numbers: Vec<u32> = nav.iter().map(|v| v.unwrap_or(0)).collect();
            let names = numbers
                .iter()
                .map(|&k| {
                    Some(modes::px4_nav_state(k).map_or_else(|| modes::unnamed(k), str::to_owned))
                })
                .collect();
            let mut r = raw(Items::Modes { numbers, names });
            r.name = "vehicle_status".into();
            drop_rows(ctx, r, &bad)
        }
        "distance_sensor" => {
            let (d, lo, hi, q, o) = (
                c.get("current_distance"),
                c.get("min_distance"),
                c.get("max_distance"),
                c.get("signal_quality"),
                c.get("orientation"),
            );
            let r = raw(Items::Ranges(
                (0..n)
                    // Quality −1: unknown.
                    .map(|i| distance_sensor_row(d[i], (lo[i], hi[i]), q[i], (0.0, 100.0), o[i]))
                    .collect(),
            ));
            let bad = range_checks(&r);
            drop_rows(ctx, r, &bad)
        }
        "camera_capture" => {
            let (seq, lat, lon, alt, agl) = (
                c.get("seq"),
                c.get("lat"),
                c.get("lon"),
                c.get("alt"),
                c.get("ground_distance"),
            );
            raw(Items::Photos(
                (0..n)
                    .map(|i| photo(seq[i], lat[i], lon[i], alt[i], f64::NAN, f64::NAN, agl[i]))
                    .collect(),
            ))
        }
        _ => {
            let levels = c
                .get("log_level")
                .iter()
                .map(|&l| code(l, 7).map(|l| l as u8))
                .collect();
            let mut r = raw(Items::Messages {
                levels,
                text: c.text.clone(),
            });
            r.name = "logged_messages".into();
            r
        }
    });
    Ok(out)
}

/// `vehicle_land_detected`: per row the land detector's state, the strongest flag set
/// (`landed`, then `maybe_landed`, then `ground_contact`; none: in the air). A row whose flags
/// are not 0 or 1 is dropped and counted.
fn land_detected(ctx: &mut Ctx, c: &Cols, mut r: EventRaw) -> EventRaw {
    let flag = |name: &str| -> Vec<Option<bool>> {
        c.get(name)
            .iter()
            .map(|&v| code(v, 1).map(|v| v == 1))
            .collect()
    };
    let (landed, maybe, contact) = (flag("landed"), flag("maybe_landed"), flag("ground_contact"));
    let mut bad = Vec::with_capacity(landed.len());
    let mut states = Vec::with_capacity(landed.len());
    for i in 0..landed.len() {
        // `maybe_landed` and `ground_contact` are absent before PX4 1.7: false then.
        let opt = |v: &[Option<bool>], name: &str| if c.has(name) { v[i] } else { Some(false) };
        let state = match (
            landed[i],
            opt(&maybe, "maybe_landed"),
            opt(&contact, "ground_contact"),
        ) {
            (Some(true), Some(_), Some(_)) => Some(VehicleState::Landed),
            (Some(false), Some(true), Some(_)) => Some(VehicleState::MaybeLanded),
            (Some(false), Some(false), Some(true)) => Some(VehicleState::GroundContact),
            (Some(false), Some(false), Some(false)) => Some(VehicleState::InAir),
            _ => None,
        };
        bad.push(state.is_none().then_some("land detector flags not 0 or 1"));
        states.push(state.unwrap_or(VehicleState::InAir));
    }
    r.name = "vehicle_land_detected".into();
    r.items = Items::States(states);
    drop_rows(ctx, r, &bad)
}
