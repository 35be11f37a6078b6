//! A table's body streamed from a reader: the [`Window`] the csv reader reads through (a few
//! chunks held, lines counted, an endless line refused), and the [`HeadScan`] that says how
//! much of a file's start is enough to recognise it.

use super::encoding::{utf16_bom, BOM};
use crate::error::Error;
use std::borrow::Cow;
use std::io::Read;

/// How much of a table's start its format is recognised from (the decimal comma, the row
/// estimate): a streamed file is read this far before it is opened ([`HeadScan`]).
pub(crate) const SNIFF_BYTES: usize = 64 * 1024;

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
    pub(super) fn new(buf: Cow<'a, [u8]>, rest: Option<Box<dyn Read + 'a>>) -> Window<'a> {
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
    pub(super) fn byte_at(&mut self, at: usize) -> Option<u8> {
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
    pub(super) fn newlines_to(&mut self, at: usize) -> u64 {
        self.count_to(at);
        let n = self.count - self.reported;
        self.reported = self.count;
        n
    }

    /// The body offset up to which the lines have been counted.
    pub(super) fn scanned(&self) -> usize {
        self.counted_to
    }

    /// About how many rows a body of `len` bytes has, from the length of its first lines
    /// (0 when unknown).
    pub(super) fn row_estimate(&self, len: usize) -> usize {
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
///
/// [`Table::open_stream`]: super::Table::open_stream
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

pub(super) fn reader(body: Window<'_>, delimiter: u8) -> csv::Reader<Window<'_>> {
    csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .buffer_capacity(CSV_BUFFER)
        .from_reader(body)
}

/// A size in bytes as words: `1 MiB` for whole MiB, else bytes.
pub(super) fn bytes_text(n: usize) -> String {
    if n % (1 << 20) == 0 {
        format!("{} MiB", n >> 20)
    } else {
        format!("{n} bytes")
    }
}

/// The error for a line longer than [`MAX_LINE`], starting at byte `offset` of the file.
pub(super) fn line_too_long(name: &str, line: u64, offset: usize) -> Error {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Result;
    use crate::logs::table::{CellKind, Columns, Table};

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
}
