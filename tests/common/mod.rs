//! Helpers shared by the integration tests.
#![allow(dead_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::path::PathBuf;

/// Path of a file in `tests/golden/`.
pub fn golden(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// Reads a numeric CSV into columns by header name.
pub fn read_columns(text: &str) -> HashMap<String, Vec<f64>> {
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let headers: Vec<String> = rdr
        .headers()
        .expect("header")
        .iter()
        .map(str::to_owned)
        .collect();
    let mut cols: HashMap<String, Vec<f64>> =
        headers.iter().map(|h| (h.clone(), Vec::new())).collect();
    for rec in rdr.records() {
        let rec = rec.expect("record");
        for (h, cell) in headers.iter().zip(rec.iter()) {
            cols.get_mut(h)
                .expect("col")
                .push(cell.parse().unwrap_or(f64::NAN));
        }
    }
    cols
}

/// The shared flight logs beside the checkout (`../shared/flightlogs`).
pub const LOGS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/flightlogs");

/// All files of a log folder, sorted by name, or `None` (with a note) when absent.
pub fn log_folder(name: &str) -> Option<Vec<(String, Vec<u8>)>> {
    let dir = std::path::Path::new(LOGS).join(name);
    if !dir.is_dir() {
        eprintln!("note: {} not found, test skipped", dir.display());
        return None;
    }
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("dir")
        .map(|e| e.expect("entry").path())
        .collect();
    paths.sort();
    Some(
        paths
            .iter()
            .map(|p| {
                (
                    p.file_name().expect("name").to_string_lossy().into_owned(),
                    std::fs::read(p).expect("read"),
                )
            })
            .collect(),
    )
}

/// Values spread evenly in log10 between 10^lo and 10^hi (for slider ranges spanning decades).
#[cfg(not(target_arch = "wasm32"))]
pub fn logu(lo: f64, hi: f64) -> impl proptest::strategy::Strategy<Value = f64> {
    use proptest::strategy::Strategy;
    (lo..hi).prop_map(|e: f64| 10f64.powf(e))
}
