//! ArduPilot DataFlash (`.bin`) → one table per message type, as `mavlogdump --format csv`.
//!
//! A record is `A3 95`, a type byte and a payload whose layout the type's FMT record gives
//! (FMT itself is type 128, 89 bytes). The framing is done here, so that every record's byte
//! offset is known and a bad FMT (a length that disagrees with its format string, e.g. a
//! flipped length byte) is refused instead of trusted; the fields are decoded by the
//! `ardupilot-binlog` crate's [`MessageFormat::decode_fields`]. Its own `Reader` is not used:
//! it computes a payload size as `Length − 3` from an unchecked FMT (a length below 3 wraps to
//! an allocation of the whole address space), skips bad bytes without saying where, and stops
//! silently after 256 bad records in a row.
//!
//! Scaling as pymavlink's: `c C e E` are divided by 100 (the crate does that), `L` (lat/lon,
//! raw integers from the crate) by 1e7; every other number as logged (GPS `Alt` is already m).

use super::{BinLog, MemTable, Skips, Source};
use crate::error::Result;
use ardupilot_binlog::{FieldValue, MessageFormat};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The message types the ArduPilot reader makes streams of, kept as tables.
const TABLES: [&str; 23] = [
    "BARO", "BAR2", "BAR3", "GPS", "GPS2", "GPA", "GPA2", "IMU", "IMU2", "IMU3", "ATT", "NKF1",
    "XKF1", "AHR2", "POS", "CTUN", // the sensor streams
    "MODE", "MSG", "CAM", "TRIG", "RFND", "EV", "ARM", // the events (`logs::events`)
];

const FMT_TYPE: u8 = 0x80;
const FMT_LEN: usize = 89;

/// The size of one field of a format string, `None` for a character pymavlink does not know.
fn field_size(c: u8) -> Option<usize> {
    Some(match c {
        b'b' | b'B' | b'M' => 1,
        b'h' | b'H' | b'c' | b'C' => 2,
        b'i' | b'I' | b'e' | b'E' | b'f' | b'L' | b'n' => 4,
        b'q' | b'Q' | b'd' => 8,
        b'N' => 16,
        b'a' | b'Z' => 64,
        _ => return None,
    })
}

fn cstr(b: &[u8]) -> String {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    String::from_utf8_lossy(&b[..end]).trim_end().to_owned()
}

/// A FMT payload (86 bytes) as a format, or why it is refused.
fn parse_fmt(p: &[u8]) -> std::result::Result<MessageFormat, String> {
    let (ty, len) = (p[0], p[1]);
    let name = cstr(&p[2..6]);
    let format = cstr(&p[6..22]);
    let labels: Vec<String> = cstr(&p[22..86]).split(',').map(str::to_owned).collect();
    let mut size = 3;
    for c in format.bytes() {
        size += field_size(c)
            .ok_or_else(|| format!("type {ty} `{name}` has an unknown format character"))?;
    }
    if size > usize::from(len) {
        return Err(format!(
            "type {ty} `{name}` says {len} bytes but its format `{format}` makes {size}"
        ));
    }
    if labels.len() != format.len() {
        return Err(format!(
            "type {ty} `{name}` has {} labels for {} fields",
            labels.len(),
            format.len()
        ));
    }
    if name.is_empty() || !name.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_') {
        return Err(format!("type {ty} has no valid name"));
    }
    Ok(MessageFormat {
        msg_type: ty,
        msg_len: len,
        name,
        format,
        labels: labels.into(),
    })
}

fn fmt_of_fmt() -> MessageFormat {
    MessageFormat {
        msg_type: FMT_TYPE,
        msg_len: FMT_LEN as u8,
        name: "FMT".into(),
        format: "BBnNZ".into(),
        labels: Arc::from(
            ["Type", "Length", "Name", "Format", "Columns"]
                .map(String::from)
                .to_vec(),
        ),
    }
}

/// A field value as the number mavlogdump writes, `None` for text and arrays.
fn number(c: u8, v: &FieldValue) -> Option<f64> {
    match v {
        FieldValue::Int(i) if c == b'L' => Some(*i as f64 / 1e7),
        FieldValue::Int(i) => Some(*i as f64),
        FieldValue::Uint(u) => Some(*u as f64),
        FieldValue::Float(f) => Some(*f),
        FieldValue::String(_) | FieldValue::Array(_) => None,
    }
}

pub(super) fn read(src: &mut Source) -> Result<BinLog> {
    let file = src.name.to_owned();
    let mut log = BinLog::default();
    let mut formats: BTreeMap<u8, Arc<MessageFormat>> = BTreeMap::new();
    formats.insert(FMT_TYPE, Arc::new(fmt_of_fmt()));
    let mut tables: BTreeMap<String, MemTable> = BTreeMap::new();
    let mut skips = Skips::default();
    let cut;
    loop {
        if !src.have(3) {
            cut = src.cut().map(|(at, have)| (at, have, None));
            break;
        }
        let at = src.offset();
        let h = src.peek();
        let Some(fmt) = (h[0] == 0xA3 && h[1] == 0x95)
            .then(|| formats.get(&h[2]).cloned())
            .flatten()
        else {
            skips.skip(at, 1, "no record header `A3 95` of a known type");
            src.skip(1);
            continue;
        };
        let len = usize::from(fmt.msg_len);
        if !src.have(len) {
            cut = src
                .cut()
                .map(|(at, have)| (at, have, Some((fmt.name.clone(), len))));
            break;
        }
        skips.end(Some(at));
        let payload = &src.peek()[3..len];
        let ty = fmt.msg_type;
        if ty == FMT_TYPE {
            match parse_fmt(payload) {
                Ok(new) => {
                    let size = 3 + new.format.bytes().filter_map(field_size).sum::<usize>();
                    if size != usize::from(new.msg_len) {
                        log.notes.push(format!(
                            "FMT at byte offset {at}: type {} `{}` says {} bytes, its format `{}` makes {size}: its records are framed by the FMT length (as pymavlink frames them)",
                            new.msg_type, new.name, new.msg_len, new.format
                        ));
                    }
                    if let Some(old) = formats.get(&new.msg_type) {
                        if new.msg_type != FMT_TYPE
                            && (old.format != new.format || old.labels != new.labels)
                        {
                            log.warnings.push(format!(
                                "FMT at byte offset {at} redefines type {} (`{}` `{}`) as `{}` `{}`: the later records are read with the new layout",
                                new.msg_type, old.name, old.format, new.name, new.format
                            ));
                        }
                    }
                    if new.msg_type != FMT_TYPE {
                        formats.insert(new.msg_type, Arc::new(new));
                    }
                }
                Err(why) => log.warnings.push(format!(
                    "FMT at byte offset {at} refused: {why}; records of that type are skipped"
                )),
            }
            *log.counts.entry("FMT".into()).or_default() += 1;
            src.skip(len);
            continue;
        }
        let values = match fmt.decode_fields(payload) {
            Ok(v) => v,
            Err(e) => {
                skips.skip(at, len as u64, "a record that does not decode");
                let _ = e;
                src.skip(len);
                continue;
            }
        };
        *log.counts.entry(fmt.name.clone()).or_default() += 1;
        let chars = fmt.format.as_bytes();
        match fmt.name.as_str() {
            "PARM" => {
                let name = fmt.labels.iter().position(|l| l == "Name");
                let value = fmt.labels.iter().position(|l| l == "Value");
                if let (Some(n), Some(v_i)) = (name, value) {
                    if let (Some(FieldValue::String(n)), Some(v)) = (
                        values.get(n),
                        values.get(v_i).and_then(|x| number(chars[v_i], x)),
                    ) {
                        // A float32 as the shortest decimal it is (0.046, not 0.04600000008940697).
                        let v = if chars[v_i] == b'f' {
                            super::f32_as_written(v as f32)
                        } else {
                            v
                        };
                        log.parameters.insert(n.clone(), v);
                    }
                }
            }
            "MSG" => {
                if let Some(FieldValue::String(text)) = fmt
                    .labels
                    .iter()
                    .position(|l| l == "Message")
                    .and_then(|i| values.get(i))
                {
                    super::firmware_from_text(&mut log, text);
                }
            }
            _ => {}
        }
        if TABLES.contains(&fmt.name.as_str()) {
            let t = tables
                .entry(fmt.name.clone())
                .or_insert_with(|| MemTable::new(format!("{file}_{}", fmt.name), fmt.name.clone()));
            t.push_row(at);
            for ((label, v), &c) in fmt.labels.iter().zip(&values).zip(chars) {
                if let Some(x) = number(c, v) {
                    let col = t.column(label);
                    t.set(col, x);
                } else if let FieldValue::String(text) = v {
                    let col = t.text_column(label);
                    t.set_text(col, text);
                }
            }
        }
        src.skip(len);
    }
    let end = src.offset();
    let mut warnings = skips.finish(end);
    if let Some((at, have, record)) = cut {
        let record = record.as_ref().map(|(name, len)| (name.as_str(), *len));
        warnings.push(super::cut_warning(at, have, record));
    }
    if let Some(e) = src.error.take() {
        warnings.push(e);
    }
    log.warnings.extend(warnings);
    log.tables = tables.into_values().collect();
    log.notes.push(
        "DataFlash: no `timestamp` column (pymavlink's GPS-derived Unix time is not reproduced): times are `TimeUS` since boot".into(),
    );
    Ok(log)
}
