//! A table's rows: [`Table::read`] parses the requested columns of every data row, counting
//! the empty, non-finite and short ones; a cell that is not what its column holds is an error
//! naming the file, the line and the column.

use super::cells::{
    clean_text, is_decimal_comma_number, is_point_number, parse_clock_time, parse_date,
    parse_number,
};
use super::stream::line_too_long;
use super::{csv_error, CellKind, Columns, Progress, Rows, Table};
use crate::error::{Error, Result};

impl Table<'_> {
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
