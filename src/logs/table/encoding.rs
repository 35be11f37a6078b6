//! The bytes of a file as text: binary data recognised, a UTF-8 byte-order mark, UTF-16
//! (either byte order, by its byte-order mark) decoded to UTF-8.

use crate::error::{Error, Result};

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

pub(super) const BOM: &[u8] = b"\xEF\xBB\xBF";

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
pub(super) fn decode_utf16(name: &str, bytes: &[u8], endian: Endian) -> Result<String> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_detection() {
        assert!(looks_binary(b"ULog\x01\x12\x35\x01\x00"));
        assert!(!looks_binary(b"a,b\r\n1,2\n"));
    }
}
