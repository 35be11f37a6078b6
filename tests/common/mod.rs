//! Helpers shared by the integration tests.
#![allow(dead_code)]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::HashMap;
use std::path::PathBuf;

/// Runs the `altfuse` command-line tool cargo built for the tests with `args`, as a user runs
/// it, and waits for it.
#[cfg(feature = "cli")]
pub fn altfuse(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_altfuse"))
        .args(args)
        .output()
        .expect("runs")
}

/// A run that failed as a user should see it: a nonzero exit, one line on stderr holding
/// every needle, no panic.
pub fn assert_clean_error(out: &std::process::Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "should fail: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    for n in needles {
        assert!(err.contains(n), "expected `{n}` in: {err}");
    }
}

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

/// The real flight logs in the repository (`tests/data`, one folder per log; see
/// `tests/data/SOURCES.md`).
pub const LOGS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data");

/// Panics, naming `path`, when a fixture is missing: the logs are part of the repository, so a
/// missing one is a broken checkout, never a reason to pass.
pub fn require(path: &std::path::Path) {
    if !path.exists() {
        panic!(
            "fixture {} is missing: tests/data is part of the repository",
            path.display()
        );
    }
}

/// The names of the log folders in [`LOGS`], sorted.
pub fn log_dirs() -> Vec<String> {
    let root = std::path::Path::new(LOGS);
    require(root);
    let mut names: Vec<String> = std::fs::read_dir(root)
        .expect("read tests/data")
        .map(|e| e.expect("entry"))
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Whether a file is one of the binary logs (`.ulg`, `.bin`, `.tlog`) of a folder.
pub fn is_binary_log(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| matches!(e, "ulg" | "bin" | "tlog"))
}

/// All files of a log folder but its binary logs (the CSV exports and the README), sorted by
/// name (panics when the folder is missing). The binary logs are read natively by the library
/// and give the same streams as their exports; [`log_binaries`] has them.
pub fn log_folder(name: &str) -> Vec<(String, Vec<u8>)> {
    folder_files(name, |p| !is_binary_log(p))
}

/// The binary logs of a log folder, sorted by name (none for a folder of CSVs only).
pub fn log_binaries(name: &str) -> Vec<(String, Vec<u8>)> {
    folder_files(name, is_binary_log)
}

fn folder_files(name: &str, keep: impl Fn(&std::path::Path) -> bool) -> Vec<(String, Vec<u8>)> {
    let dir = std::path::Path::new(LOGS).join(name);
    require(&dir);
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("dir")
        .map(|e| e.expect("entry").path())
        .filter(|p| keep(p))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            (
                p.file_name().expect("name").to_string_lossy().into_owned(),
                std::fs::read(p).expect("read"),
            )
        })
        .collect()
}

/// One file of a log folder (panics when it is missing).
pub fn log_file(folder: &str, name: &str) -> Vec<u8> {
    let p = std::path::Path::new(LOGS).join(folder).join(name);
    require(&p);
    std::fs::read(p).expect("read")
}

/// Values spread evenly in log10 between 10^lo and 10^hi (for slider ranges spanning decades).
#[cfg(not(target_arch = "wasm32"))]
pub fn logu(lo: f64, hi: f64) -> impl proptest::strategy::Strategy<Value = f64> {
    use proptest::strategy::Strategy;
    (lo..hi).prop_map(|e: f64| 10f64.powf(e))
}
