//! CSV bytes → numeric columns, with errors that name the file, line and column.
//!
//! [`Table::open`] reads only the header: it strips a UTF-8 byte-order mark, decodes UTF-16 text
//! (little- or big-endian, recognised by its byte-order mark, as Excel's "Unicode text" and some
//! Windows tools write it) to UTF-8, refuses binary data, and picks the separator (`,`, `;` or
//! tab, whichever the header line has most of). Cells are trimmed, so `a, b` (a space after each
//! comma, as ground-station exports write) reads like `a,b`. `\r\n` line endings and quoted cells
//! are handled by the `csv` crate.
//!
//! Two header names that are the same are recorded in [`Table::duplicates`]; every look-up by
//! name finds the first of them. A `;`-separated table whose numbers are written with a decimal
//! comma (`1,5`: one comma and no point, as European spreadsheet exports write them) is detected
//! from its first rows (cells like `1,5` outnumber cells like `1.5`; [`Table::decimal_comma`])
//! and read with the comma as the decimal point;
//! in such a table a number with a point (`1.234`, a thousands separator or a decimal point?) is
//! ambiguous and an error naming its line and column.
//!
//! [`Table::read`] then parses **only the columns a reader asks for**, straight from the byte
//! records (no `String` per cell), into `f64` columns in which a missing value is NaN. NaN never
//! leaves the `logs` module: the stream builders skip and count those rows. Empty cells and the
//! non-finite literals Python writes (`nan`, `inf`) are counted per column; any other text in a
//! requested numeric column is an [`Error::input`] naming the file, the 1-based line and the
//! column. Rows shorter than the header (a truncated last line) read as empty cells and are
//! counted.

use crate::error::{Error, Result};
use std::borrow::Cow;
use std::cell::RefCell;
use std::io::Read;

/// How to parse the cells of one requested column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum CellKind {
    /// A decimal number (`12`, `-9.8`, `1e-3`, `nan`, `inf`).
    Number,
    /// A clock time `H:MM:SS[.fff]` with an optional `AM`/`PM`, as seconds after midnight.
    ClockTime,
    /// A calendar date, `M/D/YYYY` (US order, as Mission Planner writes it) or `YYYY-MM-DD`,
    /// as days since 1970-01-01.
    Date,
    /// Only whether the cell holds anything: no value is kept (the column's `values` stay
    /// empty, so a column the reader does not use costs no memory per row), the empty cells
    /// are counted. Never an error.
    Presence,
    /// Text, kept as it is (trimmed, control characters dropped, at most [`MAX_TEXT`]
    /// characters) in [`Columns::text`]; its number is NaN. For logged messages and names.
    Text,
}

/// The longest text cell kept (characters); a longer one is cut and ends with `…`.
pub(crate) const MAX_TEXT: usize = 200;

/// A text cell as it is kept: trimmed, control characters dropped, at most [`MAX_TEXT`]
/// characters.
pub(crate) fn clean_text(cell: &[u8]) -> String {
    let text = String::from_utf8_lossy(cell);
    let mut out: String = text
        .trim()
        .trim_end_matches('\0')
        .chars()
        .filter(|c| !c.is_control())
        .take(MAX_TEXT + 1)
        .collect();
    if out.chars().count() > MAX_TEXT {
        out = out.chars().take(MAX_TEXT).collect::<String>() + "…";
    }
    out
}

/// A CSV file whose header has been read.
#[derive(Debug)]
pub(crate) struct Table<'a> {
    /// The file name, for messages.
    pub name: &'a str,
    /// The rows: a csv reader over the text from the header line on, as UTF-8 (decoded when the
    /// file was UTF-16), with the header already read; taken by [`Table::read`].
    rows: RefCell<Option<Rows<'a>>>,
    /// The length of that text in bytes (for the progress), 0 when unknown.
    body_len: usize,
    /// The byte offset of that text (the header line) in the file, for messages.
    body_offset: usize,
    /// Column names, trimmed; an empty name is replaced by `column_<n>` (1-based).
    pub headers: Vec<String>,
    /// Names given to more than one column: the name and every 0-based index that has it, in
    /// order (the first is the one look-ups find).
    pub duplicates: Vec<(String, Vec<usize>)>,
    /// The field separator (read by the csv reader set up in [`Table::open`]; kept for tests).
    #[cfg_attr(not(test), allow(dead_code))]
    pub delimiter: u8,
    /// Whether the file started with a UTF-8 byte-order mark.
    pub had_bom: bool,
    /// The byte order of a UTF-16 file (decoded to UTF-8), `None` for UTF-8 text.
    pub utf16: Option<Endian>,
    /// Whether numbers are written with a decimal comma (`1,5`) in this `;`-separated table.
    pub decimal_comma: bool,
    /// Line number of the header (1 unless blank lines precede it).
    header_line: u64,
    /// Called now and then while the rows are read, with the fraction of the body read so far.
    pub progress: Option<Progress<'a>>,
}

/// Where a table's rows come from: CSV text, or numeric columns already in memory (a binary
/// log's message type, see `logs::binary`).
enum Rows<'a> {
    Csv(csv::Reader<Window<'a>>),
    Memory {
        values: Vec<Vec<f64>>,
        /// The text of the text columns (empty for a numeric one), per header.
        text: Vec<Vec<String>>,
        lines: Vec<u64>,
    },
}

impl std::fmt::Debug for Rows<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rows::Csv(_) => f.write_str("Rows::Csv"),
            Rows::Memory { lines, .. } => write!(f, "Rows::Memory({} rows)", lines.len()),
        }
    }
}

/// A progress callback (fraction read, 0–1).
#[derive(Clone, Copy)]
pub(crate) struct Progress<'a>(pub &'a dyn Fn(f64));

impl std::fmt::Debug for Progress<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Progress")
    }
}

/// The requested columns of a table.
#[derive(Debug, Clone, Default)]
pub(crate) struct Columns {
    /// One vector per requested column, one value per data row; NaN where the cell was empty,
    /// missing or non-finite.
    pub values: Vec<Vec<f64>>,
    /// One vector per requested column of [`CellKind::Text`], one cell per row (empty for
    /// the other kinds).
    pub text: Vec<Vec<String>>,
    /// The 1-based line number of each data row.
    pub lines: Vec<u64>,
    /// Empty or missing cells, per requested column.
    pub empty: Vec<usize>,
    /// Non-finite cells (`nan`, `inf`), per requested column.
    pub non_finite: Vec<usize>,
    /// Rows with fewer fields than the header.
    pub short_rows: usize,
    /// The line numbers of the first five of them.
    pub short_lines: Vec<u64>,
}

impl Columns {
    /// Number of data rows.
    pub fn rows(&self) -> usize {
        self.lines.len()
    }
}

/// Whether the bytes look like a binary file rather than text: a NUL byte, or more than 5 % of
/// control characters, in the first 8 KiB.
pub(crate) fn looks_binary(bytes: &[u8]) -> bool {
    let head = &bytes[..bytes.len().min(8192)];
    if head.contains(&0) {
        return true;
    }
    let control = head
        .iter()
        .filter(|&&b| b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r' | 0x0c))
        .count();
    control * 20 > head.len()
}

const BOM: &[u8] = b"\xEF\xBB\xBF";

/// The byte order of UTF-16 text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Endian {
    /// Little-endian (byte-order mark `FF FE`): what Windows and Python's `utf-16` write.
    Little,
    /// Big-endian (byte-order mark `FE FF`).
    Big,
}

impl std::fmt::Display for Endian {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Endian::Little => "little-endian",
            Endian::Big => "big-endian",
        })
    }
}

/// The byte order of a UTF-16 file, from its byte-order mark; `None` when it has none.
pub(crate) fn utf16_bom(bytes: &[u8]) -> Option<Endian> {
    match bytes {
        [0xFF, 0xFE, ..] => Some(Endian::Little),
        [0xFE, 0xFF, ..] => Some(Endian::Big),
        _ => None,
    }
}

/// Decodes UTF-16 text after its byte-order mark into UTF-8. An odd byte count or an unpaired
/// surrogate is an error naming the 1-based line.
fn decode_utf16(name: &str, bytes: &[u8], endian: Endian) -> Result<String> {
    let body = &bytes[2..];
    let units = body.chunks_exact(2).map(|c| match endian {
        Endian::Little => u16::from_le_bytes([c[0], c[1]]),
        Endian::Big => u16::from_be_bytes([c[0], c[1]]),
    });
    let mut out = String::with_capacity(body.len() / 2);
    // The error at the line the decoded text has reached.
    let fail = |out: &String, what: String| {
        let line = 1 + out.matches('\n').count() as u64;
        Err(Error::input(name, Some(line), None, what))
    };
    for c in char::decode_utf16(units) {
        match c {
            Ok(c) => out.push(c),
            Err(e) => {
                return fail(
                    &out,
                    format!(
                        "not valid UTF-16 {endian} text: an unpaired surrogate 0x{:04X}",
                        e.unpaired_surrogate()
                    ),
                )
            }
        }
    }
    if body.len() % 2 == 1 {
        return fail(
            &out,
            format!(
                "UTF-16 {endian} text cut in the middle of a character (an odd number of bytes)"
            ),
        );
    }
    Ok(out)
}

/// Whether a cell is a number written with a decimal comma: optional sign, digits, one comma,
/// digits, an optional exponent, and no point.
fn is_decimal_comma_number(cell: &[u8]) -> bool {
    let cell = cell.trim_ascii();
    let cell = cell.strip_prefix(b"\"").unwrap_or(cell);
    let cell = cell.strip_suffix(b"\"").unwrap_or(cell).trim_ascii();
    let cell = cell
        .strip_prefix(b"-")
        .or_else(|| cell.strip_prefix(b"+"))
        .unwrap_or(cell);
    let mantissa = match cell.iter().position(|&b| b == b'e' || b == b'E') {
        Some(i) => {
            let exp = &cell[i + 1..];
            let exp = exp
                .strip_prefix(b"-")
                .or_else(|| exp.strip_prefix(b"+"))
                .unwrap_or(exp);
            if exp.is_empty() || !exp.iter().all(u8::is_ascii_digit) {
                return false;
            }
            &cell[..i]
        }
        None => cell,
    };
    match mantissa.iter().position(|&b| b == b',') {
        Some(i) => {
            let (int, frac) = (&mantissa[..i], &mantissa[i + 1..]);
            !int.is_empty()
                && !frac.is_empty()
                && int.iter().all(u8::is_ascii_digit)
                && frac.iter().all(u8::is_ascii_digit)
        }
        None => false,
    }
}

/// Whether a cell is a number written with a decimal point (`1.5`, `-.5e3`).
fn is_point_number(cell: &[u8]) -> bool {
    cell.contains(&b'.') && parse_number(cell.trim_ascii()).is_some_and(f64::is_finite)
}

/// How much of a table's start its format is recognised from (the decimal comma, the row
/// estimate): a streamed file is read this far before it is opened ([`HeadScan`]).
pub(crate) const SNIFF_BYTES: usize = 64 * 1024;

/// Whether the first rows of a `;`-separated body (after its header line) write numbers with a
/// decimal comma: more cells like `1,5` than cells like `1.5` in the first [`SNIFF_BYTES`] (the
/// cells with a point are then errors that name their line and column).
fn detect_decimal_comma(body: &[u8], delimiter: u8) -> bool {
    if delimiter != b';' {
        return false;
    }
    let head = &body[..body.len().min(SNIFF_BYTES)];
    let (mut comma, mut point) = (0usize, 0usize);
    for line in head.split(|&b| b == b'\n').skip(1) {
        for cell in line.split(|&b| b == delimiter) {
            comma += usize::from(is_decimal_comma_number(cell));
            point += usize::from(is_point_number(cell));
        }
    }
    comma > point
}

impl<'a> Table<'a> {
    /// Reads the header of a CSV file whose bytes are all in memory.
    ///
    /// Errors: an empty file, binary data, a header that is not UTF-8 text, UTF-16 text that is
    /// not valid.
    pub fn open(name: &'a str, bytes: &'a [u8]) -> Result<Table<'a>> {
        Table::open_parts(name, Cow::Borrowed(bytes), None, bytes.len())
    }

    /// Reads the header of a CSV file whose first bytes are `head` (at least what
    /// [`HeadScan`] asks for, or the whole file) and the rest of which `rest` gives, `len`
    /// bytes in all (0 when unknown). Only the header is read here: the rows are read from
    /// `rest` by [`Table::read`], so the file is never in memory as a whole (except UTF-16 text,
    /// which is decoded whole).
    pub fn open_stream(
        name: &'a str,
        mut head: Vec<u8>,
        mut rest: Box<dyn Read + 'a>,
        len: usize,
    ) -> Result<Table<'a>> {
        if utf16_bom(&head).is_some() {
            rest.read_to_end(&mut head)
                .map_err(|e| Error::input(name, None, None, format!("cannot read: {e}")))?;
            let len = head.len();
            return Table::open_parts(name, Cow::Owned(head), None, len);
        }
        Table::open_parts(name, Cow::Owned(head), Some(rest), len)
    }

    fn open_parts(
        name: &'a str,
        bytes: Cow<'a, [u8]>,
        rest: Option<Box<dyn Read + 'a>>,
        len: usize,
    ) -> Result<Table<'a>> {
        let utf16 = utf16_bom(&bytes);
        let (decoded, len): (Cow<'a, [u8]>, usize) = match utf16 {
            Some(endian) => {
                let d = decode_utf16(name, &bytes, endian)?.into_bytes();
                let n = d.len();
                (Cow::Owned(d), n)
            }
            None => (bytes, len),
        };
        let had_bom = utf16.is_none() && decoded.starts_with(BOM);
        let skip = if had_bom { BOM.len() } else { 0 };
        let body: &[u8] = &decoded[skip..];
        // Only a prefix is looked at here (at most two lines of `MAX_LINE`), so that
        // recognising a file takes the same time whatever its length ([`HeadScan`]).
        let Some(start) = body[..body.len().min(MAX_LINE + 1)]
            .iter()
            .position(|b| !b.is_ascii_whitespace())
        else {
            if body.len() <= MAX_LINE && rest.is_none() {
                return Err(Error::input(name, None, None, "the file is empty"));
            }
            return Err(Error::input(
                name,
                None,
                None,
                format!(
                    "no CSV header: the first {} of the file is blank (spaces and empty lines only)",
                    bytes_text(MAX_LINE)
                ),
            ));
        };
        if looks_binary(body) {
            return Err(Error::input(
                name,
                None,
                None,
                "binary data, not a CSV text table",
            ));
        }
        // The header is the first non-blank line.
        let header_line = 1 + body[..start].iter().filter(|&&b| b == b'\n').count() as u64;
        let begin = skip + start;
        let body = &body[start..];
        let first_line = match body[..body.len().min(MAX_LINE + 1)]
            .iter()
            .position(|&b| b == b'\n')
        {
            Some(end) => &body[..end],
            None if body.len() > MAX_LINE => return Err(line_too_long(name, header_line, begin)),
            None => body,
        };
        let delimiter = detect_delimiter(first_line);
        if std::str::from_utf8(first_line).is_err() {
            return Err(Error::input(
                name,
                Some(1),
                None,
                "the header line is not UTF-8 text",
            ));
        }
        let decimal_comma = detect_decimal_comma(body, delimiter);
        let body = match decoded {
            Cow::Borrowed(b) => Cow::Borrowed(&b[begin..]),
            Cow::Owned(mut v) => {
                v.drain(..begin);
                Cow::Owned(v)
            }
        };
        let mut rdr = reader(Window::new(body, rest), delimiter);
        let header = match rdr.byte_headers() {
            Ok(h) => Ok(h.clone()),
            Err(e) => Err(csv_error(name, &e)),
        };
        let header = match header {
            Err(_) if rdr.get_ref().too_long.is_some() => {
                return Err(line_too_long(name, header_line, begin))
            }
            h => h?,
        };
        if header.len() > MAX_COLUMNS {
            return Err(Error::input(
                name,
                Some(header_line),
                None,
                format!(
                    "the header has {} columns; altfuse reads tables of at most {MAX_COLUMNS}",
                    header.len()
                ),
            ));
        }
        let headers: Vec<String> = header
            .iter()
            .enumerate()
            .map(|(i, h)| {
                let h = String::from_utf8_lossy(h).trim().to_owned();
                if h.is_empty() {
                    format!("column_{}", i + 1)
                } else {
                    h
                }
            })
            .collect();
        // One pass, with the first index of each name (a header of thousands of columns).
        let mut first_of: std::collections::HashMap<&str, usize> =
            std::collections::HashMap::with_capacity(headers.len());
        let mut duplicates: Vec<(String, Vec<usize>)> = Vec::new();
        let mut dup_of: std::collections::HashMap<usize, usize> = Default::default();
        for (i, h) in headers.iter().enumerate() {
            match first_of.get(h.as_str()) {
                None => {
                    first_of.insert(h, i);
                }
                Some(&first) => match dup_of.get(&first) {
                    Some(&d) => duplicates[d].1.push(i),
                    None => {
                        dup_of.insert(first, duplicates.len());
                        duplicates.push((h.clone(), vec![first, i]));
                    }
                },
            }
        }
        Ok(Table {
            name,
            rows: RefCell::new(Some(Rows::Csv(rdr))),
            body_len: len.saturating_sub(begin),
            body_offset: begin,
            headers,
            duplicates,
            delimiter,
            had_bom,
            utf16,
            decimal_comma,
            header_line,
            progress: None,
        })
    }

    /// A table whose columns are already numbers in memory (one per header, NaN for no
    /// value), with a "line" per row: a binary log's message type, whose rows' lines are the
    /// byte offsets of their records.
    pub fn memory(
        name: &'a str,
        headers: Vec<String>,
        values: Vec<Vec<f64>>,
        text: Vec<Vec<String>>,
        lines: Vec<u64>,
    ) -> Table<'a> {
        Table {
            name,
            rows: RefCell::new(Some(Rows::Memory {
                values,
                text,
                lines,
            })),
            body_len: 0,
            body_offset: 0,
            headers,
            duplicates: Vec::new(),
            delimiter: b',',
            had_bom: false,
            utf16: None,
            decimal_comma: false,
            header_line: 1,
            progress: None,
        }
    }

    /// Index of the column with exactly this name.
    pub fn find(&self, column: &str) -> Option<usize> {
        self.headers.iter().position(|h| h == column)
    }

    /// Index of the column with this name, ignoring ASCII case.
    pub fn find_ci(&self, column: &str) -> Option<usize> {
        self.headers
            .iter()
            .position(|h| h.eq_ignore_ascii_case(column))
    }

    /// Parses the requested columns (header index and cell kind) of every data row.
    pub fn read(&self, specs: &[(usize, CellKind)]) -> Result<Columns> {
        let mut out = Columns {
            values: vec![Vec::new(); specs.len()],
            text: vec![Vec::new(); specs.len()],
            empty: vec![0; specs.len()],
            non_finite: vec![0; specs.len()],
            ..Columns::default()
        };
        let rows = self.rows.borrow_mut().take().ok_or_else(|| {
            Error::input(
                self.name,
                None,
                None,
                "internal: the rows were already read",
            )
        })?;
        let mut rdr = match rows {
            Rows::Csv(rdr) => rdr,
            Rows::Memory {
                mut values,
                mut text,
                lines,
            } => {
                let n = lines.len();
                out.lines = lines;
                for (k, &(idx, kind)) in specs.iter().enumerate() {
                    if kind == CellKind::Text {
                        let mut t = text.get_mut(idx).map(std::mem::take).unwrap_or_default();
                        t.resize(n, String::new());
                        out.text[k] = t;
                    }
                    if kind == CellKind::Presence {
                        out.empty[k] = values
                            .get(idx)
                            .map_or(n, |v| v.iter().filter(|x| !x.is_finite()).count());
                        continue;
                    }
                    let earlier = specs[..k].iter().position(|&(i, _)| i == idx);
                    let mut v = match earlier {
                        Some(e) => out.values[e].clone(),
                        None => values.get_mut(idx).map(std::mem::take).unwrap_or_default(),
                    };
                    v.resize(n, f64::NAN);
                    out.non_finite[k] = v.iter().filter(|x| !x.is_finite()).count();
                    for x in &mut v {
                        if !x.is_finite() {
                            *x = f64::NAN;
                        }
                    }
                    out.values[k] = v;
                }
                return Ok(out);
            }
        };
        // The rows are as many as the body's lines, about: reserving from the length of the
        // first lines avoids growing the columns by doubling (up to twice their size).
        let capacity = rdr.get_ref().row_estimate(self.body_len);
        out.lines.reserve(capacity);
        for (v, &(_, kind)) in out.values.iter_mut().zip(specs) {
            if kind != CellKind::Presence {
                v.reserve(capacity);
            }
        }
        let mut rec = csv::ByteRecord::new();
        // Line numbers from byte offsets: the csv crate's own line count is off by one after
        // `\r\n` endings and blank lines.
        let mut line = self.header_line - 1;
        let mut records = 0u32;
        loop {
            records = records.wrapping_add(1);
            if let (Some(Progress(p)), 0) = (self.progress, records % 65_536) {
                p(rdr.get_ref().scanned() as f64 / self.body_len.max(1) as f64);
            }
            match rdr.read_byte_record(&mut rec) {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => {
                    let window = rdr.get_mut();
                    return Err(match window.too_long {
                        Some(at) => {
                            let line = line + window.newlines_to(at) + 1;
                            line_too_long(self.name, line, self.body_offset + at)
                        }
                        None => csv_error(self.name, &e),
                    });
                }
            }
            let window = rdr.get_mut();
            let scan = window.scanned();
            // Bytes before `scan` may be dropped already (their new lines are counted): a
            // record that starts there (after a long run of blank lines, or one long line) is
            // looked at from `scan` on, where its own first byte, or more blank lines, follow.
            let mut at = rec
                .position()
                .map_or(scan, |p| usize::try_from(p.byte()).unwrap_or(scan))
                .max(scan);
            while matches!(window.byte_at(at), Some(b'\r' | b'\n')) {
                at += 1;
            }
            line += window.newlines_to(at);
            let line = line + 1;
            if rec.len() == 1 && rec.get(0).is_some_and(<[u8]>::is_empty) {
                continue; // a blank line
            }
            if rec.len() < self.headers.len() {
                out.short_rows += 1;
                if out.short_lines.len() < 5 {
                    out.short_lines.push(line);
                }
            }
            out.lines.push(line);
            // mavlogdump does not quote a text with commas (`MSG.Message`, `STATUSTEXT.text`):
            // the cells a row has beyond the header are the text's, and the columns after it
            // are that many cells further on. The cells are trimmed, so the text is joined
            // back with `, ` (as autopilot messages write a comma): a comma logged without the
            // space after it reads with one.
            let extra = rec.len().saturating_sub(self.headers.len());
            let text_at = specs
                .iter()
                .find(|s| s.1 == CellKind::Text)
                .map(|s| s.0)
                .filter(|_| extra > 0);
            for (k, &(idx, kind)) in specs.iter().enumerate() {
                if kind == CellKind::Text {
                    let cells: Vec<&[u8]> =
                        (idx..=idx + extra).filter_map(|i| rec.get(i)).collect();
                    out.text[k].push(clean_text(&cells.join(&b", "[..])));
                    out.values[k].push(f64::NAN);
                    continue;
                }
                let idx = match text_at {
                    Some(t) if idx > t => idx + extra,
                    _ => idx,
                };
                let value = match rec.get(idx) {
                    None => None,
                    Some([]) => None,
                    Some(_) if kind == CellKind::Presence => continue,
                    Some(cell) => Some(self.parse_cell(cell, kind, line, idx)?),
                };
                if kind == CellKind::Presence {
                    out.empty[k] += 1;
                    continue;
                }
                let v = match value {
                    None => {
                        out.empty[k] += 1;
                        f64::NAN
                    }
                    Some(v) if !v.is_finite() => {
                        out.non_finite[k] += 1;
                        f64::NAN
                    }
                    Some(v) => v,
                };
                out.values[k].push(v);
            }
        }
        // An estimate far too high (first lines much shorter than the rest) gives back the
        // capacity not used.
        let rows = out.lines.len();
        if out.lines.capacity() > rows + rows / 8 + 1024 {
            out.lines.shrink_to_fit();
            out.values.iter_mut().for_each(Vec::shrink_to_fit);
        }
        Ok(out)
    }

    fn parse_cell(&self, cell: &[u8], kind: CellKind, line: u64, idx: usize) -> Result<f64> {
        let mut point = [0u8; 64];
        let cell = if self.decimal_comma && kind == CellKind::Number {
            if is_point_number(cell) {
                return Err(Error::input(
                    self.name,
                    Some(line),
                    Some(&self.headers[idx]),
                    format!(
                        "`{}` has a decimal point, but this `;`-separated table writes numbers with a decimal comma (e.g. `1,5`): is the point a thousands separator? Export the file with one convention",
                        String::from_utf8_lossy(cell)
                    ),
                ));
            }
            match cell.iter().position(|&b| b == b',') {
                Some(i) if cell.len() <= point.len() && is_decimal_comma_number(cell) => {
                    point[..cell.len()].copy_from_slice(cell);
                    point[i] = b'.';
                    &point[..cell.len()]
                }
                _ => cell,
            }
        } else {
            cell
        };
        let parsed = match kind {
            CellKind::Number => parse_number(cell),
            CellKind::ClockTime => parse_clock_time(cell),
            CellKind::Date => parse_date(cell),
            CellKind::Text | CellKind::Presence => Some(f64::NAN),
        };
        parsed.ok_or_else(|| {
            let mut text = String::from_utf8_lossy(cell).into_owned();
            if text.chars().count() > 40 {
                text = text.chars().take(40).collect::<String>() + "…";
            }
            let expected = match kind {
                CellKind::Number if is_decimal_comma_number(cell) => {
                    "not a number (a decimal comma? only a `;`-separated table whose numbers mostly have one is read with decimal commas)"
                }
                CellKind::Number => "not a number",
                CellKind::ClockTime => "not a clock time H:MM:SS",
                CellKind::Date | CellKind::Presence | CellKind::Text => {
                    "not a date M/D/YYYY or YYYY-MM-DD"
                }
            };
            Error::input(
                self.name,
                Some(line),
                Some(&self.headers[idx]),
                format!("{expected}: `{text}`"),
            )
        })
    }
}

/// How many bytes [`Window`] reads from a streamed file at a time.
const CHUNK: usize = 64 * 1024;

/// How many bytes the csv reader buffers ([`reader`]'s capacity).
const CSV_BUFFER: usize = 64 * 1024;

/// How many bytes before the last one handed to the csv reader a [`Window`] keeps: what the
/// csv reader may still hold in its buffer, and more, so that the start of the record being
/// read is still there to count lines up to.
const KEEP: usize = 4 * CSV_BUFFER;

/// The longest line a table may have, in bytes (1 MiB): far beyond any real log's row (the
/// widest export in `tests/data` has lines of about 1 KB), and small enough that a file of one
/// endless line (of commas, of digits) is refused after reading this much instead of being held
/// in memory whole. A header line longer than this, or a data line, is an error naming the
/// file, the line and its byte offset.
pub(crate) const MAX_LINE: usize = 1 << 20;

/// The most columns a header may have: a table of more is refused before a name is made for
/// each column (the widest real export has about 70; `tests/corpus/bad` reads one of 3 002).
pub(crate) const MAX_COLUMNS: usize = 10_000;

/// The body of a table as the csv reader reads it: the bytes in memory (the whole body, or the
/// first part of a streamed file), then, for a streamed file, the rest read in chunks. It keeps
/// the last [`KEEP`] bytes handed out (and drops what is before them, counting its new lines
/// first), so that line numbers come from byte offsets as they would over the whole text while
/// at most about `KEEP + CHUNK` bytes of a streamed file are held. A line longer than
/// [`MAX_LINE`] stops the read with an error ([`Window::too_long`]).
pub(crate) struct Window<'a> {
    /// Bytes from body offset `start` on.
    buf: Cow<'a, [u8]>,
    start: usize,
    /// Index in `buf` of the next byte the csv reader gets.
    given: usize,
    /// Body offset up to which the new lines have been counted (never before `start`).
    counted_to: usize,
    /// The new lines before `counted_to`.
    count: u64,
    /// How many of them [`Window::newlines_to`] has returned.
    reported: u64,
    /// Body offset of the start of the line the last byte handed out is on.
    line_start: usize,
    /// Body offset of the start of a line longer than [`MAX_LINE`], once one was met.
    pub too_long: Option<usize>,
    /// The rest of a streamed file; `None` once read to its end.
    rest: Option<Box<dyn Read + 'a>>,
}

impl<'a> Window<'a> {
    fn new(buf: Cow<'a, [u8]>, rest: Option<Box<dyn Read + 'a>>) -> Window<'a> {
        Window {
            buf,
            start: 0,
            given: 0,
            counted_to: 0,
            count: 0,
            reported: 0,
            line_start: 0,
            too_long: None,
            rest,
        }
    }

    /// Counts the new lines up to body offset `at` (at most the end of the bytes held).
    fn count_to(&mut self, at: usize) {
        let end = at.min(self.start + self.buf.len());
        if end > self.counted_to {
            let from = self.counted_to - self.start;
            self.count += self.buf[from..end - self.start]
                .iter()
                .filter(|&&b| b == b'\n')
                .count() as u64;
            self.counted_to = end;
        }
    }

    /// Reads the next chunk of the rest (after dropping the bytes more than [`KEEP`] before the
    /// next one to hand out); false at the end of the file.
    fn refill(&mut self) -> std::io::Result<bool> {
        if self.rest.is_none() {
            return Ok(false);
        }
        let drop_to = (self.start + self.given).saturating_sub(KEEP);
        if drop_to > self.start {
            self.count_to(drop_to);
            let done = drop_to - self.start;
            self.buf.to_mut().drain(..done);
            self.start = drop_to;
            self.given -= done;
        }
        let Some(rest) = self.rest.as_mut() else {
            return Ok(false);
        };
        // `read_to_end` fills the spare capacity without zeroing it first.
        let n = (&mut *rest)
            .take(CHUNK as u64)
            .read_to_end(self.buf.to_mut())?;
        if n == 0 {
            self.rest = None;
        }
        Ok(n > 0)
    }

    /// The byte at body offset `at`, `None` past the end (or before the bytes held).
    fn byte_at(&mut self, at: usize) -> Option<u8> {
        while at >= self.start + self.buf.len() {
            if !self.refill().ok()? {
                return None;
            }
        }
        self.buf.get(at.checked_sub(self.start)?).copied()
    }

    /// The new lines from the last offset asked for to `at` (at most the end of the bytes
    /// read). Exact for every record that starts within [`KEEP`] bytes of the read position,
    /// which is every record on one line (no new line lies between its start and the bytes
    /// dropped); for a quoted cell spanning lines over more than that, the line of a later part
    /// of the record.
    fn newlines_to(&mut self, at: usize) -> u64 {
        self.count_to(at);
        let n = self.count - self.reported;
        self.reported = self.count;
        n
    }

    /// The body offset up to which the lines have been counted.
    fn scanned(&self) -> usize {
        self.counted_to
    }

    /// About how many rows a body of `len` bytes has, from the length of its first lines
    /// (0 when unknown).
    fn row_estimate(&self, len: usize) -> usize {
        let head = &self.buf[..self.buf.len().min(SNIFF_BYTES)];
        let lines = head.iter().filter(|&&b| b == b'\n').count();
        if lines < 2 || len == 0 {
            return 0;
        }
        // 2 % more than that, for the lines that are shorter than the first ones.
        (len as f64 / head.len() as f64 * lines as f64 * 1.02) as usize + 16
    }
}

impl std::fmt::Debug for Window<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Window(at {}, {} bytes held)",
            self.start,
            self.buf.len()
        )
    }
}

impl Read for Window<'_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        if self.given == self.buf.len() && !self.refill()? {
            return Ok(0);
        }
        let n = out.len().min(self.buf.len() - self.given);
        let bytes = &self.buf[self.given..self.given + n];
        let at = self.start + self.given;
        if let Some(i) = bytes.iter().rposition(|&b| b == b'\n') {
            self.line_start = at + i + 1;
        }
        if at + n - self.line_start > MAX_LINE {
            self.too_long = Some(self.line_start);
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("a line longer than {MAX_LINE} bytes"),
            ));
        }
        out[..n].copy_from_slice(bytes);
        self.given += n;
        Ok(n)
    }
}

/// [`HeadScan`] in one call on a whole head: its specification, which the tests hold it to.
#[cfg(test)]
pub(crate) fn head_is_enough(head: &[u8]) -> bool {
    if utf16_bom(head).is_some() {
        return false;
    }
    let body = head.strip_prefix(BOM).unwrap_or(head);
    let Some(start) = body.iter().position(|b| !b.is_ascii_whitespace()) else {
        return body.len() > MAX_LINE;
    };
    if start > MAX_LINE {
        return true;
    }
    let line = &body[start..];
    match line.iter().position(|&b| b == b'\n') {
        Some(_) => line.len() >= SNIFF_BYTES,
        None => line.len() > MAX_LINE,
    }
}

/// Whether the first bytes of a file are enough for [`Table::open_stream`] to sniff its format
/// as it would from the whole file: the header line complete and [`SNIFF_BYTES`] after its start
/// (the decimal-comma detection reads that much), past any byte-order mark and blank lines; or
/// enough to refuse it: more than [`MAX_LINE`] blank bytes, or a header line longer than that.
/// So a file's recognition never reads more than about `2 × MAX_LINE + SNIFF_BYTES` bytes,
/// whatever its length. Never for UTF-16 text, which is decoded whole.
///
/// The head only grows (a stream read call by call), and the scan carries on from the bytes it
/// has already looked at: asking after every read examines each byte of the head once, however
/// small the reads are. (Asking about the whole head again after each read was quadratic: a
/// 12 KB file fed one byte per call took 2 s, and a 2 MiB head would take hours.)
#[derive(Debug, Default)]
pub(crate) struct HeadScan {
    /// Bytes of the head looked at so far (each one once).
    pub(crate) examined: usize,
    /// Head index up to which the blanks (then the header line) have been scanned.
    scanned: usize,
    /// Head index of the first byte that is not blank, once met.
    start: Option<usize>,
    /// Whether the header line's new line has been met.
    line_ended: bool,
}

impl HeadScan {
    /// Whether `head` (the head of the last call with bytes added at its end) is enough, as
    /// the whole head would be answered in one call.
    pub(crate) fn enough(&mut self, head: &[u8]) -> bool {
        // The marks decide where the body starts; until three bytes are in, no answer is yes.
        if head.len() < BOM.len() || utf16_bom(head).is_some() {
            return false;
        }
        let skip = if head.starts_with(BOM) { BOM.len() } else { 0 };
        self.scanned = self.scanned.max(skip);
        let start = match self.start {
            Some(s) => s,
            None => {
                let from = self.scanned;
                let found = head[from..].iter().position(|b| !b.is_ascii_whitespace());
                self.examined += found.map_or(head.len() - from, |i| i + 1);
                match found {
                    None => {
                        self.scanned = head.len();
                        return head.len() - skip > MAX_LINE;
                    }
                    Some(i) => {
                        // The start is not blank, so not the header line's new line.
                        self.start = Some(from + i);
                        self.scanned = from + i + 1;
                        from + i
                    }
                }
            }
        };
        if start - skip > MAX_LINE {
            return true;
        }
        let line_len = head.len() - start;
        if !self.line_ended {
            let from = self.scanned;
            let found = head[from..].iter().position(|&b| b == b'\n');
            self.examined += found.map_or(head.len() - from, |i| i + 1);
            match found {
                None => {
                    self.scanned = head.len();
                    return line_len > MAX_LINE;
                }
                Some(i) => {
                    self.scanned = from + i + 1;
                    self.line_ended = true;
                }
            }
        }
        line_len >= SNIFF_BYTES
    }
}

fn reader(body: Window<'_>, delimiter: u8) -> csv::Reader<Window<'_>> {
    csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .buffer_capacity(CSV_BUFFER)
        .from_reader(body)
}

/// A size in bytes as words: `1 MiB` for whole MiB, else bytes.
fn bytes_text(n: usize) -> String {
    if n % (1 << 20) == 0 {
        format!("{} MiB", n >> 20)
    } else {
        format!("{n} bytes")
    }
}

/// The error for a line longer than [`MAX_LINE`], starting at byte `offset` of the file.
fn line_too_long(name: &str, line: u64, offset: usize) -> Error {
    Error::input(
        name,
        Some(line),
        None,
        format!(
            "the line starting at byte offset {offset} is longer than {}: not a CSV table row (altfuse refuses lines that long)",
            bytes_text(MAX_LINE)
        ),
    )
}

fn csv_error(name: &str, e: &csv::Error) -> Error {
    let line = e.position().map(|p| p.line());
    Error::input(name, line, None, format!("unreadable CSV: {e}"))
}

/// The separator with the most occurrences in the header line (`,` when there is none).
fn detect_delimiter(line: &[u8]) -> u8 {
    let count = |d: u8| line.iter().filter(|&&b| b == d).count();
    [b',', b';', b'\t']
        .into_iter()
        .max_by_key(|&d| (count(d), d == b','))
        .unwrap_or(b',')
}

/// Parses a decimal number from ASCII bytes (`f64::from_str` syntax, which includes `nan`/`inf`).
pub(crate) fn parse_number(cell: &[u8]) -> Option<f64> {
    std::str::from_utf8(cell).ok()?.parse::<f64>().ok()
}

/// `H:MM[:SS[.fff]]` with an optional `AM`/`PM` suffix → seconds after midnight.
pub(crate) fn parse_clock_time(cell: &[u8]) -> Option<f64> {
    let text = std::str::from_utf8(cell).ok()?.trim();
    let upper = text.to_ascii_uppercase();
    let (clock, meridiem) = if let Some(t) = upper.strip_suffix("AM") {
        (t.trim(), Some(false))
    } else if let Some(t) = upper.strip_suffix("PM") {
        (t.trim(), Some(true))
    } else {
        (upper.as_str(), None)
    };
    let mut parts = clock.split(':');
    let h: u32 = parts.next()?.trim().parse().ok()?;
    let m: u32 = parts.next()?.trim().parse().ok()?;
    let s: f64 = match parts.next() {
        Some(s) => s.trim().parse().ok()?,
        None => 0.0,
    };
    if parts.next().is_some() || m > 59 || !(0.0..61.0).contains(&s) {
        return None;
    }
    let h = match meridiem {
        None if h < 24 => h,
        Some(pm) if (1..=12).contains(&h) => (h % 12) + if pm { 12 } else { 0 },
        _ => return None,
    };
    Some(f64::from(h * 3600 + m * 60) + s)
}

/// `M/D/YYYY` or `YYYY-MM-DD` → days since 1970-01-01 (proleptic Gregorian).
pub(crate) fn parse_date(cell: &[u8]) -> Option<f64> {
    let text = std::str::from_utf8(cell).ok()?.trim();
    let nums: Vec<i64> = text
        .split(['/', '-'])
        .map(|p| p.trim().parse().ok())
        .collect::<Option<_>>()?;
    let (y, m, d) = match (nums.as_slice(), text.contains('/')) {
        ([m, d, y], true) => (*y, *m, *d),
        ([y, m, d], false) => (*y, *m, *d),
        _ => return None,
    };
    if !(1..=12).contains(&m) || !(1..=31).contains(&d) || !(1900..=2200).contains(&y) {
        return None;
    }
    Some(days_from_civil(y, m, d) as f64)
}

/// Days from 1970-01-01 to a civil date (H. Hinnant's algorithm).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_all(name: &str, text: &[u8]) -> Result<(Vec<String>, Columns)> {
        let t = Table::open(name, text)?;
        let specs: Vec<_> = (0..t.headers.len())
            .map(|i| (i, CellKind::Number))
            .collect();
        let c = t.read(&specs)?;
        Ok((t.headers.clone(), c))
    }

    #[test]
    fn reads_numbers_with_empty_and_nan_cells() {
        let (h, c) = read_all("a.csv", b"t,x,y\n1,2.5,\n2,nan,-3e2\n").unwrap();
        assert_eq!(h, ["t", "x", "y"]);
        assert_eq!(c.rows(), 2);
        assert_eq!(c.lines, [2, 3]);
        assert_eq!(c.values[0], [1.0, 2.0]);
        assert_eq!(c.values[1][0], 2.5);
        assert!(c.values[1][1].is_nan());
        assert!(c.values[2][0].is_nan());
        assert_eq!(c.values[2][1], -300.0);
        assert_eq!(c.empty, [0, 0, 1]);
        assert_eq!(c.non_finite, [0, 1, 0]);
    }

    #[test]
    fn bom_crlf_spaces_and_semicolons() {
        let (h, c) =
            read_all("b.csv", b"\xEF\xBB\xBFtime; alt \r\n0.5; 12\r\n1.0 ;13\r\n").unwrap();
        assert_eq!(h, ["time", "alt"]);
        assert_eq!(c.values, [vec![0.5, 1.0], vec![12.0, 13.0]]);
        assert_eq!(c.lines, [2, 3]);
        let t = Table::open("b.csv", b"\xEF\xBB\xBFa\tb\n1\t2\n").unwrap();
        assert!(t.had_bom);
        assert_eq!(t.delimiter, b'\t');
    }

    #[test]
    fn non_numeric_cell_names_file_line_and_column() {
        let err = read_all("log_BARO.csv", b"TimeUS,Press\n1,101000\n2,abc\n")
            .unwrap_err()
            .to_string();
        assert_eq!(
            err,
            "log_BARO.csv, line 3, column `Press`: not a number: `abc`"
        );
    }

    #[test]
    fn only_requested_columns_are_parsed() {
        let text = b"mode,t\nLOITER,1\nAUTO,2\n";
        let t = Table::open("m.csv", text).unwrap();
        let c = t.read(&[(1, CellKind::Number)]).unwrap();
        assert_eq!(c.values[0], [1.0, 2.0]);
        let t = Table::open("m.csv", text).unwrap();
        assert!(t.read(&[(0, CellKind::Number)]).is_err());
    }

    #[test]
    fn short_rows_and_blank_lines() {
        let (_, c) = read_all("s.csv", b"a,b,c\n1,2,3\n\n4,5\n").unwrap();
        assert_eq!(c.rows(), 2);
        assert_eq!(c.short_rows, 1);
        assert!(c.values[2][1].is_nan());
        assert_eq!(c.lines, [2, 4]);
        // Blank lines before the header, CRLF, and a quoted cell spanning two lines.
        let (_, c) = read_all("q.csv", b"\r\n\r\na,b\r\n1,\" 2\r\n\"\r\n\r\n3,4\r\n")
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(c.lines, [4, 7]);
        let err = read_all("q.csv", b"\n\na,b\r\n1,2\r\n3,zz\r\n")
            .unwrap_err()
            .to_string();
        assert!(err.contains("line 5") && err.contains("`b`"), "{err}");
    }

    #[test]
    fn empty_binary_and_header_only() {
        let e = Table::open("e.csv", b"").unwrap_err().to_string();
        assert!(e.contains("e.csv") && e.contains("empty"), "{e}");
        assert!(Table::open("e.csv", b" \n\r\n").is_err());
        let garbage: Vec<u8> = (0..=255u8).cycle().take(3000).collect();
        let e = Table::open("g.csv", &garbage).unwrap_err().to_string();
        assert!(e.contains("binary"), "{e}");
        let (_, c) = read_all("h.csv", b"timestamp,alt\n").unwrap();
        assert_eq!(c.rows(), 0);
    }

    #[test]
    fn clock_times_and_dates() {
        assert_eq!(
            parse_clock_time(b"4:44:08 "),
            Some(4.0 * 3600.0 + 44.0 * 60.0 + 8.0)
        );
        assert_eq!(
            parse_clock_time(b"4:44:08 PM"),
            Some(16.0 * 3600.0 + 44.0 * 60.0 + 8.0)
        );
        assert_eq!(parse_clock_time(b"12:00:00 AM"), Some(0.0));
        assert_eq!(parse_clock_time(b"23:59:59.5"), Some(86_399.5));
        assert_eq!(parse_clock_time(b"13:00:00 PM"), None);
        assert_eq!(parse_clock_time(b"4:61:00"), None);
        assert_eq!(parse_clock_time(b"abc"), None);
        assert_eq!(parse_date(b"1/1/1970"), Some(0.0));
        assert_eq!(parse_date(b"9/17/2018"), Some(17_791.0));
        assert_eq!(parse_date(b"2018-09-17"), Some(17_791.0));
        assert_eq!(parse_date(b"17/9/2018"), None);
    }

    /// Gives one byte per read, so that every byte is a chunk boundary of the [`Window`].
    struct Bytewise<'a>(&'a [u8]);

    impl Read for Bytewise<'_> {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            match (self.0.split_first(), out.first_mut()) {
                (Some((&b, rest)), Some(o)) => {
                    *o = b;
                    self.0 = rest;
                    Ok(1)
                }
                _ => Ok(0),
            }
        }
    }

    #[test]
    fn a_streamed_table_reads_as_from_memory() {
        let texts: [&[u8]; 5] = [
            b"t,x,y\n1,2.5,\n2,nan,-3e2\n",
            b"\xEF\xBB\xBFtime; alt \r\n0.5; 12\r\n1.0 ;13\r\n",
            b"\r\n\r\na,b\r\n1,\" 2\r\n\"\r\n\r\n3,4\r\n",
            b"\n\na,b\r\n1,2\r\n3,zz\r\n",
            b"a,b,c\n1,2,3\n\n4,5\n\r\n\n6,7,8",
        ];
        let all = |t: &Table| -> Vec<(usize, CellKind)> {
            (0..t.headers.len())
                .map(|i| (i, CellKind::Number))
                .collect()
        };
        let show = |r: Result<Columns>| match r {
            Ok(c) => format!(
                "{:?} {:?} {:?} {:?} {} {:?}",
                c.values
                    .iter()
                    .map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                    .collect::<Vec<_>>(),
                c.lines,
                c.empty,
                c.non_finite,
                c.short_rows,
                c.short_lines
            ),
            Err(e) => e.to_string(),
        };
        for text in texts {
            let t = Table::open("s.csv", text).unwrap();
            let expected = show(t.read(&all(&t)));
            // The head ends anywhere after the header line (the sniffing needs that line).
            let start = text.iter().position(|&b| b == b'a').unwrap_or(0);
            let header_end =
                start + text[start..].iter().position(|&b| b == b'\n').unwrap_or(0) + 1;
            for cut in header_end..=text.len() {
                let s = Table::open_stream(
                    "s.csv",
                    text[..cut].to_vec(),
                    Box::new(Bytewise(&text[cut..])),
                    text.len(),
                )
                .unwrap();
                assert_eq!(s.headers, t.headers);
                assert_eq!(s.decimal_comma, t.decimal_comma);
                assert_eq!(show(s.read(&all(&s))), expected, "{text:?} cut at {cut}");
            }
        }
    }

    #[test]
    fn binary_detection() {
        assert!(looks_binary(b"ULog\x01\x12\x35\x01\x00"));
        assert!(!looks_binary(b"a,b\r\n1,2\n"));
    }
}
