//! A small PX4 ULog writer (<https://docs.px4.io/main/en/dev_log/ulog_file_format.html>), for
//! the synthetic flight: the 16-byte header (`ULog` magic, version 1, start time), the flag bits,
//! then records of `u16` payload size, `u8` type and payload, little-endian as PX4 writes them.
//! Definitions (`F` formats, `I` info, `P` parameters) come before the first `A` subscription;
//! data (`D`), logged strings (`L`) and sync records (`S`) follow, as PX4's logger orders them.
use std::io::{self, Write};

/// One field of a format: its ULog type (`uint64_t`, `float`, `uint8_t[3]`, …) and name.
pub type Field<'a> = (&'a str, &'a str);

/// The byte size of a ULog base type, `None` for a nested type (not written here).
fn type_size(ty: &str) -> Option<usize> {
    let (base, count) = match ty.split_once('[') {
        Some((b, n)) => (b, n.trim_end_matches(']').parse().ok()?),
        None => (ty, 1),
    };
    let one = match base {
        "int8_t" | "uint8_t" | "bool" | "char" => 1,
        "int16_t" | "uint16_t" => 2,
        "int32_t" | "uint32_t" | "float" => 4,
        "int64_t" | "uint64_t" | "double" => 8,
        _ => return None,
    };
    Some(one * count)
}

/// Writes a ULog file record by record.
pub struct UlogWriter<W: Write> {
    out: W,
    /// The size of each subscribed message id's `D` payload (without the id, trailing padding
    /// left out as PX4's logger leaves it out), checked on every write.
    sizes: Vec<usize>,
    formats: Vec<(String, usize)>,
    /// Bytes written so far.
    pub bytes: u64,
}

impl<W: Write> UlogWriter<W> {
    /// Starts a file: the header with the log's start time (µs) and the flag bits (none set).
    pub fn new(mut out: W, start_us: u64) -> io::Result<Self> {
        out.write_all(b"ULog\x01\x12\x35\x01")?;
        out.write_all(&start_us.to_le_bytes())?;
        let mut w = UlogWriter {
            out,
            sizes: Vec::new(),
            formats: Vec::new(),
            bytes: 16,
        };
        // 'B': compat flags [8], incompat flags [8], appended offsets [3] (no appended data).
        w.record(b'B', &[0; 40])?;
        Ok(w)
    }

    fn record(&mut self, ty: u8, payload: &[u8]) -> io::Result<()> {
        let n = u16::try_from(payload.len())
            .map_err(|_| io::Error::other("a ULog record longer than 65535 bytes"))?;
        self.out.write_all(&n.to_le_bytes())?;
        self.out.write_all(&[ty])?;
        self.out.write_all(payload)?;
        self.bytes += 3 + payload.len() as u64;
        Ok(())
    }

    /// An `F` record: `name:type field;type field;…`.
    pub fn format(&mut self, name: &str, fields: &[Field]) -> io::Result<()> {
        let mut text = format!("{name}:");
        let mut size = 0;
        let mut unpadded = 0;
        for (ty, field) in fields {
            text.push_str(&format!("{ty} {field};"));
            size += type_size(ty).ok_or_else(|| io::Error::other(format!("type {ty}")))?;
            if !field.starts_with("_padding") {
                unpadded = size;
            }
        }
        self.formats.push((name.to_owned(), unpadded));
        self.record(b'F', text.as_bytes())
    }

    /// An `I` record: `u8` key length, `type key`, the value's bytes.
    pub fn info(&mut self, ty: &str, key: &str, value: &[u8]) -> io::Result<()> {
        let k = format!("{ty} {key}");
        let mut p = vec![k.len() as u8];
        p.extend_from_slice(k.as_bytes());
        p.extend_from_slice(value);
        self.record(b'I', &p)
    }

    /// An `I` record of a string (`char[n]`).
    pub fn info_str(&mut self, key: &str, value: &str) -> io::Result<()> {
        self.info(&format!("char[{}]", value.len()), key, value.as_bytes())
    }

    /// A `P` record of a `float` parameter.
    pub fn param_f32(&mut self, key: &str, v: f32) -> io::Result<()> {
        self.info_like(b'P', "float", key, &v.to_le_bytes())
    }

    /// A `P` record of an `int32_t` parameter.
    pub fn param_i32(&mut self, key: &str, v: i32) -> io::Result<()> {
        self.info_like(b'P', "int32_t", key, &v.to_le_bytes())
    }

    fn info_like(&mut self, ty: u8, t: &str, key: &str, value: &[u8]) -> io::Result<()> {
        let k = format!("{t} {key}");
        let mut p = vec![k.len() as u8];
        p.extend_from_slice(k.as_bytes());
        p.extend_from_slice(value);
        self.record(ty, &p)
    }

    /// An `A` record: subscribes instance `multi_id` of format `name` as message id `msg_id`
    /// (ids are given in order, from 0).
    pub fn add_logged(&mut self, multi_id: u8, msg_id: u16, name: &str) -> io::Result<()> {
        let size = self
            .formats
            .iter()
            .find(|(n, _)| n == name)
            .map(|f| f.1)
            .ok_or_else(|| io::Error::other(format!("no format {name}")))?;
        if usize::from(msg_id) != self.sizes.len() {
            return Err(io::Error::other("message ids are given in order"));
        }
        self.sizes.push(size);
        let mut p = vec![multi_id];
        p.extend_from_slice(&msg_id.to_le_bytes());
        p.extend_from_slice(name.as_bytes());
        self.record(b'A', &p)
    }

    /// A `D` record of message id `msg_id`; `data` is the topic's bytes without trailing padding.
    pub fn data(&mut self, msg_id: u16, data: &[u8]) -> io::Result<()> {
        if self.sizes.get(usize::from(msg_id)) != Some(&data.len()) {
            return Err(io::Error::other(format!(
                "message id {msg_id}: {} bytes of data, the format has {:?}",
                data.len(),
                self.sizes.get(usize::from(msg_id))
            )));
        }
        self.out.write_all(&(data.len() as u16 + 2).to_le_bytes())?;
        self.out.write_all(b"D")?;
        self.out.write_all(&msg_id.to_le_bytes())?;
        self.out.write_all(data)?;
        self.bytes += 5 + data.len() as u64;
        Ok(())
    }

    /// An `L` record: a logged string at `level` (`b'6'` info, `b'4'` warning) and time (µs).
    pub fn logging(&mut self, level: u8, t_us: u64, text: &str) -> io::Result<()> {
        let mut p = vec![level];
        p.extend_from_slice(&t_us.to_le_bytes());
        p.extend_from_slice(text.as_bytes());
        self.record(b'L', &p)
    }

    /// An `S` record (the sync magic).
    pub fn sync(&mut self) -> io::Result<()> {
        self.record(b'S', &[0x2F, 0x73, 0x13, 0x20, 0x25, 0x0C, 0xBB, 0x12])
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Little-endian bytes of a record's fields, appended in order.
#[derive(Default)]
pub struct Bytes(pub Vec<u8>);

impl Bytes {
    /// Empties the buffer for the next record.
    pub fn clear(&mut self) -> &mut Self {
        self.0.clear();
        self
    }
    /// Appends a `uint64_t`.
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Appends a `uint32_t`.
    pub fn u32(&mut self, v: u32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Appends an `int32_t`.
    pub fn i32(&mut self, v: i32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Appends a `float`.
    pub fn f32(&mut self, v: f64) -> &mut Self {
        self.0.extend_from_slice(&(v as f32).to_le_bytes());
        self
    }
    /// Appends a `double`.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    /// Appends a `uint8_t` or `bool`.
    pub fn u8(&mut self, v: u8) -> &mut Self {
        self.0.push(v);
        self
    }
}
