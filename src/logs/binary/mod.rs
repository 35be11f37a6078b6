//! Binary flight logs read natively: PX4 ULog (`.ulg`), ArduPilot DataFlash (`.bin`) and MAVLink
//! telemetry (`.tlog`), recognised by their content, never by their name.
//!
//! Each reader turns a log into **the same named numeric columns the CSV exports have**, one
//! in-memory table per ULog topic instance, DataFlash message type or MAVLink message type
//! ([`MemTable`]), which `logs::mod` hands to the very format readers the CSV exports go through
//! (`px4::read`, `ardupilot::read`, `mavlink::read`). Units, clocks, dropped rows, stream names
//! and messages are therefore those of the CSV path by construction:
//!
//! | log | columns as | table name (for the format reader) |
//! |---|---|---|
//! | ULog | `ulog2csv`: `timestamp` first, arrays `name[i]`, nested `a.b`; `float` widened through its shortest decimal, as `ulog2csv` writes it | `<file>_<topic>_<multi_id>` |
//! | DataFlash | `mavlogdump --format csv --types T`: the FMT labels; `c C e E` ÷ 100, `L` ÷ 1e7, as pymavlink scales them; **no `timestamp`** (pymavlink's GPS-derived Unix time is not reproduced: the boot clock `TimeUS` is used) | `<file>_<TYPE>` |
//! | tlog | `mavlogdump`: `timestamp` (the record's big-endian µs stamp × 1e-6, to 8 decimals), `TYPE.field` | `<file>_<TYPE>` |
//!
//! The "line" of each row is the **byte offset** of its record in the file, and every warning
//! about skipped bytes names the byte offset where they start.
//!
//! Reading is streamed: the log is read in 64 KiB chunks from any [`Read`], and no record is
//! longer than its format allows (DataFlash 255 bytes, ULog 65 538, MAVLink 288 + 8), so no
//! length field is trusted beyond that bound. A record that does not check out (an unknown
//! type, a bad CRC, a size that disagrees with its format, a file cut mid-record) is skipped and
//! reading resumes at the next valid record; each skipped stretch is a warning with its byte
//! offset and length.

mod dataflash;
mod float;
mod tlog;
mod ulog;

pub(crate) use float::f32_as_written;

use super::BinaryKind;
use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::io::Read;

/// One table of a binary log: what a CSV export of one message type / topic instance holds.
#[derive(Debug, Clone, Default)]
pub(crate) struct MemTable {
    /// The table name the format readers see, e.g. `log.ulg_sensor_baro_0`, `log_0039.bin_BARO`.
    pub name: String,
    /// The message type (DataFlash, MAVLink) or `topic_multiid` (ULog), e.g. `BARO`,
    /// `sensor_baro_0`.
    pub ty: String,
    /// The export's column names, in its order.
    pub headers: Vec<String>,
    /// One column per header, NaN where a row has no value (and for a text column).
    pub values: Vec<Vec<f64>>,
    /// The cells of each text column (a logged message), one per row; empty for a numeric one.
    pub text: Vec<Vec<String>>,
    /// Which columns are text.
    is_text: Vec<bool>,
    /// The byte offset of each row's record in the file.
    pub lines: Vec<u64>,
    /// The file's length in bytes (0: unknown), from which [`MemTable::push_row`] sizes the
    /// columns.
    file_len: u64,
}

impl MemTable {
    fn new(name: String, ty: String) -> MemTable {
        MemTable {
            name,
            ty,
            ..MemTable::default()
        }
    }

    /// The table of a file `file_len` bytes long (0: unknown), so that its columns are sized
    /// from the file's rate of rows ([`MemTable::push_row`]).
    fn sized(mut self, file_len: u64) -> MemTable {
        self.file_len = file_len;
        self
    }

    /// The index of a column, added (NaN for the rows so far) when it is new.
    fn column(&mut self, header: &str) -> usize {
        if let Some(i) = self.headers.iter().position(|h| h == header) {
            return i;
        }
        self.headers.push(header.to_owned());
        // As much room as the other columns, so that they all grow at the same row.
        let mut column = Vec::with_capacity(self.lines.capacity());
        column.resize(self.lines.len(), f64::NAN);
        self.values.push(column);
        self.text.push(Vec::new());
        self.is_text.push(false);
        self.headers.len() - 1
    }

    /// The index of a text column, added (empty text for the rows so far) when it is new.
    fn text_column(&mut self, header: &str) -> usize {
        let i = self.column(header);
        if !self.is_text[i] {
            self.is_text[i] = true;
            self.text[i] = vec![String::new(); self.lines.len()];
        }
        i
    }

    /// Sets text column `col` of the last row (cleaned as a CSV text cell is).
    fn set_text(&mut self, col: usize, value: &str) {
        if let Some(v) = self.text.get_mut(col).and_then(|c| c.last_mut()) {
            *v = super::table::clean_text(value.as_bytes());
        }
    }

    /// Starts a row at byte offset `at` (every column NaN until set).
    fn push_row(&mut self, at: u64) {
        self.begin_row(at);
        self.end_row();
    }

    /// Starts a row at byte offset `at` whose cells [`MemTable::push_cell`] gives, column by
    /// column in any order, until [`MemTable::end_row`]. (A row of a few dozen cells, a million
    /// times: writing NaN to each and then the value cost a fifth of reading a ULog.)
    fn begin_row(&mut self, at: u64) {
        if self.lines.len() == self.lines.capacity() {
            self.make_room(at);
        }
        self.lines.push(at);
    }

    /// The cell of column `col` in the row begun (once: a second value for it is ignored).
    fn push_cell(&mut self, col: usize, value: f64) {
        let rows = self.lines.len();
        if let Some(c) = self.values.get_mut(col) {
            if c.len() < rows {
                c.push(value);
            }
        }
    }

    /// Ends the row begun: NaN in every numeric column not given, empty text in every text
    /// column.
    fn end_row(&mut self) {
        let rows = self.lines.len();
        for v in &mut self.values {
            if v.len() < rows {
                v.push(f64::NAN);
            }
        }
        for (t, _) in self
            .text
            .iter_mut()
            .zip(&self.is_text)
            .filter(|(_, &is)| is)
        {
            t.push(String::new());
        }
    }

    /// Room for the rows the whole file will have at the rate of rows so far (this table's
    /// rows per byte up to `at`, plus 2 %), at least 1.125 times the rows there are, and at
    /// most 4 times as many until a 32nd of the file is read (a rate from fewer bytes is a
    /// guess); twice as many when the file's length is unknown. Doubling a column, as `Vec` does, copies it
    /// about twenty times over a long log and leaves up to half of it unused; in WebAssembly,
    /// whose memory never shrinks, the copies left behind are freed in pieces too small for the
    /// next larger column, and the memory ended at about twice the tables' size. Sized from the
    /// rate, a steady stream's columns are moved a few times while they are small, then once
    /// to their size; [`MemTable::shrink_to_fit`] gives back the rest at the end.
    fn make_room(&mut self, at: u64) {
        let rows = self.lines.len() + 1;
        let target = if self.file_len > 0 && at > 0 {
            let share = self.file_len as f64 / at as f64;
            let at_rate = (rows as f64 * share * 1.02) as usize;
            // No more rows than records of 3 bytes or more fit in the file.
            let most = if share <= 32.0 {
                usize::try_from(self.file_len / 3).unwrap_or(usize::MAX)
            } else {
                4 * rows
            };
            at_rate.min(most).max(rows + rows / 8) + 16
        } else {
            2 * rows + 16
        };
        let more = target - self.lines.len();
        self.lines.reserve_exact(more);
        for v in &mut self.values {
            v.reserve_exact(more);
        }
        for (t, _) in self
            .text
            .iter_mut()
            .zip(&self.is_text)
            .filter(|(_, &is)| is)
        {
            t.reserve_exact(more);
        }
    }

    /// Gives back the room the columns have beyond their rows (once the file is read).
    fn shrink_to_fit(&mut self) {
        self.lines.shrink_to_fit();
        self.values.iter_mut().for_each(Vec::shrink_to_fit);
        self.text.iter_mut().for_each(Vec::shrink_to_fit);
    }

    /// Sets column `col` of the last row.
    fn set(&mut self, col: usize, value: f64) {
        if let Some(v) = self.values.get_mut(col).and_then(|c| c.last_mut()) {
            *v = value;
        }
    }
}

/// What a binary log holds, as the rest of `logs` takes it.
#[derive(Debug, Default)]
pub(crate) struct BinLog {
    /// Which format it is.
    pub kind: Option<BinaryKind>,
    /// The tables of the message types the format readers use, in name order.
    pub tables: Vec<MemTable>,
    /// Records read per message type (ULog: `topic_multiid`; DataFlash and MAVLink: the type).
    pub counts: BTreeMap<String, usize>,
    /// The log's parameters (ArduPilot `PARM`, ULog's parameter section, MAVLink `PARAM_VALUE`):
    /// the last value of each.
    pub parameters: BTreeMap<String, f64>,
    /// Firmware, e.g. `ArduCopter V3.4.6`, `PX4 v1.11.0`.
    pub firmware: Option<String>,
    /// Vehicle or board, e.g. `PX4_FMU_V5`, `quadrotor`.
    pub vehicle: Option<String>,
    /// Problems worked around, each with its byte offset.
    pub warnings: Vec<String>,
    /// Everything else worth saying.
    pub notes: Vec<String>,
}

/// The [`BinaryKind`] of a file from its first bytes, `None` when it is none of the three.
pub(crate) fn sniff(head: &[u8]) -> Option<BinaryKind> {
    if head.starts_with(ulog::MAGIC) {
        return Some(BinaryKind::ULog);
    }
    if head.starts_with(&[0xA3, 0x95, 0x80]) {
        return Some(BinaryKind::DataFlash);
    }
    if tlog::looks_like_tlog(head) {
        return Some(BinaryKind::Tlog);
    }
    None
}

/// Reads a binary log of `kind` from `reader` (`len` bytes, 0 when unknown), calling
/// `progress` with the fraction read. `tables_wanted(name)` says which message types to keep
/// as tables (the rest are only counted).
pub(crate) fn read(
    name: &str,
    kind: BinaryKind,
    reader: &mut dyn Read,
    len: u64,
    progress: &dyn Fn(f64),
) -> Result<BinLog> {
    let mut src = Source::new(name, reader, len, progress);
    let mut log = match kind {
        BinaryKind::ULog => ulog::read(&mut src)?,
        BinaryKind::DataFlash => dataflash::read(&mut src)?,
        BinaryKind::Tlog => tlog::read(&mut src)?,
        BinaryKind::Other => {
            return Err(Error::input(
                name,
                None,
                None,
                "binary data, not a flight log",
            ))
        }
    };
    log.kind = Some(kind);
    log.tables.retain(|t| !t.lines.is_empty());
    log.tables.iter_mut().for_each(MemTable::shrink_to_fit);
    log.tables.sort_by(|a, b| a.name.cmp(&b.name));
    Ok(log)
}

/// How many bytes are read from the file at a time.
const CHUNK: usize = 64 * 1024;

/// A byte stream read in chunks, with the absolute offset of every byte.
pub(crate) struct Source<'r> {
    pub name: &'r str,
    reader: &'r mut dyn Read,
    len: u64,
    progress: &'r dyn Fn(f64),
    /// Bytes from file offset `base` on.
    buf: Vec<u8>,
    base: u64,
    /// Index in `buf` of the read position.
    pos: usize,
    eof: bool,
    chunks: u32,
    /// The first read error, if any (it ends the file there).
    pub error: Option<String>,
}

impl<'r> Source<'r> {
    fn new(
        name: &'r str,
        reader: &'r mut dyn Read,
        len: u64,
        progress: &'r dyn Fn(f64),
    ) -> Source<'r> {
        Source {
            name,
            reader,
            len,
            progress,
            buf: Vec::with_capacity(2 * CHUNK),
            base: 0,
            pos: 0,
            eof: false,
            chunks: 0,
            error: None,
        }
    }

    /// The file's length in bytes, 0 when unknown.
    pub fn file_len(&self) -> u64 {
        self.len
    }

    /// The file offset of the read position.
    pub fn offset(&self) -> u64 {
        self.base + self.pos as u64
    }

    /// Whether at least `n` bytes follow the read position (reading more as needed; `n` is at
    /// most a record's maximum size, so this never holds more than that plus a chunk).
    pub fn have(&mut self, n: usize) -> bool {
        while self.buf.len() - self.pos < n {
            if self.eof {
                return false;
            }
            self.fill();
        }
        true
    }

    fn fill(&mut self) {
        if self.pos > CHUNK {
            self.buf.drain(..self.pos);
            self.base += self.pos as u64;
            self.pos = 0;
        }
        let old = self.buf.len();
        self.buf.resize(old + CHUNK, 0);
        let n = loop {
            match self.reader.read(&mut self.buf[old..]) {
                Ok(n) => break n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => {
                    self.error = Some(format!(
                        "cannot read past byte offset {}: {e}",
                        self.base + old as u64
                    ));
                    break 0;
                }
            }
        };
        self.buf.truncate(old + n);
        if n == 0 {
            self.eof = true;
        }
        self.chunks = self.chunks.wrapping_add(1);
        if self.chunks % 16 == 0 && self.len > 0 {
            (self.progress)((self.offset() as f64 / self.len as f64).min(1.0));
        }
    }

    /// The bytes from the read position on that are in memory (at least what [`Source::have`]
    /// last made sure of).
    pub fn peek(&self) -> &[u8] {
        &self.buf[self.pos..]
    }

    /// Moves the read position `n` bytes on (at most to the end of the bytes in memory).
    pub fn skip(&mut self, n: usize) {
        self.pos = (self.pos + n).min(self.buf.len());
    }

    /// Bytes left in memory after the read position.
    pub fn available(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// The end of the file, short of a whole record: skips the bytes left and returns where
    /// they start (byte offset) and how many there are, `None` when none are.
    pub fn cut(&mut self) -> Option<(u64, usize)> {
        let (at, have) = (self.offset(), self.available());
        self.skip(have);
        (have > 0).then_some((at, have))
    }
}

/// The warning for a file that ends with `have` bytes at byte offset `at`: the start of a
/// `record` (its name and whole length) when its header was read, else stray bytes.
pub(crate) fn cut_warning(at: u64, have: usize, record: Option<(&str, usize)>) -> String {
    match record {
        Some((name, len)) => format!(
            "the file ends mid-record: a {name} record of {len} bytes at byte offset {at} has only {have}; it is left out"
        ),
        None => format!("the file ends with {have} stray bytes at byte offset {at}"),
    }
}

/// Keeps track of a stretch of skipped bytes, to report it once with its start and length.
#[derive(Debug, Default)]
pub(crate) struct Skips {
    start: Option<u64>,
    bytes: u64,
    why: &'static str,
    /// The warnings so far.
    pub warnings: Vec<String>,
    /// All the bytes skipped.
    pub total: u64,
    reported: usize,
}

/// At most this many skipped stretches are reported one by one; the rest are summed up.
const MAX_SKIP_WARNINGS: usize = 20;

impl Skips {
    /// One byte at `at` skipped because of `why` (the first reason of a stretch is kept).
    pub fn skip(&mut self, at: u64, n: u64, why: &'static str) {
        if self.start.is_none() {
            self.start = Some(at);
            self.why = why;
        }
        self.bytes += n;
        self.total += n;
    }

    /// Ends the current stretch (a valid record follows at `resumed`, or the file ends).
    pub fn end(&mut self, resumed: Option<u64>) {
        let Some(start) = self.start.take() else {
            return;
        };
        self.reported += 1;
        if self.reported <= MAX_SKIP_WARNINGS {
            let then = match resumed {
                Some(at) => format!("reading resumed at byte offset {at}"),
                None => "no valid record follows".to_owned(),
            };
            self.warnings.push(format!(
                "{} byte{} skipped at byte offset {start} ({}); {then}",
                self.bytes,
                if self.bytes == 1 { "" } else { "s" },
                self.why
            ));
        }
        self.bytes = 0;
    }

    /// The summary line when more stretches were skipped than reported one by one.
    pub fn finish(&mut self, file_end: u64) -> Vec<String> {
        self.end(None);
        let _ = file_end;
        if self.reported > MAX_SKIP_WARNINGS {
            self.warnings.push(format!(
                "{} stretches of bad bytes in all ({} bytes); only the first {MAX_SKIP_WARNINGS} are listed",
                self.reported, self.total
            ));
        }
        std::mem::take(&mut self.warnings)
    }
}

/// Firmware and vehicle from an ArduPilot text message (DataFlash `MSG`, MAVLink
/// `STATUSTEXT`): `ArduCopter V3.6.4 (…)` or `APM:Copter V3.4.6 (…)` gives the firmware
/// (name and version) and the vehicle (`Copter`), `Frame: QUAD` the frame.
pub(crate) fn firmware_from_text(log: &mut BinLog, text: &str) {
    let t = text.trim();
    if let Some(frame) = t.strip_prefix("Frame: ") {
        if let Some(v) = &mut log.vehicle {
            if !v.contains('(') {
                v.push_str(&format!(" ({})", frame.trim()));
            }
        }
        return;
    }
    if log.firmware.is_some() {
        return;
    }
    for (prefix, vehicle) in [
        ("ArduCopter", "Copter"),
        ("APM:Copter", "Copter"),
        ("ArduPlane", "Plane"),
        ("APM:Plane", "Plane"),
        ("ArduRover", "Rover"),
        ("APMrover2", "Rover"),
        ("APM:Rover", "Rover"),
        ("ArduSub", "Sub"),
        ("AntennaTracker", "Tracker"),
        ("Blimp", "Blimp"),
    ] {
        if t.starts_with(prefix) {
            let fw: Vec<&str> = t.split_whitespace().take(2).collect();
            log.firmware = Some(fw.join(" "));
            log.vehicle = Some(vehicle.to_owned());
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sniffs_by_content() {
        assert_eq!(sniff(b"ULog\x01\x12\x35\x01\0\0"), Some(BinaryKind::ULog));
        assert_eq!(
            sniff(&[0xA3, 0x95, 0x80, 0x80]),
            Some(BinaryKind::DataFlash)
        );
        assert_eq!(sniff(b"timestamp,a\n1,2\n"), None);
    }
}
