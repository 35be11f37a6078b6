//! Issue 14 for the command-line tool, run as a user (or a script) runs it: outputs that cannot
//! be written (a full device, a closed pipe) end cleanly and never in a panic; inputs that are
//! not regular files are refused before they are opened; `--out` equal to an input is refused;
//! range errors are errors, never `null`; `calibrate` always terminates; parameter errors name
//! the JSON path; repeated notes are summarised. The committed cases are in
//! `tests/corpus/hostile/` (its README lists them).
#![cfg(all(unix, not(target_arch = "wasm32")))]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_altfuse");

fn corpus(name: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/corpus/hostile")
        .join(name);
    common::require(&p);
    p.display().to_string()
}

fn tmpdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("altfuse-hostile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The files of one real log folder, as paths.
fn log_files(folder: &str) -> Vec<String> {
    let dir = Path::new(common::LOGS).join(folder);
    common::require(&dir);
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .filter(|p| p.ends_with(".csv"))
        .collect();
    v.sort();
    v
}

/// Waits for `child` at most `limit`, reading its piped stdout and stderr meanwhile (a child
/// that fills a pipe nobody reads would block); a child still running then is killed and the
/// test fails (a hang).
fn wait(mut child: Child, limit: Duration, what: &str) -> Output {
    use std::io::Read;
    fn drain<R: Read + Send + 'static>(r: Option<R>) -> std::thread::JoinHandle<Vec<u8>> {
        std::thread::spawn(move || {
            let mut buf = Vec::new();
            if let Some(mut r) = r {
                let _ = r.read_to_end(&mut buf);
            }
            buf
        })
    }
    let (out, err) = (drain(child.stdout.take()), drain(child.stderr.take()));
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: no answer in {limit:?} (a hang)");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Output {
        status,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

fn run(args: &[&str]) -> Output {
    let child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait(child, Duration::from_secs(60), &args.join(" "))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Exit status 1, one line on stderr holding every needle, no panic.
fn assert_clean_error(out: &Output, needles: &[&str]) {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(1), "status {:?}: {err}", out.status);
    assert!(!err.contains("panicked"), "panic: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    for n in needles {
        assert!(err.contains(n), "expected `{n}` in: {err}");
    }
}

fn full() -> Stdio {
    Stdio::from(
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap(),
    )
}

/// `args` with stderr on /dev/full: the exit status (never 101, a panic).
fn with_stderr_full(args: &[&str]) -> Option<i32> {
    let child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(full())
        .spawn()
        .unwrap();
    wait(child, Duration::from_secs(60), &args.join(" "))
        .status
        .code()
}

/// `args` with stderr a pipe whose read end is closed before the program writes.
fn with_stderr_closed(args: &[&str]) -> Option<i32> {
    let mut child = Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    wait(child, Duration::from_secs(60), &args.join(" "))
        .status
        .code()
}

// ---------------------------------------------------------------------------------------------
// Output: a full device or a closed pipe is an exit status, never a panic.

/// The issue's case: with stderr unwritable every subcommand panicked (status 101). Each
/// subcommand, succeeding or failing, with stderr on /dev/full and on a closed pipe: status 1
/// (what stderr was to carry is lost), never 101.
#[test]
fn every_subcommand_with_stderr_unwritable_exits_cleanly() {
    let dir = tmpdir("stderr");
    let out = dir.join("o.csv").display().to_string();
    let fuse_files = log_files("ap_copter346_pixhawk1_log0039");
    let mut fuse_args = vec!["fuse", "--out", &out];
    fuse_args.extend(fuse_files.iter().map(String::as_str));
    let cases: Vec<Vec<&str>> = vec![
        // Errors: the one-line message cannot be written.
        vec!["isa", "--altitude", "1e9"],
        vec!["isa", "--pressure", "95000", "--ref-temperature", "1e308"],
        vec!["calibrate", "/nonexistent/table.csv"],
        vec!["simulate", "--params", "/nonexistent/p.json"],
        vec!["fuse", "/nonexistent/log.csv"],
        vec!["params", "--preset", "nope"],
        // Successes that write to stderr: the metrics, what was recognised.
        vec!["simulate", "--out", &out],
        fuse_args.clone(),
    ];
    for args in &cases {
        // 1 for an error or a lost stderr, 2 for a usage error (clap's); never 101, a panic.
        let full = with_stderr_full(args);
        assert!(
            matches!(full, Some(1) | Some(2)),
            "stderr on /dev/full: {args:?} gave {full:?}"
        );
        let closed = with_stderr_closed(args);
        assert!(
            closed == Some(1) || closed == Some(2),
            "stderr a closed pipe: {args:?} gave {closed:?}"
        );
    }
    // Successes that write nothing to stderr are not affected.
    assert_eq!(with_stderr_full(&["isa", "--altitude", "1000"]), Some(0));
    assert_eq!(with_stderr_full(&["params"]), Some(0));
}

/// The issue's case: `fuse --out F` with stderr full never wrote F. Now F is written whole (the
/// same bytes as with a working stderr) and the status says stderr failed.
#[test]
fn fuse_out_is_written_when_stderr_is_full() {
    let dir = tmpdir("fuse-out");
    let files = log_files("ap_copter346_pixhawk1_log0039");
    let good = dir.join("good.csv").display().to_string();
    let mut args = vec!["fuse", "--out", &good];
    args.extend(files.iter().map(String::as_str));
    let out = run(&args);
    assert!(out.status.success(), "{}", stderr(&out));
    let full_out = dir.join("full.csv").display().to_string();
    let mut args = vec!["fuse", "--out", &full_out];
    args.extend(files.iter().map(String::as_str));
    assert_eq!(with_stderr_full(&args), Some(1));
    let (a, b) = (
        std::fs::read(&good).unwrap(),
        std::fs::read(&full_out).unwrap(),
    );
    assert!(
        a.len() > 100_000 && a == b,
        "{} vs {} bytes",
        a.len(),
        b.len()
    );
    // The same for simulate's --out when its metrics cannot go to stderr.
    let sim = dir.join("sim.csv").display().to_string();
    assert_eq!(with_stderr_full(&["simulate", "--out", &sim]), Some(1));
    let text = std::fs::read_to_string(&sim).unwrap();
    assert_eq!(text.lines().count(), 2002);
}

/// stdout on /dev/full or a closed pipe, `--out` and `--summary` on /dev/full: status 1 and one
/// line naming the output.
#[test]
fn an_unwritable_output_is_one_line_naming_it() {
    let child = Command::new(BIN)
        .args(["params"])
        .stdout(full())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = wait(child, Duration::from_secs(30), "params >/dev/full");
    assert_clean_error(&out, &["<stdout>", "cannot write"]);
    // A closed pipe (`altfuse simulate | head -c0`).
    let mut child = Command::new(BIN)
        .args(["simulate"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = wait(child, Duration::from_secs(60), "simulate | head -c0");
    assert_clean_error(&out, &["<stdout>", "cannot write"]);
    assert_clean_error(
        &run(&["simulate", "--out", "/dev/full"]),
        &["/dev/full", "cannot write"],
    );
    assert_clean_error(
        &run(&["simulate", "--out", "/dev/null", "--summary", "/dev/full"]),
        &["/dev/full", "cannot write"],
    );
    let files = log_files("px4_rtk_static_baro_toothsmile");
    let mut args = vec!["fuse", "--out", "/dev/full"];
    args.extend(files.iter().map(String::as_str));
    let out = run(&args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.trim_end()
            .lines()
            .last()
            .unwrap()
            .contains("/dev/full: cannot write"),
        "{err}"
    );
}

// ---------------------------------------------------------------------------------------------
// Input: only regular files or `-`; never an input as the output.

/// The issue's cases: `fuse /dev/zero` read forever and a FIFO blocked forever. Every
/// subcommand that takes a path refuses a device, a FIFO and a directory at once, naming it.
#[test]
fn devices_fifos_and_directories_are_refused_before_they_are_opened() {
    let dir = tmpdir("fifo");
    let fifo = dir.join("log.fifo");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success(), "mkfifo");
    let fifo = fifo.display().to_string();
    let d = dir.display().to_string();
    let cases: [(Vec<&str>, &str, &str); 9] = [
        (vec!["fuse", "/dev/zero"], "/dev/zero", "character device"),
        (vec!["fuse", &fifo], &fifo, "named pipe"),
        (vec!["fuse", &d], &d, "directory"),
        (
            vec!["calibrate", "/dev/zero"],
            "/dev/zero",
            "character device",
        ),
        (vec!["calibrate", &fifo], &fifo, "named pipe"),
        (vec!["simulate", "--params", &fifo], &fifo, "named pipe"),
        (
            vec!["simulate", "--params", "/dev/zero"],
            "/dev/zero",
            "character device",
        ),
        (
            vec!["fuse", "--params", &fifo, "/dev/null"],
            &fifo,
            "named pipe",
        ),
        (
            vec!["fuse", "/dev/stdin"],
            "/dev/stdin",
            "not a regular file",
        ),
    ];
    for (args, name, kind) in cases {
        let start = Instant::now();
        let out = run(&args);
        assert_clean_error(&out, &[name, kind, "not a regular file"]);
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "{args:?} took {:?}",
            start.elapsed()
        );
    }
}

/// `-` is standard input, once.
#[test]
fn a_dash_reads_standard_input_once() {
    let table = std::fs::read(corpus("calibrate_adc_counts.csv")).unwrap();
    let run_stdin = |args: &[&str], input: &[u8]| {
        let mut child = Command::new(BIN)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        use std::io::Write;
        child.stdin.take().unwrap().write_all(input).unwrap();
        wait(child, Duration::from_secs(60), &args.join(" "))
    };
    let out = run_stdin(&["calibrate", "-"], &table);
    assert!(out.status.success(), "{}", stderr(&out));
    let out = run_stdin(
        &["simulate", "--params", "-", "--summary", "/dev/null"],
        br#"{"scenario": {"duration": 5}}"#,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 52);
    let log = common::log_file("ap_plane_f3a_kd0aij_merged_csv", "ekfv3_test.csv");
    let out = run_stdin(&["fuse", "-"], &log);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).lines().count() > 1000);
    assert_clean_error(&run(&["fuse", "-", "-"]), &["more than once"]);
}

/// The issue's case: `fuse F --out F` overwrote the input log. Refused for the same path, for
/// another name of the same file (a hard link, `./`), for `--params` as `--out` or `--summary`,
/// and `--out` equal to `--summary`; the input is left as it was.
#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = tmpdir("out-in");
    let log = dir.join("flight.csv");
    let bytes = common::log_file("ap_plane_f3a_kd0aij_merged_csv", "ekfv3_test.csv");
    std::fs::write(&log, &bytes).unwrap();
    let link = dir.join("link.csv");
    std::fs::hard_link(&log, &link).unwrap();
    let l = log.display().to_string();
    let dotted = format!("{}/./flight.csv", dir.display());
    let k = link.display().to_string();
    for out in [&l, &dotted, &k] {
        let r = run(&["fuse", &l, "--out", out]);
        assert_clean_error(&r, &["--out is the input", "flight.csv"]);
        assert_eq!(std::fs::read(&log).unwrap(), bytes, "the input changed");
    }
    let p = dir.join("p.json");
    std::fs::write(&p, r#"{"scenario": {"duration": 5}}"#).unwrap();
    let p = p.display().to_string();
    assert_clean_error(
        &run(&["simulate", "--params", &p, "--out", &p]),
        &["--out is the input", "p.json"],
    );
    assert_clean_error(
        &run(&["simulate", "--params", &p, "--summary", &p]),
        &["--summary is the input", "p.json"],
    );
    assert_clean_error(
        &run(&["fuse", &l, "--params", &p, "--out", &p]),
        &["--out is the input", "p.json"],
    );
    let o = dir.join("o.csv").display().to_string();
    assert_clean_error(
        &run(&["simulate", "--out", &o, "--summary", &o]),
        &["--out and --summary are the same output"],
    );
    assert_clean_error(
        &run(&["simulate", "--summary", "-"]),
        &["--out and --summary are the same output"],
    );
    // A device may take both.
    let both = run(&[
        "simulate",
        "--params",
        &p,
        "--out",
        "/dev/null",
        "--summary",
        "/dev/null",
    ]);
    assert!(both.status.success(), "{}", stderr(&both));
    assert!(std::fs::read_to_string(&p).unwrap().contains("duration"));
}

// ---------------------------------------------------------------------------------------------
// Range errors are errors, never `null`; calibrate always terminates.

/// The issue's cases: `isa --ref-temperature 1e308` printed `"altitude": null`; `calibrate`
/// printed `"rms": null`. Now each is one line naming the input, and nothing on stdout.
#[test]
fn range_errors_are_errors_naming_the_input_never_null() {
    let out = run(&["isa", "--pressure", "95000", "--ref-temperature", "1e308"]);
    assert_clean_error(&out, &["--ref-temperature", "1e308", "216.65 to 400 K"]);
    assert!(out.stdout.is_empty());
    for arg in ["--ref-pressure=1e300", "--ref-altitude=-1e9"] {
        let out = run(&["isa", "--pressure", "95000", arg]);
        assert_clean_error(&out, &[arg.split('=').next().unwrap()]);
    }
    for p in ["1e308", "-5", "nan", "inf"] {
        let arg = format!("--pressure={p}");
        assert_clean_error(&run(&["isa", &arg]), &["--pressure"]);
    }
    assert_clean_error(&run(&["isa", "--altitude", "nan"]), &["--altitude"]);
    let out = run(&["calibrate", &corpus("calibrate_u_ref_1e300.csv")]);
    assert_clean_error(
        &out,
        &[
            "calibrate_u_ref_1e300.csv",
            "line 12",
            "column `u_ref`",
            "1e300",
        ],
    );
    assert!(out.stdout.is_empty());
    // Every JSON the tool prints holds numbers only where it has numbers.
    for args in [
        vec!["isa", "--altitude", "32000"],
        vec!["isa", "--pressure", "868.02"],
        vec![
            "isa",
            "--pressure",
            "60000",
            "--ref-pressure",
            "60000",
            "--ref-temperature",
            "216.65",
        ],
        vec!["params"],
    ] {
        let out = run(&args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        let text = String::from_utf8(out.stdout).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert!(
            !text.contains("null") || args[0] == "params",
            "{args:?}: {text}"
        );
        assert!(v.is_object());
    }
}

/// The issue's case: a valid 16-row table with one `u_s` of 1e160 made the fit run forever (the
/// squares overflow to ∞, the SVD of NaNs never converges). Now it is refused at once, naming the
/// file, line and column; a table of large raw outputs (24-bit ADC counts) is fitted, finite.
#[test]
fn calibrate_refuses_implausible_magnitudes_at_once_and_fits_large_counts() {
    let start = Instant::now();
    let out = run(&["calibrate", &corpus("calibrate_one_us_1e160.csv")]);
    assert_clean_error(
        &out,
        &[
            "calibrate_one_us_1e160.csv",
            "line 7",
            "column `u_s`",
            "1e160",
        ],
    );
    assert!(start.elapsed() < Duration::from_secs(10));
    let out = run(&["calibrate", &corpus("calibrate_adc_counts.csv")]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(!text.contains("null"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rms = v["rms"].as_f64().unwrap();
    let refs: Vec<f64> = std::fs::read_to_string(corpus("calibrate_adc_counts.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.rsplit(',').next().unwrap().parse().unwrap())
        .collect();
    let scale = refs.iter().fold(0.0_f64, |m, r| m.max(r.abs()));
    assert!(
        rms.is_finite() && rms < 1e-6 * scale,
        "rms {rms} for values up to {scale}"
    );
}

// ---------------------------------------------------------------------------------------------
// Validation through the CLI: the same bounds for simulate and fuse, errors naming the path.

#[test]
fn simulate_and_fuse_refuse_the_same_parameters_naming_the_field() {
    let files = log_files("px4_hexa_log376_flight_toothsmile");
    for (file, needle) in [
        ("params_jerk_psd_1e20.json", "`filter.jerkPsd` = 1e20"),
        (
            "params_filter_accel_var_negative.json",
            "`filter.accelVar` = -0.01",
        ),
        ("params_seed_negative.json", "`scenario.seed`"),
        ("params_gps_var_string.json", "`filter.gpsVar[1]`"),
    ] {
        let p = corpus(file);
        assert_clean_error(&run(&["simulate", "--params", &p]), &[file, needle]);
        let mut args = vec!["fuse", "--params", &p];
        args.extend(files.iter().map(String::as_str));
        assert_clean_error(&run(&args), &[file, needle]);
    }
}

// ---------------------------------------------------------------------------------------------
// Repeated notes are summarised.

/// The issue's case: 6 000 small files wrote hundreds of MB of notes. Now at most 20 lines of a
/// kind, then `… and N more like: <the first>`.
#[test]
fn repeated_notes_are_summarised() {
    let dir = tmpdir("many");
    let mut args: Vec<String> = vec!["fuse".into(), "--out".into(), "/dev/null".into()];
    for i in 0..6000 {
        let p = dir.join(format!("f{i:04}.csv"));
        std::fs::write(&p, "time,gps_alt\n0,100\n1,101\n2,102\n").unwrap();
        args.push(p.display().to_string());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = run(&refs);
    let err = stderr(&out);
    assert!(out.status.success(), "{}", &err[..err.len().min(2000)]);
    assert!(err.len() < 20_000, "{} bytes of notes", err.len());
    assert!(
        err.contains("… and 5 979 more like: file f0000.csv"),
        "{}",
        &err[..err.len().min(4000)]
    );
    assert!(err.contains("… and 5 979 more like: warning: f0000.csv: stream gps_alt left out"));
    // The per-kind lines are the first of each kind.
    assert_eq!(err.matches("\nfile f00").count(), 20, "{err}");
    // A usual log's notes are all printed.
    let files = log_files("ap_copter346_pixhawk1_log0039");
    let mut args = vec!["fuse", "--out", "/dev/null"];
    args.extend(files.iter().map(String::as_str));
    let out = run(&args);
    assert!(!stderr(&out).contains("more like"), "{}", stderr(&out));
}

// ---------------------------------------------------------------------------------------------
// A column map naming no column is refused.

/// The issue's case: `fuse --map` with a column the file does not have was ignored without a
/// word (and the flight fused as if no map were given). Now: status 1, one line naming the
/// entry, the closest column and the file's columns; the right name (any case) still applies.
#[test]
fn fuse_refuses_a_map_entry_naming_no_column() {
    let f = corpus("map_unknown_column.csv");
    let out = run(&[
        "fuse",
        &f,
        "--map",
        "alt_gsp=gps_alt:m",
        "--out",
        "/dev/null",
    ]);
    assert_clean_error(
        &out,
        &[
            "`alt_gsp=gps_alt:m`",
            "no column named `alt_gsp`",
            "did you mean `alt_gps`, in map_unknown_column.csv?",
            "map_unknown_column.csv has `time_s`, `alt_gps`, `press_hpa`",
        ],
    );
    let out = run(&[
        "fuse",
        &f,
        "--map",
        "ALT_GPS=gps_alt:m",
        "--out",
        "/dev/null",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("alt_gps"), "{}", stderr(&out));
}
