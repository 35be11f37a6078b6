//! PX4 ULog (`.ulg`) → one table per topic instance, as `ulog2csv` writes them.
//!
//! The records (`u16` size, `u8` type, payload) are framed here, so that each one's byte offset
//! is known, and fed one at a time to the `px4-ulog` crate's streaming
//! [`LogParser`](px4_ulog::stream_parser::LogParser), which parses the definitions, the
//! parameters and the data. Its callbacks are declared before the parser and read after it is
//! dropped. Two record shapes that would make the crate index out of bounds (an `A` record
//! shorter than 3 bytes, a `P` record whose key length runs past its end) are refused before
//! it sees them.
//!
//! A record the parser refuses (an unknown type, a data record of an unregistered id or of the
//! wrong size, e.g. after a flipped size field) starts a **resync**: the reader moves on one
//! byte at a time until a data record of a known id and size, or a sync record, and says how
//! many bytes it skipped, from which byte offset. A file cut mid-record, or with bytes appended
//! after its end, is reported the same way.
//!
//! Columns: `timestamp` first, then the fields in the log's order, arrays as `name[i]`, nested
//! types as `a.b` (as the crate and pyulog flatten them), `_padding` and `char` fields left out,
//! `bool` as 0/1, `float` widened through its shortest decimal ([`super::f32_as_written`]).

use super::{f32_as_written, BinLog, MemTable, Skips, Source};
use crate::error::{Error, Result};
use px4_ulog::stream_parser::model::{
    DataMessage, FlattenedFieldType, InfoMessage, LoggedStringMessage, ParameterMessage,
    TaggedLoggedStringMessage,
};
use px4_ulog::stream_parser::LogParser;
use std::cell::RefCell;
use std::collections::BTreeMap;

/// The first bytes of every ULog file (the version byte follows).
pub(super) const MAGIC: &[u8] = b"ULog\x01\x12\x35";

/// The topics `logs::events` reads from a ULog.
const EVENT_TOPICS: [&str; 4] = [
    "vehicle_status",
    "vehicle_land_detected",
    "distance_sensor",
    "camera_capture",
];

/// Whether `topic`'s records are kept as a table: the sensor streams' topics (the PX4 reader's
/// own list) and the events'.
fn tabled(topic: &str) -> bool {
    EVENT_TOPICS.contains(&topic) || crate::logs::px4::USED.contains(&topic)
}

/// Whether field `field` of `topic` is kept as values: one the PX4 reader reads
/// ([`crate::logs::px4::COLUMNS`]), or any field of a topic that list does not name.
fn kept(topic: &str, field: &str) -> bool {
    if cfg!(test) && KEEP_ALL.with(std::cell::Cell::get) {
        return true;
    }
    crate::logs::px4::COLUMNS
        .iter()
        .find(|(t, _)| *t == topic)
        .is_none_or(|(_, fields)| fields.contains(&field))
}

thread_local! {
    /// Unit tests only: keep every field (to compare with [`crate::logs::px4::COLUMNS`]).
    static KEEP_ALL: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Whether `ty` is a ULog record type (`BFIMPQARDLCSO`).
fn is_record_type(ty: u8) -> bool {
    matches!(
        ty,
        b'B' | b'F' | b'I' | b'M' | b'P' | b'Q' | b'A' | b'R' | b'D' | b'L' | b'C' | b'S' | b'O'
    )
}

/// The payload of a sync record.
const SYNC: [u8; 8] = [0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12];

/// How one field of a topic becomes a column.
#[derive(Clone)]
struct Plan {
    col: usize,
    ty: FlattenedFieldType,
    offset: usize,
}

/// What one subscribed message id becomes, worked out at its first data record.
struct Sub {
    /// Its topic and instance, as the records name them.
    topic: String,
    multi: u8,
    /// Its data records so far.
    count: usize,
    /// The payload length of its last data record (what a resync looks for).
    size: usize,
    /// Its table (an index into `State::tables`) and how its fields fill it; `None` for a topic
    /// that is only counted.
    table: Option<(usize, Vec<Plan>)>,
}

#[derive(Default)]
struct State {
    /// Byte offset of the record being parsed.
    at: u64,
    /// The file's length (0: unknown), for sizing the tables.
    file_len: u64,
    /// The tables, in the order they were met; `by_name` finds one by topic and instance.
    tables: Vec<MemTable>,
    by_name: BTreeMap<(String, u8), usize>,
    /// Per table, the headers of the fields not kept ([`kept`]), added after the others.
    bare: Vec<Vec<String>>,
    /// By message id (a record's id indexes it: no hashing per record).
    subs: Vec<Option<Sub>>,
    parameters: BTreeMap<String, f64>,
    info: BTreeMap<String, String>,
    /// The logged strings (`L` records) as a table `logged_messages_0`: `timestamp`,
    /// `log_level` (MAV_SEVERITY, from the ASCII digit), `message`.
    messages: Option<MemTable>,
}

fn value(ty: &FlattenedFieldType, b: &[u8]) -> Option<f64> {
    let a = |n: usize| b.get(..n);
    Some(match ty {
        FlattenedFieldType::Int8 => f64::from(*b.first()? as i8),
        FlattenedFieldType::UInt8 | FlattenedFieldType::Bool => f64::from(*b.first()?),
        FlattenedFieldType::Int16 => f64::from(i16::from_le_bytes(a(2)?.try_into().ok()?)),
        FlattenedFieldType::UInt16 => f64::from(u16::from_le_bytes(a(2)?.try_into().ok()?)),
        FlattenedFieldType::Int32 => f64::from(i32::from_le_bytes(a(4)?.try_into().ok()?)),
        FlattenedFieldType::UInt32 => f64::from(u32::from_le_bytes(a(4)?.try_into().ok()?)),
        FlattenedFieldType::Int64 => i64::from_le_bytes(a(8)?.try_into().ok()?) as f64,
        FlattenedFieldType::UInt64 => u64::from_le_bytes(a(8)?.try_into().ok()?) as f64,
        FlattenedFieldType::Float => f32_as_written(f32::from_le_bytes(a(4)?.try_into().ok()?)),
        FlattenedFieldType::Double => f64::from_le_bytes(a(8)?.try_into().ok()?),
        FlattenedFieldType::Char => return None,
    })
}

impl State {
    fn data(&mut self, file: &str, m: &DataMessage) {
        let topic = m.flattened_format.message_name();
        let multi = m.multi_id.value();
        let id = usize::from(m.msg_id);
        if self.subs.len() <= id {
            self.subs.resize_with(id + 1, || None);
        }
        // Once per message id: its table and the plan of its fields, so that each record costs
        // one look-up. An id keeps its topic: a second subscription of it never reaches the
        // parser (`read`).
        let fresh = self.subs[id].is_none();
        if fresh {
            let table = tabled(topic).then(|| {
                let (tables, bare, file_len) = (&mut self.tables, &mut self.bare, self.file_len);
                let ti = *self
                    .by_name
                    .entry((topic.to_owned(), multi))
                    .or_insert_with(|| {
                        tables.push(
                            MemTable::new(
                                format!("{file}_{topic}_{multi}"),
                                format!("{topic}_{multi}"),
                            )
                            .sized(file_len),
                        );
                        bare.push(Vec::new());
                        tables.len() - 1
                    });
                let t = &mut tables[ti];
                t.column("timestamp");
                let mut plan = Vec::new();
                for f in m.flattened_format.field_iter() {
                    let name = &f.flattened_field_name;
                    if name.starts_with("_padding") || f.field_type == FlattenedFieldType::Char {
                        continue;
                    }
                    if !kept(topic, name) {
                        if !bare[ti].contains(name) {
                            bare[ti].push(name.clone());
                        }
                        continue;
                    }
                    plan.push(Plan {
                        col: t.column(name),
                        ty: f.field_type.clone(),
                        offset: usize::from(f.offset),
                    });
                }
                (ti, plan)
            });
            self.subs[id] = Some(Sub {
                topic: topic.to_owned(),
                multi,
                count: 0,
                size: 0,
                table,
            });
        }
        let Some(sub) = self.subs[id].as_mut() else {
            return;
        };
        sub.count += 1;
        sub.size = m.data.len();
        let Some((ti, plan)) = &sub.table else {
            return;
        };
        let Some(t) = self.tables.get_mut(*ti) else {
            return;
        };
        t.begin_row(self.at);
        for p in plan {
            if let Some(v) = m.data.get(p.offset..).and_then(|b| value(&p.ty, b)) {
                t.push_cell(p.col, v);
            }
        }
        t.end_row();
    }

    /// Records per `topic_multiid`, over every subscription.
    fn counts(&self) -> BTreeMap<String, usize> {
        let mut counts = BTreeMap::new();
        let subs = self
            .subs
            .iter()
            .flatten()
            .map(|s| (&s.topic, s.multi, s.count));
        for (topic, multi, count) in subs {
            *counts.entry(format!("{topic}_{multi}")).or_default() += count;
        }
        counts
    }
}

/// Whether the crate can be given this record without indexing out of bounds.
fn safe_for_parser(ty: u8, payload: &[u8]) -> bool {
    match ty {
        b'A' => payload.len() >= 3,
        b'P' => payload
            .first()
            .is_some_and(|&k| usize::from(k) < payload.len()),
        _ => true,
    }
}

pub(super) fn read(src: &mut Source) -> Result<BinLog> {
    let file = src.name.to_owned();
    if !src.have(16) || !src.peek().starts_with(MAGIC) {
        return Err(Error::input(
            &file,
            None,
            None,
            "not a ULog file: the 16-byte header is missing or cut (byte offset 0)",
        ));
    }
    let state = RefCell::new(State {
        file_len: src.file_len(),
        ..State::default()
    });
    let mut on_data = |m: &DataMessage| state.borrow_mut().data(&file, m);
    let mut on_param = |p: &ParameterMessage| {
        let (k, v) = match p {
            ParameterMessage::Float(k, v, _) => (*k, f32_as_written(*v)),
            ParameterMessage::Int32(k, v, _) => (*k, f64::from(*v)),
        };
        state.borrow_mut().parameters.insert(k.to_owned(), v);
    };
    let mut on_info = |i: &InfoMessage| {
        if i.key == "ver_sw_release" && i.type_str == "uint32_t" && i.value.len() == 4 {
            // 0xMMmmpp tt: major, minor, patch, type (0 dev, < 128 alpha, < 192 beta, < 255 rc).
            let v = u32::from_le_bytes([i.value[0], i.value[1], i.value[2], i.value[3]]);
            let kind = match v & 0xff {
                0 => "dev",
                1..=127 => "alpha",
                128..=191 => "beta",
                192..=254 => "rc",
                _ => "",
            };
            let text = format!(
                "v{}.{}.{}{}{kind}",
                v >> 24,
                (v >> 16) & 0xff,
                (v >> 8) & 0xff,
                if kind.is_empty() { "" } else { "-" }
            );
            state
                .borrow_mut()
                .info
                .insert("ver_sw_release".into(), text);
        } else if i.type_str.starts_with("char") {
            let text = String::from_utf8_lossy(i.value)
                .trim_end_matches('\0')
                .to_owned();
            state.borrow_mut().info.insert(i.key.to_owned(), text);
        }
    };
    let on_string = |level: u8, timestamp: u64, text: &str| {
        let mut st = state.borrow_mut();
        let at = st.at;
        let t = st.messages.get_or_insert_with(|| {
            MemTable::new(
                format!("{file}_logged_messages_0"),
                "logged_messages_0".into(),
            )
        });
        t.push_row(at);
        let c = t.column("timestamp");
        t.set(c, timestamp as f64);
        // The level is an ASCII digit, '0' (emergency) … '7' (debug).
        let c = t.column("log_level");
        t.set(c, f64::from(level.wrapping_sub(b'0')));
        let c = t.text_column("message");
        t.set_text(c, text);
    };
    let mut on_text =
        |m: &LoggedStringMessage| on_string(m.log_level, m.timestamp, m.logged_message);
    let mut on_tagged =
        |m: &TaggedLoggedStringMessage| on_string(m.log_level, m.timestamp, m.logged_message);
    let mut warnings = Vec::new();
    let mut skips = Skips::default();
    let cut;
    {
        let mut parser = LogParser::default();
        parser.set_data_message_callback(&mut on_data);
        parser.set_parameter_message_callback(&mut on_param);
        parser.set_info_message_callback(&mut on_info);
        parser.set_logged_string_message_callback(&mut on_text);
        parser.set_tagged_logged_string_message_callback(&mut on_tagged);
        if let Err(e) = parser.consume_bytes(&src.peek()[..16]) {
            return Err(Error::input(
                &file,
                None,
                None,
                format!("not a readable ULog header (byte offset 0): {e:?}"),
            ));
        }
        src.skip(16);
        let mut resync = false;
        // The message ids subscribed so far (`A` records the parser took), by id.
        let mut registered: Vec<bool> = Vec::new();
        let mut first_error: Option<String> = None;
        loop {
            if !src.have(3) {
                cut = src.cut().map(|(at, have)| (at, have, None));
                break;
            }
            let at = src.offset();
            let h = src.peek();
            let size = usize::from(u16::from_le_bytes([h[0], h[1]]));
            let ty = h[2];
            let plausible = is_record_type(ty)
                && (!resync || {
                    let subs = &state.borrow().subs;
                    match ty {
                        b'D' if size >= 2 && src.available() >= 5 => {
                            let id = u16::from_le_bytes([h[3], h[4]]);
                            subs.get(usize::from(id))
                                .and_then(Option::as_ref)
                                .is_some_and(|s| s.size == size)
                        }
                        b'S' => size == 8 && h.get(3..11) == Some(&SYNC[..]),
                        _ => false,
                    }
                });
            if !plausible {
                skips.skip(at, 1, "not a ULog record");
                src.skip(1);
                continue;
            }
            if !src.have(3 + size) {
                cut = src.cut().map(|(at, have)| (at, have, Some((ty, 3 + size))));
                break;
            }
            let record = &src.peek()[..3 + size];
            // An `A` record's payload: multi_id (1 byte), msg_id (2), the format's name.
            let subscribed = (ty == b'A' && size >= 3)
                .then(|| usize::from(u16::from_le_bytes([record[4], record[5]])));
            if let Some(id) = subscribed {
                if registered.len() <= id {
                    registered.resize(id + 1, false);
                }
                if registered[id] {
                    // px4-ulog drops an id's first subscription when it meets a second (and
                    // refuses that), which would lose the rest of the id's records: the second
                    // is left out, and the id's records stay its first topic's.
                    skips.skip(
                        at,
                        (3 + size) as u64,
                        "a second subscription of a message id",
                    );
                    src.skip(3 + size);
                    continue;
                }
            }
            let ok = safe_for_parser(ty, &record[3..]) && {
                state.borrow_mut().at = at;
                match parser.consume_bytes(record) {
                    Ok(()) => true,
                    Err(e) => {
                        if first_error.is_none() {
                            first_error = Some(format!(
                                "the first record refused, at byte offset {at}: {}",
                                // The crate's first line (some go on with its formats' dumps).
                                e.description.lines().next().unwrap_or_default()
                            ));
                        }
                        false
                    }
                }
            };
            if ok {
                if let Some(id) = subscribed {
                    registered[id] = true;
                }
                skips.end(Some(at));
                resync = false;
                src.skip(3 + size);
            } else {
                skips.skip(at, 1, "a ULog record that does not parse");
                resync = true;
                src.skip(1);
            }
        }
        if parser.has_leftover() {
            parser.clear_leftover();
        }
        if let Some(e) = first_error {
            warnings.push(e);
        }
    }
    let mut log = BinLog::default();
    let mut skipped = skips.finish(src.offset());
    skipped.extend(warnings);
    log.warnings = skipped;
    if let Some((at, have, record)) = cut {
        let name = record.map(|(ty, len)| (format!("`{}`", ty as char), len));
        let record = name.as_ref().map(|(name, len)| (name.as_str(), *len));
        log.warnings.push(super::cut_warning(at, have, record));
    }
    if let Some(e) = src.error.take() {
        log.warnings.push(e);
    }
    let st = state.into_inner();
    log.counts = st.counts();
    log.parameters = st.parameters;
    // In topic and instance order.
    let mut tables: Vec<Option<MemTable>> = st
        .tables
        .into_iter()
        .zip(st.bare)
        .map(|(mut t, bare)| {
            for h in bare {
                if !t.headers.contains(&h) {
                    t.headers.push(h);
                }
            }
            Some(t)
        })
        .collect();
    log.tables = st
        .by_name
        .values()
        .filter_map(|&i| tables.get_mut(i).and_then(Option::take))
        .collect();
    let messages = st.messages.map_or(0, |t| {
        let n = t.lines.len();
        log.tables.push(t);
        n
    });
    let info = |k: &str| st.info.get(k).filter(|v| !v.is_empty()).cloned();
    log.firmware = match (info("sys_name"), info("ver_sw_release").or(info("ver_sw"))) {
        (Some(n), Some(v)) => Some(format!("{n} {v}")),
        (n, v) => n.or(v),
    };
    log.vehicle = info("ver_hw");
    if messages > 0 {
        log.notes.push(format!("ULog: {messages} logged messages"));
    }
    Ok(log)
}

#[cfg(test)]
mod tests {
    use super::KEEP_ALL;
    use crate::logs::{read_logs, ColumnMap, FlightLog, InputFile};

    fn read(path: &str, keep_all: bool) -> FlightLog {
        let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path}: {e}"));
        KEEP_ALL.with(|k| k.set(keep_all));
        let log = read_logs(
            &[InputFile {
                name: "log.ulg",
                bytes: &bytes,
            }],
            &ColumnMap::new(),
        );
        KEEP_ALL.with(|k| k.set(false));
        log.unwrap_or_else(|e| panic!("{path}: {e}"))
    }

    /// The fields left out of `px4::COLUMNS`' topics change nothing the readers make of a real log: the
    /// streams, the report and the parameters are those of reading every field.
    #[test]
    fn kept_columns_are_those_the_readers_use() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");
        let mut ulgs: Vec<String> = std::fs::read_dir(dir)
            .expect("tests/data")
            .flat_map(|d| {
                std::fs::read_dir(d.expect("entry").path())
                    .into_iter()
                    .flatten()
            })
            .map(|e| e.expect("entry").path().display().to_string())
            .filter(|p| p.ends_with(".ulg"))
            .collect();
        ulgs.sort();
        assert!(
            ulgs.len() >= 2,
            "the real ULogs of tests/data are missing: {ulgs:?}"
        );
        for path in &ulgs {
            let (some, all) = (read(path, false), read(path, true));
            assert!(
                !some.baro.is_empty() && !some.accel.is_empty(),
                "{path}: no streams"
            );
            assert_eq!(some, all, "{path}");
        }
    }

    /// A message id subscribed a second time (an `A` record), to another topic or to the same:
    /// the second subscription is left out with a warning at its byte offset, and the id's
    /// records stay in its first topic's table. (px4-ulog drops the first subscription when it
    /// meets a second, and refuses the second, so that every later record of the id was lost.)
    #[test]
    fn a_second_subscription_of_an_id_is_left_out_and_its_records_kept() {
        use crate::logs::synthetic::ulog_writer::{Bytes, UlogWriter};
        let mut w = UlogWriter::new(Vec::new(), 0).expect("header");
        let fields = [("uint64_t", "timestamp"), ("float", "baro_alt_meter")];
        w.format("vehicle_air_data", &fields).expect("format");
        let fields = [("uint64_t", "timestamp"), ("float", "alt")];
        w.format("vehicle_global_position", &fields)
            .expect("format");
        w.add_logged(0, 0, "vehicle_air_data").expect("A");
        let mut b = Bytes::default();
        let mut t = 1_000_000;
        for h in [10.0, 11.0, 12.0] {
            w.data(0, &b.clear().u64(t).f32(h).0).expect("D");
            t += 20_000;
        }
        let mut bytes = w.finish().expect("finish");
        // The writer gives ids once, in order: the later records are written here.
        fn record(bytes: &mut Vec<u8>, ty: u8, payload: &[u8]) {
            bytes.extend_from_slice(&(payload.len() as u16).to_le_bytes());
            bytes.push(ty);
            bytes.extend_from_slice(payload);
        }
        // The byte offsets of the second subscriptions.
        let mut seconds = Vec::new();
        for (topic, values) in [
            ("vehicle_global_position", [480.5, 481.5]),
            ("vehicle_global_position", [482.5, 483.5]),
            ("vehicle_air_data", [13.0, 14.0]),
        ] {
            let mut a = vec![0, 0, 0];
            a.extend_from_slice(topic.as_bytes());
            seconds.push(bytes.len());
            record(&mut bytes, b'A', &a);
            for v in values {
                let mut d = vec![0, 0];
                d.extend_from_slice(&b.clear().u64(t).f32(v).0);
                record(&mut bytes, b'D', &d);
                t += 20_000;
            }
        }
        let len = bytes.len() as u64;
        let log = crate::logs::binary::read(
            "log.ulg",
            crate::logs::BinaryKind::ULog,
            &mut bytes.as_slice(),
            len,
            &|_| {},
        )
        .expect("read");
        assert_eq!(log.warnings.len(), 3, "{:?}", log.warnings);
        for (w, at) in log.warnings.iter().zip(&seconds) {
            assert!(
                w.contains(&format!("at byte offset {at} (a second subscription"))
                    && w.contains("reading resumed"),
                "{w}"
            );
        }
        let counts: Vec<(&str, usize)> = log.counts.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        assert_eq!(counts, [("vehicle_air_data_0", 9)]);
        let t = log
            .tables
            .iter()
            .find(|t| t.ty == "vehicle_air_data_0")
            .expect("table");
        let c = t
            .headers
            .iter()
            .position(|h| h == "baro_alt_meter")
            .expect("column");
        assert_eq!(
            t.values[c],
            [10.0, 11.0, 12.0, 480.5, 481.5, 482.5, 483.5, 13.0, 14.0]
        );
    }
}
