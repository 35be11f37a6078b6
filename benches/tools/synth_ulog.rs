//! Writes the synthetic flight as a PX4 ULog file, for the benchmarks (the flight and its
//! topics: `altfuse::logs::synthetic::ulog`):
//! `cargo run --release --example synth_ulog -- OUT.ulg [SECONDS]` (default one hour).
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("usage: synth_ulog OUT.ulg [SECONDS]");
    let dur: f64 = args.get(2).map_or(3600.0, |s| s.parse().unwrap());
    if let Some(dir) = std::path::Path::new(path).parent() {
        std::fs::create_dir_all(dir)?;
    }
    let file = std::io::BufWriter::with_capacity(1 << 20, std::fs::File::create(path)?);
    let bytes = altfuse::logs::synthetic::ulog::write(file, dur)?;
    println!("wrote {dur} s of PX4 ULog ({bytes} bytes) into {path}");
    Ok(())
}
