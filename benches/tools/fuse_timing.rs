//! Times parsing and fusion separately: `cargo run --release --example fuse_timing -- FILE...`.
//! The files are read as the CLI reads them: each parsed as it is read, in chunks (so the parse
//! time includes reading the files, from the page cache when they were read recently). A second
//! line gives the fusion's phases ([`altfuse::fusion::fuse_marked`]; a phase run several times,
//! the noise-matching passes, with its count) and the page's three figures built and packed.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use altfuse::logs::{read_logs_streaming, ColumnMap, LogStream};
use std::time::Instant;

fn main() {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    let names: Vec<&str> = paths
        .iter()
        .map(|p| p.rsplit('/').next().unwrap())
        .collect();
    let bytes: u64 = paths
        .iter()
        .map(|p| std::fs::metadata(p).unwrap().len())
        .sum();
    let t0 = Instant::now();
    let log = read_logs_streaming(
        &names,
        &mut |i| {
            let file = std::fs::File::open(&paths[i]).unwrap();
            let len = file.metadata().unwrap().len();
            Ok(LogStream {
                reader: Box::new(file),
                len,
            })
        },
        &ColumnMap::new(),
        &|_| {},
    )
    .unwrap();
    let t1 = Instant::now();
    // (phase, total s, times run), in the order first seen.
    let mut phases: Vec<(&'static str, f64, usize)> = Vec::new();
    let mut last = Instant::now();
    let params = altfuse::params::Params::default();
    let track = altfuse::fusion::fuse_marked(&log, &params, &mut |name| {
        let now = Instant::now();
        let dt = (now - last).as_secs_f64();
        last = now;
        match phases.iter_mut().find(|p| p.0 == name) {
            Some(p) => (p.1, p.2) = (p.1 + dt, p.2 + 1),
            None => phases.push((name, dt, 1)),
        }
    })
    .unwrap();
    let t2 = Instant::now();
    let figures =
        altfuse::plot::log_figures::build_all(&log, &track, 1000, params.fusion.gate_sigma);
    let packed = altfuse::plot::packed::pack(&figures);
    let t3 = Instant::now();
    // This process's own peak RSS (Linux): the rusage a parent reads from Python includes
    // the parent's pages at the fork before exec, about 14 MB.
    let hwm = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
            line.split_whitespace().nth(1)?.parse::<u64>().ok()
        })
        .map_or_else(|| "unknown".to_owned(), |kb| (kb * 1024).to_string());
    println!(
        "{bytes} bytes: parse {:.3} s, fuse + smooth {:.3} s, {} epochs, {} innovations, peak RSS {hwm} bytes",
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        track.epochs.len(),
        track.innovations.len()
    );
    let shown: Vec<String> = phases
        .iter()
        .map(|(name, s, n)| {
            if *n > 1 {
                format!("{name} {s:.3} s ({n}×)")
            } else {
                format!("{name} {s:.3} s")
            }
        })
        .collect();
    println!(
        "  fuse: {}; then figures, packed {:.3} s ({} points)",
        shown.join(", "),
        (t3 - t2).as_secs_f64(),
        packed.1.len()
    );
}
