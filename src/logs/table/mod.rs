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

mod cells;
mod encoding;
mod read;
mod stream;

use crate::error::{Error, Result};
pub(crate) use cells::clean_text;
use cells::{detect_decimal_comma, detect_delimiter};
use encoding::{decode_utf16, BOM};
pub(crate) use encoding::{looks_binary, utf16_bom, Endian};
use std::borrow::Cow;
use std::cell::RefCell;
use std::io::Read;
#[cfg(test)]
pub(crate) use stream::head_is_enough;
use stream::{bytes_text, line_too_long, reader};
pub(crate) use stream::{HeadScan, Window, MAX_LINE, SNIFF_BYTES};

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
    ///
    /// [`MAX_TEXT`]: cells::MAX_TEXT
    Text,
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
}

/// The most columns a header may have: a table of more is refused before a name is made for
/// each column (the widest real export has about 70; `tests/corpus/bad` reads one of 3 002).
pub(crate) const MAX_COLUMNS: usize = 10_000;

fn csv_error(name: &str, e: &csv::Error) -> Error {
    let line = e.position().map(|p| p.line());
    Error::input(name, line, None, format!("unreadable CSV: {e}"))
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
}
