//! The heap's high-water mark per phase of loading a log, as the page's log worker loads it:
//! `cargo run --release --example mem_phases -- FILE...` prints one JSON line.
//!
//! The process's allocator counts every byte (`benches/memprobe`): the bytes in use after each
//! phase (what it keeps) and the most in use at once during it (its peak, which is what a
//! WebAssembly memory that never shrinks is left at). The phases: parsing the file into tables
//! (up to the reader's progress report that the file is read), turning the tables into the
//! log's streams, choosing the flight, fusing + smoothing (each of the fusion's own phases, then
//! the whole), and building + packing the page's
//! three figures for 1000-pixel plots. The file is read as the worker reads it, in chunks, so
//! the file's bytes are never in memory whole.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use altfuse::logs::{read_logs_streaming, ColumnMap, LogStream};
use std::cell::RefCell;

#[global_allocator]
static ALLOC: memprobe::Counting = memprobe::Counting;

/// (phase, bytes kept after it, peak during it)
type Phases = Vec<(String, usize, usize)>;

fn mark(phases: &mut Phases, name: &str) {
    phases.push((name.to_owned(), memprobe::current(), memprobe::peak()));
    memprobe::reset_peak();
}

fn main() {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    assert!(!paths.is_empty(), "usage: mem_phases FILE...");
    let names: Vec<&str> = paths
        .iter()
        .map(|p| p.rsplit('/').next().unwrap())
        .collect();
    let bytes: u64 = paths
        .iter()
        .map(|p| std::fs::metadata(p).unwrap().len())
        .sum();
    let phases = RefCell::new(Phases::new());
    mark(&mut phases.borrow_mut(), "start");
    // The reader reports i + 0.95 when file i's records are read (before its tables become
    // streams), and i + 1 after.
    let parsed = RefCell::new(0usize);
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
        &|x| {
            let mut n = parsed.borrow_mut();
            if x >= *n as f64 + 0.95 && x < (*n + 1) as f64 {
                mark(&mut phases.borrow_mut(), "parse: records → tables");
            } else if x >= (*n + 1) as f64 {
                *n += 1;
            }
        },
    )
    .unwrap();
    let mut phases = phases.into_inner();
    mark(&mut phases, "tables → streams (FlightLog)");
    let log = altfuse::logs::select_flight(log, None).unwrap();
    mark(&mut phases, "choose the flight");
    let params = altfuse::params::Params::default();
    // The fusion's own phases (`fuse_marked`), then the whole of it: its peak is theirs.
    let before = phases.len();
    let track = altfuse::fusion::fuse_marked(&log, &params, &mut |name| {
        mark(&mut phases, &format!("fuse: {name}"));
    })
    .unwrap();
    mark(&mut phases, "fuse: the rest (FusedTrack)");
    let fuse_peak = phases[before..].iter().map(|p| p.2).max().unwrap_or(0);
    let kept = memprobe::current();
    phases.push(("fuse + smooth (FusedTrack)".to_owned(), kept, fuse_peak));
    let figures =
        altfuse::plot::log_figures::build_all(&log, &track, 1000, params.fusion.gate_sigma);
    let packed = altfuse::plot::packed::pack(&figures);
    drop(figures);
    mark(&mut phases, "figures, packed");
    let peak = phases.iter().map(|p| p.2).max().unwrap_or(0);
    let rows: Vec<String> = phases
        .iter()
        .skip(1)
        .map(|(name, kept, peak)| {
            format!("{{\"phase\": \"{name}\", \"keptBytes\": {kept}, \"peakBytes\": {peak}}}")
        })
        .collect();
    println!(
        "{{\"bytes\": {bytes}, \"peakBytes\": {peak}, \"epochs\": {}, \"epochCapacity\": {}, \"innovations\": {}, \"points\": {}, \"phases\": [{}]}}",
        track.epochs.len(),
        track.epochs.capacity(),
        track.innovations.len(),
        packed.1.len(),
        rows.join(", ")
    );
}
