//! CSV export of runs: the one writer behind `altfuse simulate` and the dashboard's download,
//! so both give the same bytes for the same parameters.
//!
//! Numbers are written in their shortest round-trip form ([`push_number`]), so reading them back
//! gives the exact f64 values.

use crate::error::{Error, Result};
use crate::simulation::Run;
use std::io::Write;

/// The columns of a simulation CSV, in order: first the fixed contract columns of the CLI, then
/// the extra ones (`baro_pressure` in Pa, the smoothed state and its P_hh, each sensor's NIS).
pub const SIMULATION_COLUMNS: [&str; 27] = [
    "t",
    "h_true",
    "v_true",
    "a_true",
    "b_true",
    "gps1",
    "gps2",
    "baro",
    "accel",
    "h",
    "v",
    "a",
    "b",
    "p_hh",
    "p_vv",
    "p_aa",
    "p_bb",
    "baro_pressure",
    "h_smooth",
    "v_smooth",
    "a_smooth",
    "b_smooth",
    "p_hh_smooth",
    "nis_gps1",
    "nis_gps2",
    "nis_baro",
    "nis_accel",
];

fn io_err(e: impl std::fmt::Display) -> Error {
    Error::input("output", None, None, format!("could not write: {e}"))
}

/// Appends `v` to `line` in its shortest round-trip form: the fewest significant digits that
/// read back as the same f64 (`ryu`), without a trailing `.0` on whole numbers. The text is the
/// same as `v.to_string()` (Rust's `Display`, which has the same digits) except where `Display`
/// spells out zeros that an exponent says in fewer characters (`1e-7` for `0.0000001`, `1e20`
/// for `100000000000000000000`) and, rarely, in a last digit where two shortest texts both read
/// back as `v` (`1217845266746828.2` for `…828.3`). `v` must be finite.
///
/// ```
/// let (mut line, mut buf) = (Vec::new(), ryu::Buffer::new());
/// for v in [0.1, 123456.0, -0.0, 1e-7, 2.5e300] {
///     altfuse::export::push_number(&mut line, &mut buf, v);
///     line.push(b' ');
/// }
/// assert_eq!(line, b"0.1 123456 -0 1e-7 2.5e300 ");
/// ```
#[inline]
pub fn push_number(line: &mut Vec<u8>, buf: &mut ryu::Buffer, v: f64) {
    let text = buf.format_finite(v).as_bytes();
    // ryu writes `d.ddde±E` from 1e16 up and below 1e-5. Below 1e-5 that is always the shorter
    // text; from 1e16 up the digits followed by zeros (`Display`'s text) can be shorter still:
    // `23575038396255425000` (20 bytes) against `2.3575038396255425e19` (21).
    if let Some(at) = text.iter().position(|&b| b == b'e') {
        let exp = text[at + 1..].iter().try_fold(0usize, |e, &b| {
            b.is_ascii_digit().then(|| e * 10 + usize::from(b - b'0'))
        });
        if let Some(exp) = exp {
            let mantissa = &text[..at];
            let digits = mantissa.iter().filter(|b| b.is_ascii_digit()).count();
            let sign = usize::from(mantissa.first() == Some(&b'-'));
            // exp ≥ 16 ≥ digits − 1: the digits, then zeros up to the units.
            if sign + exp < text.len() && digits <= exp + 1 {
                line.extend(mantissa.iter().filter(|&&b| b != b'.'));
                line.resize(line.len() + exp + 1 - digits, b'0');
                return;
            }
        }
    }
    line.extend_from_slice(text.strip_suffix(b".0").unwrap_or(text));
}

/// Appends a header cell, quoted (RFC 4180) when it holds a comma, a quote or a line break.
fn push_text(line: &mut Vec<u8>, cell: &str) {
    if cell
        .bytes()
        .any(|b| matches!(b, b',' | b'"' | b'\n' | b'\r'))
    {
        line.push(b'"');
        for b in cell.bytes() {
            if b == b'"' {
                line.push(b'"');
            }
            line.push(b);
        }
        line.push(b'"');
    } else {
        line.extend_from_slice(cell.as_bytes());
    }
}

/// How many bytes of rows [`write_rows`] gathers before handing them to its writer.
const CHUNK: usize = 64 * 1024;

/// Writes a header and rows of numbers as CSV: an empty cell where a value is `None`, numbers in
/// their shortest round-trip form ([`push_number`]). Every CSV altfuse writes goes through here,
/// so none ever holds a NaN or an infinity: a non-finite value stops the writing with an
/// [`Error::NonFinite`] naming its column and row.
///
/// Nothing is allocated per cell or per row: the cells are formatted into one reused buffer,
/// which goes to `out` in blocks of about 64 KiB (so `out` needs no buffering of its own).
pub fn write_rows<W: Write, const N: usize>(
    mut out: W,
    columns: &[&str; N],
    rows: impl IntoIterator<Item = [Option<f64>; N]>,
) -> Result<()> {
    let mut line = Vec::with_capacity(CHUNK + 32 * N);
    let mut buf = ryu::Buffer::new();
    push_header(&mut line, columns);
    for (r, values) in rows.into_iter().enumerate() {
        push_row(&mut line, &mut buf, columns, r, &values)?;
        if line.len() >= CHUNK {
            out.write_all(&line).map_err(io_err)?;
            line.clear();
        }
    }
    out.write_all(&line).map_err(io_err)?;
    out.flush().map_err(io_err)?;
    Ok(())
}

/// Appends the header line.
fn push_header<const N: usize>(line: &mut Vec<u8>, columns: &[&str; N]) {
    for (j, c) in columns.iter().enumerate() {
        if j > 0 {
            line.push(b',');
        }
        push_text(line, c);
    }
    line.push(b'\n');
}

/// Appends data row `r` (0-based), or the error naming the column of its first non-finite value.
#[inline]
fn push_row<const N: usize>(
    line: &mut Vec<u8>,
    buf: &mut ryu::Buffer,
    columns: &[&str; N],
    r: usize,
    values: &[Option<f64>; N],
) -> Result<()> {
    for (j, v) in values.iter().enumerate() {
        if j > 0 {
            line.push(b',');
        }
        let Some(v) = *v else { continue };
        if !v.is_finite() {
            return Err(Error::NonFinite(format!(
                "column `{}` of data row {} of the CSV",
                columns[j],
                r + 1
            )));
        }
        push_number(line, buf, v);
    }
    line.push(b'\n');
    Ok(())
}

/// Rows [`write_rows_indexed`] formats as one block (on one thread).
#[cfg(all(feature = "cli", not(target_arch = "wasm32")))]
const BLOCK_ROWS: usize = 1024;

/// [`write_rows`] for `n` rows that can be made in any order (`row(i)` is data row `i`): the
/// same bytes, and the same error (the first non-finite value in row order). Natively the rows
/// are formatted in blocks of 1 024 rows on rayon's threads, in waves of a few blocks per
/// thread, each wave written in order while the next is formatted; number formatting is most of
/// `altfuse simulate`'s time. The wasm build (no threads) formats them in order on its one thread, as `write_rows`.
pub fn write_rows_indexed<W: Write, const N: usize>(
    out: W,
    columns: &[&str; N],
    n: usize,
    row: impl Fn(usize) -> [Option<f64>; N] + Sync,
) -> Result<()> {
    #[cfg(all(feature = "cli", not(target_arch = "wasm32")))]
    {
        use rayon::prelude::*;
        let mut out = out;
        let mut header = Vec::new();
        push_header(&mut header, columns);
        out.write_all(&header).map_err(io_err)?;
        let blocks = n.div_ceil(BLOCK_ROWS);
        // A wave of blocks in flight: bounded memory, and enough blocks to share out.
        let wave = 4 * rayon::current_num_threads().max(1);
        let format = |b: usize| -> Result<Vec<u8>> {
            let rows = b * BLOCK_ROWS..((b + 1) * BLOCK_ROWS).min(n);
            let mut line = Vec::with_capacity(rows.len() * (24 * N + 1));
            let mut buf = ryu::Buffer::new();
            for r in rows {
                push_row(&mut line, &mut buf, columns, r, &row(r))?;
            }
            Ok(line)
        };
        // Each wave is written while the next one is formatted (a write may wait on the disk).
        let write = |out: &mut W, done: Vec<Result<Vec<u8>>>| -> Result<()> {
            for block in done {
                out.write_all(&block?).map_err(io_err)?;
            }
            Ok(())
        };
        let mut done: Vec<Result<Vec<u8>>> = Vec::new();
        for first in (0..blocks).step_by(wave) {
            let mut next = Vec::new();
            // The writer stays on this thread (it need not be `Send`); the pool formats.
            let written = rayon::in_place_scope(|s| {
                s.spawn(|_| {
                    (first..(first + wave).min(blocks))
                        .into_par_iter()
                        .map(format)
                        .collect_into_vec(&mut next);
                });
                write(&mut out, std::mem::take(&mut done))
            });
            written?;
            done = next;
        }
        write(&mut out, done)?;
        out.flush().map_err(io_err)?;
        Ok(())
    }
    #[cfg(not(all(feature = "cli", not(target_arch = "wasm32"))))]
    {
        write_rows(out, columns, (0..n).map(row))
    }
}

/// Writes `run` as CSV (an empty cell where a sensor gave no reading) with
/// [`SIMULATION_COLUMNS`], one row per sample.
pub fn write_simulation_csv<W: Write>(run: &Run, out: W) -> Result<()> {
    write_rows_indexed(out, &SIMULATION_COLUMNS, run.samples.len(), |i| {
        simulation_row(run, i)
    })
}

/// Row `i` of [`write_simulation_csv`].
#[inline]
fn simulation_row(run: &Run, i: usize) -> [Option<f64>; SIMULATION_COLUMNS.len()] {
    let s = &run.samples[i];
    let f = &run.output.filtered[i];
    let sm = &run.output.smoothed[i];
    let inn = &run.output.innovations[i];
    let nis = |j: usize| inn[j].map(|i| i.nis);
    #[rustfmt::skip]
    let values = [
        Some(s.t), Some(s.truth[0]), Some(s.truth[1]), Some(s.truth[2]), Some(s.truth[3]),
        s.gps[0], s.gps[1], s.baro, s.accel,
        Some(f.x[0]), Some(f.x[1]), Some(f.x[2]), Some(f.x[3]),
        Some(f.var[0]), Some(f.var[1]), Some(f.var[2]), Some(f.var[3]), s.baro_pressure,
        Some(sm.x[0]), Some(sm.x[1]), Some(sm.x[2]), Some(sm.x[3]), Some(sm.var[0]),
        nis(0), nis(1), nis(2), nis(3),
    ];
    values
}

/// The CSV of `run` as a string.
pub fn simulation_csv(run: &Run) -> Result<String> {
    let mut buf = Vec::new();
    write_simulation_csv(run, &mut buf)?;
    String::from_utf8(buf).map_err(io_err)
}

/// The columns of a fused-track CSV, in order (the CLI's contract; extras would follow).
pub const FUSED_COLUMNS: [&str; 10] = [
    "t",
    "h",
    "v",
    "a",
    "b",
    "p_hh",
    "h_smooth",
    "p_hh_smooth",
    "h_rel",
    "h_ref",
];

/// The columns of a fused-track CSV when a rangefinder was fused: [`FUSED_COLUMNS`] then the
/// height above ground and its 1σ.
pub const FUSED_AGL_COLUMNS: [&str; 12] = {
    let mut c = [""; 12];
    let mut i = 0;
    while i < FUSED_COLUMNS.len() {
        c[i] = FUSED_COLUMNS[i];
        i += 1;
    }
    c[10] = "h_agl";
    c[11] = "h_agl_sigma";
    c
};

/// Writes `track` as CSV with [`FUSED_COLUMNS`] (with [`FUSED_AGL_COLUMNS`] when a rangefinder
/// was fused: `track.summary.rangefinder`), one row per epoch, an empty cell where a value is
/// `None`; numbers in their shortest round-trip form ([`push_number`]).
pub fn write_fused_csv<W: std::io::Write>(track: &crate::fusion::FusedTrack, out: W) -> Result<()> {
    let smoothed = |v: f64| track.smoothed.then_some(v);
    let row = |k: usize, e: &crate::fusion::FusedEpoch| {
        #[rustfmt::skip]
        let values: [Option<f64>; FUSED_COLUMNS.len()] = [
            Some(e.t), Some(e.h), Some(e.v), Some(e.a), Some(e.b), Some(e.p_hh),
            smoothed(e.h_best), smoothed(e.p_hh_best), Some(e.h_rel), track.h_ref_at(k),
        ];
        values
    };
    if track.summary.rangefinder.is_some() {
        let rows = track.epochs.iter().enumerate().map(|(k, e)| {
            let mut values = [None; FUSED_AGL_COLUMNS.len()];
            values[..FUSED_COLUMNS.len()].copy_from_slice(&row(k, e));
            let agl = track.above_ground_at(k);
            values[FUSED_COLUMNS.len()] = agl.map(|a| a.h);
            values[FUSED_COLUMNS.len() + 1] = agl.map(|a| a.sigma);
            values
        });
        return write_rows(out, &FUSED_AGL_COLUMNS, rows);
    }
    let rows = track.epochs.iter().enumerate().map(|(k, e)| row(k, e));
    write_rows(out, &FUSED_COLUMNS, rows)
}

/// Serialises `value` as pretty JSON (with a final newline) after checking that every number in
/// it is finite: serde_json writes a NaN or an infinity as `null`, which would read as "no value"
/// instead of the numerical failure it is. The error names the first such number by its path
/// (`rms`, `ct[1][2]`, `rmse.gps1.overall`).
///
/// ```
/// #[derive(serde::Serialize)]
/// struct Out { ok: f64, values: Vec<f64> }
/// let good = altfuse::export::to_json_checked(&Out { ok: 1.0, values: vec![2.0] }).unwrap();
/// assert!(good.contains("\"ok\": 1.0"));
/// let bad = altfuse::export::to_json_checked(&Out { ok: 1.0, values: vec![2.0, f64::NAN] });
/// assert!(bad.unwrap_err().to_string().contains("values[1]"));
/// ```
pub fn to_json_checked<T: serde::Serialize + ?Sized>(value: &T) -> Result<String> {
    if let Some(path) = first_non_finite(value) {
        return Err(Error::NonFinite(format!("the output value `{path}`")));
    }
    serde_json::to_string_pretty(value)
        .map(|s| s + "\n")
        .map_err(|e| Error::NonFinite(format!("the output ({e})")))
}

/// The path of the first non-finite `f32`/`f64` in `value` as serde sees it, `None` when every
/// number is finite.
pub fn first_non_finite<T: serde::Serialize + ?Sized>(value: &T) -> Option<String> {
    let mut c = finite::Checker::default();
    match value.serialize(&mut c) {
        Ok(()) => None,
        Err(finite::Found(path)) => Some(path),
    }
}

/// A serde serializer that produces nothing and stops at the first non-finite number.
mod finite {
    use serde::ser::{self, Serialize};
    use std::fmt;

    /// The path of the non-finite number found (also carries serde's own errors, which a
    /// plain value never raises).
    #[derive(Debug)]
    pub struct Found(pub String);

    impl fmt::Display for Found {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str(&self.0)
        }
    }
    impl std::error::Error for Found {}
    impl ser::Error for Found {
        fn custom<T: fmt::Display>(msg: T) -> Self {
            Found(msg.to_string())
        }
    }

    /// The path so far, one segment per field or index.
    #[derive(Default)]
    pub struct Checker {
        path: Vec<String>,
        index: Vec<usize>,
    }

    impl Checker {
        fn here(&self) -> String {
            let mut s = String::new();
            for seg in &self.path {
                if !s.is_empty() && !seg.starts_with('[') {
                    s.push('.');
                }
                s.push_str(seg);
            }
            if s.is_empty() {
                s.push_str("(the value)");
            }
            s
        }
        fn float(&mut self, v: f64) -> Result<(), Found> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(Found(self.here()))
            }
        }
        fn field<T: Serialize + ?Sized>(&mut self, seg: String, v: &T) -> Result<(), Found> {
            self.path.push(seg);
            let r = v.serialize(&mut *self);
            self.path.pop();
            r
        }
        fn element<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Found> {
            let i = self.index.last().copied().unwrap_or(0);
            if let Some(last) = self.index.last_mut() {
                *last += 1;
            }
            self.field(format!("[{i}]"), v)
        }
        fn open(&mut self) -> &mut Self {
            self.index.push(0);
            self
        }
        fn close(&mut self) -> Result<(), Found> {
            self.index.pop();
            Ok(())
        }
    }

    /// `Serializer` methods for values that hold no float, so nothing to check:
    /// `method(argument types)`.
    macro_rules! no_float {
        ($($method:ident($($arg:ty),*)),* $(,)?) => {$(
            fn $method(self, $(_: $arg),*) -> Result<(), Found> {
                Ok(())
            }
        )*};
    }

    /// `Serializer` methods that start a compound value (its elements numbered from 0):
    /// `method(argument types)`.
    macro_rules! opens {
        ($($method:ident($($arg:ty),*)),* $(,)?) => {$(
            fn $method(self, $(_: $arg),*) -> Result<Self, Found> {
                Ok(self.open())
            }
        )*};
    }

    /// The compound serializers of numbered elements (sequences, tuples): each element checked
    /// under its index, `[i]`. One `Trait::method` each.
    macro_rules! numbered {
        ($($trait:ident::$method:ident),* $(,)?) => {$(
            impl ser::$trait for &mut Checker {
                type Ok = ();
                type Error = Found;
                fn $method<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Found> {
                    self.element(v)
                }
                fn end(self) -> Result<(), Found> {
                    self.close()
                }
            }
        )*};
    }

    /// The compound serializers of named fields (structs, struct variants): each field checked
    /// under its name.
    macro_rules! named {
        ($($trait:ident),* $(,)?) => {$(
            impl ser::$trait for &mut Checker {
                type Ok = ();
                type Error = Found;
                fn serialize_field<T: Serialize + ?Sized>(
                    &mut self,
                    key: &'static str,
                    v: &T,
                ) -> Result<(), Found> {
                    self.field(key.to_string(), v)
                }
                fn end(self) -> Result<(), Found> {
                    self.close()
                }
            }
        )*};
    }

    impl ser::Serializer for &mut Checker {
        type Ok = ();
        type Error = Found;
        type SerializeSeq = Self;
        type SerializeTuple = Self;
        type SerializeTupleStruct = Self;
        type SerializeTupleVariant = Self;
        type SerializeMap = Self;
        type SerializeStruct = Self;
        type SerializeStructVariant = Self;

        no_float!(
            serialize_bool(bool),
            serialize_i8(i8),
            serialize_i16(i16),
            serialize_i32(i32),
            serialize_i64(i64),
            serialize_u8(u8),
            serialize_u16(u16),
            serialize_u32(u32),
            serialize_u64(u64),
            serialize_char(char),
            serialize_str(&str),
            serialize_bytes(&[u8]),
            serialize_unit_struct(&'static str),
            serialize_none(),
            serialize_unit(),
            serialize_unit_variant(&'static str, u32, &'static str),
        );
        fn serialize_f32(self, v: f32) -> Result<(), Found> {
            self.float(f64::from(v))
        }
        fn serialize_f64(self, v: f64) -> Result<(), Found> {
            self.float(v)
        }
        fn serialize_some<T: Serialize + ?Sized>(self, v: &T) -> Result<(), Found> {
            v.serialize(self)
        }
        fn serialize_newtype_struct<T: Serialize + ?Sized>(
            self,
            _: &'static str,
            v: &T,
        ) -> Result<(), Found> {
            v.serialize(self)
        }
        fn serialize_newtype_variant<T: Serialize + ?Sized>(
            self,
            _: &'static str,
            _: u32,
            variant: &'static str,
            v: &T,
        ) -> Result<(), Found> {
            self.field(variant.to_string(), v)
        }
        opens!(
            serialize_seq(Option<usize>),
            serialize_tuple(usize),
            serialize_tuple_struct(&'static str, usize),
            serialize_tuple_variant(&'static str, u32, &'static str, usize),
            serialize_map(Option<usize>),
            serialize_struct(&'static str, usize),
            serialize_struct_variant(&'static str, u32, &'static str, usize),
        );
    }

    numbered!(
        SerializeSeq::serialize_element,
        SerializeTuple::serialize_element,
        SerializeTupleStruct::serialize_field,
        SerializeTupleVariant::serialize_field,
    );

    impl ser::SerializeMap for &mut Checker {
        type Ok = ();
        type Error = Found;
        fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> Result<(), Found> {
            // The key names the value that follows: its JSON text, unquoted when a string.
            let name = serde_json::to_string(key).unwrap_or_else(|_| "?".into());
            self.path.push(name.trim_matches('"').to_string());
            Ok(())
        }
        fn serialize_value<T: Serialize + ?Sized>(&mut self, v: &T) -> Result<(), Found> {
            let r = v.serialize(&mut **self);
            self.path.pop();
            r
        }
        fn end(self) -> Result<(), Found> {
            self.close()
        }
    }

    named!(SerializeStruct, SerializeStructVariant);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    /// The blocked (natively: threaded) writer gives the one-row-after-another writer's bytes,
    /// for runs that end mid-block, on a block's edge and mid-wave, with empty cells (a GPS
    /// dropout); and the same error for a non-finite value in a late
    /// block.
    #[test]
    fn the_simulation_csv_is_the_sequential_writers_bytes() {
        for (duration, dt, seed) in [(200.0, 0.01, 7), (20.47, 0.01, 11), (3.0, 0.1, 3)] {
            let mut p = Params::default();
            p.scenario.duration = duration;
            p.scenario.dt = dt;
            p.scenario.seed = seed;
            // A GPS dropout over the second half: empty cells.
            p.sensors.fault.sensor = crate::params::FaultSensor::Gps2;
            p.sensors.fault.kind = crate::params::FaultKind::Dropout;
            p.sensors.fault.start = duration / 2.0;
            p.sensors.fault.end = duration;
            let run = crate::simulation::simulate(&p).unwrap();
            let n = run.samples.len();
            let mut seq = Vec::new();
            write_rows(
                &mut seq,
                &SIMULATION_COLUMNS,
                (0..n).map(|i| simulation_row(&run, i)),
            )
            .unwrap();
            let mut blocked = Vec::new();
            write_simulation_csv(&run, &mut blocked).unwrap();
            assert!(seq.len() > 100 * n, "{} bytes for {n} rows", seq.len());
            assert!(seq == blocked, "{duration} s at {dt} s: the bytes differ");
            assert!(seq.windows(2).any(|w| w == b",,"), "no empty cell");
            let mut broken = run.clone();
            broken.output.smoothed[n - 2].x[1] = f64::INFINITY;
            broken.output.filtered[n - 1].x[0] = f64::NAN;
            let want = write_rows(
                std::io::sink(),
                &SIMULATION_COLUMNS,
                (0..n).map(|i| simulation_row(&broken, i)),
            )
            .unwrap_err()
            .to_string();
            let got = write_simulation_csv(&broken, std::io::sink())
                .unwrap_err()
                .to_string();
            assert_eq!(got, want);
            assert!(
                got.contains(&format!("`v_smooth` of data row {}", n - 1)),
                "{got}"
            );
        }
    }

    #[test]
    fn csv_has_the_contract_columns_and_one_row_per_sample() {
        let mut p = Params::default();
        p.scenario.duration = 1.0;
        let run = crate::simulation::simulate(&p).unwrap();
        let text = simulation_csv(&run).unwrap();
        let mut lines = text.lines();
        assert_eq!(
            lines
                .next()
                .unwrap()
                .split(',')
                .take(17)
                .collect::<Vec<_>>()
                .join(","),
            "t,h_true,v_true,a_true,b_true,gps1,gps2,baro,accel,h,v,a,b,p_hh,p_vv,p_aa,p_bb"
        );
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 11);
        for r in rows {
            let cells: Vec<f64> = r.split(',').map(|c| c.parse().unwrap()).collect();
            assert_eq!(cells.len(), SIMULATION_COLUMNS.len());
            assert!(cells.iter().all(|c| c.is_finite()));
        }
    }

    #[test]
    fn a_non_finite_cell_stops_the_csv_naming_its_column_and_row() {
        let rows = [[Some(1.0), None], [Some(2.0), Some(f64::NAN)]];
        let mut out = Vec::new();
        let e = write_rows(&mut out, &["t", "p_hh"], rows)
            .unwrap_err()
            .to_string();
        assert!(e.contains("`p_hh`") && e.contains("row 2"), "{e}");
        let rows = [[Some(f64::INFINITY)]];
        assert!(write_rows(Vec::new(), &["t"], rows).is_err());
    }

    /// `push_number`'s text for `v`, as a string.
    fn number(v: f64) -> String {
        let mut line = Vec::new();
        push_number(&mut line, &mut ryu::Buffer::new(), v);
        String::from_utf8(line).unwrap()
    }

    /// The text reads back as the same f64, bit for bit (the sign of zero too), and it is never
    /// longer than Rust's own `Display` (the writer before this one).
    fn check_number(v: f64) {
        let text = number(v);
        let back: f64 = text.parse().unwrap();
        assert_eq!(back.to_bits(), v.to_bits(), "{v:e} wrote `{text}`");
        let display = v.to_string();
        assert!(
            text.len() <= display.len(),
            "{v:e}: `{text}` instead of the shorter `{display}`"
        );
    }

    #[test]
    fn numbers_round_trip_at_the_edges_of_the_notations() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-5,
            1e-6,
            1.5e-7,
            123456.0,
            9007199254740993.0,
            1e15,
            1e16,
            1e17,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -2.225073858507201e-308,
            std::f64::consts::PI,
        ] {
            check_number(v);
        }
        assert_eq!(number(123456.0), "123456");
        assert_eq!(number(-0.0), "-0");
        assert_eq!(number(1e-7), "1e-7");
        assert_eq!(number(0.001234), "0.001234");
    }

    #[test]
    fn a_csv_row_reads_back_with_the_csv_crate() {
        let rows = [
            [Some(1e-9), None, Some(-3.25)],
            [None, Some(1e300), Some(7.0)],
        ];
        let mut out = Vec::new();
        write_rows(&mut out, &["t", "a,b", "say \"x\""], rows).unwrap();
        let mut r = csv::Reader::from_reader(out.as_slice());
        let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
        assert_eq!(header, ["t", "a,b", "say \"x\""]);
        for (rec, want) in r.records().zip(rows) {
            let rec = rec.unwrap();
            let got: Vec<Option<f64>> = rec
                .iter()
                .map(|c| (!c.is_empty()).then(|| c.parse().unwrap()))
                .collect();
            assert_eq!(got, want);
        }
    }

    // proptest is a native dev-dependency (the wasm-bindgen tests build this module too).
    #[cfg(not(target_arch = "wasm32"))]
    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(20_000))]

        /// Any finite f64, from its bits (every exponent and mantissa equally likely).
        #[test]
        fn every_finite_number_round_trips_bit_for_bit(bits in proptest::prelude::any::<u64>()) {
            let v = f64::from_bits(bits);
            if v.is_finite() {
                check_number(v);
            }
        }

        /// Numbers of the sizes a run writes (1e-9 … 1e7, either sign).
        #[test]
        fn run_sized_numbers_round_trip(m in -1.0f64..1.0, e in -9i32..8) {
            check_number(m * 10f64.powi(e));
        }
    }

    #[test]
    fn json_output_refuses_a_non_finite_number_by_its_path() {
        #[derive(serde::Serialize)]
        struct Inner {
            values: Vec<f64>,
            none: Option<f64>,
        }
        #[derive(serde::Serialize)]
        struct Outer {
            name: &'static str,
            inner: Inner,
            grid: [[f64; 2]; 2],
        }
        let ok = Outer {
            name: "x",
            inner: Inner {
                values: vec![1.0, 2.0],
                none: None,
            },
            grid: [[1.0, 2.0], [3.0, 4.0]],
        };
        let text = to_json_checked(&ok).unwrap();
        assert!(text.contains("\"none\": null") && text.ends_with('\n'));
        let mut bad = ok;
        bad.grid[1][0] = f64::NAN;
        assert_eq!(first_non_finite(&bad).as_deref(), Some("grid[1][0]"));
        bad.grid[1][0] = 0.0;
        bad.inner.values[1] = f64::NEG_INFINITY;
        assert_eq!(first_non_finite(&bad).as_deref(), Some("inner.values[1]"));
        assert!(to_json_checked(&bad)
            .unwrap_err()
            .to_string()
            .contains("inner.values[1]"));
        let map: std::collections::BTreeMap<&str, f64> = [("rms", f64::NAN)].into();
        assert_eq!(first_non_finite(&map).as_deref(), Some("rms"));
        assert_eq!(first_non_finite(&serde_json::json!({"a": [1.0]})), None);
    }

    /// The walk reaches a non-finite number through every kind of serde value: a tuple struct,
    /// the four kinds of enum variant, an `f32`; and passes over the values that hold no float.
    #[test]
    fn every_kind_of_serde_value_is_walked() {
        #[derive(serde::Serialize)]
        struct Pair(f64, f32);
        #[derive(serde::Serialize)]
        struct Marker;
        #[derive(serde::Serialize)]
        enum Shape {
            Unit,
            Newtype(f64),
            Tuple(u8, f64),
            Struct { flag: bool, x: f64 },
        }
        #[derive(serde::Serialize)]
        struct All {
            plain: (char, &'static str, i64, u64, bool, (), Option<u8>),
            marker: Marker,
            pair: Pair,
            shapes: Vec<Shape>,
        }
        let all = |pair: Pair, newtype: f64, tuple: f64, x: f64| All {
            plain: ('a', "b", -1, 1, true, (), Some(2)),
            marker: Marker,
            pair,
            shapes: vec![
                Shape::Unit,
                Shape::Newtype(newtype),
                Shape::Tuple(1, tuple),
                Shape::Struct { flag: true, x },
            ],
        };
        let nan = f64::NAN;
        assert_eq!(first_non_finite(&all(Pair(1.0, 2.0), 1.0, 2.0, 3.0)), None);
        let found = |a: All| first_non_finite(&a);
        assert_eq!(
            found(all(Pair(nan, 2.0), 1.0, 2.0, 3.0)).as_deref(),
            Some("pair[0]")
        );
        let inf32 = Pair(1.0, f32::INFINITY);
        assert_eq!(found(all(inf32, 1.0, 2.0, 3.0)).as_deref(), Some("pair[1]"));
        let newtype = found(all(Pair(1.0, 2.0), nan, 2.0, 3.0));
        assert_eq!(newtype.as_deref(), Some("shapes[1].Newtype"));
        let tuple = found(all(Pair(1.0, 2.0), 1.0, nan, 3.0));
        assert_eq!(tuple.as_deref(), Some("shapes[2][1]"));
        let x = found(all(Pair(1.0, 2.0), 1.0, 2.0, -f64::INFINITY));
        assert_eq!(x.as_deref(), Some("shapes[3].x"));
    }
}
