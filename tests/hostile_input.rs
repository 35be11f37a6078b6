//! Issue 14's input-recognition, memory and column-map classes, through the library calls the
//! CLI, the batch and the page make (`read_logs_streaming`, `run_batch`):
//!
//! * recognising a file reads a bounded prefix of it, whatever its length: 64 MB of NULs, of
//!   spaces, of new lines, of commas, of one endless line or of random bytes is refused after
//!   at most about 2 MiB (it took quadratic time: 64 MB of spaces over 20 s);
//! * a line longer than 1 MiB is refused naming the file, its line and its byte offset, after
//!   reading at most that line (a 64 MB line of commas took 17× its size in memory);
//! * a header of more columns than the readers take is refused before a name is made for each;
//! * a `--map` entry naming no column of any file is refused, naming the entry, the columns
//!   there are and the closest one (it was ignored without a word).
//!
//! No test here is timed: each counts the bytes the reader took from a generated stream.
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use altfuse::batch::{run_batch, BatchOptions};
use altfuse::logs::{read_logs, read_logs_streaming, ColumnMap, InputFile, LogStream};
use std::cell::Cell;
use std::io::Read;
use std::rc::Rc;

const MB64: u64 = 64 << 20;
const MIB: u64 = 1 << 20;

/// A stream of `prefix`, then `len` bytes made by `fill(i)`, counting the bytes taken.
struct Generated<F: Fn(u64) -> u8> {
    prefix: Vec<u8>,
    at: u64,
    len: u64,
    fill: F,
    taken: Rc<Cell<u64>>,
}

impl<F: Fn(u64) -> u8> Read for Generated<F> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        let total = self.prefix.len() as u64 + self.len;
        let n = (out.len() as u64).min(total - self.at) as usize;
        for (k, o) in out[..n].iter_mut().enumerate() {
            let i = self.at + k as u64;
            *o = match self.prefix.get(i as usize) {
                Some(&b) if i < self.prefix.len() as u64 => b,
                _ => (self.fill)(i - self.prefix.len() as u64),
            };
        }
        self.at += n as u64;
        self.taken.set(self.at);
        Ok(n)
    }
}

/// Reads one generated file as the CLI does (streamed); the result and the bytes taken.
fn read_generated(
    name: &str,
    prefix: &[u8],
    len: u64,
    fill: impl Fn(u64) -> u8 + 'static,
    map: &ColumnMap,
) -> (altfuse::error::Result<altfuse::logs::FlightLog>, u64) {
    let taken = Rc::new(Cell::new(0));
    let t = taken.clone();
    let prefix = prefix.to_vec();
    let total = prefix.len() as u64 + len;
    let mut stream = Some(Generated {
        prefix,
        at: 0,
        len,
        fill,
        taken: t,
    });
    let res = read_logs_streaming(
        &[name],
        &mut |_| {
            Ok(LogStream {
                reader: Box::new(stream.take().expect("opened once")),
                len: total,
            })
        },
        map,
        &|_| {},
    );
    (res, taken.get())
}

/// A small valid generic table: a header and 100 rows, 815 bytes.
fn table_head() -> Vec<u8> {
    let mut v = b"time_s,gps_alt\n".to_vec();
    for k in 0..100 {
        v.extend_from_slice(format!("{:.1},{}\n", f64::from(k) * 0.1, 250 + k).as_bytes());
    }
    v
}

fn random(i: u64) -> u8 {
    // splitmix64's finaliser: bytes with no structure.
    let mut z = i.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    (z ^ (z >> 31)) as u8
}

/// The case and its relatives: 64 MB files that are no table are refused, each after
/// reading at most about 2 MiB (two lines of the 1 MiB limit and the 64 KiB sniffed after the
/// header). The old recogniser read each of them to its end (and rescanned what it had read
/// every 64 KiB: quadratic).
#[test]
fn recognition_reads_a_bounded_prefix_of_a_64_mb_file() {
    type Fill = fn(u64) -> u8;
    let cases: [(&str, Fill, &str); 7] = [
        ("nuls.csv", |_| 0, "binary data"),
        (
            "spaces.csv",
            |_| b' ',
            "the first 1 MiB of the file is blank",
        ),
        (
            "newlines.csv",
            |_| b'\n',
            "the first 1 MiB of the file is blank",
        ),
        (
            "crlf.csv",
            |i| if i % 2 == 0 { b'\r' } else { b'\n' },
            "blank",
        ),
        (
            "commas.csv",
            |_| b',',
            "line 1: the line starting at byte offset 0 is longer than 1 MiB",
        ),
        (
            "one_line.csv",
            |_| b'7',
            "line 1: the line starting at byte offset 0 is longer than 1 MiB",
        ),
        ("random.csv", random, "binary data"),
    ];
    for (name, fill, needle) in cases {
        let (res, taken) = read_generated(name, b"", MB64, fill, &ColumnMap::new());
        let err = res.expect_err(name).to_string();
        assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
        assert!(
            taken <= 2 * MIB + 192 * 1024,
            "{name}: {taken} bytes read to recognise it"
        );
    }
    // Blank space before a header is fine up to the limit (the header's line is counted).
    let mut text = b"\n \n\t\n".to_vec();
    text.extend_from_slice(&table_head());
    let log = read_logs(
        &[InputFile {
            name: "t.csv",
            bytes: &text,
        }],
        &ColumnMap::new(),
    )
    .unwrap();
    assert_eq!(log.gps[0].samples.len(), 100);
    // The same refusal from bytes in memory as from a stream.
    let spaces = vec![b' '; (2 * MIB) as usize];
    let err = read_logs(
        &[InputFile {
            name: "s.csv",
            bytes: &spaces,
        }],
        &ColumnMap::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("s.csv") && err.contains("is blank"), "{err}");
    let small = vec![b' '; 1000];
    let err = read_logs(
        &[InputFile {
            name: "s.csv",
            bytes: &small,
        }],
        &ColumnMap::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("the file is empty"), "{err}");
}

/// The memory case: a valid table whose next line is 64 MB of commas. Refused naming
/// the file, the line (102) and its byte offset (815), after reading the table, that line's
/// first MiB and at most the reader's buffers beyond it: what is held is bounded by the limit,
/// not by the file. The old reader took the whole line in (about 17× its size at its peak).
#[test]
fn a_line_longer_than_1_mib_is_refused_naming_file_line_and_byte_offset() {
    for (what, fill) in [("commas", b','), ("digits", b'9')] {
        let head = table_head();
        assert_eq!(head.len(), 815);
        let (res, taken) =
            read_generated("long.csv", &head, MB64, move |_| fill, &ColumnMap::new());
        let err = res.expect_err(what).to_string();
        assert_eq!(
            err,
            "long.csv, line 102: the line starting at byte offset 815 is longer than 1 MiB: not a CSV table row (altfuse refuses lines that long)",
            "{what}"
        );
        assert!(
            taken <= 815 + MIB + 192 * 1024,
            "{what}: {taken} bytes read"
        );
    }
    // A line just under the limit is read (tests/corpus/bad/18 has one of 1 000 015 bytes).
    let mut text = table_head();
    text.extend_from_slice(b"10.0,");
    text.extend(std::iter::repeat_n(b'1', (MIB - 100) as usize));
    text.extend_from_slice(b"\n10.1,351\n");
    let err = read_logs(
        &[InputFile {
            name: "l.csv",
            bytes: &text,
        }],
        &ColumnMap::new(),
    );
    // 1e1048476 is out of range: a non-finite altitude, dropped and counted; never an error.
    let log = err.unwrap();
    assert_eq!(log.gps[0].samples.len(), 101);
}

/// 64 MB of blank lines after a table: read (they are no rows) while taking the whole stream,
/// and the rows' line numbers stay right after them.
#[test]
fn blank_lines_after_the_header_are_read_through_and_counted() {
    let head = table_head();
    let (res, taken) = read_generated("b.csv", &head, MB64, |_| b'\n', &ColumnMap::new());
    assert_eq!(taken, 815 + MB64);
    assert_eq!(res.unwrap().gps[0].samples.len(), 100);
    // A bad cell after 3 MB of blank lines is named on its own line.
    let mut text = head;
    text.extend(std::iter::repeat_n(b'\n', 3 << 20));
    text.extend_from_slice(b"11.0,zz\n");
    let line = 102 + (3 << 20);
    let (res, _) = read_generated("b.csv", &text, 0, |_| 0, &ColumnMap::new());
    let err = res.unwrap_err().to_string();
    assert!(
        err.contains(&format!("b.csv, line {line}, column `gps_alt`")),
        "{err}"
    );
}

/// A header of 20 000 columns is refused naming its line; one of 9 999 empty names is read (the
/// duplicate check is one pass, and names are made for each only below the limit).
#[test]
fn a_header_of_more_than_10_000_columns_is_refused() {
    let mut text = b"\n".to_vec();
    text.extend_from_slice(b"time_s,gps_alt");
    text.extend(std::iter::repeat_n(b',', 20_000));
    text.extend_from_slice(b"\n0,250\n1,251\n");
    let err = read_logs(
        &[InputFile {
            name: "w.csv",
            bytes: &text,
        }],
        &ColumnMap::new(),
    )
    .unwrap_err()
    .to_string();
    assert_eq!(
        err,
        "w.csv, line 2: the header has 20002 columns; altfuse reads tables of at most 10000"
    );
    let mut text = b"time_s,gps_alt".to_vec();
    text.extend(std::iter::repeat_n(b",x", 9_990).flatten());
    text.extend_from_slice(b"\n0,250\n1,251\n");
    let log = read_logs(
        &[InputFile {
            name: "w.csv",
            bytes: &text,
        }],
        &ColumnMap::new(),
    )
    .unwrap();
    assert_eq!(log.gps[0].samples.len(), 2);
    let warned = log.warnings.iter().any(|w| w.contains("named `x`"));
    assert!(warned, "{:?}", log.warnings);
}

fn merged_table() -> Vec<(String, Vec<u8>)> {
    common::log_folder("ap_plane_f3a_kd0aij_merged_csv")
}

/// The case: an unknown `--map` column was ignored without a word. Now it is refused,
/// naming the entry, the closest column and the columns the file has; an entry that names a
/// column (in any case) still applies.
#[test]
fn an_unknown_map_column_is_refused_naming_the_entry_and_the_columns() {
    let files = merged_table();
    let inputs: Vec<InputFile> = files
        .iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect();
    let map: ColumnMap = "time_index=time:s, altitude_gsp=gps_alt:m".parse().unwrap();
    let err = read_logs(&inputs, &map).unwrap_err().to_string();
    for needle in [
        "`altitude_gsp=gps_alt:m`",
        "no column named `altitude_gsp`",
        "did you mean `altitude_gps`, in ekfv3_test.csv?",
        "ekfv3_test.csv has `time_index`, `global_position_latitude`",
        "and 17 more",
    ] {
        assert!(err.contains(needle), "{needle}: {err}");
    }
    // Matched ignoring case, and for an autopilot format's unit as well.
    let map: ColumnMap = "TIME_INDEX=time:s, Altitude_GPS=gps_alt:m".parse().unwrap();
    let log = read_logs(&inputs, &map).unwrap();
    assert!(!log.gps.is_empty());
    let baro =
        b"timestamp,TimeUS,Alt,Press,Temp\n1.0,1000000,0.5,101000,30\n1.1,1100000,0.6,100999,30\n";
    let f = [InputFile {
        name: "x_BARO.csv",
        bytes: baro,
    }];
    assert!(read_logs(&f, &"press=baro_pressure:Pa".parse().unwrap()).is_ok());
    let err = read_logs(&f, &"Pres=baro_pressure:Pa".parse().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("`Pres=baro_pressure:Pa`")
            && err.contains("did you mean `Press`, in x_BARO.csv?"),
        "{err}"
    );
    // The streamed read (the CLI's, the page's) refuses it alike.
    let (res, _) = read_generated(
        "ekf.csv",
        &files[0].1,
        0,
        |_| 0,
        &"altitude_gsp=gps_alt".parse().unwrap(),
    );
    assert!(res
        .unwrap_err()
        .to_string()
        .contains("no column named `altitude_gsp`"));
}

/// The batch refuses such a map flight by flight, with the same message in each error row.
#[test]
fn the_batch_names_an_unknown_map_column_in_the_flights_row() {
    let dir = std::path::Path::new(common::LOGS).join("ap_plane_f3a_kd0aij_merged_csv");
    common::require(&dir);
    let opts = BatchOptions {
        map: "altitude_gsp=gps_alt".parse().unwrap(),
        threads: Some(1),
        ..BatchOptions::default()
    };
    let rows = run_batch(&[dir], &opts).unwrap();
    assert_eq!(rows.len(), 1);
    assert!(
        rows[0].error.contains("no column named `altitude_gsp`")
            && rows[0].error.contains("did you mean `altitude_gps`"),
        "{}",
        rows[0].error
    );
}
