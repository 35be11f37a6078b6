//! The reader set: recognition, dropped rows, clocks and combining.

use super::*;

fn one(name: &str, bytes: &[u8]) -> Result<FlightLog> {
    read_logs(&[InputFile { name, bytes }], &ColumnMap::new())
}

const BARO_HEAD: &str = "timestamp,TimeUS,Alt,Press,Temp\n";

#[test]
fn duplicates_and_backwards_time_are_dropped_and_reported() {
    let csv = format!(
        "{BARO_HEAD}1.0,1000000,0.5,101000,30\n\
         1.0,1000000,0.5,101000,30\n\
         1.1,1100000,0.6,100999,30\n\
         1.1,1100000,0.7,100998,30\n\
         1.05,1050000,0.6,100999,30\n\
         1.2,1200000,0.6,100997,30\n"
    );
    let log = one("x_BARO.csv", csv.as_bytes()).unwrap();
    let t: Vec<f64> = log.baro[0].samples.iter().map(|s| s.t).collect();
    assert_eq!(t.len(), 3);
    assert!((t[1] - 0.1).abs() < 1e-9 && (t[2] - 0.2).abs() < 1e-9);
    let d = &log.files[0].dropped;
    let find = |what: &str| d.iter().find(|x| x.reason.contains(what)).unwrap();
    assert_eq!(
        (
            find("exact duplicate").rows,
            find("exact duplicate").lines.clone()
        ),
        (1, vec![3])
    );
    assert_eq!(find("same time").lines, [5]);
    let back = find("backwards");
    assert_eq!(back.lines, [6]);
    assert!(back.reason.contains("line 6"), "{}", back.reason);
    assert!(log
        .warnings
        .iter()
        .any(|w| w.contains("x_BARO.csv") && w.contains("backwards")));
}

#[test]
fn empty_and_non_finite_cells_never_reach_a_sample() {
    let csv = format!(
        "{BARO_HEAD}1.0,1000000,0.5,,30\n1.1,1100000,nan,inf,\n1.2,1200000,,,\n1.3,,1,2,3\n"
    );
    let log = one("x_BARO.csv", csv.as_bytes()).unwrap();
    let s = &log.baro[0].samples;
    // Row 2: pressure empty, alt kept. Row 3: alt nan and pressure inf: nothing left.
    // Row 4: no values. Row 5: no time.
    assert_eq!(s.len(), 1);
    assert_eq!(
        (s[0].alt_m, s[0].pressure_pa, s[0].temp_c),
        (Some(0.5), None, Some(30.0))
    );
    let reasons: Vec<&str> = log.files[0]
        .dropped
        .iter()
        .map(|d| d.reason.as_str())
        .collect();
    assert!(
        reasons.iter().any(|r| r.contains("no valid time")),
        "{reasons:?}"
    );
    assert!(
        reasons.iter().any(|r| r.contains("empty, not finite")),
        "{reasons:?}"
    );
}

#[test]
fn absurdly_large_values_are_dropped_like_non_finite_ones() {
    // Found by the fuzzer: a finite 1e308 m altitude gave an infinite NIS (y²/s) downstream.
    let csv = format!(
        "{BARO_HEAD}1.0,1000000,0.5,101000,30\n1.1,1100000,1e308,1e300,30\n\
         1.2,1200000,0.7,100998,1e12\n"
    );
    let log = one("x_BARO.csv", csv.as_bytes()).unwrap();
    let s = &log.baro[0].samples;
    assert_eq!(s.len(), 2);
    assert_eq!((s[1].alt_m, s[1].temp_c), (Some(0.7), None));
    let d = &log.files[0].dropped;
    assert!(
        d.iter()
            .any(|d| d.reason.contains("±1e9") && d.lines == [3]),
        "{d:?}"
    );
}

#[test]
fn empty_header_only_and_garbage_inputs_are_errors_naming_the_file() {
    let e = one("a.csv", b"").unwrap_err().to_string();
    assert!(e.starts_with("a.csv") && e.contains("empty"), "{e}");
    let e = one("a_BARO.csv", BARO_HEAD.as_bytes())
        .unwrap_err()
        .to_string();
    assert_eq!(e, "a_BARO.csv, line 2: no data rows after the header");
    let garbage: Vec<u8> = (0u32..5000).map(|i| (i * 7919 % 251) as u8).collect();
    let e = one("g.csv", &garbage).unwrap_err().to_string();
    assert!(e.contains("g.csv") && e.contains("binary"), "{e}");
    let e = read_logs(&[], &ColumnMap::new()).unwrap_err().to_string();
    assert!(e.contains("no log files"), "{e}");
    let e = one("notes.csv", b"name,comment\nfoo,bar\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no time column") && e.contains("name, comment"),
        "{e}"
    );
}

#[test]
fn progress_rises_within_a_file_and_ends_at_the_file_count() {
    let mut big = String::from("time_s,gps_alt_m\n");
    for i in 0..200_000 {
        big.push_str(&format!("{}.{:02},{}\n", i / 100, i % 100, 100 + i % 7));
    }
    let small = "time_s,gps_alt_m\n0,1\n1,2\n";
    let seen = std::cell::RefCell::new(Vec::new());
    let files = [
        InputFile {
            name: "big.csv",
            bytes: big.as_bytes(),
        },
        InputFile {
            name: "small.csv",
            bytes: small.as_bytes(),
        },
    ];
    read_logs_with_progress(&files, &ColumnMap::new(), &|x| seen.borrow_mut().push(x)).unwrap();
    let seen = seen.into_inner();
    assert!(seen.windows(2).all(|w| w[0] <= w[1]), "{seen:?}");
    assert!(
        seen.iter().any(|&x| x > 0.0 && x < 1.0),
        "no progress within the big file: {seen:?}"
    );
    assert_eq!(seen.last(), Some(&2.0));
}

#[test]
fn readme_is_skipped_and_bom_crlf_files_read() {
    let csv = "\u{feff}timestamp,TimeUS,Alt,Press,Temp\r\n1.0,1000000,0.5,101000,30\r\n1.1,1100000,0.6,100999,30\r\n";
    let files = [
        InputFile {
            name: "README.md",
            bytes: b"# notes\n",
        },
        InputFile {
            name: "x_BARO.csv",
            bytes: csv.as_bytes(),
        },
    ];
    let log = read_logs(&files, &ColumnMap::new()).unwrap();
    assert_eq!(log.files[0].format, LogFormat::NotALog);
    assert_eq!(log.files[1].format, LogFormat::ArduPilotCsv);
    assert_eq!(log.baro[0].samples.len(), 2);
    assert!(log.files[1]
        .notes
        .iter()
        .any(|n| n.contains("byte-order mark")));
}

#[test]
fn files_share_the_boot_clock() {
    let baro = format!("{BARO_HEAD}1.0,5000000,0.5,101000,30\n1.1,5100000,0.6,100999,30\n");
    let gps = "timestamp,TimeUS,Status,Alt\n0.9,4900000,3,100.0\n1.2,5200000,2,100.5\n";
    let log = read_logs(
        &[
            InputFile {
                name: "l_BARO.csv",
                bytes: baro.as_bytes(),
            },
            InputFile {
                name: "l_GPS.csv",
                bytes: gps.as_bytes(),
            },
        ],
        &ColumnMap::new(),
    )
    .unwrap();
    assert_eq!(log.clock, Clock::Boot);
    assert_eq!(log.time_origin, 4.9);
    assert!((log.baro[0].samples[0].t - 0.1).abs() < 1e-9);
    let g = &log.gps[0].samples;
    assert_eq!((g[0].t, g[0].fix_ok, g[1].fix_ok), (0.0, true, false));
}

#[test]
fn generic_z_only_accel_in_milli_g_and_mapped_columns() {
    let csv = b"time_ms,zacc,height\n0,-1000,1.0\n100,-990,1.5\n";
    let log = one("t.csv", csv).unwrap();
    let a = &log.accel[0];
    assert_eq!(a.meta, AccelAxes::ZOnly);
    assert!((a.samples[0].body[2] + 9.806_65).abs() < 1e-9);
    assert!((a.samples[1].t - 0.1).abs() < 1e-12);
    assert_eq!(log.reference[0].samples[1].alt, 1.5);
    // The map renames roles and units: `height` in ft as a GPS altitude.
    let map: ColumnMap = "height=gps_alt:ft".parse().unwrap();
    let log = read_logs(
        &[InputFile {
            name: "t.csv",
            bytes: csv,
        }],
        &map,
    )
    .unwrap();
    assert!(log.reference.is_empty());
    assert!((log.gps[0].samples[0].alt - 0.3048).abs() < 1e-12);
}

#[test]
fn column_map_parsing() {
    let m = ColumnMap::parse("Alt=gps_alt:m; press = baro_pressure : hPa\ntime=time:ms, x=ignore")
        .unwrap();
    assert_eq!(m.entries.len(), 4);
    assert_eq!(m.get("alt").unwrap().unit, Some(Unit::M));
    assert_eq!(m.get("PRESS").unwrap().role, Role::BaroPressure);
    assert_eq!(m.get("time").unwrap().unit, Some(Unit::Ms));
    assert_eq!(m.get("x").unwrap().role, Role::Ignore);
    for bad in [
        "Alt",
        "Alt=altitude_of_the_moon",
        "Alt=gps_alt:furlong",
        "t=time:hPa",
        "=gps_alt",
    ] {
        assert!(ColumnMap::parse(bad).is_err(), "{bad}");
    }
    let e = ColumnMap::parse("a=gps_alt:Pa").unwrap_err().to_string();
    assert!(e.contains("Pa") && e.contains("gps_alt"), "{e}");
}

#[test]
fn stats_use_the_median_interval() {
    let st = StreamStats::from_times([0.0, 0.1, 0.2, 10.2, 10.3].into_iter());
    assert_eq!(st.samples, 5);
    assert!((st.rate_hz.unwrap() - 10.0).abs() < 1e-9);
    assert!((st.max_gap_s - 10.0).abs() < 1e-9);
    assert!((st.duration() - 10.3).abs() < 1e-12);
    assert_eq!(StreamStats::from_times(std::iter::empty()).rate_hz, None);
}

/// A reader that hands out `step` bytes per call and counts its calls.
struct Trickle<'a> {
    bytes: &'a [u8],
    step: usize,
    calls: usize,
}

impl std::io::Read for Trickle<'_> {
    fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
        self.calls += 1;
        let n = self.bytes.len().min(out.len()).min(self.step);
        out[..n].copy_from_slice(&self.bytes[..n]);
        self.bytes = &self.bytes[n..];
        Ok(n)
    }
}

/// The fuzzer's slow input (`fuzz/regressions/logs/slow-ulog-head-2s-in-release`) was a 12 KB
/// file fed one byte per read call: the head was scanned again from its start after each call
/// (and 64 KiB zeroed per call), n²/2 byte looks in all. Each byte is looked at once now,
/// counted rather than timed: heads of up to 1 MiB + 1 byte, one byte per call.
#[test]
fn a_head_read_one_byte_per_call_looks_at_each_byte_once() {
    let mib = table::MAX_LINE;
    let mut table_text = b"\xEF\xBB\xBF\n \ntime,gps_alt\n".to_vec();
    while table_text.len() < table::SNIFF_BYTES + 100 {
        table_text.extend_from_slice(b"1.5,100.25\n");
    }
    let cases: [(&str, Vec<u8>, usize); 4] = [
        // Shorter than needed (the 12 KB of the fuzz input): all of it, then the end.
        ("short", vec![0u8; 12_323], 12_323),
        // A table: its header line and 64 KiB from the header's start.
        ("table", table_text, 3 + 3 + table::SNIFF_BYTES),
        // No new line: refused once the line passes 1 MiB.
        ("one long line", vec![b'7'; mib + 1000], mib + 1),
        // Blank: refused once the blanks pass 1 MiB.
        ("blank", vec![b' '; mib + 1000], mib + 1),
    ];
    for (what, bytes, want) in cases {
        let mut r = Trickle {
            bytes: &bytes,
            step: 1,
            calls: 0,
        };
        let head = read_head(what, &mut r).unwrap();
        assert_eq!(head.bytes.len(), want, "{what}: head length");
        assert_eq!(&head.bytes[..], &bytes[..want], "{what}");
        assert_eq!(head.ended, want == bytes.len(), "{what}");
        assert!(
            head.examined <= head.bytes.len(),
            "{what}: {} byte looks for a head of {}",
            head.examined,
            head.bytes.len()
        );
        assert!(r.calls <= want + 1, "{what}: {} read calls", r.calls);
    }
}

/// The scan that carries on from where it stopped answers, after every read, what the one-call
/// form ([`table::head_is_enough`]) answers for the whole head so far: for a byte-order mark
/// (whole, cut, UTF-16), blanks before the header, long lines, and reads of 1 byte to 9 KiB
/// (1 byte across the length where the answer turns).
#[test]
fn the_head_scan_answers_as_a_look_at_the_whole_head() {
    let mib = table::MAX_LINE;
    let mut rows = Vec::new();
    while rows.len() < table::SNIFF_BYTES + 5000 {
        rows.extend_from_slice(b"1.5,100.25\n");
    }
    let join = |parts: &[&[u8]]| parts.concat();
    let heads: Vec<Vec<u8>> = vec![
        join(&[b"\xEF\xBB\xBF", b"\n \n\t", b"time,gps_alt\n", &rows]),
        join(&[b"time,gps_alt\n", &rows]),
        join(&[b"\xEF\xBB", b"time,gps_alt\n", &rows]),
        join(&[b"\xEF\xBB\xBF", &vec![b' '; mib + 10]]),
        join(&[&vec![b'\n'; mib - 3], b"time\n", &rows]),
        join(&[&vec![b'\n'; mib + 5], b"time\n"]),
        join(&[b"time", &vec![b','; mib + 10]]),
        join(&[b"\xFF\xFEt\0i\0m\0e\0\n\0", &rows]),
        b"\n".to_vec(),
        b"ab".to_vec(),
    ];
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    for (k, head) in heads.iter().enumerate() {
        let mut scan = table::HeadScan::default();
        let mut at = 0;
        loop {
            assert_eq!(
                scan.enough(&head[..at]),
                table::head_is_enough(&head[..at]),
                "head {k} at {at} bytes"
            );
            if at == head.len() {
                break;
            }
            // Steps of 1 byte near the start and across the byte where the answer turns, else
            // pseudo-random ones up to 9 KiB.
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let next = (at + 1 + (seed >> 33) as usize % 9216).min(head.len());
            let turns = table::head_is_enough(&head[..next]) != table::head_is_enough(&head[..at]);
            at = if at < 8 || turns { at + 1 } else { next };
        }
        assert!(scan.examined <= head.len(), "head {k}: {}", scan.examined);
    }
}
