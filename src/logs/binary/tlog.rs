//! MAVLink telemetry (`.tlog`) → one table per message type, as `mavlogdump --format csv`.
//!
//! A record is an 8-byte **big-endian** time stamp (µs since 1970, when the ground station
//! received the frame) and a MAVLink frame, sized from its start byte: `FE` (MAVLink 1)
//! 8 + len bytes, `FD` (MAVLink 2) 12 + len, and 13 more when signed. The frame's CRC (with the
//! dialect's CRC_EXTRA) is checked, and the payload decoded by the `mavlink` crate's
//! `MavMessage::parse` (ardupilotmega dialect, MAVLink 2 extension fields included). On a bad
//! CRC or an unknown start byte the reader moves one byte on; MAVLink 1 and 2 may be mixed.
//!
//! Columns: `timestamp` (the stamp × 1e-6, rounded to 8 decimals as mavlogdump prints it), then
//! `TYPE.field` for the fields of the types the MAVLink reader uses, integers as logged, floats
//! widened exactly (as pymavlink does).

use super::{BinLog, MemTable, Skips, Source};
use crate::error::Result;
use mavlink::dialects::ardupilotmega::MavMessage;
use mavlink::{MavlinkVersion, Message};
use std::collections::BTreeMap;

/// The longest record: stamp, MAVLink 2 header, 255 payload bytes, CRC and signature.
const MAX_RECORD: usize = 8 + 12 + 255 + 13;

/// Whether the first bytes look like a tlog: a plausible stamp (1998–2103) and a start byte.
pub(super) fn looks_like_tlog(b: &[u8]) -> bool {
    if b.len() < 10 || !matches!(b[8], 0xFE | 0xFD) {
        return false;
    }
    let mut us = [0u8; 8];
    us.copy_from_slice(&b[..8]);
    (9.0e14..4.2e15).contains(&(u64::from_be_bytes(us) as f64))
}

/// A whole frame at the start of `b` (after the stamp): its length, version, id and payload
/// range, when the CRC checks out for a message the dialect knows.
fn frame(b: &[u8]) -> Option<(usize, MavlinkVersion, u32, std::ops::Range<usize>)> {
    let (version, header, len) = match b.first()? {
        0xFE => (MavlinkVersion::V1, 6, usize::from(*b.get(1)?)),
        0xFD => (MavlinkVersion::V2, 10, usize::from(*b.get(1)?)),
        _ => return None,
    };
    let signed = version == MavlinkVersion::V2 && b.get(2)? & 0x01 != 0;
    let total = header + len + 2 + if signed { 13 } else { 0 };
    if b.len() < total {
        return None;
    }
    let id = match version {
        MavlinkVersion::V1 => u32::from(b[5]),
        MavlinkVersion::V2 => u32::from(b[7]) | u32::from(b[8]) << 8 | u32::from(b[9]) << 16,
    };
    MavMessage::default_message_from_id(id)?;
    let crc = mavlink::calculate_crc(&b[1..header + len], MavMessage::extra_crc(id));
    let logged = u16::from_le_bytes([b[header + len], b[header + len + 1]]);
    (crc == logged).then_some((total, version, id, header..header + len))
}

/// `timestamp` as mavlogdump writes it: `"{:.8f}".format(stamp * 1.0e-6)`.
fn epoch_seconds(stamp: u64) -> f64 {
    let t = stamp as f64 * 1.0e-6;
    format!("{t:.8}").parse().unwrap_or(t)
}

/// A new row of the table of type `ty`, with its `timestamp`.
fn row<'t>(
    tables: &'t mut BTreeMap<&'static str, MemTable>,
    file: &str,
    at: u64,
    stamp: u64,
    ty: &'static str,
) -> &'t mut MemTable {
    let t = tables
        .entry(ty)
        .or_insert_with(|| MemTable::new(format!("{file}_{ty}"), ty.to_owned()));
    t.push_row(at);
    let c = t.column("timestamp");
    t.set(c, epoch_seconds(stamp));
    t
}

macro_rules! columns {
    ($t:expr, $ty:literal, $d:expr; nums: $($f:ident),*; codes: $($e:ident),*) => {{
        let t: &mut MemTable = $t;
        $( let c = t.column(concat!($ty, ".", stringify!($f))); t.set(c, $d.$f as f64); )*
        $( let c = t.column(concat!($ty, ".", stringify!($e))); t.set(c, $d.$e as u32 as f64); )*
    }};
}

pub(super) fn read(src: &mut Source) -> Result<BinLog> {
    let file = src.name.to_owned();
    let mut log = BinLog::default();
    let mut tables: BTreeMap<&'static str, MemTable> = BTreeMap::new();
    let mut skips = Skips::default();
    let cut;
    let mut versions = [0usize; 2];
    loop {
        if !src.have(8 + 8) {
            cut = src.cut();
            break;
        }
        src.have(MAX_RECORD);
        let at = src.offset();
        let b = src.peek();
        let Some((len, version, id, payload)) = frame(&b[8..]) else {
            let why = if matches!(b[8], 0xFE | 0xFD) {
                let need = if b[8] == 0xFE { 8 } else { 12 } + usize::from(b[9]);
                if b.len() < 8 + need {
                    // A frame that the file is too short for: the end, cut mid-record.
                    if src.available() < MAX_RECORD {
                        cut = src.cut();
                        break;
                    }
                }
                "a frame whose CRC does not check out"
            } else {
                "no MAVLink start byte after the time stamp"
            };
            skips.skip(at, 1, why);
            src.skip(1);
            continue;
        };
        skips.end(Some(at));
        let mut stamp = [0u8; 8];
        stamp.copy_from_slice(&b[..8]);
        let stamp = u64::from_be_bytes(stamp);
        let body = &b[8 + payload.start..8 + payload.end];
        // The sender: system and component id, after the length, (flags,) and sequence.
        let (src_system, src_component) = match version {
            MavlinkVersion::V1 => (b[8 + 3], b[8 + 4]),
            MavlinkVersion::V2 => (b[8 + 5], b[8 + 6]),
        };
        let parsed = MavMessage::parse(version, id, body);
        let total = 8 + len;
        let Ok(msg) = parsed else {
            skips.skip(at, total as u64, "a frame that does not decode");
            src.skip(total);
            continue;
        };
        versions[usize::from(version == MavlinkVersion::V2)] += 1;
        let name = msg.message_name();
        *log.counts.entry(name.to_owned()).or_default() += 1;
        match &msg {
            MavMessage::SCALED_PRESSURE(d) => {
                columns!(row(&mut tables, &file, at, stamp, "SCALED_PRESSURE"), "SCALED_PRESSURE", d;
                nums: time_boot_ms, press_abs, press_diff, temperature, temperature_press_diff; codes: )
            }
            MavMessage::SCALED_PRESSURE2(d) => {
                columns!(row(&mut tables, &file, at, stamp, "SCALED_PRESSURE2"), "SCALED_PRESSURE2", d;
                nums: time_boot_ms, press_abs, press_diff, temperature, temperature_press_diff; codes: )
            }
            MavMessage::SCALED_PRESSURE3(d) => {
                columns!(row(&mut tables, &file, at, stamp, "SCALED_PRESSURE3"), "SCALED_PRESSURE3", d;
                nums: time_boot_ms, press_abs, press_diff, temperature, temperature_press_diff; codes: )
            }
            MavMessage::GPS_RAW_INT(d) => {
                columns!(row(&mut tables, &file, at, stamp, "GPS_RAW_INT"), "GPS_RAW_INT", d;
                nums: time_usec, lat, lon, alt, eph, epv, vel, cog, satellites_visible, alt_ellipsoid, h_acc, v_acc, vel_acc, hdg_acc, yaw;
                codes: fix_type)
            }
            MavMessage::GPS2_RAW(d) => {
                columns!(row(&mut tables, &file, at, stamp, "GPS2_RAW"), "GPS2_RAW", d;
                nums: time_usec, lat, lon, alt, dgps_numch, dgps_age, eph, epv, vel, cog, satellites_visible, yaw, alt_ellipsoid, h_acc, v_acc, vel_acc, hdg_acc;
                codes: fix_type)
            }
            MavMessage::RAW_IMU(d) => {
                columns!(row(&mut tables, &file, at, stamp, "RAW_IMU"), "RAW_IMU", d;
                nums: time_usec, xacc, yacc, zacc, xgyro, ygyro, zgyro, xmag, ymag, zmag, id, temperature; codes: )
            }
            MavMessage::SCALED_IMU(d) => {
                columns!(row(&mut tables, &file, at, stamp, "SCALED_IMU"), "SCALED_IMU", d;
                nums: time_boot_ms, xacc, yacc, zacc, xgyro, ygyro, zgyro, xmag, ymag, zmag, temperature; codes: )
            }
            MavMessage::SCALED_IMU2(d) => {
                columns!(row(&mut tables, &file, at, stamp, "SCALED_IMU2"), "SCALED_IMU2", d;
                nums: time_boot_ms, xacc, yacc, zacc, xgyro, ygyro, zgyro, xmag, ymag, zmag, temperature; codes: )
            }
            MavMessage::SCALED_IMU3(d) => {
                columns!(row(&mut tables, &file, at, stamp, "SCALED_IMU3"), "SCALED_IMU3", d;
                nums: time_boot_ms, xacc, yacc, zacc, xgyro, ygyro, zgyro, xmag, ymag, zmag, temperature; codes: )
            }
            MavMessage::HIGHRES_IMU(d) => {
                let t = row(&mut tables, &file, at, stamp, "HIGHRES_IMU");
                columns!(t, "HIGHRES_IMU", d;
                    nums: time_usec, xacc, yacc, zacc, xgyro, ygyro, zgyro, xmag, ymag, zmag, abs_pressure, diff_pressure, pressure_alt, temperature, id; codes: );
                let c = t.column("HIGHRES_IMU.fields_updated");
                t.set(c, f64::from(d.fields_updated.bits()));
            }
            MavMessage::ATTITUDE(d) => {
                columns!(row(&mut tables, &file, at, stamp, "ATTITUDE"), "ATTITUDE", d;
                nums: time_boot_ms, roll, pitch, yaw, rollspeed, pitchspeed, yawspeed; codes: )
            }
            MavMessage::GLOBAL_POSITION_INT(d) => {
                columns!(row(&mut tables, &file, at, stamp, "GLOBAL_POSITION_INT"), "GLOBAL_POSITION_INT", d;
                nums: time_boot_ms, lat, lon, alt, relative_alt, vx, vy, vz, hdg; codes: )
            }
            MavMessage::LOCAL_POSITION_NED(d) => {
                columns!(row(&mut tables, &file, at, stamp, "LOCAL_POSITION_NED"), "LOCAL_POSITION_NED", d;
                nums: time_boot_ms, x, y, z, vx, vy, vz; codes: )
            }
            MavMessage::PARAM_VALUE(d) => {
                let name = String::from_utf8_lossy(&d.param_id[..])
                    .trim_end_matches('\0')
                    .to_owned();
                if !name.is_empty() {
                    log.parameters
                        .insert(name, super::f32_as_written(d.param_value));
                }
            }
            MavMessage::STATUSTEXT(d) => {
                let text = String::from_utf8_lossy(&d.text[..])
                    .trim_end_matches('\0')
                    .to_owned();
                super::firmware_from_text(&mut log, &text);
                let t = row(&mut tables, &file, at, stamp, "STATUSTEXT");
                columns!(t, "STATUSTEXT", d; nums: id, chunk_seq; codes: severity);
                let c = t.text_column("STATUSTEXT.text");
                t.set_text(c, &text);
            }
            MavMessage::CAMERA_FEEDBACK(d) => {
                let t = row(&mut tables, &file, at, stamp, "CAMERA_FEEDBACK");
                columns!(t, "CAMERA_FEEDBACK", d;
                    nums: time_usec, lat, lng, alt_msl, alt_rel, roll, pitch, yaw, foc_len, img_idx, target_system, cam_idx, completed_captures;
                    codes: );
                let c = t.column("CAMERA_FEEDBACK.flags");
                t.set(c, f64::from(d.flags as u8));
            }
            MavMessage::DISTANCE_SENSOR(d) => {
                let t = row(&mut tables, &file, at, stamp, "DISTANCE_SENSOR");
                columns!(t, "DISTANCE_SENSOR", d;
                    nums: time_boot_ms, min_distance, max_distance, current_distance, id, covariance, signal_quality;
                    codes: orientation);
                let c = t.column("DISTANCE_SENSOR.type");
                t.set(c, f64::from(d.mavtype as u32));
            }
            MavMessage::RANGEFINDER(d) => {
                columns!(row(&mut tables, &file, at, stamp, "RANGEFINDER"), "RANGEFINDER", d;
                nums: distance, voltage; codes: )
            }
            MavMessage::HEARTBEAT(d) => {
                // Autopilot 8 = MAV_AUTOPILOT_INVALID: a ground station or a peripheral.
                if log.vehicle.is_none() && log.firmware.is_none() && d.autopilot as u32 != 8 {
                    log.vehicle = Some(
                        format!("{:?}", d.mavtype)
                            .trim_start_matches("MAV_TYPE_")
                            .to_ascii_lowercase(),
                    );
                }
                let t = row(&mut tables, &file, at, stamp, "HEARTBEAT");
                columns!(t, "HEARTBEAT", d; nums: custom_mode, mavlink_version; codes: autopilot, system_status);
                for (name, v) in [
                    ("HEARTBEAT.type", d.mavtype as u32),
                    ("HEARTBEAT.base_mode", u32::from(d.base_mode.bits())),
                    // Not in a mavlogdump export: who sent it (the autopilot is component 1).
                    ("HEARTBEAT.srcSystem", u32::from(src_system)),
                    ("HEARTBEAT.srcComponent", u32::from(src_component)),
                ] {
                    let c = t.column(name);
                    t.set(c, f64::from(v));
                }
            }
            _ => {}
        }
        src.skip(total);
    }
    let mut warnings = skips.finish(src.offset());
    if let Some((at, have)) = cut {
        warnings.push(format!(
            "the file ends mid-record: {have} bytes at byte offset {at} are not a whole frame; they are left out"
        ));
    }
    if let Some(e) = src.error.take() {
        warnings.push(e);
    }
    log.warnings.extend(warnings);
    log.notes.push(format!(
        "MAVLink: {} MAVLink 1 and {} MAVLink 2 frames",
        versions[0], versions[1]
    ));
    log.tables = tables.into_values().collect();
    Ok(log)
}
