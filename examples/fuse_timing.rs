//! Times parsing and fusion separately: `cargo run --release --example fuse_timing -- FILE...`.
#![allow(clippy::unwrap_used, clippy::expect_used)]
use altfuse::logs::{read_logs, ColumnMap, InputFile};
use std::time::Instant;

fn main() {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    let data: Vec<(String, Vec<u8>)> = paths
        .iter()
        .map(|p| {
            (
                p.rsplit('/').next().unwrap().to_owned(),
                std::fs::read(p).unwrap(),
            )
        })
        .collect();
    let bytes: usize = data.iter().map(|d| d.1.len()).sum();
    let inputs: Vec<InputFile> = data
        .iter()
        .map(|(n, b)| InputFile { name: n, bytes: b })
        .collect();
    let t0 = Instant::now();
    let log = read_logs(&inputs, &ColumnMap::new()).unwrap();
    let t1 = Instant::now();
    let track = altfuse::fusion::fuse(&log, &altfuse::params::Params::default()).unwrap();
    let t2 = Instant::now();
    println!(
        "{bytes} bytes: parse {:.3} s, fuse + smooth {:.3} s, {} epochs, {} innovations",
        (t1 - t0).as_secs_f64(),
        (t2 - t1).as_secs_f64(),
        track.epochs.len(),
        track.innovations.len()
    );
}
