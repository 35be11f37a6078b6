//! A synthetic flight written as the vehicle writes it: a PX4 ULog of a known flight
//! ([`ulog::write`]), for the benchmarks' hour and for the page's start-up warm-up. Nothing in
//! it is used to read or fuse a log.

pub mod flight;
pub mod ulog;
pub mod ulog_writer;

pub use flight::Flight;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::logs::{read_logs, ColumnMap, InputFile};

    /// The written ULog reads back as the flight: every stream at its rate, and the autopilot's
    /// height (the truth, logged as `float`) equal to [`Flight::height`] at the logged times.
    #[test]
    fn the_synthetic_ulog_reads_back_as_the_flight() {
        let secs = 20.0;
        let mut bytes = Vec::new();
        let len = ulog::write(&mut bytes, secs).expect("written");
        assert_eq!(len, bytes.len() as u64);
        let log = read_logs(
            &[InputFile {
                name: "s.ulg",
                bytes: &bytes,
            }],
            &ColumnMap::new(),
        )
        .expect("read");
        assert_eq!(log.accel[0].samples.len(), 20 * 200);
        assert_eq!(log.baro[0].samples.len(), 20 * 50);
        assert_eq!(log.gps[0].samples.len(), 20 * 10);
        let flight = Flight::new(secs);
        // The autopilot's height, in whichever frame the reader gives it, moves as the truth
        // does (the local position is logged at every 20th tick, from the first).
        let reference = &log.reference[0].samples;
        assert_eq!(reference.len(), 20 * 10);
        let (t0, a0) = (reference[0].t, reference[0].alt);
        for r in reference {
            let t = r.t - t0;
            let truth = flight.height(t) - flight.height(0.0);
            assert!(
                (r.alt - a0 - truth).abs() < 1e-3,
                "{t} s: {} vs {truth}",
                r.alt - a0
            );
        }
    }
}
