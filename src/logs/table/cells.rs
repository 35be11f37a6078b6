//! The cells of a table: the separator, numbers written with a decimal comma, numbers, clock
//! times, dates, and text as it is kept.

use super::stream::SNIFF_BYTES;

/// The longest text cell kept (characters); a longer one is cut and ends with `…`.
pub(super) const MAX_TEXT: usize = 200;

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

/// Whether a cell is a number written with a decimal comma: optional sign, digits, one comma,
/// digits, an optional exponent, and no point.
pub(super) fn is_decimal_comma_number(cell: &[u8]) -> bool {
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
pub(super) fn is_point_number(cell: &[u8]) -> bool {
    cell.contains(&b'.') && parse_number(cell.trim_ascii()).is_some_and(f64::is_finite)
}

/// Whether the first rows of a `;`-separated body (after its header line) write numbers with a
/// decimal comma: more cells like `1,5` than cells like `1.5` in the first [`SNIFF_BYTES`] (the
/// cells with a point are then errors that name their line and column).
pub(super) fn detect_decimal_comma(body: &[u8], delimiter: u8) -> bool {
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

/// The separator with the most occurrences in the header line (`,` when there is none).
pub(super) fn detect_delimiter(line: &[u8]) -> u8 {
    let count = |d: u8| line.iter().filter(|&&b| b == d).count();
    [b',', b';', b'\t']
        .into_iter()
        .max_by_key(|&d| (count(d), d == b','))
        .unwrap_or(b',')
}

/// Parses a decimal number from ASCII bytes (`f64::from_str` syntax, which includes `nan`/`inf`).
pub(super) fn parse_number(cell: &[u8]) -> Option<f64> {
    std::str::from_utf8(cell).ok()?.parse::<f64>().ok()
}

/// `H:MM[:SS[.fff]]` with an optional `AM`/`PM` suffix → seconds after midnight.
pub(super) fn parse_clock_time(cell: &[u8]) -> Option<f64> {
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
pub(super) fn parse_date(cell: &[u8]) -> Option<f64> {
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
}
