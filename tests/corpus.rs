//! The malformed-input corpus (`tests/corpus/bad/`, made by `tests/corpus/make_corpus.py`): every
//! file goes through the log readers and the fusion, and through `altfuse fuse`. Whatever the
//! file, the outcome is a fused track with finite numbers or an error that names the file; never
//! a panic, a hang or a NaN.
#![cfg(not(target_arch = "wasm32"))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

use altfuse::fusion::fuse;
use altfuse::logs::{read_logs, ColumnMap, InputFile};
use altfuse::params::Params;
use std::path::PathBuf;
use std::process::Command;
use std::sync::mpsc;
use std::time::Duration;

fn corpus() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/corpus/bad");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 30, "the corpus has {} files", files.len());
    files
}

/// What happened to one input (the fields are for the printed table).
#[derive(Debug)]
#[allow(dead_code)]
enum Outcome {
    Fused { epochs: usize, warnings: usize },
    Refused(String),
}

fn run(path: &PathBuf) -> Outcome {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let bytes = std::fs::read(path).unwrap();
    let (tx, rx) = mpsc::channel();
    let n = name.clone();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| {
            let log = read_logs(
                &[InputFile {
                    name: &n,
                    bytes: &bytes,
                }],
                &ColumnMap::default(),
            )?;
            fuse(&log, &Params::default())
        });
        let _ = tx.send(r);
    });
    let res = rx
        .recv_timeout(Duration::from_secs(30))
        .unwrap_or_else(|_| panic!("{name}: no answer in 30 s (a hang)"));
    match res {
        Err(_) => panic!("{name}: the reader or the fusion panicked"),
        Ok(Err(e)) => {
            let msg = e.to_string();
            assert!(
                msg.contains(&name),
                "{name}: the error does not name the file: {msg}"
            );
            Outcome::Refused(msg)
        }
        Ok(Ok(track)) => {
            for e in &track.epochs {
                let vals = [
                    Some(e.t),
                    Some(e.h),
                    Some(e.v),
                    Some(e.a),
                    Some(e.b),
                    Some(e.p_hh),
                    e.h_smooth,
                    e.p_hh_smooth,
                    Some(e.h_rel),
                    e.h_ref,
                ];
                assert!(
                    vals.iter().flatten().all(|v| v.is_finite()),
                    "{name}: non-finite output at t = {}",
                    e.t
                );
            }
            Outcome::Fused {
                epochs: track.epochs.len(),
                warnings: track.warnings.len(),
            }
        }
    }
}

#[test]
fn every_malformed_input_fuses_cleanly_or_is_refused_by_name() {
    let mut table = Vec::new();
    for path in corpus() {
        let outcome = run(&path);
        table.push(format!(
            "{:48} {:?}",
            path.file_name().unwrap().to_string_lossy(),
            outcome
        ));
    }
    println!("{}", table.join("\n"));
}

#[test]
fn specific_inputs_get_the_expected_answer() {
    let find = |prefix: &str| {
        corpus()
            .into_iter()
            .find(|p| p.file_name().unwrap().to_string_lossy().starts_with(prefix))
            .unwrap()
    };
    // Nothing to fuse: refused, and the message says why.
    for (prefix, why) in [
        ("01_", ""),
        ("03_", ""),
        ("05_", "convert"),
        ("12_", ""),
        ("24_", ""),
    ] {
        match run(&find(prefix)) {
            Outcome::Refused(msg) => assert!(msg.to_lowercase().contains(why), "{prefix}: {msg}"),
            other => panic!("{prefix} should be refused, got {other:?}"),
        }
    }
    // Recoverable: fused (a BOM, CRLF/CR mix, a truncated last line, duplicated rows).
    for prefix in ["06_", "17_", "20_"] {
        assert!(
            matches!(run(&find(prefix)), Outcome::Fused { .. }),
            "{prefix} should fuse"
        );
    }
}

#[test]
fn the_cli_answers_every_malformed_input_in_one_line() {
    let out_dir = std::env::temp_dir().join(format!("altfuse-corpus-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).unwrap();
    for path in corpus() {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let out = Command::new(env!("CARGO_BIN_EXE_altfuse"))
            .args([
                "fuse",
                path.to_str().unwrap(),
                "--out",
                out_dir.join("o.csv").to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{name}: {err}");
        match out.status.code() {
            Some(0) => {}
            Some(1) => {
                let last = err.trim_end().lines().last().unwrap_or("");
                assert!(
                    last.starts_with("altfuse: error:") && last.contains(&name),
                    "{name}: {last}"
                );
            }
            c => panic!("{name}: exit status {c:?}: {err}"),
        }
    }
}
